//! `firetrack simulate`: fly a team of UAVs over a fire, each with its own flight computer;
//! write the summary, the MCAP log and the plots.

use std::fs::File;
use std::io::{BufWriter, Read as _, Write as _};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::Instant;

use clap::Args;

use firetrack_sim::output::mcap::{self as mcap_log, McapLog};
use firetrack_sim::output::summary::{self, Summary, Timings};
use firetrack_sim::plot::sim::{Controls, Track};
use firetrack_sim::plot::{self, Format, format_time_s};
use firetrack_sim::scenario::{self, Overrides, ScenarioFile};
use firetrack_sim::sil::{Loop, LoopConfig};
use firetrack_sim::sim::policy::{MAX_UAVS, Policy};
use firetrack_sim::sim::remote::Remote;
use firetrack_sim::sim::truth::{Source, Truth};
use firetrack_sim::sim::{self, Both, Observer, ObserverError, Outcome, Setup, Tick};

use super::fire::{SourceArgs, in_place};
use super::interfaces::{InterfaceArgs, Interfaces};
use super::output::{Staged, commit_all};

/// Boundaries of the trajectory plots' time windows, s (the dissertation's Figures 25, 28 and
/// 39–42); the run's start and end close the first and last window.
pub const WINDOW_BOUNDS_S: [f64; 3] = [2400.0, 6000.0, 10_800.0];

/// What `firetrack simulate` flies with no fire given and no scenario file.
const DEFAULT_SCENARIO: &str = "three-zones";

const EXAMPLES: &str = "\
Examples:
  firetrack simulate --scenario three-zones --out run/
  firetrack simulate --scenario three-zones --uavs 3 --policy greedy --seed 7 --out greedy/
  firetrack simulate --fire three-zones.asc --end-s 6000 --quiet --out asc-run/
  firetrack scenario show three-zones > mission.toml      # edit, then:
  firetrack simulate --config mission.toml --out mission/";

/// `--scenario`'s help in `simulate`.
const SCENARIO_HELP: &str = "Built-in scenario whose fire to generate (see `firetrack fire scenarios`); \
    without --config it flies as `firetrack scenario show NAME` prints it (the experiment's team, \
    obstacles and flight configuration) [default, with no --fire, --fronts or --config: three-zones]";

/// How `sil` runs the flight computers (its flags beyond `simulate`'s; `--autopilot` names
/// the autopilot the simulator plays).
#[derive(Args, Debug, Clone)]
pub struct InLoop {
    /// Each `fly` process writes its own MCAP log, `uavK.mcap` in --out.
    #[arg(long)]
    pub fly_logs: bool,
    /// The program to start as `fly` (it gets `fly` and its flags): another build of
    /// firetrack, say one cross-compiled for the companion run under an emulator's wrapper
    /// script [default: this executable].
    #[arg(long, value_name = "PROGRAM")]
    pub fly_exe: Option<PathBuf>,
}

/// Options of `simulate`.
#[derive(Args, Debug)]
#[command(after_help = EXAMPLES)]
#[command(mut_args(in_place("scenario", |a| a.help(SCENARIO_HELP))))]
pub struct SimulateArgs {
    /// The fire: a built-in scenario, a raster or fronts, at most one.
    #[command(flatten)]
    source: SourceArgs,
    /// Scenario file (TOML, as `firetrack scenario show` prints): fire, UAVs, datalink,
    /// obstacles, flight configuration. The flags here override it.
    #[arg(long, value_name = "FILE.toml")]
    config: Option<PathBuf>,
    /// Faults file: a TOML file holding only a `[faults]` table (camera dropout, GNSS noise,
    /// obstacles ahead, datalink faults, UAV failures), in place of the scenario's.
    #[arg(long, value_name = "FILE.toml")]
    faults: Option<PathBuf>,
    /// UAVs in the team, 1 to 8 [default: the scenario file's, else the built-in's (3 for
    /// three-zones-3uav), else 2].
    #[arg(long, value_name = "N", value_parser = parse_uavs)]
    uavs: Option<usize>,
    /// Last tick, s since ignition [default: the fire's horizon]. The run starts at 300 s.
    #[arg(long = "end-s", value_name = "SECONDS", value_parser = parse_time)]
    end_s: Option<f64>,
    /// Seed of every random draw (camera disturbance, datalink faults, network initialisation)
    /// [default: the scenario file's, else 1].
    #[arg(long, value_name = "S")]
    seed: Option<u64>,
    /// How every UAV chooses its control [default: the scenario file's, else firetrack].
    #[arg(long, value_enum, value_name = "POLICY")]
    policy: Option<Policy>,
    /// Directory for summary.json, run.mcap and the plots (created if missing).
    #[arg(long, value_name = "DIR", default_value = "firetrack-run")]
    out: PathBuf,
    /// Write no plots (only summary.json and run.mcap).
    #[arg(long)]
    no_plots: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Write UAV 1's every flight-computer input and output to FILE, in the recording format
    /// the firmware replays (`firetrack_core::record`).
    #[arg(long, value_name = "FILE")]
    record_inputs: Option<PathBuf>,
    #[command(flatten)]
    interfaces: InterfaceArgs,
}

