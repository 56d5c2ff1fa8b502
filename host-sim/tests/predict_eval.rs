//! The baselines on a synthetic fire, and `firetrack predict-eval` run as a user runs it.

mod common;

use common::{Scratch, firetrack, p};
use std::fs;

use firetrack_core::config::MapConfig;
use firetrack_core::map::{Forecast, Frame, Persistence};
use firetrack_sim::fire::Ring;
use firetrack_sim::predict_eval::accuracy::{self, Grid, Region};
use firetrack_sim::predict_eval::{self, baselines};

// ---------------------------------------------------------------------------------------------
// Baselines
// ---------------------------------------------------------------------------------------------

/// A circle about (3000, 3000) m, counter-clockwise, points about 30 m apart.
fn circle(r: f64) -> Ring {
    let n = (std::f64::consts::TAU * r / 30.0).round() as usize;
    Ring::new(
        (0..n)
            .map(|k| {
                let th = std::f64::consts::TAU * (k as f64 + 0.5) / n as f64;
                (3000.0 + r * th.cos(), 3000.0 + r * th.sin())
            })
            .collect(),
    )
}

/// An ellipse drifting east and growing faster along x: a wind-driven fire.
fn ellipse(t: f64) -> Ring {
    let (cx, cy) = (2000.0 + 0.3 * t, 3000.0);
    let (a, b) = (300.0 + 0.6 * t, 200.0 + 0.3 * t);
    let n = 360;
    Ring::new(
        (0..n)
            .map(|k| {
                let th = std::f64::consts::TAU * k as f64 / n as f64;
                (cx + a * th.cos(), cy + b * th.sin())
            })
            .collect(),
    )
}

/// Accuracy of `forecast` applied to `now` (at 1100 s) against `truth` at 1200 s.
fn accuracy_of(forecast: &dyn Forecast, now: &Ring, truth: &Ring) -> f64 {
    let advanced = predict_eval::advance_front(
        &MapConfig::default(),
        std::slice::from_ref(now),
        1100.0,
        forecast,
        1200.0,
    )
    .unwrap();
    let (p, t) = (Region::from_rings(&advanced, &[]), Region::from_rings(std::slice::from_ref(truth), &[]));
    accuracy::compare(&p, &t, &Grid::covering(&p, &t, 30.0, (0.0, 0.0))).accuracy
}

#[test]
fn baselines_on_a_uniformly_expanding_circle() {
    // 0.5 m/s everywhere: 1000 m at 1000 s, 1050 m at 1100 s, 1100 m at 1200 s.
    let (then, now, truth) = (circle(1000.0), circle(1050.0), circle(1100.0));
    let options = baselines::Options::default();
    let expansion = baselines::Expansion::new(
        std::slice::from_ref(&then),
        std::slice::from_ref(&now),
        100.0,
        100.0,
        &options,
    );
    // The ring's centroid is the circle's centre, its mean advance 50 m (less the inner
    // polygon's sag, 30² / (8 · 1000) ≈ 0.1 m).
    let &[((cx, cy), advance)] = expansion.rings() else { panic!("{:?}", expansion.rings()) };
    assert!((cx - 3000.0).abs() < 1e-6 && (cy - 3000.0).abs() < 1e-6);
    assert!((advance - 50.0).abs() < 0.2, "advance {advance} m");
    let extrapolation = baselines::Extrapolation::new(
        std::slice::from_ref(&then),
        std::slice::from_ref(&now),
        100.0,
        100.0,
        &options,
    );
    let persistence = accuracy_of(&Persistence { span_s: 100.0 }, &now, &truth);
    let expanded = accuracy_of(&expansion, &now, &truth);
    let extrapolated = accuracy_of(&extrapolation, &now, &truth);
    println!(
        "circle: persistence {persistence:.5}, expansion {expanded:.5}, extrapolation {extrapolated:.5}"
    );
    // Persistence misses the 1050–1100 m annulus: 1 − (1100² − 1050²) / 1100².
    let expected = 1.0 - (1100.0f64.powi(2) - 1050.0f64.powi(2)) / 1100.0f64.powi(2);
    assert!((persistence - expected).abs() < 2e-3, "persistence {persistence}, expected {expected}");
    assert!(expanded > 0.998, "expansion {expanded}");
    assert!(extrapolated > 0.998, "extrapolation {extrapolated}");
    assert!(persistence < extrapolated);
}

