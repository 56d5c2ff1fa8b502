//! ESRI ASCII grids (`.asc`) of fire arrival time, the raster format FARSITE, FlamMap, ForeFire
//! and GIS tools exchange.
//!
//! ```text
//! ncols 200
//! nrows 200
//! xllcorner 0          (or xllcenter: the centre of the south-west cell)
//! yllcorner 0          (or yllcenter)
//! cellsize 30
//! NODATA_value -9999   (optional, default -9999)
//! <nrows lines of ncols values, the first line the northern edge>
//! ```
//!
//! Keys are case-insensitive and may come in any order. Values are arrival times in seconds
//! since ignition; `NODATA_value` marks cells never burned. Each grid row must be on its own
//! line: a row of the wrong length is an error rather than silently shifting every later cell.
//! The whole file is read at once and parsed in place (no allocation per value).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)
)]

use super::raster::Raster;
use firetrack_core::tracker::MAX_COORDINATE_M;
use std::fmt;
use std::io::{self, Write};
use std::path::Path;

/// The no-data marker written, and assumed when a file does not declare one.
pub const DEFAULT_NODATA: f64 = -9999.0;

/// What is wrong with an `.asc` file.
#[derive(Clone, Debug, PartialEq)]
pub enum ReadErrorKind {
    /// The file could not be read.
    Io(io::ErrorKind, String),
    /// No header at all.
    Empty,
    /// A header key this format does not have.
    UnknownKey(String),
    /// A header key given twice (or both the `corner` and `center` form of one).
    DuplicateKey(String),
    /// A required header key missing before the data starts.
    MissingKey(&'static str),
    /// A header value that is not a number, or out of range (sizes must be positive integers,
    /// the cell size positive).
    BadHeaderValue {
        /// The key.
        key: String,
        /// The text found.
        text: String,
    },
    /// A grid value that is not a number.
    NotNumeric {
        /// Column (west → east).
        col: usize,
        /// Row counted from the south, as in [`Raster`].
        row: usize,
        /// The text found.
        text: String,
    },
    /// A grid value that is NaN or infinite.
    NotFinite {
        /// Column.
        col: usize,
        /// Row from the south.
        row: usize,
    },
    /// A negative arrival time that is not the no-data marker.
    NegativeTime {
        /// Column.
        col: usize,
        /// Row from the south.
        row: usize,
        /// The value, s.
        value_s: f64,
    },
    /// A grid row with too few or too many values.
    RowLength {
        /// Row from the south.
        row: usize,
        /// `ncols`.
        expected: usize,
        /// Values found on the line.
        found: usize,
    },
    /// The file ends before `nrows` rows.
    TooFewRows {
        /// `nrows`.
        expected: usize,
        /// Rows found.
        found: usize,
    },
    /// More rows than `nrows`.
    TooManyRows {
        /// `nrows`.
        expected: usize,
    },
    /// A corner of the grid farther than the flight computer takes ([`MAX_COORDINATE_M`]).
    OutOfRange {
        /// The corner, m.
        corner_m: (f64, f64),
    },
    /// `ncols × nrows` more cells than the file has bytes for.
    TooLarge {
        /// `ncols`.
        cols: usize,
        /// `nrows`.
        rows: usize,
        /// Size of the file.
        file_bytes: usize,
    },
}

/// A bad `.asc` file: which file, which line (1-based) and why.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadError {
    /// The file, as given to the reader.
    pub file: String,
    /// 1-based line number (0 for failures not tied to a line, such as opening the file).
    pub line: usize,
    /// The reason.
    pub kind: ReadErrorKind,
}

impl fmt::Display for ReadErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io(_, msg) => write!(f, "read failed: {msg}"),
            Self::Empty => write!(f, "empty file (expected an ESRI ASCII grid header)"),
            Self::UnknownKey(key) => write!(f, "wrong header key `{key}`"),
            Self::DuplicateKey(key) => write!(f, "header key `{key}` given twice"),
            Self::MissingKey(key) => write!(f, "header key `{key}` missing before the data"),
            Self::BadHeaderValue { key, text } => write!(f, "header `{key}`: bad value `{text}`"),
            Self::NotNumeric { col, row, text } => {
                write!(f, "cell (col {col}, row {row} from the south): `{text}` is not a number")
            }
            Self::NotFinite { col, row } => {
                write!(f, "cell (col {col}, row {row} from the south): value is not finite")
            }
            Self::NegativeTime { col, row, value_s } => {
                write!(f, "cell (col {col}, row {row} from the south): negative arrival time {value_s} s")
            }
            Self::RowLength { row, expected, found } => {
                write!(f, "row {row} from the south has {found} values, ncols says {expected}")
            }
            Self::TooFewRows { expected, found } => write!(f, "{found} rows, nrows says {expected}"),
            Self::TooManyRows { expected } => write!(f, "more rows than nrows ({expected})"),
            Self::OutOfRange { corner_m: (x, y) } => write!(
                f,
                "the grid reaches ({x}, {y}) m, beyond ±{MAX_COORDINATE_M} m, the flight computer's range"
            ),
            Self::TooLarge { cols, rows, file_bytes } => {
                write!(f, "{cols} × {rows} cells cannot fit in a file of {file_bytes} bytes")
            }
        }
    }
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}: {}", self.file, self.kind)
        } else {
            write!(f, "{}:{}: {}", self.file, self.line, self.kind)
        }
    }
}

