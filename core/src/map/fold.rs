//! Folding one footprint's sightings into the belief (step 1 of a tick): each line is matched
//! to a ring's gap or a whole ring, and the rings are rebuilt through the footprint.

use super::filter::Filter;
use super::grid::Grid;
use super::report::FoldReport;
use super::ring::{
    area2, centroid, check_new_edges, distance_to_path, mean, pseudo_angle, push_ring, ring_ranges,
};
use super::sink::{Sink, push_point};
use super::{Error, Line, MAX_LINES, MAX_RINGS, MIN_RING_POINTS, Map, Point};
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

/// What every ring's rebuild in one fold reads: the footprint, what it saw, and where each
/// line goes.
struct FoldInput<'a, 'l> {
    now_s: f32,
    view: &'a View,
    lines: &'a [Line<'l>],
    assigns: &'a [Assign],
    ground: Ground,
    /// The map's filter over noisy sightings, if it is one.
    filter: Option<&'a Filter>,
    /// Uncertainty of a sighted point that no belief point averages, 0.1 m.
    sigma_dm: u16,
    /// Neighbours on either side a spliced sighting is smoothed over (0: exact sightings).
    pool: usize,
}

/// What rebuilding one ring through the footprint gave.
struct Spliced {
    /// Lines spliced into it.
    lines: u32,
    /// Its new edges were already checked to keep it simple.
    simple: bool,
    /// Anything was written: a ring wholly inside the footprint and not seen writes nothing.
    emitted: bool,
}

/// A fold's rebuild of the map into the scratch buffer, ring by ring: where it writes, and
/// what it has counted so far. Committed by the caller only when `ok`.
struct Rebuild<'m, const N: usize> {
    out: &'m mut heapless::Vec<Point, N>,
    grid: &'m mut Grid<N>,
    /// Points the map may still gain.
    room: usize,
    /// Rings written so far: the next ring's index.
    ring_out: usize,
    /// False once a buffer overflowed although room had been made.
    ok: bool,
    report: FoldReport,
}

