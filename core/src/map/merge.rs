//! Rings that cross after an advance (two fires that met) become the outline of their union.

use super::report::AdvanceReport;
use super::ring::{check_ring, edges, push_ring, ring_ranges};
use super::{MAX_RINGS, Map, Point};
use crate::geometry::Vec2;
use crate::geometry::encloses;
use crate::geometry::segments_touch;
use crate::invariant;

/// Most crossings between two rings that a merge follows; rings that cross more often stay
/// apart (counted in [`AdvanceReport::merges_refused`]).
const MAX_CROSSINGS: usize = 64;

/// Where edge `edge[0]` of one ring properly crosses edge `edge[1]` of another, at the
/// fractions `param` along each.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Crossing {
    pub(super) edge: [usize; 2],
    pub(super) param: [f32; 2],
    pub(super) at: Vec2,
}

/// How two rings lie to each other.
#[derive(Debug, PartialEq)]
enum Overlap {
    /// Disjoint: nothing to do.
    Apart,
    /// Their edges cross properly (at the crossings [`overlap`] collected).
    Crossing,
    /// The first lies wholly inside the second.
    Inside,
    /// The second lies wholly inside the first.
    Contains,
    /// They touch without crossing, or cross more than [`MAX_CROSSINGS`] times.
    Refused,
}

/// How rings `a` and `b` lie to each other, their crossings in `crossings`. Only edges
/// inside both bounding boxes are compared; `near` holds the indices of `b`'s (`a.len() ·
/// near` segment tests at most).
fn overlap(
    a: &[Point],
    b: &[Point],
    near: &mut [u16],
    crossings: &mut heapless::Vec<Crossing, MAX_CROSSINGS>,
) -> Overlap {
    crossings.clear();
    let (Some((lo_a, hi_a)), Some((lo_b, hi_b))) = (bounds(a), bounds(b)) else { return Overlap::Apart };
    let lo = Vec2::new(lo_a.x.max(lo_b.x), lo_a.y.max(lo_b.y));
    let hi = Vec2::new(hi_a.x.min(hi_b.x), hi_a.y.min(hi_b.y));
    if lo.x > hi.x || lo.y > hi.y {
        return Overlap::Apart;
    }
    let in_box = |p: Vec2, q: Vec2| {
        p.x.max(q.x) >= lo.x && p.x.min(q.x) <= hi.x && p.y.max(q.y) >= lo.y && p.y.min(q.y) <= hi.y
    };
    let mut count = 0;
    for (j, (c, d)) in edges(b).enumerate() {
        if in_box(c.position, d.position)
            && let Some(slot) = near.get_mut(count)
        {
            *slot = j as u16;
            count += 1;
        }
    }
    let near = invariant::slice(near.get(..count), "count grew only while a slot of near was there");
    let at = |ring: &[Point], k: usize| ring.get(k).map_or(Vec2::ZERO, |p| p.position);
    for (i, (p, q)) in edges(a).enumerate() {
        let (p, q) = (p.position, q.position);
        if !in_box(p, q) {
            continue;
        }
        for &j in near {
            let j = usize::from(j);
            let (c, d) = (at(b, j), at(b, if j + 1 == b.len() { 0 } else { j + 1 }));
            if !segments_touch(p, q, c, d) {
                continue;
            }
            // A proper crossing: strictly inside both edges.
            let (u, v, w) = (q - p, d - c, c - p);
            let denom = u.cross(v);
            let (s, t) = (w.cross(v) / denom, w.cross(u) / denom);
            let proper = denom != 0.0 && s > 0.0 && s < 1.0 && t > 0.0 && t < 1.0;
            let crossing = Crossing { edge: [i, j], param: [s, t], at: p + u * s };
            if !proper || crossings.push(crossing).is_err() {
                return Overlap::Refused;
            }
        }
    }
    if !crossings.is_empty() {
        Overlap::Crossing
    } else if a.first().is_some_and(|p| contains(b, p.position)) {
        Overlap::Inside
    } else if b.first().is_some_and(|p| contains(a, p.position)) {
        Overlap::Contains
    } else {
        Overlap::Apart
    }
}

/// Lowest and highest corner of the points' bounding box.
fn bounds(ring: &[Point]) -> Option<(Vec2, Vec2)> {
    let first = ring.first()?.position;
    Some(ring.iter().fold((first, first), |(lo, hi), p| {
        let q = p.position;
        (Vec2::new(lo.x.min(q.x), lo.y.min(q.y)), Vec2::new(hi.x.max(q.x), hi.y.max(q.y)))
    }))
}

/// Whether `p` lies inside `ring`.
fn contains(ring: &[Point], p: Vec2) -> bool {
    encloses(edges(ring).map(|(a, b)| (a.position, b.position)), p)
}

