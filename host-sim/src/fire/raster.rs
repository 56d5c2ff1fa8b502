//! Arrival-time rasters: when the fire reached each cell.

/// A north-up grid of fire arrival times (s since ignition) at cell centres.
///
/// Rows are stored south to north (`row 0` is the southern edge), columns west to east, so
/// cell `(col, row)` has its centre at `(x_ll + (col + ½)·cell, y_ll + (row + ½)·cell)`.
/// `None` marks a cell the fire never reached within the horizon.
#[derive(Clone, Debug, PartialEq)]
pub struct Raster {
    /// Columns (west → east).
    pub cols: usize,
    /// Rows (south → north).
    pub rows: usize,
    /// Cell side, m.
    pub cell_m: f64,
    /// South-west corner of the grid, m (local ENU).
    pub origin_m: (f64, f64),
    /// Arrival time per cell, row-major from the south-west corner.
    pub arrival_s: Vec<Option<f64>>,
}

impl Raster {
    /// A raster with every cell unburned.
    pub fn unburned(cols: usize, rows: usize, cell_m: f64, origin_m: (f64, f64)) -> Self {
        Self { cols, rows, cell_m, origin_m, arrival_s: vec![None; cols * rows] }
    }

    /// Arrival time at `(col, row)`, or `None` outside the grid or where never burned.
    pub fn get(&self, col: usize, row: usize) -> Option<f64> {
        if col >= self.cols || row >= self.rows {
            return None;
        }
        self.arrival_s.get(row * self.cols + col).copied().flatten()
    }

    /// Sets the arrival time at `(col, row)`; ignored outside the grid.
    pub fn set(&mut self, col: usize, row: usize, arrival_s: Option<f64>) {
        if col < self.cols
            && row < self.rows
            && let Some(cell) = self.arrival_s.get_mut(row * self.cols + col)
        {
            *cell = arrival_s;
        }
    }

    /// Centre of cell `(col, row)`, m.
    pub fn centre(&self, col: usize, row: usize) -> (f64, f64) {
        (
            self.origin_m.0 + (col as f64 + 0.5) * self.cell_m,
            self.origin_m.1 + (row as f64 + 0.5) * self.cell_m,
        )
    }

    /// Area of the cells burned by `t_s`, m².
    pub fn burned_area_m2(&self, t_s: f64) -> f64 {
        let n = self.arrival_s.iter().filter(|a| matches!(a, Some(t) if *t <= t_s)).count();
        n as f64 * self.cell_m * self.cell_m
    }

    /// Latest arrival time in the raster (the fire's horizon), if any cell burned.
    pub fn last_arrival_s(&self) -> Option<f64> {
        self.arrival_s.iter().flatten().copied().reduce(f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_and_areas() {
        let mut r = Raster::unburned(4, 3, 30.0, (0.0, 0.0));
        r.set(1, 2, Some(10.0));
        r.set(3, 0, Some(20.0));
        r.set(9, 9, Some(1.0));
        assert_eq!(r.get(1, 2), Some(10.0));
        assert_eq!(r.get(0, 0), None);
        assert_eq!(r.get(9, 9), None);
        assert_eq!(r.centre(1, 2), (45.0, 75.0));
        assert_eq!(r.burned_area_m2(15.0), 900.0);
        assert_eq!(r.burned_area_m2(20.0), 1800.0);
        assert_eq!(r.last_arrival_s(), Some(20.0));
    }
}
