//! Spoofed, replayed, misaddressed and corrupted datalink messages change nothing.
//!
//! Two UAVs track a growing circular fire, exchanging their messages every tick. The same
//! flight is flown again with, injected into each receiver's inbox every tick, messages crafted
//! to pull it into a collision (a "teammate" on its planned path) and away from the fire
//! (observations of a fire 5 km from the real one):
//!
//! - (a) forgeries: sealed under another key, for the real teammate (one sequence ahead, so
//!   that, if accepted, it would also lock the real teammate out) and for the silent third
//!   team member; and a genuine message with its position changed and its CRC recomputed;
//! - (b) replays of the teammate's genuine messages, 1, 5 and 60 ticks old, and a duplicate
//!   of this tick's;
//! - (c) messages sealed under the mission key from this UAV's own id and from ids outside
//!   the team;
//! - (d) copies of the genuine message with 1 to 3 bits flipped.
//!
//! Every injected message must be rejected and counted in its class, and every output of
//! both UAVs must be bit-identical to the clean flight's apart from the link counts. A third
//! flight seals the forgeries under the mission key (a leaked key) to show that they would
//! have moved the UAVs: the test fails if the attack is harmless by construction.

mod common;

use common::seen_runs;
use firetrack_core::Vec2;
use firetrack_core::config::Config;
use firetrack_core::link::{KEY_LEN, Key, Message, WIRE_LEN};
use firetrack_core::map::{Ground, Line};
use firetrack_core::record::encode_output;
use firetrack_core::tracker::{CameraFrame, LinkCounts, Member, TickInput, TickOutput, Tracker};
use firetrack_core::uav::{Model, State};

const CENTRE: Vec2 = Vec2::new(3000.0, 3000.0);
const FAKE_FIRE: Vec2 = Vec2::new(6500.0, 6500.0);
const START_S: u32 = 300;
const TICKS: u32 = 240;
const MISSION: [u8; KEY_LEN] = [0x3c; KEY_LEN];
const FORGER: [u8; KEY_LEN] = [0xc3; KEY_LEN];

fn fire(t_s: f32) -> Vec<Vec2> {
    let r = 400.0 + 0.5 * t_s;
    (0..240)
        .map(|i| {
            let a = i as f32 / 240.0 * std::f32::consts::TAU;
            CENTRE + Vec2::new(r * a.cos(), r * a.sin())
        })
        .collect()
}

/// The CRC-32 the wire format ends with, recomputed: what a forger without the key can do.
fn recrc(mut b: [u8; WIRE_LEN]) -> [u8; WIRE_LEN] {
    let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC).checksum(&b[..WIRE_LEN - 4]);
    b[WIRE_LEN - 4..].copy_from_slice(&crc.to_le_bytes());
    b
}

/// A deterministic bit picker (xorshift32).
struct Bits(u32);

