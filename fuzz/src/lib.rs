//! The bodies of firetrack's fuzz targets, one function per target, so that the replay test
//! (`tests/replay.rs`) runs the seed corpora and the fixed crashes through the same checks.
//!
//! Each body takes the fuzzer's bytes and panics only when a property fails: a reader's
//! error names the file and a line that exists, what a reader accepts survives its writer and
//! can be flown (every coordinate within the flight computer's range), a decoded message is exactly
//! what was sent, and `Tracker::step` returns a finite control within the limits or an error
//! that left the tracker unchanged.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use arbitrary::Unstructured;
use firetrack_core::Vec2;
use firetrack_core::config::{Config, Form, MAX_HORIZON, Work};
use firetrack_core::cost::{MAX_OBSTACLE_VERTICES, Obstacle};
use firetrack_core::link::{
    self, FENCE_WIRE_LEN, FenceMessage, KEY_LEN, Key, MAX_GEOFENCES, Message, OBS_LEN, OBS_LINES, PLAN_LEN, WIRE_LEN,
};
use firetrack_core::map::{Ground, Line};
use firetrack_core::tracker::{CameraFrame, MAX_COORDINATE_M, MAX_HEADING_RAD, Member, TickInput, TickOutput, Tracker};
use firetrack_core::uav::{Control, Limits, State};
use firetrack_sim::fire::{asc, fronts};
use firetrack_sim::scenario::{self, Overrides};
use firetrack_sim::sim::truth::{Source, Truth};

/// A target's body: the fuzzer's bytes in, a panic when a property fails.
pub type Body = fn(&[u8]);

/// The targets, by the names `cargo fuzz` knows them.
pub const TARGETS: [(&str, Body); 5] = [
    ("fronts_csv", fronts_csv),
    ("asc", asc),
    ("scenario_toml", scenario_toml),
    ("link_decode", link_decode),
    ("tracker_step", tracker_step),
];

/// Asserts that a reader's error names `file` and a line of `data` (or the one after its
/// last, for a file that ends too early), and that its message starts `FILE:LINE: `.
fn check_read_error(shown: &str, file: &str, line: usize, expected_file: &str, data: &[u8]) {
    assert_eq!(file, expected_file, "the error must name the file: {shown}");
    let lines = data.split(|&b| b == b'\n').count();
    assert!((1..=lines + 1).contains(&line), "line {line} of a {lines}-line file: {shown}");
    assert!(shown.starts_with(&format!("{expected_file}:{line}: ")), "{shown}");
}

/// True when `v` is finite once the flight computer holds it as `f32`.
fn fits_f32(v: f64) -> bool {
    (v as f32).is_finite()
}

/// True when the flight computer takes `v` as a coordinate ([`MAX_COORDINATE_M`]).
fn in_range(v: f64) -> bool {
    v.abs() <= f64::from(MAX_COORDINATE_M)
}

/// The fronts CSV reader on arbitrary bytes: an error names the file and a real line; an
/// accepted file holds frames in non-decreasing time of rings of at least 3 points, every
/// coordinate within the flight computer's range, writes back and reads back the same, and replays as the truth.
pub fn fronts_csv(data: &[u8]) {
    const NAME: &str = "fuzz.csv";
    let list = match fronts::read(data, NAME) {
        Err(e) => return check_read_error(&e.to_string(), &e.file, e.line, NAME, data),
        Ok(list) => list,
    };
    let mut previous = f64::NEG_INFINITY;
    for front in &list {
        assert!(front.t_s.is_finite() && front.t_s >= previous, "frame time {} after {previous}", front.t_s);
        previous = front.t_s;
        for ring in &front.rings {
            assert!(ring.len() >= 3, "a ring of {} points", ring.len());
            assert!(ring.points_m.iter().all(|&(x, y)| in_range(x) && in_range(y)), "{ring:?}");
        }
    }
    let mut text = Vec::new();
    fronts::write(&mut text, &list, fronts::Precision::Full).expect("the writer takes what the reader gave");
    assert_eq!(fronts::read(text.as_slice(), "written"), Ok(list.clone()), "write-read round trip");
    // A file of only the header is read as no fronts; the truth refuses it (`holds no frame`).
    let Ok(mut truth) = Truth::from_fronts(list) else { return };
    for t in [f64::NEG_INFINITY, 0.0, 0.5 * truth.horizon_s(), truth.horizon_s(), f64::INFINITY] {
        let (frame, _) = truth.at(t);
        assert!(frame.points.iter().all(|p| p.is_finite()), "a replayed frame point is not finite");
    }
}

