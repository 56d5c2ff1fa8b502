//! Fire fronts as GeoJSON, and perimeters other tools write as GeoJSON.
//!
//! **Export**: a `FeatureCollection` with one `Feature` per frame, its geometry a
//! `MultiPolygon` (one polygon per ring, no holes, rings closed as GeoJSON requires and
//! counter-clockwise as RFC 7946 asks for exteriors) and its `t_s` property the frame time.
//! Coordinates are either the local metric frame (`[x_m, y_m]`, for our own tools; RFC 7946
//! expects WGS84, so GIS tools will need to be told) or WGS84 `[lon, lat]` through a
//! [`GeoOrigin`].
//!
//! **Import**: `Polygon`/`MultiPolygon` (exterior rings; holes are dropped, as in the fronts
//! CSV), closed `LineString`/`MultiLineString` perimeters, nested `GeometryCollection`s; the
//! time from a property (`t_s` or `time` by default, or a name given), as seconds since
//! ignition or as an ISO-8601 date-time taken relative to a given ignition time. Features of
//! equal time are merged into one front; fronts come out sorted by time.
//!
//! **WGS84 ↔ local**: [`firetrack_core::geo`], the origin's tangent plane (4.1 mm short at
//! 10 km; its module docs give the error budget).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)
)]

use super::fronts::{Front, Ring};
use crate::input;
use ::geojson::{
    Feature, FeatureCollection, GeoJson, Geometry, GeometryValue, JsonObject, JsonValue, Position,
};
use std::fmt;
use std::io::Read;
use std::path::Path;

/// The tie between WGS84 and the local frame: core's tangent-plane origin (one conversion for
/// the flight computer and the host).
pub use firetrack_core::geo::{Geodetic, Origin as GeoOrigin};

/// The coordinates a file is in.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Crs {
    /// The local ENU frame, m (x east, y north).
    #[default]
    Local,
    /// WGS84 longitude, latitude in degrees, tied to the local frame by the origin.
    Wgs84(GeoOrigin),
}

impl Crs {
    /// Local metres of a file's coordinate pair (`x`, `y` or `lon`, `lat`).
    pub fn to_local(&self, a: f64, b: f64) -> (f64, f64) {
        match self {
            Crs::Local => (a, b),
            Crs::Wgs84(o) => o.to_local(Geodetic { lat_deg: b, lon_deg: a, alt_m: 0.0 }),
        }
    }

    /// A file's coordinate pair for a local position.
    pub fn from_local(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        match self {
            Crs::Local => (x_m, y_m),
            Crs::Wgs84(o) => {
                let g = o.to_wgs84(x_m, y_m);
                (g.lon_deg, g.lat_deg)
            }
        }
    }
}

