//! `firetrack sweep`: flag errors name the flag and the value; shards merge into the same
//! `sweep.csv` as one unsharded run; a rerun resumes.

mod common;

use std::fs;
use std::path::Path;

use common::{Scratch, firetrack, p};
use firetrack_sim::sweep::{self, Shard};

fn ok(out: &std::process::Output) -> String {
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn fails(out: &std::process::Output) -> String {
    assert!(!out.status.success(), "stdout: {}", String::from_utf8_lossy(&out.stdout));
    String::from_utf8_lossy(&out.stderr).trim().to_owned()
}

/// `sweep.csv` without its last column, the wall time (the only one that differs between runs).
fn without_wall(path: &Path) -> Vec<String> {
    let text = fs::read_to_string(path).unwrap();
    let lines: Vec<String> = text.lines().map(|l| l.rsplit_once(',').unwrap().0.to_owned()).collect();
    assert!(text.lines().next().unwrap().ends_with(",wall_time_s"));
    lines
}

#[test]
fn bad_flags_name_the_flag_and_the_value() {
    let sweep = |args: &[&str]| {
        let mut all = vec!["sweep", "--end-s", "400", "--out", "/nonexistent-firetrack-sweep"];
        all.extend_from_slice(args);
        fails(&firetrack(&all))
    };
    let e = sweep(&["--seeds", "5..2"]);
    assert!(e.contains("--seeds `5..2`: `5..2` is an empty range"), "{e}");
    let e = sweep(&["--seeds", "1,x"]);
    assert!(e.contains("--seeds `1,x`: `x` is not a seed"), "{e}");
    let e = sweep(&["--seeds", "1..3,2"]);
    assert!(e.contains("repeats seed 2"), "{e}");
    let e = sweep(&["--shard", "3/2"]);
    assert!(e.contains("--shard `3/2`: expected 1 <= I <= N"), "{e}");
    let e = sweep(&["--shard", "1"]);
    assert!(e.contains("--shard `1`: expected I/N"), "{e}");
    let e = sweep(&["--policies", "firetrack,random"]);
    assert!(e.contains("--policies `firetrack,random`: unknown policy `random` (there are: firetrack, literal, greedy, loiter)"), "{e}");
    let e = sweep(&["--uavs", "2,9"]);
    assert!(e.contains("--uavs `2,9`: `9` is not a team size from 1 to 8"), "{e}");
    let e = sweep(&["--jobs", "0"]);
    assert!(e.contains("--jobs `0`"), "{e}");
    assert_eq!(sweep::parse_seeds("1..3,10").unwrap(), [1, 2, 3, 10]);
    assert_eq!(sweep::parse_shard("2/8").unwrap(), Shard { index: 2, count: 8 });
    let e = fails(&firetrack(&["sweep", "merge", "/nonexistent-firetrack-sweep"]));
    assert!(e.contains("/nonexistent-firetrack-sweep: cannot read"), "{e}");
}

#[test]
fn shards_merge_to_the_unsharded_csv_and_a_rerun_resumes() {
    let dir = Scratch::new("sweep");
    let args = |out: &Path, extra: &[&str]| {
        let mut v: Vec<String> = [
            "sweep",
            "--scenario",
            "three-zones",
            "--policies",
            "firetrack,greedy",
            "--seeds",
            "1..2",
            "--uavs",
            "2",
            "--end-s",
            "700",
            "--quiet",
            "--out",
        ]
        .iter()
        .map(|s| (*s).to_owned())
        .collect();
        v.push(p(out).to_owned());
        v.extend(extra.iter().map(|s| (*s).to_owned()));
        v
    };
    let whole = dir.path("whole");
    let stdout = ok(&firetrack(&args(&whole, &[])));
    assert!(
        stdout.contains("shard 1/1: 4 runs, 0 already in") && stdout.contains("merged 4 runs"),
        "{stdout}"
    );
    for name in ["sweep.csv", "sweep.md", "sweep.png", "sweep.svg"] {
        assert!(whole.join(name).exists(), "{name} missing");
    }
    let csv = without_wall(&whole.join("sweep.csv"));
    assert_eq!(csv.len(), 5);
    let header: Vec<&str> = csv[0].split(',').collect();
    assert_eq!(&header[..4], ["scenario", "policy", "uavs", "seed"]);
    for col in [
        "front_freshness.mean",
        "min_separation_m",
        "non_finite_controls",
        "faults.datalink.dropped",
        "belief_accuracy_from_2000s_mean",
    ] {
        assert!(header.contains(&col), "no column {col}");
    }
    assert!(
        csv[1].starts_with("three-zones,firetrack,2,1,") && csv[4].starts_with("three-zones,greedy,2,2,"),
        "{csv:?}"
    );

    let sharded = dir.path("sharded");
    let first = ok(&firetrack(&args(&sharded, &["--shard", "1/2", "--jobs", "1"])));
    assert!(
        first.contains("shard 1/2: 2 runs") && first.contains("other shards are not finished"),
        "{first}"
    );
    assert!(!sharded.join("sweep.csv").exists());
    let second = ok(&firetrack(&args(&sharded, &["--shard", "2/2"])));
    assert!(second.contains("merged 4 runs"), "{second}");
    assert_eq!(without_wall(&sharded.join("sweep.csv")), csv);
    let md = fs::read_to_string(sharded.join("sweep.md")).unwrap();
    assert!(md.starts_with("| policy | UAVs | runs |") && md.contains("| firetrack | 2 | 2 |"), "{md}");

    // Interrupted: the shard file lost its last row and half of the one before.
    let shard = whole.join("sweep-shard-1-of-1.csv");
    let text = fs::read_to_string(&shard).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.pop();
    let cut = lines.pop().unwrap();
    let damaged = format!("{}\n{}", lines.join("\n"), &cut[..cut.len() / 2]);
    fs::write(&shard, damaged).unwrap();
    fs::remove_file(whole.join("sweep.csv")).unwrap();
    let again = ok(&firetrack(&args(&whole, &[])));
    assert!(again.contains("4 runs, 2 already in") && again.contains("2 run now"), "{again}");
    assert_eq!(without_wall(&whole.join("sweep.csv")), csv);
    let merged = ok(&firetrack(&["sweep", "merge", p(&sharded)]));
    assert!(merged.contains("merged 4 runs"), "{merged}");
}
