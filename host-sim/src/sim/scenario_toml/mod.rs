//! Scenario files: a whole run as TOML — fire, UAVs, datalink, obstacles and the flight
//! computers' configuration — as `firetrack scenario show NAME` prints and `firetrack simulate
//! --config FILE` reads.
//!
//! ```toml
//! name = "three-zones"
//! seed = 1
//! start_s = 300.0
//! end_s = 18000.0
//!
//! [fire]
//! builtin = "three-zones"     # or: asc = "fire.asc", or: fronts = "fronts.csv.gz"
//! frame_interval_s = 10.0
//!
//! [sensor]                   # the fire detector's errors: see `super::camera::Detector`
//! disturbance_m = 0.0         # each point, uniformly within this radius
//! frame_bias_m = 0.0          # each frame's common offset, uniformly within this radius
//! missed_share = 0.0          # points not reported, one by one
//! smoke_share = 0.0           # frames with a stretch of every line hidden ...
//! smoke_stretch_m = 300.0     # ... this long
//! false_alarm_every_frames = 0.0  # mean frames between false alarms (0: none) ...
//! false_alarm_length_m = 100.0    # ... each a straight line this long in the footprint
//!
//! [faults]                   # every injected fault: see `super::faults`
//! camera_dropout_rate = 0.0
//!
//! [faults.gnss]
//! position_sigma_m = 0.0
//!
//! [faults.datalink]
//! drop_rate = 0.0
//! delay_ticks = 0
//! jitter_ticks = 0
//! corrupt_rate = 0.0
//!
//! [[uav]]
//! x_m = 4000.0
//! y_m = 5000.0
//! speed_m_s = 18.0
//! heading_rad = 0.3141592653589793
//! policy = "firetrack"
//!
//! [[obstacles]]
//! name = "triangle"
//! vertices = [[3000.0, 4600.0], [2948.0, 4510.0], [3052.0, 4510.0]]
//! from_s = 6000.0
//! to_s = 7000.0
//!
//! [[geofences]]               # no-fly zones known before flight: always active, at most 4
//! name = "school"
//! vertices = [[3400.0, 3900.0], [3800.0, 3900.0], [3800.0, 4200.0], [3400.0, 4200.0]]
//!
//! [flight.cost]                # the flight computer's Config, as `firetrack config defaults`
//! alpha = 0.9
//! ```
//!
//! Every field may be left out: it takes its default (the fire then comes from the command
//! line; the UAVs and the obstacles from the built-in scenario whose fire it is, its team and
//! its obstacles' window, or on a replayed fire from §3.4's; `[flight]` from `firetrack config
//! defaults`, which is not every built-in's own: `scenario show` writes that out, and
//! `simulate --scenario NAME` without a file flies it).
//! An unknown field is an error naming it and its line; an impossible value is an error naming
//! the file and the field (`flight.cost.alpha`, `uav[2].speed_m_s`, `geofences[1]`). Relative paths are read
//! from the scenario file's directory.
//!
//! The datalink's faults and UAV failures were once a top-level `[datalink]` table and a
//! `fail_at_s` in `[[uav]]`; both spellings are still read, and giving one fault in both places
//! is an error.

use std::path::{Path, PathBuf};
use std::time::Instant;

use firetrack_core::Vec2;
use firetrack_core::config::Config;
use firetrack_core::tracker::{MAX_COORDINATE_M, MAX_GEOFENCES, MAX_HEADING_RAD};
use firetrack_core::uav::{Limits, State};
use serde::{Deserialize, Serialize};

use super::datalink::{KeyHex, LinkConfig};
use super::faults::Faults;
use super::obstacles::{self, Geofence, TimedObstacle};
use super::policy::{MAX_UAVS, Policy};
use super::truth::{Source, Truth};
use super::{
    DEFAULT_START_S, Extent, LocalFrame, Setup, UavSetup, default_start, replay_start, ticks_within_limit,
};
use crate::config::toml_error;
use crate::fire::scenario::{Mission, Scenario};
use crate::fire::{Front, Raster, asc, fronts};

