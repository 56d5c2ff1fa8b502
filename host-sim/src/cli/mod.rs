//! The `firetrack` subcommands other than `config`, one module per command group.
//!
//! Each command returns `Result<(), String>`: the error is the one line `main` prints after
//! `firetrack: ` before exiting with a failure status, and names what was wrong and where
//! (the file and line, or the flag).

pub mod fire;
pub mod fly;
pub mod interfaces;
pub mod output;
pub mod predict_eval;
pub mod scenario;
pub mod simulate;
pub mod sweep;

/// A progress bar of `len` steps on stderr drawn `hz` times a second with `template`, or a
/// hidden one with `quiet` or when stderr is not a terminal.
pub fn progress_bar(quiet: bool, len: u64, hz: u8, template: &str) -> indicatif::ProgressBar {
    use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
    use std::io::IsTerminal as _;
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr_with_hz(hz));
    let style = ProgressStyle::with_template(template)
        .map(|s| s.progress_chars("=> "))
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar
}
