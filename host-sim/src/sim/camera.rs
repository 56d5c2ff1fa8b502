//! What one UAV's camera sees in a tick: the true front points inside its footprint, as lines.
//!
//! The lines are the contiguous runs, in ring order, of each true ring's points inside the
//! footprint (a run may wrap past the ring's first point); a ring wholly inside is one closed
//! line. Runs of a single point are not a line and are left out, as are lines beyond the
//! tracker's [`MAX_LINES`] (the shortest go first). An optional disturbance moves each seen
//! point uniformly within a disc, drawn from the UAV's own seeded stream. A footprint that
//! holds no front point sees the ground at its centre: burned or not.

use firetrack_core::Vec2;
use firetrack_core::camera::View;
use firetrack_core::map::{Ground, Line, MAX_LINES};

use super::rng::SplitMix64;
use super::truth::Frame;

/// The lines one footprint saw, with their buffers kept from tick to tick.
#[derive(Clone, Debug, Default)]
pub struct Sighting {
    /// Seen points, line after line.
    points: Vec<Vec2>,
    /// `(start, end, closed)` of each line in `points`.
    lines: Vec<(usize, usize, bool)>,
    /// Per frame point: inside the footprint.
    inside: Vec<bool>,
    /// Frame points inside the footprint (before dropping single points and extra lines).
    pub seen_points: usize,
    /// With no front point inside: the ground at the footprint's centre.
    pub ground: Ground,
}

impl Sighting {
    /// Looks at `frame` from `view`; `disturbance_m > 0` displaces each seen point.
    pub fn look(&mut self, frame: &Frame, view: &View, disturbance_m: f64, rng: &mut SplitMix64) {
        self.points.clear();
        self.lines.clear();
        self.inside.clear();
        self.inside.extend(frame.points.iter().map(|p| view.contains(*p)));
        self.seen_points = self.inside.iter().filter(|b| **b).count();
        self.ground = Ground::Unburned;
        if self.seen_points == 0 {
            if frame.burned_at(view.to_ground(Vec2::ZERO)) {
                self.ground = Ground::Burned;
            }
            return;
        }
        let all_inside = std::mem::take(&mut self.inside);
        for (a, b) in frame.ring_ranges() {
            let (Some(ring), Some(inside)) = (frame.points.get(a..b), all_inside.get(a..b)) else { continue };
            let n = ring.len();
            if n == 0 || !inside.iter().any(|x| *x) {
                continue;
            }
            if inside.iter().all(|x| *x) {
                let start = self.points.len();
                self.points.extend_from_slice(ring);
                self.lines.push((start, self.points.len(), true));
                continue;
            }
            // Start after an outside point, so that no run is cut at the ring's first point.
            let first_out = inside.iter().position(|x| !*x).unwrap_or(0);
            let mut start = self.points.len();
            for k in 1..=n {
                let i = (first_out + k) % n;
                if inside[i] {
                    self.points.push(ring[i]);
                } else {
                    self.close_run(start);
                    start = self.points.len();
                }
            }
            self.close_run(start);
        }
        self.inside = all_inside;
        if self.lines.len() > MAX_LINES {
            // Keep the longest lines, in their order.
            let mut by_len: Vec<usize> = (0..self.lines.len()).collect();
            by_len.sort_by_key(|&i| std::cmp::Reverse(self.lines[i].1 - self.lines[i].0));
            let mut keep = vec![false; self.lines.len()];
            for &i in by_len.iter().take(MAX_LINES) {
                keep[i] = true;
            }
            let mut k = 0;
            self.lines.retain(|_| {
                k += 1;
                keep[k - 1]
            });
        }
        if disturbance_m > 0.0 {
            for p in &mut self.points {
                let (dx, dy) = rng.in_disc(disturbance_m);
                *p = Vec2::new(p.x + dx as f32, p.y + dy as f32);
            }
        }
    }

    /// Delivers nothing this tick (a camera dropout): no lines, no point inside, no fire seen.
    pub fn blind(&mut self) {
        self.points.clear();
        self.lines.clear();
        self.inside.clear();
        self.seen_points = 0;
        self.ground = Ground::Unburned;
    }

    fn close_run(&mut self, start: usize) {
        let end = self.points.len();
        match end - start {
            0 => {}
            1 => self.points.truncate(start),
            _ => self.lines.push((start, end, false)),
        }
    }

