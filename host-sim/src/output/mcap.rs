//! The run's log as MCAP, for Foxglove: the scene in a `map` frame and every UAV's state,
//! control and report.
//!
//! Channels (JSON messages, `jsonschema` schemas; log time = simulated time since ignition):
//!
//! | topic | schema | when |
//! | --- | --- | --- |
//! | `/fire` | `foxglove.SceneUpdate` | every [`SCENE_INTERVAL_S`]: true front (line loops), active obstacles |
//! | `/uavK/scene` | `foxglove.SceneUpdate` | every [`SCENE_INTERVAL_S`]: pose (arrow), footprint, planned path, belief map |
//! | `/uavK/state` | `firetrack.UavState` | every tick |
//! | `/uavK/control` | `firetrack.Control` | every tick |
//! | `/uavK/report` | `firetrack.Report` | every tick |
//! | `/metrics` | `firetrack.Metrics` | every [`SCENE_INTERVAL_S`] |
//!
//! With a geographic origin ([`McapLog::add_map`]) the log also carries the map channels of
//! [`super::map`] (`foxglove.LocationFix`, `foxglove.GeoJSON`) for Foxglove's Map panel.
//!
//! `K` is the UAV's number, 1-based. The scene goes out every 10 s rather than every tick to
//! keep the file small: an 18000 s run with 2 UAVs logs about 110 000 messages (16 MB).
//! Chunks are zstd-compressed (level 1, the fastest) on the calling thread. Coordinates are written to 0.1 m.
//!
//! A chunk holds whole ticks: it closes every [`CHUNK_INTERVAL_S`] of simulated time (or
//! sooner at [`MAX_CHUNK_BYTES`]) and is flushed to the file at once, so a process killed
//! mid-run leaves a file whose every complete chunk reads back (with
//! `mcap::read::Options::IgnoreEndMagic`, or `firetrack recover`) — at most the last
//! [`CHUNK_INTERVAL_S`] is lost.

use std::collections::BTreeMap;
use std::fmt;
use std::io::{Seek, Write};

use firetrack_core::Vec2;
use firetrack_core::tracker::Mode;
use serde::Serialize;

use super::map::{GEOJSON_SCHEMA, LOCATION_FIX_SCHEMA, Map, Time, nanos};
use crate::plot;
use crate::sim::{LocalFrame, Observer, ObserverError, Tick, UavTick};

/// Time between two scene updates, s.
pub const SCENE_INTERVAL_S: f64 = 10.0;

/// Simulated time a chunk covers before it is closed and flushed to the file, s.
pub const CHUNK_INTERVAL_S: f64 = 60.0;

/// Uncompressed size at which a chunk closes early, bytes (a large team's minute).
pub const MAX_CHUNK_BYTES: u64 = 1 << 20;

/// The Foxglove schema the scene channels carry.
pub const SCENE_UPDATE_SCHEMA: &str = include_str!("../../schemas/foxglove/SceneUpdate.json");
/// Schemas of the plain JSON channels: `(name, document)`.
pub const FIRETRACK_SCHEMAS: [(&str, &str); 4] = [
    ("firetrack.UavState", include_str!("../../schemas/firetrack/UavState.json")),
    ("firetrack.Control", include_str!("../../schemas/firetrack/Control.json")),
    ("firetrack.Report", include_str!("../../schemas/firetrack/Report.json")),
    ("firetrack.Metrics", include_str!("../../schemas/firetrack/Metrics.json")),
];

/// The frame every scene entity is in.
pub const FRAME: &str = "map";

/// The map channels and what they need.
struct MapChannels {
    map: Map,
    fire: u16,
    fix: Vec<u16>,
    uav: Vec<u16>,
}

struct UavChannels {
    scene: u16,
    state: u16,
    control: u16,
    report: u16,
}

/// An MCAP log being written.
pub struct McapLog<W: Write + Seek> {
    writer: mcap::Writer<W>,
    fire: u16,
    metrics: u16,
    uavs: Vec<UavChannels>,
    sequence: BTreeMap<u16, u32>,
    next_scene_s: Option<f64>,
    next_flush_s: Option<f64>,
    freshness: f64,
    colours: Vec<Colour>,
    buf: Vec<u8>,
    map: Option<MapChannels>,
}

