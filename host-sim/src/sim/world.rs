//! The simulated world a run steps: the team's aircraft and flight computers, the fire
//! truth they see, obstacles and faults, the datalink between them, and the bookkeeping that
//! scores them. [`super::run`] makes one with [`World::new`] and calls [`World::tick`] once a
//! control tick.

use std::time::Instant;

use firetrack_core::Vec2;
use firetrack_core::camera::Footprint;
use firetrack_core::config::Config;
use firetrack_core::cost::{self, Obstacle};
use firetrack_core::link::{FenceMessage, WIRE_LEN};
use firetrack_core::reflex;
use firetrack_core::tracker::{self, CameraFrame, Member, TickInput, TickOutput};
use firetrack_core::uav::{Control, Limits, Model, State};

use super::camera::{self, Sighting};
use super::datalink::{self, Datalink};
use super::faults::Injector;
use super::metrics::{self, Contact, IncursionEvent, Team, UavStats};
use super::obstacles::{Geofence, TimedObstacle};
use super::policy::{self, Belief, MAX_UAVS, Pilot};
use super::remote::{Answer, Remote};
use super::rng::{SplitMix64, Stream};
use super::truth::{Frame, Truth};
use super::{
    Error, LoopTimings, Observer, Outcome, Setup, Tick, TrackPoint, UavTick, avoidability, prediction,
    reach_notes, recording,
};

/// What one UAV's step produced, before the observer sees it.
struct Stepped {
    id: usize,
    state: State,
    sensed: State,
    camera_out: bool,
    output: TickOutput,
    within_limits: bool,
    footprint: [Vec2; 4],
    seen_points: usize,
}

struct Uav {
    pilot: Pilot,
    state: State,
    alive: bool,
    fail_at_s: Option<f64>,
    sighting: Sighting,
    detector: camera::DetectorRng,
    inbox: Vec<[u8; WIRE_LEN]>,
    stats: UavStats,
    track: Vec<TrackPoint>,
    /// Per obstacle: it appeared on top of this UAV, which has not got out of it yet.
    appeared_over: Vec<bool>,
    /// Per obstacle: this UAV was inside it (not appeared over) at the last tick.
    was_inside: Vec<bool>,
    /// Per obstacle: when its camera first saw it.
    first_sight: Vec<Option<FirstSight>>,
    /// Per geofence: this UAV was inside it at the last tick.
    in_fence: Vec<bool>,
}

/// The tick a UAV's camera first saw an obstacle: the instant its tracker learnt of it, and
/// the state whose control was the first that could answer it.
#[derive(Clone, Copy, Debug)]
struct FirstSight {
    t_s: f64,
    /// Its distance to the polygon then, m (0 inside).
    distance_m: f64,
    /// Its true state then (before that tick's control).
    state: State,
}

/// The record of `ob`'s entry at `t_s`, judged from `sight` ([`avoidability::assess`]).
fn incursion_event(
    model: &Model,
    t_s: f64,
    ob: &TimedObstacle,
    polygon: &Obstacle,
    sight: Option<FirstSight>,
) -> Result<IncursionEvent, firetrack_core::uav::Error> {
    let verdict = sight.map(|s| avoidability::assess(model, &s.state, polygon)).transpose()?;
    Ok(IncursionEvent {
        t_s,
        obstacle: ob.name.clone(),
        first_seen_s: sight.map(|s| s.t_s),
        first_seen_distance_m: sight.map(|s| s.distance_m),
        first_seen_speed_m_s: sight.map(|s| f64::from(s.state.speed_m_s)),
        avoidable: verdict.is_some_and(|v| v.avoidable),
        best_manoeuvre: verdict.map(|v| avoidability::name(&v.best, model.dt_s())),
        best_closest_approach_m: verdict.map(|v| v.closest_approach_m),
    })
}

