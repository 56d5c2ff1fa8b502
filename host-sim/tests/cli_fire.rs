//! `firetrack fire …` run as a user runs it: the built binary, real files in a scratch
//! directory, and every output read back with the library's own readers (or decoded, for the
//! PNG) rather than compared with a previous run.

mod common;

use common::{Scratch, firetrack, p};
use std::collections::HashSet;
use std::fs;
use std::io::BufReader;
use std::path::Path;

use firetrack_sim::fire::{asc, fronts, geojson};
use firetrack_sim::plot::{BACKGROUND, PALETTE};

/// Runs and expects success; returns stdout.
fn ok<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> String {
    let out = firetrack(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "firetrack failed: {stderr}");
    String::from_utf8(out.stdout).unwrap()
}

/// Runs and expects a clean failure: a non-zero exit, no panic, and a message on stderr.
fn fails<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> String {
    let out = firetrack(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "expected a failure, got success; stderr: {stderr}");
    assert_ne!(out.status.code(), Some(101), "panicked: {stderr}");
    assert!(!stderr.contains("panicked"), "panicked: {stderr}");
    assert!(!stderr.trim().is_empty(), "no message");
    stderr
}

/// The burned area (km²) of the `fire info` table row at `t_s`.
fn info_area_km2(info: &str, t_s: &str) -> f64 {
    let row = info
        .lines()
        .find(|l| l.split_whitespace().next() == Some(t_s))
        .unwrap_or_else(|| panic!("no row {t_s} in:\n{info}"));
    row.split_whitespace().nth(1).unwrap().parse().unwrap()
}

