//! What a run is judged by: front freshness, time without fire in view, separation, obstacle
//! incursions (avoidable and unavoidable apart, [`super::avoidability`]), control-limit
//! violations, planner effort, modes, map size.
//!
//! **Front freshness** is the share of the true front that some UAV's camera has seen within the
//! last [`FRESH_WINDOW_S`]. The true front is followed as material points: each point of a new
//! frame takes the last-seen time of the nearest point of the frame before (within
//! [`INHERIT_RADIUS_M`], else never seen), and every tick the points inside any footprint are
//! seen now. The initial front handed to the trackers at the start does not count as seen:
//! freshness starts at 0 and measures the cameras alone. It is sampled at every frame of the
//! truth, and its mean is over those samples.

use firetrack_core::Vec2;
use firetrack_core::tracker::{LinkCounts, Mode, TickOutput};
use serde::Serialize;

use super::truth::Frame;

/// How recently a front point must have been seen to be fresh, s.
pub const FRESH_WINDOW_S: f64 = 300.0;
/// Farthest a front point may lie from its predecessor on the frame before, m.
pub const INHERIT_RADIUS_M: f32 = 90.0;

/// The last time each point of the current true front was seen.
#[derive(Debug, Default)]
pub struct Freshness {
    points: Vec<Vec2>,
    last_seen: Vec<f64>,
}

impl Freshness {
    /// Follows the front to a new frame: each new point inherits from its nearest old point.
    pub fn new_frame(&mut self, frame: &Frame) {
        let grid = Grid::of(&self.points);
        let mut last_seen = Vec::with_capacity(frame.points.len());
        for p in &frame.points {
            let mut best = (INHERIT_RADIUS_M, f64::NEG_INFINITY);
            for i in grid.near(*p) {
                let d = self.points[i].distance(*p);
                if d <= best.0 {
                    best = (d, self.last_seen[i]);
                }
            }
            last_seen.push(best.1);
        }
        self.points.clone_from(&frame.points);
        self.last_seen = last_seen;
    }

    /// Marks the points of the current frame flagged in `inside` as seen at `t_s`.
    pub fn mark(&mut self, inside: &[bool], t_s: f64) {
        for (seen, inside) in self.last_seen.iter_mut().zip(inside) {
            if *inside {
                *seen = t_s;
            }
        }
    }

    /// The share of the current front seen within [`FRESH_WINDOW_S`] of `t_s` (0 without front).
    pub fn share(&self, t_s: f64) -> f64 {
        if self.last_seen.is_empty() {
            return 0.0;
        }
        let fresh = self.last_seen.iter().filter(|s| t_s - **s <= FRESH_WINDOW_S).count();
        fresh as f64 / self.last_seen.len() as f64
    }
}

/// Points filed in square cells of [`INHERIT_RADIUS_M`] over their bounding box, for
/// nearest-point queries within that radius. Only occupied cells take memory: the points are
/// sorted by cell (stably, so a cell lists its points in index order), and a query looks its
/// cells up by binary search. Memory follows the point count, never the extent (two rings
/// 12 700 km apart are as cheap as two side by side).
struct Grid {
    origin: Vec2,
    cols: i64,
    rows: i64,
    /// The cell of each entry of `order`, ascending.
    cells: Vec<i64>,
    /// Point indices, by cell.
    order: Vec<u32>,
}

impl Grid {
    fn of(points: &[Vec2]) -> Self {
        let lo = points
            .iter()
            .fold(Vec2::new(f32::INFINITY, f32::INFINITY), |a, p| Vec2::new(a.x.min(p.x), a.y.min(p.y)));
        let hi = points.iter().fold(Vec2::new(f32::NEG_INFINITY, f32::NEG_INFINITY), |a, p| {
            Vec2::new(a.x.max(p.x), a.y.max(p.y))
        });
        if points.is_empty() || !(lo.is_finite() && hi.is_finite()) {
            return Self { origin: Vec2::ZERO, cols: 0, rows: 0, cells: Vec::new(), order: Vec::new() };
        }
        let cols = ((hi.x - lo.x) / INHERIT_RADIUS_M) as i64 + 1;
        let rows = ((hi.y - lo.y) / INHERIT_RADIUS_M) as i64 + 1;
        let mut grid =
            Self { origin: lo, cols, rows, cells: Vec::new(), order: (0..points.len() as u32).collect() };
        let cell_of: Vec<i64> = points.iter().map(|p| grid.cell(*p)).collect();
        grid.order.sort_by_key(|&i| cell_of[i as usize]);
        grid.cells = grid.order.iter().map(|&i| cell_of[i as usize]).collect();
        grid
    }

