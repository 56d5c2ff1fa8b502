//! The fronts CSV's reader and writer.
//!
//! The reader is a hand-written splitter over one reused line buffer: the format has no
//! quoting, and parsing the four fields in place is what keeps it above 100 MB/s. Gzipped
//! files (`.csv.gz`) are recognised by their magic bytes, not by their name.
//!
//! Lines are read through [`input::read_line`]: a control byte (a binary file) or a line past
//! [`input::MAX_LINE_BYTES`] is refused where it is met, and at most [`MAX_CSV_BYTES`] of CSV
//! are taken, plain or unpacked; a gzip stream is unpacked through [`Read::take`], so a small
//! file that unpacks to gigabytes stops there.

use super::{Front, Ring};
use crate::fire::simple;
use crate::input::{self, Number};
use firetrack_core::tracker::MAX_COORDINATE_M;
use flate2::read::MultiGzDecoder;
use flate2::write::GzEncoder;
use std::fmt;
use std::fs::File;
use std::io::{self, BufRead, BufReader, BufWriter, Read, Write};
use std::path::Path;

/// The header line every fronts CSV starts with.
pub const HEADER: &str = "t_s,ring,x_m,y_m";

// ---------------------------------------------------------------------------------------------
// Reading
// ---------------------------------------------------------------------------------------------

/// What is wrong with a fronts file.
#[derive(Clone, Debug, PartialEq)]
pub enum ReadErrorKind {
    /// The file could not be opened or read (or its gzip stream is corrupt).
    Io(io::ErrorKind, String),
    /// Not text this reader takes (a binary file, a line past its limit), or more of it than
    /// [`MAX_CSV_BYTES`].
    Refused(input::Refusal),
    /// The file holds no bytes (not even a header).
    Empty,
    /// The first line is not `t_s,ring,x_m,y_m`.
    BadHeader(String),
    /// A row without exactly four comma-separated fields.
    FieldCount(usize),
    /// A field that is not a number (`ring` must be a non-negative integer).
    NotNumeric {
        /// Column name.
        column: &'static str,
        /// The text found.
        text: String,
    },
    /// A number that is NaN or infinite.
    NotFinite {
        /// Column name.
        column: &'static str,
    },
    /// A coordinate farther than the flight computer takes ([`MAX_COORDINATE_M`]).
    OutOfRange {
        /// Column name.
        column: &'static str,
        /// The value, m.
        value_m: f64,
    },
    /// A frame time earlier than the frame before it.
    TimeBackwards {
        /// The previous frame's time, s.
        previous_s: f64,
        /// This row's time, s.
        t_s: f64,
    },
    /// A ring closed with fewer than three distinct points.
    RingTooShort {
        /// Frame time, s.
        t_s: f64,
        /// Ring id.
        ring: usize,
        /// Points it had.
        points: usize,
    },
    /// A ring crosses or touches itself: it bounds no one region.
    RingNotSimple {
        /// Frame time, s.
        t_s: f64,
        /// Ring id.
        ring: usize,
    },
    /// A ring id that does not continue the frame's 0, 1, 2, … sequence.
    RingNotContiguous {
        /// Frame time, s.
        t_s: f64,
        /// The id that would have been valid next (the current ring's id + 1, or 0).
        expected: usize,
        /// The id found.
        found: usize,
    },
}

/// A bad fronts file: which file, which line and why.
pub type ReadError = input::ReadError<ReadErrorKind>;

