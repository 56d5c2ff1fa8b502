//! `fire generate` and `fire scenarios`: a built-in scenario, any of its grid, fuel, moisture,
//! wind, ignitions and horizon overridden, spread to its horizon and written as an
//! arrival-time raster.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;

use firetrack_sim::fire::asc;
use firetrack_sim::fire::fuel::FuelModel;
use firetrack_sim::fire::scenario::Scenario;
use firetrack_sim::fire::spread::{self, Grid, Ignition, MAX_CELLS, WindSegment};
use firetrack_sim::plot::format_time_s;

use super::files::expect_extension;
use super::parse::{
    MoistureClass, MoistureSetting, parse_count, parse_fuel, parse_ignition, parse_moisture, parse_positive,
    parse_wind,
};
use super::source::{ScenarioArg, in_place};
use crate::cli::output::Staged;

pub(super) const EXAMPLES: &str = "\
Examples:
  firetrack fire generate --list
  firetrack fire generate --scenario three-zones --out three-zones.asc
  firetrack fire generate --scenario two-zones-original --out calm.asc \\
      --wind 0:2:250 --wind 7200:4:270 --moisture 1h=9,herb=90 --horizon 7200
  firetrack fire generate --scenario three-zones --out one.asc \\
      --cols 100 --rows 100 --ignition 1500,1500 --fuel GR2";

/// `--scenario`'s help in `fire generate`.
const SCENARIO_HELP: &str = "Built-in scenario to start from; the options below override its values";

/// Options of `fire generate`.
#[derive(Args, Debug)]
#[command(mut_args(in_place("scenario", |a| a.help(SCENARIO_HELP).required_unless_present("list"))))]
pub struct GenerateArgs {
    /// The built-in scenario to start from.
    #[command(flatten)]
    scenario: ScenarioArg,
    /// Print the built-in scenarios, one a line, and exit.
    #[arg(long)]
    list: bool,
    /// Where to write the arrival-time raster (ESRI ASCII grid, .asc).
    #[arg(long, value_name = "FILE.asc", required_unless_present = "list")]
    out: Option<PathBuf>,
    /// Grid columns, west to east [default: the scenario's, see --list].
    #[arg(long, value_name = "N", value_parser = parse_count)]
    cols: Option<usize>,
    /// Grid rows, south to north [default: the scenario's].
    #[arg(long, value_name = "N", value_parser = parse_count)]
    rows: Option<usize>,
    /// Cell side, m [default: the scenario's]. The grid's south-west corner stays at (0, 0) m.
    #[arg(long, value_name = "METRES", value_parser = parse_positive)]
    cell: Option<f64>,
    /// Fuel model everywhere: an Anderson code FM1..FM13 or a Scott & Burgan code such as GR2,
    /// GS2, SH5 [default: the scenario's].
    #[arg(long, value_name = "CODE", value_parser = parse_fuel)]
    fuel: Option<&'static FuelModel>,
    /// Fuel moisture as CLASS=PERCENT of dry mass, CLASS one of 1h, 10h, 100h, herb, woody;
    /// comma-separated or repeated; classes not given keep the scenario's.
    #[arg(long, value_name = "CLASS=PERCENT", value_delimiter = ',', value_parser = parse_moisture)]
    moisture: Vec<MoistureSetting>,
    /// Wind segment START:SPEED:FROM — from START s (since ignition) the 20-ft open wind blows
    /// at SPEED m/s from FROM degrees (clockwise from north). Repeat (or separate by commas)
    /// for changes over time, in time order, the first at 0; replaces the scenario's wind.
    #[arg(long, value_name = "START:SPEED:FROM", value_delimiter = ',', value_parser = parse_wind)]
    wind: Vec<WindSegment>,
    /// Ignition point X,Y in m (east, north of the grid's south-west corner), optionally
    /// X,Y,T with T its time in s; repeat for several; replaces the scenario's ignitions.
    #[arg(long, value_name = "X,Y[,T]", value_parser = parse_ignition)]
    ignition: Vec<Ignition>,
    /// Time up to which the fire is followed, s [default: the scenario's].
    #[arg(long, value_name = "SECONDS", value_parser = parse_positive)]
    horizon: Option<f64>,
}

/// Runs `fire generate`: with `--list` the scenario list, else the fire.
pub(super) fn run(args: GenerateArgs) -> Result<(), String> {
    if args.list {
        print!("{}", scenario_list());
        return Ok(());
    }
    generate(args)
}

/// One line per built-in scenario, from the scenarios themselves.
pub(super) fn scenario_list() -> String {
    let mut out = String::new();
    for name in Scenario::names() {
        let Some(s) = Scenario::builtin(name) else { continue };
        let winds = match s.wind.as_slice() {
            [w] => format!("wind {:.1} m/s from {:.0}°", w.speed_20ft_m_s, w.from_deg),
            [w, ..] => format!(
                "wind {:.1} m/s from {:.0}°, {} changes",
                w.speed_20ft_m_s,
                w.from_deg,
                s.wind.len() - 1
            ),
            [] => "no wind".to_owned(),
        };
        let _ = writeln!(
            out,
            "{name:<20} {} ignitions, fuel {}, {winds}, {} s, {} × {} cells of {} m",
            s.ignitions.len(),
            s.fuel.code,
            format_time_s(s.horizon_s),
            s.grid.cols,
            s.grid.rows,
            s.grid.cell_m
        );
    }
    out
}

