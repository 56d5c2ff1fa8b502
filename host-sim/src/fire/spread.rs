//! Minimum-travel-time fire spread over a grid: from ignition points, wind, fuel and terrain to
//! an arrival-time [`Raster`].
//!
//! # Method
//! Fire arrival is the shortest travel time from an ignition (Dijkstra over cell centres, as
//! FlamMap's MTT does on its own lattice). The rate in direction ψ is the Rothermel ellipse with
//! the ignition at its rear focus (Anderson 1983; Richards 1990):
//! `R(ψ) = R_head (1 − e) / (1 − e cos(ψ − θ_head))`, so its slowness is linear in `cos ψ` and
//! `sin ψ` and costs two multiply-adds per evaluation.
//!
//! The moves are every lattice vector `(dx, dy)` with `max(|dx|, |dy|) ≤ r` and
//! `gcd(|dx|, |dy|) = 1` (r = 3 gives 32 directions, at most 18.4° apart). Any target is then
//! reached by a combination of the two moves bracketing its direction, whose length exceeds the
//! straight line by at most `1 / cos(9.2°) − 1 = 1.3 %` (8 directions would give 8.2 %, the
//! octagon): the grid's directions do not show. A move's travel time is integrated along its
//! segment through every cell it crosses (exact crossing lengths, precomputed once per move),
//! each with its own fuel and slope, so a fire break one cell wide is not jumped. A cell that
//! cannot burn (no fuel, or fuel wetter than its extinction moisture) blocks every move through it.
//!
//! Wind is piecewise constant in time and uniform in space; a move uses the wind in force when
//! the front *leaves* its cell (the common MTT approximation: a move launched just before a wind
//! change finishes under the old wind, an error bounded by one move's length).
//!
//! The fire starts at the centre of the cell holding each ignition point, at the ignition's
//! time. Everything is deterministic: ties in the queue are broken by cell index.
//!
//! # Cost
//! One Rothermel evaluation per (fuel × terrain class, wind segment), then about
//! `cells × moves × cells per move` multiply-adds and a binary-heap Dijkstra: a 200 × 200 grid
//! takes about 15 ms in release (the `fire_generate` benchmark).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)
)]

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::fmt;

use super::fuel::{FuelError, FuelModel, Moisture};
use super::raster::Raster;
use super::rothermel::{Conditions, Fuelbed, RothermelError, WindHeight};

/// Default move radius: 32 directions.
pub const DEFAULT_STENCIL_RADIUS: u8 = 3;
/// Largest move radius accepted (radius 6: 112 directions).
pub const MAX_STENCIL_RADIUS: u8 = 6;
/// Largest grid accepted, cells: keeps a typo from allocating gigabytes.
pub const MAX_CELLS: usize = 16_000_000;

/// A regular grid of square cells, rows south to north, columns west to east (as [`Raster`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// Columns (west → east).
    pub cols: usize,
    /// Rows (south → north).
    pub rows: usize,
    /// Cell side, m.
    pub cell_m: f64,
    /// South-west corner, m (local ENU).
    pub origin_m: (f64, f64),
}

impl Default for Grid {
    /// The dissertation's wildland: 200 × 200 cells of 30 m from (0, 0).
    fn default() -> Self {
        Self { cols: 200, rows: 200, cell_m: 30.0, origin_m: (0.0, 0.0) }
    }
}

impl Grid {
    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.cols.saturating_mul(self.rows)
    }

    /// The cell `(col, row)` holding point `(x_m, y_m)`, if inside the grid.
    pub fn cell_of(&self, x_m: f64, y_m: f64) -> Option<(usize, usize)> {
        let c = ((x_m - self.origin_m.0) / self.cell_m).floor();
        let r = ((y_m - self.origin_m.1) / self.cell_m).floor();
        if !(c >= 0.0 && r >= 0.0 && c < self.cols as f64 && r < self.rows as f64) {
            return None;
        }
        Some((c as usize, r as usize))
    }

    fn validate(&self) -> Result<(), SpreadError> {
        let bad = |field, value| Err(SpreadError::InvalidGrid { field, value });
        if self.cols == 0 {
            return bad("cols", 0.0);
        }
        if self.rows == 0 {
            return bad("rows", 0.0);
        }
        if self.cols.checked_mul(self.rows).is_none_or(|n| n > MAX_CELLS) {
            return bad("cols × rows", self.cols as f64 * self.rows as f64);
        }
        if !self.cell_m.is_finite() || self.cell_m <= 0.0 {
            return bad("cell_m", self.cell_m);
        }
        if !self.origin_m.0.is_finite() {
            return bad("origin_m.0", self.origin_m.0);
        }
        if !self.origin_m.1.is_finite() {
            return bad("origin_m.1", self.origin_m.1);
        }
        Ok(())
    }
}

