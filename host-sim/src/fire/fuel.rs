//! The standard surface fuel models and fuel moisture.
//!
//! Two sets, as Behave (BehavePlus) files them:
//!
//! - the 13 models of Anderson (1982), `FM1`–`FM13`, numbers 1–13 — static: live fuel stays
//!   live. The live load of `FM4`, `FM5`, `FM7` and `FM10` is live *woody*, that of `FM2` live
//!   *herbaceous*; filing the live load of `FM4`/`FM10` as herbaceous makes them 27–32 % faster
//!   with the default moistures.
//! - the 40 models of Scott & Burgan (2005, RMRS-GTR-153), `GR1`–`SB4`, numbers 101–204. The
//!   dynamic ones (marked "D" in the report: every model with a live herbaceous load) transfer
//!   part of the live herbaceous load to a dead herbaceous class by the curing rule of
//!   [`cured_fraction`].
//!
//! Loads, surface-area-to-volume (SAV) ratios and depths are published in US customary units;
//! they are converted once to SI here, and the Rothermel code converts back to the units its
//! empirical fits were made in. Anderson's loads are Behave's lb/ft² values (rounded to three
//! decimals as Behave has them), Scott & Burgan's are the report's t/ac values. The 10-h and
//! 100-h SAV ratios are fixed at 109 and 30 ft⁻¹ for every model.
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)
)]

use std::fmt;

/// kg/m² per lb/ft².
pub const KG_M2_PER_LB_FT2: f64 = 0.453_592_37 / (0.3048 * 0.3048);
/// lb/ft² per short ton per acre.
pub const LB_FT2_PER_TON_AC: f64 = 2000.0 / 43_560.0;
/// m⁻¹ per ft⁻¹.
pub const PER_M_PER_PER_FT: f64 = 1.0 / 0.3048;
/// kJ/kg per Btu/lb.
pub const KJ_KG_PER_BTU_LB: f64 = 2.326;
/// SAV ratio of the 10-h class, m⁻¹ (109 ft⁻¹).
pub const SAV_10H_M_INV: f64 = 109.0 * PER_M_PER_PER_FT;
/// SAV ratio of the 100-h class, m⁻¹ (30 ft⁻¹).
pub const SAV_100H_M_INV: f64 = 30.0 * PER_M_PER_PER_FT;

/// A surface fuel model: what a fuel bed holds, per unit ground area, and how it burns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FuelModel {
    /// Standard number (1–13 Anderson, 101–204 Scott & Burgan).
    pub number: u16,
    /// Standard code, e.g. `"FM1"`, `"GR2"`.
    pub code: &'static str,
    /// Short description.
    pub name: &'static str,
    /// Dead 1-h load (< 6 mm), oven-dry kg/m².
    pub load_1h_kg_m2: f64,
    /// Dead 10-h load (6–25 mm), kg/m².
    pub load_10h_kg_m2: f64,
    /// Dead 100-h load (25–75 mm), kg/m².
    pub load_100h_kg_m2: f64,
    /// Live herbaceous load, kg/m².
    pub load_herb_kg_m2: f64,
    /// Live woody load, kg/m².
    pub load_woody_kg_m2: f64,
    /// SAV ratio of the dead 1-h class, m⁻¹.
    pub sav_1h_m_inv: f64,
    /// SAV ratio of the live herbaceous class (and of cured herbage), m⁻¹.
    pub sav_herb_m_inv: f64,
    /// SAV ratio of the live woody class, m⁻¹.
    pub sav_woody_m_inv: f64,
    /// Fuel bed depth, m.
    pub depth_m: f64,
    /// Dead-fuel moisture of extinction, fraction of dry mass.
    pub mx_dead: f64,
    /// Low heat content of dead fuel, kJ/kg.
    pub heat_dead_kj_kg: f64,
    /// Low heat content of live fuel, kJ/kg.
    pub heat_live_kj_kg: f64,
    /// Whether cured live herbaceous load transfers to dead (Scott & Burgan dynamic models).
    pub dynamic: bool,
}

