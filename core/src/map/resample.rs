//! Resampling rings to the map's point spacing (step 3 of a tick); a map that would overflow
//! is coarsened.

use super::report::ResampleReport;
use super::ring::{area2, check_new_edges, check_ring, push_ring, ring_ranges};
use super::{MAX_RINGS, MIN_RING_POINTS, Map, Point};
use crate::invariant;

/// Spacing increases (×1.25 each) tried when resampling would overfill the map.
const MAX_SPACING_ROUNDS: usize = 24;

/// Resampling keeps a ring as it was when the result would enclose less than this share of
/// its area.
const KEPT_AREA_SHARE: f32 = 0.5;

/// Resamples one ring into `out` as ring `r` (see [`Map::resample`]); `None` on overflow,
/// else the counts of inserted and merged points.
fn resample_ring<const N: usize>(
    out: &mut heapless::Vec<Point, N>,
    marks: &mut [bool; N],
    ring: &[Point],
    r: usize,
    spacing: f32,
) -> Option<(u32, u32)> {
    let (close, long) = (0.75 * spacing, 1.5 * spacing);
    let start = out.len();
    let (mut inserted, mut merged) = (0u32, 0u32);
    // Writes a point, marking its outgoing edge new or not.
    let push =
        |out: &mut heapless::Vec<Point, N>, marks: &mut [bool; N], p: Point, new: bool| -> Option<()> {
            out.push(p).ok()?;
            if let Some(m) = marks.get_mut(out.len() - 1) {
                *m = new;
            }
            Some(())
        };
    let mark_last = |out: &heapless::Vec<Point, N>, marks: &mut [bool; N]| {
        if let Some(m) = out.len().checked_sub(1).and_then(|k| marks.get_mut(k)) {
            *m = true;
        }
    };
    // Interpolated points between `a` (the last written) and `b`.
    let fill =
        |out: &mut heapless::Vec<Point, N>, marks: &mut [bool; N], a: Point, b: Point, inserted: &mut u32| {
            let d = a.position.distance(b.position);
            if d > long {
                let pieces = (d / spacing + 0.5) as usize;
                if pieces > N {
                    return None;
                }
                mark_last(out, marks);
                for k in 1..pieces {
                    let t = k as f32 / pieces as f32;
                    let position = a.position + (b.position - a.position) * t;
                    let observed_s = a.observed_s.min(b.observed_s);
                    push(
                        out,
                        marks,
                        Point {
                            position,
                            observed_s,
                            ring: r as u16,
                            zone: 0,
                            observed: false,
                            sigma_dm: a.sigma_dm.max(b.sigma_dm),
                        },
                        true,
                    )?;
                    *inserted += 1;
                }
            }
            Some(())
        };
    let mut points = ring.iter().map(|p| Point { ring: r as u16, ..*p });
    let mut pending = points.next()?;
    let mut pending_new = false;
    for q in points {
        if q.position.distance(pending.position) < close {
            if q.observed_s > pending.observed_s {
                pending = q;
                // The edge into the moved point is new too.
                if out.len() > start {
                    mark_last(out, marks);
                }
            }
            pending_new = true;
            merged += 1;
            continue;
        }
        if let Some(&last) = out.get(start..).and_then(|s| s.last()) {
            fill(out, marks, last, pending, &mut inserted)?;
        }
        push(out, marks, pending, pending_new)?;
        pending = q;
        pending_new = false;
    }
    if let Some(&last) = out.get(start..).and_then(|s| s.last()) {
        fill(out, marks, last, pending, &mut inserted)?;
    }
    push(out, marks, pending, pending_new)?;
    // Closing edge, back to the ring's first point.
    let (Some(&first), Some(&last)) = (out.get(start), out.last()) else { return None };
    if out.len() - start > MIN_RING_POINTS && last.position.distance(first.position) < close {
        out.pop();
        mark_last(out, marks);
        merged += 1;
    } else {
        fill(out, marks, last, first, &mut inserted)?;
    }
    // The first point may have moved by a merge: check the closing edge too.
    mark_last(out, marks);
    Some((inserted, merged))
}

