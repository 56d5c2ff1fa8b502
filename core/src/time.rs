//! Time in the flight computer: `f32` seconds since ignition, passed in by the caller at every
//! step (there is no clock inside), and the longest mission that type resolves well enough.
//!
//! Every time the core takes is such a count: a tick's `now_s`
//! ([`TickInput::now_s`](crate::tracker::TickInput::now_s)), the
//! map's observation and advance times, the predictor's snapshots and schedule. An `f32` holds
//! 24 significant bits, so its step ([`ulp_s`]) doubles with every power of two of the time:
//!
//! | from | ulp |
//! | --- | --- |
//! | 8 192 s (2.3 h) | 2⁻¹⁰ s ≈ 0.98 ms |
//! | 16 384 s (4.6 h; the 18 000 s runs end here) | 2⁻⁹ s ≈ 1.95 ms |
//! | 32 768 s (9.1 h; up to [`MAX_MISSION_S`]) | 2⁻⁸ s ≈ 3.9 ms |
//! | 65 536 s (18.2 h) | 2⁻⁷ s ≈ 7.8 ms |
//! | 131 072 s (36.4 h) | 2⁻⁶ s ≈ 15.6 ms |
//!
//! What the time has to resolve, finest first:
//! - the predictor's schedule: a snapshot every Δk (`predictor.sample_interval_s`) and a
//!   retraining every `predictor.retrain_every_s`, each due once the time since the last
//!   reaches the interval less 1 ms;
//! - one tick (`uav.dt_s`, 1 s by default), whose time must exceed the previous tick's;
//! - the map's forecast: a point moves by the share `(now − t) / span` of its forecast
//!   displacement, `span` = Δk = 10 s;
//! - the datalink's send time, whole milliseconds (a `u32`: 49.7 days), checked against
//!   windows of 1 s ahead and 5 s stale.
//!
//! Below 2¹⁶ s every multiple of 2⁻⁸ s is an exact `f32`. So a tick that is a multiple of
//! 2⁻⁸ s (1 s, 0.5 s, 0.25 s, …) from a start that is one gives exact times up to
//! [`MAX_MISSION_S`], and every difference between them is exact too: one tick, Δk, the
//! forecast's share come out as early in the mission, bit for bit. Any other tick (0.1 s) has
//! each time rounded by up to half an ulp, so one tick's difference is off by up to an ulp
//! (at 12 h, 3.9 ms: 4 % of a 0.1 s tick). A whole number of seconds such as Δk is a multiple
//! of the ulp, so it still comes out exact between two times under the same power of two
//! (both round alike); only across a power of two can it fall short by up to an ulp, past the
//! schedule's 1 ms tolerance, and then a snapshot or a retraining starts one tick late.
//!
//! [`MAX_MISSION_S`] is 12 h. There the ulp is 3.9 ms: 0.4 % of the default tick, 0.04 % of a
//! forecast span, 0.4 % of the datalink's tightest window, and a whole-second tick still exact.
//! Past 2¹⁶ s the step doubles to 7.8 ms, and by 36 h a one-second tick is resolved to only
//! 1.6 %, too coarse for a tick period built around 1 s. Nothing refuses a later time: the
//! figures above hold only within the bound, and a longer mission needs an integer time (a
//! count of ticks or milliseconds), which would change every output.

/// The longest supported mission, s since ignition (12 h; see the [module](self) docs).
pub const MAX_MISSION_S: f32 = 43_200.0;

/// The step of `f32` time at `t_s`, s: the distance from `|t_s|` to the next larger `f32`
/// (infinite at the largest finite `f32`, NaN for an infinite or NaN `t_s`).
pub fn ulp_s(t_s: f32) -> f32 {
    let t = t_s.abs();
    f32::from_bits(t.to_bits().saturating_add(1)) - t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_steps_in_the_table_hold() {
        assert_eq!(ulp_s(8_192.0), 2f32.powi(-10));
        assert_eq!(ulp_s(18_000.0), 2f32.powi(-9));
        assert_eq!(ulp_s(MAX_MISSION_S), 2f32.powi(-8));
        assert_eq!(ulp_s(65_536.0), 2f32.powi(-7));
        assert_eq!(ulp_s(131_072.0), 2f32.powi(-6));
        assert_eq!(ulp_s(-1.0), ulp_s(1.0));
    }
}
