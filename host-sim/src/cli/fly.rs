//! `firetrack fly`: one UAV's flight computer as a live process next to its autopilot
//! ([`firetrack_sim::fly`]).

use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::Args;

use firetrack_core::autopilot::{self, Kind};
use firetrack_core::frame::Ned;
use firetrack_core::link::{KEY_LEN, Key};
use firetrack_core::tracker::Member;
use firetrack_sim::fly::endpoint::{Endpoint, Link};
use firetrack_sim::fly::team::Team;
use firetrack_sim::fly::telemetry::PositionSource;
use firetrack_sim::fly::{self, Companion, Failsafe, Links, Mission};
use firetrack_sim::output::mcap::McapLog;
use firetrack_sim::scenario;
use firetrack_sim::sim::rng::{SplitMix64, Stream};

use super::fire::SourceArgs;
use super::simulate::{Picked, pick};

const EXAMPLES: &str = "\
Examples (PX4 SITL sends MAVLink to the companion's UDP 14540):
  firetrack fly --config mission.toml --uav 1 --key-file mission.key \\
      --autopilot udpin:0.0.0.0:14540 --camera udpin:0.0.0.0:5600 \\
      --datalink-bind 0.0.0.0:4560 --datalink-peer 239.1.2.3:4560 --log uav1.mcap
  firetrack fly --config mission.toml --uav 2 --key-file mission.key --autopilot-kind ardupilot \\
      --autopilot serial:/dev/ttyAMA0:921600 --camera udpin:127.0.0.1:5600 \\
      --datalink-bind 0.0.0.0:4560 --datalink-peer 10.0.0.11:4560";

/// Options of `fly`.
#[derive(Args, Debug)]
#[command(after_help = EXAMPLES)]
pub struct FlyArgs {
    /// The mission: a built-in scenario, or the fire of a raster or fronts file (for the map's
    /// frame), as `simulate` takes them.
    #[command(flatten)]
    source: SourceArgs,
    /// Scenario file (TOML): flight configuration, team, geofences, seed.
    #[arg(long, value_name = "FILE.toml")]
    config: Option<PathBuf>,
    /// Team size [default: the scenario's].
    #[arg(long, value_name = "N")]
    uavs: Option<usize>,
    /// The mission's seed (the trackers' initialisation) [default: the scenario's].
    #[arg(long, value_name = "S")]
    seed: Option<u64>,
    /// This UAV's number in the team, 1-based (its datalink id and MAVLink system id).
    #[arg(long, value_name = "K")]
    uav: usize,
    /// The mission key: 64 hex digits (or 32 raw bytes) in a file only you can read. Never on
    /// the command line, where every user of the machine sees it.
    #[arg(long, value_name = "FILE")]
    key_file: PathBuf,
    /// The autopilot link: udpin:HOST:PORT, udpout:HOST:PORT or serial:PATH:BAUD.
    #[arg(long, value_name = "ENDPOINT")]
    autopilot: Endpoint,
    /// The autopilot: px4 (offboard) or ardupilot (ArduPlane GUIDED).
    #[arg(long, value_name = "AUTOPILOT", default_value = "px4", value_parser = firetrack_sim::output::tlog::parse_kind)]
    autopilot_kind: Kind,
    /// The autopilot's MAVLink system id [default: --uav].
    #[arg(long, value_name = "ID")]
    system_id: Option<u8>,
    /// Where the map's origin lies in the autopilot's local NED frame (its EKF origin), m:
    /// NORTH,EAST.
    #[arg(long, value_name = "NORTH,EAST", value_parser = parse_pair, default_value = "0,0")]
    map_origin_ned: (f32, f32),
    /// Read the position from GLOBAL_POSITION_INT, the map's origin (the scenario's
    /// south-west corner, (0, 0) m) being at LAT,LON degrees, instead of from
    /// LOCAL_POSITION_NED and --map-origin-ned.
    #[arg(long, value_name = "LAT,LON", value_parser = super::fire::parse_geo_origin, conflicts_with = "map_origin_ned")]
    origin: Option<firetrack_sim::fire::geojson::GeoOrigin>,
    /// The camera's detections (JSON lines): udpin:HOST:PORT.
    #[arg(long, value_name = "ENDPOINT")]
    camera: Endpoint,
    /// The datalink socket's address.
    #[arg(long, value_name = "HOST:PORT")]
    datalink_bind: SocketAddr,
    /// A teammate's datalink address, or a multicast group (repeat for each teammate).
    #[arg(long, value_name = "HOST:PORT")]
    datalink_peer: Vec<SocketAddr>,
    /// Mission time at the first telemetry sample, s since ignition [default: the scenario's
    /// start].
    #[arg(long, value_name = "SECONDS", value_parser = parse_time)]
    mission_time_s: Option<f64>,
    /// Write an MCAP log of the flight (the channels of `simulate`'s for this UAV).
    #[arg(long, value_name = "FILE.mcap")]
    log: Option<PathBuf>,
    /// Lockstep with a simulator (`sil`): a tick's setpoints go at once, and the simulator's
    /// pauses are not a loss of telemetry.
    #[arg(long)]
    lockstep: bool,
}

