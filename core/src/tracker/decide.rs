//! Steps 5–6 of a tick: the mode (reflex, hold, relocate, nearest or track), the plan, and
//! the obstacle guard over whatever was chosen.

use super::{MAX_ZONES, Mode, Tracker};
use crate::camera::View;
use crate::config::MAX_HORIZON;
use crate::cost::{self, Objective, Obstacle, Scene, Target, Teammate, Terms};
use crate::geometry::Vec2;
use crate::plan::{self, Plan};
use crate::reflex;
use crate::uav::{Control, Model, State};

/// What a tick flies and broadcasts, and how it was chosen: [`Report`]'s planning fields.
pub(super) struct Decision {
    pub(super) control: Control,
    pub(super) plan: Plan,
    pub(super) mode: Mode,
    /// The planner's status, when the planner ran.
    pub(super) status: Option<plan::Status>,
    pub(super) coverage: cost::Coverage,
}

impl Decision {
    /// Holding: no control, the plan a single stage at the UAV's position.
    fn hold(state: &State) -> Self {
        let plan = Plan {
            controls: [Control::default(); MAX_HORIZON],
            positions: [state.position; MAX_HORIZON],
            len: 1,
        };
        Self {
            control: Control::default(),
            plan,
            mode: Mode::Hold,
            status: None,
            coverage: cost::Coverage::default(),
        }
    }

    /// `mode`'s one-stage plan: `control` for one tick from `state`.
    fn one_stage(mode: Mode, model: &Model, state: &State, control: Control) -> Self {
        let mut plan = Self::hold(state).plan;
        if let (Some(u), Some(p)) = (plan.controls.first_mut(), plan.positions.first_mut()) {
            *u = control;
            *p = model.propagate(state, control).position;
        }
        Self { control, plan, mode, status: None, coverage: cost::Coverage::default() }
    }
}

impl<const POINTS: usize, const TEAM: usize> Tracker<POINTS, TEAM> {
    /// Where to relocate, if this UAV should: the zone the team has not seen for longest,
    /// once that exceeds `cost.relocate_after_s`, is served by the team member nearest to it
    /// (ties to the lower id). Without this a UAV never leaves the line it tracks (the
    /// fire-line term outweighs the normalised exploration pull), and with fewer UAVs than
    /// zones a zone can go unseen for the whole mission.
    fn relocation(&self, state: &State, targets: &[Target], unseen_s: &[f32]) -> Option<Vec2> {
        let after_s = self.cfg.cost.relocate_after_s;
        if after_s <= 0.0 {
            return None;
        }
        let (zone, stalest) = unseen_s
            .iter()
            .enumerate()
            .filter(|(_, u)| u.is_finite())
            .fold((0usize, f32::NEG_INFINITY), |(bz, bu), (z, &u)| if u > bu { (z, u) } else { (bz, bu) });
        if stalest <= after_s {
            return None;
        }
        let zone = u16::try_from(zone).ok()?;
        let (own_d, goal) = nearest(targets, Some(zone), state.position);
        let closer_mate =
            self.mates.iter().enumerate().filter_map(|(k, m)| Some((k, m.last?))).any(|(k, m)| {
                let d = nearest(targets, Some(zone), m.state.position).0;
                d < own_d || (d == own_d && k < usize::from(self.id))
            });
        (!closer_mate).then_some(goal)
    }

    /// This UAV's footprint and each heard teammate's.
    fn team_views(&self, own: &View) -> heapless::Vec<View, TEAM> {
        let mut views = heapless::Vec::new();
        // Never full: a teammate's slot is never this UAV's own (`receive`).
        for view in core::iter::once(*own)
            .chain(self.mates.iter().filter_map(|m| Some(self.footprint.at(&m.last?.state))))
        {
            let pushed = views.push(view);
            debug_assert!(pushed.is_ok(), "more footprints than team members");
        }
        views
    }

    /// The control to fly and the plan to broadcast. The reflex decides here, once: an
    /// obstacle newly in view is reacted to before any planning, and whatever was chosen then
    /// passes the obstacle guard ([`reflex`]'s module docs).
    pub(super) fn decide(
        &mut self,
        state: &State,
        view: &View,
        n_targets: usize,
        new_obstacle: bool,
        seen_obstacles: &[Obstacle],
    ) -> Decision {
        let known = self.known_obstacles();
        let reaction = if new_obstacle {
            reflex::react(&self.cfg.reflex, self.model.limits(), view, seen_obstacles)
        } else {
            None
        };
        let chosen = match reaction {
            Some(c) => Decision::one_stage(Mode::Reflex, &self.model, state, c),
            None => self.choose(state, view, n_targets, &known),
        };
        self.guarded(state, &known, chosen)
    }

    /// `chosen` if it leaves a way past every known obstacle, else the guard's escape
    /// manoeuvre (the planner's status and coverage stay: the planner did run).
    fn guarded(&mut self, state: &State, known: &[Obstacle], chosen: Decision) -> Decision {
        let guard = reflex::Guard::new(&self.model, state, known);
        let prefer = if chosen.control.bank_rad >= 0.0 { reflex::Side::Left } else { reflex::Side::Right };
        if guard.is_clear()
            || guard.is_inside(state)
            || guard.has_way_out(&self.model.propagate(state, chosen.control), prefer)
        {
            self.escape = None;
            return chosen;
        }
        // Keep flying the escape chosen before while it keeps out: a fresh search could pick
        // one that only the last tick's reversal made possible.
        let escape = match self.escape {
            Some(m) if guard.closest_approach_m(&m, state, 0.0) > 0.0 => m,
            _ => guard.best(state).0,
        };
        self.escape = Some(escape.after_one_tick());
        let limits = self.model.limits();
        let len = (self.cfg.planner.horizon_steps as usize).clamp(1, MAX_HORIZON);
        let mut plan = Plan {
            controls: [Control::default(); MAX_HORIZON],
            positions: [state.position; MAX_HORIZON],
            len: len as u8,
        };
        let mut s = *state;
        for (k, (u, p)) in plan.controls.iter_mut().zip(plan.positions.iter_mut()).take(len).enumerate() {
            *u = escape.control(k as u32, limits);
            s = self.model.propagate(&s, *u);
            *p = s.position;
        }
        Decision { control: plan.first(), plan, mode: Mode::Reflex, ..chosen }
    }

