//! `firetrack fire …`: generate a fire, extract its fronts, describe fire files and plot them.

use std::fmt::Write as _;
use std::io::Read as _;
use std::path::{Path, PathBuf};

use clap::builder::PossibleValuesParser;
use clap::{ArgGroup, Args, Subcommand};

use firetrack_sim::fire::contour::{self, Extractor};
use firetrack_sim::fire::fronts::{self, Precision};
use firetrack_sim::fire::fuel::{FuelModel, MAX_MOISTURE};
use firetrack_sim::fire::geojson::{self, Crs, GeoOrigin, Geodetic};
use firetrack_sim::fire::scenario::Scenario;
use firetrack_sim::fire::spread::{self, Grid, Ignition, MAX_CELLS, WindSegment};
use firetrack_sim::fire::{Front, Raster, asc};
use firetrack_sim::plot::{self, Bounds, Format, format_time_s};

use super::output::{Staged, commit_all};

/// Most frames `fire fronts` writes: a 10 s step over a day is 8641.
const MAX_FRAMES: f64 = 1_000_000.0;
/// Rows of the `fire info` table when `--times` is not given.
const INFO_ROWS: usize = 10;
/// Fronts `fire plot` draws when `--times` is not given.
const PLOT_FRONTS: usize = 4;

const GENERATE_EXAMPLES: &str = "\
Examples:
  firetrack fire generate --list
  firetrack fire generate --scenario three-zones --out three-zones.asc
  firetrack fire generate --scenario two-zones-original --out calm.asc \\
      --wind 0:2:250 --wind 7200:4:270 --moisture 1h=9,herb=90 --horizon 7200
  firetrack fire generate --scenario three-zones --out one.asc \\
      --cols 100 --rows 100 --ignition 1500,1500 --fuel GR2";

const FRONTS_EXAMPLES: &str = "\
Examples:
  firetrack fire fronts three-zones.asc --dt 10 --out three-zones.csv
  firetrack fire fronts three-zones.asc --dt 100 --start 2000 --end 6000 \\
      --out part.csv.gz --geojson part.geojson";

const INFO_EXAMPLES: &str = "\
Examples:
  firetrack fire info three-zones.asc
  firetrack fire info three-zones.csv --times 0,6000,12000,18000";

const PLOT_EXAMPLES: &str = "\
Examples:
  firetrack fire plot three-zones.asc --times 2000,6000,12000,18000 --out fire.png
  firetrack fire plot three-zones.csv --times 6000,12000 --out fire.svg --size 800x700";

/// The `fire` subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Generate a fire with the built-in Rothermel spread model; write its arrival times (.asc).
    ///
    /// Starts from a built-in scenario (see --list) and overrides any of its grid, fuel,
    /// moisture, wind, ignitions and horizon. The result is an ESRI ASCII grid of the time (s)
    /// the fire reached each cell, -9999 where it never did.
    #[command(after_help = GENERATE_EXAMPLES)]
    Generate(GenerateArgs),
    /// List the built-in scenarios, one a line.
    Scenarios,
    /// Extract the fire fronts of an arrival-time raster (.asc) as a fronts CSV and/or GeoJSON.
    ///
    /// Contours {arrival <= t} at t = start, start + dt, ... up to end. The CSV has the header
    /// t_s,ring,x_m,y_m, one row per front point, each ring counter-clockwise; the GeoJSON has
    /// one MultiPolygon feature per frame with its time in the property t_s.
    #[command(after_help = FRONTS_EXAMPLES)]
    #[command(group(ArgGroup::new("output").required(true).multiple(true).args(["out", "geojson"])))]
    Fronts(FrontsArgs),
    /// Describe a fire file (.asc, fronts .csv/.csv.gz, .geojson): extent, frames, horizon,
    /// burned area and rings over time.
    #[command(after_help = INFO_EXAMPLES)]
    Info(InfoArgs),
    /// Plot the fire fronts at chosen times over each other, as PNG or SVG.
    ///
    /// Reads an arrival-time raster (fronts contoured at exactly those times) or a fronts
    /// CSV/GeoJSON (the frames nearest those times). Axes in metres at equal aspect, one colour
    /// per time, a legend of times and burned areas.
    #[command(after_help = PLOT_EXAMPLES)]
    Plot(PlotArgs),
}

