//! Every class of bad scenario file gets one line naming the file and the field (or the fire
//! file and its line): the parser's (TOML syntax, unknown fields, wrong types) and every
//! check of `resolve`. The fire comes from a small fronts file, so no fire is generated.

mod common;

use std::fs;
use std::path::{Path, PathBuf};

use common::Scratch;
use firetrack_sim::scenario::{Overrides, parse, resolve};
use firetrack_sim::sim::truth::Source;

/// A square fire growing for 8000 s.
const FRONTS: &str = "t_s,ring,x_m,y_m\n0,0,2900,2900\n0,0,3100,2900\n0,0,3100,3100\n0,0,2900,3100\n\
                      8000,0,2000,2000\n8000,0,4000,2000\n8000,0,4000,4000\n8000,0,2000,4000\n";

struct Fixture {
    dir: Scratch,
    fronts: PathBuf,
}

impl Fixture {
    fn new(name: &str) -> Self {
        let dir = Scratch::new(name);
        let fronts = dir.path("fire.csv");
        fs::write(&fronts, FRONTS).unwrap();
        Self { dir, fronts }
    }

    /// Resolves `text` (as the file `s.toml` in the fixture's directory) over the fixture's
    /// fire, or over the fire the text names when `own_fire`.
    fn resolve(&self, text: &str, own_fire: bool) -> Result<(), String> {
        let path = self.dir.path("s.toml");
        let file = parse(text, &path).map_err(|e| e.to_string())?;
        let source = (!own_fire).then(|| Source::Fronts(self.fronts.clone()));
        resolve(&file, Some(&path), &Overrides { source, ..Overrides::default() })
            .map(|_| ())
            .map_err(|e| e.to_string())
    }

    /// Asserts that `text` is refused with one line starting with the scenario file's name
    /// (or `starts`) and containing `reason`.
    fn refused(&self, text: &str, own_fire: bool, starts: Option<&Path>, reason: &str) {
        let e = self.resolve(text, own_fire).expect_err(text);
        let name = starts.map_or_else(|| self.dir.path("s.toml"), Path::to_path_buf);
        assert!(e.starts_with(&name.display().to_string()), "`{e}` should start with {}", name.display());
        assert!(e.contains(reason), "`{e}` should mention `{reason}`");
        assert!(!e.contains('\n'), "one line: {e}");
    }
}

#[test]
fn a_valid_file_resolves() {
    let f = Fixture::new("scenario-ok");
    f.resolve("start_s = 300.0\nend_s = 400.0\n[[uav]]\nx_m = 3000.0\n", false).unwrap();
}

#[test]
fn toml_syntax_unknown_fields_and_wrong_types() {
    let f = Fixture::new("scenario-parse");
    f.refused("seed = \n", false, None, ":1:");
    f.refused("seed = 1\nseed = 2\n", false, None, ":2:");
    f.refused("[sensor]\nnoise_m = 3.0\n", false, None, "unknown field `noise_m`");
    f.refused("[[uav]]\nx_m = \"east\"\n", false, None, ":2:");
    f.refused("[[uav]]\npolicy = \"random\"\n", false, None, "random");
}

#[test]
fn fire_table_problems() {
    let f = Fixture::new("scenario-fire");
    f.refused(
        "[fire]\nframe_interval_s = 0.0\n",
        false,
        None,
        "field `fire.frame_interval_s` must be a positive",
    );
    f.refused("[fire]\nframe_interval_s = nan\n", false, None, "fire.frame_interval_s");
    let both = format!("[fire]\nbuiltin = \"three-zones\"\nfronts = \"{}\"\n", f.fronts.display());
    f.refused(&both, true, None, "must give one of `builtin`, `asc` and `fronts`, not several");
}

#[test]
fn fire_files_that_cannot_be_flown_name_the_fire_file() {
    let f = Fixture::new("scenario-fire-files");
    let bad = f.dir.path("bad.csv");
    fs::write(&bad, "t_s,ring,x_m,y_m\n0,0,0,0\n0,0,1,x\n").unwrap();
    f.refused("[fire]\nfronts = \"bad.csv\"\n", true, Some(&bad), ":3: column `y_m`");
    let cold = f.dir.path("cold.asc");
    fs::write(&cold, "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 30\n-9999 -9999\n").unwrap();
    f.refused("[fire]\nasc = \"cold.asc\"\n", true, Some(&cold), "no cell ever burns");
    let missing = f.dir.path("missing.asc");
    f.refused("[fire]\nasc = \"missing.asc\"\n", true, Some(&missing), "read failed");
}

