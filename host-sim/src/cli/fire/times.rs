//! The times `fire info` tabulates and `fire plot` draws: round steps, and the recorded frame
//! nearest a time asked for.

use firetrack_sim::fire::Front;

/// The smallest of 1, 2, 2.5 and 5 × 10ⁿ that is at least `at_least` (> 0).
fn nice_step(at_least: f64) -> f64 {
    let decade = 10f64.powf(at_least.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * decade)
        .find(|&s| s >= at_least * (1.0 - 1e-12))
        .unwrap_or(decade * 10.0)
}

/// Table rows over `[first, last]`: `first`, then multiples of a round step (about `rows - 1`
/// of them), then `last` itself, so the table ends where the file does.
pub(super) fn table_times(first: f64, last: f64, rows: usize) -> Vec<f64> {
    let span = last - first;
    if !span.is_finite() || span <= 0.0 || rows < 2 {
        return vec![last];
    }
    let step = nice_step(span / (rows - 1) as f64);
    let mut times: Vec<f64> =
        (0..rows).map(|k| first + k as f64 * step).take_while(|&t| t < last - 1e-6 * step).collect();
    times.push(last);
    times
}

/// `count` times evenly up to `last` rounded up to a hundredth of its order of magnitude
/// (17 994.3 s gives 4500, 9000, 13 500 and 18 000 s), after `first`.
pub(super) fn plot_times(first: f64, last: f64, count: usize) -> Vec<f64> {
    let span = last - first;
    if !span.is_finite() || span <= 0.0 || count == 0 {
        return vec![last];
    }
    let unit = 10f64.powf(span.log10().floor() - 2.0);
    let span = (span / unit).ceil() * unit;
    (1..=count).map(|k| first + span * k as f64 / count as f64).collect()
}

/// Index of the frame nearest `t_s` (the earlier one on a tie); `None` when there is none.
pub(super) fn nearest_frame(fronts: &[Front], t_s: f64) -> Option<usize> {
    let after = fronts.partition_point(|f| f.t_s < t_s);
    let before = after.checked_sub(1);
    match (before, fronts.get(after)) {
        (Some(b), Some(a)) => {
            let tb = fronts.get(b).map_or(f64::INFINITY, |f| (t_s - f.t_s).abs());
            Some(if (a.t_s - t_s).abs() < tb { after } else { b })
        }
        (Some(b), None) => Some(b),
        (None, Some(_)) => Some(after),
        (None, None) => None,
    }
}

/// Times ascending without repeats.
pub(super) fn sorted_times(mut times: Vec<f64>) -> Vec<f64> {
    times.sort_by(f64::total_cmp);
    times.dedup();
    times
}

#[cfg(test)]
mod tests {
    use super::*;
    use firetrack_sim::fire::Ring;

    #[test]
    fn nearest_frames() {
        let f = |t_s| Front { t_s, rings: vec![Ring::new(vec![(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)])] };
        let frames = [f(0.0), f(10.0), f(20.0)];
        assert_eq!(nearest_frame(&frames, -5.0), Some(0));
        assert_eq!(nearest_frame(&frames, 4.0), Some(0));
        assert_eq!(nearest_frame(&frames, 5.0), Some(0));
        assert_eq!(nearest_frame(&frames, 6.0), Some(1));
        assert_eq!(nearest_frame(&frames, 99.0), Some(2));
        assert_eq!(nearest_frame(&[], 1.0), None);
    }

    #[test]
    fn round_times() {
        assert_eq!(nice_step(1999.4), 2000.0);
        assert_eq!(nice_step(2000.0), 2000.0);
        assert_eq!(nice_step(2001.0), 2500.0);
        assert_eq!(nice_step(0.3), 0.5);
        let t = table_times(0.0, 17_994.3, 10);
        assert_eq!(t.len(), 10);
        assert_eq!(t.get(1), Some(&2000.0));
        assert_eq!(t.get(8), Some(&16_000.0));
        assert_eq!(t.last(), Some(&17_994.3));
        assert_eq!(table_times(0.0, 18_000.0, 10).len(), 10);
        assert_eq!(plot_times(0.0, 17_994.3, 4), vec![4500.0, 9000.0, 13_500.0, 18_000.0]);
        assert_eq!(plot_times(0.0, 14_395.0, 4), vec![3600.0, 7200.0, 10_800.0, 14_400.0]);
    }
}
