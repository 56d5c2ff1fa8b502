//! The parity sequence's results on aarch64 and armv7 Linux (static builds run under
//! qemu-user) are the host's, bit for bit: `core` computes the same on every architecture it
//! runs on, not only on the host and the Cortex-M4F/M7.
//!
//! Needs the `aarch64-unknown-linux-musl` and `armv7-unknown-linux-gnueabihf` targets, the
//! `arm-linux-gnueabihf-gcc` linker with its static glibc, and `qemu-aarch64` / `qemu-arm`
//! (`scripts/test` installs them). Skipped only when `FIRETRACK_SKIP_CROSS=1` is set, and then
//! it says so.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A Linux target, how to link it statically, and the qemu-user that runs it.
struct Cross {
    target: &'static str,
    linker: &'static str,
    rustflags: &'static str,
    qemu: &'static str,
}

const TARGETS: [Cross; 2] = [
    // rust-lld against the target's own musl: no cross compiler needed.
    Cross { target: "aarch64-unknown-linux-musl", linker: "rust-lld", rustflags: "", qemu: "qemu-aarch64" },
    Cross {
        target: "armv7-unknown-linux-gnueabihf",
        linker: "arm-linux-gnueabihf-gcc",
        rustflags: "-C target-feature=+crt-static",
        qemu: "qemu-arm",
    },
];

/// Builds the `parity` binary for `cross` and returns the binary.
fn build_parity(cross: &Cross) -> PathBuf {
    let target = cross.target;
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
    let var = |what: &str| format!("CARGO_TARGET_{}_{what}", target.to_uppercase().replace('-', "_"));
    let status = Command::new(cargo)
        .args(["build", "--release", "--locked", "--bin", "parity", "--target", target, "--manifest-path"])
        .arg(&manifest)
        .env(var("LINKER"), cross.linker)
        .env(var("RUSTFLAGS"), cross.rustflags)
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .status()
        .expect("cannot run cargo to cross-build the parity binary");
    assert!(status.success(), "cross build for {target} failed: {status}");
    let target_dir = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target"));
    target_dir.join(target).join("release/parity")
}

#[test]
fn parity_results_are_bit_identical_on_aarch64_and_armv7() {
    if std::env::var_os("FIRETRACK_SKIP_CROSS").is_some_and(|v| v == "1") {
        eprintln!("SKIPPED: FIRETRACK_SKIP_CROSS=1");
        return;
    }
    let mut host = String::new();
    firetrack_tests::parity::run(&mut host).expect("the parity sequence failed on the host");
    assert!(host.lines().count() > 50, "the parity sequence printed too little:\n{host}");
    for cross in &TARGETS {
        let (target, qemu) = (cross.target, cross.qemu);
        let binary = build_parity(cross);
        let out = Command::new(qemu)
            .arg(&binary)
            .output()
            .unwrap_or_else(|e| panic!("cannot run {qemu} (scripts/test installs qemu-user): {e}"));
        assert!(out.status.success(), "{target}: {}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8(out.stdout).expect("parity output is UTF-8");
        let differ: Vec<_> = host.lines().zip(text.lines()).filter(|(a, b)| a != b).take(3).collect();
        assert!(
            text == host,
            "{target}: {} of {} lines differ (host {}, {target} {}); first: {differ:?}",
            host.lines().zip(text.lines()).filter(|(a, b)| a != b).count(),
            host.lines().count(),
            host.lines().count(),
            text.lines().count()
        );
    }
}
