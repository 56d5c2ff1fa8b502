//! The fire of a run: read from its source, and moved into the run's local frame so the
//! flight computers' `f32` positions keep their precision wherever the source lies.

use std::path::Path;

use firetrack_core::config::Config;

use crate::fire::scenario::{Mission, Scenario};
use crate::fire::{Front, Raster, asc, fronts};
use crate::sim::LocalFrame;
use crate::sim::truth::{self, Source, Truth};

use super::builtin::unknown_scenario;
use super::{Error, Extent, FRONTS_MARGIN_M, FrameError, MAX_AREA_M};

/// A fire as read, in its source's coordinates.
enum Fire {
    /// An arrival-time raster, complete to the horizon if one is given (else its last arrival).
    Raster(Box<Raster>, Option<f64>),
    /// Recorded fronts.
    Fronts(Vec<Front>),
}

impl Fire {
    /// The bounding box of what the source covers: a raster's grid, a recording's rings.
    fn extent(&self) -> Extent {
        match self {
            Self::Raster(r, _) => {
                let (x0, y0) = r.origin_m;
                Extent { lo: (x0, y0), hi: (x0 + r.cols as f64 * r.cell_m, y0 + r.rows as f64 * r.cell_m) }
            }
            Self::Fronts(list) => Extent::of(list.iter().flat_map(|f| &f.rings).flat_map(|r| &r.points_m)),
        }
    }

    /// Moves it into the frame whose origin is `origin_m`.
    fn shift(&mut self, origin_m: (f64, f64)) {
        let (ox, oy) = origin_m;
        match self {
            Self::Raster(r, _) => r.origin_m = (r.origin_m.0 - ox, r.origin_m.1 - oy),
            Self::Fronts(list) => {
                for p in list.iter_mut().flat_map(|f| &mut f.rings).flat_map(|r| &mut r.points_m) {
                    *p = (p.0 - ox, p.1 - oy);
                }
            }
        }
    }

    fn into_truth(self, frame_interval_s: f64) -> Result<Truth, truth::Error> {
        match self {
            Self::Raster(r, horizon_s) => Truth::from_raster(&r, frame_interval_s, horizon_s),
            Self::Fronts(list) => Truth::from_fronts(list),
        }
    }
}

/// Reads the fire: the fire in its source's coordinates, a name for the run, and a built-in's
/// mission (its team and obstacles; none for a replayed fire).
fn read_fire(source: &Source) -> Result<(Fire, String, Option<Mission>), Error> {
    match source {
        Source::Builtin(name) => {
            let scenario = Scenario::builtin(name).ok_or_else(|| unknown_scenario(name))?;
            let raster =
                scenario.generate().map_err(|source| Error::Generate { name: name.clone(), source })?;
            Ok((
                Fire::Raster(Box::new(raster), Some(scenario.horizon_s)),
                name.clone(),
                Mission::builtin(name),
            ))
        }
        Source::Asc(path) => {
            let raster = asc::read_path(path).map_err(Error::Asc)?;
            if raster.last_arrival_s().is_none() {
                return Err(Error::NeverBurns { path: path.clone() });
            }
            Ok((Fire::Raster(Box::new(raster), None), stem(path), None))
        }
        Source::Fronts(path) => {
            let list = fronts::read_path(path).map_err(Error::Fronts)?;
            if list.iter().all(|f| f.rings.is_empty()) {
                return Err(Error::NoRing { path: path.clone() });
            }
            Ok((Fire::Fronts(list), stem(path), None))
        }
    }
}

/// Where the run's local frame lies on a fire whose source covers `extent` (its own
/// coordinates), for a configured mission area of `width_m × height_m` (`flight.map`).
///
/// A fire inside `[0, width] × [0, height]` is flown where it is (the built-ins, and any file
/// in their frame). Any other — a raster in UTM coordinates, a recording far from the origin,
/// a fire larger than the area — is flown in a local frame: a mission area that covers the
/// source (a recording's rings with [`FRONTS_MARGIN_M`] about them), at least the configured
/// size, centred on the fire; the frame's origin is its south-west corner. A source larger
/// than [`MAX_AREA_M`] on a side is refused.
///
/// # Errors
/// [`FrameError`] naming `what` when the source is larger than [`MAX_AREA_M`], or not finite.
pub fn local_frame(
    extent: Extent,
    margin_m: f64,
    width_m: f64,
    height_m: f64,
    what: &str,
) -> Result<LocalFrame, FrameError> {
    let Extent { lo: (x0, y0), hi: (x1, y1) } = extent;
    if ![x0, y0, x1, y1].iter().all(|v| v.is_finite()) || x1 < x0 || y1 < y0 {
        return Err(FrameError::NotFinite { what: what.to_owned() });
    }
    let (w, h) = (x1 - x0, y1 - y0);
    if w > MAX_AREA_M || h > MAX_AREA_M {
        return Err(FrameError::TooLarge { what: what.to_owned(), width_m: w, height_m: h });
    }
    if x0 >= 0.0 && y0 >= 0.0 && x1 <= width_m && y1 <= height_m {
        return Ok(LocalFrame { origin_m: [0.0, 0.0], width_m, height_m });
    }
    let width_m = (w + 2.0 * margin_m).max(width_m).min(MAX_AREA_M);
    let height_m = (h + 2.0 * margin_m).max(height_m).min(MAX_AREA_M);
    // Measured from the source's own corner: a raster as large as the area gets its corner as
    // the origin exactly, and flies bit for bit as it would at the origin.
    let origin_m = [x0 - 0.5 * (width_m - w), y0 - 0.5 * (height_m - h)];
    Ok(LocalFrame { origin_m, width_m, height_m })
}

/// Loads the fire into the run's local frame ([`local_frame`]): the truth, a name for the run,
/// a built-in's mission, and the frame.
pub(super) fn load_fire(
    source: &Source,
    frame_interval_s: f64,
    flight: &Config,
) -> Result<(Truth, String, Option<Mission>, LocalFrame), Error> {
    let (mut fire, name, mission) = read_fire(source)?;
    let what = match source {
        Source::Builtin(name) => format!("scenario {name}"),
        Source::Asc(p) | Source::Fronts(p) => p.display().to_string(),
    };
    let margin_m = if matches!(fire, Fire::Fronts(_)) { FRONTS_MARGIN_M } else { 0.0 };
    let frame = local_frame(
        fire.extent(),
        margin_m,
        f64::from(flight.map.width_m),
        f64::from(flight.map.height_m),
        &what,
    )?;
    fire.shift((frame.origin_m[0], frame.origin_m[1]));
    let truth =
        fire.into_truth(frame_interval_s).map_err(|source| Error::Truth { fire: Some(what), source })?;
    Ok((truth, name, mission, frame))
}

fn stem(path: &Path) -> String {
    let name =
        path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
    name.trim_end_matches(".gz").trim_end_matches(".csv").trim_end_matches(".asc").to_owned()
}