impl<W: Write + Seek> McapLog<W> {
    /// Starts a log for a team of `uavs` on `w`.
    ///
    /// # Errors
    /// [`Error::Mcap`], the MCAP writer's.
    pub fn create(w: W, uavs: usize) -> Result<Self, Error> {
        let mut writer = write_options().create(w).map_err(Error::Mcap)?;
        let scene = writer
            .add_schema("foxglove.SceneUpdate", "jsonschema", SCENE_UPDATE_SCHEMA.as_bytes())
            .map_err(Error::Mcap)?;
        let mut ids = [0u16; 4];
        for (id, (name, doc)) in ids.iter_mut().zip(FIRETRACK_SCHEMAS) {
            *id = writer.add_schema(name, "jsonschema", doc.as_bytes()).map_err(Error::Mcap)?;
        }
        let [state, control, report, metrics] = ids;
        let none = BTreeMap::new();
        let fire = writer.add_channel(scene, "/fire", "json", &none).map_err(Error::Mcap)?;
        let metrics = writer.add_channel(metrics, "/metrics", "json", &none).map_err(Error::Mcap)?;
        let mut channels = Vec::with_capacity(uavs);
        for k in 1..=uavs {
            channels.push(UavChannels {
                scene: writer
                    .add_channel(scene, &format!("/uav{k}/scene"), "json", &none)
                    .map_err(Error::Mcap)?,
                state: writer
                    .add_channel(state, &format!("/uav{k}/state"), "json", &none)
                    .map_err(Error::Mcap)?,
                control: writer
                    .add_channel(control, &format!("/uav{k}/control"), "json", &none)
                    .map_err(Error::Mcap)?,
                report: writer
                    .add_channel(report, &format!("/uav{k}/report"), "json", &none)
                    .map_err(Error::Mcap)?,
            });
        }
        let colours = (0..uavs).map(|k| Colour::rgb(plot::colour(k, uavs), 1.0)).collect();
        Ok(Self {
            writer,
            fire,
            metrics,
            uavs: channels,
            sequence: BTreeMap::new(),
            next_scene_s: None,
            next_flush_s: None,
            freshness: 0.0,
            colours,
            buf: Vec::with_capacity(1 << 16),
            map: None,
        })
    }

