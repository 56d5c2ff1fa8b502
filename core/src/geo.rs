//! WGS84 latitude/longitude/height ↔ the local ENU frame about a chosen origin.
//!
//! Geodetic → ECEF → ENU about the origin's tangent plane, and back. The flight frame is that
//! plane, translated so the origin sits at a chosen local position (the map's south-west corner
//! is (0, 0)); a point's height above the plane is dropped for the 2-D ground frame, so a point
//! on the ellipsoid `d` from the origin lands at its orthogonal projection onto the plane:
//!
//! - horizontal distances come out short by about `d³ / 6R²`: **4.1 mm at 10 km**, measured
//!   against PROJ's geodesic distance in the tests below (asserted ≤ 1 cm, well inside the
//!   0.5 m the mission needs);
//! - the dropped height is about `d² / 2R`, 7.8 m at 10 km: irrelevant on a flat map, but the
//!   reason not to use one tangent plane for fires tens of kilometres across.
//!
//! `f64` throughout: at Earth radius `f32` resolves only half a metre. The Cortex-M4F emulates
//! `f64` in software, which is fine here: geodesy runs when a mission is set up and when the
//! host reads or writes maps, never in the control tick.
//!
//! ```
//! use firetrack_core::geo::{Geodetic, Origin};
//! let origin = Origin::new(Geodetic { lat_deg: 42.3, lon_deg: 9.15, alt_m: 0.0 }, (0.0, 0.0)).unwrap();
//! // 10 km due east along the ellipsoid (the geodesic; PROJ's figures, see the tests):
//! let east = Geodetic { lat_deg: 42.29993588022361, lon_deg: 9.271270146364879, alt_m: 0.0 };
//! let (x, y) = origin.to_local(east);
//! assert!((x - 9999.9959).abs() < 1e-3 && y.abs() < 1e-3); // 4.1 mm short of 10 km
//! ```

use crate::frame::Enu;

/// WGS84 semi-major axis, m.
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// First eccentricity squared.
const WGS84_E2: f64 = WGS84_F * (2.0 - WGS84_F);
/// Fixed iteration counts: each step gains ~(d/R)² or better, so these are far past converged
/// for any point within a few hundred kilometres; fixed so the work is bounded.
const GEODETIC_ITERATIONS: usize = 10;
const ELLIPSOID_ITERATIONS: usize = 6;

/// A WGS84 position: latitude and longitude in degrees, height above the ellipsoid in m.
///
/// Named fields, not a `(lat, lon)` pair: GeoJSON writes `[lon, lat]` and maps say
/// "lat, lon", and a swapped pair is a silent 1000-km error.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Geodetic {
    /// Latitude, degrees north.
    pub lat_deg: f64,
    /// Longitude, degrees east.
    pub lon_deg: f64,
    /// Height above the WGS84 ellipsoid, m.
    pub alt_m: f64,
}

/// Earth-centred, Earth-fixed coordinates, m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ecef {
    /// Towards (0°, 0°), m.
    pub x_m: f64,
    /// Towards (0°, 90° E), m.
    pub y_m: f64,
    /// Towards the north pole, m.
    pub z_m: f64,
}

impl Geodetic {
    /// This position in ECEF.
    pub fn to_ecef(self) -> Ecef {
        let (sf, cf) = sin_cos_deg(self.lat_deg);
        let (sl, cl) = sin_cos_deg(self.lon_deg);
        let n = WGS84_A_M / libm::sqrt(1.0 - WGS84_E2 * sf * sf);
        let h = self.alt_m;
        Ecef { x_m: (n + h) * cf * cl, y_m: (n + h) * cf * sl, z_m: (n * (1.0 - WGS84_E2) + h) * sf }
    }
}

