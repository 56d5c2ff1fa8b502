//! `firetrack sil`: software in the loop over real sockets. Each UAV's flight computer is a
//! `firetrack fly` process; the simulator plays everything around it:
//!
//! ```text
//!            ┌────────── sil (one process) ───────────┐         ┌─ fly uav1 ─┐
//!            │ world: truth, cameras, faults, metrics │ MAVLink │  tracker   │
//!            │ autopilot uav1 ◄──────────────────────────UDP──►│            │
//!            │ camera uav1 ─────── detections, UDP ──────────►│            │
//!            │ radio ◄─────────── datalink, UDP ──────────────│            │
//!            │   (the scenario's drops, delays, corruption)   └────────────┘
//!            │   └──────────── datalink, UDP ──────────────► fly uav2 …
//!            └────────────────────────────────────────────────┘
//! ```
//!
//! The processes talk to each other only over the datalink, through the simulated radio: it
//! applies the scenario's datalink faults to the bytes they broadcast, as `simulate`'s does.
//! Lockstep: per tick and UAV, the camera frame and the teammates' messages go first, then the
//! autopilot's telemetry ([`autopilot`]), whose position sample makes the process tick; its
//! answer is one datagram of setpoint frames, after its broadcast. Loopback UDP delivers a
//! datagram during its send, so each process sees exactly what it was sent, in order.
//!
//! The scores and the log read a flight computer's belief, which lives in the process: the
//! world steps a mirror of each on the input as the process decoded it (the same bytes
//! through the same decoders), and checks every tick that the process's setpoint frames and
//! broadcast equal the mirror's byte for byte ([`UavReport::divergent_setpoint_ticks`]). The
//! aircraft flies what the process's frames command, through the simulated autopilot.

pub mod autopilot;

use std::collections::HashMap;
use std::io::{BufRead, BufReader};
use std::net::{SocketAddr, UdpSocket};
use std::os::unix::process::CommandExt as _;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};

use firetrack_core::autopilot::{self as ap, Kind, Stream};
use firetrack_core::link::WIRE_LEN;
use firetrack_core::tracker::{TickInput, TickOutput};
use firetrack_core::uav::{Limits, State};
use serde::Serialize;

use crate::fly::detections::Frame;
use crate::fly::telemetry::{Deframer, PositionSource, Telemetry, decode_into};
use crate::fly::{self, Outbox, mission_time_s};
use crate::sim::Setup;
use crate::sim::remote::{Answer, Remote, RemoteError, Wired};

use autopilot::{Autopilot, AutopilotCounts};

/// How long a process may take to answer a tick before the run stops.
pub const ANSWER_TIMEOUT: Duration = Duration::from_secs(20);
/// How long the processes may take to start (each resolves the scenario: a built-in fire is
/// generated).
pub const START_TIMEOUT: Duration = Duration::from_secs(300);
/// Mission time at which each process's memory is sampled, to compare with its peak at the end.
pub const RSS_SAMPLE_S: f64 = 600.0;

/// How `sil` starts its processes.
#[derive(Clone, Debug)]
pub struct LoopConfig {
    /// The `firetrack` executable.
    pub exe: PathBuf,
    /// The flags naming the scenario (as `simulate` was given them), passed to each `fly`.
    pub scenario_flags: Vec<String>,
    /// The autopilot every UAV flies with.
    pub kind: Kind,
    /// Where each process writes its own MCAP log (`uavK.mcap`), if anywhere.
    pub log_dir: Option<PathBuf>,
}

