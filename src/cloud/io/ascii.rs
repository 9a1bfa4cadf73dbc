//! ASCII point clouds: XYZ, TXT, CSV, ASC — the exports of Geomagic, MATLAB and CloudCompare.
//!
//! - Fields separated by spaces, tabs, commas or semicolons (runs of separators count as one).
//! - Blank lines and comment lines (`#`, `//`, `%`, `!`) are skipped anywhere; non-numeric lines before the
//!   first data line are headers, and the last one with as many names as the data has columns names them
//!   (`//X,Y,Z,R,G,B` as CloudCompare writes it, `x y z intensity`, …). A lone integer before the data is a
//!   point-count line (as in PTS) and is skipped.
//! - Columns: `x y z` first unless a header or [`Columns`] says otherwise; further columns become
//!   intensity / RGB / label when named so, else named scalar fields (`column_4`, …).
//! - **Decimal commas** (European spreadsheet exports, `500009,6944;6600009,2320;156,9091`) are read as
//!   such when the file says so unambiguously: fields separated by semicolons, tabs or spaces that are
//!   each one number once their single comma is a decimal point, with either a semicolon on the line or a
//!   header naming as many columns as that reading gives. When commas could be either (`1,5 2,5 3,5`
//!   without a header) the file is refused rather than guessed: read as separators, each point would come
//!   out as two wrong ones. Such a file is parsed from a copy with the commas turned into points.
//! - A header naming `x`, `y` and `z` but a different number of columns than the data has is refused: the
//!   columns would be assigned by position and silently mean something else.
//! - A UTF-8 byte-order mark (Windows editors) is skipped. A file without any data line (empty, only
//!   headers, or not text at all) is an error, not a cloud of 0 points.
//!
//! # Speed and memory
//! The file is memory-mapped and cut into chunks at line ends; chunks are parsed in parallel straight into
//! their slice of the final arrays (sized by a fast newline count), then compacted in place — no per-line
//! allocation and no second copy of the points. Coordinates with up to five decimals are parsed as exact
//! integers in 10 µm quanta (see [`crate::cloud`]); longer or exponent forms fall back to a float parse.

use crate::cloud::{Frame, PointCloud, QUANTA_PER_METRE, Quanta, REACH_METRES};
use crate::error::{Error, Result};
use rayon::prelude::*;
use std::io::Write;
use std::path::Path;
use std::str::FromStr;

/// What a column of an ASCII file holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Column {
    X,
    Y,
    Z,
    Intensity,
    R,
    G,
    B,
    Label,
    Scalar(String),
    Skip,
}

impl Column {
    /// Interprets a header name or a `--columns` entry.
    pub fn from_name(name: &str) -> Column {
        let n = name.trim().trim_start_matches("//").trim_matches('"').to_ascii_lowercase();
        match n.as_str() {
            "x" | "e" | "east" | "easting" => Column::X,
            "y" | "n" | "north" | "northing" => Column::Y,
            "z" | "h" | "height" | "elevation" => Column::Z,
            "i" | "int" | "intensity" | "reflectance" => Column::Intensity,
            "r" | "red" => Column::R,
            "g" | "green" => Column::G,
            "b" | "blue" => Column::B,
            "label" | "class" | "classification" => Column::Label,
            "_" | "-" | "skip" => Column::Skip,
            _ => Column::Scalar(name.trim().trim_start_matches("//").trim_matches('"').to_string()),
        }
    }
}

/// The meaning of every column of an ASCII file, e.g. `x,y,z,intensity,r,g,b` or `x y z _ label`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Columns(pub Vec<Column>);

impl FromStr for Columns {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let cols: Vec<Column> = s
            .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
            .filter(|t| !t.is_empty())
            .map(Column::from_name)
            .collect();
        let columns = Columns(cols);
        columns.validate()?;
        Ok(columns)
    }
}

impl Columns {
    fn validate(&self) -> std::result::Result<(), String> {
        for (want, name) in [(Column::X, "x"), (Column::Y, "y"), (Column::Z, "z")] {
            match self.0.iter().filter(|c| **c == want).count() {
                1 => {}
                0 => return Err(format!("the columns name no `{name}`")),
                _ => return Err(format!("the columns name `{name}` twice")),
            }
        }
        let rgb = [Column::R, Column::G, Column::B].map(|c| self.0.contains(&c));
        if rgb.iter().any(|&b| b) && !rgb.iter().all(|&b| b) {
            return Err("colour needs all three of r, g and b".into());
        }
        Ok(())
    }
    /// Default meaning for `n` columns: x y z, then scalars named by their 1-based position.
    fn positional(n: usize) -> Columns {
        let mut v = vec![Column::X, Column::Y, Column::Z];
        v.extend((4..=n).map(|i| Column::Scalar(format!("column_{i}"))));
        Columns(v)
    }
}

// ---------------------------------------------------------------------------------------------
// Byte-level parsing
// ---------------------------------------------------------------------------------------------

#[inline]
fn is_sep(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b',' | b';')
}
#[inline]
fn is_eol(b: u8) -> bool {
    b == b'\n' || b == b'\r'
}

