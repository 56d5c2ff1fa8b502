//! `firetrack sweep`: many runs (policy × team size × seed) of one scenario, in parallel, one
//! CSV row each, merged into a table of means, minima and maxima and a plot.
//!
//! The run list is the product `uavs × policies × seeds`, in that order; shard `i` of `n` takes
//! the runs whose position in it is `i − 1` modulo `n`, so any batch scheduler can spread a
//! sweep over machines by giving each its `--shard i/n`. A shard appends one row to
//! `sweep-shard-i-of-n.csv` as each run finishes; a rerun skips the runs already there (an
//! interrupted sweep keeps its finished rows), and a finished shard leaves
//! `sweep-shard-i-of-n.done`. Merging reads every shard's rows and writes `sweep.csv` sorted by
//! scenario, team size, policy and seed, so it does not depend on how the sweep was cut up.
//!
//! A row holds every scalar of the run's `summary.json` (nested keys joined by `.`, lists left
//! out, `null` as an empty field) but the wall-time ones, then a few figures computed from the
//! lists (belief accuracy from 2000 s, the faults' totals), then `wall_time_s` last: the only
//! column that differs between two sweeps of the same runs.

use std::collections::BTreeMap;
use std::fmt::{self, Write as _};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use rayon::prelude::*;
use serde_json::Value;

use crate::output::summary::{Summary, Timings};
use crate::scenario::{self, Overrides, ScenarioFile};
use crate::sim::faults::Faults;
use crate::sim::policy::{MAX_UAVS, Policy};
use crate::sim::prediction::{BeliefFigures, Sample, UavSample};
use crate::sim::truth::Source;
use crate::sim::{Nothing, run};

/// The most seeds a sweep takes (a guard against `1..1000000000`).
pub const MAX_SEEDS: usize = 100_000;
/// Keys of a row before the metrics.
pub const KEY_COLUMNS: [&str; 4] = ["scenario", "policy", "uavs", "seed"];
/// The column that differs from sweep to sweep; last in every row.
pub const WALL_COLUMN: &str = "wall_time_s";

/// One run of a sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunKey {
    /// Team size.
    pub uavs: usize,
    /// Every UAV's policy.
    pub policy: Policy,
    /// The seed.
    pub seed: u64,
}

/// A sweep: the scenario and the runs over it.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The scenario file (the default one for a built-in scenario).
    pub file: ScenarioFile,
    /// Where the file was read from, for relative paths and messages.
    pub origin: Option<PathBuf>,
    /// The fire, when not the file's (a built-in scenario).
    pub source: Option<Source>,
    /// Policies.
    pub policies: Vec<Policy>,
    /// Seeds.
    pub seeds: Vec<u64>,
    /// Team sizes.
    pub uavs: Vec<usize>,
    /// Last tick, s (default: the scenario's).
    pub end_s: Option<f64>,
    /// Faults in place of the scenario's.
    pub faults: Option<Faults>,
}

impl Plan {
    /// Every run, in the sweep's order.
    pub fn runs(&self) -> Vec<RunKey> {
        let mut out = Vec::new();
        for &uavs in &self.uavs {
            for &policy in &self.policies {
                out.extend(self.seeds.iter().map(|&seed| RunKey { uavs, policy, seed }));
            }
        }
        out
    }
}

/// Shard `index` (from 1) of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// From 1.
    pub index: usize,
    /// Shards in all.
    pub count: usize,
}

impl Shard {
    /// The whole sweep as one shard.
    pub const ALL: Self = Self { index: 1, count: 1 };

    /// This shard's runs of `runs`.
    pub fn pick(self, runs: &[RunKey]) -> Vec<RunKey> {
        runs.iter().enumerate().filter(|(j, _)| j % self.count == self.index - 1).map(|(_, r)| *r).collect()
    }

    /// Its rows' file in `dir`.
    pub fn csv(self, dir: &Path) -> PathBuf {
        dir.join(format!("sweep-shard-{}-of-{}.csv", self.index, self.count))
    }

    /// The marker of a finished shard in `dir`.
    pub fn done(self, dir: &Path) -> PathBuf {
        dir.join(format!("sweep-shard-{}-of-{}.done", self.index, self.count))
    }
}

