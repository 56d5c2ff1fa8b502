use super::*;
use crate::link::{KEY_LEN, Key};

const KEY: [u8; KEY_LEN] = [0x11; KEY_LEN];

fn mate(sender: u8, sequence: u32, time_ms: u32) -> Message {
    let state = State { position: Vec2::new(1000.0, 1000.0), speed_m_s: 16.0, heading_rad: 0.0 };
    Message::new(sender, sequence, time_ms, state)
}

/// `n` points counter-clockwise on the circle of `radius_m` around `centre`.
fn circle(centre: Vec2, radius_m: f32, n: usize) -> Vec<Vec2> {
    (0..n)
        .map(|k| {
            let a = k as f32 * core::f32::consts::TAU / n as f32;
            centre + Vec2::new(libm::cosf(a), libm::sinf(a)) * radius_m
        })
        .collect()
}

/// One tick at `t_s` receiving `messages`; the link counts after it.
fn tick(tracker: &mut Tracker<64, 3>, t_s: f32, messages: &[[u8; WIRE_LEN]]) -> LinkCounts {
    let input = TickInput {
        now_s: t_s,
        state: State { position: Vec2::new(3000.0, 3000.0), speed_m_s: 18.0, heading_rad: 0.0 },
        camera: Some(CameraFrame::CLEAR),
        messages,
        initial_front: None,
    };
    tracker.step(&input).unwrap().report.link
}

#[test]
fn each_rejection_is_counted_in_its_class_and_only_acceptance_moves_the_window() {
    let key = Key::new(&KEY);
    let forger = Key::new(&[0x12; KEY_LEN]);
    let mut tr =
        Box::new(Tracker::<64, 3>::new(&Config::default(), &key, Member { id: 0, team_size: 3 }, 1).unwrap());
    let expect = |accepted, corrupt, bad_mac, stale, replayed, unknown_sender| LinkCounts {
        accepted,
        corrupt,
        bad_mac,
        stale,
        replayed,
        unknown_sender,
    };
    let genuine = mate(1, 5, 300_000).encode(&key);
    assert_eq!(tick(&mut tr, 300.0, &[genuine]), expect(1, 0, 0, 0, 0, 0));
    // The same bytes again: a valid tag, an old sequence.
    assert_eq!(tick(&mut tr, 301.0, &[genuine]), expect(1, 0, 0, 0, 1, 0));
    // A forgery far ahead in sequence: dropped, and the window stays at 5, so the real
    // teammate's next message still gets through.
    let forged = mate(1, u32::MAX, 302_000).encode(&forger);
    assert_eq!(tick(&mut tr, 302.0, &[forged]), expect(1, 0, 1, 0, 1, 0));
    assert_eq!(tick(&mut tr, 303.0, &[mate(1, 6, 303_000).encode(&key)]), expect(2, 0, 1, 0, 1, 0));
    // This UAV's own id, and ids beyond the team of 3, sealed under the right key.
    let own = mate(0, 7, 304_000).encode(&key);
    let beyond = [mate(3, 7, 304_000).encode(&key), mate(255, 7, 304_000).encode(&key)];
    assert_eq!(tick(&mut tr, 304.0, &[own, beyond[0], beyond[1]]), expect(2, 0, 1, 0, 1, 3));
    // Before the window in time (though newer in sequence): a replay. From a sender with
    // no window yet, too old, and from too far in the future: stale.
    let before = mate(1, 7, 302_000).encode(&key);
    let old = mate(2, 1, 299_000).encode(&key);
    let future = mate(2, 1, 307_000).encode(&key);
    assert_eq!(tick(&mut tr, 305.0, &[before, old, future]), expect(2, 0, 1, 2, 2, 3));
    // A bit flipped in transit.
    let mut flipped = mate(2, 2, 306_000).encode(&key);
    flipped[100] ^= 0x04;
    assert_eq!(tick(&mut tr, 306.0, &[flipped]), expect(2, 1, 1, 2, 2, 3));
    // The stale and corrupt ones moved nothing: sequence 7 from UAV 1 and 2 from UAV 2
    // are still new.
    let next = [mate(1, 7, 307_000).encode(&key), mate(2, 2, 307_000).encode(&key)];
    assert_eq!(tick(&mut tr, 307.0, &next), expect(4, 1, 1, 2, 2, 3));
}