/// Gives every flight computer the scenario's geofences as a ground station would: one fence
/// message, sequence 1, sealed under the mission key.
fn deliver_fences(setup: &Setup, key: &firetrack_core::link::Key, uavs: &mut [Uav]) -> Result<(), Error> {
    if setup.geofences.is_empty() {
        return Ok(());
    }
    let mut message = FenceMessage::new(1);
    for g in &setup.geofences {
        message.push(g.polygon()).map_err(|_| Error::TooManyGeofences)?;
    }
    let bytes = message.encode(key);
    for (k, u) in uavs.iter_mut().enumerate() {
        u.pilot.receive_fences(&bytes).map_err(|source| Error::Fences { uav: k + 1, source })?;
    }
    Ok(())
}

/// One run's world between ticks.
pub(super) struct World<'a> {
    setup: &'a Setup,
    /// The flight computers' processes, under `sil`.
    remote: Option<&'a mut dyn Remote>,
    model: Model,
    footprint: Footprint,
    limits: Limits,
    uavs: Vec<Uav>,
    /// The geofences as the observer draws them: obstacles that always exist.
    fence_obstacles: Vec<TimedObstacle>,
    /// The scenario's obstacles and those faults spawned since.
    obstacles: Vec<TimedObstacle>,
    polygons: Vec<Obstacle>,
    injector: Injector,
    failures: Vec<(usize, f64)>,
    link: Datalink,
    team: Team,
    scorer: prediction::Scorer,
    /// UAV 1's flight computer's inputs and outputs, with `--record-inputs`.
    recorder: Option<recording::Recorder>,
    timings: LoopTimings,
    notes: Vec<String>,
    steps: u64,
    dt_s: f64,
}

impl<'a> World<'a> {
    /// The world at `setup`'s start: every flight computer built and given the geofences.
    ///
    /// # Errors
    /// [`Error`]: a team size out of range, a configuration a flight computer refuses, or
    /// `--record-inputs` on a run whose replay could not match.
    pub(super) fn new(setup: &'a Setup, remote: Option<&'a mut dyn Remote>) -> Result<Self, Error> {
        let n = setup.uavs.len();
        if n == 0 || n > MAX_UAVS {
            return Err(Error::TeamSize { uavs: n });
        }
        let model = Model::new(setup.flight.uav.limits, setup.flight.uav.dt_s).map_err(Error::Model)?;
        let footprint = setup.flight.camera.footprint().map_err(Error::Footprint)?;
        let limits = *model.limits();
        let key = datalink::mission_key(setup.mission_key_hex.as_ref(), setup.seed);
        let mut uavs = Vec::with_capacity(n);
        for (k, u) in setup.uavs.iter().enumerate() {
            let seed = SplitMix64::stream(setup.seed, Stream::Tracker(k)).next_u64();
            let member = Member { id: k as u8, team_size: n as u8 };
            let pilot = Pilot::new(u.policy, &setup.flight, &key, member, seed)
                .map_err(|source| Error::Pilot { uav: k + 1, source })?;
            uavs.push(Uav {
                pilot,
                state: u.start,
                alive: true,
                fail_at_s: u.fail_at_s,
                sighting: Sighting::default(),
                detector: camera::DetectorRng::new(setup.seed, k),
                inbox: Vec::new(),
                stats: UavStats::new(k, u.policy.name()),
                track: Vec::with_capacity(setup.ticks() as usize),
                appeared_over: vec![false; setup.obstacles.len()],
                was_inside: vec![false; setup.obstacles.len()],
                first_sight: vec![None; setup.obstacles.len()],
                in_fence: vec![false; setup.geofences.len()],
            });
        }
        deliver_fences(setup, &key, &mut uavs)?;
        // Each flight computer's twin, as the flight computer itself: its configuration and seed.
        let twins: Vec<(Config, u64)> = setup
            .uavs
            .iter()
            .enumerate()
            .map(|(k, u)| {
                (
                    u.policy.config(&setup.flight),
                    SplitMix64::stream(setup.seed, Stream::Tracker(k)).next_u64(),
                )
            })
            .collect();
        let scorer = prediction::Scorer::new(&twins, &key)?;
        if setup.record_inputs && !setup.geofences.is_empty() {
            return Err(Error::RecordGeofences);
        }
        // Greedy and loiter replace the tracker's control: a replay of the tracker would not match.
        if setup.record_inputs
            && !matches!(setup.uavs[0].policy, policy::Policy::Firetrack | policy::Policy::Literal)
        {
            return Err(Error::RecordPolicy { policy: setup.uavs[0].policy });
        }
        let first = Member { id: 0, team_size: n as u8 };
        let recorder = setup.record_inputs.then(|| {
            recording::Recorder::new(&setup.uavs[0].policy.config(&setup.flight), first, twins[0].1, &key)
        });
        let obstacles = setup.obstacles.clone();
        Ok(Self {
            setup,
            remote,
            model,
            footprint,
            limits,
            uavs,
            fence_obstacles: setup.geofences.iter().map(Geofence::as_obstacle).collect(),
            polygons: obstacles.iter().map(TimedObstacle::polygon).collect(),
            obstacles,
            injector: Injector::new(&setup.faults, setup.seed, n),
            failures: Vec::new(),
            link: Datalink::new(setup.datalink, SplitMix64::stream(setup.seed, Stream::Datalink)),
            team: Team::default(),
            scorer,
            recorder,
            timings: LoopTimings::default(),
            notes: setup.sensor.map_note(&setup.flight.map).into_iter().collect(),
            steps: 0,
            dt_s: f64::from(setup.flight.uav.dt_s),
        })
    }

