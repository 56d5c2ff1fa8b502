//! Files that are not what they claim to be, at any size, given to the built binary: each is
//! refused at once, in one short line naming the file and where, holding next to nothing.
//! The gigabyte files are sparse or gzip members repeated, so they cost no disk and no time.

mod common;

use common::{Scratch, firetrack, p};
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::Path;
use std::time::{Duration, Instant};

use flate2::Compression;
use flate2::write::GzEncoder;

/// Longest error line accepted: the scratch path (about 80 bytes) and a message quoting at
/// most an excerpt of the file.
const MAX_LINE: usize = 400;

/// Runs, expects a clean failure within a few seconds, and returns the one line of stderr:
/// `firetrack: …`, short, no control character in it.
fn refused<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> String {
    refused_within(args, MAX_LINE)
}

/// [`refused`], the line at most `max_line` bytes.
fn refused_within<S: AsRef<std::ffi::OsStr>>(args: &[S], max_line: usize) -> String {
    let started = Instant::now();
    let out = firetrack(args);
    let took = started.elapsed();
    let stderr = String::from_utf8(out.stderr).expect("UTF-8 stderr");
    assert!(!out.status.success(), "expected a failure; stderr: {stderr}");
    assert_ne!(out.status.code(), Some(101), "panicked: {stderr}");
    assert!(took < Duration::from_secs(5), "took {took:?}: {stderr}");
    let line = stderr.strip_suffix('\n').unwrap_or(&stderr);
    assert!(line.starts_with("firetrack: "), "{stderr}");
    assert!(!line.chars().any(char::is_control), "a control character reached the terminal: {line:?}");
    assert!(line.len() <= max_line, "{} bytes: {line}", line.len());
    line.to_owned()
}

/// A sparse file: `head`, then zeros up to `len` bytes.
fn sparse(path: &Path, head: &[u8], len: u64) {
    let mut file = File::create(path).unwrap();
    file.write_all(head).unwrap();
    file.set_len(len).unwrap();
}

/// gzip members, `first` then `times × chunk` (as `cat a.gz b.gz` makes): a file of
/// kilobytes that unpacks to `times × chunk`, written without compressing all of that.
fn gzip_repeated(path: &Path, first: &[u8], chunk: &[u8], times: usize) {
    let member = |bytes: &[u8]| {
        let mut gz = GzEncoder::new(Vec::new(), Compression::best());
        gz.write_all(bytes).unwrap();
        gz.finish().unwrap()
    };
    let (head, body) = (member(first), member(chunk));
    let mut file = BufWriter::new(File::create(path).unwrap());
    file.write_all(&head).unwrap();
    for _ in 0..times {
        file.write_all(&body).unwrap();
    }
    file.flush().unwrap();
}

const GIB: u64 = 1 << 30;
const HEADER_4000: &[u8] = b"ncols 4000\nnrows 4000\nxllcorner 0\nyllcorner 0\ncellsize 1\n";

#[test]
fn a_sparse_gigabyte_asc_is_refused_at_its_first_zero() {
    let dir = Scratch::new("sparse-asc");
    let zeros = dir.path("zeros.asc");
    sparse(&zeros, b"", GIB);
    let at_once = format!("firetrack: {}:1: byte \\x00 at column 1: a binary file, not text", p(&zeros));
    assert_eq!(refused(&["fire", "info", p(&zeros)]), at_once);
    let out = dir.path("eval");
    assert_eq!(refused(&["predict-eval", "--fire", p(&zeros), "--out", p(&out)]), at_once);
    assert!(!out.exists(), "predict-eval made --out for a file it refused");
    let fronts = dir.path("fronts.csv");
    assert_eq!(refused(&["fire", "fronts", p(&zeros), "--out", p(&fronts)]), at_once);

    // A header claiming 16 million cells, then nothing: refused at the first row, having
    // allocated none of them.
    let headed = dir.path("headed.asc");
    sparse(&headed, HEADER_4000, GIB);
    let line = refused(&["fire", "info", p(&headed)]);
    assert_eq!(line, format!("firetrack: {}:6: byte \\x00 at column 1: a binary file, not text", p(&headed)));
    assert_eq!(dir.names(), ["headed.asc", "zeros.asc"], "nothing written");
}

