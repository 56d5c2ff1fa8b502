//! The fire belief map: where the flight computer believes the fire line is (§2.4, eq 32, 38).
//!
//! A [`Map<N>`](Map) holds up to `N` fire [`Point`]s (default 1024) in fixed buffers. The points
//! form *rings*: closed fire lines, each stored contiguously, counter-clockwise (burned area on
//! the left), and simple (no edge crosses another) after every operation. The burned region
//! is the union of the rings' interiors; rings that cross after an advance (two fires that
//! met) are replaced by the outline of their union, and a ring inside another is removed, so
//! no stretch of fire line lies on another fire's burned ground (where a planner would chase
//! it). Unburned islands (clockwise rings, and the holes such a union can enclose) are not
//! represented. Along a ring, adjacent points closer than
//! `D_f` (`map.zone_distance_m`, eq 38) belong to one *zone*; every zone is a contiguous run of
//! its ring.
//!
//! One control tick of the tracker, in order (each call is bounded, see `# Memory`):
//!
//! 1. [`Map::fold_observation`] for each footprint of this tick (own and teammates'): inside
//!    that footprint the belief is replaced by what it saw, a line or burned or unburned ground.
//! 2. every Δk, [`Map::advance`] with the predictor: unobserved points move, observed ones stay.
//! 3. [`Map::resample`]: rings get points every `map.point_spacing_m`, so a growing front gains
//!    points; a map that would overflow is coarsened, and the report says so.
//!
//! # Noisy sightings
//! With `map.observation_sigma_m` (σₒ) above 0 the map is a filter: each [`Point`] holds an
//! uncertainty σ across the front ([`Point::sigma_m`]) that grows by
//! `map.uncertainty_growth_m_s` while it goes unseen. A frame that sees a line through a stretch
//! of belief moves each of the stretch's points along its normal toward the mean of the sighted
//! points nearest it and its neighbours', by the gain σ² / (σ² + σₒ²/k) for k points, and
//! shrinks σ to match; so a stretch seen in many noisy frames converges on their mean, and the
//! ring keeps its points and their order instead of taking each frame's jitter. A stretch or
//! ring the footprint covers but the frame did not match stays whenever the frame reported a
//! point (inside the footprint or, moved by the noise, outside it): burned ground stays
//! burned. A fold that would take a quarter of a ring's area is refused. A young ring (fewer
//! than four pooling windows of points), a stretch whose sightings lie further off than its σ
//! allows, and a line the belief cannot take are replaced or spliced in as the means of runs
//! of sighted points, each with σ = σₒ, as exact sightings are.
//!
//! A rejected input (non-finite value, ring too small, …) returns an [`Error`] and leaves the
//! map untouched. A full map never panics and never drops data silently: every report carries
//! what was reduced, dropped or refused.
//!
//! # Memory
//! `size_of::<Map<N>>()` = 2 × (20·N + 8) bytes of point buffers (the map and a scratch copy
//! that every operation writes into before committing) + 2·1024 + 3·N bytes of a spatial hash
//! and its edge marks + 56 bytes of settings: 46 152 bytes for N = 1024. Nothing else, no
//! heap; the merge check of an advance takes 2·N + 2 KiB of stack, a fold N bytes (which points
//! its footprint covers), and 2.5 KiB more with noisy sightings (a stretch's sums).
//!
//! Work, n = points in the map, m = points seen: [`Map::fold_observation`] O(n + m·(n + 32))
//! plus, per changed ring, a check of its new edges against the others; [`Map::advance`] n
//! network evaluations plus at most 9 full simplicity checks per ring, and for each pair of
//! rings whose bounding boxes overlap the edges inside both boxes compared (≤ n²/4 segment
//! tests), per merge an O(n + 64·steps) walk; [`Map::resample`] O(n)
//! per pass, at most 24 passes, plus a check of each ring's new edges. A check files every edge
//! in a spatial hash (cells the size of the longest edge) and tests each new edge against the
//! edges of the 3 × 3 cells around it: O(n + new·k) for evenly spaced points, k ≈ 10 edges
//! nearby; O(n²) in the worst case (one edge far longer than the others), ≤ n²/2 = 524 288
//! segment tests for n = 1024. Host figures (`benches/benches/predictor.rs`, 880 points): fold
//! of one footprint 66 µs, resample 79 µs, advance 0.70 ms.
//!
//! # Panics
//! Never.

use crate::camera::View;
use crate::config::{self, MapConfig};
use crate::geometry::{Vec2, distance_to_segment, encloses, segments_touch};
use crate::math;

/// Most rings a map holds.
pub const MAX_RINGS: usize = 64;

/// Most fire lines one observation may carry.
pub const MAX_LINES: usize = 32;

/// Fewest points of a ring.
pub const MIN_RING_POINTS: usize = 3;

/// Buckets of the spatial hash used to check rings for crossings.
const GRID_BUCKETS: usize = 1024;
const NIL: u16 = u16::MAX;
/// Crossing repairs tried per ring after an advance before the ring keeps its old positions.
const MAX_REPAIR_ROUNDS: usize = 8;
/// Spacing increases (×1.25 each) tried when resampling would overfill the map.
const MAX_SPACING_ROUNDS: usize = 24;
/// Resampling keeps a ring as it was when the result would enclose less than this share of
/// its area.
const KEPT_AREA_SHARE: f32 = 0.5;
/// With noisy sightings, a fold keeps a ring as it was when the result would enclose less
/// than this share of its area.
const KEPT_FOLD_AREA_SHARE: f32 = 0.75;
/// How far outside a footprint over burned ground the belief's line is routed, per ring, m.
const DETOUR_MARGIN_M: f32 = 0.5;
/// Consecutive points closer than this are one point, m.
const SAME_POINT_M: f32 = 1e-3;

/// One fire point of the belief.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// Position, m.
    pub position: Vec2,
    /// When it was last observed, s (for a point made by resampling: the older of its
    /// neighbours' times; for a loaded front: the load time).
    pub observed_s: f32,
    /// Index of its ring, in ring order (rings are stored in this order).
    pub ring: u16,
    /// Its zone (eq 38), numbered over the whole map in storage order.
    pub zone: u16,
    /// `true` while its position is an observation that has not been advanced since; `false`
    /// for predicted and interpolated points.
    pub observed: bool,
    /// Its position's uncertainty across the front at `observed_s`: one standard deviation, in
    /// tenths of a metre (saturating at 6553.5 m; it fills the struct's padding). 0 for an
    /// exact sighting and a loaded front. See [`Point::sigma_m`].
    pub sigma_dm: u16,
}

impl Point {
    /// One standard deviation of its position across the front at `observed_s`, m. It grows
    /// by `map.uncertainty_growth_m_s` each second after that.
    pub fn sigma_m(&self) -> f32 {
        f32::from(self.sigma_dm) * 0.1
    }
}

/// `sigma_m` in tenths of a metre, saturating (NaN gives 0).
fn sigma_dm(sigma_m: f32) -> u16 {
    libm::roundf(sigma_m * 10.0) as u16
}

/// A piece of fire line seen in one footprint: ordered counter-clockwise along the front
/// (burned area on the left), as the camera traced it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line<'a> {
    /// Points along the line. Points outside the footprint are dropped (and counted).
    pub points: &'a [Vec2],
    /// `true` when the footprint saw a whole ring (a fire entirely inside it).
    pub closed: bool,
}

/// Where a group of fire points is: the centre and size of its zone. Fire spread depends on
/// the direction of the front more than on where it is, so the predictor reads a point in its
/// zone's frame: zones of different sizes under the same wind then look alike to it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Mean position of the zone's points (the zone centre of §2.4), m.
    pub centre: Vec2,
    /// Root-mean-square distance of its points from the centre, at least [`Frame::MIN_RADIUS_M`], m.
    pub radius_m: f32,
}

impl Frame {
    /// Smallest radius a frame reports, m: a zone of one point still has a frame.
    pub const MIN_RADIUS_M: f32 = 1.0;

    /// The frame of `positions` (the frame at the origin for none), through [`FrameSum`].
    pub fn of(positions: impl Iterator<Item = Vec2>) -> Self {
        let mut sum = FrameSum::default();
        for p in positions {
            sum.add(p);
        }
        sum.frame()
    }

    /// A position as the network reads it: relative to the centre, in radii.
    #[inline]
    pub fn input(&self, p: Vec2) -> [f32; 2] {
        let u = (p - self.centre) * (1.0 / self.radius_m);
        [u.x, u.y]
    }
}

/// A [`Frame`] being summed one point at a time (so that work on it can be sliced). Sums run
/// from the first point, so kilometre coordinates lose no precision.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameSum {
    origin: Vec2,
    sum: Vec2,
    sum_sq: f32,
    count: u32,
}

impl FrameSum {
    /// Adds a point.
    pub fn add(&mut self, p: Vec2) {
        if self.count == 0 {
            self.origin = p;
        }
        let d = p - self.origin;
        self.sum = self.sum + d;
        self.sum_sq += d.norm_sq();
        self.count += 1;
    }

    /// The frame of the points added.
    pub fn frame(&self) -> Frame {
        if self.count == 0 {
            return Frame { centre: Vec2::ZERO, radius_m: Frame::MIN_RADIUS_M };
        }
        let k = 1.0 / self.count as f32;
        let mean = self.sum * k;
        let variance = (self.sum_sq * k - mean.norm_sq()).max(0.0);
        Frame { centre: self.origin + mean, radius_m: math::sqrt(variance).max(Frame::MIN_RADIUS_M) }
    }
}

/// Predicts where a fire point will be one span later: the network, or a baseline.
pub trait Forecast {
    /// The span the forecast covers, s.
    fn span_s(&self) -> f32;

    /// Where the fire point at `p`, of the zone `frame`, will be one span later.
    fn forecast(&self, frame: &Frame, p: Vec2) -> Vec2;

    /// [`Forecast::forecast`] in place for several points of one zone (override to batch).
    fn forecast_batch(&self, frame: &Frame, points: &mut [Vec2]) {
        for p in points {
            *p = self.forecast(frame, *p);
        }
    }
}

/// The persistence baseline: the fire does not move.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Persistence {
    /// The span, s.
    pub span_s: f32,
}

impl Forecast for Persistence {
    fn span_s(&self) -> f32 {
        self.span_s
    }

    fn forecast(&self, _frame: &Frame, p: Vec2) -> Vec2 {
        p
    }
}

/// Why the map refused an input. The map is unchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// A time is NaN or infinite.
    NonFiniteTime,
    /// A point has a NaN or infinite coordinate.
    NonFinitePoint,
    /// A ring (or closed line) has fewer than [`MIN_RING_POINTS`] points.
    RingTooSmall,
    /// An open line has no point.
    EmptyLine,
    /// More than [`MAX_RINGS`] rings.
    TooManyRings,
    /// More than [`MAX_LINES`] lines in one observation.
    TooManyLines,
    /// More points than the map holds, and reducing them would break a ring.
    TooManyPoints,
    /// A ring runs clockwise (an unburned island; not supported).
    NotCounterClockwise,
    /// A ring crosses or touches itself.
    NotSimple,
    /// `now_s` is earlier than the last advance.
    TimeWentBackwards,
    /// The forecast's span is not a finite positive number.
    BadSpan,
}

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::NonFiniteTime => "map: time is not finite",
            Self::NonFinitePoint => "map: a point has a non-finite coordinate",
            Self::RingTooSmall => "map: a ring has fewer than 3 points",
            Self::EmptyLine => "map: an observed line has no point",
            Self::TooManyRings => "map: more rings than the map holds",
            Self::TooManyLines => "map: more lines in one observation than accepted",
            Self::TooManyPoints => "map: more points than the map holds",
            Self::NotCounterClockwise => "map: a ring runs clockwise",
            Self::NotSimple => "map: a ring crosses itself",
            Self::TimeWentBackwards => "map: time is earlier than the last advance",
            Self::BadSpan => "map: the forecast span is not finite and positive",
        })
    }
}

impl core::error::Error for Error {}

/// What [`Map::load_front`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadReport {
    /// Points stored.
    pub points: u32,
    /// Rings stored.
    pub rings: u32,
    /// The front had more points than the map holds and was thinned to fit.
    pub reduced: bool,
}

/// What [`Map::fold_observation`] did.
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

/// What [`Map::advance`] did.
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

/// What [`Map::resample`] did.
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

/// The fire belief: rings of fire points in fixed buffers. See the [module](self) docs.
///
/// # Errors
/// Each operation's typed [`Error`]; a refused call changes nothing.
///
/// # Panics
/// Never.
///
/// # Memory
/// 46 152 bytes for `N = 1024`: see the [module](self) docs for the layout and the work bounds.
#[derive(Clone, Debug)]
pub struct Map<const N: usize = 1024> {
    zone_distance_m: f32,
    spacing_m: f32,
    match_distance_m: f32,
    filter: Option<Filter>,
    points: heapless::Vec<Point, N>,
    scratch: heapless::Vec<Point, N>,
    grid: Grid<N>,
    advanced_s: f32,
    rings: usize,
    zones: usize,
}

impl<const N: usize> Map<N> {
    /// An empty map.
    ///
    /// # Errors
    /// [`config::Error`] for an impossible map configuration.
    pub fn new(config: &MapConfig) -> Result<Self, config::Error> {
        const { assert!(N >= 2 * MIN_RING_POINTS && N < NIL as usize, "map capacity must lie in [6, 65534]") };
        config.validate()?;
        Ok(Self {
            zone_distance_m: config.zone_distance_m,
            spacing_m: config.point_spacing_m,
            match_distance_m: config.match_distance_m,
            filter: Filter::new(config),
            points: heapless::Vec::new(),
            scratch: heapless::Vec::new(),
            grid: Grid { heads: [NIL; GRID_BUCKETS], next: [NIL; N], marks: [false; N] },
            advanced_s: f32::NEG_INFINITY,
            rings: 0,
            zones: 0,
        })
    }

    /// Capacity in points.
    pub const CAPACITY: usize = N;

    /// Neighbours on either side a spliced sighting is smoothed over (0: exact sightings).
    fn pool(&self) -> usize {
        self.filter.map_or(0, |f| f.pool)
    }

    /// Uncertainty given to a sighted point that no belief point averages, 0.1 m.
    fn sigma_dm(&self) -> u16 {
        self.filter.map_or(0, |f| sigma_dm(f.sigma_m))
    }

    /// All points, ring after ring.
    pub fn points(&self) -> &[Point] {
        &self.points
    }

    /// Points held.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when the map holds no point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Rings held.
    pub fn ring_count(&self) -> usize {
        self.rings
    }

    /// Zones (eq 38) over all rings.
    pub fn zone_count(&self) -> usize {
        self.zones
    }

