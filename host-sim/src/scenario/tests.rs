use firetrack_core::Vec2;
use firetrack_core::camera::FootprintSpec;

use super::*;
use crate::fire::scenario::{Mission, Scenario};
use crate::sim::LocalFrame;

#[test]
fn a_fire_is_flown_where_it_is_when_it_fits_the_area_else_in_a_frame_about_it() {
    let e = |x0: f64, y0: f64, x1: f64, y1: f64| Extent { lo: (x0, y0), hi: (x1, y1) };
    let at_origin = local_frame(e(0.0, 0.0, 6000.0, 6000.0), 0.0, 6000.0, 6000.0, "f").unwrap();
    assert_eq!(at_origin, LocalFrame { origin_m: [0.0, 0.0], width_m: 6000.0, height_m: 6000.0 });
    // A UTM corner: the raster's own corner is the origin, exactly.
    let utm = local_frame(e(512_340.5, 4_187_650.25, 518_340.5, 4_193_650.25), 0.0, 6000.0, 6000.0, "f");
    assert_eq!(utm.unwrap().origin_m, [512_340.5, 4_187_650.25]);
    // A recording's rings get the margin, and a small fire the configured area, centred.
    let small = local_frame(e(-100.0, -200.0, 900.0, 800.0), 1000.0, 6000.0, 6000.0, "f").unwrap();
    assert_eq!(small, LocalFrame { origin_m: [-2600.0, -2700.0], width_m: 6000.0, height_m: 6000.0 });
    let wide = local_frame(e(0.0, 0.0, 20_000.0, 1000.0), 1000.0, 6000.0, 6000.0, "f").unwrap();
    assert_eq!((wide.origin_m, wide.width_m, wide.height_m), ([-1000.0, -2500.0], 22_000.0, 6000.0));
    // 30 km is the largest; the margin never takes an area beyond it.
    let thirty = local_frame(e(0.0, 0.0, 30_000.0, 100.0), 1000.0, 6000.0, 6000.0, "f").unwrap();
    assert_eq!(thirty.width_m, MAX_AREA_M);
    let e2 =
        local_frame(e(0.0, 0.0, 30_001.0, 100.0), 0.0, 6000.0, 6000.0, "big.asc").unwrap_err().to_string();
    assert!(e2.starts_with("big.asc: the fire covers 30001 × 100 m") && e2.contains("30000 × 30000"), "{e2}");
    assert!(local_frame(e(0.0, 0.0, f64::NAN, 1.0), 0.0, 6000.0, 6000.0, "f").is_err());
}

#[test]
fn a_builtin_round_trips_through_toml() {
    let file = builtin("three-zones", 2).unwrap();
    let text = to_toml(&file).unwrap();
    assert!(text.starts_with("# firetrack scenario `three-zones`"), "{text}");
    assert!(text.contains("[[uav]]") && text.contains("[[obstacles]]") && text.contains("[flight.cost]"));
    assert!(text.contains("heading_rad = 0.31415927"), "{text}");
    let back = parse(&text, Path::new("s.toml")).unwrap();
    assert_eq!(back, file);
    assert_eq!(back.obstacles.as_ref().map(Vec::len), Some(3));
}

/// What `scenario show NAME` prints reads back as the built-in, and flies as `--scenario NAME`
/// does without a file: the same run, value for value.
#[test]
fn every_builtin_as_shown_reads_back_and_flies_as_the_builtin() {
    for name in Scenario::names() {
        let own = Mission::builtin(name).unwrap().team.len();
        for uavs in [own, 3, 4] {
            let file = builtin(name, uavs).unwrap();
            let text = builtin_toml(name, uavs).unwrap();
            assert!(text.starts_with(&format!("# firetrack scenario `{name}`")), "{text}");
            let back = parse(&text, Path::new("s.toml")).unwrap();
            assert_eq!(back, file, "{name}, {uavs} UAVs");
            if uavs != own {
                continue;
            }
            let over =
                Overrides { source: Some(Source::Builtin((*name).to_owned())), ..Overrides::default() };
            let shown = resolve(&back, Some(Path::new("s.toml")), &Overrides::default()).unwrap().setup;
            let flown = resolve(&builtin_defaults(name).unwrap(), None, &over).unwrap().setup;
            assert_eq!(shown, flown, "{name}");
            let more = Overrides { uavs: Some(3), ..over };
            let flown = resolve(&builtin_defaults(name).unwrap(), None, &more).unwrap().setup;
            let starts =
                |f: &ScenarioFile| f.uav.iter().map(|u| (u.x_m, u.y_m, u.speed_m_s)).collect::<Vec<_>>();
            let resolved: Vec<_> = flown
                .uavs
                .iter()
                .map(|u| {
                    let p = u.start.position;
                    (Some(f64::from(p.x)), Some(f64::from(p.y)), Some(f64::from(u.start.speed_m_s)))
                })
                .collect();
            assert_eq!(resolved, starts(&builtin(name, 3).unwrap()), "{name} with --uavs 3");
        }
    }
}