/// Options of `fire generate`.
#[derive(Args, Debug)]
pub struct GenerateArgs {
    /// Built-in scenario to start from; the options below override its values.
    #[arg(long, value_name = "NAME", required_unless_present = "list",
          value_parser = PossibleValuesParser::new(Scenario::names().iter().copied()))]
    scenario: Option<String>,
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

/// Runs one `fire` subcommand.
pub fn run(command: Command) -> Result<(), String> {
    match command {
        Command::Generate(args) if args.list => {
            print!("{}", scenario_list());
            Ok(())
        }
        Command::Generate(args) => generate(args),
        Command::Scenarios => {
            print!("{}", scenario_list());
            Ok(())
        }
        Command::Fronts(args) => fronts_command(args),
        Command::Info(args) => info(args),
        Command::Plot(args) => plot_command(args),
    }
}

// ---------------------------------------------------------------------------------------------
// Value parsers: each error is the reason clap prints after naming the flag and the value.
// ---------------------------------------------------------------------------------------------

fn number(what: &str, text: &str) -> Result<f64, String> {
    text.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| format!("{what} `{}` is not a finite number", text.trim()))
}

fn parse_positive(text: &str) -> Result<f64, String> {
    let v = number("value", text)?;
    if v > 0.0 { Ok(v) } else { Err(format!("expected a positive number, found {v}")) }
}

fn parse_time(text: &str) -> Result<f64, String> {
    let v = number("time", text)?;
    if v >= 0.0 { Ok(v) } else { Err(format!("expected a time >= 0 s, found {v}")) }
}

fn parse_count(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if n > 0 => Ok(n),
        _ => Err(format!("expected a whole number >= 1, found `{}`", text.trim())),
    }
}

fn parse_fuel(text: &str) -> Result<&'static FuelModel, String> {
    FuelModel::by_code(text).map_err(|e| e.to_string())
}

/// Splits `text` at `sep` into exactly `N` numbers.
fn numbers<const N: usize>(text: &str, sep: char, form: &str) -> Result<[f64; N], String> {
    let fields: Vec<&str> = text.split(sep).collect();
    if fields.len() != N {
        return Err(format!("expected {form}, found {} field(s)", fields.len()));
    }
    let mut out = [0.0; N];
    for (slot, field) in out.iter_mut().zip(&fields) {
        *slot = number("field", field).map_err(|e| format!("expected {form}: {e}"))?;
    }
    Ok(out)
}

fn parse_wind(text: &str) -> Result<WindSegment, String> {
    let [start_s, speed, from_deg] = numbers::<3>(text, ':', "START:SPEED:FROM such as 0:6:110")?;
    if start_s < 0.0 {
        return Err(format!("start {start_s} s is before ignition (0 s)"));
    }
    if speed < 0.0 {
        return Err(format!("speed {speed} m/s is negative"));
    }
    Ok(WindSegment { start_s, speed_20ft_m_s: speed, from_deg })
}

fn parse_ignition(text: &str) -> Result<Ignition, String> {
    let fields = text.split(',').count();
    let (x_m, y_m, t_s) = match fields {
        3 => {
            let [x, y, t] = numbers::<3>(text, ',', "X,Y or X,Y,T such as 3600,4500")?;
            (x, y, t)
        }
        _ => {
            let [x, y] = numbers::<2>(text, ',', "X,Y or X,Y,T such as 3600,4500")?;
            (x, y, 0.0)
        }
    };
    if t_s < 0.0 {
        return Err(format!("ignition time {t_s} s is negative"));
    }
    Ok(Ignition { x_m, y_m, t_s })
}

/// One fuel moisture class set from the command line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MoistureSetting {
    class: MoistureClass,
    fraction: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum MoistureClass {
    Dead1h,
    Dead10h,
    Dead100h,
    Herb,
    Woody,
}