/// Largest side of a mission area, m: what a flight computer's map holds (`map.width_m`,
/// `map.height_m` ≤ 30 km; its 16-bit history grid is 0.46 m there).
pub const MAX_AREA_M: f64 = 30_000.0;
/// Room kept about a recorded fire's rings when the mission area is fitted to them, m: the
/// UAVs start and turn outside the front.
pub const FRONTS_MARGIN_M: f64 = 1_000.0;

/// The seed of a run that names none.
pub const DEFAULT_SEED: u64 = 1;
/// UAVs in a run that names no number.
pub const DEFAULT_UAVS: usize = 2;
/// Time between the true fronts contoured from a raster, s.
pub const DEFAULT_FRAME_INTERVAL_S: f64 = 10.0;

/// A scenario file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScenarioFile {
    /// The scenario's name (default: the built-in fire's name, or the fire file's stem).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The seed of every random draw.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// First tick, s (default 300: the dissertation assumes the first 300 s are known).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start_s: Option<f64>,
    /// Last tick, s (default: the fire's horizon).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub end_s: Option<f64>,
    /// Where the fire comes from.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fire: Option<FireTable>,
    /// The datalink's mission key, 64 hex digits; left out: derived from the seed. Never
    /// written out (`summary.json`, `scenario show` and `Debug` leave it out). Not a fault:
    /// `--faults` leaves it as it is.
    #[serde(skip_serializing)]
    pub mission_key_hex: Option<KeyHex>,
    /// The cameras.
    pub sensor: SensorTable,
    /// The older spelling of `[faults.datalink]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub datalink: Option<LinkConfig>,
    /// Injected faults: camera, GNSS, obstacles, datalink, failures.
    pub faults: Faults,
    /// The UAVs, in team order (`[[uav]]`).
    pub uav: Vec<UavTable>,
    /// Obstacles (`[[obstacles]]`); left out: the built-in placement; `obstacles = []`: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub obstacles: Option<Vec<TimedObstacle>>,
    /// No-fly zones (`[[geofences]]`), always active, given to every flight computer at the
    /// start over the datalink's fence message; at most [`MAX_GEOFENCES`].
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub geofences: Vec<Geofence>,
    /// The flight computers' configuration.
    pub flight: Config,
}

/// The `[fire]` table: exactly one of `builtin`, `asc`, `fronts`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FireTable {
    /// A built-in scenario's fire, generated.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub builtin: Option<String>,
    /// An arrival-time raster (ESRI ASCII grid).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub asc: Option<PathBuf>,
    /// A fronts CSV, plain or gzipped.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fronts: Option<PathBuf>,
    /// Time between the fronts contoured from a raster, s.
    pub frame_interval_s: f64,
}

impl Default for FireTable {
    fn default() -> Self {
        Self { builtin: None, asc: None, fronts: None, frame_interval_s: DEFAULT_FRAME_INTERVAL_S }
    }
}

/// The `[sensor]` table: the fire detector's errors.
pub type SensorTable = super::camera::Detector;

/// One `[[uav]]`: fields left out take the starting-state rule's values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UavTable {
    /// Start east, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub x_m: Option<f64>,
    /// Start north, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y_m: Option<f64>,
    /// Start speed, m/s (within the flight limits).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_m_s: Option<f64>,
    /// Start heading from east, counter-clockwise, rad.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heading_rad: Option<f64>,
    /// Its policy (default `firetrack`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub policy: Option<Policy>,
    /// When it fails, s (the older spelling of `[[faults.uav_failure]]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fail_at_s: Option<f64>,
}

/// What the command line sets over a scenario file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// The fire.
    pub source: Option<Source>,
    /// Team size.
    pub uavs: Option<usize>,
    /// Last tick, s.
    pub end_s: Option<f64>,
    /// The seed.
    pub seed: Option<u64>,
    /// Every UAV's policy.
    pub policy: Option<Policy>,
    /// The faults, in place of the file's (`--faults`): its datalink faults and failures, when
    /// given, replace the file's in either spelling.
    pub faults: Option<Faults>,
}