/// One UAV's part of `summary.json`'s `in_the_loop`.
#[derive(Clone, Debug, Default, Serialize)]
pub struct UavReport {
    /// 1-based.
    pub uav: usize,
    /// It failed (a scenario fault): the simulator stopped talking to its process.
    pub failed: bool,
    /// Ticks exchanged with its process.
    pub ticks: u64,
    /// Ticks whose setpoint frames differed from the mirror's (0: the scores are the process's).
    pub divergent_setpoint_ticks: u64,
    /// Ticks whose broadcast differed from the mirror's.
    pub divergent_message_ticks: u64,
    /// What its simulated autopilot received.
    pub autopilot: AutopilotCounts,
    /// The autopilot's custom mode at the run's end (PX4 offboard is 393216, ArduPlane GUIDED
    /// 15).
    pub custom_mode: u32,
    /// Its mode once the process had stopped: the loiter it asks for on the way out (PX4 Hold
    /// 50593792, ArduPlane LOITER 12).
    pub custom_mode_after_stop: u32,
    /// The process's resident memory at [`RSS_SAMPLE_S`], KiB (Linux).
    pub rss_kib_at_600_s: Option<u64>,
    /// Its resident memory at the end, KiB (Linux).
    pub rss_kib_at_end: Option<u64>,
    /// Its peak resident memory, KiB (Linux).
    pub peak_rss_kib: Option<u64>,
    /// How it exited after the interrupt that ends the run.
    pub exit: String,
    /// What it counted itself (its last line of output).
    pub fly: Option<serde_json::Value>,
}

/// `summary.json`'s `in_the_loop`.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Report {
    /// `px4` or `ardupilot`.
    pub autopilot: &'static str,
    /// Per UAV.
    pub uavs: Vec<UavReport>,
}

struct Process {
    child: Child,
    lines: Receiver<String>,
    /// Our side of its autopilot link, and its side.
    autopilot: UdpSocket,
    fly_autopilot: SocketAddr,
    fly_camera: SocketAddr,
    fly_datalink: SocketAddr,
    emulator: Autopilot,
    mirror_telemetry: Telemetry,
    mirror_deframer: Deframer,
    mirror_stream: Stream,
    answer_deframer: Deframer,
    broadcast: Option<[u8; WIRE_LEN]>,
    report: UavReport,
}

/// The processes of one run.
pub struct Loop {
    uavs: Vec<Process>,
    radio: UdpSocket,
    camera: UdpSocket,
    by_datalink: HashMap<SocketAddr, usize>,
    kind: Kind,
    start_s: f64,
    dt_s: f32,
    altitude_m: f32,
    limits: Limits,
    /// Held for its removal when the loop drops.
    _key_file: KeyFile,
}

/// The mission key in a file only this user can read, removed with the loop.
struct KeyFile(PathBuf);

impl Drop for KeyFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

fn write_key(key: &[u8; firetrack_core::link::KEY_LEN]) -> std::io::Result<KeyFile> {
    use std::io::Write as _;
    let path = std::env::temp_dir().join(format!("firetrack-sil-{}.key", std::process::id()));
    let mut options = std::fs::OpenOptions::new();
    options.write(true).create(true).truncate(true);
    #[cfg(unix)]
    std::os::unix::fs::OpenOptionsExt::mode(&mut options, 0o600);
    let mut f = options.open(&path)?;
    let hex: String = key.iter().map(|b| format!("{b:02x}")).collect();
    writeln!(f, "{hex}")?;
    Ok(KeyFile(path))
}

/// The addresses a `fly` process prints once its links are open:
/// `ready autopilot=A camera=C datalink=D`.
fn parse_ready(line: &str) -> Option<(SocketAddr, SocketAddr, SocketAddr)> {
    let rest = line.strip_prefix("ready ")?;
    let get =
        |name: &str| rest.split_whitespace().find_map(|w| w.strip_prefix(name).and_then(|a| a.parse().ok()));
    Some((get("autopilot=")?, get("camera=")?, get("datalink=")?))
}

fn io(e: std::io::Error) -> RemoteError {
    Box::new(e)
}

fn fail(message: String) -> RemoteError {
    message.into()
}

/// A process's memory figures from `/proc` (Linux): resident and peak resident, KiB.
fn memory_kib(pid: u32) -> (Option<u64>, Option<u64>) {
    let Ok(status) = std::fs::read_to_string(format!("/proc/{pid}/status")) else { return (None, None) };
    let field = |name: &str| {
        status.lines().find_map(|l| {
            l.strip_prefix(name).and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        })
    };
    (field("VmRSS:"), field("VmHWM:"))
}