    /// Control tick `index`: failures and spawned obstacles due, every live UAV's camera,
    /// flight computer and flight, the team's scores, then `observer`. Returns the tick's time.
    ///
    /// # Errors
    /// [`Error`] naming the UAV and time when a flight computer refuses its input or returns
    /// an impossible control, or the observer's error.
    pub(super) fn tick(
        &mut self,
        index: u64,
        truth: &mut Truth,
        observer: &mut dyn Observer,
    ) -> Result<f64, Error> {
        let t_s = self.setup.start_s + index as f64 * self.dt_s;
        self.fail_due(t_s);
        self.spawn_obstacles(t_s);
        let alive: Vec<bool> = self.uavs.iter().map(|u| u.alive).collect();
        let t0 = Instant::now();
        let (frame, frame_changed) = truth.at(t_s);
        self.timings.truth_s += t0.elapsed().as_secs_f64();
        if frame_changed {
            let t = Instant::now();
            self.team.freshness.new_frame(frame);
            self.timings.metrics_s += t.elapsed().as_secs_f64();
        }
        let active: Vec<usize> =
            (0..self.obstacles.len()).filter(|&i| self.obstacles[i].active(t_s)).collect();
        let initial: Vec<&[Vec2]> = if index == 0 { frame.rings().collect() } else { Vec::new() };
        if index == 0 {
            let starts: Vec<Vec2> = self.uavs.iter().map(|u| u.state.position).collect();
            let run_s = self.setup.end_s - self.setup.start_s;
            self.notes.extend(reach_notes(&starts, &initial, self.limits.speed_max_m_s, run_s));
        }
        let mut outputs: Vec<Stepped> = Vec::with_capacity(self.uavs.len());
        let mut fire_in_view = false;
        let at = Now { index, t_s, frame, active: &active, initial: &initial, alive: &alive };
        for k in 0..self.uavs.len() {
            if let Some(stepped) = self.step_uav(k, &at, &mut fire_in_view)? {
                outputs.push(stepped);
            }
        }
        let t = Instant::now();
        let beliefs: Vec<Option<&Belief>> =
            self.uavs.iter().map(|u| u.alive.then(|| u.pilot.computer().map())).collect();
        self.scorer.score(t_s, &beliefs, frame);
        self.timings.metrics_s += t.elapsed().as_secs_f64();
        let positions: Vec<Vec2> = outputs.iter().map(|o| o.state.position).collect();
        self.team.tick(t_s, fire_in_view, &positions);
        let freshness = frame_changed.then(|| self.team.sample_freshness(t_s));

        let t3 = Instant::now();
        let active_obstacles: Vec<TimedObstacle> = active
            .iter()
            .map(|&i| self.obstacles[i].clone())
            .chain(self.fence_obstacles.iter().cloned())
            .collect();
        let views: Vec<UavTick<'_>> = outputs
            .iter()
            .map(|o| UavTick {
                id: o.id,
                state: o.state,
                sensed: o.sensed,
                camera_out: o.camera_out,
                output: o.output,
                within_limits: o.within_limits,
                footprint: o.footprint,
                seen_points: o.seen_points,
                computer: self.uavs[o.id].pilot.computer(),
            })
            .collect();
        observer
            .tick(&Tick {
                t_s,
                index,
                frame,
                frame_changed,
                obstacles: &active_obstacles,
                uavs: &views,
                freshness,
                fire_in_view,
                min_separation_m: self.team.min_separation_m(),
                no_fire_in_view_s: self.team.no_fire_in_view_s(),
            })
            .map_err(Error::Observer)?;
        self.timings.observer_s += t3.elapsed().as_secs_f64();
        Ok(t_s)
    }

