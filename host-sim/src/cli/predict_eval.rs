//! `firetrack predict-eval`: the predictor's accuracy under full observation against its
//! baselines (see `firetrack_sim::predict_eval`), written as `prediction.json` and
//! `prediction-error.png`.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;
use firetrack_core::config::{Config, PredictorKind};
use firetrack_core::tracker::TRAIN_BUDGET;

use firetrack_sim::fire::scenario::Scenario;
use firetrack_sim::fire::{asc, fronts};
use firetrack_sim::plot::lines::{self, LineOptions, Series};
use firetrack_sim::plot::{Format, format_time_s};
use firetrack_sim::predict_eval::{self, Evaluation, Report, TrainRecord, Truth};

use super::fire::{SourceArgs, in_place};
use super::output::{NewDir, Staged, commit_all};

/// The JSON report's file name in `--out`.
pub const JSON_NAME: &str = "prediction.json";
/// The chart's file name in `--out`.
pub const PLOT_NAME: &str = "prediction-error.png";
/// Times of the table printed at the end, s (those evaluated).
const TABLE_TIMES: [f64; 6] = [1000.0, 2000.0, 3000.0, 6000.0, 12_000.0, 18_000.0];

const EXAMPLES: &str = "\
Examples:
  firetrack predict-eval --scenario three-zones --out eval/three-zones
  firetrack predict-eval --fire tests/data/fires/ff_three_zones_fm1.asc --out eval/forefire
  firetrack predict-eval --fronts fronts.csv.gz --out eval/replay --config tuned.toml --seed 7
  firetrack predict-eval --scenario three-zones --end-s 2500 --out eval/short";

/// `--scenario`'s help in `predict-eval`.
const SCENARIO_HELP: &str = "Built-in scenario to generate and replay (see `firetrack fire scenarios`)";
/// `--fire`'s help in `predict-eval`: its contours are taken every Δk, not every 10 s.
const FIRE_HELP: &str =
    "Arrival-time raster to replay (ESRI ASCII grid, .asc); fronts are contoured every Δk";
/// `--fronts`'s help in `predict-eval`.
const FRONTS_HELP: &str =
    "Fronts CSV to replay (.csv or .csv.gz); it needs a frame at every Δk (10 s by default)";

/// Options of `predict-eval`.
#[derive(Args, Debug)]
#[command(mut_group("source", |g| g.required(true)))]
#[command(after_help = EXAMPLES)]
#[command(mut_args(in_place("scenario", |a| a.help(SCENARIO_HELP))))]
#[command(mut_args(in_place("fire", |a| a.help(FIRE_HELP))))]
#[command(mut_args(in_place("fronts", |a| a.help(FRONTS_HELP))))]
pub struct PredictEvalArgs {
    /// The fire to replay: a built-in scenario, a raster or fronts, exactly one.
    #[command(flatten)]
    source: SourceArgs,
    /// Directory to write prediction.json and prediction-error.png into (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Flight-computer configuration (TOML; missing fields take their defaults): its `map`
    /// and `predictor` sections are used.
    #[arg(long, value_name = "FILE.toml")]
    config: Option<PathBuf>,
    /// Seed of the predictor's network and shuffles.
    #[arg(long, value_name = "N", default_value_t = 1)]
    seed: u64,
    /// Replay up to this time, s [default: the end of the fire].
    #[arg(long, value_name = "SECONDS", value_parser = parse_time)]
    end_s: Option<f64>,
    /// First evaluation, s.
    #[arg(long, value_name = "SECONDS", default_value_t = 600)]
    eval_from_s: u32,
    /// Time between evaluations, s.
    #[arg(long, value_name = "SECONDS", default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..))]
    eval_every_s: u32,
    /// Sample gradients of training per 1 s tick (the tracker's budget).
    #[arg(long, value_name = "N", default_value_t = TRAIN_BUDGET, value_parser = clap::value_parser!(u32).range(1..))]
    train_budget: u32,
    /// Print only the final summary, not the retrainings.
    #[arg(long)]
    quiet: bool,
}

fn parse_time(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("expected a time >= 0 s, found `{}`", text.trim())),
    }
}

