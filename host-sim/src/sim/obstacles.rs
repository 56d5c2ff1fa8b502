//! Obstacles: polygons that exist over a time window, and the built-in placement; geofences:
//! no-fly polygons known before flight, always active.
//!
//! The built-ins follow the dissertation: a triangle, a rectangle and a pentagon inside the fire
//! zones while they exist (§3.4: from 6000 s to 7000 s; §4.1.2: from 7000 s to 8000 s; each
//! built-in scenario names its window). Each is centred on the true fire line when they appear:
//! obstacle `k` on ring `k mod rings` (rings largest first), at the point farthest from the
//! ring's centroid (the fire's head) when it is the first on its ring, else at the ring's point
//! farthest from the obstacles already on it. That is where a tracking UAV flies.

use std::fmt;

use firetrack_core::Vec2;
use firetrack_core::cost::{MAX_OBSTACLE_VERTICES, Obstacle};
use firetrack_core::tracker::MAX_COORDINATE_M;
use serde::{Deserialize, Serialize};

use crate::fire::Front;

/// When the built-in obstacles appear on a replayed fire, s (§3.4's window).
pub const BUILTIN_FROM_S: f64 = 6000.0;
/// When they disappear on a replayed fire, s.
pub const BUILTIN_TO_S: f64 = 7000.0;
/// Circumradius of the built-in triangle and pentagon, m.
pub const BUILTIN_RADIUS_M: f64 = 60.0;
/// The built-in rectangle's sides, m.
pub const BUILTIN_RECTANGLE_M: (f64, f64) = (120.0, 60.0);

/// A polygon that exists from `from_s` until `to_s`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimedObstacle {
    /// A name for logs and plots.
    #[serde(default)]
    pub name: String,
    /// Vertices `[x, y]`, m, in order around the polygon (3 to 8 of them).
    pub vertices: Vec<[f64; 2]>,
    /// When it appears, s.
    pub from_s: f64,
    /// When it is gone, s.
    pub to_s: f64,
}

impl TimedObstacle {
    /// Whether it exists at `t_s`.
    pub fn active(&self, t_s: f64) -> bool {
        self.from_s <= t_s && t_s < self.to_s
    }

    /// The polygon as the flight computer takes it.
    pub fn polygon(&self) -> Obstacle {
        polygon(&self.vertices)
    }

    /// Whether `(x, y)` lies inside the polygon (even-odd rule; the boundary counts as inside
    /// only where the ray test says so).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        contains(&self.vertices, x, y)
    }

    /// The first problem with it, if any.
    ///
    /// # Errors
    /// The [`Problem`].
    pub fn validate(&self) -> Result<(), Problem> {
        if !self.from_s.is_finite() || !self.to_s.is_finite() {
            return Err(Problem::NotFinite);
        }
        vertex_problem(&self.vertices, Shape::Obstacle)?;
        if self.to_s <= self.from_s {
            return Err(Problem::EndsBeforeStart { from_s: self.from_s, to_s: self.to_s });
        }
        Ok(())
    }
}

/// A no-fly zone known before flight (a scenario's `[[geofences]]`, as PX4 and ArduPilot
/// fences): every flight computer gets it at the start, over the datalink's fence message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geofence {
    /// A name for logs and plots.
    #[serde(default)]
    pub name: String,
    /// Vertices `[x, y]`, m, in order around the polygon (3 to 8 of them).
    pub vertices: Vec<[f64; 2]>,
}

impl Geofence {
    /// As an obstacle that always exists: the same polygon, test and drawing.
    pub fn as_obstacle(&self) -> TimedObstacle {
        TimedObstacle {
            name: self.name.clone(),
            vertices: self.vertices.clone(),
            from_s: f64::NEG_INFINITY,
            to_s: f64::INFINITY,
        }
    }

    /// The polygon as the flight computer takes it.
    pub fn polygon(&self) -> Obstacle {
        polygon(&self.vertices)
    }

    /// Whether `(x, y)` lies inside the polygon ([`TimedObstacle::contains`]'s rule).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        contains(&self.vertices, x, y)
    }

    /// The first problem with it, if any.
    ///
    /// # Errors
    /// The [`Problem`].
    pub fn validate(&self) -> Result<(), Problem> {
        vertex_problem(&self.vertices, Shape::Geofence)
    }
}

