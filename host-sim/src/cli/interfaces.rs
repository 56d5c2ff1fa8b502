//! `simulate`'s autopilot and map outputs: `--mavlink-out`, `--autopilot`, `--origin`.

use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;

use clap::Args;

use firetrack_core::autopilot::Kind;
use firetrack_sim::fire::geojson::GeoOrigin;
use firetrack_sim::output::map::Map;
use firetrack_sim::output::tlog::{self, TlogLog};
use firetrack_sim::sim::{Nothing, Observer, Setup};

use super::output::Staged;

/// Options of `simulate` for autopilots and maps.
#[derive(Args, Debug)]
pub struct InterfaceArgs {
    /// Write the MAVLink 2 setpoint stream each UAV would send its autopilot (system id = UAV
    /// number) as a telemetry log, the form QGroundControl and MAVProxy open.
    #[arg(long, value_name = "FILE.tlog")]
    mavlink_out: Option<PathBuf>,
    /// The autopilot the setpoints are for: px4 (offboard) or ardupilot (ArduPlane GUIDED);
    /// under `sil`, the autopilot the simulator plays for every UAV.
    #[arg(long, value_name = "AUTOPILOT", default_value = "px4", value_parser = tlog::parse_kind)]
    autopilot: Kind,
    /// Georeference the run: the map's south-west corner (0, 0) m is at LAT,LON degrees; the
    /// MCAP log then also carries foxglove.LocationFix and foxglove.GeoJSON for the Map panel.
    #[arg(long, value_name = "LAT,LON", value_parser = super::fire::parse_geo_origin)]
    origin: Option<GeoOrigin>,
}

impl InterfaceArgs {
    /// The autopilot `--autopilot` names.
    pub fn autopilot(&self) -> Kind {
        self.autopilot
    }
}

/// The telemetry log of a run, while it is written.
pub struct Interfaces {
    tlog: Option<(Staged, TlogLog<BufWriter<File>>)>,
    origin: Option<GeoOrigin>,
    nothing: Nothing,
}

impl Interfaces {
    /// Opens the outputs the options ask for.
    ///
    /// # Errors
    /// A one-line message naming the flag.
    pub fn open(args: &InterfaceArgs, setup: &Setup) -> Result<Self, String> {
        let tlog = match &args.mavlink_out {
            Some(path) => {
                let staged = Staged::new("--mavlink-out", path)?;
                let f = File::create(staged.path()).map_err(|e| staged.failed(&e))?;
                let log = TlogLog::new(BufWriter::new(f), setup.uavs.len(), args.autopilot, &setup.flight);
                Some((staged, log))
            }
            None => None,
        };
        Ok(Self { tlog, origin: args.origin, nothing: Nothing })
    }

    /// The map for the MCAP log, when georeferenced.
    pub fn map(&self, setup: &Setup) -> Option<Map> {
        let altitude_m = f64::from(tlog::flight_altitude_m(&setup.flight));
        self.origin.map(|o| Map::new(o, altitude_m, setup.uavs.len()))
    }

    /// The observer that writes the telemetry log (or nothing).
    pub fn observer(&mut self) -> &mut dyn Observer {
        match &mut self.tlog {
            Some((_, log)) => log,
            None => &mut self.nothing,
        }
    }

    /// Ends the telemetry log: the staged file to publish and the line to report.
    ///
    /// # Errors
    /// A one-line message naming the file.
    pub fn finish(self) -> Result<Option<(Staged, String)>, String> {
        let Some((staged, log)) = self.tlog else { return Ok(None) };
        let c = log.counts();
        log.finish().map_err(|e| staged.failed(&e))?;
        let line = format!(
            "{} ({} MAVLink 2 frames, {} setpoints at {} Hz, {} tick(s) clamped to the autopilot's limits)",
            staged.dest().display(),
            c.frames,
            c.setpoints,
            firetrack_core::autopilot::STREAM_HZ,
            c.clamped_ticks
        );
        Ok(Some((staged, line)))
    }
}
