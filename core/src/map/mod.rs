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

mod advance;
mod filter;
mod fold;
mod forecast;
mod grid;
mod merge;
mod report;
mod resample;
mod ring;
mod sink;
#[cfg(test)]
mod tests;

use core::mem::MaybeUninit;

use crate::config;
use crate::config::MapConfig;
use crate::geometry::Vec2;
use crate::invariant;
use filter::Filter;
pub use fold::Ground;
pub use forecast::{Forecast, Frame, FrameSum, Persistence};
use grid::{GRID_BUCKETS, Grid, NIL};
pub use report::{AdvanceReport, FoldReport, LoadReport, ResampleReport};
use ring::{check_ring, edges, ring_ranges};

/// Most rings a map holds.
pub const MAX_RINGS: usize = 64;

/// Most fire lines one observation may carry.
pub const MAX_LINES: usize = 32;

/// Fewest points of a ring.
pub const MIN_RING_POINTS: usize = 3;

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
        crate::in_place::by_value(|slot| Self::new_in(slot, config))
    }

    /// [`Map::new`] built in place in `slot`: no map-sized value passes through the stack.
    ///
    /// # Errors
    /// As [`Map::new`]; `slot` is then untouched.
    #[allow(unsafe_code)]
    pub fn new_in<'s>(
        slot: &'s mut MaybeUninit<Self>,
        config: &MapConfig,
    ) -> Result<&'s mut Self, config::Error> {
        const { assert!(N >= 2 * MIN_RING_POINTS && N < NIL as usize, "map capacity must lie in [6, 65534]") };
        config.validate()?;
        let p = slot.as_mut_ptr();
        // SAFETY: `p` is valid for writes and aligned (it comes from a `&mut MaybeUninit`).
        // Each field is written once through a raw place, which makes no reference to the
        // uninitialised struct; the exhaustive pattern below names every field, so a new
        // one cannot be left out unnoticed.
        unsafe {
            (&raw mut (*p).zone_distance_m).write(config.zone_distance_m);
            (&raw mut (*p).spacing_m).write(config.point_spacing_m);
            (&raw mut (*p).match_distance_m).write(config.match_distance_m);
            (&raw mut (*p).filter).write(Filter::new(config));
            (&raw mut (*p).points).write(heapless::Vec::new());
            (&raw mut (*p).scratch).write(heapless::Vec::new());
            (&raw mut (*p).grid).write(Grid {
                heads: [NIL; GRID_BUCKETS],
                next: [NIL; N],
                marks: [false; N],
            });
            (&raw mut (*p).advanced_s).write(f32::NEG_INFINITY);
            (&raw mut (*p).rings).write(0);
            (&raw mut (*p).zones).write(0);
        }
        let _every_field_written = |m: &Self| {
            let Self {
                zone_distance_m: _,
                spacing_m: _,
                match_distance_m: _,
                filter: _,
                points: _,
                scratch: _,
                grid: _,
                advanced_s: _,
                rings: _,
                zones: _,
            } = m;
        };
        // SAFETY: every field was written above.
        Ok(unsafe { slot.assume_init_mut() })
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
        // A ring is a run of equal ring ids (as `ring_ranges` finds them).
        self.points.chunk_by(|a, b| a.ring == b.ring)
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
            let slice = invariant::slice(self.scratch.get(start..), "start was the length before this ring");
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
