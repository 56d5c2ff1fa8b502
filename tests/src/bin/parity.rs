//! Prints the results of the fixed parity sequence (`firetrack_tests::parity`: UAV model,
//! footprint, planning) in the text form the firmware prints. The cross-architecture test
//! builds it for aarch64 and armv7 Linux, runs it under qemu-user and compares its output with
//! the host's, bit for bit.

use std::process::ExitCode;

fn main() -> ExitCode {
    let mut text = String::new();
    if firetrack_tests::parity::run(&mut text).is_err() {
        eprintln!("parity: the sequence failed");
        return ExitCode::FAILURE;
    }
    print!("{text}");
    ExitCode::SUCCESS
}
