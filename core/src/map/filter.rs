//! The belief as a filter over noisy sightings (`map.observation_sigma_m` above 0).

use super::fold::Sink;
use super::report::FoldReport;
use super::ring::distance_to_path;
use super::{Point, sigma_dm};
use crate::config::MapConfig;
use crate::geometry::Vec2;

/// The map as a filter over noisy sightings (`map.observation_sigma_m` above 0).
///
/// A belief point holds a position estimate and its uncertainty σ across the front, which
/// grows by `growth_m_s` every second it goes unobserved. A frame that sees a line through a
/// stretch of belief updates the stretch's points in place: each sighted point goes to the
/// nearest of them, if within three deviations across the front; a point's measurement `z` is
/// the offset along its normal of the mean of the `k` sighted points given to it and to its
/// `pool` neighbours on either side (a line's position is measured over about σₒ of front: a
/// noisy point alone says little), of variance σₒ²/k. It moves by the gain
/// `K = σ² / (σ² + σₒ²/k)` times `z`, at most half way to its nearer neighbour (a larger
/// move can fold the ring; the next frames finish it), and its variance becomes `(1 − K) σ²`.
/// A `z` beyond three deviations of the two means the belief is further off than it allowed
/// for (a missed prediction): σ² is raised to `z² − σₒ²/k` first, so the belief catches up
/// instead of creeping. Only the offset across the front is measured: a sighted point says the
/// line passes there, not which belief point it is. The belief keeps its points and their
/// order, so a jittered frame neither scrambles a ring nor is refused as self-crossing, and a
/// stretch seen over many frames converges on their mean. Pooling positions flattens a curved
/// front by about w²/(6r) for a window of half-width w on a radius r: 2.7 m for σₒ = 100 m
/// (w = 90 m) on a 500 m fire.
///
/// Sightings that mostly lie beyond the gate (the belief is far off) are spliced in as exact
/// ones are, as the means of runs of `2·pool + 1` points, each with σ = σₒ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Filter {
    /// σₒ: a sighted point's standard deviation across the front, m.
    pub(super) sigma_m: f32,
    /// Growth of an unobserved point's σ, m/s.
    pub(super) growth_m_s: f32,
    /// Neighbours on either side whose sightings a point's measurement pools, and over which
    /// spliced sightings are smoothed: about σₒ along the front.
    pub(super) pool: usize,
}

/// Deviations across the front within which a sighted point updates the belief.
const GATE_SIGMAS: f32 = 3.0;

/// Rings of fewer than this many pooling windows of points are replaced by their sightings,
/// not filtered.
const YOUNG_RING_WINDOWS: usize = 4;

/// Longest stretch (or whole ring) a sighting updates in place; a longer one is replaced.
const MAX_FILTERED_RUN: usize = 256;

/// Most neighbours on either side a point's measurement pools.
const MAX_POOL: usize = 8;

impl Filter {
    pub(super) fn new(config: &MapConfig) -> Option<Self> {
        let pool = libm::roundf(config.observation_sigma_m / config.point_spacing_m) as usize;
        (config.observation_sigma_m > 0.0).then_some(Self {
            sigma_m: config.observation_sigma_m,
            growth_m_s: config.uncertainty_growth_m_s,
            pool: pool.min(MAX_POOL),
        })
    }

    /// A point's σ at `now_s`, m.
    pub(super) fn sigma_at(&self, p: &Point, now_s: f32) -> f32 {
        p.sigma_m() + self.growth_m_s * (now_s - p.observed_s).max(0.0)
    }