/// Seconds since 1970-01-01T00:00:00Z of an ISO-8601 / RFC 3339 date-time
/// `YYYY-MM-DDTHH:MM[:SS[.fff]][Z|±HH[:MM]]` (a space may replace `T`; no offset means UTC).
pub fn parse_iso8601_unix_s(text: &str) -> Option<f64> {
    let b = text.trim().as_bytes();
    let num = |range: std::ops::Range<usize>| -> Option<i64> {
        let digits = b.get(range)?;
        digits
            .iter()
            .all(u8::is_ascii_digit)
            .then(|| digits.iter().fold(0i64, |a, d| a * 10 + i64::from(d - b'0')))
    };
    let year = num(0..4)?;
    let month = num(5..7)?;
    let day = num(8..10)?;
    if b.get(4) != Some(&b'-') || b.get(7) != Some(&b'-') || !matches!(b.get(10), Some(b'T' | b't' | b' ')) {
        return None;
    }
    let hour = num(11..13)?;
    if b.get(13) != Some(&b':') {
        return None;
    }
    let minute = num(14..16)?;
    let mut i = 16;
    let mut second = 0.0;
    if b.get(i) == Some(&b':') {
        second = num(17..19)? as f64;
        i = 19;
        if b.get(i) == Some(&b'.') {
            let start = i + 1;
            let mut end = start;
            while b.get(end).is_some_and(u8::is_ascii_digit) {
                end += 1;
            }
            let frac: f64 = std::str::from_utf8(b.get(i..end)?).ok()?.parse().ok()?;
            if end == start {
                return None;
            }
            second += frac;
            i = end;
        }
    }
    let offset_s = match b.get(i) {
        None => 0,
        Some(b'Z' | b'z') if i + 1 == b.len() => 0,
        Some(&sign @ (b'+' | b'-')) => {
            let oh = num(i + 1..i + 3)?;
            let om = match b.get(i + 3) {
                None => 0,
                Some(b':') if b.len() == i + 6 => num(i + 4..i + 6)?,
                Some(_) if b.len() == i + 5 => num(i + 3..i + 5)?,
                Some(_) => return None,
            };
            if oh > 23 || om > 59 {
                return None;
            }
            let s = oh * 3600 + om * 60;
            if sign == b'-' { -s } else { s }
        }
        Some(_) => return None,
    };
    let leap = (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
    let month_days = [31, if leap { 29 } else { 28 }, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31];
    let max_day = *month_days.get(usize::try_from(month - 1).ok()?)?;
    if day < 1 || day > max_day || hour > 23 || minute > 59 || second >= 61.0 {
        return None;
    }
    let days = days_from_civil(year, month, day);
    Some((days * 86_400 + hour * 3600 + minute * 60 - offset_s) as f64 + second)
}

/// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's algorithm).
fn days_from_civil(year: i64, month: i64, day: i64) -> i64 {
    let y = if month <= 2 { year - 1 } else { year };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (month + 9) % 12;
    let doy = (153 * mp + 2) / 5 + day - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

// ---------------------------------------------------------------------------------------------
// Export
// ---------------------------------------------------------------------------------------------

/// Why fronts could not be exported.
#[derive(Debug)]
pub enum WriteError {
    /// Frame `frame` holds a non-finite time or coordinate (JSON has no NaN).
    NotFinite {
        /// Frame index.
        frame: usize,
    },
    /// Serialising or writing failed.
    Io(std::io::Error),
}

impl fmt::Display for WriteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotFinite { frame } => write!(f, "frame {frame} holds a non-finite time or coordinate"),
            Self::Io(e) => write!(f, "writing GeoJSON failed: {e}"),
        }
    }
}

impl std::error::Error for WriteError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Io(e) => Some(e),
            Self::NotFinite { .. } => None,
        }
    }
}

/// The fronts as a `FeatureCollection`, one feature per frame.
///
/// # Errors
/// [`WriteError::NotFinite`] for a NaN or infinite time or coordinate.
pub fn to_feature_collection(fronts: &[Front], crs: &Crs) -> Result<FeatureCollection, WriteError> {
    let mut features = Vec::with_capacity(fronts.len());
    for (frame, front) in fronts.iter().enumerate() {
        let t = serde_json::Number::from_f64(front.t_s).ok_or(WriteError::NotFinite { frame })?;
        let mut polygons = Vec::with_capacity(front.rings.len());
        for ring in &front.rings {
            let mut coords: Vec<Position> = Vec::with_capacity(ring.len() + 1);
            for &(x, y) in ring.points_m.iter().chain(ring.points_m.first()) {
                let (a, b) = crs.from_local(x, y);
                if !(a.is_finite() && b.is_finite()) {
                    return Err(WriteError::NotFinite { frame });
                }
                coords.push(Position::from([a, b]));
            }
            polygons.push(vec![coords]);
        }
        let mut properties = JsonObject::new();
        properties.insert("t_s".to_owned(), JsonValue::Number(t));
        features.push(Feature {
            bbox: None,
            geometry: Some(Geometry::new(GeometryValue::MultiPolygon { coordinates: polygons })),
            id: None,
            properties: Some(properties),
            foreign_members: None,
        });
    }
    Ok(FeatureCollection { bbox: None, features, foreign_members: None })
}

