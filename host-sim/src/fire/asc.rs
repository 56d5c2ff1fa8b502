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
//!
//! The file is read as a stream, one value's bytes held at a time. A control byte (a binary
//! file), a header line past [`input::MAX_LINE_BYTES`], a value past [`MAX_VALUE_BYTES`] and a
//! header declaring more than [`MAX_CELLS`] cells are refused where they are met, and the
//! raster grows with the rows read rather than as the header claims: a bad file costs what was
//! read of it before the fault, not what its size or header says.
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)
)]

use super::raster::Raster;
use super::spread;
use crate::input::{self, Number};
use firetrack_core::tracker::MAX_COORDINATE_M;
use std::fmt;
use std::io::{self, BufRead, Write};
use std::path::Path;

/// The no-data marker written, and assumed when a file does not declare one.
pub const DEFAULT_NODATA: f64 = -9999.0;

/// What is wrong with an `.asc` file.
#[derive(Clone, Debug, PartialEq)]
pub enum ReadErrorKind {
    /// The file could not be read.
    Io(io::ErrorKind, String),
    /// Not text this reader takes: a binary file, or a line past its limit.
    Refused(input::Refusal),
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
    /// A grid value longer than [`MAX_VALUE_BYTES`].
    ValueTooLong {
        /// Column.
        col: usize,
        /// Row from the south.
        row: usize,
        /// Its start.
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
    /// `ncols × nrows` more than [`MAX_CELLS`].
    TooLarge {
        /// `ncols`.
        cols: usize,
        /// `nrows`.
        rows: usize,
    },
    /// `ncols × nrows` more cells than the file has bytes for.
    TooLargeForFile {
        /// `ncols`.
        cols: usize,
        /// `nrows`.
        rows: usize,
        /// Size of the file.
        file_bytes: u64,
    },
}

/// A bad `.asc` file: which file, which line and why.
pub type ReadError = input::ReadError<ReadErrorKind>;

impl fmt::Display for ReadErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io(_, msg) => write!(f, "read failed: {msg}"),
            Self::Refused(r) => write!(f, "{r}"),
            Self::Empty => write!(f, "empty file (expected an ESRI ASCII grid header)"),
            Self::UnknownKey(key) => write!(f, "wrong header key `{key}`"),
            Self::DuplicateKey(key) => write!(f, "header key `{key}` given twice"),
            Self::MissingKey(key) => write!(f, "header key `{key}` missing before the data"),
            Self::BadHeaderValue { key, text } => write!(f, "header `{key}`: bad value `{text}`"),
            Self::NotNumeric { col, row, text } => {
                write!(f, "cell (col {col}, row {row} from the south): `{text}` is not a number")
            }
            Self::ValueTooLong { col, row, text } => write!(
                f,
                "cell (col {col}, row {row} from the south): a value longer than {MAX_VALUE_BYTES} bytes (`{text}`)"
            ),
            Self::NotFinite { col, row } => {
                write!(f, "cell (col {col}, row {row} from the south): value is not finite")
            }
            Self::NegativeTime { col, row, value_s } => write!(
                f,
                "cell (col {col}, row {row} from the south): negative arrival time {} s",
                Number(*value_s)
            ),
            Self::RowLength { row, expected, found } => {
                write!(f, "row {row} from the south has {found} values, ncols says {expected}")
            }
            Self::TooFewRows { expected, found } => write!(f, "{found} rows, nrows says {expected}"),
            Self::TooManyRows { expected } => write!(f, "more rows than nrows ({expected})"),
            Self::OutOfRange { corner_m: (x, y) } => write!(
                f,
                "the grid reaches ({}, {}) m, beyond ±{MAX_COORDINATE_M} m, the flight computer's range",
                Number(*x),
                Number(*y)
            ),
            Self::TooLarge { cols, rows } => {
                write!(f, "{cols} × {rows} cells, more than the {MAX_CELLS} this reader takes")
            }
            Self::TooLargeForFile { cols, rows, file_bytes } => {
                write!(f, "{cols} × {rows} cells cannot fit in a file of {file_bytes} bytes")
            }
        }
    }
}