    /// Updates the `run` belief points after index `i` of `ring` (inside the footprint) from
    /// the `sighted` points and writes the stretch to `sink`. False, with nothing written, when
    /// the stretch is longer than [`MAX_FILTERED_RUN`], its ring young (fewer than
    /// [`YOUNG_RING_WINDOWS`] pooling windows of points), fewer than half the sighted points lie
    /// within the gate of the path from outside point `i` to outside point `i + run + 1`, or
    /// their mean offset lies beyond three deviations of the stretch's: the caller then
    /// splices the sightings in instead.
    pub(super) fn update_run<const N: usize, I: Iterator<Item = Vec2>>(
        &self,
        sink: &mut Sink<'_, N>,
        ring: &[Point],
        i: usize,
        run: usize,
        sighted: impl Fn() -> I,
        report: &mut FoldReport,
    ) -> bool {
        let n = ring.len();
        // A young ring, a few pooling windows round, has no front to filter along: its
        // sightings replace it (smoothed), as exact ones do.
        if run == 0 || run > MAX_FILTERED_RUN || n < YOUNG_RING_WINDOWS * (2 * self.pool + 1) {
            return false;
        }
        let now_s = sink.now_s;
        let at = |k: usize| ring.get(k % n);
        let r2 = self.sigma_m * self.sigma_m;
        let sigma = |d: usize| at(i + d).map_or(0.0, |p| self.sigma_at(p, now_s));
        let gate = |s: f32| GATE_SIGMAS * libm::sqrtf(s * s + r2);
        let widest = (1..=run).map(sigma).fold(0.0, f32::max);
        // Unit normal of stretch point d (1..=run), from its neighbours `pool` away (a noisy
        // ring's next neighbours give a jittered normal).
        let reach = self.pool.clamp(1, n.saturating_sub(1) / 2).max(1);
        let normal = |d: usize| {
            let (prev, next) = (at(i + d + n - reach)?, at(i + d + reach)?);
            let along = next.position - prev.position;
            let length = along.norm();
            (length > 0.0).then(|| Vec2::new(-along.y, along.x) * (1.0 / length))
        };
        // Per stretch point: the sum of its sighted points' offsets from it, and their count.
        let mut sums = [Vec2::ZERO; MAX_FILTERED_RUN];
        let mut counts = [0u16; MAX_FILTERED_RUN];
        let (mut within, mut total) = (0usize, 0usize);
        for p in sighted() {
            total += 1;
            within += usize::from(distance_to_path(p, ring, i, run + 1) <= gate(widest));
            // The nearest of the stretch and its two outside points; those take nothing.
            let mut nearest = (f32::INFINITY, 0usize);
            for d in 0..=run + 1 {
                if let Some(q) = at(i + d) {
                    let d2 = (p - q.position).norm_sq();
                    if d2 < nearest.0 {
                        nearest = (d2, d);
                    }
                }
            }
            let d = nearest.1;
            let (Some(b), Some(normal)) = (at(i + d), normal(d)) else { continue };
            let across = (p - b.position).dot(normal);
            if d == 0 || d > run || across.abs() > gate(sigma(d)) {
                continue;
            }
            if let (Some(s), Some(c)) = (sums.get_mut(d - 1), counts.get_mut(d - 1)) {
                *s = *s + (p - b.position);
                *c = c.saturating_add(1);
            }
        }
        if total == 0 || 2 * within < total {
            return false;
        }
        // The whole stretch's mean offset, against what its points' and the sightings'
        // deviations allow: a stretch the line has left behind (the belief stuck, or far
        // off) is replaced by the sightings, as exact ones replace it, not crept after.
        let (mut offset_sum, mut offset_count, mut variance_sum, mut points) = (0.0f32, 0u32, 0.0f32, 0u32);
        for d in 1..=run {
            let (Some(b), Some(normal)) = (at(i + d), normal(d)) else { continue };
            let (Some(&s), Some(&c)) = (sums.get(d - 1), counts.get(d - 1)) else { continue };
            if c > 0 {
                offset_sum += s.dot(normal);
                offset_count += u32::from(c);
                let sigma = self.sigma_at(b, now_s);
                variance_sum += sigma * sigma;
                points += 1;
            }
        }
        if offset_count > 0 && points > 0 {
            let mean = offset_sum / offset_count as f32;
            let variance = variance_sum / points as f32 + r2 / offset_count as f32;
            if mean * mean > GATE_SIGMAS * GATE_SIGMAS * variance {
                return false;
            }
        }
        // The mean offset of the stretch's predicted points: what the prediction missed.
        let (mut missed_sum, mut missed_count) = (0.0f32, 0u32);
        for d in 1..=run {
            let Some(b) = at(i + d) else { continue };
            let mut estimate = *b;
            let pooled = d.saturating_sub(self.pool).max(1)..=(d + self.pool).min(run);
            let (mut sum, mut k) = (Vec2::ZERO, 0u32);
            for e in pooled {
                let (Some(&s), Some(&c), Some(q)) = (sums.get(e - 1), counts.get(e - 1), at(i + e)) else {
                    continue;
                };
                // Offsets from this point: the sighted line's mean position near it.
                sum = sum + s + (q.position - b.position) * f32::from(c);
                k += u32::from(c);
            }
            if let (Some(normal), true) = (normal(d), k > 0) {
                let z = sum.dot(normal) / k as f32;
                let s = sigma(d);
                let rk = r2 / k as f32;
                let mut p2 = s * s;
                if z * z > GATE_SIGMAS * GATE_SIGMAS * (p2 + rk) {
                    p2 = z * z - rk;
                }
                let gain = if p2 + rk > 0.0 { p2 / (p2 + rk) } else { 1.0 };
                // At most half way to the nearer neighbour in one frame: a larger move can
                // fold the ring over itself, and the next frames complete it.
                let room = match (at(i + d + n - 1), at(i + d + 1)) {
                    (Some(p), Some(q)) => {
                        0.5 * p.position.distance(b.position).min(q.position.distance(b.position))
                    }
                    _ => 0.0,
                };
                estimate.position = b.position + normal * (gain * z).clamp(-room, room);
                estimate.sigma_dm = sigma_dm(libm::sqrtf((1.0 - gain) * p2));
                estimate.observed_s = now_s;
                estimate.observed = true;
                if !b.observed {
                    missed_sum += z;
                    missed_count += 1;
                }
                report.points_updated += 1;
            }
            sink.estimate(estimate);
        }
        if missed_count > 0 {
            // The mean over the stretch: each point's own offset is mostly the sighting's noise.
            let d = (missed_sum / missed_count as f32).abs();
            report.disagreement_sum_m += d * missed_count as f32;
            report.disagreement_max_m = report.disagreement_max_m.max(d);
            report.disagreement_count += missed_count;
        }
        true
    }

    /// Writes the `run` belief points after index `i` of `ring` to `sink` unchanged: called
    /// when the frame reported a point (inside the footprint or, moved by its noise, outside
    /// it) but none in this stretch. A noisy frame that saw fire elsewhere is no proof that the
    /// stretch has gone, and cutting it across would take burned ground out of the belief; a
    /// frame that reported nothing leaves it to the footprint's ground, as exact sightings do.
    pub(super) fn keep_run<const N: usize>(sink: &mut Sink<'_, N>, ring: &[Point], i: usize, run: usize) {
        let n = ring.len().max(1);
        for d in 1..=run {
            if let Some(p) = ring.get((i + d) % n) {
                sink.estimate(*p);
            }
        }
    }
}