/// Parses `--shard i/n`.
///
/// # Errors
/// [`ArgError`] naming the flag and the value.
pub fn parse_shard(text: &str) -> Result<Shard, ArgError> {
    let bad = |why: &str| ArgError::new("--shard", text, why);
    let (i, n) = text.trim().split_once('/').ok_or_else(|| bad("expected I/N, e.g. 2/8"))?;
    let i: usize = i.trim().parse().map_err(|_| bad("I is not a whole number"))?;
    let n: usize = n.trim().parse().map_err(|_| bad("N is not a whole number"))?;
    if n == 0 || i == 0 || i > n {
        return Err(bad("expected 1 <= I <= N"));
    }
    Ok(Shard { index: i, count: n })
}

/// Parses `--seeds`: inclusive ranges `A..B` and single seeds, separated by commas
/// (`1..100`, `1,2,5`, `1..3,10`), in the order given, without repeats.
///
/// # Errors
/// [`ArgError`] naming the flag and the bad part.
pub fn parse_seeds(text: &str) -> Result<Vec<u64>, ArgError> {
    let mut out: Vec<u64> = Vec::new();
    for part in text.split(',') {
        let part = part.trim();
        let bad = |why: &str| ArgError::new("--seeds", text, &format!("`{part}` {why}"));
        let num =
            |s: &str| s.trim().parse::<u64>().map_err(|_| bad("is not a seed or a range A..B of seeds"));
        let (a, b) = match part.split_once("..") {
            Some((a, b)) => (num(a)?, num(b.trim_start_matches('='))?),
            None => {
                let v = num(part)?;
                (v, v)
            }
        };
        if b < a {
            return Err(bad("is an empty range (its end is before its start)"));
        }
        if (b - a) as usize >= MAX_SEEDS || out.len() + (b - a) as usize >= MAX_SEEDS {
            return Err(bad(&format!("makes more than {MAX_SEEDS} seeds")));
        }
        for s in a..=b {
            if out.contains(&s) {
                return Err(bad(&format!("repeats seed {s}")));
            }
            out.push(s);
        }
    }
    Ok(out)
}

/// Parses `--policies`: names separated by commas.
///
/// # Errors
/// [`ArgError`] naming the flag, the unknown name and the known ones.
pub fn parse_policies(text: &str) -> Result<Vec<Policy>, ArgError> {
    let known = [Policy::Firetrack, Policy::Literal, Policy::Greedy, Policy::Loiter];
    let mut out = Vec::new();
    for part in text.split(',').map(str::trim) {
        let p = known.iter().find(|p| p.name() == part).copied().ok_or_else(|| {
            let names: Vec<&str> = known.iter().map(|p| p.name()).collect();
            let why = format!("unknown policy `{part}` (there are: {})", names.join(", "));
            ArgError::new("--policies", text, &why)
        })?;
        if out.contains(&p) {
            return Err(ArgError::new("--policies", text, &format!("`{part}` is given twice")));
        }
        out.push(p);
    }
    Ok(out)
}

/// Parses `--uavs`: team sizes separated by commas.
///
/// # Errors
/// [`ArgError`] naming the flag and the bad part.
pub fn parse_uavs(text: &str) -> Result<Vec<usize>, ArgError> {
    let mut out = Vec::new();
    for part in text.split(',').map(str::trim) {
        match part.parse::<usize>() {
            Ok(n) if (1..=MAX_UAVS).contains(&n) && !out.contains(&n) => out.push(n),
            Ok(n) if out.contains(&n) => {
                return Err(ArgError::new("--uavs", text, &format!("{n} is given twice")));
            }
            _ => {
                let why = format!("`{part}` is not a team size from 1 to {MAX_UAVS}");
                return Err(ArgError::new("--uavs", text, &why));
            }
        }
    }
    Ok(out)
}

/// One finished run: its key and its fields, in the CSV's column order.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The scenario's name.
    pub scenario: String,
    /// The run.
    pub key: RunKey,
    /// `(column, value)` of every metric; the value empty for `null`.
    pub values: Vec<(String, String)>,
}

impl Row {
    fn line(&self) -> String {
        let mut s =
            format!("{},{},{},{}", self.scenario, self.key.policy.name(), self.key.uavs, self.key.seed);
        for (_, v) in &self.values {
            s.push(',');
            s.push_str(v);
        }
        s
    }

    fn header(&self) -> String {
        let mut s = KEY_COLUMNS.join(",");
        for (c, _) in &self.values {
            s.push(',');
            s.push_str(c);
        }
        s
    }
}