    fn cell(&self, p: Vec2) -> i64 {
        let c = (((p.x - self.origin.x) / INHERIT_RADIUS_M) as i64).clamp(0, self.cols - 1);
        let r = (((p.y - self.origin.y) / INHERIT_RADIUS_M) as i64).clamp(0, self.rows - 1);
        r * self.cols + c
    }

    /// Indices of the points in the 3 × 3 cells about `p` (every point within the radius), row
    /// by row from the south-west.
    fn near(&self, p: Vec2) -> impl Iterator<Item = usize> + '_ {
        let c = ((p.x - self.origin.x) / INHERIT_RADIUS_M).floor() as i64;
        let r = ((p.y - self.origin.y) / INHERIT_RADIUS_M).floor() as i64;
        (r - 1..=r + 1).filter(move |row| (0..self.rows).contains(row)).flat_map(move |row| {
            let (c0, c1) = ((c - 1).max(0), (c + 1).min(self.cols - 1));
            let (a, b) = if c0 <= c1 {
                let base = row * self.cols;
                (
                    self.cells.partition_point(|&k| k < base + c0),
                    self.cells.partition_point(|&k| k <= base + c1),
                )
            } else {
                (0, 0)
            };
            self.order[a..b].iter().map(|&i| i as usize)
        })
    }
}

/// How often each mode chose the control, ticks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct ModeCounts {
    /// Tracking the fire line (Algorithm 1).
    pub track: u64,
    /// Flying to the nearest predicted point (Algorithm 2).
    pub nearest: u64,
    /// The obstacle reflex.
    pub reflex: u64,
    /// Straight and level: empty map or no plan.
    pub hold: u64,
    /// Flying to a zone nobody has seen for `cost.relocate_after_s`.
    pub relocate: u64,
}

impl ModeCounts {
    fn add(&mut self, mode: Mode) {
        match mode {
            Mode::Track => self.track += 1,
            Mode::Nearest => self.nearest += 1,
            Mode::Reflex => self.reflex += 1,
            Mode::Hold => self.hold += 1,
            Mode::Relocate => self.relocate += 1,
        }
    }

    fn merge(&mut self, o: &Self) {
        self.track += o.track;
        self.nearest += o.nearest;
        self.reflex += o.reflex;
        self.hold += o.hold;
        self.relocate += o.relocate;
    }
}

/// The planner's effort and result.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct PlannerStats {
    /// Ticks the planner ran.
    pub ticks: u64,
    /// Iterations, in total.
    pub iterations: u64,
    /// Cost-only evaluations, in total.
    pub cost_evaluations: u64,
    /// Cost-and-gradient evaluations, in total.
    pub gradient_evaluations: u64,
    /// Ticks that stopped on convergence (early-exit mode).
    pub converged: u64,
    /// Mean iterations per planned tick.
    pub iterations_mean: f64,
    /// Mean cost-only evaluations per planned tick.
    pub cost_evaluations_mean: f64,
    /// Most cost-only evaluations in one tick.
    pub cost_evaluations_max: u32,
    /// Mean cost-and-gradient evaluations per planned tick.
    pub gradient_evaluations_mean: f64,
    /// Most cost-and-gradient evaluations in one tick.
    pub gradient_evaluations_max: u32,
    /// Mean cost of the plans flown (finite costs only).
    pub cost_mean: Option<f64>,
    /// Least and greatest cost.
    pub cost_min: Option<f64>,
    /// Greatest cost.
    pub cost_max: Option<f64>,
    /// Plans whose cost was not finite.
    pub cost_not_finite: u64,
    #[serde(skip)]
    cost_sum: f64,
    #[serde(skip)]
    cost_n: u64,
}