#[test]
fn a_teammate_that_restarts_is_heard_at_once_and_its_old_messages_are_not() {
    let key = Key::new(&KEY);
    let mut tr =
        Box::new(Tracker::<64, 3>::new(&Config::default(), &key, Member { id: 0, team_size: 3 }, 1).unwrap());
    let before = mate(1, 500, 300_000).encode(&key);
    assert_eq!(tick(&mut tr, 300.0, &[before]).accepted, 1);
    // Restarted: its sequence begins at 1 again, its mission clock runs on.
    let counts = tick(&mut tr, 301.0, &[mate(1, 1, 301_000).encode(&key)]);
    assert_eq!((counts.accepted, counts.replayed), (2, 0));
    // What it sent before the restart, replayed: older than the window.
    let counts = tick(&mut tr, 302.0, &[before, mate(1, 501, 300_500).encode(&key)]);
    assert_eq!((counts.accepted, counts.replayed), (2, 2));
    // The same time twice: only a higher sequence is new.
    let again = [
        mate(1, 2, 302_000).encode(&key),
        mate(1, 2, 302_000).encode(&key),
        mate(1, 3, 302_000).encode(&key),
    ];
    let counts = tick(&mut tr, 302.5, &again);
    assert_eq!((counts.accepted, counts.replayed), (4, 3));
}

#[test]
fn the_team_is_the_missions_size_not_the_trackers_capacity() {
    let key = Key::new(&KEY);
    let cfg = Config::default();
    // Capacity 3, a mission of 2: id 2 is as unknown as id 7, though sealed under the key.
    let mut tr = Box::new(Tracker::<64, 3>::new(&cfg, &key, Member { id: 0, team_size: 2 }, 1).unwrap());
    let counts = tick(&mut tr, 300.0, &[mate(1, 1, 300_000).encode(&key), mate(2, 1, 300_000).encode(&key)]);
    assert_eq!((counts.accepted, counts.unknown_sender), (1, 1));
    let refused = |id, team_size| Tracker::<64, 3>::new(&cfg, &key, Member { id, team_size }, 1).err();
    let field = |e: Option<crate::Error>| match e {
        Some(crate::Error::Config(c)) => c.field,
        other => panic!("{other:?}"),
    };
    assert_eq!(field(refused(0, 0)), "team size");
    assert_eq!(field(refused(0, 4)), "team size");
    assert_eq!(field(refused(2, 2)), "team id");
}

#[test]
fn the_report_shows_each_advance_and_the_lines_the_broadcast_could_not_carry() {
    let key = Key::new(&KEY);
    let cfg = Config::default();
    let mut tr = Box::new(Tracker::<256, 3>::new(&cfg, &key, Member { id: 0, team_size: 2 }, 1).unwrap());
    let centre = Vec2::new(3000.0, 3000.0);
    let ring = circle(centre, 600.0, 40);
    let state = State { position: centre, speed_m_s: 18.0, heading_rad: 0.0 };
    // Ten short pieces of line across the footprint, two more than a message carries.
    let pieces: Vec<[Vec2; 2]> = (0..10)
        .map(|k| {
            let x = 2930.0 + 15.0 * k as f32;
            [Vec2::new(x, 2900.0), Vec2::new(x, 2910.0)]
        })
        .collect();
    let seen: Vec<Line<'_>> = pieces.iter().map(|p| Line { points: p, closed: false }).collect();
    let mut advances = 0;
    for t in 300..=325 {
        let front = [&ring[..]];
        let input = TickInput {
            now_s: t as f32,
            state,
            camera: Some(CameraFrame {
                seen: if t == 301 { &seen } else { &[] },
                obstacles: &[],
                ground: Ground::Unburned,
            }),
            messages: &[],
            initial_front: (t == 300).then_some(&front[..]),
        };
        let out = tr.step(&input).unwrap();
        let r = out.report;
        assert_eq!(r.lines_not_broadcast, if t == 301 { 2 } else { 0 }, "t = {t}");
        if t == 301 {
            let msg = Message::decode(&out.message, &key).unwrap();
            assert_eq!(msg.lines().count(), link::OBS_LINES);
        }
        if let Some(a) = r.advance {
            advances += 1;
            assert_eq!(a.rings_merged, 0);
        }
    }
    // Every Δk (10 s) over 26 ticks: two or three advances, none on the other ticks.
    assert!((2..=3).contains(&advances), "{advances} advances");
}

