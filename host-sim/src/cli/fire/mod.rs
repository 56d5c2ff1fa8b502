//! `firetrack fire …`: generate a fire, extract its fronts, describe fire files and plot them.
//!
//! One module a subcommand (`fire scenarios` prints what `fire generate --list` does); what
//! they share lies apart: the flags' value parsers ([`parse`]), reading a fire file
//! ([`files`]), the times a table or a plot shows ([`times`]), and the flags choosing a fire,
//! which `simulate`, `predict-eval` and `sweep` take too ([`source`]).

use clap::{ArgGroup, Subcommand};

mod files;
mod fronts;
mod generate;
mod info;
mod parse;
mod plot;
mod source;
mod times;

pub(super) use parse::parse_geo_origin;
pub use source::{ScenarioArg, SourceArgs, in_place};

/// The `fire` subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Generate a fire with the built-in Rothermel spread model; write its arrival times (.asc).
    ///
    /// Starts from a built-in scenario (see --list) and overrides any of its grid, fuel,
    /// moisture, wind, ignitions and horizon. The result is an ESRI ASCII grid of the time (s)
    /// the fire reached each cell, -9999 where it never did.
    #[command(after_help = generate::EXAMPLES)]
    Generate(generate::GenerateArgs),
    /// List the built-in scenarios, one a line.
    Scenarios,
    /// Extract the fire fronts of an arrival-time raster (.asc) as a fronts CSV and/or GeoJSON.
    ///
    /// Contours {arrival <= t} at t = start, start + dt, ... up to end. The CSV has the header
    /// t_s,ring,x_m,y_m, one row per front point, each ring counter-clockwise; the GeoJSON has
    /// one MultiPolygon feature per frame with its time in the property t_s.
    #[command(after_help = fronts::EXAMPLES)]
    #[command(group(ArgGroup::new("output").required(true).multiple(true).args(["out", "geojson"])))]
    Fronts(fronts::FrontsArgs),
    /// Describe a fire file (.asc, fronts .csv/.csv.gz, .geojson): extent, frames, horizon,
    /// burned area and rings over time.
    #[command(after_help = info::EXAMPLES)]
    Info(info::InfoArgs),
    /// Plot the fire fronts at chosen times over each other, as PNG or SVG.
    ///
    /// Reads an arrival-time raster (fronts contoured at exactly those times) or a fronts
    /// CSV/GeoJSON (the frames nearest those times). Axes in metres at equal aspect, one colour
    /// per time, a legend of times and burned areas.
    #[command(after_help = plot::EXAMPLES)]
    Plot(plot::PlotArgs),
}

/// Runs one `fire` subcommand.
pub fn run(command: Command) -> Result<(), String> {
    match command {
        Command::Generate(args) => generate::run(args),
        Command::Scenarios => {
            print!("{}", generate::scenario_list());
            Ok(())
        }
        Command::Fronts(args) => fronts::run(args),
        Command::Info(args) => info::run(args),
        Command::Plot(args) => plot::run(args),
    }
}