    /// UAVs whose failure time has come stop flying and leave the datalink.
    fn fail_due(&mut self, t_s: f64) {
        for (k, u) in self.uavs.iter_mut().enumerate() {
            if u.alive && u.fail_at_s.is_some_and(|f| t_s >= f) {
                u.alive = false;
                u.stats.failed_at_s = Some(t_s);
                self.failures.push((k, t_s));
                self.link.drop_receiver(k);
                if let Some(r) = self.remote.as_mut() {
                    r.fail(k);
                }
            }
        }
    }

    /// Obstacles the faults spawn at `t_s` join the run's list.
    fn spawn_obstacles(&mut self, t_s: f64) {
        let states: Vec<Option<State>> = self.uavs.iter().map(|u| u.alive.then_some(u.state)).collect();
        for ob in self.injector.spawn(t_s, &states, self.obstacles.len()) {
            self.polygons.push(ob.polygon());
            self.obstacles.push(ob);
            for u in &mut self.uavs {
                u.appeared_over.push(false);
                u.was_inside.push(false);
                u.first_sight.push(None);
            }
        }
    }

    /// UAV `k`'s tick, if it is alive: its camera looks, its flight computer steps on what it
    /// saw and heard, and it flies the control for one tick.
    fn step_uav(
        &mut self,
        k: usize,
        at: &Now<'_>,
        fire_in_view: &mut bool,
    ) -> Result<Option<Stepped>, Error> {
        let t_s = at.t_s;
        let u = &mut self.uavs[k];
        if !u.alive {
            return Ok(None);
        }
        let t1 = Instant::now();
        let view = self.footprint.at(&u.state);
        let camera_out = self.injector.camera_out(k, t_s);
        if camera_out {
            u.sighting.blind();
        } else {
            u.sighting.look(at.frame, &view, &self.setup.sensor, &mut u.detector, &mut u.stats.sensor);
        }
        self.team.freshness.mark(u.sighting.inside(), t_s);
        *fire_in_view |= u.sighting.saw_fire();
        // The camera is the only sensor that sees obstacles.
        let seen: Vec<usize> = if camera_out {
            Vec::new()
        } else {
            at.active.iter().copied().filter(|&i| reflex::overlaps(&view, &self.polygons[i])).collect()
        };
        let in_view: Vec<Obstacle> = seen.iter().map(|&i| self.polygons[i]).collect();
        for &i in &seen {
            if u.first_sight[i].is_none() {
                let distance = cost::signed_distance(&self.polygons[i], u.state.position).0.max(0.0);
                u.first_sight[i] = Some(FirstSight { t_s, distance_m: f64::from(distance), state: u.state });
            }
        }
        let places = Places { obstacles: &self.obstacles, polygons: &self.polygons, active: at.active };
        let contact = u.contact(k, t_s, self.dt_s, &self.model, &places, &mut self.injector)?;
        u.note_fences(&self.setup.geofences);
        self.timings.camera_s += t1.elapsed().as_secs_f64();
        self.link.receive(k, at.index, &mut u.inbox);
        let lines = u.sighting.lines();
        let sensed = self.injector.sensed(k, &u.state, &self.limits);
        let mut input = TickInput {
            now_s: t_s as f32,
            state: sensed,
            camera: (!camera_out).then_some(CameraFrame {
                seen: &lines,
                obstacles: &in_view,
                ground: u.sighting.ground,
            }),
            messages: &u.inbox,
            initial_front: (at.index == 0).then_some(at.initial),
        };
        // Under `sil` the process gets the input over the wire, and the mirror steps on what
        // the process decoded.
        let wired = match self.remote.as_mut() {
            Some(r) => Some(r.send(k, at.index, t_s, &input).map_err(|source| Error::Remote {
                uav: k + 1,
                t_s,
                source,
            })?),
            None => None,
        };
        let wired_lines =
            wired.as_ref().and_then(|w| w.camera.as_ref()).map(|f| f.lines()).unwrap_or_default();
        let wired_known: Vec<&[Vec2]> = wired
            .as_ref()
            .and_then(|w| w.camera.as_ref())
            .and_then(|f| f.known_front())
            .map(|k| k.iter().map(Vec::as_slice).collect())
            .unwrap_or_default();
        if let Some(w) = &wired {
            input.now_s = w.now_s;
            input.state = w.state;
            input.camera = w.camera.as_ref().map(|f| f.camera(&wired_lines));
            if at.index == 0 {
                input.initial_front = Some(&wired_known);
            }
        }
        let t2 = Instant::now();
        let mut result = u.pilot.step(&input);
        if let Err(tracker::Error::InitialFront(e)) = result {
            self.notes.push(format!(
                "uav{} refused the initial front at {t_s} s ({e}); it starts with an empty map",
                k + 1
            ));
            input.initial_front = None;
            result = u.pilot.step(&input);
        }
        let elapsed = t2.elapsed().as_secs_f64();
        self.timings.trackers_s += elapsed;
        self.timings.step_max_s = self.timings.step_max_s.max(elapsed);
        self.steps += 1;
        let out = result.map_err(|source| Error::Step { uav: k + 1, t_s, source })?;
        if k == 0
            && let Some(r) = self.recorder.as_mut()
        {
            r.push(&input, &out)?;
        }
        let t = Instant::now();
        self.scorer.observe(k, &input)?;
        self.timings.metrics_s += t.elapsed().as_secs_f64();
        let answer =
            match (self.remote.as_mut(), &wired) {
                (Some(r), Some(w)) => r
                    .receive(k, t_s, &u.state, w, &out)
                    .map_err(|source| Error::Remote { uav: k + 1, t_s, source })?,
                _ => Answer { control: out.control, message: out.message },
            };
        let mut c = answer.control;
        let finite = c.accel_m_s2.is_finite() && c.bank_rad.is_finite();
        let within = finite && self.limits.admits(c);
        if !finite {
            u.stats.non_finite_controls += 1;
            c = Control { accel_m_s2: 0.0, bank_rad: 0.0 };
        }
        let next = self.model.step(&u.state, c).map_err(|source| Error::Flight {
            uav: k + 1,
            t_s,
            control: c,
            source,
        })?;
        let step_m = f64::from(next.position.distance(u.state.position));
        u.stats.tick(&out, within, u.sighting.saw_fire(), step_m, contact);
        u.track.push(TrackPoint { t_s, state: u.state, control: c });
        let stepped = Stepped {
            id: k,
            state: u.state,
            sensed,
            camera_out,
            output: out,
            within_limits: within,
            footprint: view.corners(),
            seen_points: u.sighting.seen_points,
        };
        self.link.send(k, at.index, &answer.message, at.alive);
        u.state = next;
        Ok(Some(stepped))
    }