impl input::Reason for ReadErrorKind {}

/// Most cells a raster may declare: the generator's own limit ([`spread::MAX_CELLS`]), so every
/// grid `fire generate` writes reads back, and a header claiming more is refused before any
/// cell is held.
pub const MAX_CELLS: usize = spread::MAX_CELLS;

/// Longest value in a data row, padding included, bytes. The shortest text of any `f64` takes
/// 24; fixed-point writers of large times need a few dozen more. A longer run of digits is
/// not a value anyone wrote, and is refused when it passes this.
pub const MAX_VALUE_BYTES: usize = 256;

/// Longest data row for `cols` columns, bytes: [`MAX_VALUE_BYTES`] a value, and a header
/// line's allowance for the rest. Rows are not held in memory, so this bounds the time spent
/// on a file without line breaks, not its memory.
fn max_row_bytes(cols: usize) -> usize {
    cols.saturating_mul(MAX_VALUE_BYTES).saturating_add(input::MAX_LINE_BYTES)
}

/// Reads an arrival-time raster from an `.asc` file.
///
/// # Errors
/// [`ReadError`] naming the file, the line and the reason of the first bad header key, value
/// or row.
///
/// # Memory
/// The raster (16 bytes a cell, at most [`MAX_CELLS`]), one read buffer and one value. A file
/// found bad costs at most [`input::MAX_HELD_BYTES`] whatever its size or header: past that,
/// the rest is only checked, and a good file is read a second time to keep it.
pub fn read_path(path: &Path) -> Result<Raster, ReadError> {
    let name = path.display().to_string();
    let io_err = |e: io::Error| ReadError::of_file(&name, ReadErrorKind::Io(e.kind(), e.to_string()));
    let open = || -> Result<_, ReadError> {
        let file = std::fs::File::open(path).map_err(io_err)?;
        let size = file.metadata().map_err(io_err)?.len();
        Ok((io::BufReader::with_capacity(1 << 16, file), size))
    };
    let (reader, size) = open()?;
    match read_held(reader, &name, Some(size), input::HoldUpTo(input::MAX_HELD_BYTES))? {
        Ok(raster) => Ok(raster),
        Err(input::Spent) => {
            let (reader, size) = open()?;
            let Ok(raster) = read_held(reader, &name, Some(size), input::HoldAll)?;
            Ok(raster)
        }
    }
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
///
/// # Memory
/// As [`read_path`], besides `bytes`.
pub fn parse(bytes: &[u8], file: &str) -> Result<Raster, ReadError> {
    let size = Some(bytes.len() as u64);
    match read_held(bytes, file, size, input::HoldUpTo(input::MAX_HELD_BYTES))? {
        Ok(raster) => Ok(raster),
        Err(input::Spent) => {
            let Ok(raster) = read_held(bytes, file, size, input::HoldAll)?;
            Ok(raster)
        }
    }
}

/// Reads an `.asc` from `input`; `file` names it in errors.
///
/// # Errors
/// As [`read_path`].
///
/// # Memory
/// The raster grows with the rows read (16 bytes a cell), so a bad file costs what was read
/// of it before the fault; besides it, one read buffer and one value. Input that can be read
/// twice ([`read_path`], [`parse`]) is held to [`input::MAX_HELD_BYTES`] until it is known good.
pub fn read<R: BufRead>(input: R, file: &str) -> Result<Raster, ReadError> {
    let Ok(raster) = read_held(input, file, None, input::HoldAll)?;
    Ok(raster)
}

/// Reads an `.asc`, holding its cells as `hold` allows: `Ok(Err(spent))` for a good file past
/// the budget, whose cells were checked but not kept. When the input's size is known, a header
/// claiming more cells than it has bytes for is refused at once (every value takes at least
/// two bytes).
fn read_held<R: BufRead, H: input::Hold>(
    input: R,
    file: &str,
    size: Option<u64>,
    hold: H,
) -> Result<Result<Raster, H::Spent>, ReadError> {
    let named = |(line, kind): AtLine| ReadError::at_line(file, line, kind);
    let mut lex = Lexer::new(input);
    let (header, end) = read_header(&mut lex).map_err(named)?;
    let shape = header.shape(size).map_err(|kind| named((end.line, kind)))?;
    let mut values = match read_rows(&mut lex, &shape, end, hold).map_err(named)? {
        Ok(values) => values,
        Err(spent) => return Ok(Err(spent)),
    };
    // Reversing the whole grid puts the rows south first and each row east first; reversing
    // each row back leaves the columns west first.
    values.reverse();
    for row in values.chunks_mut(shape.cols) {
        row.reverse();
    }
    let Shape { cols, rows, cell_m, origin_m, .. } = shape;
    Ok(Ok(Raster { cols, rows, cell_m, origin_m, arrival_s: values }))
}

/// A reason and the 1-based line it is on, before the file is named.
type AtLine = (usize, ReadErrorKind);

/// Where the header ended.
#[derive(Clone, Copy)]
struct HeaderEnd {
    /// Whether a data value ended it (it is then the lexer's token), rather than the end of
    /// the input.
    first_value: bool,
    /// The line the data starts on, or the one after the header when there is none.
    line: usize,
}

/// The header: `key value` lines until the first token that looks like a number.
fn read_header<R: BufRead>(lex: &mut Lexer<R>) -> Result<(Header, HeaderEnd), AtLine> {
    let mut header = Header::default();
    let mut any_token = false;
    let mut last_header_line = 0;
    let first_value = loop {
        match lex.next().map_err(|(line, f)| (line, f.into_kind(None)))? {
            Lexeme::EndOfFile => break false,
            Lexeme::EndOfLine => continue,
            Lexeme::Token => {}
        }
        any_token = true;
        if starts_like_number(&lex.token) {
            break true;
        }
        let line = lex.token_line;
        last_header_line = line;
        let key = std::mem::take(&mut lex.token);
        let mut value = Vec::new();
        if lex.next().map_err(|(line, f)| (line, f.into_kind(None)))? == Lexeme::Token {
            value = std::mem::take(&mut lex.token);
            if lex.next().map_err(|(line, f)| (line, f.into_kind(None)))? == Lexeme::Token {
                let whole = [key.as_slice(), b" ", &value, b" ", &lex.token].concat();
                let key = input::excerpt(&key);
                return Err((line, ReadErrorKind::BadHeaderValue { key, text: input::excerpt(&whole) }));
            }
        }
        set_key(&mut header, &key, &value).map_err(|kind| (line, kind))?;
    };
    if !any_token {
        return Err((1, ReadErrorKind::Empty));
    }
    let line = if first_value { lex.token_line } else { lex.line.max(last_header_line + 1) };
    Ok((header, HeaderEnd { first_value, line }))
}

/// The grid a header declares, once checked.
struct Shape {
    cols: usize,
    rows: usize,
    /// `cols × rows`, at most [`MAX_CELLS`].
    cells: usize,
    cell_m: f64,
    /// The south-west corner, m.
    origin_m: (f64, f64),
    nodata: f64,
}

impl Header {
    /// The grid: every key given, at most [`MAX_CELLS`] cells and, when the input's `size` is
    /// known, no more than it has bytes for, both corners within the flight computer's range.
    fn shape(&self, size: Option<u64>) -> Result<Shape, ReadErrorKind> {
        let missing = ReadErrorKind::MissingKey;
        let cols = self.ncols.ok_or_else(|| missing("ncols"))?;
        let rows = self.nrows.ok_or_else(|| missing("nrows"))?;
        let (x, x_centre) = self.x.ok_or_else(|| missing("xllcorner"))?;
        let (y, y_centre) = self.y.ok_or_else(|| missing("yllcorner"))?;
        let cell_m = self.cell_m.ok_or_else(|| missing("cellsize"))?;
        let nodata = self.nodata.unwrap_or(DEFAULT_NODATA);
        let origin_m =
            (if x_centre { x - 0.5 * cell_m } else { x }, if y_centre { y - 0.5 * cell_m } else { y });

        let Some(cells) = cols.checked_mul(rows).filter(|&n| n <= MAX_CELLS) else {
            return Err(ReadErrorKind::TooLarge { cols, rows });
        };
        if let Some(file_bytes) = size
            && cells as u64 > file_bytes / 2 + 1
        {
            return Err(ReadErrorKind::TooLargeForFile { cols, rows, file_bytes });
        }
        // Both corners within the flight computer's range: a `cellsize` of 1e300 is a finite
        // `f64`, and the contours traced on such a grid would reach the tracker as infinities.
        let far_m = (origin_m.0 + cols as f64 * cell_m, origin_m.1 + rows as f64 * cell_m);
        for corner_m in [origin_m, far_m] {
            let within = |v: f64| v.abs() <= f64::from(MAX_COORDINATE_M);
            if !(within(corner_m.0) && within(corner_m.1)) {
                return Err(ReadErrorKind::OutOfRange { corner_m });
            }
        }
        Ok(Shape { cols, rows, cells, cell_m, origin_m, nodata })
    }
}

/// The data rows in file order (the northern edge first), their cells held as `hold` allows:
/// `Ok(Err(spent))` past the budget. The cells grow as the rows come, so a file that goes
/// wrong early never gets to allocate what its header claims.
fn read_rows<R: BufRead, H: input::Hold>(
    lex: &mut Lexer<R>,
    shape: &Shape,
    end: HeaderEnd,
    hold: H,
) -> Result<Result<Vec<Option<f64>>, H::Spent>, AtLine> {
    let Shape { cols, rows, cells, .. } = *shape;
    lex.line_limit = max_row_bytes(cols);
    lex.token_limit = MAX_VALUE_BYTES;
    let mut values: Vec<Option<f64>> = Vec::new();
    let mut spent = None;
    let mut rows_read = 0usize;
    let mut last_data_line = end.line - 1;
    let mut have_token = end.first_value;
    loop {
        if !have_token {
            let row_hint = rows.saturating_sub(rows_read + 1);
            match lex.next().map_err(|(line, f)| (line, f.into_kind(Some((0, row_hint)))))? {
                Lexeme::EndOfFile => break,
                Lexeme::EndOfLine => continue,
                Lexeme::Token => {}
            }
        }
        have_token = false;
        let line = lex.token_line;
        last_data_line = line;
        if rows_read == rows {
            return Err((line, ReadErrorKind::TooManyRows { expected: rows }));
        }
        // Rows are stored south to north; the file starts at the northern edge.
        let row = rows - 1 - rows_read;
        if spent.is_none() && values.capacity() - values.len() < cols {
            let want = values.capacity().saturating_mul(2).max(values.len() + cols).min(cells);
            match hold.hold(want.saturating_mul(std::mem::size_of::<Option<f64>>())) {
                Ok(()) => values.reserve_exact(want - values.len()),
                Err(s) => {
                    spent = Some(s);
                    values = Vec::new();
                }
            }
        }
        let kept = if spent.is_none() { Some(&mut values) } else { None };
        read_row(lex, shape, line, row, kept)?;
        rows_read += 1;
    }
    if rows_read < rows {
        return Err((last_data_line + 1, ReadErrorKind::TooFewRows { expected: rows, found: rows_read }));
    }
    Ok(match spent {
        Some(spent) => Err(spent),
        None => Ok(values),
    })
}

/// One data row, on `line` and `row` from the south, its first value the lexer's token, pushed
/// onto `values` when they are kept. A fault of the lexer carries its own line.
fn read_row<R: BufRead>(
    lex: &mut Lexer<R>,
    shape: &Shape,
    line: usize,
    row: usize,
    mut values: Option<&mut Vec<Option<f64>>>,
) -> Result<(), AtLine> {
    let mut found = 0usize;
    loop {
        let col = found;
        found += 1;
        if col < shape.cols {
            if lex.token.len() > MAX_VALUE_BYTES {
                let text = input::excerpt(&lex.token);
                return Err((line, ReadErrorKind::ValueTooLong { col, row, text }));
            }
            let value = cell(&lex.token, shape.nodata).map_err(|kind| (line, kind.at(col, row)))?;
            if let Some(values) = values.as_deref_mut() {
                values.push(value);
            }
        }
        // Values past `ncols` are counted, not parsed, for the row's full length below.
        match lex.next().map_err(|(line, f)| (line, f.into_kind(Some((found, row)))))? {
            Lexeme::Token => {}
            Lexeme::EndOfLine | Lexeme::EndOfFile => break,
        }
    }
    if found != shape.cols {
        return Err((line, ReadErrorKind::RowLength { row, expected: shape.cols, found }));
    }
    Ok(())
}

/// Takes one header line's key and value into `header`.
fn set_key(header: &mut Header, key: &[u8], value: &[u8]) -> Result<(), ReadErrorKind> {
    let bad = || ReadErrorKind::BadHeaderValue { key: input::excerpt(key), text: input::excerpt(value) };
    let text = std::str::from_utf8(value).unwrap_or_default();
    let number = || text.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(bad);
    let count = || text.parse::<usize>().ok().filter(|&n| n > 0).ok_or_else(bad);
    let positive = || number().and_then(|v| if v > 0.0 { Ok(v) } else { Err(bad()) });
    let is = |name: &str| key.eq_ignore_ascii_case(name.as_bytes());
    let slot_taken = if is("ncols") {
        header.ncols.replace(count()?).is_some()
    } else if is("nrows") {
        header.nrows.replace(count()?).is_some()
    } else if is("xllcorner") {
        header.x.replace((number()?, false)).is_some()
    } else if is("xllcenter") {
        header.x.replace((number()?, true)).is_some()
    } else if is("yllcorner") {
        header.y.replace((number()?, false)).is_some()
    } else if is("yllcenter") {
        header.y.replace((number()?, true)).is_some()
    } else if is("cellsize") {
        header.cell_m.replace(positive()?).is_some()
    } else if is("nodata_value") {
        header.nodata.replace(number()?).is_some()
    } else {
        return Err(ReadErrorKind::UnknownKey(input::excerpt(key)));
    };
    if slot_taken {
        return Err(ReadErrorKind::DuplicateKey(input::excerpt(key)));
    }
    Ok(())
}

/// What is wrong with one cell's text, before its place is known.
enum CellError {
    NotNumeric(String),
    NotFinite,
    Negative(f64),
}

impl CellError {
    fn at(self, col: usize, row: usize) -> ReadErrorKind {
        match self {
            Self::NotNumeric(text) => ReadErrorKind::NotNumeric { col, row, text },
            Self::NotFinite => ReadErrorKind::NotFinite { col, row },
            Self::Negative(value_s) => ReadErrorKind::NegativeTime { col, row, value_s },
        }
    }
}

/// One grid value: an arrival time, or `None` for the no-data marker.
fn cell(token: &[u8], nodata: f64) -> Result<Option<f64>, CellError> {
    let value: f64 = std::str::from_utf8(token)
        .ok()
        .and_then(|t| t.parse().ok())
        .ok_or_else(|| CellError::NotNumeric(input::excerpt(token)))?;
    if value == nodata {
        Ok(None)
    } else if !value.is_finite() {
        Err(CellError::NotFinite)
    } else if value < 0.0 {
        Err(CellError::Negative(value))
    } else {
        Ok(Some(value))
    }
}

fn starts_like_number(token: &[u8]) -> bool {
    token.first().is_some_and(|b| b.is_ascii_digit() || matches!(b, b'-' | b'+' | b'.'))
        || token.eq_ignore_ascii_case(b"nan")
        || token.eq_ignore_ascii_case(b"inf")
}

/// What [`Lexer::next`] found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Lexeme {
    /// A token, in [`Lexer::token`].
    Token,
    /// A line feed.
    EndOfLine,
    /// The end of the input.
    EndOfFile,
}

