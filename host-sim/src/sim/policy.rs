//! How a UAV chooses its control: firetrack's tracker, or a baseline to compare it with.
//!
//! Every policy runs a full flight computer ([`Computer`]) on exactly the same per-UAV input —
//! its own state, what its camera saw, the obstacles in its footprint, its teammates' messages —
//! so every policy knows the same things; the baselines differ only in the control they fly:
//!
//! - **`firetrack`**: the tracker's control (firetrack's corrected cost forms);
//! - **`literal`**: the tracker with the dissertation's cost forms as printed
//!   (`cost.fire_line`, `cost.staleness`, `cost.obstacle` = `literal`);
//! - **`greedy`**: pursue the nearest stale point of the belief map — the nearest point no UAV
//!   has seen for [`GREEDY_STALE_S`], else the stalest point — banking toward it in proportion to
//!   the heading error, holding speed;
//! - **`loiter`**: circle the centroid of the belief's nearest zone counter-clockwise, at the
//!   zone's mean radius (at least [`LOITER_MIN_RADIUS_FACTOR`] × the tightest turn radius).
//!
//! The baselines keep the tracker's obstacle reflex (a safety layer below any planner); when the
//! tracker has no belief at all they hold straight and level, as the tracker does. Their
//! broadcast carries their own intended path (the model flown forward under their control),
//! so teammates' collision terms see where they will really go.

use firetrack_core::Vec2;
use firetrack_core::config::{Config, Form};
use firetrack_core::link::{Key, Message, WIRE_LEN};
use firetrack_core::tracker::{Error, FenceError, Member, Mode, TickInput, TickOutput, Tracker};
use firetrack_core::uav::{Control, GRAVITY_M_S2, Model, State};
use serde::{Deserialize, Serialize};

/// The team size every flight computer is built for: teams of 1 to this many UAVs fly.
pub const MAX_UAVS: usize = 8;

/// The fire points every flight computer holds (map, predictor history, planning targets).
pub const POINTS: usize = 1024;

/// One UAV's flight computer: [`POINTS`] map points, a team of up to [`MAX_UAVS`].
pub type Computer = Tracker<POINTS, MAX_UAVS>;

/// A flight computer's belief map.
pub type Belief = firetrack_core::map::Map<POINTS>;

/// Greedy pursuit: a point not seen for this long is stale, s.
pub const GREEDY_STALE_S: f32 = 60.0;
/// Bank commanded per radian of heading error (greedy and loiter), rad/rad.
pub const BANK_GAIN: f32 = 1.0;
/// Loiter: the circle is at least this many tightest-turn radii.
pub const LOITER_MIN_RADIUS_FACTOR: f32 = 1.5;
/// Loiter: how sharply the guidance turns toward the circle (per circle radius of error).
const LOITER_CONVERGENCE: f32 = 2.0;

/// A policy's name, as `--policy` and the scenario file give it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Policy {
    /// firetrack's tracker.
    #[default]
    Firetrack,
    /// The tracker with the dissertation's literal cost forms.
    Literal,
    /// Greedy pursuit of the nearest stale point.
    Greedy,
    /// Loiter around the nearest zone's centroid.
    Loiter,
}

impl Policy {
    /// The name as written on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Firetrack => "firetrack",
            Self::Literal => "literal",
            Self::Greedy => "greedy",
            Self::Loiter => "loiter",
        }
    }

    /// The flight configuration this policy's tracker runs with.
    pub fn config(self, base: &Config) -> Config {
        let mut cfg = base.clone();
        if self == Self::Literal {
            cfg.cost.fire_line = Form::Literal;
            cfg.cost.staleness = Form::Literal;
            cfg.cost.obstacle = Form::Literal;
        }
        cfg
    }
}

/// A UAV's flight computer under a policy.
pub struct Pilot {
    policy: Policy,
    computer: Box<Computer>,
    /// The mission key, to re-seal a baseline's broadcast.
    key: Key,
    model: Model,
    horizon: usize,
}

