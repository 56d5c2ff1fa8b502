//! Bounds on what the readers take in, and the one way their errors quote it.
//!
//! A user's file may be anything: a gigabyte of zeros, a binary given the wrong name, a gzip
//! stream that unpacks a thousandfold. The line-oriented readers ([`crate::fire::asc`],
//! [`crate::fire::fronts`]) read through [`read_line`], which refuses a line longer than its
//! limit or holding a byte no text format here has as soon as it meets it, so a bad file costs
//! one line's buffer whatever its size; the whole-document readers (GeoJSON, TOML) read through
//! [`read_to_end`], which refuses a file beyond their limit before holding it.
//!
//! What an error echoes of a file goes through [`excerpt`]: at most [`MAX_EXCERPT_BYTES`] of
//! it, every control character and every byte that is not UTF-8 written as an escape, so an
//! error is one short line that cannot move a terminal's cursor or change its colours.
//!
//! The fire files' readers report a [`ReadError`]: the file (escaped when shown), where in it,
//! and the reader's own reason; one type, so that they all name the place alike.
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)
)]

use std::borrow::Cow;
use std::fmt::{self, Write as _};
use std::io::{self, BufRead, Read};
use std::path::{Path, PathBuf};

/// Longest line the line-oriented formats take (an `.asc` header line, a fronts CSV row), bytes.
///
/// Every writer we know puts a few dozen bytes on such a line; 64 KiB leaves room for any
/// padding and is still a small buffer. A file without line breaks is refused after it.
pub const MAX_LINE_BYTES: usize = 64 * 1024;

/// Most bytes of a TOML file (a configuration, a scenario, a faults file) read: the built-in
/// scenarios print as 7 KB; a file a hundred times that is not settings.
pub const MAX_TOML_BYTES: u64 = 1 << 20;

/// Most a reader holds of a file while it does not yet know the whole file is good, bytes.
///
/// A file found bad costs no more than this (and one line) whatever its size or what its
/// header claims; a good file larger than this is read twice, once to check it and once to
/// keep it. 16 MiB holds a million front points or a 1000 × 1000 raster, more than any fire
/// we replay (the 18000 s `three-zones` fronts at 10 s are 0.6 million points).
pub const MAX_HELD_BYTES: usize = 16 << 20;

/// Most bytes of a file an error quotes. Escaped, they print as at most four times as many
/// characters: enough to recognise the text, short enough for one line.
pub const MAX_EXCERPT_BYTES: usize = 64;

/// Most bytes of a library's message (a parser's error, which may quote the file) an error
/// passes on, escaped as an excerpt is: enough for TOML's list of the fields a section has
/// (the cost section's is 620 bytes), one line however much of the file the message quotes.
pub const MAX_MESSAGE_BYTES: usize = 1024;

/// Longest number an error prints in full: a finite `f64` of 1e300 would otherwise print as 301
/// digits.
pub const MAX_NUMBER_CHARS: usize = 48;

/// A number from a file as an error prints it: in full (as `{}` does) when that is at most
/// [`MAX_NUMBER_CHARS`], else in scientific notation (`1e300`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Number(pub f64);

impl fmt::Display for Number {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        bounded_number(self.0.to_string(), self.0).fmt(f)
    }
}

/// `text`, the full form of `value`, or `value` in scientific notation when `text` is longer
/// than [`MAX_NUMBER_CHARS`].
pub fn bounded_number(text: String, value: f64) -> String {
    if text.len() <= MAX_NUMBER_CHARS { text } else { format!("{value:e}") }
}