    /// The mode's control and plan (hold, relocate, nearest or track), before the obstacle
    /// guard; `known` are the obstacles the cost avoids.
    fn choose(&mut self, state: &State, view: &View, n_targets: usize, known: &[Obstacle]) -> Decision {
        let targets =
            crate::invariant::slice(self.targets.get(..n_targets), "`targets` filled n_targets of them");
        if targets.is_empty() {
            let c = self.search_control(state);
            return Decision::one_stage(Mode::Hold, &self.model, state, c);
        }
        self.search = None;
        let sum = targets.iter().fold(Vec2::ZERO, |acc, t| acc + t.position);
        self.last_belief_centre = Some(sum * (1.0 / targets.len() as f32));

        // Zone weights (eq 39), Algorithm 2's test over the whole team's footprints, and per
        // zone the time since any of its points was seen (relocation), in one pass.
        let views = self.team_views(view);
        let mut unobserved = [0u32; MAX_ZONES];
        let mut unseen_s = [f32::INFINITY; MAX_ZONES];
        let mut zones = 0usize;
        let mut team_sees_fire = false;
        for t in targets {
            let seen = views.iter().any(|v| v.contains(t.position));
            team_sees_fire |= seen;
            let z = usize::from(t.zone);
            if z < MAX_ZONES {
                zones = zones.max(z + 1);
                if !seen && let Some(c) = unobserved.get_mut(z) {
                    *c += 1;
                }
                if let Some(u) = unseen_s.get_mut(z) {
                    *u = u.min(t.unobserved_s);
                }
            }
        }
        let mut weights = [self.cfg.cost.zone_weight_mid; MAX_ZONES];
        cost::zone_weights(
            &self.cfg.cost,
            crate::invariant::slice(unobserved.get(..zones), ZONES_WITHIN),
            &mut weights,
        );
        // Relocation first: on its way the UAV sees no fire, and Algorithm 2 alone would send
        // it back to the nearest one, the fire it left.
        let relocate =
            self.relocation(state, targets, crate::invariant::slice(unseen_s.get(..zones), ZONES_WITHIN));
        let (objective, mode) = if let Some(goal) = relocate {
            (Objective::Nearest(goal), Mode::Relocate)
        } else if !team_sees_fire {
            (Objective::Nearest(nearest(targets, None, state.position).1), Mode::Nearest)
        } else {
            (Objective::Track, Mode::Track)
        };

        let teammates = self.teammate_plans();
        let scene = Scene {
            view,
            position: state.position,
            reach_m: self.model.limits().speed_max_m_s
                * self.model.dt_s()
                * self.cfg.planner.horizon_steps as f32,
            targets,
            zone_weight: crate::invariant::slice(weights.get(..zones), ZONES_WITHIN),
            teammates: &teammates,
            obstacles: known,
            objective,
        };
        let mut coverage = cost::Coverage::default();
        let planned = Terms::prepare(&self.cfg.cost, &scene).ok().and_then(|terms| {
            coverage = terms.coverage();
            self.planner.plan(&self.model, state, &terms).ok()
        });
        match planned {
            Some((plan, status)) => {
                Decision { control: plan.first(), plan, mode, status: Some(status), coverage }
            }
            None => Decision { coverage, ..Decision::hold(state) },
        }
    }

    /// Each heard teammate's broadcast plan, shifted one stage (it is up to a tick old).
    fn teammate_plans(&self) -> heapless::Vec<Teammate, TEAM> {
        let mut teammates: heapless::Vec<Teammate, TEAM> = heapless::Vec::new();
        for m in self.mates.iter().filter_map(|m| m.last) {
            let mut plan = [m.state.position; MAX_HORIZON];
            let own = m.plan();
            for (j, slot) in plan.iter_mut().enumerate() {
                if let Some(p) = own.get((j + 1).min(own.len().saturating_sub(1))) {
                    *slot = *p;
                }
            }
            let pushed = teammates.push(Teammate { plan, len: own.len().clamp(1, MAX_HORIZON) as u8 });
            debug_assert!(pushed.is_ok(), "more teammates than team members");
        }
        teammates
    }
}

/// Why a zone count slices the per-zone tables.
const ZONES_WITHIN: &str = "zones counts only zones below MAX_ZONES";

/// The target nearest to `q` (of `zone` only, if given) and its distance; `q` itself at
/// infinite distance when there is none.
fn nearest(targets: &[Target], zone: Option<u16>, q: Vec2) -> (f32, Vec2) {
    targets.iter().filter(|t| zone.is_none_or(|z| t.zone == z)).map(|t| t.position).fold(
        (f32::INFINITY, q),
        |(best, bp), p| {
            let d = p.distance(q);
            if d < best { (d, p) } else { (best, bp) }
        },
    )
}
