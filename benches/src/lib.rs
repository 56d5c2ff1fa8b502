//! Scenes shared by the benches in `benches/`: the criterion timings and the instruction counts
//! (`instructions.rs`) build their inputs here, so both measure the same work.

pub mod tracker {
    //! One UAV on the fire line of a ring, with teammates on the datalink.

    use firetrack_core::Vec2;
    use firetrack_core::camera::Footprint;
    use firetrack_core::config::Config;
    use firetrack_core::link::{KEY_LEN, Key, Message, WIRE_LEN};
    use firetrack_core::map::{Ground, Line};
    use firetrack_core::tracker::{CameraFrame, Member, TickInput, TickOutput, Tracker};
    use firetrack_core::uav::{Control, Model, State};
    use std::hint::black_box;

    /// The benches' mission key (teammates' messages are sealed under it).
    const KEY: [u8; KEY_LEN] = [0x5a; KEY_LEN];

    /// The first tick: it carries the known initial front (`TickInput::initial_front`).
    const FIRST_S: u32 = 300;

    /// `n` fire points on a circle about (3000, 3000) m.
    pub fn ring(n: usize) -> Vec<Vec2> {
        // Perimeter ≈ n × 25 m so that resampling keeps about n points.
        let r = n as f32 * 25.0 / std::f32::consts::TAU;
        (0..n)
            .map(|i| {
                let a = i as f32 / n as f32 * std::f32::consts::TAU;
                Vec2::new(3000.0 + r * a.cos(), 3000.0 + r * a.sin())
            })
            .collect()
    }

    /// What the camera and the datalink give the tracker in one second.
    pub struct Tick {
        now_s: f32,
        state: State,
        seen: Vec<Vec2>,
        messages: Vec<[u8; WIRE_LEN]>,
    }

    /// A UAV of a team of `team` over a ring of `n` points, at second `t` (from 300 s).
    pub struct Scene {
        model: Model,
        footprint: Footprint,
        truth: Vec<Vec2>,
        radius_m: f32,
        team: usize,
        tracker: Box<Tracker<1024, 3>>,
        state: State,
        t: u32,
    }

    impl Scene {
        /// The UAV on the ring, heading along it, before its first tick.
        ///
        /// # Panics
        /// If `team` is not 1 to 3 (the tracker's capacity).
        pub fn new(team: usize, n: usize) -> Self {
            assert!((1..=3).contains(&team), "a team of 1 to 3");
            let cfg = Config::default();
            let truth = ring(n);
            let radius_m = truth[0].distance(Vec2::new(3000.0, 3000.0));
            Self {
                model: Model::new(cfg.uav.limits, cfg.uav.dt_s).unwrap(),
                footprint: cfg.camera.footprint().unwrap(),
                truth,
                radius_m,
                team,
                // Boxed: the tracker is ~180 KiB.
                tracker: Box::new(
                    Tracker::new(&cfg, &Key::new(&KEY), Member { id: 0, team_size: 3 }, 1).unwrap(),
                ),
                state: State {
                    position: Vec2::new(3000.0 + radius_m, 3000.0),
                    speed_m_s: 18.0,
                    heading_rad: 1.57,
                },
                t: FIRST_S,
            }
        }

        /// This second's input: the ring points in the footprint, and one message per
        /// teammate, each at a fixed place on the ring.
        pub fn tick(&self) -> Tick {
            let view = self.footprint.at(&self.state);
            let seen = self.truth.iter().copied().filter(|p| view.contains(*p)).collect();
            let (t, r) = (self.t, self.radius_m);
            let key = Key::new(&KEY);
            let messages = (1..self.team)
                .map(|k| {
                    let a = k as f32 * 2.0;
                    let mate = State {
                        position: Vec2::new(3000.0 + r * a.cos(), 3000.0 + r * a.sin()),
                        speed_m_s: 16.0,
                        heading_rad: a + 1.57,
                    };
                    let mut m = Message::new(k as u8, t, t * 1000, mate);
                    m.plan_len = 10;
                    m.encode(&key)
                })
                .collect();
            Tick { now_s: t as f32, state: self.state, seen, messages }
        }

        /// `Tracker::step` on `tick` alone: what the instruction-count bench measures.
        pub fn step(&mut self, tick: &Tick) -> TickOutput {
            let lines = [Line { points: &tick.seen, closed: false }];
            let initial = [&self.truth[..]];
            let input = TickInput {
                now_s: tick.now_s,
                state: tick.state,
                camera: Some(CameraFrame {
                    seen: if tick.seen.len() >= 2 { &lines } else { &[] },
                    obstacles: &[],
                    ground: Ground::Unburned,
                }),
                messages: &tick.messages,
                initial_front: (tick.now_s == FIRST_S as f32).then_some(&initial[..]),
            };
            self.tracker.step(black_box(&input)).unwrap()
        }

        /// One whole second: build the tick, step the tracker, fly the control.
        pub fn fly_second(&mut self) -> Control {
            let tick = self.tick();
            let control = self.step(&tick).control;
            self.state = self.model.step(&self.state, control).unwrap();
            self.t += 1;
            control
        }
    }
}