impl PlannerStats {
    fn add(&mut self, s: &firetrack_core::plan::Status) {
        self.ticks += 1;
        self.iterations += u64::from(s.iterations);
        self.cost_evaluations += u64::from(s.cost_evaluations);
        self.gradient_evaluations += u64::from(s.gradient_evaluations);
        self.cost_evaluations_max = self.cost_evaluations_max.max(s.cost_evaluations);
        self.gradient_evaluations_max = self.gradient_evaluations_max.max(s.gradient_evaluations);
        if s.exit == firetrack_core::plan::Exit::Converged {
            self.converged += 1;
        }
        let c = f64::from(s.cost);
        if c.is_finite() {
            self.cost_sum += c;
            self.cost_n += 1;
            self.cost_min = Some(self.cost_min.map_or(c, |m| m.min(c)));
            self.cost_max = Some(self.cost_max.map_or(c, |m| m.max(c)));
        } else {
            self.cost_not_finite += 1;
        }
    }

    fn merge(&mut self, o: &Self) {
        self.ticks += o.ticks;
        self.iterations += o.iterations;
        self.cost_evaluations += o.cost_evaluations;
        self.gradient_evaluations += o.gradient_evaluations;
        self.cost_evaluations_max = self.cost_evaluations_max.max(o.cost_evaluations_max);
        self.gradient_evaluations_max = self.gradient_evaluations_max.max(o.gradient_evaluations_max);
        self.converged += o.converged;
        self.cost_not_finite += o.cost_not_finite;
        self.cost_sum += o.cost_sum;
        self.cost_n += o.cost_n;
        self.cost_min = opt(self.cost_min, o.cost_min, f64::min);
        self.cost_max = opt(self.cost_max, o.cost_max, f64::max);
    }

    fn finish(&mut self) {
        let per_tick = |total: u64| if self.ticks > 0 { total as f64 / self.ticks as f64 } else { 0.0 };
        self.iterations_mean = per_tick(self.iterations);
        self.cost_evaluations_mean = per_tick(self.cost_evaluations);
        self.gradient_evaluations_mean = per_tick(self.gradient_evaluations);
        self.cost_mean = (self.cost_n > 0).then(|| self.cost_sum / self.cost_n as f64);
    }
}

fn opt(a: Option<f64>, b: Option<f64>, f: fn(f64, f64) -> f64) -> Option<f64> {
    match (a, b) {
        (Some(x), Some(y)) => Some(f(x, y)),
        (x, None) => x,
        (None, y) => y,
    }
}

/// Size of the belief map.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct MapStats {
    /// Mean points over the ticks.
    pub mean: f64,
    /// Most points.
    pub max: u32,
    /// Points at the end.
    pub last: u32,
    /// Ticks VFL-FE reduced the targets.
    pub reduced_ticks: u64,
    /// Ticks the map was thinned, coarsened or refused part of an observation.
    pub degraded_ticks: u64,
    /// Ticks the predictor advanced the map.
    pub advanced_ticks: u64,
    /// Pairs of rings the advances merged (their fires met).
    pub rings_merged: u64,
    /// Rings the advances removed because they lay inside another.
    pub rings_inside_removed: u64,
    /// Pairs of crossing rings the advances left apart (see `map::AdvanceReport`).
    pub merges_refused: u64,
    /// Points the advances moved back because their move crossed their ring.
    pub points_reverted: u64,
    /// Rings an advance left wholly unmoved because their crossings could not be repaired.
    pub rings_frozen: u64,
    /// Ticks with seen lines the broadcast could not carry (more than `link::OBS_LINES`).
    pub lines_not_broadcast_ticks: u64,
    /// What the folds of every tick did with the sightings (own and teammates').
    pub folds: FoldTotals,
    #[serde(skip)]
    sum: f64,
    #[serde(skip)]
    n: u64,
}

/// Sums of the tracker's fold reports (`map::FoldReport`) over a run: what became of the
/// sightings.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct FoldTotals {
    /// Sighted points spliced into the belief.
    pub points_added: u64,
    /// Points of a belief line routed round a footprint that saw burned ground and no line.
    pub points_routed: u64,
    /// Belief points moved toward a sighting by their filter (`map.observation_sigma_m` > 0).
    pub points_updated: u64,
    /// Belief points a sighting replaced or showed not to be there.
    pub points_removed: u64,
    /// Sighted points outside their footprint, dropped.
    pub points_outside: u64,
    /// Sighted points dropped for lack of room.
    pub points_dropped: u64,
    /// Lines spliced in (or updating a stretch, replacing a ring, starting one).
    pub lines_spliced: u64,
    /// Lines that matched no ring and could not start one, or conflicted with a whole ring.
    pub lines_unmatched: u64,
    /// Ring updates refused because the result would not have been a simple ring, or (with
    /// noisy sightings) would have lost a quarter of its area: that ring kept its belief.
    pub splices_rejected: u64,
    /// Rings started by a sighting.
    pub rings_added: u64,
    /// Rings replaced whole by a closed line.
    pub rings_replaced: u64,
    /// Rings a footprint covered whole without seeing them: removed.
    pub rings_removed: u64,
}