    /// Records the run's local frame as the `firetrack.frame` metadata: `origin_x_m`,
    /// `origin_y_m` (the local origin in the fire source's coordinates), `width_m`, `height_m`.
    ///
    /// # Errors
    /// [`Error::Mcap`], the MCAP writer's.
    pub fn write_frame(&mut self, frame: &LocalFrame) -> Result<(), Error> {
        let metadata = [
            ("origin_x_m", frame.origin_m[0]),
            ("origin_y_m", frame.origin_m[1]),
            ("width_m", frame.width_m),
            ("height_m", frame.height_m),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_owned(), v.to_string()))
        .collect();
        self.writer
            .write_metadata(&mcap::records::Metadata { name: "firetrack.frame".to_owned(), metadata })
            .map_err(Error::Mcap)
    }

    /// Adds the map channels: `map` turns local positions into WGS84.
    ///
    /// # Errors
    /// [`Error::Mcap`], the MCAP writer's.
    pub fn add_map(&mut self, map: Map) -> Result<(), Error> {
        let w = &mut self.writer;
        let fix_schema = w
            .add_schema("foxglove.LocationFix", "jsonschema", LOCATION_FIX_SCHEMA.as_bytes())
            .map_err(Error::Mcap)?;
        let geo_schema =
            w.add_schema("foxglove.GeoJSON", "jsonschema", GEOJSON_SCHEMA.as_bytes()).map_err(Error::Mcap)?;
        let none = BTreeMap::new();
        let fire = w.add_channel(geo_schema, "/map/fire", "json", &none).map_err(Error::Mcap)?;
        let (mut fix, mut uav) = (Vec::new(), Vec::new());
        for k in 1..=self.uavs.len() {
            fix.push(w.add_channel(fix_schema, &format!("/uav{k}/fix"), "json", &none).map_err(Error::Mcap)?);
            uav.push(w.add_channel(geo_schema, &format!("/uav{k}/map"), "json", &none).map_err(Error::Mcap)?);
        }
        self.map = Some(MapChannels { map, fire, fix, uav });
        Ok(())
    }

    fn map_fixes(&mut self, tick: &Tick<'_>) -> Result<(), Error> {
        let Some(mut m) = self.map.take() else { return Ok(()) };
        let mut result = Ok(());
        for u in tick.uavs {
            let fix = m.map.fix(tick.t_s, u);
            if let Some(&ch) = m.fix.get(u.id) {
                result = result.and_then(|()| self.put(ch, tick.t_s, &fix));
            }
        }
        self.map = Some(m);
        result
    }

    fn map_scene(&mut self, tick: &Tick<'_>) -> Result<(), Error> {
        let Some(m) = self.map.take() else { return Ok(()) };
        let mut result = self.put(m.fire, tick.t_s, &m.map.fire(tick.frame.rings()));
        for u in tick.uavs {
            if let Some(&ch) = m.uav.get(u.id) {
                result = result.and_then(|()| self.put(ch, tick.t_s, &m.map.uav(u)));
            }
        }
        self.map = Some(m);
        result
    }

    /// Ends the log: writes the summary and returns the writer's output.
    ///
    /// # Errors
    /// [`Error::Mcap`], the MCAP writer's.
    pub fn finish(mut self) -> Result<W, Error> {
        self.writer.finish().map_err(Error::Mcap)?;
        Ok(self.writer.into_inner())
    }

    fn put<T: Serialize>(&mut self, channel: u16, t_s: f64, message: &T) -> Result<(), Error> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, message).map_err(Error::Json)?;
        let seq = self.sequence.entry(channel).or_insert(0);
        *seq += 1;
        let time = nanos(t_s);
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: *seq,
            log_time: time,
            publish_time: time,
        };
        self.writer.write_to_known_channel(&header, &self.buf).map_err(Error::Mcap)
    }

    fn uav_messages(&mut self, t_s: f64, u: &UavTick<'_>) -> Result<(), Error> {
        let ch = &self.uavs[u.id];
        let (state_ch, control_ch, report_ch) = (ch.state, ch.control, ch.report);
        let uav = u.id + 1;
        let s = &u.state;
        self.put(
            state_ch,
            t_s,
            &StateMsg {
                t_s,
                uav,
                x_m: dm(s.position.x),
                y_m: dm(s.position.y),
                speed_m_s: f64::from(s.speed_m_s),
                heading_rad: f64::from(s.heading_rad),
            },
        )?;
        let c = u.output.control;
        let control = ControlMsg {
            t_s,
            uav,
            accel_m_s2: f64::from(c.accel_m_s2),
            bank_rad: f64::from(c.bank_rad),
            within_limits: u.within_limits,
        };
        self.put(control_ch, t_s, &control)?;
        let r = &u.output.report;
        let retraining = r.predictor.and_then(|p| match p.slice.status {
            firetrack_core::predict::Status::Finished(o) => {
                Some(if o.swapped { "swapped" } else { "finished" })
            }
            _ => p.started.map(|_| "started"),
        });
        let report = ReportMsg {
            t_s,
            uav,
            mode: match r.mode {
                Mode::Track => "track",
                Mode::Nearest => "nearest",
                Mode::Reflex => "reflex",
                Mode::Hold => "hold",
                Mode::Relocate => "relocate",
            },
            seen_points: u.seen_points,
            map_points: r.map_points,
            targets: r.targets,
            reduced: r.reduced,
            map_degraded: r.map_degraded,
            advanced: r.advance.is_some(),
            rings_merged: r.advance.map_or(0, |a| a.rings_merged),
            merges_refused: r.advance.map_or(0, |a| a.merges_refused),
            lines_not_broadcast: r.lines_not_broadcast,
            retraining,
            obstacles: r.obstacles,
            plan: r.plan.map(|p| PlanMsg {
                iterations: p.iterations,
                cost_evaluations: p.cost_evaluations,
                gradient_evaluations: p.gradient_evaluations,
                cost: Some(f64::from(p.cost)).filter(|c| c.is_finite()),
                converged: p.exit == firetrack_core::plan::Exit::Converged,
            }),
            link: LinkMsg {
                accepted: r.link.accepted,
                corrupt: r.link.corrupt,
                bad_mac: r.link.bad_mac,
                stale: r.link.stale,
                replayed: r.link.replayed,
                unknown_sender: r.link.unknown_sender,
            },
        };
        self.put(report_ch, t_s, &report)
    }

    fn scene(&mut self, tick: &Tick<'_>) -> Result<(), Error> {
        let t_s = tick.t_s;
        let stamp = Time::at(t_s);
        // The fire: the true front and the obstacles that exist now.
        let front_lines = tick.frame.rings().map(|r| Line::closed(r.iter().copied(), 6.0, FIRE)).collect();
        let obstacle_lines = tick
            .obstacles
            .iter()
            .map(|o| {
                Line::closed(o.vertices.iter().map(|v| Vec2::new(v[0] as f32, v[1] as f32)), 4.0, OBSTACLE)
            })
            .collect();
        let texts = tick
            .obstacles
            .iter()
            .map(|o| {
                let (sx, sy) = o.vertices.iter().fold((0.0, 0.0), |a, v| (a.0 + v[0], a.1 + v[1]));
                let n = o.vertices.len().max(1) as f64;
                Text::new(Vec2::new((sx / n) as f32, (sy / n) as f32), &o.name, OBSTACLE)
            })
            .collect();
        let fire = SceneUpdate {
            deletions: Vec::new(),
            entities: vec![
                Entity::new(stamp, "true_front", front_lines),
                Entity { texts, ..Entity::new(stamp, "obstacles", obstacle_lines) },
            ],
        };
        self.put(self.fire, t_s, &fire)?;

        for u in tick.uavs {
            let k = u.id + 1;
            let colour = self.colours[u.id];
            let s = &u.state;
            let (sin, cos) = (0.5 * s.heading_rad).sin_cos();
            let arrow = Arrow {
                pose: Pose {
                    position: P3::of(s.position, 200),
                    orientation: Quaternion { x: 0.0, y: 0.0, z: f64::from(sin), w: f64::from(cos) },
                },
                shaft_length: 80.0,
                shaft_diameter: 20.0,
                head_length: 40.0,
                head_diameter: 50.0,
                color: colour,
            };
            let mut plan: Vec<Vec2> = vec![s.position];
            plan.extend_from_slice(u.output.plan.positions());
            let belief_colour = Colour { a: 0.8, ..colour };
            let belief = u
                .computer
                .map()
                .rings()
                .map(|r| Line::closed(r.iter().map(|p| p.position), 3.0, belief_colour))
                .collect();
            let pose = Entity {
                arrows: vec![arrow],
                texts: vec![Text::new(s.position, &format!("uav{k}"), colour)],
                ..Entity::new(stamp, &format!("uav{k}/pose"), Vec::new())
            };
            let update = SceneUpdate {
                deletions: Vec::new(),
                entities: vec![
                    pose,
                    Entity::new(
                        stamp,
                        &format!("uav{k}/footprint"),
                        vec![Line::closed(u.footprint.iter().copied(), 3.0, colour)],
                    ),
                    Entity::new(
                        stamp,
                        &format!("uav{k}/plan"),
                        vec![Line::strip(plan.iter().copied(), 4.0, colour)],
                    ),
                    Entity::new(stamp, &format!("uav{k}/belief"), belief),
                ],
            };
            self.put(self.uavs[u.id].scene, t_s, &update)?;
        }

        let metrics = MetricsMsg {
            t_s,
            freshness: self.freshness,
            fire_in_view: tick.fire_in_view,
            no_fire_in_view_s: tick.no_fire_in_view_s,
            min_separation_m: tick.min_separation_m,
            uavs_flying: tick.uavs.len(),
        };
        self.put(self.metrics, t_s, &metrics)
    }
}

