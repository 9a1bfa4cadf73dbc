//! Leica PTS and PTX.
//!
//! # PTS
//! A point-count line, then one point per line: `x y z intensity [r g b]` (also `x y z` and `x y z r g b`),
//! chosen by the column count of the block's first point line. Leica intensity (−2048…2047) is stored as
//! written; 8-bit colours are scaled by 257 to 16 bit. Some exporters concatenate several blocks (count
//! line, points, count line, points…): every block is read and re-based into the frame of the first.
//!
//! The count line is checked against the points that follow it: fewer points than claimed is an error
//! (the file is truncated), more is only a warning on stderr (the points are real and are kept; a later
//! block starts at the next line that is a lone integer). The point lines themselves go through the
//! parallel ASCII parser ([`ascii::parse_bytes`]).
//!
//! # PTX
//! One or more scans, each a header and a `rows × columns` grid of points in the scanner frame:
//! ```text
//! columns
//! rows
//! st1 st2 st3        scanner position (registered)
//! sx1 sx2 sx3        scanner axes (registered), three lines
//! sy1 sy2 sy3
//! sz1 sz2 sz3
//! r11 r12 r13 0      4×4 transformation matrix, row-major as written: the rotation in the first three
//! r21 r22 r23 0      rows, the translation in the last (a point is a row vector: world = [x y z 1]·M)
//! r31 r32 r33 0
//! tr1 tr2 tr3 1
//! x y z intensity [r g b]   rows × columns lines
//! ```
//! The matrix is authoritative (the position and axis lines repeat it for registered scans and are
//! ignored). Each point is transformed in `f64` and only then quantised into the cloud frame, whose origin
//! is the file's first returned point rounded to whole metres (not the scanner position, which the points
//! may lie more than the frame's ±21 km reach away from). Grid cells without a return are written as
//! `0 0 0` (usually with intensity 0.5) and are dropped.

use super::ascii::{self, Column, Columns};
use crate::cloud::{Frame, PointCloud, REACH_METRES};
use crate::error::{Error, Location, Result};
use rayon::prelude::*;
use std::path::Path;

/// Lines per parallel work unit of a PTX scan.
const CHUNK: usize = 1 << 16;

/// A cursor over the lines of a text file that knows its 1-based line number.
struct Lines<'a> {
    b: &'a [u8],
    pos: usize,
    line: u64,
}

impl<'a> Lines<'a> {
    fn new(b: &'a [u8]) -> Self {
        Lines { b, pos: 0, line: 1 }
    }
    /// The current line without its end-of-line bytes and the bytes to step over it, or `None` at the end.
    fn split(&self) -> Option<(&'a [u8], usize)> {
        let rest = self.b.get(self.pos..).filter(|r| !r.is_empty())?;
        let (line, len) = match memchr::memchr(b'\n', rest) {
            Some(k) => (&rest[..k], k + 1),
            None => (rest, rest.len()),
        };
        Some((line.strip_suffix(b"\r").unwrap_or(line), len))
    }
    fn peek(&self) -> Option<&'a [u8]> {
        self.split().map(|(l, _)| l)
    }
    fn advance(&mut self) {
        if let Some((_, len)) = self.split() {
            self.pos += len;
            self.line += 1;
        }
    }
    /// Returns the current line and moves past it.
    fn next_line(&mut self) -> Option<&'a [u8]> {
        let (line, len) = self.split()?;
        self.pos += len;
        self.line += 1;
        Some(line)
    }
    /// Steps over lines until `want` of them are counted (blank lines count only if `blank_counts`),
    /// pushing the start of every [`CHUNK`]-th counted line to `starts`; returns how many were counted.
    /// One newline search per line: this walk precedes every parse, so it has to be cheap.
    fn step(&mut self, want: u64, blank_counts: bool, mut starts: Option<&mut Vec<usize>>) -> u64 {
        let mut counted = 0u64;
        while counted < want && self.pos < self.b.len() {
            let rest = &self.b[self.pos..];
            let len = memchr::memchr(b'\n', rest).map_or(rest.len(), |k| k + 1);
            // A line that starts with a digit or sign is not blank; only others need a full look.
            let blank = !matches!(rest[0], b'0'..=b'9' | b'-' | b'+' | b'.') && is_blank(&rest[..len]);
            if blank_counts || !blank {
                if let Some(s) = starts.as_deref_mut().filter(|_| counted.is_multiple_of(CHUNK as u64)) {
                    s.push(self.pos);
                }
                counted += 1;
            }
            self.pos += len;
            self.line += 1;
        }
        counted
    }
    fn skip_blank(&mut self) {
        while self.peek().is_some_and(is_blank) {
            self.advance();
        }
    }
}