impl<const N: usize> Rebuild<'_, N> {
    /// A sink writing the next ring, and the report beside it.
    fn sink(&mut self, fold: &FoldInput<'_, '_>) -> (Sink<'_, N>, &mut FoldReport) {
        let sink = Sink {
            out: &mut *self.out,
            marks: &mut self.grid.marks,
            room: &mut self.room,
            ring: self.ring_out,
            now_s: fold.now_s,
            sigma_dm: fold.sigma_dm,
            ok: true,
        };
        (sink, &mut self.report)
    }

    /// Copies `ring` as it was, as the next ring.
    fn keep(&mut self, ring: &[Point]) {
        self.ok &= push_ring(self.out, ring, self.ring_out);
        self.ring_out += 1;
    }

    /// Rebuilds ring `r` (`ring`; `covered` says which of its points the footprint holds)
    /// through the footprint. A ring the fold does not touch is copied as it was, and so is
    /// one whose rebuild would not be simple and counter-clockwise or, with noisy sightings,
    /// would lose a large share of its area.
    fn fold_ring(&mut self, fold: &FoldInput<'_, '_>, r: usize, ring: &[Point], covered: &[bool]) {
        let start = self.out.len();
        let replace = fold.assigns.iter().find(|a| a.target == Target::Replace { ring: r });
        let touched = replace.is_some()
            || covered.iter().any(|&c| c)
            || fold.assigns.iter().any(|a| a.target.ring() == Some(r));
        if !touched {
            self.keep(ring);
            return;
        }
        let spliced = match replace {
            Some(a) => Spliced { lines: self.replace_whole(fold, r, ring, a), simple: false, emitted: true },
            None => self.splice(fold, r, ring, covered),
        };
        if !spliced.emitted {
            self.report.rings_removed += 1;
            return;
        }
        let slice = invariant::slice(self.out.get(start..), START_WAS_THE_LENGTH);
        // Burned ground stays burned: one noisy frame that would take a large share of a
        // ring's area (a stretch cut across, a side pulled onto the other) is refused.
        let shrunk = fold.filter.is_some() && area2(slice) < KEPT_FOLD_AREA_SHARE * area2(ring);
        if !shrunk && (spliced.simple || check_new_edges(self.grid, slice, start).is_ok()) {
            self.report.lines_spliced += spliced.lines;
            if replace.is_some() {
                self.report.rings_replaced += 1;
            }
            self.ring_out += 1;
        } else {
            self.out.truncate(start);
            self.report.splices_rejected += 1;
            self.keep(ring);
        }
    }

    /// Writes ring `r` in place of which the closed line of `replace` was seen; the lines
    /// spliced (none when that line is missing). Open lines that matched this ring conflict
    /// with the whole-ring view and are counted unmatched.
    fn replace_whole(&mut self, fold: &FoldInput<'_, '_>, r: usize, ring: &[Point], replace: &Assign) -> u32 {
        let mut spliced = 0;
        if let Some(line) = fold.lines.get(replace.line) {
            let (mut sink, report) = self.sink(fold);
            replace_ring(&mut sink, fold, ring, line, report);
            let ok = sink.ok;
            self.ok &= ok;
            spliced = 1;
        }
        self.report.lines_unmatched +=
            fold.assigns.iter().filter(|b| b.target.ring() == Some(r) && b.line != replace.line).count()
                as u32;
        spliced
    }

    /// Splices the open lines into ring `r`'s stretches through the footprint
    /// ([`splice_ring`]). A frame with no line over burned ground routes each stretch round
    /// the footprint instead, checked here; if that ring is not simple, the stretch goes
    /// straight across.
    fn splice(&mut self, fold: &FoldInput<'_, '_>, r: usize, ring: &[Point], covered: &[bool]) -> Spliced {
        let start = self.out.len();
        let burned = fold.lines.is_empty() && fold.ground == Ground::Burned;
        let (room_before, report_before) = (self.room, self.report);
        let mut outcome = SpliceOutcome { ok: true, lines: 0, emitted: true };
        let mut simple = false;
        // A routed ring already checked simple is not checked again by the caller.
        for route in [burned, false].into_iter().take(1 + usize::from(burned)) {
            self.out.truncate(start);
            (self.room, self.report) = (room_before, report_before);
            let (mut sink, report) = self.sink(fold);
            outcome = splice_ring(&mut sink, fold, ring, covered, r, route, report);
            if !route || !outcome.ok {
                break;
            }
            let slice = invariant::slice(self.out.get(start..), START_WAS_THE_LENGTH);
            if check_new_edges(self.grid, slice, start).is_ok() {
                simple = true;
                break;
            }
        }
        self.ok &= outcome.ok;
        Spliced { lines: outcome.lines, simple, emitted: outcome.emitted }
    }

    /// Lines far from every ring start rings of their own, while the map has room for rings.
    fn start_rings(&mut self, fold: &FoldInput<'_, '_>) {
        for a in fold.assigns.iter().filter(|a| a.target == Target::NewRing) {
            let Some(line) = fold.lines.get(a.line) else { continue };
            if self.ring_out >= MAX_RINGS {
                self.report.lines_unmatched += 1;
                continue;
            }
            if self.start_ring(fold, line) {
                self.ring_out += 1;
            }
        }
    }

    /// Writes `line`, far from every ring, as the next ring; false, with nothing written and
    /// the splice counted as refused, when it would cross the map.
    fn start_ring(&mut self, fold: &FoldInput<'_, '_>, line: &Line<'_>) -> bool {
        let start = self.out.len();
        let before = self.report;
        let (mut sink, report) = self.sink(fold);
        for p in sighted(line, fold.view, fold.pool) {
            sink.line_point(p, report);
        }
        let ok = sink.ok;
        self.ok &= ok;
        let slice = invariant::slice(self.out.get(start..), START_WAS_THE_LENGTH);
        if check_new_edges(self.grid, slice, start).is_ok() {
            self.report.lines_spliced += 1;
            self.report.rings_added += 1;
            true
        } else {
            self.out.truncate(start);
            let dropped = self.report.points_dropped;
            self.report = before;
            self.report.points_dropped = dropped;
            self.report.splices_rejected += 1;
            false
        }
    }
}

/// Writes ring `ring`, seen whole in `line`, to `sink`: filtered in place when the map is a
/// filter and the sightings allow it, else replaced by the line's points.
fn replace_ring<const N: usize>(
    sink: &mut Sink<'_, N>,
    fold: &FoldInput<'_, '_>,
    ring: &[Point],
    line: &Line<'_>,
    report: &mut FoldReport,
) {
    let n = ring.len();
    let seen = || kept(line, fold.view);
    let updated = fold.filter.is_some_and(|f| f.update_run(sink, ring, n.saturating_sub(1), n, seen, report));
    if !updated {
        report.points_removed += n as u32;
        for p in sighted(line, fold.view, fold.pool) {
            sink.line_point(p, report);
        }
    }
}