impl Pilot {
    /// The flight computer of team member `member` under `policy`, in the mission sealed under
    /// `key`.
    ///
    /// # Errors
    /// The tracker's configuration error.
    pub fn new(
        policy: Policy,
        base: &Config,
        key: &Key,
        member: Member,
        seed: u64,
    ) -> Result<Self, firetrack_core::Error> {
        let cfg = policy.config(base);
        let model = Model::new(cfg.uav.limits, cfg.uav.dt_s)?;
        let computer = Box::new(Computer::new(&cfg, key, member, seed)?);
        Ok(Self { policy, computer, key: key.clone(), model, horizon: cfg.planner.horizon_steps as usize })
    }

    /// The policy.
    pub fn policy(&self) -> Policy {
        self.policy
    }

    /// The flight computer (its belief map, predictor).
    pub fn computer(&self) -> &Computer {
        &self.computer
    }

    /// A ground station's fence message, for the flight computer ([`Tracker::receive_fences`]).
    ///
    /// # Errors
    /// The tracker's refusal (its geofences unchanged).
    pub fn receive_fences(&mut self, bytes: &[u8]) -> Result<(), FenceError> {
        self.computer.receive_fences(bytes)
    }

    /// One tick: the tracker's step, then the policy's control.
    ///
    /// # Errors
    /// The tracker's refusal of the input (nothing changed).
    pub fn step(&mut self, input: &TickInput<'_>) -> Result<TickOutput, Error> {
        let mut out = self.computer.step(input)?;
        if matches!(self.policy, Policy::Firetrack | Policy::Literal) {
            return Ok(out);
        }
        if out.report.mode == Mode::Reflex {
            // The tracker's obstacle reflex flies; its planner is not the baseline's.
            out.report.plan = None;
            return Ok(out);
        }
        let control = match self.policy {
            Policy::Greedy => self.greedy(input),
            _ => self.loiter(&input.state),
        };
        let Some(control) = control else { return Ok(out) };
        let control = self.model.limits().clamp(control);
        out.control = control;
        // The plan it will really fly: the model forward under this control.
        let mut s = input.state;
        out.plan.len = self.horizon.min(out.plan.controls.len()) as u8;
        for j in 0..usize::from(out.plan.len) {
            s = self.model.propagate(&s, control);
            out.plan.controls[j] = control;
            out.plan.positions[j] = s.position;
        }
        out.report.plan = None;
        out.message = rebroadcast(&out.message, out.plan.positions(), &self.key);
        Ok(out)
    }

    fn greedy(&self, input: &TickInput<'_>) -> Option<Control> {
        let now = input.now_s;
        let here = input.state.position;
        let points = self.computer.map().points();
        let stale = points
            .iter()
            .filter(|p| now - p.observed_s >= GREEDY_STALE_S)
            .min_by(|a, b| a.position.distance(here).total_cmp(&b.position.distance(here)));
        let target = stale.or_else(|| points.iter().min_by(|a, b| a.observed_s.total_cmp(&b.observed_s)))?;
        Some(steer(&input.state, target.position, self.model.limits().bank_max_rad))
    }