/// The `.asc` reader on arbitrary bytes: an error names the file and a real line; an
/// accepted raster is consistent, writes back and reads back the same, and its contours
/// (the truth the cameras see) have finite `f32` points.
pub fn asc(data: &[u8]) {
    const NAME: &str = "fuzz.asc";
    let raster = match asc::parse(data, NAME) {
        Err(e) => return check_read_error(&e.to_string(), &e.file, e.line, NAME, data),
        Ok(r) => r,
    };
    assert!(raster.cols > 0 && raster.rows > 0 && raster.arrival_s.len() == raster.cols * raster.rows);
    assert!(raster.cell_m > 0.0 && fits_f32(raster.cell_m), "cell size {}", raster.cell_m);
    assert!(in_range(raster.origin_m.0) && in_range(raster.origin_m.1), "origin {:?}", raster.origin_m);
    let far = raster.centre(raster.cols - 1, raster.rows - 1);
    assert!(in_range(far.0) && in_range(far.1), "the grid reaches {far:?}");
    // Times stay `f64` on the host (a cell burning after the run never shows), so only
    // coordinates must fit the flight computer's `f32`.
    assert!(raster.arrival_s.iter().flatten().all(|t| t.is_finite() && *t >= 0.0));
    let mut text = Vec::new();
    asc::write(&mut text, &raster).expect("the writer takes what the reader gave");
    assert_eq!(asc::parse(&text, "written"), Ok(raster.clone()), "write-read round trip");
    let Some(last_s) = raster.last_arrival_s() else { return };
    let mut truth = Truth::from_raster(&raster, 10.0, None).expect("a raster that burns can be contoured");
    let first_s = raster.arrival_s.iter().flatten().copied().fold(f64::INFINITY, f64::min);
    for t in [first_s, 0.5 * (first_s + last_s), last_s] {
        let (frame, _) = truth.at(t);
        assert!(frame.points.iter().all(|p| p.is_finite()), "a contour point is not finite");
    }
}

/// A small fronts file (a square growing for 8000 s) that the resolved scenarios fly over:
/// the fuzzed text must not name fire files (it could name `/dev/zero`), and a built-in fire
/// takes seconds to generate.
fn fire_file() -> &'static Path {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("firetrack-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("fire.csv");
        let mut text = String::from("t_s,ring,x_m,y_m\n");
        for t in [0, 4000, 8000] {
            let r = 100.0 + 0.1 * f64::from(t);
            for (x, y) in [(-r, -r), (r, -r), (r, r), (-r, r)] {
                text.push_str(&format!("{t},0,{},{}\n", 3000.0 + x, 3000.0 + y));
            }
        }
        std::fs::write(&path, text).expect("temp fire file");
        path
    })
}