/// `vertices` as the flight computer's polygon.
fn polygon(vertices: &[[f64; 2]]) -> Obstacle {
    let mut ob = Obstacle { vertices: [Vec2::ZERO; MAX_OBSTACLE_VERTICES], len: 0 };
    for (dst, v) in ob.vertices.iter_mut().zip(vertices) {
        *dst = Vec2::new(v[0] as f32, v[1] as f32);
        ob.len += 1;
    }
    ob
}

/// Whether `(x, y)` lies inside the polygon `v` (even-odd rule).
fn contains(v: &[[f64; 2]], x: f64, y: f64) -> bool {
    let mut inside = false;
    for i in 0..v.len() {
        let (a, b) = (v[i], v[(i + 1) % v.len()]);
        if (a[1] > y) != (b[1] > y) && x < a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]) {
            inside = !inside;
        }
    }
    inside
}

/// What is wrong with an obstacle or a geofence: a sentence about it, to follow its name.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Problem {
    /// A time or a coordinate is not finite.
    NotFinite,
    /// Fewer than 3 vertices or more than [`MAX_OBSTACLE_VERTICES`].
    Vertices {
        /// How many it has.
        count: usize,
        /// What it is.
        shape: Shape,
    },
    /// A vertex lies beyond [`MAX_COORDINATE_M`], where the flight computer refuses it.
    TooFar,
    /// An obstacle's window is empty.
    EndsBeforeStart {
        /// When it appears, s.
        from_s: f64,
        /// When it is gone, s.
        to_s: f64,
    },
}

/// The two polygons a scenario names, as a problem's sentence names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// A [`TimedObstacle`].
    Obstacle,
    /// A [`Geofence`].
    Geofence,
}

impl fmt::Display for Shape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Obstacle => "an obstacle",
            Self::Geofence => "a geofence",
        })
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NotFinite => f.write_str("holds a number that is not finite"),
            Self::Vertices { count, shape } => {
                write!(f, "has {count} vertices; {shape} has 3 to {MAX_OBSTACLE_VERTICES}")
            }
            Self::TooFar => {
                write!(f, "has a vertex beyond ±{MAX_COORDINATE_M} m, the flight computer's range")
            }
            Self::EndsBeforeStart { from_s, to_s } => {
                write!(f, "ends ({to_s} s) before it starts ({from_s} s)")
            }
        }
    }
}

impl std::error::Error for Problem {}

/// The first problem with the vertices of a `shape`, if any.
fn vertex_problem(vertices: &[[f64; 2]], shape: Shape) -> Result<(), Problem> {
    let count = vertices.len();
    if !(3..=MAX_OBSTACLE_VERTICES).contains(&count) {
        return Err(Problem::Vertices { count, shape });
    }
    if vertices.iter().flatten().any(|c| !c.is_finite()) {
        return Err(Problem::NotFinite);
    }
    if vertices.iter().flatten().any(|c| c.abs() > f64::from(MAX_COORDINATE_M)) {
        return Err(Problem::TooFar);
    }
    Ok(())
}

fn regular(
    name: &str,
    centre: (f64, f64),
    sides: usize,
    radius_m: f64,
    (from_s, to_s): (f64, f64),
) -> TimedObstacle {
    let vertices = (0..sides)
        .map(|k| {
            let a = std::f64::consts::FRAC_PI_2 + k as f64 * std::f64::consts::TAU / sides as f64;
            [round_dm(centre.0 + radius_m * a.cos()), round_dm(centre.1 + radius_m * a.sin())]
        })
        .collect();
    TimedObstacle { name: name.to_owned(), vertices, from_s, to_s }
}

fn rectangle(centre: (f64, f64), (from_s, to_s): (f64, f64)) -> TimedObstacle {
    let (hw, hh) = (0.5 * BUILTIN_RECTANGLE_M.0, 0.5 * BUILTIN_RECTANGLE_M.1);
    let (x, y) = centre;
    let vertices = [[x - hw, y - hh], [x + hw, y - hh], [x + hw, y + hh], [x - hw, y + hh]]
        .map(|[a, b]| [round_dm(a), round_dm(b)])
        .to_vec();
    TimedObstacle { name: "rectangle".to_owned(), vertices, from_s, to_s }
}

fn round_dm(v: f64) -> f64 {
    (v * 10.0).round() / 10.0
}

/// The built-in obstacles on `front` (the true front at [`BUILTIN_FROM_S`]), from
/// [`BUILTIN_FROM_S`] to [`BUILTIN_TO_S`]; none without rings.
pub fn builtin(front: &Front) -> Vec<TimedObstacle> {
    builtin_between(front, (BUILTIN_FROM_S, BUILTIN_TO_S))
}

