//! The run on a map: with a geographic origin (`simulate --origin LAT,LON`), the MCAP log also
//! carries Foxglove's `foxglove.LocationFix` per UAV and `foxglove.GeoJSON` of the scene, which
//! Foxglove's Map panel draws over map tiles.
//!
//! | topic | schema | when |
//! | --- | --- | --- |
//! | `/uavK/fix` | `foxglove.LocationFix` | every tick: the UAV's position, heading and velocity |
//! | `/map/fire` | `foxglove.GeoJSON` | every scene update: the true front |
//! | `/uavK/map` | `foxglove.GeoJSON` | every scene update: believed front, footprint, planned path, the last [`TRAIL_S`] flown |
//!
//! Local positions go to WGS84 through [`firetrack_core::geo`] (the map's south-west corner at
//! the origin); coordinates are written to 1e-7° (about 1 cm).

use std::collections::VecDeque;

use firetrack_core::Vec2;
use firetrack_core::frame::{Course, Enu};
use firetrack_core::geo::Origin;
use serde::Serialize;
use serde_json::{Value, json};

use crate::sim::UavTick;

/// Foxglove's `foxglove.LocationFix` schema (JSON Schema).
pub const LOCATION_FIX_SCHEMA: &str = include_str!("../../schemas/foxglove/LocationFix.json");
/// Foxglove's `foxglove.GeoJSON` schema (JSON Schema).
pub const GEOJSON_SCHEMA: &str = include_str!("../../schemas/foxglove/GeoJSON.json");
/// How much of each UAV's flown path the map shows, s.
pub const TRAIL_S: f64 = 600.0;
/// Spacing of the trail's points, s.
const TRAIL_STEP_S: f64 = 10.0;

/// A `foxglove.LocationFix` message.
#[derive(Serialize)]
pub struct LocationFix {
    timestamp: Time,
    frame_id: String,
    latitude: f64,
    longitude: f64,
    altitude: f64,
    position_covariance: [f64; 9],
    position_covariance_type: u8,
    heading: f64,
    velocity: Vector3,
}

#[derive(Serialize)]
struct Vector3 {
    x: f64,
    y: f64,
    z: f64,
}

/// A `foxglove.GeoJSON` message.
#[derive(Serialize)]
pub struct GeoJson {
    geojson: String,
}

/// The geographic side of a log: origin, altitude and each UAV's recent trail.
pub struct Map {
    origin: Origin,
    altitude_m: f64,
    trails: Vec<VecDeque<(f64, Vec2)>>,
}

impl Map {
    /// A map for `uavs` UAVs flying at `altitude_m` above the origin.
    pub fn new(origin: Origin, altitude_m: f64, uavs: usize) -> Self {
        Self { origin, altitude_m, trails: vec![VecDeque::new(); uavs] }
    }

    fn lon_lat(&self, p: Vec2) -> [f64; 2] {
        let g = self.origin.to_wgs84(f64::from(p.x), f64::from(p.y));
        [round7(g.lon_deg), round7(g.lat_deg)]
    }

    /// The UAV's fix at `t_s`; its trail gains a point every 10 s.
    pub fn fix(&mut self, t_s: f64, u: &UavTick<'_>) -> LocationFix {
        let s = &u.state;
        let g = self.origin.from_enu(Enu::from(Enu::from_ground(s.position, self.altitude_m as f32)));
        if let Some(trail) = self.trails.get_mut(u.id) {
            if trail.back().is_none_or(|(t, _)| t_s - t >= TRAIL_STEP_S - 1e-9) {
                trail.push_back((t_s, s.position));
            }
            while trail.front().is_some_and(|(t, _)| t_s - t > TRAIL_S) {
                trail.pop_front();
            }
        }
        let (sin, cos) = s.heading_rad.sin_cos();
        LocationFix {
            timestamp: Time::at(t_s),
            frame_id: format!("uav{}", u.id + 1),
            latitude: round7(g.lat_deg),
            longitude: round7(g.lon_deg),
            altitude: (g.alt_m * 100.0).round() / 100.0,
            position_covariance: [0.0; 9],
            position_covariance_type: 0,
            heading: f64::from(Course::from_heading_rad(s.heading_rad).rad()),
            velocity: Vector3 { x: f64::from(s.speed_m_s * cos), y: f64::from(s.speed_m_s * sin), z: 0.0 },
        }
    }