/// Fuel moisture content, fractions of oven-dry mass (0.06 = 6 %).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moisture {
    /// Dead 1-h fuel (also used for cured herbage).
    pub dead_1h: f64,
    /// Dead 10-h fuel.
    pub dead_10h: f64,
    /// Dead 100-h fuel.
    pub dead_100h: f64,
    /// Live herbaceous fuel; it also sets the curing of dynamic models.
    pub live_herb: f64,
    /// Live woody fuel.
    pub live_woody: f64,
}

impl Default for Moisture {
    /// The reference data's moistures: 6, 7, 8, 60 and 90 %.
    fn default() -> Self {
        Self { dead_1h: 0.06, dead_10h: 0.07, dead_100h: 0.08, live_herb: 0.60, live_woody: 0.90 }
    }
}

/// Largest moisture accepted, fraction: live foliage rarely exceeds 300 %; a larger value is
/// almost certainly a percentage given where a fraction was expected.
pub const MAX_MOISTURE: f64 = 5.0;

impl Moisture {
    /// Checks every class is a finite fraction in `[0, MAX_MOISTURE]`.
    ///
    /// # Errors
    /// [`FuelError::InvalidMoisture`] naming the first bad field.
    pub fn validate(&self) -> Result<(), FuelError> {
        let fields = [
            ("dead_1h", self.dead_1h),
            ("dead_10h", self.dead_10h),
            ("dead_100h", self.dead_100h),
            ("live_herb", self.live_herb),
            ("live_woody", self.live_woody),
        ];
        for (field, value) in fields {
            if !value.is_finite() || !(0.0..=MAX_MOISTURE).contains(&value) {
                return Err(FuelError::InvalidMoisture { field, value });
            }
        }
        Ok(())
    }
}

/// Fraction of the live herbaceous load of a dynamic model that is cured (and so counts as
/// dead), from the live herbaceous moisture `m_herb` (fraction).
///
/// Scott & Burgan (2005): fully cured at or below 30 %, uncured at or above 120 %, linear
/// between. Behave evaluates the line as `1.333 − 1.11·m`; that form is used here so the
/// loads match Behave's to the last digit.
pub fn cured_fraction(m_herb: f64) -> f64 {
    if m_herb < 0.30 {
        1.0
    } else if m_herb <= 1.20 {
        (1.333 - 1.11 * m_herb).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// Why a fuel model or moisture could not be used.
#[derive(Clone, Debug, PartialEq)]
pub enum FuelError {
    /// No standard model has this code.
    UnknownCode(String),
    /// No standard model has this number.
    UnknownNumber(u16),
    /// A moisture is negative, not finite or implausibly large.
    InvalidMoisture {
        /// The [`Moisture`] field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A fuel model field is negative, zero where it must not be, or not finite.
    InvalidModel {
        /// The model's code.
        code: &'static str,
        /// The [`FuelModel`] field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
}

impl fmt::Display for FuelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::UnknownCode(code) => write!(
                f,
                "unknown fuel model code {code:?} (expected FM1..FM13 or a Scott & Burgan code such as GR2)"
            ),
            Self::UnknownNumber(n) => {
                write!(
                    f,
                    "unknown fuel model number {n} (expected 1..13 or a Scott & Burgan number 101..204)"
                )
            }
            Self::InvalidMoisture { field, value } => write!(
                f,
                "moisture.{field} = {value}: expected a finite fraction of dry mass in [0, {MAX_MOISTURE}]"
            ),
            Self::InvalidModel { code, field, value } => {
                write!(f, "fuel model {code}: {field} = {value} is not a valid value")
            }
        }
    }
}

impl std::error::Error for FuelError {}

impl FuelModel {
    /// The standard model with this code (case-insensitive, surrounding spaces ignored).
    ///
    /// # Errors
    /// [`FuelError::UnknownCode`].
    pub fn by_code(code: &str) -> Result<&'static FuelModel, FuelError> {
        let wanted = code.trim();
        STANDARD
            .iter()
            .find(|m| m.code.eq_ignore_ascii_case(wanted))
            .ok_or_else(|| FuelError::UnknownCode(code.to_owned()))
    }

    /// The standard model with this number.
    ///
    /// # Errors
    /// [`FuelError::UnknownNumber`].
    pub fn by_number(number: u16) -> Result<&'static FuelModel, FuelError> {
        STANDARD.iter().find(|m| m.number == number).ok_or(FuelError::UnknownNumber(number))
    }

    /// Total oven-dry load, kg/m².
    pub fn total_load_kg_m2(&self) -> f64 {
        self.load_1h_kg_m2
            + self.load_10h_kg_m2
            + self.load_100h_kg_m2
            + self.load_herb_kg_m2
            + self.load_woody_kg_m2
    }

    /// Checks every field is physically possible, so that a custom model cannot produce NaN.
    ///
    /// # Errors
    /// [`FuelError::InvalidModel`] naming the first bad field.
    pub fn validate(&self) -> Result<(), FuelError> {
        let non_negative = [
            ("load_1h_kg_m2", self.load_1h_kg_m2),
            ("load_10h_kg_m2", self.load_10h_kg_m2),
            ("load_100h_kg_m2", self.load_100h_kg_m2),
            ("load_herb_kg_m2", self.load_herb_kg_m2),
            ("load_woody_kg_m2", self.load_woody_kg_m2),
        ];
        let positive = [
            ("sav_1h_m_inv", self.sav_1h_m_inv),
            ("sav_herb_m_inv", self.sav_herb_m_inv),
            ("sav_woody_m_inv", self.sav_woody_m_inv),
            ("depth_m", self.depth_m),
            ("mx_dead", self.mx_dead),
            ("heat_dead_kj_kg", self.heat_dead_kj_kg),
            ("heat_live_kj_kg", self.heat_live_kj_kg),
        ];
        let bad = |field, value| FuelError::InvalidModel { code: self.code, field, value };
        for (field, value) in non_negative {
            if !value.is_finite() || value < 0.0 {
                return Err(bad(field, value));
            }
        }
        for (field, value) in positive {
            if !value.is_finite() || value <= 0.0 {
                return Err(bad(field, value));
            }
        }
        Ok(())
    }
}

