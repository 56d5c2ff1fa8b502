//! Fire fronts from an arrival-time raster: the boundary of {arrival ≤ t} at frame time t.
//!
//! Marching squares on the lattice of cell centres, with the crossing on each lattice edge
//! placed by linear interpolation of the arrival times, so that fronts move smoothly between
//! frames rather than a cell at a time, and the enclosed area tracks the raster's burned-cell
//! area (`cells × cell²`) without the half-cell bias a cell-boundary tracer would have.
//!
//! - **Unburned cells** (no arrival) are later than any frame: a neighbour of a burned cell is
//!   given, for contouring only, an arrival extrapolated linearly from its burned neighbours
//!   but never earlier than the horizon (the raster's last arrival, or a later one given in
//!   [`Options::horizon_s`]), so the front at the horizon lies between the last burned and the
//!   first unburned centres instead of on the burned centres. Frames after the horizon are
//!   contoured at the horizon: the raster knows nothing later.
//! - **The grid edge**: the lattice is padded with a ring of never-burning cells, so a fire
//!   touching the edge is closed along the outermost cell centres.
//! - **Orientation**: the inside is kept on the left, so outer boundaries come out
//!   counter-clockwise and holes (unburned islands) clockwise; [`Contours`] lists them apart,
//!   and [`Extractor::front`] returns the outer rings only, as the fronts CSV holds them.
//! - **Saddles** (two diagonal corners inside) are resolved by the mean of the four corners:
//!   inside joins the two burned corners, outside separates them. Two zones that meet
//!   therefore become one ring as soon as the fire between them has burned past the midpoint.
//! - **Resampling**: rings start at their east-most vertex and are resampled by arc length to
//!   points about one cell apart (at least [`MIN_POINTS`]); a ring that has shrunk to within
//!   1 m of its centre (the ignition frame) becomes a regular octagon of radius 1 m.
//!
//! This matches how the reference replay in `shared/data` was made, so fronts extracted here
//! and the reference CSV agree to within the resampling.
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)
)]

use super::fronts::{Front, Ring};
use super::raster::Raster;
use std::fmt;

/// Fewest points a resampled ring gets: enough for the tracker to see a shape.
pub const MIN_POINTS: usize = 8;

/// A ring whose points all lie within this distance of their mean is written as an octagon of
/// this radius, m: zero-area rings would break the tracker's ring geometry.
pub const DEGENERATE_RADIUS_M: f64 = 1.0;

const NONE: u32 = u32::MAX;

/// How fronts are extracted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Spacing of the resampled points, m; `None` takes the raster's cell size.
    pub spacing_m: Option<f64>,
    /// Fewest points per resampled ring.
    pub min_points: usize,
    /// Time up to which the raster is complete, s; `None` takes its latest arrival. Unburned
    /// cells are contoured as burning after this time.
    pub horizon_s: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Self { spacing_m: None, min_points: MIN_POINTS, horizon_s: None }
    }
}

/// A raster fronts cannot be extracted from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// Zero columns or rows.
    Empty,
    /// `arrival_s` does not hold `cols × rows` cells.
    CellCount {
        /// `cols × rows`.
        expected: usize,
        /// Cells held.
        found: usize,
    },
    /// The cell size or origin is not a positive / finite number.
    BadGeometry,
    /// More cells than the edge index (u32) can address.
    TooLarge,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Empty => write!(f, "raster has no cells"),
            Self::CellCount { expected, found } => {
                write!(f, "raster holds {found} cells, its size says {expected}")
            }
            Self::BadGeometry => write!(f, "raster cell size or origin is not a positive finite number"),
            Self::TooLarge => write!(f, "raster too large to contour (more than 2³⁰ cells)"),
        }
    }
}

impl std::error::Error for Error {}

/// The boundary rings of {arrival ≤ t}.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Contours {
    /// Outer boundaries, counter-clockwise.
    pub outer: Vec<Ring>,
    /// Boundaries of unburned islands, clockwise.
    pub holes: Vec<Ring>,
}

impl Contours {
    /// Burned area enclosed: outer rings less holes, m².
    pub fn area_m2(&self) -> f64 {
        self.outer.iter().map(Ring::area_m2).sum::<f64>() - self.holes.iter().map(Ring::area_m2).sum::<f64>()
    }
}