fn parse_time(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && (0.0..=f64::from(firetrack_core::time::MAX_MISSION_S)).contains(&v) => {
            Ok(v)
        }
        _ => Err(format!(
            "expected a mission time from 0 to {} s, found `{}`",
            firetrack_core::time::MAX_MISSION_S,
            text.trim()
        )),
    }
}

fn parse_pair(text: &str) -> Result<(f32, f32), String> {
    let (a, b) =
        text.split_once(',').ok_or_else(|| format!("expected NORTH,EAST in metres, found `{text}`"))?;
    let num = |t: &str| {
        t.trim()
            .parse::<f32>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`{}` is not a number of metres", t.trim()))
    };
    Ok((num(a)?, num(b)?))
}

/// Reads the mission key: 64 hex digits (surrounding white space allowed) or 32 raw bytes.
fn read_key(path: &Path) -> Result<Key, String> {
    let named = |e: &dyn std::fmt::Display| format!("--key-file {}: {e}", path.display());
    let bytes = std::fs::read(path).map_err(|e| named(&e))?;
    #[cfg(unix)]
    if let Ok(meta) = std::fs::metadata(path) {
        use std::os::unix::fs::PermissionsExt as _;
        if meta.permissions().mode() & 0o077 != 0 {
            eprintln!(
                "firetrack fly: warning: --key-file {} can be read by other users (chmod 600 it)",
                path.display()
            );
        }
    }
    let mut key = [0u8; KEY_LEN];
    if bytes.len() == KEY_LEN {
        key.copy_from_slice(&bytes);
        return Ok(Key::new(&key));
    }
    let text =
        std::str::from_utf8(&bytes).map_err(|_| named(&"neither 32 raw bytes nor 64 hex digits"))?.trim();
    if text.len() != 2 * KEY_LEN || !text.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(named(&format!(
            "expected 64 hex digits (or 32 raw bytes), found {} characters",
            text.len()
        )));
    }
    for (k, slot) in key.iter_mut().enumerate() {
        *slot = u8::from_str_radix(&text[2 * k..2 * k + 2], 16).map_err(|e| named(&e))?;
    }
    Ok(Key::new(&key))
}