/// One of Anderson's 13: loads in lb/ft² as Behave files them, SAV in ft⁻¹, depth in ft,
/// heat 8000 Btu/lb, static.
#[allow(clippy::too_many_arguments)]
const fn anderson(
    number: u16,
    code: &'static str,
    name: &'static str,
    depth_ft: f64,
    mx_dead: f64,
    loads_lb_ft2: [f64; 5],
    sav_1h_ft: f64,
) -> FuelModel {
    FuelModel {
        number,
        code,
        name,
        load_1h_kg_m2: loads_lb_ft2[0] * KG_M2_PER_LB_FT2,
        load_10h_kg_m2: loads_lb_ft2[1] * KG_M2_PER_LB_FT2,
        load_100h_kg_m2: loads_lb_ft2[2] * KG_M2_PER_LB_FT2,
        load_herb_kg_m2: loads_lb_ft2[3] * KG_M2_PER_LB_FT2,
        load_woody_kg_m2: loads_lb_ft2[4] * KG_M2_PER_LB_FT2,
        sav_1h_m_inv: sav_1h_ft * PER_M_PER_PER_FT,
        sav_herb_m_inv: 1500.0 * PER_M_PER_PER_FT,
        sav_woody_m_inv: 1500.0 * PER_M_PER_PER_FT,
        depth_m: depth_ft * 0.3048,
        mx_dead,
        heat_dead_kj_kg: 8000.0 * KJ_KG_PER_BTU_LB,
        heat_live_kj_kg: 8000.0 * KJ_KG_PER_BTU_LB,
        dynamic: false,
    }
}