/// Why one field of a line could not be read.
#[derive(Debug, Clone, PartialEq)]
enum FieldError {
    Malformed(String),
    NonFinite(String),
}

fn token_at(b: &[u8], start: usize) -> (String, usize) {
    let mut end = start;
    while end < b.len() && !is_sep(b[end]) && !is_eol(b[end]) {
        end += 1;
    }
    (String::from_utf8_lossy(&b[start..end]).into_owned(), end)
}

/// Parses a decimal at `b[*i..]` into 10 µm quanta, advancing `*i` past it.
/// Exact for up to five decimals; otherwise correctly rounded through `f64`.
#[inline(always)]
fn parse_quanta(b: &[u8], i: &mut usize) -> std::result::Result<Quanta, FieldError> {
    match exact_quanta(b, i)? {
        Some(q) => Ok(q),
        None => slow_quanta(b, i),
    }
}

/// The integer fast path: `Ok(Some(q))` for a plain decimal with at most five decimals and 9 integer
/// digits, `Ok(None)` when the number needs a float parse (more decimals, an exponent), `Err` when the
/// token is no number at all. Advances `*i` only on `Ok(Some)`.
#[inline(always)]
fn exact_quanta(b: &[u8], i: &mut usize) -> std::result::Result<Option<Quanta>, FieldError> {
    let n = b.len();
    let start = *i;
    let mut p = start;
    let neg = p < n && b[p] == b'-';
    if p < n && (b[p] == b'-' || b[p] == b'+') {
        p += 1;
    }
    if let Some(q) = swar_quanta(b, p) {
        let (v, end) = q;
        *i = end;
        return Ok(Some(if neg { -v } else { v }));
    }
    // Digits accumulate with wrapping arithmetic: a number long enough to wrap is sent to the float
    // path by the digit-count checks below before its value is used.
    let (mut acc, int_end) = scan_digits(b, p, 0);
    let int_digits = int_end - p;
    p = int_end;
    let mut frac = 0usize;
    if p < n && b[p] == b'.' {
        let (v, frac_end) = scan_digits(b, p + 1, acc);
        frac = frac_end - (p + 1);
        acc = v;
        p = frac_end;
    }
    if int_digits > 9 || frac > 5 || (p < n && !is_sep(b[p]) && !is_eol(b[p])) {
        return Ok(None);
    }
    if int_digits + frac == 0 {
        return Err(FieldError::Malformed(token_at(b, start).0));
    }
    let q = acc as i64 * POW10[5 - frac];
    *i = p;
    Ok(Some(if neg { -q } else { q }))
}

/// Appends the decimal digits from `p` on to `acc`; returns the value and where the digits end.
#[inline(always)]
fn scan_digits(b: &[u8], mut p: usize, mut acc: u64) -> (u64, usize) {
    while p < b.len() {
        let d = b[p].wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        acc = acc.wrapping_mul(10).wrapping_add(d as u64);
        p += 1;
    }
    (acc, p)
}

/// Eight bytes at `p` as a little-endian word, if the slice holds them.
#[inline(always)]
fn word_at(b: &[u8], p: usize) -> Option<u64> {
    let w: [u8; 8] = b.get(p..p + 8)?.try_into().ok()?;
    Some(u64::from_le_bytes(w))
}

/// How many leading bytes of `w` are ASCII digits, and their value (SWAR: no per-byte loop).
///
/// `x = w ^ '0'…` turns digits into 0–9; adding 0x76 to a byte sets its top bit exactly when it is ≥ 10,
/// and a carry can only leave a byte that is already a non-digit, so the lowest flagged byte is exact.
/// The digits are then moved to the top bytes (leading zeros below) and combined pairwise in three
/// multiplications (the classic 8-digit parse).
#[inline(always)]
fn swar_digits(w: u64) -> (u64, usize) {
    let x = w ^ 0x3030_3030_3030_3030;
    let flags = (x.wrapping_add(0x7676_7676_7676_7676) | x) & 0x8080_8080_8080_8080;
    let k = (flags.trailing_zeros() / 8) as usize;
    if k == 0 {
        return (0, 0);
    }
    let mut y = if k == 8 { x } else { x << (8 * (8 - k)) };
    y = (y.wrapping_mul(10).wrapping_add(y >> 8)) & 0x00FF_00FF_00FF_00FF;
    y = (y.wrapping_mul(100).wrapping_add(y >> 16)) & 0x0000_FFFF_0000_FFFF;
    y = (y.wrapping_mul(10_000).wrapping_add(y >> 32)) & 0x0000_0000_FFFF_FFFF;
    (y, k)
}

/// The common case of a coordinate — at most 7 integer digits, at most 5 decimals, 16 bytes of room —
/// parsed word-wise: returns the unsigned quanta and the end position, or `None` for the general path.
#[inline(always)]
fn swar_quanta(b: &[u8], p: usize) -> Option<(i64, usize)> {
    let (int, k) = swar_digits(word_at(b, p)?);
    if k == 8 {
        return None;
    }
    let mut end = p + k;
    let (mut value, mut frac) = (int, 0usize);
    if b.get(end) == Some(&b'.') {
        let (f, fk) = swar_digits(word_at(b, end + 1)?);
        if fk > 5 {
            return None;
        }
        value = int * POW10[fk] as u64 + f;
        frac = fk;
        end += 1 + fk;
    }
    let terminated = b.get(end).is_some_and(|&c| is_sep(c) || is_eol(c));
    if !terminated || k + frac == 0 {
        return None;
    }
    Some((value as i64 * POW10[5 - frac], end))
}