/// Why [`Lexer::next`] stopped.
enum LexFault {
    Io(io::Error),
    Refused(input::Refusal),
    /// A token longer than [`Lexer::token_limit`]: its start.
    TokenTooLong(Vec<u8>),
}

impl LexFault {
    /// The error kind, `cell` naming the value's column and row in a data row.
    fn into_kind(self, cell: Option<(usize, usize)>) -> ReadErrorKind {
        match (self, cell) {
            (Self::Io(e), _) => ReadErrorKind::Io(e.kind(), e.to_string()),
            (Self::Refused(r), _) => ReadErrorKind::Refused(r),
            (Self::TokenTooLong(start), Some((col, row))) => {
                ReadErrorKind::ValueTooLong { col, row, text: input::excerpt(&start) }
            }
            (Self::TokenTooLong(_), None) => {
                ReadErrorKind::Refused(input::Refusal::LineTooLong { limit_bytes: input::MAX_LINE_BYTES })
            }
        }
    }
}

/// Whitespace-separated tokens of a byte stream, with line numbers; holds one token at a time,
/// and refuses a control byte, a line past [`Lexer::line_limit`] or a token past
/// [`Lexer::token_limit`] as soon as it reads it.
struct Lexer<R> {
    input: R,
    /// 1-based line of the next byte.
    line: usize,
    /// Bytes of the current line read so far (its line feed not counted).
    column: usize,
    line_limit: usize,
    token_limit: usize,
    /// The last token read.
    token: Vec<u8>,
    /// Its line.
    token_line: usize,
}