#[test]
fn extrapolation_follows_a_drifting_ellipse() {
    let (then, now, truth) = (ellipse(1000.0), ellipse(1100.0), ellipse(1200.0));
    let options = baselines::Options::default();
    let (e, n) = (std::slice::from_ref(&then), std::slice::from_ref(&now));
    let persistence = accuracy_of(&Persistence { span_s: 100.0 }, &now, &truth);
    let expansion = accuracy_of(&baselines::Expansion::new(e, n, 100.0, 100.0, &options), &now, &truth);
    let extrapolation =
        accuracy_of(&baselines::Extrapolation::new(e, n, 100.0, 100.0, &options), &now, &truth);
    println!(
        "ellipse: persistence {persistence:.4}, expansion {expansion:.4}, extrapolation {extrapolation:.4}"
    );
    assert!(persistence < expansion && expansion < extrapolation);
    // It moves each point as its neighbours moved: within 1 % of the area here.
    assert!(extrapolation > 0.99, "{extrapolation}");
    // A new ring (no earlier front within reach) does not move.
    let far = Ring::new(vec![(100.0, 100.0), (130.0, 100.0), (130.0, 130.0)]);
    let lonely = baselines::Extrapolation::new(e, std::slice::from_ref(&far), 100.0, 100.0, &options);
    let p = firetrack_core::geometry::Vec2::new(100.0, 100.0);
    assert_eq!(lonely.forecast(&Frame::of(std::iter::once(p)), p), p);
}

// ---------------------------------------------------------------------------------------------
// The command
// ---------------------------------------------------------------------------------------------

/// Runs and expects a clean failure; returns stderr.
fn fails<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> String {
    let out = firetrack(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "expected a failure; stderr: {stderr}");
    assert_ne!(out.status.code(), Some(101), "panicked: {stderr}");
    assert!(!stderr.contains("panicked"), "panicked: {stderr}");
    stderr
}

/// Our own errors are one line, `firetrack: …`.
fn one_line(stderr: &str) -> &str {
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "not one line: {stderr}");
    let line = lines[0];
    assert!(line.starts_with("firetrack: "), "{line}");
    line
}

#[test]
fn short_three_zones_replay() {
    let dir = Scratch::new("short");
    let out = dir.path("eval");
    let run = firetrack(&["predict-eval", "--scenario", "three-zones", "--end-s", "2500", "--out", p(&out)]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    println!("{stdout}");
    // Scheduled retrainings wait for the periodic one running at their time.
    assert!(stdout.contains(" s (scheduled 1000 s): "), "{stdout}");
    assert!(stdout.contains("periodic retrainings (every 50 s): "), "{stdout}");
    assert!(stdout.contains("wrote ") && stdout.contains("prediction.json"), "{stdout}");

    let json: serde_json::Value =
        serde_json::from_slice(&fs::read(out.join("prediction.json")).unwrap()).unwrap();
    let evals = json["evaluations"].as_array().unwrap();
    // Every 100 s from 600 s to 2500 s.
    let times: Vec<f64> = evals.iter().map(|e| e["t_s"].as_f64().unwrap()).collect();
    assert_eq!(times, (6..=25).map(|k| f64::from(k) * 100.0).collect::<Vec<_>>());
    for e in evals {
        for key in ["accuracy", "persistence_accuracy", "expansion_accuracy", "extrapolation_accuracy"] {
            let a = e[key].as_f64().unwrap_or(f64::NAN);
            assert!(a.is_finite() && a <= 1.0, "{key} = {a} at {}", e["t_s"]);
        }
        assert!(e["points"].as_u64().unwrap() >= 24);
        assert!(e["true_area_m2"].as_f64().unwrap() > 0.0);
        let nn = &e["methods"]["nn"];
        assert_eq!(nn["accuracy"], e["accuracy"]);
        for key in ["jaccard", "csi", "symmetric_difference_m2"] {
            assert!(nn[key].as_f64().is_some(), "{key}");
        }
        assert_eq!(nn["zones"].as_array().unwrap().len() as u64, e["true_zones"].as_u64().unwrap());
    }
    let train = json["train"].as_array().unwrap();
    assert!(train.len() >= 3, "{train:?}");
    for r in train {
        for key in ["t_s", "finished_s", "pairs", "wall_ms", "swapped", "trigger", "end"] {
            assert!(!r[key].is_null(), "{key} missing in {r}");
        }
    }
    // The first retraining that swapped in a network: the fronts before it had too few points
    // for the 32 pairs a retraining needs, even with the pairs of the last 300 s.
    let first = train.iter().find(|r| r["swapped"] == true).unwrap();
    assert!(first["t_s"].as_f64().unwrap() <= 1000.0, "{first}");
    assert!(train.iter().all(|r| r["end"] == "too_few_pairs" || r["end"] == "completed"), "{train:?}");
    assert!(first["loss_after_m"].as_f64() < first["loss_before_m"].as_f64());
    // From then on the network beats persistence.
    let after: Vec<&serde_json::Value> = evals.iter().filter(|e| e["network_from_s"].is_number()).collect();
    assert!(after.len() >= 10, "{} evaluations after the first swap", after.len());
    let (mut nn, mut pers) = (0.0, 0.0);
    for e in &after {
        let (a, b) = (e["accuracy"].as_f64().unwrap(), e["persistence_accuracy"].as_f64().unwrap());
        assert!(a >= b - 0.002, "network {a} below persistence {b} at {}", e["t_s"]);
        nn += 1.0 - a;
        pers += 1.0 - b;
    }
    // Well below it: 0.13 of its error over 1000–2500 s when this was written; the issue's
    // target for a whole run is 0.3.
    assert!(nn < 0.3 * pers, "mean error: network {nn}, persistence {pers}");
    // While no trained network flies, the prediction is persistence's exactly.
    for e in evals.iter().filter(|e| e["network_from_s"].is_null()) {
        assert_eq!(e["accuracy"], e["persistence_accuracy"], "at {}", e["t_s"]);
    }
    assert!(json["summary"]["mean_error"]["nn"].is_number());

    // The chart decodes: an RGB image of the stated size with something drawn.
    let png = fs::read(out.join("prediction-error.png")).unwrap();
    let decoder = png::Decoder::new(std::io::Cursor::new(png));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (1100, 650));
    assert!(buf.chunks(3).filter(|px| px != &[255, 255, 255]).count() > 10_000);
    // Nothing but the two outputs was left in the directory.
    let mut names: Vec<String> =
        fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    assert_eq!(names, ["prediction-error.png", "prediction.json"]);
}

