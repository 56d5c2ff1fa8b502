//! The flight computer as a live process: `firetrack sil` against `firetrack simulate` on the
//! same run, over a lossy datalink with a failure, and `firetrack fly` alone against a test's
//! autopilot that goes silent and comes back, over UDP and over a serial line (a
//! pseudo-terminal).
#![cfg(unix)]

mod common;

use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{Scratch, firetrack, p};
use firetrack_sim::fly::telemetry::{Deframer, decode_frame};
use mavlink::MavHeader;
use mavlink::dialects::common::{LOCAL_POSITION_NED_DATA, MavCmd, MavMessage, VFR_HUD_DATA};
use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;
use serde_json::Value;

fn summary(dir: &std::path::Path) -> Value {
    serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap()
}

/// Runs `command` (`sil` or `simulate`) on three-zones with `extra` flags into `dir`.
fn run(command: &str, dir: &std::path::Path, extra: &[&str]) -> Value {
    let mut args = vec![command, "--scenario", "three-zones", "--no-plots", "--quiet", "--out", p(dir)];
    args.extend_from_slice(extra);
    let out = firetrack(&args);
    assert!(out.status.success(), "{command}: {}", String::from_utf8_lossy(&out.stderr));
    summary(dir)
}

#[test]
fn sil_flies_the_run_simulate_flies_over_real_sockets() {
    let scratch = Scratch::new("sil-vs-simulate");
    let flags = ["--uavs", "2", "--end-s", "1500", "--seed", "1"];
    let sil = run("sil", &scratch.path("sil"), &[&flags[..], &["--fly-logs"]].concat());
    let sim = run("simulate", &scratch.path("simulate"), &flags);
    let loop_ = &sil["in_the_loop"];
    assert_eq!(loop_["autopilot"], "px4");
    for u in loop_["uavs"].as_array().unwrap() {
        let ticks = u["ticks"].as_u64().unwrap();
        assert_eq!(ticks, 1201, "{u}");
        // Every frame the process sent was decoded by the mavlink crate, and equals what the
        // mirror's stream would send: the scores are the process's.
        assert_eq!(u["divergent_setpoint_ticks"], 0, "{u}");
        assert_eq!(u["divergent_message_ticks"], 0, "{u}");
        assert_eq!(u["autopilot"]["undecodable"], 0, "{u}");
        assert_eq!(u["autopilot"]["frames"], u["fly"]["frames_sent"], "{u}");
        assert_eq!(u["autopilot"]["setpoints"].as_u64().unwrap(), 4 * ticks, "{u}");
        // PX4 offboard: main mode 6 in custom_mode's third byte.
        assert_eq!(u["custom_mode"], 6 << 16, "{u}");
        // Stopped, each left its aircraft in PX4's Hold (auto main mode 4, loiter sub-mode 3).
        assert_eq!(u["custom_mode_after_stop"], (4 << 16) | (3 << 24), "{u}");
        assert_eq!(u["exit"], "exit status: 0", "{u}");
        assert_eq!(u["fly"]["ticks"].as_u64(), Some(ticks), "{u}");
        assert_eq!(u["fly"]["telemetry"]["undecodable"], 0, "{u}");
        // The datalink, process to process through the radio: every teammate message arrived.
        assert_eq!(u["fly"]["team"]["received"].as_u64(), Some(ticks - 1), "{u}");
        assert_eq!(u["fly"]["link_accepted"].as_u64(), Some(ticks - 1), "{u}");
        // Each process logged its own flight.
        let k = u["uav"].as_u64().unwrap();
        let log = std::fs::read(scratch.path("sil").join(format!("uav{k}.mcap"))).unwrap();
        let states = mcap::MessageStream::new(&log)
            .unwrap()
            .map(Result::unwrap)
            .filter(|m| m.channel.topic == format!("/uav{k}/state"))
            .count();
        assert_eq!(states as u64, ticks);
    }
    assert_eq!(sil["control_limit_violations"], 0);
    assert!(sil["min_separation_m"].as_f64().unwrap() >= 200.0, "{}", sil["min_separation_m"]);
    let fresh = |s: &Value| s["front_freshness"]["mean"].as_f64().unwrap();
    assert!((fresh(&sil) - fresh(&sim)).abs() <= 0.01, "freshness {} against {}", fresh(&sil), fresh(&sim));
    // simulate's own summary has no in_the_loop.
    assert!(sim.get("in_the_loop").is_none());
}