fn parse_uavs(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if (1..=MAX_UAVS).contains(&n) => Ok(n),
        _ => Err(format!("expected a whole number of UAVs from 1 to {MAX_UAVS}, found `{}`", text.trim())),
    }
}

fn parse_time(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("expected a time >= 0 s, found `{}`", text.trim())),
    }
}

/// The files a run writes into `--out`.
struct Outputs {
    dir: PathBuf,
    summary: Staged,
    mcap: Staged,
}

impl Outputs {
    fn new(dir: &Path) -> Result<Self, String> {
        if dir.exists() && !dir.is_dir() {
            return Err(format!("--out {}: is not a directory", dir.display()));
        }
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("--out {}: cannot create the directory: {e}", dir.display()))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            summary: Staged::new("--out", &dir.join("summary.json"))?,
            mcap: Staged::new("--out", &dir.join("run.mcap"))?,
        })
    }
}

/// Interrupts (Ctrl-C, SIGTERM, SIGHUP) received since the simulation loop started.
static INTERRUPTS: AtomicU32 = AtomicU32::new(0);

/// Exit status of an interrupted run: 128 + SIGINT, what a shell reports for Ctrl-C.
const INTERRUPTED_EXIT: u8 = 130;

/// How long an interrupted run waits before its outputs replace the old ones, so that a second
/// interrupt sent with the first (a double Ctrl-C) stops it at once even on a loaded machine.
const SECOND_INTERRUPT_GRACE: std::time::Duration = std::time::Duration::from_millis(200);

/// The log of the run in progress, named when a second interrupt leaves it cut off.
static PARTIAL_LOG: Mutex<String> = Mutex::new(String::new());

/// From now on the first interrupt stops the run at the next tick boundary (the outputs are
/// finished as for a complete run); a second one exits at once, leaving the log so far in
/// `partial_log`, whose every complete chunk reads back. The handler is installed once per
/// process (a second run in it only names its own log).
fn catch_interrupts(partial_log: &Path) -> Result<(), String> {
    static HANDLER: OnceLock<Result<(), String>> = OnceLock::new();
    if let Ok(mut name) = PARTIAL_LOG.lock() {
        *name = partial_log.display().to_string();
    }
    HANDLER
        .get_or_init(|| ctrlc::set_handler(on_interrupt).map_err(|e| format!("cannot catch Ctrl-C: {e}")))
        .clone()
}

fn on_interrupt() {
    if INTERRUPTS.fetch_add(1, Ordering::SeqCst) == 0 {
        eprintln!(
            "\nfiretrack: interrupted: stopping at the end of this tick to finish the outputs (interrupt again to stop at once)"
        );
    } else {
        let log = PARTIAL_LOG.lock().map(|name| name.clone()).unwrap_or_default();
        if log.is_empty() {
            eprintln!("\nfiretrack: interrupted again: stopped at once");
        } else {
            eprintln!(
                "\nfiretrack: interrupted again: stopped at once; the log so far is {log} (`firetrack recover {log} --out FILE` makes it whole)"
            );
        }
        std::process::exit(i32::from(INTERRUPTED_EXIT));
    }
}

