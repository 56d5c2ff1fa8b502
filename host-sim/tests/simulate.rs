//! `firetrack simulate` and `firetrack scenario` run as a user runs them: the built binary,
//! short runs (a few hundred to 900 ticks, so the debug build stays fast), every output read
//! back — summary.json with serde_json, run.mcap with the `mcap` crate.

mod common;

use common::{Scratch, firetrack, p};
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Output;

use serde_json::Value;

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "failed: {}\nstdout: {}",
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout)
    );
    String::from_utf8(out.stdout.clone()).unwrap()
}

/// The run's error: it must fail, and say so in one line starting `firetrack: ` (ours) or
/// `error: ` (clap's, whose further lines are only the usage hint).
fn fails(out: &Output) -> String {
    assert!(!out.status.success(), "succeeded: {}", String::from_utf8_lossy(&out.stdout));
    let err = String::from_utf8(out.stderr.clone()).unwrap();
    let first = err.lines().next().unwrap_or("").to_owned();
    if first.starts_with("firetrack: ") {
        assert_eq!(err.trim_end().lines().count(), 1, "more than one line: {err}");
    } else {
        assert!(first.starts_with("error: "), "{err}");
    }
    first
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn without_timings(mut v: Value) -> Value {
    for key in ["timings", "wall_time_s", "real_time_factor"] {
        v.as_object_mut().unwrap().remove(key);
    }
    v
}

/// A scenario file with a disturbed camera and a faulty link, so that every random stream is
/// drawn from.
fn faulty_config(dir: &Scratch) -> PathBuf {
    let path = dir.path("faulty.toml");
    fs::write(
        &path,
        "[sensor]\ndisturbance_m = 15.0\n\n[datalink]\ndrop_rate = 0.2\njitter_ticks = 2\ncorrupt_rate = 0.05\n",
    )
    .unwrap();
    path
}

#[test]
fn same_seed_same_summary_and_sane_metrics() {
    let dir = Scratch::new("determinism");
    let cfg = faulty_config(&dir);
    let run = |name: &str, seed: &str| {
        let out = dir.path(name);
        let args =
            ["simulate", "--scenario", "three-zones", "--config", p(&cfg), "--end-s", "1000", "--seed", seed];
        // Plots only once: encoding PNGs is most of a short run's time in a debug build.
        let plots: &[&str] = if name == "a" { &[] } else { &["--no-plots"] };
        let stdout = ok(&firetrack(&[&args[..], plots, &["--quiet", "--out", p(&out)]].concat()));
        assert!(stdout.starts_with("three-zones: 2 UAV(s) (firetrack), 300 … 1000 s, seed "), "{stdout}");
        summary(&out)
    };
    let a = run("a", "7");
    let b = run("b", "7");
    let c = run("c", "8");
    assert_eq!(without_timings(a.clone()), without_timings(b), "same seed, different summary");
    assert_ne!(without_timings(a.clone()), without_timings(c), "the seed changes nothing");

    // The headline keys are at the top level.
    let m = &a;
    for key in [
        "scenario",
        "policy",
        "seed",
        "uavs",
        "sim_time_s",
        "wall_time_s",
        "real_time_factor",
        "min_separation_m",
        "obstacle_incursions",
        "obstacle_incursions_unavoidable",
        "control_limit_violations",
        "no_fire_in_view_s",
        "front_freshness",
        "prediction",
        "planner",
        "datalink",
    ] {
        assert!(!a[key].is_null(), "summary.json lacks `{key}`");
    }
    assert_eq!(a["policy"], "firetrack");
    assert_eq!(a["sim_time_s"], 700.0);
    let ticks = a["scenario"]["ticks"].as_u64().unwrap();
    assert_eq!(ticks, 701);
    assert_eq!(a["seed"], 7);
    let fresh = m["front_freshness"]["mean"].as_f64().unwrap();
    assert!(fresh > 0.05 && fresh <= 1.0, "freshness {fresh}");
    assert!(m["front_freshness"]["series"].as_array().unwrap().len() >= 70);
    assert!(m["min_separation_m"].as_f64().unwrap() > 0.0);
    assert_eq!(m["control_limit_violations"], 0);
    // The belief scored every 100 s from 600 s, with prediction, without, and extrapolated.
    let prediction = m["prediction"].as_array().unwrap();
    let times: Vec<f64> = prediction.iter().map(|p| p["t_s"].as_f64().unwrap()).collect();
    assert_eq!(times, [600.0, 700.0, 800.0, 900.0, 1000.0]);
    // Every UAV's own map is scored: the team's figure is their mean, and the worst is named.
    let team = a["uavs"].as_array().unwrap().len();
    for p in prediction {
        for key in [
            "accuracy",
            "unpredicted_accuracy",
            "worst_accuracy",
            "unpredicted_worst_accuracy",
            "extrapolated_accuracy",
            "extrapolated_worst_accuracy",
        ] {
            let a = p[key].as_f64().unwrap();
            assert!(a > 0.0 && a <= 1.0, "{key} {a} at {}", p["t_s"]);
        }
        let uavs = p["uavs"].as_array().unwrap();
        assert_eq!(uavs.len(), team, "at {}", p["t_s"]);
        let each: Vec<f64> = uavs.iter().map(|u| u["accuracy"].as_f64().unwrap()).collect();
        let mean = each.iter().sum::<f64>() / each.len() as f64;
        assert!((p["accuracy"].as_f64().unwrap() - mean).abs() < 1e-12, "at {}", p["t_s"]);
        assert_eq!(p["worst_accuracy"].as_f64().unwrap(), each.iter().copied().fold(f64::INFINITY, f64::min));
        let extrapolated: Vec<f64> =
            uavs.iter().map(|u| u["extrapolated_accuracy"].as_f64().unwrap()).collect();
        let mean = extrapolated.iter().sum::<f64>() / extrapolated.len() as f64;
        assert!((p["extrapolated_accuracy"].as_f64().unwrap() - mean).abs() < 1e-12, "at {}", p["t_s"]);
    }
    for key in [
        "cost_evaluations_mean",
        "cost_evaluations_max",
        "gradient_evaluations_mean",
        "gradient_evaluations_max",
    ] {
        assert!(m["planner"][key].as_f64().unwrap() > 0.0, "planner.{key}");
    }
    let modes = &m["modes"];
    let total: u64 =
        ["track", "nearest", "relocate", "reflex", "hold"].iter().map(|k| modes[k].as_u64().unwrap()).sum();
    assert_eq!(total, 2 * ticks);
    assert!(m["planner"]["iterations"].as_u64().unwrap() > 0);
    assert!(m["map_points_max"].as_u64().unwrap() > 0);
    // Every UAV's folds are counted: it spliced the lines it and its teammate saw.
    for u in m["uavs"].as_array().unwrap() {
        let folds = &u["map_points"]["folds"];
        assert!(
            folds["lines_spliced"].as_u64().unwrap() > 0 && folds["points_added"].as_u64().unwrap() > 0,
            "{folds}"
        );
        assert!(folds["points_outside"].is_u64() && folds["splices_rejected"].is_u64(), "{folds}");
    }
    // The link dropped and corrupted messages; the receivers rejected the corrupt ones.
    let link = &a["datalink"]["link"];
    let received = &a["datalink"]["received"];
    assert_eq!(link["sent"].as_u64().unwrap(), 2 * ticks);
    assert!(link["dropped"].as_u64().unwrap() > 0 && link["corrupted"].as_u64().unwrap() > 0);
    // Every corrupted copy that arrived was caught (a few may still be in flight at the end),
    // each by the CRC: a single flipped bit never reaches the authentication tag.
    let (corrupt, corrupted) = (received["corrupt"].as_u64().unwrap(), link["corrupted"].as_u64().unwrap());
    assert_eq!(received["bad_mac"], 0);
    assert_eq!(received["unknown_sender"], 0);
    let in_flight = link["undelivered"].as_u64().unwrap();
    assert!(corrupt <= corrupted && corrupt + in_flight >= corrupted, "{corrupt} of {corrupted}");
    assert!(in_flight <= 2 * 3, "at most the last jitter's worth in flight");
    assert!(received["accepted"].as_u64().unwrap() > ticks);
    assert_eq!(a["uavs"].as_array().unwrap().len(), 2);
    assert!(a["real_time_factor"].as_f64().unwrap() > 0.0);
    for k in 1..=2 {
        assert!(dir.path("a").join(format!("controls-uav{k}.png")).exists());
    }
    assert!(dir.path("a").join("trajectories-300-1000s.png").exists());
    assert!(!dir.path("b").join("controls-uav1.png").exists(), "--no-plots");
    let names: Vec<String> =
        fs::read_dir(dir.path("a")).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    assert!(names.iter().all(|n| !n.starts_with(".tmp")), "temporary left: {names:?}");
}

#[test]
fn scenario_show_edit_and_run_it_back() {
    let dir = Scratch::new("roundtrip");
    let shown = ok(&firetrack(&["scenario", "show", "three-zones"]));
    assert!(shown.contains("builtin = \"three-zones\"") && shown.contains("[[obstacles]]"), "{shown}");
    // Edit as a user would: end earlier, another seed, the second UAV greedy, a lossy link, a
    // slower planner.
    let edited = shown
        .replace("end_s = 18000.0", "end_s = 900.0")
        .replace("seed = 1", "seed = 42")
        .replace("drop_rate = 0.0", "drop_rate = 0.5")
        .replacen("policy = \"firetrack\"", "policy = \"firetrack\"\nfail_at_s = 800.0", 1);
    let edited = {
        let k = edited.rfind("policy = \"firetrack\"").unwrap();
        format!("{}policy = \"greedy\"{}", &edited[..k], &edited[k + "policy = \"firetrack\"".len()..])
    };
    let edited = edited.replace("iterations = 8", "iterations = 6");
    assert_ne!(edited, shown);
    let file = dir.path("mission.toml");
    fs::write(&file, &edited).unwrap();
    let out = dir.path("run");
    ok(&firetrack(&["simulate", "--config", p(&file), "--no-plots", "--quiet", "--out", p(&out)]));
    let s = summary(&out);
    assert_eq!(s["seed"], 42);
    assert_eq!(s["scenario"]["end_s"], 900.0);
    assert_eq!(s["scenario"]["fire"], "builtin three-zones");
    assert_eq!(s["scenario"]["policies"], serde_json::json!(["firetrack", "greedy"]));
    assert_eq!(s["datalink"]["config"]["drop_rate"], 0.5);
    assert_eq!(s["uavs"][0]["failed_at_s"], 800.0);
    assert_eq!(s["uavs"][0]["ticks"], 500);
    let dropped = s["datalink"]["link"]["dropped"].as_f64().unwrap();
    let addressed = s["datalink"]["link"]["addressed"].as_f64().unwrap();
    assert!((dropped / addressed - 0.5).abs() < 0.1, "{dropped} of {addressed}");
    let p0 = &s["uavs"][0]["planner"];
    assert_eq!(p0["iterations"].as_u64().unwrap(), 6 * p0["ticks"].as_u64().unwrap());
    assert_eq!(s["uavs"][1]["control_limit_violations"], 0);
    // The flags override the file.
    let out2 = dir.path("run2");
    ok(&firetrack(&[
        "simulate",
        "--config",
        p(&file),
        "--end-s",
        "400",
        "--policy",
        "loiter",
        "--uavs",
        "1",
        "--no-plots",
        "--quiet",
        "--out",
        p(&out2),
    ]));
    let s = summary(&out2);
    assert_eq!((s["scenario"]["end_s"].as_f64(), s["scenario"]["uavs"].as_u64()), (Some(400.0), Some(1)));
    assert_eq!(s["scenario"]["policies"], serde_json::json!(["loiter"]));
    assert!(s["min_separation_m"].is_null());
    // A file with only a few fields takes the defaults for the rest.
    let small = dir.path("small.toml");
    fs::write(&small, "[fire]\nbuiltin = \"two-zones-fast\"\n\n[flight.cost]\nalpha = 0.8\n").unwrap();
    let stdout = ok(&firetrack(&[
        "simulate",
        "--config",
        p(&small),
        "--end-s",
        "320",
        "--out",
        p(&dir.path("small")),
    ]));
    assert!(stdout.starts_with("two-zones-fast: 2 UAV(s)"), "{stdout}");
}

#[test]
fn bad_flags_and_files_are_one_line_errors_naming_what() {
    let dir = Scratch::new("errors");
    let sim = |extra: &[&str]| {
        firetrack(&[&["simulate", "--scenario", "three-zones", "--end-s", "310"], extra].concat())
    };
    assert!(fails(&sim(&["--uavs", "0"])).contains("--uavs"));
    assert!(fails(&sim(&["--uavs", "9"])).contains("--uavs"));
    assert!(fails(&sim(&["--policy", "random"])).contains("--policy"));
    assert!(fails(&firetrack(&["simulate", "--scenario", "four-zones"])).contains("--scenario"));
    assert!(fails(&firetrack(&["simulate", "--end-s=-5", "--scenario", "three-zones"])).contains("--end-s"));
    assert!(
        fails(&firetrack(&["simulate", "--scenario", "three-zones", "--fire", "x.asc"])).contains("--fire")
    );
    let e = fails(&firetrack(&["simulate", "--scenario", "three-zones", "--end-s", "100"]));
    assert!(e.contains("--end-s 100 s is before the start"), "{e}");
    let no_fire = dir.path("no-fire.toml");
    fs::write(&no_fire, "[flight.cost]\nalpha = 0.8\n").unwrap();
    let e = fails(&firetrack(&["simulate", "--config", p(&no_fire), "--end-s", "400"]));
    assert!(e.starts_with("firetrack: no fire: give --scenario"), "{e}");
    let e = fails(&firetrack(&["simulate", "--fire", p(&dir.path("missing.asc"))]));
    assert!(e.contains("missing.asc"), "{e}");

    let write = |name: &str, text: &str| {
        let path = dir.path(name);
        fs::write(&path, text).unwrap();
        path
    };
    let typo = write("typo.toml", "seed = 3\n\n[datalink]\ndrop_rat = 0.1\n");
    let e = fails(&sim(&["--config", p(&typo)]));
    assert!(e.contains("typo.toml:4:1: unknown field `drop_rat`"), "{e}");
    let bad = write("bad.toml", "[flight.cost]\nalpha = 2.0\n");
    let e = fails(&sim(&["--config", p(&bad)]));
    assert!(e.ends_with("bad.toml: config field `flight.cost.alpha` must lie in (0, 1]"), "{e}");
    let rate = write("rate.toml", "[datalink]\ndrop_rate = -0.5\n");
    let e = fails(&sim(&["--config", p(&rate)]));
    assert!(e.contains("rate.toml: field `datalink.drop_rate` must lie in [0, 1]"), "{e}");
    let key = write(
        "key.toml",
        "mission_key_hex = \"00ff\"
",
    );
    let e = fails(&sim(&["--config", p(&key)]));
    assert!(e.contains("key.toml:1:") && e.contains("`mission_key_hex` must be 64 hex digits"), "{e}");
    let fast = write("fast.toml", "[[uav]]\n\n[[uav]]\nspeed_m_s = 99.0\n");
    let e = fails(&sim(&["--config", p(&fast)]));
    assert!(e.contains("field `uav[2].speed_m_s` 99 m/s is outside the flight limits"), "{e}");
    let kind = write("kind.toml", "[[uav]]\nheading_rad = \"north\"\n");
    let e = fails(&sim(&["--config", p(&kind)]));
    assert!(e.contains("kind.toml:2:") && e.contains("heading_rad"), "{e}");
    let ob =
        write("ob.toml", "[[obstacles]]\nvertices = [[0.0, 0.0], [1.0, 1.0]]\nfrom_s = 0.0\nto_s = 10.0\n");
    let e = fails(&sim(&["--config", p(&ob)]));
    assert!(e.contains("field `obstacles[1]` has 2 vertices"), "{e}");
    let e = fails(&sim(&["--config", p(&dir.path("none.toml"))]));
    assert!(e.contains("none.toml: cannot read"), "{e}");
    // --out naming a file, not a directory.
    let file = write("plain", "");
    assert!(fails(&sim(&["--out", p(&file)])).contains("is not a directory"));
    assert!(fails(&firetrack(&["scenario", "show", "nowhere"])).contains("nowhere"));
}

#[test]
fn the_mcap_log_reads_back_with_its_schemas() {
    let dir = Scratch::new("mcap");
    let out = dir.path("run");
    ok(&firetrack(&[
        "simulate",
        "--scenario",
        "two-zones-original",
        "--end-s",
        "400",
        "--no-plots",
        "--quiet",
        "--out",
        p(&out),
    ]));
    let bytes = fs::read(out.join("run.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary section");
    let mut topics: BTreeMap<String, (String, String)> = BTreeMap::new();
    for ch in summary.channels.values() {
        let schema = ch.schema.as_ref().expect("every channel has a schema");
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(ch.message_encoding, "json");
        let doc: Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(doc["title"], schema.name.as_str(), "schema data is the named schema");
        topics.insert(ch.topic.clone(), (schema.name.clone(), String::new()));
    }
    let expect = [
        ("/fire", "foxglove.SceneUpdate"),
        ("/metrics", "firetrack.Metrics"),
        ("/uav1/scene", "foxglove.SceneUpdate"),
        ("/uav1/state", "firetrack.UavState"),
        ("/uav1/control", "firetrack.Control"),
        ("/uav1/report", "firetrack.Report"),
        ("/uav2/scene", "foxglove.SceneUpdate"),
        ("/uav2/state", "firetrack.UavState"),
        ("/uav2/control", "firetrack.Control"),
        ("/uav2/report", "firetrack.Report"),
    ];
    assert_eq!(topics.keys().collect::<Vec<_>>(), {
        let mut t: Vec<_> = expect.iter().map(|e| e.0).collect();
        t.sort();
        t
    });
    for (topic, schema) in expect {
        assert_eq!(topics[topic].0, schema, "{topic}");
    }
    // The scene schema is Foxglove's own document.
    let scene = summary.channels.values().find(|c| c.topic == "/fire").unwrap().schema.clone().unwrap();
    let shipped = include_str!("../schemas/foxglove/SceneUpdate.json");
    assert_eq!(std::str::from_utf8(&scene.data).unwrap(), shipped);

    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    let mut last_time = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let topic = m.channel.topic.clone();
        *counts.entry(topic.clone()).or_default() += 1;
        let v: Value = serde_json::from_slice(&m.data).unwrap();
        let t = m.log_time;
        assert!(last_time.insert(topic.clone(), t).is_none_or(|prev| prev <= t), "{topic} goes back in time");
        match m.channel.schema.as_ref().unwrap().name.as_str() {
            "foxglove.SceneUpdate" => {
                assert!(v["deletions"].is_array());
                for e in v["entities"].as_array().unwrap() {
                    assert_eq!(e["frame_id"], "map");
                    assert!(e["timestamp"]["sec"].as_u64().unwrap() * 1_000_000_000 <= t);
                    for key in [
                        "arrows",
                        "cubes",
                        "spheres",
                        "cylinders",
                        "lines",
                        "triangles",
                        "texts",
                        "models",
                        "metadata",
                    ] {
                        assert!(e[key].is_array(), "{topic}: entity lacks {key}");
                    }
                    for l in e["lines"].as_array().unwrap() {
                        assert!(l["type"].as_u64().unwrap() <= 2);
                        for q in l["points"].as_array().unwrap() {
                            assert!(q["x"].is_number() && q["y"].is_number() && q["z"].is_number());
                        }
                    }
                }
                if topic == "/fire" {
                    let front = &v["entities"][0];
                    assert_eq!(front["id"], "true_front");
                    assert!(!front["lines"].as_array().unwrap().is_empty(), "the fire burns from the start");
                }
            }
            "firetrack.UavState" => {
                for k in ["t_s", "x_m", "y_m", "speed_m_s", "heading_rad"] {
                    assert!(v[k].is_number(), "{topic}: {k}");
                }
                assert!((11.0..=26.0).contains(&v["speed_m_s"].as_f64().unwrap()));
            }
            "firetrack.Control" => {
                assert!(v["accel_m_s2"].is_number() && v["bank_rad"].is_number());
                assert_eq!(v["within_limits"], true);
            }
            "firetrack.Report" => {
                assert!(["track", "nearest", "reflex", "hold"].contains(&v["mode"].as_str().unwrap()));
                assert!(v["map_points"].is_u64() && v["link"]["accepted"].is_u64());
            }
            "firetrack.Metrics" => {
                let f = v["freshness"].as_f64().unwrap();
                assert!((0.0..=1.0).contains(&f));
            }
            other => panic!("unexpected schema {other}"),
        }
    }
    let ticks = 101;
    for k in 1..=2 {
        for kind in ["state", "control", "report"] {
            assert_eq!(counts[&format!("/uav{k}/{kind}")], ticks, "one message per UAV per tick");
        }
        assert_eq!(counts[&format!("/uav{k}/scene")], 11, "a scene every 10 s");
    }
    assert_eq!(counts["/fire"], 11);
    assert_eq!(counts["/metrics"], 11);
    assert_eq!(summary.stats.unwrap().message_count, counts.values().sum::<u64>());
}

/// Every built-in, as `scenario list` names it, printed by `scenario show` with its sections,
/// flies from that file exactly as `--scenario NAME` flies it.
#[test]
fn every_builtin_shown_flies_as_the_builtin() {
    let dir = Scratch::new("builtins");
    let list = ok(&firetrack(&["scenario", "list"]));
    let names: Vec<&str> = list.lines().collect();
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
    for name in names {
        let shown = ok(&firetrack(&["scenario", "show", name]));
        assert!(shown.contains("\n# The dissertation's experiment: §"), "{shown}");
        let file = dir.path(&format!("{name}.toml"));
        fs::write(&file, &shown).unwrap();
        let run = |out: &str, source: [&str; 2]| {
            let out = dir.path(out);
            let args = [
                "simulate",
                source[0],
                source[1],
                "--end-s",
                "330",
                "--no-plots",
                "--quiet",
                "--out",
                p(&out),
            ];
            ok(&firetrack(&args));
            without_timings(summary(&out))
        };
        let from_file = run(&format!("{name}-file"), ["--config", p(&file)]);
        let builtin = run(&format!("{name}-builtin"), ["--scenario", name]);
        assert_eq!(from_file, builtin, "{name}");
        let uavs = if name == "three-zones-3uav" { 3 } else { 2 };
        assert_eq!(builtin["uavs"].as_array().unwrap().len(), uavs, "{name}");
    }
    let shown = ok(&firetrack(&["scenario", "show", "three-zones-3uav"]));
    assert_eq!(shown.matches("\n[[uav]]\n").count(), 3);
    assert!(shown.contains(
        "# §5.6: \"The bank angle limitation keeps strict as [-pi/12, pi/12].\"\nbank_max_rad = 0.2617994\n"
    ));
}

#[test]
fn baselines_obstacles_and_replayed_fires() {
    let dir = Scratch::new("baselines");
    // Obstacles on the fire line where the UAVs fly early: the reflex acts, incursions count.
    let shown = ok(&firetrack(&["scenario", "show", "three-zones"]));
    let head = shown.split("[[obstacles]]").next().unwrap().replace("end_s = 18000.0", "end_s = 600.0");
    let flight = &shown[shown.find("[flight.uav]").unwrap()..];
    // Squares of 200 m about the fire's three ignitions, from 300 s to 600 s.
    let mut obstacles = String::new();
    for (x, y) in [(3600.0, 4500.0), (4500.0, 2100.0), (3150.0, 3000.0)] {
        obstacles.push_str(&format!(
            "[[obstacles]]\nname = \"box\"\nvertices = [[{}, {}], [{}, {}], [{}, {}], [{}, {}]]\nfrom_s = 300.0\nto_s = 600.0\n\n",
            x - 100.0, y - 100.0, x + 100.0, y - 100.0, x + 100.0, y + 100.0, x - 100.0, y + 100.0
        ));
    }
    let file = dir.path("boxes.toml");
    fs::write(&file, format!("{head}{obstacles}{flight}")).unwrap();
    for policy in ["firetrack", "literal", "greedy", "loiter"] {
        let out = dir.path(policy);
        ok(&firetrack(&[
            "simulate",
            "--config",
            p(&file),
            "--policy",
            policy,
            "--no-plots",
            "--quiet",
            "--out",
            p(&out),
        ]));
        let s = summary(&out);
        assert_eq!(s["scenario"]["policies"], serde_json::json!([policy, policy]));
        assert_eq!(s["scenario"]["obstacles"].as_array().unwrap().len(), 3);
        let m = &s;
        assert_eq!(m["control_limit_violations"], 0, "{policy}");
        assert!(m["front_freshness"]["mean"].as_f64().unwrap() > 0.0, "{policy} saw nothing");
        assert!(m["obstacle_incursions"].is_u64() && m["obstacle_incursions_unavoidable"].is_u64());
        if policy == "greedy" || policy == "loiter" {
            // Baselines replace the planner: no planner statistics beyond the reflex's none.
            assert_eq!(m["planner"]["ticks"], 0, "{policy}");
        } else {
            assert!(m["planner"]["ticks"].as_u64().unwrap() > 0);
        }
    }

    // Replayed fires: the reference ForeFire raster, and fronts extracted from it.
    let asc = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/fires/ff_three_zones_fm1.asc");
    let out = dir.path("asc");
    let args = ["simulate", "--fire", p(&asc), "--end-s", "500", "--no-plots", "--quiet", "--out", p(&out)];
    let stdout = ok(&firetrack(&args));
    assert!(stdout.starts_with("ff_three_zones_fm1: 2 UAV(s)"), "{stdout}");
    assert!(summary(&out)["scenario"]["fire"].as_str().unwrap().starts_with("asc "));
    let csv = dir.path("fronts.csv");
    ok(&firetrack(&["fire", "fronts", p(&asc), "--dt", "10", "--end", "600", "--out", p(&csv)]));
    let out = dir.path("fronts");
    ok(&firetrack(&[
        "simulate",
        "--fronts",
        p(&csv),
        "--uavs",
        "1",
        "--no-plots",
        "--quiet",
        "--out",
        p(&out),
    ]));
    let s = summary(&out);
    assert_eq!(s["scenario"]["end_s"], 600.0, "the default end is the last frame");
    assert_eq!(s["scenario"]["frame_interval_s"], 10.0);
    assert!(s["scenario"]["obstacles"].as_array().unwrap().is_empty(), "the fire ends before 6000 s");
}

/// Replays `bytes` through a fresh tracker of the team size `TEAM` under the mission key
/// `key`, returning the ticks and how many outputs differ from the recorded ones.
fn replay<const TEAM: usize>(bytes: &[u8], key: &[u8; firetrack_core::link::KEY_LEN]) -> (usize, usize) {
    use firetrack_core::link::Key;
    use firetrack_core::record::{self, Buffers, Reader};
    use firetrack_core::tracker::Tracker;
    use firetrack_sim::fire::scenario::Mission;
    let cfg = Mission::builtin("three-zones").unwrap().flight();
    let key = Key::new(key);
    let mut reader = Reader::new(bytes).unwrap();
    assert_eq!(
        reader.header.config,
        record::fingerprint(&cfg),
        "three-zones flies its own configuration (§3.4's bank limit)"
    );
    assert!(reader.header.sealed_under(&key), "the recording names another key");
    let mut tracker =
        Box::new(Tracker::<1024, TEAM>::new(&cfg, &key, reader.header.member, reader.header.seed).unwrap());
    let mut buf: Box<Buffers<2048, 16, 8, 8>> = Box::default();
    let (mut ticks, mut mismatches) = (0, 0);
    while let Some(rec) = reader.next_into(&mut buf) {
        let recorded = rec.unwrap().to_vec();
        let out = buf.with_input(|input| tracker.step(input)).unwrap();
        mismatches += usize::from(record::encode_output(&out)[..] != recorded[..]);
        ticks += 1;
    }
    (ticks, mismatches)
}

#[test]
fn record_inputs_writes_uav1s_ticks_and_they_replay_bit_for_bit() {
    let dir = Scratch::new("record");
    let rec = dir.path("uav1.rec");
    let args =
        ["simulate", "--scenario", "three-zones", "--uavs", "2", "--end-s", "420", "--quiet", "--no-plots"];
    let out = firetrack(&[&args[..], &["--record-inputs", p(&rec), "--out", p(&dir.path("run"))]].concat());
    assert!(ok(&out).contains("uav1's ticks"));
    let bytes = fs::read(&rec).unwrap();
    // The host's trackers hold 8 teammates, the firmware's 3: both replay it exactly, given
    // the run's key again (derived from seed 1; the recording holds only its id).
    let key = firetrack_sim::sim::datalink::mission_key_bytes(None, 1);
    assert_eq!(replay::<8>(&bytes, &key), (121, 0));
    assert_eq!(replay::<3>(&bytes, &key), (121, 0));
    // A policy that overrides the tracker's control cannot be replayed, and says so.
    let greedy_out = dir.path("greedy");
    let greedy = ["--policy", "greedy", "--record-inputs", p(&rec), "--out", p(&greedy_out)];
    let err = fails(&firetrack(&[&args[..], &greedy[..]].concat()));
    assert!(err.contains("--record-inputs") && err.contains("greedy"), "{err}");
    assert_eq!(fs::read(&rec).unwrap(), bytes, "the refused run left the earlier recording as it was");
}

#[test]
fn an_obstacle_appearing_over_a_uav_is_not_an_incursion() {
    let dir = Scratch::new("appeared");
    let shown = ok(&firetrack(&["scenario", "show", "three-zones"]));
    // A 200 m square around UAV 1's start (4000, 5000), there from the first tick.
    let file = dir.path("over.toml");
    fs::write(
        &file,
        format!(
            "{shown}\n[[obstacles]]\nname = \"over uav1\"\nvertices = [[3900.0, 4900.0], [4100.0, 4900.0], [4100.0, 5100.0], [3900.0, 5100.0]]\nfrom_s = 300.0\nto_s = 400.0\n"
        ),
    )
    .unwrap();
    let out = dir.path("run");
    ok(&firetrack(&[
        "simulate",
        "--config",
        p(&file),
        "--end-s",
        "420",
        "--no-plots",
        "--quiet",
        "--out",
        p(&out),
    ]));
    let s = summary(&out);
    let over = s["uavs"][0]["obstacle_appeared_over_ticks"].as_u64().unwrap();
    // 100 m to the edge at 11–26 m/s.
    assert!((4..=10).contains(&over), "{over} ticks inside");
    assert_eq!(s["obstacle_appeared_over_ticks"].as_u64().unwrap(), over);
    assert_eq!(s["obstacle_incursions"], 0);
    assert_eq!(
        s["obstacle_incursions_unavoidable"], 0,
        "appearing over a UAV is no incursion of either kind"
    );
    assert_eq!(s["obstacle_incursion_ticks"], 0);
}

#[test]
fn with_no_arguments_it_flies_three_zones_with_two_uavs_into_firetrack_run() {
    let dir = Scratch::new("noargs");
    // Only --end-s (to keep the debug build quick) and --quiet; the output directory defaults
    // to ./firetrack-run under the working directory.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_firetrack"))
        .args(["simulate", "--end-s", "330", "--quiet", "--no-plots"])
        .current_dir(dir.path(""))
        .output()
        .unwrap();
    let stdout = ok(&out);
    assert!(stdout.starts_with("three-zones: 2 UAV(s) (firetrack), 300 … 330 s"), "{stdout}");
    let s = summary(&dir.path("firetrack-run"));
    assert_eq!(s["policy"], "firetrack");
    assert_eq!(s["uavs"].as_array().unwrap().len(), 2);
    assert!(dir.path("firetrack-run/run.mcap").is_file());
}

#[test]
fn a_scenario_key_seals_the_run_and_is_written_nowhere() {
    use firetrack_core::link::Key;
    use firetrack_core::record::Reader;
    let dir = Scratch::new("key");
    let hex = "3f1e9a0c5b7d2e4f60718293a4b5c6d7e8f90a1b2c3d4e5f6a7b8c9d0e1f2a3b";
    let shown = ok(&firetrack(&["scenario", "show", "three-zones"]));
    assert!(!shown.contains("key_hex"), "the key is never printed");
    let file = dir.path("keyed.toml");
    let keyed = format!("mission_key_hex = \"{hex}\"\n{shown}");
    assert_ne!(keyed, shown);
    fs::write(&file, keyed).unwrap();
    let out = dir.path("run");
    let rec = dir.path("uav1.rec");
    let args = ["simulate", "--config", p(&file), "--end-s", "360", "--quiet", "--no-plots"];
    let stdout = ok(&firetrack(&[&args[..], &["--record-inputs", p(&rec), "--out", p(&out)]].concat()));
    let summary_text = fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(!stdout.contains(hex) && !summary_text.contains(hex), "the key was written out");
    let s = summary(&out);
    // Both UAVs sealed and checked under the given key: every delivered message accepted.
    let received = &s["datalink"]["received"];
    assert_eq!(received["accepted"], s["datalink"]["link"]["delivered"]);
    assert_eq!(received["bad_mac"], 0);
    let given: [u8; 32] = std::array::from_fn(|k| u8::from_str_radix(&hex[2 * k..2 * k + 2], 16).unwrap());
    let id = Key::new(&given).id();
    assert_eq!(s["datalink"]["key_id"], format!("{id:016x}"));
    // The recording names that key, not the seed's, and replays under it.
    let bytes = fs::read(&rec).unwrap();
    let header = Reader::new(&bytes).unwrap().header;
    assert!(header.sealed_under(&Key::new(&given)));
    let seeded = firetrack_sim::sim::datalink::mission_key_bytes(None, 1);
    assert!(!header.sealed_under(&Key::new(&seeded)));
    assert_eq!(replay::<8>(&bytes, &given), (61, 0));
}

/// A more capable team never tracks worse: on three-zones (3000 s, means over seeds 1–4),
/// lowering the bank limit to ±15°, the maximum speed to 20 m/s, halving the footprint or
/// flying one UAV fewer never leaves freshness or belief accuracy more than 1 point *above*
/// the built-in's (±60°, 26 m/s, 172.5 × 363.4 m, 2 UAVs), and the more capable variants
/// (35 m/s, twice the footprint, 3 UAVs) never more than 1 point below it. The cost once
/// rewarded points in view now, and at ±60° the UAVs circled over them: freshness fell from
/// 72 % at ±15° to 24 %. One seed does not resolve a point: on seed 1 alone ±15° flies 5
/// points above ±60° over these 3000 s, and over seeds 2–6 1.2 points below it.
#[test]
fn a_more_capable_team_never_tracks_worse() {
    let dir = Scratch::new("capability");
    let shown = ok(&firetrack(&["scenario", "show", "three-zones"]));
    let set = |text: &str, key: &str, value: &str| -> String {
        let line = text.lines().find(|l| l.starts_with(&format!("{key} = "))).unwrap().to_owned();
        text.replace(&line, &format!("{key} = {value}"))
    };
    // Means of freshness and of belief accuracy from 2000 s over the seeds, from sweep.csv.
    let run = |name: &str, text: &str, uavs: &str| -> (f64, f64) {
        let file = dir.path(&format!("{name}.toml"));
        fs::write(&file, text).unwrap();
        let out = dir.path(name);
        ok(&firetrack(&[
            "sweep",
            "--config",
            p(&file),
            "--seeds",
            "1..4",
            "--uavs",
            uavs,
            "--end-s",
            "3000",
            "--quiet",
            "--out",
            p(&out),
        ]));
        let table = fs::read_to_string(out.join("sweep.csv")).unwrap();
        let mut lines = table.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let column = |key: &str| header.iter().position(|h| *h == key).unwrap();
        let (fresh, belief) = (column("front_freshness.mean"), column("belief_accuracy_from_2000s_mean"));
        let rows: Vec<Vec<f64>> =
            lines.map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap_or(f64::NAN)).collect()).collect();
        assert_eq!(rows.len(), 4, "{name}: {table}");
        let mean = |k: usize| rows.iter().map(|r| r[k]).sum::<f64>() / rows.len() as f64;
        (mean(fresh), mean(belief))
    };
    let base = run("base", &shown, "2");
    let along =
        shown.lines().find_map(|l| l.strip_prefix("along_track_m = ")).unwrap().parse::<f64>().unwrap();
    let across =
        shown.lines().find_map(|l| l.strip_prefix("across_track_m = ")).unwrap().parse::<f64>().unwrap();
    let footprint = |k: f64| {
        let t = set(&shown, "along_track_m", &format!("{}", along * k));
        set(&t, "across_track_m", &format!("{}", across * k))
    };
    let less = [
        ("bank-15", set(&shown, "bank_max_rad", "0.2617994"), "2"),
        ("speed-20", set(&shown, "speed_max_m_s", "20.0"), "2"),
        ("footprint-half", footprint(0.5), "2"),
        ("one-uav", shown.clone(), "1"),
    ];
    let more = [
        ("speed-35", set(&shown, "speed_max_m_s", "35.0"), "2"),
        ("footprint-twice", footprint(2.0), "2"),
        ("three-uavs", shown.clone(), "3"),
    ];
    for (name, text, uavs) in &less {
        let (f, b) = run(name, text, uavs);
        assert!(
            f <= base.0 + 0.01 && b <= base.1 + 0.01,
            "{name}: {f:.4}, {b:.4} against the built-in's {base:?}"
        );
    }
    for (name, text, uavs) in &more {
        let (f, b) = run(name, text, uavs);
        assert!(
            f >= base.0 - 0.01 && b >= base.1 - 0.01,
            "{name}: {f:.4}, {b:.4} against the built-in's {base:?}"
        );
    }
}
