//! What one UAV's camera sees in a tick: the true front points inside its footprint, as lines.
//!
//! The lines are the contiguous runs, in ring order, of each true ring's points inside the
//! footprint (a run may wrap past the ring's first point); a ring wholly inside is one closed
//! line. Runs of a single point are not a line and are left out, as are lines beyond the
//! tracker's [`MAX_LINES`] (the shortest go first). A footprint that holds no front point sees
//! the ground at its centre: burned or not.
//!
//! What a real detector gets wrong is the [`Detector`] (`[sensor]`, every fault off by
//! default), applied in this order: points missed one by one, a stretch of each line hidden
//! by smoke, a false alarm added, then every point displaced — a frame's common offset (an
//! attitude or timing error) and each point's own disturbance. Each fault draws from its own
//! seeded stream per UAV ([`DetectorRng`]), so turning one on moves no other draw. The
//! metrics (freshness, fire in view) count what the footprint covered, not what was reported.

use firetrack_core::Vec2;
use firetrack_core::camera::View;
use firetrack_core::map::{Ground, Line, MAX_LINES};
use serde::{Deserialize, Serialize};

use super::rng::{SplitMix64, Stream};
use super::truth::Frame;

/// A fire detector's errors: the `[sensor]` table of a scenario file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Detector {
    /// Every reported point moves uniformly within a disc of this radius, m (0: exact).
    pub disturbance_m: f64,
    /// Every frame's points move together by one offset drawn uniformly within a disc of this
    /// radius, m: the georeferencing error of the aircraft's attitude, position and timing.
    pub frame_bias_m: f64,
    /// Share of the seen front points not reported, each on its own, in [0, 1).
    pub missed_share: f64,
    /// Share of frames in which smoke hides a stretch of every seen line, in [0, 1].
    pub smoke_share: f64,
    /// Length of the stretch smoke hides, m (along the line).
    pub smoke_stretch_m: f64,
    /// Mean frames between false alarms (0: none): a false alarm is a straight line of
    /// `false_alarm_length_m` at a uniformly random place and heading in the footprint, on the
    /// front or away from it.
    pub false_alarm_every_frames: f64,
    /// Length of a false alarm's line, m.
    pub false_alarm_length_m: f64,
}

impl Default for Detector {
    fn default() -> Self {
        Self {
            disturbance_m: 0.0,
            frame_bias_m: 0.0,
            missed_share: 0.0,
            smoke_share: 0.0,
            smoke_stretch_m: 300.0,
            false_alarm_every_frames: 0.0,
            false_alarm_length_m: 100.0,
        }
    }
}

/// Spacing of a false alarm's points, m: about a true front's as the camera reports it.
const FALSE_ALARM_SPACING_M: f64 = 20.0;

impl Detector {
    /// The first field out of range and why.
    ///
    /// # Errors
    /// `(field, reason)` for a value that is not finite or outside its range.
    pub fn validate(&self) -> Result<(), (&'static str, &'static str)> {
        let metres = "must be a finite number of metres, at least 0";
        let checks: [(&'static str, bool, &'static str); 7] = [
            ("sensor.disturbance_m", self.disturbance_m.is_finite() && self.disturbance_m >= 0.0, metres),
            ("sensor.frame_bias_m", self.frame_bias_m.is_finite() && self.frame_bias_m >= 0.0, metres),
            ("sensor.missed_share", (0.0..1.0).contains(&self.missed_share), "must lie in [0, 1)"),
            ("sensor.smoke_share", (0.0..=1.0).contains(&self.smoke_share), "must lie in [0, 1]"),
            (
                "sensor.smoke_stretch_m",
                self.smoke_stretch_m.is_finite() && self.smoke_stretch_m >= 0.0,
                metres,
            ),
            (
                "sensor.false_alarm_every_frames",
                self.false_alarm_every_frames == 0.0
                    || (self.false_alarm_every_frames.is_finite() && self.false_alarm_every_frames >= 1.0),
                "must be 0 (none) or a finite number of frames, at least 1",
            ),
            (
                "sensor.false_alarm_length_m",
                self.false_alarm_length_m.is_finite() && self.false_alarm_length_m >= FALSE_ALARM_SPACING_M,
                "must be a finite number of metres, at least 20 (two points)",
            ),
        ];
        match checks.into_iter().find(|(_, ok, _)| !ok) {
            Some((name, _, why)) => Err((name, why)),
            None => Ok(()),
        }
    }