/// An interrupt has been received.
fn interrupt_requested() -> bool {
    INTERRUPTS.load(Ordering::SeqCst) > 0
}

/// The run's observers, stopped by an interrupt.
struct Interruptible<'a>(&'a mut dyn Observer);

impl Observer for Interruptible<'_> {
    fn tick(&mut self, tick: &Tick<'_>) -> Result<(), ObserverError> {
        self.0.tick(tick)
    }

    fn stop_requested(&self) -> bool {
        interrupt_requested() || self.0.stop_requested()
    }
}

/// Runs `simulate`: success, or [`INTERRUPTED_EXIT`] after an interrupt (the outputs are
/// written all the same: the run to where it stopped, the plots drawn until then).
pub fn run(args: SimulateArgs) -> Result<ExitCode, String> {
    run_with(args, None)
}

/// Runs `simulate`, or `sil` when `in_loop` says how to start the flight computers'
/// processes ([`firetrack_sim::sil`]): the same outputs, and `summary.json`'s `in_the_loop`.
pub fn run_with(args: SimulateArgs, in_loop: Option<InLoop>) -> Result<ExitCode, String> {
    let wall = Instant::now();
    let (file, over) = scenario_and_overrides(&args)?;
    if args.out.exists() && !args.out.is_dir() {
        return Err(format!("--out {}: is not a directory", args.out.display()));
    }
    let resolved = scenario::resolve(&file, args.config.as_deref(), &over).map_err(|e| e.to_string())?;
    // The directory is made only once the run is known to be possible.
    let out = Outputs::new(&args.out)?;
    let recording = args.record_inputs.as_deref().map(|p| Staged::new("--record-inputs", p)).transpose()?;
    let (mut setup, mut truth) = (resolved.setup, resolved.truth);
    setup.record_inputs = recording.is_some();
    let mut interfaces = Interfaces::open(&args.interfaces, &setup)?;

    let ticks = setup.ticks();
    let bar = super::progress_bar(
        args.quiet,
        ticks,
        10,
        "{prefix} [{wide_bar}] {pos}/{len} ticks {msg} {eta} left",
    );
    bar.set_prefix(setup.name.clone());
    let mut progress = |t_s: f64| {
        bar.inc(1);
        if (t_s as u64).is_multiple_of(60) {
            bar.set_message(format!("(t = {} s),", format_time_s(t_s)));
        }
    };

    let f = File::create(out.mcap.path()).map_err(|e| out.mcap.failed(&e))?;
    let mut log = McapLog::create(BufWriter::with_capacity(1 << 20, f), setup.uavs.len())
        .map_err(|e| out.mcap.failed(&e))?;
    log.write_frame(&setup.frame).map_err(|e| out.mcap.failed(&e))?;
    if let Some(map) = interfaces.map(&setup) {
        log.add_map(map).map_err(|e| out.mcap.failed(&e))?;
    }
    let mut remote = match in_loop {
        Some(l) => {
            let cfg = LoopConfig {
                exe: match l.fly_exe {
                    Some(p) => p,
                    None => std::env::current_exe()
                        .map_err(|e| format!("cannot find this executable to start `fly`: {e}"))?,
                },
                scenario_flags: scenario_flags(&args, &setup),
                kind: args.interfaces.autopilot(),
                log_dir: l.fly_logs.then(|| out.dir.clone()),
            };
            Some(Loop::start(&setup, &cfg).map_err(|e| format!("sil: {e}"))?)
        }
        None => None,
    };
    let mut both = Both(&mut log, interfaces.observer());
    catch_interrupts(out.mcap.path())?;
    let outcome = sim::run_with(
        &setup,
        &mut truth,
        &mut Interruptible(&mut both),
        &mut progress,
        remote.as_mut().map(|r| r as &mut dyn Remote),
    )
    .map_err(|e| e.to_string())?;
    let in_the_loop = remote.map(Loop::finish);
    let interrupted = outcome.ticks < ticks;
    let t = Instant::now();
    let mut w = log.finish().map_err(|e| out.mcap.failed(&e))?;
    w.flush().map_err(|e| out.mcap.failed(&e))?;
    let log_finish_s = t.elapsed().as_secs_f64();
    bar.finish_and_clear();

    let t = Instant::now();
    // An interrupted run's user is waiting: no plots (they take seconds).
    let plots = if args.no_plots || interrupted {
        Vec::new()
    } else {
        draw_plots(&setup, &outcome, &mut truth, &out.dir)?
    };
    let plots_s = t.elapsed().as_secs_f64();

    let simulated_s = summary::simulated_s(&setup, &outcome);
    let wall_s = wall.elapsed().as_secs_f64();
    let timings = Timings {
        fire_s: resolved.fire_s,
        run: outcome.timings,
        log_finish_s,
        plots_s,
        fronts_extracted: truth.extraction_cost().0,
        real_time_factor_loop: simulated_s / outcome.timings.loop_s.max(1e-9),
    };
    let mut summary =
        Summary::new(&setup, &outcome, truth.horizon_s(), truth.frame_interval_s(), wall_s, timings);
    summary.in_the_loop = in_the_loop;

    let mut written = Vec::new();
    if let (Some(staged), Some(bytes)) = (recording, &outcome.recording) {
        staged.write_bytes(bytes)?;
        written.push(format!(
            "{} (uav1's ticks, {:.1} MB)",
            staged.dest().display(),
            bytes.len() as f64 / 1e6
        ));
        commit_all(vec![staged])?;
    }
    let json = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    out.summary.write_bytes(format!("{json}\n").as_bytes())?;
    let mcap_bytes = std::fs::metadata(out.mcap.path()).map(|m| m.len()).unwrap_or(0);
    written.push(format!("{} ({:.1} MB)", out.mcap.dest().display(), mcap_bytes as f64 / 1e6));
    written.push(out.summary.dest().display().to_string());
    let mut staged = vec![out.summary, out.mcap];
    written.extend(plots.iter().map(|p| p.dest().display().to_string()));
    staged.extend(plots);
    if interrupt_requested() {
        // A second interrupt right behind the first (a double Ctrl-C) means "stop at once":
        // give its handler the moment it needs before the outputs replace the old ones.
        std::thread::sleep(SECOND_INTERRUPT_GRACE);
    }
    commit_all(staged)?;
    if let Ok(mut name) = PARTIAL_LOG.lock() {
        name.clear();
    }
    if let Some((staged, line)) = interfaces.finish()? {
        staged.commit()?;
        written.push(line);
    }
    print_report(&setup, &summary, &written)?;
    if let Some(report) = &summary.in_the_loop {
        in_loop_report(report)?;
    }
    if interrupted {
        eprintln!(
            "firetrack: interrupted at t = {} s ({} s simulated; summary.json's last_tick_s and sim_time_s): the outputs above cover the run to there; plots skipped",
            format_time_s(summary.last_tick_s),
            format_time_s(summary.sim_time_s)
        );
    } else if interrupt_requested() && !args.no_plots {
        eprintln!("firetrack: interrupted after the simulation: the plots not listed above were skipped");
    }
    Ok(if interrupt_requested() { ExitCode::from(INTERRUPTED_EXIT) } else { ExitCode::SUCCESS })
}