impl<W: Write + Seek> Observer for McapLog<W> {
    fn tick(&mut self, tick: &Tick<'_>) -> Result<(), ObserverError> {
        Ok(self.log(tick)?)
    }
}

impl<W: Write + Seek> McapLog<W> {
    /// Writes one tick's messages, and the scene when it is due.
    fn log(&mut self, tick: &Tick<'_>) -> Result<(), Error> {
        if let Some(f) = tick.freshness {
            self.freshness = f;
        }
        for u in tick.uavs {
            self.uav_messages(tick.t_s, u)?;
        }
        self.map_fixes(tick)?;
        if self.next_scene_s.is_none_or(|t| tick.t_s + 1e-9 >= t) {
            self.scene(tick)?;
            self.map_scene(tick)?;
            let base = self.next_scene_s.unwrap_or(tick.t_s);
            self.next_scene_s = Some(base + SCENE_INTERVAL_S);
        }
        match self.next_flush_s {
            None => self.next_flush_s = Some(tick.t_s + CHUNK_INTERVAL_S),
            Some(t) if tick.t_s + 1e-9 >= t => {
                self.writer.flush().map_err(Error::Mcap)?;
                self.next_flush_s = Some(t + CHUNK_INTERVAL_S);
            }
            Some(_) => {}
        }
        Ok(())
    }
}

