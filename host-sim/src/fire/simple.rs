//! Whether a ring is simple: no two edges meet except neighbours at their shared vertex.
//!
//! The readers refuse a front whose ring crosses or touches itself (the belief map and the
//! scores need a ring to bound one region). A recorded replay holds a thousand frames of
//! rings of hundreds of points, so the test buckets edges in a uniform grid over the ring's
//! box (at most 16 cells an edge) and compares only edges that share a cell, where a test
//! of every pair of edges is quadratic in the ring's size.
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)
)]

/// Most grid cells per edge: a ring whose box is large for its length (a long thin one, or a
/// round one of many points) gets a coarser grid rather than an unbounded one.
const CELLS_PER_EDGE: usize = 16;

/// True when `points` (distinct vertices in order, the closing edge implied, at least 3,
/// finite) bound one region: no edge meets another except its two neighbours, and those only
/// at the vertex they share.
pub fn is_simple(points: &[(f64, f64)]) -> bool {
    let n = points.len();
    if n < 3 {
        return false;
    }
    let edge = |i: usize| {
        (points.get(i).copied().unwrap_or_default(), points.get((i + 1) % n).copied().unwrap_or_default())
    };
    let (mut lo, mut hi) = ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY));
    let mut length = 0.0;
    for i in 0..n {
        let (a, b) = edge(i);
        lo = (lo.0.min(a.0), lo.1.min(a.1));
        hi = (hi.0.max(a.0), hi.1.max(a.1));
        length += ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
    }
    let (w, h) = (hi.0 - lo.0, hi.1 - lo.1);
    // About one mean edge a cell, with at most CELLS_PER_EDGE cells an edge.
    let mut cell = (length / n as f64).max(f64::MIN_POSITIVE);
    let max_cells = (CELLS_PER_EDGE * n) as f64;
    while (w / cell + 1.0) * (h / cell + 1.0) > max_cells {
        cell *= 2.0;
    }
    let cols = (w / cell) as usize + 1;
    let rows = (h / cell) as usize + 1;
    let index = |p: (f64, f64)| {
        let c = (((p.0 - lo.0) / cell) as usize).min(cols - 1);
        let r = (((p.1 - lo.1) / cell) as usize).min(rows - 1);
        (c, r)
    };
    let span = |i: usize| {
        let (a, b) = edge(i);
        let (c0, r0) = index((a.0.min(b.0), a.1.min(b.1)));
        let (c1, r1) = index((a.0.max(b.0), a.1.max(b.1)));
        (c0, r0, c1, r1)
    };
    // The edges of each cell in one array sorted by cell (a counting sort): cell `c` holds
    // `edges[start[c]..start[c + 1]]`.
    let mut start = vec![0u32; cols * rows + 1];
    // The cells two or more edges share: only those are searched.
    let mut shared: Vec<usize> = Vec::new();
    for i in 0..n {
        let (c0, r0, c1, r1) = span(i);
        for r in r0..=r1 {
            for c in c0..=c1 {
                if let Some(count) = start.get_mut(r * cols + c + 1) {
                    *count += 1;
                    if *count == 2 {
                        shared.push(r * cols + c);
                    }
                }
            }
        }
    }
    for c in 1..start.len() {
        let before = start.get(c - 1).copied().unwrap_or(0);
        if let Some(s) = start.get_mut(c) {
            *s += before;
        }
    }
    let mut fill = start.clone();
    let mut edges = vec![0u32; start.last().copied().unwrap_or(0) as usize];
    for i in 0..n {
        let (c0, r0, c1, r1) = span(i);
        for r in r0..=r1 {
            for c in c0..=c1 {
                if let Some(at) = fill.get_mut(r * cols + c) {
                    if let Some(slot) = edges.get_mut(*at as usize) {
                        *slot = i as u32;
                    }
                    *at += 1;
                }
            }
        }
    }
    for &c in &shared {
        let (Some(&from), Some(&to)) = (start.get(c), start.get(c + 1)) else { continue };
        let list = edges.get(from as usize..to as usize).unwrap_or(&[]);
        for (k, &i) in list.iter().enumerate() {
            for &j in list.get(k + 1..).unwrap_or(&[]) {
                if edges_conflict(edge(i as usize), edge(j as usize), i as usize, j as usize, n) {
                    return false;
                }
            }
        }
    }
    true
}