/// Fuel over the grid.
#[derive(Clone, Debug, PartialEq)]
pub enum FuelMap {
    /// One model everywhere.
    Uniform(FuelModel),
    /// A model per cell, as an index (row-major from the south-west) into a palette.
    PerCell {
        /// The models used.
        palette: Vec<FuelModel>,
        /// Per cell, the index of its model in `palette`.
        index: Vec<u16>,
    },
}

/// Terrain over the grid. Slope is rise over run in per cent; aspect is the compass direction
/// the slope *faces* (downslope), degrees clockwise from north, so fire runs up toward
/// `aspect + 180°`.
#[derive(Clone, Debug, PartialEq)]
pub enum Terrain {
    /// No slope.
    Flat,
    /// One slope everywhere.
    Uniform {
        /// Slope, %.
        slope_percent: f64,
        /// Aspect, degrees clockwise from north.
        aspect_deg: f64,
    },
    /// A slope and aspect per cell (row-major from the south-west).
    PerCell {
        /// Slope per cell, %.
        slope_percent: Vec<f64>,
        /// Aspect per cell, degrees clockwise from north.
        aspect_deg: Vec<f64>,
    },
}

/// A point set alight at a time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ignition {
    /// East, m.
    pub x_m: f64,
    /// North, m.
    pub y_m: f64,
    /// Time of ignition, s (≥ 0).
    pub t_s: f64,
}

/// Wind from `start_s` until the next segment starts (or forever, for the last one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindSegment {
    /// Start, s.
    pub start_s: f64,
    /// 20-ft (6.1 m) open wind speed, m/s.
    pub speed_20ft_m_s: f64,
    /// Meteorological direction the wind blows *from*, degrees clockwise from north.
    pub from_deg: f64,
}

impl WindSegment {
    /// The ENU heading the wind blows toward, rad.
    pub fn toward_rad(&self) -> f64 {
        compass_to_enu_rad(self.from_deg + 180.0)
    }
}

/// ENU heading (from +x, counter-clockwise) of a compass bearing (from north, clockwise), rad,
/// in `[0, 2π)`.
pub fn compass_to_enu_rad(bearing_deg: f64) -> f64 {
    (90.0 - bearing_deg).rem_euclid(360.0).to_radians()
}

/// Everything a spread run needs.
#[derive(Clone, Debug, PartialEq)]
pub struct Input {
    /// The grid.
    pub grid: Grid,
    /// Fuel.
    pub fuel: FuelMap,
    /// Slope and aspect.
    pub terrain: Terrain,
    /// Fuel moisture, uniform.
    pub moisture: Moisture,
    /// Ignition points, at least one, inside the grid.
    pub ignitions: Vec<Ignition>,
    /// Wind segments, at least one, the first starting at or before 0 s, starts increasing.
    pub wind: Vec<WindSegment>,
    /// Time after which the fire is no longer followed, s.
    pub horizon_s: f64,
    /// Move radius in cells (1 ..= [`MAX_STENCIL_RADIUS`]); see the module docs.
    pub stencil_radius: u8,
}