    /// One standard deviation of a reported point's offset along one axis, m: a uniform disc
    /// of radius r has σ = r / 2 along each axis; the frame's bias and each point's own
    /// disturbance add in quadrature.
    pub fn position_sigma_m(&self) -> f64 {
        0.5 * self.disturbance_m.hypot(self.frame_bias_m)
    }

    /// A warning when the detector moves points but the flight computer's map takes them as
    /// exact (`map.observation_sigma_m` 0).
    pub fn map_note(&self, map: &firetrack_core::config::MapConfig) -> Option<String> {
        let sigma = self.position_sigma_m();
        (sigma > 0.0 && map.observation_sigma_m == 0.0).then(|| {
            format!(
                "the detector moves every point (sensor.disturbance_m {}, sensor.frame_bias_m {}: {sigma:.1} m                  along each axis), but flight.map.observation_sigma_m is 0, so the map takes each sighting as                  exact; set it to about {sigma:.0} m to average noisy frames",
                self.disturbance_m, self.frame_bias_m
            )
        })
    }

    /// True when no fault is on: the detector reports the true lines.
    pub fn is_exact(&self) -> bool {
        self.disturbance_m == 0.0
            && self.frame_bias_m == 0.0
            && self.missed_share == 0.0
            && self.smoke_share == 0.0
            && self.false_alarm_every_frames == 0.0
    }
}

/// One UAV's detector streams: one per fault.
#[derive(Clone, Debug)]
pub struct DetectorRng {
    disturbance: SplitMix64,
    bias: SplitMix64,
    missed: SplitMix64,
    smoke: SplitMix64,
    false_alarm: SplitMix64,
}

impl DetectorRng {
    /// UAV `k`'s streams in the run seeded with `seed`.
    pub fn new(seed: u64, k: usize) -> Self {
        Self {
            disturbance: SplitMix64::stream(seed, Stream::Camera(k)),
            bias: SplitMix64::stream(seed, Stream::FrameBias(k)),
            missed: SplitMix64::stream(seed, Stream::Missed(k)),
            smoke: SplitMix64::stream(seed, Stream::Smoke(k)),
            false_alarm: SplitMix64::stream(seed, Stream::FalseAlarm(k)),
        }
    }
}

/// What one UAV's detector got wrong over a run: `summary.json`'s `sensor` per UAV.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct DetectorCounts {
    /// Front points seen but not reported (missed one by one).
    pub points_missed: u64,
    /// Frames in which smoke hid a stretch.
    pub frames_smoked: u64,
    /// Front points smoke hid.
    pub points_smoked: u64,
    /// False alarms reported.
    pub false_alarms: u64,
}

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
    /// Per reported point: kept by the detector (scratch).
    keep: Vec<bool>,
}

impl Sighting {
    /// Looks at `frame` from `view` through `detector`, counting its faults into `counts`.
    pub fn look(
        &mut self,
        frame: &Frame,
        view: &View,
        detector: &Detector,
        rng: &mut DetectorRng,
        counts: &mut DetectorCounts,
    ) {
        self.see(frame, view);
        if !detector.is_exact() {
            self.degrade(view, detector, rng, counts);
        }
    }

    /// The true lines in `view`.
    fn see(&mut self, frame: &Frame, view: &View) {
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
            self.push_runs(ring, inside, true);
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
    }