    /// The run's outcome after `ticks` ticks that took `loop_s` of wall time.
    pub(super) fn finish(mut self, ticks: u64, loop_s: f64) -> Outcome {
        self.timings.loop_s = loop_s;
        self.timings.step_mean_s =
            if self.steps > 0 { self.timings.trackers_s / self.steps as f64 } else { 0.0 };
        let n = self.uavs.len();
        let mut stats = Vec::with_capacity(n);
        let mut tracks = Vec::with_capacity(n);
        for u in self.uavs {
            let mut s = u.stats;
            let st = u.state;
            s.final_state = [
                f64::from(st.position.x),
                f64::from(st.position.y),
                f64::from(st.speed_m_s),
                f64::from(st.heading_rad),
            ];
            s.finish();
            stats.push(s);
            tracks.push(u.track);
        }
        let received = metrics::received_total(&stats);
        let team = self.team.finish(&stats, self.scorer.finish());
        let faults = self.injector.finish(&self.failures, &team.freshness.series);
        Outcome {
            team,
            uavs: stats,
            link: self.link.stats(),
            faults,
            received,
            tracks,
            timings: self.timings,
            notes: self.notes,
            ticks,
            recording: self.recorder.map(recording::Recorder::finish),
        }
    }
}

/// What every UAV's step of one tick shares.
struct Now<'t> {
    index: u64,
    t_s: f64,
    frame: &'t Frame,
    /// Indices of the obstacles that exist at `t_s`.
    active: &'t [usize],
    /// The front known at the start, on the first tick only.
    initial: &'t [&'t [Vec2]],
    /// Which UAVs were alive as the tick began (the datalink's receivers).
    alive: &'t [bool],
}

