//! The camera's detections, as the fire detector hands them to `firetrack fly`: one JSON
//! object per frame, over UDP (one datagram a frame, or several frames a datagram, one per
//! line). Positions are metres east and north of the map's origin (the scenario's south-west
//! corner), the frame the tracker flies in:
//!
//! ```json
//! {"t_ms": 312000,
//!  "lines": [{"points": [[1520.5, 2210.0], [1533.0, 2251.25]], "closed": false}],
//!  "obstacles": [[[900.0, 400.0], [1000.0, 400.0], [1000.0, 500.0]]],
//!  "ground": "unburned"}
//! ```
//!
//! - `t_ms`: when the image was taken, on the autopilot's clock (`time_boot_ms`, the clock of
//!   its telemetry). A tick takes the newest frame taken since the previous tick; none is a
//!   camera dropout (the belief stays as it was).
//! - `lines`: the fire lines traced in the footprint, counter-clockwise around the burned
//!   area; `closed` when the footprint saw a whole ring. No line says the footprint holds no
//!   fire line.
//! - `obstacles`: polygons in the footprint, 3 to 8 vertices.
//! - `ground`: with no line, whether the footprint's ground is `"burned"` (the line lies
//!   beyond it) or `"unburned"` (the fire has not reached it). Optional, `"unburned"`.
//! - `known_front`: optional, the fire's rings as known before the flight (a perimeter map);
//!   the first tick takes the first one given.

use firetrack_core::Vec2;
use firetrack_core::cost::{MAX_OBSTACLE_VERTICES, Obstacle};
use firetrack_core::map::{Ground, Line};
use firetrack_core::tracker::CameraFrame;
use serde::{Deserialize, Serialize};

/// A frame on the wire.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Detection {
    /// When the image was taken, ms on the autopilot's clock.
    pub t_ms: u32,
    /// Fire lines in the footprint.
    #[serde(default)]
    pub lines: Vec<SeenLine>,
    /// Obstacle polygons in the footprint.
    #[serde(default)]
    pub obstacles: Vec<Vec<[f32; 2]>>,
    /// The ground under a footprint with no line.
    #[serde(default)]
    pub ground: GroundName,
    /// The fire known before the flight, as rings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub known_front: Option<Vec<Vec<[f32; 2]>>>,
}

/// One traced line.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeenLine {
    /// Its points, in order.
    pub points: Vec<[f32; 2]>,
    /// A whole ring.
    #[serde(default)]
    pub closed: bool,
}

/// [`Ground`] by name.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GroundName {
    /// Not reached by the fire.
    #[default]
    Unburned,
    /// Burned.
    Burned,
}

/// Why a frame was refused (it is dropped, and counted; the tick sees a dropout).
#[derive(Debug)]
pub enum Error {
    /// Not a JSON object of the documented shape.
    Json(serde_json::Error),
    /// An obstacle with fewer than 3 or more than [`MAX_OBSTACLE_VERTICES`] vertices.
    ObstacleVertices {
        /// Which obstacle (0-based).
        index: usize,
        /// Its vertex count.
        vertices: usize,
    },
    /// A coordinate that is not a finite number.
    NotFinite,
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Json(e) => write!(f, "not a detection frame: {e}"),
            Self::ObstacleVertices { index, vertices } => write!(
                f,
                "obstacle {index} has {vertices} vertices (3 to {MAX_OBSTACLE_VERTICES} are accepted)"
            ),
            Self::NotFinite => f.write_str("a coordinate is not a finite number"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Json(e) => Some(e),
            _ => None,
        }
    }
}

/// A frame decoded and checked: what the tracker's [`CameraFrame`] borrows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    /// When it was taken, ms on the autopilot's clock.
    pub t_ms: u32,
    lines: Vec<(Vec<Vec2>, bool)>,
    obstacles: Vec<Obstacle>,
    ground: Ground,
    known_front: Option<Vec<Vec<Vec2>>>,
}

fn points(p: &[[f32; 2]]) -> Result<Vec<Vec2>, Error> {
    p.iter()
        .map(
            |&[x, y]| {
                if x.is_finite() && y.is_finite() { Ok(Vec2::new(x, y)) } else { Err(Error::NotFinite) }
            },
        )
        .collect()
}

impl Frame {
    /// Parses one line (or datagram) of the interface.
    ///
    /// # Errors
    /// [`Error`] when it is not a frame.
    pub fn parse(text: &[u8]) -> Result<Self, Error> {
        let d: Detection = serde_json::from_slice(text).map_err(Error::Json)?;
        Self::from_detection(&d)
    }

