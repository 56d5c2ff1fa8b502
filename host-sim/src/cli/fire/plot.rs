//! `fire plot`: fire fronts at chosen times drawn over each other, as PNG or SVG.

use std::path::PathBuf;

use clap::Args;

use firetrack_sim::fire::Front;
use firetrack_sim::fire::geojson::GeoOrigin;
use firetrack_sim::plot::{self, Bounds, Format, format_time_s};

use super::files::{Fire, extractor, read_fire};
use super::parse::{parse_extent, parse_geo_origin, parse_size, parse_time};
use super::times::{nearest_frame, plot_times, sorted_times};
use crate::cli::output::Staged;

/// Fronts `fire plot` draws when `--times` is not given.
const PLOT_FRONTS: usize = 4;

pub(super) const EXAMPLES: &str = "\
Examples:
  firetrack fire plot three-zones.asc --times 2000,6000,12000,18000 --out fire.png
  firetrack fire plot three-zones.csv --times 6000,12000 --out fire.svg --size 800x700";

/// Options of `fire plot`.
#[derive(Args, Debug)]
pub struct PlotArgs {
    /// The file: arrival-time raster (.asc), fronts CSV (.csv, .csv.gz) or GeoJSON (.geojson).
    file: PathBuf,
    /// Times of the fronts to draw, s, comma-separated [default: 4 times evenly up to the
    /// last arrival or frame].
    #[arg(long, value_name = "SECONDS,...", value_delimiter = ',', value_parser = parse_time)]
    times: Vec<f64>,
    /// Where to write the plot: .png or .svg.
    #[arg(long, value_name = "FILE.png|FILE.svg")]
    out: PathBuf,
    /// Image size WIDTHxHEIGHT, px.
    #[arg(long, value_name = "WxH", default_value = "1000x800", value_parser = parse_size)]
    size: (u32, u32),
    /// Title [default: the file name].
    #[arg(long, value_name = "TEXT")]
    title: Option<String>,
    /// Region to show XMIN,YMIN,XMAX,YMAX, m [default: fitted to the fronts]; widened on one
    /// axis for equal aspect.
    #[arg(long, value_name = "XMIN,YMIN,XMAX,YMAX", value_parser = parse_extent)]
    extent: Option<Bounds>,
    /// Read a GeoJSON in WGS84 longitude/latitude, the local origin (0, 0) m being at LAT,LON.
    #[arg(long, value_name = "LAT,LON", value_parser = parse_geo_origin)]
    geo_origin: Option<GeoOrigin>,
}

/// Runs `fire plot`.
pub(super) fn run(args: PlotArgs) -> Result<(), String> {
    let format = Format::from_path(&args.out)
        .ok_or_else(|| format!("--out {}: the plot must be named .png or .svg", args.out.display()))?;
    let staged = Staged::new("--out", &args.out)?;
    let file = &args.file;
    let (_, fire) = read_fire(file, args.geo_origin)?;
    let times = sorted_times(args.times.clone());

    let selected: Vec<Front> = match fire {
        Fire::Raster(raster) => {
            let last = raster
                .last_arrival_s()
                .ok_or_else(|| format!("{}: no cell ever burns: there is nothing to plot", file.display()))?;
            let times = if times.is_empty() {
                plot_times(0.0, last, PLOT_FRONTS)
            } else {
                // The raster knows nothing after its last arrival: a later front is the final
                // one (as `fire fronts` writes it). A run to 18000 s has its last arrival a
                // little before, so only times past the last arrival rounded up (as the
                // default times are) are worth a note.
                let known_to = plot_times(0.0, last, 1).last().copied().unwrap_or(last);
                if let Some(&t) = times.iter().find(|&&t| t > known_to) {
                    eprintln!(
                        "firetrack: note: --times {} s is after the last arrival in {} ({} s): the final front is drawn",
                        format_time_s(t),
                        file.display(),
                        format_time_s(last)
                    );
                }
                times
            };
            let mut extractor = extractor(&raster, file, None)?;
            times.into_iter().map(|t| extractor.front(t)).collect()
        }
        Fire::Fronts(all) => {
            let (Some(first), Some(last)) = (all.first(), all.last()) else {
                return Err(format!("{}: no frames: there is nothing to plot", file.display()));
            };
            let explicit = !times.is_empty();
            let times = if explicit { times } else { plot_times(first.t_s, last.t_s, PLOT_FRONTS) };
            let mut picked: Vec<usize> = Vec::new();
            for t in times {
                let Some(i) = nearest_frame(&all, t) else { continue };
                let frame_t = all.get(i).map_or(t, |f| f.t_s);
                if explicit && (frame_t - t).abs() > 1e-6 {
                    eprintln!(
                        "firetrack: note: --times {} s: drawing the nearest frame of {}, {} s",
                        format_time_s(t),
                        file.display(),
                        format_time_s(frame_t)
                    );
                }
                if picked.last() != Some(&i) {
                    picked.push(i);
                }
            }
            picked.into_iter().filter_map(|i| all.get(i).cloned()).collect()
        }
    };

    let title = args.title.clone().unwrap_or_else(|| {
        let name =
            file.file_name().map_or_else(|| file.display().to_string(), |n| n.to_string_lossy().into_owned());
        format!("{name}: fire fronts")
    });
    let options = plot::Options { format, size_px: args.size, title, extent_m: args.extent };
    let bytes = plot::fronts(&selected, &options).map_err(|e| format!("{}: {e}", file.display()))?;
    staged.write_bytes(&bytes)?;
    staged.commit()?;
    let times: Vec<String> = selected.iter().map(|f| format_time_s(f.t_s)).collect();
    println!(
        "wrote {} ({} × {} px): fronts of {} at {} s",
        args.out.display(),
        args.size.0,
        args.size.1,
        file.display(),
        times.join(", ")
    );
    Ok(())
}
