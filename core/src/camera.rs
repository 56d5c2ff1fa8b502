//! The camera's ground footprint and the field-of-view test (dissertation eq 21–25).
//!
//! The camera looks straight down from the UAV's body centre, so the footprint is a rectangle
//! centred on the UAV, its short side along the track. A ground point is seen when its
//! body-frame coordinates (eq 25) fall inside the rectangle, edges included.

use crate::geometry::Vec2;
use crate::math;
use crate::uav::State;
use crate::validate::{self, Problem};

/// A camera's sensor and lens. The sensor's height lies along the track, its width across.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Camera {
    /// Sensor width (across track), mm.
    pub sensor_width_mm: f32,
    /// Sensor height (along track), mm.
    pub sensor_height_mm: f32,
    /// Focal length, mm.
    pub focal_length_mm: f32,
}

impl Camera {
    /// DJI Phantom 4: 13.2 × 8.8 mm sensor, f = 5.361 mm (dissertation §3.4).
    pub const DJI_PHANTOM_4: Self =
        Self { sensor_width_mm: 13.2, sensor_height_mm: 8.8, focal_length_mm: 5.361 };

    /// Frame angles `(width, height)` by eq 21–22, rad.
    pub fn frame_angles_rad(&self) -> (f32, f32) {
        let f2 = 2.0 * self.focal_length_mm;
        (2.0 * libm::atanf(self.sensor_width_mm / f2), 2.0 * libm::atanf(self.sensor_height_mm / f2))
    }
}

/// How a scenario specifies the footprint.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "snake_case"))]
pub enum FootprintSpec {
    /// From a camera at a flight altitude (eq 21–24).
    Camera {
        /// Sensor and lens.
        camera: Camera,
        /// Height above ground, m.
        altitude_m: f32,
    },
    /// Explicit full extents.
    Extents {
        /// Along the track (the short side), m.
        along_track_m: f32,
        /// Across the track, m.
        across_track_m: f32,
    },
}

impl FootprintSpec {
    /// The footprint the dissertation's experiments use (§4.1.2): 172.5273 m along the track ×
    /// 363.3973 m across it. Eq 21–24 with [`Camera::DJI_PHANTOM_4`] at 200 m give 328.3 × 492.4 m
    /// instead; the experiments' figures are the ones reproduced by default.
    pub const DISSERTATION: Self = Self::Extents { along_track_m: 172.5273, across_track_m: 363.3973 };

    /// Resolves the specification.
    ///
    /// # Errors
    /// [`validate::Error`] for a non-finite or non-positive dimension.
    pub fn footprint(&self) -> Result<Footprint, validate::Error> {
        match *self {
            Self::Camera { camera, altitude_m } => Footprint::from_camera(&camera, altitude_m),
            Self::Extents { along_track_m, across_track_m } => {
                Footprint::from_extents(along_track_m, across_track_m)
            }
        }
    }
}

impl Default for FootprintSpec {
    fn default() -> Self {
        Self::DISSERTATION
    }
}

/// The footprint rectangle in the body frame: x forward along the track, y to the left.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    half_along_m: f32,
    half_across_m: f32,
}

impl Footprint {
    /// From camera and altitude, eq 21–24: half-extents `h·tan(frame/2)`.
    ///
    /// # Errors
    /// [`validate::Error`] naming a non-finite or non-positive camera dimension or altitude.
    pub fn from_camera(camera: &Camera, altitude_m: f32) -> Result<Self, validate::Error> {
        positive("camera.camera.sensor_width_mm", camera.sensor_width_mm)?;
        positive("camera.camera.sensor_height_mm", camera.sensor_height_mm)?;
        positive("camera.camera.focal_length_mm", camera.focal_length_mm)?;
        positive("camera.altitude_m", altitude_m)?;
        let (w_frame, h_frame) = camera.frame_angles_rad();
        Self::from_half_extents(
            altitude_m * libm::tanf(0.5 * h_frame),
            altitude_m * libm::tanf(0.5 * w_frame),
        )
    }

    /// From full extents.
    ///
    /// # Errors
    /// [`validate::Error`] naming a non-finite or non-positive extent.
    pub fn from_extents(along_track_m: f32, across_track_m: f32) -> Result<Self, validate::Error> {
        positive("camera.along_track_m", along_track_m)?;
        positive("camera.across_track_m", across_track_m)?;
        Self::from_half_extents(0.5 * along_track_m, 0.5 * across_track_m)
    }

    fn from_half_extents(half_along_m: f32, half_across_m: f32) -> Result<Self, validate::Error> {
        positive("camera (half along track)", half_along_m)?;
        positive("camera (half across track)", half_across_m)?;
        Ok(Self { half_along_m, half_across_m })
    }

    /// Full extent along the track, m.
    pub fn along_track_m(&self) -> f32 {
        2.0 * self.half_along_m
    }

    /// Full extent across the track, m.
    pub fn across_track_m(&self) -> f32 {
        2.0 * self.half_across_m
    }