/// Runs one sweep run as a library call (no log, no plots) and returns its row.
///
/// # Errors
/// [`Error::Scenario`], [`Error::Run`] or [`Error::Summary`], naming the run.
pub fn run_one(plan: &Plan, key: RunKey) -> Result<Row, Error> {
    let wall = Instant::now();
    let over = Overrides {
        source: plan.source.clone(),
        uavs: Some(key.uavs),
        end_s: plan.end_s,
        seed: Some(key.seed),
        policy: Some(key.policy),
        faults: plan.faults.clone(),
    };
    let resolved = scenario::resolve(&plan.file, plan.origin.as_deref(), &over)
        .map_err(|source| Error::Scenario { run: key, source })?;
    let (setup, mut truth) = (resolved.setup, resolved.truth);
    let outcome = run(&setup, &mut truth, &mut Nothing, &mut |_| {})
        .map_err(|source| Error::Run { run: key, source })?;
    let timings = Timings { fire_s: resolved.fire_s, run: outcome.timings, ..Timings::default() };
    let wall_s = wall.elapsed().as_secs_f64();
    let summary =
        Summary::new(&setup, &outcome, truth.horizon_s(), truth.frame_interval_s(), wall_s, timings);
    let json = serde_json::to_value(&summary).map_err(|source| Error::Summary { run: key, source })?;
    let mut values = Vec::new();
    flatten("", &json, &mut values);
    values.extend(derived(&json));
    values.push((WALL_COLUMN.to_owned(), number(wall_s)));
    Ok(Row { scenario: setup.name, key, values })
}

/// Keys of `summary.json` that are not metrics of the run, or differ from run to run.
const SKIPPED: [&str; 8] =
    ["firetrack", "scenario", "seed", "policy", "wall_time_s", "real_time_factor", "timings", "notes"];

fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, String)>) {
    match v {
        Value::Object(map) => {
            for (k, x) in map {
                if prefix.is_empty() && SKIPPED.contains(&k.as_str()) {
                    continue;
                }
                // The configured faults are the sweep's input, not a result.
                if prefix == "faults" && k == "config" {
                    continue;
                }
                let name = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                flatten(&name, x, out);
            }
        }
        Value::Number(n) => out.push((prefix.to_owned(), n.to_string())),
        Value::Bool(b) => out.push((prefix.to_owned(), u8::from(*b).to_string())),
        Value::Null => out.push((prefix.to_owned(), String::new())),
        Value::String(_) | Value::Array(_) => {}
    }
}

fn number(v: f64) -> String {
    if v.is_finite() { v.to_string() } else { String::new() }
}

/// A belief score from `summary.json`'s `prediction`, as the run wrote it.
fn sample(p: &Value) -> Option<Sample> {
    let uavs = p["uavs"]
        .as_array()?
        .iter()
        .map(|u| {
            Some(UavSample {
                id: usize::try_from(u["id"].as_u64()?).ok()?,
                accuracy: u["accuracy"].as_f64()?,
                unpredicted_accuracy: u["unpredicted_accuracy"].as_f64()?,
                points: usize::try_from(u["points"].as_u64()?).ok()?,
                unpredicted_points: usize::try_from(u["unpredicted_points"].as_u64()?).ok()?,
                // Absent from summaries written before the extrapolated twin: not a number.
                extrapolated_accuracy: u["extrapolated_accuracy"].as_f64().unwrap_or(f64::NAN),
                extrapolated_points: u["extrapolated_points"].as_u64().map_or(0, |n| n as usize),
            })
        })
        .collect::<Option<Vec<_>>>()?;
    Some(Sample {
        t_s: p["t_s"].as_f64()?,
        accuracy: p["accuracy"].as_f64()?,
        worst_accuracy: p["worst_accuracy"].as_f64()?,
        unpredicted_accuracy: p["unpredicted_accuracy"].as_f64()?,
        unpredicted_worst_accuracy: p["unpredicted_worst_accuracy"].as_f64()?,
        extrapolated_accuracy: p["extrapolated_accuracy"].as_f64().unwrap_or(f64::NAN),
        extrapolated_worst_accuracy: p["extrapolated_worst_accuracy"].as_f64().unwrap_or(f64::NAN),
        uavs,
    })
}