/// Why a reader refused its input before understanding it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refusal {
    /// A line longer than the format takes: not a file of this format, or its line breaks are
    /// missing.
    LineTooLong {
        /// The limit, bytes.
        limit_bytes: usize,
    },
    /// A control byte (other than tab, line feed, form feed, carriage return): a binary file.
    Binary {
        /// The byte.
        byte: u8,
        /// Its 1-based byte column in the line.
        column: usize,
    },
    /// More input than the reader takes (after decompression, for a gzip stream).
    TooLarge {
        /// The limit, bytes.
        limit_bytes: u64,
        /// Whether the limit applies to a gzip stream's unpacked bytes.
        unpacked: bool,
    },
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::LineTooLong { limit_bytes } => {
                write!(f, "line longer than {} (not a text file of this format?)", Size(limit_bytes as u64))
            }
            Self::Binary { byte, column } => {
                write!(f, "byte \\x{byte:02x} at column {column}: a binary file, not text")
            }
            Self::TooLarge { limit_bytes, unpacked: false } => {
                write!(f, "larger than {}, the most this reader takes", Size(limit_bytes))
            }
            Self::TooLarge { limit_bytes, unpacked: true } => {
                write!(
                    f,
                    "gzip stream unpacks to more than {}, the most this reader takes",
                    Size(limit_bytes)
                )
            }
        }
    }
}

impl std::error::Error for Refusal {}

/// A size in bytes as the limits are stated: whole MiB or KiB where exact.
struct Size(u64);

impl fmt::Display for Size {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            n if n >= 1 << 20 && n.is_multiple_of(1 << 20) => write!(f, "{} MiB", n >> 20),
            n if n >= 1 << 10 && n.is_multiple_of(1 << 10) => write!(f, "{} KiB", n >> 10),
            n => write!(f, "{n} bytes"),
        }
    }
}

/// A bad file: which file, where in it and why.
///
/// It reads `FILE: WHY`, `FILE:LINE: WHY` for a line of a text format, or `FILE: ITEM N: WHY`
/// for an item of a format made of them (a GeoJSON feature, a shapefile record). `FILE` is
/// [`escape`]d; text a reason quotes from the file is an [`excerpt`].
#[derive(Clone, Debug, PartialEq)]
pub struct ReadError<K> {
    /// The file, as given to the reader.
    pub file: String,
    /// 1-based line number (0 for failures not tied to a line, such as opening the file).
    pub line: usize,
    /// 0-based index of the item the error concerns, in a format made of items.
    pub item: Option<usize>,
    /// The reason.
    pub kind: K,
}

/// The reasons one reader gives for a [`ReadError`].
pub trait Reason: fmt::Display {
    /// What an error calls the format's items (`feature`, `record`); formats read by lines
    /// have none.
    const ITEM: &'static str = "item";
}

impl<K> ReadError<K> {
    /// An error about the whole file.
    pub fn of_file(file: &str, kind: K) -> Self {
        Self::at_line(file, 0, kind)
    }

    /// An error at a 1-based `line` (0: none).
    pub fn at_line(file: &str, line: usize, kind: K) -> Self {
        Self { file: file.to_owned(), line, item: None, kind }
    }

    /// An error about the 0-based `item`, or the whole file for `None`.
    pub fn in_item(file: &str, item: Option<usize>, kind: K) -> Self {
        Self { file: file.to_owned(), line: 0, item, kind }
    }
}

impl<K: Reason> fmt::Display for ReadError<K> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", escape(&self.file))?;
        if self.line != 0 {
            write!(f, ":{}", self.line)?;
        }
        if let Some(i) = self.item {
            write!(f, ": {} {i}", K::ITEM)?;
        }
        write!(f, ": {}", self.kind)
    }
}

impl<K: Reason + fmt::Debug> std::error::Error for ReadError<K> {}

/// How much of a file a reader holds before it knows the file is good: all of it
/// ([`HoldAll`], for input that cannot be read twice), or up to a budget ([`HoldUpTo`]).
pub trait Hold {
    /// What it means to pass the budget: nothing for [`HoldAll`], which has none.
    type Spent;
    /// Whether `bytes` in all may be held.
    ///
    /// # Errors
    /// [`Self::Spent`] when they may not: the reader drops what it holds and only checks the
    /// rest.
    fn hold(&self, bytes: usize) -> Result<(), Self::Spent>;
}

/// Holds everything read.
#[derive(Clone, Copy, Debug)]
pub struct HoldAll;