const POW10: [i64; 6] = [1, 10, 100, 1_000, 10_000, 100_000];

#[cold]
fn slow_quanta(b: &[u8], i: &mut usize) -> std::result::Result<Quanta, FieldError> {
    let v = slow_f64(b, i)?;
    crate::cloud::metres_to_quanta(v).ok_or_else(|| FieldError::Malformed(format!("{v}")))
}

#[cold]
fn slow_f64(b: &[u8], i: &mut usize) -> std::result::Result<f64, FieldError> {
    let (tok, end) = token_at(b, *i);
    match tok.parse::<f64>() {
        Ok(v) if v.is_finite() => {
            *i = end;
            Ok(v)
        }
        Ok(_) => Err(FieldError::NonFinite(tok)),
        Err(_) => Err(FieldError::Malformed(tok)),
    }
}

/// Parses a decimal into `f64` (attributes); the common short forms without a float parser.
#[inline]
fn parse_f64(b: &[u8], i: &mut usize) -> std::result::Result<f64, FieldError> {
    let negative = b.get(*i) == Some(&b'-');
    match exact_quanta(b, i) {
        // -0 keeps its sign, so that attribute values survive a round trip bit for bit.
        Ok(Some(0)) if negative => Ok(-0.0),
        Ok(Some(q)) => Ok(q as f64 / QUANTA_PER_METRE as f64),
        _ => slow_f64(b, i),
    }
}

#[inline]
fn skip_seps(b: &[u8], i: &mut usize) {
    while *i < b.len() && is_sep(b[*i]) {
        *i += 1;
    }
}

#[inline]
fn skip_line(b: &[u8], i: &mut usize) {
    match memchr::memchr(b'\n', &b[*i..]) {
        Some(k) => *i += k + 1,
        None => *i = b.len(),
    }
}

/// Is this line (starting at `i`, separators skipped) a comment?
#[inline]
fn is_comment(b: &[u8], i: usize) -> bool {
    match b[i] {
        b'#' | b'%' | b'!' => true,
        b'/' => b.get(i + 1) == Some(&b'/'),
        _ => false,
    }
}

/// Splits a line into tokens (for headers and column counting; not on the hot path).
fn tokens(line: &[u8]) -> Vec<String> {
    line.split(|&c| is_sep(c) || is_eol(c))
        .filter(|t| !t.is_empty())
        .map(|t| String::from_utf8_lossy(t).into_owned())
        .collect()
}

fn looks_numeric(tok: &str) -> bool {
    let mut i = 0;
    parse_f64(tok.as_bytes(), &mut i).is_ok() && i == tok.len()
}

// ---------------------------------------------------------------------------------------------
// Reading
// ---------------------------------------------------------------------------------------------

/// What precedes the data: where it starts, on which line, how many columns it has, and their names.
struct Prelude {
    data_start: usize,
    first_line: u64,
    ncols: usize,
    header: Option<Vec<String>>,
    /// Commas are decimal commas (see the module docs): parse a copy with points instead.
    decimal_comma: bool,
}

/// The fields of a line split at semicolons, tabs and spaces only, if each is one number once its
/// (at most one) comma is read as a decimal point and at least one comma was there.
fn decimal_comma_fields(line: &[u8]) -> Option<usize> {
    let mut n = 0;
    let mut commas = 0;
    for t in line.split(|&c| matches!(c, b' ' | b'\t' | b';') || is_eol(c)).filter(|t| !t.is_empty()) {
        let k = t.iter().filter(|&&c| c == b',').count();
        // A decimal comma sits between digits; `1, 2, 3` is a comma-and-space separated line.
        let between_digits =
            |i: usize| i > 0 && t[i - 1].is_ascii_digit() && t.get(i + 1).is_some_and(u8::is_ascii_digit);
        if k > 1 || (k == 1 && !t.iter().position(|&c| c == b',').is_some_and(between_digits)) {
            return None;
        }
        commas += k;
        let fixed: Vec<u8> = t.iter().map(|&c| if c == b',' { b'.' } else { c }).collect();
        if !looks_numeric(std::str::from_utf8(&fixed).ok()?) {
            return None;
        }
        n += 1;
    }
    (commas > 0 && n >= 3).then_some(n)
}

fn line_end(b: &[u8], start: usize) -> usize {
    memchr::memchr(b'\n', &b[start..]).map_or(b.len(), |k| start + k)
}

