//! Ring helpers: ranges, centroids, distances, and the simplicity checks every operation
//! ends with.

use super::grid::Grid;
use super::{Error, MIN_RING_POINTS, Point, SAME_POINT_M};
use crate::geometry::Vec2;
use crate::geometry::distance_to_segment;
use crate::geometry::segments_touch;
use crate::invariant;

/// Copies `ring` into `out` as ring `r`. False when `out` overflowed.
pub(super) fn push_ring<const N: usize>(out: &mut heapless::Vec<Point, N>, ring: &[Point], r: usize) -> bool {
    ring.iter().all(|p| out.push(Point { ring: r as u16, ..*p }).is_ok())
}

/// Start and end indices of each ring (a run of equal ring ids).
pub(super) fn ring_ranges(points: &[Point]) -> impl Iterator<Item = (usize, usize)> + '_ {
    let mut start = 0;
    core::iter::from_fn(move || {
        let first = points.get(start)?;
        let len = points.get(start..)?.iter().take_while(|p| p.ring == first.ring).count();
        let range = (start, start + len);
        start += len;
        Some(range)
    })
}

/// The edges of a closed ring: (p₀, p₁), …, (pₙ₋₁, p₀).
pub(super) fn edges(ring: &[Point]) -> impl Iterator<Item = (&Point, &Point)> {
    ring.iter().zip(ring.iter().cycle().skip(1))
}

pub(super) fn mean(points: impl Iterator<Item = Vec2>) -> Vec2 {
    let (sum, n) = points.fold((Vec2::ZERO, 0u32), |(s, n), p| (s + p, n + 1));
    if n == 0 { sum } else { sum * (1.0 / n as f32) }
}

/// Mean position of the points (the zone or ring centre of §2.4).
pub(super) fn centroid(points: &[Point]) -> Vec2 {
    let Some(origin) = points.first().map(|p| p.position) else { return Vec2::ZERO };
    origin + mean(points.iter().map(|p| p.position - origin))
}

/// A monotone stand-in for the angle of `v` in [0, 4), from +x counter-clockwise, with no
/// trigonometry.
pub(super) fn pseudo_angle(v: Vec2) -> f32 {
    let s = v.x.abs() + v.y.abs();
    if s == 0.0 {
        return 0.0;
    }
    let t = v.y / s;
    if v.x >= 0.0 { if t >= 0.0 { t } else { 4.0 + t } } else { 2.0 - t }
}

/// Shortest distance from `p` to the path through `count` points of the closed `ring` from
/// index `from` (wrapping).
pub(super) fn distance_to_path(p: Vec2, ring: &[Point], from: usize, count: usize) -> f32 {
    let n = ring.len();
    let at = |k: usize| ring.get((from + k) % n.max(1)).map(|q| q.position);
    let mut best = f32::INFINITY;
    for k in 0..count {
        let (Some(a), Some(b)) = (at(k), at(k + 1)) else { break };
        best = best.min(distance_to_segment(p, a, b));
    }
    best
}

pub(super) fn area2(ring: &[Point]) -> f32 {
    let Some(o) = ring.first().map(|p| p.position) else { return 0.0 };
    edges(ring).map(|(a, b)| (a.position - o).cross(b.position - o)).sum()
}

/// Why `ring` is not a valid ring, if it is not.
pub(super) fn check_ring<const N: usize>(grid: &mut Grid<N>, ring: &[Point]) -> Result<(), Error> {
    check_ring_marked(grid, ring, None)
}

/// [`check_ring`] for a ring built from a simple one: only its edges marked in
/// `grid.marks[from..]` are new, so only pairs with one of them can cross.
pub(super) fn check_new_edges<const N: usize>(
    grid: &mut Grid<N>,
    ring: &[Point],
    from: usize,
) -> Result<(), Error> {
    let marks = grid.marks;
    let marks = invariant::slice(marks.get(from..), "a ring starts within the buffer the marks cover");
    check_ring_marked(grid, ring, Some(marks))
}

fn check_ring_marked<const N: usize>(
    grid: &mut Grid<N>,
    ring: &[Point],
    marks: Option<&[bool]>,
) -> Result<(), Error> {
    if ring.len() < MIN_RING_POINTS {
        return Err(Error::RingTooSmall);
    }
    if ring.iter().any(|p| !p.position.is_finite()) {
        return Err(Error::NonFinitePoint);
    }
    if ring_problem_marked(grid, ring, marks).is_some() {
        return Err(Error::NotSimple);
    }
    if area2(ring) <= 0.0 {
        return Err(Error::NotCounterClockwise);
    }
    Ok(())
}

/// The first pair of edges (i, j) of `ring` that touch although they are not neighbours, or
/// neighbours that fold back on each other or have zero length.
pub(super) fn ring_problem<const N: usize>(grid: &mut Grid<N>, ring: &[Point]) -> Option<(usize, usize)> {
    ring_problem_marked(grid, ring, None)
}

