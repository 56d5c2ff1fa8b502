//! The spatial hash the simplicity checks file edges in: each edge in the cells it spans.

use super::{Point, SAME_POINT_M};
use crate::geometry::Vec2;
use crate::geometry::segments_touch;

/// Buckets of the spatial hash used to check rings for crossings.
pub(super) const GRID_BUCKETS: usize = 1024;

pub(super) const NIL: u16 = u16::MAX;

/// A spatial hash of a ring's edges: each edge filed under the cell of its bounding box's
/// lower corner, cells as large as the largest edge extent, so that edges that touch are
/// filed in neighbouring cells (hash collisions only add candidates).
#[derive(Clone, Debug)]
pub(super) struct Grid<const N: usize> {
    pub(super) heads: [u16; GRID_BUCKETS],
    pub(super) next: [u16; N],
    /// Per point of the scratch buffer: its outgoing edge is new (only those are checked
    /// against the others after a splice or a resample).
    pub(super) marks: [bool; N],
}

impl<const N: usize> Grid<N> {
    pub(super) fn bucket(cx: i32, cy: i32) -> usize {
        let h = (cx as u32).wrapping_mul(0x9E37_79B1) ^ (cy as u32).wrapping_mul(0x85EB_CA77);
        (h >> 22) as usize % GRID_BUCKETS
    }

    /// The first pair of non-neighbouring edges that touch; with `marks`, only pairs with at
    /// least one marked edge (`marks[k]`: edge k, from point k to k + 1).
    pub(super) fn first_crossing(
        &mut self,
        ring: &[Point],
        marks: Option<&[bool]>,
    ) -> Option<(usize, usize)> {
        let mut first = None;
        self.each_crossing(ring, marks, |lo, hi| {
            first = Some((lo, hi));
            false
        });
        first
    }

    /// Hands `visit` every pair of non-neighbouring edges that touch, as (lower, higher) edge
    /// index, until it returns false; with `marks`, only pairs with a marked edge.
    pub(super) fn each_crossing(
        &mut self,
        ring: &[Point],
        marks: Option<&[bool]>,
        mut visit: impl FnMut(usize, usize) -> bool,
    ) {
        let n = ring.len().min(N);
        let seg = |k: usize| {
            let a = ring.get(k).map_or(Vec2::ZERO, |p| p.position);
            let b = ring.get(if k + 1 >= n { 0 } else { k + 1 }).map_or(Vec2::ZERO, |p| p.position);
            (a, b)
        };
        let mut cell = SAME_POINT_M;
        for k in 0..n {
            let (a, b) = seg(k);
            cell = cell.max((b.x - a.x).abs()).max((b.y - a.y).abs());
        }
        let inv = 1.0 / cell;
        let cell_of = |k: usize| {
            let (a, b) = seg(k);
            ((a.x.min(b.x) * inv) as i32, (a.y.min(b.y) * inv) as i32)
        };
        self.heads = [NIL; GRID_BUCKETS];
        for k in 0..n {
            let (cx, cy) = cell_of(k);
            let bucket = Self::bucket(cx, cy);
            if let (Some(head), Some(next)) = (self.heads.get_mut(bucket), self.next.get_mut(k)) {
                *next = *head;
                *head = k as u16;
            }
        }
        let marked = |k: usize| marks.is_none_or(|m| m.get(k).copied().unwrap_or(true));
        for k in 0..n {
            if !marked(k) {
                continue;
            }
            let (a, b) = seg(k);
            let (cx, cy) = ((a.x.min(b.x) * inv) as i32, (a.y.min(b.y) * inv) as i32);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    let bucket = Self::bucket(cx.wrapping_add(dx), cy.wrapping_add(dy));
                    let mut t = self.heads.get(bucket).copied().unwrap_or(NIL);
                    let mut guard = 0;
                    while t != NIL && guard <= n {
                        let tu = usize::from(t);
                        let (lo, hi) = (k.min(tu), k.max(tu));
                        let neighbours = hi == lo + 1 || (lo == 0 && hi + 1 == n);
                        // A pair of marked edges is tested from its lower edge only.
                        let fresh = tu > k || !marked(tu);
                        if tu != k && fresh && !neighbours {
                            let (c, d) = seg(tu);
                            if segments_touch(a, b, c, d) && !visit(lo, hi) {
                                return;
                            }
                        }
                        t = self.next.get(tu).copied().unwrap_or(NIL);
                        guard += 1;
                    }
                }
            }
        }
    }
}