impl Hold for HoldAll {
    type Spent = std::convert::Infallible;
    fn hold(&self, _: usize) -> Result<(), Self::Spent> {
        Ok(())
    }
}

/// Holds up to this many bytes.
#[derive(Clone, Copy, Debug)]
pub struct HoldUpTo(pub usize);

/// A file good as far as it was read, but larger than the budget: read it again to keep it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Spent;

impl Hold for HoldUpTo {
    type Spent = Spent;
    fn hold(&self, bytes: usize) -> Result<(), Spent> {
        if bytes <= self.0 { Ok(()) } else { Err(Spent) }
    }
}

/// Why [`read_line`] or [`read_to_end`] stopped.
#[derive(Debug)]
pub enum Fault {
    /// The source failed (or a gzip stream is corrupt).
    Io(io::Error),
    /// The input is not what a text reader takes.
    Refused(Refusal),
}

impl From<io::Error> for Fault {
    fn from(e: io::Error) -> Self {
        Self::Io(e)
    }
}

/// Whether `byte` is a control byte no text format here has. Tab, line feed, form feed and
/// carriage return are the ASCII whitespace the readers split and trim on.
pub const fn is_binary(byte: u8) -> bool {
    (byte < 0x20 && !matches!(byte, b'\t' | b'\n' | 0x0c | b'\r')) || byte == 0x7f
}

/// Reads one line (up to and including `\n`, or to the end of the input) into `buf`, which is
/// cleared first; returns the bytes read, 0 at the end of the input.
///
/// # Errors
/// [`Refusal::LineTooLong`] once the line passes `limit_bytes`, [`Refusal::Binary`] at the first
/// control byte ([`is_binary`]), either before anything after it is read; the source's failure.
///
/// # Memory
/// `buf` grows to at most `limit_bytes` plus one read buffer.
pub fn read_line<R: BufRead + ?Sized>(
    input: &mut R,
    buf: &mut Vec<u8>,
    limit_bytes: usize,
) -> Result<usize, Fault> {
    buf.clear();
    loop {
        let chunk = match input.fill_buf() {
            Ok(chunk) => chunk,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(Fault::Io(e)),
        };
        if chunk.is_empty() {
            return Ok(buf.len());
        }
        let stop = chunk.iter().position(|&b| b == b'\n' || is_binary(b));
        let take = stop.map_or(chunk.len(), |i| i + 1);
        let head = chunk.get(..take).unwrap_or(chunk);
        if let Some(&byte) = head.last().filter(|&&b| is_binary(b)) {
            return Err(Fault::Refused(Refusal::Binary { byte, column: buf.len() + take }));
        }
        // The line feed does not count toward the limit: a line of exactly the limit is taken.
        let content = take - usize::from(stop.is_some());
        if buf.len() + content > limit_bytes {
            return Err(Fault::Refused(Refusal::LineTooLong { limit_bytes }));
        }
        buf.extend_from_slice(head);
        input.consume(take);
        if stop.is_some() {
            return Ok(buf.len());
        }
    }
}

/// Why [`read_text_file`] could not give a file's text. Each names the file.
#[derive(Debug)]
pub enum TextError {
    /// The file could not be opened or read.
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: io::Error,
    },
    /// The file is larger than the limit ([`Refusal::TooLarge`]).
    Refused {
        /// The file.
        path: PathBuf,
        /// Why.
        refusal: Refusal,
    },
    /// The file is not UTF-8.
    NotUtf8 {
        /// The file.
        path: PathBuf,
        /// Where its first byte that is not UTF-8 is, from 0.
        offset: usize,
    },
}

impl fmt::Display for TextError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io { path, source } => write!(f, "{}: cannot read: {source}", path.display()),
            Self::Refused { path, refusal } => write!(f, "{}: {refusal}", path.display()),
            Self::NotUtf8 { path, offset } => {
                write!(
                    f,
                    "{}: not UTF-8 text (a byte that is not UTF-8 at byte offset {offset})",
                    path.display()
                )
            }
        }
    }
}

