//! A scenario file and the command line's overrides resolved into a run: every default filled
//! in, every value checked, the fire loaded.

use std::path::Path;
use std::time::Instant;

use firetrack_core::Vec2;
use firetrack_core::config::Config;
use firetrack_core::tracker::{MAX_COORDINATE_M, MAX_GEOFENCES, MAX_HEADING_RAD};
use firetrack_core::uav::{Limits, State};

use crate::fire::scenario::Mission;
use crate::sim::datalink::LinkConfig;
use crate::sim::faults::Faults;
use crate::sim::obstacles::{self, Geofence, TimedObstacle};
use crate::sim::policy::{MAX_UAVS, Policy};
use crate::sim::truth::{Source, Truth};
use crate::sim::{LocalFrame, Setup, UavSetup, ticks_within_limit};

use super::frame::load_fire;
use super::start::start_of;
use super::{
    DEFAULT_SEED, DEFAULT_START_S, DEFAULT_UAVS, Error, Extent, FireTable, Overrides, Resolved, ScenarioFile,
    UavTable,
};

/// The scenario file being resolved, as its errors name it.
struct Origin<'a> {
    /// The file, if it was read from one.
    path: Option<&'a Path>,
    /// Its name in messages: the path, or `scenario`.
    file: String,
}

impl<'a> Origin<'a> {
    fn new(path: Option<&'a Path>) -> Self {
        Self { path, file: path.map_or_else(|| "scenario".to_owned(), |p| p.display().to_string()) }
    }

    /// `field` holds an impossible value: `why`.
    fn field(&self, field: &str, why: &str) -> Error {
        Error::Field { file: self.file.clone(), field: field.to_owned(), why: why.to_owned() }
    }

    /// A value of the file, `key`, as messages name it.
    fn key(&self, key: &str) -> String {
        format!("{}: {key}", self.file)
    }
}

/// The run's obstacles (the file's, in the local frame, or the built-in ones of the fire's
/// mission window) after checking them and the file's geofences.
fn resolve_obstacles(
    file: &ScenarioFile,
    mission: Option<&Mission>,
    truth: &mut Truth,
    to_local: &dyn Fn([f64; 2]) -> [f64; 2],
    origin: &Origin<'_>,
) -> Result<Vec<TimedObstacle>, Error> {
    let obstacles = match &file.obstacles {
        Some(list) => {
            for (i, o) in list.iter().enumerate() {
                o.validate().map_err(|source| Error::Obstacle {
                    file: origin.file.clone(),
                    index: i + 1,
                    source,
                })?;
            }
            list.iter()
                .map(|o| TimedObstacle {
                    vertices: o.vertices.iter().copied().map(to_local).collect(),
                    ..o.clone()
                })
                .collect()
        }
        None => {
            let window =
                mission.map_or((obstacles::BUILTIN_FROM_S, obstacles::BUILTIN_TO_S), |m| m.obstacles_s);
            if truth.horizon_s() >= window.0 {
                obstacles::builtin_between(&truth.front_at(window.0), window)
            } else {
                Vec::new()
            }
        }
    };

    if file.geofences.len() > MAX_GEOFENCES {
        return Err(Error::TooManyGeofences { file: origin.file.clone(), count: file.geofences.len() });
    }
    for (i, g) in file.geofences.iter().enumerate() {
        g.validate().map_err(|source| Error::Geofence {
            file: origin.file.clone(),
            index: i + 1,
            name: g.name.clone(),
            source,
        })?;
    }
    Ok(obstacles)
}

