//! What each map operation did: every call returns its report, so nothing is reduced, dropped
//! or refused silently.

/// What [`Map::load_front`](super::Map::load_front) did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadReport {
    /// Points stored.
    pub points: u32,
    /// Rings stored.
    pub rings: u32,
    /// The front had more points than the map holds and was thinned to fit.
    pub reduced: bool,
}

/// What [`Map::fold_observation`](super::Map::fold_observation) did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FoldReport {
    /// Observed points spliced in.
    pub points_added: u32,
    /// Points of a line routed round a footprint that saw burned ground and no line.
    pub points_routed: u32,
    /// Belief points inside the footprint removed.
    pub points_removed: u32,
    /// Belief points inside the footprint moved toward what it saw by their filter's gain
    /// (only with `map.observation_sigma_m` above 0).
    pub points_updated: u32,
    /// Line points outside the footprint, dropped.
    pub points_outside: u32,
    /// Line points dropped for lack of room even after reducing the map.
    pub points_dropped: u32,
    /// Lines spliced into a ring (or replacing one, or starting one).
    pub lines_spliced: u32,
    /// Lines far from every ring and too short to start one, in conflict with a whole-ring
    /// observation, or (with noisy sightings) matched to a ring none of whose points the
    /// footprint holds (the line crosses one of its edges' middle): dropped.
    pub lines_unmatched: u32,
    /// Ring updates refused because the result would not be a simple counter-clockwise ring
    /// (or, with noisy sightings, would enclose less than three quarters of its area): that
    /// ring kept its belief.
    pub splices_rejected: u32,
    /// Rings started by lines far from every ring.
    pub rings_added: u32,
    /// Rings replaced whole by a closed line.
    pub rings_replaced: u32,
    /// Rings that lay wholly inside the footprint and were not seen: removed.
    pub rings_removed: u32,
    /// The map was thinned to make room for the observation.
    pub reduced: bool,
    /// A buffer overflowed although room had been made: nothing was changed.
    pub abandoned: bool,
    /// Sum of the distances from observed points to the predicted belief they replaced, m.
    pub disagreement_sum_m: f32,
    /// Largest such distance, m.
    pub disagreement_max_m: f32,
    /// Observed points that replaced a predicted belief.
    pub disagreement_count: u32,
}

impl FoldReport {
    /// Mean distance from observed points to the predicted belief they replaced, m; `None`
    /// when they replaced no prediction.
    pub fn disagreement_mean_m(&self) -> Option<f32> {
        (self.disagreement_count > 0).then(|| self.disagreement_sum_m / self.disagreement_count as f32)
    }

    /// Adds `other`'s counts to these (flags or'ed, the largest disagreement kept): the sum
    /// of several folds.
    pub fn add(&mut self, other: &Self) {
        self.points_added += other.points_added;
        self.points_routed += other.points_routed;
        self.points_removed += other.points_removed;
        self.points_updated += other.points_updated;
        self.points_outside += other.points_outside;
        self.points_dropped += other.points_dropped;
        self.lines_spliced += other.lines_spliced;
        self.lines_unmatched += other.lines_unmatched;
        self.splices_rejected += other.splices_rejected;
        self.rings_added += other.rings_added;
        self.rings_replaced += other.rings_replaced;
        self.rings_removed += other.rings_removed;
        self.reduced |= other.reduced;
        self.abandoned |= other.abandoned;
        self.disagreement_sum_m += other.disagreement_sum_m;
        self.disagreement_max_m = self.disagreement_max_m.max(other.disagreement_max_m);
        self.disagreement_count += other.disagreement_count;
    }

    /// True when something was reduced, dropped, refused or abandoned.
    pub fn degraded(&self) -> bool {
        self.reduced
            || self.abandoned
            || self.points_dropped > 0
            || self.splices_rejected > 0
            || self.lines_unmatched > 0
    }
}

/// What [`Map::advance`](super::Map::advance) did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AdvanceReport {
    /// Points moved by the forecast.
    pub moved: u32,
    /// Points that stayed because their forecast moved them inward across their ring.
    pub held: u32,
    /// Points moved back to where they were, because their move crossed the ring.
    pub reverted: u32,
    /// Rings that kept all their old positions (crossings not repaired otherwise).
    pub rings_frozen: u32,
    /// Pairs of rings that crossed and were replaced by the outline of their union (two
    /// fires that met; the stretches inside the other fire are burned ground, not front).
    pub rings_merged: u32,
    /// Rings that lay wholly inside another and were removed.
    pub rings_inside_removed: u32,
    /// Pairs of crossing rings left apart: they touched without crossing, crossed more than
    /// 64 times, or their union would not have fitted or been a simple ring.
    pub merges_refused: u32,
}

/// What [`Map::resample`](super::Map::resample) did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ResampleReport {
    /// Spacing used, m: `map.point_spacing_m`, or more when the map would overflow.
    pub spacing_m: f32,
    /// The spacing was widened to fit the map's capacity: the belief is coarser than asked.
    pub coarsened: bool,
    /// Points interpolated into long edges.
    pub inserted: u32,
    /// Points merged into a close neighbour.
    pub merged: u32,
    /// Rings left as they were because resampling would have broken them.
    pub rings_kept: u32,
    /// Even the widest spacing overflowed: the map is unchanged.
    pub abandoned: bool,
}
