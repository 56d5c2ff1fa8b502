//! Where the UAVs start when the scenario file does not say: a built-in's own starts, a
//! larger team's on a built-in, and on a replayed fire a circle about its first front.

use firetrack_core::Vec2;
use firetrack_core::config::Config;
use firetrack_core::uav::{Limits, State};

use crate::fire::scenario::Mission;

use super::Extent;

/// The starting state of UAV `k` of a team of `n` on a built-in larger than the
/// dissertation's teams (each built-in names its own starts for up to 3): evenly on a circle of
/// 2500 m (at most 45 % of the shorter map side) about the centre of the `width × height` map,
/// the first due east, counter-clockwise, each heading along the circle (counter-clockwise), at
/// 16 m/s.
pub fn default_start(k: usize, n: usize, width_m: f32, height_m: f32) -> State {
    let a = k as f32 / n as f32 * std::f32::consts::TAU;
    let r = 2500.0f32.min(0.45 * width_m.min(height_m));
    let centre = Vec2::new(0.5 * width_m, 0.5 * height_m);
    State {
        position: centre + Vec2::new(r * a.cos(), r * a.sin()),
        speed_m_s: 16.0,
        heading_rad: firetrack_core::math::wrap_pi(a + 0.5 * std::f32::consts::PI),
    }
}

/// How far outside the first known front a UAV starts on a replayed fire, m: about two
/// footprint lengths, so its camera meets the front within a minute.
pub const REPLAY_START_OFFSET_M: f32 = 500.0;
/// How far inside the mission area's edge a start is kept, m.
pub const REPLAY_START_EDGE_M: f32 = 100.0;

/// The starting state of UAV `k` of a team of `n` on a replayed fire, in the run's local frame:
/// evenly on a circle about the centre of `first` (the bounding box of the front known at the
/// start; the mission area's centre when there is none), of radius half its diagonal plus
/// [`REPLAY_START_OFFSET_M`], the first due east, counter-clockwise; each heading toward the
/// centre, at the middle of the speed envelope. A start beyond the `area` is moved to
/// [`REPLAY_START_EDGE_M`] inside it. A `[[uav]]` in the scenario file overrides any of it.
pub fn replay_start(k: usize, n: usize, first: Option<Extent>, area: (f32, f32), limits: &Limits) -> State {
    let (centre, r) = match first {
        Some(Extent { lo, hi }) => {
            let centre = Vec2::new((0.5 * (lo.0 + hi.0)) as f32, (0.5 * (lo.1 + hi.1)) as f32);
            let half_diagonal = (0.5 * (hi.0 - lo.0).hypot(hi.1 - lo.1)) as f32;
            (centre, half_diagonal + REPLAY_START_OFFSET_M)
        }
        None => (Vec2::new(0.5 * area.0, 0.5 * area.1), REPLAY_START_OFFSET_M),
    };
    let a = k as f32 / n as f32 * std::f32::consts::TAU;
    let edge = REPLAY_START_EDGE_M;
    let p = centre + Vec2::new(r * a.cos(), r * a.sin());
    let position =
        Vec2::new(p.x.clamp(edge, (area.0 - edge).max(edge)), p.y.clamp(edge, (area.1 - edge).max(edge)));
    let to_centre = centre - position;
    let heading_rad = if to_centre.norm_sq() > 0.0 {
        to_centre.y.atan2(to_centre.x)
    } else {
        firetrack_core::math::wrap_pi(a + std::f32::consts::PI)
    };
    State { position, speed_m_s: 0.5 * (limits.speed_min_m_s + limits.speed_max_m_s), heading_rad }
}

/// UAV `k`'s start in a team of `n`: a built-in's ([`Mission::start`]), a larger team's on a
/// built-in ([`default_start`]), or on a replayed fire the rule about its front at the start,
/// `first` ([`replay_start`]).
pub(super) fn start_of(
    mission: Option<&Mission>,
    k: usize,
    n: usize,
    flight: &Config,
    first: Option<Extent>,
) -> State {
    let area = (flight.map.width_m, flight.map.height_m);
    match (mission, mission.and_then(|m| m.start(k, n))) {
        (_, Some(u)) => {
            State { position: Vec2::new(u.x_m, u.y_m), speed_m_s: u.speed_m_s, heading_rad: u.heading_rad }
        }
        (Some(_), None) => default_start(k, n, area.0, area.1),
        (None, None) => replay_start(k, n, first, area, &flight.uav.limits),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn on_a_replayed_fire_the_team_starts_round_its_first_front_heading_in() {
        let limits = Limits::CHAPTERS_4_5;
        let front = Extent { lo: (2000.0, 2500.0), hi: (2600.0, 3300.0) };
        let centre = Vec2::new(2300.0, 2900.0);
        // Half the diagonal (500 m) and the offset.
        let r = 500.0 + REPLAY_START_OFFSET_M;
        for n in 1..=8 {
            for k in 0..n {
                let s = replay_start(k, n, Some(front), (6000.0, 6000.0), &limits);
                assert!((s.position.distance(centre) - r).abs() < 1e-2, "{k}/{n}: {s:?}");
                let bearing = (centre - s.position).y.atan2((centre - s.position).x);
                assert!(
                    firetrack_core::math::wrap_pi(bearing - s.heading_rad).abs() < 1e-5,
                    "{k}/{n}: {s:?}"
                );
                assert_eq!(s.speed_m_s, 0.5 * (limits.speed_min_m_s + limits.speed_max_m_s));
            }
        }
        // The first due east; a start beyond the area is kept inside it.
        let east = replay_start(0, 2, Some(front), (6000.0, 6000.0), &limits);
        assert!((east.position.x - (2300.0 + r)).abs() < 1e-2 && (east.position.y - 2900.0).abs() < 1e-2);
        let edge = replay_start(0, 1, Some(front), (3000.0, 6000.0), &limits);
        assert_eq!(edge.position.x, 3000.0 - REPLAY_START_EDGE_M);
        // No front known: about the area's centre.
        let none = replay_start(0, 1, None, (6000.0, 4000.0), &limits);
        assert!((none.position.distance(Vec2::new(3000.0, 2000.0)) - REPLAY_START_OFFSET_M).abs() < 1e-3);
    }
}