fn write_options() -> mcap::WriteOptions {
    mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_level(1)
        .compression_threads(0)
        .chunk_size(Some(MAX_CHUNK_BYTES))
        .profile("")
        .library(format!("firetrack {}", env!("CARGO_PKG_VERSION")))
}

/// What [`recover`] found in a cut-off log.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Recovered {
    /// Messages copied.
    pub messages: u64,
    /// Log time of the last one, ns.
    pub last_log_time_ns: Option<u64>,
    /// Why reading stopped before the end of the data section, if it did (a cut-off chunk).
    pub cut_off: Option<String>,
}

/// Whether `head`, the first bytes of a file, are MCAP's magic bytes: enough to refuse most
/// files that are not MCAP without reading them.
///
/// # Errors
/// [`Error::NoMagic`].
pub fn check_magic(head: &[u8]) -> Result<(), Error> {
    if head.starts_with(mcap::MAGIC) { Ok(()) } else { Err(Error::NoMagic) }
}

/// Whether `partial` starts as an MCAP file does: its magic bytes, then a header record that
/// reads. [`recover`] refuses anything else, rather than write an empty log for a file that
/// never was one.
///
/// # Errors
/// What is wrong ([`Error::NoMagic`], [`Error::NotHeader`], [`Error::Unreadable`],
/// [`Error::NothingAfterMagic`]), or the reader's own error.
pub fn check_start(partial: &[u8]) -> Result<(), Error> {
    check_magic(partial)?;
    let options = mcap::read::Options::IgnoreEndMagic.into();
    let mut records = mcap::read::LinearReader::new_with_options(partial, options).map_err(Error::Mcap)?;
    match records.next() {
        Some(Ok(mcap::records::Record::Header(_))) => Ok(()),
        Some(Ok(_)) => Err(Error::NotHeader),
        Some(Err(e)) => Err(Error::Unreadable(e)),
        None => Err(Error::NothingAfterMagic),
    }
}

/// Copies every message that reads from `partial` — an MCAP file cut off anywhere, as a
/// killed run leaves it — into a whole MCAP file on `w`, up to the first record that does not
/// read.
///
/// # Errors
/// `partial` does not start as an MCAP file ([`check_start`]), or writing fails; nothing is
/// written to `w` for a file that does not start as MCAP.
pub fn recover<W: Write + Seek>(partial: &[u8], w: W) -> Result<(W, Recovered), Error> {
    check_start(partial)?;
    let stream = mcap::MessageStream::new_with_options(partial, mcap::read::Options::IgnoreEndMagic.into())
        .map_err(Error::Mcap)?;
    let mut writer = write_options().create(w).map_err(Error::Mcap)?;
    let mut found = Recovered { messages: 0, last_log_time_ns: None, cut_off: None };
    for message in stream {
        match message {
            Ok(m) => {
                writer.write(&m).map_err(Error::Mcap)?;
                found.messages += 1;
                found.last_log_time_ns = Some(m.log_time);
            }
            Err(e) => {
                found.cut_off = Some(crate::input::message(&e.to_string()));
                break;
            }
        }
    }
    writer.finish().map_err(Error::Mcap)?;
    Ok((writer.into_inner(), found))
}

/// Why a log could not be written, or a cut-off one recovered.
#[derive(Debug)]
pub enum Error {
    /// The MCAP writer or reader failed (the writer's own I/O among it).
    Mcap(mcap::McapError),
    /// A message did not serialise.
    Json(serde_json::Error),
    /// A file to recover does not start with MCAP's magic bytes.
    NoMagic,
    /// A file to recover has nothing after its magic bytes.
    NothingAfterMagic,
    /// A file to recover starts with a record other than a header.
    NotHeader,
    /// A file to recover has a first record that does not read.
    Unreadable(mcap::McapError),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Mcap(e) => write!(f, "MCAP: {e}"),
            Self::Json(e) => write!(f, "{e}"),
            Self::NoMagic => f.write_str("not an MCAP file: it does not start with MCAP's magic bytes"),
            Self::NothingAfterMagic => f.write_str("not an MCAP file: nothing follows its magic bytes"),
            Self::NotHeader => f.write_str("not an MCAP file: its first record is not a header"),
            // The reader's message may quote the file: cut short and escaped.
            Self::Unreadable(e) => write!(
                f,
                "not an MCAP file: its first record does not read ({})",
                crate::input::message(&e.to_string())
            ),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Mcap(e) | Self::Unreadable(e) => Some(e),
            Self::Json(e) => Some(e),
            Self::NoMagic | Self::NothingAfterMagic | Self::NotHeader => None,
        }
    }
}