/// A raster prepared for contouring many frames.
///
/// # Memory
/// `(cols + 2)(rows + 2)` × 16 bytes (the padded contour values and the edge links), about
/// 650 KiB for the 200 × 200 reference raster, allocated once in [`Extractor::new`], plus the
/// index of which squares a front can cross at each time: at most 8 bytes per square.
#[derive(Clone, Debug)]
pub struct Extractor {
    /// Padded lattice width (cells + 2).
    w: usize,
    /// Position of lattice point (0, 0), the centre of the virtual cell (-1, -1), m.
    x0_m: f64,
    y0_m: f64,
    cell_m: f64,
    /// Contour value per lattice point (INFINITY: never inside).
    values: Vec<f64>,
    horizon_s: f64,
    spacing_m: f64,
    min_points: usize,
    /// Per lattice edge, the edge the contour goes to next (NONE: no crossing).
    next: Vec<u32>,
    /// Edges where a contour segment starts, in scan order.
    starts: Vec<u32>,
    /// Which squares a contour can cross at a given time.
    crossings: Crossings,
    /// The squares to visit at one frame, in scan order (kept from frame to frame).
    visit: Vec<u32>,
}

impl Extractor {
    /// Prepares `raster`: pads it and gives unburned cells next to the fire their contour values.
    ///
    /// # Errors
    /// [`Error`] for a raster with no cells, inconsistent sizes, or a bad cell size or origin.
    pub fn new(raster: &Raster, options: &Options) -> Result<Self, Error> {
        let (cols, rows) = (raster.cols, raster.rows);
        if cols == 0 || rows == 0 {
            return Err(Error::Empty);
        }
        let expected = cols.checked_mul(rows).ok_or(Error::TooLarge)?;
        if raster.arrival_s.len() != expected {
            return Err(Error::CellCount { expected, found: raster.arrival_s.len() });
        }
        let cell_m = raster.cell_m;
        if !(cell_m > 0.0
            && cell_m.is_finite()
            && raster.origin_m.0.is_finite()
            && raster.origin_m.1.is_finite())
        {
            return Err(Error::BadGeometry);
        }
        let (w, h) = (cols + 2, rows + 2);
        if w.checked_mul(h).and_then(|n| n.checked_mul(2)).is_none_or(|n| n >= NONE as usize) {
            return Err(Error::TooLarge);
        }

        let burned = |c: isize, r: isize| -> Option<f64> {
            if c < 0 || r < 0 || c as usize >= cols || r as usize >= rows {
                return None;
            }
            raster.arrival_s.get(r as usize * cols + c as usize).copied().flatten().filter(|t| t.is_finite())
        };
        let last = raster.arrival_s.iter().flatten().copied().filter(|t| t.is_finite()).reduce(f64::max);
        let horizon_s = match (last, options.horizon_s.filter(|t| t.is_finite())) {
            (Some(last), Some(given)) => last.max(given),
            (Some(last), None) => last,
            (None, _) => f64::NEG_INFINITY,
        };
        let after_horizon = horizon_s.next_up();

        let mut values = vec![f64::INFINITY; w * h];
        for r in 0..rows as isize {
            for c in 0..cols as isize {
                let value = match burned(c, r) {
                    Some(t) => t,
                    None => extrapolated(&burned, c, r).map_or(f64::INFINITY, |t| t.max(after_horizon)),
                };
                if let Some(v) = values.get_mut((r as usize + 1) * w + c as usize + 1) {
                    *v = value;
                }
            }
        }

        let spacing_m = options.spacing_m.filter(|s| *s > 0.0 && s.is_finite()).unwrap_or(cell_m);
        let crossings = Crossings::new(&values, w, h, horizon_s);
        Ok(Self {
            w,
            x0_m: raster.origin_m.0 - 0.5 * cell_m,
            y0_m: raster.origin_m.1 - 0.5 * cell_m,
            cell_m,
            values,
            horizon_s,
            spacing_m,
            min_points: options.min_points,
            next: vec![NONE; w * h * 2],
            starts: Vec::new(),
            crossings,
            visit: Vec::new(),
        })
    }

    /// The time up to which the raster is complete, s (`-∞` when nothing burned).
    pub fn horizon_s(&self) -> f64 {
        self.horizon_s
    }