impl Loop {
    /// Starts one `fly` process per UAV of `setup` and waits until each has its links open.
    ///
    /// # Errors
    /// A socket or a process that cannot be started, or one that does not get ready.
    pub fn start(setup: &Setup, cfg: &LoopConfig) -> Result<Self, RemoteError> {
        let local: SocketAddr = ([127, 0, 0, 1], 0).into();
        let radio = UdpSocket::bind(local).map_err(io)?;
        radio.set_nonblocking(true).map_err(io)?;
        let camera = UdpSocket::bind(local).map_err(io)?;
        let key = crate::sim::datalink::mission_key_bytes(setup.mission_key_hex.as_ref(), setup.seed);
        let key_file = write_key(&key).map_err(io)?;
        let radio_addr = radio.local_addr().map_err(io)?;
        let altitude_m = crate::output::tlog::flight_altitude_m(&setup.flight);
        let limits = setup.flight.uav.limits;
        let mut uavs = Vec::with_capacity(setup.uavs.len());
        for k in 0..setup.uavs.len() {
            let autopilot = UdpSocket::bind(local).map_err(io)?;
            autopilot.set_read_timeout(Some(ANSWER_TIMEOUT)).map_err(io)?;
            let mut cmd = Command::new(&cfg.exe);
            cmd.arg("fly")
                .args(&cfg.scenario_flags)
                .args(["--uav", &(k + 1).to_string()])
                .arg("--key-file")
                .arg(&key_file.0)
                .args(["--autopilot", &format!("udpout:{}", autopilot.local_addr().map_err(io)?)])
                .args(["--autopilot-kind", kind_name(cfg.kind)])
                .args(["--camera", "udpin:127.0.0.1:0", "--datalink-bind", "127.0.0.1:0"])
                .args(["--datalink-peer", &radio_addr.to_string(), "--lockstep"])
                .stdin(Stdio::null())
                // Its own process group: a Ctrl-C at the terminal stops `sil`, which then
                // stops the processes itself after finishing its outputs.
                .process_group(0)
                .stdout(Stdio::piped())
                .stderr(Stdio::inherit());
            if let Some(dir) = &cfg.log_dir {
                cmd.arg("--log").arg(dir.join(format!("uav{}.mcap", k + 1)));
            }
            let mut child =
                cmd.spawn().map_err(|e| fail(format!("cannot start {}: {e}", cfg.exe.display())))?;
            let (tx, lines) = mpsc::channel();
            if let Some(out) = child.stdout.take() {
                std::thread::spawn(move || {
                    for line in BufReader::new(out).lines().map_while(Result::ok) {
                        if tx.send(line).is_err() {
                            break;
                        }
                    }
                });
            }
            let mut acfg = ap::Config::new(cfg.kind, (k + 1) as u8, altitude_m);
            acfg.limits = fly::autopilot_limits(&limits);
            uavs.push(Process {
                child,
                lines,
                autopilot,
                fly_autopilot: local,
                fly_camera: local,
                fly_datalink: local,
                emulator: Autopilot::new(cfg.kind, (k + 1) as u8),
                mirror_telemetry: Telemetry::new((k + 1) as u8, PositionSource::Local),
                mirror_deframer: Deframer::default(),
                mirror_stream: Stream::new(acfg),
                answer_deframer: Deframer::default(),
                broadcast: None,
                report: UavReport { uav: k + 1, ..UavReport::default() },
            });
        }
        let deadline = Instant::now() + START_TIMEOUT;
        let mut by_datalink = HashMap::new();
        for (k, p) in uavs.iter_mut().enumerate() {
            loop {
                let left = deadline.saturating_duration_since(Instant::now());
                let line = p.lines.recv_timeout(left).map_err(|_| {
                    let status =
                        p.child.try_wait().ok().flatten().map_or_else(String::new, |s| format!(" ({s})"));
                    fail(format!("uav{}'s flight computer did not start{status}", k + 1))
                })?;
                if let Some((a, c, d)) = parse_ready(&line) {
                    (p.fly_autopilot, p.fly_camera, p.fly_datalink) = (a, c, d);
                    by_datalink.insert(d, k);
                    break;
                }
            }
        }
        Ok(Self {
            uavs,
            radio,
            camera,
            by_datalink,
            kind: cfg.kind,
            start_s: setup.start_s,
            dt_s: setup.flight.uav.dt_s,
            altitude_m,
            limits,
            _key_file: key_file,
        })
    }