/// The scenario file the flags name (or a built-in's defaults) and the flags that override it.
fn scenario_and_overrides(args: &SimulateArgs) -> Result<(ScenarioFile, Overrides), String> {
    let faults = args.faults.as_deref().map(scenario::load_faults).transpose().map_err(|e| e.to_string())?;
    let picked = Picked {
        source: &args.source,
        config: args.config.as_deref(),
        uavs: args.uavs,
        end_s: args.end_s,
        seed: args.seed,
        policy: args.policy,
    };
    pick(&picked, faults)
}

/// What a command's flags pick of a scenario: `simulate`'s, `sil`'s and `fly`'s.
pub struct Picked<'a> {
    /// The fire.
    pub source: &'a SourceArgs,
    /// The scenario file.
    pub config: Option<&'a Path>,
    /// Team size.
    pub uavs: Option<usize>,
    /// Last tick.
    pub end_s: Option<f64>,
    /// The seed.
    pub seed: Option<u64>,
    /// Every UAV's policy.
    pub policy: Option<Policy>,
}

/// The scenario file `picked` names (or a built-in's defaults) and the overrides it gives.
pub fn pick(
    picked: &Picked<'_>,
    faults: Option<sim::faults::Faults>,
) -> Result<(ScenarioFile, Overrides), String> {
    let given = picked.source;
    let source = if let Some(name) = &given.scenario.name {
        Some(Source::Builtin(name.clone()))
    } else if let Some(p) = &given.fire {
        Some(Source::Asc(p.clone()))
    } else if let Some(p) = &given.fronts {
        Some(Source::Fronts(p.clone()))
    } else if picked.config.is_none() {
        // `firetrack simulate` alone: the dissertation's chapter 3 fire.
        Some(Source::Builtin(DEFAULT_SCENARIO.to_owned()))
    } else {
        None
    };
    // Without a file a built-in scenario flies as the dissertation ran it (its bank limit,
    // footprint and retraining times, as `scenario show` prints them).
    let file = match (picked.config, &source) {
        (Some(p), _) => scenario::load(p).map_err(|e| e.to_string())?,
        (None, Some(Source::Builtin(name))) => scenario::builtin_defaults(name).map_err(|e| e.to_string())?,
        (None, _) => ScenarioFile::default(),
    };
    let over = Overrides {
        source,
        uavs: picked.uavs,
        end_s: picked.end_s,
        seed: picked.seed,
        policy: picked.policy,
        faults,
    };
    Ok((file, over))
}