fn is_blank(line: &[u8]) -> bool {
    line.iter().all(u8::is_ascii_whitespace)
}

/// The whitespace-separated fields of a line.
fn fields(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|c| c.is_ascii_whitespace()).filter(|t| !t.is_empty())
}

/// A line that is a lone non-negative integer: a point count.
fn as_count(line: &[u8]) -> Option<u64> {
    let mut f = fields(line);
    let tok = f.next()?;
    if f.next().is_some() || !tok.iter().all(u8::is_ascii_digit) {
        return None;
    }
    std::str::from_utf8(tok).ok()?.parse().ok()
}

fn shown(line: &[u8]) -> String {
    let s = String::from_utf8_lossy(line);
    let s = s.trim();
    if s.chars().count() > 60 { format!("{}…", s.chars().take(60).collect::<String>()) } else { s.to_string() }
}

/// Shifts the line number of an error from a parser that saw only part of the file.
fn shift_line(e: Error, lines_before: u64) -> Error {
    match e {
        Error::Input { path, location: Location::Line(n), reason } => {
            Error::Input { path, location: Location::Line(n + lines_before), reason }
        }
        other => other,
    }
}

/// Appends a cloud to the result so far, re-basing it into the first non-empty cloud's frame.
fn accumulate(path: &Path, acc: &mut Option<PointCloud>, next: PointCloud) -> Result<()> {
    match acc {
        Some(a) if !a.is_empty() => {
            let before = a.len();
            a.append(&next).map_err(|i| {
                Error::at_record(
                    path,
                    "point",
                    (before + i) as u64,
                    format!("lies more than {REACH_METRES:.0} m from the first point; split the file"),
                )
            })
        }
        _ => {
            *acc = Some(next);
            Ok(())
        }
    }
}

fn empty_cloud() -> PointCloud {
    PointCloud::empty(Frame::around_quanta([0; 3]))
}

// ---------------------------------------------------------------------------------------------
// PTS
// ---------------------------------------------------------------------------------------------

/// One count line and the point lines that belong to it.
#[derive(Debug, PartialEq)]
struct Block {
    /// Byte range from the count line to the end of the last point line.
    start: usize,
    end: usize,
    /// Line number of the count line.
    count_line: u64,
    /// Points claimed by the count line and points found.
    claimed: u64,
    found: u64,
}

/// Cuts a PTS file into blocks, checking every count line against the points after it.
fn pts_blocks(path: &Path, b: &[u8]) -> Result<Vec<Block>> {
    let mut lines = Lines::new(b);
    let mut blocks = Vec::new();
    loop {
        lines.skip_blank();
        let Some(first) = lines.peek() else { break };
        let Some(claimed) = as_count(first) else {
            return Err(Error::at_line(
                path,
                lines.line,
                format!("expected the point count of a PTS block, found `{}`", shown(first)),
            ));
        };
        let (start, count_line) = (lines.pos, lines.line);
        lines.advance();
        let mut found = lines.step(claimed, false, None);
        if found < claimed {
            return Err(Error::at_line(
                path,
                count_line,
                format!(
                    "the count line claims {claimed} points but only {found} follow before the end of the file: truncated"
                ),
            ));
        }
        // Points beyond the claim, up to the next count line.
        while let Some(l) = lines.peek().filter(|l| as_count(l).is_none()) {
            found += u64::from(!is_blank(l));
            lines.advance();
        }
        if found > claimed {
            eprintln!(
                "warning: {}:{count_line}: the count line claims {claimed} points but {found} follow; reading all {found}",
                path.display()
            );
        }
        blocks.push(Block { start, end: lines.pos, count_line, claimed, found });
    }
    Ok(blocks)
}

/// The column meaning of a PTS block, from the number of values on its first point line.
fn pts_columns(path: &Path, line: u64, n: usize) -> Result<Columns> {
    use Column::*;
    Ok(Columns(match n {
        3 => vec![X, Y, Z],
        4 => vec![X, Y, Z, Intensity],
        6 => vec![X, Y, Z, R, G, B],
        7 => vec![X, Y, Z, Intensity, R, G, B],
        _ => {
            return Err(Error::at_line(
                path,
                line,
                format!("a PTS point has 3, 4, 6 or 7 values (x y z [intensity] [r g b]), this line has {n}"),
            ));
        }
    }))
}