#[test]
fn flight_datalink_and_sensor_values() {
    let f = Fixture::new("scenario-values");
    f.refused("[flight.planner]\niterations = 0\n", false, None, "`flight.planner.iterations`");
    f.refused(
        "[datalink]\ncorrupt_rate = 1.5\n",
        false,
        None,
        "field `datalink.corrupt_rate` must lie in [0, 1]",
    );
    f.refused(
        "[datalink]\ndelay_ticks = 601\n",
        false,
        None,
        "field `datalink.delay_ticks` must be at most 600",
    );
    f.refused("[datalink]\njitter_ticks = 601\n", false, None, "field `datalink.jitter_ticks`");
    f.refused("[sensor]\ndisturbance_m = -1.0\n", false, None, "field `sensor.disturbance_m`");
    f.refused("[sensor]\ndisturbance_m = inf\n", false, None, "field `sensor.disturbance_m`");
    f.refused(
        "[sensor]\nmissed_share = 1.0\n",
        false,
        None,
        "field `sensor.missed_share` must lie in [0, 1)",
    );
    f.refused(
        "[sensor]\nfalse_alarm_every_frames = 0.5\n",
        false,
        None,
        "field `sensor.false_alarm_every_frames`",
    );
    f.refused("[sensor]\nsmoke_share = 2\n", false, None, "field `sensor.smoke_share` must lie in [0, 1]");
    f.refused("[sensor]\nsmoke = 0.1\n", false, None, "smoke");
}

#[test]
fn run_times() {
    let f = Fixture::new("scenario-times");
    f.refused("start_s = -1.0\n", false, None, "field `start_s` must be a time of at least 0 s");
    f.refused("start_s = nan\n", false, None, "field `start_s`");
    f.refused("end_s = inf\n", false, None, "field `end_s` must be a finite time");
    f.refused("start_s = 500.0\nend_s = 400.0\n", false, None, "end_s 400 s is before the start, 500 s");
    // A run of more than 10 million ticks: no file name, the numbers say what is wrong.
    let e = f.resolve("end_s = 1.0e9\n", false).unwrap_err();
    assert!(e.contains("more than 10 million ticks"), "{e}");
    // Beyond the fire's last frame there is no truth to fly or score against.
    let e = f.resolve("end_s = 9000.0\n", false).unwrap_err();
    assert!(e.contains("end_s 9000 s is beyond the fire's horizon, 8000 s"), "{e}");
}

#[test]
fn uav_tables() {
    let f = Fixture::new("scenario-uavs");
    let nine = "[[uav]]\n".repeat(9);
    f.refused(&nine, false, None, "[[uav]]: a team has 1 to 8 UAVs, not 9");
    f.refused("[[uav]]\n\n[[uav]]\nx_m = inf\n", false, None, "field `uav[2].x_m` must be a finite number");
    f.refused("[[uav]]\nheading_rad = nan\n", false, None, "field `uav[1].heading_rad`");
    f.refused("[[uav]]\nspeed_m_s = 5.0\n", false, None, "field `uav[1].speed_m_s` 5 m/s is outside");
    f.refused("[[uav]]\nfail_at_s = inf\n", false, None, "field `uav[1].fail_at_s` must be a finite time");
}

/// Found by fuzzing (`scenario_toml`): finite `f64` values that reach the flight computer as
/// infinite `f32`s, or positions beyond its range.
#[test]
fn values_beyond_what_the_flight_computer_holds() {
    let f = Fixture::new("scenario-f32");
    f.refused(
        "[[uav]]\nx_m = 1e39\n",
        false,
        None,
        "field `uav[1].x_m` must be a finite number within ±10000000",
    );
    f.refused("[[uav]]\ny_m = -2e7\n", false, None, "field `uav[1].y_m`");
    f.refused(
        "[[uav]]\nheading_rad = 1e39\n",
        false,
        None,
        "field `uav[1].heading_rad` must be a finite number",
    );
    f.refused(
        "[[uav]]\nheading_rad = 1e30\n",
        false,
        None,
        "heading_rad` must be a finite number within ±10000",
    );
    f.refused("end_s = 1e39\n", false, None, "field `end_s` must be a finite time");
    f.refused("start_s = 1e39\n", false, None, "field `start_s`");
    let far = "[[obstacles]]\nvertices = [[0.0, 0.0], [1e39, 0.0], [0.0, 1.0]]\nfrom_s = 0.0\nto_s = 1.0\n";
    f.refused(far, false, None, "field `obstacles[1]` has a vertex beyond ±10000000 m");
}

#[test]
fn obstacles() {
    let f = Fixture::new("scenario-obstacles");
    let ob = |vertices: &str, from: &str, to: &str| {
        format!("[[obstacles]]\nvertices = {vertices}\nfrom_s = {from}\nto_s = {to}\n")
    };
    let square = "[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]";
    f.refused(
        &ob("[[0.0, 0.0], [1.0, 1.0]]", "0.0", "1.0"),
        false,
        None,
        "field `obstacles[1]` has 2 vertices",
    );
    let nine: Vec<String> = (0..9).map(|k| format!("[{k}.0, {}.0]", k * k)).collect();
    f.refused(&ob(&format!("[{}]", nine.join(", ")), "0.0", "1.0"), false, None, "has 9 vertices");
    f.refused(&ob("[[0.0, 0.0], [nan, 0.0], [0.0, 1.0]]", "0.0", "1.0"), false, None, "not finite");
    f.refused(&ob(square, "inf", "1.0"), false, None, "not finite");
    f.refused(&ob(square, "10.0", "5.0"), false, None, "ends (5 s) before it starts (10 s)");
}
