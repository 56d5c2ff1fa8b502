//! The datalink material the host tests and the firmware share: the key the firmware's replay
//! is sealed under, and the message whose sealing and checking it times.

use firetrack_core::Vec2;
use firetrack_core::link::{KEY_LEN, Message, OBS_LEN, PLAN_LEN};
use firetrack_core::uav::State;

/// The mission key of `tests/firmware.rs`'s recording. A test key, public in this source:
/// never a mission's. The firmware replays under it and checks the recording names it.
pub const REPLAY_KEY: [u8; KEY_LEN] = *b"firetrack test key, not a secret";

/// A full message (every plan and observation slot used): what the firmware seals and checks
/// to count one message's cost. The tag covers all of its bytes whatever their values, so
/// its cost does not depend on the content.
pub fn timed_message() -> Message {
    let state = State { position: Vec2::new(4000.0, 5000.0), speed_m_s: 18.0, heading_rad: 0.314 };
    let mut m = Message::new(1, 41, 300_000, state);
    for (j, p) in m.plan.iter_mut().enumerate() {
        *p = Vec2::new(4000.0 + 18.0 * j as f32, 5000.0);
    }
    m.plan_len = PLAN_LEN as u8;
    let mut line = [Vec2::ZERO; OBS_LEN];
    for (i, p) in line.iter_mut().enumerate() {
        *p = Vec2::new(3900.0 + 10.0 * i as f32, 4950.0);
    }
    m.push_line(&line, false);
    m
}