/// The flags that make `fly` resolve the same scenario as `args` (fire, file, team, seed).
fn scenario_flags(args: &SimulateArgs, setup: &Setup) -> Vec<String> {
    let mut flags = Vec::new();
    let mut path = |flag: &str, p: &Path| {
        flags.push(flag.to_owned());
        flags.push(p.display().to_string());
    };
    if let Some(p) = &args.config {
        path("--config", p);
    }
    if let Some(p) = &args.source.fire {
        path("--fire", p);
    }
    if let Some(p) = &args.source.fronts {
        path("--fronts", p);
    }
    if let Some(name) = &args.source.scenario.name {
        flags.extend(["--scenario".to_owned(), name.clone()]);
    } else if args.config.is_none() && args.source.fire.is_none() && args.source.fronts.is_none() {
        flags.extend(["--scenario".to_owned(), DEFAULT_SCENARIO.to_owned()]);
    }
    flags.extend([
        "--uavs".to_owned(),
        setup.uavs.len().to_string(),
        "--seed".to_owned(),
        setup.seed.to_string(),
    ]);
    flags
}

/// Runs `recover`: `partial`'s readable messages into a whole MCAP file at `out`.
pub fn recover(partial: &Path, out: &Path) -> Result<(), String> {
    let staged = Staged::new("--out", out)?;
    let named = |e: &dyn std::fmt::Display| format!("{}: {e}", partial.display());
    // The magic bytes first: a large file that is not MCAP is not read whole to say so.
    let mut file = File::open(partial).map_err(|e| named(&e))?;
    let mut head = Vec::with_capacity(mcap::MAGIC.len());
    (&mut file).take(mcap::MAGIC.len() as u64).read_to_end(&mut head).map_err(|e| named(&e))?;
    mcap_log::check_magic(&head).map_err(|e| named(&e))?;
    let mut bytes = head;
    file.read_to_end(&mut bytes).map_err(|e| named(&e))?;
    mcap_log::check_start(&bytes).map_err(|e| named(&e))?;
    let f = File::create(staged.path()).map_err(|e| staged.failed(&e))?;
    let (mut w, found) =
        mcap_log::recover(&bytes, BufWriter::new(f)).map_err(|e| format!("{}: {e}", partial.display()))?;
    w.flush().map_err(|e| staged.failed(&e))?;
    staged.commit()?;
    let until = found
        .last_log_time_ns
        .map_or_else(String::new, |t| format!(", to t = {} s", format_time_s(t as f64 / 1e9)));
    let end = match &found.cut_off {
        Some(why) => format!("; the rest is cut off ({why})"),
        None => "; nothing was cut off".to_owned(),
    };
    println!("wrote {}: {} messages of {}{until}{end}", out.display(), found.messages, partial.display());
    Ok(())
}