    /// Interrupts every process, waits for it, and reports.
    pub fn finish(mut self) -> Report {
        for p in &mut self.uavs {
            p.report.custom_mode = p.emulator.custom_mode();
            let (rss, peak) = memory_kib(p.child.id());
            p.report.rss_kib_at_end = rss;
            p.report.peak_rss_kib = peak;
            interrupt(&mut p.child);
        }
        let mut uavs = Vec::with_capacity(self.uavs.len());
        for mut p in self.uavs.drain(..) {
            let deadline = Instant::now() + Duration::from_secs(10);
            let status = loop {
                match p.child.try_wait() {
                    Ok(Some(s)) => break s.to_string(),
                    Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(20)),
                    _ => {
                        let _ = p.child.kill();
                        let _ = p.child.wait();
                        break "killed: it did not exit within 10 s of the interrupt".to_owned();
                    }
                }
            };
            p.report.exit = status;
            // What it sent on the way out (its loiter request): every frame is decoded.
            let mut buf = vec![0u8; 65_536];
            let _ = p.autopilot.set_nonblocking(true);
            while let Ok((n, _)) = p.autopilot.recv_from(&mut buf) {
                let emulator = &mut p.emulator;
                p.answer_deframer.push(&buf[..n], &mut |_, m| match m {
                    Some((_, msg)) => emulator.take(&msg),
                    None => emulator.undecodable(),
                });
            }
            p.report.fly = p.lines.try_iter().filter_map(|l| serde_json::from_str(&l).ok()).last();
            p.report.autopilot = p.emulator.counts();
            p.report.custom_mode_after_stop = p.emulator.custom_mode();
            uavs.push(p.report);
        }
        Report { autopilot: kind_name(self.kind), uavs }
    }

    fn radio_drain(&mut self) {
        let mut buf = [0u8; WIRE_LEN + 1];
        while let Ok((n, from)) = self.radio.recv_from(&mut buf) {
            if let (true, Some(&k)) = (n == WIRE_LEN, self.by_datalink.get(&from))
                && let Some(p) = self.uavs.get_mut(k)
            {
                let mut m = [0u8; WIRE_LEN];
                m.copy_from_slice(&buf[..WIRE_LEN]);
                p.broadcast = Some(m);
            }
        }
    }
}

impl Drop for Loop {
    fn drop(&mut self) {
        for p in &mut self.uavs {
            let _ = p.child.kill();
            let _ = p.child.wait();
        }
    }
}

/// SIGINT, which `fly` answers by finishing its log and printing its counts.
fn interrupt(child: &mut Child) {
    #[cfg(unix)]
    {
        use nix::sys::signal::{Signal, kill};
        use nix::unistd::Pid;
        if let Ok(pid) = i32::try_from(child.id()) {
            let _ = kill(Pid::from_raw(pid), Signal::SIGINT);
            return;
        }
    }
    let _ = child.kill();
}

/// The autopilot's name on the command line.
pub fn kind_name(kind: Kind) -> &'static str {
    match kind {
        Kind::Px4 => "px4",
        Kind::ArduPlane => "ardupilot",
    }
}