impl Ecef {
    /// This point's geodetic position, by fixed-point iteration on the latitude; the height
    /// formula has no `1/cos φ`, so it holds at the poles.
    pub fn to_geodetic(self) -> Geodetic {
        let Self { x_m: x, y_m: y, z_m: z } = self;
        let r = libm::hypot(x, y);
        let lon = libm::atan2(y, x);
        let mut lat = libm::atan2(z, r * (1.0 - WGS84_E2));
        for _ in 0..GEODETIC_ITERATIONS {
            let s = libm::sin(lat);
            let n = WGS84_A_M / libm::sqrt(1.0 - WGS84_E2 * s * s);
            lat = libm::atan2(z + WGS84_E2 * n * s, r);
        }
        let (s, c) = (libm::sin(lat), libm::cos(lat));
        let h = r * c + z * s - WGS84_A_M * libm::sqrt(1.0 - WGS84_E2 * s * s);
        Geodetic { lat_deg: lat.to_degrees(), lon_deg: lon.to_degrees(), alt_m: h }
    }
}

/// Why an origin was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// A latitude, longitude, height or local position is NaN or infinite.
    NotFinite,
    /// Latitude outside [−90°, 90°].
    LatitudeOutOfRange,
    /// Longitude outside [−180°, 180°].
    LongitudeOutOfRange,
}

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::NotFinite => "geographic origin: a coordinate is not finite",
            Self::LatitudeOutOfRange => "geographic origin: latitude outside [-90, 90] degrees",
            Self::LongitudeOutOfRange => "geographic origin: longitude outside [-180, 180] degrees",
        })
    }
}

impl core::error::Error for Error {}

/// The tie between WGS84 and the local frame: the tangent plane at a geodetic origin, placed
/// at `local_m` in the local frame.
///
/// # Memory
/// 96 bytes, `Copy`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Origin {
    at: Geodetic,
    local_m: (f64, f64),
    ecef: Ecef,
    /// sin/cos of the origin's latitude and longitude.
    sin_lat: f64,
    cos_lat: f64,
    sin_lon: f64,
    cos_lon: f64,
}

impl Origin {
    /// The tangent plane at `at`, whose point sits at local (`local_m.0` east, `local_m.1`
    /// north).
    ///
    /// # Errors
    /// [`Error`] for a non-finite value or a latitude / longitude out of range.
    pub fn new(at: Geodetic, local_m: (f64, f64)) -> Result<Self, Error> {
        let finite = [at.lat_deg, at.lon_deg, at.alt_m, local_m.0, local_m.1].iter().all(|v| v.is_finite());
        if !finite {
            return Err(Error::NotFinite);
        }
        if at.lat_deg.abs() > 90.0 {
            return Err(Error::LatitudeOutOfRange);
        }
        if at.lon_deg.abs() > 180.0 {
            return Err(Error::LongitudeOutOfRange);
        }
        let (sin_lat, cos_lat) = sin_cos_deg(at.lat_deg);
        let (sin_lon, cos_lon) = sin_cos_deg(at.lon_deg);
        Ok(Self { at, local_m, ecef: at.to_ecef(), sin_lat, cos_lat, sin_lon, cos_lon })
    }

    /// The geodetic origin.
    pub fn geodetic(&self) -> Geodetic {
        self.at
    }

    /// Where the origin sits in the local frame, m (east, north).
    pub fn local_m(&self) -> (f64, f64) {
        self.local_m
    }

    /// `p` in the local frame: east and north include the origin's local position, up is the
    /// height above the tangent plane. Exact (no projection error).
    pub fn to_enu(&self, p: Geodetic) -> Enu<f64> {
        let q = p.to_ecef();
        let d = [q.x_m - self.ecef.x_m, q.y_m - self.ecef.y_m, q.z_m - self.ecef.z_m];
        let (sf, cf, sl, cl) = (self.sin_lat, self.cos_lat, self.sin_lon, self.cos_lon);
        let [dx, dy, dz] = d;
        Enu {
            east_m: self.local_m.0 + (-sl * dx + cl * dy),
            north_m: self.local_m.1 + (-sf * cl * dx - sf * sl * dy + cf * dz),
            up_m: cf * cl * dx + cf * sl * dy + sf * dz,
        }
    }

