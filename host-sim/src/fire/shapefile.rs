//! Fire perimeters from ESRI shapefiles, such as FARSITE's `_Perimeters.shp`: one record per
//! perimeter, its time in the `.dbf` attribute table.
//!
//! Polygon records give their outer rings (holes are dropped, as in the fronts CSV; the
//! shapefile's clockwise outer rings become counter-clockwise), polyline records (FARSITE can
//! write perimeters as lines) give each part as a ring; `M` and `Z` variants are read in 2-D.
//! The time comes from a numeric or text attribute: `t_s` or `time` by default
//! (case-insensitive, as dBase field names are often upper case), or a field and unit given in
//! [`ReadOptions`] — for FARSITE, its elapsed-time field with its unit (e.g. minutes,
//! `time_unit_s = 60`), since the attribute names differ between FARSITE versions. Text
//! attributes may also be ISO-8601 date-times, measured from a given ignition time.
//! Coordinates are local metres or WGS84 (lon, lat) through the same [`Crs`] as GeoJSON.
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)
)]

use super::fronts::{Front, Ring};
use super::geojson::{self, Crs, ReadErrorKind as GeoKind};
use crate::input;
use ::shapefile::dbase::{FieldValue, Record};
use ::shapefile::{Point, PointM, PointZ, PolygonRing, Shape};
use std::fmt;
use std::path::Path;

/// Field names tried, in order, when [`ReadOptions::time_field`] is `None`.
pub const DEFAULT_TIME_FIELDS: [&str; 2] = ["t_s", "time"];

/// How perimeters are read.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadOptions {
    /// The attribute holding the time (matched case-insensitively); `None` tries
    /// [`DEFAULT_TIME_FIELDS`].
    pub time_field: Option<String>,
    /// Seconds per unit of a numeric time attribute (60 for minutes).
    pub time_unit_s: f64,
    /// Ignition time, s since the Unix epoch, for date-time text attributes.
    pub ignition_unix_s: Option<f64>,
    /// The coordinates' frame.
    pub crs: Crs,
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self { time_field: None, time_unit_s: 1.0, ignition_unix_s: None, crs: Crs::Local }
    }
}

/// What is wrong with a perimeter shapefile.
#[derive(Clone, Debug, PartialEq)]
pub enum ReadErrorKind {
    /// The shapefile crate could not read the `.shp`, `.shx` or `.dbf`.
    Shapefile(String),
    /// A record without the time attribute.
    MissingTime(String),
    /// A time attribute that is neither a number nor a date-time (or a dBase date type).
    BadTime(String),
    /// A date-time, but no ignition time was given.
    NeedIgnitionTime(String),
    /// Points and multipatches do not make a perimeter.
    UnsupportedGeometry(String),
    /// A null shape.
    NoGeometry,
    /// A coordinate that is not finite.
    BadCoordinate,
    /// A ring with fewer than 3 distinct points.
    RingTooShort(usize),
    /// The record's ring (0-based, outer rings and parts in file order) crosses or touches
    /// itself.
    RingNotSimple(usize),
}

/// A bad perimeter shapefile: which file (the `.shp`), which record and why.
pub type ReadError = input::ReadError<ReadErrorKind>;

impl fmt::Display for ReadErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Shapefile(msg) => write!(f, "cannot read shapefile: {msg}"),
            Self::MissingTime(names) => write!(f, "no time attribute (tried {names})"),
            Self::BadTime(text) => write!(f, "time `{text}` is neither a number nor an ISO-8601 date-time"),
            Self::NeedIgnitionTime(text) => {
                write!(f, "date-time `{text}` needs an ignition time to measure from")
            }
            Self::UnsupportedGeometry(kind) => write!(f, "a {kind} shape is not a perimeter"),
            Self::NoGeometry => write!(f, "null shape"),
            Self::BadCoordinate => write!(f, "coordinate not finite"),
            Self::RingTooShort(n) => write!(f, "ring with {n} distinct point(s), a ring needs at least 3"),
            Self::RingNotSimple(ring) => write!(f, "{}", geojson::not_simple(*ring)),
        }
    }
}