impl FoldTotals {
    fn add(&mut self, f: &firetrack_core::map::FoldReport) {
        self.points_added += u64::from(f.points_added);
        self.points_routed += u64::from(f.points_routed);
        self.points_updated += u64::from(f.points_updated);
        self.points_removed += u64::from(f.points_removed);
        self.points_outside += u64::from(f.points_outside);
        self.points_dropped += u64::from(f.points_dropped);
        self.lines_spliced += u64::from(f.lines_spliced);
        self.lines_unmatched += u64::from(f.lines_unmatched);
        self.splices_rejected += u64::from(f.splices_rejected);
        self.rings_added += u64::from(f.rings_added);
        self.rings_replaced += u64::from(f.rings_replaced);
        self.rings_removed += u64::from(f.rings_removed);
    }
}

/// The predictor's retrainings.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct RetrainStats {
    /// Retrainings started.
    pub started: u64,
    /// Retrainings finished.
    pub finished: u64,
    /// Finished retrainings whose network replaced the flying one.
    pub swapped: u64,
}

/// One UAV's record over the run.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct UavStats {
    /// Team id (0-based; plots and logs say `uav1` for id 0).
    pub id: usize,
    /// Its policy.
    pub policy: String,
    /// Ticks it flew.
    pub ticks: u64,
    /// Ground distance flown, m.
    pub distance_m: f64,
    /// Seconds with a true fire point in its footprint.
    pub fire_in_view_s: f64,
    /// Controls returned outside the limits (before the model clamps them).
    pub control_limit_violations: u64,
    /// Controls with a component that is not finite (flown as straight and level instead).
    pub non_finite_controls: u64,
    /// Ticks spent inside an active obstacle polygon.
    pub obstacle_incursion_ticks: u64,
    /// Avoidable entries into an active obstacle polygon: some manoeuvre from where its camera
    /// first saw the obstacle would have kept out ([`super::avoidability`]), so the planner
    /// failed.
    pub obstacle_incursions: u64,
    /// The other entries: the obstacle was first seen too close for any manoeuvre of the
    /// family, or never seen at all.
    pub obstacle_incursions_unavoidable: u64,
    /// Ticks inside an obstacle that appeared on top of the UAV, until it got out (not
    /// incursions: nothing could have avoided them).
    pub obstacle_appeared_over_ticks: u64,
    /// Each entry into an obstacle, avoidable or not, with where the UAV's camera first saw
    /// that obstacle and what the best manoeuvre from there would have done.
    pub incursion_events: Vec<IncursionEvent>,
    /// Entries into a geofence: ticks its true position is inside one after a tick outside
    /// it (or at the first tick). Every flight computer knows every geofence from the start,
    /// so each one is the planner's failure.
    pub geofence_entries: u64,
    /// How the control was chosen (for greedy and loiter: the tracker's mode under the
    /// baseline's control, which replaces all but the reflex).
    pub modes: ModeCounts,
    /// The planner.
    pub planner: PlannerStats,
    /// The belief map.
    pub map_points: MapStats,
    /// The predictor's retrainings.
    pub retraining: RetrainStats,
    /// What its receiver accepted and dropped.
    pub received: LinkCounts,
    /// What its detector got wrong ([`super::camera::Detector`]).
    pub sensor: super::camera::DetectorCounts,
    /// When it failed, s (it flies no more and sends nothing), if it did.
    pub failed_at_s: Option<f64>,
    /// Its state at the end (or at its failure): x, y m, speed m/s, heading rad.
    pub final_state: [f64; 4],
}