/// Figures of the lists: belief accuracy from 2000 s, the faults' totals.
fn derived(s: &Value) -> Vec<(String, String)> {
    let samples: Vec<Sample> =
        s["prediction"].as_array().map_or_else(Vec::new, |a| a.iter().filter_map(sample).collect());
    let figures = BeliefFigures::from_2000_s(&samples);
    let figure = |f: fn(&BeliefFigures) -> f64| figures.as_ref().map_or_else(String::new, |b| number(f(b)));
    let f = &s["faults"];
    let sum = |key: &str| f[key].as_array().map_or(0, |a| a.iter().filter_map(Value::as_u64).sum::<u64>());
    let spawned = f["obstacles_ahead"].as_array().cloned().unwrap_or_default();
    let failures = f["uav_failures"].as_array().cloned().unwrap_or_default();
    let after =
        failures.first().and_then(|x| x["freshness_after_mean"].as_f64()).map_or_else(String::new, number);
    vec![
        ("belief_accuracy_from_2000s_mean".into(), figure(|b| b.mean)),
        ("belief_accuracy_from_2000s_worst_uav_mean".into(), figure(|b| b.worst_uav_mean)),
        ("belief_accuracy_from_2000s_lowest".into(), figure(|b| b.lowest)),
        ("belief_accuracy_from_2000s_unpredicted_mean".into(), figure(|b| b.unpredicted_mean)),
        (
            "belief_accuracy_from_2000s_scores_below_unpredicted".into(),
            figures.map_or_else(String::new, |b| b.below_unpredicted.to_string()),
        ),
        ("belief_accuracy_from_2000s_extrapolated_mean".into(), figure(|b| b.extrapolated_mean)),
        (
            "belief_accuracy_from_2000s_scores_below_extrapolated".into(),
            figures.map_or_else(String::new, |b| b.below_extrapolated.to_string()),
        ),
        ("faults.camera_dropout_ticks_total".into(), sum("camera_dropout_ticks").to_string()),
        ("faults.gnss_noised_ticks_total".into(), sum("gnss_noised_ticks").to_string()),
        ("faults.obstacles_ahead_spawned".into(), spawned.len().to_string()),
        (
            "faults.obstacles_ahead_incursions".into(),
            spawned.iter().filter_map(|o| o["incursions"].as_u64()).sum::<u64>().to_string(),
        ),
        ("faults.uavs_failed".into(), failures.len().to_string()),
        ("faults.freshness_after_first_failure_mean".into(), after),
    ]
}

/// A shard's CSV as read back: its header and its complete rows, by run.
struct ShardFile {
    header: Option<String>,
    rows: BTreeMap<(usize, String, u64), String>,
}

/// Reads the rows a shard file holds; a last line cut short (an interrupted write) is dropped,
/// and the file is rewritten without it.
fn read_shard(path: &Path) -> Result<ShardFile, Error> {
    let mut file = ShardFile { header: None, rows: BTreeMap::new() };
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(file),
        Err(e) => return Err(Error::file(path, FileOp::Read, e)),
    };
    let complete = match text.rfind('\n') {
        Some(end) => &text[..=end],
        None => "",
    };
    if complete.len() != text.len() {
        std::fs::write(path, complete).map_err(|e| Error::file(path, FileOp::Rewrite, e))?;
    }
    let mut lines = complete.lines();
    let Some(header) = lines.next() else { return Ok(file) };
    let width = header.split(',').count();
    for (n, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        let bad = || Error::BadRow { path: path.to_owned(), line: n + 2 };
        if fields.len() != width {
            return Err(bad());
        }
        let uavs: usize = fields[2].parse().map_err(|_| bad())?;
        let seed: u64 = fields[3].parse().map_err(|_| bad())?;
        file.rows.insert((uavs, fields[1].to_owned(), seed), line.to_owned());
    }
    file.header = Some(header.to_owned());
    Ok(file)
}

/// What a shard's run did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShardReport {
    /// Runs of the shard.
    pub runs: usize,
    /// Already in its CSV, skipped.
    pub skipped: usize,
    /// Run now.
    pub ran: usize,
}

