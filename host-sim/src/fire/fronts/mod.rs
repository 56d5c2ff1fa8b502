//! Fire fronts: the burned region's boundary rings at one time, and the fronts CSV format
//! ([`read_path`], [`write_path`]).
//!
//! The CSV is the replay format other tools and our own contour extraction share:
//!
//! ```text
//! t_s,ring,x_m,y_m
//! 0,0,1245.0,1215.0
//! ...
//! ```
//!
//! One row per front point; frames in non-decreasing time; within a frame the ring ids run
//! 0, 1, 2, … without gaps and each ring's points follow the ring counter-clockwise, the first
//! point not repeated at the end. Only outer boundaries are listed (unburned islands are not).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)
)]

mod csv;

pub use csv::{
    HEADER, MAX_CSV_BYTES, Precision, ReadError, ReadErrorKind, WriteError, read, read_path, write,
    write_path,
};

/// One closed ring of a fire front, in the local frame (m).
///
/// Outer boundaries are counter-clockwise, holes clockwise; the first point is not repeated.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Ring {
    /// Vertices in order along the ring, m.
    pub points_m: Vec<(f64, f64)>,
}

/// The fire front at one time: the outer boundary rings of the burned region.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Front {
    /// Time since ignition, s.
    pub t_s: f64,
    /// Outer boundary rings, counter-clockwise.
    pub rings: Vec<Ring>,
}

impl Ring {
    /// A ring from its vertices.
    pub fn new(points_m: Vec<(f64, f64)>) -> Self {
        Self { points_m }
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.points_m.len()
    }

    /// Whether the ring has no vertices.
    pub fn is_empty(&self) -> bool {
        self.points_m.is_empty()
    }

    /// Shoelace area, m²: positive for a counter-clockwise ring, negative for a clockwise one.
    pub fn signed_area_m2(&self) -> f64 {
        signed_area_m2(&self.points_m)
    }

    /// Enclosed area regardless of orientation, m².
    pub fn area_m2(&self) -> f64 {
        self.signed_area_m2().abs()
    }

    /// Whether the ring runs counter-clockwise (an outer boundary in this project's convention).
    pub fn is_ccw(&self) -> bool {
        self.signed_area_m2() > 0.0
    }

    /// Length of the closed ring, m.
    pub fn perimeter_m(&self) -> f64 {
        closed_segments(&self.points_m).map(|(a, b)| dist(a, b)).sum()
    }

    /// Area centroid, m; the vertex mean where the area vanishes (a degenerate ring).
    pub fn centroid_m(&self) -> Option<(f64, f64)> {
        let n = self.points_m.len();
        if n == 0 {
            return None;
        }
        let a2 = 2.0 * self.signed_area_m2();
        // Relative to the first vertex, so that far-from-origin rings keep their precision.
        let (&(ox, oy), _) = self.points_m.split_first()?;
        if a2.abs() > f64::EPSILON * self.perimeter_m().powi(2) {
            let (mut cx, mut cy) = (0.0, 0.0);
            for ((x0, y0), (x1, y1)) in closed_segments(&self.points_m) {
                let (x0, y0, x1, y1) = (x0 - ox, y0 - oy, x1 - ox, y1 - oy);
                let cross = x0 * y1 - x1 * y0;
                cx += (x0 + x1) * cross;
                cy += (y0 + y1) * cross;
            }
            Some((ox + cx / (3.0 * a2), oy + cy / (3.0 * a2)))
        } else {
            let (sx, sy) = self.points_m.iter().fold((0.0, 0.0), |(sx, sy), (x, y)| (sx + x, sy + y));
            Some((sx / n as f64, sy / n as f64))
        }
    }

