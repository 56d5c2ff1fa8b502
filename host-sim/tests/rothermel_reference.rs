//! Our Rothermel implementation against Behave (BehavePlus's C++ core, through pyrothermel),
//! on every row of `tests/data/rothermel_reference.csv` (see `tests/data/README.md`).
//!
//! Each of head, back and flank rate, L/W, fireline intensity and flame length must agree
//! within 2 % relative. A small absolute floor covers values printed with few digits:
//! `|ours − behave| ≤ max(2 % · |behave|, floor)` with floors of 1·10⁻⁶ m/s for rates (the
//! CSV prints six decimals), 0.005 for L/W (four decimals), 0.005 kW/m for intensity (two
//! decimals) and 0.0005 m for flame length (three decimals) — each half a unit of the last
//! printed digit.
//!
//! The `wind_limited` flag must match too, except within 2 % of the limit: on one row (FM8,
//! 4 m/s midflame, 30 % slope) the CSV says "limited" while Behave's own rates there are the
//! unlimited ones (ours match them to 0.01 %, with an effective wind at 98.9 % of the limit), so
//! the flag was evidently set with a tolerance.

use firetrack_sim::fire::fuel::{FuelModel, Moisture};
use firetrack_sim::fire::rothermel::{Conditions, Fuelbed, WindHeight};

const REL_TOL: f64 = 0.02;

struct Row {
    line: usize,
    code: String,
    number: u16,
    height: WindHeight,
    wind_m_s: f64,
    slope_percent: f64,
    wind_dir_from_upslope_deg: f64,
    moisture: Moisture,
    depth_m: f64,
    midflame_m_s: f64,
    head_m_s: f64,
    back_m_s: f64,
    flank_m_s: f64,
    lw: f64,
    intensity_kw_m: f64,
    flame_m: f64,
    wind_limited: bool,
}

fn read_rows() -> Vec<Row> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/rothermel_reference.csv");
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines().enumerate();
    let (_, header) = lines.next().expect("header");
    let names: Vec<&str> = header.split(',').collect();
    let col =
        |name: &str| names.iter().position(|n| *n == name).unwrap_or_else(|| panic!("no column {name}"));
    let c = [
        "fuel_code",
        "fuel_model_number",
        "wind_height",
        "wind_speed_m_s",
        "slope_percent",
        "wind_dir_from_upslope_deg",
        "m_1h_pct",
        "m_10h_pct",
        "m_100h_pct",
        "m_live_herb_pct",
        "m_live_woody_pct",
        "fuel_bed_depth_m",
        "behave_midflame_wind_m_s",
        "behave_ros_head_m_s",
        "behave_ros_back_m_s",
        "behave_ros_flank_m_s",
        "behave_lw_ratio",
        "behave_fireline_intensity_kW_m",
        "behave_flame_length_m",
        "wind_limited",
    ]
    .map(col);
    lines
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            let f: Vec<&str> = l.split(',').collect();
            let num = |k: usize| -> f64 {
                f[c[k]].trim().parse().unwrap_or_else(|e| panic!("line {}: column {k}: {e}", i + 1))
            };
            Row {
                line: i + 1,
                code: f[c[0]].to_owned(),
                number: num(1) as u16,
                height: match f[c[2]] {
                    "midflame" => WindHeight::Midflame,
                    "20ft" => WindHeight::TwentyFoot,
                    other => panic!("line {}: wind_height {other:?}", i + 1),
                },
                wind_m_s: num(3),
                slope_percent: num(4),
                wind_dir_from_upslope_deg: num(5),
                moisture: Moisture {
                    dead_1h: num(6) / 100.0,
                    dead_10h: num(7) / 100.0,
                    dead_100h: num(8) / 100.0,
                    live_herb: num(9) / 100.0,
                    live_woody: num(10) / 100.0,
                },
                depth_m: num(11),
                midflame_m_s: num(12),
                head_m_s: num(13),
                back_m_s: num(14),
                flank_m_s: num(15),
                lw: num(16),
                intensity_kw_m: num(17),
                flame_m: num(18),
                wind_limited: num(19) != 0.0,
            }
        })
        .collect()
}

#[test]
fn every_row_matches_behave_within_two_percent() {
    let rows = read_rows();
    assert_eq!(rows.len(), 192, "the reference has 192 rows");
    // (column, floor, worst relative error, its line)
    let mut worst = [
        ("ros_head_m_s", 1e-6, 0.0, 0),
        ("ros_back_m_s", 1e-6, 0.0, 0),
        ("ros_flank_m_s", 1e-6, 0.0, 0),
        ("lw_ratio", 0.005, 0.0, 0),
        ("fireline_intensity_kw_m", 0.005, 0.0, 0),
        ("flame_length_m", 0.0005, 0.0, 0),
        ("midflame_wind_m_s", 0.00005, 0.0, 0),
    ];
    let mut failures = Vec::new();
    for r in &rows {
        let fuel = FuelModel::by_code(&r.code).unwrap_or_else(|e| panic!("line {}: {e}", r.line));
        assert_eq!(fuel.number, r.number, "line {}", r.line);
        assert!((fuel.depth_m - r.depth_m).abs() < 1e-4, "line {}: depth", r.line);
        let upslope_rad = 0.3;
        let conditions = Conditions {
            wind_m_s: r.wind_m_s,
            wind_height: r.height,
            wind_toward_rad: upslope_rad + r.wind_dir_from_upslope_deg.to_radians(),
            slope: r.slope_percent / 100.0,
            upslope_rad,
        };
        let bed = Fuelbed::new(fuel, &r.moisture).unwrap_or_else(|e| panic!("line {}: {e}", r.line));
        let f = bed.fire(&conditions).unwrap_or_else(|e| panic!("line {}: {e}", r.line));
        let pairs = [
            (f.ros_head_m_s, r.head_m_s),
            (f.ros_back_m_s, r.back_m_s),
            (f.ros_flank_m_s, r.flank_m_s),
            (f.lw_ratio, r.lw),
            (f.fireline_intensity_kw_m, r.intensity_kw_m),
            (f.flame_length_m, r.flame_m),
            (f.midflame_wind_m_s, r.midflame_m_s),
        ];
        for ((ours, behave), w) in pairs.into_iter().zip(worst.iter_mut()) {
            let err = (ours - behave).abs();
            let rel = if behave != 0.0 { err / behave.abs() } else { err };
            if err > (REL_TOL * behave.abs()).max(w.1) {
                failures.push(format!(
                    "line {} {} {:?} {} m/s slope {} %: {} ours {ours:.6} behave {behave:.6} ({:+.2} %)",
                    r.line,
                    r.code,
                    r.height,
                    r.wind_m_s,
                    r.slope_percent,
                    w.0,
                    100.0 * (ours - behave) / behave
                ));
            }
            if rel > w.2 {
                w.2 = rel;
                w.3 = r.line;
            }
        }
        let near_limit = (f.effective_wind_m_s / bed.wind_limit_m_s() - 1.0).abs() < 0.02;
        if f.wind_limited != r.wind_limited && !near_limit {
            failures.push(format!(
                "line {} {}: wind_limited ours {} behave {}",
                r.line, r.code, f.wind_limited, r.wind_limited
            ));
        }
    }
    for (name, _, rel, line) in worst {
        println!("worst {name}: {:.3} % (line {line})", 100.0 * rel);
    }
    assert!(failures.is_empty(), "{} mismatches:\n{}", failures.len(), failures.join("\n"));
}