/// The built-in obstacles on `front` (the true front when they appear), existing over
/// `window` (from, to), s; none without rings.
pub fn builtin_between(front: &Front, window: (f64, f64)) -> Vec<TimedObstacle> {
    let rings: Vec<&crate::fire::Ring> = front.rings.iter().filter(|r| r.len() >= 3).collect();
    if rings.is_empty() {
        return Vec::new();
    }
    let mut placed: Vec<Vec<(f64, f64)>> = vec![Vec::new(); rings.len()];
    let mut out = Vec::new();
    for k in 0..3 {
        let r = k % rings.len();
        let ring = rings[r];
        let Some(c) = ring.centroid_m() else { continue };
        let far_from: Vec<(f64, f64)> = if placed[r].is_empty() { vec![c] } else { placed[r].clone() };
        let score = |p: &(f64, f64)| {
            far_from.iter().map(|q| (p.0 - q.0).hypot(p.1 - q.1)).fold(f64::INFINITY, f64::min)
        };
        let Some(&at) = ring.points_m.iter().max_by(|a, b| score(a).total_cmp(&score(b))) else { continue };
        placed[r].push(at);
        out.push(match k {
            0 => regular("triangle", at, 3, BUILTIN_RADIUS_M, window),
            1 => rectangle(at, window),
            _ => regular("pentagon", at, 5, BUILTIN_RADIUS_M, window),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fire::Ring;

    #[test]
    fn shapes_sit_on_the_fire_line() {
        let ring = |cx: f64| {
            Ring::new(
                (0..36)
                    .map(|i| {
                        let a = i as f64 * 10f64.to_radians();
                        (cx + 500.0 * a.cos(), 1000.0 + 200.0 * a.sin())
                    })
                    .collect(),
            )
        };
        let front = Front { t_s: 6000.0, rings: vec![ring(1000.0), ring(3000.0)] };
        let obs = builtin(&front);
        let names: Vec<&str> = obs.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names, ["triangle", "rectangle", "pentagon"]);
        assert_eq!(obs.iter().map(|o| o.vertices.len()).collect::<Vec<_>>(), [3, 4, 5]);
        for o in &obs {
            o.validate().unwrap();
            assert!(o.active(6000.0) && o.active(6999.0) && !o.active(7000.0) && !o.active(5999.0));
            let c = o.vertices.iter().fold((0.0, 0.0), |a, v| (a.0 + v[0], a.1 + v[1]));
            let c = (c.0 / o.vertices.len() as f64, c.1 / o.vertices.len() as f64);
            assert!(o.contains(c.0, c.1), "{} does not hold its centre", o.name);
            assert_eq!(o.polygon().len as usize, o.vertices.len());
        }
        // The triangle and the pentagon share the first ring, at its two heads (x = 500 and 1500).
        let x_of = |o: &TimedObstacle| o.vertices.iter().map(|v| v[0]).sum::<f64>() / o.vertices.len() as f64;
        assert!((x_of(&obs[0]) - x_of(&obs[2])).abs() > 900.0);
        assert!(builtin(&Front::default()).is_empty());
    }

    #[test]
    fn bad_obstacles_are_named() {
        let mut o = regular("t", (0.0, 0.0), 3, 10.0, (BUILTIN_FROM_S, BUILTIN_TO_S));
        o.vertices.truncate(2);
        assert!(o.validate().unwrap_err().to_string().contains("2 vertices"));
        let mut o = regular("t", (0.0, 0.0), 3, 10.0, (BUILTIN_FROM_S, BUILTIN_TO_S));
        o.to_s = o.from_s;
        assert!(o.validate().is_err());
    }

    #[test]
    fn geofences_always_exist_and_bad_ones_are_named() {
        let square = vec![[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]];
        let g = Geofence { name: "school".into(), vertices: square };
        g.validate().unwrap();
        assert!(g.contains(50.0, 50.0) && !g.contains(150.0, 50.0));
        assert!(g.as_obstacle().active(0.0) && g.as_obstacle().active(1e9));
        assert_eq!(g.polygon().len, 4);
        let two = Geofence { vertices: g.vertices[..2].to_vec(), ..g.clone() };
        assert!(two.validate().unwrap_err().to_string().contains("2 vertices; a geofence has 3 to 8"));
        let mut nan = g.clone();
        nan.vertices[1][0] = f64::NAN;
        assert!(nan.validate().unwrap_err().to_string().contains("not finite"));
        let mut far = g;
        far.vertices[1][1] = 1e8;
        assert!(far.validate().unwrap_err().to_string().contains("beyond"));
    }
}