/// UAV `k`'s start and failure time: the `[[uav]]` table `t` over the default start `d`, in the
/// local frame whose origin is `origin_m` (the policy is left at its default for the caller).
fn resolve_uav(
    k: usize,
    t: &UavTable,
    d: State,
    origin_m: [f64; 2],
    limits: &Limits,
    failure: Option<f64>,
    origin: &Origin<'_>,
) -> Result<UavSetup, Error> {
    let num = |v: Option<f64>, dflt: f32, what: &str, limit: f32| -> Result<f32, Error> {
        match v {
            None => Ok(dflt),
            Some(x) if x.abs() <= f64::from(limit) => Ok(x as f32),
            Some(_) => Err(origin.field(
                &format!("uav[{}].{what}", k + 1),
                &format!("must be a finite number within ±{limit}"),
            )),
        }
    };
    // Within what the flight computer takes (positions, headings) or holds (`f32`).
    let far = MAX_COORDINATE_M;
    // A start the file gives is in the fire source's coordinates.
    let local = |v: Option<f64>, axis: usize| v.map(|x| x - origin_m[axis]);
    let start = State {
        position: Vec2::new(
            num(local(t.x_m, 0), d.position.x, "x_m", far)?,
            num(local(t.y_m, 1), d.position.y, "y_m", far)?,
        ),
        speed_m_s: num(t.speed_m_s, d.speed_m_s, "speed_m_s", f32::MAX)?,
        heading_rad: num(t.heading_rad, d.heading_rad, "heading_rad", MAX_HEADING_RAD)?,
    };
    if !(limits.speed_min_m_s..=limits.speed_max_m_s).contains(&start.speed_m_s) {
        return Err(origin.field(
            &format!("uav[{}].speed_m_s", k + 1),
            &format!(
                "{} m/s is outside the flight limits [{}, {}] m/s",
                start.speed_m_s, limits.speed_min_m_s, limits.speed_max_m_s
            ),
        ));
    }
    if let Some(f) = t.fail_at_s
        && !f.is_finite()
    {
        return Err(origin.field(&format!("uav[{}].fail_at_s", k + 1), "must be a finite time"));
    }
    if failure.is_some() && t.fail_at_s.is_some() {
        return Err(origin.field(
            &format!("uav[{}].fail_at_s", k + 1),
            "is given twice, as [[faults.uav_failure]] and in [[uav]]; keep one",
        ));
    }
    Ok(UavSetup { start, policy: Policy::default(), fail_at_s: failure.or(t.fail_at_s) })
}

/// Resolves a scenario file (read from `dir`, for relative paths) and the command line's
/// overrides into a run: loads the fire, fills in defaults, checks every value.
///
/// # Errors
/// [`Error`], one line naming the file (`origin`) and the field, or the fire file and its
/// problem.
pub fn resolve(file: &ScenarioFile, origin: Option<&Path>, over: &Overrides) -> Result<Resolved, Error> {
    let origin = &Origin::new(origin);
    let fire = file.fire.clone().unwrap_or_default();
    let source = fire_source(&fire, origin, over)?;
    if let Err(source) = file.flight.validate() {
        return Err(Error::Flight { file: origin.file.clone(), fitted: false, source });
    }
    let file = &with_faults(file, over);
    let datalink = datalink(file, origin)?;
    if let Err((name, why)) = file.sensor.validate() {
        return Err(origin.field(name, why));
    }

    let started = Instant::now();
    let (mut truth, name, mission, frame) = load_fire(&source, fire.frame_interval_s, &file.flight)?;
    let flight = fitted_to_fire(&file.flight, &frame, origin)?;
    let to_local = |[x, y]: [f64; 2]| [x - frame.origin_m[0], y - frame.origin_m[1]];
    let fire_s = started.elapsed().as_secs_f64();

    let (start_s, end_s) = times(file, over, &truth, &source, f64::from(flight.uav.dt_s), origin)?;
    let team = Team { mission: mission.as_ref(), flight: &flight, origin_m: frame.origin_m };
    let uavs = team.resolve(file, over, (&mut truth, start_s), origin)?;
    let obstacles = resolve_obstacles(file, mission.as_ref(), &mut truth, &to_local, origin)?;

    let setup = Setup {
        name: file.name.clone().unwrap_or(name),
        source,
        start_s,
        end_s,
        seed: over.seed.or(file.seed).unwrap_or(DEFAULT_SEED),
        uavs,
        datalink,
        mission_key_hex: file.mission_key_hex,
        sensor: file.sensor,
        obstacles,
        geofences: file
            .geofences
            .iter()
            .map(|g| Geofence { vertices: g.vertices.iter().copied().map(to_local).collect(), ..g.clone() })
            .collect(),
        frame,
        faults: Faults { datalink: None, uav_failure: Vec::new(), ..file.faults.clone() },
        flight,
        record_inputs: false,
    };
    Ok(Resolved { setup, truth, fire_s })
}

