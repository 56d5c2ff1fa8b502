//! The spread generator against the fire behaviour it is built from: a calm fire is a circle of
//! radius R₀·t whatever the direction, a wind-driven one an ellipse whose head, back and flank
//! travel at the Rothermel rates, a wind change turns the head, fires merge, breaks hold.
//!
//! Expected values come from `rothermel` (itself checked against Behave), never from a
//! previous run of the generator.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use firetrack_sim::fire::Raster;
use firetrack_sim::fire::fuel::{FuelModel, Moisture};
use firetrack_sim::fire::rothermel::{Conditions, SurfaceFire, WindHeight, surface_fire};
use firetrack_sim::fire::spread::{
    DEFAULT_STENCIL_RADIUS, FuelMap, Grid, Ignition, Input, Terrain, WindSegment, compass_to_enu_rad,
    count_components, run,
};

fn fm1() -> FuelModel {
    *FuelModel::by_code("FM1").unwrap()
}

fn input(ignitions: Vec<Ignition>, wind: Vec<WindSegment>, horizon_s: f64) -> Input {
    Input {
        grid: Grid::default(),
        fuel: FuelMap::Uniform(fm1()),
        terrain: Terrain::Flat,
        moisture: Moisture::default(),
        ignitions,
        wind,
        horizon_s,
        stencil_radius: DEFAULT_STENCIL_RADIUS,
    }
}

fn wind(start_s: f64, speed_20ft_m_s: f64, from_deg: f64) -> WindSegment {
    WindSegment { start_s, speed_20ft_m_s, from_deg }
}

fn at(x_m: f64, y_m: f64) -> Ignition {
    Ignition { x_m, y_m, t_s: 0.0 }
}

/// Rothermel behaviour of FM1 under a 20-ft wind from `from_deg`.
fn behaviour(speed_20ft_m_s: f64, from_deg: f64) -> SurfaceFire {
    let c = Conditions {
        wind_m_s: speed_20ft_m_s,
        wind_height: WindHeight::TwentyFoot,
        wind_toward_rad: compass_to_enu_rad(from_deg + 180.0),
        slope: 0.0,
        upslope_rad: 0.0,
    };
    surface_fire(&fm1(), &Moisture::default(), &c).unwrap()
}

/// Arrival time at a point, bilinear between the four surrounding cell centres.
fn arrival_at(r: &Raster, x: f64, y: f64) -> Option<f64> {
    let fx = (x - r.origin_m.0) / r.cell_m - 0.5;
    let fy = (y - r.origin_m.1) / r.cell_m - 0.5;
    if fx < 0.0 || fy < 0.0 {
        return None;
    }
    let (c, w) = (fx.floor() as usize, fy.floor() as usize);
    let (tx, ty) = (fx - c as f64, fy - w as f64);
    let (a, b) = (r.get(c, w)?, r.get(c + 1, w)?);
    let (d, e) = (r.get(c, w + 1)?, r.get(c + 1, w + 1)?);
    Some(a * (1.0 - tx) * (1.0 - ty) + b * tx * (1.0 - ty) + d * (1.0 - tx) * ty + e * tx * ty)
}

/// How far the front at `t_s` lies from `origin` along ENU direction `dir_rad`, m.
fn extent(r: &Raster, origin: (f64, f64), dir_rad: f64, t_s: f64) -> f64 {
    let (c, s) = (dir_rad.cos(), dir_rad.sin());
    let mut prev = (0.0, arrival_at(r, origin.0, origin.1).unwrap_or(0.0));
    let mut d = 1.0;
    while let Some(t) = arrival_at(r, origin.0 + d * c, origin.1 + d * s) {
        if t > t_s {
            return prev.0 + (d - prev.0) * (t_s - prev.1) / (t - prev.1);
        }
        prev = (d, t);
        d += 1.0;
    }
    panic!("front at {t_s} s not found along {dir_rad} rad: it left the burned area or the grid");
}

/// Northern-most / eastern-most centre of the cells burned by `t_s`, m.
fn max_y_and_x(r: &Raster, t_s: f64) -> (f64, f64) {
    let mut best = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for row in 0..r.rows {
        for col in 0..r.cols {
            if r.get(col, row).is_some_and(|a| a <= t_s) {
                let (x, y) = r.centre(col, row);
                best = (best.0.max(y), best.1.max(x));
            }
        }
    }
    best
}

