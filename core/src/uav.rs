//! Fixed-wing UAV kinematics at constant altitude (dissertation eq 16–20).
//!
//! State `[x, y, v, θ]`, control `[a, φ]`. One explicit-Euler step of `dt`:
//!
//! ```text
//! v⁺ = clamp(v + a·dt, V_min, V_max)          (16, 17)
//! θ⁺ = θ + g·dt·tan φ / v                      (18)   wrapped to (−π, π]
//! x⁺ = x + v·dt·cos θ,  y⁺ = y + v·dt·sin θ    (19, 20)
//! ```
//!
//! Controls are clamped to their limits before use. Heading is measured from +x (east),
//! counter-clockwise; wrapping keeps its `f32` resolution over a five-hour flight.

use crate::geometry::Vec2;
use crate::math;
use crate::validate;

/// Standard gravity used by eq 18, m/s².
pub const GRAVITY_M_S2: f32 = 9.81;

/// Position, forward speed and heading.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct State {
    /// Ground position, m.
    pub position: Vec2,
    /// Forward speed, m/s.
    pub speed_m_s: f32,
    /// Heading from +x, counter-clockwise, rad.
    pub heading_rad: f32,
}

/// Forward acceleration and bank angle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Control {
    /// Forward acceleration, m/s².
    pub accel_m_s2: f32,
    /// Bank angle, rad (positive turns left, counter-clockwise).
    pub bank_rad: f32,
}

/// The flight envelope: speed range and control limits.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Limits {
    /// Stall margin, m/s (eq 17's `V_min`).
    pub speed_min_m_s: f32,
    /// Structural / power limit, m/s (eq 17's `V_max`).
    pub speed_max_m_s: f32,
    /// Strongest deceleration (negative), m/s².
    pub accel_min_m_s2: f32,
    /// Strongest acceleration, m/s².
    pub accel_max_m_s2: f32,
    /// Bank angle limit, symmetric: φ ∈ [−bank_max, bank_max], rad.
    pub bank_max_rad: f32,
}

impl Limits {
    /// Chapter 3: v ∈ [11, 26] m/s, a ∈ [−5, 5] m/s², φ ∈ [−π/3, π/3].
    pub const CHAPTER_3: Self = Self {
        speed_min_m_s: 11.0,
        speed_max_m_s: 26.0,
        accel_min_m_s2: -5.0,
        accel_max_m_s2: 5.0,
        bank_max_rad: core::f32::consts::FRAC_PI_3,
    };

    /// Chapters 4–5: as chapter 3 with the tight bank limit φ ∈ [−π/12, π/12].
    pub const CHAPTERS_4_5: Self = Self { bank_max_rad: core::f32::consts::PI / 12.0, ..Self::CHAPTER_3 };

    /// Clamps a control into the limits (a NaN stays NaN: [`Model::step`] rejects it first).
    #[inline]
    pub fn clamp(&self, c: Control) -> Control {
        Control {
            accel_m_s2: c.accel_m_s2.clamp(self.accel_min_m_s2, self.accel_max_m_s2),
            bank_rad: c.bank_rad.clamp(-self.bank_max_rad, self.bank_max_rad),
        }
    }

    /// True when `c` is already inside the limits (used to count limit violations).
    #[inline]
    pub fn admits(&self, c: Control) -> bool {
        self.clamp(c) == c
    }

    /// Rejects an impossible envelope.
    ///
    /// # Errors
    /// The first offending field: a non-finite value, `speed_min ≤ 0`, `speed_min > speed_max`,
    /// `accel_min > 0`, `accel_max < 0`, or `bank_max` outside (0, π/2).
    pub fn validate(&self) -> Result<(), validate::Error> {
        use validate::{Problem::*, finite, require};
        finite("uav.limits.speed_min_m_s", self.speed_min_m_s)?;
        finite("uav.limits.speed_max_m_s", self.speed_max_m_s)?;
        finite("uav.limits.accel_min_m_s2", self.accel_min_m_s2)?;
        finite("uav.limits.accel_max_m_s2", self.accel_max_m_s2)?;
        finite("uav.limits.bank_max_rad", self.bank_max_rad)?;
        require("uav.limits.speed_min_m_s", self.speed_min_m_s > 0.0, MustBePositive)?;
        require(
            "uav.limits.speed_max_m_s",
            self.speed_max_m_s >= self.speed_min_m_s,
            MustNotBeBelow("uav.limits.speed_min_m_s"),
        )?;
        require("uav.limits.accel_min_m_s2", self.accel_min_m_s2 <= 0.0, MustNotBePositive)?;
        require("uav.limits.accel_max_m_s2", self.accel_max_m_s2 >= 0.0, MustNotBeNegative)?;
        let bank_ok = self.bank_max_rad > 0.0 && self.bank_max_rad < core::f32::consts::FRAC_PI_2;
        require("uav.limits.bank_max_rad", bank_ok, OutOfRange("(0, π/2)"))
    }
}