#[test]
fn bad_inputs_name_the_file_or_flag() {
    let dir = Scratch::new("bad");
    let out = dir.path("eval");

    let e = fails(&["predict-eval", "--fire", "/nonexistent/fire.asc", "--out", p(&out)]);
    assert!(one_line(&e).contains("/nonexistent/fire.asc"), "{e}");

    let garbage = dir.path("garbage.csv");
    fs::write(&garbage, "t_s,ring,x_m,y_m\n0,0,1,2\n0,zero,3,4\n").unwrap();
    let e = fails(&["predict-eval", "--fronts", p(&garbage), "--out", p(&out)]);
    let line = one_line(&e);
    assert!(line.contains("garbage.csv") && line.contains('3'), "{line}");

    // Frames every 100 s: no frame at the first Δk after the first.
    let sparse = dir.path("sparse.csv");
    let mut text = String::from("t_s,ring,x_m,y_m\n");
    for t in [0, 100, 200] {
        for (x, y) in [(1000.0, 1000.0), (1100.0, 1000.0), (1100.0, 1100.0), (1000.0, 1100.0)] {
            text.push_str(&format!("{t},0,{x},{y}\n"));
        }
    }
    fs::write(&sparse, text).unwrap();
    let e = fails(&["predict-eval", "--fronts", p(&sparse), "--out", p(&out)]);
    let line = one_line(&e);
    assert!(line.contains("sparse.csv") && line.contains("no frame at 10 s"), "{line}");

    let config = dir.path("bad.toml");
    fs::write(&config, "[predictor]\nepochs = 0\n").unwrap();
    let e = fails(&["predict-eval", "--scenario", "three-zones", "--config", p(&config), "--out", p(&out)]);
    let line = one_line(&e);
    assert!(line.contains("bad.toml") && line.contains("predictor.epochs"), "{line}");

    let file = dir.path("a-file");
    fs::write(&file, "x").unwrap();
    let e = fails(&["predict-eval", "--scenario", "three-zones", "--out", p(&file)]);
    assert!(one_line(&e).contains("--out") && e.contains("not a directory"), "{e}");

    // clap's own errors name the flags (with its usage after them).
    let e = fails(&["predict-eval", "--out", p(&out)]);
    assert!(e.starts_with("error: the following required arguments") && e.contains("--scenario"), "{e}");
    let e = fails(&["predict-eval", "--scenario", "three-zones", "--fire", "x.asc", "--out", p(&out)]);
    assert!(e.contains("--fire") && e.contains("cannot be used with"), "{e}");
    let e = fails(&["predict-eval", "--scenario", "nine-zones", "--out", p(&out)]);
    assert!(e.contains("nine-zones"), "{e}");
    let e = fails(&["predict-eval", "--scenario", "three-zones", "--end-s=-5", "--out", p(&out)]);
    assert!(e.contains("--end-s") && e.contains("expected a time >= 0 s"), "{e}");
    // A replay that runs but ends before the first evaluation (600 s): the directory made for
    // it is removed again.
    let e = fails(&["predict-eval", "--scenario", "three-zones", "--end-s", "300", "--out", p(&out)]);
    assert!(one_line(&e).contains("nothing evaluated"), "{e}");

    // Nothing was written by the failures, not even the directory: the fronts without a frame
    // at 10 s are refused before the replay starts.
    assert!(!out.exists(), "a failed run left {}", out.display());
}
