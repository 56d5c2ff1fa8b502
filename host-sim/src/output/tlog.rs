//! The setpoint stream each UAV's companion computer would send its autopilot, as a MAVLink
//! telemetry log (`.tlog`).
//!
//! Every UAV gets a [`core::autopilot::Stream`](firetrack_core::autopilot::Stream) with system
//! id `K` (its 1-based number) and the companion's component id 191; each tick its control and
//! state become core's frames (setpoints at 4 Hz, heartbeat, speed command, mode switch).
//!
//! The file is what QGroundControl, MAVProxy and pymavlink write and open: for each frame an
//! 8-byte big-endian timestamp, microseconds since the Unix epoch, then the raw MAVLink frame.
//! The timestamps are the simulated time since ignition counted from the epoch (a tool shows
//! 1970-01-01), the same zero as the MCAP log's; a tick's frames from all UAVs are written in
//! time order, so the log never goes back in time.

use std::fmt;
use std::io::{self, Write};

use firetrack_core::autopilot::{self, Config, Kind, Sink, Stream};
use firetrack_core::config::Config as FlightConfig;
use firetrack_core::mavlink::Frame;

use crate::sim::{Observer, ObserverError, Tick};

/// Flight altitude of a configuration: the camera's, else the dissertation's 200 m.
pub fn flight_altitude_m(flight: &FlightConfig) -> f32 {
    match flight.camera {
        firetrack_core::camera::FootprintSpec::Camera { altitude_m, .. } => altitude_m,
        firetrack_core::camera::FootprintSpec::Extents { .. } => 200.0,
    }
}

/// What a telemetry log received.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TlogCounts {
    /// Frames written.
    pub frames: u64,
    /// Setpoint frames among them.
    pub setpoints: u64,
    /// Ticks whose roll or airspeed had to be clamped to the autopilot's limits.
    pub clamped_ticks: u64,
}

/// A telemetry log being written: an [`Observer`] of the run.
pub struct TlogLog<W: Write> {
    w: W,
    streams: Vec<Stream>,
    dt_s: f32,
    counts: TlogCounts,
    pending: Pending,
}

/// One tick's records (timestamp, then frame), all UAVs, before they are put in time order.
#[derive(Default)]
struct Pending(Vec<(u64, Vec<u8>)>);

impl Sink for Pending {
    fn send(&mut self, t_s: f32, frame: &Frame) {
        let micros = (f64::from(t_s).max(0.0) * 1e6).round() as u64;
        self.0.push((micros, frame.as_bytes().to_vec()));
    }
}

impl<W: Write> TlogLog<W> {
    /// A log for `uavs` UAVs talking to `kind` autopilots, ticks of `flight.uav.dt_s`.
    pub fn new(w: W, uavs: usize, kind: Kind, flight: &FlightConfig) -> Self {
        let altitude_m = flight_altitude_m(flight);
        let streams =
            (1..=uavs).map(|k| Stream::new(Config::new(kind, k.min(255) as u8, altitude_m))).collect();
        Self { w, streams, dt_s: flight.uav.dt_s, counts: TlogCounts::default(), pending: Pending::default() }
    }

    /// What was written.
    pub fn counts(&self) -> TlogCounts {
        self.counts
    }

    /// Ends the log and returns the writer.
    ///
    /// # Errors
    /// The first write error.
    pub fn finish(mut self) -> Result<W, io::Error> {
        self.w.flush()?;
        Ok(self.w)
    }
}

impl<W: Write> Observer for TlogLog<W> {
    fn tick(&mut self, tick: &Tick<'_>) -> Result<(), ObserverError> {
        Ok(self.log(tick)?)
    }
}

impl<W: Write> TlogLog<W> {
    /// Writes one tick's frames, every UAV's, in time order.
    fn log(&mut self, tick: &Tick<'_>) -> Result<(), Error> {
        self.pending.0.clear();
        for u in tick.uavs {
            let Some(stream) = self.streams.get_mut(u.id) else { continue };
            let sent = stream
                .tick(tick.t_s as f32, self.dt_s, &u.state, u.output.control, &mut self.pending)
                .map_err(|source| Error::Setpoints { uav: u.id + 1, t_s: tick.t_s, source })?;
            self.counts.frames += u64::from(sent.frames);
            self.counts.setpoints += u64::from(sent.setpoints);
            self.counts.clamped_ticks += u64::from(sent.guidance.clamped);
        }
        // Stable: frames of one UAV at one instant keep their order.
        self.pending.0.sort_by_key(|(micros, _)| *micros);
        for (micros, frame) in &self.pending.0 {
            self.w
                .write_all(&micros.to_be_bytes())
                .and_then(|()| self.w.write_all(frame))
                .map_err(Error::Write)?;
        }
        Ok(())
    }
}

/// Why a telemetry log stopped a run.
#[derive(Debug)]
pub enum Error {
    /// A UAV's control and state do not make setpoints.
    Setpoints {
        /// The UAV's number, from 1.
        uav: usize,
        /// The tick's time, s.
        t_s: f64,
        /// The stream's refusal.
        source: autopilot::Error,
    },
    /// The log could not be written.
    Write(io::Error),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Setpoints { uav, t_s, source } => write!(f, "uav{uav} at {t_s} s: {source}"),
            Self::Write(e) => write!(f, "telemetry log: {e}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Setpoints { source, .. } => Some(source),
            Self::Write(e) => Some(e),
        }
    }
}

/// An autopilot name the command line does not know.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownKind {
    /// The name given, trimmed and in lower case.
    pub found: String,
}

impl fmt::Display for UnknownKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "expected px4 or ardupilot, found `{}`", self.found)
    }
}

impl std::error::Error for UnknownKind {}

/// The autopilot named on the command line.
///
/// # Errors
/// [`UnknownKind`] for a name other than `px4`, `ardupilot` or `arduplane`.
pub fn parse_kind(text: &str) -> Result<Kind, UnknownKind> {
    match text.trim().to_ascii_lowercase().as_str() {
        "px4" => Ok(Kind::Px4),
        "ardupilot" | "arduplane" => Ok(Kind::ArduPlane),
        other => Err(UnknownKind { found: other.to_owned() }),
    }
}
