//! Injected faults: what the scenario's `[faults]` table (or `simulate --faults FILE`) breaks
//! on purpose, and what each fault did.
//!
//! ```toml
//! [faults]
//! camera_dropout_rate = 0.02       # per tick and UAV: the camera delivers nothing
//!
//! [[faults.camera_dropout]]        # and/or windows of blindness
//! uav = 1
//! from_s = 4000.0
//! to_s = 4300.0
//!
//! [faults.gnss]                    # noise on the UAV's own state as its tracker gets it
//! position_sigma_m = 5.0
//! speed_sigma_m_s = 0.2
//! heading_sigma_rad = 0.01
//!
//! [[faults.obstacle_ahead]]        # a square spawned on the UAV's course
//! uav = 2
//! at_s = 7000.0
//! distance_m = 400.0
//! size_m = 80.0
//! duration_s = 600.0
//!
//! [faults.datalink]                # the radio (older spelling: a top-level [datalink])
//! drop_rate = 0.2
//!
//! [[faults.uav_failure]]           # (older spelling: `fail_at_s` in its [[uav]])
//! uav = 2
//! at_s = 9000.0
//! ```
//!
//! UAVs are numbered from 1, as in the logs. Each fault draws from its own [`rng`](super::rng)
//! stream of the run's seed (camera dropout and GNSS noise one per UAV; the obstacle is placed
//! without a draw), so a run without faults is bit-identical to one with an empty table, and
//! switching one fault on leaves every other draw where it was.
//!
//! A camera in dropout delivers neither fire points nor obstacles (it is the only sensor that
//! sees them), and its footprint marks nothing fresh. GNSS noise is white: every tick the
//! tracker gets the true position plus an independent normal error per axis, speed plus one
//! (clamped into the flight envelope, which the tracker requires) and heading plus one; the
//! truth integrates the real state.

use firetrack_core::Vec2;
use firetrack_core::uav::{Limits, State};
use serde::{Deserialize, Serialize};

use super::datalink::LinkConfig;
use super::obstacles::TimedObstacle;
use super::rng::{SplitMix64, Stream};

/// How long a spawned obstacle exists when `duration_s` is not given, s.
pub const DEFAULT_OBSTACLE_DURATION_S: f64 = 600.0;

/// The `[faults]` table.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Faults {
    /// Probability per tick and UAV that its camera delivers nothing, in [0, 1].
    pub camera_dropout_rate: f64,
    /// Windows in which a UAV's camera delivers nothing (`[[faults.camera_dropout]]`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub camera_dropout: Vec<DropoutWindow>,
    /// Noise on the UAVs' own state as their trackers get it.
    pub gnss: GnssNoise,
    /// Obstacles spawned on a UAV's course (`[[faults.obstacle_ahead]]`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub obstacle_ahead: Vec<ObstacleAhead>,
    /// The datalink's faults.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub datalink: Option<LinkConfig>,
    /// UAVs that fail (`[[faults.uav_failure]]`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub uav_failure: Vec<UavFailure>,
}

/// A window in which one UAV's camera delivers nothing.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DropoutWindow {
    /// The UAV, from 1.
    pub uav: usize,
    /// From this time, s.
    pub from_s: f64,
    /// Until (before) this time, s.
    pub to_s: f64,
}

/// Standard deviations of the GNSS error on the tracker's own state (0: exact).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GnssNoise {
    /// Per axis (east, north), m.
    pub position_sigma_m: f64,
    /// Speed, m/s.
    pub speed_sigma_m_s: f64,
    /// Heading, rad.
    pub heading_sigma_rad: f64,
}

impl GnssNoise {
    fn is_on(&self) -> bool {
        self.position_sigma_m > 0.0 || self.speed_sigma_m_s > 0.0 || self.heading_sigma_rad > 0.0
    }
}