impl<R: BufRead> Lexer<R> {
    fn new(input: R) -> Self {
        Self {
            input,
            line: 1,
            column: 0,
            line_limit: input::MAX_LINE_BYTES,
            token_limit: input::MAX_LINE_BYTES,
            token: Vec::new(),
            token_line: 1,
        }
    }

    /// The next token, line feed or end; errors carry the line they are on.
    fn next(&mut self) -> Result<Lexeme, (usize, LexFault)> {
        self.token.clear();
        loop {
            let chunk = match self.input.fill_buf() {
                Ok(chunk) => chunk,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err((0, LexFault::Io(e))),
            };
            if chunk.is_empty() {
                return Ok(if self.token.is_empty() { Lexeme::EndOfFile } else { Lexeme::Token });
            }
            let mut used = 0;
            let found = loop {
                let Some(rest) = chunk.get(used..).filter(|r| !r.is_empty()) else { break None };
                let (class, run) = Class::run(rest);
                // A token ends at the whitespace after it. Only its first byte is taken (the
                // limits may change before the next call), and a line feed is left for it.
                if !self.token.is_empty() && matches!(class, Class::Space | Class::LineFeed) {
                    if class == Class::Space {
                        used += 1;
                        self.column += 1;
                    }
                    break Some(Lexeme::Token);
                }
                if class != Class::LineFeed {
                    self.column += run;
                }
                let refuse = |r| Err((self.line, LexFault::Refused(r)));
                match class {
                    Class::Binary => {
                        let byte = rest.first().copied().unwrap_or_default();
                        return refuse(input::Refusal::Binary { byte, column: self.column });
                    }
                    _ if self.column > self.line_limit => {
                        return refuse(input::Refusal::LineTooLong { limit_bytes: self.line_limit });
                    }
                    Class::Token => {
                        if self.token.len() + run > self.token_limit {
                            let mut start = std::mem::take(&mut self.token);
                            let shown = rest.get(..run.min(input::MAX_EXCERPT_BYTES)).unwrap_or_default();
                            start.extend_from_slice(shown);
                            return Err((self.line, LexFault::TokenTooLong(start)));
                        }
                        if self.token.is_empty() {
                            self.token_line = self.line;
                        }
                        self.token.extend_from_slice(rest.get(..run).unwrap_or_default());
                        used += run;
                    }
                    Class::Space => used += run,
                    Class::LineFeed => {
                        used += 1;
                        self.line += 1;
                        self.column = 0;
                        break Some(Lexeme::EndOfLine);
                    }
                }
            };
            self.input.consume(used);
            if let Some(lexeme) = found {
                return Ok(lexeme);
            }
        }
    }
}

