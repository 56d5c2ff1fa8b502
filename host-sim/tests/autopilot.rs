//! `simulate --mavlink-out --origin`: the telemetry log decoded by an independent MAVLink
//! implementation (the `mavlink` crate, generated from the message definitions) and checked
//! against the controls the MCAP log recorded; the MCAP's map channels read back.

mod common;

use common::{Scratch, firetrack, p};
use std::collections::BTreeMap;
use std::f64::consts::FRAC_PI_2;
use std::fs;
use std::path::Path;

use mavlink::dialects::common::{MavCmd, MavFrame, MavMessage};
use mavlink::{MavHeader, MavlinkVersion, Message as _};
use serde_json::Value;

const G: f64 = 9.81;

/// One tlog record: its timestamp (µs) and the message the `mavlink` crate decoded from it.
struct Record {
    micros: u64,
    header: MavHeader,
    msg: MavMessage,
}

/// Splits a tlog (8-byte big-endian µs, then one MAVLink 2 frame) and decodes each frame on
/// its own, so a bad checksum cannot be skipped over by the reader's resynchronisation.
fn read_tlog(path: &Path) -> Vec<Record> {
    let bytes = fs::read(path).unwrap();
    let mut out = Vec::new();
    let mut at = 0;
    while at < bytes.len() {
        let micros = u64::from_be_bytes(bytes[at..at + 8].try_into().unwrap());
        let frame = &bytes[at + 8..];
        assert_eq!(frame[0], 0xFD, "MAVLink 2 frame at byte {}", at + 8);
        assert_eq!(frame[2], 0, "no incompatibility flags (no signing)");
        let len = 10 + usize::from(frame[1]) + 2;
        let frame = &frame[..len];
        // The checksum, recomputed with the crate's CRC and its CRC_EXTRA for the id.
        let id = u32::from_le_bytes([frame[7], frame[8], frame[9], 0]);
        let crc = mavlink::calculate_crc(&frame[1..len - 2], MavMessage::extra_crc(id));
        assert_eq!(crc, u16::from_le_bytes([frame[len - 2], frame[len - 1]]), "checksum of message {id}");
        let mut reader = mavlink::MavlinkReader::new(frame);
        let (header, msg) = reader.read_message::<MavMessage>(MavlinkVersion::V2).expect("decodes");
        assert_eq!(msg.message_id(), id);
        out.push(Record { micros, header, msg });
        at += 8 + len;
    }
    out
}

/// Per UAV (1-based) and tick time (ms): the state and control the MCAP log recorded.
fn controls(mcap: &Path) -> BTreeMap<(u8, u64), (Value, Value)> {
    let bytes = fs::read(mcap).unwrap();
    let mut states = BTreeMap::new();
    let mut out = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: Value = serde_json::from_slice(&m.data).unwrap();
        let key = || (v["uav"].as_u64().unwrap() as u8, (v["t_s"].as_f64().unwrap() * 1000.0).round() as u64);
        if m.channel.topic.ends_with("/state") {
            states.insert(key(), v.clone());
        } else if m.channel.topic.ends_with("/control") {
            let k = key();
            out.insert(k, (states[&k].clone(), v.clone()));
        }
    }
    out
}

fn simulate(dir: &Scratch, autopilot: &str, origin: bool) -> (std::path::PathBuf, String) {
    let out = dir.path("run");
    let tlog = dir.path("run.tlog");
    let mut args = vec![
        "simulate",
        "--scenario",
        "three-zones",
        "--uavs",
        "2",
        "--end-s",
        "420",
        "--no-plots",
        "--quiet",
        "--out",
        p(&out),
        "--mavlink-out",
        p(&tlog),
        "--autopilot",
        autopilot,
    ];
    if origin {
        args.extend(["--origin", "42.3,9.15"]);
    }
    let run = firetrack(&args);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    (out, String::from_utf8(run.stdout).unwrap())
}