fn read_pts_block(path: &Path, b: &[u8], block: &Block) -> Result<PointCloud> {
    let bytes = &b[block.start..block.end];
    let mut lines = Lines::new(bytes);
    lines.advance();
    lines.skip_blank();
    let Some(first) = lines.peek() else { return Ok(empty_cloud()) };
    // Counted with the separators of the ASCII parser, which reads the points.
    let values = first.split(|&c| c.is_ascii_whitespace() || c == b',' || c == b';').filter(|t| !t.is_empty()).count();
    let columns = pts_columns(path, block.count_line + lines.line - 1, values)?;
    ascii::parse_bytes(path, bytes, Some(&columns)).map_err(|e| shift_line(e, block.count_line - 1))
}

/// Reads a Leica PTS file (one or more blocks).
pub fn read_pts(path: &Path) -> Result<PointCloud> {
    super::with_bytes(path, |b| parse_pts(path, b))
}

/// Parses PTS bytes (the body of [`read_pts`]).
fn parse_pts(path: &Path, b: &[u8]) -> Result<PointCloud> {
    let mut acc = None;
    for block in pts_blocks(path, b)? {
        let cloud = read_pts_block(path, b, &block)?;
        accumulate(path, &mut acc, cloud)?;
    }
    Ok(acc.unwrap_or_else(empty_cloud))
}

// ---------------------------------------------------------------------------------------------
// PTX
// ---------------------------------------------------------------------------------------------

/// The header of one PTX scan.
#[derive(Debug, Clone, PartialEq)]
struct ScanHeader {
    columns: u64,
    rows: u64,
    /// The pose, row-major as written: rotation in rows 0–2, translation in row 3.
    pose: [[f64; 4]; 4],
}

impl ScanHeader {
    /// Scanner-frame point to world coordinates: the row vector `[x y z 1]` times the matrix.
    #[inline]
    fn to_world(&self, p: [f64; 3]) -> [f64; 3] {
        let m = &self.pose;
        [0, 1, 2].map(|j| p[0] * m[0][j] + p[1] * m[1][j] + p[2] * m[2][j] + m[3][j])
    }
    fn translation(&self) -> [f64; 3] {
        [self.pose[3][0], self.pose[3][1], self.pose[3][2]]
    }
}

/// Reads one header line of exactly `N` finite numbers.
fn numbers<const N: usize>(path: &Path, lines: &mut Lines, what: &str) -> Result<[f64; N]> {
    let line = lines.line;
    let Some(text) = lines.next_line() else {
        return Err(Error::at_line(path, line, format!("the file ends where the PTX scan header expects {what}")));
    };
    let bad = || Error::at_line(path, line, format!("expected {N} numbers ({what}), found `{}`", shown(text)));
    let mut out = [0.0; N];
    let mut f = fields(text);
    for v in out.iter_mut() {
        *v = f.next().and_then(parse_f64).filter(|v| v.is_finite()).ok_or_else(bad)?;
    }
    if f.next().is_some() {
        return Err(bad());
    }
    Ok(out)
}

/// Parses a decimal number. A plain `[-+]digits[.digits]` of at most 15 digits is computed as
/// `integer / 10^decimals`: both are exact in `f64`, so the one division rounds correctly (the classic
/// fast path of float parsing) and the result equals the standard parser's. Anything else goes to it.
fn parse_f64(tok: &[u8]) -> Option<f64> {
    const POW10: [f64; 16] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15];
    let slow = || std::str::from_utf8(tok).ok()?.parse().ok();
    let (neg, body) = match tok.split_first() {
        Some((b'-', rest)) => (true, rest),
        Some((b'+', rest)) => (false, rest),
        _ => (false, tok),
    };
    let (mut mantissa, mut digits, mut decimals, mut dot) = (0u64, 0usize, 0usize, false);
    for &c in body {
        match c {
            b'0'..=b'9' if digits < 15 => {
                mantissa = mantissa * 10 + u64::from(c - b'0');
                digits += 1;
                decimals += usize::from(dot);
            }
            b'.' if !dot => dot = true,
            _ => return slow(),
        }
    }
    if digits == 0 {
        return slow();
    }
    let v = mantissa as f64 / POW10[decimals];
    Some(if neg { -v } else { v })
}