#[test]
fn a_lossy_datalink_and_a_failure_are_flown_through() {
    let scratch = Scratch::new("sil-lossy");
    let faults = scratch.path("faults.toml");
    std::fs::write(
        &faults,
        "[[faults.uav_failure]]\nuav = 2\nat_s = 600.0\n\n[faults.datalink]\ndrop_rate = 0.2\n",
    )
    .unwrap();
    let s = run(
        "sil",
        &scratch.path("out"),
        &["--uavs", "3", "--end-s", "900", "--autopilot", "ardupilot", "--faults", p(&faults)],
    );
    let link = &s["datalink"]["link"];
    let (addressed, dropped) = (link["addressed"].as_u64().unwrap(), link["dropped"].as_u64().unwrap());
    let share = dropped as f64 / addressed as f64;
    assert!((0.15..0.25).contains(&share), "{link}");
    let uavs = s["in_the_loop"]["uavs"].as_array().unwrap();
    assert_eq!(uavs[1]["failed"], true);
    for u in uavs {
        assert_eq!(u["divergent_setpoint_ticks"], 0, "{u}");
        // ArduPlane GUIDED.
        assert_eq!(u["custom_mode"], 15, "{u}");
        assert_eq!(u["custom_mode_after_stop"], 12, "{u}");
        assert_eq!(u["exit"], "exit status: 0", "{u}");
        // What the radio dropped never reached the process: it received fewer messages than
        // its teammates broadcast while it flew.
        let received = u["fly"]["team"]["received"].as_u64().unwrap();
        let ticks = u["ticks"].as_u64().unwrap();
        assert!(received < 2 * ticks, "{u}");
        assert_eq!(u["fly"]["link_accepted"].as_u64(), Some(received), "{u}");
    }
}

/// A `fly` process with `args` after `fly`, its output, and its ready line.
fn start_fly(args: &[&str]) -> (std::process::Child, std::io::BufReader<std::process::ChildStdout>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_firetrack"))
        .arg("fly")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut stdout = std::io::BufReader::new(child.stdout.take().unwrap());
    let mut ready = String::new();
    std::io::BufRead::read_line(&mut stdout, &mut ready).unwrap();
    (child, stdout, ready)
}

/// SIGINT to a `fly` process: it exits cleanly; its counts (its last line).
fn stop_fly(
    mut child: std::process::Child,
    mut stdout: std::io::BufReader<std::process::ChildStdout>,
) -> Value {
    kill(Pid::from_raw(child.id() as i32), Signal::SIGINT).unwrap();
    let status = child.wait().unwrap();
    assert!(status.success(), "{status}");
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut stdout, &mut rest).unwrap();
    serde_json::from_str(rest.lines().last().unwrap()).unwrap()
}

/// A mission key in a file only its user can read.
fn key_file(scratch: &Scratch) -> std::path::PathBuf {
    let key = scratch.path("mission.key");
    std::fs::write(&key, format!("{}\n", "ab".repeat(32))).unwrap();
    std::fs::set_permissions(&key, std::os::unix::fs::PermissionsExt::from_mode(0o600)).unwrap();
    key
}

/// A test's autopilot: system 1, talking to one `fly` process over UDP.
struct FakeAutopilot {
    socket: UdpSocket,
    fly: std::net::SocketAddr,
    sequence: u8,
    deframer: Deframer,
}

impl FakeAutopilot {
    fn send(&mut self, msgs: &[MavMessage]) {
        let mut bytes = Vec::new();
        for m in msgs {
            let h = MavHeader { system_id: 1, component_id: 1, sequence: self.sequence };
            self.sequence = self.sequence.wrapping_add(1);
            mavlink::write_v2_msg(&mut bytes, h, m).unwrap();
        }
        self.socket.send_to(&bytes, self.fly).unwrap();
    }