/// A UAV's entry into an obstacle polygon.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct IncursionEvent {
    /// When it entered, s.
    pub t_s: f64,
    /// The obstacle's name.
    pub obstacle: String,
    /// When the obstacle first overlapped this UAV's footprint, s (`None`: never seen).
    pub first_seen_s: Option<f64>,
    /// The UAV's distance to the polygon then, m.
    pub first_seen_distance_m: Option<f64>,
    /// Its speed then, m/s.
    pub first_seen_speed_m_s: Option<f64>,
    /// Some manoeuvre of [`super::avoidability`]'s family, flown from the UAV's state at first
    /// sight, keeps out of the obstacle (`false` when it was never seen: its tracker never knew).
    pub avoidable: bool,
    /// The manoeuvre that keeps farthest from it, e.g. `left-brake` (`None`: never seen).
    pub best_manoeuvre: Option<String>,
    /// That manoeuvre's closest approach, m: the least signed distance to the polygon over its
    /// look-ahead (negative: even it goes inside).
    pub best_closest_approach_m: Option<f64>,
}

/// Where a UAV is relative to the active obstacles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Contact {
    /// Outside them all.
    Clear,
    /// Inside one it flew into.
    Entered,
    /// Inside only obstacles that appeared on top of it.
    AppearedOver,
}

impl UavStats {
    /// A record for UAV `id` under `policy`.
    pub fn new(id: usize, policy: &str) -> Self {
        Self { id, policy: policy.to_owned(), ..Self::default() }
    }

    /// Records an entry into an obstacle, counted as avoidable or not.
    pub fn incursion(&mut self, event: IncursionEvent) {
        if event.avoidable {
            self.obstacle_incursions += 1;
        } else {
            self.obstacle_incursions_unavoidable += 1;
        }
        self.incursion_events.push(event);
    }

    /// Adds one tick: the output, whether the control was within the limits, whether fire was
    /// in view, the distance flown, and where the UAV is relative to the active obstacles.
    pub fn tick(
        &mut self,
        out: &TickOutput,
        within_limits: bool,
        saw_fire: bool,
        step_m: f64,
        contact: Contact,
    ) {
        let in_obstacle = contact == Contact::Entered;
        if contact == Contact::AppearedOver {
            self.obstacle_appeared_over_ticks += 1;
        }
        self.ticks += 1;
        self.distance_m += step_m;
        if saw_fire {
            self.fire_in_view_s += 1.0;
        }
        if !within_limits {
            self.control_limit_violations += 1;
        }
        if in_obstacle {
            self.obstacle_incursion_ticks += 1;
        }
        let r = &out.report;
        self.modes.add(r.mode);
        if let Some(s) = &r.plan {
            self.planner.add(s);
        }
        let m = &mut self.map_points;
        m.sum += f64::from(r.map_points);
        m.n += 1;
        m.max = m.max.max(r.map_points);
        m.last = r.map_points;
        m.reduced_ticks += u64::from(r.reduced);
        m.degraded_ticks += u64::from(r.map_degraded);
        if let Some(a) = &r.advance {
            m.advanced_ticks += 1;
            m.rings_merged += u64::from(a.rings_merged);
            m.rings_inside_removed += u64::from(a.rings_inside_removed);
            m.merges_refused += u64::from(a.merges_refused);
            m.points_reverted += u64::from(a.reverted);
            m.rings_frozen += u64::from(a.rings_frozen);
        }
        m.lines_not_broadcast_ticks += u64::from(r.lines_not_broadcast > 0);
        m.folds.add(&r.folds);
        if let Some(p) = &r.predictor {
            if p.started.is_some() {
                self.retraining.started += 1;
            }
            if let firetrack_core::predict::Status::Finished(o) = p.slice.status {
                self.retraining.finished += 1;
                self.retraining.swapped += u64::from(o.swapped);
            }
        }
        self.received = r.link;
    }

    /// Completes the means.
    pub fn finish(&mut self) {
        self.planner.finish();
        let m = &mut self.map_points;
        m.mean = if m.n > 0 { m.sum / m.n as f64 } else { 0.0 };
    }
}

/// The front's freshness over the run.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct FreshnessStats {
    /// The window, s.
    pub window_s: f64,
    /// Mean share over the samples.
    pub mean: f64,
    /// Share at the end.
    pub last: f64,
    /// Greatest share.
    pub max: f64,
    /// Samples `[t_s, share]`, one per frame of the truth.
    pub series: Vec<[f64; 2]>,
}