/// The scenario loader on arbitrary text: an error is one line naming the file; an accepted
/// file serialises and parses back to the same text; resolving it either fails with one line
/// or gives a run whose every start state, obstacle and time the flight computer accepts.
pub fn scenario_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let name = Path::new("fuzz.toml");
    let file = match scenario::parse(text, name) {
        Err(e) => {
            let e = e.to_string();
            assert!(e.starts_with("fuzz.toml") && !e.contains('\n'), "{e}");
            return;
        }
        Ok(f) => f,
    };
    let shown = scenario::to_toml(&file).expect("an accepted scenario serialises");
    let back = scenario::parse(&shown, name).expect("a serialised scenario parses");
    assert_eq!(scenario::to_toml(&back).ok().as_deref(), Some(shown.as_str()), "TOML round trip");

    let over = Overrides { source: Some(Source::Fronts(fire_file().to_path_buf())), ..Overrides::default() };
    let setup = match scenario::resolve(&file, Some(name), &over) {
        Err(e) => {
            let e = e.to_string();
            assert!(!e.is_empty() && !e.contains('\n'), "{e}");
            return;
        }
        Ok(r) => r.setup,
    };
    assert!(setup.flight.validate().is_ok() && setup.datalink.validate().is_ok());
    assert!(setup.start_s.is_finite() && setup.end_s.is_finite() && 0.0 <= setup.start_s);
    assert!(setup.start_s <= setup.end_s && fits_f32(setup.end_s));
    assert!(setup.sensor.validate().is_ok(), "{:?}", setup.sensor);
    let limits = setup.flight.uav.limits;
    for (k, u) in setup.uavs.iter().enumerate() {
        let s = u.start;
        let finite = s.position.is_finite() && s.speed_m_s.is_finite() && s.heading_rad.is_finite();
        let within = s.position.x.abs() <= MAX_COORDINATE_M
            && s.position.y.abs() <= MAX_COORDINATE_M
            && s.heading_rad.abs() <= MAX_HEADING_RAD;
        assert!(finite && within, "uav[{}] starts at {s:?}", k + 1);
        assert!((limits.speed_min_m_s..=limits.speed_max_m_s).contains(&s.speed_m_s));
        assert!(u.fail_at_s.is_none_or(f64::is_finite));
    }
    for (k, ob) in setup.obstacles.iter().enumerate() {
        assert!(ob.validate().is_ok());
        let polygon = ob.polygon();
        let n = usize::from(polygon.len);
        assert!((3..=MAX_OBSTACLE_VERTICES).contains(&n));
        let within = |v: &Vec2| v.x.abs() <= MAX_COORDINATE_M && v.y.abs() <= MAX_COORDINATE_M;
        assert!(polygon.vertices().iter().all(within), "obstacles[{}] as flown: {polygon:?}", k + 1);
    }
}

/// A float for a fuzzed input: mostly `lo + frac·(hi − lo)`, sometimes any bit pattern or an
/// edge value (NaN, ±∞, ±`f32::MAX`, subnormal, ±0).
fn float(u: &mut Unstructured<'_>, lo: f32, hi: f32) -> f32 {
    const EDGES: [f32; 9] =
        [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, f32::MAX, -f32::MAX, 1e-45, 0.0, -0.0, 1e30];
    match u.int_in_range(0u8..=63).unwrap_or(0) {
        0 => f32::from_bits(u.arbitrary().unwrap_or(0)),
        1 => EDGES[usize::from(u.int_in_range(0u8..=8).unwrap_or(0))],
        _ => {
            let frac = f32::from(u.arbitrary::<u16>().unwrap_or(0)) / f32::from(u16::MAX);
            lo + frac * (hi - lo)
        }
    }
}

fn point_near(u: &mut Unstructured<'_>, c: Vec2, spread_m: f32) -> Vec2 {
    Vec2::new(float(u, c.x - spread_m, c.x + spread_m), float(u, c.y - spread_m, c.y + spread_m))
}