impl fmt::Display for ReadErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io(_, msg) => write!(f, "read failed: {msg}"),
            Self::Refused(r) => write!(f, "{r}"),
            Self::Empty => write!(f, "empty file (expected the header `{HEADER}`)"),
            Self::BadHeader(found) => write!(f, "bad header `{found}` (expected `{HEADER}`)"),
            Self::FieldCount(n) => write!(f, "expected 4 fields (t_s,ring,x_m,y_m), found {n}"),
            Self::NotNumeric { column, text } => write!(f, "column `{column}`: `{text}` is not a number"),
            Self::NotFinite { column } => write!(f, "column `{column}`: value is not finite"),
            Self::OutOfRange { column, value_m } => write!(
                f,
                "column `{column}`: {} m is beyond ±{MAX_COORDINATE_M} m, the flight computer's range",
                Number(*value_m)
            ),
            Self::TimeBackwards { previous_s, t_s } => {
                write!(
                    f,
                    "time goes backwards: t_s {} after a frame at {}",
                    Number(*t_s),
                    Number(*previous_s)
                )
            }
            Self::RingNotSimple { t_s, ring } => write!(
                f,
                "ring {ring} of frame t_s {} crosses or touches itself: a front's ring must bound one region",
                Number(*t_s)
            ),
            Self::RingTooShort { t_s, ring, points } => write!(
                f,
                "ring {ring} of frame t_s {} has {points} point(s), a ring needs at least 3",
                Number(*t_s)
            ),
            Self::RingNotContiguous { t_s, expected, found } => write!(
                f,
                "ring ids not contiguous in frame t_s {}: found ring {found}, expected {expected}",
                Number(*t_s)
            ),
        }
    }
}

impl input::Reason for ReadErrorKind {}

/// Most bytes of CSV the reader takes, plain or unpacked from gzip: twenty times the largest
/// replay we make (the 18000 s `three-zones` fronts every 10 s, 13 MB). A gzip stream that
/// unpacks further is refused there, having held at most [`input::MAX_HELD_BYTES`] of it.
pub const MAX_CSV_BYTES: u64 = 256 << 20;

/// Reads a fronts CSV, plain or gzipped.
///
/// # Errors
/// [`ReadError`] naming the file, the line and the reason of the first bad record.
///
/// # Memory
/// The fronts (16 bytes a point) and one line. A file found bad costs at most
/// [`input::MAX_HELD_BYTES`] whatever its size: past that the rest is only checked, and a good
/// file is read (and unpacked) a second time to keep it.
pub fn read_path(path: &Path) -> Result<Vec<Front>, ReadError> {
    read_path_within(path, MAX_CSV_BYTES, input::MAX_HELD_BYTES)
}

/// [`read_path`] with its limits given.
fn read_path_within(path: &Path, max_bytes: u64, held_bytes: usize) -> Result<Vec<Front>, ReadError> {
    match read_file(path, max_bytes, input::HoldUpTo(held_bytes))? {
        Ok(fronts) => Ok(fronts),
        Err(input::Spent) => {
            let Ok(fronts) = read_file(path, max_bytes, input::HoldAll)?;
            Ok(fronts)
        }
    }
}

fn read_file<H: input::Hold>(
    path: &Path,
    max_bytes: u64,
    hold: H,
) -> Result<Result<Vec<Front>, H::Spent>, ReadError> {
    let name = path.display().to_string();
    let io_err = |e: io::Error| ReadError::of_file(&name, ReadErrorKind::Io(e.kind(), e.to_string()));
    let file = File::open(path).map_err(io_err)?;
    let mut reader = BufReader::with_capacity(1 << 16, file);
    let gzipped = reader.fill_buf().map_err(io_err)?.starts_with(&[0x1f, 0x8b]);
    // Through `take`: past the limit not one byte more is read, or unpacked.
    let limit = Limit { bytes: max_bytes, unpacked: gzipped };
    if gzipped {
        let unpacked = MultiGzDecoder::new(reader).take(max_bytes.saturating_add(1));
        read_held(BufReader::with_capacity(1 << 16, unpacked), &name, limit, hold)
    } else {
        read_held(reader.take(max_bytes.saturating_add(1)), &name, limit, hold)
    }
}

/// Reads a plain fronts CSV from `input`; `file` names it in errors.
///
/// # Errors
/// [`ReadError`] naming `file`, the line and the reason of the first bad record.
///
/// # Memory
/// The fronts as they are read (a bad file costs what was read of it before the fault) and
/// one line of at most [`input::MAX_LINE_BYTES`]; at most [`MAX_CSV_BYTES`] are read.
pub fn read<R: BufRead>(input: R, file: &str) -> Result<Vec<Front>, ReadError> {
    let limit = Limit { bytes: MAX_CSV_BYTES, unpacked: false };
    let Ok(fronts) = read_held(input, file, limit, input::HoldAll)?;
    Ok(fronts)
}