impl<const N: usize> Map<N> {
    /// Resamples every ring to `map.point_spacing_m`: an edge longer than 1.5 spacings gets
    /// evenly spaced interpolated points (predicted, with the older neighbour's observation
    /// time), points closer than ¾ of a spacing merge (the more recently observed one stays):
    /// edges end up between ¾ and 1½ spacings, except where merging would break a ring.
    /// When the result would fill more than 7/8 of the capacity, the spacing is widened by
    /// ×1.25 steps until it fits, and `coarsened` says so. A ring that resampling would break
    /// is kept as it was (counted).
    pub fn resample(&mut self) -> ResampleReport {
        let limit = (N - N / 8).max(MIN_RING_POINTS * self.rings);
        let mut spacing = self.spacing_m;
        let mut report = ResampleReport { spacing_m: spacing, ..ResampleReport::default() };
        let ranges: heapless::Vec<(usize, usize), MAX_RINGS> =
            ring_ranges(&self.points).take(MAX_RINGS).collect();
        for round in 0..=MAX_SPACING_ROUNDS {
            let mut attempt =
                ResampleReport { spacing_m: spacing, coarsened: round > 0, ..ResampleReport::default() };
            self.scratch.clear();
            let mut fits = true;
            for (r, &(s, e)) in ranges.iter().enumerate() {
                let Some(ring) = self.points.get(s..e) else { continue };
                let start = self.scratch.len();
                let counts = resample_ring(&mut self.scratch, &mut self.grid.marks, ring, r, spacing);
                let Some((inserted, merged)) = counts else {
                    fits = false;
                    break;
                };
                let slice = invariant::slice(self.scratch.get(start..), "start was the scratch length");
                // A ring of a few points (a young fire seen at 30 m) would lose its shape to a
                // merge: a triangle whose two close corners merge is a sliver that no forecast
                // can grow again. Such a ring is kept as it is.
                let shape_kept = area2(slice) >= KEPT_AREA_SHARE * area2(ring);
                if shape_kept && check_new_edges(&mut self.grid, slice, start).is_ok() {
                    attempt.inserted += inserted;
                    attempt.merged += merged;
                } else {
                    self.scratch.truncate(start);
                    attempt.rings_kept += 1;
                    if !push_ring(&mut self.scratch, ring, r) {
                        fits = false;
                        break;
                    }
                }
            }
            if fits && self.scratch.len() <= limit {
                core::mem::swap(&mut self.points, &mut self.scratch);
                self.compute_zones();
                return attempt;
            }
            spacing *= 1.25;
            report = attempt;
        }
        self.scratch.clear();
        ResampleReport { abandoned: true, ..report }
    }

    /// Thins the map to at most `max_points` by keeping evenly spaced points of each ring;
    /// a ring that thinning would break keeps all its points. True when anything was thinned.
    pub(super) fn thin_to(&mut self, max_points: usize) -> bool {
        let len = self.points.len();
        if len <= max_points {
            return false;
        }
        let share = max_points.saturating_sub(MIN_RING_POINTS * self.rings);
        self.scratch.clear();
        let mut thinned = false;
        let ranges: heapless::Vec<(usize, usize), MAX_RINGS> =
            ring_ranges(&self.points).take(MAX_RINGS).collect();
        for (r, &(s, e)) in ranges.iter().enumerate() {
            let Some(ring) = self.points.get(s..e) else { continue };
            let n = ring.len();
            let keep = (n * share / len).max(MIN_RING_POINTS).min(n);
            let start = self.scratch.len();
            if keep < n {
                for k in 0..keep {
                    if let Some(p) = ring.get(k * n / keep) {
                        let pushed = self.scratch.push(Point { ring: r as u16, ..*p });
                        debug_assert!(pushed.is_ok(), "thinning writes fewer points than the map held");
                    }
                }
                let slice = invariant::slice(self.scratch.get(start..), "start was the scratch length");
                if check_ring(&mut self.grid, slice).is_ok() {
                    thinned = true;
                    continue;
                }
                self.scratch.truncate(start);
            }
            let pushed = push_ring(&mut self.scratch, ring, r);
            debug_assert!(pushed, "thinning writes no more points than the map held");
        }
        core::mem::swap(&mut self.points, &mut self.scratch);
        self.compute_zones();
        thinned
    }
}
