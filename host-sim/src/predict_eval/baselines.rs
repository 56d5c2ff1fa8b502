//! What the predictor must beat (docs/architecture.md, "Core components"): forecasts of one span that use only
//! the two latest true fronts, as [`Forecast`]s so that [`Map::advance`] applies them exactly as
//! it applies the network.
//!
//! - **Persistence** — the fire does not move: [`firetrack_core::map::Persistence`].
//! - [`Expansion`] — constant-rate radial expansion: each point moves away from its ring's
//!   centroid by the ring's mean advance over the previous interval (the mean distance from the
//!   ring's points to the earlier front), scaled to one span.
//! - [`Extrapolation`] — last-displacement extrapolation: each point moves as its nearest
//!   front points moved over the previous interval (each later point paired with the nearest
//!   point of the earlier front, edges included), scaled to one span.
//!
//! Both are built from the front at `t − dt` (*earlier*) and at `t` (*later*) and forecast
//! points of the later front. Later points with no earlier front within
//! [`Options::reach_m`] (a new ring) do not move.
//!
//! [`Map::advance`]: firetrack_core::map::Map::advance
//!
//! # Panics
//! Never.

use std::collections::HashMap;

use foldhash::fast::FixedState;

use firetrack_core::geometry::Vec2;
use firetrack_core::map::{Forecast, Frame};

use crate::fire::Ring;

/// How the baselines pair a front with the one before it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Farthest an earlier-front point may lie from a later point to be its source, m (the
    /// predictor's `pair_search_m` default).
    pub reach_m: f64,
    /// Later points whose displacements [`Extrapolation`] averages.
    pub neighbours: usize,
}

impl Default for Options {
    fn default() -> Self {
        Self { reach_m: 300.0, neighbours: 5 }
    }
}

/// Points in a uniform grid of square cells, for nearest-neighbour queries.
#[derive(Clone, Debug, Default)]
struct Index {
    cell_m: f64,
    cells: HashMap<(i64, i64), Vec<u32>, FixedState>,
    points: Vec<(f64, f64)>,
    /// Largest cell distance from any cell to a filled one (bounds the search).
    span_cells: i64,
    lo: (i64, i64),
    hi: (i64, i64),
}

impl Index {
    fn new(points: Vec<(f64, f64)>, cell_m: f64) -> Self {
        // Only looked up, never iterated: the hash cannot change a result.
        let mut cells: HashMap<(i64, i64), Vec<u32>, FixedState> = HashMap::default();
        let (mut lo, mut hi) = ((i64::MAX, i64::MAX), (i64::MIN, i64::MIN));
        for (k, &p) in points.iter().enumerate() {
            let c = Self::cell_of(p, cell_m);
            lo = (lo.0.min(c.0), lo.1.min(c.1));
            hi = (hi.0.max(c.0), hi.1.max(c.1));
            cells.entry(c).or_default().push(k as u32);
        }
        let span_cells = if points.is_empty() { 0 } else { (hi.0 - lo.0).max(hi.1 - lo.1) };
        Self { cell_m, cells, points, span_cells, lo, hi }
    }

    fn cell_of(p: (f64, f64), cell_m: f64) -> (i64, i64) {
        ((p.0 / cell_m).floor() as i64, (p.1 / cell_m).floor() as i64)
    }

    /// The `k` points nearest `p` as (squared distance, index), nearest first.
    fn nearest(&self, p: (f64, f64), k: usize, out: &mut Vec<(f64, u32)>) {
        out.clear();
        if self.points.is_empty() || k == 0 {
            return;
        }
        let (cx, cy) = Self::cell_of(p, self.cell_m);
        // Cells beyond the filled box hold nothing: stop once the rings of cells have passed it.
        let far = (self.lo.0 - cx)
            .abs()
            .max((self.hi.0 - cx).abs())
            .max((self.lo.1 - cy).abs())
            .max((self.hi.1 - cy).abs());
        let max_ring = far.max(self.span_cells) + 1;
        for ring in 0..=max_ring {
            let mut visit = |c: (i64, i64)| {
                let Some(list) = self.cells.get(&c) else { return };
                for &i in list {
                    let Some(&q) = self.points.get(i as usize) else { continue };
                    let d = (q.0 - p.0).powi(2) + (q.1 - p.1).powi(2);
                    if out.len() < k || out.last().is_some_and(|&(w, _)| d < w) {
                        let at = out.partition_point(|&(e, j)| e < d || (e == d && j < i));
                        out.insert(at, (d, i));
                        out.truncate(k);
                    }
                }
            };
            if ring == 0 {
                visit((cx, cy));
            } else {
                for d in -ring..=ring {
                    visit((cx + d, cy - ring));
                    visit((cx + d, cy + ring));
                }
                for d in (-ring + 1)..ring {
                    visit((cx - ring, cy + d));
                    visit((cx + ring, cy + d));
                }
            }
            // Every point in ring + 1 or beyond is at least ring · cell away.
            let bound = ring as f64 * self.cell_m;
            if out.len() >= k && out.last().is_some_and(|&(w, _)| w <= bound * bound) {
                return;
            }
        }
    }
}