/// Why a spread run could not start.
#[derive(Clone, Debug, PartialEq)]
pub enum SpreadError {
    /// A fuel model or the moisture is invalid.
    Fuel(FuelError),
    /// A wind or terrain value is invalid.
    Rothermel(RothermelError),
    /// A grid field is impossible.
    InvalidGrid {
        /// The [`Grid`] field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A per-cell layer has the wrong number of cells.
    LayerSize {
        /// The layer.
        layer: &'static str,
        /// Cells in the grid.
        expected: usize,
        /// Values given.
        found: usize,
    },
    /// A per-cell fuel index points outside the palette.
    FuelIndex {
        /// Cell (row-major index).
        cell: usize,
        /// The index.
        index: u16,
        /// Palette size.
        palette: usize,
    },
    /// A per-cell terrain value is impossible.
    InvalidTerrain {
        /// `"slope_percent"` or `"aspect_deg"`.
        field: &'static str,
        /// Cell (row-major index), or `None` for uniform terrain.
        cell: Option<usize>,
        /// The value given.
        value: f64,
    },
    /// No ignition was given.
    NoIgnition,
    /// An ignition time or coordinate is not finite, or the time is negative.
    InvalidIgnition {
        /// Its index.
        index: usize,
        /// `"x_m"`, `"y_m"` or `"t_s"`.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// An ignition lies outside the grid.
    IgnitionOutsideGrid {
        /// Its index.
        index: usize,
        /// East, m.
        x_m: f64,
        /// North, m.
        y_m: f64,
    },
    /// No wind segment was given.
    NoWind,
    /// A wind segment value is impossible.
    InvalidWind {
        /// Its index.
        index: usize,
        /// `"start_s"`, `"speed_20ft_m_s"` or `"from_deg"`.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// The horizon is not a positive finite time.
    InvalidHorizon(f64),
    /// The move radius is outside `1 ..= MAX_STENCIL_RADIUS`.
    InvalidStencil(u8),
}

impl fmt::Display for SpreadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Fuel(e) => e.fmt(f),
            Self::Rothermel(e) => e.fmt(f),
            Self::InvalidGrid { field, value } => {
                write!(
                    f,
                    "grid.{field} = {value}: expected a positive size (at most {MAX_CELLS} cells) and finite origin"
                )
            }
            Self::LayerSize { layer, expected, found } => {
                write!(f, "{layer}: {found} values for a grid of {expected} cells")
            }
            Self::FuelIndex { cell, index, palette } => {
                write!(f, "fuel.index[{cell}] = {index}: the palette has {palette} models")
            }
            Self::InvalidTerrain { field, cell: Some(cell), value } => {
                write!(f, "terrain.{field}[{cell}] = {value}: expected a finite value (slope >= 0)")
            }
            Self::InvalidTerrain { field, cell: None, value } => {
                write!(f, "terrain.{field} = {value}: expected a finite value (slope >= 0)")
            }
            Self::NoIgnition => write!(f, "ignitions: at least one ignition is needed"),
            Self::InvalidIgnition { index, field, value } => {
                write!(f, "ignitions[{index}].{field} = {value}: expected a finite value (time >= 0)")
            }
            Self::IgnitionOutsideGrid { index, x_m, y_m } => {
                write!(f, "ignitions[{index}] at ({x_m}, {y_m}) m lies outside the grid")
            }
            Self::NoWind => write!(f, "wind: at least one wind segment is needed"),
            Self::InvalidWind { index, field, value } => match *field {
                "start_s" if *index == 0 => {
                    write!(f, "wind[0].start_s = {value}: the first segment must start at or before 0 s")
                }
                "start_s" => write!(
                    f,
                    "wind[{index}].start_s = {value}: expected a finite start after the previous segment's"
                ),
                _ => write!(f, "wind[{index}].{field} = {value}: expected a finite value (speed >= 0)"),
            },
            Self::InvalidHorizon(h) => write!(f, "horizon_s = {h}: expected a positive finite time"),
            Self::InvalidStencil(r) => {
                write!(f, "stencil_radius = {r}: expected 1..={MAX_STENCIL_RADIUS}")
            }
        }
    }
}

impl std::error::Error for SpreadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Fuel(e) => Some(e),
            Self::Rothermel(e) => Some(e),
            _ => None,
        }
    }
}

impl From<FuelError> for SpreadError {
    fn from(e: FuelError) -> Self {
        Self::Fuel(e)
    }
}

impl From<RothermelError> for SpreadError {
    fn from(e: RothermelError) -> Self {
        Self::Rothermel(e)
    }
}

