//! The built-in scenarios as scenario files: what `firetrack scenario show NAME` prints, each
//! value the dissertation gives under a comment naming its section.

use crate::fire::scenario::{Mission, Scenario};
use crate::sim::datalink::LinkConfig;
use crate::sim::faults::Faults;
use crate::sim::obstacles;
use crate::sim::policy::Policy;
use crate::sim::truth::Truth;

use super::start::start_of;
use super::{
    DEFAULT_FRAME_INTERVAL_S, DEFAULT_SEED, DEFAULT_START_S, Error, FireTable, ScenarioFile, SensorTable,
    UavTable, to_toml,
};

/// The built-in scenario `name` as a file: every value explicit, the UAVs of a team of `uavs`,
/// the obstacles placed on its fire (which is generated for that), the experiment's own flight
/// configuration ([`Mission::flight`]).
///
/// # Errors
/// [`Error::UnknownScenario`] for an unknown name.
pub fn builtin(name: &str, uavs: usize) -> Result<ScenarioFile, Error> {
    let scenario = Scenario::builtin(name).ok_or_else(|| unknown_scenario(name))?;
    let mission = Mission::builtin(name).ok_or_else(|| unknown_scenario(name))?;
    let raster = scenario.generate().map_err(|source| Error::Generate { name: name.to_owned(), source })?;
    let mut truth = Truth::from_raster(&raster, DEFAULT_FRAME_INTERVAL_S, Some(scenario.horizon_s))
        .map_err(|source| Error::Truth { fire: None, source })?;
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
/// its team, obstacles and times are filled in by [`resolve`](super::resolve) (the same as
/// [`builtin`] gives).
///
/// # Errors
/// [`Error::UnknownScenario`] for an unknown name.
pub fn builtin_defaults(name: &str) -> Result<ScenarioFile, Error> {
    let mission = Mission::builtin(name).ok_or_else(|| unknown_scenario(name))?;
    Ok(ScenarioFile { flight: mission.flight(), ..ScenarioFile::default() })
}

/// The built-in scenario `name` as `firetrack scenario show` prints it: [`builtin`] as TOML,
/// each value the dissertation gives under a comment naming its section and quoting it.
///
/// # Errors
/// [`Error::UnknownScenario`] for an unknown name.
pub fn builtin_toml(name: &str, uavs: usize) -> Result<String, Error> {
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

/// The error for a built-in scenario that does not exist.
pub(super) fn unknown_scenario(name: &str) -> Error {
    Error::UnknownScenario { name: name.to_owned() }
}
