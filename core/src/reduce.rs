//! Vertex-based fire-line feature extraction, VFL-FE (dissertation chapter 5): keeps the
//! points that carry a ring's shape, so the planner's work stays within the on-board budget.
//!
//! Per ring, in order:
//! 1. cut the ordered points into short lines of equal point count (`S` in all, shared among
//!    rings by their point counts) and keep every short line's end points (§5.1, first step);
//! 2. keep an interior point where the slopes on its two sides have opposite signs (eq 45–49),
//!    slopes taken in the frame of its short line's chord (eq 46): the point is then a turning
//!    point of the line about the chord, which is what "the local limit of a short line" means.
//!    In the ground frame eq 49 misses corners whose two edges happen to slope the same way.
//!    The test compares signs of products of differences: no division, no division by zero;
//! 3. drop a point kept by step 2 when it lies within the footprint's short half-side of the
//!    line joining its kept neighbours: the camera sees it anyway when the UAV flies that line
//!    (§5.1, Figure 67).
//!
//! Work: `O(points)`, one pass; no allocation.

use crate::cost::Target;
use crate::geometry::{Vec2, distance_to_segment};

/// What one reduction did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Report {
    /// Points in.
    pub input: u32,
    /// Points out.
    pub output: u32,
    /// Short-line end points kept (step 1).
    pub end_points: u32,
    /// Turning points kept (step 2, after step 3).
    pub turning_points: u32,
    /// Turning points dropped by the footprint test (step 3).
    pub pruned: u32,
    /// The output buffer was too small: the later points were not written (visible, not silent).
    pub truncated: bool,
}

/// Reduces `input` (rings contiguous and ordered, as the belief map keeps them) into `out`.
/// `short_lines` is `S`; `half_short_m` the footprint's short half-side. Returns how many
/// points were written and what was done. Rings of fewer than 4 points are copied whole.
pub fn reduce(input: &[Target], short_lines: u32, half_short_m: f32, out: &mut [Target]) -> Report {
    let mut report = Report { input: input.len() as u32, ..Report::default() };
    let mut written = 0usize;
    let total = input.len().max(1);
    // A ring is a run of equal ring ids.
    for points in input.chunk_by(|a, b| a.ring == b.ring) {
        let lines = ((short_lines as usize * points.len() + total / 2) / total).max(1);
        reduce_ring(points, lines, half_short_m, out, &mut written, &mut report);
    }
    report.output = written as u32;
    report
}

fn push(out: &mut [Target], written: &mut usize, report: &mut Report, t: Target) -> bool {
    match out.get_mut(*written) {
        Some(slot) => {
            *slot = t;
            *written += 1;
            true
        }
        None => {
            report.truncated = true;
            false
        }
    }
}

fn reduce_ring(
    points: &[Target],
    lines: usize,
    half_short_m: f32,
    out: &mut [Target],
    written: &mut usize,
    report: &mut Report,
) {
    let n = points.len();
    if n < 4 {
        for t in points {
            push(out, written, report, *t);
        }
        report.end_points += n as u32;
        return;
    }
    let lines = lines.min(n);
    let at = |i: usize| points.get(i % n).map_or(Vec2::ZERO, |t| t.position);
    // Short line k spans points [k·n/lines, (k+1)·n/lines]; its end is the next one's start.
    let bound = |k: usize| k * n / lines;
    let mut last_kept = at(0);
    for k in 0..lines {
        let (s, e) = (bound(k), bound(k + 1));
        let start = points.get(s).copied();
        if let Some(t) = start {
            if !push(out, written, report, t) {
                return;
            }
            report.end_points += 1;
            last_kept = t.position;
        }
        let chord = at(e) - at(s);
        // Step 2: turning points about the chord.
        for i in s + 1..e {
            let (prev, here, next) = (at(i - 1), at(i), at(i + 1));
            if !turns(chord, prev, here, next) {
                continue;
            }
            // Step 3: keep it only if it deviates from the line joining its kept neighbours
            // (the last kept point, and this short line's end) by more than the half side.
            if distance_to_segment(here, last_kept, at(e)) <= half_short_m {
                report.pruned += 1;
                continue;
            }
            if let Some(t) = points.get(i) {
                if !push(out, written, report, *t) {
                    return;
                }
                report.turning_points += 1;
                last_kept = here;
            }
        }
    }
}