impl std::error::Error for ReadError {}

/// Reads an arrival-time raster from an `.asc` file.
///
/// # Errors
/// [`ReadError`] naming the file, the line and the reason of the first bad header key, value
/// or row.
pub fn read_path(path: &Path) -> Result<Raster, ReadError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| ReadError {
        file: name.clone(),
        line: 0,
        kind: ReadErrorKind::Io(e.kind(), e.to_string()),
    })?;
    parse(&bytes, &name)
}

#[derive(Default)]
struct Header {
    ncols: Option<usize>,
    nrows: Option<usize>,
    /// x of the south-west corner, m (a `center` form is converted once the cell size is known).
    x: Option<(f64, bool)>,
    y: Option<(f64, bool)>,
    cell_m: Option<f64>,
    nodata: Option<f64>,
}

/// Parses an `.asc` held in memory; `file` names it in errors.
///
/// # Errors
/// As [`read_path`].
pub fn parse(bytes: &[u8], file: &str) -> Result<Raster, ReadError> {
    let err = |line: usize, kind: ReadErrorKind| ReadError { file: file.to_owned(), line, kind };
    if bytes.trim_ascii().is_empty() {
        return Err(err(1, ReadErrorKind::Empty));
    }
    let mut lines = bytes.split(|&b| b == b'\n').enumerate().map(|(i, l)| (i + 1, l.trim_ascii())).peekable();
    let mut header = Header::default();

    // Header: `key value` lines until the first line that starts with a number.
    let mut header_end_line = 1;
    while let Some(&(line, text)) = lines.peek() {
        header_end_line = line;
        if text.is_empty() {
            lines.next();
            continue;
        }
        let text =
            std::str::from_utf8(text).map_err(|_| err(line, ReadErrorKind::UnknownKey(lossy(text))))?;
        let mut tokens = text.split_ascii_whitespace();
        let key = tokens.next().unwrap_or_default();
        if starts_like_number(key) {
            break;
        }
        lines.next();
        header_end_line = line + 1;
        let value = tokens.next().unwrap_or_default();
        let bad = || err(line, ReadErrorKind::BadHeaderValue { key: key.to_owned(), text: value.to_owned() });
        if tokens.next().is_some() {
            return Err(err(
                line,
                ReadErrorKind::BadHeaderValue { key: key.to_owned(), text: text.to_owned() },
            ));
        }
        let lower = key.to_ascii_lowercase();
        let number = || value.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(bad);
        let count = || value.parse::<usize>().ok().filter(|&n| n > 0).ok_or_else(bad);
        let positive = || number().and_then(|v| if v > 0.0 { Ok(v) } else { Err(bad()) });
        let slot_taken = match lower.as_str() {
            "ncols" => header.ncols.replace(count()?).is_some(),
            "nrows" => header.nrows.replace(count()?).is_some(),
            "xllcorner" => header.x.replace((number()?, false)).is_some(),
            "xllcenter" => header.x.replace((number()?, true)).is_some(),
            "yllcorner" => header.y.replace((number()?, false)).is_some(),
            "yllcenter" => header.y.replace((number()?, true)).is_some(),
            "cellsize" => header.cell_m.replace(positive()?).is_some(),
            "nodata_value" => header.nodata.replace(number()?).is_some(),
            _ => return Err(err(line, ReadErrorKind::UnknownKey(key.to_owned()))),
        };
        if slot_taken {
            return Err(err(line, ReadErrorKind::DuplicateKey(key.to_owned())));
        }
    }
    let header_line = header_end_line;
    let missing = |key| err(header_line, ReadErrorKind::MissingKey(key));
    let cols = header.ncols.ok_or_else(|| missing("ncols"))?;
    let rows = header.nrows.ok_or_else(|| missing("nrows"))?;
    let (x, x_centre) = header.x.ok_or_else(|| missing("xllcorner"))?;
    let (y, y_centre) = header.y.ok_or_else(|| missing("yllcorner"))?;
    let cell_m = header.cell_m.ok_or_else(|| missing("cellsize"))?;
    let nodata = header.nodata.unwrap_or(DEFAULT_NODATA);
    let origin_m = (if x_centre { x - 0.5 * cell_m } else { x }, if y_centre { y - 0.5 * cell_m } else { y });

    // Every value takes at least two bytes: a header claiming more cells than that is wrong,
    // and must not get to allocate them.
    let cells = cols.checked_mul(rows).filter(|&n| n <= bytes.len() / 2 + 1);
    if cells.is_none() {
        return Err(err(header_line, ReadErrorKind::TooLarge { cols, rows, file_bytes: bytes.len() }));
    }
    // Both corners within the flight computer's range: a `cellsize` of 1e300 is a finite
    // `f64`, and the contours traced on such a grid would reach the tracker as infinities.
    let far_m = (origin_m.0 + cols as f64 * cell_m, origin_m.1 + rows as f64 * cell_m);
    for corner_m in [origin_m, far_m] {
        let within = |v: f64| v.abs() <= f64::from(MAX_COORDINATE_M);
        if !(within(corner_m.0) && within(corner_m.1)) {
            return Err(err(header_line, ReadErrorKind::OutOfRange { corner_m }));
        }
    }
    let mut raster = Raster::unburned(cols, rows, cell_m, origin_m);
    let mut rows_read = 0usize;
    let mut last_data_line = header_line - 1;
    for (line, text) in lines {
        if text.is_empty() {
            continue;
        }
        last_data_line = line;
        if rows_read == rows {
            return Err(err(line, ReadErrorKind::TooManyRows { expected: rows }));
        }
        // Rows are stored south to north; the file starts at the northern edge.
        let row = rows - 1 - rows_read;
        let text = std::str::from_utf8(text)
            .map_err(|_| err(line, ReadErrorKind::NotNumeric { col: 0, row, text: lossy(text) }))?;
        let start = row * cols;
        let cells = raster.arrival_s.get_mut(start..start + cols).unwrap_or_default();
        let mut found = 0usize;
        for (col, token) in text.split_ascii_whitespace().enumerate() {
            found = col + 1;
            let Some(cell) = cells.get_mut(col) else {
                continue; // counted, reported below with the row's full length
            };
            let value: f64 = token
                .parse()
                .map_err(|_| err(line, ReadErrorKind::NotNumeric { col, row, text: token.to_owned() }))?;
            *cell = if value == nodata {
                None
            } else if !value.is_finite() {
                return Err(err(line, ReadErrorKind::NotFinite { col, row }));
            } else if value < 0.0 {
                return Err(err(line, ReadErrorKind::NegativeTime { col, row, value_s: value }));
            } else {
                Some(value)
            };
        }
        if found != cols {
            return Err(err(line, ReadErrorKind::RowLength { row, expected: cols, found }));
        }
        rows_read += 1;
    }
    if rows_read < rows {
        return Err(err(last_data_line + 1, ReadErrorKind::TooFewRows { expected: rows, found: rows_read }));
    }
    Ok(raster)
}