/// A resolved run: the setup, its truth, and how long loading the fire took.
pub struct Resolved {
    /// The run.
    pub setup: Setup,
    /// The fire.
    pub truth: Truth,
    /// Wall time to generate or read the fire, s.
    pub fire_s: f64,
}

/// Parses a scenario file's text; `path` names it in errors.
///
/// # Errors
/// One line: `FILE:LINE:COLUMN: reason (the line)` for bad TOML, unknown fields and values of
/// the wrong type.
pub fn parse(text: &str, path: &Path) -> Result<ScenarioFile, String> {
    toml::from_str(text).map_err(|e| toml_error(path, text, &e))
}

/// Reads a scenario file.
///
/// # Errors
/// One line naming the file and what is wrong.
pub fn load(path: &Path) -> Result<ScenarioFile, String> {
    let text = crate::input::read_text(path, crate::input::MAX_TOML_BYTES)?;
    parse(&text, path)
}

/// A faults file: only a `[faults]` table, as `--faults FILE` reads it.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FaultsFile {
    #[serde(default)]
    faults: Faults,
}

/// Reads a faults file (a TOML file holding only a `[faults]` table).
///
/// # Errors
/// One line naming the file, and its line for bad TOML or unknown fields.
pub fn load_faults(path: &Path) -> Result<Faults, String> {
    let text = crate::input::read_text(path, crate::input::MAX_TOML_BYTES)?;
    let file: FaultsFile = toml::from_str(&text).map_err(|e| toml_error(path, &text, &e))?;
    Ok(file.faults)
}

/// `core`'s configuration error with its field names under `flight.`.
fn flight_error(path: &Path, e: &firetrack_core::config::Error) -> String {
    // The message names fields between backticks; every one of them is a Config path.
    let text = e.to_string();
    let mut out = String::new();
    for (i, part) in text.split('`').enumerate() {
        if i > 0 {
            out.push('`');
        }
        if i % 2 == 1 {
            out.push_str("flight.");
        }
        out.push_str(part);
    }
    format!("{}: {out}", path.display())
}

/// The built-in scenario `name` as a file: every value explicit, the UAVs of a team of `uavs`,
/// the obstacles placed on its fire (which is generated for that), the experiment's own flight
/// configuration ([`Mission::flight`]).
///
/// # Errors
/// A message for an unknown name.
pub fn builtin(name: &str, uavs: usize) -> Result<ScenarioFile, String> {
    let scenario = Scenario::builtin(name).ok_or_else(|| unknown_scenario(name))?;
    let mission = Mission::builtin(name).ok_or_else(|| unknown_scenario(name))?;
    let raster = scenario.generate().map_err(|e| format!("scenario {name}: {e}"))?;
    let mut truth = Truth::from_raster(&raster, DEFAULT_FRAME_INTERVAL_S, Some(scenario.horizon_s))?;
    let flight = mission.flight();
    let uav = (0..uavs)
        .map(|k| {
            let s = start_of(Some(&mission), k, uavs, &flight, None);
            UavTable {
                x_m: Some(f64::from(s.position.x)),
                y_m: Some(f64::from(s.position.y)),
                speed_m_s: Some(f64::from(s.speed_m_s)),
                heading_rad: Some(exact_heading(s.heading_rad)),
                policy: Some(Policy::Firetrack),
                fail_at_s: None,
            }
        })
        .collect();
    let window = mission.obstacles_s;
    Ok(ScenarioFile {
        name: Some(name.to_owned()),
        seed: Some(DEFAULT_SEED),
        start_s: Some(DEFAULT_START_S),
        end_s: Some(scenario.horizon_s),
        fire: Some(FireTable { builtin: Some(name.to_owned()), ..FireTable::default() }),
        mission_key_hex: None,
        sensor: SensorTable::default(),
        datalink: None,
        faults: Faults { datalink: Some(LinkConfig::default()), ..Faults::default() },
        uav,
        obstacles: Some(obstacles::builtin_between(&truth.front_at(window.0), window)),
        geofences: Vec::new(),
        flight,
    })
}