/// An obstacle spawned on one UAV's course.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleAhead {
    /// The UAV, from 1.
    pub uav: usize,
    /// Spawned at the first tick at or after this time, s.
    pub at_s: f64,
    /// Its centre's distance ahead of the UAV, along its heading, m.
    pub distance_m: f64,
    /// The side of the square, m (two sides along the heading).
    pub size_m: f64,
    /// How long it exists, s.
    #[serde(default = "default_duration")]
    pub duration_s: f64,
}

fn default_duration() -> f64 {
    DEFAULT_OBSTACLE_DURATION_S
}

/// A UAV that fails: it stops flying and sending.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UavFailure {
    /// The UAV, from 1.
    pub uav: usize,
    /// At the first tick at or after this time, s.
    pub at_s: f64,
}

impl Faults {
    /// Whether nothing is injected beyond the datalink and failures (which live elsewhere in
    /// the run).
    pub fn is_quiet(&self) -> bool {
        self.camera_dropout_rate <= 0.0
            && self.camera_dropout.is_empty()
            && !self.gnss.is_on()
            && self.obstacle_ahead.is_empty()
    }

    /// The first impossible value for a team of `uavs`, as `(field, reason)`; fields are named
    /// under `faults.` with 1-based list indices.
    ///
    /// # Errors
    /// The field and what is wrong with it.
    pub fn validate(&self, uavs: usize) -> Result<(), (String, String)> {
        let err = |f: String, why: String| Err((f, why));
        let uav = |f: String, k: usize| {
            if (1..=uavs).contains(&k) {
                Ok(())
            } else {
                Err((f, format!("is {k}; the team's UAVs are 1 to {uavs}")))
            }
        };
        let time = |f: String, t: f64| {
            if t.is_finite() && t >= 0.0 {
                Ok(())
            } else {
                Err((f, format!("must be a time of at least 0 s, found {t}")))
            }
        };
        if !(0.0..=1.0).contains(&self.camera_dropout_rate) {
            return err(
                "faults.camera_dropout_rate".into(),
                format!("must lie in [0, 1], found {}", self.camera_dropout_rate),
            );
        }
        for (i, w) in self.camera_dropout.iter().enumerate() {
            let at = |f: &str| format!("faults.camera_dropout[{}].{f}", i + 1);
            uav(at("uav"), w.uav)?;
            time(at("from_s"), w.from_s)?;
            time(at("to_s"), w.to_s)?;
            if w.to_s <= w.from_s {
                return err(at("to_s"), format!("{} s is not after from_s, {} s", w.to_s, w.from_s));
            }
        }
        let g = &self.gnss;
        for (name, v) in [
            ("position_sigma_m", g.position_sigma_m),
            ("speed_sigma_m_s", g.speed_sigma_m_s),
            ("heading_sigma_rad", g.heading_sigma_rad),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return err(
                    format!("faults.gnss.{name}"),
                    format!("must be a finite number, at least 0, found {v}"),
                );
            }
        }
        for (i, o) in self.obstacle_ahead.iter().enumerate() {
            let at = |f: &str| format!("faults.obstacle_ahead[{}].{f}", i + 1);
            uav(at("uav"), o.uav)?;
            time(at("at_s"), o.at_s)?;
            for (name, v) in
                [("distance_m", o.distance_m), ("size_m", o.size_m), ("duration_s", o.duration_s)]
            {
                if !(v.is_finite() && v > 0.0) {
                    return err(at(name), format!("must be a finite number above 0, found {v}"));
                }
            }
        }
        if let Some(link) = &self.datalink
            && let Err((name, why)) = link.validate()
        {
            return err(format!("faults.{name}"), why);
        }
        for (i, f) in self.uav_failure.iter().enumerate() {
            let at = |n: &str| format!("faults.uav_failure[{}].{n}", i + 1);
            uav(at("uav"), f.uav)?;
            time(at("at_s"), f.at_s)?;
            if self.uav_failure.iter().take(i).any(|g| g.uav == f.uav) {
                return err(at("uav"), format!("UAV {} already fails in an earlier entry", f.uav));
            }
        }
        Ok(())
    }
}