/// The team's metrics over the run.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct TeamMetrics {
    /// Front freshness: the share of true front points seen in the last 300 s.
    #[serde(rename = "front_freshness")]
    pub freshness: FreshnessStats,
    /// Seconds with no true fire point in any UAV's footprint.
    pub no_fire_in_view_s: f64,
    /// The same, as a share of the run.
    pub no_fire_in_view_share: f64,
    /// Least distance between two flying UAVs, m (`null` with one UAV); a failed UAV no
    /// longer flies and no longer counts.
    pub min_separation_m: Option<f64>,
    /// When it happened, s.
    pub min_separation_at_s: Option<f64>,
    /// Ticks any UAV spent inside an active obstacle.
    pub obstacle_incursion_ticks: u64,
    /// Avoidable entries of UAVs into active obstacles ([`UavStats::obstacle_incursions`]).
    pub obstacle_incursions: u64,
    /// Unavoidable entries ([`UavStats::obstacle_incursions_unavoidable`]).
    pub obstacle_incursions_unavoidable: u64,
    /// Ticks UAVs spent inside obstacles that appeared on top of them (not incursions).
    pub obstacle_appeared_over_ticks: u64,
    /// Entries of UAVs into geofences ([`UavStats::geofence_entries`]).
    pub geofence_entries: u64,
    /// Controls returned outside the limits, all UAVs.
    pub control_limit_violations: u64,
    /// Controls that were not finite, all UAVs.
    pub non_finite_controls: u64,
    /// The planners, all UAVs.
    pub planner: PlannerStats,
    /// Modes, all UAVs.
    pub modes: ModeCounts,
    /// Mean belief-map points over UAVs and ticks, and the most any UAV held.
    pub map_points_mean: f64,
    /// Most points any map held.
    pub map_points_max: u32,
    /// The team's belief against the truth (eq 15), with and without prediction, every
    /// 100 s from 600 s ([`super::prediction`]).
    pub prediction: Vec<super::prediction::Sample>,
}

/// Accumulates the team metrics tick by tick.
#[derive(Debug, Default)]
pub struct Team {
    /// The front's last-seen times.
    pub freshness: Freshness,
    metrics: TeamMetrics,
    ticks: u64,
}

impl Team {
    /// Records one tick's team facts: any fire in view, the flying UAVs' positions.
    pub fn tick(&mut self, t_s: f64, fire_in_view: bool, positions: &[Vec2]) {
        self.ticks += 1;
        if !fire_in_view {
            self.metrics.no_fire_in_view_s += 1.0;
        }
        for (i, a) in positions.iter().enumerate() {
            for b in positions.iter().skip(i + 1) {
                let d = f64::from(a.distance(*b));
                if self.metrics.min_separation_m.is_none_or(|m| d < m) {
                    self.metrics.min_separation_m = Some(d);
                    self.metrics.min_separation_at_s = Some(t_s);
                }
            }
        }
    }

    /// Samples the freshness at `t_s`; returns the share.
    pub fn sample_freshness(&mut self, t_s: f64) -> f64 {
        let share = self.freshness.share(t_s);
        self.metrics.freshness.series.push([t_s, share]);
        share
    }

    /// The least separation so far, m.
    pub fn min_separation_m(&self) -> Option<f64> {
        self.metrics.min_separation_m
    }

    /// Seconds without fire in view so far.
    pub fn no_fire_in_view_s(&self) -> f64 {
        self.metrics.no_fire_in_view_s
    }

    /// The team metrics, with the UAVs' records summed in.
    pub fn finish(mut self, uavs: &[UavStats], prediction: Vec<super::prediction::Sample>) -> TeamMetrics {
        let m = &mut self.metrics;
        m.prediction = prediction;
        m.freshness.window_s = FRESH_WINDOW_S;
        let series = &m.freshness.series;
        m.freshness.mean = if series.is_empty() {
            0.0
        } else {
            series.iter().map(|s| s[1]).sum::<f64>() / series.len() as f64
        };
        m.freshness.last = series.last().map_or(0.0, |s| s[1]);
        m.freshness.max = series.iter().map(|s| s[1]).fold(0.0, f64::max);
        m.no_fire_in_view_share = if self.ticks > 0 { m.no_fire_in_view_s / self.ticks as f64 } else { 0.0 };
        let (mut sum, mut n) = (0.0, 0u64);
        for u in uavs {
            m.obstacle_incursion_ticks += u.obstacle_incursion_ticks;
            m.obstacle_incursions += u.obstacle_incursions;
            m.obstacle_incursions_unavoidable += u.obstacle_incursions_unavoidable;
            m.obstacle_appeared_over_ticks += u.obstacle_appeared_over_ticks;
            m.geofence_entries += u.geofence_entries;
            m.control_limit_violations += u.control_limit_violations;
            m.non_finite_controls += u.non_finite_controls;
            m.planner.merge(&u.planner);
            m.modes.merge(&u.modes);
            m.map_points_max = m.map_points_max.max(u.map_points.max);
            sum += u.map_points.sum;
            n += u.map_points.n;
        }
        m.planner.finish();
        m.map_points_mean = if n > 0 { sum / n as f64 } else { 0.0 };
        self.metrics
    }
}

