//! `fire info`: what a fire file holds, its extent, frames or arrivals, horizon, and its burned
//! area and rings over time.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Args;

use firetrack_sim::fire::geojson::GeoOrigin;
use firetrack_sim::fire::{Front, Raster};
use firetrack_sim::plot::{self, Bounds, format_time_s};

use super::files::{Fire, extractor, read_fire};
use super::parse::{parse_geo_origin, parse_time};
use super::times::{nearest_frame, sorted_times, table_times};

/// Rows of the `fire info` table when `--times` is not given.
const INFO_ROWS: usize = 10;

pub(super) const EXAMPLES: &str = "\
Examples:
  firetrack fire info three-zones.asc
  firetrack fire info three-zones.csv --times 0,6000,12000,18000";

/// Options of `fire info`.
#[derive(Args, Debug)]
pub struct InfoArgs {
    /// The file: arrival-time raster (.asc), fronts CSV (.csv, .csv.gz) or GeoJSON (.geojson).
    file: PathBuf,
    /// Times of the table rows, s, comma-separated [default: about 10 round times from the
    /// first to the last].
    #[arg(long, value_name = "SECONDS,...", value_delimiter = ',', value_parser = parse_time)]
    times: Vec<f64>,
    /// Read a GeoJSON in WGS84 longitude/latitude, the local origin (0, 0) m being at LAT,LON.
    #[arg(long, value_name = "LAT,LON", value_parser = parse_geo_origin)]
    geo_origin: Option<GeoOrigin>,
}

/// Runs `fire info`.
pub(super) fn run(args: InfoArgs) -> Result<(), String> {
    let file = &args.file;
    let (kind, fire) = read_fire(file, args.geo_origin)?;
    let mut out = format!("{}: {}\n", file.display(), kind.describe());
    match fire {
        Fire::Raster(raster) => raster_info(&raster, file, &args.times, &mut out)?,
        Fire::Fronts(fronts) => fronts_info(&fronts, &args.times, &mut out),
    }
    print!("{out}");
    Ok(())
}

fn raster_info(r: &Raster, file: &Path, times: &[f64], out: &mut String) -> Result<(), String> {
    let (x0, y0) = r.origin_m;
    let (x1, y1) = (x0 + r.cols as f64 * r.cell_m, y0 + r.rows as f64 * r.cell_m);
    let _ = writeln!(
        out,
        "  grid       {} × {} cells of {} m ({} cells)",
        r.cols,
        r.rows,
        r.cell_m,
        r.cols * r.rows
    );
    let _ = writeln!(out, "  extent     x {x0} … {x1} m, y {y0} … {y1} m");
    let burned = r.arrival_s.iter().flatten().count();
    let Some(last) = r.last_arrival_s() else {
        let _ = writeln!(out, "  burned     no cell");
        return Ok(());
    };
    let first = r.arrival_s.iter().flatten().copied().fold(f64::INFINITY, f64::min);
    let mut fire: Option<Bounds> = None;
    for row in 0..r.rows {
        for col in 0..r.cols {
            if r.get(col, row).is_some() {
                let (cx, cy) = r.centre(col, row);
                let h = 0.5 * r.cell_m;
                let cell = ((cx - h, cy - h), (cx + h, cy + h));
                fire = Some(fire.map_or(cell, |b| {
                    ((b.0.0.min(cell.0.0), b.0.1.min(cell.0.1)), (b.1.0.max(cell.1.0), b.1.1.max(cell.1.1)))
                }));
            }
        }
    }
    let _ = writeln!(out, "  burned     {burned} cells, {:.3} km²", r.burned_area_m2(last) / 1e6);
    if let Some(((fx0, fy0), (fx1, fy1))) = fire {
        let _ = writeln!(out, "  fire       x {fx0} … {fx1} m, y {fy0} … {fy1} m");
    }
    let _ = writeln!(out, "  arrivals   first {} s, last {} s", format_time_s(first), format_time_s(last));
    let _ = writeln!(
        out,
        "  horizon    {} s (the last arrival; an .asc does not record the run's end)",
        format_time_s(last)
    );
    let times =
        if times.is_empty() { table_times(0.0, last, INFO_ROWS) } else { sorted_times(times.to_vec()) };
    let mut extractor = extractor(r, file, None)?;
    let _ = writeln!(out, "\n  {:>10}  {:>12}  {:>5}", "t (s)", "burned (km²)", "rings");
    for t in times {
        let rings = extractor.front(t).rings.len();
        let _ = writeln!(out, "  {:>10}  {:>12.3}  {rings:>5}", format_time_s(t), r.burned_area_m2(t) / 1e6);
    }
    Ok(())
}

fn fronts_info(fronts: &[Front], times: &[f64], out: &mut String) {
    let (Some(first), Some(last)) = (fronts.first(), fronts.last()) else {
        let _ = writeln!(out, "  frames     none");
        return;
    };
    let points: usize = fronts.iter().map(Front::point_count).sum();
    let _ = writeln!(out, "  frames     {} ({points} points)", fronts.len());
    let steps: Vec<f64> =
        fronts.windows(2).filter_map(|w| w.get(1).zip(w.first())).map(|(b, a)| b.t_s - a.t_s).collect();
    let step = match (steps.iter().copied().reduce(f64::min), steps.iter().copied().reduce(f64::max)) {
        (Some(lo), Some(hi)) if hi - lo <= 1e-6 * hi.abs().max(1.0) => {
            format!(" every {} s", format_time_s(lo))
        }
        (Some(lo), Some(hi)) => format!(", {} to {} s apart", format_time_s(lo), format_time_s(hi)),
        _ => String::new(),
    };
    let _ = writeln!(out, "  times      {} … {} s{step}", format_time_s(first.t_s), format_time_s(last.t_s));
    let _ = writeln!(out, "  horizon    {} s (the last frame)", format_time_s(last.t_s));
    if let Some(((x0, y0), (x1, y1))) = plot::fronts_bounds(fronts) {
        let _ = writeln!(out, "  extent     x {x0:.1} … {x1:.1} m, y {y0:.1} … {y1:.1} m");
    }
    let max_rings = fronts.iter().map(|f| f.rings.len()).max().unwrap_or(0);
    let _ = writeln!(out, "  rings      at most {max_rings} per frame");
    let times = if times.is_empty() {
        table_times(first.t_s, last.t_s, INFO_ROWS)
    } else {
        sorted_times(times.to_vec())
    };
    let _ = writeln!(out, "\n  {:>10}  {:>12}  {:>5}  {:>7}", "t (s)", "burned (km²)", "rings", "points");
    let mut shown = Vec::new();
    for t in times {
        let Some(i) = nearest_frame(fronts, t) else { continue };
        if shown.last() == Some(&i) {
            continue;
        }
        shown.push(i);
        if let Some(f) = fronts.get(i) {
            let _ = writeln!(
                out,
                "  {:>10}  {:>12.3}  {:>5}  {:>7}",
                format_time_s(f.t_s),
                f.area_m2() / 1e6,
                f.rings.len(),
                f.point_count()
            );
        }
    }
}