/// One of Scott & Burgan's 40: loads in t/ac, SAV (1 h, herb, woody) in ft⁻¹, depth in ft,
/// heat in Btu/lb.
#[allow(clippy::too_many_arguments)]
const fn scott_burgan(
    number: u16,
    code: &'static str,
    name: &'static str,
    depth_ft: f64,
    mx_dead: f64,
    heat_btu_lb: f64,
    loads_t_ac: [f64; 5],
    sav_ft: [f64; 3],
    dynamic: bool,
) -> FuelModel {
    let k = LB_FT2_PER_TON_AC * KG_M2_PER_LB_FT2;
    FuelModel {
        number,
        code,
        name,
        load_1h_kg_m2: loads_t_ac[0] * k,
        load_10h_kg_m2: loads_t_ac[1] * k,
        load_100h_kg_m2: loads_t_ac[2] * k,
        load_herb_kg_m2: loads_t_ac[3] * k,
        load_woody_kg_m2: loads_t_ac[4] * k,
        sav_1h_m_inv: sav_ft[0] * PER_M_PER_PER_FT,
        sav_herb_m_inv: sav_ft[1] * PER_M_PER_PER_FT,
        sav_woody_m_inv: sav_ft[2] * PER_M_PER_PER_FT,
        depth_m: depth_ft * 0.3048,
        mx_dead,
        heat_dead_kj_kg: heat_btu_lb * KJ_KG_PER_BTU_LB,
        heat_live_kj_kg: heat_btu_lb * KJ_KG_PER_BTU_LB,
        dynamic,
    }
}

const D: bool = true;
const S: bool = false;