/// One lattice move: its direction and the cells its centre-to-centre segment crosses.
#[derive(Clone, Debug, PartialEq)]
struct Move {
    dcol: isize,
    drow: isize,
    len_m: f64,
    cos: f64,
    sin: f64,
    /// (column offset, row offset, fraction of the segment inside that cell).
    pieces: Vec<(isize, isize, f64)>,
}

fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// Every move of radius `r`, with the cells each crosses.
fn stencil(radius: u8, cell_m: f64) -> Vec<Move> {
    let r = i32::from(radius);
    let mut moves = Vec::new();
    for dy in -r..=r {
        for dx in -r..=r {
            if (dx, dy) == (0, 0) || gcd(dx.unsigned_abs(), dy.unsigned_abs()) != 1 {
                continue;
            }
            let (fx, fy) = (f64::from(dx), f64::from(dy));
            let len = fx.hypot(fy);
            moves.push(Move {
                dcol: dx as isize,
                drow: dy as isize,
                len_m: len * cell_m,
                cos: fx / len,
                sin: fy / len,
                pieces: crossings(dx, dy),
            });
        }
    }
    moves
}

/// The cells crossed by the segment from the centre of cell (0, 0) to that of cell (dx, dy),
/// with the fraction of the segment inside each. Cell boundaries lie at half-integers; where
/// the segment passes exactly through a corner the two cells touching it only there get
/// nothing.
fn crossings(dx: i32, dy: i32) -> Vec<(isize, isize, f64)> {
    let mut ts = vec![0.0, 1.0];
    for d in [dx, dy] {
        for k in 1..=d.unsigned_abs() {
            ts.push((f64::from(k) - 0.5) / f64::from(d.unsigned_abs()));
        }
    }
    ts.sort_by(f64::total_cmp);
    let mut pieces: Vec<(isize, isize, f64)> = Vec::new();
    for w in ts.windows(2) {
        let [a, b] = [w.first().copied().unwrap_or(0.0), w.get(1).copied().unwrap_or(0.0)];
        if b - a < 1e-12 {
            continue;
        }
        let mid = 0.5 * (a + b);
        let cell = ((mid * f64::from(dx)).round() as isize, (mid * f64::from(dy)).round() as isize);
        match pieces.last_mut() {
            Some(last) if (last.0, last.1) == cell => last.2 += b - a,
            _ => pieces.push((cell.0, cell.1, b - a)),
        }
    }
    pieces
}

/// A queue entry; ordered so that `BinaryHeap` pops the earliest time, then the lowest index.
#[derive(Clone, Copy, Debug)]
struct Entry {
    t_s: f64,
    cell: usize,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other.t_s.total_cmp(&self.t_s).then_with(|| other.cell.cmp(&self.cell))
    }
}

/// Slowness of a class under one wind segment: `s(ψ) = a − bx cos ψ − by sin ψ`, s/m.
#[derive(Clone, Copy, Debug)]
struct Slowness {
    a: f64,
    bx: f64,
    by: f64,
}

impl Slowness {
    const BLOCKED: Self = Self { a: f64::INFINITY, bx: 0.0, by: 0.0 };

    fn of(ros_head_m_s: f64, eccentricity: f64, heading_rad: f64) -> Self {
        if ros_head_m_s <= 0.0 || !ros_head_m_s.is_finite() {
            return Self::BLOCKED;
        }
        let k = 1.0 / (ros_head_m_s * (1.0 - eccentricity));
        Self { a: k, bx: k * eccentricity * heading_rad.cos(), by: k * eccentricity * heading_rad.sin() }
    }
}

