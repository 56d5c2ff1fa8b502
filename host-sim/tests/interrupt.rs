//! Ctrl-C during `firetrack simulate`: the built binary flies three-zones to 18000 s, is
//! interrupted once it has logged a while (the log's size on disk, not wall time, says when),
//! and its files are read back with the `mcap` crate.
#![cfg(unix)]

mod common;

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{Scratch, firetrack, p};
use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;
use serde_json::Value;

/// Log bytes on disk before the interrupt: a few of the 60 s chunks (about 35 kB each with
/// two UAVs), so that the run is well inside its loop.
const LOGGED_BYTES: u64 = 150_000;

/// Ticks of a whole three-zones run, 300 … 18000 s.
const FULL_TICKS: u64 = 17_701;

/// The per-tick channels of a two-UAV run.
const TICK_TOPICS: [&str; 6] =
    ["/uav1/state", "/uav1/control", "/uav1/report", "/uav2/state", "/uav2/control", "/uav2/report"];

fn start(out: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_firetrack"))
        .args(["simulate", "--scenario", "three-zones", "--no-plots", "--quiet", "--out", p(out)])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The run's log while it is written: the hidden temporary beside `run.mcap`.
fn partial_log(out: &Path) -> Option<PathBuf> {
    fs::read_dir(out).ok()?.map(|e| e.unwrap().path()).find(|path| {
        let name = path.file_name().unwrap().to_string_lossy();
        name.starts_with(".tmp-") && name.ends_with("-run.mcap")
    })
}

/// Waits until the run has logged [`LOGGED_BYTES`]; returns the partial log's path.
fn wait_until_logged(child: &mut Child, out: &Path) -> PathBuf {
    let deadline = Instant::now() + Duration::from_secs(600);
    loop {
        if let Some(path) = partial_log(out)
            && fs::metadata(&path).is_ok_and(|m| m.len() >= LOGGED_BYTES)
        {
            return path;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) before it was interrupted");
        }
        assert!(Instant::now() < deadline, "no {LOGGED_BYTES} bytes logged in 600 s");
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn signal(child: &Child, sig: Signal) {
    kill(Pid::from_raw(i32::try_from(child.id()).unwrap()), sig).unwrap();
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn interrupted(output: &Output) -> (String, String) {
    let (stdout, stderr) = (text(&output.stdout), text(&output.stderr));
    assert_eq!(output.status.code(), Some(130), "stdout: {stdout}\nstderr: {stderr}");
    (stdout, stderr)
}

/// Messages per topic, checking that every channel's sequence numbers run 1, 2, 3, … (no
/// message missing before the last one read) and log times never go back. Stops at the first
/// record that does not read; says whether there was one.
fn count_messages(bytes: &[u8], options: mcap::read::Options) -> (BTreeMap<String, u64>, u64, bool) {
    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    let mut last_time = 0;
    let mut cut_off = false;
    for m in mcap::MessageStream::new_with_options(bytes, options.into()).unwrap() {
        let Ok(m) = m else {
            cut_off = true;
            break;
        };
        let n = counts.entry(m.channel.topic.clone()).or_default();
        *n += 1;
        assert_eq!(u64::from(m.sequence), *n, "{}: a message is missing", m.channel.topic);
        if TICK_TOPICS.contains(&m.channel.topic.as_str()) {
            assert!(m.log_time >= last_time, "{} goes back in time", m.channel.topic);
            last_time = m.log_time;
        }
        serde_json::from_slice::<Value>(&m.data).unwrap();
    }
    (counts, last_time, cut_off)
}

/// Every per-tick channel holds `ticks` messages; the scene channels one per 10 s.
fn assert_whole_ticks(counts: &BTreeMap<String, u64>, ticks: u64) {
    for topic in TICK_TOPICS {
        assert_eq!(counts[topic], ticks, "{topic}");
    }
    for topic in ["/fire", "/metrics", "/uav1/scene", "/uav2/scene"] {
        assert_eq!(counts[topic], (ticks - 1) / 10 + 1, "{topic}: a scene every 10 s");
    }
}

#[test]
fn an_interrupted_run_finishes_its_log_and_summary() {
    let dir = Scratch::new("interrupt");
    let out = dir.path("run");
    let mut child = start(&out);
    wait_until_logged(&mut child, &out);
    signal(&child, Signal::SIGINT);
    let (stdout, stderr) = interrupted(&child.wait_with_output().unwrap());
    assert!(stderr.contains("interrupted"), "{stderr}");
    assert!(stderr.contains("plots skipped"), "{stderr}");
    assert!(stdout.contains("(interrupted; planned to 18000 s)"), "{stdout}");
    // No temporary left, no plots.
    let mut names: Vec<String> =
        fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    assert_eq!(names, ["run.mcap", "summary.json"]);

    let s: Value = serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["interrupted"], true);
    let ticks = s["scenario"]["ticks"].as_u64().unwrap();
    assert!(ticks > 60 && ticks < FULL_TICKS, "{ticks} ticks");
    let sim_time_s = s["sim_time_s"].as_f64().unwrap();
    assert_eq!(sim_time_s, (ticks - 1) as f64, "1 s ticks from 300 s");
    assert_eq!(s["scenario"]["end_s"], 18_000.0, "the planned end stays");
    assert_eq!(s["uavs"].as_array().unwrap().len(), 2);

    // The log is whole: a summary section whose counts are the messages read.
    let bytes = fs::read(out.join("run.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary section");
    let stats = summary.stats.expect("statistics");
    let (counts, last_time, cut_off) = count_messages(&bytes, mcap::read::Options::IgnoreEndMagic);
    assert!(!cut_off);
    assert_whole_ticks(&counts, ticks);
    assert_eq!(stats.message_count, counts.values().sum::<u64>());
    for ch in summary.channels.values() {
        assert_eq!(stats.channel_message_counts[&ch.id], counts[&ch.topic], "{}", ch.topic);
    }
    assert_eq!(last_time, ((300.0 + sim_time_s) * 1e9) as u64, "the last tick logged is the one reached");
    assert_eq!(stats.message_end_time, last_time);
}

#[test]
fn old_outputs_survive_a_failed_run_and_a_double_interrupt() {
    let dir = Scratch::new("keep");
    let out = dir.path("run");
    fs::create_dir(&out).unwrap();
    let old = [("run.mcap", "the previous run's log"), ("summary.json", "{\"previous\": true}")];
    for (name, content) in old {
        fs::write(out.join(name), content).unwrap();
    }
    let unchanged = |what: &str| {
        for (name, content) in old {
            assert_eq!(fs::read_to_string(out.join(name)).unwrap(), content, "{what}: {name} changed");
        }
    };

    // A fire file that does not parse.
    let bad = dir.path("bad.csv");
    fs::write(&bad, "t_s,ring,x_m,y_m\n0,0,1,2\n0,0,oops,3\n").unwrap();
    let failed = firetrack(&["simulate", "--fronts", p(&bad), "--quiet", "--out", p(&out)]);
    assert!(!failed.status.success());
    assert!(text(&failed.stderr).contains("bad.csv"), "{}", text(&failed.stderr));
    unchanged("a fire file that does not parse");
    assert_eq!(fs::read_dir(&out).unwrap().count(), 2, "a temporary was left");

    // A failure found once the log is open (greedy replaces the recorded flight computer).
    let rec = dir.path("uav1.rec");
    let failed = firetrack(&[
        "simulate",
        "--policy",
        "greedy",
        "--record-inputs",
        p(&rec),
        "--end-s",
        "400",
        "--quiet",
        "--out",
        p(&out),
    ]);
    assert!(!failed.status.success());
    assert!(text(&failed.stderr).contains("--record-inputs"), "{}", text(&failed.stderr));
    unchanged("a failure after the log was opened");
    assert_eq!(fs::read_dir(&out).unwrap().count(), 2, "a temporary was left");
    assert!(!rec.exists());

    // Two interrupts (SIGTERM, then SIGINT at once: distinct signals, so neither swallows the
    // other): the run stops where it is.
    let mut child = start(&out);
    let partial = wait_until_logged(&mut child, &out);
    // Both sent while the run is stopped, so that both are pending when it continues: sent to
    // a running process, a loaded machine could let the run finish its outputs between them.
    signal(&child, Signal::SIGSTOP);
    signal(&child, Signal::SIGTERM);
    signal(&child, Signal::SIGINT);
    signal(&child, Signal::SIGCONT);
    let (_, stderr) = interrupted(&child.wait_with_output().unwrap());
    assert!(stderr.contains("interrupted again"), "{stderr}");
    assert!(stderr.contains(&partial.display().to_string()), "the partial log is named: {stderr}");
    unchanged("a double interrupt");

    // The partial log reads message by message to its last complete chunk, which ends a tick
    // 60 s of simulated time after the previous one.
    let bytes = fs::read(&partial).unwrap();
    assert!(mcap::Summary::read(&bytes).is_err(), "a cut-off log has no footer");
    let (counts, last_time, _) = count_messages(&bytes, mcap::read::Options::IgnoreEndMagic);
    let ticks = counts["/uav1/state"];
    assert!(ticks >= 61, "at least one chunk: {ticks} ticks");
    assert_eq!((ticks - 1) % 60, 0, "chunks hold whole minutes of ticks: {ticks}");
    assert_whole_ticks(&counts, ticks);
    assert_eq!(last_time, (300 + ticks - 1) * 1_000_000_000);

    // `firetrack recover` makes it whole.
    let recovered = dir.path("recovered.mcap");
    let done = firetrack(&["recover", p(&partial), "--out", p(&recovered)]);
    assert!(done.status.success(), "{}", text(&done.stderr));
    let stdout = text(&done.stdout);
    assert!(stdout.contains(&format!("{} messages", counts.values().sum::<u64>())), "{stdout}");
    assert!(stdout.contains("cut off"), "{stdout}");
    let whole = fs::read(&recovered).unwrap();
    let summary = mcap::Summary::read(&whole).unwrap().expect("a summary section");
    assert_eq!(summary.stats.unwrap().message_count, counts.values().sum::<u64>());
    let (again, _, cut_off) = count_messages(&whole, mcap::read::Options::IgnoreEndMagic);
    assert!(!cut_off);
    assert_eq!(again, counts);
}