    /// The raw marching-squares rings at `t_s` (vertices on the lattice edges, not resampled).
    pub fn contours(&mut self, t_s: f64) -> Contours {
        let mut out = Contours::default();
        if t_s.is_nan() {
            return out;
        }
        let t = t_s.min(self.horizon_s);
        self.link_segments(t);
        let starts = std::mem::take(&mut self.starts);
        for &start in &starts {
            if let Some(points) = self.trace(start, t, starts.len()) {
                let ring = Ring::new(points);
                if ring.signed_area_m2() < 0.0 { out.holes.push(ring) } else { out.outer.push(ring) }
            }
        }
        // Every link of a closed chain was consumed by its trace; clear any a broken chain left.
        for &s in &starts {
            if let Some(n) = self.next.get_mut(s as usize) {
                *n = NONE;
            }
        }
        self.starts = starts;
        self.starts.clear();
        out
    }

    /// The fire front at `t_s`: outer rings only, each starting at its east-most point,
    /// resampled, largest first (ties: western-most first).
    pub fn front(&mut self, t_s: f64) -> Front {
        self.front_and_holes(t_s).0
    }

    /// [`Extractor::front`] and the resampled holes (clockwise), for area bookkeeping.
    pub fn front_and_holes(&mut self, t_s: f64) -> (Front, Vec<Ring>) {
        let contours = self.contours(t_s);
        let mut rings: Vec<Ring> = contours.outer.into_iter().map(|r| self.finish_outer(r)).collect();
        sort_rings(&mut rings);
        let holes = contours
            .holes
            .into_iter()
            .map(|r| start_east_most(r).resampled(self.spacing_m, self.min_points))
            .collect();
        (Front { t_s, rings }, holes)
    }

    /// Fronts at `start_s, start_s + dt_s, …` up to and including `end_s`.
    pub fn fronts(&mut self, start_s: f64, dt_s: f64, end_s: f64) -> Vec<Front> {
        if !(dt_s > 0.0 && start_s.is_finite() && end_s.is_finite()) {
            return Vec::new();
        }
        let n = ((end_s - start_s) / dt_s + 1e-9).floor();
        if n < 0.0 {
            return Vec::new();
        }
        (0..=n as usize).map(|k| self.front(start_s + k as f64 * dt_s)).collect()
    }

    fn finish_outer(&self, ring: Ring) -> Ring {
        let ring = dedup(ring);
        let centroid = mean(&ring.points_m);
        let degenerate = ring.len() < 3
            || ring
                .points_m
                .iter()
                .all(|&(x, y)| (x - centroid.0).hypot(y - centroid.1) <= DEGENERATE_RADIUS_M);
        if degenerate {
            return octagon(centroid, DEGENERATE_RADIUS_M);
        }
        start_east_most(ring).resampled(self.spacing_m, self.min_points)
    }

    fn value(&self, i: usize, j: usize) -> f64 {
        self.values.get(j * self.w + i).copied().unwrap_or(f64::INFINITY)
    }

    /// Links each boundary square's contour segment(s) from the edge where the contour enters
    /// to the edge where it leaves, inside on the left.
    fn link_segments(&mut self, t: f64) {
        let w = self.w;
        let mut visit = std::mem::take(&mut self.visit);
        self.crossings.at(t, &mut visit);
        for &square in &visit {
            let (i, j) = (square as usize % w, square as usize / w);
            // Corners counter-clockwise: bl, br, tr, tl; edge k runs from corner k to k + 1.
            let v = [self.value(i, j), self.value(i + 1, j), self.value(i + 1, j + 1), self.value(i, j + 1)];
            let inside = v.map(|v| v <= t);
            let case = inside.iter().enumerate().fold(0u8, |c, (k, &b)| c | (u8::from(b) << k));
            if case == 0 || case == 15 {
                continue;
            }
            let base = (j * w + i) as u32;
            let edges = [2 * base, 2 * (base + 1) + 1, 2 * (base + w as u32), 2 * base + 1];
            let corner_inside = |k: usize| (case >> (k % 4)) & 1 == 1;
            let leaves = |k: usize| corner_inside(k) && !corner_inside(k + 1);
            let enters = |k: usize| !corner_inside(k) && corner_inside(k + 1);
            let saddle = case == 0b0101 || case == 0b1010;
            let centre_inside = 0.25 * v.iter().sum::<f64>() <= t;
            for k in (0..4).filter(|&k| leaves(k)) {
                let to = if saddle {
                    if centre_inside { (k + 1) % 4 } else { (k + 3) % 4 }
                } else {
                    match (0..4).find(|&m| enters(m)) {
                        Some(m) => m,
                        None => continue,
                    }
                };
                let (Some(&from_edge), Some(&to_edge)) = (edges.get(k), edges.get(to)) else {
                    continue;
                };
                if let Some(n) = self.next.get_mut(from_edge as usize) {
                    *n = to_edge;
                    self.starts.push(from_edge);
                }
            }
        }
        self.visit = visit;
    }