    /// Half of the short side: the distance ahead at which an obstacle first appears.
    pub fn half_short_side_m(&self) -> f32 {
        self.half_along_m.min(self.half_across_m)
    }

    /// The footprint placed at a UAV pose; computes the rotation once for many queries.
    #[inline]
    pub fn at(&self, pose: &State) -> View {
        let (sin, cos) = math::sin_cos(pose.heading_rad);
        View { footprint: *self, origin: pose.position, cos, sin }
    }

    /// Whether `point` is seen from `pose`.
    #[inline]
    pub fn contains(&self, pose: &State, point: Vec2) -> bool {
        self.at(pose).contains(point)
    }
}

/// A footprint at one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    footprint: Footprint,
    origin: Vec2,
    cos: f32,
    sin: f32,
}

impl View {
    /// Ground → body frame, eq 25: x forward along the heading, y to the left.
    #[inline]
    pub fn to_body(&self, point: Vec2) -> Vec2 {
        let d = point - self.origin;
        Vec2::new(self.cos * d.x + self.sin * d.y, -self.sin * d.x + self.cos * d.y)
    }

    /// Body → ground frame, the inverse of [`View::to_body`].
    #[inline]
    pub fn to_ground(&self, body: Vec2) -> Vec2 {
        self.origin + Vec2::new(self.cos * body.x - self.sin * body.y, self.sin * body.x + self.cos * body.y)
    }

    /// Whether `point` lies inside the footprint, edges included.
    #[inline]
    pub fn contains(&self, point: Vec2) -> bool {
        let b = self.to_body(point);
        b.x.abs() <= self.footprint.half_along_m && b.y.abs() <= self.footprint.half_across_m
    }

    /// Half-extents `(along track, across track)`, m.
    #[inline]
    pub fn half_extents(&self) -> (f32, f32) {
        (self.footprint.half_along_m, self.footprint.half_across_m)
    }

    /// The same footprint grown by `margin_m` on every side (shrunk when negative, never below
    /// a millimetre).
    pub fn grown(&self, margin_m: f32) -> View {
        let grow = |half: f32| (half + margin_m).max(1e-3);
        let footprint = Footprint {
            half_along_m: grow(self.footprint.half_along_m),
            half_across_m: grow(self.footprint.half_across_m),
        };
        View { footprint, ..*self }
    }

    /// Where the segment from `outside` to `inside` (a point of the footprint) crosses the
    /// footprint's edge (the latest entry over the two slabs, Liang–Barsky); `inside` itself
    /// when `outside` is inside too.
    pub fn edge_crossing(&self, outside: Vec2, inside: Vec2) -> Vec2 {
        let (a, c) = self.half_extents();
        let (p, q) = (self.to_body(outside), self.to_body(inside));
        let d = q - p;
        let mut t = 0.0f32;
        for (from, step, half) in [(p.x, d.x, a), (p.y, d.y, c)] {
            if step != 0.0 {
                let (t1, t2) = ((-half - from) / step, (half - from) / step);
                t = t.max(t1.min(t2));
            }
        }
        self.to_ground(p + d * t.clamp(0.0, 1.0))
    }

    /// Where `point` (on or near the edge) lies along the footprint's boundary, counter-
    /// clockwise from the front-left corner: `k + f` on the edge from corner `k` to `k + 1`
    /// of [`View::corners`], `f` in `[0, 1]`.
    pub fn perimeter_position(&self, point: Vec2) -> f32 {
        let (a, c) = self.half_extents();
        let b = self.to_body(point);
        let along =
            |v: f32, half: f32| if half > 0.0 { ((half - v) / (2.0 * half)).clamp(0.0, 1.0) } else { 0.0 };
        // The nearest edge: left (y = c), back (x = −a), right (y = −c), front (x = a).
        let gaps = [(b.y - c).abs(), (b.x + a).abs(), (b.y + c).abs(), (b.x - a).abs()];
        let mut edge = 0usize;
        let mut best = f32::INFINITY;
        for (k, g) in gaps.iter().enumerate() {
            if *g < best {
                best = *g;
                edge = k;
            }
        }
        match edge {
            0 => along(b.x, a),
            1 => 1.0 + along(b.y, c),
            2 => 2.0 + (1.0 - along(b.x, a)),
            _ => 3.0 + (1.0 - along(b.y, c)),
        }
    }

    /// The four corners in the ground frame, counter-clockwise from front-left.
    pub fn corners(&self) -> [Vec2; 4] {
        let (a, c) = (self.footprint.half_along_m, self.footprint.half_across_m);
        [Vec2::new(a, c), Vec2::new(-a, c), Vec2::new(-a, -c), Vec2::new(a, -c)].map(|b| self.to_ground(b))
    }
}