/// `sil`'s lines: what each process did, and an error when one disagreed with its mirror (the
/// scores then describe the mirror, not the process).
fn in_loop_report(report: &firetrack_sim::sil::Report) -> Result<(), String> {
    let mut diverged = Vec::new();
    for u in &report.uavs {
        println!(
            "  uav{} in the loop ({}): {} ticks, {} frames decoded ({} not), setpoints or broadcast unlike the mirror's at {} and {} ticks; {}",
            u.uav,
            report.autopilot,
            u.ticks,
            u.autopilot.frames,
            u.autopilot.undecodable,
            u.divergent_setpoint_ticks,
            u.divergent_message_ticks,
            u.exit
        );
        if u.divergent_setpoint_ticks + u.divergent_message_ticks > 0 {
            diverged.push(format!("uav{}", u.uav));
        }
    }
    if diverged.is_empty() {
        return Ok(());
    }
    Err(format!(
        "sil: the flight computer of {} disagreed with its mirror (summary.json's in_the_loop): the scores describe the mirror, not that process",
        diverged.join(", ")
    ))
}

fn print_report(setup: &Setup, s: &Summary, written: &[String]) -> Result<(), String> {
    use std::fmt::Write as _;
    let mut o = String::new();
    let m = &s.metrics;
    let policies = {
        let mut p = s.scenario.policies.clone();
        p.dedup();
        p.join(", ")
    };
    let _ = writeln!(
        o,
        "{}: {} UAV(s) ({policies}), {} … {} s{}, seed {}: {} ticks in {:.2} s wall (real-time factor {:.0})",
        setup.name,
        setup.uavs.len(),
        format_time_s(setup.start_s),
        format_time_s(setup.start_s + s.sim_time_s),
        if s.interrupted {
            format!(" (interrupted; planned to {} s)", format_time_s(setup.end_s))
        } else {
            String::new()
        },
        setup.seed,
        s.scenario.ticks,
        s.wall_time_s,
        s.real_time_factor
    );
    if let Some(b) = firetrack_sim::sim::prediction::BeliefFigures::from_2000_s(&m.prediction) {
        let _ = writeln!(
            o,
            "  belief accuracy from 2000 s, each UAV's map: mean {:.2} % (worst UAV {:.2} %, lowest score {:.2} %), without prediction {:.2} %; below it at {} of {} UAV scores",
            100.0 * b.mean,
            100.0 * b.worst_uav_mean,
            100.0 * b.lowest,
            100.0 * b.unpredicted_mean,
            b.below_unpredicted,
            b.scores
        );
        let _ = writeln!(
            o,
            "  the same maps extrapolated (predictor.kind = extrapolation) instead of predicted: {:.2} %; the predicted map below it at {} of {} UAV scores",
            100.0 * b.extrapolated_mean,
            b.below_extrapolated,
            b.scores
        );
    }
    let sep = m.min_separation_m.map_or_else(|| "-".to_owned(), |d| format!("{d:.0} m"));
    let _ = writeln!(
        o,
        "  front freshness mean {:.1} % (last {:.1} %), no fire in view {:.1} % of the time, min separation {sep}",
        100.0 * m.freshness.mean,
        100.0 * m.freshness.last,
        100.0 * m.no_fire_in_view_share
    );
    let _ = writeln!(
        o,
        "  obstacle incursions {} ({} unavoidable; and {} ticks inside obstacles that appeared over a UAV), geofence entries {}, control-limit violations {}, modes track {} / nearest {} / relocate {} / reflex {} / hold {}",
        m.obstacle_incursions,
        m.obstacle_incursions_unavoidable,
        m.obstacle_appeared_over_ticks,
        m.geofence_entries,
        m.control_limit_violations,
        m.modes.track,
        m.modes.nearest,
        m.modes.relocate,
        m.modes.reflex,
        m.modes.hold
    );
    write_incursions(&mut o, s);
    write_link_sensor_faults(&mut o, setup, s);
    for note in &s.notes {
        let _ = writeln!(o, "  note: {note}");
    }
    for w in written {
        let _ = writeln!(o, "wrote {w}");
    }
    super::scenario::print_out(&o)
}