    /// Follows the links from `start` around its ring, consuming them; `None` if the chain
    /// does not close (it always does on a padded lattice; this is the no-panic fallback).
    fn trace(&mut self, start: u32, t: f64, max_len: usize) -> Option<Vec<(f64, f64)>> {
        if self.next.get(start as usize).is_none_or(|&n| n == NONE) {
            return None;
        }
        let mut points = Vec::new();
        let mut edge = start;
        for _ in 0..=max_len {
            points.push(self.crossing(edge, t));
            let slot = self.next.get_mut(edge as usize)?;
            let next = std::mem::replace(slot, NONE);
            if next == NONE {
                return None;
            }
            if next == start {
                return Some(points);
            }
            edge = next;
        }
        None
    }

    /// Where the contour at `t` crosses lattice edge `edge`, interpolated from its inside end
    /// (so that an infinite outside value puts the crossing on the inside point).
    fn crossing(&self, edge: u32, t: f64) -> (f64, f64) {
        let node = edge as usize / 2;
        let (i, j) = (node % self.w, node / self.w);
        let (qi, qj) = if edge.is_multiple_of(2) { (i + 1, j) } else { (i, j + 1) };
        let (vp, vq) = (self.value(i, j), self.value(qi, qj));
        let ((ai, aj, va), (bi, bj, vb)) =
            if vp <= t { ((i, j, vp), (qi, qj, vq)) } else { ((qi, qj, vq), (i, j, vp)) };
        let f = ((t - va) / (vb - va)).clamp(0.0, 1.0);
        let f = if f.is_nan() { 0.0 } else { f };
        let (ax, ay) = (ai as f64, aj as f64);
        let (bx, by) = (bi as f64, bj as f64);
        (self.x0_m + (ax + f * (bx - ax)) * self.cell_m, self.y0_m + (ay + f * (by - ay)) * self.cell_m)
    }
}

/// Levels of [`Crossings`]: level `L` splits the raster's arrival span into `2^(LEVELS − 1 − L)`
/// buckets, so the finest has 1024 and the coarsest one.
const LEVELS: usize = 11;

/// Which lattice squares a contour can cross at a time, so that a frame visits those instead
/// of the whole lattice: at `t` the contour crosses a square only when its lowest corner value
/// is ≤ `t` < its highest (some corner inside, some outside).
///
/// Each square that is ever crossed is filed under the time span it is crossed in, at the
/// finest level whose buckets it spans at most two of (a front crosses most squares within a
/// bucket or two of the finest level; a slow flank, or a square beside a cell that never
/// burns, stays crossed far longer). A frame at `t` takes the bucket holding `t` at every level:
/// about twice the squares actually crossed, and 4 bytes per filing, at most two per square.
#[derive(Clone, Debug, Default)]
struct Crossings {
    /// Start of every level's first bucket, s: the earliest time any square is crossed.
    from_s: f64,
    /// Width of a finest-level bucket, s (0: everything in the first bucket).
    bucket_s: f64,
    /// Per level, bucket `b` holds `squares[starts[b]..starts[b + 1]]` (square `j·w + i` is
    /// the one whose south-west corner is lattice point `(i, j)`).
    levels: Vec<Level>,
}

#[derive(Clone, Debug, Default)]
struct Level {
    starts: Vec<u32>,
    squares: Vec<u32>,
}