/// Reads a line holding one grid dimension.
fn dimension(path: &Path, lines: &mut Lines, what: &str) -> Result<u64> {
    let line = lines.line;
    let text = lines.next_line().unwrap_or_default();
    as_count(text).ok_or_else(|| {
        Error::at_line(
            path,
            line,
            format!("expected the {what} of a PTX scan (a whole number), found `{}`", shown(text)),
        )
    })
}

/// Reads the ten header lines of a scan.
fn scan_header(path: &Path, lines: &mut Lines) -> Result<ScanHeader> {
    let columns = dimension(path, lines, "column count")?;
    let rows = dimension(path, lines, "row count")?;
    numbers::<3>(path, lines, "scanner position")?;
    for axis in ["scanner X axis", "scanner Y axis", "scanner Z axis"] {
        numbers::<3>(path, lines, axis)?;
    }
    let matrix_line = lines.line;
    let mut pose = [[0.0; 4]; 4];
    for (r, row) in pose.iter_mut().enumerate() {
        *row = numbers::<4>(path, lines, &format!("row {} of the transformation matrix", r + 1))?;
    }
    let last_column = [pose[0][3], pose[1][3], pose[2][3], pose[3][3]];
    if last_column.iter().zip([0.0, 0.0, 0.0, 1.0]).any(|(v, want)| (v - want).abs() > 1e-9) {
        return Err(Error::at_line(
            path,
            matrix_line,
            format!(
                "the transformation matrix must have 0 0 0 1 as its last column (rotation in the first three rows, \
                 translation in the last, as Leica writes it); found {last_column:?}"
            ),
        ));
    }
    Ok(ScanHeader { columns, rows, pose })
}

/// The points of one chunk of a scan, already in the cloud frame.
#[derive(Default)]
struct Part {
    xyz: Vec<[i32; 3]>,
    intensity: Vec<f32>,
    rgb: Vec<[u16; 3]>,
}

/// Parses `count` point lines of a scan; `line0` is the line number of the first. Error: (line, reason).
fn ptx_part(
    b: &[u8],
    line0: u64,
    count: usize,
    ncols: usize,
    scan: &ScanHeader,
    frame: Frame,
) -> std::result::Result<Part, (u64, String)> {
    let mut lines = Lines { b, pos: 0, line: line0 };
    let mut part = Part::default();
    for _ in 0..count {
        let line = lines.line;
        let text = lines.next_line().unwrap_or_default();
        let mut v = [0.0f64; 7];
        let mut n = 0;
        for tok in fields(text) {
            let slot = v
                .get_mut(n)
                .filter(|_| n < ncols)
                .ok_or_else(|| (line, format!("more than the {ncols} values of the scan's first point line")))?;
            *slot = parse_f64(tok)
                .ok_or_else(|| (line, format!("malformed number `{}` in column {}", shown(tok), n + 1)))?;
            if !slot.is_finite() {
                return Err((line, format!("not a finite number `{}` in column {}", shown(tok), n + 1)));
            }
            n += 1;
        }
        if n < ncols {
            return Err((line, format!("expected {ncols} values as on the scan's first point line, found {n}")));
        }
        if v[0] == 0.0 && v[1] == 0.0 && v[2] == 0.0 {
            continue; // no return in this grid cell
        }
        let w = scan.to_world([v[0], v[1], v[2]]);
        let q = frame.local_of_world(w).ok_or_else(|| {
            (line, format!("point lies more than {REACH_METRES:.0} m from the first point of the file; split the file"))
        })?;
        part.xyz.push(q);
        if ncols >= 4 {
            part.intensity.push(v[3] as f32);
        }
        if ncols == 7 {
            part.rgb.push([v[4], v[5], v[6]].map(|c| (c.round().clamp(0.0, 255.0) as u16) * 257));
        }
    }
    Ok(part)
}

/// The first point of a scan grid that is a return (not `0 0 0`), in the scanner frame; `None` if the
/// lines hold none or cannot be read (the parse proper then reports them).
fn first_return(b: &[u8], starts: &[usize], claimed: u64) -> Option<[f64; 3]> {
    let mut lines = Lines::new(b.get(*starts.first()?..)?);
    for _ in 0..claimed {
        let mut v = fields(lines.next_line()?).map(parse_f64);
        let p = [v.next()??, v.next()??, v.next()??];
        if !p.iter().all(|c| c.is_finite()) {
            return None;
        }
        if p != [0.0; 3] {
            return Some(p);
        }
    }
    None
}