/// The comment lines right above the first line that starts with `line` in `text`.
fn comment_above<'a>(text: &'a str, line: &str) -> Vec<&'a str> {
    let lines: Vec<&str> = text.lines().collect();
    let at = lines.iter().position(|l| l.starts_with(line)).unwrap_or_else(|| panic!("no `{line}`:\n{text}"));
    let mut above: Vec<&str> = lines[..at].iter().rev().take_while(|l| l.starts_with('#')).copied().collect();
    above.reverse();
    above
}

#[test]
fn every_builtin_names_the_section_of_its_values() {
    for name in Scenario::names() {
        for uavs in 1..=3 {
            let text = builtin_toml(name, uavs).unwrap();
            let head: Vec<&str> = text.lines().take_while(|l| l.starts_with('#')).collect();
            assert!(
                head.iter()
                    .any(|l| l.starts_with("# The dissertation's experiment: §") && l.contains("Figure")),
                "{name}: no experiment in the header:\n{}",
                head.join("\n")
            );
            for line in ["bank_max_rad = ", "end_s = ", "builtin = ", "retrain_at_s = ", "[flight.camera]"] {
                let above = comment_above(&text, line);
                assert!(
                    above.first().is_some_and(|l| l.starts_with("# §") || l.contains(" §")),
                    "{name}: {line}: {above:?}"
                );
            }
            // Each [[uav]] and [[obstacles]] entry under its own section.
            for table in ["[[uav]]", "[[obstacles]]"] {
                let entries: Vec<&str> = text.split(&format!("\n{table}\n")).collect();
                assert!(entries.len() > 1, "{name}: no {table}");
                for before in &entries[..entries.len() - 1] {
                    let comment: Vec<&str> =
                        before.lines().rev().take_while(|l| l.starts_with('#')).collect();
                    assert!(
                        comment.iter().any(|l| l.contains('§')),
                        "{name}, {uavs} UAVs: {table} {comment:?}"
                    );
                }
            }
        }
    }
    let text = builtin_toml("three-zones", 2).unwrap();
    assert_eq!(
        comment_above(&text, "bank_max_rad = "),
        ["# §3.4: \"the bank angle of is set to be [-pi/3, pi/3]\""]
    );
}

