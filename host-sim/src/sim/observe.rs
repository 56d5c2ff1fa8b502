//! What a run shows the world after each tick: the [`Tick`] an [`Observer`] sees. The outputs
//! ([`crate::output`]) are observers; the run itself knows none of them.

use firetrack_core::Vec2;
use firetrack_core::tracker::TickOutput;
use firetrack_core::uav::State;

use super::obstacles::TimedObstacle;
use super::policy::Computer;
use super::truth::Frame;

/// Why an observer stopped a run: its own error, whatever its type (the run knows no output's),
/// shown as it shows itself.
pub type ObserverError = Box<dyn std::error::Error + Send + Sync>;

/// One flying UAV in one tick, as the observer sees it.
pub struct UavTick<'a> {
    /// Team id.
    pub id: usize,
    /// Its state at the tick (before the control is flown).
    pub state: State,
    /// Its state as its tracker got it (GNSS noise).
    pub sensed: State,
    /// Its camera delivered nothing this tick.
    pub camera_out: bool,
    /// What its flight computer returned (the control is the policy's).
    pub output: TickOutput,
    /// The control was within the limits.
    pub within_limits: bool,
    /// Its footprint's corners.
    pub footprint: [Vec2; 4],
    /// True front points in its footprint.
    pub seen_points: usize,
    /// Its flight computer (for its belief map).
    pub computer: &'a Computer,
}

/// One tick of the run, as the observer sees it.
pub struct Tick<'a> {
    /// Time, s.
    pub t_s: f64,
    /// Index of the tick, from 0.
    pub index: u64,
    /// The true front.
    pub frame: &'a Frame,
    /// A new frame of the truth began at this tick.
    pub frame_changed: bool,
    /// The obstacles that exist now, and the geofences (always).
    pub obstacles: &'a [TimedObstacle],
    /// The flying UAVs.
    pub uavs: &'a [UavTick<'a>],
    /// The front freshness, sampled at each new frame.
    pub freshness: Option<f64>,
    /// Some UAV saw fire this tick.
    pub fire_in_view: bool,
    /// The least separation so far, m.
    pub min_separation_m: Option<f64>,
    /// Seconds without fire in view so far.
    pub no_fire_in_view_s: f64,
}

/// Sees every tick of a run (the MCAP log, progress).
pub trait Observer {
    /// Called once per tick, after every UAV has stepped.
    ///
    /// # Errors
    /// Whatever stops the run (an output that cannot be written); the run returns it as
    /// [`Error::Observer`](super::Error::Observer).
    fn tick(&mut self, tick: &Tick<'_>) -> Result<(), ObserverError>;

    /// Asked after every tick: `true` ends the run there, with the outcome of the ticks run so
    /// far ([`Outcome::ticks`](super::Outcome::ticks) then counts fewer than
    /// [`Setup::ticks`](super::Setup::ticks)). A Ctrl-C stops `simulate` this way.
    fn stop_requested(&self) -> bool {
        false
    }
}

/// An observer that does nothing.
pub struct Nothing;

impl Observer for Nothing {
    fn tick(&mut self, _: &Tick<'_>) -> Result<(), ObserverError> {
        Ok(())
    }
}

/// Two observers in turn: the MCAP log and the command's interfaces, say.
pub struct Both<'a>(pub &'a mut dyn Observer, pub &'a mut dyn Observer);

impl Observer for Both<'_> {
    fn tick(&mut self, tick: &Tick<'_>) -> Result<(), ObserverError> {
        self.0.tick(tick)?;
        self.1.tick(tick)
    }

    fn stop_requested(&self) -> bool {
        self.0.stop_requested() || self.1.stop_requested()
    }
}