/// The fronts as GeoJSON text.
///
/// # Errors
/// As [`to_feature_collection`].
pub fn to_string(fronts: &[Front], crs: &Crs) -> Result<String, WriteError> {
    let fc = to_feature_collection(fronts, crs)?;
    serde_json::to_string(&GeoJson::FeatureCollection(fc)).map_err(|e| WriteError::Io(e.into()))
}

/// Writes the fronts as GeoJSON to `path`.
///
/// # Errors
/// As [`to_feature_collection`], plus failures to write the file.
pub fn write_path(path: &Path, fronts: &[Front], crs: &Crs) -> Result<(), WriteError> {
    std::fs::write(path, to_string(fronts, crs)?).map_err(WriteError::Io)
}

// ---------------------------------------------------------------------------------------------
// Import
// ---------------------------------------------------------------------------------------------

/// How perimeters are read.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReadOptions {
    /// The property holding the time; `None` tries `t_s`, then `time`.
    pub time_property: Option<String>,
    /// Ignition time, s since the Unix epoch, for date-time properties
    /// (see [`parse_iso8601_unix_s`]); `None` accepts only seconds since ignition.
    pub ignition_unix_s: Option<f64>,
    /// The coordinates' frame.
    pub crs: Crs,
}

/// Property names tried, in order, when [`ReadOptions::time_property`] is `None`.
pub const DEFAULT_TIME_PROPERTIES: [&str; 2] = ["t_s", "time"];

/// What is wrong with a perimeter file.
#[derive(Clone, Debug, PartialEq)]
pub enum ReadErrorKind {
    /// The file could not be read.
    Io(String),
    /// More than [`MAX_GEOJSON_BYTES`].
    Refused(input::Refusal),
    /// Not valid JSON, or not valid GeoJSON.
    Json {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message (an [`input::message`]: it may quote the file).
        message: String,
    },
    /// A bare geometry: there is no property to take the time from.
    NoFeatures,
    /// A feature without the time property.
    MissingTime(String),
    /// A time property that is neither seconds nor a date-time.
    BadTime(String),
    /// A date-time, but no ignition time was given to measure it from.
    NeedIgnitionTime(String),
    /// A feature with a null geometry.
    NoGeometry,
    /// Points and multipoints do not make a perimeter.
    UnsupportedGeometry(&'static str),
    /// A coordinate that is not finite (or a position with fewer than 2 numbers).
    BadCoordinate,
    /// A ring with fewer than 3 distinct points.
    RingTooShort(usize),
    /// The feature's ring (0-based, in the order the geometry lists them) crosses or touches
    /// itself.
    RingNotSimple(usize),
}

/// A bad perimeter file: which file, which feature and why.
pub type ReadError = input::ReadError<ReadErrorKind>;

impl fmt::Display for ReadErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io(msg) => write!(f, "read failed: {msg}"),
            Self::Refused(r) => write!(f, "{r}"),
            Self::Json { line, column, message } => write!(f, "line {line}, column {column}: {message}"),
            Self::NoFeatures => write!(f, "a bare geometry has no time property: expected features"),
            Self::MissingTime(names) => write!(f, "no time property (tried {names})"),
            Self::BadTime(text) => write!(f, "time `{text}` is neither seconds nor an ISO-8601 date-time"),
            Self::NeedIgnitionTime(text) => {
                write!(f, "date-time `{text}` needs an ignition time to measure from")
            }
            Self::NoGeometry => write!(f, "feature has no geometry"),
            Self::UnsupportedGeometry(kind) => write!(f, "a {kind} is not a perimeter"),
            Self::BadCoordinate => write!(f, "coordinate not finite or position with fewer than 2 numbers"),
            Self::RingTooShort(n) => write!(f, "ring with {n} distinct point(s), a ring needs at least 3"),
            Self::RingNotSimple(ring) => write!(f, "{}", not_simple(*ring)),
        }
    }
}