/// The dissertation's values, pinned: a change to any of them fails here.
#[test]
fn builtins_fly_the_dissertations_values() {
    use std::f32::consts::{FRAC_PI_3, PI};
    type Start = (f32, f32, f32, f32);
    /// Name, bank limit, footprint, obstacle window, retraining times, end.
    type Want<'a> = (&'a str, f32, FootprintSpec, (f64, f64), &'a [u32], f64);
    let starts = |name: &str, uavs: usize| -> Vec<Start> {
        let file = builtin(name, uavs).unwrap();
        file.uav
            .iter()
            .map(|u| {
                let f = |v: Option<f64>| v.unwrap() as f32;
                (f(u.x_m), f(u.y_m), f(u.speed_m_s), f(u.heading_rad))
            })
            .collect()
    };
    let third = (2000.0, 1500.0, 14.0, -PI / 10.0);
    // §3.4: two UAVs, bank ±π/3, obstacles 6000–7000 s; with --uavs 3, §5.6's third UAV.
    let three = [(4000.0, 5000.0, 18.0, PI / 10.0), (5500.0, 2000.0, 16.0, PI / 12.0)];
    assert_eq!(starts("three-zones", 2), three);
    assert_eq!(starts("three-zones", 3), [three[0], three[1], third]);
    // §5.6: three UAVs, bank ±π/12.
    let five_six = [(2000.0, 5000.0, 18.0, PI / 10.0), (5500.0, 2000.0, 16.0, PI / 6.0), third];
    assert_eq!(starts("three-zones-3uav", 3), five_six);
    // §4.1.2, §4.2.2, §4.3.2: speeds 18, 16 m/s, headings π/12, π/6.
    let ch4 = |a: (f32, f32), b: (f32, f32)| [(a.0, a.1, 18.0, PI / 12.0), (b.0, b.1, 16.0, PI / 6.0)];
    assert_eq!(starts("two-zones-original", 2), ch4((2000.0, 5000.0), (5500.0, 2000.0)));
    assert_eq!(starts("two-zones-slow", 2), ch4((3500.0, 2000.0), (5500.0, 3500.0)));
    assert_eq!(starts("two-zones-fast", 2), ch4((3500.0, 2000.0), (5000.0, 3000.0)));
    assert_eq!(starts("two-zones-fast-high", 2), ch4((3500.0, 2000.0), (5000.0, 3000.0)));

    let dissertation = FootprintSpec::Extents { along_track_m: 172.5273, across_track_m: 363.3973 };
    let three_zones_retrain = [300, 1000, 2000, 6000, 10_000, 12_000, 16_000];
    let fast_retrain = [300, 600, 1000, 1900, 2700, 3500, 4700, 6000, 7100, 12_000];
    let (slow_retrain, original_retrain) = ([300, 1000, 2000, 12_000], [300, 1000, 2000, 3500]);
    let high = FootprintSpec::Extents { along_track_m: 340.0, across_track_m: 716.148 };
    let want: [Want; 6] = [
        ("three-zones", FRAC_PI_3, dissertation, (6000.0, 7000.0), &three_zones_retrain, 18_000.0),
        ("three-zones-3uav", PI / 12.0, dissertation, (6000.0, 7000.0), &three_zones_retrain, 18_000.0),
        ("two-zones-slow", PI / 12.0, dissertation, (7000.0, 8000.0), &slow_retrain, 14_400.0),
        ("two-zones-original", PI / 12.0, dissertation, (7000.0, 8000.0), &original_retrain, 14_400.0),
        ("two-zones-fast", PI / 12.0, dissertation, (7000.0, 8000.0), &fast_retrain, 14_400.0),
        ("two-zones-fast-high", PI / 12.0, high, (7000.0, 8000.0), &fast_retrain, 14_400.0),
    ];
    assert_eq!(want.map(|w| w.0), *Scenario::names());
    for (name, bank, camera, window, retrain, end_s) in want {
        let file = builtin(name, 2).unwrap();
        let limits = file.flight.uav.limits;
        assert_eq!(limits.bank_max_rad, bank, "{name}");
        assert_eq!(
            (limits.speed_min_m_s, limits.speed_max_m_s, limits.accel_min_m_s2, limits.accel_max_m_s2),
            (11.0, 26.0, -5.0, 5.0),
            "{name}"
        );
        assert_eq!(file.flight.camera, camera, "{name}");
        assert_eq!(file.flight.predictor.retrain_at_s[..], *retrain, "{name}");
        assert_eq!((file.start_s, file.end_s), (Some(300.0), Some(end_s)), "{name}");
        let obstacles = file.obstacles.unwrap();
        let shapes: Vec<(&str, usize, f64, f64)> =
            obstacles.iter().map(|o| (o.name.as_str(), o.vertices.len(), o.from_s, o.to_s)).collect();
        let (from, to) = window;
        assert_eq!(
            shapes,
            [("triangle", 3, from, to), ("rectangle", 4, from, to), ("pentagon", 5, from, to)],
            "{name}"
        );
        // Everything else is the dissertation's §3.4 defaults.
        let mut rest = file.flight.clone();
        rest.uav.limits.bank_max_rad = PI / 12.0;
        rest.camera = FootprintSpec::default();
        rest.predictor.retrain_at_s = Config::default().predictor.retrain_at_s;
        assert_eq!(rest, Config::default(), "{name}");
    }
    assert_eq!(FootprintSpec::default(), dissertation);
}

