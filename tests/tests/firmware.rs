//! Builds `firmware-example` for the Cortex-M4F, runs it under `qemu-system-arm`, and checks
//! that every result it prints is bit-identical to the host's for the same inputs, that it
//! exits 0, and that its instruction counts repeat exactly from run to run.
//!
//! Needs the `thumbv7em-none-eabihf` target and `qemu-system-arm` (`scripts/test` installs
//! both). Skipped only when `FIRETRACK_SKIP_FIRMWARE=1` is set, and then it says so.

mod common;

use common::seen_runs;
use firetrack_core::Vec2;
use firetrack_core::config::PredictorKind;
use firetrack_core::cost::{MAX_OBSTACLE_VERTICES, Obstacle};
use firetrack_core::link::{Key, Message};
use firetrack_core::map::{Ground, Line};
use firetrack_core::record::{Header, Writer, fingerprint};
use firetrack_core::tracker::{CameraFrame, Member, Mode, TickInput, Tracker};
use firetrack_core::uav::{Model, State};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const QEMU_TIMEOUT: Duration = Duration::from_secs(60);

fn firmware_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../firmware-example")
}

/// The recordings' last tick (exclusive), s; they start at 300 s.
const TICKS_END: u32 = 480;

/// What [`golden_recording`] recorded and saw.
struct Recorded {
    bytes: Vec<u8>,
    modes: Vec<Mode>,
    /// VFL-FE ran.
    reduced: bool,
    /// Points the advances moved after the first span (from 400 s).
    moved_late: u32,
    /// The setpoint streams' report.
    setpoints: String,
}