    /// The geodetic position of a local-frame point: the exact inverse of [`Origin::to_enu`].
    pub fn from_enu(&self, p: Enu<f64>) -> Geodetic {
        let (e, n, u) = (p.east_m - self.local_m.0, p.north_m - self.local_m.1, p.up_m);
        let (sf, cf, sl, cl) = (self.sin_lat, self.cos_lat, self.sin_lon, self.cos_lon);
        Ecef {
            x_m: self.ecef.x_m - sl * e - sf * cl * n + cf * cl * u,
            y_m: self.ecef.y_m + cl * e - sf * sl * n + cf * sl * u,
            z_m: self.ecef.z_m + cf * n + sf * u,
        }
        .to_geodetic()
    }

    /// Local ground position (east, north), m, of `p`: its projection onto the tangent plane
    /// (its height is dropped).
    pub fn to_local(&self, p: Geodetic) -> (f64, f64) {
        let e = self.to_enu(p);
        (e.east_m, e.north_m)
    }

    /// The point on the ellipsoid (height 0) whose projection is local (`x_m` east, `y_m`
    /// north): the inverse of [`Origin::to_local`] for points on the ellipsoid.
    pub fn to_wgs84(&self, x_m: f64, y_m: f64) -> Geodetic {
        // Walk down the plane's normal until the point is on the ellipsoid (h = 0).
        let mut up_m = 0.0;
        let mut p = self.at;
        for _ in 0..ELLIPSOID_ITERATIONS {
            p = self.from_enu(Enu { east_m: x_m, north_m: y_m, up_m });
            up_m -= p.alt_m;
        }
        Geodetic { alt_m: 0.0, ..p }
    }
}