/// Found by fuzzing (`scenario_toml`): a name with a line break broke out of the heading
/// comment, and the file written did not parse.
#[test]
fn a_name_with_a_line_break_stays_in_its_comment() {
    let file = parse("name = \"two\\nlines = \\\"x\"\n", Path::new("n.toml")).unwrap();
    assert_eq!(file.name.as_deref(), Some("two\nlines = \"x"));
    let text = to_toml(&file).unwrap();
    assert!(text.starts_with("# firetrack scenario `two\\nlines"), "{text}");
    assert_eq!(parse(&text, Path::new("n.toml")).unwrap(), file);
}

#[test]
fn geofences_read_back_and_bad_ones_name_the_file_and_entry() {
    let over = Overrides { source: Some(Source::Builtin("three-zones".into())), ..Overrides::default() };
    let text = "[[geofences]]\nname = \"school\"\nvertices = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]\n";
    let file = parse(text, Path::new("g.toml")).unwrap();
    assert_eq!(file.geofences.len(), 1);
    assert_eq!(parse(&to_toml(&file).unwrap(), Path::new("g.toml")).unwrap(), file);
    let setup = resolve(&file, Some(Path::new("g.toml")), &over).unwrap().setup;
    assert_eq!(setup.geofences, file.geofences);
    let two = parse(
        "[[geofences]]\nvertices = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0]]\n\
         [[geofences]]\nname = \"line\"\nvertices = [[0.0, 0.0], [1.0, 1.0]]\n",
        Path::new("g.toml"),
    )
    .unwrap();
    let e = resolve(&two, Some(Path::new("g.toml")), &over).err().unwrap().to_string();
    assert_eq!(e, "g.toml: field `geofences[2]` (`line`) has 2 vertices; a geofence has 3 to 8");
    let many = ScenarioFile { geofences: vec![file.geofences[0].clone(); 5], ..file.clone() };
    let e = resolve(&many, Some(Path::new("m.toml")), &over).err().unwrap().to_string();
    assert!(e.starts_with("m.toml: field `geofences` has 5 entries"), "{e}");
    let e =
        parse("[[geofences]]\nvertices = []\nfrom_s = 1.0\n", Path::new("u.toml")).unwrap_err().to_string();
    assert!(e.starts_with("u.toml:3:1: unknown field `from_s`"), "{e}");
    // `scenario show` ends with a commented example that reads as one fence.
    let shown = builtin_toml("three-zones", 2).unwrap();
    let example: String = shown
        .lines()
        .skip_while(|l| *l != "# [[geofences]]")
        .map(|l| format!("{}\n", l.trim_start_matches("# ")))
        .collect();
    let back = parse(&example, Path::new("x.toml")).unwrap();
    assert_eq!(back.geofences.len(), 1);
    back.geofences[0].validate().unwrap();
}

#[test]
fn missing_fields_take_defaults() {
    let f = parse("[flight.cost]\nalpha = 0.5\n", Path::new("a.toml")).unwrap();
    assert_eq!(f.flight.cost.alpha, 0.5);
    assert_eq!(f.fire, None);
    assert_eq!(f.obstacles, None);
    let f = parse("[[uav]]\nx_m = 10.0\n", Path::new("a.toml")).unwrap();
    assert_eq!(f.uav[0].x_m, Some(10.0));
    assert_eq!(f.uav[0].speed_m_s, None);
}

#[test]
fn a_flight_section_at_a_scenario_files_top_says_where_it_goes() {
    let e = parse("[predictor]\nkind = \"extrapolation\"\n", Path::new("s.toml")).unwrap_err().to_string();
    assert!(e.starts_with("s.toml:1:2: unknown field `predictor`"), "{e}");
    assert!(e.ends_with("go under [flight]: [flight.predictor]") && !e.contains('\n'), "{e}");
    let e = parse("[sensr]\n", Path::new("t.toml")).unwrap_err().to_string();
    assert!(!e.contains("[flight"), "{e}");
}