/// How much CSV a read takes.
#[derive(Clone, Copy)]
struct Limit {
    bytes: u64,
    /// The bytes are a gzip stream's, unpacked (for the message).
    unpacked: bool,
}

/// Reads fronts, holding them as `hold` allows: `Ok(Err(spent))` for a good file past the
/// budget, whose rows were checked but not kept.
fn read_held<R: BufRead, H: input::Hold>(
    mut input: R,
    file: &str,
    limit: Limit,
    hold: H,
) -> Result<Result<Vec<Front>, H::Spent>, ReadError> {
    let err = |line: usize, kind: ReadErrorKind| ReadError::at_line(file, line, kind);
    let mut buf = Vec::with_capacity(128);
    let mut line_no = 0usize;
    let mut total_bytes = 0u64;
    let mut read_line = |input: &mut R, buf: &mut Vec<u8>, line_no: usize| -> Result<usize, ReadError> {
        let n = input::read_line(input, buf, input::MAX_LINE_BYTES).map_err(|fault| {
            let kind = match fault {
                input::Fault::Io(e) => ReadErrorKind::Io(e.kind(), e.to_string()),
                input::Fault::Refused(r) => ReadErrorKind::Refused(r),
            };
            err(line_no + 1, kind)
        })?;
        total_bytes += n as u64;
        if total_bytes > limit.bytes {
            let refusal = input::Refusal::TooLarge { limit_bytes: limit.bytes, unpacked: limit.unpacked };
            return Err(err(line_no + 1, ReadErrorKind::Refused(refusal)));
        }
        Ok(n)
    };

    // Header.
    if read_line(&mut input, &mut buf, line_no)? == 0 {
        return Err(err(1, ReadErrorKind::Empty));
    }
    line_no += 1;
    let header = trim(strip_bom(&buf));
    if !header_matches(header) {
        return Err(err(line_no, ReadErrorKind::BadHeader(input::excerpt(header))));
    }

    let mut kept = Kept { fronts: Vec::new(), points: 0, hold, spent: None };
    let mut frame_s: Option<f64> = None;
    let mut ring = RingInProgress::default();
    let mut t_cache = None;
    loop {
        if read_line(&mut input, &mut buf, line_no)? == 0 {
            break;
        }
        line_no += 1;
        let row = trim(&buf);
        if row.is_empty() {
            continue;
        }
        let (t_s, ring_id, x, y) = parse_row(row, &mut t_cache).map_err(|kind| err(line_no, kind))?;
        match frame_s {
            Some(frame) if t_s == frame => {
                if ring_id != ring.id {
                    if ring_id != ring.id + 1 {
                        let kind =
                            ReadErrorKind::RingNotContiguous { t_s, expected: ring.id + 1, found: ring_id };
                        return Err(err(line_no, kind));
                    }
                    let last_line = ring.last_line;
                    kept.ring(ring.finish(t_s).map_err(|kind| err(last_line, kind))?);
                    ring.id = ring_id;
                }
            }
            Some(frame) if t_s < frame => {
                return Err(err(line_no, ReadErrorKind::TimeBackwards { previous_s: frame, t_s }));
            }
            previous => {
                if let Some(frame) = previous {
                    let last_line = ring.last_line;
                    kept.ring(ring.finish(frame).map_err(|kind| err(last_line, kind))?);
                }
                if ring_id != 0 {
                    return Err(err(
                        line_no,
                        ReadErrorKind::RingNotContiguous { t_s, expected: 0, found: ring_id },
                    ));
                }
                ring.id = 0;
                kept.front(t_s);
                frame_s = Some(t_s);
            }
        }
        ring.push((x, y));
        ring.last_line = line_no;
        if kept.point_spends_budget() {
            ring.stop_keeping();
        }
    }
    if let Some(frame) = frame_s {
        let last_line = ring.last_line;
        kept.ring(ring.finish(frame).map_err(|kind| err(last_line, kind))?);
    }
    Ok(kept.finish())
}