    fn sample(&mut self, ms: u32) {
        let hud = MavMessage::VFR_HUD(VFR_HUD_DATA { airspeed: 18.0, ..VFR_HUD_DATA::default() });
        let pos = MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
            time_boot_ms: ms,
            x: 4000.0 + 0.018 * ms as f32,
            y: 3000.0,
            z: -200.0,
            vx: 18.0,
            vy: 0.0,
            vz: 0.0,
        });
        self.send(&[hud, pos]);
    }

    /// Frames received for `wait`, decoded.
    fn listen(&mut self, wait: Duration) -> Vec<MavMessage> {
        let until = Instant::now() + wait;
        let mut out = Vec::new();
        let mut buf = [0u8; 4096];
        while Instant::now() < until {
            self.socket.set_read_timeout(Some(Duration::from_millis(10))).unwrap();
            if let Ok((n, _)) = self.socket.recv_from(&mut buf) {
                self.deframer.push(&buf[..n], &mut |frame, m| {
                    let (_, msg) = m.unwrap_or_else(|| panic!("undecodable frame {frame:?}"));
                    assert!(decode_frame(frame).is_some());
                    out.push(msg);
                });
            }
        }
        out
    }
}

fn is_mode(m: &MavMessage, main: f32, sub: f32) -> bool {
    matches!(m, MavMessage::COMMAND_LONG(c) if c.command == MavCmd::MAV_CMD_DO_SET_MODE && c.param2 == main && c.param3 == sub)
}

fn setpoints(msgs: &[MavMessage]) -> usize {
    msgs.iter().filter(|m| matches!(m, MavMessage::SET_POSITION_TARGET_LOCAL_NED(_))).count()
}

#[test]
fn fly_holds_then_asks_for_loiter_when_telemetry_stops_and_streams_again_when_it_returns() {
    let scratch = Scratch::new("fly-failsafe");
    let key = key_file(&scratch);
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let autopilot = format!("udpout:{}", socket.local_addr().unwrap());
    let log = scratch.path("fly.mcap");
    let (child, stdout, ready) = start_fly(&[
        "--scenario",
        "three-zones",
        "--uav",
        "1",
        "--key-file",
        p(&key),
        "--autopilot",
        &autopilot,
        "--camera",
        "udpin:127.0.0.1:0",
        "--datalink-bind",
        "127.0.0.1:0",
        "--log",
        p(&log),
    ]);
    let fly = ready.split_whitespace().find_map(|w| w.strip_prefix("autopilot=")).unwrap().parse().unwrap();
    let mut ap = FakeAutopilot { socket, fly, sequence: 0, deframer: Deframer::default() };
    // Four seconds of telemetry at 4 Hz, four ticks: four ticks' setpoints (4 Hz) come back.
    let mut heard = Vec::new();
    for k in 0..16 {
        ap.sample(250 * k);
        heard.extend(ap.listen(Duration::from_millis(250)));
    }
    assert!(setpoints(&heard) >= 13, "{heard:?}");
    assert!(
        heard.iter().any(|m| is_mode(m, 6.0, 0.0)),
        "offboard requested after 2 s of stream: {:?}",
        heard.iter().filter(|m| matches!(m, MavMessage::COMMAND_LONG(_))).collect::<Vec<_>>()
    );
    // Silence: the last setpoint is held (after 1 s), then PX4's Hold is asked for (after 3 s).
    let silent = ap.listen(Duration::from_millis(4500));
    let loiter = silent.iter().position(|m| is_mode(m, 4.0, 3.0)).expect("a loiter request");
    assert!(setpoints(&silent[..loiter]) >= 4, "held setpoints before the loiter request: {silent:?}");
    assert_eq!(setpoints(&silent[loiter..]), 0, "no setpoints once loitering");
    // Telemetry back: the stream resumes, and offboard is asked for again after 2 s of it.
    let mut back = Vec::new();
    for k in 16..32 {
        ap.sample(250 * k + 6000);
        back.extend(ap.listen(Duration::from_millis(250)));
    }
    assert!(setpoints(&back) >= 13 && back.iter().any(|m| is_mode(m, 6.0, 0.0)), "{back:?}");
    let counts = stop_fly(child, stdout);
    // Stopped while guiding: it left the aircraft loitering.
    let last = ap.listen(Duration::from_millis(100));
    assert!(last.last().is_some_and(|m| is_mode(m, 4.0, 3.0)), "{last:?}");
    assert_eq!(counts["ticks"], 8, "{counts}");
    assert_eq!(counts["recoveries"], 1, "{counts}");
    assert!(counts["loiter_requests"].as_u64().unwrap() >= 2, "{counts}");
    assert!(counts["held_setpoints"].as_u64().unwrap() >= 4, "{counts}");
    // The log was finished on SIGINT: it reads back, a state per tick.
    let log = std::fs::read(&log).unwrap();
    let states = mcap::MessageStream::new(&log)
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.channel.topic == "/uav1/state")
        .count();
    assert_eq!(states, 8);
}