impl input::Reason for ReadErrorKind {
    const ITEM: &'static str = "feature";
}

/// Most bytes of GeoJSON the reader takes. Parsing holds about twice the text (the
/// `geojson` crate buffers each object whole before it knows its type), so this bounds the
/// memory of a file that is JSON but not perimeters to about 100 MB; it is twice our own
/// export of `three-zones` every 10 s (23 MB).
pub const MAX_GEOJSON_BYTES: u64 = 48 << 20;

/// Reads perimeters from a GeoJSON file.
///
/// # Errors
/// [`ReadError`] naming the file, the feature and the reason.
///
/// # Memory
/// A file past [`MAX_GEOJSON_BYTES`] is refused from its size, before it is read. The JSON
/// is then checked as a stream, holding nothing: a file that is not JSON (a binary file, a
/// cut-off one) is refused at its first bad byte having held one buffer of it. Only JSON is
/// parsed, as a stream again, which holds about twice its size.
pub fn read_path(path: &Path, options: &ReadOptions) -> Result<Vec<Front>, ReadError> {
    let name = path.display().to_string();
    let err = |kind| ReadError::of_file(&name, kind);
    let io_err = |e: std::io::Error| err(ReadErrorKind::Io(input::message(&e.to_string())));
    let too_large = || {
        err(ReadErrorKind::Refused(input::Refusal::TooLarge {
            limit_bytes: MAX_GEOJSON_BYTES,
            unpacked: false,
        }))
    };
    let file = std::fs::File::open(path).map_err(io_err)?;
    if file.metadata().map_err(io_err)?.len() > MAX_GEOJSON_BYTES {
        return Err(too_large());
    }
    // Syntax first, holding nothing; then the parse. Each reads through `take`: the size of a
    // pipe or a device is not known beforehand, the count read decides.
    let mut stream = std::io::BufReader::new(&file).take(MAX_GEOJSON_BYTES + 1);
    let syntax = serde_json::from_reader::<_, serde::de::IgnoredAny>(&mut stream);
    if stream.limit() == 0 {
        return Err(too_large());
    }
    syntax.map_err(|e| err(json_error(&e)))?;
    let file = std::fs::File::open(path).map_err(io_err)?;
    let mut stream = std::io::BufReader::new(file).take(MAX_GEOJSON_BYTES + 1);
    let gj = serde_json::from_reader::<_, GeoJson>(&mut stream);
    if stream.limit() == 0 {
        return Err(too_large());
    }
    fronts_of(gj.map_err(|e| err(json_error(&e)))?, &name, options)
}

fn json_error(e: &serde_json::Error) -> ReadErrorKind {
    ReadErrorKind::Json { line: e.line(), column: e.column(), message: input::message(&e.to_string()) }
}

/// Reads perimeters from GeoJSON text; `file` names it in errors.
///
/// # Errors
/// As [`read_path`].
pub fn parse(text: &str, file: &str, options: &ReadOptions) -> Result<Vec<Front>, ReadError> {
    let gj: GeoJson = serde_json::from_str(text).map_err(|e| ReadError::of_file(file, json_error(&e)))?;
    fronts_of(gj, file, options)
}

