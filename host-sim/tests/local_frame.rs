//! Fires where users' tools put them: a raster in projected (UTM-like) coordinates flies as it
//! does at the origin, in a local frame the outputs record; a fire larger than the largest
//! mission area is refused in one line.

mod common;

use std::fs;
use std::path::{Path, PathBuf};

use common::{Scratch, firetrack, p};

/// The reference ForeFire raster (200 × 200 cells of 30 m, corner at the origin).
fn reference() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/fires/ff_three_zones_fm1.asc")
}

/// The reference raster with its header's `key` lines replaced, written to `dir/name`.
fn edited(dir: &Scratch, name: &str, header: &[(&str, &str)]) -> PathBuf {
    let text = fs::read_to_string(reference()).unwrap();
    let out: Vec<String> = text
        .lines()
        .map(|line| {
            let key = line.split_whitespace().next().unwrap_or("");
            header
                .iter()
                .find(|(k, _)| *k == key)
                .map_or_else(|| line.to_owned(), |(k, v)| format!("{k} {v}"))
        })
        .collect();
    let path = dir.path(name);
    fs::write(&path, out.join("\n") + "\n").unwrap();
    path
}

fn simulate(fire: &Path, out: &Path) -> serde_json::Value {
    let run = firetrack(&[
        "simulate",
        "--fire",
        p(fire),
        "--uavs",
        "2",
        "--end-s",
        "1500",
        "--no-plots",
        "--quiet",
        "--out",
        p(out),
    ]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_raster_in_utm_coordinates_flies_as_it_does_at_the_origin() {
    let dir = Scratch::new("utm");
    let at_origin = simulate(&reference(), &dir.path("origin"));
    let corner = (512_340.5, 4_187_650.25);
    let moved = edited(&dir, "utm.asc", &[("xllcorner", "512340.5"), ("yllcorner", "4187650.25")]);
    let utm = simulate(&moved, &dir.path("utm"));

    assert_eq!(at_origin["scenario"]["frame"]["origin_m"], serde_json::json!([0.0, 0.0]));
    let frame = &utm["scenario"]["frame"];
    let origin = [frame["origin_m"][0].as_f64().unwrap(), frame["origin_m"][1].as_f64().unwrap()];
    // The mission area is the raster's: its corner is the origin.
    assert_eq!((origin[0], origin[1]), corner, "{frame}");
    assert_eq!((frame["width_m"].as_f64(), frame["height_m"].as_f64()), (Some(6000.0), Some(6000.0)));

    let figure = |s: &serde_json::Value, key: &str| s[key].as_f64().unwrap();
    let fresh = |s: &serde_json::Value| s["front_freshness"]["mean"].as_f64().unwrap();
    let belief = |s: &serde_json::Value| {
        let p = s["prediction"].as_array().unwrap();
        p.iter().map(|x| x["accuracy"].as_f64().unwrap()).sum::<f64>() / p.len() as f64
    };
    assert!(fresh(&at_origin) > 0.2, "the reference run saw little: {}", fresh(&at_origin));
    assert!((fresh(&utm) - fresh(&at_origin)).abs() <= 0.01, "{} vs {}", fresh(&utm), fresh(&at_origin));
    assert!((belief(&utm) - belief(&at_origin)).abs() <= 0.01, "{} vs {}", belief(&utm), belief(&at_origin));
    let sep = |s: &serde_json::Value| figure(s, "min_separation_m");
    assert!((sep(&utm) - sep(&at_origin)).abs() <= 5.0, "{} vs {}", sep(&utm), sep(&at_origin));
    assert_eq!(utm["no_fire_in_view_s"], at_origin["no_fire_in_view_s"]);

    // The MCAP records the frame, so its positions can be mapped back.
    let bytes = fs::read(dir.path("utm").join("run.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let index =
        summary.metadata_indexes.iter().find(|m| m.name == "firetrack.frame").expect("frame metadata");
    let record = mcap::read::metadata(&bytes, index).unwrap();
    let x: f64 = record.metadata["origin_x_m"].parse().unwrap();
    assert_eq!(x, origin[0]);
}

#[test]
fn a_fire_larger_than_the_largest_mission_area_is_refused_in_one_line() {
    let dir = Scratch::new("too-big");
    // 200 cells of 160 m: 32 km.
    let big = edited(&dir, "big.asc", &[("cellsize", "160")]);
    let run = firetrack(&["simulate", "--fire", p(&big), "--end-s", "400", "--no-plots", "--quiet"]);
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    let line = err.lines().find(|l| l.contains("big.asc")).unwrap_or_else(|| panic!("{err}"));
    assert!(line.contains("32000 × 32000 m") && line.contains("30000 × 30000 m"), "{line}");
    // 30 km is supported: the area grows to cover it.
    let out = dir.path("thirty");
    let thirty =
        edited(&dir, "thirty.asc", &[("cellsize", "150"), ("xllcorner", "-15000"), ("yllcorner", "-15000")]);
    let run = firetrack(&[
        "simulate",
        "--fire",
        p(&thirty),
        "--uavs",
        "1",
        "--end-s",
        "400",
        "--no-plots",
        "--quiet",
        "--out",
        p(&out),
    ]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let frame = &s["scenario"]["frame"];
    assert_eq!(frame["origin_m"], serde_json::json!([-15000.0, -15000.0]), "{frame}");
    assert_eq!(frame["width_m"], 30000.0, "{frame}");
}
