use super::*;

fn square(x0: f64, y0: f64, side: f64) -> Ring {
    Ring::new(vec![(x0, y0), (x0 + side, y0), (x0 + side, y0 + side), (x0, y0 + side)])
}

fn read_str(text: &str) -> Result<Vec<Front>, ReadError> {
    read(text.as_bytes(), "fronts.csv")
}

/// Asserts that the error names the file, the given line and a reason containing `reason`.
fn assert_error(text: &str, line: usize, reason: &str) {
    let e = read_str(text).expect_err("bad input must be rejected");
    assert_eq!(e.line, line, "{e}");
    let shown = e.to_string();
    assert!(shown.starts_with(&format!("fronts.csv:{line}: ")), "{shown}");
    assert!(shown.contains(reason), "`{shown}` should mention `{reason}`");
}

#[test]
fn a_clockwise_ring_reads_as_the_counter_clockwise_one_and_a_crossing_ring_is_refused() {
    let ccw = read_str("t_s,ring,x_m,y_m\n0,0,0,0\n0,0,10,0\n0,0,10,10\n0,0,0,10\n").unwrap();
    let cw = read_str("t_s,ring,x_m,y_m\n0,0,0,0\n0,0,0,10\n0,0,10,10\n0,0,10,0\n").unwrap();
    assert!(ccw[0].rings[0].is_ccw() && cw[0].rings[0].is_ccw());
    assert_eq!(cw, ccw, "the same ring, from the same start");
    // A bow tie: its edges (0,0)–(10,10) and (10,0)–(0,10) cross; named at its last line.
    assert_error(
        "t_s,ring,x_m,y_m\n0,0,0,0\n0,0,10,10\n0,0,10,0\n0,0,0,10\n",
        5,
        "ring 0 of frame t_s 0 crosses",
    );
}

#[test]
fn reads_frames_and_rings() {
    let text = "t_s,ring,x_m,y_m\n0,0,0,0\n0,0,1,0\n0,0,0,1\n10,0,0,0\n10,0,2,0\n10,0,0,2\n\
                10,1,5,5\n10,1,6,5\n10,1,5,6\n10,1,5,5\n";
    let fronts = read_str(text).expect("valid");
    assert_eq!(fronts.len(), 2);
    assert_eq!(fronts[0].t_s, 0.0);
    assert_eq!(fronts[0].rings.len(), 1);
    assert_eq!(fronts[1].rings.len(), 2);
    // The repeated closing point is dropped.
    assert_eq!(fronts[1].rings[1].len(), 3);
    assert_eq!(fronts[1].area_m2(), 2.0 + 0.5);
}

#[test]
fn fast_decimal_agrees_with_std_parse() {
    let fixed = ["0", "-0", "1215.0", "-1185.5", "+7", ".5", "5.", "123456789012345", "0.00000000000001"];
    for s in fixed {
        let std: f64 = s.parse().expect("valid");
        assert_eq!(fast_decimal(s.as_bytes()).map(f64::to_bits), Some(std.to_bits()), "{s}");
    }
    for s in ["", ".", "-", "1e3", "1.2.3", "1234567890123456", "nan", "1,5"] {
        assert_eq!(fast_decimal(s.as_bytes()), None, "{s}");
    }
    // Seeded sweep over the forms the writer produces.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    for _ in 0..100_000 {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let v = (state % 2_000_000_000) as f64 / 10f64.powi((state >> 40) as i32 % 8) - 1e5;
        for s in [format!("{v:.1}"), format!("{v:.3}"), format!("{v}")] {
            let std: f64 = s.parse().expect("valid");
            if let Some(fast) = fast_decimal(s.as_bytes()) {
                assert_eq!(fast.to_bits(), std.to_bits(), "{s}");
            }
        }
    }
}

#[test]
fn crlf_and_spaces_accepted() {
    let fronts = read_str("t_s, ring, x_m, y_m\r\n5 , 0 ,0,0\r\n5,0,1,0\r\n5,0,0,1\r\n").expect("valid");
    assert_eq!(fronts[0].t_s, 5.0);
    assert_eq!(fronts[0].rings[0].len(), 3);
}

#[test]
fn empty_file() {
    assert_error("", 1, "empty file");
}

#[test]
fn wrong_header() {
    assert_error("t,ring,x,y\n0,0,0,0\n", 1, "bad header `t,ring,x,y`");
    assert_error("0,0,0,0\n", 1, "bad header");
}