/// The fronts of a parsed document.
fn fronts_of(gj: GeoJson, file: &str, options: &ReadOptions) -> Result<Vec<Front>, ReadError> {
    let err = |feature: Option<usize>, kind| ReadError::in_item(file, feature, kind);
    let features = match gj {
        GeoJson::FeatureCollection(fc) => fc.features,
        GeoJson::Feature(f) => vec![f],
        GeoJson::Geometry(_) => return Err(err(None, ReadErrorKind::NoFeatures)),
    };
    let mut timed = Vec::with_capacity(features.len());
    for (i, feature) in features.iter().enumerate() {
        let t_s = feature_time(feature, options).map_err(|kind| err(Some(i), kind))?;
        let geometry = feature.geometry.as_ref().ok_or_else(|| err(Some(i), ReadErrorKind::NoGeometry))?;
        let mut rings = Vec::new();
        collect_rings(&geometry.value, &options.crs, &mut rings).map_err(|kind| err(Some(i), kind))?;
        timed.push((t_s, rings));
    }
    Ok(group_by_time(timed))
}

/// Sorts `(time, rings)` by time and merges equal times into one front.
pub(crate) fn group_by_time(mut timed: Vec<(f64, Vec<Ring>)>) -> Vec<Front> {
    timed.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut fronts: Vec<Front> = Vec::new();
    for (t_s, rings) in timed {
        match fronts.last_mut() {
            Some(front) if front.t_s == t_s => front.rings.extend(rings),
            _ => fronts.push(Front { t_s, rings }),
        }
    }
    fronts
}

fn feature_time(feature: &Feature, options: &ReadOptions) -> Result<f64, ReadErrorKind> {
    let names: Vec<&str> = match &options.time_property {
        Some(name) => vec![name.as_str()],
        None => DEFAULT_TIME_PROPERTIES.to_vec(),
    };
    let value = names
        .iter()
        .find_map(|n| feature.property(n).filter(|v| !v.is_null()))
        .ok_or_else(|| ReadErrorKind::MissingTime(tried(&names)))?;
    match value {
        JsonValue::Number(n) => {
            n.as_f64().filter(|t| t.is_finite()).ok_or_else(|| ReadErrorKind::BadTime(n.to_string()))
        }
        JsonValue::String(s) => time_from_text(s, options.ignition_unix_s),
        other => Err(ReadErrorKind::BadTime(input::excerpt(other.to_string().as_bytes()))),
    }
}

/// The names tried for a time, quoted, as errors list them.
pub(crate) fn tried(names: &[&str]) -> String {
    names.iter().map(|n| format!("`{}`", input::excerpt(n.as_bytes()))).collect::<Vec<_>>().join(", ")
}

/// Seconds since ignition from text: a number of seconds, or a date-time less the ignition.
pub(crate) fn time_from_text(text: &str, ignition_unix_s: Option<f64>) -> Result<f64, ReadErrorKind> {
    let quoted = || input::excerpt(text.as_bytes());
    if let Ok(t) = text.trim().parse::<f64>() {
        return if t.is_finite() { Ok(t) } else { Err(ReadErrorKind::BadTime(quoted())) };
    }
    let unix_s = parse_iso8601_unix_s(text).ok_or_else(|| ReadErrorKind::BadTime(quoted()))?;
    let ignition = ignition_unix_s.ok_or_else(|| ReadErrorKind::NeedIgnitionTime(quoted()))?;
    Ok(unix_s - ignition)
}

fn collect_rings(value: &GeometryValue, crs: &Crs, rings: &mut Vec<Ring>) -> Result<(), ReadErrorKind> {
    match value {
        GeometryValue::Polygon { coordinates } => {
            if let Some(exterior) = coordinates.first() {
                rings.push(ring_from(exterior, crs, rings.len())?);
            }
        }
        GeometryValue::MultiPolygon { coordinates } => {
            for polygon in coordinates {
                if let Some(exterior) = polygon.first() {
                    rings.push(ring_from(exterior, crs, rings.len())?);
                }
            }
        }
        GeometryValue::LineString { coordinates } => rings.push(ring_from(coordinates, crs, rings.len())?),
        GeometryValue::MultiLineString { coordinates } => {
            for line in coordinates {
                rings.push(ring_from(line, crs, rings.len())?);
            }
        }
        GeometryValue::GeometryCollection { geometries } => {
            for g in geometries {
                collect_rings(&g.value, crs, rings)?;
            }
        }
        GeometryValue::Point { .. } => return Err(ReadErrorKind::UnsupportedGeometry("Point")),
        GeometryValue::MultiPoint { .. } => return Err(ReadErrorKind::UnsupportedGeometry("MultiPoint")),
    }
    Ok(())
}

