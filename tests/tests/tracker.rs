//! The tracker facade in closed loop against a scripted fire: a circle growing at 0.5 m/s that
//! the camera sees only inside the footprint.

mod common;

use common::seen_runs;
use firetrack_core::Vec2;
use firetrack_core::camera::Footprint;
use firetrack_core::config::Config;
use firetrack_core::cost::{self, MAX_OBSTACLE_VERTICES, Obstacle};
use firetrack_core::link::{KEY_LEN, Key, Message, WIRE_LEN};
use firetrack_core::map::{Ground, Line};
use firetrack_core::tracker::{CameraFrame, Error, Member, Mode, TickInput, Tracker};
use firetrack_core::uav::{Model, State};

const CENTRE: Vec2 = Vec2::new(3000.0, 3000.0);

/// The test mission's key.
fn key() -> Key {
    Key::new(&[0x42; KEY_LEN])
}
const N: usize = 240;

fn fire(t_s: f32) -> Vec<Vec2> {
    let r = 400.0 + 0.5 * t_s;
    (0..N)
        .map(|i| {
            let a = i as f32 / N as f32 * std::f32::consts::TAU;
            CENTRE + Vec2::new(r * a.cos(), r * a.sin())
        })
        .collect()
}

/// The true fronts at `t_s`, one ring each.
type Fire = fn(f32) -> Vec<Vec<Vec2>>;

struct Flight {
    fire: Fire,
    trackers: Vec<Box<Tracker>>,
    states: Vec<State>,
    model: Model,
    footprint: Footprint,
    inbox: Vec<Vec<[u8; WIRE_LEN]>>,
    /// Every obstacle; the trackers take in those their footprint overlaps.
    obstacles: Vec<Obstacle>,
}

impl Flight {
    fn new(starts: &[State]) -> Self {
        Self::over(|t| vec![fire(t)], starts, Config::default())
    }

    fn over(fire: Fire, starts: &[State], cfg: Config) -> Self {
        Flight {
            fire,
            trackers: (0..starts.len())
                .map(|i| {
                    Box::new(
                        Tracker::new(
                            &cfg,
                            &key(),
                            Member { id: i as u8, team_size: starts.len() as u8 },
                            7 + i as u64,
                        )
                        .unwrap(),
                    )
                })
                .collect(),
            states: starts.to_vec(),
            model: Model::new(cfg.uav.limits, cfg.uav.dt_s).unwrap(),
            footprint: cfg.camera.footprint().unwrap(),
            inbox: vec![Vec::new(); starts.len()],
            obstacles: Vec::new(),
        }
    }

    fn tick(
        &mut self,
        t: f32,
        tamper: impl Fn(usize, &mut Vec<[u8; WIRE_LEN]>),
    ) -> Vec<firetrack_core::tracker::TickOutput> {
        let rings = (self.fire)(t);
        let initial: Vec<&[Vec2]> = rings.iter().map(|r| &r[..]).collect();
        let mut outs = Vec::new();
        let mut sent = Vec::new();
        for (i, tr) in self.trackers.iter_mut().enumerate() {
            let runs: Vec<(Vec<Vec2>, bool)> = rings
                .iter()
                .flat_map(|ring| {
                    seen_runs(ring, &self.footprint.at(&self.states[i])).into_iter().map(|r| {
                        let closed = r.len() == ring.len();
                        (r, closed)
                    })
                })
                .collect();
            let lines: Vec<Line<'_>> =
                runs.iter().map(|(r, closed)| Line { points: r, closed: *closed }).collect();
            let mut inbox = std::mem::take(&mut self.inbox[i]);
            tamper(i, &mut inbox);
            let input = TickInput {
                now_s: t,
                state: self.states[i],
                camera: Some(CameraFrame {
                    seen: &lines,
                    obstacles: &self.obstacles,
                    ground: Ground::Unburned,
                }),
                messages: &inbox,
                initial_front: (t == 300.0).then_some(&initial[..]),
            };
            let out = tr.step(&input).unwrap();
            self.states[i] = self.model.step(&self.states[i], out.control).unwrap();
            sent.push(out.message);
            outs.push(out);
        }
        for (i, msg) in sent.iter().enumerate() {
            for (k, inbox) in self.inbox.iter_mut().enumerate() {
                if k != i {
                    inbox.push(*msg);
                }
            }
        }
        outs
    }
}