#[test]
fn calm_fire_is_a_circle_of_radius_r0_t() {
    let centre = (3015.0, 3015.0);
    let r0 = behaviour(0.0, 0.0).ros_head_m_s;
    let d_m = 1500.0;
    let r = run(&input(vec![at(centre.0, centre.1)], vec![wind(0.0, 0.0, 0.0)], 1.2 * d_m / r0)).unwrap();
    // 32 directions, half of them between the moves' own directions.
    let speeds: Vec<f64> = (0..32)
        .map(|k| {
            let a = k as f64 * TAU / 32.0;
            d_m / arrival_at(&r, centre.0 + d_m * a.cos(), centre.1 + d_m * a.sin()).unwrap()
        })
        .collect();
    let max = speeds.iter().copied().fold(f64::MIN, f64::max);
    let min = speeds.iter().copied().fold(f64::MAX, f64::min);
    for (k, v) in speeds.iter().enumerate() {
        assert!((v / r0 - 1.0).abs() < 0.03, "direction {k}: {v} m/s vs R0 {r0} m/s");
    }
    assert!(max / min <= 1.03, "max/min radius {}: the grid's directions show", max / min);
}

#[test]
fn wind_driven_fire_has_the_rothermel_head_back_and_flank() {
    // Wind from the west: the head runs east, along a move direction.
    let f = behaviour(4.0, 270.0);
    assert!(f.lw_ratio > 1.3);
    let origin = (1515.0, 3015.0);
    let t_s = 3500.0 / f.ros_head_m_s;
    let r = run(&input(vec![at(origin.0, origin.1)], vec![wind(0.0, 4.0, 270.0)], 1.5 * t_s)).unwrap();
    for (what, dir, ros) in [
        ("head", 0.0, f.ros_head_m_s),
        ("back", PI, f.ros_back_m_s),
        ("flank N", FRAC_PI_2, f.ros_flank_m_s),
        ("flank S", -FRAC_PI_2, f.ros_flank_m_s),
    ] {
        let got = extent(&r, origin, dir, t_s);
        let want = ros * t_s;
        assert!((got / want - 1.0).abs() < 0.03, "{what}: {got:.1} m, expected {want:.1} m");
    }
}

#[test]
fn oblique_wind_fire_matches_the_ellipse_in_every_direction() {
    // Wind from 210°: the head runs toward bearing 30° (ENU 60°), between two move directions.
    let f = behaviour(3.0, 210.0);
    let origin = (2015.0, 1515.0);
    let t_s = 3000.0 / f.ros_head_m_s;
    let r = run(&input(vec![at(origin.0, origin.1)], vec![wind(0.0, 3.0, 210.0)], 1.5 * t_s)).unwrap();
    assert!((f.heading_rad - 60f64.to_radians()).abs() < 1e-9);
    for k in 0..16 {
        let dir = f.heading_rad + k as f64 * TAU / 16.0;
        let want = f.ros_at_m_s(dir) * t_s;
        let got = extent(&r, origin, dir, t_s);
        // 3 % of the distance, and one cell's interpolation error near the slow back.
        assert!((got - want).abs() < 0.03 * want + 15.0, "direction {k}: {got:.1} m, expected {want:.1} m");
    }
}

#[test]
fn wind_change_turns_the_head() {
    let f_west = behaviour(4.0, 270.0);
    let f_south = behaviour(4.0, 180.0);
    let origin = (1515.0, 1515.0);
    let (t1, t2) = (4000.0, 12000.0);
    let turning =
        run(&input(vec![at(origin.0, origin.1)], vec![wind(0.0, 4.0, 270.0), wind(t1, 4.0, 180.0)], t2))
            .unwrap();
    let steady = run(&input(vec![at(origin.0, origin.1)], vec![wind(0.0, 4.0, 270.0)], t2)).unwrap();
    let (n1, e1) = max_y_and_x(&turning, t1);
    let (n2, e2) = max_y_and_x(&turning, t2);
    // Huygens: after the change every front point spreads by the new ellipse, so the northern
    // edge advances by the new head rate and the eastern one by the new semi-minor axis.
    let dt = t2 - t1;
    let head = f_south.ros_head_m_s * dt;
    let half_width = (f_south.ros_head_m_s + f_south.ros_back_m_s) / (2.0 * f_south.lw_ratio) * dt;
    assert!((n2 - n1 - head).abs() < 0.05 * head + 30.0, "north edge moved {} m, expected {head} m", n2 - n1);
    assert!(
        (e2 - e1 - half_width).abs() < 0.1 * half_width + 30.0,
        "east edge moved {} m, expected {half_width}",
        e2 - e1
    );
    // Under the steady wind the head kept going east instead.
    let (sn2, se2) = max_y_and_x(&steady, t2);
    assert!(se2 - e1 > 0.9 * f_west.ros_head_m_s * dt);
    assert!(n2 - sn2 > 0.5 * head);
}