#[test]
fn fly_refuses_a_bad_key_file_and_a_uav_outside_the_team() {
    let scratch = Scratch::new("fly-key");
    let key = scratch.path("short.key");
    std::fs::write(&key, "abcd\n").unwrap();
    let args = |k: &str| {
        vec![
            "fly".to_owned(),
            "--scenario".into(),
            "three-zones".into(),
            "--uav".into(),
            "1".into(),
            "--key-file".into(),
            k.to_owned(),
            "--autopilot".into(),
            "udpout:127.0.0.1:9".into(),
            "--camera".into(),
            "udpin:127.0.0.1:0".into(),
            "--datalink-bind".into(),
            "127.0.0.1:0".into(),
        ]
    };
    let out = firetrack(&args(p(&key)));
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("short.key: expected 64 hex digits (or 32 raw bytes), found 4 characters"), "{err}");
    let mut bad_uav = args(p(&key));
    bad_uav[4] = "0".into();
    std::fs::write(&key, "cd".repeat(32)).unwrap();
    let out = firetrack(&bad_uav);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--uav 0: the team has UAVs 1 to 2"), "{err}");
}

#[test]
fn fly_flies_over_a_serial_link() {
    use serialport::SerialPort as _;
    use std::io::{Read as _, Write as _};
    let scratch = Scratch::new("fly-serial");
    let key = key_file(&scratch);
    // A pseudo-terminal stands in for the autopilot's UART: `fly` opens its far end by name.
    let (mut autopilot, port) = serialport::TTYPort::pair().unwrap();
    let serial = format!("serial:{}:921600", port.name().unwrap());
    autopilot.set_timeout(Duration::from_millis(10)).unwrap();
    let (child, stdout, ready) = start_fly(&[
        "--scenario",
        "three-zones",
        "--uav",
        "2",
        "--key-file",
        p(&key),
        "--autopilot",
        &serial,
        "--autopilot-kind",
        "ardupilot",
        "--camera",
        "udpin:127.0.0.1:0",
        "--datalink-bind",
        "127.0.0.1:0",
    ]);
    assert!(ready.starts_with("ready autopilot=- "), "{ready}");
    let mut deframer = Deframer::default();
    let mut attitude_targets = 0;
    let mut sequence = 0u8;
    for k in 0..12u32 {
        let mut bytes = Vec::new();
        let hud = MavMessage::VFR_HUD(VFR_HUD_DATA { airspeed: 16.0, ..VFR_HUD_DATA::default() });
        let pos = MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
            time_boot_ms: 250 * k,
            x: 2000.0,
            y: 1000.0 + 4.0 * k as f32,
            z: -200.0,
            vx: 0.0,
            vy: 16.0,
            vz: 0.0,
        });
        for m in [hud, pos] {
            let h = MavHeader { system_id: 2, component_id: 1, sequence };
            sequence = sequence.wrapping_add(1);
            mavlink::write_v2_msg(&mut bytes, h, &m).unwrap();
        }
        // In two pieces, as a UART may deliver a frame.
        let (a, b) = bytes.split_at(bytes.len() / 2);
        autopilot.write_all(a).unwrap();
        std::thread::sleep(Duration::from_millis(5));
        autopilot.write_all(b).unwrap();
        let until = Instant::now() + Duration::from_millis(250);
        let mut buf = [0u8; 1024];
        while Instant::now() < until {
            if let Ok(n) = autopilot.read(&mut buf) {
                deframer.push(&buf[..n], &mut |_, m| {
                    let (h, msg) = m.expect("decodes");
                    assert_eq!((h.system_id, h.component_id), (2, 191));
                    attitude_targets += usize::from(matches!(msg, MavMessage::SET_ATTITUDE_TARGET(_)));
                });
            }
        }
    }
    // Three ticks (at 0, 1 and 2 s) of four setpoints each, less what is still due.
    assert!(attitude_targets >= 9, "{attitude_targets}");
    let counts = stop_fly(child, stdout);
    assert_eq!(counts["ticks"], 3, "{counts}");
    assert_eq!(counts["telemetry"]["undecodable"], 0, "{counts}");
}