    /// The true front as GeoJSON polygons.
    pub fn fire<'r>(&self, rings: impl Iterator<Item = &'r [Vec2]>) -> GeoJson {
        let polygons: Vec<Value> =
            rings.filter(|r| r.len() >= 3).map(|r| self.ring(r.iter().copied())).collect();
        let features =
            vec![feature("true front", "#e61a00", json!({"type": "MultiPolygon", "coordinates": polygons}))];
        collection(features)
    }

    /// One UAV's believed front, footprint, planned path and trail.
    pub fn uav(&self, u: &UavTick<'_>) -> GeoJson {
        let k = u.id + 1;
        let belief: Vec<Value> = u
            .computer
            .map()
            .rings()
            .filter(|r| r.len() >= 3)
            .map(|r| self.ring(r.iter().map(|p| p.position)))
            .collect();
        let footprint = self.ring(u.footprint.iter().copied());
        let mut plan = vec![self.lon_lat(u.state.position)];
        plan.extend(u.output.plan.positions().iter().map(|&p| self.lon_lat(p)));
        let mut trail: Vec<[f64; 2]> = self
            .trails
            .get(u.id)
            .map(|t| t.iter().map(|&(_, p)| self.lon_lat(p)).collect())
            .unwrap_or_default();
        trail.push(self.lon_lat(u.state.position));
        let features = vec![
            feature(
                &format!("uav{k} believed front"),
                "#ff9900",
                json!({"type": "MultiPolygon", "coordinates": belief}),
            ),
            feature(
                &format!("uav{k} footprint"),
                "#1f77b4",
                json!({"type": "Polygon", "coordinates": footprint}),
            ),
            feature(
                &format!("uav{k} planned path"),
                "#2ca02c",
                json!({"type": "LineString", "coordinates": plan}),
            ),
            feature(&format!("uav{k} path"), "#555555", json!({"type": "LineString", "coordinates": trail})),
        ];
        collection(features)
    }

    /// A closed ring `[[lon, lat], …]`, counter-clockwise as RFC 7946 asks for exteriors.
    fn ring(&self, points: impl Iterator<Item = Vec2>) -> Value {
        let mut ring: Vec<[f64; 2]> = points.map(|p| self.lon_lat(p)).collect();
        if let Some(&first) = ring.first() {
            ring.push(first);
        }
        json!([ring])
    }
}

fn feature(name: &str, colour: &str, geometry: Value) -> Value {
    json!({
        "type": "Feature",
        "properties": {"name": name, "style": {"color": colour}},
        "geometry": geometry,
    })
}

fn collection(features: Vec<Value>) -> GeoJson {
    let fc = json!({"type": "FeatureCollection", "features": features});
    GeoJson { geojson: fc.to_string() }
}

fn round7(deg: f64) -> f64 {
    (deg * 1e7).round() / 1e7
}

/// A Foxglove `time`: seconds and nanoseconds.
#[derive(Clone, Copy, Serialize)]
pub(crate) struct Time {
    pub(super) sec: u64,
    pub(super) nsec: u32,
}

impl Time {
    pub(crate) fn at(t_s: f64) -> Self {
        let ns = nanos(t_s);
        Self { sec: ns / 1_000_000_000, nsec: (ns % 1_000_000_000) as u32 }
    }

    pub(super) const ZERO: Self = Self { sec: 0, nsec: 0 };
}

/// `t_s` in whole nanoseconds (0 before 0).
pub(super) fn nanos(t_s: f64) -> u64 {
    (t_s.max(0.0) * 1e9).round() as u64
}
