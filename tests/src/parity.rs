//! A fixed input sequence that the host and the Cortex-M firmware both run through
//! `firetrack-core`, written in one text form so their outputs compare line by line.
//!
//! Every float is printed as its IEEE-754 bits in hex: the comparison is bit for bit, and the
//! firmware needs no float formatting (≈ 8 KB of flash). The sequence exercises the kernels in
//! `math`, clamped and unclamped UAV steps, rejected inputs, and footprint queries at many
//! headings, for both footprint kinds.

use core::fmt::Write;
use firetrack_core::camera::{Camera, Footprint, FootprintSpec};
use firetrack_core::config::{CostConfig, MAX_HORIZON, PlannerConfig};
use firetrack_core::cost::{MAX_OBSTACLE_VERTICES, Objective, Obstacle, Scene, Target, Teammate, Terms};
use firetrack_core::plan::{Planner, Status};
use firetrack_core::uav::{Control, Limits, Model, State};
use firetrack_core::{Vec2, config, math};

/// UAV steps in the sequence.
pub const STEPS: u32 = 240;

/// Footprint probe points per step.
pub const PROBES: u32 = 16;

/// A tiny deterministic generator (xorshift32): the same numbers on every target.
struct Xorshift(u32);

impl Xorshift {
    fn next_u32(&mut self) -> u32 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        self.0 = x;
        x
    }

    /// Uniform in [lo, hi), from the top 24 bits (exact in `f32`).
    fn uniform(&mut self, lo: f32, hi: f32) -> f32 {
        let unit = (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0);
        lo + (hi - lo) * unit
    }
}

/// The model, start state and control whose single step the firmware times.
///
/// # Errors
/// Never for these constants; the type says so only because [`Model::new`] validates.
pub fn timed_step() -> Result<(Model, State, Control), config::Error> {
    let model = Model::new(Limits::CHAPTER_3, 1.0)?;
    let state = State { position: Vec2::new(4000.0, 5000.0), speed_m_s: 18.0, heading_rad: 0.314_159_27 };
    Ok((model, state, Control { accel_m_s2: 3.0, bank_rad: 0.2 }))
}

fn bits(x: f32) -> u32 {
    x.to_bits()
}

/// Runs the whole sequence, writing one line per result.
///
/// # Errors
/// Whatever `out` returns.
pub fn run<W: Write>(out: &mut W) -> core::fmt::Result {
    let mut rng = Xorshift(0x2545_f491);

    for i in 0..64 {
        let x = rng.uniform(-40.0, 40.0) + i as f32 * 0.01;
        let (s, c) = math::sin_cos(x);
        let r = rng.uniform(0.0, 1.0e6);
        writeln!(
            out,
            "math {:08x} {:08x} {:08x} {:08x} {:08x}",
            bits(x),
            bits(s),
            bits(c),
            bits(math::tan(x * 0.035)),
            bits(math::sqrt(r))
        )?;
    }

    let footprints =
        [FootprintSpec::DISSERTATION.footprint(), Footprint::from_camera(&Camera::DJI_PHANTOM_4, 200.0)];
    for (k, fp) in footprints.iter().enumerate() {
        match fp {
            Ok(fp) => writeln!(
                out,
                "footprint {k} {:08x} {:08x}",
                bits(fp.along_track_m()),
                bits(fp.across_track_m())
            )?,
            Err(e) => writeln!(out, "footprint {k} error {e}")?,
        }
    }

    let (model, mut state, _) = match timed_step() {
        Ok(t) => t,
        Err(e) => return writeln!(out, "model error {e}"),
    };
    for k in 0..STEPS {
        // Every 40th step feeds a non-finite control: it must be refused and change nothing.
        let control = if k % 40 == 39 {
            Control { accel_m_s2: f32::NAN, bank_rad: 0.0 }
        } else {
            Control { accel_m_s2: rng.uniform(-7.0, 7.0), bank_rad: rng.uniform(-1.3, 1.3) }
        };
        match model.step(&state, control) {
            Ok(next) => state = next,
            Err(e) => writeln!(out, "reject {k} {e}")?,
        }
        let p = state.position;
        writeln!(
            out,
            "uav {k} {:08x} {:08x} {:08x} {:08x}",
            bits(p.x),
            bits(p.y),
            bits(state.speed_m_s),
            bits(state.heading_rad)
        )?;

        for (f, fp) in footprints.iter().enumerate() {
            let Ok(fp) = fp else { continue };
            let view = fp.at(&state);
            let mut mask = 0u32;
            for j in 0..PROBES {
                let probe = p + Vec2::new(rng.uniform(-300.0, 300.0), rng.uniform(-300.0, 300.0));
                if view.contains(probe) {
                    mask |= 1 << j;
                }
            }
            let b = view.to_body(p + Vec2::new(100.0, -50.0));
            writeln!(out, "fov {k} {f} {mask:04x} {:08x} {:08x}", bits(b.x), bits(b.y))?;
        }
    }
    plan_sequence(out)?;
    writeln!(out, "end")
}