/// Runs `shard` of `plan` on `jobs` threads into `dir`, appending each finished run's row to the
/// shard's CSV; `done(row)` is called as each finishes.
///
/// # Errors
/// The first run's [`Error`] (the rows of the runs finished before it stay in the file), or a
/// file's.
pub fn run_shard(
    plan: &Plan,
    shard: Shard,
    jobs: usize,
    dir: &Path,
    done: &(dyn Fn(&Row) + Sync),
) -> Result<ShardReport, Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::CreateOut { dir: dir.to_owned(), source })?;
    let path = shard.csv(dir);
    let existing = read_shard(&path)?;
    let mine = shard.pick(&plan.runs());
    let pending: Vec<RunKey> = mine
        .iter()
        .filter(|k| !existing.rows.contains_key(&(k.uavs, k.policy.name().to_owned(), k.seed)))
        .copied()
        .collect();
    let skipped = mine.len() - pending.len();
    let _ = std::fs::remove_file(shard.done(dir));
    let out = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .map_err(|e| Error::file(&path, FileOp::Open, e))?;
    let state = Mutex::new((out, existing.header));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|source| Error::Threads { jobs, source })?;
    pool.install(|| {
        pending.par_iter().try_for_each(|&key| -> Result<(), Error> {
            let row = run_one(plan, key)?;
            let mut guard = state.lock().map_err(|_| Error::ThreadFailed)?;
            let (out, header) = &mut *guard;
            let mut text = String::new();
            match header {
                Some(h) if *h != row.header() => return Err(Error::OtherVersion { path: path.clone() }),
                Some(_) => {}
                None => {
                    let h = row.header();
                    let _ = writeln!(text, "{h}");
                    *header = Some(h);
                }
            }
            let _ = writeln!(text, "{}", row.line());
            out.write_all(text.as_bytes())
                .and_then(|()| out.flush())
                .map_err(|e| Error::file(&path, FileOp::Write, e))?;
            drop(guard);
            done(&row);
            Ok(())
        })
    })?;
    std::fs::write(shard.done(dir), format!("{} runs\n", mine.len()))
        .map_err(|e| Error::file(&shard.done(dir), FileOp::Write, e))?;
    Ok(ShardReport { runs: mine.len(), skipped, ran: pending.len() })
}

/// The shard count `n` of the shard files in `dir`, and whether every shard of it is done.
///
/// # Errors
/// [`Error::NoShards`] when there is none, [`Error::SeveralSplits`] for shards of several
/// counts, or the directory's.
pub fn shard_count(dir: &Path) -> Result<(usize, bool), Error> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::file(dir, FileOp::Read, e))?;
    let mut counts = Vec::new();
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if let Some(rest) = name.strip_prefix("sweep-shard-").and_then(|r| r.strip_suffix(".csv"))
            && let Some((_, n)) = rest.split_once("-of-")
            && let Ok(n) = n.parse::<usize>()
            && !counts.contains(&n)
        {
            counts.push(n);
        }
    }
    match counts[..] {
        [] => Err(Error::NoShards { dir: dir.to_owned() }),
        [n] => Ok((n, (1..=n).all(|i| Shard { index: i, count: n }.done(dir).exists()))),
        _ => Err(Error::SeveralSplits { dir: dir.to_owned(), counts }),
    }
}

/// What a merge wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct Merged {
    /// Rows in `sweep.csv`.
    pub rows: usize,
    /// Files written.
    pub written: Vec<PathBuf>,
    /// Shards not marked done (their rows may be incomplete).
    pub unfinished: Vec<usize>,
}