/// Whether `decode` must accept `m`: the wire format's rules, written out independently.
fn well_formed(m: &Message) -> bool {
    let (plan, obs, lines) = (usize::from(m.plan_len), usize::from(m.observed_len), usize::from(m.lines_len));
    if plan > PLAN_LEN || obs > OBS_LEN || lines > OBS_LINES {
        return false;
    }
    let s = &m.state;
    let finite = s.position.is_finite() && s.speed_m_s.is_finite() && s.heading_rad.is_finite();
    let ends = &m.line_ends[..lines];
    finite
        && m.plan[..plan].iter().all(|p| p.is_finite())
        && m.observed[..obs].iter().all(|p| p.is_finite())
        && ends.windows(2).all(|w| w[0] < w[1])
        && ends.last().map_or(obs == 0, |&e| usize::from(e) == obs)
        && (m.camera_frame || lines == 0)
}

/// Checks what `decode` made of `bytes`: on success, every count within its capacity, every
/// valid number finite, the lines exactly the observed points, and the same bytes again when
/// encoded.
fn check_decoded(bytes: &[u8], decoded: &Result<Message, link::DecodeError>) {
    let Ok(m) = decoded else { return };
    assert!(well_formed(m), "decode accepted a malformed message: {m:?}");
    assert!(m.plan().len() <= PLAN_LEN && m.plan().iter().all(|p| p.is_finite()));
    let mut points = 0;
    for (line, _) in m.lines() {
        assert!(line.iter().all(|p| p.is_finite()));
        points += line.len();
    }
    assert_eq!(points, usize::from(m.observed_len), "the lines must cover the observed points");
    assert_eq!(m.lines().count(), usize::from(m.lines_len));
    assert_eq!(m.encode(&key()).as_slice(), bytes, "decode then encode must give the same bytes");
}

/// The mission key every target's messages are sealed under (published: not a secret).
const FUZZ_KEY: [u8; KEY_LEN] = *b"firetrack fuzz key: not a secret";
/// Another mission's key: what it seals must be refused.
const OTHER_KEY: [u8; KEY_LEN] = *b"another mission's key, not ours!";

fn key() -> Key {
    Key::new(&FUZZ_KEY)
}

/// The datalink decoders. Mode byte even: the rest decoded as raw bytes. Odd: a message built
/// from the bytes (lines pushed, then fields tampered with), sealed (under another mission's key
/// when the mode has bit 2), perhaps one bit flipped, decoded: accepted exactly when well
/// formed, sealed under our key and not flipped (CRC-32 catches every single-bit error), and
/// then bit for bit what was sent. Mode bit 3: the same for the ground station's fence message.
pub fn link_decode(data: &[u8]) {
    let Some((&mode, rest)) = data.split_first() else { return };
    if mode & 8 != 0 {
        fence_decode(mode, rest);
        return;
    }
    if mode & 1 == 0 {
        check_decoded(rest, &Message::decode(rest, &key()));
        return;
    }
    let u = &mut Unstructured::new(rest);
    let Ok(m) = message(u) else { return };
    let foreign = mode & 4 != 0;
    let mut wire = if foreign { m.encode(&Key::new(&OTHER_KEY)) } else { m.encode(&key()) };
    let flip: Option<u16> = u.arbitrary().ok().filter(|_| mode & 2 != 0);
    if let Some(bit) = flip {
        let bit = usize::from(bit) % (WIRE_LEN * 8);
        wire[bit / 8] ^= 1 << (bit % 8);
    }
    let decoded = Message::decode(&wire, &key());
    check_decoded(&wire, &decoded);
    match flip {
        Some(bit) => assert!(decoded.is_err(), "a flip of bit {bit} was accepted"),
        None if foreign => assert!(decoded.is_err(), "a message sealed under another key was accepted"),
        None => assert_eq!(decoded.is_ok(), well_formed(&m), "{decoded:?} for {m:?}"),
    }
}

/// Whether a fence message is what [`FenceMessage::decode`] may accept.
fn fences_well_formed(m: &FenceMessage) -> bool {
    usize::from(m.fences_len) <= MAX_GEOFENCES
        && m.fences().iter().all(|f| {
            (3..=MAX_OBSTACLE_VERTICES).contains(&usize::from(f.len)) && f.vertices().iter().all(|v| v.is_finite())
        })
}