fn read_prelude(path: &Path, b: &[u8]) -> Result<Option<Prelude>> {
    let mut pos = 0;
    let mut line = 1u64;
    let mut candidates: Vec<Vec<String>> = Vec::new();
    while pos < b.len() {
        let end = line_end(b, pos);
        let toks = tokens(&b[pos..end]);
        let numeric = !toks.is_empty() && toks.iter().all(|t| looks_numeric(t));
        if numeric && toks.len() == 1 && candidates.is_empty() && toks[0].bytes().all(|c| c.is_ascii_digit()) {
            // A point-count line (PTS style); the data follows.
        } else if numeric || decimal_comma_fields(&b[pos..end]).is_some() {
            let line_bytes = &b[pos..end];
            let named = candidates.last().map(Vec::len);
            if let Some(n) = decimal_comma_fields(line_bytes) {
                let semicolons = line_bytes.contains(&b';');
                if semicolons || named == Some(n) {
                    return Ok(Some(Prelude {
                        data_start: pos,
                        first_line: line,
                        ncols: n,
                        header: None,
                        decimal_comma: true,
                    }));
                }
                if named != Some(toks.len()) {
                    return Err(Error::at_line(
                        path,
                        line,
                        format!(
                            "ambiguous commas: read as separators the line has {} columns, read as decimal commas {n}; \
                             give a header line naming the columns, or separate the columns with semicolons",
                            toks.len()
                        ),
                    ));
                }
            }
            if toks.len() < 3 {
                return Err(Error::at_line(
                    path,
                    line,
                    format!("expected at least 3 columns (x y z), found {}", toks.len()),
                ));
            }
            let header = candidates.iter().rev().find(|h| h.len() == toks.len()).cloned();
            if header.is_none()
                && let Some(h) = candidates.last()
                && Columns(h.iter().map(|n| Column::from_name(n)).collect()).validate().is_ok()
            {
                return Err(Error::at_line(
                    path,
                    line,
                    format!(
                        "the header names {} columns ({}) but this first data line has {}: check the separators",
                        h.len(),
                        h.join(" "),
                        toks.len()
                    ),
                ));
            }
            return Ok(Some(Prelude {
                data_start: pos,
                first_line: line,
                ncols: toks.len(),
                header,
                decimal_comma: false,
            }));
        } else if !toks.is_empty() {
            let mut names = toks;
            if let Some(first) = names.first_mut() {
                *first = first.trim_start_matches(['#', '/', '%', '!']).to_string();
            }
            names.retain(|n| !n.is_empty());
            candidates.push(names);
        }
        pos = end + 1;
        line += 1;
    }
    Ok(None)
}

/// One chunk's slice of the output arrays.
struct Sink<'a> {
    xyz: &'a mut [[i32; 3]],
    extra: Vec<&'a mut [f32]>,
}

/// The outcome of parsing one chunk.
struct ChunkResult {
    points: usize,
    /// Line (relative to the chunk start, 0-based) and reason of the first error.
    error: Option<(u64, String)>,
}

/// Column layout used by the hot loop: for each file column, where its value goes.
#[derive(Clone, Copy)]
enum Slot {
    Coord(usize),
    Extra(usize),
    Skip,
}

/// A signed coordinate on the word path (see [`swar_quanta`]).
#[inline(always)]
fn swar_signed(b: &[u8], p: usize) -> Option<(i64, usize)> {
    let (neg, start) = match b.get(p) {
        Some(b'-') => (true, p + 1),
        Some(b'+') => (false, p + 1),
        _ => (false, p),
    };
    let (q, end) = swar_quanta(b, start)?;
    Some((if neg { -q } else { q }, end))
}

/// Separators after a field: at least one, then any run.
#[inline(always)]
fn after_seps(b: &[u8], mut p: usize) -> Option<usize> {
    let start = p;
    while p < b.len() && is_sep(b[p]) {
        p += 1;
    }
    (p > start).then_some(p)
}

/// The fast path for the commonest file there is — `x y z` per line, plain decimals — parsing a whole
/// line without per-column dispatch. Returns the three quanta and the start of the next line, or `None`
/// to let the general path parse (and, if need be, report on) the line.
#[inline(always)]
fn fast_xyz_line(b: &[u8], i: usize) -> Option<([i64; 3], usize)> {
    let (x, p) = swar_signed(b, i)?;
    let (y, p) = swar_signed(b, after_seps(b, p)?)?;
    let (z, mut p) = swar_signed(b, after_seps(b, p)?)?;
    while p < b.len() && is_sep(b[p]) {
        p += 1;
    }
    if p < b.len() && b[p] == b'\r' {
        p += 1;
    }
    match b.get(p) {
        Some(b'\n') => Some(([x, y, z], p + 1)),
        None => Some(([x, y, z], p)),
        _ => None,
    }
}