/// Reads the point grid of one scan, starting at the current line, in parallel chunks of lines.
fn scan_points(
    path: &Path,
    lines: &mut Lines,
    header_line: u64,
    scan: &ScanHeader,
    frame: Option<Frame>,
) -> Result<PointCloud> {
    let claimed = scan.columns.saturating_mul(scan.rows);
    let first_line = lines.line;
    // Find the chunk starts first: nothing is allocated in proportion to the claim, only to the lines found.
    let mut starts = Vec::new();
    let found = lines.step(claimed, true, Some(&mut starts));
    if found < claimed {
        return Err(Error::at_line(
            path,
            header_line,
            format!(
                "the scan claims {} × {} = {claimed} points but only {found} lines remain: truncated",
                scan.columns, scan.rows
            ),
        ));
    }
    // The frame of the file: given by an earlier scan, else the first returned point of this one. Not the
    // scanner position: a scan's points may lie far from it (a pose in another frame, a long-range scan)
    // while spreading over far less than the frame's reach.
    let frame = match frame {
        Some(f) => f,
        None => {
            let first = first_return(lines.b, &starts, claimed).map(|p| scan.to_world(p));
            first.and_then(Frame::around).or_else(|| Frame::around(scan.translation())).ok_or_else(|| {
                Error::at_line(path, header_line + 9, "the scan translation is not a usable coordinate")
            })?
        }
    };
    let Some(&start) = starts.first() else { return Ok(PointCloud::empty(frame)) };
    let ncols = match fields(lines.b.get(start..).and_then(|r| Lines::new(r).peek()).unwrap_or_default()).count() {
        n @ (3 | 4 | 7) => n,
        n => {
            return Err(Error::at_line(
                path,
                first_line,
                format!("a PTX point has 3, 4 or 7 values (x y z [intensity] [r g b]), this line has {n}"),
            ));
        }
    };
    let parts: Vec<std::result::Result<Part, (u64, String)>> = starts
        .par_iter()
        .enumerate()
        .map(|(c, &s)| {
            let count = (claimed - (c * CHUNK) as u64).min(CHUNK as u64) as usize;
            ptx_part(&lines.b[s..], first_line + (c * CHUNK) as u64, count, ncols, scan, frame)
        })
        .collect();
    let mut all = Part::default();
    for p in parts {
        let p = p.map_err(|(line, reason)| Error::at_line(path, line, reason))?;
        all.xyz.extend(p.xyz);
        all.intensity.extend(p.intensity);
        all.rgb.extend(p.rgb);
    }
    let mut cloud = PointCloud::new(frame, all.xyz);
    if ncols >= 4 {
        cloud.set_intensity(all.intensity);
    }
    if ncols == 7 {
        cloud.set_rgb(all.rgb);
    }
    Ok(cloud)
}

/// Reads a Leica PTX file (one or more scans), every point transformed into world coordinates.
pub fn read_ptx(path: &Path) -> Result<PointCloud> {
    super::with_bytes(path, |b| parse_ptx(path, b))
}

