//! The flags choosing a fire, declared once for every command that takes them: `simulate` and
//! `predict-eval` (any of the three sources), `sweep` and `fire generate` (a built-in scenario).
//!
//! What a command does with the fire differs, so each gives the flags its own help
//! (`#[command(mut_args(in_place(..)))]`); names, values, parsers and conflicts are the ones
//! here.

use std::path::PathBuf;

use clap::builder::PossibleValuesParser;
use clap::{Arg, ArgGroup, Args};

use firetrack_sim::fire::scenario::Scenario;

/// `--scenario NAME`: one of the built-in scenarios.
#[derive(Args, Debug, Clone)]
#[group(skip)]
pub struct ScenarioArg {
    /// Built-in scenario (see `firetrack fire scenarios`).
    #[arg(id = "scenario", long = "scenario", value_name = "NAME",
          value_parser = PossibleValuesParser::new(Scenario::names().iter().copied()))]
    pub name: Option<String>,
}

/// The fire's source: a built-in scenario, an arrival-time raster or a fronts CSV, at most one
/// of them (the group `source`, which a command needing a fire makes required).
#[derive(Args, Debug, Clone)]
#[group(skip)]
#[command(group(ArgGroup::new("source").args(["scenario", "fire", "fronts"]).multiple(false)))]
pub struct SourceArgs {
    /// `--scenario`, the flag `sweep` and `fire generate` take alone.
    #[command(flatten)]
    pub scenario: ScenarioArg,
    /// Arrival-time raster (ESRI ASCII grid) to replay; contoured every 10 s.
    #[arg(long, value_name = "FILE.asc")]
    pub fire: Option<PathBuf>,
    /// Fire fronts CSV (t_s,ring,x_m,y_m; plain or gzipped) to replay.
    #[arg(long, value_name = "FILE.csv")]
    pub fronts: Option<PathBuf>,
}

/// `edit` applied to the argument `id` alone, for `#[command(mut_args(..))]`: it keeps the
/// argument where it is, whereas `mut_arg` moves it last, and clap lists the required
/// arguments of a usage line or an error in their order.
pub fn in_place(id: &'static str, edit: impl Fn(Arg) -> Arg) -> impl FnMut(Arg) -> Arg {
    move |arg| if arg.get_id() == id { edit(arg) } else { arg }
}