fn parse_chunk(b: &[u8], slots: &[Slot], frame: Frame, sink: &mut Sink) -> ChunkResult {
    let mut i = 0;
    let mut line = 0u64;
    let mut n = 0usize;
    let ncols = slots.len();
    let origin = frame.origin_quanta();
    let xyz_only = matches!(slots, [Slot::Coord(0), Slot::Coord(1), Slot::Coord(2)]);
    let fail = |line: u64, n: usize, reason: String| ChunkResult { points: n, error: Some((line, reason)) };
    while i < b.len() {
        skip_seps(b, &mut i);
        if i >= b.len() {
            break;
        }
        if xyz_only && let Some((q, next)) = fast_xyz_line(b, i) {
            let local = [q[0] - origin[0], q[1] - origin[1], q[2] - origin[2]];
            if let (Ok(x), Ok(y), Ok(z)) = (i32::try_from(local[0]), i32::try_from(local[1]), i32::try_from(local[2])) {
                sink.xyz[n] = [x, y, z];
                n += 1;
                line += 1;
                i = next;
                continue;
            }
        }
        if is_eol(b[i]) || is_comment(b, i) {
            skip_line(b, &mut i);
            line += 1;
            continue;
        }
        let mut q = [0i64; 3];
        for (col, slot) in slots.iter().enumerate() {
            if i >= b.len() || is_eol(b[i]) {
                return fail(line, n, format!("expected {ncols} columns as on the first data line, found {col}"));
            }
            let r = match slot {
                Slot::Coord(k) => parse_quanta(b, &mut i).map(|v| q[*k] = v),
                Slot::Extra(k) => parse_f64(b, &mut i).map(|v| sink.extra[*k][n] = v as f32),
                Slot::Skip => parse_f64(b, &mut i).map(|_| ()),
            };
            if let Err(e) = r {
                let reason = match e {
                    FieldError::Malformed(t) => format!("malformed number `{t}` in column {}", col + 1),
                    FieldError::NonFinite(t) => format!("not a finite number `{t}` in column {}", col + 1),
                };
                return fail(line, n, reason);
            }
            skip_seps(b, &mut i);
        }
        if i < b.len() && !is_eol(b[i]) {
            let extra = tokens(&b[i..line_end(b, i)]).len();
            return fail(line, n, format!("{} columns where the first data line has {ncols}", ncols + extra));
        }
        let local = [q[0] - origin[0], q[1] - origin[1], q[2] - origin[2]];
        match (i32::try_from(local[0]), i32::try_from(local[1]), i32::try_from(local[2])) {
            (Ok(x), Ok(y), Ok(z)) => sink.xyz[n] = [x, y, z],
            _ => {
                return fail(
                    line,
                    n,
                    format!("point lies more than {:.0} m from the first point; split the file", REACH_METRES),
                );
            }
        }
        n += 1;
        // The parse stopped at the line end: step over it without a search.
        if i < b.len() && b[i] == b'\r' {
            i += 1;
        }
        if i < b.len() && b[i] == b'\n' {
            i += 1;
        }
        line += 1;
    }
    ChunkResult { points: n, error: None }
}

/// Cuts `b` into about `n` pieces that end at line ends.
fn split_lines(b: &[u8], n: usize) -> Vec<&[u8]> {
    let target = b.len().div_ceil(n.max(1)).max(1);
    let mut out = Vec::new();
    let mut start = 0;
    while start < b.len() {
        let mut end = (start + target).min(b.len());
        if end < b.len() {
            end = memchr::memchr(b'\n', &b[end..]).map_or(b.len(), |k| end + k + 1);
        }
        out.push(&b[start..end]);
        start = end;
    }
    out
}

fn count_lines(b: &[u8]) -> usize {
    memchr::memchr_iter(b'\n', b).count() + usize::from(b.last().is_some_and(|&c| c != b'\n'))
}

/// Reads an ASCII point cloud.
pub fn read(path: &Path, columns: Option<&Columns>) -> Result<PointCloud> {
    super::with_bytes(path, |b| parse_bytes(path, b, columns))
}

