//! The built-in fires: the dissertation's scenarios, regenerated with [`super::spread`].
//!
//! The dissertation's fires came from DEVS-FIRE, whose fuel and wind it does not give; these
//! reproduce what it does give — ignition points, horizons, the burned areas it quotes and when
//! zones merge — on the default 200 × 200 grid of 30 m cells, flat, with the reference moistures
//! (1 h 6 %, 10 h 7 %, 100 h 8 %, live herbaceous 60 %, live woody 90 %). Winds are 20-ft winds,
//! meteorological "from" directions.
//!
//! - **`three-zones`** — ignitions (3600, 4500), (4500, 2100), (3150, 3000) m at 0 s, 18000 s.
//!   Fuel **GS2** (Scott & Burgan moderate-load dry-climate grass-shrub, dynamic; L/W about 1.6
//!   in this wind, so the fires are visibly wind-driven). Wind backing and easing:
//!   0–6000 s 6.0 m/s from 110°, 6000–12000 s 7.0 m/s from 100°, from 12000 s 5.8 m/s from 80°.
//!   The fires run west-north-west; burned area about 1.2 km² at 6000 s, 5.5 km² at 12000 s and
//!   10.8 km² at 18000 s (the dissertation: 1.18, 5.49 and, at the end, one zone). The three are
//!   separate until about 10000 s; the two southern ones (the dissertation's zones 2 and 3) merge
//!   by 12000 s, the northern one joins them after. Nothing comes within 400 m of the edge.
//! - **`two-zones-slow`**, **`two-zones-original`**, **`two-zones-fast`** — the same wildland
//!   under three wind speeds (the dissertation's chapter 4): ignitions (1200, 3000) and
//!   (1650, 1800) m at 0 s, side by side across the wind, 14400 s. Fuel **GR2** (low-load
//!   dry-climate grass, dynamic). Wind from 250° at 5.0, 6.6 and 8.0 m/s: the fires run
//!   east-north-east, their flanks meet at about 11000, 9000 and 7500 s, and the burned area at
//!   14400 s is about 5.9, 9.4 and 12.9 km².
//!
//! The unit tests hold these numbers to ±10 %.

use super::Raster;
use super::fuel::{FuelModel, Moisture};
use super::spread::{
    self, DEFAULT_STENCIL_RADIUS, FuelMap, Grid, Ignition, SpreadError, Terrain, WindSegment,
};

/// A fire to generate: uniform fuel on flat ground.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Name, e.g. `"three-zones"`.
    pub name: String,
    /// The grid.
    pub grid: Grid,
    /// Fuel, everywhere.
    pub fuel: FuelModel,
    /// Fuel moisture.
    pub moisture: Moisture,
    /// Ignition points.
    pub ignitions: Vec<Ignition>,
    /// Wind over time.
    pub wind: Vec<WindSegment>,
    /// Time after which the fire is no longer followed, s.
    pub horizon_s: f64,
}

const NAMES: [&str; 4] = ["three-zones", "two-zones-slow", "two-zones-original", "two-zones-fast"];

fn ignition(x_m: f64, y_m: f64) -> Ignition {
    Ignition { x_m, y_m, t_s: 0.0 }
}

fn wind(start_s: f64, speed_20ft_m_s: f64, from_deg: f64) -> WindSegment {
    WindSegment { start_s, speed_20ft_m_s, from_deg }
}