/// Merges the shards in `dir` into `sweep.csv`, `sweep.md`, `sweep.png` and `sweep.svg`.
///
/// # Errors
/// [`Error`] naming the missing shard or the file that cannot be read or written.
pub fn merge(dir: &Path) -> Result<Merged, Error> {
    let (n, _) = shard_count(dir)?;
    let mut header: Option<String> = None;
    let mut rows: BTreeMap<(String, usize, String, u64), String> = BTreeMap::new();
    let mut unfinished = Vec::new();
    for i in 1..=n {
        let shard = Shard { index: i, count: n };
        let path = shard.csv(dir);
        if !path.exists() {
            return Err(Error::MissingShard { path, shard });
        }
        if !shard.done(dir).exists() {
            unfinished.push(i);
        }
        let file = read_shard(&path)?;
        match (&header, &file.header) {
            (Some(a), Some(b)) if a != b => return Err(Error::ColumnsDiffer { path }),
            (None, Some(b)) => header = Some(b.clone()),
            _ => {}
        }
        for ((uavs, policy, seed), line) in file.rows {
            let scenario = line.split(',').next().unwrap_or("").to_owned();
            rows.insert((scenario, uavs, policy, seed), line);
        }
    }
    let header = header.ok_or_else(|| Error::NoRows { dir: dir.to_owned() })?;
    let mut csv = format!("{header}\n");
    for line in rows.values() {
        csv.push_str(line);
        csv.push('\n');
    }
    let columns: Vec<&str> = header.split(',').collect();
    let table: Vec<Vec<&str>> = rows.values().map(|l| l.split(',').collect()).collect();
    let mut written = Vec::new();
    let write = |name: &str, bytes: &[u8], written: &mut Vec<PathBuf>| -> Result<(), Error> {
        let path = dir.join(name);
        let tmp = dir.join(format!(".{name}.tmp"));
        std::fs::write(&tmp, bytes)
            .and_then(|()| std::fs::rename(&tmp, &path))
            .map_err(|e| Error::file(&path, FileOp::Write, e))?;
        written.push(path);
        Ok(())
    };
    write("sweep.csv", csv.as_bytes(), &mut written)?;
    write("sweep.md", markdown(&columns, &table).as_bytes(), &mut written)?;
    for format in [crate::plot::Format::Png, crate::plot::Format::Svg] {
        let bytes = freshness_plot(&columns, &table, format).map_err(Error::Plot)?;
        let name = if format == crate::plot::Format::Png { "sweep.png" } else { "sweep.svg" };
        write(name, &bytes, &mut written)?;
    }
    Ok(Merged { rows: rows.len(), written, unfinished })
}

/// The table's metrics: column, heading, scale (100 for shares shown as %), digits.
const TABLE: [(&str, &str, f64, usize); 10] = [
    ("front_freshness.mean", "front freshness, %", 100.0, 1),
    ("belief_accuracy_from_2000s_mean", "belief accuracy from 2000 s, %", 100.0, 1),
    ("belief_accuracy_from_2000s_worst_uav_mean", "worst UAV's belief accuracy from 2000 s, %", 100.0, 1),
    ("min_separation_m", "min separation, m", 1.0, 0),
    ("obstacle_incursions", "avoidable obstacle incursions", 1.0, 0),
    ("obstacle_incursions_unavoidable", "unavoidable obstacle incursions", 1.0, 0),
    ("no_fire_in_view_share", "no fire in view, %", 100.0, 1),
    ("non_finite_controls", "non-finite controls", 1.0, 0),
    ("faults.freshness_after_first_failure_mean", "freshness after a failure, %", 100.0, 1),
    (WALL_COLUMN, "wall time, s", 1.0, 1),
];

/// A row of `sweep.csv`, split into its fields.
type CsvRow<'a> = Vec<&'a str>;
/// The rows of one policy and team size.
type Group<'a> = ((String, usize), Vec<&'a CsvRow<'a>>);

/// Rows grouped by (policy, uavs), sorted by team size, then policy.
fn groups<'a>(columns: &[&str], table: &'a [CsvRow<'a>]) -> Vec<Group<'a>> {
    let (pi, ui) = (columns.iter().position(|c| *c == "policy"), columns.iter().position(|c| *c == "uavs"));
    let mut out: Vec<Group<'a>> = Vec::new();
    for row in table {
        let policy = pi.and_then(|i| row.get(i)).copied().unwrap_or("").to_owned();
        let uavs = ui.and_then(|i| row.get(i)).and_then(|u| u.parse().ok()).unwrap_or(0);
        match out.iter_mut().find(|(k, _)| k.0 == policy && k.1 == uavs) {
            Some((_, rows)) => rows.push(row),
            None => out.push(((policy, uavs), vec![row])),
        }
    }
    out.sort_by(|a, b| (a.0.1, &a.0.0).cmp(&(b.0.1, &b.0.0)));
    out
}

fn values(columns: &[&str], rows: &[&Vec<&str>], column: &str) -> Vec<f64> {
    let Some(i) = columns.iter().position(|c| *c == column) else { return Vec::new() };
    rows.iter().filter_map(|r| r.get(i).and_then(|v| v.parse::<f64>().ok())).collect()
}

/// `sweep.md`: per policy and team size, mean, min and max of each metric.
fn markdown(columns: &[&str], table: &[Vec<&str>]) -> String {
    let mut s = String::from("| policy | UAVs | runs |");
    for (_, head, _, _) in TABLE {
        let _ = write!(s, " {head}: mean (min – max) |");
    }
    s.push_str("\n| --- | --- | --- |");
    s.push_str(&" --- |".repeat(TABLE.len()));
    s.push('\n');
    for ((policy, uavs), rows) in groups(columns, table) {
        let _ = write!(s, "| {policy} | {uavs} | {} |", rows.len());
        for (column, _, scale, digits) in TABLE {
            let v = values(columns, &rows, column);
            if v.is_empty() {
                s.push_str(" – |");
                continue;
            }
            let mean = v.iter().sum::<f64>() / v.len() as f64 * scale;
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min) * scale;
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max) * scale;
            let _ = write!(s, " {mean:.digits$} ({lo:.digits$} – {hi:.digits$}) |");
        }
        s.push('\n');
    }
    s
}