/// [`link_decode`]'s fence half: raw bytes (mode even), or a fence message built, sealed,
/// perhaps flipped and decoded.
fn fence_decode(mode: u8, rest: &[u8]) {
    let check = |bytes: &[u8], decoded: &Result<FenceMessage, link::DecodeError>| {
        let Ok(m) = decoded else { return };
        assert!(fences_well_formed(m), "decode accepted a malformed fence message: {m:?}");
        assert_eq!(m.encode(&key()).as_slice(), bytes, "decode then encode must give the same bytes");
    };
    if mode & 1 == 0 {
        check(rest, &FenceMessage::decode(rest, &key()));
        return;
    }
    let u = &mut Unstructured::new(rest);
    let Ok(m) = fence_message(u) else { return };
    let foreign = mode & 4 != 0;
    let mut wire = if foreign { m.encode(&Key::new(&OTHER_KEY)) } else { m.encode(&key()) };
    let flip: Option<u16> = u.arbitrary().ok().filter(|_| mode & 2 != 0);
    if let Some(bit) = flip {
        let bit = usize::from(bit) % (FENCE_WIRE_LEN * 8);
        wire[bit / 8] ^= 1 << (bit % 8);
    }
    let decoded = FenceMessage::decode(&wire, &key());
    check(&wire, &decoded);
    assert!(Message::decode(&wire, &key()).is_err(), "a fence message read as a broadcast");
    match flip {
        Some(bit) => assert!(decoded.is_err(), "a flip of bit {bit} was accepted"),
        None if foreign => assert!(decoded.is_err(), "a fence message sealed under another key was accepted"),
        None => assert_eq!(decoded.is_ok(), fences_well_formed(&m), "{decoded:?} for {m:?}"),
    }
}

/// A fence message from fuzzed bytes: fences pushed through the public API, then maybe a
/// count set to anything.
fn fence_message(u: &mut Unstructured<'_>) -> arbitrary::Result<FenceMessage> {
    let mut m = FenceMessage::new(u.arbitrary()?);
    for _ in 0..u.int_in_range(0..=MAX_GEOFENCES + 1)? {
        let mut fence = Obstacle { vertices: [Vec2::ZERO; MAX_OBSTACLE_VERTICES], len: 0 };
        fence.len = u.int_in_range(0..=MAX_OBSTACLE_VERTICES as u8)?;
        for v in &mut fence.vertices[..usize::from(fence.len)] {
            *v = point_near(u, Vec2::new(3000.0, 3000.0), 3000.0);
        }
        if m.push(fence).is_err() {
            break;
        }
    }
    if u.arbitrary::<u8>()? == 0 {
        m.fences_len = u.arbitrary()?;
    }
    Ok(m)
}

/// A message from fuzzed bytes: lines pushed through the public API, then maybe a field set
/// to anything.
fn message(u: &mut Unstructured<'_>) -> arbitrary::Result<Message> {
    let c = Vec2::new(3000.0, 3000.0);
    let state = State {
        position: point_near(u, c, 3000.0),
        speed_m_s: float(u, 0.0, 30.0),
        heading_rad: float(u, -7.0, 7.0),
    };
    let mut m = Message::new(u.arbitrary()?, u.arbitrary()?, u.arbitrary()?, state);
    m.plan_len = u.int_in_range(0..=PLAN_LEN as u8)?;
    for p in &mut m.plan[..usize::from(m.plan_len)] {
        *p = point_near(u, state.position, 500.0);
    }
    for _ in 0..u.int_in_range(0..=OBS_LINES + 1)? {
        let n = u.int_in_range(0..=60)?;
        let points: Vec<Vec2> = (0..n).map(|_| point_near(u, c, 1500.0)).collect();
        m.push_line(&points, u.arbitrary()?);
    }
    match u.int_in_range(0u8..=15)? {
        0 => m.plan_len = u.arbitrary()?,
        1 => m.observed_len = u.arbitrary()?,
        2 => m.lines_len = u.arbitrary()?,
        3 => m.line_ends = u.arbitrary()?,
        4 => m.closed_mask = u.arbitrary()?,
        5 => m.camera_frame = u.arbitrary()?,
        6 => m.ground = if u.arbitrary()? { Ground::Burned } else { Ground::Unburned },
        _ => {}
    }
    Ok(m)
}

