//! Puts the board's memory layout (`boards/<board>.x`: the board feature's, else QEMU's MPS2)
//! where `cortex-m-rt`'s `link.x` finds it as `memory.x`, and the tracker recording to replay
//! (`FIRETRACK_RECORDING`, a file written by the host; empty when unset) where
//! `include_bytes!` finds it.

use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap_or_default());
    let board = ["stm32h743", "stm32f765", "stm32f405"]
        .into_iter()
        .find(|b| env::var_os(format!("CARGO_FEATURE_{}", b.to_uppercase())).is_some())
        .unwrap_or("mps2");
    let layout = PathBuf::from("boards").join(format!("{board}.x"));
    if let Err(e) = fs::copy(&layout, out.join("memory.x")) {
        println!("cargo::error=cannot copy {} to {}: {e}", layout.display(), out.display());
    }
    println!("cargo::rustc-link-search={}", out.display());
    println!("cargo::rerun-if-changed=boards");

    println!("cargo::rerun-if-env-changed=FIRETRACK_RECORDING");
    let dst = out.join("recording.bin");
    let copied = match env::var_os("FIRETRACK_RECORDING") {
        Some(src) => {
            println!("cargo::rerun-if-changed={}", PathBuf::from(&src).display());
            fs::copy(&src, &dst)
                .map(|_| ())
                .map_err(|e| format!("cannot copy {}: {e}", PathBuf::from(&src).display()))
        }
        None => fs::write(&dst, []).map_err(|e| format!("cannot write {}: {e}", dst.display())),
    };
    if let Err(e) = copied {
        println!("cargo::error=FIRETRACK_RECORDING: {e}");
    }
}
