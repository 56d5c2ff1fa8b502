//! Folding one footprint's sightings into the belief (step 1 of a tick): each line is matched
//! to a ring's gap or a whole ring, and the rings are rebuilt through the footprint.

use super::filter::Filter;
use super::report::FoldReport;
use super::ring::{
    area2, centroid, check_new_edges, distance_to_path, mean, pseudo_angle, push_ring, ring_ranges,
};
use super::{Error, Line, MAX_LINES, MAX_RINGS, MIN_RING_POINTS, Map, Point, SAME_POINT_M, sigma_dm};
use crate::camera::View;
use crate::geometry::Vec2;
use crate::invariant;

/// With noisy sightings, a fold keeps a ring as it was when the result would enclose less
/// than this share of its area.
const KEPT_FOLD_AREA_SHARE: f32 = 0.75;

/// Why `scratch[start..]` is in range: `start` was its length before the ring was written,
/// and it is only truncated back to `start`.
const START_WAS_THE_LENGTH: &str = "start was the scratch length before this ring";

/// How far outside a footprint over burned ground the belief's line is routed, per ring, m.
const DETOUR_MARGIN_M: f32 = 0.5;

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
    pub(super) fn ring(&self) -> Option<usize> {
        match *self {
            Self::Gap { ring, .. } | Self::Whole { ring, .. } | Self::Replace { ring } => Some(ring),
            _ => None,
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct Assign {
    pub(super) line: usize,
    pub(super) target: Target,
}

/// Writes observed line points into the map under construction, within the room left.
pub(super) struct Sink<'a, const N: usize> {
    pub(super) out: &'a mut heapless::Vec<Point, N>,
    pub(super) marks: &'a mut [bool; N],
    pub(super) room: &'a mut usize,
    pub(super) ring: usize,
    pub(super) now_s: f32,
    /// Uncertainty of a sighted point, 0.1 m.
    pub(super) sigma_dm: u16,
    pub(super) ok: bool,
}

impl<const N: usize> Sink<'_, N> {
    /// Marks the outgoing edge of the last point written as new (or not).
    pub(super) fn mark(&mut self, new: bool) {
        if let Some(m) = self.out.len().checked_sub(1).and_then(|k| self.marks.get_mut(k)) {
            *m = new;
        }
    }

    /// A belief point re-estimated in place (it takes no new room).
    pub(super) fn estimate(&mut self, p: Point) {
        if self.out.push(Point { ring: self.ring as u16, ..p }).is_ok() {
            self.mark(true);
        } else {
            self.ok = false;
        }
    }

    pub(super) fn line_point(&mut self, p: Vec2, report: &mut FoldReport) {
        self.point(p, true, report);
    }

    /// A point of a ring routed around a footprint that saw no line: checked now, but not
    /// where the fire line is (that lies beyond it).
    pub(super) fn bound_point(&mut self, p: Vec2, report: &mut FoldReport) {
        self.point(p, false, report);
    }

    pub(super) fn point(&mut self, p: Vec2, observed: bool, report: &mut FoldReport) {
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

/// What a line that starts a ring of its own is written with.
struct NewRing<'v> {
    view: &'v View,
    now_s: f32,
    sigma_dm: u16,
    pool: usize,
}

/// Writes ring `ring`, seen whole in `line`, to `sink`: filtered in place when the map is a
/// filter and the sightings allow it, else replaced by the line's points.
fn replace_ring<const N: usize>(
    sink: &mut Sink<'_, N>,
    filter: Option<&Filter>,
    ring: &[Point],
    line: &Line<'_>,
    view: &View,
    pool: usize,
    report: &mut FoldReport,
) {
    let n = ring.len();
    let updated =
        filter.is_some_and(|f| f.update_run(sink, ring, n.saturating_sub(1), n, || kept(line, view), report));
    if !updated {
        report.points_removed += n as u32;
        for p in sighted(line, view, pool) {
            sink.line_point(p, report);
        }
    }
}

struct SpliceOutcome {
    pub(super) ok: bool,
    pub(super) lines: u32,
    pub(super) emitted: bool,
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

/// The points of `line` inside `view`.
pub(super) fn kept<'a>(line: &'a Line<'_>, view: &'a View) -> impl Iterator<Item = Vec2> + 'a {
    line.points.iter().copied().filter(move |p| view.contains(*p))
}