/// The fronts read so far, while the budget allows.
struct Kept<H: input::Hold> {
    fronts: Vec<Front>,
    /// Points kept.
    points: usize,
    hold: H,
    spent: Option<H::Spent>,
}

impl<H: input::Hold> Kept<H> {
    fn front(&mut self, t_s: f64) {
        if self.spent.is_none() {
            self.fronts.push(Front { t_s, rings: Vec::new() });
        }
    }

    fn ring(&mut self, ring: Option<Ring>) {
        if let (Some(ring), Some(front)) = (ring, self.fronts.last_mut()) {
            front.rings.push(ring);
        }
    }

    /// Counts a point kept; true when it spends the budget: everything kept is dropped, and
    /// nothing more is kept.
    fn point_spends_budget(&mut self) -> bool {
        if self.spent.is_some() {
            return false;
        }
        self.points += 1;
        match self.hold.hold(self.points.saturating_mul(std::mem::size_of::<(f64, f64)>())) {
            Ok(()) => false,
            Err(spent) => {
                self.spent = Some(spent);
                self.fronts = Vec::new();
                true
            }
        }
    }

    fn finish(self) -> Result<Vec<Front>, H::Spent> {
        match self.spent {
            None => Ok(self.fronts),
            Some(spent) => Err(spent),
        }
    }
}

#[derive(Default)]
struct RingInProgress {
    id: usize,
    /// The points, while they are kept.
    points: Vec<(f64, f64)>,
    /// Once they are not: what [`RingInProgress::finish`] needs of them.
    counted: Option<Counted>,
    last_line: usize,
}

/// A ring's points reduced to what decides whether it is one: its distinct points in a row,
/// the first and the last.
#[derive(Clone, Copy, Default)]
struct Counted {
    first: Option<(f64, f64)>,
    last: Option<(f64, f64)>,
    distinct: usize,
}

impl Counted {
    fn add(&mut self, p: (f64, f64)) {
        if self.last != Some(p) {
            self.first.get_or_insert(p);
            self.last = Some(p);
            self.distinct += 1;
        }
    }
}

impl RingInProgress {
    fn push(&mut self, p: (f64, f64)) {
        match &mut self.counted {
            None => self.points.push(p),
            Some(c) => c.add(p),
        }
    }

    /// Counts the ring's points from now on instead of keeping them.
    fn stop_keeping(&mut self) {
        let mut c = Counted::default();
        for &p in &self.points {
            c.add(p);
        }
        self.points = Vec::new();
        self.counted = Some(c);
    }

    /// Hands the collected points over as a ring (`None` when they are only counted), leaving
    /// an empty buffer for the next one.
    fn finish(&mut self, t_s: f64) -> Result<Option<Ring>, ReadErrorKind> {
        let too_short = |points| ReadErrorKind::RingTooShort { t_s, ring: self.id, points };
        if let Some(c) = self.counted.as_mut() {
            // As below: repeats in a row are one point, and after them a closing point equal
            // to the first can only be the last one.
            let closing = c.distinct > 1 && c.first == c.last;
            let points = c.distinct - usize::from(closing);
            *c = Counted::default();
            return if points < 3 { Err(too_short(points)) } else { Ok(None) };
        }
        let mut points = std::mem::take(&mut self.points);
        // A point repeated in a row is one point (the belief map refuses a ring with a
        // zero-length edge), and a closing point some writers add, although the format says
        // not to repeat it, is dropped: what is left are the ring's distinct vertices.
        points.dedup();
        while points.len() > 1 && points.first() == points.last() {
            points.pop();
        }
        if points.len() < 3 {
            return Err(too_short(points.len()));
        }
        if !simple::is_simple(&points) {
            return Err(ReadErrorKind::RingNotSimple { t_s, ring: self.id });
        }
        // Either orientation is read; the fire's side is the left of a counter-clockwise ring.
        Ok(Some(Ring { points_m: points }.into_ccw()))
    }
}

fn header_matches(header: &[u8]) -> bool {
    let mut names = header.split(|&b| b == b',').map(trim);
    let expected = ["t_s", "ring", "x_m", "y_m"];
    expected.iter().all(|e| names.next() == Some(e.as_bytes())) && names.next().is_none()
}