#[test]
fn a_gzip_stream_of_a_gigabyte_of_zeros_is_refused_at_its_first_byte() {
    let dir = Scratch::new("gzip-zeros");
    let bomb = dir.path("zeros.csv.gz");
    gzip_repeated(&bomb, &[], &vec![0u8; 1 << 20], 1024);
    assert!(
        fs::metadata(&bomb).unwrap().len() < 2 << 20,
        "a gzip bomb: a megabyte that unpacks to a gigabyte"
    );
    let at_once = format!("firetrack: {}:1: byte \\x00 at column 1: a binary file, not text", p(&bomb));
    assert_eq!(refused(&["fire", "info", p(&bomb)]), at_once);
    let out = dir.path("eval");
    assert_eq!(refused(&["predict-eval", "--fronts", p(&bomb), "--out", p(&out)]), at_once);
    assert!(!out.exists());
}

#[test]
fn other_large_files_are_refused_before_they_are_read() {
    let dir = Scratch::new("large");
    // A line without end, and a value without end.
    let long = dir.path("long.csv");
    fs::write(&long, [b"t_s,ring,x_m,y_m\n0,0,".as_slice(), &[b'7'; 200_000]].concat()).unwrap();
    let line = refused(&["fire", "info", p(&long)]);
    assert!(
        line.ends_with("long.csv:2: line longer than 64 KiB (not a text file of this format?)"),
        "{line}"
    );
    let value = dir.path("value.asc");
    let header = b"ncols 1\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n5\n".as_slice();
    fs::write(&value, [header, &[b'7'; 200_000]].concat()).unwrap();
    let line = refused(&["fire", "info", p(&value)]);
    assert!(
        line.contains("value.asc:7: cell (col 0, row 0 from the south): a value longer than 256 bytes"),
        "{line}"
    );
    // GeoJSON past its limit is refused from its size; one within it that is not JSON at
    // its first byte.
    let geojson = dir.path("zeros.geojson");
    sparse(&geojson, b"", GIB);
    let line = refused(&["fire", "info", p(&geojson)]);
    assert!(line.ends_with("zeros.geojson: larger than 48 MiB, the most this reader takes"), "{line}");
    sparse(&geojson, b"", 1 << 20);
    let line = refused(&["fire", "info", p(&geojson)]);
    assert!(line.ends_with("zeros.geojson: line 1, column 1: expected value at line 1 column 1"), "{line}");
    // A file of unknown kind is told from its first bytes.
    let unknown = dir.path("zeros.bin");
    sparse(&unknown, b"", GIB);
    let line = refused(&["fire", "info", p(&unknown)]);
    assert!(
        line.ends_with(
            "zeros.bin: not a fire file this tool knows (expected .asc, .csv, .csv.gz or .geojson)"
        ),
        "{line}"
    );
    // A configuration or scenario file of a gigabyte is not settings.
    let config = dir.path("big.toml");
    sparse(&config, b"", GIB);
    let line = refused(&["config", "check", p(&config)]);
    assert!(line.ends_with("big.toml: larger than 1 MiB, the most this reader takes"), "{line}");
    let line = refused(&["simulate", "--config", p(&config), "--out", p(&dir.path("run"))]);
    assert!(line.ends_with("big.toml: larger than 1 MiB, the most this reader takes"), "{line}");
}

