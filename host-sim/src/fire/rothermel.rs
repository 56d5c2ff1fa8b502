//! Rothermel (1972) surface fire spread, in the Albini (1976) formulation Behave uses.
//!
//! References: Rothermel, R. C. (1972), *A mathematical model for predicting fire spread in
//! wildland fuels*, INT-115; Albini, F. A. (1976), *Estimating wildfire behavior and effects*,
//! INT-30; Andrews, P. L. (2018), *The Rothermel surface fire spread model and associated
//! developments: a comprehensive explanation*, RMRS-GTR-371; Anderson, H. E. (1983),
//! *Predicting wind-driven wild land fire size and shape*, INT-305. The empirical fits are in US customary units (lb, ft, min, Btu), so the
//! computation runs in those units and converts at the boundary; everything public is SI.
//!
//! # The model
//! Fuel particles are grouped into a dead category (1 h, 10 h, 100 h and, for dynamic models,
//! cured herbage) and a live one (herbaceous, woody). For particle *j* of category *i* with
//! load `w`, SAV `σ` and moisture `M`, surface area `a = w σ / ρp` (ρp = 32 lb/ft³) gives the
//! weights `f_ij = a_ij / A_i`, `f_i = A_i / A_T`. Then, with `S_T = 0.0555`, `S_e = 0.01`:
//!
//! - characteristic SAV `σ = Σ f_i Σ f_ij σ_ij`; packing ratio `β = Σ w / (ρp δ)`,
//!   optimum `β_op = 3.348 σ^-0.8189`;
//! - net loads `W_n,i = Σ g_ij w_ij (1 − S_T)`, where `g_ij` sums `f_ij` over the particles of
//!   the same SAV size class (≥ 1200, 192, 96, 48, 16 ft⁻¹; Albini 1976's weighting);
//! - moisture damping `η_M = 1 − 2.59 r + 5.11 r² − 3.52 r³`, `r = min(M_i / M_x,i, 1)`, the
//!   live moisture of extinction from the fine dead/live load ratio
//!   `M_x,live = max(2.9 W′ (1 − M_f,dead / M_x,dead) − 0.226, M_x,dead)`, with
//!   `W′ = Σ_dead w e^(−138/σ) / Σ_live w e^(−500/σ)`; mineral damping `η_s = 0.174 S_e^−0.19`;
//! - reaction intensity `I_R = Γ′ Σ_i W_n,i h_i η_M,i η_s,i` with
//!   `Γ′ = Γ′_max (β/β_op)^A e^(A (1 − β/β_op))`, `Γ′_max = σ^1.5 / (495 + 0.0594 σ^1.5)`,
//!   `A = 133 σ^−0.7913`;
//! - propagating flux ratio `ξ = e^((0.792 + 0.681 σ^0.5)(β + 0.1)) / (192 + 0.2595 σ)`;
//! - heat sink `ρ_b ε Q_ig = ρ_b Σ f_i Σ f_ij e^(−138/σ_ij) (250 + 1116 M_ij)`;
//! - no-wind, no-slope rate `R₀ = I_R ξ / (ρ_b ε Q_ig)`;
//! - wind factor `φ_w = C U^B (β/β_op)^−E` (U midflame, ft/min), `C = 7.47 e^(−0.133 σ^0.55)`,
//!   `B = 0.02526 σ^0.54`, `E = 0.715 e^(−3.59·10⁻⁴ σ)`; slope factor `φ_s = 5.275 β^−0.3 tan²θ`;
//! - wind at an angle to upslope: the rate vectors `R₀ φ_s` (upslope) and `R₀ φ_w` (downwind)
//!   add; the head rate is `R₀ (1 + |φ_s + φ_w|)` along their sum (Behave's vector method —
//!   the wind is not projected onto the slope plane);
//! - effective wind `U_E = (φ_E (β/β_op)^E / C)^(1/B)`, capped at Behave's default limit
//!   `U_E ≤ 0.9 I_R` (ft/min with I_R in Btu/ft²/min), in which case `φ_E = C U_lim^B (β/β_op)^−E`;
//! - midflame wind from the 20-ft wind by the unsheltered wind adjustment factor
//!   `WAF = 1.83 / ln((20 + 0.36 H) / (0.13 H))`, H the fuel bed depth in ft;
//! - the fire ellipse: length-to-width `L/W = 0.936 e^(0.1147 U_E) + 0.461 e^(−0.0692 U_E) −
//!   0.397` (U_E in mi/h; Anderson 1983 as BehavePlus uses it, at most 8), eccentricity
//!   `e = √(L/W² − 1) / (L/W)`, backing rate `R_b = R (1 − e)/(1 + e)`, and, with the ignition
//!   at the rear focus, the rate at angle ψ from the head `R_ψ = R (1 − e)/(1 − e cos ψ)`, so the
//!   flanking rate (ψ = 90°) is `R (1 − e)`;
//! - Byram's fireline intensity `I_B = R I_R t_r` with residence time `t_r = 384 / σ` min, and
//!   flame length `L_f = 0.45 I_B^0.46` (ft, Btu/ft/s).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)
)]