fn validate(input: &Input) -> Result<(), SpreadError> {
    input.grid.validate()?;
    let n = input.grid.cells();
    input.moisture.validate()?;
    match &input.fuel {
        FuelMap::Uniform(m) => m.validate()?,
        FuelMap::PerCell { palette, index } => {
            for m in palette {
                m.validate()?;
            }
            if index.len() != n {
                return Err(SpreadError::LayerSize { layer: "fuel.index", expected: n, found: index.len() });
            }
            if let Some((cell, &i)) =
                index.iter().enumerate().find(|&(_, &i)| usize::from(i) >= palette.len())
            {
                return Err(SpreadError::FuelIndex { cell, index: i, palette: palette.len() });
            }
        }
    }
    let check_terrain = |cell, slope: f64, aspect: f64| {
        if !slope.is_finite() || slope < 0.0 {
            return Err(SpreadError::InvalidTerrain { field: "slope_percent", cell, value: slope });
        }
        if !aspect.is_finite() {
            return Err(SpreadError::InvalidTerrain { field: "aspect_deg", cell, value: aspect });
        }
        Ok(())
    };
    match &input.terrain {
        Terrain::Flat => {}
        Terrain::Uniform { slope_percent, aspect_deg } => check_terrain(None, *slope_percent, *aspect_deg)?,
        Terrain::PerCell { slope_percent, aspect_deg } => {
            for (layer, len) in
                [("terrain.slope_percent", slope_percent.len()), ("terrain.aspect_deg", aspect_deg.len())]
            {
                if len != n {
                    return Err(SpreadError::LayerSize { layer, expected: n, found: len });
                }
            }
            for (cell, (&s, &a)) in slope_percent.iter().zip(aspect_deg).enumerate() {
                check_terrain(Some(cell), s, a)?;
            }
        }
    }
    if input.ignitions.is_empty() {
        return Err(SpreadError::NoIgnition);
    }
    for (index, ig) in input.ignitions.iter().enumerate() {
        for (field, value) in [("x_m", ig.x_m), ("y_m", ig.y_m), ("t_s", ig.t_s)] {
            if !value.is_finite() || (field == "t_s" && value < 0.0) {
                return Err(SpreadError::InvalidIgnition { index, field, value });
            }
        }
        if input.grid.cell_of(ig.x_m, ig.y_m).is_none() {
            return Err(SpreadError::IgnitionOutsideGrid { index, x_m: ig.x_m, y_m: ig.y_m });
        }
    }
    if input.wind.is_empty() {
        return Err(SpreadError::NoWind);
    }
    let mut previous_start = f64::NEG_INFINITY;
    for (index, w) in input.wind.iter().enumerate() {
        let bad = |field, value| Err(SpreadError::InvalidWind { index, field, value });
        if !w.start_s.is_finite() || w.start_s <= previous_start || (index == 0 && w.start_s > 0.0) {
            return bad("start_s", w.start_s);
        }
        if !w.speed_20ft_m_s.is_finite() || w.speed_20ft_m_s < 0.0 {
            return bad("speed_20ft_m_s", w.speed_20ft_m_s);
        }
        if !w.from_deg.is_finite() {
            return bad("from_deg", w.from_deg);
        }
        previous_start = w.start_s;
    }
    if !input.horizon_s.is_finite() || input.horizon_s <= 0.0 {
        return Err(SpreadError::InvalidHorizon(input.horizon_s));
    }
    if !(1..=MAX_STENCIL_RADIUS).contains(&input.stencil_radius) {
        return Err(SpreadError::InvalidStencil(input.stencil_radius));
    }
    Ok(())
}

/// Per cell, its class (fuel × terrain), and per class its fuel bed index, slope and upslope.
struct Classes {
    of_cell: Vec<usize>,
    /// (fuel bed index, slope as rise/run, upslope ENU heading rad).
    params: Vec<(usize, f64, f64)>,
}

fn classes(input: &Input) -> Classes {
    let n = input.grid.cells();
    let fuel_of = |cell: usize| match &input.fuel {
        FuelMap::Uniform(_) => 0,
        FuelMap::PerCell { index, .. } => index.get(cell).map_or(0, |&i| usize::from(i)),
    };
    let upslope = |aspect_deg: f64| compass_to_enu_rad(aspect_deg + 180.0);
    match &input.terrain {
        Terrain::PerCell { slope_percent, aspect_deg } => Classes {
            of_cell: (0..n).collect(),
            params: (0..n)
                .map(|c| {
                    let s = slope_percent.get(c).copied().unwrap_or(0.0) / 100.0;
                    (fuel_of(c), s, upslope(aspect_deg.get(c).copied().unwrap_or(0.0)))
                })
                .collect(),
        },
        flat_or_uniform => {
            let (slope, up) = match flat_or_uniform {
                Terrain::Uniform { slope_percent, aspect_deg } => {
                    (slope_percent / 100.0, upslope(*aspect_deg))
                }
                _ => (0.0, 0.0),
            };
            let palette = match &input.fuel {
                FuelMap::Uniform(_) => 1,
                FuelMap::PerCell { palette, .. } => palette.len(),
            };
            Classes {
                of_cell: (0..n).map(fuel_of).collect(),
                params: (0..palette).map(|f| (f, slope, up)).collect(),
            }
        }
    }
}

