//! Geofences in closed loop: a no-fly zone a ground station uploads (over the datalink's fence
//! message) is never entered, and it matters — the same run without it crosses that ground.
//! Short runs (300 ticks, one UAV) so the debug build stays fast.

mod common;

use std::fs;
use std::path::Path;

use common::{Scratch, firetrack, p};
use firetrack_sim::scenario::{self, Overrides};
use firetrack_sim::sim::obstacles::Geofence;
use firetrack_sim::sim::truth::Source;
use firetrack_sim::sim::{self, Outcome, TrackPoint};

/// One UAV far north-east of `three-zones`' first ignition (3600, 4500) m, heading at it, so
/// that its way to the fire is a long straight leg.
const START: &str = "[[uav]]\nx_m = 6500.0\ny_m = 5800.0\nspeed_m_s = 18.0\nheading_rad = -2.72\n";
const END_S: f64 = 600.0;

fn fly(fences: &[Geofence]) -> Outcome {
    let mut file = scenario::parse(START, Path::new("fence.toml")).unwrap();
    file.obstacles = Some(Vec::new());
    file.geofences = fences.to_vec();
    let over = Overrides {
        source: Some(Source::Builtin("three-zones".into())),
        end_s: Some(END_S),
        ..Overrides::default()
    };
    let mut r = scenario::resolve(&file, Some(Path::new("fence.toml")), &over).unwrap();
    sim::run(&r.setup, &mut r.truth, &mut sim::Nothing, &mut |_| {}).unwrap()
}

fn inside(g: &Geofence, track: &[TrackPoint]) -> usize {
    track.iter().filter(|p| g.contains(f64::from(p.state.position.x), f64::from(p.state.position.y))).count()
}

#[test]
fn a_geofence_across_the_way_to_the_fire_is_never_entered_and_without_it_that_ground_is_crossed() {
    let free = fly(&[]);
    let track = &free.tracks[0];
    // A 400 m square across the leg, centred where the unfenced UAV is 60 s in (about 1 km
    // from the start, short of the fire).
    let at = track[60].state.position;
    let (x, y) = (f64::from(at.x), f64::from(at.y));
    let h = 200.0;
    let fence = Geofence {
        name: "across".into(),
        vertices: vec![[x - h, y - h], [x + h, y - h], [x + h, y + h], [x - h, y + h]],
    };
    let start = track[0].state.position;
    assert!(!fence.contains(f64::from(start.x), f64::from(start.y)), "the start is outside the fence");
    let crossed = inside(&fence, track);
    assert!(crossed >= 10, "without the fence the UAV flies {crossed} ticks over its ground");
    assert_eq!(free.uavs[0].geofence_entries, 0, "no fence, no entry counted");

    let fenced = fly(std::slice::from_ref(&fence));
    assert_eq!(inside(&fence, &fenced.tracks[0]), 0, "the fenced UAV entered the fence");
    assert_eq!(fenced.uavs[0].geofence_entries, 0);
    assert_eq!(fenced.team.geofence_entries, 0);
    // It got the fences through the datalink: one authenticated fence message, accepted.
    assert_eq!(fenced.uavs[0].received.accepted, free.uavs[0].received.accepted + 1);
    // And it still reached the fire.
    assert!(fenced.uavs[0].fire_in_view_s > 0.0, "the fenced UAV never saw the fire");
}

#[test]
fn a_scenario_with_geofences_reports_no_entries_and_names_them() {
    let dir = Scratch::new("geofences");
    let file = dir.path("fenced.toml");
    // Two fences away from the fire's ignitions and the UAVs' starts.
    fs::write(
        &file,
        "end_s = 400.0\n[fire]\nbuiltin = \"three-zones\"\n\n\
         [[geofences]]\nname = \"school\"\nvertices = [[4600.0, 3300.0], [5000.0, 3300.0], [5000.0, 3700.0], [4600.0, 3700.0]]\n\n\
         [[geofences]]\nname = \"tower\"\nvertices = [[2000.0, 2000.0], [2200.0, 2000.0], [2100.0, 2200.0]]\n",
    )
    .unwrap();
    let out = dir.path("run");
    let stdout = common_ok(&firetrack(&["simulate", "--config", p(&file), "--no-plots", "--out", p(&out)]));
    assert!(stdout.contains("geofence entries 0"), "{stdout}");
    let s: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["geofence_entries"], 0);
    let uavs = s["uavs"].as_array().unwrap();
    assert_eq!(uavs.len(), 2);
    assert!(uavs.iter().all(|u| u["geofence_entries"] == 0));
    assert_eq!(s["scenario"]["geofences"], serde_json::json!(["school (4 vertices)", "tower (3 vertices)"]));
    // Each UAV accepted the fence message besides its teammate's broadcasts.
    assert!(uavs.iter().all(|u| u["received"]["accepted"].as_u64().unwrap() >= 1));

    // A bad fence names the file and the entry; a recording would fly without fences.
    let bad = dir.path("bad.toml");
    fs::write(
        &bad,
        "[fire]\nbuiltin = \"three-zones\"\n[[geofences]]\nvertices = [[0.0, 0.0], [1.0, 1.0]]\n",
    )
    .unwrap();
    let run =
        firetrack(&["simulate", "--config", p(&bad), "--no-plots", "--quiet", "--out", p(&dir.path("b"))]);
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("bad.toml: field `geofences[1]` has 2 vertices"), "{err}");
    let rec = dir.path("ticks.rec");
    let out = dir.path("r");
    let run = firetrack(&[
        "simulate",
        "--config",
        p(&file),
        "--record-inputs",
        p(&rec),
        "--no-plots",
        "--quiet",
        "--out",
        p(&out),
    ]);
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("does not carry geofences"));
}

fn common_ok(out: &std::process::Output) -> String {
    assert!(out.status.success(), "failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout.clone()).unwrap()
}