#[test]
fn px4_setpoints_decode_and_match_the_controls() {
    let dir = Scratch::new("px4");
    let (out, stdout) = simulate(&dir, "px4", true);
    assert!(stdout.contains("run.tlog (") && stdout.contains("setpoints at 4 Hz"), "{stdout}");
    assert!(!dir.names().iter().any(|n| n.starts_with(".tmp")), "temporary left: {:?}", dir.names());
    let records = read_tlog(&dir.path("run.tlog"));
    let recorded = controls(&out.join("run.mcap"));
    let ticks = 121; // 300 … 420 s

    let mut last_seq: BTreeMap<u8, u8> = BTreeMap::new();
    let mut last_micros = 0;
    let (mut heartbeats, mut setpoints, mut switches, mut speeds) =
        (BTreeMap::new(), BTreeMap::new(), BTreeMap::new(), BTreeMap::new());
    for r in &records {
        let sys = r.header.system_id as u8;
        assert!(r.header.system_id == 1 || r.header.system_id == 2, "one system id per UAV: {sys}");
        assert_eq!(r.header.component_id, 191, "from the onboard computer");
        if let Some(prev) = last_seq.insert(sys, r.header.sequence) {
            assert_eq!(r.header.sequence, prev.wrapping_add(1), "sequence of system {sys}");
        } else {
            assert_eq!(r.header.sequence, 0);
        }
        assert!(r.micros >= last_micros, "timestamps never go back");
        last_micros = r.micros;
        match &r.msg {
            MavMessage::HEARTBEAT(_) => *heartbeats.entry(sys).or_insert(0) += 1,
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(sp) => {
                *setpoints.entry(sys).or_insert(0) += 1;
                assert_eq!((sp.target_system, sp.target_component), (sys, 1));
                assert_eq!(sp.coordinate_frame, MavFrame::MAV_FRAME_LOCAL_NED);
                assert_eq!(sp.type_mask.bits(), 0x0C00, "yaw and yaw rate ignored, the rest used");
                assert_eq!(u64::from(sp.time_boot_ms), r.micros / 1000, "time since boot = log time");
                // The tick this setpoint repeats, and what it must say about it.
                let tick_ms = u64::from(sp.time_boot_ms) / 1000 * 1000;
                let (state, control) = &recorded[&(sys, tick_ms)];
                let heading = state["heading_rad"].as_f64().unwrap();
                let speed = state["speed_m_s"].as_f64().unwrap();
                let (accel, bank) =
                    (control["accel_m_s2"].as_f64().unwrap(), control["bank_rad"].as_f64().unwrap());
                let course = FRAC_PI_2 - heading;
                let airspeed = (speed + accel * 1.0).clamp(10.0, 20.0);
                let lateral = G * (-bank).clamp(-50f64.to_radians(), 50f64.to_radians()).tan();
                let close = |a: f32, b: f64, tol: f64| (f64::from(a) - b).abs() <= tol;
                assert!(close(sp.x, state["y_m"].as_f64().unwrap(), 0.06), "north = our y");
                assert!(close(sp.y, state["x_m"].as_f64().unwrap(), 0.06), "east = our x");
                assert_eq!(sp.z, -200.0);
                assert!(
                    close(sp.vx, airspeed * course.cos(), 1e-3)
                        && close(sp.vy, airspeed * course.sin(), 1e-3)
                );
                assert!(
                    close(sp.afx, -lateral * course.sin(), 1e-3)
                        && close(sp.afy, lateral * course.cos(), 1e-3)
                );
                assert_eq!((sp.vz, sp.afz), (0.0, 0.0));
            }
            MavMessage::COMMAND_LONG(c) => {
                assert_eq!((c.target_system, c.target_component, c.confirmation), (sys, 1, 0));
                match c.command {
                    MavCmd::MAV_CMD_DO_SET_MODE => {
                        // PX4 offboard: custom mode enabled, main mode 6, two seconds in.
                        assert_eq!((c.param1, c.param2, c.param3), (1.0, 6.0, 0.0));
                        assert_eq!(r.micros, 302_000_000);
                        *switches.entry(sys).or_insert(0) += 1;
                    }
                    MavCmd::MAV_CMD_DO_CHANGE_SPEED => {
                        let (state, control) = &recorded[&(sys, r.micros / 1000)];
                        let v =
                            state["speed_m_s"].as_f64().unwrap() + control["accel_m_s2"].as_f64().unwrap();
                        assert_eq!((c.param1, c.param3), (0.0, -1.0), "airspeed, throttle unchanged");
                        assert!((f64::from(c.param2) - v.clamp(10.0, 20.0)).abs() < 1e-4);
                        *speeds.entry(sys).or_insert(0) += 1;
                    }
                    other => panic!("unexpected command {other:?}"),
                }
            }
            other => panic!("unexpected message {other:?}"),
        }
    }
    for sys in [1u8, 2] {
        assert_eq!(heartbeats[&sys], ticks, "a heartbeat each second");
        assert_eq!(setpoints[&sys], 4 * ticks, "4 Hz, twice PX4's 2 Hz minimum");
        assert_eq!(switches[&sys], 1, "one switch into offboard");
        assert!(speeds[&sys] >= 1);
    }

    // The MCAP carries the map channels with Foxglove's schemas.
    let bytes = fs::read(out.join("run.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let schema_of = |topic: &str| {
        summary
            .channels
            .values()
            .find(|c| c.topic == topic)
            .and_then(|c| c.schema.as_ref())
            .map(|s| s.name.clone())
    };
    for (topic, schema) in [
        ("/uav1/fix", "foxglove.LocationFix"),
        ("/uav2/fix", "foxglove.LocationFix"),
        ("/map/fire", "foxglove.GeoJSON"),
        ("/uav1/map", "foxglove.GeoJSON"),
        ("/uav2/map", "foxglove.GeoJSON"),
    ] {
        assert_eq!(schema_of(topic).as_deref(), Some(schema), "{topic}");
    }
    let fix = summary.channels.values().find(|c| c.topic == "/uav1/fix").unwrap().schema.clone().unwrap();
    assert_eq!(std::str::from_utf8(&fix.data).unwrap(), include_str!("../schemas/foxglove/LocationFix.json"));
    let (mut fixes, mut maps) = (0, 0);
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: Value = serde_json::from_slice(&m.data).unwrap();
        if m.channel.topic.ends_with("/fix") {
            fixes += 1;
            // Against a first-order local approximation (meridian and prime-vertical radii at
            // 42.3° N), independent of core::geo. It ignores the curvature terms ~d²/2R (2.4 m at
            // 5.5 km), so the bound is a metre plus 1.5 times that; a swapped or mis-signed axis
            // is off by kilometres. (core::geo's own test holds it to PROJ within 0.1 mm.)
            let uav: u8 = m.channel.topic[4..5].parse().unwrap();
            let (state, _) = &recorded[&(uav, m.log_time / 1_000_000)];
            let (x, y) = (state["x_m"].as_f64().unwrap(), state["y_m"].as_f64().unwrap());
            let (a, e2, phi) = (6_378_137.0f64, 0.006_694_379_990_14, 42.3f64.to_radians());
            let w = (1.0 - e2 * phi.sin().powi(2)).sqrt();
            let (m_r, n_r) = (a * (1.0 - e2) / w.powi(3), a / w);
            let lat = 42.3 + (y / m_r).to_degrees();
            let lon = 9.15 + (x / (n_r * phi.cos())).to_degrees();
            let north_err = (v["latitude"].as_f64().unwrap() - lat).to_radians() * m_r;
            let east_err = (v["longitude"].as_f64().unwrap() - lon).to_radians() * n_r * phi.cos();
            let bound = 1.0 + 1.5 * (x * x + y * y) / (2.0 * a);
            assert!(
                north_err.abs() < bound && east_err.abs() < bound,
                "{north_err} {east_err} m, bound {bound}"
            );
            assert!((v["altitude"].as_f64().unwrap() - 200.0).abs() < 5.0);
            assert_eq!(v["position_covariance"].as_array().unwrap().len(), 9);
        } else if m.channel.topic.ends_with("/map") || m.channel.topic == "/map/fire" {
            maps += 1;
            let gj: Value = serde_json::from_str(v["geojson"].as_str().unwrap()).unwrap();
            assert_eq!(gj["type"], "FeatureCollection");
            for f in gj["features"].as_array().unwrap() {
                let g = &f["geometry"];
                assert!(["MultiPolygon", "Polygon", "LineString"].contains(&g["type"].as_str().unwrap()));
                // Every coordinate is [lon, lat] near the origin (the map is 6 km square).
                let mut stack = vec![g["coordinates"].clone()];
                while let Some(c) = stack.pop() {
                    let arr = c.as_array().unwrap();
                    if arr.first().is_some_and(Value::is_number) {
                        let (lon, lat) = (arr[0].as_f64().unwrap(), arr[1].as_f64().unwrap());
                        assert!((9.1..9.3).contains(&lon) && (42.25..42.4).contains(&lat), "{lon} {lat}");
                    } else {
                        stack.extend(arr.iter().cloned());
                    }
                }
            }
        }
    }
    assert_eq!(fixes, 2 * ticks);
    assert_eq!(maps, 3 * 13, "fire + 2 UAVs every 10 s");
}