/// Appends the outer outline of the union of two crossing counter-clockwise rings to `out`
/// as ring `r`: from the leftmost vertex (on the outline whatever the overlap), along one
/// ring until it crosses the other, then along that one, to the start. False when `out`
/// overflows or the walk does not close (which simple rings that cross properly cannot do).
fn union_outline<const N: usize>(
    out: &mut heapless::Vec<Point, N>,
    rings: [&[Point]; 2],
    crossings: &[Crossing],
    r: usize,
) -> bool {
    let key = |p: &Point| (p.position.x, p.position.y);
    let mut start = (0usize, 0usize);
    let mut best: Option<(f32, f32)> = None;
    for (w, ring) in rings.iter().enumerate() {
        for (k, p) in ring.iter().enumerate() {
            if best.is_none_or(|b| key(p) < b) {
                (start, best) = ((w, k), Some(key(p)));
            }
        }
    }
    let vertex = |w: usize, k: usize| rings.get(w).and_then(|ring| ring.get(k)).copied();
    let Some(first) = vertex(start.0, start.1) else { return false };
    if out.push(Point { ring: r as u16, ..first }).is_err() {
        return false;
    }
    let (mut w, mut e, mut t) = (start.0, start.1, 0.0f32);
    let steps = rings.iter().map(|ring| ring.len()).sum::<usize>() + 2 * crossings.len() + 2;
    for _ in 0..steps {
        let len = rings.get(w).map_or(0, |ring| ring.len());
        let next = crossings
            .iter()
            .filter(|c| c.edge.get(w) == Some(&e) && c.param.get(w).is_some_and(|&p| p > t))
            .min_by(|x, y| x.param.get(w).partial_cmp(&y.param.get(w)).unwrap_or(core::cmp::Ordering::Equal));
        if let Some(c) = next {
            let (Some(from), Some(to)) = (vertex(w, e), vertex(w, if e + 1 == len { 0 } else { e + 1 }))
            else {
                return false;
            };
            let point = Point {
                position: c.at,
                observed_s: from.observed_s.min(to.observed_s),
                ring: r as u16,
                zone: 0,
                observed: false,
                sigma_dm: from.sigma_dm.max(to.sigma_dm),
            };
            if out.push(point).is_err() {
                return false;
            }
            w = 1 - w;
            e = c.edge.get(w).copied().unwrap_or(0);
            t = c.param.get(w).copied().unwrap_or(0.0);
        } else {
            e = if e + 1 >= len { 0 } else { e + 1 };
            t = 0.0;
            if (w, e) == start {
                return true;
            }
            let Some(p) = vertex(w, e) else { return false };
            if out.push(Point { ring: r as u16, ..p }).is_err() {
                return false;
            }
        }
    }
    false
}

impl<const N: usize> Map<N> {
    /// Replaces each pair of crossing rings by the outline of their union and removes rings
    /// wholly inside another: every ring bounds burned ground, so a point of one ring inside
    /// another is no longer on the front. The union's holes (unburned islands) are dropped,
    /// as the map does not represent them. Points where the rings cross become predicted
    /// points, with the older observation time of the edge they lie on.
    pub(super) fn merge_rings(&mut self, report: &mut AdvanceReport) {
        let mut near = [0u16; N];
        let mut crossings = heapless::Vec::<Crossing, MAX_CROSSINGS>::new();
        for _ in 0..MAX_RINGS {
            let ranges: heapless::Vec<(usize, usize), MAX_RINGS> =
                ring_ranges(&self.points).take(MAX_RINGS).collect();
            let mut changed = false;
            // Counted from the last pass only: earlier passes meet the same pairs again.
            let mut refused = 0;
            'pairs: for (i, &(sa, ea)) in ranges.iter().enumerate() {
                for &(sb, eb) in ranges.iter().skip(i + 1) {
                    let (Some(a), Some(b)) = (self.points.get(sa..ea), self.points.get(sb..eb)) else {
                        continue;
                    };
                    // The ring dropped, and the one that becomes the union with it.
                    let (drop, union) = match overlap(a, b, &mut near, &mut crossings) {
                        Overlap::Apart => continue,
                        Overlap::Refused => {
                            refused += 1;
                            continue;
                        }
                        Overlap::Inside => (sa, None),
                        Overlap::Contains => (sb, None),
                        Overlap::Crossing => (sb, Some((sa, crossings.as_slice()))),
                    };
                    if self.rebuild(&ranges, drop, union) {
                        if union.is_some() {
                            report.rings_merged += 1;
                        } else {
                            report.rings_inside_removed += 1;
                        }
                        changed = true;
                        break 'pairs;
                    }
                    refused += 1;
                }
            }
            if !changed {
                report.merges_refused += refused;
                return;
            }
        }
    }

    /// Rebuilds the map without the ring starting at `drop`; with `union`, the ring starting
    /// at `union.0` becomes the outline of its union with the dropped one (their crossings
    /// `union.1`). False, and the map unchanged, when the union does not fit or is not a
    /// simple counter-clockwise ring.
    fn rebuild(
        &mut self,
        ranges: &[(usize, usize)],
        drop: usize,
        union: Option<(usize, &[Crossing])>,
    ) -> bool {
        // `with` and `drop` are starts of `ranges`, the ring ranges of these points.
        let ring_at = |start: usize| {
            let ring = ranges.iter().find(|r| r.0 == start).and_then(|&(s, e)| self.points.get(s..e));
            invariant::slice(ring, "a ring is asked for by the start of one of its ranges")
        };
        self.scratch.clear();
        for (out, &(s, e)) in ranges.iter().filter(|r| r.0 != drop).enumerate() {
            let start = self.scratch.len();
            let ok = match union {
                Some((with, crossings)) if s == with => {
                    union_outline(&mut self.scratch, [ring_at(with), ring_at(drop)], crossings, out)
                        && check_ring(
                            &mut self.grid,
                            invariant::slice(self.scratch.get(start..), "start was the scratch length"),
                        )
                        .is_ok()
                }
                _ => push_ring(
                    &mut self.scratch,
                    invariant::slice(self.points.get(s..e), "s..e is a ring range of these points"),
                    out,
                ),
            };
            if !ok {
                self.scratch.clear();
                return false;
            }
        }
        core::mem::swap(&mut self.points, &mut self.scratch);
        true
    }
}