/// The team size the tracker target flies.
const TEAM: usize = 3;
/// The map capacity of the tracker target: small, so that overflow and thinning are reached.
const POINTS: usize = 192;
/// Most ticks one input steps.
const MAX_TICKS: usize = 12;

/// A configuration from fuzzed bytes: the defaults with the knobs that change code paths
/// (limits, cost forms, planner work, reduction trigger, a predictor that retrains at once).
fn config(u: &mut Unstructured<'_>) -> arbitrary::Result<Config> {
    let mut cfg = Config::default();
    let flags: u16 = u.arbitrary()?;
    if flags & 1 != 0 {
        cfg.uav.limits = Limits::CHAPTER_3;
    }
    if flags & 2 != 0 {
        (cfg.cost.fire_line, cfg.cost.staleness, cfg.cost.obstacle) =
            (Form::Literal, Form::Literal, Form::Literal);
    }
    if flags & 4 != 0 {
        cfg.planner.work = Work::EarlyExit;
    }
    cfg.planner.horizon_steps = u.int_in_range(1..=12)?;
    cfg.planner.iterations = u.int_in_range(1..=8)?;
    cfg.planner.line_search_evaluations = u.int_in_range(1..=3)?;
    cfg.reduce.trigger_points = [300, 12, 40, 100][usize::from(flags >> 3 & 3)];
    cfg.cost.relocate_after_s = [600.0, 0.0, 20.0, 5.0][usize::from(flags >> 5 & 3)];
    cfg.map.point_spacing_m = [30.0, 8.0, 60.0, 30.0][usize::from(flags >> 7 & 3)];
    if flags & 512 != 0 {
        // Retraining within the few ticks an input flies.
        let p = &mut cfg.predictor;
        (p.sample_interval_s, p.span_s, p.history_s) = (1, 2, 4);
        p.retrain_at_s.clear();
        let _ = p.retrain_at_s.push(301);
        (p.retrain_every_s, p.min_pairs, p.min_gradients, p.epochs, p.pair_target) = (3, 2, 16, 1, 32);
        p.pair_memory_s = 8;
    }
    Ok(cfg)
}

/// One tick's input, owned.
#[derive(Clone, Debug)]
struct Tick {
    now_s: f32,
    state: State,
    /// False: a camera dropout (`seen` and `obstacles` are not handed over).
    camera: bool,
    ground: Ground,
    seen: Vec<(Vec<Vec2>, bool)>,
    obstacles: Vec<Obstacle>,
    messages: Vec<[u8; WIRE_LEN]>,
    initial_front: Option<Vec<Vec<Vec2>>>,
}

/// A fire ring around `c` of radius about `r_m`: `n` points counter-clockwise, jittered.
fn ring(u: &mut Unstructured<'_>, c: Vec2, r_m: f32, n: usize, from: f32, to: f32) -> Vec<Vec2> {
    let jitter = float(u, 0.0, 0.2 * r_m.abs().min(100.0));
    (0..n)
        .map(|k| {
            let a = from + (to - from) * k as f32 / n.max(1) as f32;
            let r = r_m + float(u, -jitter, jitter);
            c + Vec2::new(r * a.cos(), r * a.sin())
        })
        .collect()
}

