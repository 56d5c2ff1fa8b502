//! Injected faults: each one acts where it should, is counted, and leaves a run without faults
//! bit-identical.

mod common;

use std::fs;
use std::path::Path;

use common::{Scratch, firetrack, p};
use firetrack_core::Vec2;
use firetrack_core::uav::{Model, State};
use firetrack_sim::output::summary::{Summary, Timings};
use firetrack_sim::scenario::{self, Overrides, ScenarioFile};
use firetrack_sim::sim::truth::Source;
use firetrack_sim::sim::{self, Observer, ObserverError, Outcome, Setup, Tick};
use serde_json::Value;

/// What the observer saw of one UAV in one tick.
#[derive(Clone, Copy, Debug)]
struct Seen {
    t_s: f64,
    id: usize,
    state: State,
    sensed: State,
    camera_out: bool,
    seen_points: usize,
}

#[derive(Default)]
struct Recorder {
    uavs: Vec<Seen>,
    /// Per tick: the time and the names of the obstacles that exist.
    obstacles: Vec<(f64, Vec<String>)>,
}

impl Observer for Recorder {
    fn tick(&mut self, tick: &Tick<'_>) -> Result<(), ObserverError> {
        for u in tick.uavs {
            self.uavs.push(Seen {
                t_s: tick.t_s,
                id: u.id,
                state: u.state,
                sensed: u.sensed,
                camera_out: u.camera_out,
                seen_points: u.seen_points,
            });
        }
        self.obstacles.push((tick.t_s, tick.obstacles.iter().map(|o| o.name.clone()).collect()));
        Ok(())
    }
}

/// Flies three-zones with `uavs` UAVs to `end_s` under the scenario text `toml`.
fn fly(toml: &str, uavs: usize, end_s: f64) -> (Setup, Outcome, Recorder, Value) {
    let file: ScenarioFile = scenario::parse(toml, Path::new("faults.toml")).unwrap();
    let over = Overrides {
        source: Some(Source::Builtin("three-zones".into())),
        uavs: Some(uavs),
        end_s: Some(end_s),
        ..Overrides::default()
    };
    let resolved = scenario::resolve(&file, Some(Path::new("faults.toml")), &over).unwrap();
    let (setup, mut truth) = (resolved.setup, resolved.truth);
    let mut rec = Recorder::default();
    let outcome = sim::run(&setup, &mut truth, &mut rec, &mut |_| {}).unwrap();
    let summary = Summary::new(&setup, &outcome, truth.horizon_s(), 10.0, 1.0, Timings::default());
    let mut json = serde_json::to_value(&summary).unwrap();
    for key in ["timings", "wall_time_s", "real_time_factor"] {
        json.as_object_mut().unwrap().remove(key);
    }
    (setup, outcome, rec, json)
}

#[test]
fn no_faults_is_bit_identical_to_an_empty_faults_table() {
    let (_, _, _, plain) = fly("", 2, 900.0);
    let (_, _, _, empty) = fly("[faults]\n", 2, 900.0);
    let (_, _, _, zeros) = fly(
        "[faults]\ncamera_dropout_rate = 0.0\n\n[faults.gnss]\nposition_sigma_m = 0.0\n\n[faults.datalink]\ndrop_rate = 0.0\n",
        2,
        900.0,
    );
    assert_eq!(plain, empty);
    assert_eq!(plain, zeros);
    assert_eq!(plain["non_finite_controls"], 0);
    assert_eq!(plain["faults"]["camera_dropout_ticks"], serde_json::json!([0, 0]));
}

#[test]
fn camera_dropout_blinds_the_camera_and_is_counted() {
    let (_, outcome, rec, json) = fly(
        "[faults]\ncamera_dropout_rate = 0.2\n\n[[faults.camera_dropout]]\nuav = 1\nfrom_s = 500.0\nto_s = 600.0\n",
        2,
        900.0,
    );
    for k in 0..2 {
        let mine: Vec<&Seen> = rec.uavs.iter().filter(|s| s.id == k).collect();
        let out = mine.iter().filter(|s| s.camera_out).count() as u64;
        assert_eq!(out, outcome.faults.camera_dropout_ticks[k], "uav{}", k + 1);
        assert!(
            mine.iter().filter(|s| s.camera_out).all(|s| s.seen_points == 0),
            "a blind camera saw points"
        );
        // Outside the window: the random dropouts, 20 % of 601 ticks (±4.5 σ).
        let random =
            mine.iter().filter(|s| s.camera_out && !(k == 0 && (500.0..600.0).contains(&s.t_s))).count();
        let ticks = mine.iter().filter(|s| !(k == 0 && (500.0..600.0).contains(&s.t_s))).count() as f64;
        let share = random as f64 / ticks;
        assert!((share - 0.2).abs() < 4.5 * (0.2 * 0.8 / ticks).sqrt(), "uav{}: {share}", k + 1);
    }
    let window: Vec<&Seen> =
        rec.uavs.iter().filter(|s| s.id == 0 && (500.0..600.0).contains(&s.t_s)).collect();
    assert_eq!(window.len(), 100);
    assert!(window.iter().all(|s| s.camera_out && s.seen_points == 0));
    // The tracker saw fire outside the window (the dropouts do not blind it for good).
    assert!(rec.uavs.iter().any(|s| s.id == 0 && !s.camera_out && s.seen_points > 0));
    assert_eq!(json["non_finite_controls"], 0);
}