impl Default for Limits {
    fn default() -> Self {
        Self::CHAPTERS_4_5
    }
}

/// Why [`Model::step`] refused its input. The state it was given is not changed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// A state component is NaN or infinite.
    NonFiniteState,
    /// A control component is NaN or infinite.
    NonFiniteControl,
    /// The state's speed is outside `[speed_min, speed_max]` (eq 18 divides by it).
    SpeedOutsideEnvelope,
}

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::NonFiniteState => "UAV state has a non-finite component",
            Self::NonFiniteControl => "UAV control has a non-finite component",
            Self::SpeedOutsideEnvelope => "UAV speed is outside the speed limits",
        })
    }
}

impl core::error::Error for Error {}

/// The discrete-time model: envelope and time step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Model {
    limits: Limits,
    dt_s: f32,
}

impl Model {
    /// A model with validated limits and step.
    ///
    /// # Errors
    /// [`validate::Error`] naming the bad limit, or the step when it is not finite and positive.
    pub fn new(limits: Limits, dt_s: f32) -> Result<Self, validate::Error> {
        limits.validate()?;
        validate::finite("uav.dt_s", dt_s)?;
        validate::require("uav.dt_s", dt_s > 0.0, validate::Problem::MustBePositive)?;
        Ok(Self { limits, dt_s })
    }

    /// The envelope.
    #[inline]
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// The step, s.
    #[inline]
    pub fn dt_s(&self) -> f32 {
        self.dt_s
    }

    /// One checked step: validates, clamps the control, integrates.
    ///
    /// # Errors
    /// [`Error`] for a non-finite state or control, or a speed outside the envelope.
    ///
    /// # Panics
    /// Never.
    pub fn step(&self, state: &State, control: Control) -> Result<State, Error> {
        if !(state.position.is_finite() && state.speed_m_s.is_finite() && state.heading_rad.is_finite()) {
            return Err(Error::NonFiniteState);
        }
        if !(control.accel_m_s2.is_finite() && control.bank_rad.is_finite()) {
            return Err(Error::NonFiniteControl);
        }
        if state.speed_m_s < self.limits.speed_min_m_s || state.speed_m_s > self.limits.speed_max_m_s {
            return Err(Error::SpeedOutsideEnvelope);
        }
        Ok(self.propagate(state, control))
    }

