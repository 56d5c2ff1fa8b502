//! How well a predicted fire front matches the true one: the dissertation's accuracy (eq 15),
//! per zone and in total, with the Jaccard index and the critical success index beside it.
//!
//! - **Regions.** A front's burned region is built from its rings with `geo`'s boolean
//!   operations: every outer ring is oriented counter-clockwise and the region is where the
//!   rings' winding number is positive, so rings that overlap (two fires merging, or predicted
//!   rings grown into each other) count once; holes (unburned islands, clockwise) are then
//!   subtracted. The result is a valid multipolygon: one polygon per connected *zone*.
//! - **Accuracy** (eq 15): `1 − area(pred Δ true) / area(true)`, where `Δ` is the symmetric
//!   difference `(pred ∪ true) − (pred ∩ true)`. It can be negative (a prediction off by more
//!   than the true area). The *prediction error* of the dissertation's Chart 1 is
//!   `area(pred Δ true) / area(true) = 1 − accuracy`.
//! - **Zones.** Each predicted zone is matched to the true zone it overlaps most; a true zone's
//!   score compares it with the predicted zones matched to it. A predicted zone that overlaps no
//!   true zone is a false alarm (its area is reported, and counts in the total). The zone
//!   differences add up to the total whenever no predicted zone overlaps two true ones.
//! - **Jaccard** (intersection over union): `area(pred ∩ true) / area(pred ∪ true)`.
//! - **Critical success index** on cells: both regions rasterised on a grid (a cell is burned
//!   when its centre lies inside), `CSI = hits / (hits + misses + false alarms)`.
//!
//! ```
//! use firetrack_sim::fire::Ring;
//! use firetrack_sim::predict_eval::accuracy::{self, Region};
//!
//! let square = |x0: f64, y0: f64, side: f64| {
//!     Ring::new(vec![(x0, y0), (x0 + side, y0), (x0 + side, y0 + side), (x0, y0 + side)])
//! };
//! let truth = Region::from_rings(&[square(0.0, 0.0, 100.0)], &[]);
//! let predicted = Region::from_rings(&[square(10.0, 0.0, 100.0)], &[]);
//! let score = accuracy::compare(&predicted, &truth, &accuracy::Grid::covering(&predicted, &truth, 10.0, (0.0, 0.0)));
//! // The two 1000 m² slivers: 2000 m² of 10 000 m².
//! assert!((score.symmetric_difference_m2 - 2000.0).abs() < 1e-6);
//! assert!((score.accuracy - 0.8).abs() < 1e-9);
//! ```
//!
//! # Panics
//! Never.

use geo::algorithm::bool_ops::FillRule;
use geo::{Area, BooleanOps, BoundingRect, Coord, LineString, MultiPolygon, Polygon, Rect};

use crate::fire::Ring;
use crate::fire::fronts::signed_area_m2;

/// A burned region: a valid multipolygon, one polygon per zone.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    shape: MultiPolygon<f64>,
    area_m2: f64,
}

impl Region {
    /// No burned area.
    pub fn empty() -> Self {
        Self { shape: MultiPolygon::new(Vec::new()), area_m2: 0.0 }
    }

    /// The region inside `outer` rings (any orientation; they may overlap) less `holes`.
    /// Rings with fewer than 3 points or a non-finite point are ignored.
    pub fn from_rings(outer: &[Ring], holes: &[Ring]) -> Self {
        let filled = oriented(outer.iter().map(|r| r.points_m.as_slice()));
        if filled.0.is_empty() {
            return Self::empty();
        }
        let empty = MultiPolygon::new(Vec::new());
        let mut shape = filled.union_with_fill_rule(&empty, FillRule::Positive);
        let holes = oriented(holes.iter().map(|r| r.points_m.as_slice()));
        if !holes.0.is_empty() {
            let holes = holes.union_with_fill_rule(&empty, FillRule::Positive);
            shape = shape.difference(&holes);
        }
        Self::from_shape(shape)
    }