#[test]
fn arduplane_roll_setpoints_decode_and_match_the_controls() {
    let dir = Scratch::new("ardupilot");
    let (out, _) = simulate(&dir, "ardupilot", false);
    let records = read_tlog(&dir.path("run.tlog"));
    let recorded = controls(&out.join("run.mcap"));
    let mut attitudes = 0;
    for r in &records {
        match &r.msg {
            MavMessage::SET_ATTITUDE_TARGET(a) => {
                attitudes += 1;
                let sys = r.header.system_id as u8;
                assert_eq!((a.target_system, a.target_component), (sys, 1));
                assert_eq!(
                    a.type_mask.bits(),
                    0b1100_0110,
                    "ArduPlane: roll from q only, TECS keeps throttle"
                );
                let tick_ms = u64::from(a.time_boot_ms) / 1000 * 1000;
                let (state, control) = &recorded[&(sys, tick_ms)];
                let bank = control["bank_rad"].as_f64().unwrap();
                let [w, x, y, z] = a.q.map(f64::from);
                let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
                let pitch = (2.0 * (w * y - z * x)).asin();
                let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
                let expected_roll = (-bank).clamp(-45f64.to_radians(), 45f64.to_radians());
                assert!((roll - expected_roll).abs() < 1e-5, "roll {roll} for bank {bank}");
                assert!(pitch.abs() < 1e-5);
                let course = FRAC_PI_2 - state["heading_rad"].as_f64().unwrap();
                let d = (yaw - course + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
                assert!(d.abs() < 1e-4, "yaw {yaw} course {course}");
            }
            MavMessage::COMMAND_LONG(c) if c.command == MavCmd::MAV_CMD_DO_SET_MODE => {
                assert_eq!((c.param1, c.param2), (1.0, 15.0), "ArduPlane GUIDED");
            }
            MavMessage::COMMAND_LONG(c) => assert_eq!(c.command, MavCmd::MAV_CMD_DO_CHANGE_SPEED),
            MavMessage::HEARTBEAT(h) => assert_eq!(h.mavlink_version, 3),
            other => panic!("unexpected message {other:?}"),
        }
    }
    assert_eq!(attitudes, 2 * 4 * 121);
}

#[test]
fn bad_origin_and_autopilot_values_are_refused() {
    let dir = Scratch::new("bad");
    let tlog = dir.path("x.tlog");
    let run = firetrack(&[
        "simulate",
        "--scenario",
        "three-zones",
        "--end-s",
        "310",
        "--origin",
        "95,9",
        "--out",
        p(&dir.path("run")),
    ]);
    assert!(
        String::from_utf8_lossy(&run.stderr).contains("latitude"),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let run = firetrack(&[
        "simulate",
        "--scenario",
        "three-zones",
        "--end-s",
        "310",
        "--mavlink-out",
        p(&tlog),
        "--autopilot",
        "inav",
    ]);
    assert!(String::from_utf8_lossy(&run.stderr).contains("px4 or ardupilot"));
    assert!(dir.names().is_empty(), "nothing written: {:?}", dir.names());
    // The tlog is written beside the run's directory, and nothing else.
    let run = firetrack(&[
        "simulate",
        "--scenario",
        "three-zones",
        "--end-s",
        "310",
        "--quiet",
        "--no-plots",
        "--mavlink-out",
        p(&tlog),
        "--out",
        p(&dir.path("run")),
    ]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert_eq!(dir.names(), vec!["run".to_owned(), "x.tlog".to_owned()]);
}