/// Runs the spread to `input.horizon_s`.
///
/// The raster holds, per cell, the time the front reached its centre, or `None` where it had not
/// by the horizon.
///
/// # Errors
/// [`SpreadError`] naming the first invalid input; nothing is computed then.
///
/// # Panics
/// Never.
pub fn run(input: &Input) -> Result<Raster, SpreadError> {
    validate(input)?;
    let grid = input.grid;
    let (cols, rows) = (grid.cols, grid.rows);
    let n = grid.cells();

    let fuels: Vec<Fuelbed> = match &input.fuel {
        FuelMap::Uniform(m) => vec![Fuelbed::new(m, &input.moisture)?],
        FuelMap::PerCell { palette, .. } => {
            palette.iter().map(|m| Fuelbed::new(m, &input.moisture)).collect::<Result<_, _>>()?
        }
    };
    let classes = classes(input);
    let n_classes = classes.params.len();
    let mut slowness = Vec::with_capacity(n_classes * input.wind.len());
    for w in &input.wind {
        for &(fuel, slope, upslope_rad) in &classes.params {
            let Some(bed) = fuels.get(fuel) else {
                slowness.push(Slowness::BLOCKED);
                continue;
            };
            let fire = bed.fire(&Conditions {
                wind_m_s: w.speed_20ft_m_s,
                wind_height: WindHeight::TwentyFoot,
                wind_toward_rad: w.toward_rad(),
                slope,
                upslope_rad,
            })?;
            slowness.push(Slowness::of(fire.ros_head_m_s, fire.eccentricity, fire.heading_rad));
        }
    }

    let moves = stencil(input.stencil_radius, grid.cell_m);
    // Per move, per piece: the cell offset in the row-major array.
    let offsets: Vec<Vec<(isize, f64)>> = moves
        .iter()
        .map(|m| m.pieces.iter().map(|&(dc, dr, frac)| (dr * cols as isize + dc, frac)).collect())
        .collect();

    let mut arrival = vec![f64::INFINITY; n];
    let mut done = vec![false; n];
    let mut queue = BinaryHeap::new();
    for ig in &input.ignitions {
        if let Some((c, r)) = grid.cell_of(ig.x_m, ig.y_m) {
            let cell = r * cols + c;
            if let Some(a) = arrival.get_mut(cell)
                && ig.t_s < *a
            {
                *a = ig.t_s;
                queue.push(Entry { t_s: ig.t_s, cell });
            }
        }
    }

    while let Some(Entry { t_s, cell }) = queue.pop() {
        if t_s > input.horizon_s {
            break;
        }
        match done.get_mut(cell) {
            Some(d) if !*d => *d = true,
            _ => continue,
        }
        let segment = input.wind.partition_point(|w| w.start_s <= t_s).saturating_sub(1);
        let table = slowness.get(segment * n_classes..(segment + 1) * n_classes).unwrap_or(&[]);
        let (col, row) = ((cell % cols) as isize, (cell / cols) as isize);
        for (m, pieces) in moves.iter().zip(&offsets) {
            let (tc, tr) = (col + m.dcol, row + m.drow);
            if tc < 0 || tr < 0 || tc >= cols as isize || tr >= rows as isize {
                continue;
            }
            let target = (tr * cols as isize + tc) as usize;
            if done.get(target).copied().unwrap_or(true) {
                continue;
            }
            let mut s = 0.0;
            for &(off, frac) in pieces {
                let k = classes.of_cell.get((cell as isize + off) as usize).copied().unwrap_or(usize::MAX);
                let Some(p) = table.get(k) else {
                    s = f64::INFINITY;
                    break;
                };
                s += frac * (p.a - p.bx * m.cos - p.by * m.sin);
            }
            if !s.is_finite() {
                continue;
            }
            let t_new = t_s + s * m.len_m;
            if let Some(a) = arrival.get_mut(target)
                && t_new < *a
            {
                *a = t_new;
                queue.push(Entry { t_s: t_new, cell: target });
            }
        }
    }

    let mut raster = Raster::unburned(cols, rows, grid.cell_m, grid.origin_m);
    for (slot, &t) in raster.arrival_s.iter_mut().zip(&arrival) {
        if t <= input.horizon_s {
            *slot = Some(t);
        }
    }
    Ok(raster)
}