/// Parses PTX bytes (the body of [`read_ptx`]).
fn parse_ptx(path: &Path, b: &[u8]) -> Result<PointCloud> {
    let mut lines = Lines::new(b);
    let mut frame = None;
    let mut acc = None;
    loop {
        lines.skip_blank();
        if lines.peek().is_none() {
            break;
        }
        let header_line = lines.line;
        let scan = scan_header(path, &mut lines)?;
        let cloud = scan_points(path, &mut lines, header_line, &scan, frame)?;
        frame.get_or_insert(cloud.frame());
        accumulate(path, &mut acc, cloud)?;
    }
    Ok(acc.unwrap_or_else(empty_cloud))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(text: &str) -> Result<Vec<Block>> {
        pts_blocks(Path::new("t.pts"), text.as_bytes())
    }

    #[test]
    fn pts_blocks_are_found_and_counts_checked() {
        let b = pts("2\n1 2 3 4\n5 6 7 8\n\n1\n9 9 9 9\n").unwrap();
        assert_eq!(b.len(), 2);
        assert_eq!((b[0].count_line, b[0].claimed, b[0].found), (1, 2, 2));
        assert_eq!((b[1].count_line, b[1].claimed, b[1].found), (5, 1, 1));
        let b = pts("1\n1 2 3 4\n5 6 7 8\n").unwrap();
        assert_eq!((b[0].claimed, b[0].found), (1, 2));
        assert_eq!(
            pts("3\n1 2 3 4\n").unwrap_err().to_string(),
            "t.pts:1: the count line claims 3 points but only 1 follow before the end of the file: truncated"
        );
        assert_eq!(
            pts("1 2 3\n").unwrap_err().to_string(),
            "t.pts:1: expected the point count of a PTS block, found `1 2 3`"
        );
    }

    #[test]
    fn ptx_header_errors_name_the_line() {
        let header = "2\n1\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n";
        let e = scan_header(Path::new("t.ptx"), &mut Lines::new(format!("{header}1 2 x 1\n").as_bytes())).unwrap_err();
        assert_eq!(e.to_string(), "t.ptx:10: expected 4 numbers (row 4 of the transformation matrix), found `1 2 x 1`");
        let e = scan_header(Path::new("t.ptx"), &mut Lines::new(b"two\n")).unwrap_err();
        assert_eq!(e.to_string(), "t.ptx:1: expected the column count of a PTX scan (a whole number), found `two`");
        let e = scan_header(Path::new("t.ptx"), &mut Lines::new(format!("{header}5 5 5 0\n").as_bytes())).unwrap_err();
        assert!(
            e.to_string().starts_with("t.ptx:7: the transformation matrix must have 0 0 0 1 as its last column"),
            "{e}"
        );
    }

    #[test]
    fn fast_number_parsing_equals_the_standard_parser() {
        for t in [
            "0",
            "-0",
            "12.032272",
            "-2.613480",
            "0.500000",
            "558312.218127",
            "5240857.469093",
            "+7",
            ".5",
            "1.",
            "123456789012345",
            "1234567890123456",
            "0.000000000000001",
            "1e3",
            "-1.5E-2",
            "nan",
            "inf",
        ] {
            let want: f64 = t.parse().unwrap();
            let got = parse_f64(t.as_bytes()).unwrap();
            assert!(got == want || (got.is_nan() && want.is_nan()), "{t}: {got} vs {want}");
            assert_eq!(got.is_sign_negative(), want.is_sign_negative(), "{t}");
        }
        for t in ["", "-", ".", "1.2.3", "1,5", "x"] {
            assert_eq!(parse_f64(t.as_bytes()), None, "{t}");
        }
        // Every 6-decimal value of a range, as scanners write them.
        for i in -200_000i64..200_000 {
            let t = format!("{:.6}", i as f64 * 0.000731 + 12.5);
            assert_eq!(parse_f64(t.as_bytes()), t.parse().ok(), "{t}");
        }
    }

    /// Every prefix and many single-byte corruptions of valid files parse or fail cleanly, never panic.
    #[test]
    fn truncated_and_corrupted_files_never_panic() {
        let pts = b"2\n1.5 2.5 3.5 -12 1 2 3\n4 5 6 100 4 5 6\n1\n7 8 9 1 1 1 1\n".to_vec();
        let ptx = b"2\n2\n10 20 30\n1 0 0\n0 1 0\n0 0 1\n0.8660254 0.5 0 0\n-0.5 0.8660254 0 0\n0 0 1 0\n\
            500000 6600000 100 1\n1 2 3 0.5\n0 0 0 0.5\n-1.25 4 0.5 0.25\n3 3 3 0.75\n"
            .to_vec();
        for (bytes, parse) in [(pts, parse_pts as fn(&Path, &[u8]) -> Result<PointCloud>), (ptx, parse_ptx)] {
            let path = Path::new("t");
            assert!(parse(path, &bytes).is_ok());
            for cut in 0..bytes.len() {
                let _ = parse(path, &bytes[..cut]);
            }
            for i in 0..bytes.len() {
                for junk in [b'x', b'\n', b' ', b'9', b'-', 0xff] {
                    let mut b = bytes.clone();
                    b[i] = junk;
                    let _ = parse(path, &b);
                }
            }
        }
    }

    #[test]
    fn pose_uses_row_vectors_with_translation_in_the_last_row() {
        // Scanner X axis along world Y: the first matrix row is the image of (1, 0, 0).
        let scan = ScanHeader {
            columns: 1,
            rows: 1,
            pose: [[0.0, 1.0, 0.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [10.0, 20.0, 30.0, 1.0]],
        };
        assert_eq!(scan.to_world([1.0, 0.0, 0.0]), [10.0, 21.0, 30.0]);
        assert_eq!(scan.to_world([0.0, 2.0, 1.0]), [8.0, 20.0, 31.0]);
    }
}