/// Runs `predict-eval`.
pub fn run(args: PredictEvalArgs) -> Result<(), String> {
    // Outputs and configuration first, so that a typo costs nothing; the directory is made
    // only once the fire and the options are known good, and removed again if the run fails.
    NewDir::check("--out", &args.out)?;
    let config = match &args.config {
        Some(path) => firetrack_sim::config::load(path).map_err(|e| e.to_string())?,
        None => Config::default(),
    };
    let mut truth = load_truth(&args)?;

    let options = predict_eval::Options {
        config,
        seed: args.seed,
        end_s: args.end_s,
        eval_from_s: args.eval_from_s,
        eval_every_s: args.eval_every_s,
        train_budget: args.train_budget,
        ..predict_eval::Options::default()
    };
    predict_eval::check(&truth, &options).map_err(|e| e.to_string())?;
    let dir = NewDir::create("--out", &args.out)?;
    let json = Staged::new("--out", &args.out.join(JSON_NAME))?;
    let png = Staged::new("--out", &args.out.join(PLOT_NAME))?;
    let quiet = args.quiet;
    // Periodic retrainings (every `predictor.retrain_every_s`) are many: one line for them.
    let report = predict_eval::run(&mut truth, &options, |r| {
        if !quiet && r.trigger != "periodic" {
            println!("{}", train_line(r));
        }
    })
    .map_err(|e| e.to_string())?;
    let periodic: Vec<&TrainRecord> = report.train.iter().filter(|r| r.trigger == "periodic").collect();
    if !quiet && !periodic.is_empty() {
        let count = |end: &str| periodic.iter().filter(|r| r.end == end).count();
        println!(
            "periodic retrainings (every {} s): {}, {} swapped in, {} with too few pairs, {:.0} ms wall in all",
            format_time_s(periodic.first().map_or(0.0, |r| r.trigger_value)),
            periodic.len(),
            periodic.iter().filter(|r| r.swapped).count(),
            count("too_few_pairs"),
            periodic.iter().map(|r| r.wall_ms).sum::<f64>()
        );
    }
    if report.evaluations.is_empty() {
        return Err(format!(
            "{}: nothing evaluated: the replay ends at {} s, before the first evaluation at {} s",
            truth.name(),
            format_time_s(report.end_s),
            args.eval_from_s
        ));
    }

    let text = serde_json::to_vec_pretty(&report).map_err(|e| json.failed(&e))?;
    json.write_bytes(&text)?;
    let chart = error_chart(&report).map_err(|e| png.failed(&e))?;
    png.write_bytes(&chart)?;
    let written = [json.dest().display().to_string(), png.dest().display().to_string()];
    commit_all(vec![json, png])?;
    dir.keep();
    print!("{}", summary_text(&report));
    for w in written {
        println!("wrote {w}");
    }
    Ok(())
}

fn load_truth(args: &PredictEvalArgs) -> Result<Truth, String> {
    let source = &args.source;
    if let Some(name) = &source.scenario.name {
        let s = Scenario::builtin(name).ok_or_else(|| format!("--scenario {name}: no such scenario"))?;
        let raster = s.generate().map_err(|e| format!("--scenario {name}: {e}"))?;
        return Truth::from_raster(&raster, Some(s.horizon_s), &format!("scenario {name}"))
            .map_err(|e| e.to_string());
    }
    if let Some(path) = &source.fire {
        let raster = asc::read_path(path).map_err(|e| e.to_string())?;
        return Truth::from_raster(&raster, None, &path.display().to_string()).map_err(|e| e.to_string());
    }
    if let Some(path) = &source.fronts {
        let frames = fronts::read_path(path).map_err(|e| e.to_string())?;
        return Truth::from_fronts(frames, &path.display().to_string()).map_err(|e| e.to_string());
    }
    Err("predict-eval: give one of --scenario, --fire or --fronts".to_owned())
}

fn train_line(r: &TrainRecord) -> String {
    let why = match r.trigger.as_str() {
        "schedule" => format!("scheduled {} s", format_time_s(r.trigger_value)),
        "disagreement" => format!("disagreement {:.1} m", r.trigger_value),
        other => other.to_owned(),
    };
    let how = if r.end == "completed" { format!("{} epochs", r.epochs) } else { r.end.replace('_', " ") };
    let metres = |v: f32| if v.is_finite() { format!("{v:.1}") } else { "-".to_owned() };
    format!(
        "retrain {:>6} s ({why}): {} pairs, held-back error {} -> {} m, {}, {how}, {:.0} ms wall, ended {} s",
        format_time_s(r.t_s),
        r.pairs,
        metres(r.loss_before_m),
        metres(r.loss_after_m),
        if r.swapped { "swapped in" } else { "kept the old network" },
        r.wall_ms,
        format_time_s(r.finished_s)
    )
}