impl Crossings {
    /// The index of the `w × h` lattice `values`, whose frames are contoured at times up to
    /// `horizon_s`.
    fn new(values: &[f64], w: usize, h: usize, horizon_s: f64) -> Self {
        let value = |i: usize, j: usize| {
            // NaN is never inside, as the contour's `v <= t` treats it: as late as can be.
            values.get(j * w + i).copied().filter(|v| !v.is_nan()).unwrap_or(f64::INFINITY)
        };
        // (square, first time crossed, last time crossed up to the horizon).
        let mut spans: Vec<(u32, f64, f64)> = Vec::new();
        for j in 0..h.saturating_sub(1) {
            for i in 0..w.saturating_sub(1) {
                let v = [value(i, j), value(i + 1, j), value(i + 1, j + 1), value(i, j + 1)];
                let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                if lo <= horizon_s && hi > lo {
                    spans.push(((j * w + i) as u32, lo, hi.min(horizon_s)));
                }
            }
        }
        let from_s = spans.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
        let finest = 1usize << (LEVELS - 1);
        let bucket_s = (horizon_s - from_s) / finest as f64;
        let mut index = Self {
            from_s,
            bucket_s: if bucket_s > 0.0 && bucket_s.is_finite() { bucket_s } else { 0.0 },
            levels: (0..LEVELS)
                .map(|level| Level { starts: vec![0; (finest >> level) + 1], squares: Vec::new() })
                .collect(),
        };
        // (square, level, first and last bucket at that level).
        let filed: Vec<(u32, usize, usize, usize)> = spans
            .iter()
            .map(|&(square, lo, hi)| {
                let (b0, b1) = (index.bucket(lo), index.bucket(hi));
                let level = (0..LEVELS).find(|&l| (b1 >> l) - (b0 >> l) <= 1).unwrap_or(LEVELS - 1);
                (square, level, b0 >> level, b1 >> level)
            })
            .collect();
        // A counting sort per level: count per bucket, then place square by square in scan
        // order, so that every bucket lists its squares in scan order.
        for &(_, level, c0, c1) in &filed {
            if let Some(l) = index.levels.get_mut(level) {
                for count in l.starts.iter_mut().skip(c0 + 1).take(c1 - c0 + 1) {
                    *count += 1;
                }
            }
        }
        let mut next: Vec<Vec<u32>> = Vec::with_capacity(LEVELS);
        for l in &mut index.levels {
            for b in 1..l.starts.len() {
                let before = l.starts.get(b - 1).copied().unwrap_or(0);
                if let Some(s) = l.starts.get_mut(b) {
                    *s += before;
                }
            }
            l.squares = vec![0; l.starts.last().copied().unwrap_or(0) as usize];
            next.push(l.starts.clone());
        }
        for (square, level, c0, c1) in filed {
            let (Some(l), Some(next)) = (index.levels.get_mut(level), next.get_mut(level)) else { continue };
            for slot in next.iter_mut().skip(c0).take(c1 - c0 + 1) {
                if let Some(s) = l.squares.get_mut(*slot as usize) {
                    *s = square;
                }
                *slot += 1;
            }
        }
        index
    }

    /// The finest-level bucket holding time `t_s` (clamped to the first and last).
    fn bucket(&self, t_s: f64) -> usize {
        let last = (1usize << (LEVELS - 1)) - 1;
        if self.bucket_s > 0.0 {
            (((t_s - self.from_s) / self.bucket_s).floor().max(0.0) as usize).min(last)
        } else {
            0
        }
    }

    /// Fills `out` with every square a contour at `t_s` may cross, in scan order.
    fn at(&self, t_s: f64, out: &mut Vec<u32>) {
        out.clear();
        // Before the first crossing (or a NaN time) nothing is crossed.
        if t_s.is_nan() || t_s < self.from_s {
            return;
        }
        let b = self.bucket(t_s);
        for (level, l) in self.levels.iter().enumerate() {
            let c = b >> level;
            let (from, to) = (
                l.starts.get(c).copied().unwrap_or(0) as usize,
                l.starts.get(c + 1).copied().unwrap_or(0) as usize,
            );
            out.extend_from_slice(l.squares.get(from..to).unwrap_or(&[]));
        }
        // A square is filed at one level only, so there are no duplicates to remove.
        out.sort_unstable();
    }
}

/// Mean of the estimates `2·a(n) − a(n + d)` over the 8 directions d in which the neighbour
/// `n = u + d` and the cell beyond it are burned (exact for a locally linear arrival field);
/// `None` when no neighbour is burned, the horizon when no direction has two burned cells.
fn extrapolated(burned: &impl Fn(isize, isize) -> Option<f64>, c: isize, r: isize) -> Option<f64> {
    let mut any_neighbour = false;
    let (mut sum, mut n) = (0.0, 0u32);
    for dr in -1..=1 {
        for dc in -1..=1 {
            if dr == 0 && dc == 0 {
                continue;
            }
            if let Some(a) = burned(c + dc, r + dr) {
                any_neighbour = true;
                if let Some(b) = burned(c + 2 * dc, r + 2 * dr) {
                    sum += 2.0 * a - b;
                    n += 1;
                }
            }
        }
    }
    match (any_neighbour, n) {
        (false, _) => None,
        (true, 0) => Some(f64::NEG_INFINITY), // raised to just after the horizon by the caller
        (true, n) => Some(sum / f64::from(n)),
    }
}