/// Flags (in `flags`, one per point) both ends of every edge of `ring` that crosses or
/// touches a non-neighbouring edge, and the three points around every degenerate vertex (a
/// zero-length edge or a reversal): every point that [`ring_problem`] could name, in one pass.
/// True when it flagged any.
pub(super) fn ring_problems<const N: usize>(grid: &mut Grid<N>, ring: &[Point], flags: &mut [bool]) -> bool {
    let n = ring.len();
    if n < MIN_RING_POINTS {
        return false;
    }
    let mut flag = |k: usize| {
        if let Some(f) = flags.get_mut(k % n) {
            *f = true;
        }
    };
    let mut found = false;
    let position = |p: &Point| p.position;
    let next = ring.iter().cycle().skip(1).map(position);
    let after = ring.iter().cycle().skip(2).map(position);
    for (k, ((a, b), c)) in ring.iter().map(position).zip(next).zip(after).enumerate() {
        if degenerate(a, b, c) {
            for j in k..k + 3 {
                flag(j);
            }
            found = true;
        }
    }
    grid.each_crossing(ring, None, |i, j| {
        for k in [i, i + 1, j, j + 1] {
            flag(k);
        }
        found = true;
        true
    });
    found
}

/// Whether the path `a → b → c` has a zero-length first edge or turns straight back at `b`.
#[inline]
fn degenerate(a: Vec2, b: Vec2, c: Vec2) -> bool {
    let (u, v) = (b - a, c - b);
    u.norm_sq() < SAME_POINT_M * SAME_POINT_M || (u.cross(v) == 0.0 && u.dot(v) < 0.0)
}

/// [`ring_problem`], crossings searched only among pairs with a marked edge.
fn ring_problem_marked<const N: usize>(
    grid: &mut Grid<N>,
    ring: &[Point],
    marks: Option<&[bool]>,
) -> Option<(usize, usize)> {
    let n = ring.len();
    if n < MIN_RING_POINTS {
        return None;
    }
    let position = |p: &Point| p.position;
    let next = ring.iter().cycle().skip(1).map(position);
    let after = ring.iter().cycle().skip(2).map(position);
    // Two unmarked edges in a row were neighbours in the simple ring this one was built from.
    let marked = |k: usize| marks.is_none_or(|m| m.get(k).copied().unwrap_or(true));
    for (k, ((a, b), c)) in ring.iter().map(position).zip(next).zip(after).enumerate() {
        if !marked(k) && !marked(if k + 1 == n { 0 } else { k + 1 }) {
            continue;
        }
        if degenerate(a, b, c) {
            return Some((k, if k + 1 == n { 0 } else { k + 1 }));
        }
    }
    if let Some(found) = marks.and_then(|m| crossing_of_few(ring, m)) {
        return found;
    }
    grid.first_crossing(ring, marks)
}

/// Marked edges up to this many are tested against the others directly; more go through
/// the grid.
pub(super) const FEW_MARKED: usize = 32;

/// A pair of non-neighbouring edges with a marked one that touch (like
/// [`Grid::first_crossing`], which finds the same pairs), found without building the grid:
/// one pass rejects every edge outside the marked edges' bounding box. A fold marks only the
/// few edges it spliced, and filing the whole ring costs more than this pass. `None` when
/// more than [`FEW_MARKED`] edges are marked.
pub(super) fn crossing_of_few(ring: &[Point], marks: &[bool]) -> Option<Option<(usize, usize)>> {
    let n = ring.len();
    let marked = |k: usize| marks.get(k).copied().unwrap_or(true);
    let seg = |k: usize| {
        let a = ring.get(k).map_or(Vec2::ZERO, |p| p.position);
        let b = ring.get(if k + 1 >= n { 0 } else { k + 1 }).map_or(Vec2::ZERO, |p| p.position);
        (a, b)
    };
    let mut few = heapless::Vec::<(usize, Vec2, Vec2), FEW_MARKED>::new();
    let (mut lo, mut hi) =
        (Vec2::new(f32::INFINITY, f32::INFINITY), Vec2::new(f32::NEG_INFINITY, f32::NEG_INFINITY));
    for k in (0..n).filter(|&k| marked(k)) {
        let (a, b) = seg(k);
        few.push((k, a, b)).ok()?;
        lo = Vec2::new(lo.x.min(a.x).min(b.x), lo.y.min(a.y).min(b.y));
        hi = Vec2::new(hi.x.max(a.x).max(b.x), hi.y.max(a.y).max(b.y));
    }
    for t in 0..n {
        let (c, d) = seg(t);
        if c.x.max(d.x) < lo.x || c.x.min(d.x) > hi.x || c.y.max(d.y) < lo.y || c.y.min(d.y) > hi.y {
            continue;
        }
        let t_marked = marked(t);
        for &(k, a, b) in &few {
            let (lo_k, hi_k) = (k.min(t), k.max(t));
            let neighbours = hi_k == lo_k + 1 || (lo_k == 0 && hi_k + 1 == n);
            // A pair of marked edges is tested once, from its lower edge.
            if k == t || (t_marked && t < k) || neighbours {
                continue;
            }
            if segments_touch(a, b, c, d) {
                return Some(Some((lo_k, hi_k)));
            }
        }
    }
    Some(None)
}