fn pct(v: f64) -> String {
    if v.is_finite() { format!("{:.2}", 100.0 * v) } else { "-".to_owned() }
}

/// What the table (short) and the chart (long) call the predictor under test.
fn predictor_label(kind: PredictorKind) -> (&'static str, &'static str) {
    match kind {
        PredictorKind::Network => ("network", "network"),
        PredictorKind::Extrapolation => ("on board", "on-board extrapolation"),
    }
}

fn summary_text(report: &Report) -> String {
    let mut out = String::new();
    let (name, _) = predictor_label(report.predictor);
    let _ = writeln!(
        out,
        "{}: {} evaluations, {} … {} s; {} retrainings; accuracy (%), Δp = {} s ahead:",
        report.fire,
        report.evaluations.len(),
        report.evaluations.first().map_or_else(String::new, |e| format_time_s(e.t_s)),
        report.evaluations.last().map_or_else(String::new, |e| format_time_s(e.t_s)),
        report.train.len(),
        report.span_s
    );
    let _ = writeln!(
        out,
        "  {:>8}  {:>8}  {:>11}  {:>9}  {:>13}  {:>7}",
        "t (s)", name, "persistence", "expansion", "extrapolation", "points"
    );
    let row = |e: &Evaluation| {
        format!(
            "  {:>8}  {:>8}  {:>11}  {:>9}  {:>13}  {:>7}\n",
            format_time_s(e.t_s),
            pct(e.accuracy),
            pct(e.persistence_accuracy),
            pct(e.expansion_accuracy),
            pct(e.extrapolation_accuracy),
            e.points
        )
    };
    let mut shown = Vec::new();
    for t in TABLE_TIMES.iter().copied().chain(report.evaluations.last().map(|e| e.t_s)) {
        if let Some(e) = report.evaluations.iter().find(|e| (e.t_s - t).abs() < 0.5)
            && !shown.contains(&e.t_s.to_bits())
        {
            shown.push(e.t_s.to_bits());
            out.push_str(&row(e));
        }
    }
    let s = &report.summary;
    let m = &s.mean_error;
    let _ = writeln!(
        out,
        "  mean error from {} s ({} evaluations): {name} {:.4}, persistence {:.4}, expansion {:.4}, extrapolation {:.4}",
        format_time_s(s.from_s),
        s.evaluations,
        m.nn,
        m.persistence,
        m.expansion,
        m.extrapolation
    );
    let _ = writeln!(
        out,
        "  {name} / persistence {:.3} (target <= 0.3), extrapolation / persistence {:.3}, {name} / extrapolation {:.3}",
        s.nn_over_persistence, s.extrapolation_over_persistence, s.nn_over_extrapolation
    );
    let show = |v: Option<f64>| v.map_or_else(|| "not evaluated".to_owned(), |a| format!("{} %", pct(a)));
    let _ = writeln!(
        out,
        "  {name} at 2000 s {} (target >= 95 %), lowest from 3000 s {} (target >= 97 %): targets {}",
        show(s.nn_accuracy_at_2000_s),
        show(s.nn_min_accuracy_from_3000_s),
        if s.targets_met { "met" } else { "NOT met" }
    );
    out
}

/// Chart 1 of the dissertation: prediction error (1 − accuracy) over time, log scale.
fn error_chart(report: &Report) -> Result<Vec<u8>, firetrack_sim::plot::Error> {
    let series = |label: &str, f: &dyn Fn(&Evaluation) -> f64| Series {
        label: label.to_owned(),
        points: report.evaluations.iter().map(|e| (e.t_s, 1.0 - f(e))).collect(),
    };
    let all = [
        series(predictor_label(report.predictor).1, &|e| e.accuracy),
        series("persistence", &|e| e.persistence_accuracy),
        series("constant-rate expansion", &|e| e.expansion_accuracy),
        series("last-displacement extrapolation", &|e| e.extrapolation_accuracy),
    ];
    let options = LineOptions {
        format: Format::Png,
        size_px: (1100, 650),
        title: format!("{}: prediction error {} s ahead", report.fire, report.span_s),
        x_label: "time since ignition (s)".to_owned(),
        y_label: "area(pred Δ true) / area(true)".to_owned(),
        log_y: true,
    };
    lines::lines(&all, &options)
}
