//! The belief as a filter over noisy sightings (`map.observation_sigma_m` above 0).

use super::report::FoldReport;
use super::ring::distance_to_path;
use super::sink::Sink;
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
        let stretch = Stretch {
            filter: self,
            ring,
            i,
            run,
            now_s: sink.now_s,
            r2: self.sigma_m * self.sigma_m,
            reach: self.pool.clamp(1, n.saturating_sub(1) / 2).max(1),
        };
        let mut sums = Sums { offset: [Vec2::ZERO; MAX_FILTERED_RUN], count: [0; MAX_FILTERED_RUN] };
        if !stretch.gather(sighted(), &mut sums) || !stretch.mean_within_gate(&sums) {
            return false;
        }
        stretch.write(sink, &sums, report);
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

/// A stretch one sighting updates: the `run` belief points after outside point `i` of
/// `ring`, at the fold's time.
struct Stretch<'r> {
    filter: &'r Filter,
    ring: &'r [Point],
    i: usize,
    run: usize,
    now_s: f32,
    /// σₒ², m².
    r2: f32,
    /// How far along the ring a stretch point's normal reaches on either side.
    reach: usize,
}

/// Per stretch point: the sum of the offsets of the sighted points given to it, and their
/// count.
struct Sums {
    offset: [Vec2; MAX_FILTERED_RUN],
    count: [u16; MAX_FILTERED_RUN],
}