    /// The rings, each a counter-clockwise slice of points.
    pub fn rings(&self) -> impl Iterator<Item = &[Point]> + '_ {
        ring_ranges(&self.points).map(|(a, b)| self.points.get(a..b).unwrap_or(&[]))
    }

    /// Time of the last [`Map::advance`] (or load), s: the time predicted points refer to.
    pub fn advanced_s(&self) -> f32 {
        self.advanced_s
    }

    /// Replaces the whole belief by `rings` (e.g. the true front at 300 s), every point
    /// observed at `now_s`. A front with more points than the map holds is thinned evenly.
    ///
    /// # Errors
    /// [`Error::NonFiniteTime`], [`Error::NonFinitePoint`], [`Error::RingTooSmall`],
    /// [`Error::TooManyRings`], [`Error::NotCounterClockwise`], [`Error::NotSimple`]
    /// (including repeated consecutive points), [`Error::TooManyPoints`] when thinning would
    /// break a ring. The map is unchanged on error.
    pub fn load_front(&mut self, now_s: f32, rings: &[&[Vec2]]) -> Result<LoadReport, Error> {
        if !now_s.is_finite() {
            return Err(Error::NonFiniteTime);
        }
        if rings.len() > MAX_RINGS {
            return Err(Error::TooManyRings);
        }
        for ring in rings {
            if ring.iter().any(|p| !p.is_finite()) {
                return Err(Error::NonFinitePoint);
            }
            if ring.len() < MIN_RING_POINTS {
                return Err(Error::RingTooSmall);
            }
        }
        let total: usize = rings.iter().map(|r| r.len()).sum();
        let reduced = total > N;
        // Each ring keeps its share of the capacity, at least MIN_RING_POINTS.
        let share = N.saturating_sub(MIN_RING_POINTS * rings.len());
        self.scratch.clear();
        for (r, ring) in rings.iter().enumerate() {
            let n = ring.len();
            let keep = if reduced { (n * share / total).max(MIN_RING_POINTS).min(n) } else { n };
            let start = self.scratch.len();
            for k in 0..keep {
                let Some(&position) = ring.get(k * n / keep) else { continue };
                let point = Point {
                    position,
                    observed_s: now_s,
                    ring: r as u16,
                    zone: 0,
                    observed: true,
                    sigma_dm: 0,
                };
                if self.scratch.push(point).is_err() {
                    return Err(Error::TooManyPoints);
                }
            }
            let slice = self.scratch.get(start..).unwrap_or(&[]);
            if let Err(e) = check_ring(&mut self.grid, slice) {
                return Err(if reduced { Error::TooManyPoints } else { e });
            }
        }
        core::mem::swap(&mut self.points, &mut self.scratch);
        self.rings = rings.len();
        self.advanced_s = now_s;
        self.compute_zones();
        Ok(LoadReport { points: self.points.len() as u32, rings: self.rings as u32, reduced })
    }

    /// Folds what one footprint saw at `now_s` into the belief: inside `view` the belief is
    /// replaced by `lines`. Each open line is spliced, in ring order, into the ring whose
    /// stretch through the footprint (the gap between two points outside it) best fits the
    /// line's ends (within `map.match_distance_m`); the ring's points inside the footprint are
    /// removed. A closed line replaces the ring nearest to it whole. Rings that no footprint
    /// line matches lose their points inside the footprint (the fire line is not there); a ring
    /// wholly inside it and not seen is removed. A footprint that saw no line at all over
    /// [`Ground::Burned`] routes each ring's stretch through it round its far side instead, just
    /// outside it (the fire has passed: the line lies beyond), checked now; over unburned
    /// ground the stretch goes straight across, as the belief only ever moves outward. A line
    /// far from every ring starts a ring (open lines need 3 points). A ring update that would
    /// not give a simple counter-clockwise ring is refused and that ring keeps its belief
    /// (counted).
    ///
    /// With `map.observation_sigma_m` above 0 the sightings are noisy measurements instead:
    /// the belief's points inside the footprint are updated in place, kept while a reported
    /// point lies near them, and a line the belief cannot take is spliced in smoothed (see
    /// the module docs, "Noisy sightings").
    ///
    /// When the map lacks room for the observation it is thinned first (`reduced`).
    ///
    /// # Errors
    /// [`Error::NonFiniteTime`], [`Error::NonFinitePoint`], [`Error::TooManyLines`],
    /// [`Error::EmptyLine`], [`Error::RingTooSmall`] (a closed line of fewer than 3 points),
    /// [`Error::TooManyPoints`] (more line points than the map holds). The map is unchanged
    /// on error.
    pub fn fold_observation(
        &mut self,
        now_s: f32,
        view: &View,
        lines: &[Line<'_>],
        ground: Ground,
    ) -> Result<FoldReport, Error> {
        if !now_s.is_finite() {
            return Err(Error::NonFiniteTime);
        }
        if lines.len() > MAX_LINES {
            return Err(Error::TooManyLines);
        }
        let mut incoming = 0usize;
        for line in lines {
            if line.points.iter().any(|p| !p.is_finite()) {
                return Err(Error::NonFinitePoint);
            }
            if line.points.is_empty() {
                return Err(Error::EmptyLine);
            }
            if line.closed && line.points.len() < MIN_RING_POINTS {
                return Err(Error::RingTooSmall);
            }
            incoming += line.points.len();
        }
        if incoming > N {
            return Err(Error::TooManyPoints);
        }
        let mut report = FoldReport::default();
        let seen: usize = lines.iter().map(|l| kept(l, view).count()).sum();
        report.points_outside = (incoming - seen) as u32;
        if self.points.len() + seen > N {
            report.reduced = self.thin_to(N.saturating_sub(seen));
        }
        let mut room = N.saturating_sub(self.points.len());
        let line_sigma_dm = self.sigma_dm();
        let pool = self.pool();
        // Which belief points the footprint covers, once for every use below.
        let mut covered = [false; N];
        for (c, p) in covered.iter_mut().zip(self.points.iter()) {
            *c = view.contains(p.position);
        }

        let mut assigns: heapless::Vec<Assign, MAX_LINES> = heapless::Vec::new();
        for (index, line) in lines.iter().enumerate() {
            let target = self.match_line(view, line, &covered);
            // At most MAX_LINES lines were accepted above: the push cannot fail.
            let _ = assigns.push(Assign { line: index, target });
        }

        self.scratch.clear();
        let mut ring_out = 0usize;
        let mut ok = true;
        let ranges: heapless::Vec<(usize, usize), MAX_RINGS> =
            ring_ranges(&self.points).take(MAX_RINGS).collect();
        for (r, &(s, e)) in ranges.iter().enumerate() {
            let start = self.scratch.len();
            let Some(ring) = self.points.get(s..e) else { continue };
            let ring_covered = covered.get(s..e).unwrap_or(&[]);
            let replace = assigns.iter().find(|a| a.target == Target::Replace { ring: r });
            let touched = replace.is_some()
                || ring_covered.iter().any(|&c| c)
                || assigns.iter().any(|a| a.target.ring() == Some(r));
            if !touched {
                ok &= push_ring(&mut self.scratch, ring, ring_out);
                ring_out += 1;
                continue;
            }
            let mut spliced = 0u32;
            let mut simple = false;
            let mut emitted_any = true;
            if let Some(a) = replace {
                if let Some(line) = lines.get(a.line) {
                    let mut sink = Sink {
                        out: &mut self.scratch,
                        marks: &mut self.grid.marks,
                        room: &mut room,
                        ring: ring_out,
                        now_s,
                        sigma_dm: line_sigma_dm,
                        ok: true,
                    };
                    let n = ring.len();
                    let updated = self.filter.is_some_and(|f| {
                        f.update_run(
                            &mut sink,
                            ring,
                            n.saturating_sub(1),
                            n,
                            || kept(line, view),
                            &mut report,
                        )
                    });
                    if !updated {
                        report.points_removed += n as u32;
                        for p in sighted(line, view, pool) {
                            sink.line_point(p, &mut report);
                        }
                    }
                    ok &= sink.ok;
                    spliced = 1;
                }
                // Open lines that matched this ring conflict with the whole-ring view.
                report.lines_unmatched +=
                    assigns.iter().filter(|b| b.target.ring() == Some(r) && b.line != a.line).count() as u32;
            } else {
                // A frame with no line over burned ground: the ring's stretches through the
                // footprint go round it; if that ring is not simple, straight across.
                let burned = lines.is_empty() && ground == Ground::Burned;
                let (room_before, report_before) = (room, report);
                let mut outcome = SpliceOutcome { ok: true, lines: 0, emitted: true };
                // A routed ring already checked simple is not checked again below.
                for route in [burned, false].into_iter().take(1 + usize::from(burned)) {
                    self.scratch.truncate(start);
                    (room, report) = (room_before, report_before);
                    outcome = splice_ring(
                        &mut self.scratch,
                        &mut self.grid.marks,
                        &mut room,
                        ring,
                        ring_covered,
                        ring_out,
                        view,
                        lines,
                        &assigns,
                        r,
                        now_s,
                        route,
                        self.filter.as_ref(),
                        &mut report,
                    );
                    if !route || !outcome.ok {
                        break;
                    }
                    let slice = self.scratch.get(start..).unwrap_or(&[]);
                    if check_new_edges(&mut self.grid, slice, start).is_ok() {
                        simple = true;
                        break;
                    }
                }
                ok &= outcome.ok;
                spliced = outcome.lines;
                emitted_any = outcome.emitted;
            }
            if !emitted_any {
                report.rings_removed += 1;
                continue;
            }
            let slice = self.scratch.get(start..).unwrap_or(&[]);
            // Burned ground stays burned: one noisy frame that would take a large share of a
            // ring's area (a stretch cut across, a side pulled onto the other) is refused.
            let shrunk = self.filter.is_some() && area2(slice) < KEPT_FOLD_AREA_SHARE * area2(ring);
            if !shrunk && (simple || check_new_edges(&mut self.grid, slice, start).is_ok()) {
                report.lines_spliced += spliced;
                if replace.is_some() {
                    report.rings_replaced += 1;
                }
                ring_out += 1;
            } else {
                self.scratch.truncate(start);
                report.splices_rejected += 1;
                ok &= push_ring(&mut self.scratch, ring, ring_out);
                ring_out += 1;
            }
        }
        // Lines far from every ring start rings of their own.
        for a in assigns.iter().filter(|a| a.target == Target::NewRing) {
            let Some(line) = lines.get(a.line) else { continue };
            if ring_out >= MAX_RINGS {
                report.lines_unmatched += 1;
                continue;
            }
            let start = self.scratch.len();
            let mut sink = Sink {
                out: &mut self.scratch,
                marks: &mut self.grid.marks,
                room: &mut room,
                ring: ring_out,
                now_s,
                sigma_dm: line_sigma_dm,
                ok: true,
            };
            let before = report;
            for p in sighted(line, view, pool) {
                sink.line_point(p, &mut report);
            }
            ok &= sink.ok;
            let slice = self.scratch.get(start..).unwrap_or(&[]);
            if check_new_edges(&mut self.grid, slice, start).is_ok() {
                report.lines_spliced += 1;
                report.rings_added += 1;
                ring_out += 1;
            } else {
                self.scratch.truncate(start);
                let dropped = report.points_dropped;
                report = before;
                report.points_dropped = dropped;
                report.splices_rejected += 1;
            }
        }
        report.lines_unmatched += assigns.iter().filter(|a| a.target == Target::Unmatched).count() as u32;
        if !ok {
            self.scratch.clear();
            return Ok(FoldReport { abandoned: true, ..report });
        }
        core::mem::swap(&mut self.points, &mut self.scratch);
        self.rings = ring_out;
        self.compute_zones();
        Ok(report)
    }

    /// Advances the belief to `now_s` with `forecast` (§2.4). Each point whose position refers
    /// to an earlier time `t` (its observation, or the last advance) moves by the fraction
    /// `(now_s − t) / span` of its forecast displacement: called every Δk, a point's motion over
    /// one span is the mean of the Δp/Δk sub-predictions made along its way. A point moves
    /// only along its ring's outward normal (from its neighbours before the advance), by its
    /// forecast's component along it: a front advances across itself, and a displacement
    /// along it only slides points past their neighbours, which folds the ring into the
    /// sawtooth a repair cannot undo. A point whose component is inward, or whose move is so
    /// far that its distance overflows, stays where it is (burned ground stays burned). Points
    /// observed at `now_s` keep their observed position, and a move that would make its ring
    /// cross itself or turn it inside out is undone. Every point not observed at `now_s` is
    /// marked predicted.
    ///
    /// # Errors
    /// [`Error::NonFiniteTime`], [`Error::TimeWentBackwards`] (before the last advance),
    /// [`Error::BadSpan`]. The map is unchanged on error.
    pub fn advance<F: Forecast + ?Sized>(
        &mut self,
        forecast: &F,
        now_s: f32,
    ) -> Result<AdvanceReport, Error> {
        if !now_s.is_finite() {
            return Err(Error::NonFiniteTime);
        }
        if now_s < self.advanced_s {
            return Err(Error::TimeWentBackwards);
        }
        let span = forecast.span_s();
        if !(span.is_finite() && span > 0.0) {
            return Err(Error::BadSpan);
        }
        let mut report = AdvanceReport::default();
        self.scratch.clear();
        for p in &self.points {
            // Same capacity: cannot fail.
            let _ = self.scratch.push(*p);
        }
        let since = self.advanced_s;
        let len = self.points.len();
        let mut a = 0;
        while a < len {
            let Some(first) = self.points.get(a) else { break };
            let key = (first.ring, first.zone);
            let b = a + self
                .points
                .get(a..)
                .unwrap_or(&[])
                .iter()
                .take_while(|p| (p.ring, p.zone) == key)
                .count();
            let zone = self.points.get_mut(a..b).unwrap_or(&mut []);
            let frame = Frame::of(zone.iter().map(|p| p.position));
            let centre = frame.centre;
            // The ring before the advance, for its normals.
            let ring = self.scratch.get(a..b).unwrap_or(&[]);
            for (c, chunk) in zone.chunks_mut(crate::nn::LANES).enumerate() {
                let mut buf = [Vec2::ZERO; crate::nn::LANES];
                let mut from = [0.0f32; crate::nn::LANES];
                let mut count = 0;
                for p in chunk.iter() {
                    let t = p.observed_s.max(since);
                    if t < now_s
                        && let (Some(slot), Some(f)) = (buf.get_mut(count), from.get_mut(count))
                    {
                        *slot = p.position;
                        *f = t;
                        count += 1;
                    }
                }
                forecast.forecast_batch(&frame, buf.get_mut(..count).unwrap_or(&mut []));
                let mut k = 0;
                for (j, p) in chunk.iter_mut().enumerate() {
                    let t = p.observed_s.max(since);
                    if t >= now_s {
                        continue;
                    }
                    p.observed = false;
                    let (Some(&q), Some(&t0)) = (buf.get(k), from.get(k)) else { continue };
                    k += 1;
                    let outward = outward_normal(ring, c * crate::nn::LANES + j);
                    let along = (q - p.position).dot(outward);
                    let moved = p.position + outward * (along * ((now_s - t0) / span));
                    // A move so far that its squared distance overflows is refused like a
                    // non-finite one: every distance the cost takes to it would be infinite.
                    if along >= 0.0 && (moved - centre).norm_sq().is_finite() {
                        if moved != p.position {
                            report.moved += 1;
                        }
                        p.position = moved;
                    } else {
                        report.held += 1;
                    }
                }
            }
            a = b.max(a + 1);
        }
        // Undo moves that made a ring cross itself; the old rings were simple.
        let ranges: heapless::Vec<(usize, usize), MAX_RINGS> =
            ring_ranges(&self.points).take(MAX_RINGS).collect();
        for &(s, e) in &ranges {
            let n = e - s;
            // A ring none of whose points moved is the simple, counter-clockwise ring it was.
            let (now, old) = (self.points.get(s..e).unwrap_or(&[]), self.scratch.get(s..e).unwrap_or(&[]));
            if now.iter().zip(old).all(|(p, q)| p.position == q.position) {
                continue;
            }
            let mut fixed = false;
            for _ in 0..MAX_REPAIR_ROUNDS {
                let ring = self.points.get(s..e).unwrap_or(&[]);
                match ring_problem(&mut self.grid, ring) {
                    None => {
                        fixed = true;
                        break;
                    }
                    Some((i, j)) => {
                        for k in [i, (i + 1) % n, j, (j + 1) % n] {
                            if let (Some(p), Some(old)) =
                                (self.points.get_mut(s + k), self.scratch.get(s + k))
                                && p.position != old.position
                            {
                                p.position = old.position;
                                report.reverted += 1;
                            }
                        }
                    }
                }
            }
            // More crossings than the rounds above repair one at a time (a bay closing): every
            // crossing of a round at once, before the ring is given up and frozen.
            if !fixed {
                fixed = self.revert_every_crossing(s, e, &mut report);
            }
            // A simple ring can still turn inside out (a sliver's vertex moved across the
            // opposite edge): that ring keeps its old, counter-clockwise positions too.
            let ring = self.points.get(s..e).unwrap_or(&[]);
            let inside_out = area2(ring) <= 0.0;
            if inside_out || !fixed {
                for (p, old) in self
                    .points
                    .get_mut(s..e)
                    .unwrap_or(&mut [])
                    .iter_mut()
                    .zip(self.scratch.get(s..e).unwrap_or(&[]))
                {
                    p.position = old.position;
                }
                report.rings_frozen += 1;
            }
        }
        self.merge_rings(&mut report);
        self.advanced_s = now_s;
        self.compute_zones();
        Ok(report)
    }

    /// Reverts, round by round, both ends of every edge of the ring at `s..e` that crosses
    /// another and the points around every degenerate vertex, all of a round at once, to
    /// their positions before the advance. True when the ring ends simple.
    fn revert_every_crossing(&mut self, s: usize, e: usize, report: &mut AdvanceReport) -> bool {
        let mut flags = [false; N];
        for _ in 0..MAX_REPAIR_ROUNDS {
            let ring = self.points.get(s..e).unwrap_or(&[]);
            let flags = flags.get_mut(..ring.len()).unwrap_or(&mut []);
            flags.fill(false);
            if !ring_problems(&mut self.grid, ring, flags) {
                return true;
            }
            let (now, old) =
                (self.points.get_mut(s..e).unwrap_or(&mut []), self.scratch.get(s..e).unwrap_or(&[]));
            for ((p, old), _) in now.iter_mut().zip(old).zip(flags.iter()).filter(|(_, f)| **f) {
                if p.position != old.position {
                    p.position = old.position;
                    report.reverted += 1;
                }
            }
        }
        ring_problem(&mut self.grid, self.points.get(s..e).unwrap_or(&[])).is_none()
    }

    /// Replaces each pair of crossing rings by the outline of their union and removes rings
    /// wholly inside another: every ring bounds burned ground, so a point of one ring inside
    /// another is no longer on the front. The union's holes (unburned islands) are dropped,
    /// as the map does not represent them. Points where the rings cross become predicted
    /// points, with the older observation time of the edge they lie on.
    fn merge_rings(&mut self, report: &mut AdvanceReport) {
        let mut near = [0u16; N];
        let mut crossings = heapless::Vec::<Crossing, MAX_CROSSINGS>::new();
        for _ in 0..MAX_RINGS {
            let ranges: heapless::Vec<(usize, usize), MAX_RINGS> =
                ring_ranges(&self.points).take(MAX_RINGS).collect();
            let mut changed = false;
            // Counted from the last pass only: earlier passes meet the same pairs again.
            let mut refused = 0;
            'pairs: for (i, &(sa, ea)) in ranges.iter().enumerate() {
                for &(sb, eb) in ranges.iter().skip(i + 1) {
                    let (Some(a), Some(b)) = (self.points.get(sa..ea), self.points.get(sb..eb)) else {
                        continue;
                    };
                    // The ring dropped, and the one that becomes the union with it.
                    let (drop, union) = match overlap(a, b, &mut near, &mut crossings) {
                        Overlap::Apart => continue,
                        Overlap::Refused => {
                            refused += 1;
                            continue;
                        }
                        Overlap::Inside => (sa, None),
                        Overlap::Contains => (sb, None),
                        Overlap::Crossing => (sb, Some((sa, crossings.as_slice()))),
                    };
                    if self.rebuild(&ranges, drop, union) {
                        if union.is_some() {
                            report.rings_merged += 1;
                        } else {
                            report.rings_inside_removed += 1;
                        }
                        changed = true;
                        break 'pairs;
                    }
                    refused += 1;
                }
            }
            if !changed {
                report.merges_refused += refused;
                return;
            }
        }
    }

    /// Rebuilds the map without the ring starting at `drop`; with `union`, the ring starting
    /// at `union.0` becomes the outline of its union with the dropped one (their crossings
    /// `union.1`). False, and the map unchanged, when the union does not fit or is not a
    /// simple counter-clockwise ring.
    fn rebuild(
        &mut self,
        ranges: &[(usize, usize)],
        drop: usize,
        union: Option<(usize, &[Crossing])>,
    ) -> bool {
        let ring_at = |start: usize| {
            ranges.iter().find(|r| r.0 == start).and_then(|&(s, e)| self.points.get(s..e)).unwrap_or(&[])
        };
        self.scratch.clear();
        for (out, &(s, e)) in ranges.iter().filter(|r| r.0 != drop).enumerate() {
            let start = self.scratch.len();
            let ok = match union {
                Some((with, crossings)) if s == with => {
                    union_outline(&mut self.scratch, [ring_at(with), ring_at(drop)], crossings, out)
                        && check_ring(&mut self.grid, self.scratch.get(start..).unwrap_or(&[])).is_ok()
                }
                _ => push_ring(&mut self.scratch, self.points.get(s..e).unwrap_or(&[]), out),
            };
            if !ok {
                self.scratch.clear();
                return false;
            }
        }
        core::mem::swap(&mut self.points, &mut self.scratch);
        true
    }

    /// Resamples every ring to `map.point_spacing_m`: an edge longer than 1.5 spacings gets
    /// evenly spaced interpolated points (predicted, with the older neighbour's observation
    /// time), points closer than ¾ of a spacing merge (the more recently observed one stays):
    /// edges end up between ¾ and 1½ spacings, except where merging would break a ring.
    /// When the result would fill more than 7/8 of the capacity, the spacing is widened by
    /// ×1.25 steps until it fits, and `coarsened` says so. A ring that resampling would break
    /// is kept as it was (counted).
    pub fn resample(&mut self) -> ResampleReport {
        let limit = (N - N / 8).max(MIN_RING_POINTS * self.rings);
        let mut spacing = self.spacing_m;
        let mut report = ResampleReport { spacing_m: spacing, ..ResampleReport::default() };
        let ranges: heapless::Vec<(usize, usize), MAX_RINGS> =
            ring_ranges(&self.points).take(MAX_RINGS).collect();
        for round in 0..=MAX_SPACING_ROUNDS {
            let mut attempt =
                ResampleReport { spacing_m: spacing, coarsened: round > 0, ..ResampleReport::default() };
            self.scratch.clear();
            let mut fits = true;
            for (r, &(s, e)) in ranges.iter().enumerate() {
                let Some(ring) = self.points.get(s..e) else { continue };
                let start = self.scratch.len();
                let counts = resample_ring(&mut self.scratch, &mut self.grid.marks, ring, r, spacing);
                let Some((inserted, merged)) = counts else {
                    fits = false;
                    break;
                };
                let slice = self.scratch.get(start..).unwrap_or(&[]);
                // A ring of a few points (a young fire seen at 30 m) would lose its shape to a
                // merge: a triangle whose two close corners merge is a sliver that no forecast
                // can grow again. Such a ring is kept as it is.
                let shape_kept = area2(slice) >= KEPT_AREA_SHARE * area2(ring);
                if shape_kept && check_new_edges(&mut self.grid, slice, start).is_ok() {
                    attempt.inserted += inserted;
                    attempt.merged += merged;
                } else {
                    self.scratch.truncate(start);
                    attempt.rings_kept += 1;
                    if !push_ring(&mut self.scratch, ring, r) {
                        fits = false;
                        break;
                    }
                }
            }
            if fits && self.scratch.len() <= limit {
                core::mem::swap(&mut self.points, &mut self.scratch);
                self.compute_zones();
                return attempt;
            }
            spacing *= 1.25;
            report = attempt;
        }
        self.scratch.clear();
        ResampleReport { abandoned: true, ..report }
    }

    /// Thins the map to at most `max_points` by keeping evenly spaced points of each ring;
    /// a ring that thinning would break keeps all its points. True when anything was thinned.
    fn thin_to(&mut self, max_points: usize) -> bool {
        let len = self.points.len();
        if len <= max_points {
            return false;
        }
        let share = max_points.saturating_sub(MIN_RING_POINTS * self.rings);
        self.scratch.clear();
        let mut thinned = false;
        let ranges: heapless::Vec<(usize, usize), MAX_RINGS> =
            ring_ranges(&self.points).take(MAX_RINGS).collect();
        for (r, &(s, e)) in ranges.iter().enumerate() {
            let Some(ring) = self.points.get(s..e) else { continue };
            let n = ring.len();
            let keep = (n * share / len).max(MIN_RING_POINTS).min(n);
            let start = self.scratch.len();
            if keep < n {
                for k in 0..keep {
                    if let Some(p) = ring.get(k * n / keep) {
                        let _ = self.scratch.push(Point { ring: r as u16, ..*p });
                    }
                }
                let slice = self.scratch.get(start..).unwrap_or(&[]);
                if check_ring(&mut self.grid, slice).is_ok() {
                    thinned = true;
                    continue;
                }
                self.scratch.truncate(start);
            }
            let _ = push_ring(&mut self.scratch, ring, r);
        }
        core::mem::swap(&mut self.points, &mut self.scratch);
        self.compute_zones();
        thinned
    }

    /// Where an observed line goes.
    fn match_line(&self, view: &View, line: &Line<'_>, covered: &[bool]) -> Target {
        let mut points = sighted(line, view, self.pool());
        let Some(a0) = points.next() else { return Target::Ignore };
        let a1 = points.last().unwrap_or(a0);
        let count = kept(line, view).count();
        let gate = self.match_distance_m;
        if line.closed {
            let c = mean(kept(line, view));
            let mut best: Option<(f32, usize)> = None;
            for (r, ring) in self.rings().enumerate() {
                let d = c.distance(centroid(ring));
                if d <= gate && best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, r));
                }
            }
            return match best {
                Some((_, ring)) => Target::Replace { ring },
                None => Target::NewRing,
            };
        }
        let mut best: Option<(f32, Target)> = None;
        // Squared distances reject most gaps without a square root; the bound is loose by
        // 1e-4 so that only gaps the exact test below would refuse are skipped.
        let gate_sq = gate * gate * 1.0001;
        for (r, (s, e)) in ring_ranges(&self.points).enumerate() {
            let ring = self.points.get(s..e).unwrap_or(&[]);
            let ring_covered = covered.get(s..e).unwrap_or(&[]);
            let consider = |i: usize, j: usize, best: &mut Option<(f32, Target)>| {
                let (Some(pi), Some(pj)) = (ring.get(i), ring.get(j)) else { return };
                if (pi.position - a0).norm_sq() > gate_sq || (a1 - pj.position).norm_sq() > gate_sq {
                    return;
                }
                let (d0, d1) = (pi.position.distance(a0), a1.distance(pj.position));
                let cost = d0 + d1;
                if d0.max(d1) <= gate && best.is_none_or(|(c, _)| cost < c) {
                    *best = Some((cost, Target::Gap { ring: r, after: i, key: d0 }));
                }
            };
            let mut first_out = None;
            let mut prev_out = None;
            for (k, &c) in ring_covered.iter().enumerate() {
                if !c {
                    if let Some(i) = prev_out {
                        consider(i, k, &mut best);
                    } else {
                        first_out = Some(k);
                    }
                    prev_out = Some(k);
                }
            }
            match (first_out, prev_out) {
                (Some(f), Some(l)) => consider(l, f, &mut best),
                _ => {
                    // Wholly inside the footprint: the line takes the ring's place.
                    let nearest =
                        |a: Vec2| ring.iter().map(|p| p.position.distance(a)).fold(f32::INFINITY, f32::min);
                    let (d0, d1) = (nearest(a0), nearest(a1));
                    let cost = d0 + d1;
                    if d0.max(d1) <= gate && best.is_none_or(|(c, _)| cost < c) {
                        let key = pseudo_angle(mean(kept(line, view)) - centroid(ring));
                        best = Some((cost, Target::Whole { ring: r, key }));
                    }
                }
            }
        }
        match best {
            Some((_, target)) => target,
            None if count >= MIN_RING_POINTS => Target::NewRing,
            None => Target::Unmatched,
        }
    }

    /// Numbers zones by eq 38 and rotates each ring with a gap so that its first point
    /// starts a zone: every zone is then a contiguous run.
    fn compute_zones(&mut self) {
        let ranges: heapless::Vec<(usize, usize), MAX_RINGS> =
            ring_ranges(&self.points).take(MAX_RINGS).collect();
        let limit_sq = self.zone_distance_m * self.zone_distance_m;
        let mut zone = 0u16;
        let mut rings = 0;
        for &(s, e) in &ranges {
            let Some(ring) = self.points.get_mut(s..e) else { continue };
            rings += 1;
            let n = ring.len();
            let gap = edges(ring).position(|(a, b)| (b.position - a.position).norm_sq() > limit_sq);
            if let Some(k) = gap {
                ring.rotate_left((k + 1) % n);
            }
            let mut prev: Option<Vec2> = None;
            for p in ring.iter_mut() {
                if let Some(q) = prev
                    && (p.position - q).norm_sq() > limit_sq
                {
                    zone = zone.saturating_add(1);
                }
                p.zone = zone;
                prev = Some(p.position);
            }
            zone = zone.saturating_add(1);
        }
        self.rings = rings;
        self.zones = usize::from(zone);
    }
}