#[test]
fn a_frame_without_fire_clears_the_belief_under_the_footprint_and_a_dropout_leaves_it() {
    let key = Key::new(&KEY);
    let cfg = Config::default();
    let fp = cfg.camera.footprint().unwrap();
    let mut tr = Box::new(Tracker::<256, 3>::new(&cfg, &key, Member { id: 0, team_size: 2 }, 1).unwrap());
    let centre = Vec2::new(3000.0, 3000.0);
    let ring = circle(centre, 600.0, 60);
    // Over the ring's east side, heading north; the teammate over its west side.
    let own = State {
        position: Vec2::new(3600.0, 3000.0),
        speed_m_s: 18.0,
        heading_rad: core::f32::consts::FRAC_PI_2,
    };
    let mate_state = State { position: Vec2::new(2400.0, 3000.0), ..own };
    let (own_view, mate_view) = (fp.at(&own), fp.at(&mate_state));
    let under = |tr: &Tracker<256, 3>, view: &View| {
        tr.map().points().iter().filter(|p| view.contains(p.position)).count()
    };
    let front = [&ring[..]];
    let step = |tr: &mut Tracker<256, 3>, t: f32, camera, messages: &[[u8; WIRE_LEN]]| {
        let input = TickInput {
            now_s: t,
            state: own,
            camera,
            messages,
            initial_front: (t == 300.0).then_some(&front[..]),
        };
        tr.step(&input).unwrap();
    };
    step(&mut tr, 300.0, None, &[]);
    let (own_before, mate_before) = (under(&tr, &own_view), under(&tr, &mate_view));
    assert!(own_before >= 5 && mate_before >= 5, "{own_before} {mate_before}");
    // A dropout says nothing: the belief stays, and so does the teammate's.
    let mut silent = mate(1, 1, 301_000);
    silent.state = mate_state;
    step(&mut tr, 301.0, None, &[silent.encode(&key)]);
    assert_eq!((under(&tr, &own_view), under(&tr, &mate_view)), (own_before, mate_before));
    // A clear frame of its own: no belief point left under its footprint.
    step(&mut tr, 302.0, Some(CameraFrame::CLEAR), &[]);
    assert_eq!(under(&tr, &own_view), 0);
    assert_eq!(under(&tr, &mate_view), mate_before);
    // The teammate's clear frame over burned ground, over the datalink: none left under the
    // teammate's footprint, and the line runs round its far side (the footprint is burned).
    let mut clear = mate(1, 2, 303_000);
    clear.state = mate_state;
    clear.camera_frame = true;
    clear.ground = Ground::Burned;
    step(&mut tr, 303.0, None, &[clear.encode(&key)]);
    assert_eq!(under(&tr, &mate_view), 0);
    let points = tr.map().points();
    let edges = points.iter().zip(points.iter().cycle().skip(1)).map(|(a, b)| (a.position, b.position));
    assert!(mate_view.corners().iter().all(|c| crate::geometry::encloses(edges.clone(), *c)));
    assert!(tr.map().len() >= 60 - own_before - mate_before, "the rest of the ring stays");
}
/// A square of half side `half_m` about `centre`, counter-clockwise.
fn square(centre: Vec2, half_m: f32) -> Obstacle {
    let mut ob = Obstacle { vertices: [Vec2::ZERO; cost::MAX_OBSTACLE_VERTICES], len: 4 };
    for (v, (dx, dy)) in ob.vertices.iter_mut().zip([(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]) {
        *v = centre + Vec2::new(dx, dy) * half_m;
    }
    ob
}

/// With nothing believed, a UAV flies the search spiral about the mission area's centre:
/// it stays inside the area and widens lap by lap, where straight and level left it.
#[test]
fn an_empty_map_flies_a_widening_search_inside_the_area() {
    let mut tr = tracker();
    let cfg = Config::default();
    let model = Model::new(cfg.uav.limits, cfg.uav.dt_s).unwrap();
    let centre = Vec2::new(0.5 * cfg.map.width_m, 0.5 * cfg.map.height_m);
    let mut state = State { position: Vec2::new(4000.0, 2500.0), speed_m_s: 14.0, heading_rad: 2.0 };
    let (mut first_lap_max, mut farthest) = (0.0f32, 0.0f32);
    for k in 0..3600 {
        let input = TickInput {
            now_s: 300.0 + k as f32,
            state,
            camera: Some(CameraFrame::CLEAR),
            messages: &[],
            initial_front: None,
        };
        let out = tr.step(&input).unwrap();
        assert_eq!(out.report.mode, Mode::Hold, "tick {k}");
        assert!(model.limits().admits(out.control), "{:?}", out.control);
        state = model.propagate(&state, out.control);
        let r = state.position.distance(centre);
        farthest = farthest.max(r);
        if k == 600 {
            first_lap_max = farthest;
        }
        if k == 2000 {
            let swept = tr.search.map_or(0.0, |s| s.swept_rad);
            assert!(swept > core::f32::consts::TAU, "{swept} rad in 2000 s");
        }
        assert!(r < 0.5 * cfg.map.width_m.min(cfg.map.height_m), "left the area at tick {k}: {state:?}");
    }
    assert_eq!(tr.search.map(|s| s.centre), Some(centre));
    assert!(farthest > first_lap_max + 0.5 * tr.footprint.across_track_m(), "{first_lap_max} → {farthest}");
    // A belief ends the search; one lost again searches about where it was.
    tr.last_belief_centre = Some(Vec2::new(1000.0, 1500.0));
    tr.search = None;
    let input = TickInput {
        now_s: 3900.0,
        state,
        camera: Some(CameraFrame::CLEAR),
        messages: &[],
        initial_front: None,
    };
    tr.step(&input).unwrap();
    assert_eq!(tr.search.map(|s| s.centre), Some(Vec2::new(1000.0, 1500.0)));
}

fn tracker() -> Box<Tracker<64, 3>> {
    let key = Key::new(&KEY);
    Box::new(Tracker::<64, 3>::new(&Config::default(), &key, Member { id: 0, team_size: 3 }, 1).unwrap())
}

#[test]
fn geofences_are_set_whole_or_not_at_all() {
    let mut tr = tracker();
    let fences = [square(Vec2::new(1000.0, 1000.0), 100.0), square(Vec2::new(5000.0, 1000.0), 200.0)];
    tr.set_geofences(&fences).unwrap();
    assert_eq!(tr.geofences(), &fences);
    let five = [fences[0]; MAX_GEOFENCES + 1];
    assert_eq!(tr.set_geofences(&five), Err(FenceError::TooMany));
    assert_eq!(tr.geofences(), &fences, "unchanged");
    let mut two = fences[0];
    two.len = 2;
    let mut nine = fences[0];
    nine.len = cost::MAX_OBSTACLE_VERTICES as u8 + 1;
    let mut nan = fences[0];
    nan.vertices[2].x = f32::NAN;
    let mut far = fences[0];
    far.vertices[1].y = 2.0 * MAX_COORDINATE_M;
    for bad in [two, nine, nan, far] {
        assert_eq!(tr.set_geofences(&[fences[1], bad]), Err(FenceError::Malformed), "{bad:?}");
        assert_eq!(tr.geofences(), &fences, "unchanged");
    }
    let counts = tick(&mut tr, 300.0, &[]);
    assert_eq!(counts, LinkCounts::default(), "set locally, not over the link");
    tr.set_geofences(&[]).unwrap();
    assert!(tr.geofences().is_empty());
}

#[test]
fn a_fence_message_replaces_the_fences_once_and_every_refusal_is_counted() {
    let key = Key::new(&KEY);
    let mut tr = tracker();
    let (a, b) = (square(Vec2::new(1000.0, 1000.0), 100.0), square(Vec2::new(5000.0, 1000.0), 200.0));
    let message = |sequence, fences: &[Obstacle], key: &Key| {
        let mut m = FenceMessage::new(sequence);
        for f in fences {
            m.push(*f).unwrap();
        }
        m.encode(key)
    };
    let first = message(5, &[a, b], &key);
    tr.receive_fences(&first).unwrap();
    assert_eq!(tr.geofences(), &[a, b]);
    let counts = |tr: &Tracker<64, 3>| {
        let l = tr.link;
        (l.accepted, l.corrupt, l.bad_mac, l.replayed)
    };
    assert_eq!(counts(&tr), (1, 0, 0, 0));
    // The same bytes again, and an older set: replays.
    assert_eq!(tr.receive_fences(&first), Err(FenceError::Replayed));
    assert_eq!(tr.receive_fences(&message(4, &[b], &key)), Err(FenceError::Replayed));
    // Another mission's key, far ahead in sequence: a forgery, and the window stays at 5.
    let forged = message(u32::MAX, &[], &Key::new(&[0x12; KEY_LEN]));
    assert_eq!(tr.receive_fences(&forged), Err(FenceError::Link(link::DecodeError::Mac)));
    // Damaged in transit; cut short; a teammate's broadcast offered as fences.
    let mut flipped = message(6, &[b], &key);
    flipped[40] ^= 0x10;
    assert_eq!(tr.receive_fences(&flipped), Err(FenceError::Link(link::DecodeError::Checksum)));
    assert_eq!(tr.receive_fences(&first[..100]), Err(FenceError::Link(link::DecodeError::Length)));
    let broadcast = mate(1, 7, 300_000).encode(&key);
    assert_eq!(tr.receive_fences(&broadcast), Err(FenceError::Link(link::DecodeError::Length)));
    // A key holder's fence beyond the tracker's range.
    let mut far = b;
    far.vertices[0].x = 2.0 * MAX_COORDINATE_M;
    assert_eq!(tr.receive_fences(&message(6, &[far], &key)), Err(FenceError::Malformed));
    assert_eq!(counts(&tr), (1, 4, 1, 2));
    assert_eq!(tr.geofences(), &[a, b], "no refusal changed the fences");
    // The window moved only on acceptance: sequence 6 is still new. An empty set clears.
    tr.receive_fences(&message(6, &[b], &key)).unwrap();
    assert_eq!(tr.geofences(), &[b]);
    tr.receive_fences(&message(7, &[], &key)).unwrap();
    assert!(tr.geofences().is_empty());
    assert_eq!(counts(&tr), (3, 4, 1, 2));
    // And a tick's report carries the counts.
    assert_eq!(tick(&mut tr, 300.0, &[]).accepted, 3);
}

#[test]
fn the_camera_never_forgets_nor_evicts_a_geofence() {
    let cfg = Config::default();
    let fp = cfg.camera.footprint().unwrap();
    let mut tr = tracker();
    let state = State { position: Vec2::new(3000.0, 3000.0), speed_m_s: 18.0, heading_rad: 0.0 };
    let view = fp.at(&state);
    let centre = view.corners().iter().fold(Vec2::ZERO, |s, c| s + *c) * 0.25;
    // A small fence wholly inside the footprint, and a camera obstacle beside it.
    let fence = square(centre, 10.0);
    tr.set_geofences(&[fence]).unwrap();
    let step = |tr: &mut Tracker<64, 3>, t: f32, obstacles: &[Obstacle]| {
        let input = TickInput {
            now_s: t,
            state,
            camera: Some(CameraFrame { seen: &[], obstacles, ground: Ground::Unburned }),
            messages: &[],
            initial_front: None,
        };
        tr.step(&input).unwrap().report
    };
    let seen = square(centre + Vec2::new(30.0, 0.0), 10.0);
    assert!(view.contains(seen.vertices[0]) && view.contains(fence.vertices[2]));
    let r = step(&mut tr, 300.0, &[seen, fence]);
    assert_eq!((r.obstacles, r.geofences), (1, 1), "the fence seen is not remembered twice");
    // The footprint covers both whole and the camera reports neither: the sighting goes.
    let r = step(&mut tr, 301.0, &[]);
    assert_eq!((r.obstacles, r.geofences), (0, 1));
    // More sightings than the memory holds (each frame reporting those before it too):
    // the oldest sighting goes, never the fence.
    let many: Vec<Obstacle> = (0..=MAX_REMEMBERED)
        .map(|k| square(centre + Vec2::new(-60.0 + 25.0 * k as f32, 40.0), 5.0))
        .collect();
    for k in 0..many.len() {
        let r = step(&mut tr, 302.0 + k as f32, &many[..=k]);
        assert_eq!(r.geofences, 1);
        assert_eq!(usize::from(r.obstacles), (k + 1).min(MAX_REMEMBERED));
        assert_eq!(r.obstacles_forgotten, u32::from(k == MAX_REMEMBERED), "the eviction is counted");
    }
    assert_eq!(tr.geofences(), &[fence]);
    assert_eq!(tr.obstacles.remembered(), &many[1..]);
}

/// Moves every point 100 m east per span.
struct East;

impl Forecast for East {
    fn span_s(&self) -> f32 {
        100.0
    }

    fn forecast(&self, _frame: &map::Frame, p: Vec2) -> Vec2 {
        p + Vec2::new(100.0, 0.0)
    }
}

#[test]
fn a_twin_builds_the_callers_forecast_once_an_advance_and_flies_it() {
    let mut tr = tracker();
    let ring = circle(Vec2::new(3000.0, 3000.0), 400.0, 40);
    let front: [&[Vec2]; 1] = [&ring];
    let state = State { position: Vec2::new(500.0, 500.0), speed_m_s: 18.0, heading_rad: 0.0 };
    let east_before = tr.map().points().iter().map(|p| p.position.x).fold(f32::NEG_INFINITY, f32::max);
    assert_eq!(east_before, f32::NEG_INFINITY, "the map starts empty");
    let mut builds = Vec::new();
    for t in 300..=325 {
        let input = TickInput {
            now_s: t as f32,
            state,
            camera: None,
            messages: &[],
            initial_front: (t == 300).then_some(&front[..]),
        };
        tr.step_forecast(
            &input,
            Some(|map: &Map<64>| {
                builds.push((t, map.len()));
                East
            }),
        )
        .unwrap();
    }
    // Δk = 10 s: the first advance at the first tick with a belief, then every 10 s; the map
    // handed over is the folded one.
    assert_eq!(builds.iter().map(|b| b.0).collect::<Vec<_>>(), [300, 310, 320]);
    assert!(builds.iter().all(|b| b.1 > 0));
    // Unseen, the east side moved east (the west side's move is inward: held).
    let east = tr.map().points().iter().map(|p| p.position.x).fold(f32::NEG_INFINITY, f32::max);
    assert!(east > 3400.0 + 15.0, "east-most point at {east} m");
    let west = tr.map().points().iter().map(|p| p.position.x).fold(f32::INFINITY, f32::min);
    assert!(west > 2600.0 - 1.0, "west-most point at {west} m");
}