/// Flies one tracker with predictor `kind` for 180 s against a growing fire (a ring of 1.5 km,
/// so the map exceeds VFL-FE's trigger) with a scripted teammate on the datalink and an
/// obstacle dropped ahead of the UAV, and records every tick. Covers the nearest-target mode
/// (it starts 1 km out), the obstacle reflex, VFL-FE, and with the network the retraining due
/// at 300 s (started at 400 s, once a span of history exists; under partial observation it
/// finds too few pairs and ends as `TooFewPairs`, after its pairing slice).
fn golden_recording(kind: PredictorKind) -> Recorded {
    let cfg = firetrack_tests::replay::config(kind);
    let key = Key::new(&firetrack_tests::link::REPLAY_KEY);
    let member = Member { id: 0, team_size: 2 };
    let mut tracker = Box::new(Tracker::<1024, 3>::new(&cfg, &key, member, 2024).unwrap());
    let model = Model::new(cfg.uav.limits, cfg.uav.dt_s).unwrap();
    let fp = cfg.camera.footprint().unwrap();
    let mut buf = vec![0u8; 16 << 20];
    let header = Header { member, config: fingerprint(&cfg), seed: 2024, key_id: key.id() };
    let mut w = Writer::new(&mut buf, &header);
    let centre = Vec2::new(3000.0, 3000.0);
    let truth = |t: f32| -> Vec<Vec2> {
        (0..400)
            .map(|i| {
                let a = i as f32 / 400.0 * std::f32::consts::TAU;
                let r = 1500.0 + 0.8 * (t - 300.0) + 40.0 * (3.0 * a).sin();
                centre + Vec2::new(r * a.cos(), r * a.sin())
            })
            .collect()
    };
    let mut state = State { position: Vec2::new(3000.0, 5600.0), speed_m_s: 18.0, heading_rad: 0.0 };
    let mut modes = Vec::new();
    let (mut reduced, mut moved_late) = (false, 0u32);
    let mut obstacle = None;
    let mut setpoints = firetrack_tests::setpoints::Setpoints::default();
    for t in 300..TICKS_END {
        let now = t as f32;
        let ring = truth(now);
        let view = fp.at(&state);
        let runs = seen_runs(&ring, &view);
        let lines: Vec<Line<'_>> = runs.iter().map(|r| Line { points: r, closed: false }).collect();
        // A teammate circling over the front on the far side, broadcasting what it sees.
        let a = now * 0.01;
        // It joins the front at 340 s: until then nobody sees fire (the nearest-target mode).
        let r_mate = 1500.0 + 0.8 * (now - 300.0) + if t < 340 { 900.0 } else { 0.0 };
        let mate = State {
            position: centre + Vec2::new(-r_mate * a.cos(), -r_mate * a.sin()),
            speed_m_s: 16.0,
            heading_rad: a - std::f32::consts::FRAC_PI_2,
        };
        let mut msg = Message::new(1, t, t * 1000, mate);
        for run in seen_runs(&ring, &fp.at(&mate)) {
            msg.push_line(&run, false);
        }
        msg.plan_len = 10;
        for (j, p) in msg.plan.iter_mut().take(10).enumerate() {
            *p = mate.position + Vec2::new(16.0 * j as f32, 0.0);
        }
        let messages = [msg.encode(&key)];
        if t == 420 {
            let ahead = view.to_ground(Vec2::new(80.0, 0.0));
            let mut vertices = [Vec2::ZERO; MAX_OBSTACLE_VERTICES];
            vertices[..3].copy_from_slice(&[
                ahead,
                ahead + Vec2::new(60.0, 10.0),
                ahead + Vec2::new(20.0, 60.0),
            ]);
            obstacle = Some(Obstacle { vertices, len: 3 });
        }
        let obstacles: Vec<Obstacle> = obstacle.filter(|_| (420..430).contains(&t)).into_iter().collect();
        let initial = [&ring[..]];
        let input = TickInput {
            now_s: now,
            state,
            camera: Some(CameraFrame { seen: &lines, obstacles: &obstacles, ground: Ground::Unburned }),
            messages: &messages,
            initial_front: (t == 300).then_some(&initial[..]),
        };
        let out = tracker.step(&input).unwrap();
        // Every teammate message is authenticated and taken.
        assert_eq!(out.report.link.accepted, t - 299, "tick {t}: {:?}", out.report.link);
        w.push(&input, &out);
        setpoints.tick(now, cfg.uav.dt_s, &state, out.control);
        modes.push(out.report.mode);
        reduced |= out.report.reduced;
        if t >= 400 {
            moved_late += out.report.advance.map_or(0, |a| a.moved);
        }
        state = model.step(&state, out.control).unwrap();
    }
    assert!(!w.overflowed());
    let len = w.len();
    buf.truncate(len);
    let mut expected_setpoints = String::new();
    setpoints.report(&mut expected_setpoints).unwrap();
    Recorded { bytes: buf, modes, reduced, moved_late, setpoints: expected_setpoints }
}

/// The firmware builds: QEMU's boards, and the real boards' layouts, which are only linked.
#[derive(Clone, Copy, Debug)]
enum Board {
    /// MPS2-AN386, Cortex-M4F (the default build of `.cargo/config.toml`).
    M4,
    /// MPS2-AN500, Cortex-M7 (same target, `-C target-cpu=cortex-m7`).
    M7,
    /// MPS2-AN386 with the compact capacities (feature `compact`).
    Compact,
    /// MPS2-AN386 replaying a recording made with the on-board extrapolation (feature
    /// `extrapolation`).
    Extrapolation,
    /// A real board (its `firmware-example` feature), a Cortex-M7 or the M4F STM32F405.
    Real(&'static str),
}

impl Board {
    fn qemu(self) -> [&'static str; 4] {
        match self {
            Board::M4 | Board::Compact | Board::Extrapolation | Board::Real(_) => {
                ["-cpu", "cortex-m4", "-machine", "mps2-an386"]
            }
            Board::M7 => ["-cpu", "cortex-m7", "-machine", "mps2-an500"],
        }
    }