/// What an error quotes of a file is short and escaped, and so is a file name.
#[test]
fn errors_quote_little_and_escape_control_characters() {
    let dir = Scratch::new("quote");
    // A C1 control (CSI, U+009B, which some terminals obey), then a long run of text.
    let csv = dir.path("csi.csv");
    fs::write(&csv, format!("t_s,ring,x_m,y_m\n0,0,\u{9b}31m{},0\n", "x".repeat(5000))).unwrap();
    let line = refused(&["fire", "info", p(&csv)]);
    // 64 bytes of the field: the two of U+009B, `31m`, and 59 more.
    let quoted = format!("`\\u{{9b}}31m{}…`", "x".repeat(59));
    assert!(line.ends_with(&format!("csi.csv:2: column `x_m`: {quoted} is not a number")), "{line}");
    // ESC in a GeoJSON string, decoded by the parser and quoted in its message.
    let geojson = dir.path("esc.geojson");
    fs::write(&geojson, r#"{"type":"Feature","properties":{"t_s":"\u001b]0;owned\u0007"},"geometry":null}"#)
        .unwrap();
    let line = refused(&["fire", "info", p(&geojson)]);
    assert!(
        line.ends_with(
            "esc.geojson: feature 0: time `\\x1b]0;owned\\x07` is neither seconds nor an ISO-8601 date-time"
        ),
        "{line}"
    );
    // A file name with ESC in it.
    let named = dir.path("red\x1b[31m.asc");
    fs::write(&named, "ncols 1\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1x\n").unwrap();
    let line = refused(&["fire", "info", p(&named)]);
    assert!(
        line.contains("red\\x1b[31m.asc:6: cell (col 0, row 0 from the south): `1x` is not a number"),
        "{line}"
    );
    // A TOML error is one line, its source line an excerpt (TOML's list of the section's
    // fields makes it long, but not from the file).
    let toml = dir.path("typo.toml");
    fs::write(&toml, format!("[cost]\nalpah = \"{}\"\n", "y".repeat(3000))).unwrap();
    let line = refused_within(&["config", "check", p(&toml)], 800);
    assert!(line.contains("typo.toml:2:1: unknown field `alpah`, expected one of `alpha`"), "{line}");
    let source = format!("(in `alpah = \"{}…`)", "y".repeat(64 - 9));
    assert!(line.ends_with(&source), "{line}");
}

#[test]
fn recover_refuses_a_file_that_is_not_mcap() {
    let dir = Scratch::new("recover");
    let out = dir.path("whole.mcap");
    let csv = dir.path("fronts.csv");
    fs::write(&csv, "t_s,ring,x_m,y_m\n").unwrap();
    let line = refused(&["recover", p(&csv), "--out", p(&out)]);
    assert_eq!(
        line,
        format!("firetrack: {}: not an MCAP file: it does not start with MCAP's magic bytes", p(&csv))
    );
    let zeros = dir.path("zeros.mcap");
    sparse(&zeros, b"", GIB);
    let line = refused(&["recover", p(&zeros), "--out", p(&out)]);
    assert!(
        line.ends_with("zeros.mcap: not an MCAP file: it does not start with MCAP's magic bytes"),
        "{line}"
    );
    // The magic bytes and then junk.
    let junk = dir.path("junk.mcap");
    fs::write(&junk, [b"\x89MCAP0\r\n".as_slice(), &[0xff; 64]].concat()).unwrap();
    let line = refused(&["recover", p(&junk), "--out", p(&out)]);
    assert!(line.contains("junk.mcap: not an MCAP file: its first record does not read"), "{line}");
    assert_eq!(dir.names(), ["fronts.csv", "junk.mcap", "zeros.mcap"], "no output, no temporary");
}

#[test]
fn predict_eval_refuses_a_fire_it_cannot_score_in_bounded_time() {
    let dir = Scratch::new("endless");
    // One cell burning at 1e12 s: 10^12 ticks.
    let far = dir.path("far.asc");
    fs::write(
        &far,
        "ncols 3\nnrows 3\nxllcorner 1000\nyllcorner 1000\ncellsize 30\n0 10 20\n30 40 50\n60 70 1e12\n",
    )
    .unwrap();
    let out = dir.path("new/eval");
    let line = refused(&["predict-eval", "--fire", p(&far), "--out", p(&out)]);
    assert!(
        line.ends_with("far.asc: a replay from 0 s to 1000000000000 s is more than 10 million ticks of 1 s (give an earlier --end-s)"),
        "{line}"
    );
    assert!(!dir.path("new").exists(), "--out made for a replay that never ran");
    // A fronts file whose frames lie beyond the predictor's clock, and one printed short.
    let late = dir.path("late.csv");
    fs::write(&late, "t_s,ring,x_m,y_m\n1e300,0,1000,1000\n1e300,0,1100,1000\n1e300,0,1000,1100\n").unwrap();
    let line = refused(&["predict-eval", "--fronts", p(&late), "--out", p(&out)]);
    assert!(line.contains("to 1e300 s is more than 10 million ticks"), "{line}");
    assert!(!dir.path("new").exists());
    // simulate keeps the same rule.
    let line = refused(&["simulate", "--fire", p(&far), "--out", p(&out)]);
    assert!(line.contains("is more than 10 million ticks of 1 s"), "{line}");
    assert!(!dir.path("new").exists());
}

/// The largest child any test of this file ran (every one of them a rejection above or
/// here) stayed far below 100 MB: the gigabyte files cost one buffer, not what they hold.
#[test]
fn rejecting_a_gigabyte_holds_a_few_megabytes() {
    let dir = Scratch::new("memory");
    let headed = dir.path("headed.asc");
    sparse(&headed, HEADER_4000, GIB);
    refused(&["fire", "info", p(&headed)]);
    let bomb = dir.path("zeros.csv.gz");
    gzip_repeated(&bomb, &[], &vec![0u8; 1 << 20], 1024);
    refused(&["fire", "info", p(&bomb)]);
    let usage = nix::sys::resource::getrusage(nix::sys::resource::UsageWho::RUSAGE_CHILDREN).unwrap();
    // Linux reports kilobytes.
    let peak_mb = usage.max_rss() as f64 / 1024.0;
    assert!(peak_mb < 100.0, "a child held {peak_mb:.1} MB");
}