impl Remote for Loop {
    fn send(&mut self, k: usize, index: u64, t_s: f64, input: &TickInput<'_>) -> Result<Wired, RemoteError> {
        let (start_s, altitude_m) = (self.start_s, self.altitude_m);
        let p = self.uavs.get_mut(k).ok_or_else(|| fail(format!("no process for uav{}", k + 1)))?;
        let ms = tick_ms(t_s, start_s);
        let camera = match input.camera {
            Some(c) => {
                let known = if index == 0 { input.initial_front } else { None };
                let d = Frame::detection(ms, c.seen, c.obstacles, c.ground, known);
                let text = serde_json::to_vec(&d).map_err(|e| fail(e.to_string()))?;
                self.camera.send_to(&text, p.fly_camera).map_err(io)?;
                Some(Frame::parse(&text).map_err(|e| fail(format!("the camera frame sil wrote: {e}")))?)
            }
            None => None,
        };
        for m in input.messages {
            self.radio.send_to(m, p.fly_datalink).map_err(io)?;
        }
        let telemetry = p.emulator.telemetry(ms, &input.state, altitude_m);
        p.autopilot.send_to(&telemetry, p.fly_autopilot).map_err(io)?;
        decode_into(&mut p.mirror_deframer, &telemetry, &mut p.mirror_telemetry, &mut |_, _| {});
        let state = p
            .mirror_telemetry
            .state(p.mirror_stream.config().map_origin_ned)
            .ok_or_else(|| fail("the telemetry sil wrote does not give a state".into()))?;
        if t_s >= RSS_SAMPLE_S && p.report.rss_kib_at_600_s.is_none() {
            p.report.rss_kib_at_600_s = memory_kib(p.child.id()).0;
        }
        Ok(Wired { now_s: mission_time_s(start_s, 0, ms), state, camera })
    }

    fn receive(
        &mut self,
        k: usize,
        t_s: f64,
        flown: &State,
        wired: &Wired,
        mirror: &TickOutput,
    ) -> Result<Answer, RemoteError> {
        let (dt_s, limits) = (self.dt_s, self.limits);
        let p = self.uavs.get_mut(k).ok_or_else(|| fail(format!("no process for uav{}", k + 1)))?;
        let mut buf = vec![0u8; 65_536];
        let n = loop {
            match p.autopilot.recv_from(&mut buf) {
                Ok((n, from)) if from == p.fly_autopilot => break n,
                Ok(_) => {}
                Err(e)
                    if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) =>
                {
                    let status =
                        p.child.try_wait().ok().flatten().map_or_else(String::new, |s| format!(" ({s})"));
                    return Err(fail(format!(
                        "its flight computer sent no setpoints within {} s{status}",
                        ANSWER_TIMEOUT.as_secs()
                    )));
                }
                Err(e) => return Err(io(e)),
            }
        };
        let got = &buf[..n];
        let emulator = &mut p.emulator;
        p.answer_deframer.push(got, &mut |_, m| match m {
            Some((_, msg)) => emulator.take(&msg),
            None => emulator.undecodable(),
        });
        // What the process's lockstep datagram must be: the mirror's stream, as fly sends it.
        let mut expected = Outbox::default();
        let _ = p.mirror_stream.tick(wired.now_s, dt_s, &wired.state, mirror.control, &mut expected);
        p.report.ticks += 1;
        p.report.divergent_setpoint_ticks += u64::from(expected.datagram() != got);
        let control = p.emulator.control(flown, dt_s, &limits);
        self.radio_drain();
        let p = self.uavs.get_mut(k).ok_or_else(|| fail(format!("no process for uav{}", k + 1)))?;
        let message = p
            .broadcast
            .take()
            .ok_or_else(|| fail(format!("its flight computer broadcast nothing at t = {t_s} s")))?;
        p.report.divergent_message_ticks += u64::from(message != mirror.message);
        Ok(Answer { control, message })
    }

    fn fail(&mut self, k: usize) {
        if let Some(p) = self.uavs.get_mut(k) {
            p.report.failed = true;
        }
    }
}

/// The autopilot's clock at tick time `t_s`: booted at the run's start.
fn tick_ms(t_s: f64, start_s: f64) -> u32 {
    ((t_s - start_s) * 1000.0).round().clamp(0.0, f64::from(u32::MAX)) as u32
}