fn parse_moisture(text: &str) -> Result<MoistureSetting, String> {
    let form = "CLASS=PERCENT with CLASS one of 1h, 10h, 100h, herb, woody, such as 1h=6";
    let (class, value) = text.split_once('=').ok_or_else(|| format!("expected {form}"))?;
    let class = match class.trim().to_ascii_lowercase().as_str() {
        "1h" => MoistureClass::Dead1h,
        "10h" => MoistureClass::Dead10h,
        "100h" => MoistureClass::Dead100h,
        "herb" => MoistureClass::Herb,
        "woody" => MoistureClass::Woody,
        other => return Err(format!("unknown moisture class `{other}`: expected {form}")),
    };
    let percent = number("percentage", value.trim().trim_end_matches('%'))?;
    let max = MAX_MOISTURE * 100.0;
    if !(0.0..=max).contains(&percent) {
        return Err(format!("moisture {percent} % is outside 0 to {max} % of dry mass"));
    }
    Ok(MoistureSetting { class, fraction: percent / 100.0 })
}

fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let form = "WIDTHxHEIGHT in px such as 1000x800";
    let (w, h) = text.split_once(['x', 'X', '×']).ok_or_else(|| format!("expected {form}"))?;
    let side = |s: &str| {
        s.trim()
            .parse::<u32>()
            .ok()
            .filter(|v| (plot::MIN_SIDE_PX..=plot::MAX_SIDE_PX).contains(v))
            .ok_or_else(|| {
                format!(
                    "expected {form}, each side {} to {} px; found `{}`",
                    plot::MIN_SIDE_PX,
                    plot::MAX_SIDE_PX,
                    s.trim()
                )
            })
    };
    Ok((side(w)?, side(h)?))
}

fn parse_extent(text: &str) -> Result<Bounds, String> {
    let [x0, y0, x1, y1] = numbers::<4>(text, ',', "XMIN,YMIN,XMAX,YMAX in m")?;
    if x1 <= x0 || y1 <= y0 {
        return Err(format!(
            "XMAX must exceed XMIN and YMAX exceed YMIN, found x {x0} … {x1}, y {y0} … {y1}"
        ));
    }
    Ok(((x0, y0), (x1, y1)))
}

pub(super) fn parse_geo_origin(text: &str) -> Result<GeoOrigin, String> {
    let [lat, lon] = numbers::<2>(text, ',', "LAT,LON in degrees such as 40.0,-105.3")?;
    GeoOrigin::new(Geodetic { lat_deg: lat, lon_deg: lon, alt_m: 0.0 }, (0.0, 0.0)).map_err(|e| e.to_string())
}

// ---------------------------------------------------------------------------------------------
// generate / scenarios
// ---------------------------------------------------------------------------------------------

/// One line per built-in scenario, from the scenarios themselves.
fn scenario_list() -> String {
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
    let (Some(name), Some(out)) = (args.scenario.as_deref(), args.out.as_deref()) else {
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

// ---------------------------------------------------------------------------------------------
// Reading fire files
// ---------------------------------------------------------------------------------------------

/// A fire file's content.
enum Fire {
    /// An arrival-time raster.
    Raster(Raster),
    /// Fronts at frame times (from a CSV or GeoJSON), in non-decreasing time.
    Fronts(Vec<Front>),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Asc,
    FrontsCsv,
    GeoJson,
}

impl Kind {
    fn describe(self) -> &'static str {
        match self {
            Kind::Asc => "arrival-time raster (ESRI ASCII grid)",
            Kind::FrontsCsv => "fronts CSV",
            Kind::GeoJson => "fronts GeoJSON",
        }
    }
}

const KINDS: &str = "expected .asc, .csv, .csv.gz or .geojson";

/// Bytes of a file without a known extension read to tell its kind.
const KIND_HEAD_BYTES: usize = 4096;

/// The kind of a fire file, by its extension or, failing that, its first bytes.
fn kind_of(path: &Path) -> Result<Kind, String> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("asc") => return Ok(Kind::Asc),
        Some("csv" | "gz") => return Ok(Kind::FrontsCsv),
        Some("geojson" | "json") => return Ok(Kind::GeoJson),
        _ => {}
    }
    // The first bytes decide: a large file of another kind is not read whole to say so.
    let mut bytes = Vec::with_capacity(KIND_HEAD_BYTES);
    std::fs::File::open(path)
        .and_then(|f| f.take(KIND_HEAD_BYTES as u64).read_to_end(&mut bytes))
        .map_err(|e| format!("{}: read failed: {e}", path.display()))?;
    let head = bytes.trim_ascii_start();
    let starts = |word: &str| head.get(..word.len()).is_some_and(|h| h.eq_ignore_ascii_case(word.as_bytes()));
    if head.starts_with(&[0x1f, 0x8b]) || starts(fronts::HEADER) {
        Ok(Kind::FrontsCsv)
    } else if head.starts_with(b"{") {
        Ok(Kind::GeoJson)
    } else if ["ncols", "nrows", "xll", "yll", "cellsize", "nodata"].iter().any(|w| starts(w)) {
        Ok(Kind::Asc)
    } else {
        Err(format!("{}: not a fire file this tool knows ({KINDS})", path.display()))
    }
}

