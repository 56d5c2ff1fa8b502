//! `firetrack scenario …`: the built-in scenarios as scenario files.

use clap::Subcommand;
use clap::builder::PossibleValuesParser;

use firetrack_sim::fire::scenario::{Mission, Scenario};
use firetrack_sim::scenario::{self, DEFAULT_UAVS};
use firetrack_sim::sim::policy::MAX_UAVS;

const SHOW_EXAMPLES: &str = "\
Examples:
  firetrack scenario show three-zones > mission.toml
  firetrack scenario show two-zones-fast --uavs 3 > fast.toml
  firetrack simulate --config mission.toml --out run/";

/// The `scenario` subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// List the built-in scenarios, one a line.
    List,
    /// Print a built-in scenario as a scenario file (TOML) that `simulate --config` reads:
    /// fire, UAVs, a fault-free datalink, the obstacles placed on its fire, and the flight
    /// computers' whole configuration, every value explicit; comments name the dissertation's
    /// section each value comes from.
    #[command(after_help = SHOW_EXAMPLES)]
    Show {
        /// The scenario.
        #[arg(value_name = "NAME", value_parser = PossibleValuesParser::new(Scenario::names().iter().copied()))]
        name: String,
        /// UAVs in the team, 1 to 8 [default: the experiment's, 3 for three-zones-3uav, else 2].
        #[arg(long, value_name = "N", value_parser = parse_uavs)]
        uavs: Option<usize>,
    },
}

fn parse_uavs(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if (1..=MAX_UAVS).contains(&n) => Ok(n),
        _ => Err(format!("expected a whole number of UAVs from 1 to {MAX_UAVS}, found `{}`", text.trim())),
    }
}

/// Runs one `scenario` subcommand.
pub fn run(command: Command) -> Result<(), String> {
    match command {
        Command::List => {
            let mut text = String::new();
            for name in Scenario::names() {
                text.push_str(name);
                text.push('\n');
            }
            print_out(&text)
        }
        Command::Show { name, uavs } => {
            let uavs = uavs.or_else(|| Mission::builtin(&name).map(|m| m.team.len())).unwrap_or(DEFAULT_UAVS);
            print_out(&scenario::builtin_toml(&name, uavs).map_err(|e| e.to_string())?)
        }
    }
}

/// Writes `text` to stdout; a reader that stopped early (`| head`) is not an error.
pub fn print_out(text: &str) -> Result<(), String> {
    use std::io::Write as _;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(format!("cannot write to stdout: {e}")),
    }
}