/// Fire points on the planning sequence's ring.
pub const PLAN_TARGETS: usize = 300;

/// Planning ticks in the sequence (each warm-started from the one before).
pub const PLAN_TICKS: u32 = 6;

/// The planning problem of the sequence: a wobbly ring of [`PLAN_TARGETS`] points, a teammate
/// crossing ahead and an obstacle on the ring. Fills `targets`; returns the rest.
pub fn plan_problem(targets: &mut [Target; PLAN_TARGETS]) -> (State, Teammate, Obstacle) {
    let mut rng = Xorshift(0x1234_5678);
    for (i, t) in targets.iter_mut().enumerate() {
        let a = i as f32 * (core::f32::consts::TAU / PLAN_TARGETS as f32);
        let (s, c) = math::sin_cos(a);
        let r = 1200.0 + 60.0 * math::sin(5.0 * a) + rng.uniform(-5.0, 5.0);
        *t = Target {
            position: Vec2::new(3000.0 + r * c, 3000.0 + r * s),
            ring: 0,
            zone: 0,
            unobserved_s: rng.uniform(0.0, 900.0),
        };
    }
    let state = State { position: Vec2::new(4150.0, 3100.0), speed_m_s: 17.0, heading_rad: 1.2 };
    let mut plan = [Vec2::ZERO; MAX_HORIZON];
    for (j, p) in plan.iter_mut().enumerate() {
        *p = Vec2::new(4300.0 - 20.0 * j as f32, 3250.0);
    }
    let mut vertices = [Vec2::ZERO; MAX_OBSTACLE_VERTICES];
    for (v, (x, y)) in
        vertices.iter_mut().zip([(4100.0, 3450.0), (4180.0, 3450.0), (4180.0, 3520.0), (4100.0, 3520.0)])
    {
        *v = Vec2::new(x, y);
    }
    (state, Teammate { plan, len: 10 }, Obstacle { vertices, len: 4 })
}

/// One planning tick of the sequence: prepare the cost, plan, fly the first control.
///
/// # Errors
/// The cost's or the planner's error, as text.
pub fn plan_tick(
    planner: &mut Planner,
    model: &Model,
    footprint: &Footprint,
    state: &State,
    targets: &[Target],
    teammate: &Teammate,
    obstacle: &Obstacle,
) -> Result<(firetrack_core::plan::Plan, Status), &'static str> {
    let view = footprint.at(state);
    let cost = CostConfig::default();
    let scene = Scene {
        view: &view,
        position: state.position,
        reach_m: model.limits().speed_max_m_s * PlannerConfig::default().horizon_steps as f32,
        targets,
        zone_weight: &[cost.zone_weight_max],
        teammates: core::slice::from_ref(teammate),
        obstacles: core::slice::from_ref(obstacle),
        objective: Objective::Track,
    };
    let terms = Terms::prepare(&cost, &scene).map_err(|_| "cost preparation failed")?;
    planner.plan(model, state, &terms).map_err(|_| "planning failed")
}

fn plan_sequence<W: Write>(out: &mut W) -> core::fmt::Result {
    let mut targets = [Target { position: Vec2::ZERO, ring: 0, zone: 0, unobserved_s: 0.0 }; PLAN_TARGETS];
    let (mut state, teammate, obstacle) = plan_problem(&mut targets);
    let (Ok(model), Ok(footprint)) =
        (Model::new(Limits::CHAPTERS_4_5, 1.0), FootprintSpec::DISSERTATION.footprint())
    else {
        return writeln!(out, "plan error setup");
    };
    let mut planner = Planner::new(PlannerConfig::default());
    for k in 0..PLAN_TICKS {
        match plan_tick(&mut planner, &model, &footprint, &state, &targets, &teammate, &obstacle) {
            Ok((plan, status)) => {
                write!(
                    out,
                    "plan {k} {:08x} {} {}",
                    bits(status.cost),
                    status.cost_evaluations,
                    status.gradient_evaluations
                )?;
                for u in plan.controls.iter().take(usize::from(plan.len)) {
                    write!(out, " {:08x} {:08x}", bits(u.accel_m_s2), bits(u.bank_rad))?;
                }
                writeln!(out)?;
                match model.step(&state, plan.first()) {
                    Ok(next) => state = next,
                    Err(e) => return writeln!(out, "plan {k} step error {e}"),
                }
            }
            Err(e) => writeln!(out, "plan {k} error {e}")?,
        }
    }
    Ok(())
}
