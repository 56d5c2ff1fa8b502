//! Advancing the belief with a forecast (step 2 of a tick), and undoing the moves that would
//! make a ring cross itself.

use super::forecast::{Forecast, Frame};
use super::report::AdvanceReport;
use super::ring::{area2, ring_problem, ring_problems, ring_ranges};
use super::{Error, MAX_RINGS, Map, Point};
use crate::geometry::Vec2;
use crate::invariant;

/// Why `points[s..e]` is in range: `s..e` came from `ring_ranges` over these points, whose
/// count an advance does not change.
const A_RING_RANGE: &str = "s..e is a ring range of these points";

/// Why `scratch[s..e]` is in range: an advance copies the points into `scratch` before it
/// moves any, and neither changes length after.
const SCRATCH_IS_THE_COPY: &str = "scratch is the points' copy from before the advance";

/// Crossing repairs tried per ring after an advance before the ring keeps its old positions.
const MAX_REPAIR_ROUNDS: usize = 8;

/// The unit outward normal of the counter-clockwise `ring` at its point `i`, across the chord
/// of its two neighbours (zero where they coincide: the point then stays).
fn outward_normal(ring: &[Point], i: usize) -> Vec2 {
    let n = ring.len();
    let at = |k: usize| ring.get(k % n.max(1)).map_or(Vec2::ZERO, |p| p.position);
    let chord = at(i + 1) - at(i + n.saturating_sub(1));
    let len = chord.norm();
    if len > 0.0 { Vec2::new(chord.y, -chord.x) * (1.0 / len) } else { Vec2::ZERO }
}

impl<const N: usize> Map<N> {
    /// Advances the belief to `now_s` with `forecast` (§2.4). Each point whose position refers
    /// to an earlier time `t` (its observation, or the last advance) moves by the fraction
    /// `(now_s − t) / span` of its forecast displacement: called every Δk, a point's motion over
    /// one span is the mean of the Δp/Δk sub-predictions made along its way. A point moves
    /// only along its ring's outward normal (from its neighbours before the advance), by its
    /// forecast's component along it: a front advances across itself, and a displacement
    /// along it only slides points past their neighbours, which folds the ring into the
    /// sawtooth a repair cannot undo. A point whose component is inward, or whose move is so
    /// far that its distance overflows, stays where it is (burned ground stays burned). Points
    /// observed at `now_s` keep their observed position, and a move that would make its ring
    /// cross itself or turn it inside out is undone. Every point not observed at `now_s` is
    /// marked predicted.
    ///
    /// # Errors
    /// [`Error::NonFiniteTime`], [`Error::TimeWentBackwards`] (before the last advance),
    /// [`Error::BadSpan`]. The map is unchanged on error.
    pub fn advance<F: Forecast + ?Sized>(
        &mut self,
        forecast: &F,
        now_s: f32,
    ) -> Result<AdvanceReport, Error> {
        if !now_s.is_finite() {
            return Err(Error::NonFiniteTime);
        }
        if now_s < self.advanced_s {
            return Err(Error::TimeWentBackwards);
        }
        let span = forecast.span_s();
        if !(span.is_finite() && span > 0.0) {
            return Err(Error::BadSpan);
        }
        let mut report = AdvanceReport::default();
        self.scratch.clear();
        let copied = self.scratch.extend_from_slice(&self.points);
        debug_assert!(copied.is_ok(), "the scratch buffer has the points' capacity");
        self.move_points(forecast, span, now_s, &mut report);
        // Undo moves that made a ring cross itself; the old rings were simple.
        let ranges: heapless::Vec<(usize, usize), MAX_RINGS> =
            ring_ranges(&self.points).take(MAX_RINGS).collect();
        for &(s, e) in &ranges {
            self.repair_ring(s, e, &mut report);
        }
        self.merge_rings(&mut report);
        self.advanced_s = now_s;
        self.compute_zones();
        Ok(report)
    }