#[test]
fn gnss_noise_reaches_the_tracker_only() {
    let (setup, outcome, rec, json) = fly(
        "[faults.gnss]\nposition_sigma_m = 5.0\nspeed_sigma_m_s = 0.3\nheading_sigma_rad = 0.02\n",
        2,
        1500.0,
    );
    let n = rec.uavs.len() as f64;
    assert_eq!(outcome.faults.gnss_noised_ticks.iter().sum::<u64>() as f64, n);
    let errs: Vec<(f64, f64)> = rec
        .uavs
        .iter()
        .map(|s| {
            (
                f64::from(s.sensed.position.x - s.state.position.x),
                f64::from(s.sensed.position.y - s.state.position.y),
            )
        })
        .collect();
    for axis in 0..2 {
        let v: Vec<f64> = errs.iter().map(|e| if axis == 0 { e.0 } else { e.1 }).collect();
        let mean = v.iter().sum::<f64>() / n;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
        // The mean within 4 standard errors of 0, σ within 5 % (2400 samples: its s.e. is 1.4 %).
        assert!(mean.abs() < 4.0 * 5.0 / n.sqrt(), "axis {axis}: mean {mean}");
        assert!((sd / 5.0 - 1.0).abs() < 0.05, "axis {axis}: sd {sd}");
    }
    let heading: Vec<f64> = rec
        .uavs
        .iter()
        .map(|s| f64::from(firetrack_core::math::wrap_pi(s.sensed.heading_rad - s.state.heading_rad)))
        .collect();
    let sd = (heading.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
    assert!((sd / 0.02 - 1.0).abs() < 0.06, "heading sd {sd}");
    let rms = json["faults"]["gnss_position_error_rms_m"].as_f64().unwrap();
    assert!((rms / (5.0 * 2f64.sqrt()) - 1.0).abs() < 0.05, "{rms}");
    // The truth flies the real state: every step is the model's from the true state.
    let model = Model::new(setup.flight.uav.limits, setup.flight.uav.dt_s).unwrap();
    for track in &outcome.tracks {
        for w in track.windows(2) {
            assert_eq!(model.step(&w[0].state, w[0].control).unwrap(), w[1].state);
        }
    }
    assert_eq!(json["non_finite_controls"], 0);
}

#[test]
fn an_obstacle_appears_ahead_and_is_reported() {
    let (_, outcome, rec, json) = fly(
        "[[faults.obstacle_ahead]]\nuav = 1\nat_s = 1000.0\ndistance_m = 300.0\nsize_m = 60.0\nduration_s = 400.0\n",
        2,
        1600.0,
    );
    let at = rec.uavs.iter().find(|s| s.id == 0 && s.t_s == 1000.0).unwrap().state;
    let spawned = &outcome.faults.obstacles_ahead;
    assert_eq!(spawned.len(), 1);
    let o = &spawned[0];
    let (h, pos) = (f64::from(at.heading_rad), at.position);
    let expected = [f64::from(pos.x) + 300.0 * h.cos(), f64::from(pos.y) + 300.0 * h.sin()];
    assert!((o.centre_m[0] - expected[0]).hypot(o.centre_m[1] - expected[1]) < 1e-6, "{o:?} {expected:?}");
    assert_eq!((o.uav, o.at_s, o.size_m), (1, 1000.0, 60.0));
    let name = "ahead of uav1 at 1000 s";
    let exists = |t: f64| rec.obstacles.iter().any(|(s, names)| *s == t && names.iter().any(|n| n == name));
    assert!(!exists(999.0) && exists(1000.0) && exists(1399.0) && !exists(1400.0));
    // It was on the course: the UAV came close (it flies 300 m in 12–27 s) or turned away.
    assert!(o.closest_m < 300.0, "{o:?}");
    eprintln!(
        "obstacle ahead: {} incursion(s), {} tick(s) inside, closest {:.1} m to its centre (half-side 30 m)",
        o.incursions, o.incursion_ticks, o.closest_m
    );
    let team = json["obstacle_incursions"].as_u64().unwrap()
        + json["obstacle_incursions_unavoidable"].as_u64().unwrap();
    assert!(team >= o.incursions, "the team's incursions, of both kinds, count the spawned obstacle's");
    assert_eq!(json["non_finite_controls"], 0);
}

#[test]
fn an_incursion_reports_where_the_camera_first_saw_the_obstacle() {
    // A 60 m square whose near side is 10 m ahead: no turn avoids it.
    let (_, _, rec, json) = fly(
        "[[faults.obstacle_ahead]]\nuav = 1\nat_s = 1000.0\ndistance_m = 40.0\nsize_m = 60.0\nduration_s = 100.0\n",
        2,
        1200.0,
    );
    let at = rec.uavs.iter().find(|s| s.id == 0 && s.t_s == 1000.0).unwrap().state;
    let uav = &json["uavs"][0];
    let events = uav["incursion_events"].as_array().unwrap();
    let count = |key: &str| uav[key].as_u64().unwrap();
    assert_eq!(events.len() as u64, count("obstacle_incursions") + count("obstacle_incursions_unavoidable"));
    assert_eq!(count("obstacle_incursions"), events.iter().filter(|e| e["avoidable"] == true).count() as u64);
    assert_eq!(
        json["obstacle_incursions_unavoidable"].as_u64(),
        Some(count("obstacle_incursions_unavoidable"))
    );
    let e = &events[0];
    // 10 m off at 11–26 m/s: every manoeuvre of the family goes in, so it is not the planner's.
    assert_eq!(e["avoidable"], false, "{e}");
    let best = e["best_closest_approach_m"].as_f64().unwrap();
    assert!(best <= 0.0, "{e}");
    let name = e["best_manoeuvre"].as_str().unwrap();
    assert!(name.starts_with("left") || name.starts_with("right"), "{e}");
    assert_eq!(e["obstacle"], "ahead of uav1 at 1000 s");
    assert!(e["t_s"].as_f64().unwrap() > 1000.0, "{e}");
    assert_eq!(e["first_seen_s"].as_f64(), Some(1000.0));
    let d = e["first_seen_distance_m"].as_f64().unwrap();
    assert!((d - 10.0).abs() < 1e-3, "{e}");
    assert_eq!(e["first_seen_speed_m_s"].as_f64(), Some(f64::from(at.speed_m_s)));
}

#[test]
fn a_failed_uav_stops_counting_and_the_other_covers_its_zone() {
    let fail_s = 2500.0;
    let (_, outcome, rec, json) = fly(
        "[[faults.uav_failure]]\nuav = 2\nat_s = 2500.0\n\n[faults.datalink]\ndrop_rate = 0.2\n",
        2,
        6000.0,
    );
    assert!(rec.uavs.iter().all(|s| s.id == 0 || s.t_s < fail_s), "uav2 flew after failing");
    assert_eq!(json["uavs"][1]["failed_at_s"], fail_s);
    let f = &outcome.faults.uav_failures;
    assert_eq!((f.len(), f[0].uav, f[0].at_s), (1, 2, fail_s));
    let after = f[0].freshness_after_mean.unwrap();
    let series = &outcome.team.freshness.series;
    let expect: Vec<f64> = series.iter().filter(|s| s[0] >= fail_s).map(|s| s[1]).collect();
    assert!((after - expect.iter().sum::<f64>() / expect.len() as f64).abs() < 1e-12);
    // The least separation is over the UAVs flying at each tick.
    let mut least = f64::INFINITY;
    for t in rec.uavs.iter().map(|s| s.t_s).filter(|t| *t < fail_s) {
        let at: Vec<Vec2> = rec.uavs.iter().filter(|s| s.t_s == t).map(|s| s.state.position).collect();
        if let [a, b] = at[..] {
            least = least.min(f64::from(a.distance(b)));
        }
    }
    assert_eq!(outcome.team.min_separation_m, Some(least));
    assert!(outcome.team.min_separation_at_s.unwrap() < fail_s);
    // UAV 2's zone: where it flew in its last 300 s. UAV 1 reaches it after the failure.
    let zone: Vec<Vec2> =
        rec.uavs.iter().filter(|s| s.id == 1 && s.t_s >= fail_s - 300.0).map(|s| s.state.position).collect();
    let near = |p: Vec2| zone.iter().map(|z| f64::from(z.distance(p))).fold(f64::INFINITY, f64::min);
    let before = rec
        .uavs
        .iter()
        .filter(|s| s.id == 0 && s.t_s < fail_s)
        .map(|s| near(s.state.position))
        .fold(f64::INFINITY, f64::min);
    let reached = rec.uavs.iter().find(|s| s.id == 0 && s.t_s >= fail_s && near(s.state.position) < 300.0);
    eprintln!(
        "uav1 closest to uav2's zone before the failure {before:.0} m; within 300 m of it after {:?} s; freshness after {:.1} %",
        reached.map(|s| s.t_s - fail_s),
        100.0 * after
    );
    // Relocation draws it once the zone has gone unseen for `cost.relocate_after_s` (600 s)
    // after the dead teammate is forgotten (`tracker::MATE_SILENT_MS`, 30 s).
    let reached = reached.expect("uav1 never came within 300 m of uav2's zone after the failure");
    assert!(
        reached.t_s - fail_s < 1200.0,
        "uav1 reached uav2's zone {} s after the failure",
        reached.t_s - fail_s
    );
    assert!(after > 0.1, "{after}");
    assert_eq!(json["non_finite_controls"], 0);
    let link = &json["faults"]["datalink"];
    assert!(link["dropped"].as_u64().unwrap() > 0 && link["undelivered"].as_u64().is_some());
}

#[test]
fn the_older_spellings_still_read_and_doubles_are_refused() {
    let over = Overrides {
        source: Some(Source::Builtin("three-zones".into())),
        end_s: Some(400.0),
        ..Overrides::default()
    };
    let resolve = |text: &str| {
        let file = scenario::parse(text, Path::new("s.toml")).unwrap();
        scenario::resolve(&file, Some(Path::new("s.toml")), &over).map(|r| r.setup).map_err(|e| e.to_string())
    };
    let old = resolve("[datalink]\ndrop_rate = 0.3\n\n[[uav]]\nfail_at_s = 350.0\n").unwrap();
    let new =
        resolve("[faults.datalink]\ndrop_rate = 0.3\n\n[[faults.uav_failure]]\nuav = 1\nat_s = 350.0\n")
            .unwrap();
    assert_eq!((old.datalink, old.uavs[0].fail_at_s), (new.datalink, new.uavs[0].fail_at_s));
    assert_eq!(new.datalink.drop_rate, 0.3);
    let e = resolve("[datalink]\ndrop_rate = 0.3\n\n[faults.datalink]\ndrop_rate = 0.1\n").err().unwrap();
    assert!(e.starts_with("s.toml: field `datalink` is given twice"), "{e}");
    let e = resolve("[[uav]]\nfail_at_s = 350.0\n\n[[faults.uav_failure]]\nuav = 1\nat_s = 400.0\n")
        .err()
        .unwrap();
    assert!(e.contains("`uav[1].fail_at_s` is given twice"), "{e}");
    let e = resolve("[[faults.uav_failure]]\nuav = 3\nat_s = 400.0\n").err().unwrap();
    assert!(e.contains("`faults.uav_failure[1].uav` is 3; the team's UAVs are 1 to 2"), "{e}");
    let e = resolve("[faults.gnss]\nposition_sigma_m = -1.0\n").err().unwrap();
    assert!(e.contains("`faults.gnss.position_sigma_m` must be"), "{e}");
}

#[test]
fn simulate_reads_a_faults_file_over_the_scenario() {
    let dir = Scratch::new("faults-cli");
    let faults = dir.path("f.toml");
    fs::write(&faults, "[faults]\ncamera_dropout_rate = 0.5\n\n[faults.datalink]\ndrop_rate = 0.2\n")
        .unwrap();
    let out = dir.path("run");
    let run = firetrack(&[
        "simulate",
        "--scenario",
        "three-zones",
        "--end-s",
        "400",
        "--faults",
        p(&faults),
        "--no-plots",
        "--quiet",
        "--out",
        p(&out),
    ]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("  faults: camera dropout ticks"), "{stdout}");
    let s: Value = serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let ticks: u64 =
        s["faults"]["camera_dropout_ticks"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).sum();
    assert!((70..135).contains(&ticks), "{ticks} of 202");
    assert_eq!(s["datalink"]["config"]["drop_rate"], 0.2);
    assert_eq!(s["faults"]["config"]["camera_dropout_rate"], 0.5);
    let bad = dir.path("bad.toml");
    fs::write(&bad, "[faults]\ncamera_dropout = 0.5\n").unwrap();
    let run = firetrack(&["simulate", "--end-s", "400", "--faults", p(&bad), "--out", p(&dir.path("x"))]);
    let e = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success() && e.contains("bad.toml:2:") && e.contains("camera_dropout"), "{e}");
    let scenario = dir.path("whole.toml");
    fs::write(&scenario, "seed = 3\n").unwrap();
    let run =
        firetrack(&["simulate", "--end-s", "400", "--faults", p(&scenario), "--out", p(&dir.path("y"))]);
    let e = String::from_utf8_lossy(&run.stderr);
    assert!(
        !run.status.success() && e.contains("whole.toml:1:") && e.contains("unknown field `seed`"),
        "{e}"
    );
}