/// Front freshness by seed, one series per policy and team size.
fn freshness_plot(
    columns: &[&str],
    table: &[Vec<&str>],
    format: crate::plot::Format,
) -> Result<Vec<u8>, crate::plot::Error> {
    use crate::plot::lines::{self, LineOptions, Series};
    let series: Vec<Series> = groups(columns, table)
        .into_iter()
        .map(|((policy, uavs), rows)| {
            let seeds = values(columns, &rows, "seed");
            let fresh = values(columns, &rows, "front_freshness.mean");
            Series {
                label: format!("{policy}, {uavs} UAVs"),
                points: seeds.into_iter().zip(fresh).map(|(s, f)| (s, 100.0 * f)).collect(),
            }
        })
        .collect();
    let options = LineOptions {
        format,
        x_label: "seed".into(),
        y_label: "front freshness, mean, %".into(),
        ..LineOptions::new("front freshness per run")
    };
    lines::lines(&series, &options)
}

/// The plan's scenario from `--scenario NAME` (flown as the built-in is,
/// [`scenario::builtin_defaults`]) or `--config FILE`.
///
/// # Errors
/// The scenario file's [`scenario::Error`], or an unknown name's.
pub fn scenario(
    name: Option<&str>,
    config: Option<&Path>,
) -> Result<(ScenarioFile, Option<PathBuf>, Option<Source>), scenario::Error> {
    match (name, config) {
        (_, Some(path)) => {
            let file = scenario::load(path)?;
            Ok((file, Some(path.to_path_buf()), name.map(|n| Source::Builtin(n.to_owned()))))
        }
        (_, None) => {
            let n = name.unwrap_or("three-zones");
            Ok((scenario::builtin_defaults(n)?, None, Some(Source::Builtin(n.to_owned()))))
        }
    }
}

/// A sweep flag's value that does not parse: `FLAG `VALUE`: why`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ArgError {
    /// The flag (`--seeds`).
    pub flag: &'static str,
    /// Its value as given.
    pub text: String,
    /// What is wrong with it, naming the bad part.
    pub why: String,
}

impl ArgError {
    fn new(flag: &'static str, text: &str, why: &str) -> Self {
        Self { flag, text: text.to_owned(), why: why.to_owned() }
    }
}

impl fmt::Display for ArgError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} `{}`: {}", self.flag, self.text, self.why)
    }
}

impl std::error::Error for ArgError {}

/// What a sweep did to a file that failed, as its message says it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileOp {
    /// Read a shard's CSV or the sweep's directory.
    Read,
    /// Rewrite a shard's CSV without its cut-off last line.
    Rewrite,
    /// Open a shard's CSV to append to it.
    Open,
    /// Write a row, a marker or a merged file.
    Write,
}

impl fmt::Display for FileOp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Read => "read",
            Self::Rewrite => "rewrite",
            Self::Open => "open",
            Self::Write => "write",
        })
    }
}