/// A spawned obstacle and what followed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpawnedObstacle {
    /// The UAV it was put ahead of, from 1.
    pub uav: usize,
    /// When it appeared, s.
    pub at_s: f64,
    /// Its centre, m.
    pub centre_m: [f64; 2],
    /// Its side, m.
    pub size_m: f64,
    /// Entries of any UAV into it, avoidable or not (`summary.json`'s `obstacle_incursions`
    /// counts the avoidable ones).
    pub incursions: u64,
    /// Ticks any UAV spent inside it.
    pub incursion_ticks: u64,
    /// Closest the UAV it was put ahead of came to its centre while it existed, m.
    pub closest_m: f64,
}

/// A UAV's failure and how the rest of the team did afterwards.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FailureReport {
    /// The UAV, from 1.
    pub uav: usize,
    /// When it failed, s.
    pub at_s: f64,
    /// Mean front freshness of the remaining team from then on (`null` without a sample).
    pub freshness_after_mean: Option<f64>,
}

/// What every fault did over a run (`faults` in `summary.json`).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct FaultStats {
    /// Per UAV: ticks its camera delivered nothing.
    pub camera_dropout_ticks: Vec<u64>,
    /// Per UAV: ticks its tracker got a noised state.
    pub gnss_noised_ticks: Vec<u64>,
    /// Root-mean-square of the position error given to the trackers, m (0 without noise).
    pub gnss_position_error_rms_m: f64,
    /// Obstacles spawned ahead of UAVs.
    pub obstacles_ahead: Vec<SpawnedObstacle>,
    /// Obstacles that could not be spawned because their UAV had failed.
    pub obstacles_ahead_skipped: u64,
    /// UAVs that failed, in the order they did.
    pub uav_failures: Vec<FailureReport>,
    #[serde(skip)]
    gnss_square_sum: f64,
}

/// The faults of one run, applied tick by tick.
pub struct Injector {
    faults: Faults,
    dropout_rng: Vec<SplitMix64>,
    gnss_rng: Vec<SplitMix64>,
    /// Per `faults.obstacle_ahead` entry: spawned already.
    spawned: Vec<bool>,
    /// Per spawned obstacle (as in `stats.obstacles_ahead`): its index in the run's list.
    list_index: Vec<usize>,
    /// Per `faults.obstacle_ahead` entry: not spawned and not to be (its UAV failed).
    skipped: Vec<bool>,
    stats: FaultStats,
}

impl Injector {
    /// The injector of `faults` for a team of `uavs`, drawing from `seed`'s fault streams.
    pub fn new(faults: &Faults, seed: u64, uavs: usize) -> Self {
        Self {
            faults: faults.clone(),
            dropout_rng: (0..uavs).map(|k| SplitMix64::stream(seed, Stream::CameraDropout(k))).collect(),
            gnss_rng: (0..uavs).map(|k| SplitMix64::stream(seed, Stream::Gnss(k))).collect(),
            spawned: vec![false; faults.obstacle_ahead.len()],
            list_index: Vec::new(),
            skipped: vec![false; faults.obstacle_ahead.len()],
            stats: FaultStats {
                camera_dropout_ticks: vec![0; uavs],
                gnss_noised_ticks: vec![0; uavs],
                ..FaultStats::default()
            },
        }
    }

    /// Whether UAV `k`'s camera delivers nothing at `t_s` (counted).
    pub fn camera_out(&mut self, k: usize, t_s: f64) -> bool {
        let in_window =
            self.faults.camera_dropout.iter().any(|w| w.uav == k + 1 && w.from_s <= t_s && t_s < w.to_s);
        // The draw is made every tick, so windows do not shift the stream.
        let drawn = self.dropout_rng.get_mut(k).is_some_and(|r| r.chance(self.faults.camera_dropout_rate));
        let out = in_window || drawn;
        if out && let Some(n) = self.stats.camera_dropout_ticks.get_mut(k) {
            *n += 1;
        }
        out
    }