impl input::Reason for ReadErrorKind {
    const ITEM: &'static str = "record";
}

/// Reads perimeters from `path` (the `.shp`; the `.shx` and `.dbf` beside it), grouped into
/// fronts by time, sorted by time.
///
/// # Errors
/// [`ReadError`] naming the file, the record and the reason.
pub fn read_path(path: &Path, options: &ReadOptions) -> Result<Vec<Front>, ReadError> {
    let file = path.display().to_string();
    let err = |record: Option<usize>, kind| ReadError::in_item(&file, record, kind);
    let crate_err = |e: ::shapefile::Error| ReadErrorKind::Shapefile(input::message(&e.to_string()));
    let mut reader = ::shapefile::Reader::from_path(path).map_err(|e| err(None, crate_err(e)))?;
    let mut timed = Vec::new();
    for (i, item) in reader.iter_shapes_and_records().enumerate() {
        let (shape, record) = item.map_err(|e| err(Some(i), crate_err(e)))?;
        let t_s = record_time(&record, options).map_err(|kind| err(Some(i), kind))?;
        let rings = shape_rings(shape, &options.crs).map_err(|kind| err(Some(i), kind))?;
        timed.push((t_s, rings));
    }
    Ok(geojson::group_by_time(timed))
}

fn record_time(record: &Record, options: &ReadOptions) -> Result<f64, ReadErrorKind> {
    let names: Vec<&str> = match &options.time_field {
        Some(name) => vec![name.as_str()],
        None => DEFAULT_TIME_FIELDS.to_vec(),
    };
    let fields = record.as_ref();
    let value = names
        .iter()
        .find_map(|n| fields.iter().find(|(k, _)| k.trim().eq_ignore_ascii_case(n)).map(|(_, v)| v))
        .ok_or_else(|| ReadErrorKind::MissingTime(geojson::tried(&names)))?;
    let unit = |v: f64| {
        let t = v * options.time_unit_s;
        if t.is_finite() { Ok(t) } else { Err(ReadErrorKind::BadTime(input::Number(v).to_string())) }
    };
    match value {
        FieldValue::Numeric(Some(v)) | FieldValue::Double(v) | FieldValue::Currency(v) => unit(*v),
        FieldValue::Float(Some(v)) => unit(f64::from(*v)),
        FieldValue::Integer(v) => unit(f64::from(*v)),
        FieldValue::Character(Some(text)) | FieldValue::Memo(text) => match text.trim().parse::<f64>() {
            Ok(v) => unit(v),
            Err(_) => geojson::time_from_text(text, options.ignition_unix_s).map_err(|kind| match kind {
                GeoKind::NeedIgnitionTime(t) => ReadErrorKind::NeedIgnitionTime(t),
                _ => ReadErrorKind::BadTime(input::excerpt(text.as_bytes())),
            }),
        },
        FieldValue::Numeric(None) | FieldValue::Float(None) | FieldValue::Character(None) => {
            Err(ReadErrorKind::MissingTime(geojson::tried(&names)))
        }
        other => Err(ReadErrorKind::BadTime(input::excerpt(format!("{other:?}").as_bytes()))),
    }
}

fn shape_rings(shape: Shape, crs: &Crs) -> Result<Vec<Ring>, ReadErrorKind> {
    match shape {
        Shape::Polygon(p) => outer_rings(p.into_inner(), |q: Point| (q.x, q.y), crs),
        Shape::PolygonM(p) => outer_rings(p.into_inner(), |q: PointM| (q.x, q.y), crs),
        Shape::PolygonZ(p) => outer_rings(p.into_inner(), |q: PointZ| (q.x, q.y), crs),
        Shape::Polyline(p) => parts(p.into_inner(), |q: Point| (q.x, q.y), crs),
        Shape::PolylineM(p) => parts(p.into_inner(), |q: PointM| (q.x, q.y), crs),
        Shape::PolylineZ(p) => parts(p.into_inner(), |q: PointZ| (q.x, q.y), crs),
        Shape::NullShape => Err(ReadErrorKind::NoGeometry),
        other => Err(ReadErrorKind::UnsupportedGeometry(other.shapetype().to_string())),
    }
}