/// One row's fields; `cache` holds the last time field's text and value, since every point of
/// a frame repeats it.
fn parse_row(
    row: &[u8],
    cache: &mut Option<(Vec<u8>, f64)>,
) -> Result<(f64, usize, f64, f64), ReadErrorKind> {
    let mut fields = row.split(|&b| b == b',');
    let (Some(t), Some(r), Some(x), Some(y), None) =
        (fields.next(), fields.next(), fields.next(), fields.next(), fields.next())
    else {
        return Err(ReadErrorKind::FieldCount(row.split(|&b| b == b',').count()));
    };
    let t_s = match cache {
        Some((bytes, v)) if bytes.as_slice() == t => *v,
        _ => {
            let v = parse_f64(t, "t_s")?;
            *cache = Some((t.to_vec(), v));
            v
        }
    };
    let ring = parse_usize(r)?;
    let x = coordinate(parse_f64(x, "x_m")?, "x_m")?;
    let y = coordinate(parse_f64(y, "y_m")?, "y_m")?;
    Ok((t_s, ring, x, y))
}

/// A coordinate the flight computer can take: a finite `f64` of 1e39 m would reach it as an
/// infinite `f32`.
fn coordinate(value_m: f64, column: &'static str) -> Result<f64, ReadErrorKind> {
    if value_m.abs() <= f64::from(MAX_COORDINATE_M) {
        Ok(value_m)
    } else {
        Err(ReadErrorKind::OutOfRange { column, value_m })
    }
}

fn parse_f64(field: &[u8], column: &'static str) -> Result<f64, ReadErrorKind> {
    let field = trim(field);
    if let Some(v) = fast_decimal(field) {
        return Ok(v);
    }
    let not_numeric = || ReadErrorKind::NotNumeric { column, text: input::excerpt(field) };
    let v: f64 = std::str::from_utf8(field).ok().and_then(|s| s.parse().ok()).ok_or_else(not_numeric)?;
    if v.is_finite() { Ok(v) } else { Err(ReadErrorKind::NotFinite { column }) }
}

/// Exact powers of ten representable in `f64`.
const POW10: [f64; 16] =
    [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15];

/// Plain decimals of at most 15 digits (`-1234.5`), the form the fronts are written in, parsed
/// as `digits / 10^k`: both operands are exact in `f64` and the division is correctly
/// rounded, so the result is the same as `str::parse` (Clinger's fast path) at a fraction of
/// the cost. Anything else (exponents, more digits) goes to `str::parse`.
fn fast_decimal(field: &[u8]) -> Option<f64> {
    let (negative, digits) = match field.split_first() {
        Some((b'-', rest)) => (true, rest),
        Some((b'+', rest)) => (false, rest),
        _ => (false, field),
    };
    let (mut mantissa, mut n_digits, mut frac_digits, mut dot) = (0u64, 0usize, 0usize, false);
    for &b in digits {
        match b {
            b'0'..=b'9' => {
                mantissa = mantissa * 10 + u64::from(b - b'0');
                n_digits += 1;
                frac_digits += usize::from(dot);
                if n_digits > 15 {
                    return None;
                }
            }
            b'.' if !dot => dot = true,
            _ => return None,
        }
    }
    if n_digits == 0 {
        return None;
    }
    let v = mantissa as f64 / POW10.get(frac_digits).copied()?;
    Some(if negative { -v } else { v })
}

fn parse_usize(field: &[u8]) -> Result<usize, ReadErrorKind> {
    let field = trim(field);
    let not_numeric = || ReadErrorKind::NotNumeric { column: "ring", text: input::excerpt(field) };
    if field.is_empty() || field.len() > 12 || !field.iter().all(u8::is_ascii_digit) {
        return Err(not_numeric());
    }
    Ok(field.iter().fold(0usize, |acc, &d| acc * 10 + usize::from(d - b'0')))
}

fn trim(bytes: &[u8]) -> &[u8] {
    bytes.trim_ascii()
}

fn strip_bom(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(&[0xef, 0xbb, 0xbf]).unwrap_or(bytes)
}