fn dm(v: f32) -> f64 {
    (f64::from(v) * 10.0).round() / 10.0
}

// ---------------------------------------------------------------------------------------------
// Messages. Field names and nesting follow the schemas exactly; empty arrays are written, as
// the Foxglove schemas require every field.
// ---------------------------------------------------------------------------------------------

#[derive(Serialize)]
struct StateMsg {
    t_s: f64,
    uav: usize,
    x_m: f64,
    y_m: f64,
    speed_m_s: f64,
    heading_rad: f64,
}

#[derive(Serialize)]
struct ControlMsg {
    t_s: f64,
    uav: usize,
    accel_m_s2: f64,
    bank_rad: f64,
    within_limits: bool,
}

#[derive(Serialize)]
struct PlanMsg {
    iterations: u32,
    cost_evaluations: u32,
    gradient_evaluations: u32,
    cost: Option<f64>,
    converged: bool,
}

#[derive(Serialize)]
struct LinkMsg {
    accepted: u32,
    corrupt: u32,
    bad_mac: u32,
    stale: u32,
    replayed: u32,
    unknown_sender: u32,
}

#[derive(Serialize)]
struct ReportMsg {
    t_s: f64,
    uav: usize,
    mode: &'static str,
    seen_points: usize,
    map_points: u32,
    targets: u32,
    reduced: bool,
    map_degraded: bool,
    advanced: bool,
    rings_merged: u32,
    merges_refused: u32,
    lines_not_broadcast: u8,
    retraining: Option<&'static str>,
    obstacles: u8,
    plan: Option<PlanMsg>,
    link: LinkMsg,
}

#[derive(Serialize)]
struct MetricsMsg {
    t_s: f64,
    freshness: f64,
    fire_in_view: bool,
    no_fire_in_view_s: f64,
    min_separation_m: Option<f64>,
    uavs_flying: usize,
}

#[derive(Clone, Copy, Serialize)]
struct Colour {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}

impl Colour {
    fn rgb((r, g, b): (u8, u8, u8), a: f64) -> Self {
        let c = |v: u8| (f64::from(v) / 255.0 * 1000.0).round() / 1000.0;
        Self { r: c(r), g: c(g), b: c(b), a }
    }
}

const FIRE: Colour = Colour { r: 0.9, g: 0.1, b: 0.0, a: 1.0 };
const OBSTACLE: Colour = Colour { r: 0.1, g: 0.1, b: 0.1, a: 1.0 };

#[derive(Clone, Copy, Serialize)]
struct P3 {
    x: f64,
    y: f64,
    /// Height, whole metres (written as an integer: cheaper, and a JSON number all the same).
    z: i32,
}

impl P3 {
    fn of(p: Vec2, z: i32) -> Self {
        Self { x: dm(p.x), y: dm(p.y), z }
    }
}

#[derive(Serialize)]
struct Quaternion {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

#[derive(Serialize)]
struct Pose {
    position: P3,
    orientation: Quaternion,
}

impl Pose {
    fn identity() -> Self {
        Self {
            position: P3 { x: 0.0, y: 0.0, z: 0 },
            orientation: Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 },
        }
    }
}

#[derive(Serialize)]
struct Line {
    /// 0 line strip, 1 line loop.
    #[serde(rename = "type")]
    kind: u8,
    pose: Pose,
    thickness: f64,
    scale_invariant: bool,
    points: Vec<P3>,
    color: Colour,
    colors: [Colour; 0],
    indices: [u32; 0],
}

impl Line {
    fn new(kind: u8, points: impl Iterator<Item = Vec2>, thickness: f64, color: Colour) -> Self {
        Self {
            kind,
            pose: Pose::identity(),
            thickness,
            scale_invariant: true,
            points: points.map(|p| P3::of(p, 0)).collect(),
            color,
            colors: [],
            indices: [],
        }
    }

    fn closed(points: impl Iterator<Item = Vec2>, thickness: f64, color: Colour) -> Self {
        Self::new(1, points, thickness, color)
    }