use std::fmt;

use super::fuel::{FuelError, FuelModel, KG_M2_PER_LB_FT2, KJ_KG_PER_BTU_LB, Moisture, cured_fraction};

/// m/s per ft/min.
const M_S_PER_FT_MIN: f64 = 0.3048 / 60.0;
/// kW/m per Btu/ft/s.
const KW_M_PER_BTU_FT_S: f64 = 1.055_055_852_62 / 0.3048;
/// kW/m² per Btu/ft²/min.
const KW_M2_PER_BTU_FT2_MIN: f64 = 1.055_055_852_62 / (0.3048 * 0.3048 * 60.0);
/// Oven-dry particle density, lb/ft³ (Albini 1976).
const PARTICLE_DENSITY_LB_FT3: f64 = 32.0;
/// Total mineral content, fraction.
const TOTAL_SILICA: f64 = 0.0555;
/// Effective (silica-free) mineral content, fraction.
const EFFECTIVE_SILICA: f64 = 0.01;
/// Behave's upper bound on the ellipse length-to-width ratio of a surface fire.
pub const MAX_LW_RATIO: f64 = 8.0;

/// Where a wind speed was measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WindHeight {
    /// At midflame height: used as is.
    Midflame,
    /// 20 ft (6.1 m) above the vegetation, open: reduced by the unsheltered wind adjustment
    /// factor of the fuel bed.
    TwentyFoot,
}

/// Wind and terrain at a point. Directions are ENU headings (from +x, counter-clockwise, rad);
/// only their difference matters to the rate, the heading of the result is in the same frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conditions {
    /// Wind speed at `wind_height`, m/s.
    pub wind_m_s: f64,
    /// Where `wind_m_s` was measured.
    pub wind_height: WindHeight,
    /// Direction the wind blows *toward*, rad.
    pub wind_toward_rad: f64,
    /// Terrain slope as rise over run (0.3 = 30 %).
    pub slope: f64,
    /// Direction of steepest ascent, rad (irrelevant on flat ground).
    pub upslope_rad: f64,
}

impl Conditions {
    /// No wind, flat ground.
    pub const CALM_FLAT: Self = Self {
        wind_m_s: 0.0,
        wind_height: WindHeight::Midflame,
        wind_toward_rad: 0.0,
        slope: 0.0,
        upslope_rad: 0.0,
    };

    /// Checks speeds and slope are finite and non-negative, angles finite.
    ///
    /// # Errors
    /// [`RothermelError::InvalidCondition`] naming the field.
    pub fn validate(&self) -> Result<(), RothermelError> {
        let bad = |field, value| Err(RothermelError::InvalidCondition { field, value });
        if !self.wind_m_s.is_finite() || self.wind_m_s < 0.0 {
            return bad("wind_m_s", self.wind_m_s);
        }
        if !self.slope.is_finite() || self.slope < 0.0 {
            return bad("slope", self.slope);
        }
        if !self.wind_toward_rad.is_finite() {
            return bad("wind_toward_rad", self.wind_toward_rad);
        }
        if !self.upslope_rad.is_finite() {
            return bad("upslope_rad", self.upslope_rad);
        }
        Ok(())
    }
}