fn starts_like_number(token: &str) -> bool {
    token.bytes().next().is_some_and(|b| b.is_ascii_digit() || matches!(b, b'-' | b'+' | b'.'))
        || token.eq_ignore_ascii_case("nan")
        || token.eq_ignore_ascii_case("inf")
}

fn lossy(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Why a raster could not be written as `.asc`.
#[derive(Debug)]
pub enum WriteError {
    /// The destination failed.
    Io(io::Error),
    /// The raster's size fields disagree with its cells, or a size is zero.
    BadShape,
    /// The cell size or origin is not a positive / finite number.
    BadGeometry,
    /// A cell holds a NaN, infinite or negative time, which the format cannot tell from no-data.
    BadValue {
        /// Column.
        col: usize,
        /// Row from the south.
        row: usize,
    },
}

impl fmt::Display for WriteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io(e) => write!(f, "writing the grid failed: {e}"),
            Self::BadShape => write!(f, "raster size disagrees with its cells"),
            Self::BadGeometry => write!(f, "raster cell size or origin is not a positive finite number"),
            Self::BadValue { col, row } => {
                write!(f, "cell (col {col}, row {row} from the south): arrival time not finite and ≥ 0")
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

/// Writes `raster` as an `.asc` with `xllcorner`/`yllcorner` and `NODATA_value -9999`.
///
/// Values are written as the shortest text that reads back to the same `f64`, so a
/// write–read round trip is exact.
///
/// # Errors
/// [`WriteError`] for a raster the format cannot represent, or a failing destination.
pub fn write<W: Write>(mut out: W, raster: &Raster) -> Result<(), WriteError> {
    let Raster { cols, rows, cell_m, origin_m, .. } = *raster;
    if cols == 0 || rows == 0 || raster.arrival_s.len() != cols * rows {
        return Err(WriteError::BadShape);
    }
    if !(cell_m > 0.0 && cell_m.is_finite() && origin_m.0.is_finite() && origin_m.1.is_finite()) {
        return Err(WriteError::BadGeometry);
    }
    for (i, v) in raster.arrival_s.iter().enumerate() {
        if v.is_some_and(|t| !(t.is_finite() && t >= 0.0)) {
            return Err(WriteError::BadValue { col: i % cols, row: i / cols });
        }
    }
    writeln!(out, "ncols {cols}\nnrows {rows}\nxllcorner {}\nyllcorner {}", origin_m.0, origin_m.1)?;
    writeln!(out, "cellsize {cell_m}\nNODATA_value {DEFAULT_NODATA}")?;
    for row in raster.arrival_s.chunks(cols).rev() {
        for (col, v) in row.iter().enumerate() {
            let sep = if col == 0 { "" } else { " " };
            match v {
                Some(t) => write!(out, "{sep}{t}")?,
                None => write!(out, "{sep}{DEFAULT_NODATA}")?,
            }
        }
        writeln!(out)?;
    }
    out.flush()?;
    Ok(())
}

/// Writes `raster` to the file `path`.
///
/// # Errors
/// As [`write()`], plus failures to create the file.
pub fn write_path(path: &Path, raster: &Raster) -> Result<(), WriteError> {
    write(io::BufWriter::new(std::fs::File::create(path)?), raster)
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "ncols 3\nnrows 2\nxllcorner 100\nyllcorner 200\ncellsize 30\nNODATA_value -9999\n\
                        1 2.5 -9999\n0 4 5\n";

    fn parse_str(text: &str) -> Result<Raster, ReadError> {
        parse(text.as_bytes(), "fire.asc")
    }

    fn assert_error(text: &str, line: usize, reason: &str) {
        let e = parse_str(text).expect_err("bad input must be rejected");
        assert_eq!(e.line, line, "{e}");
        let shown = e.to_string();
        assert!(shown.starts_with(&format!("fire.asc:{line}: ")), "{shown}");
        assert!(shown.contains(reason), "`{shown}` should mention `{reason}`");
    }

    #[test]
    fn reads_rows_north_first() {
        let r = parse_str(GOOD).expect("valid");
        assert_eq!((r.cols, r.rows, r.cell_m, r.origin_m), (3, 2, 30.0, (100.0, 200.0)));
        // The first data line is the northern row (row 1 from the south).
        assert_eq!(r.get(0, 1), Some(1.0));
        assert_eq!(r.get(1, 1), Some(2.5));
        assert_eq!(r.get(2, 1), None);
        assert_eq!(r.get(0, 0), Some(0.0));
        assert_eq!(r.get(2, 0), Some(5.0));
    }

    #[test]
    fn keys_case_insensitive_any_order_centre_form_default_nodata() {
        let text = "CELLSIZE 10\nNROWS 1\nNCols 2\nXLLCENTER 5\nyllcenter 15\n-9999 7\n";
        let r = parse_str(text).expect("valid");
        assert_eq!(r.origin_m, (0.0, 10.0));
        assert_eq!(r.get(0, 0), None);
        assert_eq!(r.get(1, 0), Some(7.0));
    }

    #[test]
    fn write_read_round_trip() {
        let mut r = Raster::unburned(4, 3, 30.0, (-15.0, 1e6));
        r.set(0, 0, Some(0.0));
        r.set(3, 2, Some(1.0 / 3.0));
        r.set(1, 1, Some(10_800.25));
        let mut out = Vec::new();
        write(&mut out, &r).expect("writes");
        assert_eq!(parse(&out, "mem").expect("reads"), r);
    }

    #[test]
    fn writer_rejects_unrepresentable_values() {
        let mut r = Raster::unburned(2, 2, 30.0, (0.0, 0.0));
        r.set(1, 0, Some(-1.0));
        assert!(matches!(write(Vec::new(), &r), Err(WriteError::BadValue { col: 1, row: 0 })));
        r.set(1, 0, Some(f64::NAN));
        assert!(matches!(write(Vec::new(), &r), Err(WriteError::BadValue { col: 1, row: 0 })));
    }

    #[test]
    fn empty_file() {
        assert_error("", 1, "empty file");
        assert_error("\n  \n", 1, "empty file");
    }

    #[test]
    fn wrong_header_key() {
        assert_error(
            "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 30\nfoo 1\n1 2 3\n",
            6,
            "wrong header key `foo`",
        );
        assert_error("ncols 3\nncols 3\n", 2, "given twice");
        assert_error("ncols 3\nnrows 2\nxllcorner 0\nxllcenter 0\n", 4, "given twice");
    }

    #[test]
    fn missing_header_key() {
        assert_error("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\n1 2 3\n0 4 5\n", 5, "`cellsize` missing");
        assert_error("nrows 2\nxllcorner 0\nyllcorner 0\ncellsize 3\n", 5, "`ncols` missing");
    }

    #[test]
    fn bad_header_value() {
        assert_error("ncols three\n", 1, "header `ncols`: bad value `three`");
        assert_error("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize -30\n", 5, "header `cellsize`");
        assert_error("ncols 0\n", 1, "header `ncols`");
    }

    #[test]
    fn non_numeric_value() {
        let text = GOOD.replace("0 4 5", "0 x4 5");
        assert_error(&text, 8, "cell (col 1, row 0 from the south): `x4` is not a number");
    }

    #[test]
    fn non_finite_value() {
        let text = GOOD.replace("1 2.5 -9999", "1 inf -9999");
        assert_error(&text, 7, "cell (col 1, row 1 from the south): value is not finite");
        let text = GOOD.replace("0 4 5", "0 4 NaN");
        assert_error(&text, 8, "cell (col 2, row 0 from the south): value is not finite");
    }

    #[test]
    fn negative_time() {
        let text = GOOD.replace("0 4 5", "0 -4 5");
        assert_error(&text, 8, "cell (col 1, row 0 from the south): negative arrival time -4 s");
    }

    #[test]
    fn row_too_short_or_too_long() {
        assert_error(&GOOD.replace("0 4 5", "0 4"), 8, "row 0 from the south has 2 values, ncols says 3");
        assert_error(&GOOD.replace("1 2.5 -9999", "1 2.5 -9999 7"), 7, "has 4 values, ncols says 3");
    }

    #[test]
    fn raster_size_disagrees_with_header() {
        assert_error(&format!("{GOOD}1 1 1\n"), 9, "more rows than nrows (2)");
        assert_error(&GOOD.replace("0 4 5\n", ""), 8, "1 rows, nrows says 2");
        assert_error("ncols 1\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n", 6, "0 rows, nrows says 1");
        let huge = "ncols 100000000\nnrows 100000000\nxllcorner 0\nyllcorner 0\ncellsize 1\n0\n";
        assert_error(huge, 6, "100000000 × 100000000 cells cannot fit in a file of");
    }

    /// Found by fuzzing (`asc`): a grid whose corner lies beyond what the flight computer
    /// takes, by its origin or by its cell size.
    #[test]
    fn grid_beyond_the_flight_computers_range() {
        let far_origin = "ncols 1\nnrows 1\nxllcorner 2e7\nyllcorner 0\ncellsize 30\n5\n";
        assert_error(far_origin, 6, "the grid reaches (20000000, 0) m, beyond ±10000000 m");
        let huge_cells = "ncols 2\nnrows 1\nxllcenter 0\nyllcenter 0\ncellsize 1e300\n5 6\n";
        assert_error(huge_cells, 6, "beyond ±10000000 m, the flight computer's range");
    }

    #[test]
    fn text_that_is_not_utf8() {
        let mut bytes = b"ncols 1\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 30\n".to_vec();
        let header = bytes.clone();
        bytes.extend_from_slice(b"\xff\xfe 1\n");
        let e = parse(&bytes, "fire.asc").expect_err("not UTF-8");
        assert!(e.to_string().starts_with("fire.asc:6: wrong header key"), "{e}");
        let mut row = header;
        row.extend_from_slice(b"7\n8\xff\n");
        let e = parse(&row, "fire.asc").expect_err("not UTF-8");
        assert!(e.to_string().starts_with("fire.asc:7: cell (col 0, row 0 from the south)"), "{e}");
    }

    #[test]
    fn missing_file_is_named() {
        let e = read_path(Path::new("/nonexistent/fire.asc")).expect_err("no such file");
        assert!(e.to_string().starts_with("/nonexistent/fire.asc: read failed"), "{e}");
    }
}