#[test]
fn non_numeric() {
    assert_error("t_s,ring,x_m,y_m\n0,0,0,0\n0,0,abc,0\n", 3, "column `x_m`: `abc` is not a number");
    assert_error("t_s,ring,x_m,y_m\n0,0.5,0,0\n", 2, "column `ring`");
    assert_error("t_s,ring,x_m,y_m\n0,0,0\n", 2, "found 3");
}

#[test]
fn non_finite() {
    assert_error("t_s,ring,x_m,y_m\n0,0,0,0\n0,0,1,NaN\n", 3, "column `y_m`: value is not finite");
    assert_error("t_s,ring,x_m,y_m\ninf,0,0,0\n", 2, "column `t_s`: value is not finite");
}

/// Found by fuzzing (`fronts_csv`): `1e39` is a finite `f64` and an infinite `f32`.
#[test]
fn coordinate_beyond_the_flight_computers_range() {
    let text = "t_s,ring,x_m,y_m\n0,0,0,0\n0,0,1e39,0\n";
    assert_error(text, 3, "column `x_m`: 1000000000000000000000000000000000000000 m is beyond");
    assert_error(text, 3, "beyond ±10000000 m, the flight computer's range");
    assert_error("t_s,ring,x_m,y_m\n0,0,0,-10000000.5\n", 2, "column `y_m`");
    // The range's edge is inside it.
    read_str("t_s,ring,x_m,y_m\n0,0,-10000000,0\n0,0,0,0\n0,0,0,10000000\n").expect("valid");
}

/// Found by fuzzing (`fronts_csv`): a ring of (5,5), (6,5), (5,5), (5,5) was read as three
/// points, written, and then refused on reading back (two distinct points).
#[test]
fn repeated_points_are_one_point() {
    let text = "t_s,ring,x_m,y_m\n0,0,5,5\n0,0,6,5\n0,0,5,5\n0,0,5,5\n";
    assert_error(text, 5, "ring 0 of frame t_s 0 has 2 point(s)");
    let fronts = read_str("t_s,ring,x_m,y_m\n0,0,0,0\n0,0,1,0\n0,0,1,0\n0,0,0,1\n0,0,0,0\n").expect("valid");
    assert_eq!(fronts[0].rings[0].points_m, vec![(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)]);
}

#[test]
fn field_count_too_many() {
    assert_error("t_s,ring,x_m,y_m\n0,0,0,0,5\n", 2, "expected 4 fields (t_s,ring,x_m,y_m), found 5");
}