/// What a footprint in which the camera saw no fire line covers: the ground on either side of
/// a fire line looks different (burned, or not yet), so a frame without a line still says
/// which side of the fire the footprint lies on. Over burned ground the belief's line through
/// the footprint is pushed beyond it (see [`Map::fold_observation`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Ground {
    /// Unburned: the fire has not reached the footprint.
    #[default]
    Unburned,
    /// Burned: the fire line has passed beyond it.
    Burned,
}

/// Where one observed line goes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Target {
    /// Into ring `ring`, in the gap after its outside point `after` (local index).
    Gap { ring: usize, after: usize, key: f32 },
    /// In place of ring `ring`, which lies wholly inside the footprint.
    Whole { ring: usize, key: f32 },
    /// A closed line replacing ring `ring`.
    Replace { ring: usize },
    /// A ring of its own.
    NewRing,
    /// Nowhere: too far from every ring and too short for a ring.
    Unmatched,
    /// No point inside the footprint.
    Ignore,
}

impl Target {
    fn ring(&self) -> Option<usize> {
        match *self {
            Self::Gap { ring, .. } | Self::Whole { ring, .. } | Self::Replace { ring } => Some(ring),
            _ => None,
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct Assign {
    line: usize,
    target: Target,
}

/// Writes observed line points into the map under construction, within the room left.
struct Sink<'a, const N: usize> {
    out: &'a mut heapless::Vec<Point, N>,
    marks: &'a mut [bool; N],
    room: &'a mut usize,
    ring: usize,
    now_s: f32,
    /// Uncertainty of a sighted point, 0.1 m.
    sigma_dm: u16,
    ok: bool,
}

impl<const N: usize> Sink<'_, N> {
    /// Marks the outgoing edge of the last point written as new (or not).
    fn mark(&mut self, new: bool) {
        if let Some(m) = self.out.len().checked_sub(1).and_then(|k| self.marks.get_mut(k)) {
            *m = new;
        }
    }

    /// A belief point re-estimated in place (it takes no new room).
    fn estimate(&mut self, p: Point) {
        if self.out.push(Point { ring: self.ring as u16, ..p }).is_ok() {
            self.mark(true);
        } else {
            self.ok = false;
        }
    }

    fn line_point(&mut self, p: Vec2, report: &mut FoldReport) {
        self.point(p, true, report);
    }

    /// A point of a ring routed around a footprint that saw no line: checked now, but not
    /// where the fire line is (that lies beyond it).
    fn bound_point(&mut self, p: Vec2, report: &mut FoldReport) {
        self.point(p, false, report);
    }

    fn point(&mut self, p: Vec2, observed: bool, report: &mut FoldReport) {
        if let Some(last) = self.out.last()
            && usize::from(last.ring) == self.ring
            && last.position.distance(p) < SAME_POINT_M
        {
            return;
        }
        if *self.room == 0 {
            report.points_dropped += 1;
            return;
        }
        let point = Point {
            position: p,
            observed_s: self.now_s,
            ring: self.ring as u16,
            zone: 0,
            observed,
            sigma_dm: self.sigma_dm,
        };
        if self.out.push(point).is_ok() {
            *self.room -= 1;
            if observed {
                report.points_added += 1;
            } else {
                report.points_routed += 1;
            }
            self.mark(true);
        } else {
            self.ok = false;
        }
    }
}

/// The map as a filter over noisy sightings (`map.observation_sigma_m` above 0).
///
/// A belief point holds a position estimate and its uncertainty σ across the front, which
/// grows by `growth_m_s` every second it goes unobserved. A frame that sees a line through a
/// stretch of belief updates the stretch's points in place: each sighted point goes to the
/// nearest of them, if within three deviations across the front; a point's measurement `z` is
/// the offset along its normal of the mean of the `k` sighted points given to it and to its
/// `pool` neighbours on either side (a line's position is measured over about σₒ of front: a
/// noisy point alone says little), of variance σₒ²/k. It moves by the gain
/// `K = σ² / (σ² + σₒ²/k)` times `z`, at most half way to its nearer neighbour (a larger
/// move can fold the ring; the next frames finish it), and its variance becomes `(1 − K) σ²`.
/// A `z` beyond three deviations of the two means the belief is further off than it allowed
/// for (a missed prediction): σ² is raised to `z² − σₒ²/k` first, so the belief catches up
/// instead of creeping. Only the offset across the front is measured: a sighted point says the
/// line passes there, not which belief point it is. The belief keeps its points and their
/// order, so a jittered frame neither scrambles a ring nor is refused as self-crossing, and a
/// stretch seen over many frames converges on their mean. Pooling positions flattens a curved
/// front by about w²/(6r) for a window of half-width w on a radius r: 2.7 m for σₒ = 100 m
/// (w = 90 m) on a 500 m fire.
///
/// Sightings that mostly lie beyond the gate (the belief is far off) are spliced in as exact
/// ones are, as the means of runs of `2·pool + 1` points, each with σ = σₒ.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Filter {
    /// σₒ: a sighted point's standard deviation across the front, m.
    sigma_m: f32,
    /// Growth of an unobserved point's σ, m/s.
    growth_m_s: f32,
    /// Neighbours on either side whose sightings a point's measurement pools, and over which
    /// spliced sightings are smoothed: about σₒ along the front.
    pool: usize,
}

/// Deviations across the front within which a sighted point updates the belief.
const GATE_SIGMAS: f32 = 3.0;
/// Rings of fewer than this many pooling windows of points are replaced by their sightings,
/// not filtered.
const YOUNG_RING_WINDOWS: usize = 4;
/// Longest stretch (or whole ring) a sighting updates in place; a longer one is replaced.
const MAX_FILTERED_RUN: usize = 256;
/// Most neighbours on either side a point's measurement pools.
const MAX_POOL: usize = 8;

impl Filter {
    fn new(config: &MapConfig) -> Option<Self> {
        let pool = libm::roundf(config.observation_sigma_m / config.point_spacing_m) as usize;
        (config.observation_sigma_m > 0.0).then_some(Self {
            sigma_m: config.observation_sigma_m,
            growth_m_s: config.uncertainty_growth_m_s,
            pool: pool.min(MAX_POOL),
        })
    }

    /// A point's σ at `now_s`, m.
    fn sigma_at(&self, p: &Point, now_s: f32) -> f32 {
        p.sigma_m() + self.growth_m_s * (now_s - p.observed_s).max(0.0)
    }

    /// Updates the `run` belief points after index `i` of `ring` (inside the footprint) from
    /// the `sighted` points and writes the stretch to `sink`. False, with nothing written, when
    /// the stretch is longer than [`MAX_FILTERED_RUN`], its ring young (fewer than
    /// [`YOUNG_RING_WINDOWS`] pooling windows of points), fewer than half the sighted points lie
    /// within the gate of the path from outside point `i` to outside point `i + run + 1`, or
    /// their mean offset lies beyond three deviations of the stretch's: the caller then
    /// splices the sightings in instead.
    fn update_run<const N: usize, I: Iterator<Item = Vec2>>(
        &self,
        sink: &mut Sink<'_, N>,
        ring: &[Point],
        i: usize,
        run: usize,
        sighted: impl Fn() -> I,
        report: &mut FoldReport,
    ) -> bool {
        let n = ring.len();
        // A young ring, a few pooling windows round, has no front to filter along: its
        // sightings replace it (smoothed), as exact ones do.
        if run == 0 || run > MAX_FILTERED_RUN || n < YOUNG_RING_WINDOWS * (2 * self.pool + 1) {
            return false;
        }
        let now_s = sink.now_s;
        let at = |k: usize| ring.get(k % n);
        let r2 = self.sigma_m * self.sigma_m;
        let sigma = |d: usize| at(i + d).map_or(0.0, |p| self.sigma_at(p, now_s));
        let gate = |s: f32| GATE_SIGMAS * libm::sqrtf(s * s + r2);
        let widest = (1..=run).map(sigma).fold(0.0, f32::max);
        // Unit normal of stretch point d (1..=run), from its neighbours `pool` away (a noisy
        // ring's next neighbours give a jittered normal).
        let reach = self.pool.clamp(1, n.saturating_sub(1) / 2).max(1);
        let normal = |d: usize| {
            let (prev, next) = (at(i + d + n - reach)?, at(i + d + reach)?);
            let along = next.position - prev.position;
            let length = along.norm();
            (length > 0.0).then(|| Vec2::new(-along.y, along.x) * (1.0 / length))
        };
        // Per stretch point: the sum of its sighted points' offsets from it, and their count.
        let mut sums = [Vec2::ZERO; MAX_FILTERED_RUN];
        let mut counts = [0u16; MAX_FILTERED_RUN];
        let (mut within, mut total) = (0usize, 0usize);
        for p in sighted() {
            total += 1;
            within += usize::from(distance_to_path(p, ring, i, run + 1) <= gate(widest));
            // The nearest of the stretch and its two outside points; those take nothing.
            let mut nearest = (f32::INFINITY, 0usize);
            for d in 0..=run + 1 {
                if let Some(q) = at(i + d) {
                    let d2 = (p - q.position).norm_sq();
                    if d2 < nearest.0 {
                        nearest = (d2, d);
                    }
                }
            }
            let d = nearest.1;
            let (Some(b), Some(normal)) = (at(i + d), normal(d)) else { continue };
            let across = (p - b.position).dot(normal);
            if d == 0 || d > run || across.abs() > gate(sigma(d)) {
                continue;
            }
            if let (Some(s), Some(c)) = (sums.get_mut(d - 1), counts.get_mut(d - 1)) {
                *s = *s + (p - b.position);
                *c = c.saturating_add(1);
            }
        }
        if total == 0 || 2 * within < total {
            return false;
        }
        // The whole stretch's mean offset, against what its points' and the sightings'
        // deviations allow: a stretch the line has left behind (the belief stuck, or far
        // off) is replaced by the sightings, as exact ones replace it, not crept after.
        let (mut offset_sum, mut offset_count, mut variance_sum, mut points) = (0.0f32, 0u32, 0.0f32, 0u32);
        for d in 1..=run {
            let (Some(b), Some(normal)) = (at(i + d), normal(d)) else { continue };
            let (Some(&s), Some(&c)) = (sums.get(d - 1), counts.get(d - 1)) else { continue };
            if c > 0 {
                offset_sum += s.dot(normal);
                offset_count += u32::from(c);
                let sigma = self.sigma_at(b, now_s);
                variance_sum += sigma * sigma;
                points += 1;
            }
        }
        if offset_count > 0 && points > 0 {
            let mean = offset_sum / offset_count as f32;
            let variance = variance_sum / points as f32 + r2 / offset_count as f32;
            if mean * mean > GATE_SIGMAS * GATE_SIGMAS * variance {
                return false;
            }
        }
        // The mean offset of the stretch's predicted points: what the prediction missed.
        let (mut missed_sum, mut missed_count) = (0.0f32, 0u32);
        for d in 1..=run {
            let Some(b) = at(i + d) else { continue };
            let mut estimate = *b;
            let pooled = d.saturating_sub(self.pool).max(1)..=(d + self.pool).min(run);
            let (mut sum, mut k) = (Vec2::ZERO, 0u32);
            for e in pooled {
                let (Some(&s), Some(&c), Some(q)) = (sums.get(e - 1), counts.get(e - 1), at(i + e)) else {
                    continue;
                };
                // Offsets from this point: the sighted line's mean position near it.
                sum = sum + s + (q.position - b.position) * f32::from(c);
                k += u32::from(c);
            }
            if let (Some(normal), true) = (normal(d), k > 0) {
                let z = sum.dot(normal) / k as f32;
                let s = sigma(d);
                let rk = r2 / k as f32;
                let mut p2 = s * s;
                if z * z > GATE_SIGMAS * GATE_SIGMAS * (p2 + rk) {
                    p2 = z * z - rk;
                }
                let gain = if p2 + rk > 0.0 { p2 / (p2 + rk) } else { 1.0 };
                // At most half way to the nearer neighbour in one frame: a larger move can
                // fold the ring over itself, and the next frames complete it.
                let room = match (at(i + d + n - 1), at(i + d + 1)) {
                    (Some(p), Some(q)) => {
                        0.5 * p.position.distance(b.position).min(q.position.distance(b.position))
                    }
                    _ => 0.0,
                };
                estimate.position = b.position + normal * (gain * z).clamp(-room, room);
                estimate.sigma_dm = sigma_dm(libm::sqrtf((1.0 - gain) * p2));
                estimate.observed_s = now_s;
                estimate.observed = true;
                if !b.observed {
                    missed_sum += z;
                    missed_count += 1;
                }
                report.points_updated += 1;
            }
            sink.estimate(estimate);
        }
        if missed_count > 0 {
            // The mean over the stretch: each point's own offset is mostly the sighting's noise.
            let d = (missed_sum / missed_count as f32).abs();
            report.disagreement_sum_m += d * missed_count as f32;
            report.disagreement_max_m = report.disagreement_max_m.max(d);
            report.disagreement_count += missed_count;
        }
        true
    }