#[test]
fn unknown_fields_and_bad_types_name_line_and_field() {
    let e = parse("seed = 3\n[datalink]\ndrop_rat = 0.1\n", Path::new("typo.toml")).unwrap_err().to_string();
    assert!(e.starts_with("typo.toml:3:1: unknown field `drop_rat`"), "{e}");
    assert!(!e.contains('\n'));
    let e = parse("[flight.cost]\nalpha = \"high\"\n", Path::new("t.toml")).unwrap_err().to_string();
    assert!(e.starts_with("t.toml:2:") && e.contains("alpha = \"high\""), "{e}");
    let e = parse("[[uav]]\npolicy = \"random\"\n", Path::new("p.toml")).unwrap_err().to_string();
    assert!(e.contains("random") && e.contains("p.toml:2:"), "{e}");
}

#[test]
fn impossible_values_name_file_and_field() {
    let over = Overrides { source: Some(Source::Builtin("nope".into())), ..Overrides::default() };
    let file = parse("[flight.cost]\nalpha = 1.5\n", Path::new("a.toml")).unwrap();
    let e = resolve(&file, Some(Path::new("a.toml")), &over).err().unwrap().to_string();
    assert_eq!(e, "a.toml: config field `flight.cost.alpha` must lie in (0, 1]");
    let file = parse("[datalink]\ndrop_rate = 2.0\n", Path::new("b.toml")).unwrap();
    let e = resolve(&file, Some(Path::new("b.toml")), &over).err().unwrap().to_string();
    assert!(e.starts_with("b.toml: field `datalink.drop_rate` must lie in [0, 1]"), "{e}");
    let e = resolve(&ScenarioFile::default(), Some(Path::new("c.toml")), &Overrides::default())
        .err()
        .unwrap()
        .to_string();
    assert!(e.starts_with("no fire:") && e.contains("c.toml"), "{e}");
    let e = resolve(&ScenarioFile::default(), None, &over).err().unwrap().to_string();
    assert!(e.contains("no built-in scenario `nope`"), "{e}");
}

#[test]
fn resolution_fills_the_team_and_checks_it() {
    let over = Overrides {
        source: Some(Source::Builtin("three-zones".into())),
        uavs: Some(3),
        ..Overrides::default()
    };
    let file = parse("[[uav]]\nspeed_m_s = 20.0\npolicy = \"greedy\"\n", Path::new("u.toml")).unwrap();
    let r = resolve(&file, Some(Path::new("u.toml")), &over).unwrap();
    let s = &r.setup;
    assert_eq!(s.uavs.len(), 3);
    assert_eq!(s.uavs[0].start.speed_m_s, 20.0);
    assert_eq!(s.uavs[0].start.position, Vec2::new(4000.0, 5000.0));
    assert_eq!(s.uavs[0].policy, Policy::Greedy);
    assert_eq!(s.uavs[2].start.position, Vec2::new(2000.0, 1500.0));
    assert_eq!((s.start_s, s.end_s, s.seed), (300.0, 18_000.0, DEFAULT_SEED));
    assert_eq!(s.obstacles.len(), 3);
    let file = parse("[[uav]]\nspeed_m_s = 40.0\n", Path::new("v.toml")).unwrap();
    let e = resolve(&file, Some(Path::new("v.toml")), &over).err().unwrap().to_string();
    assert!(e.starts_with("v.toml: field `uav[1].speed_m_s` 40 m/s is outside"), "{e}");
    let many = Overrides { uavs: Some(9), ..over.clone() };
    assert!(resolve(&ScenarioFile::default(), None, &many).err().unwrap().to_string().starts_with("--uavs"));
    let early = Overrides { end_s: Some(100.0), ..over.clone() };
    assert!(
        resolve(&ScenarioFile::default(), None, &early)
            .err()
            .unwrap()
            .to_string()
            .starts_with("--end-s 100 s")
    );
    for t in [f64::NAN, f64::INFINITY, 1e39] {
        let beyond = Overrides { end_s: Some(t), ..over.clone() };
        let e = resolve(&ScenarioFile::default(), None, &beyond).err().unwrap().to_string();
        assert!(e.starts_with("--end-s ") && e.contains("not a finite time"), "{e}");
    }
}