    /// The region a front's point lists enclose (outer rings only).
    pub fn from_point_rings<'a>(rings: impl IntoIterator<Item = &'a [(f64, f64)]>) -> Self {
        let filled = oriented(rings);
        if filled.0.is_empty() {
            return Self::empty();
        }
        Self::from_shape(filled.union_with_fill_rule(&MultiPolygon::new(Vec::new()), FillRule::Positive))
    }

    fn from_shape(shape: MultiPolygon<f64>) -> Self {
        let area_m2 = shape.unsigned_area();
        Self { shape, area_m2 }
    }

    /// Burned area, m².
    pub fn area_m2(&self) -> f64 {
        self.area_m2
    }

    /// The zones: connected parts of the region, each with its holes.
    pub fn zones(&self) -> &[Polygon<f64>] {
        &self.shape.0
    }

    /// The region as a `geo` multipolygon.
    pub fn shape(&self) -> &MultiPolygon<f64> {
        &self.shape
    }

    /// Bounding box `((x_min, y_min), (x_max, y_max))`, m; `None` when empty.
    pub fn bounds_m(&self) -> Option<((f64, f64), (f64, f64))> {
        self.shape.bounding_rect().map(|r| ((r.min().x, r.min().y), (r.max().x, r.max().y)))
    }
}

/// Each ring as a polygon of its own, oriented counter-clockwise.
fn oriented<'a>(rings: impl IntoIterator<Item = &'a [(f64, f64)]>) -> MultiPolygon<f64> {
    let polygons = rings
        .into_iter()
        .filter(|r| r.len() >= 3 && r.iter().all(|(x, y)| x.is_finite() && y.is_finite()))
        .map(|r| {
            let mut coords: Vec<Coord<f64>> = r.iter().map(|&(x, y)| Coord { x, y }).collect();
            if signed_area_m2(r) < 0.0 {
                coords.reverse();
            }
            Polygon::new(LineString::new(coords), Vec::new())
        })
        .collect();
    MultiPolygon::new(polygons)
}

/// A grid of square cells for the cell scores, aligned so that a cell's corner lies at
/// `origin_m`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// South-west corner of cell (0, 0), m.
    pub origin_m: (f64, f64),
    /// Cell side, m.
    pub cell_m: f64,
    /// Columns, west to east.
    pub cols: usize,
    /// Rows, south to north.
    pub rows: usize,
}

/// Most cells [`Grid::covering`] makes: 4000 × 4000.
pub const MAX_GRID_CELLS: usize = 16_000_000;

impl Grid {
    /// Cells of `cell_m` covering both regions (at least one cell), with cell corners on the
    /// lattice through `anchor_m` (a raster's origin). The cell side doubles while the regions
    /// would need more than [`MAX_GRID_CELLS`].
    pub fn covering(a: &Region, b: &Region, cell_m: f64, anchor_m: (f64, f64)) -> Self {
        let bounds = match (a.bounds_m(), b.bounds_m()) {
            (Some(p), Some(q)) => {
                ((p.0.0.min(q.0.0), p.0.1.min(q.0.1)), (p.1.0.max(q.1.0), p.1.1.max(q.1.1)))
            }
            (Some(p), None) | (None, Some(p)) => p,
            (None, None) => ((0.0, 0.0), (0.0, 0.0)),
        };
        let mut cell_m = if cell_m > 0.0 && cell_m.is_finite() { cell_m } else { 30.0 };
        loop {
            let ((x0, y0), (x1, y1)) = bounds;
            let (ax, ay) = anchor_m;
            let (c0, r0) = (((x0 - ax) / cell_m).floor(), ((y0 - ay) / cell_m).floor());
            let (c1, r1) = (((x1 - ax) / cell_m).floor() + 1.0, ((y1 - ay) / cell_m).floor() + 1.0);
            let (cols, rows) = ((c1 - c0).max(1.0), (r1 - r0).max(1.0));
            if cols * rows <= MAX_GRID_CELLS as f64 {
                return Self {
                    origin_m: (ax + c0 * cell_m, ay + r0 * cell_m),
                    cell_m,
                    cols: cols as usize,
                    rows: rows as usize,
                };
            }
            cell_m *= 2.0;
        }
    }