/// Why a sweep's run, shard or merge failed: one line naming the run, the file or the flag.
#[derive(Debug)]
pub enum Error {
    /// A run's scenario did not resolve.
    Scenario {
        /// The run.
        run: RunKey,
        /// Why.
        source: scenario::Error,
    },
    /// A run stopped.
    Run {
        /// The run.
        run: RunKey,
        /// Why.
        source: crate::sim::Error,
    },
    /// A run's summary did not serialise (not expected).
    Summary {
        /// The run.
        run: RunKey,
        /// The serialiser's error.
        source: serde_json::Error,
    },
    /// A file or directory could not be read or written.
    File {
        /// The file.
        path: PathBuf,
        /// What was done to it.
        op: FileOp,
        /// What the system said.
        source: std::io::Error,
    },
    /// The `--out` directory could not be created.
    CreateOut {
        /// The directory.
        dir: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// A shard's CSV holds a line that is not a row of this sweep.
    BadRow {
        /// The CSV.
        path: PathBuf,
        /// The line, from 1.
        line: usize,
    },
    /// The thread pool did not start.
    Threads {
        /// Threads asked for (`--jobs`).
        jobs: usize,
        /// The pool's error.
        source: rayon::ThreadPoolBuildError,
    },
    /// A sweep thread panicked while it held the shard's file.
    ThreadFailed,
    /// A shard's CSV has another version's columns.
    OtherVersion {
        /// The CSV.
        path: PathBuf,
    },
    /// The directory holds no shard.
    NoShards {
        /// The directory.
        dir: PathBuf,
    },
    /// The directory holds shards of several splits.
    SeveralSplits {
        /// The directory.
        dir: PathBuf,
        /// The shard counts found.
        counts: Vec<usize>,
    },
    /// A shard of the split is missing.
    MissingShard {
        /// Its CSV.
        path: PathBuf,
        /// The shard.
        shard: Shard,
    },
    /// A shard's columns differ from the first shard's.
    ColumnsDiffer {
        /// Its CSV.
        path: PathBuf,
    },
    /// No shard holds a row.
    NoRows {
        /// The directory.
        dir: PathBuf,
    },
    /// The sweep's plot could not be drawn.
    Plot(crate::plot::Error),
}

impl Error {
    fn file(path: &Path, op: FileOp, source: std::io::Error) -> Self {
        Self::File { path: path.to_owned(), op, source }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let run = |f: &mut fmt::Formatter<'_>, k: &RunKey| {
            write!(f, "{} with {} UAV(s), seed {}: ", k.policy.name(), k.uavs, k.seed)
        };
        match self {
            Self::Scenario { run: k, source } => run(f, k).and_then(|()| write!(f, "{source}")),
            Self::Run { run: k, source } => run(f, k).and_then(|()| write!(f, "{source}")),
            Self::Summary { run: k, source } => run(f, k).and_then(|()| write!(f, "{source}")),
            Self::File { path, op, source } => write!(f, "{}: cannot {op}: {source}", path.display()),
            Self::CreateOut { dir, source } => write!(f, "--out {}: cannot create: {source}", dir.display()),
            Self::BadRow { path, line } => {
                write!(f, "{}:{line}: not a row of this sweep's CSV", path.display())
            }
            Self::Threads { jobs, source } => write!(f, "--jobs {jobs}: cannot start the threads: {source}"),
            Self::ThreadFailed => f.write_str("a sweep thread failed"),
            Self::OtherVersion { path } => write!(
                f,
                "{}: its columns are not this version's; move it away to start the shard afresh",
                path.display()
            ),
            Self::NoShards { dir } => write!(f, "{}: holds no sweep-shard-I-of-N.csv", dir.display()),
            Self::SeveralSplits { dir, counts } => {
                write!(f, "{}: holds shards of several splits ({counts:?}); keep one", dir.display())
            }
            Self::MissingShard { path, shard } => write!(
                f,
                "{}: missing; run the sweep with --shard {}/{} first",
                path.display(),
                shard.index,
                shard.count
            ),
            Self::ColumnsDiffer { path } => {
                write!(f, "{}: its columns differ from shard 1's", path.display())
            }
            Self::NoRows { dir } => write!(f, "{}: the shards hold no rows", dir.display()),
            Self::Plot(e) => write!(f, "sweep plot: {e}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Scenario { source, .. } => Some(source),
            Self::Run { source, .. } => Some(source),
            Self::Summary { source, .. } => Some(source),
            Self::File { source, .. } | Self::CreateOut { source, .. } => Some(source),
            Self::Threads { source, .. } => Some(source),
            Self::Plot(e) => Some(e),
            Self::BadRow { .. }
            | Self::ThreadFailed
            | Self::OtherVersion { .. }
            | Self::NoShards { .. }
            | Self::SeveralSplits { .. }
            | Self::MissingShard { .. }
            | Self::ColumnsDiffer { .. }
            | Self::NoRows { .. } => None,
        }
    }
}