/// Where the fire comes from: the command line's source, else the file's `[fire]` table (its
/// relative paths read from the file's directory), after checking the table.
fn fire_source(fire: &FireTable, origin: &Origin<'_>, over: &Overrides) -> Result<Source, Error> {
    if !(fire.frame_interval_s.is_finite() && fire.frame_interval_s > 0.0) {
        return Err(origin.field("fire.frame_interval_s", "must be a positive number of seconds"));
    }
    if let Some(s) = &over.source {
        return Ok(s.clone());
    }
    let given = [fire.builtin.is_some(), fire.asc.is_some(), fire.fronts.is_some()];
    if given.iter().filter(|g| **g).count() > 1 {
        return Err(origin.field("fire", "must give one of `builtin`, `asc` and `fronts`, not several"));
    }
    let dir = origin.path.and_then(Path::parent).unwrap_or(Path::new(""));
    if let Some(name) = &fire.builtin {
        Ok(Source::Builtin(name.clone()))
    } else if let Some(p) = &fire.asc {
        Ok(Source::Asc(dir.join(p)))
    } else if let Some(p) = &fire.fronts {
        Ok(Source::Fronts(dir.join(p)))
    } else {
        Err(Error::NoFire { path: origin.path.map(Path::to_path_buf) })
    }
}

/// The file with the command line's `--faults` in place of its own: a faults file that gives
/// the datalink's faults or failures replaces the file's in either spelling.
fn with_faults(file: &ScenarioFile, over: &Overrides) -> ScenarioFile {
    let mut file = file.clone();
    if let Some(f) = &over.faults {
        if f.datalink.is_some() {
            file.datalink = None;
        }
        if !f.uav_failure.is_empty() {
            file.uav.iter_mut().for_each(|u| u.fail_at_s = None);
        }
        file.faults = f.clone();
    }
    file
}

/// The datalink's faults, in either spelling (`[faults.datalink]` or the older `[datalink]`),
/// but not both.
fn datalink(file: &ScenarioFile, origin: &Origin<'_>) -> Result<LinkConfig, Error> {
    match (file.datalink, file.faults.datalink) {
        (Some(_), Some(_)) => {
            Err(origin.field("datalink", "is given twice, as [faults.datalink] and as [datalink]; keep one"))
        }
        (Some(old), None) => match old.validate() {
            Ok(()) => Ok(old),
            Err((name, why)) => Err(origin.field(name, &why)),
        },
        (None, given) => Ok(given.unwrap_or_default()),
    }
}

/// The flight configuration with its mission area fitted to the fire's local `frame`: the
/// flight computers normalise and quantise over it.
fn fitted_to_fire(flight: &Config, frame: &LocalFrame, origin: &Origin<'_>) -> Result<Config, Error> {
    // The belief's point spacing stays as configured: on the 30 km fire (three-zones at 150 m
    // cells, 3 UAVs, seed 1) a spacing grown with the area to 150 m scored 83.3 % from 2000 s,
    // 30 m 88.9 %.
    let mut flight = flight.clone();
    (flight.map.width_m, flight.map.height_m) = (frame.width_m as f32, frame.height_m as f32);
    match flight.validate() {
        Ok(()) => Ok(flight),
        Err(source) => Err(Error::Flight { file: origin.file.clone(), fitted: true, source }),
    }
}