fn generate(args: GenerateArgs) -> Result<(), String> {
    let (Some(name), Some(out)) = (args.scenario.name.as_deref(), args.out.as_deref()) else {
        return Err("fire generate: --scenario and --out are required (or --list)".to_owned());
    };
    expect_extension("--out", out, &["asc"], "the raster is written as an ESRI ASCII grid: name it .asc")?;
    let staged = Staged::new("--out", out)?;
    let mut s = Scenario::builtin(name).ok_or_else(|| format!("--scenario {name}: no such scenario"))?;

    let grid = &mut s.grid;
    grid.cols = args.cols.unwrap_or(grid.cols);
    grid.rows = args.rows.unwrap_or(grid.rows);
    grid.cell_m = args.cell.unwrap_or(grid.cell_m);
    if grid.cols.checked_mul(grid.rows).is_none_or(|n| n > MAX_CELLS) {
        return Err(format!(
            "--cols {} × --rows {} is more than the {MAX_CELLS} cells accepted",
            grid.cols, grid.rows
        ));
    }
    if let Some(fuel) = args.fuel {
        s.fuel = *fuel;
    }
    for m in &args.moisture {
        let slot = match m.class {
            MoistureClass::Dead1h => &mut s.moisture.dead_1h,
            MoistureClass::Dead10h => &mut s.moisture.dead_10h,
            MoistureClass::Dead100h => &mut s.moisture.dead_100h,
            MoistureClass::Herb => &mut s.moisture.live_herb,
            MoistureClass::Woody => &mut s.moisture.live_woody,
        };
        *slot = m.fraction;
    }
    if !args.wind.is_empty() {
        check_wind_order(&args.wind)?;
        s.wind = args.wind.clone();
    }
    let from_flags = !args.ignition.is_empty();
    if from_flags {
        s.ignitions = args.ignition.clone();
    }
    s.horizon_s = args.horizon.unwrap_or(s.horizon_s);
    check_ignitions(&s, from_flags)?;

    let raster = s.generate().map_err(|e| format!("--scenario {name} with the options given: {e}"))?;
    asc::write_path(staged.path(), &raster).map_err(|e| staged.failed(&e))?;
    staged.commit()?;

    let burned = raster.arrival_s.iter().flatten().count();
    let zones = spread::count_components(&raster, s.horizon_s);
    println!(
        "wrote {}: {name}, {} × {} cells of {} m, fuel {}, {} ignition(s), {} wind segment(s), \
         horizon {} s",
        out.display(),
        s.grid.cols,
        s.grid.rows,
        s.grid.cell_m,
        s.fuel.code,
        s.ignitions.len(),
        s.wind.len(),
        format_time_s(s.horizon_s)
    );
    println!(
        "burned {burned} cells ({:.2} km²), last arrival {} s, {zones} zone(s) at the horizon",
        raster.burned_area_m2(f64::INFINITY) / 1e6,
        raster.last_arrival_s().map_or_else(|| "-".to_owned(), format_time_s)
    );
    Ok(())
}

fn check_wind_order(wind: &[WindSegment]) -> Result<(), String> {
    let show = |w: &WindSegment| format!("{}:{}:{}", format_time_s(w.start_s), w.speed_20ft_m_s, w.from_deg);
    if let Some(first) = wind.first()
        && first.start_s != 0.0
    {
        return Err(format!("--wind {}: the first wind segment must start at 0 s", show(first)));
    }
    for pair in wind.windows(2) {
        if let [a, b] = pair
            && b.start_s <= a.start_s
        {
            return Err(format!(
                "--wind {}: starts at or before the segment before it ({}); give segments in time order",
                show(b),
                show(a)
            ));
        }
    }
    Ok(())
}

fn check_ignitions(s: &Scenario, from_flags: bool) -> Result<(), String> {
    let g: &Grid = &s.grid;
    for (i, ig) in s.ignitions.iter().enumerate() {
        if g.cell_of(ig.x_m, ig.y_m).is_some() {
            continue;
        }
        let grid = format!(
            "the grid (x {} … {} m, y {} … {} m)",
            g.origin_m.0,
            g.origin_m.0 + g.cols as f64 * g.cell_m,
            g.origin_m.1,
            g.origin_m.1 + g.rows as f64 * g.cell_m
        );
        return Err(if from_flags {
            format!("--ignition {},{}: outside {grid}", ig.x_m, ig.y_m)
        } else {
            format!(
                "ignition {} of scenario {} at ({}, {}) m is outside {grid}: enlarge the grid or give --ignition",
                i + 1,
                s.name,
                ig.x_m,
                ig.y_m
            )
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wind_segments() {
        assert_eq!(
            parse_wind("600:6.5:110"),
            Ok(WindSegment { start_s: 600.0, speed_20ft_m_s: 6.5, from_deg: 110.0 })
        );
        assert!(parse_wind("0:6").unwrap_err().contains("START:SPEED:FROM"));
        assert!(parse_wind("0:fast:110").unwrap_err().contains("`fast`"));
        assert!(parse_wind("0:-1:110").unwrap_err().contains("negative"));
        let w = |start_s| WindSegment { start_s, speed_20ft_m_s: 5.0, from_deg: 90.0 };
        assert!(check_wind_order(&[w(0.0), w(600.0)]).is_ok());
        assert!(check_wind_order(&[w(10.0)]).unwrap_err().contains("start at 0 s"));
        assert!(check_wind_order(&[w(0.0), w(600.0), w(600.0)]).unwrap_err().contains("time order"));
    }

    #[test]
    fn every_scenario_listed() {
        let list = scenario_list();
        assert_eq!(list.lines().count(), Scenario::names().len());
        assert!(list.lines().any(|l| l.starts_with("three-zones ") && l.contains("3 ignitions")));
    }
}
