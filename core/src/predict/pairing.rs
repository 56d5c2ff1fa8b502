//! Training pairs: each observed point of a later front and its source on the front one span
//! earlier, found through a spatial hash of that front.

use super::{NIL, OBSERVED, Pair, Predictor};
use crate::config::Pairing;
use crate::geometry::Vec2;
use crate::map::FrameSum;
use crate::math;
use crate::nn;

pub(super) fn closest_on_segment(p: Vec2, a: Vec2, b: Vec2) -> Vec2 {
    let d = b - a;
    let len_sq = d.norm_sq();
    let t = if len_sq > 0.0 { ((p - a).dot(d) / len_sq).clamp(0.0, 1.0) } else { 0.0 };
    a + d * t
}

/// Where the ray `o + s·dir` (s ≥ 0) meets segment ab, if it does.
fn ray_hits_segment(o: Vec2, dir: Vec2, a: Vec2, b: Vec2) -> Option<Vec2> {
    let e = b - a;
    let denom = dir.cross(e);
    if denom == 0.0 {
        return None;
    }
    let w = a - o;
    let s = w.cross(e) / denom;
    let u = w.cross(dir) / denom;
    (s >= 0.0 && (0.0..=1.0).contains(&u)).then(|| o + dir * s)
}

impl<const N: usize, const S: usize, const P: usize> Predictor<N, S, P> {
    /// Files points `from..upto` of snapshot `slot` in the spatial hash and their rings' frames.
    pub(super) fn file_points(&mut self, slot: usize, from: usize, upto: usize) {
        for k in from..upto {
            let p = self.position(slot, k);
            let ring = self.ring_of(slot, k);
            if let Some(sum) = self.frames.get_mut(ring) {
                sum.add(p);
            }
            let b = Self::bucket(self.cell(p));
            if let (Some(head), Some(next)) = (self.heads.get_mut(b), self.next.get_mut(k)) {
                *next = *head;
                *head = k as u16;
            }
        }
    }

    /// Makes the training pair of point `k` of the later snapshot, if it is a target, kept by
    /// the stride, and has a source within reach.
    pub(super) fn pair_point(&mut self, later: usize, earlier: usize, k: usize) {
        let Some(snap) = self.history.get(later) else { return };
        if !self.is_target(snap, k) {
            return;
        }
        let Some(job) = self.job.as_mut() else { return };
        let take = job.candidate % job.stride == 0;
        job.candidate += 1;
        if !take || self.pairs.is_full() {
            return;
        }
        let every = self.holdback_every() as u32;
        self.pair_serial = self.pair_serial.wrapping_add(1);
        let held = self.pair_serial.is_multiple_of(every);
        let p = self.position(later, k);
        let source = match self.config.pairing {
            Pairing::Nearest => self.nearest_source(earlier, p),
            Pairing::Normal => {
                let (prev, next) = self.neighbours(later, k);
                let d = self.position(later, next) - self.position(later, prev);
                let len = d.norm();
                if len > 0.0 {
                    self.normal_source(earlier, p, Vec2::new(d.y, -d.x) * (1.0 / len))
                } else {
                    self.nearest_source(earlier, p)
                }
            }
        };
        let Some((mut source, vertex)) = source else { return };
        // The source's zone frame, before the disturbance: where the point really is.
        let Some(frame) = self.frames.get(self.ring_of(earlier, vertex)).map(FrameSum::frame) else { return };
        let observed = |slot: usize, k: usize| {
            self.history.get(slot).and_then(|s| s.flags.get(k)).is_some_and(|f| f & OBSERVED != 0)
        };
        if observed(later, k)
            && observed(earlier, vertex)
            && let Some(job) = self.job.as_mut()
        {
            let d = p.distance(source);
            job.reach_m = Some(job.reach_m.map_or(d, |r| r.max(d)));
        }
        let radius = self.config.training_disturbance_m;
        if radius > 0.0 {
            let r = radius * math::sqrt(nn::unit(&mut self.rng));
            let (s, c) = math::sin_cos(core::f32::consts::TAU * nn::unit(&mut self.rng));
            source = source + Vec2::new(c, s) * r;
        }
        let t_s = snap.t_s;
        let pair = Pair { input: frame.input(source), target: self.flying.target(source, p), t_s, held };
        let pushed = self.pairs.push(pair);
        debug_assert!(pushed.is_ok(), "a full set of pairs returned before the source was sought");
    }