/// The run's first and last tick, s: the file's start (default [`DEFAULT_START_S`]), the
/// command line's end or the file's (default: the fire's horizon), in ticks of `dt_s`.
fn times(
    file: &ScenarioFile,
    over: &Overrides,
    truth: &Truth,
    source: &Source,
    dt_s: f64,
    origin: &Origin<'_>,
) -> Result<(f64, f64), Error> {
    let start_s = file.start_s.unwrap_or(DEFAULT_START_S);
    // Times, speeds and headings reach the flight computer as `f32`: a finite `f64` of 1e39
    // would reach it as an infinity.
    let fits_f32 = |v: f64| (v as f32).is_finite();
    if !(fits_f32(start_s) && start_s >= 0.0) {
        return Err(origin.field("start_s", "must be a time of at least 0 s"));
    }
    let end_s = match (over.end_s, file.end_s) {
        (Some(t), _) => {
            if !fits_f32(t) {
                return Err(Error::EndNotFinite { end_s: t });
            }
            t
        }
        (None, Some(t)) => {
            if !fits_f32(t) {
                return Err(origin.field("end_s", "must be a finite time"));
            }
            t
        }
        (None, None) => truth.horizon_s(),
    };
    let what = || if over.end_s.is_some() { "--end-s".to_owned() } else { origin.key("end_s") };
    if end_s < start_s {
        return Err(Error::EndBeforeStart { what: what(), end_s, start_s });
    }
    if !ticks_within_limit(start_s, end_s, dt_s) {
        return Err(Error::TooManyTicks { start_s, end_s, dt_s });
    }
    if end_s > truth.horizon_s() + 1e-6 {
        let (horizon_s, fire) = (truth.horizon_s(), source.describe());
        return Err(Error::BeyondHorizon { what: what(), end_s, horizon_s, fire });
    }
    Ok((start_s, end_s))
}

/// What the team's starts are resolved against.
struct Team<'a> {
    /// The built-in's mission (its own starts), none on a replayed fire.
    mission: Option<&'a Mission>,
    /// The flight configuration, its mission area fitted to the fire.
    flight: &'a Config,
    /// The local frame's origin in the fire source's coordinates, m.
    origin_m: [f64; 2],
}

impl Team<'_> {
    /// The team: its size (the command line's, else the file's `[[uav]]` count, else the
    /// mission's), each UAV's start, failure and policy, after checking the file's faults
    /// against that size. On a replayed fire the starts are placed about the front `truth`
    /// holds at `start_s`.
    fn resolve(
        &self,
        file: &ScenarioFile,
        over: &Overrides,
        (truth, start_s): (&mut Truth, f64),
        origin: &Origin<'_>,
    ) -> Result<Vec<UavSetup>, Error> {
        let own_team = self.mission.map_or(DEFAULT_UAVS, |m| m.team.len());
        let n = over.uavs.unwrap_or(if file.uav.is_empty() { own_team } else { file.uav.len() });
        if n == 0 || n > MAX_UAVS {
            let what = if over.uavs.is_some() { "--uavs".to_owned() } else { origin.key("[[uav]]") };
            return Err(Error::TeamSize { what, uavs: n });
        }
        if let Err((name, why)) = file.faults.validate(n) {
            return Err(origin.field(&name, &why));
        }
        let limits = self.flight.uav.limits;
        let first = self.mission.is_none().then(|| truth.front_at(start_s)).and_then(|front| {
            let points: Vec<&(f64, f64)> = front.rings.iter().flat_map(|r| &r.points_m).collect();
            (!points.is_empty()).then(|| Extent::of(points))
        });
        let mut uavs = Vec::with_capacity(n);
        for k in 0..n {
            let d = start_of(self.mission, k, n, self.flight, first);
            let t = file.uav.get(k).copied().unwrap_or_default();
            let failure = file.faults.uav_failure.iter().find(|f| f.uav == k + 1).map(|f| f.at_s);
            let mut uav = resolve_uav(k, &t, d, self.origin_m, &limits, failure, origin)?;
            uav.policy = over.policy.or(t.policy).unwrap_or_default();
            uavs.push(uav);
        }
        Ok(uavs)
    }
}
