//! The output of a ring's rebuild: the points written into the map under construction, within
//! the room left, with the edges they start marked for the crossing checks. Folding and the
//! filter's update both write through it.

use super::report::FoldReport;
use super::{Point, SAME_POINT_M};
use crate::geometry::Vec2;

/// Writes observed line points into the map under construction, within the room left.
pub(super) struct Sink<'a, const N: usize> {
    pub(super) out: &'a mut heapless::Vec<Point, N>,
    pub(super) marks: &'a mut [bool; N],
    pub(super) room: &'a mut usize,
    pub(super) ring: usize,
    pub(super) now_s: f32,
    /// Uncertainty of a sighted point, 0.1 m.
    pub(super) sigma_dm: u16,
    pub(super) ok: bool,
}

impl<const N: usize> Sink<'_, N> {
    /// Marks the outgoing edge of the last point written as new (or not).
    pub(super) fn mark(&mut self, new: bool) {
        if let Some(m) = self.out.len().checked_sub(1).and_then(|k| self.marks.get_mut(k)) {
            *m = new;
        }
    }

    /// A belief point re-estimated in place (it takes no new room).
    pub(super) fn estimate(&mut self, p: Point) {
        if self.out.push(Point { ring: self.ring as u16, ..p }).is_ok() {
            self.mark(true);
        } else {
            self.ok = false;
        }
    }

    pub(super) fn line_point(&mut self, p: Vec2, report: &mut FoldReport) {
        self.point(p, true, report);
    }

    /// A point of a ring routed around a footprint that saw no line: checked now, but not
    /// where the fire line is (that lies beyond it).
    pub(super) fn bound_point(&mut self, p: Vec2, report: &mut FoldReport) {
        self.point(p, false, report);
    }

    pub(super) fn point(&mut self, p: Vec2, observed: bool, report: &mut FoldReport) {
        if let Some(last) = self.out.last()
            && usize::from(last.ring) == self.ring
            && last.position.distance(p) < SAME_POINT_M
        {
            return;
        }
        if *self.room == 0 {
            report.points_dropped += 1;
            return;
        }
        let point = Point {
            position: p,
            observed_s: self.now_s,
            ring: self.ring as u16,
            zone: 0,
            observed,
            sigma_dm: self.sigma_dm,
        };
        if self.out.push(point).is_ok() {
            *self.room -= 1;
            if observed {
                report.points_added += 1;
            } else {
                report.points_routed += 1;
            }
            self.mark(true);
        } else {
            self.ok = false;
        }
    }
}

/// A kept belief point, its outgoing edge not new.
pub(super) fn push_point<const N: usize>(sink: &mut Sink<'_, N>, p: Point) {
    if sink.out.push(Point { ring: sink.ring as u16, ..p }).is_err() {
        sink.ok = false;
    } else {
        sink.mark(false);
    }
}
