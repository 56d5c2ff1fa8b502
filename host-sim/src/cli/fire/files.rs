//! Fire files as the `fire` subcommands read them: an arrival-time raster, fronts CSV or
//! GeoJSON told apart by name or first bytes; and the checks and contour extractor they share.

use std::io::Read as _;
use std::path::Path;

use firetrack_sim::fire::contour::{self, Extractor};
use firetrack_sim::fire::fronts;
use firetrack_sim::fire::geojson::{self, Crs, GeoOrigin};
use firetrack_sim::fire::{Front, Raster, asc};

/// A fire file's content.
pub(super) enum Fire {
    /// An arrival-time raster.
    Raster(Raster),
    /// Fronts at frame times (from a CSV or GeoJSON), in non-decreasing time.
    Fronts(Vec<Front>),
}

/// A fire file's format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Kind {
    Asc,
    FrontsCsv,
    GeoJson,
}

impl Kind {
    /// The format as a message names it.
    pub(super) fn describe(self) -> &'static str {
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

/// The fire in `path`, of the kind [`kind_of`] tells; `geo_origin` ties a GeoJSON in WGS84 to
/// the local frame.
pub(super) fn read_fire(path: &Path, geo_origin: Option<GeoOrigin>) -> Result<(Kind, Fire), String> {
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

/// That `path`, given to `flag`, ends in one of `extensions`; else the message `why`.
pub(super) fn expect_extension(
    flag: &str,
    path: &Path,
    extensions: &[&str],
    why: &str,
) -> Result<(), String> {
    let name = path.file_name().map(|n| n.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    if extensions.iter().any(|e| name.ends_with(&format!(".{e}"))) {
        Ok(())
    } else {
        Err(format!("{flag} {}: {why}", path.display()))
    }
}

/// The extractor for `raster`, or the message naming `file`.
pub(super) fn extractor(raster: &Raster, file: &Path, spacing_m: Option<f64>) -> Result<Extractor, String> {
    let options = contour::Options { spacing_m, ..contour::Options::default() };
    Extractor::new(raster, &options).map_err(|e| format!("{}: {e}", file.display()))
}