/// A front's rings with an index of their vertices, for distances to the front.
#[derive(Clone, Debug, Default)]
struct Polyline {
    rings: Vec<Vec<(f64, f64)>>,
    /// Per indexed vertex: (ring, index in ring).
    owner: Vec<(u32, u32)>,
    index: Index,
}

impl Polyline {
    fn new(rings: &[Ring], cell_m: f64) -> Self {
        let rings: Vec<Vec<(f64, f64)>> =
            rings.iter().filter(|r| !r.points_m.is_empty()).map(|r| r.points_m.clone()).collect();
        let mut owner = Vec::new();
        let mut points = Vec::new();
        for (r, ring) in rings.iter().enumerate() {
            for (k, &p) in ring.iter().enumerate() {
                owner.push((r as u32, k as u32));
                points.push(p);
            }
        }
        Self { rings, owner, index: Index::new(points, cell_m) }
    }

    /// The point of the front nearest `p` (on the edges at its 4 nearest vertices) and the
    /// ring it lies on.
    fn closest(&self, p: (f64, f64), scratch: &mut Vec<(f64, u32)>) -> Option<((f64, f64), usize)> {
        self.index.nearest(p, 4, scratch);
        let mut best: Option<(f64, (f64, f64), usize)> = None;
        for &(_, i) in scratch.iter() {
            let Some(&(r, k)) = self.owner.get(i as usize) else { continue };
            let Some(ring) = self.rings.get(r as usize) else { continue };
            let n = ring.len();
            let k = k as usize;
            let Some(&v) = ring.get(k) else { continue };
            for other in [(k + n - 1) % n, (k + 1) % n] {
                let w = ring.get(other).copied().unwrap_or(v);
                let q = closest_on_segment(p, v, w);
                let d = (q.0 - p.0).powi(2) + (q.1 - p.1).powi(2);
                if best.is_none_or(|(b, _, _)| d < b) {
                    best = Some((d, q, r as usize));
                }
            }
        }
        best.map(|(_, q, r)| (q, r))
    }
}

fn closest_on_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len_sq = dx * dx + dy * dy;
    let t = if len_sq > 0.0 { (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len_sq).clamp(0.0, 1.0) } else { 0.0 };
    (a.0 + t * dx, a.1 + t * dy)
}

/// Cell of the point indexes, m: a few fire-grid cells.
const INDEX_CELL_M: f64 = 60.0;

/// Each later point's move from its source on the earlier front over `dt_s`, scaled to
/// `span_s`; `None` without a source within reach.
fn displacements(earlier: &Polyline, later: &Polyline, scale: f64, reach_m: f64) -> Vec<Option<(f64, f64)>> {
    let mut scratch = Vec::new();
    later
        .index
        .points
        .iter()
        .map(|&q| {
            let (s, _) = earlier.closest(q, &mut scratch)?;
            let d = (q.0 - s.0, q.1 - s.1);
            (d.0.hypot(d.1) <= reach_m).then_some((d.0 * scale, d.1 * scale))
        })
        .collect()
}

/// Distances from every point of `from` to the polyline of `to`: their sum, their maximum
/// (m) and their count (0 when `to` has no point).
pub fn distances(from: &[Ring], to: &[Ring]) -> (f64, f64, u32) {
    let to = Polyline::new(to, INDEX_CELL_M);
    let mut scratch = Vec::new();
    let (mut sum, mut max, mut count) = (0.0, 0.0f64, 0u32);
    for &p in from.iter().flat_map(|r| &r.points_m) {
        if let Some((q, _)) = to.closest(p, &mut scratch) {
            let d = (q.0 - p.0).hypot(q.1 - p.1);
            sum += d;
            max = max.max(d);
            count += 1;
        }
    }
    (sum, max, count)
}