fn outer_rings<P: Copy>(
    rings: Vec<PolygonRing<P>>,
    xy: impl Fn(P) -> (f64, f64),
    crs: &Crs,
) -> Result<Vec<Ring>, ReadErrorKind> {
    let outer = rings.into_iter().filter_map(|r| match r {
        PolygonRing::Outer(points) => Some(points),
        PolygonRing::Inner(_) => None,
    });
    parts(outer.collect(), xy, crs)
}

fn parts<P: Copy>(
    parts: Vec<Vec<P>>,
    xy: impl Fn(P) -> (f64, f64),
    crs: &Crs,
) -> Result<Vec<Ring>, ReadErrorKind> {
    parts
        .into_iter()
        .enumerate()
        .map(|(index, part)| {
            let pairs = part.into_iter().map(|p| {
                let (x, y) = xy(p);
                if x.is_finite() && y.is_finite() { Ok((x, y)) } else { Err(GeoKind::BadCoordinate) }
            });
            geojson::ring_from_pairs(pairs, crs, index).map_err(|kind| match kind {
                GeoKind::RingTooShort(n) => ReadErrorKind::RingTooShort(n),
                GeoKind::RingNotSimple(ring) => ReadErrorKind::RingNotSimple(ring),
                _ => ReadErrorKind::BadCoordinate,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::geojson::{GeoOrigin, Geodetic};
    use super::*;
    use ::shapefile::dbase::{FieldName, TableWriterBuilder};
    use ::shapefile::{Polygon, PolylineZ, Writer};
    use std::path::PathBuf;

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("firetrack-shp-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir
    }

    fn field(name: &str) -> FieldName {
        FieldName::try_from(name).expect("valid dBase field name")
    }

    #[test]
    fn polygons_with_seconds_round_trip() {
        let dir = temp_dir("poly");
        let path = dir.join("fire_Perimeters.shp");
        let table = TableWriterBuilder::new().add_numeric_field(field("T_S"), 12, 1);
        let mut writer = Writer::from_path(&path, table).expect("creates");
        // Written out of time order; the 600 s record has a hole, which is dropped.
        let records = [
            (
                600.0,
                vec![
                    PolygonRing::Outer(vec![
                        Point::new(0.0, 0.0),
                        Point::new(300.0, 0.0),
                        Point::new(300.0, 300.0),
                        Point::new(0.0, 300.0),
                    ]),
                    PolygonRing::Inner(vec![
                        Point::new(100.0, 100.0),
                        Point::new(100.0, 200.0),
                        Point::new(200.0, 200.0),
                    ]),
                ],
            ),
            (
                0.0,
                vec![PolygonRing::Outer(vec![
                    Point::new(10.0, 10.0),
                    Point::new(40.0, 10.0),
                    Point::new(40.0, 40.0),
                ])],
            ),
        ];
        for (t, rings) in records {
            let mut record = Record::default();
            record.insert("T_S".to_owned(), FieldValue::Numeric(Some(t)));
            writer.write_shape_and_record(&Polygon::with_rings(rings), &record).expect("writes");
        }
        drop(writer);

        let fronts = read_path(&path, &ReadOptions::default()).expect("reads");
        assert_eq!(fronts.len(), 2);
        assert_eq!((fronts[0].t_s, fronts[1].t_s), (0.0, 600.0));
        assert_eq!(fronts[0].rings.len(), 1);
        assert_eq!(fronts[0].area_m2(), 450.0);
        assert_eq!(fronts[1].rings.len(), 1, "the hole is not a ring of the front");
        assert_eq!(fronts[1].area_m2(), 90_000.0);
        assert!(fronts.iter().flat_map(|f| &f.rings).all(Ring::is_ccw));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn polylines_in_wgs84_with_minutes() {
        let dir = temp_dir("line");
        let path = dir.join("perims.shp");
        let origin = GeoOrigin::new(Geodetic { lat_deg: 42.3, lon_deg: 9.15, alt_m: 0.0 }, (3000.0, 3000.0))
            .expect("valid");
        let square =
            [(3000.0, 3000.0), (3600.0, 3000.0), (3600.0, 3600.0), (3000.0, 3600.0), (3000.0, 3000.0)];
        let points: Vec<PointZ> = square
            .iter()
            .map(|&(x, y)| {
                let g = origin.to_wgs84(x, y);
                PointZ::new(g.lon_deg, g.lat_deg, 0.0, ::shapefile::NO_DATA)
            })
            .collect();
        let table = TableWriterBuilder::new().add_numeric_field(field("ELAPSED"), 10, 0);
        let mut writer = Writer::from_path(&path, table).expect("creates");
        let mut record = Record::default();
        record.insert("ELAPSED".to_owned(), FieldValue::Numeric(Some(90.0)));
        writer.write_shape_and_record(&PolylineZ::new(points), &record).expect("writes");
        drop(writer);

        let options = ReadOptions {
            time_field: Some("elapsed".to_owned()),
            time_unit_s: 60.0,
            crs: Crs::Wgs84(origin),
            ..ReadOptions::default()
        };
        let fronts = read_path(&path, &options).expect("reads");
        assert_eq!(fronts.len(), 1);
        assert_eq!(fronts[0].t_s, 5400.0);
        let ring = &fronts[0].rings[0];
        assert_eq!(ring.len(), 4);
        for (p, q) in ring.points_m.iter().zip(&square) {
            assert!((p.0 - q.0).abs() < 1e-3 && (p.1 - q.1).abs() < 1e-3, "{p:?} vs {q:?}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn errors_name_the_file_record_and_reason() {
        let dir = temp_dir("err");
        let path = dir.join("bad.shp");
        let table = TableWriterBuilder::new().add_character_field(field("NAME"), 10);
        let mut writer = Writer::from_path(&path, table).expect("creates");
        let mut record = Record::default();
        record.insert("NAME".to_owned(), FieldValue::Character(Some("x".to_owned())));
        let ring =
            vec![PolygonRing::Outer(vec![Point::new(0.0, 0.0), Point::new(1.0, 0.0), Point::new(0.0, 1.0)])];
        writer.write_shape_and_record(&Polygon::with_rings(ring), &record).expect("writes");
        drop(writer);
        let e = read_path(&path, &ReadOptions::default()).expect_err("no time field");
        let shown = e.to_string();
        assert!(shown.starts_with(&format!("{}: record 0: no time attribute", path.display())), "{shown}");

        // A ring that crosses itself, named by its place in the record.
        let crossing = dir.join("crossing.shp");
        let table = TableWriterBuilder::new().add_numeric_field(field("T_S"), 10, 0);
        let mut writer = Writer::from_path(&crossing, table).expect("creates");
        let mut record = Record::default();
        record.insert("T_S".to_owned(), FieldValue::Numeric(Some(60.0)));
        let bowtie = [(0.0, 0.0), (0.0, 2.0), (2.0, 0.0), (2.0, 2.0), (0.0, 0.0)];
        let ring = vec![PolygonRing::Outer(bowtie.iter().map(|&(x, y)| Point::new(x, y)).collect())];
        writer.write_shape_and_record(&Polygon::with_rings(ring), &record).expect("writes");
        drop(writer);
        let e = read_path(&crossing, &ReadOptions::default()).expect_err("crosses itself");
        assert_eq!(e.to_string(), format!("{}: record 0: {}", crossing.display(), geojson::not_simple(0)));

        let e = read_path(&dir.join("missing.shp"), &ReadOptions::default()).expect_err("no file");
        assert!(e.to_string().contains("missing.shp: cannot read shapefile"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