impl std::error::Error for TextError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Io { source, .. } => Some(source),
            Self::Refused { refusal, .. } => Some(refusal),
            Self::NotUtf8 { .. } => None,
        }
    }
}

/// Reads a text file of at most `limit_bytes`.
///
/// # Errors
/// [`TextError`]: it cannot be read, is larger than `limit_bytes` (refused having read one byte
/// more), or is not UTF-8.
pub fn read_text_file(path: &Path, limit_bytes: u64) -> Result<String, TextError> {
    let bytes = match std::fs::File::open(path)
        .map_err(Fault::Io)
        .and_then(|f| read_to_end(f, limit_bytes, false))
    {
        Ok(bytes) => bytes,
        Err(Fault::Io(source)) => return Err(TextError::Io { path: path.to_owned(), source }),
        Err(Fault::Refused(refusal)) => return Err(TextError::Refused { path: path.to_owned(), refusal }),
    };
    String::from_utf8(bytes)
        .map_err(|e| TextError::NotUtf8 { path: path.to_owned(), offset: e.utf8_error().valid_up_to() })
}

/// [`read_text_file`] with its error as the one line it prints, for a caller that carries
/// messages ([`crate::config::LoadError::Read`]).
///
/// # Errors
/// One line naming the file: it cannot be read, is larger than `limit_bytes` (refused having
/// read one byte more), or is not UTF-8.
pub fn read_text(path: &Path, limit_bytes: u64) -> Result<String, String> {
    read_text_file(path, limit_bytes).map_err(|e| e.to_string())
}