    /// Writes the `run` belief points after index `i` of `ring` to `sink` unchanged: called
    /// when the frame reported a point (inside the footprint or, moved by its noise, outside
    /// it) but none in this stretch. A noisy frame that saw fire elsewhere is no proof that the
    /// stretch has gone, and cutting it across would take burned ground out of the belief; a
    /// frame that reported nothing leaves it to the footprint's ground, as exact sightings do.
    fn keep_run<const N: usize>(sink: &mut Sink<'_, N>, ring: &[Point], i: usize, run: usize) {
        let n = ring.len().max(1);
        for d in 1..=run {
            if let Some(p) = ring.get((i + d) % n) {
                sink.estimate(*p);
            }
        }
    }
}

struct SpliceOutcome {
    ok: bool,
    lines: u32,
    emitted: bool,
}

/// Rebuilds one ring through the footprint into `out`: its outside points in order, and in
/// each gap between two outside points the lines assigned to that gap, in order of how close
/// their start is to the gap's first point.
#[allow(clippy::too_many_arguments)]
fn splice_ring<const N: usize>(
    out: &mut heapless::Vec<Point, N>,
    marks: &mut [bool; N],
    room: &mut usize,
    ring: &[Point],
    covered: &[bool],
    ring_out: usize,
    view: &View,
    lines: &[Line<'_>],
    assigns: &[Assign],
    r: usize,
    now_s: f32,
    burned: bool,
    filter: Option<&Filter>,
    report: &mut FoldReport,
) -> SpliceOutcome {
    let n = ring.len();
    let inside = |k: usize| covered.get(k).copied().unwrap_or(false);
    let sigma_dm = filter.map_or(0, |f| sigma_dm(f.sigma_m));
    let pool = filter.map_or(0, |f| f.pool);
    let mut sink = Sink { out, marks, room, ring: ring_out, now_s, sigma_dm, ok: true };
    let mut spliced = 0u32;
    let Some(first) = (0..n).find(|&k| !inside(k)) else {
        let in_whole = |t: &Target| matches!(t, Target::Whole { ring, .. } if *ring == r);
        let whole_lines = || assigns.iter().filter(|a| in_whole(&a.target)).filter_map(|a| lines.get(a.line));
        if let Some(filter) = filter {
            let sighted = || whole_lines().flat_map(|line| kept(line, view));
            let seen_here = whole_lines().next().is_some();
            // A noisy frame that saw fire but nothing matched to this ring is no proof it
            // has gone: it stays.
            // (A fold's lines are never empty: any line means the frame reported a point.)
            let kept = !seen_here && !lines.is_empty();
            if kept {
                Filter::keep_run(&mut sink, ring, n.saturating_sub(1), n);
            }
            if kept
                || (seen_here && filter.update_run(&mut sink, ring, n.saturating_sub(1), n, sighted, report))
            {
                return SpliceOutcome { ok: sink.ok, lines: whole_lines().count() as u32, emitted: true };
            }
        }
        // Wholly inside: the lines that matched it, by angle around its centre.
        report.points_removed += n as u32;
        let start = sink.out.len();
        for_each_sorted(
            assigns,
            |t| matches!(t, Target::Whole { ring, .. } if *ring == r),
            |line| {
                if let Some(line) = lines.get(line) {
                    for p in sighted(line, view, pool) {
                        sink.line_point(p, report);
                    }
                    spliced += 1;
                }
            },
        );
        let emitted = sink.out.len() > start;
        return SpliceOutcome { ok: sink.ok, lines: spliced, emitted };
    };
    let mut i = first;
    if let Some(p) = ring.get(i) {
        push_point(&mut sink, *p);
    }
    // Where the gap's first outside point went: its outgoing edge is new when the gap changed.
    let mut at = sink.out.len().saturating_sub(1);
    for _ in 0..n {
        let before = sink.out.len();
        let j = (1..=n).map(|d| (i + d) % n).find(|&k| !inside(k)).unwrap_or(first);
        // Belief points between i and j lie inside the footprint: the observation replaces them.
        let run = (j + n - i - 1) % n;
        let run = if j == i { n - 1 } else { run };
        let predicted_run = (1..=run).any(|d| ring.get((i + d) % n).is_some_and(|p| !p.observed));
        let in_gap = |t: &Target| matches!(t, Target::Gap { ring, after, .. } if *ring == r && *after == i);
        let gap_lines = || assigns.iter().filter(|a| in_gap(&a.target)).filter_map(|a| lines.get(a.line));
        let seen = || gap_lines().flat_map(|line| kept(line, view));
        let seen_here = gap_lines().next().is_some();
        // A noisy frame that saw fire, but none in this stretch, is no proof the stretch has
        // gone: it stays.
        // With noisy sightings, a line through a footprint that holds none of this ring's
        // points (it crosses an edge's middle) has no belief to update: it is not used.
        let unused = filter.is_some() && run == 0 && seen_here;
        let filtered = filter.is_some_and(|f| {
            unused
                || (run > 0
                    && if seen_here {
                        f.update_run(&mut sink, ring, i, run, seen, report)
                    } else {
                        !lines.is_empty() && {
                            Filter::keep_run(&mut sink, ring, i, run);
                            true
                        }
                    })
        });
        if unused {
            report.lines_unmatched += gap_lines().count() as u32;
        } else if filtered {
            spliced += gap_lines().count() as u32;
        } else {
            report.points_removed += run as u32;
            for_each_sorted(assigns, in_gap, |line| {
                let Some(line) = lines.get(line) else { return };
                for p in sighted(line, view, pool) {
                    if predicted_run {
                        let d = distance_to_path(p, ring, i, run + 1);
                        report.disagreement_sum_m += d;
                        report.disagreement_max_m = report.disagreement_max_m.max(d);
                        report.disagreement_count += 1;
                    }
                    sink.line_point(p, report);
                }
                spliced += 1;
            });
        }
        if run > 0
            && sink.out.len() == before
            && burned
            && let (Some(a), Some(p), Some(q), Some(b)) =
                (ring.get(i), ring.get((i + 1) % n), ring.get((j + n - 1) % n), ring.get(j))
        {
            route_around(&mut sink, view, [a.position, p.position, q.position, b.position], report);
        }
        if (run > 0 || sink.out.len() > before)
            && let Some(m) = sink.marks.get_mut(at)
        {
            *m = true;
        }
        if j == first {
            break;
        }
        if let Some(p) = ring.get(j) {
            push_point(&mut sink, *p);
        }
        at = sink.out.len().saturating_sub(1);
        i = j;
    }
    SpliceOutcome { ok: sink.ok, lines: spliced, emitted: true }
}

/// Routes a ring's stretch through a footprint that saw no fire line over burned ground round
/// the footprint's far side: from where the stretch entered (`a` outside to `p` inside) to
/// where it left (`q` inside to `b` outside), counter-clockwise round it, so the footprint
/// joins the ring's burned side (its left). The fire line lies beyond; the route is checked
/// now, so the planner has no reason to look there again soon, and the predictor moves it
/// outward as it does any line. Without it the chord between `a` and `b` would put the line
/// back where the camera has just seen none, stale, to be chased again.
///
/// The route runs just outside the footprint, a little further out for each ring
/// ([`DETOUR_MARGIN_M`] × 1 to 4): two fires that met under one footprint then cross cleanly
/// and the next advance merges them, where routes along the very same edges would overlap and
/// the merge would be refused.
fn route_around<const N: usize>(
    sink: &mut Sink<'_, N>,
    view: &View,
    [a, p, q, b]: [Vec2; 4],
    report: &mut FoldReport,
) {
    let view = view.grown(DETOUR_MARGIN_M * (1 + sink.ring % 4) as f32);
    let corners = view.corners();
    let entry = view.edge_crossing(a, p);
    let exit = view.edge_crossing(b, q);
    let (from, to) = (view.perimeter_position(entry), view.perimeter_position(exit));
    // Corner k (mod 4) sits at perimeter position k; the walk goes `span` round from `from`.
    let span = {
        let r = (to - from) % 4.0;
        if r < 0.0 { r + 4.0 } else { r }
    };
    sink.bound_point(entry, report);
    for step in 0..4u8 {
        let k = libm::floorf(from) + 1.0 + f32::from(step);
        if k - from < span
            && let Some(c) = corners.get((k as i32).rem_euclid(4) as usize)
        {
            sink.bound_point(*c, report);
        }
    }
    sink.bound_point(exit, report);
}

/// Calls `f` with the line index of every assignment whose target passes `filter`, in order
/// of the target's key (ties by line index). O(k²) for k ≤ [`MAX_LINES`] assignments.
fn for_each_sorted(assigns: &[Assign], filter: impl Fn(&Target) -> bool, mut f: impl FnMut(usize)) {
    let key = |t: &Target| match *t {
        Target::Gap { key, .. } | Target::Whole { key, .. } => key,
        _ => 0.0,
    };
    let mut last: Option<(f32, usize)> = None;
    for _ in 0..assigns.len() {
        let next = assigns
            .iter()
            .filter(|a| filter(&a.target))
            .map(|a| (key(&a.target), a.line))
            .filter(|&(k, l)| last.is_none_or(|(lk, ll)| k > lk || (k == lk && l > ll)))
            .fold(None, |best: Option<(f32, usize)>, (k, l)| match best {
                Some((bk, bl)) if bk < k || (bk == k && bl < l) => Some((bk, bl)),
                _ => Some((k, l)),
            });
        let Some(n) = next else { break };
        f(n.1);
        last = Some(n);
    }
}

fn push_point<const N: usize>(sink: &mut Sink<'_, N>, p: Point) {
    if sink.out.push(Point { ring: sink.ring as u16, ..p }).is_err() {
        sink.ok = false;
    } else {
        sink.mark(false);
    }
}

/// Copies `ring` into `out` as ring `r`. False when `out` overflowed.
fn push_ring<const N: usize>(out: &mut heapless::Vec<Point, N>, ring: &[Point], r: usize) -> bool {
    ring.iter().all(|p| out.push(Point { ring: r as u16, ..*p }).is_ok())
}

/// Resamples one ring into `out` as ring `r` (see [`Map::resample`]); `None` on overflow,
/// else the counts of inserted and merged points.
fn resample_ring<const N: usize>(
    out: &mut heapless::Vec<Point, N>,
    marks: &mut [bool; N],
    ring: &[Point],
    r: usize,
    spacing: f32,
) -> Option<(u32, u32)> {
    let (close, long) = (0.75 * spacing, 1.5 * spacing);
    let start = out.len();
    let (mut inserted, mut merged) = (0u32, 0u32);
    // Writes a point, marking its outgoing edge new or not.
    let push =
        |out: &mut heapless::Vec<Point, N>, marks: &mut [bool; N], p: Point, new: bool| -> Option<()> {
            out.push(p).ok()?;
            if let Some(m) = marks.get_mut(out.len() - 1) {
                *m = new;
            }
            Some(())
        };
    let mark_last = |out: &heapless::Vec<Point, N>, marks: &mut [bool; N]| {
        if let Some(m) = out.len().checked_sub(1).and_then(|k| marks.get_mut(k)) {
            *m = true;
        }
    };
    // Interpolated points between `a` (the last written) and `b`.
    let fill =
        |out: &mut heapless::Vec<Point, N>, marks: &mut [bool; N], a: Point, b: Point, inserted: &mut u32| {
            let d = a.position.distance(b.position);
            if d > long {
                let pieces = (d / spacing + 0.5) as usize;
                if pieces > N {
                    return None;
                }
                mark_last(out, marks);
                for k in 1..pieces {
                    let t = k as f32 / pieces as f32;
                    let position = a.position + (b.position - a.position) * t;
                    let observed_s = a.observed_s.min(b.observed_s);
                    push(
                        out,
                        marks,
                        Point {
                            position,
                            observed_s,
                            ring: r as u16,
                            zone: 0,
                            observed: false,
                            sigma_dm: a.sigma_dm.max(b.sigma_dm),
                        },
                        true,
                    )?;
                    *inserted += 1;
                }
            }
            Some(())
        };
    let mut points = ring.iter().map(|p| Point { ring: r as u16, ..*p });
    let mut pending = points.next()?;
    let mut pending_new = false;
    for q in points {
        if q.position.distance(pending.position) < close {
            if q.observed_s > pending.observed_s {
                pending = q;
                // The edge into the moved point is new too.
                if out.len() > start {
                    mark_last(out, marks);
                }
            }
            pending_new = true;
            merged += 1;
            continue;
        }
        if let Some(&last) = out.get(start..).and_then(|s| s.last()) {
            fill(out, marks, last, pending, &mut inserted)?;
        }
        push(out, marks, pending, pending_new)?;
        pending = q;
        pending_new = false;
    }
    if let Some(&last) = out.get(start..).and_then(|s| s.last()) {
        fill(out, marks, last, pending, &mut inserted)?;
    }
    push(out, marks, pending, pending_new)?;
    // Closing edge, back to the ring's first point.
    let (Some(&first), Some(&last)) = (out.get(start), out.last()) else { return None };
    if out.len() - start > MIN_RING_POINTS && last.position.distance(first.position) < close {
        out.pop();
        mark_last(out, marks);
        merged += 1;
    } else {
        fill(out, marks, last, first, &mut inserted)?;
    }
    // The first point may have moved by a merge: check the closing edge too.
    mark_last(out, marks);
    Some((inserted, merged))
}

/// The points of `line` inside `view`.
fn kept<'a>(line: &'a Line<'_>, view: &'a View) -> impl Iterator<Item = Vec2> + 'a {
    line.points.iter().copied().filter(move |p| view.contains(*p))
}

/// The points of `line` inside `view` (`pool` 0: as seen, [`kept`]); with `pool` above 0, the
/// mean of each run of `2·pool + 1` of them along the line (the last run may be shorter). A
/// noisy frame's points are too rough to stand for a line at the map's spacing: their means
/// are fewer and smoother, and resampling fills the edges between them.
fn sighted<'a>(line: &'a Line<'_>, view: &'a View, pool: usize) -> impl Iterator<Item = Vec2> + 'a {
    let block = 2 * pool + 1;
    let mut points = kept(line, view);
    core::iter::from_fn(move || {
        let first = points.next()?;
        let (mut sum, mut k) = (Vec2::ZERO, 1u32);
        for q in points.by_ref().take(block - 1) {
            sum = sum + (q - first);
            k += 1;
        }
        Some(first + sum * (1.0 / k as f32))
    })
}

/// Start and end indices of each ring (a run of equal ring ids).
fn ring_ranges(points: &[Point]) -> impl Iterator<Item = (usize, usize)> + '_ {
    let mut start = 0;
    core::iter::from_fn(move || {
        let first = points.get(start)?;
        let len = points.get(start..)?.iter().take_while(|p| p.ring == first.ring).count();
        let range = (start, start + len);
        start += len;
        Some(range)
    })
}

/// The edges of a closed ring: (p₀, p₁), …, (pₙ₋₁, p₀).
fn edges(ring: &[Point]) -> impl Iterator<Item = (&Point, &Point)> {
    ring.iter().zip(ring.iter().cycle().skip(1))
}

fn mean(points: impl Iterator<Item = Vec2>) -> Vec2 {
    let (sum, n) = points.fold((Vec2::ZERO, 0u32), |(s, n), p| (s + p, n + 1));
    if n == 0 { sum } else { sum * (1.0 / n as f32) }
}