/// Width, height and RGB pixels of a PNG.
fn decode_png(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let decoder = png::Decoder::new(BufReader::new(fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    let pixels = buf[..info.buffer_size()].chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    (info.width, info.height, pixels)
}

/// Text of every `<text>` element of an SVG, whitespace trimmed.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| Some(t.split_once('>')?.1.split_once("</text>")?.0.trim().to_owned()))
        .collect()
}

#[test]
fn three_zones_generate_fronts_info_plot() {
    let dir = Scratch::new("e2e");
    let raster_path = dir.path("three-zones.asc");

    // generate: the raster parses and burns what the scenario says.
    let said = ok(&["fire", "generate", "--scenario", "three-zones", "--out", p(&raster_path)]);
    assert!(said.contains("wrote") && said.contains("three-zones"), "{said}");
    let raster = asc::read_path(&raster_path).unwrap();
    assert_eq!((raster.cols, raster.rows, raster.cell_m), (200, 200, 30.0));
    let km2 = raster.burned_area_m2(6000.0) / 1e6;
    assert!((km2 / 1.2 - 1.0).abs() <= 0.10, "burned at 6000 s: {km2} km², expected 1.2 ± 10 %");

    // fronts: over the whole fire, and a part at the default dt of 10 s with GeoJSON.
    let csv = dir.path("fronts.csv");
    ok(&["fire", "fronts", p(&raster_path), "--dt", "100", "--out", p(&csv)]);
    let all = fronts::read_path(&csv).unwrap();
    assert_eq!(all.len(), 181, "0, 100, …, 18000 s");
    for (k, front) in all.iter().enumerate() {
        assert_eq!(front.t_s, 100.0 * k as f64);
        assert!(!front.rings.is_empty());
    }
    let part_csv = dir.path("part.csv.gz");
    let part_json = dir.path("part.geojson");
    let said = ok(&[
        "fire",
        "fronts",
        p(&raster_path),
        "--start",
        "5000",
        "--end",
        "6000",
        "--out",
        p(&part_csv),
        "--geojson",
        p(&part_json),
    ]);
    assert!(said.contains("101 frames"), "{said}");
    let part = fronts::read_path(&part_csv).unwrap();
    let times: Vec<f64> = part.iter().map(|f| f.t_s).collect();
    assert_eq!(times, (0..=100).map(|k| 5000.0 + 10.0 * f64::from(k)).collect::<Vec<_>>());
    let from_json = geojson::read_path(&part_json, &geojson::ReadOptions::default()).unwrap();
    assert_eq!(from_json.len(), part.len());
    let (a, b) = (&from_json[100], &part[100]);
    assert_eq!((a.t_s, a.rings.len()), (6000.0, 3));
    assert!((a.area_m2() / b.area_m2() - 1.0).abs() < 1e-3);

    // GeoJSON in WGS84, read back through the same origin.
    let wgs84 = dir.path("wgs84.geojson");
    let origin = ["--geo-origin", "40.0,-105.3"];
    let fronts_6000 = ["fire", "fronts", p(&raster_path), "--start", "6000", "--end", "6000"];
    ok(&[&fronts_6000[..], &["--geojson", p(&wgs84)], &origin[..]].concat());
    let text = fs::read_to_string(&wgs84).unwrap();
    assert!(text.contains("[-105.2") && text.contains(",40.0"), "lon, lat near the origin");
    let info = ok(&[&["fire", "info", p(&wgs84)][..], &origin[..]].concat());
    let km2 = info_area_km2(&info, "6000");
    assert!((km2 - part[100].area_m2() / 1e6).abs() < 0.002, "{km2} km² through WGS84\n{info}");

    // info: the raster's and the CSV's tables agree with the scenario at 6000 s.
    let info = ok(&["fire", "info", p(&raster_path)]);
    assert!(info.contains("200 × 200 cells of 30 m"), "{info}");
    assert!(info.contains("horizon"), "{info}");
    let km2 = info_area_km2(&info, "6000");
    assert!((km2 / 1.2 - 1.0).abs() <= 0.10, "info at 6000 s: {km2}\n{info}");
    let info = ok(&["fire", "info", p(&csv)]);
    assert!(info.contains("181 (") && info.contains("every 100 s"), "{info}");
    let km2 = info_area_km2(&info, "6000");
    assert!((km2 / 1.2 - 1.0).abs() <= 0.10, "info at 6000 s: {km2}\n{info}");
    let info = ok(&["fire", "info", p(&part_json)]);
    assert!(info.contains("fronts GeoJSON") && info.contains("5000 … 6000 s every 10 s"), "{info}");

    // plot, PNG from the raster: the size asked for, and each front in its own colour.
    let png_path = dir.path("fire.png");
    let said = ok(&[
        "fire",
        "plot",
        p(&raster_path),
        "--times",
        "2000,6000,12000,18000",
        "--size",
        "900x700",
        "--out",
        p(&png_path),
    ]);
    assert!(said.contains("2000, 6000, 12000, 18000 s"), "{said}");
    let (w, h, pixels) = decode_png(&png_path);
    assert_eq!((w, h), (900, 700));
    let background = pixels.iter().filter(|&&c| c == [BACKGROUND.0, BACKGROUND.1, BACKGROUND.2]).count();
    assert!(background > pixels.len() / 3, "mostly background");
    for (i, &(r, g, b)) in PALETTE.iter().take(4).enumerate() {
        let n = pixels.iter().filter(|&&c| c == [r, g, b]).count();
        assert!(n > 200, "front {i} colour {:?}: {n} pixels", (r, g, b));
    }
    // Later fronts are longer: the 18000 s front has more pixels than the 2000 s one.
    let count = |(r, g, b): (u8, u8, u8)| pixels.iter().filter(|&&c| c == [r, g, b]).count();
    assert!(count(PALETTE[3]) > 3 * count(PALETTE[0]));
    let distinct: HashSet<[u8; 3]> = pixels.iter().copied().collect();
    assert!(distinct.len() > 20, "anti-aliased text and fills: {} colours", distinct.len());

    // plot, SVG from the CSV: the legend names the frame times.
    let svg_path = dir.path("fire.svg");
    ok(&["fire", "plot", p(&csv), "--times", "2000,6000,12000,18000", "--out", p(&svg_path)]);
    let svg = fs::read_to_string(&svg_path).unwrap();
    assert!(svg.starts_with("<svg"));
    let texts = svg_texts(&svg);
    for t in ["2000 s", "6000 s", "12000 s", "18000 s"] {
        assert!(texts.iter().any(|x| x.starts_with(t)), "no legend text {t} in {texts:?}");
    }
    assert!(texts.iter().any(|x| x == "x east (m)") && texts.iter().any(|x| x == "y north (m)"));
    assert!(texts.iter().any(|x| x.contains("fronts.csv")), "title: {texts:?}");

    assert_eq!(
        dir.names(),
        [
            "fire.png",
            "fire.svg",
            "fronts.csv",
            "part.csv.gz",
            "part.geojson",
            "three-zones.asc",
            "wgs84.geojson"
        ],
        "no temporary left behind"
    );
}

#[test]
fn overrides_change_the_fire() {
    let dir = Scratch::new("overrides");
    let out = dir.path("one.asc");
    let said = ok(&[
        "fire",
        "generate",
        "--scenario",
        "three-zones",
        "--out",
        p(&out),
        "--cols",
        "60",
        "--rows",
        "50",
        "--cell",
        "20",
        "--fuel",
        "GR2",
        "--ignition",
        "600,500",
        "--wind",
        "0:3:270,600:5:250",
        "--moisture",
        "1h=8,herb=70",
        "--horizon",
        "1200",
    ]);
    assert!(said.contains("60 × 50 cells of 20 m") && said.contains("fuel GR2"), "{said}");
    assert!(said.contains("1 ignition(s), 2 wind segment(s), horizon 1200 s"), "{said}");
    let r = asc::read_path(&out).unwrap();
    assert_eq!((r.cols, r.rows, r.cell_m), (60, 50, 20.0));
    assert_eq!(r.get(30, 25), Some(0.0), "ignition cell burns at 0 s");
    assert!(r.last_arrival_s().unwrap() <= 1200.0);
    // Wind from the west: the fire runs east.
    let east = (31..60).filter(|&c| r.get(c, 25).is_some()).count();
    let west = (0..30).filter(|&c| r.get(c, 25).is_some()).count();
    assert!(east > 2 * west, "east {east} cells, west {west}");
}

#[test]
fn scenarios_are_listed() {
    let list = ok(&["fire", "scenarios"]);
    assert_eq!(ok(&["fire", "generate", "--list"]), list);
    let names: Vec<&str> = list.lines().map(|l| l.split_whitespace().next().unwrap()).collect();
    assert_eq!(
        names,
        [
            "three-zones",
            "three-zones-3uav",
            "two-zones-slow",
            "two-zones-original",
            "two-zones-fast",
            "two-zones-fast-high"
        ]
    );
    assert!(list.lines().next().unwrap().contains("3 ignitions, fuel GS2"), "{list}");
}

#[test]
fn help_explains_the_flags() {
    let help = ok(&["fire", "generate", "--help"]);
    for needle in ["--wind <START:SPEED:FROM>", "m/s", "--ignition <X,Y[,T]>", "Examples:", "three-zones"] {
        assert!(help.contains(needle), "generate --help lacks {needle}:\n{help}");
    }
    let help = ok(&["fire", "plot", "--help"]);
    for needle in ["--times", "--out", ".png or .svg", "[default: 1000x800]", "Examples:"] {
        assert!(help.contains(needle), "plot --help lacks {needle}:\n{help}");
    }
    let help = ok(&["fire", "fronts", "--help"]);
    assert!(help.contains("[default: 10]") && help.contains("--geojson"), "{help}");
}

/// A 4 × 3 raster whose 9th line holds a value that is not a number.
const CORRUPT_ASC: &str = "ncols 4\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 30\nNODATA_value -9999\n\
                           -9999 10 20 -9999\n0 5 10 -9999\n-9999 12x 20 -9999\n";

#[test]
fn bad_inputs_fail_with_a_message_and_touch_nothing() {
    let dir = Scratch::new("bad");
    let existing = |name: &str| {
        let path = dir.path(name);
        fs::write(&path, "the user's file").unwrap();
        path
    };
    let untouched = |path: &Path| assert_eq!(fs::read_to_string(path).unwrap(), "the user's file");

    // Unknown scenario.
    let out = existing("out.asc");
    let err = fails(&["fire", "generate", "--scenario", "four-zones", "--out", p(&out)]);
    assert!(err.contains("four-zones") && err.contains("--scenario"), "{err}");
    assert!(err.contains("three-zones"), "lists the valid names: {err}");
    untouched(&out);

    // Malformed wind segments.
    let err = fails(&["fire", "generate", "--scenario", "three-zones", "--out", p(&out), "--wind", "0:6"]);
    assert!(err.contains("--wind") && err.contains("0:6") && err.contains("START:SPEED:FROM"), "{err}");
    let err = fails(&["fire", "generate", "--scenario", "three-zones", "--out", p(&out), "--wind", "0:6:x"]);
    assert!(err.contains("--wind") && err.contains("`x`"), "{err}");
    let err = fails(&[
        "fire",
        "generate",
        "--scenario",
        "three-zones",
        "--out",
        p(&out),
        "--wind",
        "0:6:90,0:5:90",
    ]);
    assert!(err.contains("--wind 0:5:90") && err.contains("time order"), "{err}");
    // An ignition off the grid fails after the flags parse: still nothing written.
    let err =
        fails(&["fire", "generate", "--scenario", "three-zones", "--out", p(&out), "--ignition", "9000,10"]);
    assert!(err.contains("--ignition 9000,10") && err.contains("outside the grid"), "{err}");
    untouched(&out);

    // Missing file.
    let missing = dir.path("missing.asc");
    let err = fails(&["fire", "info", p(&missing)]);
    assert!(err.contains(p(&missing)) && err.contains("read failed"), "{err}");
    let err = fails(&["fire", "plot", p(&dir.path("missing.csv")), "--out", p(&dir.path("x.png"))]);
    assert!(err.contains("missing.csv"), "{err}");

    // A corrupt raster: the message names the file and the line; outputs stay as they were.
    let corrupt = dir.path("corrupt.asc");
    fs::write(&corrupt, CORRUPT_ASC).unwrap();
    let where_ = format!("{}:9:", p(&corrupt));
    let err = fails(&["fire", "info", p(&corrupt)]);
    assert!(err.contains(&where_) && err.contains("`12x` is not a number"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    let csv = existing("fronts.csv");
    let err = fails(&["fire", "fronts", p(&corrupt), "--out", p(&csv)]);
    assert!(err.contains(&where_), "{err}");
    untouched(&csv);
    let png = existing("fire.png");
    let err = fails(&["fire", "plot", p(&corrupt), "--out", p(&png)]);
    assert!(err.contains(&where_), "{err}");
    untouched(&png);

    // A corrupt fronts CSV names its line too.
    let bad_csv = dir.path("bad.csv");
    fs::write(&bad_csv, "t_s,ring,x_m,y_m\n0,0,1,1\n0,0,2,1\n0,0,north,2\n").unwrap();
    let err = fails(&["fire", "info", p(&bad_csv)]);
    assert!(err.contains(&format!("{}:4:", p(&bad_csv))) && err.contains("north"), "{err}");

    // Bad flags for plot and fronts.
    let err = fails(&["fire", "plot", p(&corrupt), "--out", p(&dir.path("fire.jpg"))]);
    assert!(err.contains("--out") && err.contains(".png or .svg"), "{err}");
    let err = fails(&["fire", "plot", p(&corrupt), "--out", p(&png), "--size", "20x20"]);
    assert!(err.contains("--size"), "{err}");
    let err = fails(&["fire", "plot", p(&corrupt), "--out", p(&png), "--times", "10,-5"]);
    assert!(err.contains("--times") && err.contains("-5"), "{err}");
    let err = fails(&["fire", "fronts", p(&corrupt), "--out", p(&csv), "--dt", "0"]);
    assert!(err.contains("--dt"), "{err}");
    let err = fails(&["fire", "fronts", p(&corrupt), "--out", p(&dir.path("nodir/f.csv"))]);
    assert!(err.contains("--out") && err.contains("does not exist"), "{err}");
    untouched(&png);
    untouched(&csv);

    assert_eq!(
        dir.names(),
        ["bad.csv", "corrupt.asc", "fire.png", "fronts.csv", "out.asc"],
        "no temporary or partial output left behind"
    );
}