    /// Centre of cell (`col`, `row`), m.
    pub fn centre(&self, col: usize, row: usize) -> (f64, f64) {
        (
            self.origin_m.0 + (col as f64 + 0.5) * self.cell_m,
            self.origin_m.1 + (row as f64 + 0.5) * self.cell_m,
        )
    }

    /// Which cells of this grid have their centre inside `region`: row-major from the south-west
    /// cell. Scan lines through the cell centres, even–odd over the region's rings (a valid
    /// multipolygon: exteriors and holes alternate), a crossing counted on the half-open rule so
    /// that a centre on a vertex is counted once.
    pub fn rasterise(&self, region: &Region) -> Vec<bool> {
        let mut cells = vec![false; self.cols * self.rows];
        let mut xs: Vec<f64> = Vec::new();
        let rings: Vec<&LineString<f64>> =
            region.zones().iter().flat_map(|p| std::iter::once(p.exterior()).chain(p.interiors())).collect();
        for row in 0..self.rows {
            let (_, y) = self.centre(0, row);
            xs.clear();
            for ring in &rings {
                for line in ring.lines() {
                    let (a, b) = (line.start, line.end);
                    if (a.y <= y) != (b.y <= y) {
                        xs.push(a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y));
                    }
                }
            }
            xs.sort_by(f64::total_cmp);
            let Some(cells_row) = cells.get_mut(row * self.cols..(row + 1) * self.cols) else { continue };
            for pair in xs.chunks_exact(2) {
                let [from, to] = [pair.first().copied().unwrap_or(0.0), pair.get(1).copied().unwrap_or(0.0)];
                // Centres x0 + (c + ½)·cell inside [from, to).
                let first = ((from - self.origin_m.0) / self.cell_m - 0.5).ceil().max(0.0);
                let last = ((to - self.origin_m.0) / self.cell_m - 0.5).ceil().min(self.cols as f64);
                if last > first {
                    for c in cells_row.iter_mut().take(last as usize).skip(first as usize) {
                        *c = true;
                    }
                }
            }
        }
        cells
    }
}

/// Cell counts of a predicted region against the true one.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Cells {
    /// Burned in both.
    pub hits: u64,
    /// Burned in truth only.
    pub misses: u64,
    /// Burned in the prediction only.
    pub false_alarms: u64,
    /// `hits / (hits + misses + false_alarms)`; 1 when neither region has a burned cell.
    pub csi: f64,
}

/// One true zone's score.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Zone {
    /// Its area, m².
    pub true_area_m2: f64,
    /// Area of the predicted zones matched to it, m².
    pub predicted_area_m2: f64,
    /// Their symmetric difference with it, m².
    pub symmetric_difference_m2: f64,
    /// `1 − symmetric_difference / true_area`.
    pub accuracy: f64,
    /// Predicted zones matched to it.
    pub predicted_zones: usize,
}

/// A predicted region scored against the true one.
#[derive(Clone, Debug, PartialEq)]
pub struct Score {
    /// True burned area, m².
    pub true_area_m2: f64,
    /// Predicted burned area, m².
    pub predicted_area_m2: f64,
    /// `area(pred Δ true)`, m² (eq 15).
    pub symmetric_difference_m2: f64,
    /// `area(pred ∩ true)`, m².
    pub intersection_m2: f64,
    /// `area(pred ∪ true)`, m².
    pub union_m2: f64,
    /// `1 − symmetric_difference / true_area` (NaN when the true region is empty).
    pub accuracy: f64,
    /// `intersection / union` (1 when both are empty).
    pub jaccard: f64,
    /// Cell counts and CSI.
    pub cells: Cells,
    /// Per true zone, in the order of [`Region::zones`].
    pub zones: Vec<Zone>,
    /// Area of predicted zones that overlap no true zone, m².
    pub unmatched_predicted_m2: f64,
}

impl Score {
    /// The prediction error of Chart 1: `symmetric_difference / true_area` = `1 − accuracy`.
    pub fn error(&self) -> f64 {
        1.0 - self.accuracy
    }
}

fn rect_overlaps(a: Option<Rect<f64>>, b: Option<Rect<f64>>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => {
            a.min().x <= b.max().x
                && b.min().x <= a.max().x
                && a.min().y <= b.max().y
                && b.min().y <= a.max().y
        }
        _ => false,
    }
}