/// Surface fire behaviour at a point: the spread ellipse and the head fire's intensity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceFire {
    /// Head (maximum) rate of spread, m/s.
    pub ros_head_m_s: f64,
    /// Backing rate, opposite the head, m/s.
    pub ros_back_m_s: f64,
    /// Flanking rate, at 90° from the head measured from the ignition point, m/s.
    pub ros_flank_m_s: f64,
    /// No-wind, no-slope rate R₀, m/s.
    pub ros_no_wind_m_s: f64,
    /// Ellipse length-to-width ratio.
    pub lw_ratio: f64,
    /// Ellipse eccentricity.
    pub eccentricity: f64,
    /// Direction of maximum spread, ENU heading, rad.
    pub heading_rad: f64,
    /// Midflame wind used, m/s.
    pub midflame_wind_m_s: f64,
    /// Effective wind speed (wind and slope together), after the limit, m/s.
    pub effective_wind_m_s: f64,
    /// Reaction intensity, kW/m².
    pub reaction_intensity_kw_m2: f64,
    /// Head fireline intensity (Byram), kW/m.
    pub fireline_intensity_kw_m: f64,
    /// Head flame length (Byram), m.
    pub flame_length_m: f64,
    /// Whether the effective-wind-speed limit capped the head rate.
    pub wind_limited: bool,
}

impl SurfaceFire {
    /// Rate of spread in ENU direction `direction_rad`, measured from the ignition point (the
    /// ellipse's rear focus), m/s.
    pub fn ros_at_m_s(&self, direction_rad: f64) -> f64 {
        let e = self.eccentricity;
        self.ros_head_m_s * (1.0 - e) / (1.0 - e * (direction_rad - self.heading_rad).cos())
    }
}

/// Why a fire behaviour could not be computed.
#[derive(Clone, Debug, PartialEq)]
pub enum RothermelError {
    /// The fuel model or the moisture is invalid.
    Fuel(FuelError),
    /// A wind or terrain value is invalid.
    InvalidCondition {
        /// The [`Conditions`] field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
}

impl fmt::Display for RothermelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Fuel(e) => e.fmt(f),
            Self::InvalidCondition { field, value } => {
                write!(f, "conditions.{field} = {value}: expected a finite value (speeds and slope >= 0)")
            }
        }
    }
}

impl std::error::Error for RothermelError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Fuel(e) => Some(e),
            Self::InvalidCondition { .. } => None,
        }
    }
}

impl From<FuelError> for RothermelError {
    fn from(e: FuelError) -> Self {
        Self::Fuel(e)
    }
}

/// Everything about a fuel bed that does not depend on wind or slope, computed once per fuel
/// model and moisture so that a spread simulation evaluates only the wind/slope part per cell.
/// Internal fields are in the model's customary units (ft, min, Btu, lb).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fuelbed {
    r0_ft_min: f64,
    reaction_intensity_btu_ft2_min: f64,
    sigma_ft_inv: f64,
    packing_ratio: f64,
    relative_packing_ratio: f64,
    wind_b: f64,
    wind_c: f64,
    wind_e: f64,
    slope_k: f64,
    residence_min: f64,
    waf: f64,
}

#[derive(Clone, Copy)]
struct Particle {
    load_lb_ft2: f64,
    sav_ft_inv: f64,
    moisture: f64,
}

impl Particle {
    fn area(&self) -> f64 {
        self.load_lb_ft2 * self.sav_ft_inv / PARTICLE_DENSITY_LB_FT3
    }
}

/// A life category's surface-area-weighted properties.
#[derive(Default)]
struct Category {
    area: f64,
    sav_ft_inv: f64,
    moisture: f64,
    net_load_lb_ft2: f64,
    heat_btu_lb: f64,
    silica: f64,
    /// Σ f_ij e^(−138/σ) (250 + 1116 M): the category's part of the heat sink per unit ρ_b.
    heat_sink_btu_lb: f64,
}

/// Albini's SAV size classes, for the net-load weighting; `None` below 16 ft⁻¹.
fn size_class(sav_ft_inv: f64) -> Option<usize> {
    [1200.0, 192.0, 96.0, 48.0, 16.0].iter().position(|&lower| sav_ft_inv >= lower)
}