fn tick(
    u: &mut Unstructured<'_>,
    now_s: f32,
    limits: &Limits,
    fire: (Vec2, f32),
    first: bool,
) -> arbitrary::Result<Tick> {
    let (c, r) = fire;
    let a = float(u, -4.0, 4.0);
    let d = float(u, -300.0, 300.0);
    let state = State {
        position: c + Vec2::new((r + d) * a.cos(), (r + d) * a.sin()),
        speed_m_s: float(u, limits.speed_min_m_s - 0.5, limits.speed_max_m_s + 0.5),
        heading_rad: float(u, -7.0, 7.0),
    };
    let mut seen = Vec::new();
    for _ in 0..u.int_in_range(0..=3)? {
        let n = u.int_in_range(0..=40)?;
        let closed = u.ratio(1, 8)?;
        let (from, to) =
            if closed { (0.0, std::f32::consts::TAU) } else { (a - 0.15, a + float(u, -0.3, 0.3)) };
        let radius = r + float(u, -40.0, 60.0);
        seen.push((ring(u, c, radius, n, from, to), closed));
    }
    let mut obstacles = Vec::new();
    for _ in 0..u.int_in_range(0..=2)? {
        let mut ob = Obstacle { vertices: [Vec2::ZERO; MAX_OBSTACLE_VERTICES], len: u.int_in_range(2..=9)? };
        let centre = point_near(u, state.position, 150.0);
        let size = float(u, 5.0, 120.0);
        for (k, v) in ob.vertices.iter_mut().enumerate() {
            let b = k as f32 * std::f32::consts::TAU / f32::from(ob.len.max(1));
            *v = centre + Vec2::new(size * b.cos(), size * b.sin());
        }
        obstacles.push(ob);
    }
    let mut messages = Vec::new();
    for _ in 0..u.int_in_range(0..=3)? {
        if u.ratio(1, 4)? {
            let mut raw = [0u8; WIRE_LEN];
            u.fill_buffer(&mut raw)?;
            messages.push(raw);
            continue;
        }
        let mut m = message(u)?;
        m.sender = u.int_in_range(0..=TEAM as u8)?;
        let now_ms = (now_s.max(0.0) * 1000.0) as u32;
        m.time_ms = match u.int_in_range(0u8..=7)? {
            0 => u.arbitrary()?,
            k => now_ms.saturating_sub(u32::from(k) * 700),
        };
        m.state.position = point_near(u, c, r + 500.0);
        messages.push(m.encode(&key()));
    }
    let initial_front = if first || u.ratio(1, 16)? {
        let rings = u.int_in_range(if first { 1 } else { 0 }..=2)?;
        let mut front = Vec::new();
        for k in 0..rings {
            let n = u.int_in_range(2..=120)?;
            let offset = Vec2::new(1500.0 * k as f32, 0.0);
            front.push(ring(u, c + offset, r, n, 0.0, std::f32::consts::TAU));
        }
        Some(front)
    } else {
        None
    };
    let camera = !u.ratio(1, 16)?;
    let ground = if u.arbitrary()? { Ground::Burned } else { Ground::Unburned };
    Ok(Tick { now_s, state, camera, ground, seen, obstacles, messages, initial_front })
}

/// Steps `tracker` through `tick`.
fn step(
    tracker: &mut Tracker<POINTS, TEAM>,
    tick: &Tick,
) -> Result<TickOutput, firetrack_core::tracker::Error> {
    let lines: Vec<Line<'_>> =
        tick.seen.iter().map(|(points, closed)| Line { points, closed: *closed }).collect();
    let rings: Vec<&[Vec2]> = tick.initial_front.iter().flatten().map(Vec::as_slice).collect();
    tracker.step(&TickInput {
        now_s: tick.now_s,
        state: tick.state,
        camera: tick.camera.then_some(CameraFrame { seen: &lines, obstacles: &tick.obstacles, ground: tick.ground }),
        messages: &tick.messages,
        initial_front: tick.initial_front.as_ref().map(|_| rings.as_slice()),
    })
}

