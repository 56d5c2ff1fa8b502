//! What the integration tests share: the camera's view of a scripted fire.

use firetrack_core::Vec2;
use firetrack_core::camera::View;

/// The runs of the true ring inside the footprint `view`, in ring order, each of two points or
/// more: what the host's camera hands the tracker as open lines. A ring wholly inside is one
/// run from its first point.
pub fn seen_runs(ring: &[Vec2], view: &View) -> Vec<Vec<Vec2>> {
    let inside: Vec<bool> = ring.iter().map(|p| view.contains(*p)).collect();
    if inside.iter().all(|b| *b) {
        return vec![ring.to_vec()];
    }
    // Start after an outside point so that no run wraps.
    let start = inside.iter().position(|b| !b).unwrap_or(0);
    let mut runs = Vec::new();
    let mut run = Vec::new();
    for k in 1..=ring.len() {
        let i = (start + k) % ring.len();
        if inside[i] {
            run.push(ring[i]);
        } else if !run.is_empty() {
            runs.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs.into_iter().filter(|r| r.len() >= 2).collect()
}