impl Category {
    fn new(particles: &[Particle], heat_btu_lb: f64) -> Self {
        let area: f64 = particles.iter().map(Particle::area).sum();
        if area <= 0.0 {
            return Self::default();
        }
        let mut class_fraction = [0.0; 5];
        for p in particles {
            if let Some(slot) = size_class(p.sav_ft_inv).and_then(|k| class_fraction.get_mut(k)) {
                *slot += p.area() / area;
            }
        }
        let mut c = Self { area, heat_btu_lb, silica: EFFECTIVE_SILICA, ..Self::default() };
        for p in particles {
            let f = p.area() / area;
            let g = size_class(p.sav_ft_inv).and_then(|k| class_fraction.get(k)).copied().unwrap_or(0.0);
            c.sav_ft_inv += f * p.sav_ft_inv;
            c.moisture += f * p.moisture;
            c.net_load_lb_ft2 += g * p.load_lb_ft2 * (1.0 - TOTAL_SILICA);
            c.heat_sink_btu_lb += f * (-138.0 / p.sav_ft_inv).exp() * (250.0 + 1116.0 * p.moisture);
        }
        c
    }

    /// Rothermel's moisture damping coefficient.
    fn moisture_damping(&self, mx: f64) -> f64 {
        let r = self.moisture / mx;
        if r.is_nan() || r >= 1.0 { 0.0 } else { 1.0 - 2.59 * r + 5.11 * r * r - 3.52 * r * r * r }
    }

    /// Mineral damping coefficient.
    fn mineral_damping(&self) -> f64 {
        if self.silica <= 0.0 { 0.0 } else { (0.174 * self.silica.powf(-0.19)).min(1.0) }
    }
}

impl Fuelbed {
    /// Computes the wind- and slope-independent part of the model.
    ///
    /// # Errors
    /// [`FuelError`] when the fuel model or the moisture is invalid.
    pub fn new(fuel: &FuelModel, moisture: &Moisture) -> Result<Self, FuelError> {
        fuel.validate()?;
        moisture.validate()?;
        let lb = |kg_m2: f64| kg_m2 / KG_M2_PER_LB_FT2;
        let per_ft = |m_inv: f64| m_inv * 0.3048;
        let depth_ft = fuel.depth_m / 0.3048;

        let mut herb = lb(fuel.load_herb_kg_m2);
        let mut cured = 0.0;
        if fuel.dynamic && herb > 0.0 {
            cured = herb * cured_fraction(moisture.live_herb);
            herb -= cured;
        }
        let p = |load_lb_ft2, sav_ft_inv, moisture| Particle { load_lb_ft2, sav_ft_inv, moisture };
        let dead = [
            p(lb(fuel.load_1h_kg_m2), per_ft(fuel.sav_1h_m_inv), moisture.dead_1h),
            p(lb(fuel.load_10h_kg_m2), 109.0, moisture.dead_10h),
            p(lb(fuel.load_100h_kg_m2), 30.0, moisture.dead_100h),
            p(cured, per_ft(fuel.sav_herb_m_inv), moisture.dead_1h),
        ];
        let live = [
            p(herb, per_ft(fuel.sav_herb_m_inv), moisture.live_herb),
            p(lb(fuel.load_woody_kg_m2), per_ft(fuel.sav_woody_m_inv), moisture.live_woody),
        ];
        let d = Category::new(&dead, fuel.heat_dead_kj_kg / KJ_KG_PER_BTU_LB);
        let l = Category::new(&live, fuel.heat_live_kj_kg / KJ_KG_PER_BTU_LB);
        let waf = 1.83 / ((20.0 + 0.36 * depth_ft) / (0.13 * depth_ft)).ln();
        let total_area = d.area + l.area;
        if total_area <= 0.0 {
            return Ok(Self::non_burnable(waf));
        }
        let f_dead = d.area / total_area;
        let f_live = l.area / total_area;

        // Live moisture of extinction from the fine dead / fine live load ratio (Albini 1976).
        let fine_dead: f64 = dead.iter().map(|p| p.load_lb_ft2 * (-138.0 / p.sav_ft_inv).exp()).sum();
        let fine_dead_moisture = if fine_dead > 0.0 {
            dead.iter().map(|p| p.load_lb_ft2 * (-138.0 / p.sav_ft_inv).exp() * p.moisture).sum::<f64>()
                / fine_dead
        } else {
            0.0
        };
        let fine_live: f64 = live.iter().map(|p| p.load_lb_ft2 * (-500.0 / p.sav_ft_inv).exp()).sum();
        let mx_dead = fuel.mx_dead;
        let mx_live = if fine_live > 0.0 {
            (2.9 * fine_dead / fine_live * (1.0 - fine_dead_moisture / mx_dead) - 0.226).max(mx_dead)
        } else {
            mx_dead
        };

        let sigma = f_dead * d.sav_ft_inv + f_live * l.sav_ft_inv;
        let total_load: f64 = dead.iter().chain(&live).map(|p| p.load_lb_ft2).sum();
        let bulk_density = total_load / depth_ft;
        let packing_ratio = bulk_density / PARTICLE_DENSITY_LB_FT3;
        let relative_packing_ratio = packing_ratio / (3.348 * sigma.powf(-0.8189));

        let a = 133.0 * sigma.powf(-0.7913);
        let s15 = sigma.powf(1.5);
        let gamma_max = s15 / (495.0 + 0.0594 * s15);
        let gamma = gamma_max * relative_packing_ratio.powf(a) * (a * (1.0 - relative_packing_ratio)).exp();
        let reaction_intensity = gamma
            * (d.net_load_lb_ft2 * d.heat_btu_lb * d.moisture_damping(mx_dead) * d.mineral_damping()
                + l.net_load_lb_ft2 * l.heat_btu_lb * l.moisture_damping(mx_live) * l.mineral_damping());
        let flux_ratio =
            ((0.792 + 0.681 * sigma.sqrt()) * (packing_ratio + 0.1)).exp() / (192.0 + 0.2595 * sigma);
        let heat_sink = bulk_density * (f_dead * d.heat_sink_btu_lb + f_live * l.heat_sink_btu_lb);
        let r0_ft_min = if heat_sink > 0.0 { reaction_intensity * flux_ratio / heat_sink } else { 0.0 };

        Ok(Self {
            r0_ft_min,
            reaction_intensity_btu_ft2_min: reaction_intensity,
            sigma_ft_inv: sigma,
            packing_ratio,
            relative_packing_ratio,
            wind_b: 0.02526 * sigma.powf(0.54),
            wind_c: 7.47 * (-0.133 * sigma.powf(0.55)).exp(),
            wind_e: 0.715 * (-3.59e-4 * sigma).exp(),
            slope_k: 5.275 * packing_ratio.powf(-0.3),
            residence_min: 384.0 / sigma,
            waf,
        })
    }