/// What a byte is to the lexer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Class {
    Token,
    /// Whitespace other than a line feed.
    Space,
    LineFeed,
    /// A control byte ([`input::is_binary`]).
    Binary,
}

/// [`Class::of`] every byte, looked up rather than worked out: the lexer asks for each byte.
// Evaluated at compile time: an index out of range would fail the build, not a run.
#[allow(clippy::indexing_slicing)]
const CLASSES: [Class; 256] = {
    let mut table = [Class::Token; 256];
    let mut b = 0;
    while b < 256 {
        table[b] = match b as u8 {
            b'\n' => Class::LineFeed,
            b' ' | b'\t' | b'\r' | 0x0c => Class::Space,
            byte if input::is_binary(byte) => Class::Binary,
            _ => Class::Token,
        };
        b += 1;
    }
    table
};

impl Class {
    #[inline]
    fn of(b: u8) -> Self {
        // In bounds for every `u8`; the lookup compiles without a check.
        CLASSES.get(usize::from(b)).copied().unwrap_or(Self::Token)
    }

    /// The class of `bytes`' first byte and how many bytes of that class start it (one for a
    /// line feed or a control byte, which are taken one at a time).
    fn run(bytes: &[u8]) -> (Self, usize) {
        let class = bytes.first().map_or(Self::Space, |&b| Self::of(b));
        let run = match class {
            Self::Token | Self::Space => {
                bytes.iter().position(|&b| Self::of(b) != class).unwrap_or(bytes.len())
            }
            Self::LineFeed | Self::Binary => 1,
        };
        (class, run)
    }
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
        assert_error(huge, 6, "100000000 × 100000000 cells, more than the 16000000 this reader takes");
        let short = "ncols 4000\nnrows 4000\nxllcorner 0\nyllcorner 0\ncellsize 1\n0\n";
        assert_error(short, 6, "4000 × 4000 cells cannot fit in a file of 59 bytes");
    }

    /// A header within the cell limit, on a stream of unknown size: the raster grows with the
    /// rows read, not as the header claims.
    #[test]
    fn a_large_header_allocates_only_what_is_read() {
        let text = "ncols 4000\nnrows 4000\nxllcorner 0\nyllcorner 0\ncellsize 1\n0 1 2\n";
        let e = read(text.as_bytes(), "fire.asc").expect_err("short row");
        assert_eq!(e.to_string(), "fire.asc:6: row 3999 from the south has 3 values, ncols says 4000");
        let cells = MAX_CELLS + 1;
        let text = format!("ncols {cells}\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1e-6\n");
        assert_error(&text, 6, "16000001 × 1 cells, more than the 16000000 this reader takes");
    }

    /// Past its budget a read keeps checking but holds nothing; the good file is then read
    /// again whole, and a bad one is refused with the same error as when held.
    #[test]
    fn a_file_past_the_budget_is_checked_not_held() {
        let tiny = input::HoldUpTo(16);
        assert_eq!(read_held(GOOD.as_bytes(), "fire.asc", None, tiny), Ok(Err(input::Spent)));
        for bad in [GOOD.replace("0 4 5", "0 4 x"), GOOD.replace("0 4 5\n", ""), format!("{GOOD}1 1 1\n")] {
            let held = read_held(bad.as_bytes(), "fire.asc", None, tiny).expect_err("bad");
            assert_eq!(Err(held), parse_str(&bad));
        }
        let Ok(whole) = read_held(GOOD.as_bytes(), "fire.asc", None, input::HoldAll).expect("good");
        assert_eq!(Ok(whole), parse_str(GOOD));
    }

    #[test]
    fn binary_bytes_are_refused_where_they_are() {
        assert_error("\0\0\0\0", 1, "byte \\x00 at column 1: a binary file, not text");
        let text = GOOD.replace("0 4 5", "0 4\x1b[2J 5");
        assert_error(&text, 8, "byte \\x1b at column 4: a binary file");
        assert_error("ncols 3\nnrows\x07 2\n", 2, "byte \\x07 at column 6");
        // Tabs, form feeds and carriage returns are whitespace.
        let spaced = GOOD.replace(' ', "\t").replace('\n', "\x0c\r\n");
        assert_eq!(parse_str(&spaced), parse_str(GOOD));
    }

    #[test]
    fn long_lines_and_values_are_refused_at_their_limit() {
        let header = format!("ncols {}\n", "1".repeat(input::MAX_LINE_BYTES));
        assert_error(&header, 1, "line longer than 64 KiB (not a text file of this format?)");
        let digits = "7".repeat(2 * MAX_VALUE_BYTES);
        let e = parse_str(&GOOD.replace("0 4 5", &format!("0 {digits} 5"))).expect_err("too long");
        let shown = e.to_string();
        assert!(
            shown.starts_with(
                "fire.asc:8: cell (col 1, row 0 from the south): a value longer than 256 bytes (`777"
            ),
            "{shown}"
        );
        assert!(shown.len() < 200, "{} bytes: {shown}", shown.len());
        // A row may be long when the grid is wide, but not without end.
        let wide = format!(
            "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1{}2\n",
            " ".repeat(max_row_bytes(2))
        );
        assert_error(&wide, 6, &format!("line longer than {} bytes", max_row_bytes(2)));
    }

    #[test]
    fn quoted_text_is_escaped_and_bounded() {
        // A C1 control (CSI, U+009B) and bytes that are not UTF-8, in a key and a value.
        assert_error("n\u{9b}31mcols 3\n", 1, "wrong header key `n\\u{9b}31mcols`");
        let e = parse(b"ncols 3\xff\xfe\n", "fire.asc").expect_err("bad value");
        assert_eq!(e.to_string(), "fire.asc:1: header `ncols`: bad value `3\\xff\\xfe`");
        let key = "k".repeat(10_000);
        let e = parse_str(&format!("{key} 1\n")).expect_err("unknown key");
        let shown = e.to_string();
        assert!(shown.len() < 100 && shown.ends_with("kkk…`"), "{shown}");
        let e = parse_str("ncols 3 4 5\n").expect_err("extra value");
        assert_eq!(e.to_string(), "fire.asc:1: header `ncols`: bad value `ncols 3 4`");
    }

    /// A gigabyte of nothing (a sparse file: no disk, no time), with and without a valid
    /// header: refused at its first byte of zeros, having read one buffer of it.
    #[test]
    fn a_sparse_gigabyte_is_refused_at_once() {
        let dir = std::env::temp_dir().join(format!("firetrack-asc-sparse-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("zeros.asc");
        let file = std::fs::File::create(&path).expect("creates");
        file.set_len(1 << 30).expect("sparse");
        let e = read_path(&path).expect_err("binary");
        assert_eq!(
            e.to_string(),
            format!("{}:1: byte \\x00 at column 1: a binary file, not text", path.display())
        );
        let mut file = std::fs::File::create(&path).expect("creates");
        file.write_all(b"ncols 4000\nnrows 4000\nxllcorner 0\nyllcorner 0\ncellsize 1\n").expect("writes");
        file.set_len(1 << 30).expect("sparse");
        let e = read_path(&path).expect_err("binary");
        assert_eq!(e.line, 6, "{e}");
        assert!(
            matches!(e.kind, ReadErrorKind::Refused(input::Refusal::Binary { byte: 0, column: 1 })),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).ok();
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