    fn loiter(&self, state: &State) -> Option<Control> {
        let here = state.position;
        let points = self.computer.map().points();
        // Zone centroids and mean radii.
        let mut zones: Vec<(u16, Vec2, u32)> = Vec::new();
        for p in points {
            match zones.iter_mut().find(|z| z.0 == p.zone) {
                Some(z) => {
                    z.1 = z.1 + p.position;
                    z.2 += 1;
                }
                None => zones.push((p.zone, p.position, 1)),
            }
        }
        let (zone, centre) = zones
            .iter()
            .map(|&(id, sum, n)| (id, sum * (1.0 / n as f32)))
            .min_by(|a, b| a.1.distance(here).total_cmp(&b.1.distance(here)))?;
        let members: Vec<f32> =
            points.iter().filter(|p| p.zone == zone).map(|p| p.position.distance(centre)).collect();
        let mean_r = members.iter().sum::<f32>() / members.len().max(1) as f32;
        let lim = self.model.limits();
        let tightest = state.speed_m_s * state.speed_m_s / (GRAVITY_M_S2 * lim.bank_max_rad.tan());
        let radius = mean_r.max(LOITER_MIN_RADIUS_FACTOR * tightest);
        let d = here - centre;
        let dist = d.norm();
        let radial = d.y.atan2(d.x);
        let correction = (LOITER_CONVERGENCE * (dist - radius) / radius).atan();
        let desired = radial + std::f32::consts::FRAC_PI_2 + correction;
        Some(Control { accel_m_s2: 0.0, bank_rad: bank_toward(state.heading_rad, desired, lim.bank_max_rad) })
    }
}

/// The control that turns toward `target`, holding speed.
fn steer(state: &State, target: Vec2, bank_max: f32) -> Control {
    let d = target - state.position;
    let desired = d.y.atan2(d.x);
    Control { accel_m_s2: 0.0, bank_rad: bank_toward(state.heading_rad, desired, bank_max) }
}

fn bank_toward(heading: f32, desired: f32, bank_max: f32) -> f32 {
    let mut e = desired - heading;
    while e > std::f32::consts::PI {
        e -= std::f32::consts::TAU;
    }
    while e < -std::f32::consts::PI {
        e += std::f32::consts::TAU;
    }
    (BANK_GAIN * e).clamp(-bank_max, bank_max)
}

/// The tracker's broadcast with its plan replaced by `positions` (re-sealed under `key`).
fn rebroadcast(message: &[u8; WIRE_LEN], positions: &[Vec2], key: &Key) -> [u8; WIRE_LEN] {
    let Ok(mut msg) = Message::decode(message, key) else { return *message };
    msg.plan = [Vec2::ZERO; firetrack_core::link::PLAN_LEN];
    for (dst, p) in msg.plan.iter_mut().zip(positions) {
        *dst = *p;
    }
    msg.plan_len = positions.len().min(firetrack_core::link::PLAN_LEN) as u8;
    msg.encode(key)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bank_turns_the_short_way_and_saturates() {
        assert!(bank_toward(0.0, 0.1, 0.26) > 0.0);
        assert!(bank_toward(0.0, -0.1, 0.26) < 0.0);
        assert_eq!(bank_toward(3.0, -3.0, 0.26), 0.26, "across ±π the short way is left");
        assert_eq!(bank_toward(0.0, 2.0, 0.26), 0.26);
        let s = State { position: Vec2::ZERO, speed_m_s: 18.0, heading_rad: 0.0 };
        assert!(steer(&s, Vec2::new(100.0, 100.0), 0.26).bank_rad > 0.0);
    }

    #[test]
    fn literal_policy_sets_the_printed_forms() {
        let c = Policy::Literal.config(&Config::default());
        assert_eq!(
            (c.cost.fire_line, c.cost.staleness, c.cost.obstacle),
            (Form::Literal, Form::Literal, Form::Literal)
        );
        assert_eq!(Policy::Greedy.config(&Config::default()), Config::default());
    }

    #[test]
    fn rebroadcast_keeps_the_message_valid() {
        let state = State { position: Vec2::new(1.0, 2.0), speed_m_s: 18.0, heading_rad: 0.0 };
        let key = Key::new(&[9; firetrack_core::link::KEY_LEN]);
        let wire = Message::new(1, 5, 1000, state).encode(&key);
        let path = [Vec2::new(10.0, 0.0), Vec2::new(20.0, 0.0)];
        let back = Message::decode(&rebroadcast(&wire, &path, &key), &key).unwrap();
        assert_eq!((back.sender, back.sequence, back.plan()), (1, 5, &path[..]));
    }
}