/// Parses ASCII point-cloud bytes (the body of [`read`], also used for PTS).
pub fn parse_bytes(path: &Path, b: &[u8], columns: Option<&Columns>) -> Result<PointCloud> {
    let b = b.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(b);
    let Some(prelude) = read_prelude(path, b)? else {
        return Err(Error::in_file(
            path,
            "no data line (x y z …) in the file: empty, only headers, or not an ASCII point cloud",
        ));
    };
    if prelude.decimal_comma {
        let copy: Vec<u8> = b.iter().map(|&c| if c == b',' { b'.' } else { c }).collect();
        return parse_bytes(path, &copy, columns);
    }
    let cols = match columns {
        Some(c) => c.clone(),
        None => match &prelude.header {
            Some(names) => {
                let c = Columns(names.iter().map(|n| Column::from_name(n)).collect());
                if c.validate().is_ok() { c } else { Columns::positional(prelude.ncols) }
            }
            None => Columns::positional(prelude.ncols),
        },
    };
    if cols.0.len() != prelude.ncols {
        return Err(Error::at_line(
            path,
            prelude.first_line,
            format!("{} columns given but the first data line has {}", cols.0.len(), prelude.ncols),
        ));
    }
    // Frame: the first point rounded to whole metres.
    let data = &b[prelude.data_start..];
    let mut first = [0i64; 3];
    {
        let mut i = 0;
        for (col, c) in cols.0.iter().enumerate() {
            skip_seps(data, &mut i);
            let k = match c {
                Column::X => Some(0),
                Column::Y => Some(1),
                Column::Z => Some(2),
                _ => None,
            };
            let r = match k {
                Some(k) => parse_quanta(data, &mut i).map(|v| first[k] = v),
                None => parse_f64(data, &mut i).map(|_| ()),
            };
            if let Err(FieldError::Malformed(t) | FieldError::NonFinite(t)) = r {
                return Err(Error::at_line(
                    path,
                    prelude.first_line,
                    format!("bad number `{t}` in column {}", col + 1),
                ));
            }
        }
    }
    let frame = Frame::around_quanta(first);

    let mut extra_cols: Vec<Column> = Vec::new();
    let slots: Vec<Slot> = cols
        .0
        .iter()
        .map(|c| match c {
            Column::X => Slot::Coord(0),
            Column::Y => Slot::Coord(1),
            Column::Z => Slot::Coord(2),
            Column::Skip => Slot::Skip,
            other => {
                extra_cols.push(other.clone());
                Slot::Extra(extra_cols.len() - 1)
            }
        })
        .collect();

    let chunks = split_lines(data, rayon::current_num_threads() * 8);
    let line_counts: Vec<usize> = chunks.par_iter().map(|c| count_lines(c)).collect();
    let total: usize = line_counts.iter().sum();
    let progress = crate::progress::bar(data.len() as u64, format!("reading {}", super::file_label(path)), true);

    let mut xyz: Vec<[i32; 3]> = crate::cloud::zeroed(total);
    let mut extra: Vec<Vec<f32>> = extra_cols.iter().map(|_| crate::cloud::zeroed(total)).collect();
    let results: Vec<ChunkResult> = {
        let mut xyz_parts = split_by_counts(&mut xyz, &line_counts);
        let mut extra_parts: Vec<Vec<&mut [f32]>> = (0..chunks.len()).map(|_| Vec::new()).collect();
        for col in extra.iter_mut() {
            for (k, part) in split_by_counts(col, &line_counts).into_iter().enumerate() {
                extra_parts[k].push(part);
            }
        }
        chunks
            .par_iter()
            .zip(xyz_parts.par_drain(..))
            .zip(extra_parts.into_par_iter())
            .map(|((chunk, xyz), extra)| {
                let mut sink = Sink { xyz, extra };
                let r = parse_chunk(chunk, &slots, frame, &mut sink);
                progress.inc(chunk.len() as u64);
                r
            })
            .collect()
    };
    progress.finish_and_clear();

    // The first error in file order, with its absolute line number.
    let mut line_base = prelude.first_line;
    for (r, &lines) in results.iter().zip(&line_counts) {
        if let Some((l, reason)) = &r.error {
            return Err(Error::at_line(path, line_base + l, reason.clone()));
        }
        line_base += lines as u64;
    }

    // Compact the chunk slices into one contiguous run.
    let counts: Vec<usize> = results.iter().map(|r| r.points).collect();
    compact(&mut xyz, &line_counts, &counts);
    for col in extra.iter_mut() {
        compact(col, &line_counts, &counts);
    }
    let mut cloud = PointCloud::new(frame, xyz);
    assign_extra_columns(&mut cloud, &extra_cols, extra);
    Ok(cloud)
}

fn split_by_counts<'a, T>(mut v: &'a mut [T], counts: &[usize]) -> Vec<&'a mut [T]> {
    let mut out = Vec::with_capacity(counts.len());
    for &c in counts {
        let (head, tail) = v.split_at_mut(c);
        out.push(head);
        v = tail;
    }
    out
}

/// Moves each chunk's `used` leading entries down so they follow each other; truncates the rest.
fn compact<T: Copy>(v: &mut Vec<T>, capacities: &[usize], used: &[usize]) {
    let mut src = 0;
    let mut dst = 0;
    for (&cap, &n) in capacities.iter().zip(used) {
        if src != dst {
            v.copy_within(src..src + n, dst);
        }
        dst += n;
        src += cap;
    }
    v.truncate(dst);
    v.shrink_to_fit();
}

fn assign_extra_columns(cloud: &mut PointCloud, cols: &[Column], mut values: Vec<Vec<f32>>) {
    let take = |values: &mut Vec<Vec<f32>>, c: &Column| {
        cols.iter().position(|x| x == c).map(|k| std::mem::take(&mut values[k]))
    };
    if let Some(i) = take(&mut values, &Column::Intensity) {
        cloud.set_intensity(i);
    }
    if let (Some(r), Some(g), Some(b)) =
        (take(&mut values, &Column::R), take(&mut values, &Column::G), take(&mut values, &Column::B))
    {
        // 8-bit colours (the common case in text files) are scaled to 16 bit like LAS; larger values are 16 bit.
        let max = r.iter().chain(&g).chain(&b).fold(0f32, |m, &v| m.max(v));
        let scale = if max <= 255.0 { 257.0 } else { 1.0 };
        let to16 = |v: f32| (v * scale).round().clamp(0.0, 65535.0) as u16;
        cloud.set_rgb(r.iter().zip(&g).zip(&b).map(|((&r, &g), &b)| [to16(r), to16(g), to16(b)]).collect());
    }
    if let Some(l) = take(&mut values, &Column::Label) {
        cloud.set_label(l.iter().map(|&v| v.round().clamp(0.0, 255.0) as u8).collect());
    }
    // All at once: one `set_scalar` per column searches the fields so far, quadratic in the column count
    // (a 100 000-column line took 32 s).
    let scalars = cols.iter().zip(values).filter_map(|(c, values)| match c {
        Column::Scalar(name) => Some(crate::cloud::Scalar { name: name.clone(), values }),
        _ => None,
    });
    cloud.set_scalars(scalars);
}