fn sin_cos_deg(deg: f64) -> (f64, f64) {
    let r = deg.to_radians();
    (libm::sin(r), libm::cos(r))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(lat_deg: f64, lon_deg: f64) -> Geodetic {
        Geodetic { lat_deg, lon_deg, alt_m: 0.0 }
    }

    fn origin(lat: f64, lon: f64, local_m: (f64, f64)) -> Origin {
        Origin::new(at(lat, lon), local_m).unwrap()
    }

    /// Points 10 km from four origins in eight directions, computed once with pyproj 3.7.2
    /// (PROJ 9.5.1), an implementation independent of this one:
    ///
    /// ```text
    /// geod = pyproj.Geod(ellps="WGS84")
    /// lon, lat, _ = geod.fwd(lon0, lat0, azimuth, 10000.0)          # the geodesic, 10 km
    /// t = pyproj.Transformer.from_pipeline("+proj=pipeline +step +proj=cart +ellps=WGS84"
    ///     f" +step +proj=topocentric +ellps=WGS84 +lat_0={lat0} +lon_0={lon0} +h_0=0")
    /// e, n, u = t.transform(lon, lat, 0.0)                           # exact ENU
    /// ```
    ///
    /// Columns: lat0, lon0, azimuth (° from north, clockwise), lat, lon, e, n, u.
    #[rustfmt::skip]
    const REFERENCE_10_KM: [[f64; 8]; 16] = [
        [42.3, 9.15, 0.0, 42.3900252171757, 9.15, -2.205524651799351e-11, 9999.99588534349, -7.856201264158699],
        [42.3, 9.15, 45.0, 42.36362548350484, 9.235837467217983, 7071.06491836377, 7071.064907699865, -7.841784144228768],
        [42.3, 9.15, 90.0, 42.29993588022361, 9.271270146364879, 9999.995915469459, 5.61883073402214e-09, -7.827384009287968],
        [42.3, 9.15, 225.0, 42.23630968737566, 9.064335279209729, -7071.0649183207315, -7071.064907646642, -7.841842387232191],
        [0.0, 0.0, 0.0, 0.09043694695086246, 0.0, 0.0, 9999.995847637896, -7.892110843211412],
        [0.0, 0.0, 90.0, 0.0, 0.08983152841195215, 9999.995903046742, 0.0, -7.83927810844034],
        [0.0, 0.0, 135.0, -0.06394856553739464, 0.06352050910388694, 7071.064905119954, -7071.064885529955, -7.865694476291537],
        [0.0, 0.0, 315.0, 0.06394856553739464, -0.06352050910388694, -7071.064905119954, 7071.064885529955, -7.865694476291537],
        [64.8, -147.7, 45.0, 64.86334860084783, -147.5508728196795, 7071.064929015737, 7071.064925496284, -7.822519364200161],
        [64.8, -147.7, 180.0, 64.71030498201715, -147.7, -5.047695594839752e-11, -9999.995915503092, -7.827349425668672],
        [64.8, -147.7, 270.0, 64.7998509856178, -147.91040170185218, -9999.995925499881, 3.6629694832868154e-09, -7.81776599075751],
        [64.8, -147.7, 315.0, 64.86334860084783, -147.84912718032047, -7071.064929015182, 7071.064925496506, -7.8225193643042985],
        [-33.9, 151.2, 0.0, -33.809844745024854, 151.2, -1.823536877054721e-10, 9999.995873479444, -7.867509351913213],
        [-33.9, 151.2, 90.0, -33.89995255806548, 151.3081163637369, 9999.995911578626, -4.432533451392828e-09, -7.831111276557115],
        [-33.9, 151.2, 135.0, -33.96372484307192, 151.276506795815, 7071.06491422624, -7071.064900775186, -7.84926397067693],
        [-33.9, 151.2, 270.0, -33.89995255806548, 151.09188363626308, -9999.995911578286, -4.563955435799016e-09, -7.831111276754475],
    ];

    /// The bound asserted on the flat frame's distance error at 10 km, m: the mission needs
    /// 0.5 m; a centimetre still leaves the 4.1 mm measured a margin.
    const BOUND_10_KM_M: f64 = 0.01;

    #[test]
    fn enu_matches_proj_and_the_flat_frame_is_within_a_centimetre_at_10_km() {
        let mut worst_distance_m = 0.0f64;
        for [lat0, lon0, az, lat, lon, e, n, u] in REFERENCE_10_KM {
            let o = origin(lat0, lon0, (0.0, 0.0));
            let got = o.to_enu(at(lat, lon));
            // The exact transform agrees with PROJ's to well under a millimetre.
            for (a, b) in [(got.east_m, e), (got.north_m, n), (got.up_m, u)] {
                assert!((a - b).abs() < 1e-4, "({lat0}, {lon0}) az {az}: {a} vs {b}");
            }
            // The flat frame's error: its distance against the 10 km geodesic, and its
            // direction against the geodesic's azimuth.
            let (x, y) = o.to_local(at(lat, lon));
            let distance_error = (libm::hypot(x, y) - 10_000.0).abs();
            worst_distance_m = worst_distance_m.max(distance_error);
            assert!(distance_error <= BOUND_10_KM_M, "{distance_error} m");
            let bearing_deg = libm::atan2(x, y).to_degrees().rem_euclid(360.0);
            let d = (bearing_deg - az + 180.0).rem_euclid(360.0) - 180.0;
            // Meridian convergence over 10 km bends the geodesic by ~0.1° at 65° N; the
            // position error that leaves is what the distance bound above measures.
            assert!(d.abs() < 0.2, "({lat0}, {lon0}) az {az}: bearing {bearing_deg}");
            // And back: the ellipsoid point under the plane point is the reference point.
            let back = o.to_wgs84(x, y);
            assert!((back.lat_deg - lat).abs() < 1e-9 && (back.lon_deg - lon).abs() < 1e-9, "{back:?}");
        }
        // The stated figure: 4.1 mm short at 10 km (d³ / 6R²).
        assert!((worst_distance_m - 0.0041).abs() < 0.0003, "{worst_distance_m}");
    }

    #[test]
    fn enu_against_hand_computed_values_at_the_equator() {
        let o = origin(0.0, 0.0, (0.0, 0.0));
        // North: at the equator the ENU north axis is ECEF z, so n = N(φ)(1 − e²) sin φ with
        // N(φ) = a / √(1 − e² sin² φ), φ = 0.01°: 1105.7427 m (hand-computed; the spherical
        // 1111.9 m is wrong here: WGS84's meridian is flatter at the equator).
        let (_, n) = o.to_local(at(0.01, 0.0));
        assert!((n - 1105.7427).abs() < 1e-3, "{n}");
        // East: on the equator e = a sin λ, λ = 0.01°: 1113.1949 m.
        let (e, _) = o.to_local(at(0.0, 0.01));
        assert!((e - 1113.1949).abs() < 1e-3, "{e}");
        // The local position of the origin is honoured.
        let (x, y) = origin(0.0, 0.0, (3000.0, 3000.0)).to_local(at(0.0, 0.01));
        assert!((x - 4113.1949).abs() < 1e-3 && (y - 3000.0).abs() < 1e-6);
    }

    #[test]
    fn enu_at_mid_latitude_matches_the_meridian_radius() {
        // 45° N: 0.001° north is M·Δφ with the meridian radius
        // M = a(1 − e²)/(1 − e² sin² φ)^{3/2} = 6 367 381.8 m, so 111.1318 m (hand-computed).
        let (e, n) = origin(45.0, 7.0, (0.0, 0.0)).to_local(at(45.001, 7.0));
        assert!(e.abs() < 1e-6, "{e}");
        assert!((n - 111.1318).abs() < 1e-3, "{n}");
    }

    #[test]
    fn round_trips() {
        let o = origin(42.3, 9.15, (3000.0, 3000.0));
        for (x, y) in [(3000.0, 3000.0), (13_000.0, 3000.0), (-7000.0, 10_000.0), (10_000.0, -4000.0)] {
            let p = o.to_wgs84(x, y);
            let (x2, y2) = o.to_local(p);
            assert!((x2 - x).abs() < 1e-3 && (y2 - y).abs() < 1e-3, "({x}, {y}) -> ({x2}, {y2})");
            // Exactly invertible in 3-D, at flight altitude.
            let e = Enu { east_m: x, north_m: y, up_m: 200.0 };
            let back = o.to_enu(o.from_enu(e));
            assert!((back.east_m - x).abs() < 1e-6 && (back.up_m - 200.0).abs() < 1e-6);
        }
        // ECEF round trip, including a pole.
        for (lat, lon, h) in [(42.3, 9.15, 120.0), (-33.9, 151.2, 0.0), (90.0, 0.0, 10.0)] {
            let g = Geodetic { lat_deg: lat, lon_deg: lon, alt_m: h }.to_ecef().to_geodetic();
            assert!((g.lat_deg - lat).abs() < 1e-9 && (g.alt_m - h).abs() < 1e-6, "{g:?}");
            if lat < 90.0 {
                assert!((g.lon_deg - lon).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn bad_origins_are_typed_errors() {
        assert_eq!(Origin::new(at(91.0, 0.0), (0.0, 0.0)), Err(Error::LatitudeOutOfRange));
        assert_eq!(Origin::new(at(0.0, -181.0), (0.0, 0.0)), Err(Error::LongitudeOutOfRange));
        assert_eq!(Origin::new(at(0.0, f64::NAN), (0.0, 0.0)), Err(Error::NotFinite));
        assert_eq!(Origin::new(at(0.0, 0.0), (f64::INFINITY, 0.0)), Err(Error::NotFinite));
    }
}
