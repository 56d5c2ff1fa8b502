//! Flight computers in other processes (`firetrack sil`): the world hands each UAV's input to
//! its process over the wire formats a real UAV's would use, steps a mirror of it on the same
//! decoded bytes (for the scores and the log, which read a flight computer's belief), and
//! flies what the process's autopilot stream commands.
//!
//! The run is the simulated one in every other way: the same truth, cameras, faults, datalink
//! (its drops and delays act on the bytes the processes broadcast) and metrics.

use firetrack_core::link::WIRE_LEN;
use firetrack_core::tracker::{TickInput, TickOutput};
use firetrack_core::uav::{Control, State};

use crate::fly::detections::Frame;

/// UAV `k`'s input as its process decoded it.
pub struct Wired {
    /// The mission time the process computed from the autopilot's clock.
    pub now_s: f32,
    /// The state it read from the autopilot's telemetry.
    pub state: State,
    /// The camera frame it parsed (`None`: no frame was sent, a dropout).
    pub camera: Option<Frame>,
}

/// What UAV `k`'s process answered.
pub struct Answer {
    /// The control its autopilot flies from the setpoints it was sent.
    pub control: Control,
    /// The datalink message it broadcast.
    pub message: [u8; WIRE_LEN],
}

/// Why the loop stopped: the process's or the wire's failure, one line.
pub type RemoteError = Box<dyn std::error::Error + Send + Sync>;

/// The processes of a run.
pub trait Remote {
    /// Sends UAV `k`'s tick `index` input (`input`'s state is the one its navigation gives)
    /// and returns it as the process decoded it.
    ///
    /// # Errors
    /// A socket's failure.
    fn send(&mut self, k: usize, index: u64, t_s: f64, input: &TickInput<'_>) -> Result<Wired, RemoteError>;

    /// Waits for UAV `k`'s answer to the tick just sent; `flown` is its true state (its
    /// autopilot's), `mirror` what the mirror of its flight computer returned on the same
    /// input, for the check.
    ///
    /// # Errors
    /// No answer in time, or a socket's failure.
    fn receive(
        &mut self,
        k: usize,
        t_s: f64,
        flown: &State,
        wired: &Wired,
        mirror: &TickOutput,
    ) -> Result<Answer, RemoteError>;

    /// UAV `k` failed: its process gets nothing more.
    fn fail(&mut self, k: usize);
}