/// What [`splice_ring`] wrote.
struct SpliceOutcome {
    /// No buffer overflowed.
    ok: bool,
    /// Lines spliced into the ring.
    lines: u32,
    /// Anything was written: a ring wholly inside the footprint and not seen writes nothing.
    emitted: bool,
}

/// Rebuilds ring `r` through the footprint into `sink`: its outside points in order, and in
/// each gap between two outside points the lines assigned to that gap, in order of how close
/// their start is to the gap's first point ([`fill_gap`]). With `burned`, a stretch that
/// gained no point goes round the footprint ([`route_around`]). A ring with no point
/// outside is [`splice_whole`]'s.
fn splice_ring<const N: usize>(
    sink: &mut Sink<'_, N>,
    fold: &FoldInput<'_, '_>,
    ring: &[Point],
    covered: &[bool],
    r: usize,
    burned: bool,
    report: &mut FoldReport,
) -> SpliceOutcome {
    let n = ring.len();
    let inside = |k: usize| covered.get(k).copied().unwrap_or(false);
    let Some(first) = (0..n).find(|&k| !inside(k)) else {
        return splice_whole(sink, fold, ring, r, report);
    };
    let mut spliced = 0u32;
    let mut i = first;
    if let Some(p) = ring.get(i) {
        push_point(sink, *p);
    }
    // Where the gap's first outside point went: its outgoing edge is new when the gap changed.
    let mut at = sink.out.len().saturating_sub(1);
    for _ in 0..n {
        let before = sink.out.len();
        let j = (1..=n).map(|d| (i + d) % n).find(|&k| !inside(k)).unwrap_or(first);
        // Belief points between i and j lie inside the footprint: the observation replaces them.
        let run = (j + n - i - 1) % n;
        let run = if j == i { n - 1 } else { run };
        spliced += fill_gap(sink, fold, ring, Gap { ring: r, after: i, run }, report);
        if run > 0
            && sink.out.len() == before
            && burned
            && let (Some(a), Some(p), Some(q), Some(b)) =
                (ring.get(i), ring.get((i + 1) % n), ring.get((j + n - 1) % n), ring.get(j))
        {
            route_around(sink, fold.view, [a.position, p.position, q.position, b.position], report);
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
            push_point(sink, *p);
        }
        at = sink.out.len().saturating_sub(1);
        i = j;
    }
    SpliceOutcome { ok: sink.ok, lines: spliced, emitted: true }
}

/// A stretch of ring `ring` through the footprint: the `run` points after its outside point
/// `after`.
#[derive(Clone, Copy)]
struct Gap {
    ring: usize,
    after: usize,
    run: usize,
}

