//! Local frames as distinct types: ENU (ours) and NED (PX4's and ArduPilot's), and the
//! heading, course and bank conventions of each.
//!
//! firetrack's ground frame is ENU: x east, y north, z up; heading θ from +x (east),
//! counter-clockwise; bank φ positive turns left. Autopilots speak NED: x north, y east,
//! z down; course and yaw χ from north, clockwise; roll positive right wing down (a right
//! turn). Swapping x and y is the classic bug, so positions and velocities of each frame are
//! their own types and the only way across is a `From` conversion:
//!
//! ```
//! use firetrack_core::frame::{Enu, Ned, Course};
//! let ned = Ned::from(Enu { east_m: 100.0, north_m: 20.0, up_m: 200.0 });
//! assert_eq!((ned.north_m, ned.east_m, ned.down_m), (20.0, 100.0, -200.0));
//! // Heading north-east (θ = π/4) is course 45°, clockwise from north.
//! let c = Course::from_heading_rad(core::f32::consts::FRAC_PI_4);
//! assert!((c.rad() - core::f32::consts::FRAC_PI_4).abs() < 1e-7);
//! ```
//!
//! The types are generic over the scalar: `f32` for flight quantities, `f64` where geodesy
//! needs it ([`crate::geo`]).

use core::f32::consts::FRAC_PI_2;
use core::ops::Neg;

use crate::geometry::Vec2;
use crate::math;

/// A position in a local east-north-up frame, m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Enu<T = f32> {
    /// East, m.
    pub east_m: T,
    /// North, m.
    pub north_m: T,
    /// Up, m.
    pub up_m: T,
}

/// A position in a local north-east-down frame, m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ned<T = f32> {
    /// North, m.
    pub north_m: T,
    /// East, m.
    pub east_m: T,
    /// Down, m (negative above the origin).
    pub down_m: T,
}

/// A velocity in a local east-north-up frame, m/s.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnuVelocity<T = f32> {
    /// East, m/s.
    pub east_m_s: T,
    /// North, m/s.
    pub north_m_s: T,
    /// Up, m/s.
    pub up_m_s: T,
}

/// A velocity in a local north-east-down frame, m/s.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NedVelocity<T = f32> {
    /// North, m/s.
    pub north_m_s: T,
    /// East, m/s.
    pub east_m_s: T,
    /// Down, m/s.
    pub down_m_s: T,
}

/// An acceleration in a local north-east-down frame, m/s².
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NedAcceleration {
    /// North, m/s².
    pub north_m_s2: f32,
    /// East, m/s².
    pub east_m_s2: f32,
    /// Down, m/s².
    pub down_m_s2: f32,
}

impl<T: Neg<Output = T>> From<Enu<T>> for Ned<T> {
    #[inline]
    fn from(p: Enu<T>) -> Self {
        Self { north_m: p.north_m, east_m: p.east_m, down_m: -p.up_m }
    }
}

impl<T: Neg<Output = T>> From<Ned<T>> for Enu<T> {
    #[inline]
    fn from(p: Ned<T>) -> Self {
        Self { east_m: p.east_m, north_m: p.north_m, up_m: -p.down_m }
    }
}

impl<T: Neg<Output = T>> From<EnuVelocity<T>> for NedVelocity<T> {
    #[inline]
    fn from(v: EnuVelocity<T>) -> Self {
        Self { north_m_s: v.north_m_s, east_m_s: v.east_m_s, down_m_s: -v.up_m_s }
    }
}

impl<T: Neg<Output = T>> From<NedVelocity<T>> for EnuVelocity<T> {
    #[inline]
    fn from(v: NedVelocity<T>) -> Self {
        Self { east_m_s: v.east_m_s, north_m_s: v.north_m_s, up_m_s: -v.down_m_s }
    }
}

impl Enu<f32> {
    /// A ground-frame point ([`Vec2`]: x east, y north) at height `up_m`.
    #[inline]
    pub fn from_ground(p: Vec2, up_m: f32) -> Self {
        Self { east_m: p.x, north_m: p.y, up_m }
    }

    /// The ground-frame point below this one.
    #[inline]
    pub fn ground(self) -> Vec2 {
        Vec2::new(self.east_m, self.north_m)
    }
}

impl EnuVelocity<f32> {
    /// Level flight at `speed_m_s` along heading `heading_rad` (from east, counter-clockwise).
    #[inline]
    pub fn level(speed_m_s: f32, heading_rad: f32) -> Self {
        let (s, c) = math::sin_cos(heading_rad);
        Self { east_m_s: speed_m_s * c, north_m_s: speed_m_s * s, up_m_s: 0.0 }
    }
}

impl From<Enu<f64>> for Enu<f32> {
    /// Rounds to single precision (millimetres at the tens of kilometres of a mission).
    #[inline]
    fn from(p: Enu<f64>) -> Self {
        Self { east_m: p.east_m as f32, north_m: p.north_m as f32, up_m: p.up_m as f32 }
    }
}

impl From<Enu<f32>> for Enu<f64> {
    #[inline]
    fn from(p: Enu<f32>) -> Self {
        Self { east_m: f64::from(p.east_m), north_m: f64::from(p.north_m), up_m: f64::from(p.up_m) }
    }
}