    /// UAV `k`'s state as its GNSS gives it: `truth` plus the configured noise (counted), the
    /// speed kept within `limits`.
    pub fn sensed(&mut self, k: usize, truth: &State, limits: &Limits) -> State {
        let g = self.faults.gnss;
        let Some(rng) = self.gnss_rng.get_mut(k) else { return *truth };
        if !g.is_on() {
            return *truth;
        }
        let dx = g.position_sigma_m * normal(rng);
        let dy = g.position_sigma_m * normal(rng);
        let dv = g.speed_sigma_m_s * normal(rng);
        let dh = g.heading_sigma_rad * normal(rng);
        let sensed = State {
            position: Vec2::new(truth.position.x + dx as f32, truth.position.y + dy as f32),
            speed_m_s: (truth.speed_m_s + dv as f32).clamp(limits.speed_min_m_s, limits.speed_max_m_s),
            heading_rad: firetrack_core::math::wrap_pi(truth.heading_rad + dh as f32),
        };
        let e = f64::from(sensed.position.distance(truth.position));
        self.stats.gnss_square_sum += e * e;
        if let Some(n) = self.stats.gnss_noised_ticks.get_mut(k) {
            *n += 1;
        }
        sensed
    }

    /// The obstacles due at `t_s` ahead of the flying UAVs (`states[k]`, `None` once failed),
    /// each to be pushed onto the run's list, which holds `list_len` obstacles before them.
    pub fn spawn(&mut self, t_s: f64, states: &[Option<State>], list_len: usize) -> Vec<TimedObstacle> {
        let mut out = Vec::new();
        for (i, o) in self.faults.obstacle_ahead.iter().enumerate() {
            if self.spawned[i] || self.skipped[i] || t_s < o.at_s {
                continue;
            }
            let Some(Some(s)) = states.get(o.uav - 1) else {
                self.skipped[i] = true;
                self.stats.obstacles_ahead_skipped += 1;
                continue;
            };
            let (sin, cos) = (f64::from(s.heading_rad).sin(), f64::from(s.heading_rad).cos());
            let centre =
                [f64::from(s.position.x) + o.distance_m * cos, f64::from(s.position.y) + o.distance_m * sin];
            let h = 0.5 * o.size_m;
            let vertices = [(-h, -h), (h, -h), (h, h), (-h, h)]
                .map(|(a, b)| [centre[0] + a * cos - b * sin, centre[1] + a * sin + b * cos])
                .to_vec();
            self.spawned[i] = true;
            self.list_index.push(list_len + out.len());
            self.stats.obstacles_ahead.push(SpawnedObstacle {
                uav: o.uav,
                at_s: t_s,
                centre_m: centre,
                size_m: o.size_m,
                incursions: 0,
                incursion_ticks: 0,
                closest_m: f64::INFINITY,
            });
            out.push(TimedObstacle {
                name: format!("ahead of uav{} at {t_s} s", o.uav),
                vertices,
                from_s: t_s,
                to_s: t_s + o.duration_s,
            });
        }
        out
    }

    /// Records that a UAV at `position` is `inside` (entered, not appeared over) obstacle
    /// `index` of the run's list, `entered` on this tick, or merely near it.
    pub fn watch(&mut self, k: usize, index: usize, position: Vec2, inside: bool, entered: bool) {
        let Some(report) = self.report_of(index) else { return };
        if report.uav == k + 1 {
            let d = (f64::from(position.x) - report.centre_m[0])
                .hypot(f64::from(position.y) - report.centre_m[1]);
            report.closest_m = report.closest_m.min(d);
        }
        report.incursion_ticks += u64::from(inside);
        report.incursions += u64::from(entered);
    }

    fn report_of(&mut self, index: usize) -> Option<&mut SpawnedObstacle> {
        let j = self.list_index.iter().position(|&i| i == index)?;
        self.stats.obstacles_ahead.get_mut(j)
    }