fn dedup(mut ring: Ring) -> Ring {
    ring.points_m.dedup();
    while ring.points_m.len() > 1 && ring.points_m.first() == ring.points_m.last() {
        ring.points_m.pop();
    }
    ring
}

fn mean(points: &[(f64, f64)]) -> (f64, f64) {
    let n = points.len().max(1) as f64;
    let (sx, sy) = points.iter().fold((0.0, 0.0), |(sx, sy), (x, y)| (sx + x, sy + y));
    (sx / n, sy / n)
}

/// A regular octagon, counter-clockwise from its east-most vertex.
fn octagon(centre: (f64, f64), radius_m: f64) -> Ring {
    let points_m = (0..8)
        .map(|k| {
            let a = k as f64 * std::f64::consts::FRAC_PI_4;
            (centre.0 + radius_m * a.cos(), centre.1 + radius_m * a.sin())
        })
        .collect();
    Ring::new(points_m)
}

/// The ring rotated to start at its east-most vertex, so that a ring's first point does not
/// depend on where the scan happened to meet it. Ties (x equal to 1 µm, as on a contour
/// running due north) go to the northern-most vertex.
pub fn start_east_most(mut ring: Ring) -> Ring {
    let x_um = |x: f64| (x * 1e6).round();
    let best = ring
        .points_m
        .iter()
        .enumerate()
        .max_by(|(_, a), (_, b)| x_um(a.0).total_cmp(&x_um(b.0)).then(a.1.total_cmp(&b.1)))
        .map(|(i, _)| i);
    if let Some(i) = best {
        ring.points_m.rotate_left(i);
    }
    ring
}

/// Sorts rings largest first, ties western-most first (the reference replay's order).
///
/// Areas are compared to the nearest m²: fires that are copies of each other at different
/// places differ in their areas by interpolation noise, and would otherwise be ordered by it.
pub fn sort_rings(rings: &mut [Ring]) {
    let key = |r: &Ring| {
        let min_x = r.points_m.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
        (r.area_m2().round(), min_x)
    };
    rings.sort_by_cached_key(|r| {
        let (area, min_x) = key(r);
        (std::cmp::Reverse(OrderedF64(area)), OrderedF64(min_x))
    });
}

/// `f64` under `total_cmp`, for sort keys.
#[derive(Clone, Copy, PartialEq)]
struct OrderedF64(f64);

impl Eq for OrderedF64 {}