#[test]
fn corrupt_gzip_stream_is_an_io_error_naming_the_file() {
    let dir = std::env::temp_dir().join(format!("firetrack-fronts-gz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("broken.csv.gz");
    std::fs::write(&path, [0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 3, 0xff, 0xff, 0xff]).expect("writes");
    let e = read_path(&path).expect_err("corrupt gzip");
    assert!(matches!(e.kind, ReadErrorKind::Io(..)), "{e:?}");
    assert!(e.to_string().starts_with(&format!("{}:", path.display())), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn binary_and_overlong_lines_are_refused_where_they_are() {
    assert_error("\0\0\0", 1, "byte \\x00 at column 1: a binary file, not text");
    assert_error("t_s,ring,x_m,y_m\n0,0,\x1b[31m0,0\n", 2, "byte \\x1b at column 5");
    let long = format!("t_s,ring,x_m,y_m\n0,0,{},0\n", "1".repeat(input::MAX_LINE_BYTES));
    assert_error(&long, 2, "line longer than 64 KiB");
    // Text quoted from the file is short and escaped.
    let e = read(b"t_s,ring,x_m,y_m\n0,0,\xff\xfe,0\n".as_slice(), "fronts.csv").expect_err("not UTF-8");
    assert_eq!(e.to_string(), "fronts.csv:2: column `x_m`: `\\xff\\xfe` is not a number");
    let header = format!("t_s,ring,{}\n", "x".repeat(5000));
    let e = read_str(&header).expect_err("bad header");
    assert!(e.to_string().len() < 200, "{e}");
}

/// Past its budget a read keeps checking but holds nothing: a good file comes back as
/// spent (to be read again), a bad one with the error it has when held.
#[test]
fn a_file_past_the_budget_is_checked_not_held() {
    let limit = Limit { bytes: MAX_CSV_BYTES, unpacked: false };
    let tiny = input::HoldUpTo(40);
    let good = "t_s,ring,x_m,y_m\n0,0,0,0\n0,0,1,0\n0,0,1,0\n0,0,0,1\n0,0,0,0\n5,0,0,0\n5,0,2,0\n5,0,0,2\n";
    assert_eq!(read_held(good.as_bytes(), "fronts.csv", limit, tiny), Ok(Err(input::Spent)));
    let bad = [
        "t_s,ring,x_m,y_m\n0,0,0,0\n0,0,2,0\n0,0,2,2\n0,0,0,2\n0,0,0,0\n0,1,0,0\n",
        "t_s,ring,x_m,y_m\n0,0,5,5\n0,0,6,5\n0,0,5,5\n0,0,5,5\n",
        "t_s,ring,x_m,y_m\n0,0,0,0\n0,0,2,0\n0,0,2,2\n0,0,0,2\n0,0,0,0\n0,0,0,0\n0,2,1,1\n",
        "t_s,ring,x_m,y_m\n9,0,0,0\n9,0,2,0\n9,0,2,2\n9,0,0,2\n1,0,0,0\n",
        "t_s,ring,x_m,y_m\n0,0,0,0\n0,0,2,0\n0,0,2,2\n0,0,0,2\n0,0,-1,1\n1,0,0,0\n1,0,0,0\n",
    ];
    for text in bad {
        let held = read_held(text.as_bytes(), "fronts.csv", limit, tiny).expect_err(text);
        assert_eq!(Err(held), read_str(text), "{text}");
    }
    // A ring that crosses itself is found only when its points are held: past the budget
    // it is a good file's first pass, and the second pass, which holds it, refuses it.
    let crossing = "t_s,ring,x_m,y_m\n0,0,0,0\n0,0,2,0\n0,0,2,2\n0,0,0,0\n0,0,2,0\n";
    assert_eq!(read_held(crossing.as_bytes(), "fronts.csv", limit, tiny), Ok(Err(input::Spent)));
    let held = read_str(crossing).expect_err("crosses itself");
    assert!(matches!(held.kind, ReadErrorKind::RingNotSimple { ring: 0, .. }), "{held}");
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("firetrack-fronts-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// gzip members of `chunk`, one after another (as `cat a.gz b.gz` makes): a file of a few
/// kilobytes that unpacks to `times × chunk`, written without compressing it all.
fn gzip_repeated(path: &Path, first: &[u8], chunk: &[u8], times: usize) {
    let member = |bytes: &[u8]| {
        let mut gz = GzEncoder::new(Vec::new(), flate2::Compression::fast());
        gz.write_all(bytes).expect("in memory");
        gz.finish().expect("in memory")
    };
    let (head, body) = (member(first), member(chunk));
    let mut file = BufWriter::new(File::create(path).expect("creates"));
    file.write_all(&head).expect("writes");
    for _ in 0..times {
        file.write_all(&body).expect("writes");
    }
    file.flush().expect("writes");
}

#[test]
fn a_gzip_bomb_is_refused_without_unpacking_it() {
    let dir = temp_dir("bomb");
    // A gigabyte of zeros: refused at its first byte.
    let zeros = dir.join("zeros.csv.gz");
    gzip_repeated(&zeros, &[], &vec![0u8; 1 << 20], 1024);
    let e = read_path(&zeros).expect_err("binary");
    assert_eq!(
        e.to_string(),
        format!("{}:1: byte \\x00 at column 1: a binary file, not text", zeros.display())
    );
    // Good rows past the limit (1 MiB here, to keep the test short): refused where they
    // pass it, plain or gzipped.
    let rows = "0,0,0,0\n0,0,1,0\n0,0,0,1\n".repeat(10_000);
    let bomb = dir.join("rows.csv.gz");
    gzip_repeated(&bomb, b"t_s,ring,x_m,y_m\n", rows.as_bytes(), 10);
    let e = read_path_within(&bomb, 1 << 20, 1 << 16).expect_err("too large");
    assert!(matches!(e.kind, ReadErrorKind::Refused(input::Refusal::TooLarge { unpacked: true, .. })), "{e}");
    assert!(
        e.to_string().ends_with("gzip stream unpacks to more than 1 MiB, the most this reader takes"),
        "{e}"
    );
    // The header's 17 bytes, then rows of 8: the row that passes 1 MiB.
    assert_eq!(e.line, 2 + ((1 << 20) - 17) / 8, "{e}");
    let plain = dir.join("rows.csv");
    std::fs::write(&plain, format!("{HEADER}\n{}", rows.repeat(10))).expect("writes");
    let e = read_path_within(&plain, 1 << 20, 1 << 16).expect_err("too large");
    assert!(e.to_string().ends_with(": larger than 1 MiB, the most this reader takes"), "{e}");
    // Under the limit, a ring past the budget reads through a second pass.
    let circle: Vec<(f64, f64)> = (0..100_000)
        .map(|i| {
            let a = f64::from(i) * std::f64::consts::TAU / 100_000.0;
            ((1e4 * a.cos()).round(), (1e4 * a.sin()).round())
        })
        .collect();
    let mut ring = circle.clone();
    ring.dedup();
    let text: String = ring.iter().map(|(x, y)| format!("0,0,{x},{y}\n")).collect();
    let big = dir.join("ring.csv.gz");
    gzip_repeated(&big, format!("{HEADER}\n").as_bytes(), text.as_bytes(), 1);
    let fronts = read_path_within(&big, 8 << 20, 1 << 16).expect("reads");
    assert_eq!(fronts.len(), 1);
    assert_eq!(fronts[0].rings[0].points_m, ring);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn time_going_backwards() {
    let text = "t_s,ring,x_m,y_m\n10,0,0,0\n10,0,1,0\n10,0,0,1\n5,0,0,0\n";
    assert_error(text, 5, "time goes backwards: t_s 5 after a frame at 10");
}

#[test]
fn ring_too_short() {
    // Ring 0 ends on line 3 when ring 1 starts.
    let text = "t_s,ring,x_m,y_m\n0,0,0,0\n0,0,1,0\n0,1,0,0\n0,1,1,0\n0,1,0,1\n";
    assert_error(text, 3, "ring 0 of frame t_s 0 has 2 point(s)");
    // At the end of the file.
    assert_error("t_s,ring,x_m,y_m\n0,0,0,0\n0,0,1,0\n", 3, "has 2 point(s)");
    // At a frame change.
    assert_error("t_s,ring,x_m,y_m\n0,0,0,0\n1,0,1,0\n", 2, "has 1 point(s)");
}

#[test]
fn ring_ids_not_contiguous() {
    let text = "t_s,ring,x_m,y_m\n0,0,0,0\n0,0,1,0\n0,0,0,1\n0,2,0,0\n";
    assert_error(text, 5, "found ring 2, expected 1");
    assert_error("t_s,ring,x_m,y_m\n0,1,0,0\n", 2, "found ring 1, expected 0");
}

#[test]
fn write_read_round_trip_full_and_decimetre() {
    let fronts = vec![
        Front { t_s: 0.0, rings: vec![square(0.123456789, 1.0, 3.0)] },
        Front { t_s: 10.5, rings: vec![square(100.0, 100.0, 50.0), square(1.0 / 3.0, 2.0, 7.0)] },
    ];
    let mut full = Vec::new();
    write(&mut full, &fronts, Precision::Full).expect("writes");
    assert_eq!(read(full.as_slice(), "mem").expect("reads"), fronts);

    let mut dm = Vec::new();
    write(&mut dm, &fronts, Precision::Decimetre).expect("writes");
    let back = read(dm.as_slice(), "mem").expect("reads");
    for (a, b) in fronts.iter().zip(&back) {
        assert_eq!(a.t_s, b.t_s);
        for (ra, rb) in a.rings.iter().zip(&b.rings) {
            for (pa, pb) in ra.points_m.iter().zip(&rb.points_m) {
                assert!((pa.0 - pb.0).abs() <= 0.05 + 1e-9 && (pa.1 - pb.1).abs() <= 0.05 + 1e-9);
            }
        }
    }
}

#[test]
fn writer_rejects_what_the_reader_would() {
    let short = vec![Front { t_s: 0.0, rings: vec![Ring::new(vec![(0.0, 0.0), (1.0, 0.0)])] }];
    assert!(matches!(write(Vec::new(), &short, Precision::Full), Err(WriteError::RingTooShort { .. })));
    let back =
        vec![Front { t_s: 5.0, rings: vec![square(0.0, 0.0, 1.0)] }, Front { t_s: 1.0, rings: vec![] }];
    assert!(matches!(write(Vec::new(), &back, Precision::Full), Err(WriteError::TimeBackwards { frame: 1 })));
}

#[test]
fn gzip_file_round_trip() {
    let dir = std::env::temp_dir().join(format!("firetrack-fronts-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("fronts.csv.gz");
    let fronts = vec![Front { t_s: 3.0, rings: vec![square(10.0, 20.0, 30.0)] }];
    write_path(&path, &fronts, Precision::Full).expect("writes");
    let bytes = std::fs::read(&path).expect("exists");
    assert_eq!(&bytes[..2], &[0x1f, 0x8b]);
    assert_eq!(read_path(&path).expect("reads"), fronts);
    let missing = read_path(&dir.join("missing.csv")).expect_err("no such file");
    assert!(missing.to_string().contains("missing.csv"));
    std::fs::remove_dir_all(&dir).ok();
}