    fn is_m7(self) -> bool {
        matches!(self, Board::M7 | Board::Real("stm32h743" | "stm32f765"))
    }
}

/// Builds the firmware (release) into its own target directory and returns the ELF.
fn build_firmware(recording: &Path, board: Board) -> PathBuf {
    let dir = firmware_dir();
    let target_dir = dir.join(match board {
        Board::M4 => "target",
        Board::M7 => "target-m7",
        Board::Compact => "target-compact",
        Board::Extrapolation => "target-extrapolation",
        Board::Real(_) if board.is_m7() => "target-boards-m7",
        Board::Real(_) => "target-boards",
    });
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    // Cargo finds `.cargo/config.toml` (target, rustflags) from the working directory.
    let mut cmd = Command::new(cargo);
    cmd.current_dir(&dir)
        .args(["build", "--release", "--locked"])
        .env("CARGO_TARGET_DIR", &target_dir)
        .env("FIRETRACK_RECORDING", recording)
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .env_remove("CARGO_BUILD_TARGET");
    match board {
        Board::Compact => {
            cmd.args(["--features", "compact"]);
        }
        Board::Extrapolation => {
            cmd.args(["--features", "extrapolation"]);
        }
        Board::Real(feature) => {
            cmd.args(["--features", feature]);
        }
        Board::M4 | Board::M7 => {}
    }
    if board.is_m7() {
        // RUSTFLAGS replaces the config's rustflags: repeat the linker script.
        cmd.env("RUSTFLAGS", "-C link-arg=-Tlink.x -C target-cpu=cortex-m7");
    }
    let status = cmd.status().expect("cannot run cargo to build the firmware");
    assert!(status.success(), "firmware build failed: {status}");
    target_dir.join("thumbv7em-none-eabihf/release/firetrack-firmware-example")
}

/// Runs the ELF under QEMU (MPS2-AN386, -icount shift=0) and returns (exit code, stdout).
fn run_qemu(elf: &Path, board: Board) -> (i32, String) {
    let out_path = std::env::temp_dir().join(format!("firetrack-fw-{}.out", std::process::id()));
    // Output goes to a file: QEMU's semihosting write retries forever on a closed pipe.
    let out_file = std::fs::File::create(&out_path).expect("cannot create the QEMU output file");
    let mut child = Command::new("qemu-system-arm")
        .args(board.qemu())
        .arg("-nographic")
        .args(["-semihosting-config", "enable=on,target=native", "-icount", "shift=0", "-kernel"])
        .arg(elf)
        .stdin(Stdio::null())
        .stdout(out_file)
        .stderr(Stdio::inherit())
        .spawn()
        .expect("cannot start qemu-system-arm (scripts/test installs it: apt-get install qemu-system-arm)");
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("cannot wait for QEMU") {
            break status;
        }
        if start.elapsed() > QEMU_TIMEOUT {
            let _ = child.kill();
            panic!("QEMU did not finish within {QEMU_TIMEOUT:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let text = std::fs::read_to_string(&out_path).expect("cannot read the QEMU output");
    let _ = std::fs::remove_file(&out_path);
    (status.code().unwrap_or(-1), text)
}

fn host_results() -> String {
    let mut s = String::new();
    firetrack_tests::parity::run(&mut s).unwrap();
    s
}

/// The lines from the first result to `end`, inclusive.
fn results(text: &str) -> Vec<&str> {
    let lines: Vec<&str> = text.lines().collect();
    let first = lines.iter().position(|l| l.starts_with("math ")).expect("no results in the firmware output");
    let end = lines.iter().position(|l| *l == "end").expect("firmware output has no `end` line");
    lines[first..=end].to_vec()
}

/// The firmware's `memory flash_bytes …` line.
fn memory_line(out: &str) -> &str {
    out.lines()
        .find(|l| l.starts_with("memory flash_bytes"))
        .unwrap_or_else(|| panic!("no memory line:\n{out}"))
}

/// A number of the firmware's `memory flash_bytes …` line.
fn memory_field(out: &str, what: &str) -> usize {
    let memory = memory_line(out);
    value_after(memory, what)
        .first()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no {what}: {memory}"))
}

fn value_after<'a>(text: &'a str, key: &str) -> Vec<&'a str> {
    text.lines()
        .filter_map(|l| {
            let mut words = l.split_whitespace();
            while let Some(w) = words.next() {
                if w == key {
                    return words.next();
                }
            }
            None
        })
        .collect()
}

#[test]
fn firmware_matches_host_bit_for_bit_with_repeatable_counts() {
    if std::env::var_os("FIRETRACK_SKIP_FIRMWARE").is_some_and(|v| v == "1") {
        eprintln!("SKIPPED: FIRETRACK_SKIP_FIRMWARE=1");
        return;
    }
    let Recorded { bytes: recording, modes, reduced, setpoints: expected_setpoints, .. } =
        golden_recording(PredictorKind::Network);
    assert!(modes.contains(&Mode::Nearest) && modes.contains(&Mode::Reflex) && modes.contains(&Mode::Track));
    assert!(reduced, "the recording never ran VFL-FE");
    let rec_path = firmware_dir().join("target/recording.bin");
    std::fs::create_dir_all(rec_path.parent().unwrap()).unwrap();
    std::fs::write(&rec_path, &recording).unwrap();
    let elf = build_firmware(&rec_path, Board::M4);
    let (code, first) = run_qemu(&elf, Board::M4);
    assert_eq!(code, 0, "firmware exited with {code}; output:\n{first}");
    assert!(first.lines().any(|l| l == "done"), "firmware did not finish:\n{first}");

    let host = host_results();
    let host_lines: Vec<&str> = host.lines().collect();
    let target_lines = results(&first);
    let mismatches: Vec<_> =
        host_lines.iter().zip(&target_lines).enumerate().filter(|(_, (h, t))| h != t).collect();
    assert!(
        mismatches.is_empty() && host_lines.len() == target_lines.len(),
        "{} of {} lines differ (host {} lines, firmware {}); first: {:?}",
        mismatches.len(),
        host_lines.len(),
        host_lines.len(),
        target_lines.len(),
        mismatches.first()
    );
    // The sequence exercised what it claims: rejections, clamping and both footprints.
    assert!(host_lines.iter().filter(|l| l.starts_with("reject ")).count() >= 5);
    assert!(host_lines.iter().filter(|l| l.starts_with("fov ")).count() == 2 * 240);
    assert_eq!(host_lines.iter().filter(|l| l.starts_with("plan ") && !l.contains("error")).count(), 6);

    let steps = value_after(&first, "uav_step_instructions");
    assert_eq!(steps.len(), 5, "{first}");
    assert!(steps.iter().all(|s| *s == steps[0]), "one step's count varies within a run: {steps:?}");
    let count: u32 = steps[0].parse().unwrap();
    assert!(count > 0 && count < 2_000, "one UAV step took {count} instructions");

    // Planning: 300 targets, a teammate, an obstacle, H = 10, constant work. Within the
    // budget (20 M instructions on the M4F), and the same work whatever the warm start.
    let plans: Vec<u64> = first
        .lines()
        .filter_map(|l| l.strip_prefix("timing plan_step_instructions "))
        .filter_map(|rest| rest.split_whitespace().nth(1)?.parse().ok())
        .collect();
    assert_eq!(plans.len(), firetrack_tests::parity::PLAN_TICKS as usize, "{first}");
    let (lo, hi) = (*plans.iter().min().unwrap(), *plans.iter().max().unwrap());
    assert!(hi <= 20_000_000, "planning step took {hi} instructions");
    assert!(hi as f64 / lo as f64 <= 1.01, "planning steps vary: {lo}..{hi}");

    // Sealing and checking one full message (HMAC-SHA256 over 552 bytes, CRC-32 over 568).
    let link = |t: &str, what: &str| -> u32 {
        value_after(t, what).first().and_then(|v| v.parse().ok()).unwrap_or_else(|| panic!("no {what}: {t}"))
    };
    for what in ["link_seal_instructions", "link_check_instructions", "link_check_forged_instructions"] {
        let n = link(&first, what);
        assert!(n > 1_000 && n < 500_000, "{what} {n}");
    }
    assert!(
        link(&first, "link_check_corrupt_instructions") < link(&first, "link_check_forged_instructions") / 4
    );

    let (code, second) = run_qemu(&elf, Board::M4);
    assert_eq!(code, 0);
    for what in ["link_seal_instructions", "link_check_instructions", "link_check_forged_instructions"] {
        assert_eq!(link(&first, what), link(&second, what), "{what} differs between runs");
    }
    assert_eq!(
        value_after(&first, "uav_step_instructions"),
        value_after(&second, "uav_step_instructions"),
        "instruction count differs between runs"
    );
    assert_eq!(
        value_after(&first, "uav_1000_steps_instructions"),
        value_after(&second, "uav_1000_steps_instructions")
    );
    // The full tracker, replayed from the host's recording: every output bit-identical.
    let replayed = first.lines().find(|l| l.starts_with("replay ticks")).unwrap_or_else(|| panic!("{first}"));
    assert_eq!(replayed, format!("replay ticks {} mismatches 0", TICKS_END - 300), "{first}");
    // The tracker lives in static RAM, built in place: a tick's own stack and the whole
    // example's memory stay within the M4F budget (64 KiB, and 256 KiB with the statics).
    let (memory, field) = (memory_line(&first), |what| memory_field(&first, what));
    assert!(field("tick_stack_bytes") <= 64 * 1024, "{memory}");
    assert!(field("static_ram_bytes") + field("stack_bytes") <= 256 * 1024, "{memory}");
    // Retraining runs in flight, and no slice exceeds its budget.
    let training =
        first.lines().find(|l| l.starts_with("replay_training")).unwrap_or_else(|| panic!("{first}"));
    let fields: Vec<u32> = training.split_whitespace().filter_map(|w| w.parse().ok()).collect();
    let [ticks, most] = fields[..] else { panic!("{training}") };
    assert!(ticks > 0, "no tick trained: {training}");
    assert!(most <= firetrack_core::tracker::TRAIN_BUDGET, "{training}");
    // The setpoints it would stream to PX4 and ArduPlane: the host's, byte for byte.
    let streamed = first.lines().find(|l| l.starts_with("setpoints ")).unwrap_or_else(|| panic!("{first}"));
    assert_eq!(streamed, expected_setpoints.trim_end(), "setpoint frames differ from the host's");
    assert!(expected_setpoints.contains("refused 0") && !expected_setpoints.contains("frames 0 "));
    let plan_counts = |t: &str| {
        t.lines().filter(|l| l.starts_with("timing plan_step")).map(String::from).collect::<Vec<_>>()
    };
    assert_eq!(plan_counts(&first), plan_counts(&second), "planning counts differ between runs");
    let reported = |t: &str| {
        t.lines()
            .filter(|l| ["timing ", "memory ", "replay", "setpoints "].iter().any(|p| l.starts_with(p)))
            .map(String::from)
            .collect::<Vec<_>>()
    };
    for line in reported(&first) {
        println!("m4 {line}");
    }

    // The Cortex-M7 build computes the same bits.
    let elf7 = build_firmware(&rec_path, Board::M7);
    let (code, m7) = run_qemu(&elf7, Board::M7);
    assert_eq!(code, 0, "M7 firmware exited with {code}; output:\n{m7}");
    assert_eq!(results(&m7), target_lines, "M7 results differ from the M4F's");
    let replayed = m7.lines().find(|l| l.starts_with("replay ticks")).unwrap_or_else(|| panic!("{m7}"));
    assert_eq!(replayed, format!("replay ticks {} mismatches 0", TICKS_END - 300), "M7: {m7}");
    assert!(m7.lines().any(|l| l == streamed), "M7 setpoints differ: {m7}");
    for line in reported(&m7) {
        println!("m7 {line}");
    }
}

/// The real boards' memory layouts link with the replaying tracker in them (a section that
/// does not fit fails the link), and the compact preset, replayed under QEMU, needs at most
/// 160 KiB for the tracker and a tick's stack together.
#[test]
fn board_layouts_link_and_the_compact_tracker_fits_160_kib() {
    if std::env::var_os("FIRETRACK_SKIP_FIRMWARE").is_some_and(|v| v == "1") {
        eprintln!("SKIPPED: FIRETRACK_SKIP_FIRMWARE=1");
        return;
    }
    let recording = golden_recording(PredictorKind::Network).bytes;
    let rec_path = firmware_dir().join("target-boards-recording.bin");
    std::fs::write(&rec_path, &recording).unwrap();
    for feature in ["stm32h743", "stm32f765", "stm32f405"] {
        let elf = build_firmware(&rec_path, Board::Real(feature));
        assert!(elf.is_file(), "{feature}: no ELF at {}", elf.display());
    }
    let elf = build_firmware(&rec_path, Board::Compact);
    let (code, out) = run_qemu(&elf, Board::Compact);
    assert_eq!(code, 0, "compact firmware exited with {code}; output:\n{out}");
    let (memory, field) = (memory_line(&out), |what| memory_field(&out, what));
    assert!(field("static_ram_bytes") + field("tick_stack_bytes") <= 160 * 1024, "{memory}");
    // On the STM32F405 the whole example's stack lives in the 64 KiB CCM: keep 4 KiB spare.
    assert!(field("stack_bytes") <= 60 * 1024, "{memory}");
    // The recording never fills 512 points or pairs, so the compact tracker flies it alike.
    let replayed = out.lines().find(|l| l.starts_with("replay ticks")).unwrap_or_else(|| panic!("{out}"));
    assert_eq!(replayed, format!("replay ticks {} mismatches 0", TICKS_END - 300), "{out}");
    for line in out.lines().filter(|l| l.starts_with("memory ") || l.starts_with("replay_instructions")) {
        println!("compact {line}");
    }
}

/// The tracker flying the on-board extrapolation (`predictor.kind = "extrapolation"`) replays
/// its recording bit for bit on the M4F, never trains, and its ticks (the every-Δk advance
/// with a nearest-point search per unobserved point among them) stay within the budgets.
#[test]
fn the_extrapolating_tracker_replays_bit_for_bit_and_never_trains() {
    if std::env::var_os("FIRETRACK_SKIP_FIRMWARE").is_some_and(|v| v == "1") {
        eprintln!("SKIPPED: FIRETRACK_SKIP_FIRMWARE=1");
        return;
    }
    let recorded = golden_recording(PredictorKind::Extrapolation);
    // From 400 s the history holds a belief one span back, and points move from it.
    assert!(recorded.moved_late > 0, "the extrapolation moved no point");
    let rec_path = firmware_dir().join("target-extrapolation-recording.bin");
    std::fs::write(&rec_path, &recorded.bytes).unwrap();
    let elf = build_firmware(&rec_path, Board::Extrapolation);
    let (code, out) = run_qemu(&elf, Board::Extrapolation);
    assert_eq!(code, 0, "firmware exited with {code}; output:\n{out}");
    let replayed = out.lines().find(|l| l.starts_with("replay ticks")).unwrap_or_else(|| panic!("{out}"));
    assert_eq!(replayed, format!("replay ticks {} mismatches 0", TICKS_END - 300), "{out}");
    let training = out.lines().find(|l| l.starts_with("replay_training")).unwrap_or_else(|| panic!("{out}"));
    assert_eq!(training, "replay_training ticks 0 most_gradients 0", "{out}");
    let (memory, field) = (memory_line(&out), |what| memory_field(&out, what));
    assert!(field("tick_stack_bytes") <= 64 * 1024, "{memory}");
    assert!(field("static_ram_bytes") + field("stack_bytes") <= 256 * 1024, "{memory}");
    let worst = value_after(&out, "max").iter().filter_map(|v| v.parse::<u64>().ok()).max().unwrap_or(0);
    assert!(worst > 0 && worst <= 20_000_000, "a tick took {worst} instructions:\n{out}");
    for line in out.lines().filter(|l| l.starts_with("memory ") || l.starts_with("replay")) {
        println!("extrapolation {line}");
    }
}