/// Writes what replaces `gap`'s stretch to `sink`: with noisy sightings the stretch updated
/// or kept in place where it can be, else the lines assigned to the gap, by their key. The
/// lines spliced.
fn fill_gap<const N: usize>(
    sink: &mut Sink<'_, N>,
    fold: &FoldInput<'_, '_>,
    ring: &[Point],
    gap: Gap,
    report: &mut FoldReport,
) -> u32 {
    let Gap { ring: r, after: i, run } = gap;
    let n = ring.len();
    let predicted_run = (1..=run).any(|d| ring.get((i + d) % n).is_some_and(|p| !p.observed));
    let in_gap = |t: &Target| matches!(t, Target::Gap { ring, after, .. } if *ring == r && *after == i);
    let gap_lines =
        || fold.assigns.iter().filter(|a| in_gap(&a.target)).filter_map(|a| fold.lines.get(a.line));
    let seen = || gap_lines().flat_map(|line| kept(line, fold.view));
    let seen_here = gap_lines().next().is_some();
    // A noisy frame that saw fire, but none in this stretch, is no proof the stretch has
    // gone: it stays.
    // With noisy sightings, a line through a footprint that holds none of this ring's
    // points (it crosses an edge's middle) has no belief to update: it is not used.
    let unused = fold.filter.is_some() && run == 0 && seen_here;
    let filtered = fold.filter.is_some_and(|f| {
        unused
            || (run > 0
                && if seen_here {
                    f.update_run(sink, ring, i, run, seen, report)
                } else {
                    !fold.lines.is_empty() && {
                        Filter::keep_run(sink, ring, i, run);
                        true
                    }
                })
    });
    if unused {
        report.lines_unmatched += gap_lines().count() as u32;
        return 0;
    }
    if filtered {
        return gap_lines().count() as u32;
    }
    report.points_removed += run as u32;
    let mut spliced = 0;
    for_each_sorted(fold.assigns, in_gap, |line| {
        let Some(line) = fold.lines.get(line) else { return };
        for p in sighted(line, fold.view, fold.pool) {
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
    spliced
}

/// Writes ring `r`, wholly inside the footprint, to `sink`: with noisy sightings kept or
/// updated in place where it can be, else replaced by the lines that matched it, by angle
/// round its centre (`emitted` false when none did: the ring has gone).
fn splice_whole<const N: usize>(
    sink: &mut Sink<'_, N>,
    fold: &FoldInput<'_, '_>,
    ring: &[Point],
    r: usize,
    report: &mut FoldReport,
) -> SpliceOutcome {
    let n = ring.len();
    let in_whole = |t: &Target| matches!(t, Target::Whole { ring, .. } if *ring == r);
    let whole_lines =
        || fold.assigns.iter().filter(|a| in_whole(&a.target)).filter_map(|a| fold.lines.get(a.line));
    if let Some(filter) = fold.filter {
        let seen = || whole_lines().flat_map(|line| kept(line, fold.view));
        let seen_here = whole_lines().next().is_some();
        // A noisy frame that saw fire but nothing matched to this ring is no proof it
        // has gone: it stays.
        // (A fold's lines are never empty: any line means the frame reported a point.)
        let stays = !seen_here && !fold.lines.is_empty();
        if stays {
            Filter::keep_run(sink, ring, n.saturating_sub(1), n);
        }
        if stays || (seen_here && filter.update_run(sink, ring, n.saturating_sub(1), n, seen, report)) {
            return SpliceOutcome { ok: sink.ok, lines: whole_lines().count() as u32, emitted: true };
        }
    }
    report.points_removed += n as u32;
    let start = sink.out.len();
    let mut spliced = 0u32;
    for_each_sorted(fold.assigns, in_whole, |line| {
        if let Some(line) = fold.lines.get(line) {
            for p in sighted(line, fold.view, fold.pool) {
                sink.line_point(p, report);
            }
            spliced += 1;
        }
    });
    let emitted = sink.out.len() > start;
    SpliceOutcome { ok: sink.ok, lines: spliced, emitted }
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
        let room = N.saturating_sub(self.points.len());
        // Which belief points the footprint covers, once for every use below.
        let mut covered = [false; N];
        for (c, p) in covered.iter_mut().zip(self.points.iter()) {
            *c = view.contains(p.position);
        }
        let assigns = self.assign_lines(view, lines, &covered);
        let fold = FoldInput {
            now_s,
            view,
            lines,
            assigns: &assigns,
            ground,
            filter: self.filter.as_ref(),
            sigma_dm: self.sigma_dm(),
            pool: self.pool(),
        };

        self.scratch.clear();
        let mut rebuild =
            Rebuild { out: &mut self.scratch, grid: &mut self.grid, room, ring_out: 0, ok: true, report };
        let ranges: heapless::Vec<(usize, usize), MAX_RINGS> =
            ring_ranges(&self.points).take(MAX_RINGS).collect();
        for (r, &(s, e)) in ranges.iter().enumerate() {
            let Some(ring) = self.points.get(s..e) else { continue };
            let ring_covered = invariant::slice(covered.get(s..e), "covered has a flag for every point");
            rebuild.fold_ring(&fold, r, ring, ring_covered);
        }
        // Lines far from every ring start rings of their own.
        rebuild.start_rings(&fold);
        let Rebuild { ring_out, ok, mut report, .. } = rebuild;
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

    /// Where each of `lines` goes ([`Map::match_line`]), in line order.
    fn assign_lines(
        &self,
        view: &View,
        lines: &[Line<'_>],
        covered: &[bool],
    ) -> heapless::Vec<Assign, MAX_LINES> {
        let mut assigns = heapless::Vec::new();
        for (index, line) in lines.iter().enumerate() {
            let target = self.match_line(view, line, covered);
            let pushed = assigns.push(Assign { line: index, target });
            debug_assert!(pushed.is_ok(), "check_fold_input refuses more than MAX_LINES lines");
        }
        assigns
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