fn read_fire(path: &Path, geo_origin: Option<GeoOrigin>) -> Result<(Kind, Fire), String> {
    let kind = kind_of(path)?;
    let fire = match kind {
        Kind::Asc => Fire::Raster(asc::read_path(path).map_err(|e| e.to_string())?),
        Kind::FrontsCsv => Fire::Fronts(fronts::read_path(path).map_err(|e| e.to_string())?),
        Kind::GeoJson => {
            let options = geojson::ReadOptions {
                crs: geo_origin.map_or(Crs::Local, Crs::Wgs84),
                ..geojson::ReadOptions::default()
            };
            Fire::Fronts(geojson::read_path(path, &options).map_err(|e| e.to_string())?)
        }
    };
    Ok((kind, fire))
}

fn expect_extension(flag: &str, path: &Path, extensions: &[&str], why: &str) -> Result<(), String> {
    let name = path.file_name().map(|n| n.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    if extensions.iter().any(|e| name.ends_with(&format!(".{e}"))) {
        Ok(())
    } else {
        Err(format!("{flag} {}: {why}", path.display()))
    }
}

/// The extractor for `raster`, or the message naming `file`.
fn extractor(raster: &Raster, file: &Path, spacing_m: Option<f64>) -> Result<Extractor, String> {
    let options = contour::Options { spacing_m, ..contour::Options::default() };
    Extractor::new(raster, &options).map_err(|e| format!("{}: {e}", file.display()))
}

/// The smallest of 1, 2, 2.5 and 5 × 10ⁿ that is at least `at_least` (> 0).
fn nice_step(at_least: f64) -> f64 {
    let decade = 10f64.powf(at_least.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * decade)
        .find(|&s| s >= at_least * (1.0 - 1e-12))
        .unwrap_or(decade * 10.0)
}

/// Table rows over `[first, last]`: `first`, then multiples of a round step (about `rows - 1`
/// of them), then `last` itself, so the table ends where the file does.
fn table_times(first: f64, last: f64, rows: usize) -> Vec<f64> {
    let span = last - first;
    if !span.is_finite() || span <= 0.0 || rows < 2 {
        return vec![last];
    }
    let step = nice_step(span / (rows - 1) as f64);
    let mut times: Vec<f64> =
        (0..rows).map(|k| first + k as f64 * step).take_while(|&t| t < last - 1e-6 * step).collect();
    times.push(last);
    times
}

/// `count` times evenly up to `last` rounded up to a hundredth of its order of magnitude
/// (17 994.3 s gives 4500, 9000, 13 500 and 18 000 s), after `first`.
fn plot_times(first: f64, last: f64, count: usize) -> Vec<f64> {
    let span = last - first;
    if !span.is_finite() || span <= 0.0 || count == 0 {
        return vec![last];
    }
    let unit = 10f64.powf(span.log10().floor() - 2.0);
    let span = (span / unit).ceil() * unit;
    (1..=count).map(|k| first + span * k as f64 / count as f64).collect()
}

/// Index of the frame nearest `t_s` (the earlier one on a tie); `None` when there is none.
fn nearest_frame(fronts: &[Front], t_s: f64) -> Option<usize> {
    let after = fronts.partition_point(|f| f.t_s < t_s);
    let before = after.checked_sub(1);
    match (before, fronts.get(after)) {
        (Some(b), Some(a)) => {
            let tb = fronts.get(b).map_or(f64::INFINITY, |f| (t_s - f.t_s).abs());
            Some(if (a.t_s - t_s).abs() < tb { after } else { b })
        }
        (Some(b), None) => Some(b),
        (None, Some(_)) => Some(after),
        (None, None) => None,
    }
}

/// Times ascending without repeats.
fn sorted_times(mut times: Vec<f64>) -> Vec<f64> {
    times.sort_by(f64::total_cmp);
    times.dedup();
    times
}

// ---------------------------------------------------------------------------------------------
// fronts
// ---------------------------------------------------------------------------------------------

fn fronts_command(args: FrontsArgs) -> Result<(), String> {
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

// ---------------------------------------------------------------------------------------------
// info
// ---------------------------------------------------------------------------------------------

fn info(args: InfoArgs) -> Result<(), String> {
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

// ---------------------------------------------------------------------------------------------
// plot
// ---------------------------------------------------------------------------------------------

fn plot_command(args: PlotArgs) -> Result<(), String> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use firetrack_sim::fire::Ring;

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
    fn ignitions_moisture_sizes() {
        assert_eq!(parse_ignition("1,2"), Ok(Ignition { x_m: 1.0, y_m: 2.0, t_s: 0.0 }));
        assert_eq!(parse_ignition("1,2,30"), Ok(Ignition { x_m: 1.0, y_m: 2.0, t_s: 30.0 }));
        assert!(parse_ignition("1").is_err());
        assert!(parse_ignition("1,2,3,4").is_err());
        assert_eq!(
            parse_moisture("herb=45%"),
            Ok(MoistureSetting { class: MoistureClass::Herb, fraction: 0.45 })
        );
        assert!(parse_moisture("leaf=4").unwrap_err().contains("`leaf`"));
        assert!(parse_moisture("1h=600").is_err());
        assert_eq!(parse_size("640x480"), Ok((640, 480)));
        assert!(parse_size("10x480").is_err());
        assert!(parse_extent("0,0,10,-1").is_err());
    }

    #[test]
    fn nearest_frames() {
        let f = |t_s| Front { t_s, rings: vec![Ring::new(vec![(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)])] };
        let frames = [f(0.0), f(10.0), f(20.0)];
        assert_eq!(nearest_frame(&frames, -5.0), Some(0));
        assert_eq!(nearest_frame(&frames, 4.0), Some(0));
        assert_eq!(nearest_frame(&frames, 5.0), Some(0));
        assert_eq!(nearest_frame(&frames, 6.0), Some(1));
        assert_eq!(nearest_frame(&frames, 99.0), Some(2));
        assert_eq!(nearest_frame(&[], 1.0), None);
    }

    #[test]
    fn round_times() {
        assert_eq!(nice_step(1999.4), 2000.0);
        assert_eq!(nice_step(2000.0), 2000.0);
        assert_eq!(nice_step(2001.0), 2500.0);
        assert_eq!(nice_step(0.3), 0.5);
        let t = table_times(0.0, 17_994.3, 10);
        assert_eq!(t.len(), 10);
        assert_eq!(t.get(1), Some(&2000.0));
        assert_eq!(t.get(8), Some(&16_000.0));
        assert_eq!(t.last(), Some(&17_994.3));
        assert_eq!(table_times(0.0, 18_000.0, 10).len(), 10);
        assert_eq!(plot_times(0.0, 17_994.3, 4), vec![4500.0, 9000.0, 13_500.0, 18_000.0]);
        assert_eq!(plot_times(0.0, 14_395.0, 4), vec![3600.0, 7200.0, 10_800.0, 14_400.0]);
    }

    #[test]
    fn every_scenario_listed() {
        let list = scenario_list();
        assert_eq!(list.lines().count(), Scenario::names().len());
        assert!(list.lines().any(|l| l.starts_with("three-zones ") && l.contains("3 ignitions")));
    }
}