/// What `--scenario NAME` flies without a scenario file: the built-in's flight configuration;
/// its team, obstacles and times are filled in by [`resolve`] (the same as [`builtin`] gives).
///
/// # Errors
/// A message for an unknown name.
pub fn builtin_defaults(name: &str) -> Result<ScenarioFile, String> {
    let mission = Mission::builtin(name).ok_or_else(|| unknown_scenario(name))?;
    Ok(ScenarioFile { flight: mission.flight(), ..ScenarioFile::default() })
}

/// UAV `k`'s start in a team of `n`: a built-in's ([`Mission::start`]), a larger team's on a
/// built-in ([`default_start`]), or on a replayed fire the rule about its front at the start,
/// `first` ([`replay_start`]).
fn start_of(mission: Option<&Mission>, k: usize, n: usize, flight: &Config, first: Option<Extent>) -> State {
    let area = (flight.map.width_m, flight.map.height_m);
    match (mission, mission.and_then(|m| m.start(k, n))) {
        (_, Some(u)) => {
            State { position: Vec2::new(u.x_m, u.y_m), speed_m_s: u.speed_m_s, heading_rad: u.heading_rad }
        }
        (Some(_), None) => default_start(k, n, area.0, area.1),
        (None, None) => replay_start(k, n, first, area, &flight.uav.limits),
    }
}

/// The built-in scenario `name` as `firetrack scenario show` prints it: [`builtin`] as TOML,
/// each value the dissertation gives under a comment naming its section and quoting it.
///
/// # Errors
/// A message for an unknown name.
pub fn builtin_toml(name: &str, uavs: usize) -> Result<String, String> {
    let file = builtin(name, uavs)?;
    let mission = Mission::builtin(name).ok_or_else(|| unknown_scenario(name))?;
    let mut notes: Vec<(String, String)> = vec![
        (
            "start_s".into(),
            "§3.4: \"assume the first 300 seconds (5 minutes) fire data is obtained to train the first \
             network\" (§4.1.1: \"the first training starts with 300s\")"
                .into(),
        ),
        ("end_s".into(), mission.horizon_source.into()),
        ("fire.builtin".into(), mission.fire_source.into()),
        ("flight.uav.limits.speed_min_m_s".into(), mission.limits_source.into()),
        ("flight.uav.limits.bank_max_rad".into(), mission.bank_source.into()),
        ("flight.camera".into(), mission.footprint_source.into()),
        (
            "flight.map.width_m".into(),
            "§3.4: \"the wildland is supposed to be a 200 by 200 cellular place with each cellular has an \
             area of 30 meter by 30 meter\""
                .into(),
        ),
        (
            "flight.map.zone_distance_m".into(),
            "§3.4: \"The fire zones sorting distance D_f is 500 meters.\"".into(),
        ),
        ("flight.predictor.retrain_at_s".into(), mission.retrain_source.into()),
        (
            "flight.reduce.trigger_points".into(),
            "§5.3: \"the condition is set to be when the number of firing points greater than 300\"".into(),
        ),
        (
            "flight.cost.alpha".into(),
            "§3.4: \"The Q-function learning rate [...] is defined as alpha=0.9. The negative constant for \
             observable fire points in (35) is -c=-1. The constant in the coefficient term for unobservable \
             fire points in (36) is omega=0.8.\""
                .into(),
        ),
        (
            "flight.cost.safe_distance_m".into(),
            "§3.4: \"The collision avoidance safe distance d_s for in (40) is set to be 200 meters.\"".into(),
        ),
        (
            "flight.cost.collision_weight".into(),
            "§3.4: \"The adjustable constant for UAV collision avoidance penalty term in (41) is mu=10.\""
                .into(),
        ),
        (
            "flight.cost.obstacle_weight".into(),
            "§3.4: \"The constant for obstacle avoidance in (42) is -lambda=-50.\"".into(),
        ),
        (
            "flight.reflex".into(),
            "§3.4: \"1) gives an acceleration -5 m/s^2 to UAVs, 2) if the obstacle is on the left-hand side \
             of the FOV, gives a bank angle pi/4, or if the obstacle is on the right-hand side of FOV, gives \
             a bank angle -pi/4\" (within the bank limit)"
                .into(),
        ),
    ];
    for k in 0..uavs {
        let note = match mission.start(k, uavs) {
            Some(u) if k < mission.team.len() => u.source.to_owned(),
            Some(u) => format!("the third UAV, added: the dissertation's only one, {}", u.source),
            None => format!(
                "firetrack's rule for a team of {uavs} (the dissertation flies at most 3): evenly on a circle \
                 about the map's centre, heading along it, at 16 m/s"
            ),
        };
        notes.push((format!("uav[{}]", k + 1), note));
    }
    let placed = "placed on the true fire line when they appear (firetrack's rule: the dissertation gives \
                  no positions or sizes)";
    for k in 0..file.obstacles.as_ref().map_or(0, Vec::len) {
        notes.push((format!("obstacles[{}]", k + 1), format!("{}; {placed}", mission.obstacles_source)));
    }
    let header = format!(
        "The dissertation's experiment: {}.\nTeam: {}.\nEach value it gives is under a comment naming its section; \
         the others are `firetrack config defaults`.",
        mission.experiment, mission.team_note
    );
    let mut text = annotate(&to_toml(&file)?, &header, &notes);
    text.push_str(GEOFENCE_EXAMPLE);
    Ok(text)
}