/// Each UAV's obstacle entries: when its camera first saw the obstacle, and whether it could
/// have kept out.
fn write_incursions(o: &mut String, s: &Summary) {
    use std::fmt::Write as _;
    for u in &s.uavs {
        for e in &u.incursion_events {
            let seen = match (e.first_seen_s, e.first_seen_distance_m, e.first_seen_speed_m_s) {
                (Some(t), Some(d), Some(v)) => format!("first seen at {t:.0} s, {d:.0} m away at {v:.1} m/s"),
                _ => "never seen by its camera".to_owned(),
            };
            let verdict = match (&e.best_manoeuvre, e.best_closest_approach_m) {
                (Some(name), Some(c)) if e.avoidable => format!("avoidable: {name} keeps {c:.1} m off"),
                (Some(name), Some(c)) => {
                    format!("unavoidable: the best, {name}, goes {:.1} m inside", 0.0 - c)
                }
                _ => "unavoidable".to_owned(),
            };
            let _ = writeln!(
                o,
                "    uav{} entered {} at {:.0} s: {seen}; {verdict}",
                u.id + 1,
                e.obstacle,
                e.t_s
            );
        }
    }
}

/// The datalink's counts, and the detector's and the faults' when the run has any.
fn write_link_sensor_faults(o: &mut String, setup: &Setup, s: &Summary) {
    use std::fmt::Write as _;
    let m = &s.metrics;
    let l = &s.datalink.link;
    let r = &s.datalink.received;
    let _ = writeln!(
        o,
        "  datalink: {} sent, {} delivered, {} dropped, {} corrupted; receivers accepted {}, rejected {} corrupt, {} bad MAC, {} unknown sender, {} stale, {} replayed",
        l.sent,
        l.delivered,
        l.dropped,
        l.corrupted,
        r.accepted,
        r.corrupt,
        r.bad_mac,
        r.unknown_sender,
        r.stale,
        r.replayed
    );
    if !setup.sensor.is_exact() {
        let each = |f: fn(&firetrack_sim::sim::camera::DetectorCounts) -> u64| -> Vec<u64> {
            s.uavs.iter().map(|u| f(&u.sensor)).collect()
        };
        let _ = writeln!(
            o,
            "  sensor (per UAV): points missed {:?}, frames smoked {:?} ({:?} points hidden), false alarms {:?}",
            each(|c| c.points_missed),
            each(|c| c.frames_smoked),
            each(|c| c.points_smoked),
            each(|c| c.false_alarms)
        );
    }
    let f = &s.faults.counts;
    if !setup.faults.is_quiet() || !f.uav_failures.is_empty() {
        let failed: Vec<String> =
            f.uav_failures.iter().map(|x| format!("uav{} at {} s", x.uav, x.at_s)).collect();
        let _ = writeln!(
            o,
            "  faults: camera dropout ticks {:?}, GNSS-noised ticks {:?} (rms {:.1} m), obstacles ahead {} ({} entries, avoidable or not), failed {}, non-finite controls {}",
            f.camera_dropout_ticks,
            f.gnss_noised_ticks,
            f.gnss_position_error_rms_m,
            f.obstacles_ahead.len(),
            f.obstacles_ahead.iter().map(|x| x.incursions).sum::<u64>(),
            if failed.is_empty() { "none".to_owned() } else { failed.join(", ") },
            m.non_finite_controls
        );
    }
}

/// The trajectory windows of a run from `start` to `end`: `[start, 2400, 6000, 10800, end]`
/// with the bounds outside the run left out.
pub fn windows(start_s: f64, end_s: f64) -> Vec<(f64, f64)> {
    let mut bounds = vec![start_s];
    bounds.extend(WINDOW_BOUNDS_S.iter().copied().filter(|&b| b > start_s && b < end_s));
    bounds.push(end_s);
    bounds.windows(2).map(|w| (w[0], w[1])).filter(|(a, b)| b > a).collect()
}