#[test]
fn one_uav_tracks_a_growing_fire_within_limits() {
    let start = State { position: Vec2::new(3000.0, 5200.0), speed_m_s: 18.0, heading_rad: -1.0 };
    let mut f = Flight::new(&[start]);
    let lim = *f.model.limits();
    let mut modes = std::collections::HashMap::new();
    let mut on_fire = 0;
    for t in 300..1200 {
        let out = f.tick(t as f32, |_, _| {}).remove(0);
        *modes.entry(format!("{:?}", out.report.mode)).or_insert(0) += 1;
        assert!(lim.admits(out.control), "{:?}", out.control);
        let m = Message::decode(&out.message, &key()).unwrap();
        assert_eq!(m.sender, 0);
        let r = f.states[0].position.distance(CENTRE);
        if (r - (400.0 + 0.5 * t as f32)).abs() < 100.0 {
            on_fire += 1;
        }
    }
    println!("modes {modes:?}; seconds within 100 m of the true front: {on_fire} of 900");
    assert!(modes.get("Nearest").copied().unwrap_or(0) > 0, "it started far from the fire");
    assert!(modes.get("Track").copied().unwrap_or(0) > 600);
    assert!(on_fire > 500, "only {on_fire} s near the front");
}

#[test]
fn obstacles_on_the_fire_line_are_never_entered() {
    // Eight 200 m × 100 m rectangles straddling the line where it is at 900 s (r = 850 m),
    // long sides along it: the UAV meets them at full speed, each first in the camera
    // within ~90 m, and must get round (the planner's cost and the guard over its plans).
    let r = 400.0 + 0.5 * 900.0;
    let obstacles: Vec<Obstacle> = (0..8)
        .map(|k| {
            let a = (k as f32 + 0.5) * std::f32::consts::TAU / 8.0;
            let (radial, along) = (Vec2::new(a.cos(), a.sin()), Vec2::new(-a.sin(), a.cos()));
            let centre = CENTRE + radial * r;
            let mut vertices = [Vec2::ZERO; MAX_OBSTACLE_VERTICES];
            for (v, (x, y)) in
                vertices.iter_mut().zip([(-100.0, -50.0), (100.0, -50.0), (100.0, 50.0), (-100.0, 50.0)])
            {
                *v = centre + along * x + radial * y;
            }
            Obstacle { vertices, len: 4 }
        })
        .collect();
    let start = State { position: Vec2::new(3000.0, 5200.0), speed_m_s: 18.0, heading_rad: -1.0 };
    let mut f = Flight::new(&[start]);
    f.obstacles = obstacles.clone();
    let mut inside = 0;
    let mut reflex = 0;
    for t in 300..2100 {
        let out = f.tick(t as f32, |_, _| {}).remove(0);
        reflex += usize::from(out.report.mode == Mode::Reflex);
        let p = f.states[0].position;
        if obstacles.iter().any(|ob| cost::signed_distance(ob, p).0 < 0.0) {
            inside += 1;
        }
    }
    println!("reflex ticks {reflex}, seconds inside an obstacle {inside}");
    assert!(reflex > 0, "no obstacle was ever met");
    assert_eq!(inside, 0);
}

#[test]
fn rejected_input_changes_nothing() {
    let start = State { position: Vec2::new(3000.0, 4000.0), speed_m_s: 18.0, heading_rad: 0.0 };
    let mut a = Flight::new(&[start]);
    let mut b = Flight::new(&[start]);
    for t in 300..320 {
        a.tick(t as f32, |_, _| {});
        b.tick(t as f32, |_, _| {});
    }
    // b is fed bad input, which it must refuse without a trace.
    let bad_state = State { speed_m_s: f32::NAN, ..b.states[0] };
    let bad = TickInput {
        now_s: 320.0,
        state: bad_state,
        camera: Some(CameraFrame { seen: &[], obstacles: &[], ground: Ground::Unburned }),
        messages: &[],
        initial_front: None,
    };
    assert_eq!(b.trackers[0].step(&bad).err(), Some(Error::State));
    let earlier = TickInput { now_s: 100.0, ..bad };
    assert_eq!(b.trackers[0].step(&TickInput { state: b.states[0], ..earlier }).err(), Some(Error::Time));
    let nan_point = [Vec2::new(f32::NAN, 1.0), Vec2::new(1.0, 1.0)];
    let lines = [Line { points: &nan_point, closed: false }];
    let bad_seen = TickInput {
        now_s: 320.0,
        state: b.states[0],
        camera: Some(CameraFrame { seen: &lines, obstacles: &[], ground: Ground::Unburned }),
        messages: &[],
        initial_front: None,
    };
    assert_eq!(b.trackers[0].step(&bad_seen).err(), Some(Error::Observation));
    for t in 320..340 {
        let oa = a.tick(t as f32, |_, _| {});
        let ob = b.tick(t as f32, |_, _| {});
        assert_eq!(oa[0].control, ob[0].control, "t = {t}");
        assert_eq!(oa[0].message, ob[0].message, "t = {t}");
    }
}