/// What `scenario show` ends with: a geofence, commented out (the dissertation has none).
const GEOFENCE_EXAMPLE: &str = "
# No-fly zones known before flight (as PX4 and ArduPilot fences): always active, given to every
# flight computer at the start over the datalink, never entered; at most 4, each of 3 to 8
# vertices in order around it. The dissertation has none; uncomment to add one.
# [[geofences]]
# name = \"school\"
# vertices = [[3400.0, 3900.0], [3800.0, 3900.0], [3800.0, 4200.0], [3400.0, 4200.0]]
";

/// `text` (as [`to_toml`] writes it) with `header` after its first comment lines and each
/// note's comment above the line of its path: `end_s`, `fire.builtin`, `uav[2]` (the second
/// `[[uav]]`), `flight.camera` (a table's header), `flight.uav.limits.bank_max_rad`.
fn annotate(text: &str, header: &str, notes: &[(String, String)]) -> String {
    let comment = |out: &mut String, note: &str| {
        for line in wrap(note, 96) {
            out.push_str("# ");
            out.push_str(&line);
            out.push('\n');
        }
    };
    let mut out = String::with_capacity(text.len() * 2);
    let mut table = String::new();
    let mut counts: Vec<(String, usize)> = Vec::new();
    let mut in_head = true;
    for line in text.lines() {
        if in_head && !line.starts_with('#') {
            in_head = false;
            comment(&mut out, header);
        }
        let path = if let Some(name) = line.strip_prefix("[[").and_then(|l| l.strip_suffix("]]")) {
            let n = match counts.iter_mut().find(|(t, _)| t == name) {
                Some((_, n)) => {
                    *n += 1;
                    *n
                }
                None => {
                    counts.push((name.to_owned(), 1));
                    1
                }
            };
            table = format!("{name}[{n}]");
            Some(table.clone())
        } else if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            table = name.to_owned();
            Some(table.clone())
        } else if let Some((key, _)) = line.split_once(" = ") {
            Some(if table.is_empty() { key.to_owned() } else { format!("{table}.{key}") })
        } else {
            None
        };
        if let Some(path) = path {
            for (_, note) in notes.iter().filter(|(p, _)| *p == path) {
                comment(&mut out, note);
            }
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// `text`'s lines, each broken at spaces into lines of at most `width` characters (a longer
/// word stays whole).
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    for para in text.lines() {
        let mut line = String::new();
        for word in para.split_whitespace() {
            if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
                lines.push(std::mem::take(&mut line));
            }
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(word);
        }
        lines.push(line);
    }
    lines
}

/// A heading as the shortest `f64` that reads back as the same `f32` (π/10 as 0.31415927,
/// not 0.3141592741012573).
fn exact_heading(h: f32) -> f64 {
    h.to_string().parse().unwrap_or(f64::from(h))
}

fn unknown_scenario(name: &str) -> String {
    format!("no built-in scenario `{name}` (there are: {})", Scenario::names().join(", "))
}