/// The points of `line` inside `view` (`pool` 0: as seen, [`kept`]); with `pool` above 0, the
/// mean of each run of `2·pool + 1` of them along the line (the last run may be shorter). A
/// noisy frame's points are too rough to stand for a line at the map's spacing: their means
/// are fewer and smoother, and resampling fills the edges between them.
pub(super) fn sighted<'a>(
    line: &'a Line<'_>,
    view: &'a View,
    pool: usize,
) -> impl Iterator<Item = Vec2> + 'a {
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

impl<const N: usize> Map<N> {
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
        let incoming = Self::check_fold_input(now_s, lines)?;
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
            let pushed = assigns.push(Assign { line: index, target });
            debug_assert!(pushed.is_ok(), "check_fold_input refuses more than MAX_LINES lines");
        }

        self.scratch.clear();
        let mut ring_out = 0usize;
        let mut ok = true;
        let ranges: heapless::Vec<(usize, usize), MAX_RINGS> =
            ring_ranges(&self.points).take(MAX_RINGS).collect();
        for (r, &(s, e)) in ranges.iter().enumerate() {
            let start = self.scratch.len();
            let Some(ring) = self.points.get(s..e) else { continue };
            let ring_covered = invariant::slice(covered.get(s..e), "covered has a flag for every point");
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
                    replace_ring(&mut sink, self.filter.as_ref(), ring, line, view, pool, &mut report);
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
                    let slice = invariant::slice(self.scratch.get(start..), START_WAS_THE_LENGTH);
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
            let slice = invariant::slice(self.scratch.get(start..), START_WAS_THE_LENGTH);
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
            let new = NewRing { view, now_s, sigma_dm: line_sigma_dm, pool };
            if self.start_ring(line, &new, ring_out, &mut room, &mut ok, &mut report) {
                ring_out += 1;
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

    /// Checks a fold's input; the count of its points.
    fn check_fold_input(now_s: f32, lines: &[Line<'_>]) -> Result<usize, Error> {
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
        Ok(incoming)
    }

    /// Writes `line`, far from every ring, into `scratch` as new ring `ring_out`; false, with
    /// nothing written and the splice counted as refused, when it would cross the map.
    fn start_ring(
        &mut self,
        line: &Line<'_>,
        new: &NewRing<'_>,
        ring_out: usize,
        room: &mut usize,
        ok: &mut bool,
        report: &mut FoldReport,
    ) -> bool {
        let start = self.scratch.len();
        let mut sink = Sink {
            out: &mut self.scratch,
            marks: &mut self.grid.marks,
            room,
            ring: ring_out,
            now_s: new.now_s,
            sigma_dm: new.sigma_dm,
            ok: true,
        };
        let before = *report;
        for p in sighted(line, new.view, new.pool) {
            sink.line_point(p, report);
        }
        *ok &= sink.ok;
        let slice = invariant::slice(self.scratch.get(start..), START_WAS_THE_LENGTH);
        if check_new_edges(&mut self.grid, slice, start).is_ok() {
            report.lines_spliced += 1;
            report.rings_added += 1;
            true
        } else {
            self.scratch.truncate(start);
            let dropped = report.points_dropped;
            *report = before;
            report.points_dropped = dropped;
            report.splices_rejected += 1;
            false
        }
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
            let ring = invariant::slice(self.points.get(s..e), "a ring range of these points");
            let ring_covered = invariant::slice(covered.get(s..e), "covered has a flag for every point");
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
}
