//! Builds `firmware-example` for the Cortex-M4F, runs it under `qemu-system-arm`, and checks
//! that every result it prints is bit-identical to the host's for the same inputs, that it
//! exits 0, and that its instruction counts repeat exactly from run to run.
//!
//! Needs the `thumbv7em-none-eabihf` target and `qemu-system-arm` (`scripts/test` installs
//! both). Skipped only when `FIRETRACK_SKIP_FIRMWARE=1` is set, and then it says so.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const QEMU_TIMEOUT: Duration = Duration::from_secs(60);

fn firmware_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../firmware-example")
}

/// Builds the firmware (release) into its own target directory and returns the ELF.
fn build_firmware() -> PathBuf {
    let dir = firmware_dir();
    let target_dir = dir.join("target");
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    // Cargo finds `.cargo/config.toml` (target, rustflags) from the working directory.
    let status = Command::new(cargo)
        .current_dir(&dir)
        .args(["build", "--release", "--locked"])
        .env("CARGO_TARGET_DIR", &target_dir)
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .env_remove("CARGO_BUILD_TARGET")
        .status()
        .expect("cannot run cargo to build the firmware");
    assert!(status.success(), "firmware build failed: {status}");
    target_dir.join("thumbv7em-none-eabihf/release/firetrack-firmware-example")
}

/// Runs the ELF under QEMU (MPS2-AN386, -icount shift=0) and returns (exit code, stdout).
fn run_qemu(elf: &Path) -> (i32, String) {
    let out_path = std::env::temp_dir().join(format!("firetrack-fw-{}.out", std::process::id()));
    // Output goes to a file: QEMU's semihosting write retries forever on a closed pipe.
    let out_file = std::fs::File::create(&out_path).expect("cannot create the QEMU output file");
    let mut child = Command::new("qemu-system-arm")
        .args(["-cpu", "cortex-m4", "-machine", "mps2-an386", "-nographic"])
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
    let elf = build_firmware();
    let (code, first) = run_qemu(&elf);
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

    let (code, second) = run_qemu(&elf);
    assert_eq!(code, 0);
    assert_eq!(
        value_after(&first, "uav_step_instructions"),
        value_after(&second, "uav_step_instructions"),
        "instruction count differs between runs"
    );
    assert_eq!(
        value_after(&first, "uav_1000_steps_instructions"),
        value_after(&second, "uav_1000_steps_instructions")
    );
    for line in first.lines().filter(|l| l.starts_with("timing ") || l.starts_with("memory ")) {
        println!("{line}");
    }
}