    fn non_burnable(waf: f64) -> Self {
        Self {
            r0_ft_min: 0.0,
            reaction_intensity_btu_ft2_min: 0.0,
            sigma_ft_inv: 0.0,
            packing_ratio: 0.0,
            relative_packing_ratio: 0.0,
            wind_b: 0.0,
            wind_c: 0.0,
            wind_e: 0.0,
            slope_k: 0.0,
            residence_min: 0.0,
            waf,
        }
    }

    /// The unsheltered wind adjustment factor (20-ft wind → midflame wind) of this fuel bed.
    pub fn wind_adjustment_factor(&self) -> f64 {
        self.waf
    }

    /// No-wind, no-slope rate of spread R₀, m/s.
    pub fn ros_no_wind_m_s(&self) -> f64 {
        self.r0_ft_min * M_S_PER_FT_MIN
    }

    /// Reaction intensity, kW/m².
    pub fn reaction_intensity_kw_m2(&self) -> f64 {
        self.reaction_intensity_btu_ft2_min * KW_M2_PER_BTU_FT2_MIN
    }

    /// Characteristic surface-area-to-volume ratio, m⁻¹.
    pub fn sav_m_inv(&self) -> f64 {
        self.sigma_ft_inv / 0.3048
    }

    /// Packing ratio β and relative packing ratio β/β_op.
    pub fn packing_ratios(&self) -> (f64, f64) {
        (self.packing_ratio, self.relative_packing_ratio)
    }

    /// The effective-wind-speed limit, m/s.
    pub fn wind_limit_m_s(&self) -> f64 {
        0.9 * self.reaction_intensity_btu_ft2_min * M_S_PER_FT_MIN
    }