/// Runs `fly` until SIGINT or SIGTERM.
pub fn run(args: FlyArgs) -> Result<(), String> {
    if matches!(args.camera, Endpoint::Serial(..)) {
        return Err(format!(
            "--camera {}: the camera's detections come over UDP (udpin:HOST:PORT)",
            args.camera
        ));
    }
    let key = read_key(&args.key_file)?;
    let picked = Picked {
        source: &args.source,
        config: args.config.as_deref(),
        uavs: args.uavs,
        end_s: None,
        seed: args.seed,
        policy: None,
    };
    let (file, over) = pick(&picked, None)?;
    let setup = scenario::resolve(&file, args.config.as_deref(), &over).map_err(|e| e.to_string())?.setup;
    let team = setup.uavs.len();
    if args.uav == 0 || args.uav > team {
        return Err(format!("--uav {}: the team has UAVs 1 to {team}", args.uav));
    }
    let k = args.uav - 1;
    let system_id = match args.system_id {
        Some(id) => id,
        None => u8::try_from(args.uav).map_err(|_| format!("--uav {}: give --system-id", args.uav))?,
    };
    let altitude_m = firetrack_sim::output::tlog::flight_altitude_m(&setup.flight);
    let mut ap = autopilot::Config::new(args.autopilot_kind, system_id, altitude_m);
    ap.limits = fly::autopilot_limits(&setup.flight.uav.limits);
    ap.map_origin_ned = Ned { north_m: args.map_origin_ned.0, east_m: args.map_origin_ned.1, down_m: 0.0 };
    let mission = Mission {
        flight: setup.flight.clone(),
        member: Member { id: k as u8, team_size: team as u8 },
        seed: SplitMix64::stream(setup.seed, Stream::Tracker(k)).next_u64(),
        key,
        geofences: setup.geofences.iter().map(|g| g.polygon()).collect(),
        autopilot: ap,
        position: args.origin.map_or(PositionSource::Local, PositionSource::Global),
        mission_time_s: args.mission_time_s.unwrap_or(setup.start_s),
        lockstep: args.lockstep,
        failsafe: if args.lockstep { Failsafe::LOCKSTEP } else { Failsafe::FLIGHT },
    };
    let mut companion = Companion::new(mission).map_err(|e| e.to_string())?;
    let open = |e: &Endpoint, flag: &str, wait: bool| {
        Link::open(e, wait).map_err(|err| format!("--{flag} {e}: cannot open: {err}"))
    };
    let mut links = Links {
        autopilot: open(&args.autopilot, "autopilot", true)?,
        camera: open(&args.camera, "camera", false)?,
        team: Team::bind(args.datalink_bind, args.datalink_peer.clone())
            .map_err(|e| format!("--datalink-bind {}: {e}", args.datalink_bind))?,
    };
    let mut log = match &args.log {
        Some(p) => {
            let f = File::create(p).map_err(|e| format!("--log {}: {e}", p.display()))?;
            let mut log = McapLog::create(BufWriter::with_capacity(1 << 20, f), team)
                .map_err(|e| format!("--log {}: {e}", p.display()))?;
            log.write_frame(&setup.frame).map_err(|e| format!("--log {}: {e}", p.display()))?;
            Some(log)
        }
        None => None,
    };
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst))
        .map_err(|e| format!("cannot catch SIGINT: {e}"))?;
    let addr = |l: &Link| l.local_addr().map_or_else(|| "-".to_owned(), |a| a.to_string());
    let l = &ap.limits;
    eprintln!(
        "firetrack fly: uav{} of {team} ({}, system {system_id}); set the autopilot's envelope to airspeed {} … {} m/s, roll {:.1}°",
        args.uav,
        firetrack_sim::sil::kind_name(ap.kind),
        l.airspeed_min_m_s,
        l.airspeed_max_m_s,
        l.roll_max_rad.to_degrees()
    );
    println!(
        "ready autopilot={} camera={} datalink={}",
        addr(&links.autopilot),
        addr(&links.camera),
        links.team.local_addr().map_or_else(|_| "-".to_owned(), |a| a.to_string())
    );
    std::io::stdout().flush().map_err(|e| e.to_string())?;
    let result = fly::run(
        &mut companion,
        &mut links,
        log.as_mut().map(|l| l as &mut dyn firetrack_sim::sim::Observer),
        &|| stop.load(Ordering::SeqCst),
        &mut |note| eprintln!("firetrack fly: uav{}: {note}", args.uav),
    );
    if let Some(log) = log {
        let mut w = log.finish().map_err(|e| format!("--log: {e}"))?;
        w.flush().map_err(|e| format!("--log: {e}"))?;
    }
    let counts = companion.counts();
    println!("{}", serde_json::to_string(&counts).map_err(|e| e.to_string())?);
    eprintln!(
        "firetrack fly: uav{}: {} ticks, {} frames to the autopilot, {} datalink messages accepted ({} refused); stopped",
        args.uav, counts.ticks, counts.frames_sent, counts.link_accepted, counts.link_refused
    );
    result.map_err(|e| e.to_string())
}