pub mod planner {
    //! One UAV planning over a wavy ring of targets, no teammates, no obstacles.

    use firetrack_core::Vec2;
    use firetrack_core::camera::{Footprint, FootprintSpec};
    use firetrack_core::config::{CostConfig, PlannerConfig};
    use firetrack_core::cost::{Objective, Target, Terms};
    use firetrack_core::plan::{Plan, Planner, Status};
    use firetrack_core::uav::{Limits, Model, State};

    /// `n` targets on a ring of radius 1000 ± 80 m, with staleness from 0 to 720 s.
    pub fn ring(n: usize) -> Vec<Target> {
        (0..n)
            .map(|i| {
                let a = i as f32 / n as f32 * std::f32::consts::TAU;
                let r = 1000.0 + 80.0 * (5.0 * a).sin();
                Target {
                    position: Vec2::new(3000.0 + r * a.cos(), 3000.0 + r * a.sin()),
                    ring: 0,
                    zone: 0,
                    unobserved_s: (i % 37) as f32 * 20.0,
                }
            })
            .collect()
    }

    /// The UAV's pose, model, camera and cost weights, and its targets.
    pub struct Scene {
        model: Model,
        footprint: Footprint,
        state: State,
        cost: CostConfig,
        /// The planning targets.
        pub targets: Vec<Target>,
    }

    impl Scene {
        /// The UAV just outside a ring of `n` targets (the dissertation's chapters 4–5 limits).
        pub fn new(n: usize) -> Self {
            Self {
                model: Model::new(Limits::CHAPTERS_4_5, 1.0).unwrap(),
                footprint: FootprintSpec::DISSERTATION.footprint().unwrap(),
                state: State { position: Vec2::new(4000.0, 3050.0), speed_m_s: 18.0, heading_rad: 1.4 },
                cost: CostConfig::default(),
                targets: ring(n),
            }
        }

        /// A planner with the default configuration (H = 10, constant work).
        pub fn planner() -> Planner {
            Planner::new(PlannerConfig::default())
        }

        /// The cost terms of this pose (`cost::Terms::prepare`).
        pub fn prepare(&self) -> Terms {
            let view = self.footprint.at(&self.state);
            let scene = firetrack_core::cost::Scene {
                view: &view,
                position: self.state.position,
                reach_m: 260.0,
                targets: &self.targets,
                zone_weight: &[1.5],
                teammates: &[],
                obstacles: &[],
                objective: Objective::Track,
            };
            Terms::prepare(&self.cost, &scene).unwrap()
        }

        /// One planning step: prepare the terms, then plan from the current pose.
        pub fn plan(&self, planner: &mut Planner) -> (Plan, Status) {
            let terms = self.prepare();
            planner.plan(&self.model, std::hint::black_box(&self.state), &terms).unwrap()
        }
    }
}

pub mod predictor {
    //! The predictor trained on a drifting, growing ellipse.

    use firetrack_core::Vec2;
    use firetrack_core::config::{MapConfig, PredictorConfig, PredictorKind};
    use firetrack_core::map::Map;
    use firetrack_core::predict::{Outcome, Predictor, Status};

    /// The predictor at the default capacities.
    pub type Full = Predictor<1024, 11, 1024>;

    /// An ellipse drifting east and growing 0.6 / 0.35 m/s along x / y: `n` points at time `t`.
    pub fn fire(t: f64, n: usize) -> Vec<Vec2> {
        let (cx, cy) = (2500.0 + 0.25 * t, 3000.0);
        let (a, b) = (1200.0 + 0.6 * t, 800.0 + 0.35 * t);
        (0..n)
            .map(|k| {
                let th = std::f64::consts::TAU * k as f64 / n as f64;
                Vec2::new((cx + a * th.cos()) as f32, (cy + b * th.sin()) as f32)
            })
            .collect()
    }

    /// A predictor of `config` that recorded fronts of 1000 points at 1900 s and 2000 s.
    fn recorded(config: &PredictorConfig) -> Box<Full> {
        let mut predictor = Box::new(Full::new(config, &MapConfig::default(), 1).unwrap());
        let mut map: Box<Map> = Box::new(Map::new(&MapConfig::default()).unwrap());
        for t in [1900.0, 2000.0] {
            map.load_front(t as f32, &[&fire(t, 1000)]).unwrap();
            predictor.record(t as f32, &map).unwrap();
        }
        predictor
    }

    /// A predictor with those two fronts, its retraining started.
    pub fn started() -> Box<Full> {
        let mut predictor = recorded(&PredictorConfig::default());
        predictor.start_retrain().unwrap();
        predictor
    }

    /// A predictor with `predictor.kind = extrapolation` and the same two fronts.
    pub fn extrapolating() -> Box<Full> {
        recorded(&PredictorConfig { kind: PredictorKind::Extrapolation, ..PredictorConfig::default() })
    }

    /// Runs a started retraining to its end.
    pub fn run(predictor: &mut Full) -> Outcome {
        loop {
            if let Status::Finished(o) = predictor.train_slice(u32::MAX).status {
                return o;
            }
        }
    }
}