/// Asserts what every accepted tick must give: a finite control within the limits, a finite
/// plan within the limits, a map within its capacity and a broadcast that decodes.
fn check_output(out: &TickOutput, tracker: &Tracker<POINTS, TEAM>, limits: &Limits) {
    let admitted = |c: Control| c.accel_m_s2.is_finite() && c.bank_rad.is_finite() && limits.admits(c);
    assert!(admitted(out.control), "control {:?} outside {limits:?}", out.control);
    let len = usize::from(out.plan.len);
    assert!((1..=MAX_HORIZON).contains(&len), "plan of {len} stages");
    assert!(out.plan.controls[..len].iter().all(|c| admitted(*c)), "{:?}", out.plan);
    assert!(out.plan.positions().iter().all(|p| p.is_finite()), "{:?}", out.plan);
    let map = tracker.map();
    assert!(map.len() <= POINTS && out.report.map_points as usize == map.len());
    assert!(map.points().iter().all(|p| p.position.is_finite() && p.observed_s.is_finite()));
    let sent = Message::decode(&out.message, &key()).expect("the tracker's own broadcast must decode");
    assert_eq!(sent.sender, tracker.id());
}

/// `Tracker::step` over up to [`MAX_TICKS`] ticks built from the bytes (fire seen, obstacles,
/// teammates' messages raw or encoded, an initial front, times and states including
/// non-finite values). Every accepted tick passes [`check_output`]; when some tick was
/// refused, a twin tracker that never saw the refused ticks must give bit for bit the same
/// outputs for the accepted ones: a refused input left the tracker unchanged.
pub fn tracker_step(data: &[u8]) {
    let u = &mut Unstructured::new(data);
    let (Ok(cfg), Ok(id), Ok(seed), Ok(team_size)) = (
        config(u),
        u.int_in_range(0..=TEAM as u8 - 1),
        u.arbitrary::<u64>(),
        u.int_in_range(0..=TEAM as u8 + 1),
    ) else {
        return;
    };
    // Sizes beyond the capacity, and ids beyond the size, are refused here.
    let member = Member { id, team_size };
    let Ok(mut tracker) = Tracker::<POINTS, TEAM>::new(&cfg, &key(), member, seed) else { return };
    let limits = cfg.uav.limits;
    let radius = float(u, 30.0, 1500.0);
    let fire =
        (Vec2::new(3000.0, 3000.0), if radius.is_finite() { radius.clamp(30.0, 1500.0) } else { 500.0 });
    let mut now_s = 300.0f32;
    let mut ticks = Vec::new();
    while ticks.len() < MAX_TICKS && !u.is_empty() {
        let Ok(t) = tick(u, now_s, &limits, fire, ticks.is_empty()) else { break };
        ticks.push(t);
        now_s += match u.int_in_range(0u8..=31).unwrap_or(0) {
            0 => float(u, -5.0, 5.0),
            1 => 100.0,
            2 => 0.0,
            _ => 1.0,
        };
    }
    // Outputs are compared as their `Debug` text (NaN equals NaN there), formatted only
    // when a refused tick makes the comparison necessary.
    let mut outputs = Vec::with_capacity(ticks.len());
    for t in &ticks {
        let result = step(&mut tracker, t);
        if let Ok(out) = &result {
            check_output(out, &tracker, &limits);
        }
        outputs.push(result.ok());
    }
    if outputs.iter().all(Option::is_some) {
        return;
    }
    let mut twin = Tracker::<POINTS, TEAM>::new(&cfg, &key(), member, seed)
        .expect("the same configuration as the first");
    for (k, (t, first)) in ticks.iter().zip(&outputs).enumerate() {
        let Some(first) = first else { continue };
        let again = step(&mut twin, t).map(|o| format!("{o:?}"));
        assert_eq!(again, Ok(format!("{first:?}")), "tick {k}: a refused tick before it changed the tracker");
    }
}