/// The plots, as many as are drawn before an interrupt.
fn draw_plots(
    setup: &Setup,
    outcome: &Outcome,
    truth: &mut Truth,
    dir: &Path,
) -> Result<Vec<Staged>, String> {
    let mut out = Vec::new();
    let n = setup.uavs.len();
    let map = &setup.flight.map;
    let mut extent: plot::Bounds = ((0.0, 0.0), (f64::from(map.width_m), f64::from(map.height_m)));
    for p in outcome.tracks.iter().flatten() {
        let (x, y) = (f64::from(p.state.position.x), f64::from(p.state.position.y));
        extent = ((extent.0.0.min(x), extent.0.1.min(y)), (extent.1.0.max(x), extent.1.1.max(y)));
    }
    for (t0, t1) in windows(setup.start_s, setup.end_s) {
        if interrupt_requested() {
            return Ok(out);
        }
        let front = truth.front_at(t1);
        let tracks: Vec<Track> = outcome
            .tracks
            .iter()
            .enumerate()
            .map(|(k, track)| Track {
                label: format!("uav{} ({})", k + 1, setup.uavs[k].policy.name()),
                points_m: track
                    .iter()
                    .filter(|p| p.t_s >= t0 && p.t_s <= t1)
                    .map(|p| (f64::from(p.state.position.x), f64::from(p.state.position.y)))
                    .collect(),
            })
            .collect();
        let obstacles: Vec<Vec<(f64, f64)>> = setup
            .obstacles
            .iter()
            .filter(|o| o.from_s < t1 && o.to_s > t0)
            .map(|o| o.vertices.iter().map(|v| (v[0], v[1])).collect())
            .chain(setup.geofences.iter().map(|g| g.vertices.iter().map(|v| (v[0], v[1])).collect()))
            .collect();
        let name = format!("trajectories-{}-{}s.png", format_time_s(t0), format_time_s(t1));
        let options = plot::Options {
            format: Format::Png,
            size_px: (1000, 800),
            title: format!("{}: trajectories {} – {} s", setup.name, format_time_s(t0), format_time_s(t1)),
            extent_m: Some(extent),
        };
        let bytes = plot::sim::trajectories(&front, &tracks, &obstacles, &options)
            .map_err(|e| format!("{name}: {e}"))?;
        let staged = Staged::new("--out", &dir.join(&name))?;
        staged.write_bytes(&bytes)?;
        out.push(staged);
    }
    let limits = setup.flight.uav.limits;
    for (k, track) in outcome.tracks.iter().enumerate() {
        if interrupt_requested() {
            return Ok(out);
        }
        if track.is_empty() {
            continue;
        }
        let c = Controls {
            label: format!("uav{}", k + 1),
            colour: (k, n),
            samples: track
                .iter()
                .map(|p| (p.t_s, f64::from(p.control.accel_m_s2), f64::from(p.control.bank_rad)))
                .collect(),
            accel_limits: (f64::from(limits.accel_min_m_s2), f64::from(limits.accel_max_m_s2)),
            bank_max_rad: f64::from(limits.bank_max_rad),
        };
        let name = format!("controls-uav{}.png", k + 1);
        let options = plot::Options {
            format: Format::Png,
            size_px: (1200, 700),
            title: format!(
                "{}: uav{} ({}) control variables",
                setup.name,
                k + 1,
                setup.uavs[k].policy.name()
            ),
            extent_m: None,
        };
        let bytes = plot::sim::controls(&c, &options).map_err(|e| format!("{name}: {e}"))?;
        let staged = Staged::new("--out", &dir.join(&name))?;
        staged.write_bytes(&bytes)?;
        out.push(staged);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_follow_the_dissertation() {
        assert_eq!(
            windows(300.0, 18_000.0),
            vec![(300.0, 2400.0), (2400.0, 6000.0), (6000.0, 10_800.0), (10_800.0, 18_000.0)]
        );
        assert_eq!(windows(300.0, 1500.0), vec![(300.0, 1500.0)]);
        assert_eq!(windows(300.0, 300.0), Vec::<(f64, f64)>::new());
        assert!(parse_uavs("9").is_err() && parse_uavs("0").is_err() && parse_uavs("3") == Ok(3));
    }
}