#[test]
fn two_uavs_share_the_datalink_and_drop_bad_messages() {
    let a = State { position: Vec2::new(3000.0, 3800.0), speed_m_s: 18.0, heading_rad: 0.0 };
    let b = State { position: Vec2::new(3000.0, 2200.0), speed_m_s: 18.0, heading_rad: std::f32::consts::PI };
    let mut f = Flight::new(&[a, b]);
    let mut closest = f32::MAX;
    let mut last = None;
    for t in 300..900 {
        let outs = f.tick(t as f32, |i, inbox| {
            if i == 0 && t % 50 == 0 && !inbox.is_empty() {
                // Corrupt one byte, and replay the message again.
                let mut bad = inbox[0];
                bad[40] ^= 0x5a;
                let replay = inbox[0];
                inbox.push(bad);
                inbox.push(replay);
            }
        });
        closest = closest.min(f.states[0].position.distance(f.states[1].position));
        last = Some(outs[0].report);
    }
    let link = last.unwrap().link;
    println!("closest approach {closest:.0} m; UAV 0's link: {link:?}");
    assert!(closest >= 200.0, "closest approach {closest} m");
    assert!(link.accepted >= 590, "{link:?}");
    assert!(link.corrupt >= 10 && link.replayed >= 10, "{link:?}");
}

/// Shoelace area of every ring of a tracker's map, m².
fn belief_area(t: &Tracker) -> f32 {
    t.map()
        .rings()
        .map(|ring| {
            let n = ring.len();
            (0..n).map(|k| ring[k].position.cross(ring[(k + 1) % n].position)).sum::<f32>() * 0.5
        })
        .sum()
}

#[test]
fn the_unpredicted_twin_folds_the_same_and_only_prediction_differs() {
    let start = State { position: Vec2::new(3000.0, 5200.0), speed_m_s: 18.0, heading_rad: -1.0 };
    let cfg = Config::default();
    let mut tracker =
        Box::new(Tracker::<1024, 3>::new(&cfg, &key(), Member { id: 0, team_size: 1 }, 7).unwrap());
    let mut twin =
        Box::new(Tracker::<1024, 3>::new(&cfg, &key(), Member { id: 0, team_size: 1 }, 7).unwrap());
    let model = Model::new(cfg.uav.limits, cfg.uav.dt_s).unwrap();
    let footprint = cfg.camera.footprint().unwrap();
    let mut state = start;
    let mut identical_until = None;
    for t in 300..1500 {
        let ring = fire(t as f32);
        let initial: Vec<&[Vec2]> = vec![&ring[..]];
        let runs = seen_runs(&ring, &footprint.at(&state));
        let lines: Vec<Line<'_>> = runs.iter().map(|r| Line { points: r, closed: false }).collect();
        let input = TickInput {
            now_s: t as f32,
            state,
            camera: Some(CameraFrame { seen: &lines, obstacles: &[], ground: Ground::Unburned }),
            messages: &[],
            initial_front: (t == 300).then_some(&initial[..]),
        };
        let out = tracker.step(&input).unwrap();
        twin.step_unpredicted(&input).unwrap();
        let swapped = tracker.predictor().last_outcome().is_some_and(|o| o.swapped);
        if swapped && identical_until.is_none() {
            identical_until = Some(t);
        }
        if identical_until.is_none() {
            // Until the first swap the network is a fresh one, persistence: the two beliefs
            // are the same bit for bit. (After it, a retraining that keeps the flying
            // network reports `swapped: false` too.)
            assert_eq!(tracker.map().points(), twin.map().points(), "t = {t}");
        }
        state = model.step(&state, out.control).unwrap();
    }
    let (predicted, unpredicted) = (belief_area(&tracker), belief_area(&twin));
    let truth = std::f32::consts::PI * (400.0f32 + 0.5 * 1499.0).powi(2);
    println!(
        "identical until {identical_until:?} s; area at 1499 s: truth {truth:.0}, predicted {predicted:.0}, unpredicted {unpredicted:.0} m²"
    );
    assert!(identical_until.is_some(), "no network was ever swapped in");
    // The unobserved parts of the front grow only in the predicted belief.
    assert!(predicted > unpredicted && (truth - predicted).abs() < (truth - unpredicted).abs());
}