    /// Checks a frame.
    ///
    /// # Errors
    /// [`Error`] for a malformed obstacle or a coordinate that is not finite.
    pub fn from_detection(d: &Detection) -> Result<Self, Error> {
        let lines =
            d.lines.iter().map(|l| Ok((points(&l.points)?, l.closed))).collect::<Result<_, Error>>()?;
        let obstacles = d
            .obstacles
            .iter()
            .enumerate()
            .map(|(index, poly)| {
                if !(3..=MAX_OBSTACLE_VERTICES).contains(&poly.len()) {
                    return Err(Error::ObstacleVertices { index, vertices: poly.len() });
                }
                let mut o = Obstacle { vertices: [Vec2::ZERO; MAX_OBSTACLE_VERTICES], len: poly.len() as u8 };
                for (slot, p) in o.vertices.iter_mut().zip(points(poly)?) {
                    *slot = p;
                }
                Ok(o)
            })
            .collect::<Result<_, Error>>()?;
        let known_front =
            d.known_front.as_ref().map(|rings| rings.iter().map(|r| points(r)).collect()).transpose()?;
        let ground = match d.ground {
            GroundName::Unburned => Ground::Unburned,
            GroundName::Burned => Ground::Burned,
        };
        Ok(Self { t_ms: d.t_ms, lines, obstacles, ground, known_front })
    }

    /// The frame on the wire: what `sil`'s camera sends.
    pub fn detection(
        t_ms: u32,
        lines: &[Line<'_>],
        obstacles: &[Obstacle],
        ground: Ground,
        known_front: Option<&[&[Vec2]]>,
    ) -> Detection {
        let xy = |p: &Vec2| [p.x, p.y];
        Detection {
            t_ms,
            lines: lines
                .iter()
                .map(|l| SeenLine { points: l.points.iter().map(xy).collect(), closed: l.closed })
                .collect(),
            obstacles: obstacles.iter().map(|o| o.vertices().iter().map(xy).collect()).collect(),
            ground: match ground {
                Ground::Unburned => GroundName::Unburned,
                Ground::Burned => GroundName::Burned,
            },
            known_front: known_front.map(|rings| rings.iter().map(|r| r.iter().map(xy).collect()).collect()),
        }
    }

    /// The lines, as the camera frame borrows them.
    pub fn lines(&self) -> Vec<Line<'_>> {
        self.lines.iter().map(|(points, closed)| Line { points, closed: *closed }).collect()
    }

    /// The tracker's view of the frame, borrowing `lines` (from [`Frame::lines`]).
    pub fn camera<'a>(&'a self, lines: &'a [Line<'a>]) -> CameraFrame<'a> {
        CameraFrame { seen: lines, obstacles: &self.obstacles, ground: self.ground }
    }

    /// The known front it carries, if any.
    pub fn known_front(&self) -> Option<&[Vec<Vec2>]> {
        self.known_front.as_deref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_documented_example_parses() {
        let text = br#"{"t_ms": 312000,
            "lines": [{"points": [[1520.5, 2210.0], [1533.0, 2251.25]], "closed": false}],
            "obstacles": [[[900.0, 400.0], [1000.0, 400.0], [1000.0, 500.0]]],
            "ground": "unburned"}"#;
        let f = Frame::parse(text).unwrap();
        assert_eq!(f.t_ms, 312_000);
        let lines = f.lines();
        let cam = f.camera(&lines);
        assert_eq!(cam.seen[0].points, [Vec2::new(1520.5, 2210.0), Vec2::new(1533.0, 2251.25)]);
        assert_eq!(cam.obstacles[0].vertices()[2], Vec2::new(1000.0, 500.0));
        assert_eq!(cam.ground, Ground::Unburned);
        assert!(f.known_front().is_none());
    }

    #[test]
    fn a_frame_survives_the_wire_bit_for_bit() {
        let pts = [Vec2::new(0.1, 1.0 / 3.0), Vec2::new(1234.567, -0.0), Vec2::new(f32::MIN_POSITIVE, 1e7)];
        let line = [Line { points: &pts, closed: true }];
        let ring: &[Vec2] = &pts;
        let d = Frame::detection(7, &line, &[], Ground::Burned, Some(&[ring]));
        let text = serde_json::to_vec(&d).unwrap();
        let f = Frame::parse(&text).unwrap();
        let lines = f.lines();
        let bits = |v: &[Vec2]| v.iter().map(|p| (p.x.to_bits(), p.y.to_bits())).collect::<Vec<_>>();
        assert_eq!(bits(lines[0].points), bits(&pts));
        assert!(lines[0].closed);
        assert_eq!(bits(&f.known_front().unwrap()[0]), bits(&pts));
        assert_eq!(f.camera(&lines).ground, Ground::Burned);
    }

    #[test]
    fn malformed_frames_are_refused_with_the_reason() {
        let two = br#"{"t_ms": 1, "obstacles": [[[0, 0], [1, 1]]]}"#;
        let e = Frame::parse(two).unwrap_err().to_string();
        assert_eq!(e, "obstacle 0 has 2 vertices (3 to 8 are accepted)");
        let typo = br#"{"t_ms": 1, "line": []}"#;
        assert!(Frame::parse(typo).unwrap_err().to_string().contains("unknown field `line`"));
        assert!(Frame::parse(b"{\"lines\": []}").unwrap_err().to_string().contains("missing field `t_ms`"));
    }
}