    /// Axis-aligned bounds `((x_min, y_min), (x_max, y_max))`, m.
    pub fn bounds_m(&self) -> Option<((f64, f64), (f64, f64))> {
        let (&first, rest) = self.points_m.split_first()?;
        Some(rest.iter().fold((first, first), |((x0, y0), (x1, y1)), &(x, y)| {
            ((x0.min(x), y0.min(y)), (x1.max(x), y1.max(y)))
        }))
    }

    /// The same ring in the opposite direction, keeping the first point first.
    pub fn reversed(&self) -> Ring {
        let mut points_m = self.points_m.clone();
        if let Some(rest) = points_m.get_mut(1..) {
            rest.reverse();
        }
        Ring { points_m }
    }

    /// This ring, reversed if needed so that it runs counter-clockwise.
    pub fn into_ccw(self) -> Ring {
        if self.signed_area_m2() < 0.0 { self.reversed() } else { self }
    }

    /// The ring resampled by arc length to `n = max(min_points, round(perimeter / spacing))`
    /// equally spaced points, the first one kept.
    ///
    /// Equal spacing is what the tracker's belief map expects (≈ one cell between points) and it
    /// makes fronts from different sources comparable point for point. A ring shorter than
    /// `spacing_m` (or with fewer than 2 distinct vertices) is returned unchanged.
    pub fn resampled(&self, spacing_m: f64, min_points: usize) -> Ring {
        let perimeter = self.perimeter_m();
        if self.points_m.len() < 2 || perimeter.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return self.clone();
        }
        let by_spacing = if spacing_m > 0.0 && spacing_m.is_finite() {
            (perimeter / spacing_m).round() as usize
        } else {
            0
        };
        let n = by_spacing.max(min_points).max(3);
        let step = perimeter / n as f64;
        let mut out = Vec::with_capacity(n);
        let mut segments = closed_segments(&self.points_m);
        let mut seg = segments.next();
        let mut seg_start_s = 0.0;
        for k in 0..n {
            let s = k as f64 * step;
            while let Some((a, b)) = seg {
                let len = dist(a, b);
                if s <= seg_start_s + len || len.is_nan() {
                    let f = if len > 0.0 { ((s - seg_start_s) / len).clamp(0.0, 1.0) } else { 0.0 };
                    out.push((a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1)));
                    break;
                }
                seg_start_s += len;
                seg = segments.next();
            }
            if seg.is_none() {
                // Rounding left s a hair beyond the last segment: the ring closes at its start.
                if let Some(&p) = self.points_m.first() {
                    out.push(p);
                }
            }
        }
        Ring { points_m: out }
    }
}

impl Front {
    /// Total area enclosed by the front's (outer) rings, m².
    pub fn area_m2(&self) -> f64 {
        self.rings.iter().map(Ring::area_m2).sum()
    }

    /// Total number of points over all rings.
    pub fn point_count(&self) -> usize {
        self.rings.iter().map(Ring::len).sum()
    }
}

/// Shoelace area of a closed polygon given without its closing point, m² (positive = CCW).
pub fn signed_area_m2(points_m: &[(f64, f64)]) -> f64 {
    // Relative to the first vertex: the local frame's coordinates reach 10⁴ m while rings can
    // be a few metres across, and the products would otherwise cancel catastrophically.
    let Some(&(ox, oy)) = points_m.first() else {
        return 0.0;
    };
    let twice: f64 = closed_segments(points_m)
        .map(|((x0, y0), (x1, y1))| (x0 - ox) * (y1 - oy) - (x1 - ox) * (y0 - oy))
        .sum();
    0.5 * twice
}

/// The edges of a closed polygon given without its closing point.
fn closed_segments(points: &[(f64, f64)]) -> impl Iterator<Item = ((f64, f64), (f64, f64))> + '_ {
    let next = points.iter().skip(1).chain(points.first());
    points.iter().copied().zip(next.copied())
}

fn dist(a: (f64, f64), b: (f64, f64)) -> f64 {
    (b.0 - a.0).hypot(b.1 - a.1)
}

#[cfg(test)]
mod tests;