/// Two fires 3 km apart: a large circle at `CENTRE` and a small one east of it.
fn two_fires(t_s: f32) -> Vec<Vec<Vec2>> {
    let small = Vec2::new(6000.0, 3000.0);
    let r = 150.0 + 0.2 * t_s;
    let east = (0..60)
        .map(|i| {
            let a = i as f32 / 60.0 * std::f32::consts::TAU;
            small + Vec2::new(r * a.cos(), r * a.sin())
        })
        .collect();
    vec![fire(t_s), east]
}

/// Seconds from 300 s until UAV `k` first sees the small eastern fire, if it does by `end_s`.
fn first_sight_of_east(f: &mut Flight, k: usize, end_s: u32) -> (Option<u32>, Vec<Mode>) {
    let mut modes = Vec::new();
    for t in 300..end_s {
        let outs = f.tick(t as f32, |_, _| {});
        modes.push(outs[k].report.mode);
        let view = f.footprint.at(&f.states[k]);
        if two_fires(t as f32)[1].iter().any(|p| view.contains(*p)) {
            return (Some(t), modes);
        }
    }
    (None, modes)
}

#[test]
fn a_zone_nobody_sees_draws_the_nearest_uav_after_the_relocation_time() {
    let on_west = State { position: Vec2::new(3000.0, 3400.0), speed_m_s: 18.0, heading_rad: 0.0 };
    // Without the rule the UAV tracks the fire it is on and never looks east.
    let mut cfg = Config::default();
    cfg.cost.relocate_after_s = 0.0;
    let mut f = Flight::over(two_fires, &[on_west], cfg);
    let (seen, modes) = first_sight_of_east(&mut f, 0, 2000);
    assert_eq!(seen, None, "saw the eastern fire without relocating");
    assert!(!modes.contains(&Mode::Relocate));

    // With it, the eastern zone (seen by nobody since 300 s) draws it once the relocation
    // time has passed. 450 s rather than the default 600: by 900 s the network, trained on
    // the western fire (2.5 times faster), has grown the eastern belief so far beyond the
    // true front that the UAV circles the predicted line without finding fire.
    let mut cfg = Config::default();
    cfg.cost.relocate_after_s = 450.0;
    let after = 300 + cfg.cost.relocate_after_s as u32;
    let mut f = Flight::over(two_fires, &[on_west], cfg);
    let (seen, modes) = first_sight_of_east(&mut f, 0, 2000);
    let first_relocate =
        modes.iter().position(|m| *m == Mode::Relocate).expect("never relocated") as u32 + 300;
    let mut counts = std::collections::BTreeMap::new();
    for m in &modes[(first_relocate - 300) as usize..] {
        *counts.entry(format!("{m:?}")).or_insert(0) += 1;
    }
    println!(
        "relocating from {first_relocate} s, eastern fire in view at {seen:?} s; modes after {counts:?}; at {:?}",
        f.states[0]
    );
    assert!((after..=after + 5).contains(&first_relocate), "relocated at {first_relocate} s");
    // 2.5 km at ≤ 26 m/s, the footprint reaching ~180 m ahead: at least ~90 s on the way.
    assert!(seen.is_some_and(|t| t > first_relocate + 40 && t < first_relocate + 400), "{seen:?}");
}

#[test]
fn of_two_uavs_only_the_one_nearer_the_unseen_zone_relocates() {
    let west = State { position: Vec2::new(2500.0, 3000.0), speed_m_s: 18.0, heading_rad: 1.5 };
    let east = State { position: Vec2::new(3500.0, 3000.0), speed_m_s: 18.0, heading_rad: -1.5 };
    let mut cfg = Config::default();
    cfg.cost.relocate_after_s = 450.0;
    let mut f = Flight::over(two_fires, &[west, east], cfg);
    let mut relocating = [0u32; 2];
    for t in 300..900 {
        let outs = f.tick(t as f32, |_, _| {});
        for (k, out) in outs.iter().enumerate() {
            relocating[k] += u32::from(out.report.mode == Mode::Relocate);
        }
        if relocating.iter().sum::<u32>() > 0 {
            // On the first relocating tick, exactly one UAV relocates: the one nearer the east.
            let d: Vec<f32> =
                f.states.iter().map(|s| s.position.distance(Vec2::new(6000.0, 3000.0))).collect();
            let nearer = if d[0] < d[1] { 0 } else { 1 };
            assert_eq!(relocating[1 - nearer], 0, "both relocated at {t} s (distances {d:?})");
            assert_eq!(relocating[nearer], 1);
            return;
        }
    }
    panic!("nobody relocated by 900 s");
}