    /// Fire behaviour under `conditions`.
    ///
    /// # Errors
    /// [`RothermelError::InvalidCondition`] for a negative or non-finite speed or slope.
    pub fn fire(&self, conditions: &Conditions) -> Result<SurfaceFire, RothermelError> {
        conditions.validate()?;
        let midflame_m_s = match conditions.wind_height {
            WindHeight::Midflame => conditions.wind_m_s,
            WindHeight::TwentyFoot => conditions.wind_m_s * self.waf,
        };
        if self.r0_ft_min <= 0.0 {
            return Ok(SurfaceFire {
                ros_head_m_s: 0.0,
                ros_back_m_s: 0.0,
                ros_flank_m_s: 0.0,
                ros_no_wind_m_s: 0.0,
                lw_ratio: 1.0,
                eccentricity: 0.0,
                heading_rad: conditions.wind_toward_rad,
                midflame_wind_m_s: midflame_m_s,
                effective_wind_m_s: 0.0,
                reaction_intensity_kw_m2: 0.0,
                fireline_intensity_kw_m: 0.0,
                flame_length_m: 0.0,
                wind_limited: false,
            });
        }
        let u_ft_min = midflame_m_s / M_S_PER_FT_MIN;
        let (b, c, e_exp, beta_rel) = (self.wind_b, self.wind_c, self.wind_e, self.relative_packing_ratio);
        let phi_w = if u_ft_min > 1e-7 { c * u_ft_min.powf(b) * beta_rel.powf(-e_exp) } else { 0.0 };
        let phi_s = self.slope_k * conditions.slope * conditions.slope;

        // Rate vectors add: slope along upslope, wind along its direction (Behave).
        let rel = conditions.wind_toward_rad - conditions.upslope_rad;
        let x = phi_s + phi_w * rel.cos();
        let y = phi_w * rel.sin();
        let mut phi = x.hypot(y);
        let heading_rad =
            if phi > 1e-12 { conditions.upslope_rad + y.atan2(x) } else { conditions.wind_toward_rad };

        let mut ue_ft_min = if phi > 0.0 { (phi * beta_rel.powf(e_exp) / c).powf(1.0 / b) } else { 0.0 };
        let limit_ft_min = 0.9 * self.reaction_intensity_btu_ft2_min;
        let wind_limited = ue_ft_min > limit_ft_min;
        if wind_limited {
            ue_ft_min = limit_ft_min;
            phi = c * limit_ft_min.powf(b) * beta_rel.powf(-e_exp);
        }
        let head_ft_min = self.r0_ft_min * (1.0 + phi);

        let ue_mph = ue_ft_min * 60.0 / 5280.0;
        let lw = if ue_mph > 1e-7 {
            (0.936 * (0.1147 * ue_mph).exp() + 0.461 * (-0.0692 * ue_mph).exp() - 0.397)
                .clamp(1.0, MAX_LW_RATIO)
        } else {
            1.0
        };
        let ecc = (lw * lw - 1.0).max(0.0).sqrt() / lw;
        let intensity_btu_ft_s =
            head_ft_min * self.reaction_intensity_btu_ft2_min * self.residence_min / 60.0;
        let flame_ft = if intensity_btu_ft_s > 1e-7 { 0.45 * intensity_btu_ft_s.powf(0.46) } else { 0.0 };
        let head_m_s = head_ft_min * M_S_PER_FT_MIN;
        Ok(SurfaceFire {
            ros_head_m_s: head_m_s,
            ros_back_m_s: head_m_s * (1.0 - ecc) / (1.0 + ecc),
            ros_flank_m_s: head_m_s * (1.0 - ecc),
            ros_no_wind_m_s: self.ros_no_wind_m_s(),
            lw_ratio: lw,
            eccentricity: ecc,
            heading_rad,
            midflame_wind_m_s: midflame_m_s,
            effective_wind_m_s: ue_ft_min * M_S_PER_FT_MIN,
            reaction_intensity_kw_m2: self.reaction_intensity_kw_m2(),
            fireline_intensity_kw_m: intensity_btu_ft_s * KW_M_PER_BTU_FT_S,
            flame_length_m: flame_ft * 0.3048,
            wind_limited,
        })
    }
}