/// Reads all of `input`, refusing it as soon as it passes `limit_bytes` (read through
/// [`Read::take`], so at most one byte more is ever read). `unpacked` says whether the limit
/// is on a gzip stream's unpacked bytes, for the message.
///
/// # Errors
/// [`Refusal::TooLarge`], or the source's failure.
///
/// # Memory
/// At most `limit_bytes + 1` bytes.
pub fn read_to_end<R: Read>(input: R, limit_bytes: u64, unpacked: bool) -> Result<Vec<u8>, Fault> {
    let mut bytes = Vec::new();
    input.take(limit_bytes.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit_bytes {
        return Err(Fault::Refused(Refusal::TooLarge { limit_bytes, unpacked }));
    }
    Ok(bytes)
}

/// Whether `c` must be escaped to print safely: control characters (C0, DEL, C1) and the
/// bidirectional formatting characters that reorder what follows them on a line.
fn needs_escape(c: char) -> bool {
    c.is_control() || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

fn push_escaped(out: &mut String, text: &str) {
    for c in text.chars() {
        if !needs_escape(c) {
            out.push(c);
        } else if c.is_ascii() {
            let _ = write!(out, "\\x{:02x}", u32::from(c));
        } else {
            let _ = write!(out, "\\u{{{:x}}}", u32::from(c));
        }
    }
}

/// At most [`MAX_EXCERPT_BYTES`] of `bytes`, as printable text: control characters written
/// `\x1b` (or `\u{9b}` above ASCII), bytes that are not UTF-8 as `\xff`, and `…` after the
/// excerpt when the text went on.
pub fn excerpt(bytes: &[u8]) -> String {
    excerpt_at_most(bytes, MAX_EXCERPT_BYTES)
}

/// A library's message (which may quote the file) as one safe line: at most
/// [`MAX_MESSAGE_BYTES`] of it, escaped as [`excerpt`] does.
pub fn message(text: &str) -> String {
    excerpt_at_most(text.as_bytes(), MAX_MESSAGE_BYTES)
}

fn excerpt_at_most(bytes: &[u8], limit: usize) -> String {
    let cut = bytes.len() > limit;
    let mut end = bytes.len().min(limit);
    // A character the limit cuts is dropped whole rather than shown as broken bytes.
    if cut
        && let Some(start) =
            (end.saturating_sub(3)..end).rev().find(|&i| bytes.get(i).is_some_and(|b| b & 0xc0 != 0x80))
    {
        let width = bytes.get(start).map_or(1, |&b| match b {
            0xc0..=0xdf => 2,
            0xe0..=0xef => 3,
            0xf0..=0xf7 => 4,
            _ => 1,
        });
        let whole = bytes.get(start..start + width).is_some_and(|c| std::str::from_utf8(c).is_ok());
        if start + width > end && whole {
            end = start;
        }
    }
    let shown = bytes.get(..end).unwrap_or(bytes);
    let mut out = String::with_capacity(shown.len() + 3);
    for chunk in shown.utf8_chunks() {
        push_escaped(&mut out, chunk.valid());
        for byte in chunk.invalid() {
            let _ = write!(out, "\\x{byte:02x}");
        }
    }
    if cut {
        out.push('…');
    }
    out
}

/// `text` with every control character escaped as [`excerpt`] does, nothing cut: for names
/// the user gave (file names), and the last line of defence before a message is printed.
pub fn escape(text: &str) -> Cow<'_, str> {
    if !text.chars().any(needs_escape) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 8);
    push_escaped(&mut out, text);
    Cow::Owned(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn excerpt_escapes_controls_and_bad_utf8() {
        assert_eq!(excerpt(b"plain 12x"), "plain 12x");
        assert_eq!(excerpt(b"\x1b[31mred\x07\x00\x7f"), "\\x1b[31mred\\x07\\x00\\x7f");
        assert_eq!(excerpt(b"tab\there\r\n"), "tab\\x09here\\x0d\\x0a");
        assert_eq!(excerpt(b"\xff\xfe1"), "\\xff\\xfe1");
        // C1 controls (CSI is U+009B) and a bidirectional override.
        assert_eq!(excerpt("a\u{9b}b\u{202e}c".as_bytes()), "a\\u{9b}b\\u{202e}c");
        assert_eq!(excerpt("température".as_bytes()), "température");
    }

    #[test]
    fn excerpt_is_bounded() {
        let long = vec![b'7'; 10 * MAX_EXCERPT_BYTES];
        let e = excerpt(&long);
        assert_eq!(e, format!("{}…", "7".repeat(MAX_EXCERPT_BYTES)));
        // Escaped, the worst case is four characters a byte, and a cut character is dropped.
        let worst = excerpt(&[0u8; 1000]);
        assert_eq!(worst.len(), 4 * MAX_EXCERPT_BYTES + '…'.len_utf8());
        let mut cut = vec![b'a'; MAX_EXCERPT_BYTES - 1];
        cut.extend_from_slice("é and more".as_bytes());
        assert_eq!(excerpt(&cut), format!("{}…", "a".repeat(MAX_EXCERPT_BYTES - 1)));
    }

    #[test]
    fn a_library_message_is_one_bounded_line() {
        let quoted = format!("unknown variant `\x1b[2J{}`, expected one of ...", "v".repeat(5000));
        let m = message(&quoted);
        assert!(m.starts_with("unknown variant `\\x1b[2Jvvv") && m.ends_with("vvv…"), "{m}");
        assert!(m.len() <= MAX_MESSAGE_BYTES + 3 + 3, "{} bytes", m.len());
        assert_eq!(
            message("line 1, column 2: EOF\nwhile parsing"),
            "line 1, column 2: EOF\\x0awhile parsing"
        );
    }

    /// The three places an error names: the whole file, a line, an item.
    #[test]
    fn a_read_error_names_the_file_and_the_place() {
        #[derive(Debug)]
        struct Bad;
        impl fmt::Display for Bad {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("bad value")
            }
        }
        impl Reason for Bad {
            const ITEM: &'static str = "feature";
        }
        assert_eq!(ReadError::of_file("a\x1b[2J.csv", Bad).to_string(), "a\\x1b[2J.csv: bad value");
        assert_eq!(ReadError::at_line("fire.asc", 7, Bad).to_string(), "fire.asc:7: bad value");
        assert_eq!(
            ReadError::in_item("p.geojson", Some(2), Bad).to_string(),
            "p.geojson: feature 2: bad value"
        );
        assert_eq!(ReadError::in_item("p.geojson", None, Bad).to_string(), "p.geojson: bad value");
    }

    #[test]
    fn numbers_print_bounded() {
        assert_eq!(Number(-1185.5).to_string(), "-1185.5");
        assert_eq!(Number(1e39).to_string(), "1000000000000000000000000000000000000000");
        assert_eq!(Number(-1e300).to_string(), "-1e300");
        assert_eq!(Number(f64::MAX).to_string(), "1.7976931348623157e308");
    }

    #[test]
    fn escape_keeps_clean_text_as_is() {
        assert!(matches!(escape("fire.asc: 12 × 3 cells"), Cow::Borrowed(_)));
        assert_eq!(escape("bad\x1b]0;name\x07.asc"), "bad\\x1b]0;name\\x07.asc");
        assert_eq!(escape("two\nlines"), "two\\x0alines");
    }

    #[test]
    fn lines_are_read_whole_up_to_the_limit() {
        let mut input: &[u8] = b"first\nsecond line\r\nlast";
        let mut buf = Vec::new();
        let mut lines = Vec::new();
        while read_line(&mut input, &mut buf, 12).expect("text") > 0 {
            lines.push(String::from_utf8(buf.clone()).expect("UTF-8"));
        }
        assert_eq!(lines, ["first\n", "second line\r\n", "last"]);
    }

    #[test]
    fn a_long_line_is_refused_without_reading_on() {
        let text = [b"ok\n".as_slice(), &[b'9'; 100_000], b"\nafter\n"].concat();
        // A small read buffer: the refusal comes within one buffer of the limit.
        let mut input = io::BufReader::with_capacity(64, text.as_slice());
        let mut buf = Vec::new();
        assert_eq!(read_line(&mut input, &mut buf, 1000).expect("first line"), 3);
        let e = read_line(&mut input, &mut buf, 1000).expect_err("too long");
        assert!(matches!(e, Fault::Refused(Refusal::LineTooLong { limit_bytes: 1000 })), "{e:?}");
        assert!(buf.len() <= 1000);
        let unread = input.get_ref().len();
        assert!(unread >= text.len() - 3 - 1000 - 2 * 64, "read {} bytes", text.len() - unread);
        // Exactly the limit is taken.
        let mut exact: &[u8] = b"12345\n";
        assert_eq!(read_line(&mut exact, &mut buf, 5).expect("fits"), 6);
    }

    #[test]
    fn a_control_byte_is_refused_where_it_is() {
        let mut buf = Vec::new();
        let mut input: &[u8] = b"ncols 3\nnr\x00ows";
        read_line(&mut input, &mut buf, 100).expect("first line");
        let e = read_line(&mut input, &mut buf, 100).expect_err("binary");
        assert!(matches!(e, Fault::Refused(Refusal::Binary { byte: 0, column: 3 })), "{e:?}");
        for ok in [b'\t', 0x0c, b'\r'] {
            let line = [b'a', ok, b'b'];
            assert_eq!(read_line(&mut line.as_slice(), &mut buf, 100).expect("whitespace"), 3);
        }
        assert_eq!(
            Refusal::Binary { byte: 0x1b, column: 9 }.to_string(),
            "byte \\x1b at column 9: a binary file, not text"
        );
    }

    #[test]
    fn read_to_end_stops_one_byte_past_the_limit() {
        assert_eq!(read_to_end(&b"12345"[..], 5, false).expect("fits"), b"12345");
        let endless = io::repeat(b'x');
        let e = read_to_end(endless, 1 << 20, true).expect_err("too large");
        assert!(matches!(e, Fault::Refused(Refusal::TooLarge { limit_bytes: 1048576, unpacked: true })));
        let Fault::Refused(r) = e else { unreachable!() };
        assert_eq!(r.to_string(), "gzip stream unpacks to more than 1 MiB, the most this reader takes");
    }
}
