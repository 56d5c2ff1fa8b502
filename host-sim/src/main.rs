//! `firetrack`: the host simulator's command line.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use firetrack_core::config::Config;

mod cli;

/// Host simulator for firetrack, the wildfire-tracking flight computer.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Flight-computer configuration: print the defaults, or check a file.
    Config {
        #[command(subcommand)]
        action: ConfigAction,
    },
    /// Fire ground truth: generate a fire, extract its fronts, describe and plot fire files.
    Fire {
        #[command(subcommand)]
        command: Box<cli::fire::Command>,
    },
    /// Prediction accuracy under full observation: replay a fire, retrain the predictor on its
    /// schedule, score its predictions Δp ahead (eq 15) against persistence, constant-rate
    /// expansion and last-displacement extrapolation; write prediction.json and
    /// prediction-error.png.
    PredictEval(Box<cli::predict_eval::PredictEvalArgs>),
    /// Fly a team of UAVs over a fire, each with its own flight computer: metrics in
    /// summary.json, an MCAP log for Foxglove, trajectory and control plots.
    Simulate(Box<cli::simulate::SimulateArgs>),
    /// One UAV's flight computer as a live process on its companion computer: MAVLink 2 to
    /// its autopilot (PX4 offboard or ArduPlane GUIDED), the camera's detections, the team's
    /// datalink over UDP. Runs until SIGINT.
    Fly(Box<cli::fly::FlyArgs>),
    /// Software in the loop: `simulate` with each UAV's flight computer a `firetrack fly`
    /// process, the simulator playing its autopilot, camera and radio over real sockets.
    Sil(Box<SilArgs>),
    /// Make a whole MCAP file of what a cut-off log holds (a run stopped by a second Ctrl-C
    /// leaves one as `.tmp-…-run.mcap`): every message of every complete chunk.
    Recover {
        /// The cut-off MCAP file.
        partial: PathBuf,
        /// The MCAP file to write.
        #[arg(long, value_name = "FILE.mcap")]
        out: PathBuf,
    },
    /// Many runs of a scenario (policies × team sizes × seeds) in parallel, or one shard of
    /// them; merged into sweep.csv, a Markdown table of the metrics and a plot.
    Sweep(Box<cli::sweep::SweepArgs>),
    /// Built-in scenarios as scenario files (TOML) for `simulate --config`.
    Scenario {
        #[command(subcommand)]
        command: cli::scenario::Command,
    },
}

/// `sil`'s flags: `simulate`'s, and how the flight computers run.
#[derive(clap::Args)]
struct SilArgs {
    #[command(flatten)]
    simulate: cli::simulate::SimulateArgs,
    #[command(flatten)]
    in_loop: cli::simulate::InLoop,
}

#[derive(Subcommand)]
enum ConfigAction {
    /// Print the default configuration (the dissertation's values) as TOML.
    Defaults,
    /// Read a configuration TOML file and report the first impossible value.
    Check {
        /// The TOML file; missing fields take their defaults.
        file: PathBuf,
    },
}

fn main() -> ExitCode {
    firetrack_sim::use_cpu_features();
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(message) => {
            // One line, whatever a message took in: a file name or a library's text with a
            // control character in it cannot reach the terminal raw.
            eprintln!("firetrack: {}", firetrack_sim::input::escape(&message));
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode, String> {
    let done = match cli.command {
        Command::Config { action: ConfigAction::Defaults } => {
            let text = firetrack_sim::config::to_toml(&Config::default()).map_err(|e| e.to_string())?;
            print!("{text}");
            Ok(())
        }
        Command::Config { action: ConfigAction::Check { file } } => {
            let config = firetrack_sim::config::load(&file).map_err(|e| e.to_string())?;
            let fp = config.camera.footprint().map_err(|e| format!("{}: {e}", file.display()))?;
            println!(
                "{}: valid; footprint {:.1} m along track x {:.1} m across",
                file.display(),
                fp.along_track_m(),
                fp.across_track_m()
            );
            Ok(())
        }
        Command::Fire { command } => cli::fire::run(*command),
        Command::Simulate(args) => return cli::simulate::run(*args),
        Command::Fly(args) => cli::fly::run(*args),
        Command::Sil(args) => return cli::simulate::run_with(args.simulate, Some(args.in_loop)),
        Command::Recover { partial, out } => cli::simulate::recover(&partial, &out),
        Command::Scenario { command } => cli::scenario::run(command),
        Command::Sweep(args) => cli::sweep::run(*args),
        Command::PredictEval(args) => cli::predict_eval::run(*args),
    };
    done.map(|()| ExitCode::SUCCESS)
}