/// Number of 8-connected groups of cells burned by `t_s`: the separate fire zones.
pub fn count_components(raster: &Raster, t_s: f64) -> usize {
    let (cols, rows) = (raster.cols, raster.rows);
    let burned = |c: usize, r: usize| raster.get(c, r).is_some_and(|a| a <= t_s);
    let mut seen = vec![false; cols * rows];
    let mut count = 0;
    let mut stack = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            if !burned(c, r) || seen.get(r * cols + c).copied().unwrap_or(true) {
                continue;
            }
            count += 1;
            stack.push((c, r));
            if let Some(s) = seen.get_mut(r * cols + c) {
                *s = true;
            }
            while let Some((c, r)) = stack.pop() {
                for (dc, dr) in [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)] {
                    let (nc, nr) = (c as isize + dc, r as isize + dr);
                    if nc < 0 || nr < 0 || nc >= cols as isize || nr >= rows as isize {
                        continue;
                    }
                    let (nc, nr) = (nc as usize, nr as usize);
                    if burned(nc, nr)
                        && let Some(s) = seen.get_mut(nr * cols + nc)
                        && !*s
                    {
                        *s = true;
                        stack.push((nc, nr));
                    }
                }
            }
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input() -> Input {
        Input {
            grid: Grid { cols: 20, rows: 10, ..Grid::default() },
            fuel: FuelMap::Uniform(*FuelModel::by_code("FM1").unwrap()),
            terrain: Terrain::Flat,
            moisture: Moisture::default(),
            ignitions: vec![Ignition { x_m: 100.0, y_m: 100.0, t_s: 0.0 }],
            wind: vec![WindSegment { start_s: 0.0, speed_20ft_m_s: 2.0, from_deg: 270.0 }],
            horizon_s: 3600.0,
            stencil_radius: DEFAULT_STENCIL_RADIUS,
        }
    }

    #[test]
    fn stencil_sizes_and_crossing_fractions() {
        assert_eq!(stencil(1, 30.0).len(), 8);
        assert_eq!(stencil(2, 30.0).len(), 16);
        assert_eq!(stencil(3, 30.0).len(), 32);
        for m in stencil(4, 30.0) {
            let total: f64 = m.pieces.iter().map(|p| p.2).sum();
            assert!((total - 1.0).abs() < 1e-12);
            assert_eq!(m.pieces.first().map(|p| (p.0, p.1)), Some((0, 0)));
            assert_eq!(m.pieces.last().map(|p| (p.0, p.1)), Some((m.dcol, m.drow)));
        }
        // A straight move: half in each end cell. A diagonal: through the shared corner only.
        assert_eq!(crossings(1, 0), vec![(0, 0, 0.5), (1, 0, 0.5)]);
        assert_eq!(crossings(1, 1), vec![(0, 0, 0.5), (1, 1, 0.5)]);
        // (2, 1): 1/4 in the start cell, 1/4 in (1, 0), 1/4 in (1, 1), 1/4 in the target.
        let p = crossings(2, 1);
        assert_eq!(p.iter().map(|p| (p.0, p.1)).collect::<Vec<_>>(), vec![(0, 0), (1, 0), (1, 1), (2, 1)]);
        for piece in &p {
            assert!((piece.2 - 0.25).abs() < 1e-12);
        }
    }

    #[test]
    fn compass_to_enu() {
        assert!((compass_to_enu_rad(0.0) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(compass_to_enu_rad(90.0).abs() < 1e-12);
        // From the south-west, toward the north-east.
        let w = WindSegment { start_s: 0.0, speed_20ft_m_s: 1.0, from_deg: 225.0 };
        assert!((w.toward_rad() - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    }

    #[test]
    fn invalid_inputs_are_typed_errors() {
        let mut i = input();
        i.ignitions.push(Ignition { x_m: 700.0, y_m: 100.0, t_s: 0.0 });
        assert_eq!(run(&i), Err(SpreadError::IgnitionOutsideGrid { index: 1, x_m: 700.0, y_m: 100.0 }));
        assert!(run(&i).unwrap_err().to_string().contains("ignitions[1]"));

        let mut i = input();
        i.moisture.dead_1h = -0.01;
        let e = run(&i).unwrap_err();
        assert!(matches!(e, SpreadError::Fuel(FuelError::InvalidMoisture { field: "dead_1h", .. })));
        assert!(e.to_string().contains("moisture.dead_1h"));

        let mut i = input();
        i.wind.push(WindSegment { start_s: 0.0, speed_20ft_m_s: 1.0, from_deg: 0.0 });
        assert_eq!(run(&i), Err(SpreadError::InvalidWind { index: 1, field: "start_s", value: 0.0 }));
        let mut i = input();
        i.wind[0].start_s = 10.0;
        assert!(run(&i).unwrap_err().to_string().contains("wind[0].start_s"));
        let mut i = input();
        i.wind[0].speed_20ft_m_s = f64::NAN;
        assert!(matches!(run(&i), Err(SpreadError::InvalidWind { field: "speed_20ft_m_s", .. })));
        let mut i = input();
        i.wind.clear();
        assert_eq!(run(&i), Err(SpreadError::NoWind));

        let mut i = input();
        i.ignitions.clear();
        assert_eq!(run(&i), Err(SpreadError::NoIgnition));
        let mut i = input();
        i.ignitions[0].t_s = -1.0;
        assert!(matches!(run(&i), Err(SpreadError::InvalidIgnition { index: 0, field: "t_s", .. })));

        let mut i = input();
        i.fuel = FuelMap::PerCell { palette: vec![*FuelModel::by_code("FM1").unwrap()], index: vec![0; 199] };
        assert_eq!(run(&i), Err(SpreadError::LayerSize { layer: "fuel.index", expected: 200, found: 199 }));
        let mut i = input();
        i.fuel = FuelMap::PerCell { palette: vec![*FuelModel::by_code("FM1").unwrap()], index: vec![1; 200] };
        assert!(matches!(run(&i), Err(SpreadError::FuelIndex { cell: 0, index: 1, palette: 1 })));

        let mut i = input();
        i.terrain = Terrain::Uniform { slope_percent: -5.0, aspect_deg: 0.0 };
        assert!(matches!(run(&i), Err(SpreadError::InvalidTerrain { field: "slope_percent", .. })));
        let mut i = input();
        i.grid.cell_m = 0.0;
        assert_eq!(run(&i), Err(SpreadError::InvalidGrid { field: "cell_m", value: 0.0 }));
        let mut i = input();
        i.horizon_s = 0.0;
        assert_eq!(run(&i), Err(SpreadError::InvalidHorizon(0.0)));
        let mut i = input();
        i.stencil_radius = 0;
        assert_eq!(run(&i), Err(SpreadError::InvalidStencil(0)));
    }

    #[test]
    fn ignition_cell_burns_at_ignition_time_and_nothing_before() {
        let mut i = input();
        i.ignitions[0].t_s = 100.0;
        let r = run(&i).unwrap();
        assert_eq!(r.get(3, 3), Some(100.0));
        assert!(r.arrival_s.iter().flatten().all(|&t| t >= 100.0));
        assert!(r.arrival_s.iter().flatten().all(|&t| t <= i.horizon_s));
        assert!(r.arrival_s.iter().flatten().count() > 1);
    }

    #[test]
    fn components_are_eight_connected() {
        let mut r = Raster::unburned(5, 5, 30.0, (0.0, 0.0));
        r.set(0, 0, Some(1.0));
        r.set(1, 1, Some(1.0));
        r.set(3, 3, Some(1.0));
        r.set(4, 4, Some(5.0));
        assert_eq!(count_components(&r, 2.0), 2);
        assert_eq!(count_components(&r, 0.5), 0);
        r.set(2, 2, Some(3.0));
        assert_eq!(count_components(&r, 4.0), 1);
    }
}