    /// Applies the detector's faults to the true lines, in the module's order.
    fn degrade(&mut self, view: &View, d: &Detector, rng: &mut DetectorRng, counts: &mut DetectorCounts) {
        if d.missed_share > 0.0 && !self.points.is_empty() {
            let before = self.points.len();
            self.keep.clear();
            for _ in 0..before {
                self.keep.push(!rng.missed.chance(d.missed_share));
            }
            counts.points_missed += self.keep.iter().filter(|k| !**k).count() as u64;
            self.retain_kept();
        }
        if d.smoke_share > 0.0 && !self.lines.is_empty() && rng.smoke.chance(d.smoke_share) {
            counts.frames_smoked += 1;
            self.keep.clear();
            self.keep.resize(self.points.len(), true);
            for &(a, b, _) in &self.lines {
                let Some(line) = self.points.get(a..b) else { continue };
                // From a uniformly drawn point, the stretch along the line.
                let first = rng.smoke.below(line.len() as u64) as usize;
                let mut along = 0.0;
                let mut i = first;
                while i < line.len() && along <= d.smoke_stretch_m {
                    if let Some(k) = self.keep.get_mut(a + i) {
                        *k = false;
                    }
                    if let (Some(p), Some(q)) = (line.get(i), line.get(i + 1)) {
                        along += f64::from(p.distance(*q));
                    }
                    i += 1;
                }
            }
            counts.points_smoked += self.keep.iter().filter(|k| !**k).count() as u64;
            self.retain_kept();
        }
        if d.false_alarm_every_frames > 0.0
            && rng.false_alarm.chance(1.0 / d.false_alarm_every_frames)
            && self.lines.len() < MAX_LINES
        {
            let corners = view.corners();
            let (u, v) = (rng.false_alarm.next_f64() as f32, rng.false_alarm.next_f64() as f32);
            // A uniform point of the footprint's parallelogram (corners in order).
            let [c0, c1, _, c3] = corners;
            let centre = c0 + (c1 - c0) * u + (c3 - c0) * v;
            let heading = std::f64::consts::TAU * rng.false_alarm.next_f64();
            let (dx, dy) = (heading.cos(), heading.sin());
            let points = (d.false_alarm_length_m / FALSE_ALARM_SPACING_M).round() as usize + 1;
            let start = self.points.len();
            for k in 0..points {
                let s = (k as f64 / (points - 1) as f64 - 0.5) * d.false_alarm_length_m;
                self.points.push(centre + Vec2::new((s * dx) as f32, (s * dy) as f32));
            }
            self.lines.push((start, self.points.len(), false));
            counts.false_alarms += 1;
        }
        let (bx, by) = if d.frame_bias_m > 0.0 { rng.bias.in_disc(d.frame_bias_m) } else { (0.0, 0.0) };
        for p in &mut self.points {
            let (dx, dy) =
                if d.disturbance_m > 0.0 { rng.disturbance.in_disc(d.disturbance_m) } else { (0.0, 0.0) };
            *p = Vec2::new(p.x + (bx + dx) as f32, p.y + (by + dy) as f32);
        }
    }

    /// Keeps the points `self.keep` marks: each line's runs of kept points are lines of their
    /// own (open: a closed line with a point missing is no longer a ring); runs of one point
    /// are dropped, as [`Sighting::look`] drops them.
    fn retain_kept(&mut self) {
        let points = std::mem::take(&mut self.points);
        let lines = std::mem::take(&mut self.lines);
        let keep = std::mem::take(&mut self.keep);
        for &(a, b, closed) in &lines {
            let (Some(line), Some(kept)) = (points.get(a..b), keep.get(a..b)) else { continue };
            self.push_runs(line, kept, closed);
        }
        self.keep = keep;
    }