#[test]
fn two_fires_merge() {
    let r0 = behaviour(0.0, 0.0).ros_head_m_s;
    let (a, b) = ((2115.0, 3015.0), (3015.0, 3015.0));
    let t_meet = 450.0 / r0;
    let r = run(&input(vec![at(a.0, a.1), at(b.0, b.1)], vec![wind(0.0, 0.0, 0.0)], 2.0 * t_meet)).unwrap();
    assert_eq!(count_components(&r, 0.8 * t_meet), 2);
    assert_eq!(count_components(&r, 1.2 * t_meet), 1);
    let mid = arrival_at(&r, 2565.0, 3015.0).unwrap();
    assert!((mid / t_meet - 1.0).abs() < 0.03, "the fronts met at {mid} s, expected {t_meet} s");
    // Where they merged, each cell took the earlier of the two fires.
    let single = run(&input(vec![at(a.0, a.1)], vec![wind(0.0, 0.0, 0.0)], 2.0 * t_meet)).unwrap();
    for (both, one) in r.arrival_s.iter().zip(&single.arrival_s) {
        if let (Some(both), Some(one)) = (both, one) {
            assert!(both <= one);
        }
    }
}

#[test]
fn later_ignition_starts_later() {
    let r0 = behaviour(0.0, 0.0).ros_head_m_s;
    let ig = Ignition { x_m: 3015.0, y_m: 3015.0, t_s: 1000.0 };
    let r = run(&input(vec![ig], vec![wind(0.0, 0.0, 0.0)], 40_000.0)).unwrap();
    let t = arrival_at(&r, 3615.0, 3015.0).unwrap();
    assert!((t - 1000.0 - 600.0 / r0).abs() < 0.02 * 600.0 / r0);
}

#[test]
fn upslope_runs_faster() {
    // Aspect 180° faces south, so the fire runs up toward the north.
    let fuel = fm1();
    let c = Conditions { slope: 0.3, upslope_rad: FRAC_PI_2, ..Conditions::CALM_FLAT };
    let f = surface_fire(&fuel, &Moisture::default(), &c).unwrap();
    let origin = (3015.0, 1515.0);
    let t_s = 2000.0 / f.ros_head_m_s;
    let mut i = input(vec![at(origin.0, origin.1)], vec![wind(0.0, 0.0, 0.0)], 1.5 * t_s);
    i.terrain = Terrain::Uniform { slope_percent: 30.0, aspect_deg: 180.0 };
    let r = run(&i).unwrap();
    for (dir, ros) in [(FRAC_PI_2, f.ros_head_m_s), (-FRAC_PI_2, f.ros_back_m_s)] {
        let (got, want) = (extent(&r, origin, dir, t_s), ros * t_s);
        assert!((got / want - 1.0).abs() < 0.03, "{got} m vs {want} m");
    }
    // The same slope given per cell gives the same fire.
    let n = i.grid.cells();
    i.terrain = Terrain::PerCell { slope_percent: vec![30.0; n], aspect_deg: vec![180.0; n] };
    assert_eq!(run(&i).unwrap(), r);
}

#[test]
fn a_fuel_break_one_cell_wide_holds() {
    let grid = Grid::default();
    let mut bare = fm1();
    bare.code = "BARE";
    bare.load_1h_kg_m2 = 0.0;
    let break_col = 120;
    let index = (0..grid.cells()).map(|c| u16::from(c % grid.cols == break_col)).collect();
    let mut i = input(vec![at(3015.0, 3015.0)], vec![wind(0.0, 6.0, 270.0)], 30_000.0);
    i.fuel = FuelMap::PerCell { palette: vec![fm1(), bare], index };
    let r = run(&i).unwrap();
    assert!(r.get(break_col - 1, 100).is_some(), "the fire reached the break");
    for row in 0..grid.rows {
        for col in break_col..grid.cols {
            assert_eq!(r.get(col, row), None, "cell ({col}, {row}) burned beyond the break");
        }
    }
}

#[test]
fn runs_are_deterministic() {
    let i = input(
        vec![at(1000.0, 1000.0), at(4000.0, 4200.0), Ignition { x_m: 2500.0, y_m: 5000.0, t_s: 300.0 }],
        vec![wind(0.0, 3.0, 200.0), wind(3000.0, 5.0, 245.0)],
        9000.0,
    );
    assert_eq!(run(&i).unwrap(), run(&i).unwrap());
}