impl PartialOrd for OrderedF64 {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for OrderedF64 {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// The front at one time.
///
/// # Errors
/// As [`Extractor::new`].
pub fn front_at(raster: &Raster, t_s: f64, options: &Options) -> Result<Front, Error> {
    Ok(Extractor::new(raster, options)?.front(t_s))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A raster whose arrival time is the distance from `centre` divided by `rate` (a circle
    /// spreading at a constant rate), unburned beyond `horizon_s`.
    fn circle(n: usize, cell_m: f64, centre: (f64, f64), rate_m_s: f64, horizon_s: f64) -> Raster {
        let mut r = Raster::unburned(n, n, cell_m, (0.0, 0.0));
        for row in 0..n {
            for col in 0..n {
                let (x, y) = r.centre(col, row);
                let t = (x - centre.0).hypot(y - centre.1) / rate_m_s;
                r.set(col, row, (t <= horizon_s).then_some(t));
            }
        }
        r
    }

    #[test]
    fn circle_area_orientation_and_spacing() {
        let r = circle(100, 30.0, (1500.0, 1500.0), 1.0, 1e9);
        let mut ex = Extractor::new(&r, &Options::default()).expect("valid");
        let front = ex.front(600.0);
        assert_eq!(front.rings.len(), 1);
        let ring = &front.rings[0];
        assert!(ring.is_ccw());
        let exact = std::f64::consts::PI * 600.0 * 600.0;
        assert!((ring.area_m2() / exact - 1.0).abs() < 0.005, "{} vs {exact}", ring.area_m2());
        // About one cell between points, and the ring starts at its east-most point.
        let expected_n = (2.0 * std::f64::consts::PI * 600.0 / 30.0).round() as usize;
        assert!(ring.len().abs_diff(expected_n) <= 1, "{}", ring.len());
        let east = ring.points_m.iter().map(|p| p.0).fold(f64::MIN, f64::max);
        assert!((ring.points_m[0].0 - east).abs() < 1e-6);
        assert!((ring.points_m[0].0 - 2100.0).abs() < 1.0);
    }

    #[test]
    fn linear_interpolation_places_a_straight_front_exactly() {
        // Arrival = x / 2 m/s: the front at t is the line x = 2t, the region west of it.
        let mut r = Raster::unburned(10, 6, 30.0, (0.0, 0.0));
        for row in 0..6 {
            for col in 0..10 {
                r.set(col, row, Some(r.centre(col, row).0 / 2.0));
            }
        }
        let mut ex = Extractor::new(&r, &Options::default()).expect("valid");
        let c = ex.contours(100.0);
        assert_eq!(c.outer.len(), 1);
        assert!(c.holes.is_empty());
        // Closed along the outermost cell centres: x from 15 m, y from 15 to 165 m.
        let area = (200.0 - 15.0) * (165.0 - 15.0);
        assert!((c.outer[0].area_m2() - area).abs() < 1e-6, "{}", c.outer[0].area_m2());
        let max_x = c.outer[0].points_m.iter().map(|p| p.0).fold(f64::MIN, f64::max);
        assert!((max_x - 200.0).abs() < 1e-9);
    }

    #[test]
    fn holes_are_clockwise_and_subtracted() {
        // A burned 7 × 7 block around one unburned cell.
        let mut r = Raster::unburned(9, 9, 10.0, (0.0, 0.0));
        for row in 1..8 {
            for col in 1..8 {
                if (col, row) != (4, 4) {
                    r.set(col, row, Some(0.0));
                }
            }
        }
        let mut ex =
            Extractor::new(&r, &Options { horizon_s: Some(100.0), ..Options::default() }).expect("valid");
        let c = ex.contours(50.0);
        assert_eq!((c.outer.len(), c.holes.len()), (1, 1));
        assert!(c.outer[0].is_ccw());
        assert!(!c.holes[0].is_ccw());
        let (front, holes) = ex.front_and_holes(50.0);
        assert_eq!(front.rings.len(), 1);
        assert_eq!(holes.len(), 1);
        assert!(holes[0].len() >= MIN_POINTS);
        assert!(c.area_m2() < c.outer[0].area_m2());
    }

    #[test]
    fn separate_zones_then_one_merged_ring() {
        // Two circles 600 m apart: separate at 200 s, one ring at 400 s.
        let mut r = Raster::unburned(80, 40, 30.0, (0.0, 0.0));
        for row in 0..40 {
            for col in 0..80 {
                let (x, y) = r.centre(col, row);
                let t = (x - 900.0).hypot(y - 600.0).min((x - 1500.0).hypot(y - 600.0));
                r.set(col, row, Some(t));
            }
        }
        let mut ex = Extractor::new(&r, &Options::default()).expect("valid");
        let early = ex.front(200.0);
        assert_eq!(early.rings.len(), 2);
        // Equal areas: the western one first.
        assert!(early.rings[0].points_m[0].0 < early.rings[1].points_m[0].0);
        let late = ex.front(400.0);
        assert_eq!(late.rings.len(), 1);
        assert!(late.rings[0].is_ccw());
    }

    #[test]
    fn saddle_resolved_by_centre_value() {
        // 2 × 2 cells, burned diagonal corners at 0; the others at 10 (centre mean 5).
        let mut r = Raster::unburned(2, 2, 10.0, (0.0, 0.0));
        r.set(0, 0, Some(0.0));
        r.set(1, 1, Some(0.0));
        r.set(1, 0, Some(10.0));
        r.set(0, 1, Some(10.0));
        let mut ex = Extractor::new(&r, &Options::default()).expect("valid");
        assert_eq!(ex.contours(4.0).outer.len(), 2, "centre outside: separate");
        assert_eq!(ex.contours(6.0).outer.len(), 1, "centre inside: joined");
    }

    #[test]
    fn ignition_cell_becomes_an_octagon() {
        let r = circle(11, 30.0, (165.0, 165.0), 1.0, 1e9);
        let front = front_at(&r, 0.0, &Options::default()).expect("valid");
        assert_eq!(front.rings.len(), 1);
        let ring = &front.rings[0];
        assert_eq!(ring.len(), 8);
        assert!((ring.points_m[0].0 - 166.0).abs() < 1e-12 && (ring.points_m[0].1 - 165.0).abs() < 1e-12);
        assert!(ring.is_ccw());
    }

    #[test]
    fn front_at_the_horizon_reaches_past_the_burned_centres() {
        // Linear arrival x / 1 m/s, burned up to x = 600 m: at the horizon the extrapolated
        // values put the front at the first unburned centres, not at the last burned ones.
        let mut r = Raster::unburned(40, 10, 30.0, (0.0, 0.0));
        for row in 0..10 {
            for col in 0..40 {
                let x = r.centre(col, row).0;
                r.set(col, row, (x <= 600.0).then_some(x));
            }
        }
        let mut ex =
            Extractor::new(&r, &Options { horizon_s: Some(600.0), ..Options::default() }).expect("valid");
        assert_eq!(ex.horizon_s(), 600.0);
        let c = ex.contours(600.0);
        let max_x = c.outer[0].points_m.iter().map(|p| p.0).fold(f64::MIN, f64::max);
        assert!((max_x - 600.0).abs() < 1e-6, "{max_x}");
        // Frames after the horizon are the horizon's.
        assert_eq!(ex.contours(1e6), c);
    }

    #[test]
    fn nothing_burned_no_rings_and_bad_rasters_rejected() {
        let r = Raster::unburned(5, 5, 30.0, (0.0, 0.0));
        assert!(front_at(&r, 100.0, &Options::default()).expect("valid").rings.is_empty());
        assert_eq!(
            Extractor::new(&Raster::unburned(0, 5, 30.0, (0.0, 0.0)), &Options::default()).err(),
            Some(Error::Empty)
        );
        let mut bad = Raster::unburned(2, 2, 30.0, (0.0, 0.0));
        bad.arrival_s.pop();
        assert_eq!(
            Extractor::new(&bad, &Options::default()).err(),
            Some(Error::CellCount { expected: 4, found: 3 })
        );
        let zero = Raster::unburned(2, 2, 0.0, (0.0, 0.0));
        assert_eq!(Extractor::new(&zero, &Options::default()).err(), Some(Error::BadGeometry));
    }

    #[test]
    fn the_crossings_index_finds_what_a_whole_scan_finds() {
        // Two fires of different speeds, an island that never burns, a horizon cutting the
        // slower one off: squares crossed briefly, for long, and up to the horizon.
        let mut r = Raster::unburned(60, 50, 30.0, (0.0, 0.0));
        for row in 0..50 {
            for col in 0..60 {
                let (x, y) = r.centre(col, row);
                let t = ((x - 500.0).hypot(y - 700.0) / 0.5).min((x - 1300.0).hypot(y - 600.0) / 2.0);
                let island = (20..24).contains(&col) && (10..13).contains(&row);
                r.set(col, row, (!island && t <= 1400.0).then_some(t));
            }
        }
        let mut indexed = Extractor::new(&r, &Options::default()).expect("valid");
        let coarse = indexed.crossings.levels.iter().skip(4).map(|l| l.squares.len()).sum::<usize>();
        assert!(coarse > 0, "some squares border the island or the slow fire's flanks");
        let mut whole = indexed.clone();
        // Every square filed in the coarsest level's one bucket: the whole lattice, visited
        // at every frame.
        let w = whole.w;
        let mut levels = vec![Level { starts: vec![0, 0], squares: Vec::new() }];
        levels[0].squares =
            (0..(whole.values.len() - w) as u32).filter(|s| *s as usize % w < w - 1).collect();
        levels[0].starts[1] = levels[0].squares.len() as u32;
        whole.crossings = Crossings { from_s: f64::NEG_INFINITY, bucket_s: 0.0, levels };
        for k in -2..80 {
            let t = f64::from(k) * 20.0 - 0.25;
            assert_eq!(indexed.contours(t), whole.contours(t), "at {t} s");
            assert_eq!(indexed.front(t), whole.front(t), "at {t} s");
        }
        assert!(!indexed.contours(700.0).outer.is_empty());
        assert_eq!(indexed.contours(f64::NAN), Contours::default());
    }

    #[test]
    fn fronts_every_dt() {
        let r = circle(40, 30.0, (600.0, 600.0), 1.0, 1e9);
        let mut ex = Extractor::new(&r, &Options::default()).expect("valid");
        let fronts = ex.fronts(0.0, 100.0, 500.0);
        let times: Vec<f64> = fronts.iter().map(|f| f.t_s).collect();
        assert_eq!(times, vec![0.0, 100.0, 200.0, 300.0, 400.0, 500.0]);
        // Areas grow with time.
        assert!(fronts.windows(2).all(|w| w[1].area_m2() > w[0].area_m2()));
    }
}