    /// Pushes each run of `line`'s points whose `flags` are set as a line of its own (runs of
    /// one point left out); a line whose flags are all set stays whole, and closed if it was.
    /// On a closed line a run may continue past the first point: the runs start after an
    /// unset point, so that none is cut there.
    fn push_runs(&mut self, line: &[Vec2], flags: &[bool], closed: bool) {
        let n = line.len().min(flags.len());
        if flags.iter().take(n).all(|f| *f) {
            let start = self.points.len();
            self.points.extend_from_slice(line.get(..n).unwrap_or(&[]));
            self.lines.push((start, self.points.len(), closed));
            return;
        }
        let wraps = closed;
        let first = if wraps { flags.iter().position(|f| !*f).map_or(0, |i| i + 1) } else { 0 };
        let mut start = self.points.len();
        for k in 0..n {
            let i = (first + k) % n;
            if flags[i] {
                self.points.push(line[i]);
            } else {
                self.close_run(start);
                start = self.points.len();
            }
        }
        self.close_run(start);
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
        exact(&mut s, &frame, &view_at(1000.0, 0.0));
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
            exact(&mut s, &frame, &view_at(x, 0.0));
            assert_eq!((s.seen_points, s.ground), (0, ground), "at x = {x}");
        }
        // Over the line the frame has lines, and the ground is not told.
        exact(&mut s, &frame, &view_at(1000.0, 0.0));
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
        exact(&mut s, &frame, &view_at(0.0, 0.0));
        let lines = s.lines();
        assert_eq!(lines.len(), 1);
        assert!(lines[0].closed);
        assert_eq!(lines[0].points.len(), 12);
        assert_eq!(s.inside().iter().filter(|b| **b).count(), 12);
        exact(&mut s, &frame, &view_at(2500.0, 0.0));
        assert!(s.lines().is_empty() && !s.saw_fire());
    }

    fn exact(s: &mut Sighting, frame: &Frame, view: &View) {
        s.look(
            frame,
            view,
            &Detector::default(),
            &mut DetectorRng::new(1, 0),
            &mut DetectorCounts::default(),
        );
    }

    fn through(
        detector: &Detector,
        seed: u64,
        frame: &Frame,
        view: &View,
    ) -> (Vec<Vec<Vec2>>, DetectorCounts) {
        let mut s = Sighting::default();
        let mut counts = DetectorCounts::default();
        s.look(frame, view, detector, &mut DetectorRng::new(seed, 0), &mut counts);
        (s.lines().iter().map(|l| l.points.to_vec()).collect(), counts)
    }

    #[test]
    fn disturbance_is_bounded_and_seeded() {
        let frame = Frame::from_front(&Front { t_s: 0.0, rings: vec![circle(0.0, 0.0, 50.0, 12)] });
        let view = view_at(0.0, 0.0);
        let d = Detector { disturbance_m: 20.0, ..Detector::default() };
        let (a, b, c) = (
            through(&d, 1, &frame, &view).0,
            through(&d, 1, &frame, &view).0,
            through(&d, 2, &frame, &view).0,
        );
        assert_eq!(a, b);
        assert_ne!(a, c);
        for (p, q) in a[0].iter().zip(&frame.points) {
            assert!(p.distance(*q) <= 20.0 + 1e-3);
        }
    }

    #[test]
    fn a_frame_bias_moves_every_point_of_a_frame_alike() {
        let frame = Frame::from_front(&Front { t_s: 0.0, rings: vec![circle(0.0, 0.0, 50.0, 12)] });
        let d = Detector { frame_bias_m: 40.0, ..Detector::default() };
        let (lines, _) = through(&d, 3, &frame, &view_at(0.0, 0.0));
        let offsets: Vec<Vec2> = lines[0].iter().zip(&frame.points).map(|(p, q)| *p - *q).collect();
        assert!(offsets[0].norm() > 0.0 && offsets[0].norm() <= 40.0 + 1e-3, "{:?}", offsets[0]);
        assert!(offsets.iter().all(|o| o.distance(offsets[0]) < 1e-3), "{offsets:?}");
    }

    #[test]
    fn missed_points_split_lines_and_are_counted() {
        let frame = Frame::from_front(&Front { t_s: 0.0, rings: vec![circle(0.0, 0.0, 1000.0, 360)] });
        let view = view_at(1000.0, 0.0);
        let (all, _) = through(&Detector::default(), 1, &frame, &view);
        let d = Detector { missed_share: 0.3, ..Detector::default() };
        let (lines, counts) = through(&d, 5, &frame, &view);
        let reported: usize = lines.iter().map(Vec::len).sum();
        let seen = all[0].len();
        assert!(counts.points_missed > 0 && lines.len() > 1, "{counts:?}, {} lines", lines.len());
        // Missed points and the single points left between two misses are not reported.
        assert!(reported as u64 <= seen as u64 - counts.points_missed, "{reported} of {seen}, {counts:?}");
        assert!(lines.iter().all(|l| l.len() >= 2));
        // Every reported point is a true one, in ring order.
        for l in &lines {
            assert!(l.iter().all(|p| all[0].contains(p)));
            assert!(l.windows(2).all(|w| w[1].y > w[0].y));
        }
        // Another fault's stream does not move the misses.
        let both = Detector { false_alarm_every_frames: 1.0, ..d };
        let (with_alarm, c2) = through(&both, 5, &frame, &view);
        assert_eq!(c2.points_missed, counts.points_missed);
        assert_eq!(with_alarm.get(..lines.len()), Some(&lines[..]));
    }

    #[test]
    fn smoke_hides_one_stretch_of_each_line() {
        // A closed ring inside the footprint: smoke opens it, hiding at most the stretch.
        let frame = Frame::from_front(&Front { t_s: 0.0, rings: vec![circle(0.0, 0.0, 60.0, 36)] });
        let d = Detector { smoke_share: 1.0, smoke_stretch_m: 50.0, ..Detector::default() };
        let (lines, counts) = through(&d, 2, &frame, &view_at(0.0, 0.0));
        assert_eq!(counts.frames_smoked, 1);
        // 36 points 10.5 m apart: a 50 m stretch hides 5 or 6 of them (fewer at the line's end).
        assert!((1..=6).contains(&counts.points_smoked), "{counts:?}");
        let reported: usize = lines.iter().map(Vec::len).sum();
        assert!(reported <= 36 - counts.points_smoked as usize);
        let mut s = Sighting::default();
        s.look(&frame, &view_at(0.0, 0.0), &d, &mut DetectorRng::new(2, 0), &mut DetectorCounts::default());
        assert!(s.lines().iter().all(|l| !l.closed));
    }

    #[test]
    fn a_false_alarm_is_a_line_in_the_footprint_even_away_from_fire() {
        let frame = Frame::from_front(&Front { t_s: 0.0, rings: vec![circle(0.0, 0.0, 50.0, 12)] });
        let view = view_at(3000.0, 0.0);
        let d =
            Detector { false_alarm_every_frames: 1.0, false_alarm_length_m: 100.0, ..Detector::default() };
        let (lines, counts) = through(&d, 4, &frame, &view);
        assert_eq!(counts.false_alarms, 1);
        assert_eq!(lines.len(), 1);
        let l = &lines[0];
        assert_eq!(l.len(), 6);
        let length = l.first().unwrap().distance(*l.last().unwrap());
        assert!((length - 100.0).abs() < 1e-2, "{length}");
        assert!(view.contains(l[l.len() / 2]) || view.contains(l[l.len() / 2 - 1]));
        // Every 10 frames on average: about 100 in 1000 frames.
        let d = Detector { false_alarm_every_frames: 10.0, ..d };
        let mut s = Sighting::default();
        let (mut rng, mut counts) = (DetectorRng::new(9, 0), DetectorCounts::default());
        for _ in 0..1000 {
            s.look(&frame, &view, &d, &mut rng, &mut counts);
        }
        assert!((70..=130).contains(&counts.false_alarms), "{counts:?}");
    }

    #[test]
    fn a_map_that_takes_noisy_sightings_as_exact_is_warned_of() {
        let exact_map = firetrack_core::config::MapConfig::default();
        let filtering = firetrack_core::config::MapConfig { observation_sigma_m: 100.0, ..exact_map };
        let noisy = Detector { disturbance_m: 200.0, ..Detector::default() };
        assert_eq!(noisy.position_sigma_m(), 100.0);
        let note = noisy.map_note(&exact_map).unwrap();
        assert!(note.contains("observation_sigma_m is 0") && note.contains("about 100 m"), "{note}");
        assert_eq!(noisy.map_note(&filtering), None);
        let missing_only = Detector { missed_share: 0.2, ..Detector::default() };
        assert_eq!(missing_only.map_note(&exact_map), None);
        let biased = Detector { frame_bias_m: 30.0, disturbance_m: 40.0, ..Detector::default() };
        assert_eq!(biased.position_sigma_m(), 25.0);
    }

    #[test]
    fn out_of_range_settings_are_named() {
        let bad = [
            (Detector { missed_share: 1.0, ..Detector::default() }, "sensor.missed_share"),
            (Detector { smoke_share: -0.1, ..Detector::default() }, "sensor.smoke_share"),
            (Detector { frame_bias_m: f64::NAN, ..Detector::default() }, "sensor.frame_bias_m"),
            (
                Detector { false_alarm_every_frames: 0.5, ..Detector::default() },
                "sensor.false_alarm_every_frames",
            ),
            (Detector { false_alarm_length_m: 5.0, ..Detector::default() }, "sensor.false_alarm_length_m"),
        ];
        for (d, name) in bad {
            assert_eq!(d.validate().map_err(|e| e.0), Err(name));
        }
        assert_eq!(Detector::default().validate(), Ok(()));
        assert!(Detector::default().is_exact());
    }
}