    /// Moves every point not observed at `now_s` by its share of `forecast`'s displacement
    /// across its ring (see [`Map::advance`]), zone by zone; `scratch` holds the rings as they
    /// were.
    fn move_points<F: Forecast + ?Sized>(
        &mut self,
        forecast: &F,
        span: f32,
        now_s: f32,
        report: &mut AdvanceReport,
    ) {
        let since = self.advanced_s;
        // Where the zone starts in the points (and in `scratch`, their copy).
        let mut a = 0;
        for zone in self.points.chunk_by_mut(|p, q| (p.ring, p.zone) == (q.ring, q.zone)) {
            let b = a + zone.len();
            let frame = Frame::of(zone.iter().map(|p| p.position));
            let centre = frame.centre;
            // The ring before the advance, for its normals.
            let ring = invariant::slice(self.scratch.get(a..b), SCRATCH_IS_THE_COPY);
            for (c, chunk) in zone.chunks_mut(crate::nn::LANES).enumerate() {
                let mut buf = [Vec2::ZERO; crate::nn::LANES];
                let mut from = [0.0f32; crate::nn::LANES];
                let mut count = 0;
                for p in chunk.iter() {
                    let t = p.observed_s.max(since);
                    if t < now_s
                        && let (Some(slot), Some(f)) = (buf.get_mut(count), from.get_mut(count))
                    {
                        *slot = p.position;
                        *f = t;
                        count += 1;
                    }
                }
                let batch =
                    invariant::slice_mut(buf.get_mut(..count), "count grew only while a slot was there");
                forecast.forecast_batch(&frame, batch);
                let mut k = 0;
                for (j, p) in chunk.iter_mut().enumerate() {
                    let t = p.observed_s.max(since);
                    if t >= now_s {
                        continue;
                    }
                    p.observed = false;
                    let (Some(&q), Some(&t0)) = (buf.get(k), from.get(k)) else { continue };
                    k += 1;
                    let outward = outward_normal(ring, c * crate::nn::LANES + j);
                    let along = (q - p.position).dot(outward);
                    let moved = p.position + outward * (along * ((now_s - t0) / span));
                    // A move so far that its squared distance overflows is refused like a
                    // non-finite one: every distance the cost takes to it would be infinite.
                    if along >= 0.0 && (moved - centre).norm_sq().is_finite() {
                        if moved != p.position {
                            report.moved += 1;
                        }
                        p.position = moved;
                    } else {
                        report.held += 1;
                    }
                }
            }
            a = b;
        }
    }

    /// Undoes the moves that made ring `s..e` cross itself or turn inside out: the points
    /// around each crossing first, then every crossing at once, then the whole ring (frozen).
    fn repair_ring(&mut self, s: usize, e: usize, report: &mut AdvanceReport) {
        let n = e - s;
        // A ring none of whose points moved is the simple, counter-clockwise ring it was.
        let now = invariant::slice(self.points.get(s..e), A_RING_RANGE);
        let old = invariant::slice(self.scratch.get(s..e), SCRATCH_IS_THE_COPY);
        if now.iter().zip(old).all(|(p, q)| p.position == q.position) {
            return;
        }
        let mut fixed = false;
        for _ in 0..MAX_REPAIR_ROUNDS {
            let ring = invariant::slice(self.points.get(s..e), A_RING_RANGE);
            match ring_problem(&mut self.grid, ring) {
                None => {
                    fixed = true;
                    break;
                }
                Some((i, j)) => {
                    for k in [i, (i + 1) % n, j, (j + 1) % n] {
                        if let (Some(p), Some(old)) = (self.points.get_mut(s + k), self.scratch.get(s + k))
                            && p.position != old.position
                        {
                            p.position = old.position;
                            report.reverted += 1;
                        }
                    }
                }
            }
        }
        // More crossings than the rounds above repair one at a time (a bay closing): every
        // crossing of a round at once, before the ring is given up and frozen.
        if !fixed {
            fixed = self.revert_every_crossing(s, e, report);
        }
        // A simple ring can still turn inside out (a sliver's vertex moved across the
        // opposite edge): that ring keeps its old, counter-clockwise positions too.
        let ring = invariant::slice(self.points.get(s..e), A_RING_RANGE);
        let inside_out = area2(ring) <= 0.0;
        if inside_out || !fixed {
            let now = invariant::slice_mut(self.points.get_mut(s..e), A_RING_RANGE);
            let old = invariant::slice(self.scratch.get(s..e), SCRATCH_IS_THE_COPY);
            for (p, old) in now.iter_mut().zip(old) {
                p.position = old.position;
            }
            report.rings_frozen += 1;
        }
    }

    /// Reverts, round by round, both ends of every edge of the ring at `s..e` that crosses
    /// another and the points around every degenerate vertex, all of a round at once, to
    /// their positions before the advance. True when the ring ends simple.
    pub(super) fn revert_every_crossing(&mut self, s: usize, e: usize, report: &mut AdvanceReport) -> bool {
        let mut flags = [false; N];
        for _ in 0..MAX_REPAIR_ROUNDS {
            let ring = invariant::slice(self.points.get(s..e), A_RING_RANGE);
            let flags = invariant::slice_mut(flags.get_mut(..ring.len()), "a ring has at most N points");
            flags.fill(false);
            if !ring_problems(&mut self.grid, ring, flags) {
                return true;
            }
            let now = invariant::slice_mut(self.points.get_mut(s..e), A_RING_RANGE);
            let old = invariant::slice(self.scratch.get(s..e), SCRATCH_IS_THE_COPY);
            for ((p, old), _) in now.iter_mut().zip(old).zip(flags.iter()).filter(|(_, f)| **f) {
                if p.position != old.position {
                    p.position = old.position;
                    report.reverted += 1;
                }
            }
        }
        ring_problem(&mut self.grid, invariant::slice(self.points.get(s..e), A_RING_RANGE)).is_none()
    }
}