/// A course (or yaw) in NED: from north, clockwise, rad in (−π, π].
///
/// Ours is a heading θ from east, counter-clockwise: `χ = π/2 − θ` both ways, wrapped, which is
/// its own inverse. A newtype, so a heading cannot be passed where a course is expected.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Course(f32);

impl Course {
    /// The course of a heading θ (from east, counter-clockwise, rad).
    #[inline]
    pub fn from_heading_rad(heading_rad: f32) -> Self {
        Self(math::wrap_pi(FRAC_PI_2 - heading_rad))
    }

    /// A course from its value in rad (from north, clockwise); wrapped to (−π, π].
    #[inline]
    pub fn from_rad(course_rad: f32) -> Self {
        Self(math::wrap_pi(course_rad))
    }

    /// The course, rad from north, clockwise, in (−π, π].
    #[inline]
    pub fn rad(self) -> f32 {
        self.0
    }

    /// The heading θ (from east, counter-clockwise, rad in (−π, π]) of this course.
    #[inline]
    pub fn heading_rad(self) -> f32 {
        math::wrap_pi(FRAC_PI_2 - self.0)
    }
}

/// NED roll of a bank angle: ours is positive to the left (a counter-clockwise turn), an
/// autopilot's positive right wing down (a clockwise turn). The map is its own inverse.
#[inline]
pub fn roll_from_bank_rad(bank_rad: f32) -> f32 {
    -bank_rad
}

/// Our bank angle (positive left) of an NED roll (positive right wing down).
#[inline]
pub fn bank_from_roll_rad(roll_rad: f32) -> f32 {
    -roll_rad
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f32::consts::{FRAC_PI_4, PI};

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() < 2e-6
    }

    #[test]
    fn positions_and_velocities_swap_axes_and_flip_the_vertical() {
        let enu = Enu { east_m: 3.0, north_m: 4.0, up_m: 5.0 };
        let ned = Ned::from(enu);
        assert_eq!(ned, Ned { north_m: 4.0, east_m: 3.0, down_m: -5.0 });
        assert_eq!(Enu::from(ned), enu);
        let v = EnuVelocity { east_m_s: -1.0, north_m_s: 2.0, up_m_s: 0.5 };
        let nv = NedVelocity::from(v);
        assert_eq!(nv, NedVelocity { north_m_s: 2.0, east_m_s: -1.0, down_m_s: -0.5 });
        assert_eq!(EnuVelocity::from(nv), v);
        let p = Vec2::new(4000.0, 5000.0);
        assert_eq!(Enu::from_ground(p, 200.0).ground(), p);
    }

    #[test]
    fn compass_points_both_ways() {
        // (heading from east CCW, course from north CW), by hand.
        let table = [
            (0.0, FRAC_PI_2),                     // east
            (FRAC_PI_2, 0.0),                     // north
            (PI, -FRAC_PI_2),                     // west: 270°, wrapped to −90°
            (-FRAC_PI_2, PI),                     // south: 180°
            (FRAC_PI_4, FRAC_PI_4),               // north-east: 45° both ways
            (-3.0 * FRAC_PI_4, -3.0 * FRAC_PI_4), // south-west: 225° = −135°
            (3.0 * FRAC_PI_4, -FRAC_PI_4),        // north-west: 315° = −45°
            (-FRAC_PI_4, 3.0 * FRAC_PI_4),        // south-east: 135°
        ];
        for (heading, course) in table {
            let c = Course::from_heading_rad(heading);
            assert!(close(c.rad(), course), "heading {heading}: course {} not {course}", c.rad());
            let back = Course::from_rad(course).heading_rad();
            let d = math::wrap_pi(back - heading);
            assert!(d.abs() < 2e-6, "course {course}: heading {back} not {heading}");
        }
    }

    #[test]
    fn wrap_around_and_round_trip_over_many_turns() {
        for i in -2000..=2000 {
            let heading = i as f32 * 0.01;
            let c = Course::from_heading_rad(heading);
            assert!(c.rad() > -PI && c.rad() <= PI);
            let h = c.heading_rad();
            assert!(h > -PI && h <= PI);
            // Same direction as the input, however many turns it was.
            assert!(math::wrap_pi(h - heading).abs() < 1e-5, "{heading} -> {h}");
            // The velocity seen both ways points the same way: NED (v cos χ, v sin χ).
            let v = NedVelocity::from(EnuVelocity::level(20.0, heading));
            let (s, k) = (c.rad().sin(), c.rad().cos());
            assert!((v.north_m_s - 20.0 * k).abs() < 1e-4 && (v.east_m_s - 20.0 * s).abs() < 1e-4);
        }
        // The wrap's edges: course exactly π stays π; −π maps to π.
        assert_eq!(Course::from_rad(-PI).rad(), PI);
        assert_eq!(Course::from_heading_rad(-FRAC_PI_2).rad(), PI);
    }

    #[test]
    fn bank_and_roll_are_opposite() {
        // A left turn (ours positive) is negative roll (left wing down) in NED.
        assert_eq!(roll_from_bank_rad(0.2), -0.2);
        assert_eq!(bank_from_roll_rad(roll_from_bank_rad(-0.3)), -0.3);
    }
}