    /// Earlier-front points within `pair_search_m` of `p`, by index.
    pub(super) fn candidates(&self, p: Vec2, mut f: impl FnMut(usize)) {
        let reach = (self.config.pair_search_m / self.cell_m) as i32 + 1;
        let (cx, cy) = self.cell(p);
        for dx in -reach..=reach {
            for dy in -reach..=reach {
                let mut t = self.heads.get(Self::bucket((cx.wrapping_add(dx), cy.wrapping_add(dy)))).copied();
                let mut guard = 0;
                while let Some(k) = t.filter(|&k| k != NIL && guard <= N) {
                    f(usize::from(k));
                    t = self.next.get(usize::from(k)).copied();
                    guard += 1;
                }
            }
        }
    }

    /// The filed front's vertex nearest `p` within `pair_search_m` (the lowest index among
    /// equals), searched one square ring of cells at a time outward from `p`'s cell. A vertex
    /// in a cell `r + 1` rings out is at least `r` cells from `p`, so the search ends once the
    /// best is nearer than that: on a front that moved a few cells, a few rings instead of
    /// all of them.
    pub(super) fn nearest_vertex(&self, earlier: usize, p: Vec2) -> Option<usize> {
        let reach_sq = self.config.pair_search_m * self.config.pair_search_m;
        let rings = (self.config.pair_search_m / self.cell_m) as i32 + 1;
        // Floored, so that `p` lies in its cell (filed vertices are never negative, so their
        // truncated cells are floored ones too).
        let (cx, cy) = (libm::floorf(p.x / self.cell_m) as i32, libm::floorf(p.y / self.cell_m) as i32);
        let mut best: Option<(f32, usize)> = None;
        for r in 0..=rings {
            for dx in -r..=r {
                // The ring's cells: whole columns at its two sides, top and bottom between.
                let side = dx == -r || dx == r;
                let mut dy = -r;
                while dy <= r {
                    let mut t =
                        self.heads.get(Self::bucket((cx.wrapping_add(dx), cy.wrapping_add(dy)))).copied();
                    let mut guard = 0;
                    while let Some(k) = t.filter(|&k| k != NIL && guard <= N) {
                        let k = usize::from(k);
                        let d = (self.position(earlier, k) - p).norm_sq();
                        if d <= reach_sq && best.is_none_or(|(bd, bk)| d < bd || (d == bd && k < bk)) {
                            best = Some((d, k));
                        }
                        t = self.next.get(k).copied();
                        guard += 1;
                    }
                    dy += if side || r == 0 { 1 } else { 2 * r };
                }
            }
            let bound = r as f32 * self.cell_m;
            if best.is_some_and(|(d, _)| d < bound * bound) {
                break;
            }
        }
        best.map(|(_, k)| k)
    }

    /// The point of the filed front (snapshot `earlier`) nearest `p` within
    /// `pair_search_m`, edges included, and the vertex it is at or next to.
    pub(super) fn nearest_source(&self, earlier: usize, p: Vec2) -> Option<(Vec2, usize)> {
        let k = self.nearest_vertex(earlier, p)?;
        // Refine onto the two edges at the nearest vertex.
        let (prev, next) = self.neighbours(earlier, k);
        let q = self.position(earlier, k);
        let mut out = q;
        let mut out_d = (q - p).norm_sq();
        for other in [prev, next] {
            let r = closest_on_segment(p, q, self.position(earlier, other));
            let d = (r - p).norm_sq();
            if d < out_d {
                out = r;
                out_d = d;
            }
        }
        Some((out, k))
    }

    /// The earlier front's crossing of the ray from `p` back along `-n` (outward normal `n`),
    /// searched on the edges at the candidate vertex most in line with the ray.
    fn normal_source(&self, earlier: usize, p: Vec2, n: Vec2) -> Option<(Vec2, usize)> {
        let reach = self.config.pair_search_m;
        let mut best: Option<(f32, usize)> = None;
        self.candidates(p, |k| {
            let d = p - self.position(earlier, k);
            let along = d.dot(n);
            let lateral = n.cross(d).abs();
            if along >= -1.0
                && d.norm_sq() <= reach * reach
                && best.is_none_or(|(b, bk)| lateral < b || (lateral == b && k < bk))
            {
                best = Some((lateral, k));
            }
        });
        let (_, k) = best?;
        let (prev, next) = self.neighbours(earlier, k);
        let q = self.position(earlier, k);
        for other in [prev, next] {
            if let Some(hit) = ray_hits_segment(p, -n, q, self.position(earlier, other))
                && hit.distance(p) <= reach
            {
                return Some((hit, k));
            }
        }
        Some((q, k))
    }
}