    /// The lines, as the tracker takes them.
    pub fn lines(&self) -> Vec<Line<'_>> {
        self.lines
            .iter()
            .map(|&(a, b, closed)| Line { points: self.points.get(a..b).unwrap_or(&[]), closed })
            .collect()
    }

    /// Per point of the frame looked at: inside the footprint.
    pub fn inside(&self) -> &[bool] {
        &self.inside
    }

    /// Whether any fire point was inside the footprint.
    pub fn saw_fire(&self) -> bool {
        self.seen_points > 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fire::{Front, Ring};
    use firetrack_core::camera::FootprintSpec;
    use firetrack_core::uav::State;

    fn circle(cx: f64, cy: f64, r: f64, n: usize) -> Ring {
        Ring::new(
            (0..n)
                .map(|i| {
                    let a = i as f64 / n as f64 * std::f64::consts::TAU;
                    (cx + r * a.cos(), cy + r * a.sin())
                })
                .collect(),
        )
    }

    fn view_at(x: f32, y: f32) -> View {
        let fp = FootprintSpec::DISSERTATION.footprint().unwrap();
        fp.at(&State { position: Vec2::new(x, y), speed_m_s: 18.0, heading_rad: 0.0 })
    }

    #[test]
    fn runs_follow_ring_order_and_wrap() {
        // A ring of radius 1000 m; the footprint over its first point (east-most) sees a run
        // that wraps past index 0, which must come out as one line in ring order.
        let frame = Frame::from_front(&Front { t_s: 0.0, rings: vec![circle(0.0, 0.0, 1000.0, 360)] });
        let mut s = Sighting::default();
        s.look(&frame, &view_at(1000.0, 0.0), 0.0, &mut SplitMix64::new(1));
        let lines = s.lines();
        assert_eq!(lines.len(), 1);
        let l = &lines[0];
        assert!(!l.closed);
        assert!(l.points.len() > 10);
        // Counter-clockwise: y increases along the line through the east-most point.
        assert!(l.points.windows(2).all(|w| w[1].y > w[0].y), "{:?}", l.points);
        assert_eq!(s.seen_points, l.points.len());
    }

    #[test]
    fn a_footprint_without_fire_sees_the_ground_at_its_centre() {
        let frame = Frame::from_front(&Front { t_s: 0.0, rings: vec![circle(0.0, 0.0, 1000.0, 360)] });
        let mut s = Sighting::default();
        for (x, ground) in [(0.0, Ground::Burned), (600.0, Ground::Burned), (1400.0, Ground::Unburned)] {
            s.look(&frame, &view_at(x, 0.0), 0.0, &mut SplitMix64::new(1));
            assert_eq!((s.seen_points, s.ground), (0, ground), "at x = {x}");
        }
        // Over the line the frame has lines, and the ground is not told.
        s.look(&frame, &view_at(1000.0, 0.0), 0.0, &mut SplitMix64::new(1));
        assert!(s.saw_fire() && s.ground == Ground::Unburned);
        s.blind();
        assert_eq!(s.ground, Ground::Unburned);
    }

    #[test]
    fn a_ring_inside_is_closed_and_nothing_outside_is_seen() {
        let frame = Frame::from_front(&Front {
            t_s: 0.0,
            rings: vec![circle(0.0, 0.0, 50.0, 12), circle(5000.0, 0.0, 50.0, 12)],
        });
        let mut s = Sighting::default();
        s.look(&frame, &view_at(0.0, 0.0), 0.0, &mut SplitMix64::new(1));
        let lines = s.lines();
        assert_eq!(lines.len(), 1);
        assert!(lines[0].closed);
        assert_eq!(lines[0].points.len(), 12);
        assert_eq!(s.inside().iter().filter(|b| **b).count(), 12);
        s.look(&frame, &view_at(2500.0, 0.0), 0.0, &mut SplitMix64::new(1));
        assert!(s.lines().is_empty() && !s.saw_fire());
    }

    #[test]
    fn disturbance_is_bounded_and_seeded() {
        let frame = Frame::from_front(&Front { t_s: 0.0, rings: vec![circle(0.0, 0.0, 50.0, 12)] });
        let look = |seed| {
            let mut s = Sighting::default();
            s.look(&frame, &view_at(0.0, 0.0), 20.0, &mut SplitMix64::new(seed));
            s.lines()[0].points.to_vec()
        };
        let (a, b, c) = (look(1), look(1), look(2));
        assert_eq!(a, b);
        assert_ne!(a, c);
        for (p, q) in a.iter().zip(&frame.points) {
            assert!(p.distance(*q) <= 20.0 + 1e-3);
        }
    }
}