/// The run's obstacles, for a UAV's contact bookkeeping.
struct Places<'t> {
    obstacles: &'t [TimedObstacle],
    polygons: &'t [Obstacle],
    active: &'t [usize],
}

impl Uav {
    /// Where this UAV stands against the active obstacles at `t_s`, recording each entry
    /// (with its avoidability) and whether an obstacle appeared on top of it.
    fn contact(
        &mut self,
        k: usize,
        t_s: f64,
        dt_s: f64,
        model: &Model,
        places: &Places<'_>,
        injector: &mut Injector,
    ) -> Result<Contact, Error> {
        let pos = self.state.position;
        let mut contact = Contact::Clear;
        for &i in places.active {
            let ob = &places.obstacles[i];
            let inside = ob.contains(f64::from(pos.x), f64::from(pos.y));
            if inside && !ob.active(t_s - dt_s) {
                self.appeared_over[i] = true;
            }
            self.appeared_over[i] &= inside;
            let entered = inside && !self.appeared_over[i];
            injector.watch(k, i, pos, entered, entered && !self.was_inside[i]);
            if entered && !self.was_inside[i] {
                let event =
                    incursion_event(model, t_s, ob, &places.polygons[i], self.first_sight[i]).map_err(
                        |source| Error::Avoidability { uav: k + 1, t_s, obstacle: ob.name.clone(), source },
                    )?;
                self.stats.incursion(event);
            }
            self.was_inside[i] = entered;
            if entered {
                contact = Contact::Entered;
            } else if inside && contact == Contact::Clear {
                contact = Contact::AppearedOver;
            }
        }
        Ok(contact)
    }

    /// Counts this UAV's entries into `geofences`.
    fn note_fences(&mut self, geofences: &[Geofence]) {
        let pos = self.state.position;
        for (inside, g) in self.in_fence.iter_mut().zip(geofences) {
            let now = g.contains(f64::from(pos.x), f64::from(pos.y));
            if now && !*inside {
                self.stats.geofence_entries += 1;
            }
            *inside = now;
        }
    }
}
