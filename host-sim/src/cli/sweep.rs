//! `firetrack sweep`: run a scenario over policies × team sizes × seeds in parallel (or one
//! shard of it), and merge the shards into `sweep.csv`, `sweep.md` and a plot.

use std::path::PathBuf;

use clap::{Args, Subcommand};

use firetrack_sim::scenario;
use firetrack_sim::sweep::{self, Plan, Row, Shard};

use super::fire::{ScenarioArg, in_place};

const EXAMPLES: &str = "\
Examples:
  firetrack sweep --scenario three-zones --policies firetrack,greedy --seeds 1..100 --uavs 2,3 --out sweep/
  firetrack sweep --config mission.toml --faults faults.toml --seeds 1,2,5 --out sweep/
  firetrack sweep --scenario three-zones --seeds 1..100 --shard 3/8 --out sweep/   # on machine 3 of 8
  firetrack sweep merge sweep/";

/// Options of `sweep`.
#[derive(Args, Debug)]
#[command(after_help = EXAMPLES, args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    command: Option<SweepCommand>,
    #[command(flatten)]
    run: RunArgs,
}

/// `--scenario`'s help in `sweep`.
const SCENARIO_HELP: &str = "Built-in scenario, flown without --config as `firetrack scenario show NAME` \
    prints it [default, without --config: three-zones]";

/// `sweep merge`.
#[derive(Subcommand, Debug)]
enum SweepCommand {
    /// Merge the shards in DIR into sweep.csv, sweep.md, sweep.png and sweep.svg (done
    /// automatically when the last shard finishes).
    Merge {
        /// The sweep's --out directory.
        dir: PathBuf,
    },
}

#[derive(Args, Debug)]
#[command(mut_args(in_place("scenario", |a| a.help(SCENARIO_HELP))))]
struct RunArgs {
    /// The built-in scenario.
    #[command(flatten)]
    scenario: ScenarioArg,
    /// Scenario file (TOML, as `firetrack scenario show` prints); --scenario replaces its fire.
    #[arg(long, value_name = "FILE.toml")]
    config: Option<PathBuf>,
    /// Faults file (only a `[faults]` table), in place of the scenario's faults.
    #[arg(long, value_name = "FILE.toml")]
    faults: Option<PathBuf>,
    /// Policies, comma-separated: firetrack, literal, greedy, loiter.
    #[arg(long, value_name = "A,B", default_value = "firetrack")]
    policies: String,
    /// Seeds: inclusive ranges and single seeds, comma-separated (1..100, 1,2,5, 1..3,10).
    #[arg(long, value_name = "SEEDS", default_value = "1")]
    seeds: String,
    /// Team sizes, comma-separated (1 to 8).
    #[arg(long, value_name = "N,M", default_value = "2")]
    uavs: String,
    /// Last tick of every run, s [default: the scenario's].
    #[arg(long = "end-s", value_name = "SECONDS")]
    end_s: Option<String>,
    /// Run only shard I of N of the run list (a deterministic partition).
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Runs at once [default: the machine's cores].
    #[arg(long, value_name = "N")]
    jobs: Option<String>,
    /// Directory for the shard CSVs and the merged results (created if missing).
    #[arg(long, value_name = "DIR", default_value = "firetrack-sweep")]
    out: PathBuf,
    /// No progress line.
    #[arg(long)]
    quiet: bool,
}

/// Runs `sweep`.
pub fn run(args: SweepArgs) -> Result<(), String> {
    if let Some(SweepCommand::Merge { dir }) = args.command {
        return merge(&dir);
    }
    let a = args.run;
    let policies = sweep::parse_policies(&a.policies).map_err(|e| e.to_string())?;
    let seeds = sweep::parse_seeds(&a.seeds).map_err(|e| e.to_string())?;
    let uavs = sweep::parse_uavs(&a.uavs).map_err(|e| e.to_string())?;
    let shard = a
        .shard
        .as_deref()
        .map(sweep::parse_shard)
        .transpose()
        .map_err(|e| e.to_string())?
        .unwrap_or(Shard::ALL);
    let end_s = a
        .end_s
        .as_deref()
        .map(|t| match t.trim().parse::<f64>() {
            Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
            _ => Err(format!("--end-s `{t}`: expected a time >= 0 s")),
        })
        .transpose()?;
    let jobs = match a.jobs.as_deref() {
        None => std::thread::available_parallelism().map_or(1, std::num::NonZero::get),
        Some(j) => match j.trim().parse::<usize>() {
            Ok(n) if n >= 1 => n,
            _ => return Err(format!("--jobs `{j}`: expected a whole number of at least 1")),
        },
    };
    if a.out.exists() && !a.out.is_dir() {
        return Err(format!("--out {}: is not a directory", a.out.display()));
    }
    let faults = a.faults.as_deref().map(scenario::load_faults).transpose().map_err(|e| e.to_string())?;
    let (file, origin, source) =
        sweep::scenario(a.scenario.name.as_deref(), a.config.as_deref()).map_err(|e| e.to_string())?;
    let plan = Plan { file, origin, source, policies, seeds, uavs, end_s, faults };

    let total = shard.pick(&plan.runs()).len() as u64;
    let bar = super::progress_bar(a.quiet, total, 4, "sweep [{wide_bar}] {pos}/{len} runs {msg} {eta} left");
    let done = |row: &Row| {
        bar.inc(1);
        bar.set_message(format!(
            "(last: {} {} UAVs seed {})",
            row.key.policy.name(),
            row.key.uavs,
            row.key.seed
        ));
    };
    let report = sweep::run_shard(&plan, shard, jobs, &a.out, &done);
    bar.finish_and_clear();
    let report = report.map_err(|e| e.to_string())?;
    println!(
        "shard {}/{}: {} runs, {} already in {}, {} run now on {jobs} thread(s)",
        shard.index,
        shard.count,
        report.runs,
        report.skipped,
        shard.csv(&a.out).display(),
        report.ran
    );
    match sweep::shard_count(&a.out).map_err(|e| e.to_string())? {
        (n, true) if n == shard.count => merge(&a.out),
        _ => {
            println!(
                "other shards are not finished; `firetrack sweep merge {}` when they are",
                a.out.display()
            );
            Ok(())
        }
    }
}

fn merge(dir: &std::path::Path) -> Result<(), String> {
    let merged = sweep::merge(dir).map_err(|e| e.to_string())?;
    if !merged.unfinished.is_empty() {
        println!("note: shard(s) {:?} have not finished; their rows so far are merged", merged.unfinished);
    }
    println!("merged {} runs", merged.rows);
    for p in &merged.written {
        println!("wrote {}", p.display());
    }
    Ok(())
}