    /// The counts, given the failures that happened and the freshness samples `[t_s, share]`.
    pub fn finish(mut self, failures: &[(usize, f64)], freshness: &[[f64; 2]]) -> FaultStats {
        let noised: u64 = self.stats.gnss_noised_ticks.iter().sum();
        self.stats.gnss_position_error_rms_m =
            if noised > 0 { (self.stats.gnss_square_sum / noised as f64).sqrt() } else { 0.0 };
        self.stats.uav_failures = failures
            .iter()
            .map(|&(k, at_s)| {
                let after: Vec<f64> = freshness.iter().filter(|s| s[0] >= at_s).map(|s| s[1]).collect();
                FailureReport {
                    uav: k + 1,
                    at_s,
                    freshness_after_mean: (!after.is_empty())
                        .then(|| after.iter().sum::<f64>() / after.len() as f64),
                }
            })
            .collect();
        self.stats
    }
}

/// A standard normal draw (Box–Muller; the second value is not kept, so each draw takes two
/// uniforms and the stream stays simple to reason about).
fn normal(rng: &mut SplitMix64) -> f64 {
    let u = 1.0 - rng.next_f64();
    let v = rng.next_f64();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_draws_have_unit_variance() {
        let mut r = SplitMix64::new(5);
        let xs: Vec<f64> = (0..20_000).map(|_| normal(&mut r)).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!(mean.abs() < 0.03 && (var - 1.0).abs() < 0.04, "{mean} {var}");
    }

    #[test]
    fn bad_values_name_their_field() {
        let f = Faults { camera_dropout_rate: 1.5, ..Faults::default() };
        assert_eq!(f.validate(2).unwrap_err().0, "faults.camera_dropout_rate");
        let f = Faults {
            obstacle_ahead: vec![ObstacleAhead {
                uav: 3,
                at_s: 10.0,
                distance_m: 1.0,
                size_m: 1.0,
                duration_s: 1.0,
            }],
            ..Faults::default()
        };
        let (field, why) = f.validate(2).unwrap_err();
        assert_eq!(field, "faults.obstacle_ahead[1].uav");
        assert!(why.contains("1 to 2"), "{why}");
        let f = Faults {
            camera_dropout: vec![DropoutWindow { uav: 1, from_s: 50.0, to_s: 40.0 }],
            ..Faults::default()
        };
        assert_eq!(f.validate(1).unwrap_err().0, "faults.camera_dropout[1].to_s");
        let f = Faults {
            datalink: Some(LinkConfig { drop_rate: -1.0, ..LinkConfig::default() }),
            ..Faults::default()
        };
        assert_eq!(f.validate(1).unwrap_err().0, "faults.datalink.drop_rate");
        assert!(Faults::default().validate(1).is_ok() && Faults::default().is_quiet());
    }

    #[test]
    fn an_obstacle_is_spawned_on_the_course() {
        let o = ObstacleAhead { uav: 1, at_s: 100.0, distance_m: 300.0, size_m: 50.0, duration_s: 60.0 };
        let mut inj = Injector::new(&Faults { obstacle_ahead: vec![o], ..Faults::default() }, 1, 1);
        let s = State {
            position: Vec2::new(1000.0, 2000.0),
            speed_m_s: 15.0,
            heading_rad: 0.5 * std::f32::consts::PI,
        };
        assert!(inj.spawn(99.0, &[Some(s)], 3).is_empty());
        let got = inj.spawn(100.0, &[Some(s)], 3);
        assert_eq!(got.len(), 1);
        let ob = &got[0];
        assert!(ob.contains(1000.0, 2300.0) && !ob.contains(1000.0, 2260.0) && ob.validate().is_ok());
        assert_eq!((ob.from_s, ob.to_s), (100.0, 160.0));
        assert!(inj.spawn(101.0, &[Some(s)], 4).is_empty(), "once");
        inj.watch(0, 3, Vec2::new(1000.0, 2300.0), true, true);
        let stats = inj.finish(&[], &[]);
        let report = &stats.obstacles_ahead[0];
        assert_eq!(report.incursions, 1);
        assert!(report.closest_m < 1e-3, "{report:?}");
    }
}