/// The file as TOML, with a comment saying what it is.
///
/// # Errors
/// The serialiser's message (not expected).
pub fn to_toml(file: &ScenarioFile) -> Result<String, String> {
    let body = toml::to_string(file).map_err(|e| e.to_string())?;
    // Escaped: a name holding a line break would otherwise end the comment and turn the rest
    // of the name into TOML.
    let name = file.name.as_deref().unwrap_or("scenario").escape_debug();
    Ok(format!(
        "# firetrack scenario `{name}`: edit, then run it with `firetrack simulate --config FILE`.\n\
         # Fields left out take their defaults; units are in the names (s, m, m_s, rad).\n\n{body}"
    ))
}

/// The run's obstacles (the file's, in the local frame, or the built-in ones of the fire's
/// mission window) after checking them and the file's geofences.
fn resolve_obstacles(
    file: &ScenarioFile,
    mission: Option<&Mission>,
    truth: &mut Truth,
    to_local: &dyn Fn([f64; 2]) -> [f64; 2],
    field: &dyn Fn(&str, &str) -> String,
) -> Result<Vec<TimedObstacle>, String> {
    let obstacles = match &file.obstacles {
        Some(list) => {
            for (i, o) in list.iter().enumerate() {
                o.validate().map_err(|why| field(&format!("obstacles[{}]", i + 1), &why))?;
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
        return Err(field(
            "geofences",
            &format!("has {} entries; a flight computer holds at most {MAX_GEOFENCES}", file.geofences.len()),
        ));
    }
    for (i, g) in file.geofences.iter().enumerate() {
        let name = if g.name.is_empty() { String::new() } else { format!("(`{}`) ", g.name) };
        g.validate().map_err(|why| field(&format!("geofences[{}]", i + 1), &format!("{name}{why}")))?;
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
    field: &dyn Fn(&str, &str) -> String,
) -> Result<UavSetup, String> {
    let num = |v: Option<f64>, dflt: f32, what: &str, limit: f32| -> Result<f32, String> {
        match v {
            None => Ok(dflt),
            Some(x) if x.abs() <= f64::from(limit) => Ok(x as f32),
            Some(_) => Err(field(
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
        return Err(field(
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
        return Err(field(&format!("uav[{}].fail_at_s", k + 1), "must be a finite time"));
    }
    if failure.is_some() && t.fail_at_s.is_some() {
        return Err(field(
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
/// One line naming the file (`origin`) and the field, or the fire file and its problem.
pub fn resolve(file: &ScenarioFile, origin: Option<&Path>, over: &Overrides) -> Result<Resolved, String> {
    let where_ = origin.map_or_else(|| "scenario".to_owned(), |p| p.display().to_string());
    let field = |name: &str, why: &str| format!("{where_}: field `{name}` {why}");
    let dir = origin.and_then(Path::parent).unwrap_or(Path::new(""));
    let fire = file.fire.clone().unwrap_or_default();
    if !(fire.frame_interval_s.is_finite() && fire.frame_interval_s > 0.0) {
        return Err(field("fire.frame_interval_s", "must be a positive number of seconds"));
    }
    let source = match &over.source {
        Some(s) => s.clone(),
        None => {
            let given = [fire.builtin.is_some(), fire.asc.is_some(), fire.fronts.is_some()];
            if given.iter().filter(|g| **g).count() > 1 {
                return Err(field("fire", "must give one of `builtin`, `asc` and `fronts`, not several"));
            }
            if let Some(name) = &fire.builtin {
                Source::Builtin(name.clone())
            } else if let Some(p) = &fire.asc {
                Source::Asc(dir.join(p))
            } else if let Some(p) = &fire.fronts {
                Source::Fronts(dir.join(p))
            } else {
                return Err(match origin {
                    Some(p) => format!(
                        "no fire: give --scenario NAME, --fire FILE.asc or --fronts FILE.csv, or a [fire] table in {}",
                        p.display()
                    ),
                    None => "no fire: give --scenario NAME, --fire FILE.asc or --fronts FILE.csv".to_owned(),
                });
            }
        }
    };

    let flight = file.flight.clone();
    if let Err(e) = flight.validate() {
        return Err(flight_error(origin.unwrap_or(Path::new("scenario")), &e));
    }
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
    let file = &file;
    let datalink = match (file.datalink, file.faults.datalink) {
        (Some(_), Some(_)) => {
            return Err(field(
                "datalink",
                "is given twice, as [faults.datalink] and as [datalink]; keep one",
            ));
        }
        (Some(old), None) => {
            if let Err((name, why)) = old.validate() {
                return Err(field(name, &why));
            }
            old
        }
        (None, given) => given.unwrap_or_default(),
    };
    if let Err((name, why)) = file.sensor.validate() {
        return Err(field(name, why));
    }

    let started = Instant::now();
    let mut flight = flight;
    let (truth, name, mission, frame) = load_fire(&source, fire.frame_interval_s, &flight)?;
    // The mission area covers the fire: the flight computers normalise and quantise over it.
    // The belief's point spacing stays as configured: on the 30 km fire (three-zones at 150 m
    // cells, 3 UAVs, seed 1) a spacing grown with the area to 150 m scored 83.3 % from 2000 s,
    // 30 m 88.9 %.
    (flight.map.width_m, flight.map.height_m) = (frame.width_m as f32, frame.height_m as f32);
    if let Err(e) = flight.validate() {
        let what = format!(
            "{} (its mission area fitted to the fire)",
            origin.unwrap_or(Path::new("scenario")).display()
        );
        return Err(flight_error(Path::new(&what), &e));
    }
    let to_local = |[x, y]: [f64; 2]| [x - frame.origin_m[0], y - frame.origin_m[1]];
    let fire_s = started.elapsed().as_secs_f64();
    let mut truth = truth;
    let name = file.name.clone().unwrap_or(name);

    let start_s = file.start_s.unwrap_or(DEFAULT_START_S);
    // Times, speeds and headings reach the flight computer as `f32`: a finite `f64` of 1e39
    // would reach it as an infinity.
    let fits_f32 = |v: f64| (v as f32).is_finite();
    if !(fits_f32(start_s) && start_s >= 0.0) {
        return Err(field("start_s", "must be a time of at least 0 s"));
    }
    let end_s = match (over.end_s, file.end_s) {
        (Some(t), _) => {
            if !fits_f32(t) {
                return Err(format!("--end-s {t} is not a finite time the flight computer can hold"));
            }
            t
        }
        (None, Some(t)) => {
            if !fits_f32(t) {
                return Err(field("end_s", "must be a finite time"));
            }
            t
        }
        (None, None) => truth.horizon_s(),
    };
    let dt = f64::from(flight.uav.dt_s);
    if end_s < start_s {
        let what = if over.end_s.is_some() { "--end-s".to_owned() } else { format!("{where_}: end_s") };
        return Err(format!("{what} {end_s} s is before the start, {start_s} s"));
    }
    if !ticks_within_limit(start_s, end_s, dt) {
        return Err(format!("a run from {start_s} s to {end_s} s is more than 10 million ticks of {dt} s"));
    }
    if end_s > truth.horizon_s() + 1e-6 {
        let what = if over.end_s.is_some() { "--end-s".to_owned() } else { format!("{where_}: end_s") };
        return Err(format!(
            "{what} {end_s} s is beyond the fire's horizon, {} s: {} describes the fire only to there",
            truth.horizon_s(),
            source.describe()
        ));
    }

    let own_team = mission.as_ref().map_or(DEFAULT_UAVS, |m| m.team.len());
    let n = over.uavs.unwrap_or(if file.uav.is_empty() { own_team } else { file.uav.len() });
    if n == 0 || n > MAX_UAVS {
        let what = if over.uavs.is_some() { "--uavs".to_owned() } else { format!("{where_}: [[uav]]") };
        return Err(format!("{what}: a team has 1 to {MAX_UAVS} UAVs, not {n}"));
    }
    if let Err((name, why)) = file.faults.validate(n) {
        return Err(field(&name, &why));
    }
    let limits = flight.uav.limits;
    let first = mission.is_none().then(|| truth.front_at(start_s)).and_then(|front| {
        let points: Vec<&(f64, f64)> = front.rings.iter().flat_map(|r| &r.points_m).collect();
        (!points.is_empty()).then(|| Extent::of(points))
    });
    let mut uavs = Vec::with_capacity(n);
    for k in 0..n {
        let d = start_of(mission.as_ref(), k, n, &flight, first);
        let t = file.uav.get(k).copied().unwrap_or_default();
        let failure = file.faults.uav_failure.iter().find(|f| f.uav == k + 1).map(|f| f.at_s);
        let mut uav = resolve_uav(k, &t, d, frame.origin_m, &limits, failure, &field)?;
        uav.policy = over.policy.or(t.policy).unwrap_or_default();
        uavs.push(uav);
    }

    let obstacles = resolve_obstacles(file, mission.as_ref(), &mut truth, &to_local, &field)?;

    let seed = over.seed.or(file.seed).unwrap_or(DEFAULT_SEED);
    let setup = Setup {
        name,
        source,
        start_s,
        end_s,
        seed,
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

    fn into_truth(self, frame_interval_s: f64) -> Result<Truth, String> {
        match self {
            Self::Raster(r, horizon_s) => Truth::from_raster(&r, frame_interval_s, horizon_s),
            Self::Fronts(list) => Truth::from_fronts(list),
        }
    }
}

/// Reads the fire: the fire in its source's coordinates, a name for the run, and a built-in's
/// mission (its team and obstacles; none for a replayed fire).
fn read_fire(source: &Source) -> Result<(Fire, String, Option<Mission>), String> {
    match source {
        Source::Builtin(name) => {
            let scenario = Scenario::builtin(name).ok_or_else(|| unknown_scenario(name))?;
            let raster = scenario.generate().map_err(|e| format!("scenario {name}: {e}"))?;
            Ok((
                Fire::Raster(Box::new(raster), Some(scenario.horizon_s)),
                name.clone(),
                Mission::builtin(name),
            ))
        }
        Source::Asc(path) => {
            let raster = asc::read_path(path).map_err(|e| e.to_string())?;
            if raster.last_arrival_s().is_none() {
                return Err(format!("{}: no cell ever burns: there is no fire to track", path.display()));
            }
            Ok((Fire::Raster(Box::new(raster), None), stem(path), None))
        }
        Source::Fronts(path) => {
            let list = fronts::read_path(path).map_err(|e| e.to_string())?;
            if list.iter().all(|f| f.rings.is_empty()) {
                return Err(format!("{}: holds no ring: there is no fire to track", path.display()));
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
/// One line naming `what` when the source is larger than [`MAX_AREA_M`], or not finite.
pub fn local_frame(
    extent: Extent,
    margin_m: f64,
    width_m: f64,
    height_m: f64,
    what: &str,
) -> Result<LocalFrame, String> {
    let Extent { lo: (x0, y0), hi: (x1, y1) } = extent;
    if ![x0, y0, x1, y1].iter().all(|v| v.is_finite()) || x1 < x0 || y1 < y0 {
        return Err(format!("{what}: covers no finite area"));
    }
    let (w, h) = (x1 - x0, y1 - y0);
    if w > MAX_AREA_M || h > MAX_AREA_M {
        return Err(format!(
            "{what}: the fire covers {w:.0} × {h:.0} m; the largest mission area a flight computer holds is \
             {MAX_AREA_M:.0} × {MAX_AREA_M:.0} m (crop the source, or split the fire between missions)"
        ));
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
fn load_fire(
    source: &Source,
    frame_interval_s: f64,
    flight: &Config,
) -> Result<(Truth, String, Option<Mission>, LocalFrame), String> {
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
    let truth = fire.into_truth(frame_interval_s).map_err(|e| format!("{what}: {e}"))?;
    Ok((truth, name, mission, frame))
}

fn stem(path: &Path) -> String {
    let name =
        path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
    name.trim_end_matches(".gz").trim_end_matches(".csv").trim_end_matches(".asc").to_owned()
}

#[cfg(test)]
mod tests;