/// Eq 45–49 in the chord's frame: the slope before and the slope after `here` have opposite
/// signs, i.e. `(dy_l·dx_l)·(dy_r·dx_r) < 0` with `dx` along the chord and `dy` across it.
fn turns(chord: Vec2, prev: Vec2, here: Vec2, next: Vec2) -> bool {
    let (l, r) = (here - prev, next - here);
    let (dx_l, dy_l) = (chord.dot(l), chord.cross(l));
    let (dx_r, dy_r) = (chord.dot(r), chord.cross(r));
    let (sl, sr) = (dy_l * dx_l, dy_r * dx_r);
    (sl < 0.0 && sr > 0.0) || (sl > 0.0 && sr < 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn target(p: Vec2, ring: u16) -> Target {
        Target { position: p, ring, zone: ring, unobserved_s: 0.0 }
    }

    /// A regular hexagon of circumradius `r`, rotated by `rot`, `per_edge` points per edge.
    fn hexagon(r: f32, rot: f32, per_edge: usize) -> (Vec<Target>, Vec<Vec2>) {
        let corners: Vec<Vec2> = (0..6)
            .map(|k| {
                let a = rot + k as f32 * core::f32::consts::FRAC_PI_3;
                Vec2::new(3000.0 + r * a.cos(), 3000.0 + r * a.sin())
            })
            .collect();
        let mut pts = Vec::new();
        for k in 0..6 {
            let (a, b) = (corners[k], corners[(k + 1) % 6]);
            for i in 0..per_edge {
                pts.push(target(a + (b - a) * (i as f32 / per_edge as f32), 0));
            }
        }
        (pts, corners)
    }

    #[test]
    fn dense_hexagon_reduces_to_corners_and_short_line_ends() {
        for rot in [0.0f32, 0.26, 0.5, 1.0] {
            // 6 × 97 points: corners do not fall on short-line boundaries by construction.
            let (pts, corners) = hexagon(1500.0, rot, 97);
            let mut out = vec![target(Vec2::ZERO, 0); pts.len()];
            let rep = reduce(&pts, 20, 86.3, &mut out);
            let kept: Vec<Vec2> = out[..rep.output as usize].iter().map(|t| t.position).collect();
            assert!(!rep.truncated);
            assert_eq!(rep.end_points, 20, "rot {rot}");
            for c in &corners {
                assert!(kept.iter().any(|k| k.distance(*c) < 1e-2), "rot {rot}: corner {c:?} dropped");
            }
            // Nothing else: every kept point is a corner or a short-line start.
            let starts: Vec<Vec2> = (0..20).map(|k| pts[k * pts.len() / 20].position).collect();
            for k in &kept {
                let known = corners.iter().chain(&starts).any(|c| c.distance(*k) < 1e-2);
                assert!(known, "rot {rot}: extra point {k:?}");
            }
            assert_eq!(rep.output, rep.end_points + rep.turning_points);
        }
    }

    #[test]
    fn small_wiggles_inside_the_footprint_are_pruned() {
        // A circle of radius 1 km with ±20 m wiggles every few points.
        let n = 600;
        let pts: Vec<Target> = (0..n)
            .map(|i| {
                let a = i as f32 / n as f32 * core::f32::consts::TAU;
                let r = 1000.0 + 20.0 * (a * 60.0).sin();
                target(Vec2::new(3000.0 + r * a.cos(), 3000.0 + r * a.sin()), 0)
            })
            .collect();
        let mut out = vec![target(Vec2::ZERO, 0); n];
        let rep = reduce(&pts, 100, 86.3, &mut out);
        assert_eq!(rep.turning_points, 0, "{rep:?}");
        assert!(rep.pruned > 0, "{rep:?}");
        assert_eq!(rep.output, 100);
    }

    #[test]
    fn rings_share_the_short_lines_and_a_full_buffer_is_reported() {
        let (mut pts, _) = hexagon(1500.0, 0.3, 50);
        let (small, _) = hexagon(300.0, 0.3, 25);
        pts.extend(small.into_iter().map(|t| target(t.position + Vec2::new(100.0, 0.0), 1)));
        let mut out = vec![target(Vec2::ZERO, 0); 450];
        let rep = reduce(&pts, 30, 86.3, &mut out);
        assert_eq!(rep.end_points, 20 + 10);
        assert!(out[..rep.output as usize].windows(2).all(|w| w[0].ring <= w[1].ring));
        let mut tiny = vec![target(Vec2::ZERO, 0); 5];
        let rep = reduce(&pts, 30, 86.3, &mut tiny);
        assert!(rep.truncated && rep.output == 5);
    }

    #[test]
    fn tiny_rings_are_copied() {
        let pts = [
            target(Vec2::new(0.0, 0.0), 0),
            target(Vec2::new(10.0, 0.0), 0),
            target(Vec2::new(0.0, 10.0), 0),
        ];
        let mut out = [target(Vec2::ZERO, 9); 3];
        let rep = reduce(&pts, 100, 86.3, &mut out);
        assert_eq!(rep.output, 3);
        assert_eq!(out, pts);
    }

    #[test]
    fn slope_sign_test_needs_no_division() {
        let chord = Vec2::new(1.0, 0.0);
        // Vertical and horizontal neighbours give zero products: not a turn, and no NaN.
        assert!(!turns(chord, Vec2::new(0.0, 0.0), Vec2::new(0.0, 1.0), Vec2::new(0.0, 2.0)));
        assert!(turns(chord, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(2.0, 0.0)));
        assert!(!turns(Vec2::ZERO, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(2.0, 0.0)));
    }
}