fn positive(field: &'static str, value: f32) -> Result<(), validate::Error> {
    validate::finite(field, value)?;
    validate::require(field, value > 0.0, Problem::MustBePositive)
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f32::consts::PI;

    fn pose(x: f32, y: f32, heading_rad: f32) -> State {
        State { position: Vec2::new(x, y), speed_m_s: 18.0, heading_rad }
    }

    #[test]
    fn phantom_4_at_200_m_by_eq_21_to_24() {
        let fp = Footprint::from_camera(&Camera::DJI_PHANTOM_4, 200.0).unwrap();
        // Closed form: 2·h·tan(atan(w / 2f)) = h·w / f.
        assert!((fp.across_track_m() - 492.4).abs() < 0.05, "{}", fp.across_track_m());
        assert!((fp.along_track_m() - 328.3).abs() < 0.05, "{}", fp.along_track_m());
        assert!((f64::from(fp.across_track_m()) - 200.0 * 13.2 / 5.361).abs() < 1e-3);
        assert!((f64::from(fp.along_track_m()) - 200.0 * 8.8 / 5.361).abs() < 1e-3);
    }

    #[test]
    fn dissertation_explicit_footprint() {
        let fp = FootprintSpec::DISSERTATION.footprint().unwrap();
        assert_eq!(fp.along_track_m(), 172.5273);
        assert_eq!(fp.across_track_m(), 363.3973);
        assert_eq!(fp.half_short_side_m(), 0.5 * 172.5273);
    }

    #[test]
    fn edges_at_several_headings() {
        let fp = FootprintSpec::DISSERTATION.footprint().unwrap();
        let (a, c) = (0.5 * 172.5273f32, 0.5 * 363.3973f32);
        let eps = 0.05;
        for k in 0..16 {
            let heading = -PI + k as f32 * (PI / 8.0) + 0.1;
            let p = pose(3000.0, 2000.0, heading);
            let view = fp.at(&p);
            // Just inside and just outside each edge, at mid-edge and near the corners.
            let inside = [
                (a - eps, 0.0),
                (-a + eps, 0.0),
                (0.0, c - eps),
                (0.0, -c + eps),
                (a - eps, c - eps),
                (-a + eps, -c + eps),
            ];
            let outside = [
                (a + eps, 0.0),
                (-a - eps, 0.0),
                (0.0, c + eps),
                (0.0, -c - eps),
                (a + eps, c - eps),
                (a - eps, -c - eps),
            ];
            for (bx, by) in inside {
                let g = view.to_ground(Vec2::new(bx, by));
                assert!(
                    view.contains(g) && fp.contains(&p, g),
                    "heading {heading}: ({bx}, {by}) must be inside"
                );
            }
            for (bx, by) in outside {
                let g = view.to_ground(Vec2::new(bx, by));
                assert!(
                    !view.contains(g) && !fp.contains(&p, g),
                    "heading {heading}: ({bx}, {by}) must be outside"
                );
            }
            assert!(view.contains(p.position));
        }
    }

    #[test]
    fn body_frame_matches_eq_25() {
        let p = pose(100.0, 200.0, PI / 6.0);
        let v = FootprintSpec::DISSERTATION.footprint().unwrap().at(&p);
        // A point 50 m straight ahead and 20 m to the left.
        let (s, c) = (0.5f32, 3f32.sqrt() / 2.0);
        let ground = Vec2::new(100.0 + 50.0 * c - 20.0 * s, 200.0 + 50.0 * s + 20.0 * c);
        let b = v.to_body(ground);
        assert!((b.x - 50.0).abs() < 1e-3 && (b.y - 20.0).abs() < 1e-3, "{b:?}");
        let back = v.to_ground(b);
        assert!(back.distance(ground) < 1e-3);
        // Heading east: the body frame is the ground frame shifted.
        let east = FootprintSpec::DISSERTATION.footprint().unwrap().at(&pose(10.0, 10.0, 0.0));
        assert_eq!(east.to_body(Vec2::new(30.0, 5.0)), Vec2::new(20.0, -5.0));
    }

    #[test]
    fn corners_are_counter_clockwise_and_on_the_edges() {
        let v = FootprintSpec::DISSERTATION.footprint().unwrap().at(&pose(0.0, 0.0, 1.0));
        let k = v.corners();
        let mut area2 = 0.0;
        for i in 0..4 {
            area2 += k[i].cross(k[(i + 1) % 4]);
            assert!(v.contains(k[i] * 0.999));
        }
        assert!((0.5 * area2 - 172.5273 * 363.3973).abs() < 1.0, "area {}", 0.5 * area2);
    }

    #[test]
    fn bad_dimensions_are_rejected() {
        assert_eq!(Footprint::from_extents(-1.0, 10.0).unwrap_err().field, "camera.along_track_m");
        assert_eq!(Footprint::from_extents(10.0, f32::NAN).unwrap_err().field, "camera.across_track_m");
        let cam = Camera { focal_length_mm: 0.0, ..Camera::DJI_PHANTOM_4 };
        assert_eq!(Footprint::from_camera(&cam, 200.0).unwrap_err().field, "camera.camera.focal_length_mm");
        assert_eq!(
            Footprint::from_camera(&Camera::DJI_PHANTOM_4, 0.0).unwrap_err().field,
            "camera.altitude_m"
        );
    }
}