    fn strip(points: impl Iterator<Item = Vec2>, thickness: f64, color: Colour) -> Self {
        Self::new(0, points, thickness, color)
    }
}

#[derive(Serialize)]
struct Arrow {
    pose: Pose,
    shaft_length: f64,
    shaft_diameter: f64,
    head_length: f64,
    head_diameter: f64,
    color: Colour,
}

#[derive(Serialize)]
struct Text {
    pose: Pose,
    billboard: bool,
    font_size: f64,
    scale_invariant: bool,
    color: Colour,
    text: String,
}

impl Text {
    fn new(at: Vec2, text: &str, color: Colour) -> Self {
        Self {
            pose: Pose { position: P3::of(at, 250), ..Pose::identity() },
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color,
            text: text.to_owned(),
        }
    }
}

#[derive(Serialize)]
struct KeyValue {
    key: String,
    value: String,
}

#[derive(Serialize)]
struct Entity {
    timestamp: Time,
    frame_id: &'static str,
    id: String,
    lifetime: Time,
    frame_locked: bool,
    metadata: Vec<KeyValue>,
    arrows: Vec<Arrow>,
    cubes: [u8; 0],
    spheres: [u8; 0],
    cylinders: [u8; 0],
    lines: Vec<Line>,
    triangles: [u8; 0],
    texts: Vec<Text>,
    models: [u8; 0],
}

impl Entity {
    fn new(timestamp: Time, id: &str, lines: Vec<Line>) -> Self {
        Self {
            timestamp,
            frame_id: FRAME,
            id: id.to_owned(),
            lifetime: Time::ZERO,
            frame_locked: false,
            metadata: Vec::new(),
            arrows: Vec::new(),
            cubes: [],
            spheres: [],
            cylinders: [],
            lines,
            triangles: [],
            texts: Vec::new(),
            models: [],
        }
    }
}

#[derive(Serialize)]
struct SceneUpdate {
    deletions: Vec<u8>,
    entities: Vec<Entity>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recover_refuses_what_does_not_start_as_mcap() {
        let mut log = Vec::new();
        let mut w = write_options().create(std::io::Cursor::new(&mut log)).unwrap();
        w.finish().unwrap();
        drop(w);
        assert!(check_start(&log).is_ok());
        let cases: [(&[u8], &str); 4] = [
            (b"t_s,ring,x_m,y_m\n", "does not start with MCAP's magic bytes"),
            (b"", "does not start with MCAP's magic bytes"),
            (mcap::MAGIC, "nothing follows its magic bytes"),
            (
                &[mcap::MAGIC, &[0x01, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x7f]].concat(),
                "its first record does not read",
            ),
        ];
        for (bytes, why) in cases {
            let e = recover(bytes, std::io::Cursor::new(Vec::new())).expect_err(why);
            assert!(e.to_string().contains(why), "{e}");
        }
        // A cut-off log still recovers.
        let cut = log.get(..log.len() - 20).unwrap();
        let (_, found) = recover(cut, std::io::Cursor::new(Vec::new())).unwrap();
        assert_eq!(found.messages, 0);
    }

    #[test]
    fn times_split_into_seconds_and_nanoseconds() {
        let t = Time::at(300.25);
        assert_eq!((t.sec, t.nsec), (300, 250_000_000));
        assert_eq!(nanos(-1.0), 0);
    }

    #[test]
    fn an_entity_has_every_field_the_schema_requires() {
        let schema: serde_json::Value = serde_json::from_str(SCENE_UPDATE_SCHEMA).unwrap();
        let entity_schema = &schema["properties"]["entities"]["items"];
        let e = Entity::new(Time::at(1.0), "x", vec![Line::closed([Vec2::ZERO].into_iter(), 1.0, FIRE)]);
        let json = serde_json::to_value(&e).unwrap();
        for key in entity_schema["required"].as_array().unwrap() {
            assert!(json.get(key.as_str().unwrap()).is_some(), "entity lacks {key}");
        }
        let line_schema = &entity_schema["properties"]["lines"]["items"];
        for key in line_schema["required"].as_array().unwrap() {
            assert!(json["lines"][0].get(key.as_str().unwrap()).is_some(), "line lacks {key}");
        }
        for (name, doc) in FIRETRACK_SCHEMAS {
            let v: serde_json::Value = serde_json::from_str(doc).unwrap();
            assert_eq!(v["title"], name);
        }
    }
}