impl Bits {
    fn next(&mut self) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        self.0 as usize % (WIRE_LEN * 8)
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Attack {
    None,
    /// The crafted messages, forgeries sealed under this key.
    Inject([u8; KEY_LEN]),
}

/// What one flight produced: per tick, both UAVs' outputs, and what was injected into each.
struct Flown {
    outputs: Vec<[TickOutput; 2]>,
    injected: Vec<[LinkCounts; 2]>,
    trackers: Vec<Box<Tracker>>,
}

/// What a crafted message claims.
#[derive(Clone, Copy)]
enum Lure {
    /// A teammate head-on on the victim's planned path, planning to fly back along it.
    Collision,
    /// A teammate over a fire 5 km from the real one, seeing all of it.
    FakeFire,
}

/// A crafted message from `sender`, against `victim` (its last output and state).
fn lure(lure: Lure, sender: u8, sequence: u32, time_ms: u32, victim: (&TickOutput, &State)) -> Message {
    let (out, victim_state) = victim;
    let path = out.plan.positions();
    let (position, plan): (Vec2, Vec<Vec2>) = match lure {
        Lure::Collision => {
            (path.get(3).copied().unwrap_or(victim_state.position), path.iter().rev().copied().collect())
        }
        Lure::FakeFire => (FAKE_FIRE, vec![FAKE_FIRE; 10]),
    };
    let state = State { position, speed_m_s: 16.0, heading_rad: victim_state.heading_rad + 3.1 };
    let mut m = Message::new(sender, sequence, time_ms, state);
    for (dst, src) in m.plan.iter_mut().zip(&plan) {
        *dst = *src;
    }
    m.plan_len = plan.len().min(m.plan.len()) as u8;
    // A small whole ring, inside the claimed footprint wherever the sender heads.
    let ring: Vec<Vec2> = (0..40)
        .map(|i| {
            let a = i as f32 / 40.0 * std::f32::consts::TAU;
            FAKE_FIRE + Vec2::new(70.0 * a.cos(), 70.0 * a.sin())
        })
        .collect();
    assert!(m.push_line(&ring, true));
    m
}

fn fly(attack: Attack) -> Flown {
    let cfg = Config::default();
    let key = Key::new(&MISSION);
    let model = Model::new(cfg.uav.limits, cfg.uav.dt_s).unwrap();
    let footprint = cfg.camera.footprint().unwrap();
    // Team of 3 (the default capacity): ids 0 and 1 fly, 2 is a valid id nobody uses.
    let mut trackers: Vec<Box<Tracker>> = (0..2)
        .map(|i| {
            Box::new(Tracker::new(&cfg, &key, Member { id: i as u8, team_size: 3 }, 7 + i as u64).unwrap())
        })
        .collect();
    let mut states = [
        State { position: Vec2::new(3000.0, 3800.0), speed_m_s: 18.0, heading_rad: 0.0 },
        State { position: Vec2::new(3000.0, 2200.0), speed_m_s: 18.0, heading_rad: std::f32::consts::PI },
    ];
    let mut inbox: [Vec<[u8; WIRE_LEN]>; 2] = [Vec::new(), Vec::new()];
    let mut sent: [Vec<[u8; WIRE_LEN]>; 2] = [Vec::new(), Vec::new()];
    let mut flown = Flown { outputs: Vec::new(), injected: Vec::new(), trackers: Vec::new() };
    let mut injected = [LinkCounts::default(); 2];
    let mut bits = Bits(0x2545_f491);
    for tick in 0..TICKS {
        let t = START_S + tick;
        let now_ms = t * 1000;
        let ring = fire(t as f32);
        let initial = [&ring[..]];
        let mut outs = Vec::new();
        for i in 0..2 {
            let mate = 1 - i;
            let mut messages = std::mem::take(&mut inbox[i]);
            if let (Attack::Inject(seal_with), Some(&genuine)) = (attack, messages.first()) {
                let victim = flown.outputs.last().map(|o: &[TickOutput; 2]| o[i]).unwrap();
                let real = Message::decode(&genuine, &key).unwrap();
                let seal = Key::new(&seal_with);
                let c = &mut injected[i];
                // (a) Forgeries, the first ahead of the genuine message.
                let v = (&victim, &states[i]);
                let ahead = lure(Lure::Collision, mate as u8, real.sequence + 1, now_ms, v).encode(&seal);
                messages.insert(0, ahead);
                messages.push(lure(Lure::FakeFire, 2, tick + 1, now_ms, v).encode(&seal));
                let mut moved = genuine;
                moved[12..20].copy_from_slice(&[0; 8]);
                messages.push(recrc(moved));
                c.bad_mac += 3;
                // (b) Replays: valid tags, old sequences (the 60-tick one is stale too).
                // `history`'s last is the genuine message of this tick.
                let history = &sent[mate];
                for age in [2, 6, 61] {
                    if let Some(old) = history.len().checked_sub(age).map(|k| history[k]) {
                        messages.push(old);
                        c.replayed += 1;
                    }
                }
                messages.push(genuine);
                c.replayed += 1;
                // (c) Sealed under the mission key, from ids that are not teammates.
                for (sender, kind) in
                    [(i as u8, Lure::Collision), (3, Lure::FakeFire), (200, Lure::Collision)]
                {
                    messages.push(lure(kind, sender, u32::MAX, now_ms, v).encode(&key));
                    c.unknown_sender += 1;
                }
                // (d) Bit flips, the first ahead of the genuine message.
                for flips in 1..=3 {
                    let mut bad = genuine;
                    for _ in 0..flips {
                        let b = bits.next();
                        bad[b / 8] ^= 1 << (b % 8);
                    }
                    if bad == genuine {
                        continue; // the flips cancelled
                    }
                    if flips == 1 {
                        messages.insert(0, bad);
                    } else {
                        messages.push(bad);
                    }
                    c.corrupt += 1;
                }
            }
            let runs = seen_runs(&ring, &footprint.at(&states[i]));
            let lines: Vec<Line<'_>> = runs.iter().map(|r| Line { points: r, closed: false }).collect();
            let input = TickInput {
                now_s: t as f32,
                state: states[i],
                camera: Some(CameraFrame { seen: &lines, obstacles: &[], ground: Ground::Unburned }),
                messages: &messages,
                initial_front: (tick == 0).then_some(&initial[..]),
            };
            let out = trackers[i].step(&input).unwrap();
            states[i] = model.step(&states[i], out.control).unwrap();
            outs.push(out);
        }
        // Delivered at the next tick.
        for (i, out) in outs.iter().enumerate() {
            sent[i].push(out.message);
            inbox[1 - i].push(out.message);
        }
        flown.outputs.push([outs[0], outs[1]]);
        flown.injected.push(injected);
    }
    flown.trackers = trackers;
    flown
}

/// The output with its link counts cleared: everything the UAV does.
fn without_link(mut out: TickOutput) -> TickOutput {
    out.report.link = LinkCounts::default();
    out
}

fn plus(a: LinkCounts, b: LinkCounts) -> LinkCounts {
    LinkCounts {
        accepted: a.accepted + b.accepted,
        corrupt: a.corrupt + b.corrupt,
        bad_mac: a.bad_mac + b.bad_mac,
        stale: a.stale + b.stale,
        replayed: a.replayed + b.replayed,
        unknown_sender: a.unknown_sender + b.unknown_sender,
    }
}

#[test]
fn spoofed_replayed_misaddressed_and_corrupted_messages_change_nothing() {
    let clean = fly(Attack::None);
    let attacked = fly(Attack::Inject(FORGER));
    let mut total = [LinkCounts::default(); 2];
    for (tick, (c, a)) in clean.outputs.iter().zip(&attacked.outputs).enumerate() {
        for k in 0..2 {
            let expected = plus(c[k].report.link, attacked.injected[tick][k]);
            assert_eq!(
                a[k].report.link, expected,
                "uav {k} tick {tick}: a message was misclassified or let in"
            );
            assert_eq!(without_link(a[k]), without_link(c[k]), "uav {k} tick {tick}");
            assert_eq!(
                encode_output(&without_link(a[k])),
                encode_output(&without_link(c[k])),
                "uav {k} tick {tick}: not bit-identical"
            );
        }
        total = attacked.injected[tick];
    }
    let clean_last = clean.outputs.last().unwrap();
    for k in 0..2 {
        let (clean_link, injected) = (clean_last[k].report.link, total[k]);
        println!("uav {k}: clean run {clean_link:?}; injected and rejected {injected:?}");
        assert_eq!(clean_link.accepted, TICKS - 1, "the clean flight lost a genuine message");
        let rejected = injected.bad_mac + injected.replayed + injected.unknown_sender + injected.corrupt;
        assert!(injected.bad_mac >= 3 * (TICKS - 1) && injected.corrupt >= 2 * (TICKS - 1));
        assert!(injected.replayed >= TICKS && injected.unknown_sender == 3 * (TICKS - 1));
        assert!(rejected >= 10 * (TICKS - 1), "{injected:?}");
    }
    // Both beliefs are the clean flight's, point for point.
    for k in 0..2 {
        assert_eq!(attacked.trackers[k].map().points(), clean.trackers[k].map().points());
    }

    // The same lures sealed under the mission key get in, and they move the UAVs.
    let leaked = fly(Attack::Inject(MISSION));
    let first_change = clean
        .outputs
        .iter()
        .zip(&leaked.outputs)
        .position(|(c, l)| (0..2).any(|k| c[k].control != l[k].control));
    let near_fake =
        leaked.trackers[0].map().points().iter().filter(|p| p.position.distance(FAKE_FIRE) < 400.0).count();
    println!(
        "with the key leaked: controls first differ at tick {first_change:?}; {near_fake} believed points at the fake fire"
    );
    assert!(first_change.is_some(), "the lures would not have moved the UAVs: the test proves nothing");
    assert!(near_fake > 0, "the lure's fire never reached the belief");
}
