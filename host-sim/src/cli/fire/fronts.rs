//! `fire fronts`: an arrival-time raster contoured at a regular step, written as a fronts CSV
//! and/or GeoJSON.

use std::path::PathBuf;

use clap::Args;

use firetrack_sim::fire::Front;
use firetrack_sim::fire::fronts::{self, Precision};
use firetrack_sim::fire::geojson::{self, Crs, GeoOrigin};
use firetrack_sim::plot::format_time_s;

use super::files::{Fire, expect_extension, extractor, read_fire};
use super::parse::{parse_geo_origin, parse_positive, parse_time};
use crate::cli::output::{Staged, commit_all};

/// Most frames `fire fronts` writes: a 10 s step over a day is 8641.
const MAX_FRAMES: f64 = 1_000_000.0;

pub(super) const EXAMPLES: &str = "\
Examples:
  firetrack fire fronts three-zones.asc --dt 10 --out three-zones.csv
  firetrack fire fronts three-zones.asc --dt 100 --start 2000 --end 6000 \\
      --out part.csv.gz --geojson part.geojson";

/// Options of `fire fronts`.
#[derive(Args, Debug)]
pub struct FrontsArgs {
    /// Arrival-time raster (.asc), e.g. from `fire generate`.
    #[arg(value_name = "FILE.asc")]
    input: PathBuf,
    /// Time between frames, s.
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0, value_parser = parse_positive)]
    dt: f64,
    /// First frame time, s.
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0, value_parser = parse_time)]
    start: f64,
    /// Last frame time, s [default: the first frame time at or after the raster's last arrival].
    #[arg(long, value_name = "SECONDS", value_parser = parse_time)]
    end: Option<f64>,
    /// Where to write the fronts CSV (gzipped if the name ends in .gz).
    #[arg(long, value_name = "FILE.csv")]
    out: Option<PathBuf>,
    /// Where to write the fronts as GeoJSON.
    #[arg(long, value_name = "FILE.geojson")]
    geojson: Option<PathBuf>,
    /// Write the GeoJSON in WGS84 longitude/latitude, the local origin (0, 0) m being at
    /// LAT,LON degrees [default: local metres].
    #[arg(long, value_name = "LAT,LON", value_parser = parse_geo_origin)]
    geo_origin: Option<GeoOrigin>,
    /// Spacing of the points along each ring, m [default: the cell size].
    #[arg(long, value_name = "METRES", value_parser = parse_positive)]
    spacing: Option<f64>,
    /// Write coordinates exactly (shortest round-trip text) instead of to 0.1 m.
    #[arg(long)]
    full_precision: bool,
}

/// Runs `fire fronts`.
pub(super) fn run(args: FrontsArgs) -> Result<(), String> {
    let input = &args.input;
    // Outputs are checked before any work, so that a typo costs nothing.
    let csv = match &args.out {
        Some(path) => {
            expect_extension(
                "--out",
                path,
                &["csv", "csv.gz"],
                "name the fronts CSV .csv or .csv.gz (gzipped)",
            )?;
            Some(Staged::new("--out", path)?)
        }
        None => None,
    };
    let json = args.geojson.as_deref().map(|p| Staged::new("--geojson", p)).transpose()?;

    let (kind, fire) = read_fire(input, None)?;
    let Fire::Raster(raster) = fire else {
        return Err(format!(
            "{}: a {} already holds fronts; fire fronts contours an arrival-time raster (.asc)",
            input.display(),
            kind.describe()
        ));
    };
    let Some(last) = raster.last_arrival_s() else {
        return Err(format!("{}: no cell ever burns: there is no front to extract", input.display()));
    };
    // By default the last frame is the first on the dt grid at or after the last arrival: a
    // raster generated to 18000 s holds its last arrival a little before.
    let end = args
        .end
        .unwrap_or_else(|| args.start + ((last - args.start) / args.dt - 1e-9).ceil().max(0.0) * args.dt);
    if end < args.start {
        return Err(format!(
            "--end {} s is before --start {} s",
            format_time_s(end),
            format_time_s(args.start)
        ));
    }
    let frames = ((end - args.start) / args.dt).floor() + 1.0;
    if frames > MAX_FRAMES {
        return Err(format!(
            "--dt {} s from {} s to {} s gives {frames} frames, more than {MAX_FRAMES}",
            args.dt,
            format_time_s(args.start),
            format_time_s(end)
        ));
    }
    let mut extractor = extractor(&raster, input, args.spacing)?;
    let fronts = extractor.fronts(args.start, args.dt, end);

    let precision = if args.full_precision { Precision::Full } else { Precision::Decimetre };
    let mut staged = Vec::new();
    if let Some(csv) = csv {
        fronts::write_path(csv.path(), &fronts, precision).map_err(|e| csv.failed(&e))?;
        staged.push(csv);
    }
    if let Some(json) = json {
        let crs = args.geo_origin.map_or(Crs::Local, Crs::Wgs84);
        geojson::write_path(json.path(), &fronts, &crs).map_err(|e| json.failed(&e))?;
        staged.push(json);
    }
    let written: Vec<String> = staged.iter().map(|s| s.dest().display().to_string()).collect();
    commit_all(staged)?;

    let points: usize = fronts.iter().map(Front::point_count).sum();
    let (first_t, last_t) = (fronts.first().map_or(0.0, |f| f.t_s), fronts.last().map_or(0.0, |f| f.t_s));
    println!(
        "{}: {} frames, {} … {} s every {} s, {points} points",
        input.display(),
        fronts.len(),
        format_time_s(first_t),
        format_time_s(last_t),
        format_time_s(args.dt)
    );
    if end > last + args.dt {
        println!("note: frames after the last arrival ({} s) repeat the final front", format_time_s(last));
    }
    for w in written {
        println!("wrote {w}");
    }
    Ok(())
}