fn span_scale(dt_s: f64, span_s: f32) -> f64 {
    if dt_s > 0.0 && dt_s.is_finite() { f64::from(span_s) / dt_s } else { 0.0 }
}

fn to_f64(p: Vec2) -> (f64, f64) {
    (f64::from(p.x), f64::from(p.y))
}

fn to_vec2(p: (f64, f64)) -> Vec2 {
    Vec2::new(p.0 as f32, p.1 as f32)
}

/// Constant-rate radial expansion: see the [module](self) docs.
#[derive(Clone, Debug)]
pub struct Expansion {
    span_s: f32,
    later: Polyline,
    /// Per later ring: its centroid and its advance over one span, m.
    rings: Vec<((f64, f64), f64)>,
}

impl Expansion {
    /// From the fronts at `t − dt_s` and `t`, forecasting `span_s` after `t`.
    pub fn new(earlier: &[Ring], later: &[Ring], dt_s: f64, span_s: f32, options: &Options) -> Self {
        let (e, l) = (Polyline::new(earlier, INDEX_CELL_M), Polyline::new(later, INDEX_CELL_M));
        let moves = displacements(&e, &l, span_scale(dt_s, span_s), options.reach_m);
        let mut sums = vec![(0.0f64, 0usize); l.rings.len()];
        for (&(r, _), m) in l.owner.iter().zip(&moves) {
            if let (Some(slot), Some(d)) = (sums.get_mut(r as usize), m) {
                slot.0 += d.0.hypot(d.1);
                slot.1 += 1;
            }
        }
        let rings = l
            .rings
            .iter()
            .zip(&sums)
            .map(|(ring, &(sum, n))| {
                let c = Ring::new(ring.clone()).centroid_m().unwrap_or((0.0, 0.0));
                (c, if n > 0 { sum / n as f64 } else { 0.0 })
            })
            .collect();
        Self { span_s, later: l, rings }
    }

    /// Each later ring's centroid (m) and advance over one span (m), in ring order.
    pub fn rings(&self) -> &[((f64, f64), f64)] {
        &self.rings
    }
}

impl Forecast for Expansion {
    fn span_s(&self) -> f32 {
        self.span_s
    }

    fn forecast(&self, _frame: &Frame, p: Vec2) -> Vec2 {
        let q = to_f64(p);
        let mut scratch = Vec::new();
        let Some((_, r)) = self.later.closest(q, &mut scratch) else { return p };
        let Some(&(c, advance)) = self.rings.get(r) else { return p };
        let (dx, dy) = (q.0 - c.0, q.1 - c.1);
        let len = dx.hypot(dy);
        if len <= 0.0 {
            return p;
        }
        to_vec2((q.0 + dx / len * advance, q.1 + dy / len * advance))
    }
}

/// Last-displacement extrapolation: see the [module](self) docs.
#[derive(Clone, Debug)]
pub struct Extrapolation {
    span_s: f32,
    later: Polyline,
    moves: Vec<Option<(f64, f64)>>,
    neighbours: usize,
}

impl Extrapolation {
    /// From the fronts at `t − dt_s` and `t`, forecasting `span_s` after `t`.
    pub fn new(earlier: &[Ring], later: &[Ring], dt_s: f64, span_s: f32, options: &Options) -> Self {
        let (e, l) = (Polyline::new(earlier, INDEX_CELL_M), Polyline::new(later, INDEX_CELL_M));
        let moves = displacements(&e, &l, span_scale(dt_s, span_s), options.reach_m);
        Self { span_s, later: l, moves, neighbours: options.neighbours.max(1) }
    }
}

impl Forecast for Extrapolation {
    fn span_s(&self) -> f32 {
        self.span_s
    }

    fn forecast(&self, _frame: &Frame, p: Vec2) -> Vec2 {
        let q = to_f64(p);
        let mut near = Vec::new();
        self.later.index.nearest(q, self.neighbours, &mut near);
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
        for &(_, i) in &near {
            if let Some(Some(d)) = self.moves.get(i as usize) {
                sx += d.0;
                sy += d.1;
                n += 1;
            }
        }
        if n == 0 {
            return p;
        }
        to_vec2((q.0 + sx / n as f64, q.1 + sy / n as f64))
    }
}