/// Found by fuzzing (`tracker_step`): a finite but absurd position (3e38 m) or heading (1e30
/// rad) was flown, and the reflex's one-step plan from it was not finite. Positions beyond
/// `MAX_COORDINATE_M` and headings beyond `MAX_HEADING_RAD` are refused like non-finite
/// ones, and the tracker is unchanged.
#[test]
fn positions_beyond_the_coordinate_range_are_refused() {
    use firetrack_core::cost::{MAX_OBSTACLE_VERTICES, Obstacle};
    use firetrack_core::tracker::MAX_COORDINATE_M;
    let start = State { position: Vec2::new(3000.0, 4000.0), speed_m_s: 18.0, heading_rad: 0.0 };
    let mut a = Flight::new(&[start]);
    let mut b = Flight::new(&[start]);
    for t in 300..305 {
        a.tick(t as f32, |_, _| {});
        b.tick(t as f32, |_, _| {});
    }
    let far = 2.0 * MAX_COORDINATE_M;
    let input = |state: State| TickInput {
        now_s: 305.0,
        state,
        camera: Some(CameraFrame { seen: &[], obstacles: &[], ground: Ground::Unburned }),
        messages: &[],
        initial_front: None,
    };
    let state = b.states[0];
    let huge = State { position: Vec2::new(3.0e38, 4000.0), ..state };
    assert_eq!(b.trackers[0].step(&input(huge)).err(), Some(Error::State));
    let beyond = State { position: Vec2::new(3000.0, -far), ..state };
    assert_eq!(b.trackers[0].step(&input(beyond)).err(), Some(Error::State));
    // Found next: a heading of 1e30 rad, where sin_cos gives nonsense.
    let spun = State { heading_rad: 1.0e30, ..state };
    assert_eq!(b.trackers[0].step(&input(spun)).err(), Some(Error::State));
    let points = [Vec2::new(3000.0, 4000.0), Vec2::new(far, 4000.0)];
    let lines = [Line { points: &points, closed: false }];
    assert_eq!(
        b.trackers[0]
            .step(&TickInput {
                camera: Some(CameraFrame { seen: &lines, obstacles: &[], ground: Ground::Unburned }),
                ..input(state)
            })
            .err(),
        Some(Error::Observation)
    );
    let mut ob = Obstacle { vertices: [Vec2::new(3000.0, 4000.0); MAX_OBSTACLE_VERTICES], len: 3 };
    ob.vertices[1] = Vec2::new(1.0e30, 4000.0);
    let obstacles = [ob];
    assert_eq!(
        b.trackers[0]
            .step(&TickInput {
                camera: Some(CameraFrame { seen: &[], obstacles: &obstacles, ground: Ground::Unburned }),
                ..input(state)
            })
            .err(),
        Some(Error::Obstacle)
    );
    let ring = [Vec2::new(0.0, 0.0), Vec2::new(far, 0.0), Vec2::new(0.0, 10.0)];
    let front: [&[Vec2]; 1] = [&ring];
    let with_front = TickInput { initial_front: Some(&front), ..input(state) };
    assert_eq!(b.trackers[0].step(&with_front).err(), Some(Error::Observation));
    for t in 305..315 {
        let (oa, ob) = (a.tick(t as f32, |_, _| {}), b.tick(t as f32, |_, _| {}));
        assert_eq!(oa[0].message, ob[0].message, "t = {t}");
    }
}

/// A teammate's message stamped at the end of the millisecond clock (`u32::MAX`, reached
/// after 49.7 days or by a time of 1e30 s) must not overflow the freshness test.
#[test]
fn a_message_at_the_end_of_the_millisecond_clock_does_not_overflow() {
    let state = State { position: Vec2::new(3000.0, 4000.0), speed_m_s: 18.0, heading_rad: 0.0 };
    let mut tracker: Box<Tracker> =
        Box::new(Tracker::new(&Config::default(), &key(), Member { id: 0, team_size: 2 }, 1).unwrap());
    let mut message = Message::new(1, 1, u32::MAX - 10, state);
    let points = [Vec2::new(3000.0, 4050.0), Vec2::new(3010.0, 4050.0)];
    assert!(message.push_line(&points, false));
    let messages = [message.encode(&key())];
    let input = TickInput {
        now_s: 1.0e30,
        state,
        camera: Some(CameraFrame { seen: &[], obstacles: &[], ground: Ground::Unburned }),
        messages: &messages,
        initial_front: None,
    };
    let out = tracker.step(&input).expect("a valid tick");
    assert_eq!(out.report.link.accepted, 1);
}