/// The receivers' counts summed over the team.
pub fn received_total(uavs: &[UavStats]) -> LinkCounts {
    let mut total = LinkCounts::default();
    for u in uavs {
        total.add(&u.received);
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fire::{Front, Ring};

    fn frame(r: f64, n: usize) -> Frame {
        let ring = Ring::new(
            (0..n)
                .map(|i| {
                    let a = i as f64 / n as f64 * std::f64::consts::TAU;
                    (r * a.cos(), r * a.sin())
                })
                .collect(),
        );
        Frame::from_front(&Front { t_s: 0.0, rings: vec![ring] })
    }

    #[test]
    fn rings_a_continent_apart_cost_no_more_than_rings_side_by_side() {
        // Two small rings 12 700 km apart: a grid over the bounding box would hold 4.5e10 cells.
        let ring = |x0: f64| {
            Ring::new((0..8).map(|i| (x0 + 10.0 * f64::from(i % 4), 10.0 * f64::from(i / 4))).collect())
        };
        let far = Frame::from_front(&Front { t_s: 0.0, rings: vec![ring(0.0), ring(1.27e7)] });
        let mut f = Freshness::default();
        f.new_frame(&far);
        f.mark(&[true; 16], 5.0);
        f.new_frame(&far);
        assert_eq!(f.share(5.0), 1.0, "each point inherits from itself across the gap");
        let grid = Grid::of(&far.points);
        assert_eq!(grid.order.len(), 16);
        assert_eq!(grid.near(far.points[12]).filter(|&i| i >= 8).count(), 8);
        assert_eq!(grid.near(far.points[0]).filter(|&i| i >= 8).count(), 0);
    }

    #[test]
    fn freshness_follows_the_front_and_expires() {
        let mut f = Freshness::default();
        let a = frame(1000.0, 100);
        f.new_frame(&a);
        assert_eq!(f.share(0.0), 0.0);
        // Seen: the first quarter.
        let inside: Vec<bool> = (0..100).map(|i| i < 25).collect();
        f.mark(&inside, 10.0);
        assert_eq!(f.share(10.0), 0.25);
        // The front grows by 20 m and gets more points: the same quarter is still fresh.
        f.new_frame(&frame(1020.0, 120));
        assert!((f.share(20.0) - 0.25).abs() < 0.02, "{}", f.share(20.0));
        assert_eq!(f.share(10.0 + FRESH_WINDOW_S + 1.0), 0.0, "expired");
        // A jump beyond the inheritance radius forgets everything.
        f.new_frame(&frame(1200.0, 120));
        assert_eq!(f.share(20.0), 0.0);
    }

    #[test]
    fn separation_and_blind_time() {
        let mut t = Team::default();
        t.tick(300.0, true, &[Vec2::new(0.0, 0.0), Vec2::new(300.0, 400.0)]);
        t.tick(301.0, false, &[Vec2::new(0.0, 0.0), Vec2::new(30.0, 40.0), Vec2::new(1000.0, 0.0)]);
        t.tick(302.0, false, &[Vec2::new(0.0, 0.0)]);
        assert_eq!(t.min_separation_m(), Some(50.0));
        let m = t.finish(&[], Vec::new());
        assert_eq!(m.min_separation_at_s, Some(301.0));
        assert_eq!(m.no_fire_in_view_s, 2.0);
        assert!((m.no_fire_in_view_share - 2.0 / 3.0).abs() < 1e-12);
    }
}
