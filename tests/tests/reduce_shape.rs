//! VFL-FE's shape error next to Ramer–Douglas–Peucker at the same point count: the area of the
//! symmetric difference between the reduced and the full polygon, over the full polygon's area,
//! on seeded irregular fire rings of 1000 points (computed with `geo`'s boolean operations).

use firetrack_core::Vec2;
use firetrack_core::camera::FootprintSpec;
use firetrack_core::cost::Target;
use firetrack_core::reduce;
use geo::{Area, BooleanOps, Coord, LineString, Polygon, Simplify};

fn ring(seed: u64, n: usize) -> Vec<Target> {
    let mut s = seed | 1;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    let harmonics: Vec<(f32, f32, f32)> =
        (2..9).map(|k| (k as f32, next() * 0.25 / k as f32, next() * std::f32::consts::TAU)).collect();
    (0..n)
        .map(|i| {
            let a = i as f32 / n as f32 * std::f32::consts::TAU;
            let r =
                1500.0 * (1.0 + harmonics.iter().map(|(k, amp, ph)| amp * (k * a + ph).sin()).sum::<f32>());
            Target {
                position: Vec2::new(3000.0 + r * a.cos(), 3000.0 + r * a.sin()),
                ring: 0,
                zone: 0,
                unobserved_s: 0.0,
            }
        })
        .collect()
}

fn polygon(points: &[Vec2]) -> Polygon<f64> {
    let coords: Vec<Coord<f64>> =
        points.iter().map(|p| Coord { x: f64::from(p.x), y: f64::from(p.y) }).collect();
    Polygon::new(LineString::from(coords), vec![])
}

fn shape_error(full: &Polygon<f64>, reduced: &Polygon<f64>) -> f64 {
    full.xor(reduced).unsigned_area() / full.unsigned_area()
}

/// RDP with the tolerance bisected until it keeps at most `count` points.
fn rdp_at_count(full: &Polygon<f64>, count: usize) -> Polygon<f64> {
    let (mut lo, mut hi) = (0.0f64, 2000.0f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if full.simplify(mid).exterior().0.len() - 1 > count { lo = mid } else { hi = mid }
    }
    full.simplify(hi)
}

#[test]
fn vfl_fe_shape_error_next_to_rdp() {
    let half_short = FootprintSpec::DISSERTATION.footprint().unwrap().half_short_side_m();
    let (mut ours, mut theirs, mut counts) = (Vec::new(), Vec::new(), Vec::new());
    for seed in 1..=20u64 {
        let targets = ring(seed * 7919, 1000);
        let mut out = targets.clone();
        let rep = reduce::reduce(&targets, 100, half_short, &mut out);
        assert!(!rep.truncated);
        let full = polygon(&targets.iter().map(|t| t.position).collect::<Vec<_>>());
        let reduced = polygon(&out[..rep.output as usize].iter().map(|t| t.position).collect::<Vec<_>>());
        let rdp = rdp_at_count(&full, rep.output as usize);
        ours.push(shape_error(&full, &reduced));
        theirs.push(shape_error(&full, &rdp));
        counts.push(rep.output);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let worst = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    println!(
        "1000-point rings reduced to {}..{} points: VFL-FE shape error mean {:.3} % (worst {:.3} %), RDP at the same count mean {:.3} % (worst {:.3} %)",
        counts.iter().min().unwrap(),
        counts.iter().max().unwrap(),
        100.0 * mean(&ours),
        100.0 * worst(&ours),
        100.0 * mean(&theirs),
        100.0 * worst(&theirs)
    );
    // The reduction keeps the shape: well under 1 % of the area, and RDP (which optimises for
    // exactly this) is no more than a few times better.
    assert!(worst(&ours) < 0.01, "VFL-FE shape error {:.3} %", 100.0 * worst(&ours));
}