    /// One step without validation, for the planner's inner loop where states come from
    /// earlier steps of a validated state. The control is clamped.
    #[inline]
    pub fn propagate(&self, state: &State, control: Control) -> State {
        let u = self.limits.clamp(control);
        let v = state.speed_m_s;
        let dt = self.dt_s;
        let speed_m_s = (v + u.accel_m_s2 * dt).clamp(self.limits.speed_min_m_s, self.limits.speed_max_m_s);
        let heading_rad = math::wrap_pi(state.heading_rad + GRAVITY_M_S2 * dt * math::tan(u.bank_rad) / v);
        let (s, c) = math::sin_cos(state.heading_rad);
        State {
            position: Vec2::new(state.position.x + v * dt * c, state.position.y + v * dt * s),
            speed_m_s,
            heading_rad,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f32::consts::{FRAC_PI_6, PI};

    fn model(dt: f32) -> Model {
        Model::new(Limits::CHAPTER_3, dt).unwrap()
    }

    fn at(x: f32, y: f32, v: f32, th: f32) -> State {
        State { position: Vec2::new(x, y), speed_m_s: v, heading_rad: th }
    }

    #[test]
    fn straight_flight_covers_v_dt_along_heading() {
        let m = model(1.0);
        let mut s = at(4000.0, 5000.0, 18.0, PI / 10.0);
        for _ in 0..100 {
            s = m.step(&s, Control::default()).unwrap();
        }
        let (sn, cs) = (f64::from(PI / 10.0).sin(), f64::from(PI / 10.0).cos());
        assert!((f64::from(s.position.x) - (4000.0 + 1800.0 * cs)).abs() < 0.05);
        assert!((f64::from(s.position.y) - (5000.0 + 1800.0 * sn)).abs() < 0.05);
        assert_eq!(s.speed_m_s, 18.0);
        assert_eq!(s.heading_rad, PI / 10.0);
    }

    #[test]
    fn constant_bank_turn_closes_circle_of_kinematic_radius() {
        for (v, bank) in [(18.0f32, FRAC_PI_6), (11.0, PI / 12.0), (26.0, PI / 3.0)] {
            let dt = 0.01;
            let m = model(dt);
            let expected = f64::from(v * v) / (9.81 * f64::from(bank).tan());
            let start = at(0.0, 0.0, v, 0.0);
            let mut s = start;
            // A left turn from heading 0 at the origin circles the centre (0, R).
            let (mut rmin, mut rmax) = (f64::MAX, 0.0f64);
            let period = 2.0 * std::f64::consts::PI * expected / f64::from(v);
            let steps = (period / f64::from(dt)).round() as usize;
            for _ in 0..steps {
                s = m.step(&s, Control { accel_m_s2: 0.0, bank_rad: bank }).unwrap();
                let r = f64::from(s.position.x).hypot(f64::from(s.position.y) - expected);
                rmin = rmin.min(r);
                rmax = rmax.max(r);
            }
            assert!(
                rmin > 0.99 * expected && rmax < 1.01 * expected,
                "v {v}: r in [{rmin}, {rmax}], R {expected}"
            );
            let gap = f64::from(s.position.distance(start.position));
            assert!(gap < 0.01 * expected, "circle does not close: gap {gap} m of R {expected} m");
        }
    }

    #[test]
    fn speed_is_clamped_to_envelope() {
        let m = model(1.0);
        let fast = m.step(&at(0.0, 0.0, 25.0, 0.0), Control { accel_m_s2: 5.0, bank_rad: 0.0 }).unwrap();
        assert_eq!(fast.speed_m_s, 26.0);
        let slow = m.step(&at(0.0, 0.0, 12.0, 0.0), Control { accel_m_s2: -5.0, bank_rad: 0.0 }).unwrap();
        assert_eq!(slow.speed_m_s, 11.0);
    }

    #[test]
    fn controls_are_clamped_before_use() {
        let m = model(1.0);
        let s = at(0.0, 0.0, 18.0, 0.0);
        let wild = m.step(&s, Control { accel_m_s2: 100.0, bank_rad: 3.0 }).unwrap();
        let limit = m.step(&s, Control { accel_m_s2: 5.0, bank_rad: PI / 3.0 }).unwrap();
        assert_eq!(wild, limit);
        assert_eq!(
            Limits::CHAPTER_3.clamp(Control { accel_m_s2: -9.0, bank_rad: -2.0 }),
            Control { accel_m_s2: -5.0, bank_rad: -PI / 3.0 }
        );
        assert!(!Limits::CHAPTER_3.admits(Control { accel_m_s2: 5.5, bank_rad: 0.0 }));
        assert!(Limits::CHAPTER_3.admits(Control { accel_m_s2: 5.0, bank_rad: 0.0 }));
    }

    #[test]
    fn non_finite_input_is_a_typed_error() {
        let m = model(1.0);
        let s = at(0.0, 0.0, 18.0, 0.0);
        let nan = Control { accel_m_s2: f32::NAN, bank_rad: 0.0 };
        assert_eq!(m.step(&s, nan), Err(Error::NonFiniteControl));
        let inf = Control { accel_m_s2: 0.0, bank_rad: f32::INFINITY };
        assert_eq!(m.step(&s, inf), Err(Error::NonFiniteControl));
        assert_eq!(m.step(&at(f32::NAN, 0.0, 18.0, 0.0), Control::default()), Err(Error::NonFiniteState));
        assert_eq!(
            m.step(&at(0.0, 0.0, 18.0, f32::NEG_INFINITY), Control::default()),
            Err(Error::NonFiniteState)
        );
        assert_eq!(m.step(&at(0.0, 0.0, 0.0, 0.0), Control::default()), Err(Error::SpeedOutsideEnvelope));
    }

    #[test]
    fn heading_stays_wrapped() {
        let m = model(1.0);
        let mut s = at(0.0, 0.0, 11.0, 0.0);
        for _ in 0..10_000 {
            s = m.step(&s, Control { accel_m_s2: 0.0, bank_rad: 1.0 }).unwrap();
            assert!(s.heading_rad > -PI && s.heading_rad <= PI);
        }
    }

    #[test]
    fn bad_model_parameters_are_rejected() {
        assert_eq!(Model::new(Limits::CHAPTER_3, 0.0).unwrap_err().field, "uav.dt_s");
        let inverted = Limits { speed_min_m_s: 30.0, ..Limits::CHAPTER_3 };
        assert_eq!(Model::new(inverted, 1.0).unwrap_err().field, "uav.limits.speed_max_m_s");
        let negative = Limits { speed_min_m_s: -1.0, ..Limits::CHAPTER_3 };
        assert_eq!(negative.validate().unwrap_err().field, "uav.limits.speed_min_m_s");
        let no_bank = Limits { bank_max_rad: 0.0, ..Limits::CHAPTER_3 };
        assert_eq!(no_bank.validate().unwrap_err().field, "uav.limits.bank_max_rad");
    }
}