// ---------------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------------

/// Formats quanta as a decimal with `decimals` (0–5) places, rounding half away from zero; exact.
fn push_fixed(out: &mut Vec<u8>, q: Quanta, decimals: u8) {
    let d = decimals.min(5) as usize;
    let div = POW10[5 - d];
    let mut mag = q.unsigned_abs() as i64;
    mag = (mag + div / 2) / div;
    if q < 0 && mag != 0 {
        out.push(b'-');
    }
    let unit = POW10[d];
    let int = mag / unit;
    let frac = mag % unit;
    let mut buf = itoa_buf(int as u64);
    out.append(&mut buf);
    if d > 0 {
        out.push(b'.');
        let f = itoa_buf(frac as u64);
        out.extend(std::iter::repeat_n(b'0', d - f.len()));
        out.extend_from_slice(&f);
    }
}

fn itoa_buf(mut v: u64) -> Vec<u8> {
    let mut tmp = [0u8; 20];
    let mut k = tmp.len();
    loop {
        k -= 1;
        tmp[k] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    tmp[k..].to_vec()
}

/// Shortest text that reads back as the same `f32`.
fn push_f32(out: &mut Vec<u8>, v: f32) {
    let _ = write!(out, "{v}");
}

/// Writes `x y z [intensity] [r g b] [label] [scalars…]`, space separated, with a `//` header naming the
/// columns when there is more than x y z (the header this reader and CloudCompare understand).
pub fn write<W: Write>(w: &mut W, cloud: &PointCloud, decimals: u8) -> std::io::Result<()> {
    let attrs = cloud.attributes();
    let rgb8 = cloud.rgb().is_some_and(|c| c.iter().all(|p| p.iter().all(|v| v % 257 == 0)));
    let has_extra = attrs.intensity || attrs.rgb || attrs.label || !attrs.scalars.is_empty();
    if has_extra {
        let mut h = String::from("//x y z");
        if attrs.intensity {
            h.push_str(" intensity");
        }
        if attrs.rgb {
            h.push_str(" red green blue");
        }
        if attrs.label {
            h.push_str(" label");
        }
        for s in &attrs.scalars {
            h.push(' ');
            h.push_str(&s.replace(char::is_whitespace, "_"));
        }
        writeln!(w, "{h}")?;
    }
    super::write_blocks(w, cloud.len(), 40, |range, out| {
        for i in range {
            let q = cloud.world_quanta(i);
            for (k, v) in q.iter().enumerate() {
                if k > 0 {
                    out.push(b' ');
                }
                push_fixed(out, *v, decimals);
            }
            if let Some(it) = cloud.intensity() {
                out.push(b' ');
                push_f32(out, it[i]);
            }
            if let Some(c) = cloud.rgb() {
                for v in c[i] {
                    out.push(b' ');
                    out.extend_from_slice(&itoa_buf(if rgb8 { v / 257 } else { v } as u64));
                }
            }
            if let Some(l) = cloud.label() {
                out.push(b' ');
                out.extend_from_slice(&itoa_buf(l[i] as u64));
            }
            for s in cloud.scalars() {
                out.push(b' ');
                push_f32(out, s.values[i]);
            }
            out.push(b'\n');
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<PointCloud> {
        parse_bytes(Path::new("t.xyz"), text.as_bytes(), None)
    }

    #[test]
    fn quanta_parsing_is_exact_and_rounds_long_decimals() {
        let q = |s: &str| parse_quanta(s.as_bytes(), &mut 0);
        assert_eq!(q("512345.6789"), Ok(51234567890));
        assert_eq!(q("-0.00001"), Ok(-1));
        assert_eq!(q("+12"), Ok(1200000));
        assert_eq!(q(".5"), Ok(50000));
        assert_eq!(q("1.234567"), Ok(123457));
        assert_eq!(q("1e3"), Ok(100000000));
        assert_eq!(q("abc"), Err(FieldError::Malformed("abc".into())));
        assert_eq!(q("nan"), Err(FieldError::NonFinite("nan".into())));
        assert_eq!(q("1.2.3"), Err(FieldError::Malformed("1.2.3".into())));
    }

    #[test]
    fn word_parser_agrees_with_the_float_parser() {
        // Every length of integer and fraction part the word path takes or declines, signs, and
        // each terminator, checked against `f64` parsing rounded to quanta.
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for _ in 0..200_000 {
            let r = next();
            let int_len = (r % 10) as usize;
            let frac_len = ((r >> 8) % 8) as usize;
            let mut tok = String::new();
            match (r >> 16) % 3 {
                0 => tok.push('-'),
                1 => tok.push('+'),
                _ => {}
            }
            for k in 0..int_len {
                tok.push((b'0' + ((r >> (20 + 3 * k)) % 10) as u8) as char);
            }
            if frac_len > 0 || (r >> 60) & 1 == 1 {
                tok.push('.');
            }
            let f = next();
            for k in 0..frac_len {
                tok.push((b'0' + ((f >> (4 * k)) % 10) as u8) as char);
            }
            let term = [" 1 2 3\n", "\n", ",", ";", "\t", "\r\n"][(f >> 40) as usize % 6];
            let text = format!("{tok}{term}");
            let got = parse_quanta(text.as_bytes(), &mut 0);
            let want = tok.parse::<f64>().ok().and_then(crate::cloud::metres_to_quanta);
            match want {
                Some(q) => assert_eq!(got, Ok(q), "token `{tok}`"),
                None => assert!(got.is_err(), "token `{tok}` gave {got:?}"),
            }
        }
    }

    #[test]
    fn separators_headers_comments_and_extra_columns() {
        let c = parse(
            "//X,Y,Z,Intensity,R,G,B\n# comment\n1.5,2.5,3.5,0.25,255,0,128\n\n4;5;6;0.5;0;255;0\r\n7\t8  9 1 1 2 3\n",
        )
        .unwrap();
        assert_eq!(c.len(), 3);
        assert_eq!(c.world(1), [4.0, 5.0, 6.0]);
        assert_eq!(c.intensity().unwrap(), &[0.25, 0.5, 1.0]);
        assert_eq!(c.rgb().unwrap()[0], [65535, 0, 128 * 257]);
    }

    #[test]
    fn fast_xyz_lines_equal_the_general_parse() {
        // Plain x y z lines take the word path; the same values with a fourth column take the general one.
        let lines = [
            "500000.12345 6600000.5 -12.25",
            "+500001 6600001.0 -0.00001  ",
            "500002.1,6600002.22;3.333\r",
            "500003.75\t6600003\t1e1",
        ];
        let xyz: String = lines.iter().map(|l| format!("{l}\n")).collect();
        let with_extra: String = lines.iter().map(|l| format!("{} 7\n", l.trim_end_matches('\r').trim_end())).collect();
        let (a, b) = (parse(&xyz).unwrap(), parse(&with_extra).unwrap());
        assert_eq!(a.len(), 4);
        for i in 0..4 {
            assert_eq!(a.world(i), b.world(i), "line {i}");
        }
        assert_eq!(a.world(0), [500000.12345, 6600000.5, -12.25]);
        assert_eq!(a.world(1), [500001.0, 6600001.0, -0.00001]);
        assert_eq!(a.world(3), [500003.75, 6600003.0, 10.0]);
    }

    #[test]
    fn unnamed_extra_columns_become_scalars_and_count_lines_are_skipped() {
        let c = parse("2\n1 2 3 9\n4 5 6 8\n").unwrap();
        assert_eq!(c.len(), 2);
        assert_eq!(c.scalar("column_4").unwrap(), &[9.0, 8.0]);
    }

    #[test]
    fn errors_name_the_line_and_reason() {
        let e = parse("1 2 3\n4 5 x\n").unwrap_err().to_string();
        assert_eq!(e, "t.xyz:2: malformed number `x` in column 3");
        let e = parse("1 2 3\n4 5\n").unwrap_err().to_string();
        assert_eq!(e, "t.xyz:2: expected 3 columns as on the first data line, found 2");
        let e = parse("x y z\n1 2 3\n4 5 6 7\n").unwrap_err().to_string();
        assert_eq!(e, "t.xyz:3: 4 columns where the first data line has 3");
        let e = parse("1 2 3\n4 NaN 6\n").unwrap_err().to_string();
        assert_eq!(e, "t.xyz:2: not a finite number `NaN` in column 2");
        let e = parse("1 2\n").unwrap_err().to_string();
        assert_eq!(e, "t.xyz:1: expected at least 3 columns (x y z), found 2");
    }

    #[test]
    fn error_line_numbers_are_right_across_chunks() {
        let mut text = String::new();
        for i in 0..200_000 {
            text.push_str(&format!("{}.{:03} 6600000.25 100.125\n", 500000 + i / 1000, i % 1000));
        }
        text.push_str("500000 6600000 oops\n");
        let e = parse(&text).unwrap_err().to_string();
        assert_eq!(e, "t.xyz:200001: malformed number `oops` in column 3");
    }

    #[test]
    fn fixed_formatting_rounds_half_away_from_zero() {
        let f = |q, d| {
            let mut v = Vec::new();
            push_fixed(&mut v, q, d);
            String::from_utf8(v).unwrap()
        };
        assert_eq!(f(51234567890, 4), "512345.6789");
        assert_eq!(f(51234567895, 4), "512345.6790");
        assert_eq!(f(-5, 4), "-0.0001");
        assert_eq!(f(-4, 4), "0.0000");
        assert_eq!(f(123, 0), "0");
        assert_eq!(f(-150000, 0), "-2");
    }
}