/// `area(predicted Δ truth)`, m².
pub fn symmetric_difference_m2(predicted: &Region, truth: &Region) -> f64 {
    predicted.shape.xor(&truth.shape).unsigned_area()
}

/// Eq 15 from the symmetric difference: `1 − symmetric_difference / true_area`, at least 0 (a
/// prediction wrong by more than the true area is as wrong as none: the printed form would go
/// negative, without bound); NaN when the true region is empty.
pub fn accuracy(symmetric_difference_m2: f64, truth: &Region) -> f64 {
    if truth.area_m2 > 0.0 { (1.0 - symmetric_difference_m2 / truth.area_m2).max(0.0) } else { f64::NAN }
}

/// Scores `predicted` against `truth`; the cell scores on `grid`.
pub fn compare(predicted: &Region, truth: &Region, grid: &Grid) -> Score {
    let symmetric_difference_m2 = symmetric_difference_m2(predicted, truth);
    let intersection_m2 = predicted.shape.intersection(&truth.shape).unsigned_area();
    let union_m2 = (predicted.area_m2 + truth.area_m2 - intersection_m2).max(0.0);
    let accuracy = accuracy(symmetric_difference_m2, truth);
    let jaccard = if union_m2 > 0.0 { intersection_m2 / union_m2 } else { 1.0 };

    // Zones: each predicted zone goes to the true zone it overlaps most.
    let true_boxes: Vec<Option<Rect<f64>>> = truth.zones().iter().map(BoundingRect::bounding_rect).collect();
    let mut assigned: Vec<Vec<Polygon<f64>>> = vec![Vec::new(); truth.zones().len()];
    let mut unmatched_predicted_m2 = 0.0;
    for p in predicted.zones() {
        let pbox = p.bounding_rect();
        let mut best: Option<(f64, usize)> = None;
        for (k, (t, tbox)) in truth.zones().iter().zip(&true_boxes).enumerate() {
            if !rect_overlaps(pbox, *tbox) {
                continue;
            }
            let overlap = p.intersection(t).unsigned_area();
            if overlap > 0.0 && best.is_none_or(|(b, _)| overlap > b) {
                best = Some((overlap, k));
            }
        }
        match best.and_then(|(_, k)| assigned.get_mut(k)) {
            Some(list) => list.push(p.clone()),
            None => unmatched_predicted_m2 += p.unsigned_area(),
        }
    }
    let zones = truth
        .zones()
        .iter()
        .zip(assigned)
        .map(|(t, preds)| {
            let true_area_m2 = t.unsigned_area();
            let predicted_zones = preds.len();
            let preds = MultiPolygon::new(preds);
            let symmetric_difference_m2 = preds.xor(t).unsigned_area();
            Zone {
                true_area_m2,
                predicted_area_m2: preds.unsigned_area(),
                symmetric_difference_m2,
                accuracy: if true_area_m2 > 0.0 {
                    1.0 - symmetric_difference_m2 / true_area_m2
                } else {
                    f64::NAN
                },
                predicted_zones,
            }
        })
        .collect();

    Score {
        true_area_m2: truth.area_m2,
        predicted_area_m2: predicted.area_m2,
        symmetric_difference_m2,
        intersection_m2,
        union_m2,
        accuracy,
        jaccard,
        cells: cells(predicted, truth, grid),
        zones,
        unmatched_predicted_m2,
    }
}

/// Cell counts of `predicted` against `truth` on `grid`.
pub fn cells(predicted: &Region, truth: &Region, grid: &Grid) -> Cells {
    let (p, t) = (grid.rasterise(predicted), grid.rasterise(truth));
    let mut out = Cells::default();
    for (&p, &t) in p.iter().zip(&t) {
        match (p, t) {
            (true, true) => out.hits += 1,
            (false, true) => out.misses += 1,
            (true, false) => out.false_alarms += 1,
            (false, false) => {}
        }
    }
    let all = out.hits + out.misses + out.false_alarms;
    out.csi = if all > 0 { out.hits as f64 / all as f64 } else { 1.0 };
    out
}