impl Scenario {
    /// Names of the built-in scenarios.
    pub fn names() -> &'static [&'static str] {
        &NAMES
    }

    /// The built-in scenario of this name, or `None`.
    pub fn builtin(name: &str) -> Option<Self> {
        let two_zones = |speed_m_s| {
            (
                "GR2",
                vec![ignition(1200.0, 3000.0), ignition(1650.0, 1800.0)],
                vec![wind(0.0, speed_m_s, 250.0)],
                14_400.0,
            )
        };
        let (code, ignitions, wind, horizon_s) = match name {
            "three-zones" => (
                "GS2",
                vec![ignition(3600.0, 4500.0), ignition(4500.0, 2100.0), ignition(3150.0, 3000.0)],
                vec![wind(0.0, 6.0, 110.0), wind(6000.0, 7.0, 100.0), wind(12_000.0, 5.8, 80.0)],
                18_000.0,
            ),
            "two-zones-slow" => two_zones(5.0),
            "two-zones-original" => two_zones(6.6),
            "two-zones-fast" => two_zones(8.0),
            _ => return None,
        };
        let fuel = *FuelModel::by_code(code).ok()?;
        Some(Self {
            name: name.to_owned(),
            grid: Grid::default(),
            fuel,
            moisture: Moisture::default(),
            ignitions,
            wind,
            horizon_s,
        })
    }

    /// The spread run this scenario describes.
    pub fn input(&self) -> spread::Input {
        spread::Input {
            grid: self.grid,
            fuel: FuelMap::Uniform(self.fuel),
            terrain: Terrain::Flat,
            moisture: self.moisture,
            ignitions: self.ignitions.clone(),
            wind: self.wind.clone(),
            horizon_s: self.horizon_s,
            stencil_radius: DEFAULT_STENCIL_RADIUS,
        }
    }

    /// Generates the fire: arrival times to the horizon.
    ///
    /// # Errors
    /// [`SpreadError`] if the scenario is invalid (never for a built-in one).
    pub fn generate(&self) -> Result<Raster, SpreadError> {
        spread::run(&self.input())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fire::spread::count_components;

    fn generate(name: &str) -> Raster {
        Scenario::builtin(name).unwrap().generate().unwrap()
    }

    fn km2(r: &Raster, t_s: f64) -> f64 {
        r.burned_area_m2(t_s) / 1e6
    }

    fn assert_within(got: f64, want: f64, what: &str) {
        assert!((got / want - 1.0).abs() <= 0.10, "{what}: {got:.3} km², expected {want} km² ± 10 %");
    }

    /// No burned cell on the outermost ring of the grid: the fire stayed inside.
    fn inside(r: &Raster) -> bool {
        (0..r.cols).all(|c| r.get(c, 0).is_none() && r.get(c, r.rows - 1).is_none())
            && (0..r.rows).all(|w| r.get(0, w).is_none() && r.get(r.cols - 1, w).is_none())
    }

    #[test]
    fn every_name_is_a_valid_builtin() {
        for name in Scenario::names() {
            let s = Scenario::builtin(name).unwrap();
            assert_eq!(s.name, *name);
            assert_eq!(spread::run(&s.input()).map(|_| ()), Ok(()));
        }
        assert_eq!(Scenario::builtin("four-zones"), None);
    }

    #[test]
    fn three_zones_areas_and_merging() {
        let r = generate("three-zones");
        assert_within(km2(&r, 6000.0), 1.2, "6000 s");
        assert_within(km2(&r, 12_000.0), 5.5, "12000 s");
        assert_within(km2(&r, 18_000.0), 10.8, "18000 s");
        assert_eq!(count_components(&r, 2000.0), 3);
        assert_eq!(count_components(&r, 6000.0), 3);
        assert_eq!(count_components(&r, 12_000.0), 2);
        assert_eq!(count_components(&r, 18_000.0), 1);
        assert!(inside(&r));
        // Each ignition burns from 0 s.
        let s = Scenario::builtin("three-zones").unwrap();
        for ig in &s.ignitions {
            let (c, w) = s.grid.cell_of(ig.x_m, ig.y_m).unwrap();
            assert_eq!(r.get(c, w), Some(0.0));
        }
    }

    #[test]
    fn two_zones_grow_with_the_wind() {
        let [slow, original, fast] = ["two-zones-slow", "two-zones-original", "two-zones-fast"].map(generate);
        let end = 14_400.0;
        assert_within(km2(&original, end), 9.4, "two-zones-original at 14400 s");
        assert!(km2(&slow, end) < 0.8 * km2(&original, end));
        assert!(km2(&fast, end) > 1.2 * km2(&original, end));
        for r in [&slow, &original, &fast] {
            assert_eq!(count_components(r, 3600.0), 2);
            assert_eq!(count_components(r, end), 1);
            assert!(inside(r));
        }
        // A faster wind merges the zones sooner.
        let merged_at =
            |r: &Raster| (1..=72).map(|k| k as f64 * 200.0).find(|&t| count_components(r, t) == 1).unwrap();
        let (s, o, f) = (merged_at(&slow), merged_at(&original), merged_at(&fast));
        assert!(f < o && o < s, "merge times {f} s, {o} s, {s} s");
    }
}