fn ring_from(positions: &[Position], crs: &Crs, index: usize) -> Result<Ring, ReadErrorKind> {
    let pairs = positions.iter().map(|p| match p.as_slice() {
        [a, b, ..] if a.is_finite() && b.is_finite() => Ok((*a, *b)),
        _ => Err(ReadErrorKind::BadCoordinate),
    });
    ring_from_pairs(pairs, crs, index)
}

/// Why ring `index` of a feature or record is refused.
pub(crate) fn not_simple(index: usize) -> String {
    format!("ring {index} crosses or touches itself: a perimeter's ring must bound one region")
}

/// A counter-clockwise ring from a file's coordinate pairs, closing point and repeats dropped;
/// `index` is its place among its feature's rings, for the error when it is not simple.
pub(crate) fn ring_from_pairs(
    pairs: impl Iterator<Item = Result<(f64, f64), ReadErrorKind>>,
    crs: &Crs,
    index: usize,
) -> Result<Ring, ReadErrorKind> {
    let mut points = Vec::new();
    for pair in pairs {
        let (a, b) = pair?;
        let p = crs.to_local(a, b);
        if !(p.0.is_finite() && p.1.is_finite()) {
            return Err(ReadErrorKind::BadCoordinate);
        }
        points.push(p);
    }
    points.dedup();
    while points.len() > 1 && points.first() == points.last() {
        points.pop();
    }
    if points.len() < 3 {
        return Err(ReadErrorKind::RingTooShort(points.len()));
    }
    if !super::simple::is_simple(&points) {
        return Err(ReadErrorKind::RingNotSimple(index));
    }
    Ok(Ring::new(points).into_ccw())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x0: f64, y0: f64, side: f64) -> Ring {
        Ring::new(vec![(x0, y0), (x0 + side, y0), (x0 + side, y0 + side), (x0, y0 + side)])
    }

    #[test]
    fn crs_reads_lon_lat_and_writes_it_back() {
        // GeoJSON's order is [lon, lat]: 0.01° of longitude on the equator is 1113.2 m east.
        let crs = Crs::Wgs84(
            GeoOrigin::new(Geodetic { lat_deg: 0.0, lon_deg: 0.0, alt_m: 0.0 }, (0.0, 0.0)).expect("valid"),
        );
        let (x, y) = crs.to_local(0.01, 0.0);
        assert!((x - 1113.1949).abs() < 1e-3 && y.abs() < 1e-9, "({x}, {y})");
        let (lon, lat) = crs.from_local(x, y);
        assert!((lon - 0.01).abs() < 1e-12 && lat.abs() < 1e-12);
    }

    #[test]
    fn iso8601_times() {
        assert_eq!(parse_iso8601_unix_s("1970-01-01T00:00:00Z"), Some(0.0));
        // Well-known epoch values.
        assert_eq!(parse_iso8601_unix_s("2000-01-01T00:00:00Z"), Some(946_684_800.0));
        assert_eq!(parse_iso8601_unix_s("2024-02-29 12:00"), Some(1_709_208_000.0));
        assert_eq!(parse_iso8601_unix_s("2024-07-01T12:30:00+02:00"), Some(1_719_829_800.0));
        assert_eq!(parse_iso8601_unix_s("2024-07-01T10:30:00.5Z"), Some(1_719_829_800.5));
        assert_eq!(parse_iso8601_unix_s("2024-07-01T05:30:00-0500"), Some(1_719_829_800.0));
        assert_eq!(parse_iso8601_unix_s("1969-12-31T23:59:59Z"), Some(-1.0));
        for bad in ["2023-02-29T00:00Z", "2024-13-01T00:00Z", "2024-01-01", "2024-01-01T25:00", "yesterday"] {
            assert_eq!(parse_iso8601_unix_s(bad), None, "{bad}");
        }
    }

    #[test]
    fn export_then_read_back_local_and_wgs84() {
        let fronts = vec![
            Front { t_s: 0.0, rings: vec![square(100.0, 100.0, 30.0)] },
            Front { t_s: 600.0, rings: vec![square(0.0, 0.0, 300.0), square(1000.0, 0.0, 60.0)] },
        ];
        let text = to_string(&fronts, &Crs::Local).expect("exports");
        let back = parse(&text, "mem", &ReadOptions::default()).expect("reads");
        assert_eq!(back, fronts);

        let crs = Crs::Wgs84(
            GeoOrigin::new(Geodetic { lat_deg: 42.3, lon_deg: 9.15, alt_m: 0.0 }, (3000.0, 3000.0))
                .expect("valid"),
        );
        let text = to_string(&fronts, &crs).expect("exports");
        let back = parse(&text, "mem", &ReadOptions { crs, ..ReadOptions::default() }).expect("reads");
        assert_eq!(back.len(), 2);
        for (a, b) in fronts.iter().zip(&back) {
            assert_eq!(a.t_s, b.t_s);
            for (ra, rb) in a.rings.iter().zip(&b.rings) {
                for (pa, pb) in ra.points_m.iter().zip(&rb.points_m) {
                    assert!((pa.0 - pb.0).abs() < 1e-3 && (pa.1 - pb.1).abs() < 1e-3);
                }
            }
        }
    }

    #[test]
    fn reads_other_tools_perimeters() {
        // Clockwise polygon with a hole, a time as a date-time, features out of order and two
        // features at one time.
        let text = r#"{"type":"FeatureCollection","features":[
          {"type":"Feature","properties":{"when":"2024-07-01T11:00:00Z"},
           "geometry":{"type":"Polygon","coordinates":[
             [[0,0],[0,10],[10,10],[10,0],[0,0]],
             [[2,2],[3,2],[3,3],[2,2]]]}},
          {"type":"Feature","properties":{"when":"2024-07-01T10:30:00Z"},
           "geometry":{"type":"LineString","coordinates":[[0,0],[4,0],[0,4]]}},
          {"type":"Feature","properties":{"when":1800},
           "geometry":{"type":"GeometryCollection","geometries":[
             {"type":"MultiPolygon","coordinates":[[[[20,0],[24,0],[20,4],[20,0]]]]}]}}
        ]}"#;
        let options = ReadOptions {
            time_property: Some("when".to_owned()),
            ignition_unix_s: parse_iso8601_unix_s("2024-07-01T10:30:00Z"),
            crs: Crs::Local,
        };
        let fronts = parse(text, "other.geojson", &options).expect("reads");
        let times: Vec<f64> = fronts.iter().map(|f| f.t_s).collect();
        assert_eq!(times, vec![0.0, 1800.0]);
        assert_eq!(fronts[1].rings.len(), 2);
        assert!(fronts.iter().flat_map(|f| &f.rings).all(Ring::is_ccw));
        // The hole is dropped: the 10 m square's full area.
        assert_eq!(fronts[1].area_m2(), 100.0 + 8.0);
    }

    #[test]
    fn what_a_file_quotes_is_escaped_and_bounded() {
        let long = "9".repeat(5000);
        let cases = [
            // A JSON escape decodes to a control character; the parser's message quotes it.
            (r#"{"type":"Feature\u001b[2J","properties":{},"geometry":null}"#.to_owned(), "\\x1b[2J"),
            (format!(r#"{{"type":"Feature","properties":{{"t_s":"{long}x"}},"geometry":null}}"#), "999…"),
            (
                format!(
                    r#"{{"type":"Feature","properties":{{"t_s":[{}1]}},"geometry":null}}"#,
                    "1,".repeat(2000)
                ),
                "1,1…",
            ),
        ];
        for (text, shown) in cases {
            let e = parse(&text, "other.geojson", &ReadOptions::default()).expect_err(shown);
            let line = e.to_string();
            assert!(line.contains(shown) && !line.contains('\x1b'), "{line}");
            assert!(line.len() < 400, "{} bytes: {line}", line.len());
        }
    }

    #[test]
    fn a_file_that_is_not_json_or_too_large_is_refused_before_it_is_held() {
        let dir = std::env::temp_dir().join(format!("firetrack-geojson-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        // A good file reads as its text parses.
        let good = dir.join("good.geojson");
        let fronts = vec![Front { t_s: 60.0, rings: vec![square(0.1, 0.2, 30.0), square(100.0, 0.0, 7.0)] }];
        let text = to_string(&fronts, &Crs::Local).expect("exports");
        std::fs::write(&good, &text).expect("writes");
        let read = read_path(&good, &ReadOptions::default()).expect("reads");
        assert_eq!(read, parse(&text, "mem", &ReadOptions::default()).expect("parses"));
        assert_eq!(read, fronts);
        let path = dir.join("zeros.geojson");
        let file = std::fs::File::create(&path).expect("creates");
        file.set_len(MAX_GEOJSON_BYTES).expect("sparse");
        let e = read_path(&path, &ReadOptions::default()).expect_err("not JSON");
        assert_eq!(
            e.to_string(),
            format!("{}: line 1, column 1: expected value at line 1 column 1", path.display())
        );
        file.set_len(1 << 30).expect("sparse");
        let e = read_path(&path, &ReadOptions::default()).expect_err("too large");
        assert_eq!(
            e.to_string(),
            format!("{}: larger than 48 MiB, the most this reader takes", path.display())
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn errors_name_the_file_feature_and_reason() {
        let feature = |props: &str, geometry: &str| {
            format!(r#"{{"type":"Feature","properties":{props},"geometry":{geometry}}}"#)
        };
        let point = r#"{"type":"Point","coordinates":[0,0]}"#;
        let line = r#"{"type":"LineString","coordinates":[[0,0],[1,1],[0,0]]}"#;
        let bowtie = r#"{"type":"MultiPolygon","coordinates":[[[[9,9],[10,9],[9,10],[9,9]]],
            [[[0,0],[2,2],[2,0],[0,2],[0,0]]]]}"#;
        let cases = [
            (
                format!(r#"{{"type":"FeatureCollection","features":[{}]}}"#, feature("{}", "null")),
                "other.geojson: feature 0: no time property (tried `t_s`, `time`)",
            ),
            (feature(r#"{"t_s":"soon"}"#, "null"), "feature 0: time `soon` is neither"),
            (feature(r#"{"time":"2024-01-01T00:00Z"}"#, "null"), "needs an ignition time"),
            (feature(r#"{"t_s":1}"#, "null"), "feature 0: feature has no geometry"),
            (feature(r#"{"t_s":1}"#, point), "a Point is not a perimeter"),
            (feature(r#"{"t_s":1}"#, line), "ring with 2 distinct point(s)"),
            (feature(r#"{"t_s":1}"#, bowtie), "feature 0: ring 1 crosses or touches itself"),
            (point.to_owned(), "expected features"),
            ("{\"type\":\n\"Feature\",".to_owned(), "other.geojson: line 2"),
        ];
        for (text, reason) in cases {
            let e = parse(&text, "other.geojson", &ReadOptions::default()).expect_err(reason);
            let shown = e.to_string();
            assert!(shown.starts_with("other.geojson: "), "{shown}");
            assert!(shown.contains(reason), "`{shown}` should contain `{reason}`");
        }
    }
}