// ---------------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------------

/// How finely the writer prints coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Precision {
    /// x, y rounded to 0.1 m, like the reference replay: about a third of the size of
    /// [`Precision::Full`], and far below the 30 m cell the fronts come from.
    Decimetre,
    /// The shortest text that reads back to the same `f64` (an exact round trip).
    Full,
}

/// Why fronts could not be written.
#[derive(Debug)]
pub enum WriteError {
    /// The destination failed.
    Io(io::Error),
    /// Frame `frame` is earlier than the one before it.
    TimeBackwards {
        /// Frame index.
        frame: usize,
    },
    /// A time or coordinate is NaN or infinite.
    NotFinite {
        /// Frame index.
        frame: usize,
    },
    /// A ring with fewer than three points.
    RingTooShort {
        /// Frame index.
        frame: usize,
        /// Ring index within the frame.
        ring: usize,
    },
}

impl fmt::Display for WriteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io(e) => write!(f, "writing fronts failed: {e}"),
            Self::TimeBackwards { frame } => write!(f, "frame {frame} is earlier than the frame before it"),
            Self::NotFinite { frame } => write!(f, "frame {frame} holds a non-finite time or coordinate"),
            Self::RingTooShort { frame, ring } => {
                write!(f, "frame {frame}, ring {ring}: fewer than 3 points")
            }
        }
    }
}

impl std::error::Error for WriteError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Io(e) => Some(e),
            _ => None,
        }
    }
}

impl From<io::Error> for WriteError {
    fn from(e: io::Error) -> Self {
        Self::Io(e)
    }
}

/// Writes fronts as CSV to `out` (buffer it: one `write` per field).
///
/// Everything is checked before the first byte is written, so a rejected set of fronts leaves
/// no half-written file that the reader would then reject.
///
/// # Errors
/// [`WriteError`] for fronts the reader would reject, or a failing destination.
pub fn write<W: Write>(mut out: W, fronts: &[Front], precision: Precision) -> Result<(), WriteError> {
    validate(fronts)?;
    writeln!(out, "{HEADER}")?;
    for front in fronts {
        for (id, ring) in front.rings.iter().enumerate() {
            for &(x, y) in &ring.points_m {
                match precision {
                    Precision::Decimetre => writeln!(out, "{},{id},{x:.1},{y:.1}", front.t_s)?,
                    Precision::Full => writeln!(out, "{},{id},{x},{y}", front.t_s)?,
                }
            }
        }
    }
    out.flush()?;
    Ok(())
}

/// Writes fronts to `path`, gzipped when the name ends in `.gz`.
///
/// # Errors
/// As [`write()`], plus failures to create the file.
pub fn write_path(path: &Path, fronts: &[Front], precision: Precision) -> Result<(), WriteError> {
    validate(fronts)?;
    let file = BufWriter::new(File::create(path)?);
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("gz")) {
        // Buffered in front of the encoder too: it pays a fixed cost per write call, and the
        // CSV writer makes one per field.
        let mut csv = BufWriter::with_capacity(1 << 16, GzEncoder::new(file, flate2::Compression::default()));
        write(&mut csv, fronts, precision)?;
        let gz = csv.into_inner().map_err(io::IntoInnerError::into_error)?;
        gz.finish()?.flush()?;
        Ok(())
    } else {
        write(file, fronts, precision)
    }
}

fn validate(fronts: &[Front]) -> Result<(), WriteError> {
    let mut previous = f64::NEG_INFINITY;
    for (frame, front) in fronts.iter().enumerate() {
        if !front.t_s.is_finite() {
            return Err(WriteError::NotFinite { frame });
        }
        if front.t_s < previous {
            return Err(WriteError::TimeBackwards { frame });
        }
        previous = front.t_s;
        for (ring, r) in front.rings.iter().enumerate() {
            if r.points_m.len() < 3 {
                return Err(WriteError::RingTooShort { frame, ring });
            }
            if r.points_m.iter().any(|(x, y)| !x.is_finite() || !y.is_finite()) {
                return Err(WriteError::NotFinite { frame });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