/// Surface fire behaviour of `fuel` at `moisture` under `conditions`.
///
/// # Errors
/// [`RothermelError`] for an invalid fuel model, moisture or condition.
pub fn surface_fire(
    fuel: &FuelModel,
    moisture: &Moisture,
    conditions: &Conditions,
) -> Result<SurfaceFire, RothermelError> {
    Fuelbed::new(fuel, moisture)?.fire(conditions)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn fire(code: &str, wind_m_s: f64, slope: f64, rel_rad: f64) -> SurfaceFire {
        let fuel = FuelModel::by_code(code).unwrap();
        let c = Conditions {
            wind_m_s,
            wind_height: WindHeight::Midflame,
            wind_toward_rad: 1.0 + rel_rad,
            slope,
            upslope_rad: 1.0,
        };
        surface_fire(fuel, &Moisture::default(), &c).unwrap()
    }

    #[test]
    fn calm_flat_fire_is_a_circle() {
        let f = fire("FM1", 0.0, 0.0, 0.0);
        assert!(f.ros_head_m_s > 0.0);
        assert_eq!(f.lw_ratio, 1.0);
        assert_eq!(f.ros_back_m_s, f.ros_head_m_s);
        assert_eq!(f.ros_flank_m_s, f.ros_head_m_s);
        assert!((f.ros_at_m_s(2.0) - f.ros_head_m_s).abs() < 1e-15);
    }

    #[test]
    fn ellipse_rates_are_consistent() {
        let f = fire("GR2", 2.0, 0.0, 0.0);
        assert!(f.lw_ratio > 1.0);
        assert!((f.ros_at_m_s(f.heading_rad) - f.ros_head_m_s).abs() < 1e-12);
        assert!((f.ros_at_m_s(f.heading_rad + std::f64::consts::PI) - f.ros_back_m_s).abs() < 1e-12);
        assert!((f.ros_at_m_s(f.heading_rad + FRAC_PI_2) - f.ros_flank_m_s).abs() < 1e-12);
        // L/W from head and back: e = (H − B)/(H + B).
        let e = (f.ros_head_m_s - f.ros_back_m_s) / (f.ros_head_m_s + f.ros_back_m_s);
        assert!((1.0 / (1.0 - e * e).sqrt() - f.lw_ratio).abs() < 1e-9);
    }

    #[test]
    fn cross_slope_wind_turns_the_head_between_wind_and_upslope() {
        let f = fire("FM2", 2.0, 0.3, FRAC_PI_2);
        let rel = f.heading_rad - 1.0;
        assert!(rel > 0.0 && rel < FRAC_PI_2, "heading {rel} rad from upslope");
        let up = fire("FM2", 2.0, 0.3, 0.0);
        assert!(f.ros_head_m_s < up.ros_head_m_s);
    }

    #[test]
    fn strong_wind_hits_the_limit() {
        let f = fire("FM1", 8.0, 0.0, 0.0);
        assert!(f.wind_limited);
        let g = fire("FM1", 12.0, 0.0, 0.0);
        assert_eq!(f.ros_head_m_s, g.ros_head_m_s);
        assert!(!fire("FM1", 1.0, 0.0, 0.0).wind_limited);
    }

    #[test]
    fn wet_fuel_does_not_burn() {
        let fuel = FuelModel::by_code("FM1").unwrap();
        let wet = Moisture { dead_1h: 0.2, ..Moisture::default() };
        let f = surface_fire(fuel, &wet, &Conditions::CALM_FLAT).unwrap();
        assert_eq!(f.ros_head_m_s, 0.0);
        assert_eq!(f.fireline_intensity_kw_m, 0.0);
    }

    #[test]
    fn bad_conditions_are_errors() {
        let fuel = FuelModel::by_code("FM1").unwrap();
        let c = Conditions { wind_m_s: -1.0, ..Conditions::CALM_FLAT };
        let err = surface_fire(fuel, &Moisture::default(), &c).unwrap_err();
        assert_eq!(err, RothermelError::InvalidCondition { field: "wind_m_s", value: -1.0 });
        assert!(err.to_string().contains("wind_m_s"));
        let c = Conditions { slope: f64::NAN, ..Conditions::CALM_FLAT };
        assert!(surface_fire(fuel, &Moisture::default(), &c).is_err());
        let m = Moisture { live_woody: -0.5, ..Moisture::default() };
        assert!(matches!(
            surface_fire(fuel, &m, &Conditions::CALM_FLAT),
            Err(RothermelError::Fuel(FuelError::InvalidMoisture { field: "live_woody", .. }))
        ));
    }

    #[test]
    fn waf_of_a_one_foot_bed() {
        // 1.83 / ln(20.36 / 0.13) = 0.3621 (Andrews 2012, unsheltered).
        let fb = Fuelbed::new(FuelModel::by_code("FM1").unwrap(), &Moisture::default()).unwrap();
        assert!((fb.wind_adjustment_factor() - 0.3621).abs() < 1e-4);
    }
}