impl Stretch<'_> {
    /// Point `k` of the ring, wrapping round it.
    fn at(&self, k: usize) -> Option<&Point> {
        self.ring.get(k.checked_rem(self.ring.len())?)
    }

    /// Stretch point `d`'s σ now, m (0 where there is none).
    fn sigma(&self, d: usize) -> f32 {
        self.at(self.i + d).map_or(0.0, |p| self.filter.sigma_at(p, self.now_s))
    }

    /// The gate across the front for a point of deviation `s`: three deviations of it and a
    /// sighting together, m.
    fn gate(&self, s: f32) -> f32 {
        GATE_SIGMAS * libm::sqrtf(s * s + self.r2)
    }

    /// Unit normal of stretch point `d` (1..=run), from its neighbours `reach` away (a noisy
    /// ring's next neighbours give a jittered normal).
    fn normal(&self, d: usize) -> Option<Vec2> {
        let n = self.ring.len();
        let (prev, next) = (self.at(self.i + d + n - self.reach)?, self.at(self.i + d + self.reach)?);
        let along = next.position - prev.position;
        let length = along.norm();
        (length > 0.0).then(|| Vec2::new(-along.y, along.x) * (1.0 / length))
    }

    /// Gives each sighted point to the nearest stretch point, if within the gate across the
    /// front there, into `sums`. False when there are none, or fewer than half lie within the
    /// gate of the stretch's path.
    fn gather(&self, sighted: impl Iterator<Item = Vec2>, sums: &mut Sums) -> bool {
        let (i, run) = (self.i, self.run);
        let widest = (1..=run).map(|d| self.sigma(d)).fold(0.0, f32::max);
        let (mut within, mut total) = (0usize, 0usize);
        for p in sighted {
            total += 1;
            within += usize::from(distance_to_path(p, self.ring, i, run + 1) <= self.gate(widest));
            // The nearest of the stretch and its two outside points; those take nothing.
            let mut nearest = (f32::INFINITY, 0usize);
            for d in 0..=run + 1 {
                if let Some(q) = self.at(i + d) {
                    let d2 = (p - q.position).norm_sq();
                    if d2 < nearest.0 {
                        nearest = (d2, d);
                    }
                }
            }
            let d = nearest.1;
            let (Some(b), Some(normal)) = (self.at(i + d), self.normal(d)) else { continue };
            let across = (p - b.position).dot(normal);
            if d == 0 || d > run || across.abs() > self.gate(self.sigma(d)) {
                continue;
            }
            if let (Some(s), Some(c)) = (sums.offset.get_mut(d - 1), sums.count.get_mut(d - 1)) {
                *s = *s + (p - b.position);
                *c = c.saturating_add(1);
            }
        }
        total > 0 && 2 * within >= total
    }

    /// Whether the whole stretch's mean offset lies within three deviations of what its
    /// points' and the sightings' deviations allow: a stretch the line has left behind (the
    /// belief stuck, or far off) is replaced by the sightings, as exact ones replace it, not
    /// crept after.
    fn mean_within_gate(&self, sums: &Sums) -> bool {
        let (mut offset_sum, mut offset_count, mut variance_sum, mut points) = (0.0f32, 0u32, 0.0f32, 0u32);
        for d in 1..=self.run {
            let (Some(b), Some(normal)) = (self.at(self.i + d), self.normal(d)) else { continue };
            let (Some(&s), Some(&c)) = (sums.offset.get(d - 1), sums.count.get(d - 1)) else { continue };
            if c > 0 {
                offset_sum += s.dot(normal);
                offset_count += u32::from(c);
                let sigma = self.filter.sigma_at(b, self.now_s);
                variance_sum += sigma * sigma;
                points += 1;
            }
        }
        if offset_count > 0 && points > 0 {
            let mean = offset_sum / offset_count as f32;
            let variance = variance_sum / points as f32 + self.r2 / offset_count as f32;
            if mean * mean > GATE_SIGMAS * GATE_SIGMAS * variance {
                return false;
            }
        }
        true
    }

    /// Writes every stretch point to `sink`, each updated from the sightings pooled around it
    /// ([`Stretch::update`]), and adds what the prediction missed to the report.
    fn write<const N: usize>(&self, sink: &mut Sink<'_, N>, sums: &Sums, report: &mut FoldReport) {
        // The mean offset of the stretch's predicted points: what the prediction missed.
        let (mut missed_sum, mut missed_count) = (0.0f32, 0u32);
        for d in 1..=self.run {
            let Some(b) = self.at(self.i + d) else { continue };
            let estimate = match self.update(d, b, sums) {
                Some((estimate, z)) => {
                    if !b.observed {
                        missed_sum += z;
                        missed_count += 1;
                    }
                    report.points_updated += 1;
                    estimate
                }
                None => *b,
            };
            sink.estimate(estimate);
        }
        if missed_count > 0 {
            // The mean over the stretch: each point's own offset is mostly the sighting's noise.
            let d = (missed_sum / missed_count as f32).abs();
            report.disagreement_sum_m += d * missed_count as f32;
            report.disagreement_max_m = report.disagreement_max_m.max(d);
            report.disagreement_count += missed_count;
        }
    }

    /// Stretch point `d` (`b`) moved along its normal by the gain times its measurement `z`,
    /// the offset of the sightings pooled over it and its `pool` neighbours on either side,
    /// with its shrunk σ; and `z`. `None` where no sighting was pooled (or it has no normal).
    fn update(&self, d: usize, b: &Point, sums: &Sums) -> Option<(Point, f32)> {
        let pool = self.filter.pool;
        let pooled = d.saturating_sub(pool).max(1)..=(d + pool).min(self.run);
        let (mut sum, mut k) = (Vec2::ZERO, 0u32);
        for e in pooled {
            let (Some(&s), Some(&c), Some(q)) =
                (sums.offset.get(e - 1), sums.count.get(e - 1), self.at(self.i + e))
            else {
                continue;
            };
            // Offsets from this point: the sighted line's mean position near it.
            sum = sum + s + (q.position - b.position) * f32::from(c);
            k += u32::from(c);
        }
        let (Some(normal), true) = (self.normal(d), k > 0) else { return None };
        let z = sum.dot(normal) / k as f32;
        let s = self.sigma(d);
        let rk = self.r2 / k as f32;
        let mut p2 = s * s;
        if z * z > GATE_SIGMAS * GATE_SIGMAS * (p2 + rk) {
            p2 = z * z - rk;
        }
        let gain = if p2 + rk > 0.0 { p2 / (p2 + rk) } else { 1.0 };
        // At most half way to the nearer neighbour in one frame: a larger move can fold the
        // ring over itself, and the next frames complete it.
        let n = self.ring.len();
        let room = match (self.at(self.i + d + n - 1), self.at(self.i + d + 1)) {
            (Some(p), Some(q)) => 0.5 * p.position.distance(b.position).min(q.position.distance(b.position)),
            _ => 0.0,
        };
        let mut estimate = *b;
        estimate.position = b.position + normal * (gain * z).clamp(-room, room);
        estimate.sigma_dm = sigma_dm(libm::sqrtf((1.0 - gain) * p2));
        estimate.observed_s = self.now_s;
        estimate.observed = true;
        Some((estimate, z))
    }
}