/// Whether edges `i` and `j` (`i < j`) of a ring of `n` meet where they must not.
fn edges_conflict(
    e: ((f64, f64), (f64, f64)),
    f: ((f64, f64), (f64, f64)),
    i: usize,
    j: usize,
    n: usize,
) -> bool {
    let ((a, b), (c, d)) = (e, f);
    if j == i + 1 {
        // e then f, sharing b == c: they conflict if f turns straight back along e.
        return doubles_back(a, b, d);
    }
    if i == 0 && j == n - 1 {
        // f then e, sharing d == a.
        return doubles_back(c, d, b);
    }
    segments_meet(a, b, c, d)
}

fn orient(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> f64 {
    (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
}

/// `b → c` goes back along `a → b` (the three collinear, `c` not beyond `b` forward).
fn doubles_back(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> bool {
    orient(a, b, c) == 0.0 && (b.0 - a.0) * (c.0 - b.0) + (b.1 - a.1) * (c.1 - b.1) < 0.0
}

/// `p` lies on the segment `a`–`b`, given the three are collinear.
fn within(a: (f64, f64), b: (f64, f64), p: (f64, f64)) -> bool {
    p.0 >= a.0.min(b.0) && p.0 <= a.0.max(b.0) && p.1 >= a.1.min(b.1) && p.1 <= a.1.max(b.1)
}

/// The closed segments `a`–`b` and `c`–`d` have a point in common.
fn segments_meet(a: (f64, f64), b: (f64, f64), c: (f64, f64), d: (f64, f64)) -> bool {
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && within(c, d, a))
        || (d2 == 0.0 && within(c, d, b))
        || (d3 == 0.0 && within(a, b, c))
        || (d4 == 0.0 && within(a, b, d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::Validation;

    fn geo_says(points: &[(f64, f64)]) -> bool {
        let line: geo::LineString<f64> = points.iter().copied().collect();
        geo::Polygon::new(line, Vec::new()).is_valid()
    }

    #[test]
    fn hand_made_rings() {
        let square = [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)];
        assert!(is_simple(&square));
        let bowtie = [(0.0, 0.0), (2.0, 2.0), (2.0, 0.0), (0.0, 2.0)];
        assert!(!is_simple(&bowtie));
        // A vertex on another edge (touching), a vertex visited twice, a spike back along an
        // edge, and the closing edge doubling back over the first.
        assert!(!is_simple(&[(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (1.0, 0.0), (0.0, 2.0)]));
        assert!(!is_simple(&[(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 0.0), (-2.0, 2.0), (-2.0, 0.0)]));
        assert!(!is_simple(&[(0.0, 0.0), (2.0, 0.0), (1.0, 0.0), (1.0, 1.0)]));
        assert!(!is_simple(&[(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0), (0.0, -1.0)]));
        // Collinear neighbours going on are fine.
        assert!(is_simple(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (2.0, 2.0)]));
        for ring in [&square[..], &bowtie[..]] {
            assert_eq!(is_simple(ring), geo_says(ring));
        }
    }

    /// Against `geo`'s validity on random rings: star-shaped ones (simple), the same with
    /// vertices swapped (mostly crossing), and lattice rings that touch and overlap.
    #[test]
    fn agrees_with_geo_on_random_rings() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut simple, mut not) = (0, 0);
        for case in 0..3000 {
            let n = 3 + (next() * 60.0) as usize;
            let mut ring: Vec<(f64, f64)> = (0..n)
                .map(|k| {
                    let a = (k as f64 + 0.9 * next()) / n as f64 * std::f64::consts::TAU;
                    let r = 100.0 + 900.0 * next();
                    (5e5 + r * a.cos(), 4e6 + r * a.sin())
                })
                .collect();
            if case % 3 == 1 {
                let (i, j) = ((next() * n as f64) as usize % n, (next() * n as f64) as usize % n);
                ring.swap(i, j);
            }
            if case % 3 == 2 {
                ring = (0..n).map(|_| ((next() * 4.0).floor(), (next() * 4.0).floor())).collect();
                ring.dedup();
                while ring.len() > 1 && ring.first() == ring.last() {
                    ring.pop();
                }
                if ring.len() < 3 {
                    continue;
                }
            }
            let ours = is_simple(&ring);
            assert_eq!(ours, geo_says(&ring), "case {case}: {ring:?}");
            if ours { simple += 1 } else { not += 1 }
        }
        assert!(simple > 1000 && not > 1000, "{simple} simple, {not} not");
    }
}