/// Mean position of the points (the zone or ring centre of §2.4).
fn centroid(points: &[Point]) -> Vec2 {
    let Some(origin) = points.first().map(|p| p.position) else { return Vec2::ZERO };
    origin + mean(points.iter().map(|p| p.position - origin))
}

/// A monotone stand-in for the angle of `v` in [0, 4), from +x counter-clockwise, with no
/// trigonometry.
fn pseudo_angle(v: Vec2) -> f32 {
    let s = v.x.abs() + v.y.abs();
    if s == 0.0 {
        return 0.0;
    }
    let t = v.y / s;
    if v.x >= 0.0 { if t >= 0.0 { t } else { 4.0 + t } } else { 2.0 - t }
}

/// Shortest distance from `p` to the path through `count` points of the closed `ring` from
/// index `from` (wrapping).
fn distance_to_path(p: Vec2, ring: &[Point], from: usize, count: usize) -> f32 {
    let n = ring.len();
    let at = |k: usize| ring.get((from + k) % n.max(1)).map(|q| q.position);
    let mut best = f32::INFINITY;
    for k in 0..count {
        let (Some(a), Some(b)) = (at(k), at(k + 1)) else { break };
        best = best.min(distance_to_segment(p, a, b));
    }
    best
}

/// Most crossings between two rings that a merge follows; rings that cross more often stay
/// apart (counted in [`AdvanceReport::merges_refused`]).
const MAX_CROSSINGS: usize = 64;

/// Where edge `edge[0]` of one ring properly crosses edge `edge[1]` of another, at the
/// fractions `param` along each.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Crossing {
    edge: [usize; 2],
    param: [f32; 2],
    at: Vec2,
}

/// How two rings lie to each other.
#[derive(Debug, PartialEq)]
enum Overlap {
    /// Disjoint: nothing to do.
    Apart,
    /// Their edges cross properly (at the crossings [`overlap`] collected).
    Crossing,
    /// The first lies wholly inside the second.
    Inside,
    /// The second lies wholly inside the first.
    Contains,
    /// They touch without crossing, or cross more than [`MAX_CROSSINGS`] times.
    Refused,
}

/// How rings `a` and `b` lie to each other, their crossings in `crossings`. Only edges
/// inside both bounding boxes are compared; `near` holds the indices of `b`'s (`a.len() ·
/// near` segment tests at most).
fn overlap(
    a: &[Point],
    b: &[Point],
    near: &mut [u16],
    crossings: &mut heapless::Vec<Crossing, MAX_CROSSINGS>,
) -> Overlap {
    crossings.clear();
    let (Some((lo_a, hi_a)), Some((lo_b, hi_b))) = (bounds(a), bounds(b)) else { return Overlap::Apart };
    let lo = Vec2::new(lo_a.x.max(lo_b.x), lo_a.y.max(lo_b.y));
    let hi = Vec2::new(hi_a.x.min(hi_b.x), hi_a.y.min(hi_b.y));
    if lo.x > hi.x || lo.y > hi.y {
        return Overlap::Apart;
    }
    let in_box = |p: Vec2, q: Vec2| {
        p.x.max(q.x) >= lo.x && p.x.min(q.x) <= hi.x && p.y.max(q.y) >= lo.y && p.y.min(q.y) <= hi.y
    };
    let mut count = 0;
    for (j, (c, d)) in edges(b).enumerate() {
        if in_box(c.position, d.position)
            && let Some(slot) = near.get_mut(count)
        {
            *slot = j as u16;
            count += 1;
        }
    }
    let near = near.get(..count).unwrap_or(&[]);
    let at = |ring: &[Point], k: usize| ring.get(k).map_or(Vec2::ZERO, |p| p.position);
    for (i, (p, q)) in edges(a).enumerate() {
        let (p, q) = (p.position, q.position);
        if !in_box(p, q) {
            continue;
        }
        for &j in near {
            let j = usize::from(j);
            let (c, d) = (at(b, j), at(b, if j + 1 == b.len() { 0 } else { j + 1 }));
            if !segments_touch(p, q, c, d) {
                continue;
            }
            // A proper crossing: strictly inside both edges.
            let (u, v, w) = (q - p, d - c, c - p);
            let denom = u.cross(v);
            let (s, t) = (w.cross(v) / denom, w.cross(u) / denom);
            let proper = denom != 0.0 && s > 0.0 && s < 1.0 && t > 0.0 && t < 1.0;
            let crossing = Crossing { edge: [i, j], param: [s, t], at: p + u * s };
            if !proper || crossings.push(crossing).is_err() {
                return Overlap::Refused;
            }
        }
    }
    if !crossings.is_empty() {
        Overlap::Crossing
    } else if a.first().is_some_and(|p| contains(b, p.position)) {
        Overlap::Inside
    } else if b.first().is_some_and(|p| contains(a, p.position)) {
        Overlap::Contains
    } else {
        Overlap::Apart
    }
}

/// Lowest and highest corner of the points' bounding box.
fn bounds(ring: &[Point]) -> Option<(Vec2, Vec2)> {
    let first = ring.first()?.position;
    Some(ring.iter().fold((first, first), |(lo, hi), p| {
        let q = p.position;
        (Vec2::new(lo.x.min(q.x), lo.y.min(q.y)), Vec2::new(hi.x.max(q.x), hi.y.max(q.y)))
    }))
}

/// Whether `p` lies inside `ring`.
fn contains(ring: &[Point], p: Vec2) -> bool {
    encloses(edges(ring).map(|(a, b)| (a.position, b.position)), p)
}

/// Appends the outer outline of the union of two crossing counter-clockwise rings to `out`
/// as ring `r`: from the leftmost vertex (on the outline whatever the overlap), along one
/// ring until it crosses the other, then along that one, to the start. False when `out`
/// overflows or the walk does not close (which simple rings that cross properly cannot do).
fn union_outline<const N: usize>(
    out: &mut heapless::Vec<Point, N>,
    rings: [&[Point]; 2],
    crossings: &[Crossing],
    r: usize,
) -> bool {
    let key = |p: &Point| (p.position.x, p.position.y);
    let mut start = (0usize, 0usize);
    let mut best: Option<(f32, f32)> = None;
    for (w, ring) in rings.iter().enumerate() {
        for (k, p) in ring.iter().enumerate() {
            if best.is_none_or(|b| key(p) < b) {
                (start, best) = ((w, k), Some(key(p)));
            }
        }
    }
    let vertex = |w: usize, k: usize| rings.get(w).and_then(|ring| ring.get(k)).copied();
    let Some(first) = vertex(start.0, start.1) else { return false };
    if out.push(Point { ring: r as u16, ..first }).is_err() {
        return false;
    }
    let (mut w, mut e, mut t) = (start.0, start.1, 0.0f32);
    let steps = rings.iter().map(|ring| ring.len()).sum::<usize>() + 2 * crossings.len() + 2;
    for _ in 0..steps {
        let len = rings.get(w).map_or(0, |ring| ring.len());
        let next = crossings
            .iter()
            .filter(|c| c.edge.get(w) == Some(&e) && c.param.get(w).is_some_and(|&p| p > t))
            .min_by(|x, y| x.param.get(w).partial_cmp(&y.param.get(w)).unwrap_or(core::cmp::Ordering::Equal));
        if let Some(c) = next {
            let (Some(from), Some(to)) = (vertex(w, e), vertex(w, if e + 1 == len { 0 } else { e + 1 }))
            else {
                return false;
            };
            let point = Point {
                position: c.at,
                observed_s: from.observed_s.min(to.observed_s),
                ring: r as u16,
                zone: 0,
                observed: false,
                sigma_dm: from.sigma_dm.max(to.sigma_dm),
            };
            if out.push(point).is_err() {
                return false;
            }
            w = 1 - w;
            e = c.edge.get(w).copied().unwrap_or(0);
            t = c.param.get(w).copied().unwrap_or(0.0);
        } else {
            e = if e + 1 >= len { 0 } else { e + 1 };
            t = 0.0;
            if (w, e) == start {
                return true;
            }
            let Some(p) = vertex(w, e) else { return false };
            if out.push(Point { ring: r as u16, ..p }).is_err() {
                return false;
            }
        }
    }
    false
}

/// Twice the signed area, positive counter-clockwise (relative to the first point, for
/// precision).
/// The unit outward normal of the counter-clockwise `ring` at its point `i`, across the chord
/// of its two neighbours (zero where they coincide: the point then stays).
fn outward_normal(ring: &[Point], i: usize) -> Vec2 {
    let n = ring.len();
    let at = |k: usize| ring.get(k % n.max(1)).map_or(Vec2::ZERO, |p| p.position);
    let chord = at(i + 1) - at(i + n.saturating_sub(1));
    let len = chord.norm();
    if len > 0.0 { Vec2::new(chord.y, -chord.x) * (1.0 / len) } else { Vec2::ZERO }
}

fn area2(ring: &[Point]) -> f32 {
    let Some(o) = ring.first().map(|p| p.position) else { return 0.0 };
    edges(ring).map(|(a, b)| (a.position - o).cross(b.position - o)).sum()
}

/// Why `ring` is not a valid ring, if it is not.
fn check_ring<const N: usize>(grid: &mut Grid<N>, ring: &[Point]) -> Result<(), Error> {
    check_ring_marked(grid, ring, None)
}

/// [`check_ring`] for a ring built from a simple one: only its edges marked in
/// `grid.marks[from..]` are new, so only pairs with one of them can cross.
fn check_new_edges<const N: usize>(grid: &mut Grid<N>, ring: &[Point], from: usize) -> Result<(), Error> {
    let marks = grid.marks;
    check_ring_marked(grid, ring, Some(marks.get(from..).unwrap_or(&[])))
}

fn check_ring_marked<const N: usize>(
    grid: &mut Grid<N>,
    ring: &[Point],
    marks: Option<&[bool]>,
) -> Result<(), Error> {
    if ring.len() < MIN_RING_POINTS {
        return Err(Error::RingTooSmall);
    }
    if ring.iter().any(|p| !p.position.is_finite()) {
        return Err(Error::NonFinitePoint);
    }
    if ring_problem_marked(grid, ring, marks).is_some() {
        return Err(Error::NotSimple);
    }
    if area2(ring) <= 0.0 {
        return Err(Error::NotCounterClockwise);
    }
    Ok(())
}

/// The first pair of edges (i, j) of `ring` that touch although they are not neighbours, or
/// neighbours that fold back on each other or have zero length.
fn ring_problem<const N: usize>(grid: &mut Grid<N>, ring: &[Point]) -> Option<(usize, usize)> {
    ring_problem_marked(grid, ring, None)
}

/// Flags (in `flags`, one per point) both ends of every edge of `ring` that crosses or
/// touches a non-neighbouring edge, and the three points around every degenerate vertex (a
/// zero-length edge or a reversal): every point that [`ring_problem`] could name, in one pass.
/// True when it flagged any.
fn ring_problems<const N: usize>(grid: &mut Grid<N>, ring: &[Point], flags: &mut [bool]) -> bool {
    let n = ring.len();
    if n < MIN_RING_POINTS {
        return false;
    }
    let mut flag = |k: usize| {
        if let Some(f) = flags.get_mut(k % n) {
            *f = true;
        }
    };
    let mut found = false;
    let position = |p: &Point| p.position;
    let next = ring.iter().cycle().skip(1).map(position);
    let after = ring.iter().cycle().skip(2).map(position);
    for (k, ((a, b), c)) in ring.iter().map(position).zip(next).zip(after).enumerate() {
        if degenerate(a, b, c) {
            for j in k..k + 3 {
                flag(j);
            }
            found = true;
        }
    }
    grid.each_crossing(ring, None, |i, j| {
        for k in [i, i + 1, j, j + 1] {
            flag(k);
        }
        found = true;
        true
    });
    found
}

/// Whether the path `a → b → c` has a zero-length first edge or turns straight back at `b`.
#[inline]
fn degenerate(a: Vec2, b: Vec2, c: Vec2) -> bool {
    let (u, v) = (b - a, c - b);
    u.norm_sq() < SAME_POINT_M * SAME_POINT_M || (u.cross(v) == 0.0 && u.dot(v) < 0.0)
}

/// [`ring_problem`], crossings searched only among pairs with a marked edge.
fn ring_problem_marked<const N: usize>(
    grid: &mut Grid<N>,
    ring: &[Point],
    marks: Option<&[bool]>,
) -> Option<(usize, usize)> {
    let n = ring.len();
    if n < MIN_RING_POINTS {
        return None;
    }
    let position = |p: &Point| p.position;
    let next = ring.iter().cycle().skip(1).map(position);
    let after = ring.iter().cycle().skip(2).map(position);
    // Two unmarked edges in a row were neighbours in the simple ring this one was built from.
    let marked = |k: usize| marks.is_none_or(|m| m.get(k).copied().unwrap_or(true));
    for (k, ((a, b), c)) in ring.iter().map(position).zip(next).zip(after).enumerate() {
        if !marked(k) && !marked(if k + 1 == n { 0 } else { k + 1 }) {
            continue;
        }
        if degenerate(a, b, c) {
            return Some((k, if k + 1 == n { 0 } else { k + 1 }));
        }
    }
    if let Some(found) = marks.and_then(|m| crossing_of_few(ring, m)) {
        return found;
    }
    grid.first_crossing(ring, marks)
}

/// Marked edges up to this many are tested against the others directly; more go through
/// the grid.
const FEW_MARKED: usize = 32;

/// A pair of non-neighbouring edges with a marked one that touch (like
/// [`Grid::first_crossing`], which finds the same pairs), found without building the grid:
/// one pass rejects every edge outside the marked edges' bounding box. A fold marks only the
/// few edges it spliced, and filing the whole ring costs more than this pass. `None` when
/// more than [`FEW_MARKED`] edges are marked.
fn crossing_of_few(ring: &[Point], marks: &[bool]) -> Option<Option<(usize, usize)>> {
    let n = ring.len();
    let marked = |k: usize| marks.get(k).copied().unwrap_or(true);
    let seg = |k: usize| {
        let a = ring.get(k).map_or(Vec2::ZERO, |p| p.position);
        let b = ring.get(if k + 1 >= n { 0 } else { k + 1 }).map_or(Vec2::ZERO, |p| p.position);
        (a, b)
    };
    let mut few = heapless::Vec::<(usize, Vec2, Vec2), FEW_MARKED>::new();
    let (mut lo, mut hi) =
        (Vec2::new(f32::INFINITY, f32::INFINITY), Vec2::new(f32::NEG_INFINITY, f32::NEG_INFINITY));
    for k in (0..n).filter(|&k| marked(k)) {
        let (a, b) = seg(k);
        few.push((k, a, b)).ok()?;
        lo = Vec2::new(lo.x.min(a.x).min(b.x), lo.y.min(a.y).min(b.y));
        hi = Vec2::new(hi.x.max(a.x).max(b.x), hi.y.max(a.y).max(b.y));
    }
    for t in 0..n {
        let (c, d) = seg(t);
        if c.x.max(d.x) < lo.x || c.x.min(d.x) > hi.x || c.y.max(d.y) < lo.y || c.y.min(d.y) > hi.y {
            continue;
        }
        let t_marked = marked(t);
        for &(k, a, b) in &few {
            let (lo_k, hi_k) = (k.min(t), k.max(t));
            let neighbours = hi_k == lo_k + 1 || (lo_k == 0 && hi_k + 1 == n);
            // A pair of marked edges is tested once, from its lower edge.
            if k == t || (t_marked && t < k) || neighbours {
                continue;
            }
            if segments_touch(a, b, c, d) {
                return Some(Some((lo_k, hi_k)));
            }
        }
    }
    Some(None)
}

/// A spatial hash of a ring's edges: each edge filed under the cell of its bounding box's
/// lower corner, cells as large as the largest edge extent, so that edges that touch are
/// filed in neighbouring cells (hash collisions only add candidates).
#[derive(Clone, Debug)]
struct Grid<const N: usize> {
    heads: [u16; GRID_BUCKETS],
    next: [u16; N],
    /// Per point of the scratch buffer: its outgoing edge is new (only those are checked
    /// against the others after a splice or a resample).
    marks: [bool; N],
}

impl<const N: usize> Grid<N> {
    fn bucket(cx: i32, cy: i32) -> usize {
        let h = (cx as u32).wrapping_mul(0x9E37_79B1) ^ (cy as u32).wrapping_mul(0x85EB_CA77);
        (h >> 22) as usize % GRID_BUCKETS
    }

    /// The first pair of non-neighbouring edges that touch; with `marks`, only pairs with at
    /// least one marked edge (`marks[k]`: edge k, from point k to k + 1).
    fn first_crossing(&mut self, ring: &[Point], marks: Option<&[bool]>) -> Option<(usize, usize)> {
        let mut first = None;
        self.each_crossing(ring, marks, |lo, hi| {
            first = Some((lo, hi));
            false
        });
        first
    }