/// Every standard burnable model: Anderson's 13, then Scott & Burgan's 40 in number order.
#[rustfmt::skip]
pub static STANDARD: [FuelModel; 53] = [
    anderson(1, "FM1", "Short grass", 1.0, 0.12, [0.034, 0.0, 0.0, 0.0, 0.0], 3500.0),
    anderson(2, "FM2", "Timber grass and understory", 1.0, 0.15, [0.092, 0.046, 0.023, 0.023, 0.0], 3000.0),
    anderson(3, "FM3", "Tall grass", 2.5, 0.25, [0.138, 0.0, 0.0, 0.0, 0.0], 1500.0),
    anderson(4, "FM4", "Chaparral", 6.0, 0.20, [0.230, 0.184, 0.092, 0.0, 0.230], 2000.0),
    anderson(5, "FM5", "Brush", 2.0, 0.20, [0.046, 0.023, 0.0, 0.0, 0.092], 2000.0),
    anderson(6, "FM6", "Dormant brush, hardwood slash", 2.5, 0.25, [0.069, 0.115, 0.092, 0.0, 0.0], 1750.0),
    anderson(7, "FM7", "Southern rough", 2.5, 0.40, [0.052, 0.086, 0.069, 0.0, 0.017], 1750.0),
    anderson(8, "FM8", "Short needle litter", 0.2, 0.30, [0.069, 0.046, 0.115, 0.0, 0.0], 2000.0),
    anderson(9, "FM9", "Long needle or hardwood litter", 0.2, 0.25, [0.134, 0.019, 0.007, 0.0, 0.0], 2500.0),
    anderson(10, "FM10", "Timber litter and understory",
        1.0, 0.25, [0.138, 0.092, 0.230, 0.0, 0.092], 2000.0),
    anderson(11, "FM11", "Light logging slash", 1.0, 0.15, [0.069, 0.207, 0.253, 0.0, 0.0], 1500.0),
    anderson(12, "FM12", "Medium logging slash", 2.3, 0.20, [0.184, 0.644, 0.759, 0.0, 0.0], 1500.0),
    anderson(13, "FM13", "Heavy logging slash", 3.0, 0.25, [0.322, 1.058, 1.288, 0.0, 0.0], 1500.0),
    // Grass.
    scott_burgan(101, "GR1", "Short, sparse dry climate grass",
        0.4, 0.15, 8000.0, [0.10, 0.0, 0.0, 0.30, 0.0], [2200.0, 2000.0, 1500.0], D),
    scott_burgan(102, "GR2", "Low load, dry climate grass",
        1.0, 0.15, 8000.0, [0.10, 0.0, 0.0, 1.00, 0.0], [2000.0, 1800.0, 1500.0], D),
    scott_burgan(103, "GR3", "Low load, very coarse, humid climate grass",
        2.0, 0.30, 8000.0, [0.10, 0.40, 0.0, 1.50, 0.0], [1500.0, 1300.0, 1500.0], D),
    scott_burgan(104, "GR4", "Moderate load, dry climate grass",
        2.0, 0.15, 8000.0, [0.25, 0.0, 0.0, 1.90, 0.0], [2000.0, 1800.0, 1500.0], D),
    scott_burgan(105, "GR5", "Low load, humid climate grass",
        1.5, 0.40, 8000.0, [0.40, 0.0, 0.0, 2.50, 0.0], [1800.0, 1600.0, 1500.0], D),
    scott_burgan(106, "GR6", "Moderate load, humid climate grass",
        1.5, 0.40, 9000.0, [0.10, 0.0, 0.0, 3.40, 0.0], [2200.0, 2000.0, 1500.0], D),
    scott_burgan(107, "GR7", "High load, dry climate grass",
        3.0, 0.15, 8000.0, [1.00, 0.0, 0.0, 5.40, 0.0], [2000.0, 1800.0, 1500.0], D),
    scott_burgan(108, "GR8", "High load, very coarse, humid climate grass",
        4.0, 0.30, 8000.0, [0.50, 1.00, 0.0, 7.30, 0.0], [1500.0, 1300.0, 1500.0], D),
    scott_burgan(109, "GR9", "Very high load, humid climate grass",
        5.0, 0.40, 8000.0, [1.00, 1.00, 0.0, 9.00, 0.0], [1800.0, 1600.0, 1500.0], D),
    // Grass-shrub.
    scott_burgan(121, "GS1", "Low load, dry climate grass-shrub",
        0.9, 0.15, 8000.0, [0.20, 0.0, 0.0, 0.50, 0.65], [2000.0, 1800.0, 1800.0], D),
    scott_burgan(122, "GS2", "Moderate load, dry climate grass-shrub",
        1.5, 0.15, 8000.0, [0.50, 0.50, 0.0, 0.60, 1.00], [2000.0, 1800.0, 1800.0], D),
    scott_burgan(123, "GS3", "Moderate load, humid climate grass-shrub",
        1.8, 0.40, 8000.0, [0.30, 0.25, 0.0, 1.45, 1.25], [1800.0, 1600.0, 1600.0], D),
    scott_burgan(124, "GS4", "High load, humid climate grass-shrub",
        2.1, 0.40, 8000.0, [1.90, 0.30, 0.10, 3.40, 7.10], [1800.0, 1600.0, 1600.0], D),
    // Shrub.
    scott_burgan(141, "SH1", "Low load, dry climate shrub",
        1.0, 0.15, 8000.0, [0.25, 0.25, 0.0, 0.15, 1.30], [2000.0, 1800.0, 1600.0], D),
    scott_burgan(142, "SH2", "Moderate load, dry climate shrub",
        1.0, 0.15, 8000.0, [1.35, 2.40, 0.75, 0.0, 3.85], [2000.0, 1800.0, 1600.0], S),
    scott_burgan(143, "SH3", "Moderate load, humid climate shrub",
        2.4, 0.40, 8000.0, [0.45, 3.00, 0.0, 0.0, 6.20], [1600.0, 1800.0, 1400.0], S),
    scott_burgan(144, "SH4", "Low load, humid climate timber-shrub",
        3.0, 0.30, 8000.0, [0.85, 1.15, 0.20, 0.0, 2.55], [2000.0, 1800.0, 1600.0], S),
    scott_burgan(145, "SH5", "High load, dry climate shrub",
        6.0, 0.15, 8000.0, [3.60, 2.10, 0.0, 0.0, 2.90], [750.0, 1800.0, 1600.0], S),
    scott_burgan(146, "SH6", "Low load, humid climate shrub",
        2.0, 0.30, 8000.0, [2.90, 1.45, 0.0, 0.0, 1.40], [750.0, 1800.0, 1600.0], S),
    scott_burgan(147, "SH7", "Very high load, dry climate shrub",
        6.0, 0.15, 8000.0, [3.50, 5.30, 2.20, 0.0, 3.40], [750.0, 1800.0, 1600.0], S),
    scott_burgan(148, "SH8", "High load, humid climate shrub",
        3.0, 0.40, 8000.0, [2.05, 3.40, 0.85, 0.0, 4.35], [750.0, 1800.0, 1600.0], S),
    scott_burgan(149, "SH9", "Very high load, humid climate shrub",
        4.4, 0.40, 8000.0, [4.50, 2.45, 0.0, 1.55, 7.00], [750.0, 1800.0, 1500.0], D),
    // Timber-understory.
    scott_burgan(161, "TU1", "Light load, dry climate timber-grass-shrub",
        0.6, 0.20, 8000.0, [0.20, 0.90, 1.50, 0.20, 0.90], [2000.0, 1800.0, 1600.0], D),
    scott_burgan(162, "TU2", "Moderate load, humid climate timber-shrub",
        1.0, 0.30, 8000.0, [0.95, 1.80, 1.25, 0.0, 0.20], [2000.0, 1800.0, 1600.0], S),
    scott_burgan(163, "TU3", "Moderate load, humid climate timber-grass-shrub",
        1.3, 0.30, 8000.0, [1.10, 0.15, 0.25, 0.65, 1.10], [1800.0, 1600.0, 1400.0], D),
    scott_burgan(164, "TU4", "Dwarf conifer with understory",
        0.5, 0.12, 8000.0, [4.50, 0.0, 0.0, 0.0, 2.00], [2300.0, 1800.0, 2000.0], S),
    scott_burgan(165, "TU5", "Very high load, dry climate timber-shrub",
        1.0, 0.25, 8000.0, [4.00, 4.00, 3.00, 0.0, 3.00], [1500.0, 1800.0, 750.0], S),
    // Timber litter.
    scott_burgan(181, "TL1", "Low load compact conifer litter",
        0.2, 0.30, 8000.0, [1.00, 2.20, 3.60, 0.0, 0.0], [2000.0, 1800.0, 1600.0], S),
    scott_burgan(182, "TL2", "Low load broadleaf litter",
        0.2, 0.25, 8000.0, [1.40, 2.30, 2.20, 0.0, 0.0], [2000.0, 1800.0, 1600.0], S),
    scott_burgan(183, "TL3", "Moderate load conifer litter",
        0.3, 0.20, 8000.0, [0.50, 2.20, 2.80, 0.0, 0.0], [2000.0, 1800.0, 1600.0], S),
    scott_burgan(184, "TL4", "Small downed logs",
        0.4, 0.25, 8000.0, [0.50, 1.50, 4.20, 0.0, 0.0], [2000.0, 1800.0, 1600.0], S),
    scott_burgan(185, "TL5", "High load conifer litter",
        0.6, 0.25, 8000.0, [1.15, 2.50, 4.40, 0.0, 0.0], [2000.0, 1800.0, 1600.0], S),
    scott_burgan(186, "TL6", "Moderate load broadleaf litter",
        0.3, 0.25, 8000.0, [2.40, 1.20, 1.20, 0.0, 0.0], [2000.0, 1800.0, 1600.0], S),
    scott_burgan(187, "TL7", "Large downed logs",
        0.4, 0.25, 8000.0, [0.30, 1.40, 8.10, 0.0, 0.0], [2000.0, 1800.0, 1600.0], S),
    scott_burgan(188, "TL8", "Long-needle litter",
        0.3, 0.35, 8000.0, [5.80, 1.40, 1.10, 0.0, 0.0], [1800.0, 1800.0, 1600.0], S),
    scott_burgan(189, "TL9", "Very high load broadleaf litter",
        0.6, 0.35, 8000.0, [6.65, 3.30, 4.15, 0.0, 0.0], [1800.0, 1800.0, 1600.0], S),
    // Slash-blowdown.
    scott_burgan(201, "SB1", "Low load activity fuel",
        1.0, 0.25, 8000.0, [1.50, 3.00, 11.00, 0.0, 0.0], [2000.0, 1800.0, 1600.0], S),
    scott_burgan(202, "SB2", "Moderate load activity fuel or low load blowdown",
        1.0, 0.25, 8000.0, [4.50, 4.25, 4.00, 0.0, 0.0], [2000.0, 1800.0, 1600.0], S),
    scott_burgan(203, "SB3", "High load activity fuel or moderate load blowdown",
        1.2, 0.25, 8000.0, [5.50, 2.75, 3.00, 0.0, 0.0], [2000.0, 1800.0, 1600.0], S),
    scott_burgan(204, "SB4", "High load blowdown",
        2.7, 0.25, 8000.0, [5.25, 3.50, 5.25, 0.0, 0.0], [2000.0, 1800.0, 1600.0], S),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookup_by_code_and_number_agree() {
        for m in &STANDARD {
            assert_eq!(FuelModel::by_code(m.code).map(|f| f.number), Ok(m.number));
            assert_eq!(FuelModel::by_number(m.number).map(|f| f.code), Ok(m.code));
        }
        assert_eq!(FuelModel::by_code(" gr2 ").map(|f| f.number), Ok(102));
    }

    #[test]
    fn codes_and_numbers_are_unique_and_all_valid() {
        for (i, a) in STANDARD.iter().enumerate() {
            assert_eq!(a.validate(), Ok(()), "{}", a.code);
            for b in STANDARD.iter().skip(i + 1) {
                assert_ne!(a.code, b.code);
                assert_ne!(a.number, b.number);
            }
        }
        assert_eq!(STANDARD.iter().filter(|m| m.number <= 13).count(), 13);
        assert_eq!(STANDARD.iter().filter(|m| m.number > 100).count(), 40);
    }

    #[test]
    fn unknown_code_and_number_are_errors() {
        assert_eq!(FuelModel::by_code("FM14"), Err(FuelError::UnknownCode("FM14".into())));
        assert_eq!(FuelModel::by_number(14), Err(FuelError::UnknownNumber(14)));
        assert!(FuelError::UnknownCode("XX".into()).to_string().contains("XX"));
    }

    #[test]
    fn published_values_survive_the_unit_conversion() {
        // FM1: 0.74 t/ac of 3500 ft⁻¹ grass, 1 ft deep (Anderson 1982, table 1).
        let fm1 = FuelModel::by_code("FM1").unwrap();
        assert!((fm1.load_1h_kg_m2 / KG_M2_PER_LB_FT2 / LB_FT2_PER_TON_AC - 0.74).abs() < 0.002);
        assert!((fm1.sav_1h_m_inv * 0.3048 - 3500.0).abs() < 1e-9);
        assert!((fm1.depth_m - 0.3048).abs() < 1e-12);
        // GR2: 1.0 t/ac live herbaceous, dynamic.
        let gr2 = FuelModel::by_code("GR2").unwrap();
        assert!((gr2.load_herb_kg_m2 - 0.224_17).abs() < 1e-4);
        assert!(gr2.dynamic && !fm1.dynamic);
        // FM4 and FM10 file their live load as woody.
        for code in ["FM4", "FM10"] {
            let m = FuelModel::by_code(code).unwrap();
            assert_eq!(m.load_herb_kg_m2, 0.0);
            assert!(m.load_woody_kg_m2 > 0.0);
        }
    }

    #[test]
    fn curing_rule() {
        assert_eq!(cured_fraction(0.2), 1.0);
        assert!((cured_fraction(0.6) - (1.333 - 0.666)).abs() < 1e-12);
        assert_eq!(cured_fraction(1.3), 0.0);
        assert!(cured_fraction(1.2) < 0.01);
    }

    #[test]
    fn moisture_validation_names_the_field() {
        assert_eq!(Moisture::default().validate(), Ok(()));
        let bad = Moisture { dead_10h: -0.1, ..Moisture::default() };
        assert_eq!(bad.validate(), Err(FuelError::InvalidMoisture { field: "dead_10h", value: -0.1 }));
        let pct = Moisture { live_herb: 60.0, ..Moisture::default() };
        assert!(pct.validate().unwrap_err().to_string().contains("live_herb"));
        let nan = Moisture { dead_1h: f64::NAN, ..Moisture::default() };
        assert!(nan.validate().is_err());
    }

    #[test]
    fn custom_model_validation() {
        let mut m = *FuelModel::by_code("FM1").unwrap();
        m.depth_m = 0.0;
        assert!(matches!(m.validate(), Err(FuelError::InvalidModel { field: "depth_m", .. })));
    }
}