    /// Hands `visit` every pair of non-neighbouring edges that touch, as (lower, higher) edge
    /// index, until it returns false; with `marks`, only pairs with a marked edge.
    fn each_crossing(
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::{Footprint, FootprintSpec};
    use crate::nn::{SplitMix64, unit};
    use crate::uav::State;
    use proptest::prelude::*;
    use proptest::test_runner::{Config as RunnerConfig, RngAlgorithm, TestRng, TestRunner};

    fn config() -> MapConfig {
        MapConfig::default()
    }

    fn view(x: f32, y: f32, heading: f32, along: f32, across: f32) -> View {
        let fp = Footprint::from_extents(along, across).unwrap();
        fp.at(&State { position: Vec2::new(x, y), speed_m_s: 18.0, heading_rad: heading })
    }

    fn pts<const N: usize>(map: &Map<N>) -> Vec<(f32, f32)> {
        map.points().iter().map(|p| (p.position.x, p.position.y)).collect()
    }

    /// A counter-clockwise ellipse of `n` points.
    #[test]
    fn resampling_keeps_a_young_fires_few_point_ring_in_shape() {
        // A three-point ring, as a 30 m contour gives a small fire (seen in a simulate run):
        // one edge of 48 m gets a midpoint, two corners 19 m apart merge, and the three points
        // left lie on a line, a sliver no forecast can grow again. Jittered, so that rounding
        // lets some slivers through the ring checks.
        let mut rng = SplitMix64::new(11);
        let mut map: Map = Map::new(&config()).unwrap();
        for _ in 0..400 {
            let mut jitter = |x: f32| x + 0.5 * (unit(&mut rng) - 0.5);
            let tri = [(3173.25, 3016.13), (3129.71, 3036.98), (3158.1, 3004.9)]
                .map(|(x, y)| Vec2::new(jitter(x), jitter(y)));
            map.load_front(0.0, &[&tri]).unwrap();
            // Predicted points, as the ring of a fire nobody watches is.
            map.advance(&Persistence { span_s: 100.0 }, 10.0).unwrap();
            let before = area2(map.points());
            let report = map.resample();
            let after = area2(map.points());
            assert!(after >= 0.5 * before && map.len() >= 3, "area {after} of {before}, {report:?}");
        }
        // A large ring resamples as usual.
        let big = ellipse((3000.0, 3000.0), 800.0, 500.0, 100);
        map.load_front(0.0, &[&big]).unwrap();
        let before = area2(map.points());
        let report = map.resample();
        assert_eq!(report.rings_kept, 0, "{report:?}");
        assert!((area2(map.points()) / before - 1.0).abs() < 0.01);
    }

    fn ellipse(c: (f64, f64), a: f64, b: f64, n: usize) -> Vec<Vec2> {
        (0..n)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / n as f64;
                Vec2::new((c.0 + a * t.cos()) as f32, (c.1 + b * t.sin()) as f32)
            })
            .collect()
    }

    /// Flies a footprint round a circular front (radius 500 m, growing by `spread` m/s) for
    /// `laps`, folding each 1 s frame's sighting with every point moved uniformly within a disc
    /// of `disturbance` m, advancing (without a forecast) and resampling every 10 frames as the
    /// tracker does. Returns the map, the fold reports' sum and the mean distance of its points
    /// from the true circle at the end, m.
    fn fly_round(
        config: &MapConfig,
        spread: f32,
        disturbance: f32,
        laps: usize,
        seed: u64,
    ) -> (Map, FoldReport, f32) {
        use core::f32::consts::{FRAC_PI_2, TAU};
        let c = Vec2::new(3000.0, 3000.0);
        let radius = |t: f32| 500.0 + spread * t;
        let circle = |r: f32, n: usize| -> Vec<Vec2> {
            (0..n)
                .map(|k| {
                    c + Vec2::new(
                        r * libm::cosf(TAU * k as f32 / n as f32),
                        r * libm::sinf(TAU * k as f32 / n as f32),
                    )
                })
                .collect()
        };
        let mut map: Map = Map::new(config).unwrap();
        map.load_front(0.0, &[&circle(radius(0.0), 100)]).unwrap();
        let mut rng = SplitMix64::new(seed);
        let mut total = FoldReport::default();
        let (mut a, mut t) = (0.0f32, 0.0f32);
        while a < laps as f32 * TAU {
            t += 1.0;
            let r = radius(t);
            a += 20.0 / r;
            let truth = circle(r, (TAU * r / 20.0) as usize);
            let v = view(c.x + r * libm::cosf(a), c.y + r * libm::sinf(a), a + FRAC_PI_2, 172.5, 363.4);
            // The circle's points in view, counter-clockwise from the first after one outside.
            let first = (0..truth.len()).find(|&k| !v.contains(truth[k])).unwrap();
            let mut seen = Vec::new();
            for k in 0..truth.len() {
                let p = truth[(first + k) % truth.len()];
                if v.contains(p) {
                    let (dx, dy) = loop {
                        let (x, y) = (2.0 * unit(&mut rng) - 1.0, 2.0 * unit(&mut rng) - 1.0);
                        if x * x + y * y <= 1.0 {
                            break (x * disturbance, y * disturbance);
                        }
                    };
                    seen.push(p + Vec2::new(dx, dy));
                }
            }
            let report = map
                .fold_observation(t, &v, &[Line { points: &seen, closed: false }], Ground::Unburned)
                .unwrap();
            total.add(&report);
            if (t as u32).is_multiple_of(10) {
                map.advance(&Persistence { span_s: 100.0 }, t).unwrap();
                map.resample();
            }
        }
        // Of the points seen in the last 30 s, each against the front when it was seen.
        let fresh: Vec<f32> = map
            .points()
            .iter()
            .filter(|p| p.observed_s >= t - 30.0)
            .map(|p| (p.position.distance(c) - radius(p.observed_s)).abs())
            .collect();
        let error = fresh.iter().sum::<f32>() / fresh.len().max(1) as f32;
        (map, total, error)
    }

    #[test]
    fn a_filtered_map_averages_noisy_frames_onto_the_front() {
        // Three laps round a 500 m fire, frames jittered within 50 m (σ 25 m across the front).
        for spread in [0.0, 0.3] {
            let exact = MapConfig { observation_sigma_m: 0.0, ..config() };
            let filtered = MapConfig { observation_sigma_m: 25.0, ..config() };
            let (clean_map, _, clean) = fly_round(&exact, spread, 0.0, 3, 7);
            let (raw_map, raw_report, raw) = fly_round(&exact, spread, 50.0, 3, 7);
            let (map, report, error) = fly_round(&filtered, spread, 50.0, 3, 7);
            check_invariants(&map, config().zone_distance_m);
            assert_eq!(map.ring_count(), 1);
            // Taken as exact, the jitter stays in the map and a third of the frames are refused
            // as self-crossing; filtered, the map lies within a quarter of the noise.
            assert!(raw > 15.0 && raw_report.splices_rejected > 200, "raw {raw} m, {raw_report:?}");
            let share = if spread == 0.0 { 0.4 } else { 0.7 };
            assert!(error < share * raw, "spread {spread}: {error} m against {raw} m raw");
            assert!(report.splices_rejected < 20, "{report:?}");
            // Neither crumpled nor thinned: about as many points as the exact map.
            let ratio = map.len() as f32 / clean_map.len() as f32;
            assert!((0.9..1.15).contains(&ratio), "{} points against {}", map.len(), clean_map.len());
            assert!(raw_map.len() > map.len(), "the raw map is crumpled");
            assert!(clean < 2.5, "exact frames: {clean} m");
        }
    }

    /// A straight stretch of belief along y = 0 (a large square ring's south side), seen at
    /// `now_s` by a footprint centred on (x, 0), and the frame's points.
    fn square_ring() -> Vec<Vec2> {
        let mut ring = Vec::new();
        for k in 0..40 {
            ring.push(Vec2::new(3000.0 + 30.0 * k as f32, 3000.0));
        }
        for k in 0..40 {
            ring.push(Vec2::new(4200.0, 3000.0 + 30.0 * k as f32));
        }
        for k in 0..40 {
            ring.push(Vec2::new(4200.0 - 30.0 * k as f32, 4200.0));
        }
        for k in 0..40 {
            ring.push(Vec2::new(3000.0, 4200.0 - 30.0 * k as f32));
        }
        ring
    }

    #[test]
    fn a_sighting_moves_a_belief_point_by_its_filter_gain() {
        // σₒ = 30 m pools one neighbour on either side (k = 3 points of one each); a point last
        // seen exactly 30 s ago at 1 m/s has σ = 30 m: K = 900 / (900 + 900/3) = 0.75, so a line
        // seen 10 m north moves it 7.5 m, and σ becomes √(0.25 · 900) = 15 m.
        let config = MapConfig { observation_sigma_m: 30.0, uncertainty_growth_m_s: 1.0, ..config() };
        let mut map: Map = Map::new(&config).unwrap();
        map.load_front(0.0, &[&square_ring()]).unwrap();
        let v = view(3600.0, 3000.0, 0.0, 172.0, 100.0);
        let seen: Vec<Vec2> =
            (0..40).map(|k| Vec2::new(3000.0 + 30.0 * k as f32, 3010.0)).filter(|p| v.contains(*p)).collect();
        let report = map
            .fold_observation(30.0, &v, &[Line { points: &seen, closed: false }], Ground::Unburned)
            .unwrap();
        assert_eq!(report.points_updated, seen.len() as u32, "{report:?}");
        assert_eq!((report.points_added, report.points_removed, report.splices_rejected), (0, 0, 0));
        let at = |map: &Map, x: f32| {
            *map.points().iter().find(|p| (p.position.x - x).abs() < 1e-3 && p.position.y < 3100.0).unwrap()
        };
        let middle = at(&map, 3600.0);
        assert!((middle.position.y - 3007.5).abs() < 1e-3, "{middle:?}");
        assert_eq!(middle.sigma_dm, 150);
        assert!(middle.observed && middle.observed_s == 30.0);
        // The end points of the stretch pool one side only: k = 2, K = 900 / 1350, 6.67 m.
        let end = at(
            &map,
            3000.0 + 30.0 * seen.iter().map(|p| ((p.x - 3000.0) / 30.0).round() as i32).min().unwrap() as f32,
        );
        assert!((end.position.y - 3000.0 - 20.0 / 3.0).abs() < 1e-2, "{end:?}");
        // Outside the footprint nothing moved.
        assert_eq!(at(&map, 3000.0).position, Vec2::new(3000.0, 3000.0));
        // Seen again at once, with σ 15 m the same 10 m line moves it 2.5 m less far.
        let report = map
            .fold_observation(30.0, &v, &[Line { points: &seen, closed: false }], Ground::Unburned)
            .unwrap();
        assert_eq!(report.points_updated, seen.len() as u32);
        let again = at(&map, 3600.0);
        // K = 225 / (225 + 300) = 0.43: 2.5 m of the 2.5 m left go 1.07 m.
        assert!((again.position.y - (3007.5 + 2.5 * 225.0 / 525.0)).abs() < 1e-3, "{again:?}");
    }

    #[test]
    fn a_noisy_frame_that_saw_fire_near_a_ring_keeps_it() {
        // A young fire wholly inside the footprint; the detector's noise put every reported
        // point just outside it. Taken as exact, the ring was not seen and goes; filtered, the
        // frame's report keeps it.
        let ring = ellipse((3000.0, 3000.0), 40.0, 30.0, 12);
        let v = view(3000.0, 3000.0, 0.0, 172.0, 363.0);
        let reported: Vec<Vec2> = (0..5).map(|k| Vec2::new(2900.0 + 40.0 * k as f32, 3190.0)).collect();
        assert!(reported.iter().all(|p| !v.contains(*p)));
        let line = [Line { points: &reported, closed: false }];
        for (sigma, kept) in [(0.0, false), (80.0, true)] {
            let mut map: Map = Map::new(&MapConfig { observation_sigma_m: sigma, ..config() }).unwrap();
            map.load_front(0.0, &[&ring]).unwrap();
            map.fold_observation(10.0, &v, &line, Ground::Unburned).unwrap();
            assert_eq!(map.ring_count() == 1, kept, "σₒ {sigma}");
            // With nothing reported at all, the ring has gone whatever the noise.
            map.fold_observation(11.0, &v, &[], Ground::Burned).unwrap();
            assert!(map.is_empty() || map.ring_count() == 1, "σₒ {sigma}");
        }
    }

    /// Independent check of every invariant, in f64 and by brute force.
    fn check_invariants<const N: usize>(map: &Map<N>, zone_distance_m: f32) {
        let points = map.points();
        assert!(points.len() <= N);
        let mut rings: Vec<&[Point]> = Vec::new();
        let mut start = 0;
        for k in 1..=points.len() {
            if k == points.len() || points[k].ring != points[start].ring {
                assert_eq!(usize::from(points[start].ring), rings.len(), "ring ids must count up from 0");
                rings.push(&points[start..k]);
                start = k;
            }
        }
        assert_eq!(rings.len(), map.ring_count());
        let mut last_zone: Option<u16> = None;
        for ring in &rings {
            let n = ring.len();
            assert!(n >= MIN_RING_POINTS, "ring of {n} points");
            let p: Vec<(f64, f64)> =
                ring.iter().map(|q| (f64::from(q.position.x), f64::from(q.position.y))).collect();
            assert!(p.iter().all(|q| q.0.is_finite() && q.1.is_finite()));
            let area: f64 = (0..n).map(|i| p[i].0 * p[(i + 1) % n].1 - p[(i + 1) % n].0 * p[i].1).sum();
            assert!(area > 0.0, "ring must run counter-clockwise (area {area})");
            for i in 0..n {
                let (a, b) = (p[i], p[(i + 1) % n]);
                assert!((a.0 - b.0).hypot(a.1 - b.1) > 0.0, "zero-length edge");
                for j in i + 2..n {
                    if i == 0 && j == n - 1 {
                        continue;
                    }
                    let (c, d) = (p[j], p[(j + 1) % n]);
                    assert!(!touch64(a, b, c, d), "edges {i} and {j} of a {n}-point ring touch");
                }
            }
            // Zones: a new zone exactly at edges longer than D_f, numbered up along storage.
            for (i, q) in ring.iter().enumerate() {
                if let Some(z) = last_zone {
                    let new_zone = i == 0 || q.position.distance(ring[i - 1].position) > zone_distance_m;
                    assert_eq!(q.zone, if new_zone { z + 1 } else { z }, "zone numbering at point {i}");
                }
                last_zone = Some(q.zone);
            }
        }
        assert_eq!(map.zone_count(), last_zone.map_or(0, |z| usize::from(z) + 1));
    }

    fn touch64(a: (f64, f64), b: (f64, f64), c: (f64, f64), d: (f64, f64)) -> bool {
        let o = |p: (f64, f64), q: (f64, f64), r: (f64, f64)| {
            (q.0 - p.0) * (r.1 - p.1) - (q.1 - p.1) * (r.0 - p.0)
        };
        let on = |p: (f64, f64), q: (f64, f64), r: (f64, f64)| {
            r.0 >= p.0.min(q.0) && r.0 <= p.0.max(q.0) && r.1 >= p.1.min(q.1) && r.1 <= p.1.max(q.1)
        };
        let (o1, o2, o3, o4) = (o(a, b, c), o(a, b, d), o(c, d, a), o(c, d, b));
        if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
            return true;
        }
        (o1 == 0.0 && on(a, b, c))
            || (o2 == 0.0 && on(a, b, d))
            || (o3 == 0.0 && on(c, d, a))
            || (o4 == 0.0 && on(c, d, b))
    }

    #[test]
    fn splice_replaces_the_belief_inside_the_footprint() {
        let mut map: Map = Map::new(&config()).unwrap();
        let square: Vec<Vec2> =
            [(0., 0.), (50., 0.), (100., 0.), (100., 50.), (100., 100.), (50., 100.), (0., 100.), (0., 50.)]
                .iter()
                .map(|&(x, y)| Vec2::new(x, y))
                .collect();
        map.load_front(0.0, &[&square]).unwrap();
        assert_eq!(map.len(), 8);
        // Footprint x ∈ [80, 120], y ∈ [30, 70]: only (100, 50) is inside.
        let v = view(100.0, 50.0, 0.0, 40.0, 40.0);
        let seen = [Vec2::new(110.0, 40.0), Vec2::new(110.0, 60.0), Vec2::new(500.0, 500.0)];
        let report = map
            .fold_observation(10.0, &v, &[Line { points: &seen, closed: false }], Ground::Unburned)
            .unwrap();
        assert_eq!(
            pts(&map),
            vec![
                (0., 0.),
                (50., 0.),
                (100., 0.),
                (110., 40.),
                (110., 60.),
                (100., 100.),
                (50., 100.),
                (0., 100.),
                (0., 50.)
            ]
        );
        assert_eq!((report.points_added, report.points_removed, report.points_outside), (2, 1, 1));
        assert_eq!(report.lines_spliced, 1);
        assert!(!report.degraded());
        // The new points are observed at 10 s; the old ones keep their time.
        assert!(map.points()[3].observed && map.points()[3].observed_s == 10.0);
        assert_eq!(map.points()[0].observed_s, 0.0);
        // Shoelace by hand: the square's 10 000 m² plus the trapezoid (100,0)-(110,40)-(110,60)-(100,100)
        // minus nothing: 10 000 + (10·40/2 + 10·20 + 10·40/2) = 10 600 m².
        assert!((0.5 * area2(map.points()) - 10_600.0).abs() < 1e-2);
        // Disagreement: the replaced belief (100, 50) was observed, not predicted: not counted.
        assert_eq!(report.disagreement_count, 0);
    }

    /// A 100 m square, a point every 10 m, counter-clockwise from the origin.
    fn fine_square() -> Vec<Vec2> {
        let mut ring = Vec::new();
        for (from, step) in [
            ((0., 0.), (10., 0.)),
            ((100., 0.), (0., 10.)),
            ((100., 100.), (-10., 0.)),
            ((0., 100.), (0., -10.)),
        ] {
            for k in 0..10 {
                ring.push(Vec2::new(from.0 + step.0 * k as f32, from.1 + step.1 * k as f32));
            }
        }
        ring
    }

    #[test]
    fn a_footprint_without_fire_over_burned_ground_pushes_the_line_beyond_it() {
        // Footprint x ∈ [80, 120], y ∈ [30, 70] on the square's east edge; no line seen.
        // Any heading a multiple of a right angle gives the same square footprint.
        for heading in
            [0.0, core::f32::consts::FRAC_PI_2, core::f32::consts::PI, -core::f32::consts::FRAC_PI_2]
        {
            let mut map: Map = Map::new(&config()).unwrap();
            map.load_front(0.0, &[&fine_square()]).unwrap();
            let v = view(100.0, 50.0, heading, 40.0, 40.0);
            let r = map.fold_observation(10.0, &v, &[], Ground::Burned).unwrap();
            // The five points x = 100, y = 30..70 go; the line runs round the footprint's far
            // side: (100, 30), (120, 30), (120, 70), (100, 70), checked now.
            assert_eq!(r.points_removed, 5, "heading {heading}");
            // Just outside it: 0.5 m out for ring 0.
            assert!(!map.points().iter().any(|p| v.contains(p.position)));
            assert!(
                (0.5 * area2(map.points()) - (10_800.0 + 20.0 + 20.5)).abs() < 0.5,
                "{}",
                0.5 * area2(map.points())
            );
            let new: Vec<(f32, f32)> = map
                .points()
                .iter()
                .filter(|p| p.observed_s == 10.0 && !p.observed)
                .map(|p| (p.position.x, p.position.y))
                .collect();
            let want = [(100.0, 29.5), (120.5, 29.5), (120.5, 70.5), (100.0, 70.5)];
            assert_eq!(new.len(), want.len(), "heading {heading}: {new:?}");
            for (got, want) in new.iter().zip(want) {
                assert!(
                    (got.0 - want.0).abs() < 1e-3 && (got.1 - want.1).abs() < 1e-3,
                    "heading {heading}: {new:?}"
                );
            }
        }
    }

    #[test]
    fn a_footprint_without_fire_over_unburned_ground_removes_the_line_in_it() {
        let mut map: Map = Map::new(&config()).unwrap();
        map.load_front(0.0, &[&fine_square()]).unwrap();
        let v = view(100.0, 50.0, 0.0, 40.0, 40.0);
        let r = map.fold_observation(10.0, &v, &[], Ground::Unburned).unwrap();
        // Straight across from (100, 20) to (100, 80): the square's area, no point in the
        // footprint, none checked now (the fire may come yet).
        assert_eq!(r.points_removed, 5);
        assert!((0.5 * area2(map.points()) - 10_000.0).abs() < 0.5);
        assert!(!map.points().iter().any(|p| v.contains(p.position) || p.observed_s == 10.0));
    }

    #[test]
    fn a_stretch_across_a_footprint_corner_goes_round_the_corner() {
        // Footprint x ∈ [90, 130], y ∈ [80, 120] holds the square's corner (100, 100).
        let v = view(110.0, 100.0, 0.0, 40.0, 40.0);
        // Burned: round the far side of the footprint grown by 0.5 m, [89.5, 130.5]²-ish.
        let burned = 10_000.0 + 41.0 * 41.0 - 10.5 * 20.5;
        // Unburned: straight from (100, 70) to (80, 100), cutting 20 × 30 / 2 m².
        for (ground, area) in [(Ground::Burned, burned), (Ground::Unburned, 10_000.0 - 300.0)] {
            let mut map: Map = Map::new(&config()).unwrap();
            map.load_front(0.0, &[&fine_square()]).unwrap();
            map.fold_observation(10.0, &v, &[], ground).unwrap();
            assert!(
                (0.5 * area2(map.points()) - area).abs() < 0.5,
                "{ground:?}: {}",
                0.5 * area2(map.points())
            );
        }
    }

    #[test]
    fn two_rings_seen_burned_between_them_merge() {
        // Two squares 20 m apart; a footprint over the gap, x ∈ [80, 140], y ∈ [30, 70],
        // sees no line and burned ground: the fires have met there.
        let mut map: Map = Map::new(&config()).unwrap();
        let east: Vec<Vec2> = fine_square().iter().map(|p| Vec2::new(p.x + 120.0, p.y)).collect();
        map.load_front(0.0, &[&fine_square(), &east]).unwrap();
        let v = view(110.0, 50.0, 0.0, 60.0, 40.0);
        map.fold_observation(10.0, &v, &[], Ground::Burned).unwrap();
        let r = map.advance(&Persistence { span_s: 100.0 }, 20.0).unwrap();
        assert_eq!(map.rings().count(), 1, "{r:?}");
        assert!(
            !map.points()
                .iter()
                .any(|p| v.contains(p.position) && p.position.y > 30.5 && p.position.y < 69.5)
        );
    }

    #[test]
    fn disagreement_measures_distance_to_the_predicted_belief() {
        let mut map: Map = Map::new(&config()).unwrap();
        let square: Vec<Vec2> = [(0., 0.), (100., 0.), (100., 50.), (100., 100.), (0., 100.)]
            .iter()
            .map(|&(x, y)| Vec2::new(x, y))
            .collect();
        map.load_front(0.0, &[&square]).unwrap();
        map.advance(&Persistence { span_s: 100.0 }, 10.0).unwrap();
        assert!(map.points().iter().all(|p| !p.observed));
        let v = view(100.0, 50.0, 0.0, 40.0, 40.0);
        // The belief's edge is x = 100; observed points 7 m and 9 m beyond it.
        let seen = [Vec2::new(107.0, 40.0), Vec2::new(109.0, 60.0)];
        let r = map
            .fold_observation(20.0, &v, &[Line { points: &seen, closed: false }], Ground::Unburned)
            .unwrap();
        assert_eq!(r.disagreement_count, 2);
        assert!((r.disagreement_mean_m().unwrap() - 8.0).abs() < 1e-4);
        assert!((r.disagreement_max_m - 9.0).abs() < 1e-4);
    }

    #[test]
    fn rejected_inputs_leave_the_map_untouched() {
        let mut map: Map = Map::new(&config()).unwrap();
        let ring = ellipse((3000.0, 3000.0), 500.0, 300.0, 64);
        map.load_front(0.0, &[&ring]).unwrap();
        let before = map.points().to_vec();
        let v = view(3500.0, 3000.0, 0.5, 172.5, 363.4);
        let nan = [Vec2::new(3500.0, f32::NAN)];
        assert_eq!(
            map.fold_observation(1.0, &v, &[Line { points: &nan, closed: false }], Ground::Unburned),
            Err(Error::NonFinitePoint)
        );
        assert_eq!(map.fold_observation(f32::NAN, &v, &[], Ground::Unburned), Err(Error::NonFiniteTime));
        assert_eq!(
            map.fold_observation(1.0, &v, &[Line { points: &[], closed: false }], Ground::Unburned),
            Err(Error::EmptyLine)
        );
        let two = [Vec2::new(3500.0, 3000.0), Vec2::new(3501.0, 3001.0)];
        assert_eq!(
            map.fold_observation(1.0, &v, &[Line { points: &two, closed: true }], Ground::Unburned),
            Err(Error::RingTooSmall)
        );
        let many = [Line { points: &two, closed: false }; MAX_LINES + 1];
        assert_eq!(map.fold_observation(1.0, &v, &many, Ground::Unburned), Err(Error::TooManyLines));
        let clockwise: Vec<Vec2> = ring.iter().rev().copied().collect();
        assert_eq!(map.load_front(1.0, &[&clockwise]), Err(Error::NotCounterClockwise));
        let bow_tie =
            [Vec2::new(0.0, 0.0), Vec2::new(100.0, 100.0), Vec2::new(100.0, 0.0), Vec2::new(0.0, 100.0)];
        assert_eq!(map.load_front(1.0, &[&bow_tie]), Err(Error::NotSimple));
        let repeated =
            [Vec2::new(0.0, 0.0), Vec2::new(100.0, 0.0), Vec2::new(100.0, 0.0), Vec2::new(0.0, 100.0)];
        assert_eq!(map.load_front(1.0, &[&repeated]), Err(Error::NotSimple));
        assert_eq!(map.load_front(1.0, &[&two]), Err(Error::RingTooSmall));
        assert_eq!(map.load_front(1.0, &[ring.as_slice(); MAX_RINGS + 1]), Err(Error::TooManyRings));
        assert_eq!(map.advance(&Persistence { span_s: 0.0 }, 5.0), Err(Error::BadSpan));
        assert_eq!(map.advance(&Persistence { span_s: 100.0 }, -5.0), Err(Error::TimeWentBackwards));
        assert_eq!(map.points(), &before[..]);
        assert_eq!(crate::Error::from(Error::NotSimple).to_string(), "map: a ring crosses itself");
    }

    #[test]
    fn zones_split_at_edges_longer_than_d_f() {
        let mut map: Map = Map::new(&config()).unwrap();
        let ring: Vec<Vec2> = [
            (0., 0.),
            (100., 0.),
            (2000., 0.),
            (2100., 0.),
            (2100., 100.),
            (2000., 100.),
            (100., 100.),
            (0., 100.),
        ]
        .iter()
        .map(|&(x, y)| Vec2::new(x, y))
        .collect();
        map.load_front(0.0, &[&ring]).unwrap();
        assert_eq!(map.zone_count(), 2);
        check_invariants(&map, 500.0);
        let west = map.points().iter().filter(|p| p.position.x < 1000.0).map(|p| p.zone).collect::<Vec<_>>();
        let east = map.points().iter().filter(|p| p.position.x > 1000.0).map(|p| p.zone).collect::<Vec<_>>();
        assert_eq!(west.len(), 4);
        assert!(
            west.iter().all(|&z| z == west[0]) && east.iter().all(|&z| z == east[0]) && west[0] != east[0]
        );
        // A second ring is a zone of its own.
        let small = ellipse((5000.0, 5000.0), 100.0, 100.0, 20);
        map.load_front(0.0, &[&ring, &small]).unwrap();
        assert_eq!((map.ring_count(), map.zone_count()), (2, 3));
    }

    #[test]
    fn an_advance_that_crosses_its_ring_in_many_places_is_repaired_not_frozen() {
        // A comb: a circle of radius 1000 m cut by 20 slots 6 m wide and 100 m deep. Every
        // point goes 5 m outward and 8 m around toward its nearest slot: across the front,
        // each slot's walls close 16 m on a 6 m gap, 20 bays closing at once, more than the
        // repair rounds revert one at a time.
        const SLOTS: usize = 20;
        const ARC_POINTS: usize = 10;
        const HALF_WIDTH_RAD: f32 = 0.003;
        const SECTOR: f32 = core::f32::consts::TAU / SLOTS as f32;
        let centre = Vec2::new(3000.0, 3000.0);
        let at = |a: f32, r: f32| centre + Vec2::new(libm::cosf(a), libm::sinf(a)) * r;
        struct Comb;
        impl Forecast for Comb {
            fn span_s(&self) -> f32 {
                10.0
            }
            fn forecast(&self, _frame: &Frame, p: Vec2) -> Vec2 {
                let d = p - Vec2::new(3000.0, 3000.0);
                let radial = d * (1.0 / d.norm());
                // Counter-clockwise when the nearest slot lies ahead.
                let a = libm::atan2f(d.y, d.x).rem_euclid(SECTOR);
                let toward = if a > SECTOR / 2.0 { 1.0 } else { -1.0 };
                p + radial * 5.0 + Vec2::new(-radial.y, radial.x) * (8.0 * toward)
            }
        }
        let mut ring = Vec::new();
        for k in 0..SLOTS {
            let (a0, a1) = (k as f32 * SECTOR + HALF_WIDTH_RAD, (k + 1) as f32 * SECTOR - HALF_WIDTH_RAD);
            for j in 0..ARC_POINTS {
                ring.push(at(a0 + (a1 - a0) * (j as f32 + 0.5) / ARC_POINTS as f32, 1000.0));
            }
            let wall = [1000.0, 975.0, 950.0, 925.0, 900.0];
            ring.extend(wall.iter().map(|&r| at(a1, r)));
            ring.extend(wall.iter().rev().map(|&r| at(a1 + 2.0 * HALF_WIDTH_RAD, r)));
        }
        let mut map: Map = Map::new(&config()).unwrap();
        map.load_front(0.0, &[&ring]).unwrap();
        assert_eq!(map.points().len(), SLOTS * (ARC_POINTS + 10));
        let r = map.advance(&Comb, 10.0).unwrap();
        assert_eq!(r.rings_frozen, 0, "{r:?}");
        assert!(r.reverted >= 2 * SLOTS as u32, "{r:?}");
        let mut grid = Grid::<1024> { heads: [NIL; GRID_BUCKETS], next: [0; 1024], marks: [false; 1024] };
        assert_eq!(ring_problem(&mut grid, map.points()), None, "the ring stays simple");
        // The arcs between the slots went straight out.
        let mut away = 0;
        for (p, old) in map.points().iter().zip(&ring) {
            let a = libm::atan2f(old.y - 3000.0, old.x - 3000.0).rem_euclid(SECTOR);
            if (a - SECTOR / 2.0).abs() < SECTOR / 4.0 {
                let radius = p.position.distance(centre);
                assert!((radius - 1005.0).abs() < 0.01, "radius {radius}");
                away += 1;
            }
        }
        assert!(away >= SLOTS * ARC_POINTS / 2, "{away} points between the slots");
    }

    #[test]
    fn advance_moves_unobserved_points_outward_only() {
        struct Radial(f32);
        impl Forecast for Radial {
            fn span_s(&self) -> f32 {
                100.0
            }
            fn forecast(&self, _frame: &Frame, p: Vec2) -> Vec2 {
                let d = p - Vec2::new(3000.0, 3000.0);
                p + d * (self.0 / d.norm())
            }
        }
        let mut map: Map = Map::new(&config()).unwrap();
        let ring = ellipse((3000.0, 3000.0), 1000.0, 1000.0, 200);
        map.load_front(0.0, &[&ring]).unwrap();
        let r = map.advance(&Radial(50.0), 10.0).unwrap();
        assert_eq!((r.moved, r.held, r.reverted), (200, 0, 0));
        for p in map.points() {
            let radius = p.position.distance(Vec2::new(3000.0, 3000.0));
            assert!((radius - 1005.0).abs() < 0.01, "radius {radius}");
            assert!(!p.observed);
        }
        // Inward motion is refused: a spreading front leaves its zone's centre.
        let before = map.points().to_vec();
        let r = map.advance(&Radial(-50.0), 20.0).unwrap();
        assert_eq!((r.moved, r.held), (0, 200));
        assert_eq!(pts(&map), before.iter().map(|p| (p.position.x, p.position.y)).collect::<Vec<_>>());
        // Points observed at `now` keep their observed position.
        let v = view(4005.0, 3000.0, 0.0, 172.5, 363.4);
        let seen: Vec<Vec2> =
            ellipse((3000.0, 3000.0), 1010.0, 1010.0, 400).into_iter().filter(|p| v.contains(*p)).collect();
        let seen: Vec<Vec2> = {
            // In counter-clockwise order, starting below the x axis.
            let mut s = seen;
            s.sort_by(|a, b| (a.y).partial_cmp(&b.y).unwrap());
            s
        };
        map.fold_observation(30.0, &v, &[Line { points: &seen, closed: false }], Ground::Unburned).unwrap();
        let observed: Vec<Point> = map.points().iter().filter(|p| p.observed).copied().collect();
        assert_eq!(observed.len(), seen.len());
        map.advance(&Radial(50.0), 30.0).unwrap();
        for p in &observed {
            assert!(map.points().contains(p), "an observed point moved");
        }
        check_invariants(&map, 500.0);
    }

    #[test]
    fn advance_moves_points_across_the_front_not_along_it() {
        // 50 m outward and 80 m counter-clockwise along the circle, per span.
        struct Swirl;
        impl Forecast for Swirl {
            fn span_s(&self) -> f32 {
                100.0
            }
            fn forecast(&self, _frame: &Frame, p: Vec2) -> Vec2 {
                let d = p - Vec2::new(3000.0, 3000.0);
                let radial = d * (1.0 / d.norm());
                p + radial * 50.0 + Vec2::new(-radial.y, radial.x) * 80.0
            }
        }
        let mut map: Map = Map::new(&config()).unwrap();
        let ring = ellipse((3000.0, 3000.0), 1000.0, 1000.0, 200);
        map.load_front(0.0, &[&ring]).unwrap();
        let before = map.points().to_vec();
        let r = map.advance(&Swirl, 100.0).unwrap();
        assert_eq!((r.moved, r.held, r.reverted, r.rings_frozen), (200, 0, 0, 0));
        // Each point went 50 m straight out: its bearing from the centre is unchanged.
        for (p, old) in map.points().iter().zip(&before) {
            let (d, d0) = (p.position - Vec2::new(3000.0, 3000.0), old.position - Vec2::new(3000.0, 3000.0));
            assert!((d.norm() - 1050.0).abs() < 0.05, "radius {}", d.norm());
            assert!(
                (d.x * d0.y - d.y * d0.x).abs() / (d.norm() * d0.norm()) < 1e-5,
                "{p:?} slid from {old:?}"
            );
        }
        check_invariants(&map, 500.0);
    }

    fn square(x0: f32, y0: f32, side: f32) -> [Vec2; 4] {
        [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)].map(|(u, v)| Vec2::new(x0 + side * u, y0 + side * v))
    }

    /// `got` is `want` read from some starting point (rings may be rotated).
    fn same_cycle(got: &[(f32, f32)], want: &[(f32, f32)]) -> bool {
        got.len() == want.len()
            && (0..want.len()).any(|k| got.iter().zip(want.iter().cycle().skip(k)).all(|(g, w)| g == w))
    }

    #[test]
    fn fold_reports_add_up() {
        let a = FoldReport {
            points_added: 3,
            lines_spliced: 1,
            disagreement_max_m: 5.0,
            disagreement_count: 2,
            ..FoldReport::default()
        };
        let b = FoldReport {
            points_added: 4,
            splices_rejected: 1,
            reduced: true,
            disagreement_max_m: 2.0,
            disagreement_sum_m: 6.0,
            disagreement_count: 3,
            ..FoldReport::default()
        };
        let mut sum = FoldReport::default();
        sum.add(&a);
        sum.add(&b);
        assert_eq!((sum.points_added, sum.lines_spliced, sum.splices_rejected), (7, 1, 1));
        assert!(sum.reduced && !sum.abandoned && sum.degraded());
        assert_eq!((sum.disagreement_max_m, sum.disagreement_sum_m, sum.disagreement_count), (5.0, 6.0, 5));
    }

    #[test]
    fn memory_is_as_documented() {
        assert_eq!(core::mem::size_of::<Point>(), 20);
        assert_eq!(core::mem::size_of::<Map<1024>>(), 46_152);
    }

    #[test]
    fn fires_that_meet_merge_into_the_outline_of_their_union() {
        // Squares (0..200)² and (100..300)², hand-traced union: the crossings at (200, 100)
        // and (100, 200) join them; the corners (200, 200) and (100, 100) are burned ground.
        let mut map: Map = Map::new(&config()).unwrap();
        map.load_front(0.0, &[&square(0.0, 0.0, 200.0), &square(100.0, 100.0, 200.0)]).unwrap();
        let r = map.advance(&Persistence { span_s: 100.0 }, 10.0).unwrap();
        assert_eq!((r.rings_merged, r.rings_inside_removed, r.merges_refused), (1, 0, 0));
        assert_eq!(map.ring_count(), 1);
        let want = [
            (0.0, 0.0),
            (200.0, 0.0),
            (200.0, 100.0),
            (300.0, 100.0),
            (300.0, 300.0),
            (100.0, 300.0),
            (100.0, 200.0),
            (0.0, 200.0),
        ];
        assert!(same_cycle(&pts(&map), &want), "{:?}", pts(&map));
        check_invariants(&map, 500.0);

        // A ring inside another is burned ground: removed; rings that only touch stay apart.
        map.load_front(0.0, &[&square(0.0, 0.0, 300.0), &square(100.0, 100.0, 50.0)]).unwrap();
        let r = map.advance(&Persistence { span_s: 100.0 }, 10.0).unwrap();
        assert_eq!((r.rings_merged, r.rings_inside_removed, r.merges_refused), (0, 1, 0));
        assert!(same_cycle(&pts(&map), &[(0.0, 0.0), (300.0, 0.0), (300.0, 300.0), (0.0, 300.0)]));
        map.load_front(0.0, &[&square(0.0, 0.0, 100.0), &square(100.0, 100.0, 100.0)]).unwrap();
        let r = map.advance(&Persistence { span_s: 100.0 }, 10.0).unwrap();
        assert_eq!((r.rings_merged, r.merges_refused, map.ring_count()), (0, 1, 2));
        // A ring touching one that merges is refused once per advance, not once per pass.
        let corner = square(-100.0, -100.0, 100.0);
        map.load_front(0.0, &[&corner, &square(0.0, 0.0, 200.0), &square(100.0, 100.0, 200.0)]).unwrap();
        let r = map.advance(&Persistence { span_s: 100.0 }, 10.0).unwrap();
        assert_eq!((r.rings_merged, r.merges_refused, map.ring_count()), (1, 1, 2));
        map.load_front(0.0, &[&square(0.0, 0.0, 100.0), &square(500.0, 0.0, 100.0)]).unwrap();
        let r = map.advance(&Persistence { span_s: 100.0 }, 10.0).unwrap();
        assert_eq!(
            (r.rings_merged, r.rings_inside_removed, r.merges_refused, map.ring_count()),
            (0, 0, 0, 2)
        );
    }

    /// Even-odd point-in-polygon in f64, independent of the map's.
    fn inside64(ring: &[(f64, f64)], (x, y): (f64, f64)) -> bool {
        let mut inside = false;
        for (k, &(ax, ay)) in ring.iter().enumerate() {
            let (bx, by) = ring[(k + 1) % ring.len()];
            if (ay > y) != (by > y) && x < ax + (y - ay) / (by - ay) * (bx - ax) {
                inside = !inside;
            }
        }
        inside
    }

    #[test]
    fn merged_rings_cover_what_the_two_fires_burned() {
        // Two random ellipses: after the advance, a lattice point is burned in the map iff it
        // lies in either ellipse (but for points within a few metres of an edge, where the
        // polygon and the lattice disagree by rounding), and the rings stay simple.
        let mut runner = runner(64, 5);
        runner
            .run(
                &(
                    (-300.0f64..300.0, -300.0f64..300.0),
                    (100.0f64..400.0, 60.0f64..300.0),
                    (100.0f64..400.0, 60.0f64..300.0),
                    12usize..80,
                ),
                |((dx, dy), (a1, b1), (a2, b2), n)| {
                    let e1 = ellipse((2000.0, 2000.0), a1, b1, n);
                    let e2 = ellipse((2000.0 + dx, 2000.0 + dy), a2, b2, n + 7);
                    let mut map: Map = Map::new(&config()).unwrap();
                    map.load_front(0.0, &[&e1, &e2]).unwrap();
                    let r = map.advance(&Persistence { span_s: 100.0 }, 10.0).unwrap();
                    prop_assert_eq!(r.merges_refused, 0);
                    check_invariants(&map, 500.0);
                    let to64 = |ring: &[Vec2]| -> Vec<(f64, f64)> {
                        ring.iter().map(|p| (f64::from(p.x), f64::from(p.y))).collect()
                    };
                    let (p1, p2) = (to64(&e1), to64(&e2));
                    let rings: Vec<Vec<(f64, f64)>> = map
                        .rings()
                        .map(|ring| {
                            ring.iter().map(|p| (f64::from(p.position.x), f64::from(p.position.y))).collect()
                        })
                        .collect();
                    let near_edge = |ring: &[(f64, f64)], q: (f64, f64)| {
                        (0..ring.len()).any(|k| {
                            let (a, b) = (ring[k], ring[(k + 1) % ring.len()]);
                            let d = distance_to_segment(
                                Vec2::new(q.0 as f32, q.1 as f32),
                                Vec2::new(a.0 as f32, a.1 as f32),
                                Vec2::new(b.0 as f32, b.1 as f32),
                            );
                            d < 1.0
                        })
                    };
                    for i in 0..40 {
                        for j in 0..40 {
                            let q = (1500.0 + 25.0 * f64::from(i), 1500.0 + 25.0 * f64::from(j));
                            if near_edge(&p1, q) || near_edge(&p2, q) {
                                continue;
                            }
                            let burned = inside64(&p1, q) || inside64(&p2, q);
                            let believed = rings.iter().filter(|ring| inside64(ring, q)).count();
                            // Exactly one ring: no burned point is claimed by two rings any more.
                            prop_assert_eq!(believed, usize::from(burned), "at {:?}", q);
                        }
                    }
                    Ok(())
                },
            )
            .unwrap();
    }

    #[test]
    fn resample_keeps_the_spacing() {
        let mut map: Map = Map::new(&config()).unwrap();
        let square =
            [Vec2::new(0.0, 0.0), Vec2::new(300.0, 0.0), Vec2::new(300.0, 300.0), Vec2::new(0.0, 300.0)];
        map.load_front(0.0, &[&square]).unwrap();
        let r = map.resample();
        assert_eq!(map.len(), 40);
        assert_eq!((r.inserted, r.merged, r.coarsened), (36, 0, false));
        for ring in map.rings() {
            for (a, b) in edges(ring) {
                assert!((a.position.distance(b.position) - 30.0).abs() < 1e-3);
            }
        }
        assert!(map.points().iter().filter(|p| !p.observed).count() == 36);
        // A dense ring merges down to about one point per spacing.
        let dense = ellipse((3000.0, 3000.0), 100.0, 100.0, 400);
        map.load_front(0.0, &[&dense]).unwrap();
        map.resample();
        let n = map.len();
        assert!((14..=28).contains(&n), "{n} points on a 628 m ring");
        for (a, b) in edges(map.points()) {
            let d = a.position.distance(b.position);
            assert!((22.5..=45.0).contains(&d), "edge of {d} m");
        }
        check_invariants(&map, 500.0);
    }

    #[test]
    fn capacity_overflow_degrades_visibly() {
        let mut map: Map<64> = Map::new(&config()).unwrap();
        let big = ellipse((3000.0, 3000.0), 1000.0, 1000.0, 200);
        let r = map.load_front(0.0, &[&big]).unwrap();
        assert!(r.reduced && map.len() <= 64);
        check_invariants(&map, 500.0);
        // 6283 m at 30 m would be 209 points: coarsened to fit 7/8 of 64.
        let r = map.resample();
        assert!(r.coarsened && r.spacing_m > 30.0 && map.len() <= 56, "{r:?}, {} points", map.len());
        check_invariants(&map, 500.0);
        // An observation with more points than room: the map is thinned first.
        let v = view(4000.0, 3000.0, 0.0, 172.5, 363.4);
        let seen: Vec<Vec2> = (0..40).map(|k| Vec2::new(4010.0, 2850.0 + 7.5 * k as f32)).collect();
        let r = map
            .fold_observation(5.0, &v, &[Line { points: &seen, closed: false }], Ground::Unburned)
            .unwrap();
        assert!(r.reduced && r.degraded(), "{r:?}");
        assert!(map.len() <= 64);
        check_invariants(&map, 500.0);
    }

    #[test]
    fn closed_lines_replace_or_start_rings() {
        let mut map: Map = Map::new(&config()).unwrap();
        let a = ellipse((3000.0, 3000.0), 50.0, 40.0, 16);
        map.load_front(0.0, &[&a]).unwrap();
        let v = view(3000.0, 3000.0, 0.0, 172.5, 363.4);
        let seen = ellipse((3010.0, 3000.0), 60.0, 45.0, 20);
        let r =
            map.fold_observation(5.0, &v, &[Line { points: &seen, closed: true }], Ground::Unburned).unwrap();
        assert_eq!((r.rings_replaced, map.ring_count(), map.len()), (1, 1, 20));
        // A fire far from every ring starts one.
        let v2 = view(1000.0, 1000.0, 0.0, 172.5, 363.4);
        let spot = ellipse((1000.0, 1000.0), 30.0, 30.0, 8);
        let r = map
            .fold_observation(6.0, &v2, &[Line { points: &spot, closed: true }], Ground::Unburned)
            .unwrap();
        assert_eq!((r.rings_added, map.ring_count()), (1, 2));
        // A ring wholly inside a footprint that sees nothing is gone.
        let r = map.fold_observation(7.0, &v2, &[], Ground::Unburned).unwrap();
        assert_eq!((r.rings_removed, map.ring_count()), (1, 1));
        check_invariants(&map, 500.0);
    }

    /// The true front of the property test: a wobbly ellipse growing with time.
    fn true_front(t: f64, n: usize) -> Vec<Vec2> {
        (0..n)
            .map(|k| {
                let th = std::f64::consts::TAU * k as f64 / n as f64;
                let r = (1.0 + 0.12 * (3.0 * th + 0.3).sin()) * (1.0 + 0.0004 * t);
                Vec2::new(
                    (3000.0 + 700.0 * r * th.cos() + 0.2 * t) as f32,
                    (3000.0 + 450.0 * r * th.sin()) as f32,
                )
            })
            .collect()
    }

    /// What a footprint sees of a ring: its runs inside the footprint, in ring order.
    fn observe(front: &[Vec2], v: &View, noise: &mut SplitMix64, noise_m: f32) -> (Vec<Vec<Vec2>>, bool) {
        let n = front.len();
        let inside: Vec<bool> = front.iter().map(|p| v.contains(*p)).collect();
        if inside.iter().all(|&b| b) {
            return (vec![front.to_vec()], true);
        }
        let Some(start) = (0..n).find(|&k| !inside[k]) else { return (vec![], false) };
        let mut lines = Vec::new();
        let mut cur: Vec<Vec2> = Vec::new();
        for d in 1..=n {
            let k = (start + d) % n;
            if inside[k] {
                let jitter =
                    Vec2::new(noise_m * (2.0 * unit(noise) - 1.0), noise_m * (2.0 * unit(noise) - 1.0));
                cur.push(front[k] + jitter);
            } else if !cur.is_empty() {
                lines.push(std::mem::take(&mut cur));
            }
        }
        (lines, false)
    }

    #[derive(Clone, Debug)]
    enum Op {
        Fold { angle: f32, offset_m: f32, heading: f32, noise_m: f32 },
        Advance { dt_s: f32, rate: f32, swirl: f32 },
        Resample,
    }

    fn op() -> impl Strategy<Value = Op> {
        prop_oneof![
            4 => (0.0f32..std::f32::consts::TAU, -250.0f32..250.0, -3.2f32..3.2, 0.0f32..4.0)
                .prop_map(|(angle, offset_m, heading, noise_m)| Op::Fold { angle, offset_m, heading, noise_m }),
            2 => (1.0f32..40.0, -1.0f32..3.0, -0.5f32..0.5).prop_map(|(dt_s, rate, swirl)| Op::Advance { dt_s, rate, swirl }),
            1 => Just(Op::Resample),
        ]
    }

    /// A forecast that spreads radially at `rate` m/s and swirls around the centre.
    struct Field {
        rate: f32,
        swirl: f32,
    }

    impl Forecast for Field {
        fn span_s(&self) -> f32 {
            100.0
        }
        fn forecast(&self, _frame: &Frame, p: Vec2) -> Vec2 {
            let d = p - Vec2::new(3000.0, 3000.0);
            let n = d.norm().max(1.0);
            p + d * (100.0 * self.rate / n) + Vec2::new(-d.y, d.x) * (self.swirl / n * 100.0)
        }
    }

    /// Runs `ops` from the true front at 300 s, checking every invariant after every step;
    /// returns (lines spliced, points moved, splices refused, folds that reduced the map).
    fn run_sequence<const N: usize>(ops: &[Op], rng: &mut SplitMix64) -> [u32; 4] {
        let mut counts = [0u32; 4];
        let cfg = config();
        let mut map: Map<N> = Map::new(&cfg).unwrap();
        let mut t = 300.0f32;
        let truth = true_front(f64::from(t), 256);
        map.load_front(t, &[&truth]).unwrap();
        check_invariants(&map, cfg.zone_distance_m);
        let fp = FootprintSpec::DISSERTATION.footprint().unwrap();
        for op in ops {
            match *op {
                Op::Fold { angle, offset_m, heading, noise_m } => {
                    t += 1.0;
                    let truth = true_front(f64::from(t), 256);
                    let k = ((angle / std::f32::consts::TAU) * 256.0) as usize % 256;
                    let centre = truth[k] + (truth[k] - Vec2::new(3000.0, 3000.0)) * (offset_m / 800.0);
                    let v = fp.at(&State { position: centre, speed_m_s: 18.0, heading_rad: heading });
                    let (lines, closed) = observe(&truth, &v, rng, noise_m);
                    let lines: Vec<Line<'_>> =
                        lines.iter().take(MAX_LINES).map(|l| Line { points: l, closed }).collect();
                    let before = map.points().to_vec();
                    let r = map.fold_observation(t, &v, &lines, Ground::Unburned).unwrap();
                    if r.abandoned {
                        assert_eq!(map.points(), &before[..]);
                    }
                    counts[0] += r.lines_spliced;
                    counts[2] += r.splices_rejected;
                    counts[3] += u32::from(r.reduced);
                }
                Op::Advance { dt_s, rate, swirl } => {
                    t += dt_s;
                    counts[1] += map.advance(&Field { rate, swirl }, t).unwrap().moved;
                }
                Op::Resample => {
                    map.resample();
                }
            }
            check_invariants(&map, cfg.zone_distance_m);
        }
        counts
    }

    fn runner(cases: u32, seed: u8) -> TestRunner {
        let config = RunnerConfig { cases, failure_persistence: None, ..RunnerConfig::default() };
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]))
    }

    #[test]
    fn rings_stay_ordered_and_simple_under_random_observations() {
        let mut runner = runner(48, 7);
        let total = std::cell::Cell::new([0u32; 4]);
        runner
            .run(&(proptest::collection::vec(op(), 1..40), any::<u64>()), |(ops, seed)| {
                let mut rng = SplitMix64::new(seed);
                let c = run_sequence::<1024>(&ops, &mut rng);
                total.set(core::array::from_fn(|k| total.get()[k] + c[k]));
                Ok(())
            })
            .unwrap();
        let [spliced, moved, refused, reduced] = total.get();
        println!(
            "1024 points: {spliced} lines spliced, {moved} points advanced, {refused} splices refused, {reduced} reductions"
        );
        // The sequences must exercise what they check.
        assert!(spliced > 200 && moved > 10_000, "{:?}", total.get());
    }

    #[test]
    fn a_small_map_degrades_but_stays_valid() {
        let mut runner = runner(24, 9);
        let total = std::cell::Cell::new([0u32; 4]);
        runner
            .run(&(proptest::collection::vec(op(), 1..30), any::<u64>()), |(ops, seed)| {
                let mut rng = SplitMix64::new(seed);
                let c = run_sequence::<96>(&ops, &mut rng);
                total.set(core::array::from_fn(|k| total.get()[k] + c[k]));
                Ok(())
            })
            .unwrap();
        let [spliced, _, refused, reduced] = total.get();
        println!("96 points: {spliced} lines spliced, {refused} splices refused, {reduced} reductions");
        assert!(spliced > 50 && reduced > 5, "{:?}", total.get());
    }

    #[test]
    fn the_spatial_hash_and_the_direct_pass_agree_with_brute_force() {
        let mut runner = runner(256, 3);
        let grid = std::cell::RefCell::new(Grid::<1024> {
            heads: [NIL; GRID_BUCKETS],
            next: [NIL; 1024],
            marks: [false; 1024],
        });
        runner
            .run(
                &proptest::collection::vec((0.0f32..std::f32::consts::TAU, 50.0f32..400.0), 3..60),
                |spokes| {
                    // A polygon from random spokes: often self-intersecting, sometimes not.
                    let ring: Vec<Point> = spokes
                        .iter()
                        .map(|&(a, r)| Point {
                            position: Vec2::new(1000.0 + r * a.cos(), 1000.0 + r * a.sin()),
                            observed_s: 0.0,
                            ring: 0,
                            zone: 0,
                            observed: true,
                            sigma_dm: 0,
                        })
                        .collect();
                    let n = ring.len();
                    let p: Vec<(f64, f64)> =
                        ring.iter().map(|q| (f64::from(q.position.x), f64::from(q.position.y))).collect();
                    let mut brute = false;
                    for i in 0..n {
                        for j in i + 2..n {
                            if !(i == 0 && j == n - 1) && touch64(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n])
                            {
                                brute = true;
                            }
                        }
                    }
                    prop_assert_eq!(grid.borrow_mut().first_crossing(&ring, None).is_some(), brute);
                    // Only edges marked new checked against all: finds a crossing iff one involves them.
                    let marks: Vec<bool> = (0..n).map(|k| k % 3 == 0).collect();
                    let mut brute_marked = false;
                    for i in 0..n {
                        for j in i + 2..n {
                            if !(i == 0 && j == n - 1)
                                && (marks[i] || marks[j])
                                && touch64(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n])
                            {
                                brute_marked = true;
                            }
                        }
                    }
                    prop_assert_eq!(
                        grid.borrow_mut().first_crossing(&ring, Some(&marks)).is_some(),
                        brute_marked
                    );
                    // At most 20 of 60 marked: the direct pass answers, and the same.
                    prop_assert_eq!(crossing_of_few(&ring, &marks).map(|c| c.is_some()), Some(brute_marked));
                    let all = vec![true; n];
                    let direct = crossing_of_few(&ring, &all).map(|c| c.is_some());
                    prop_assert_eq!(direct, (n <= FEW_MARKED).then_some(brute));
                    Ok(())
                },
            )
            .unwrap();
    }
}
