//! Stanford PLY (ASCII, binary little and big endian).
//!
//! # Reading
//! Only the `vertex` element is read. Elements before it are skipped record by record (they may hold list
//! properties), elements after it are ignored. Vertex properties of any scalar type are accepted and mapped:
//! - `x y z` (required, `float` or `double`) → coordinates, quantised into a frame around the first vertex;
//! - `intensity`, `scalar_intensity`, `reflectance` → intensity;
//! - `red green blue` (or `diffuse_red …`) of an integer type → colour: 8-bit types are scaled by 257 to
//!   16 bit as LAS stores colour, wider types are taken as 16-bit values. Floating-point colour channels have
//!   no agreed range (0–1 or 0–255), so they are kept as scalar fields under their own names instead;
//! - `label`, `class`, `classification` → label (LAS class codes, clamped to 0–255);
//! - every other scalar property (normals `nx ny nz`, `alpha`, `scalar_*` …) → a named scalar field;
//! - list properties are skipped.
//!
//! Property names are matched case-insensitively; the first property of a role wins and later duplicates
//! become scalar fields.
//!
//! Binary files are memory-mapped and decoded in parallel in chunks of `CHUNK` (65 536) vertices: chunk starts
//! are computed directly when every vertex record has the same size, or found by one sequential pass over
//! the list lengths otherwise. ASCII files are cut into chunks at line ends the same way; one record is
//! one line, as every PLY writer produces.
//!
//! # Errors
//! Every error names the file and the header line, the vertex (binary) or the line (ASCII) and the reason.
//! A vertex count the file cannot hold is refused before anything of that size is allocated:
//! - binary, fixed-size records: the exact data size is known, so a short file is reported at the vertex
//!   where the data ends, with the claimed count (a corrupt count of 10¹² is refused the same way);
//! - binary with list properties: [`check_claimed_count`] with the smallest possible record, then the
//!   sequential pass over the lists names the vertex where the data runs out;
//! - ASCII: [`check_claimed_count`] with two bytes per property, then the line where the file ends.
//!
//! # Writing
//! Binary little endian with `double x y z` world coordinates (projected coordinates need more than the 24
//! bits of a `float`), then `float intensity`, `uchar` or `ushort` colour, `uchar label` and one `float`
//! per scalar field. The header carries the tool version but no timestamp, so the same cloud always gives
//! the same bytes.

use crate::cloud::io::check_claimed_count;
use crate::cloud::{Frame, PointCloud, REACH_METRES};
use crate::error::{Error, Result};
use rayon::prelude::*;
use std::io::Write;
use std::path::Path;

/// Vertices per parallel work unit.
const CHUNK: usize = 1 << 16;

// ---------------------------------------------------------------------------------------------
// Header
// ---------------------------------------------------------------------------------------------

/// A PLY scalar type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Ty {
    fn parse(name: &str) -> Option<Ty> {
        Some(match name {
            "char" | "int8" => Ty::I8,
            "uchar" | "uint8" => Ty::U8,
            "short" | "int16" => Ty::I16,
            "ushort" | "uint16" => Ty::U16,
            "int" | "int32" => Ty::I32,
            "uint" | "uint32" => Ty::U32,
            "float" | "float32" => Ty::F32,
            "double" | "float64" => Ty::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Ty::I8 | Ty::U8 => 1,
            Ty::I16 | Ty::U16 => 2,
            Ty::I32 | Ty::U32 | Ty::F32 => 4,
            Ty::F64 => 8,
        }
    }
    /// The PLY 1.0 name of the type, for messages.
    fn name(self) -> &'static str {
        ["char", "uchar", "short", "ushort", "int", "uint", "float", "double"][self as usize]
    }
    fn is_float(self) -> bool {
        matches!(self, Ty::F32 | Ty::F64)
    }
}

/// A PLY property: one scalar, or a list with its count and item types (the header's `property list`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PropertyType {
    Scalar(Ty),
    List { count: Ty, item: Ty },
}

#[derive(Debug, Clone)]
struct Property {
    name: String,
    kind: PropertyType,
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: u64,
    props: Vec<Property>,
}

impl Element {
    /// Bytes per binary record when it has no list property.
    fn fixed_size(&self) -> Option<usize> {
        self.props.iter().map(|p| if let PropertyType::Scalar(t) = p.kind { Some(t.size()) } else { None }).sum()
    }
    /// The fewest bytes one binary record can take (lists empty).
    fn min_size(&self) -> usize {
        self.props
            .iter()
            .map(|p| match p.kind {
                PropertyType::Scalar(t) => t.size(),
                PropertyType::List { count, .. } => count.size(),
            })
            .sum()
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    BinaryLe,
    BinaryBe,
}

#[derive(Debug)]
struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Byte offset of the first data byte.
    body: usize,
    /// Number of header lines (the data starts on the next line in ASCII files).
    lines: u64,
}

/// Reads the header: `ply`, `format`, `element`/`property` lines, comments, up to `end_header`.
fn parse_header(path: &Path, b: &[u8]) -> Result<Header> {
    let mut pos = 0;
    let mut line = 0u64;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    while pos < b.len() {
        let end = memchr::memchr(b'\n', &b[pos..]).map_or(b.len(), |k| pos + k);
        let text = String::from_utf8_lossy(&b[pos..end]);
        let text = text.trim_end_matches('\r');
        line += 1;
        pos = (end + 1).min(b.len());
        if line == 1 {
            if text.trim() != "ply" {
                return Err(Error::at_line(path, 1, "not a PLY file: the first line must be `ply`"));
            }
            continue;
        }
        let words: Vec<&str> = text.split_whitespace().collect();
        let bad = |reason: String| Err(Error::at_line(path, line, reason));
        match words.as_slice() {
            [] | ["comment", ..] | ["obj_info", ..] => {}
            ["end_header"] => {
                let Some(encoding) = encoding else { return bad("`end_header` before any `format` line".into()) };
                return Ok(Header { encoding, elements, body: pos, lines: line });
            }
            ["format", enc, version] => {
                encoding = Some(match *enc {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::BinaryLe,
                    "binary_big_endian" => Encoding::BinaryBe,
                    other => {
                        return bad(format!(
                            "unknown PLY format `{other}` (expected ascii, binary_little_endian or binary_big_endian)"
                        ));
                    }
                });
                if !matches!(*version, "1.0" | "1") {
                    return bad(format!("unsupported PLY version `{version}` (only 1.0 is defined)"));
                }
            }
            ["element", name, count] => match count.parse::<u64>() {
                Ok(count) => elements.push(Element { name: name.to_string(), count, props: Vec::new() }),
                Err(_) => return bad(format!("element `{name}` has a malformed count `{count}`")),
            },
            ["property", rest @ ..] => {
                let prop = parse_property(rest).map_err(|reason| Error::at_line(path, line, reason))?;
                match elements.last_mut() {
                    Some(e) => e.props.push(prop),
                    None => return bad(format!("property `{}` before any `element` line", prop.name)),
                }
            }
            _ => return bad(format!("unrecognised header line `{text}`")),
        }
    }
    if line == 0 {
        return Err(Error::at_line(path, 1, "not a PLY file: the first line must be `ply`"));
    }
    Err(Error::in_header(path, "no `end_header` line: the header is incomplete"))
}

/// Parses the words after `property`: `TYPE NAME` or `list COUNT_TYPE ITEM_TYPE NAME`.
fn parse_property(words: &[&str]) -> std::result::Result<Property, String> {
    let ty = |t: &str| Ty::parse(t).ok_or_else(|| format!("unknown property type `{t}`"));
    match words {
        ["list", count, item, name] => {
            let count = ty(count)?;
            if count.is_float() {
                return Err(format!("list property `{name}` has a floating-point count type"));
            }
            Ok(Property { name: name.to_string(), kind: PropertyType::List { count, item: ty(item)? } })
        }
        [t, name] => Ok(Property { name: name.to_string(), kind: PropertyType::Scalar(ty(t)?) }),
        _ => Err(format!("malformed property line `property {}`", words.join(" "))),
    }
}

// ---------------------------------------------------------------------------------------------
// Mapping vertex properties to cloud attributes
// ---------------------------------------------------------------------------------------------

/// Where one vertex property goes.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Dest {
    Coord(usize),
    Intensity,
    /// Colour channel, and whether the type is 8 bit (scaled by 257).
    Rgb(usize, bool),
    Label,
    Scalar(usize),
    Skip,
}

/// The role a property name asks for, before types and duplicates are considered.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Role {
    Coord(usize),
    Intensity,
    Rgb(usize),
    Label,
    Other,
}

fn role_of(name: &str) -> Role {
    match name.to_ascii_lowercase().as_str() {
        "x" => Role::Coord(0),
        "y" => Role::Coord(1),
        "z" => Role::Coord(2),
        "intensity" | "scalar_intensity" | "reflectance" => Role::Intensity,
        "red" | "diffuse_red" => Role::Rgb(0),
        "green" | "diffuse_green" => Role::Rgb(1),
        "blue" | "diffuse_blue" => Role::Rgb(2),
        "label" | "class" | "classification" => Role::Label,
        _ => Role::Other,
    }
}

/// How each vertex property is decoded and which attributes the cloud gets.
#[derive(Debug)]
struct Plan {
    fields: Vec<(PropertyType, Dest)>,
    names: Vec<String>,
    intensity: bool,
    rgb: bool,
    label: bool,
    scalars: Vec<String>,
}

impl Plan {
    fn of(path: &Path, vertex: &Element) -> Result<Plan> {
        let scalar_ty = |p: &Property| if let PropertyType::Scalar(t) = p.kind { Some(t) } else { None };
        let mut coords = [None; 3];
        let mut rgb = [None; 3];
        let (mut intensity, mut label) = (None, None);
        for (i, p) in vertex.props.iter().enumerate() {
            let Some(t) = scalar_ty(p) else { continue };
            let first = |slot: &mut Option<usize>| {
                if slot.is_none() {
                    *slot = Some(i);
                }
            };
            match role_of(&p.name) {
                Role::Coord(k) => first(&mut coords[k]),
                Role::Rgb(k) if !t.is_float() => first(&mut rgb[k]),
                Role::Intensity => first(&mut intensity),
                Role::Label => first(&mut label),
                Role::Rgb(_) | Role::Other => {}
            }
        }
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            let Some(i) = coords[k] else {
                return Err(Error::in_header(
                    path,
                    format!("element vertex has no property `{axis}` (x, y and z are required)"),
                ));
            };
            if let Some(t) = scalar_ty(&vertex.props[i]).filter(|t| !t.is_float()) {
                return Err(Error::in_header(
                    path,
                    format!("property `{axis}` has type {}; coordinates must be float or double", t.name()),
                ));
            }
        }
        let has_rgb = rgb.iter().all(Option::is_some);
        let mut scalars = Vec::new();
        let fields = vertex
            .props
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let dest = match p.kind {
                    PropertyType::List { .. } => Dest::Skip,
                    PropertyType::Scalar(t) => {
                        if let Some(k) = coords.iter().position(|&c| c == Some(i)) {
                            Dest::Coord(k)
                        } else if let Some(k) = rgb.iter().position(|&c| c == Some(i)).filter(|_| has_rgb) {
                            Dest::Rgb(k, t.size() == 1)
                        } else if intensity == Some(i) {
                            Dest::Intensity
                        } else if label == Some(i) {
                            Dest::Label
                        } else {
                            scalars.push(p.name.clone());
                            Dest::Scalar(scalars.len() - 1)
                        }
                    }
                };
                (p.kind, dest)
            })
            .collect();
        Ok(Plan {
            fields,
            names: vertex.props.iter().map(|p| p.name.clone()).collect(),
            intensity: intensity.is_some(),
            rgb: has_rgb,
            label: label.is_some(),
            scalars,
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Field cursors: one trait over binary bytes and ASCII text
// ---------------------------------------------------------------------------------------------

/// Why a record could not be decoded.
#[derive(Debug, Clone, PartialEq)]
enum Bad {
    /// The data ends inside the record.
    Truncated,
    /// An ASCII line ends before this property.
    Missing,
    /// An ASCII line has values after the last property.
    TooMany,
    Malformed(String),
    ListLength(f64),
    NonFinite(usize, f64),
    OutOfReach,
}

/// A reader of consecutive property values.
trait Fields {
    fn value(&mut self, ty: Ty) -> std::result::Result<f64, Bad>;
    /// Skips `n` values of type `ty`.
    fn skip(&mut self, n: u64, ty: Ty) -> std::result::Result<(), Bad>;
    /// Called after the last property of a record.
    fn end_record(&mut self) -> std::result::Result<(), Bad>;
}

/// Binary values; `BIG` selects big-endian.
struct BinFields<'a, const BIG: bool> {
    b: &'a [u8],
    pos: usize,
}

impl<const BIG: bool> BinFields<'_, BIG> {
    #[inline]
    fn take<const N: usize>(&mut self) -> std::result::Result<[u8; N], Bad> {
        let bytes: [u8; N] =
            self.b.get(self.pos..self.pos + N).and_then(|s| s.try_into().ok()).ok_or(Bad::Truncated)?;
        self.pos += N;
        Ok(bytes)
    }
}

macro_rules! decode {
    ($self:ident, $t:ty) => {{
        let a = $self.take::<{ std::mem::size_of::<$t>() }>()?;
        (if BIG { <$t>::from_be_bytes(a) } else { <$t>::from_le_bytes(a) }) as f64
    }};
}

impl<const BIG: bool> Fields for BinFields<'_, BIG> {
    #[inline]
    fn value(&mut self, ty: Ty) -> std::result::Result<f64, Bad> {
        Ok(match ty {
            Ty::I8 => decode!(self, i8),
            Ty::U8 => decode!(self, u8),
            Ty::I16 => decode!(self, i16),
            Ty::U16 => decode!(self, u16),
            Ty::I32 => decode!(self, i32),
            Ty::U32 => decode!(self, u32),
            Ty::F32 => decode!(self, f32),
            Ty::F64 => decode!(self, f64),
        })
    }
    #[inline]
    fn skip(&mut self, n: u64, ty: Ty) -> std::result::Result<(), Bad> {
        let bytes = n.checked_mul(ty.size() as u64).ok_or(Bad::Truncated)?;
        let end = (self.pos as u64).checked_add(bytes).filter(|&e| e <= self.b.len() as u64).ok_or(Bad::Truncated)?;
        self.pos = end as usize;
        Ok(())
    }
    #[inline]
    fn end_record(&mut self) -> std::result::Result<(), Bad> {
        Ok(())
    }
}

/// ASCII values: whitespace-separated tokens, one record per line.
struct TextFields<'a> {
    b: &'a [u8],
    pos: usize,
}

impl TextFields<'_> {
    fn skip_blanks(&mut self) {
        while self.pos < self.b.len() && matches!(self.b[self.pos], b' ' | b'\t' | b'\r') {
            self.pos += 1;
        }
    }
    fn token(&mut self) -> std::result::Result<&[u8], Bad> {
        self.skip_blanks();
        let start = self.pos;
        while self.pos < self.b.len() && !matches!(self.b[self.pos], b' ' | b'\t' | b'\r' | b'\n') {
            self.pos += 1;
        }
        if start == self.pos { Err(Bad::Missing) } else { Ok(&self.b[start..self.pos]) }
    }
}

impl Fields for TextFields<'_> {
    fn value(&mut self, _ty: Ty) -> std::result::Result<f64, Bad> {
        let tok = self.token()?;
        std::str::from_utf8(tok)
            .ok()
            .and_then(|s| s.parse::<f64>().ok())
            .ok_or_else(|| Bad::Malformed(String::from_utf8_lossy(tok).into_owned()))
    }
    fn skip(&mut self, n: u64, ty: Ty) -> std::result::Result<(), Bad> {
        for _ in 0..n {
            self.value(ty)?;
        }
        Ok(())
    }
    fn end_record(&mut self) -> std::result::Result<(), Bad> {
        self.skip_blanks();
        match self.b.get(self.pos) {
            None => Ok(()),
            Some(b'\n') => {
                self.pos += 1;
                Ok(())
            }
            Some(_) => Err(Bad::TooMany),
        }
    }
}

/// Reads a list length: a non-negative integer.
#[inline]
fn list_len<F: Fields>(f: &mut F, count: Ty) -> std::result::Result<u64, Bad> {
    let n = f.value(count)?;
    if n >= 0.0 && n.fract() == 0.0 && n < u64::MAX as f64 { Ok(n as u64) } else { Err(Bad::ListLength(n)) }
}

/// Skips one record of any element. The error carries the index of the property where it happened.
fn skip_record<F: Fields>(f: &mut F, props: &[PropertyType]) -> std::result::Result<(), (usize, Bad)> {
    for (i, kind) in props.iter().enumerate() {
        let r = match *kind {
            PropertyType::Scalar(t) => f.skip(1, t),
            PropertyType::List { count, item } => list_len(f, count).and_then(|n| f.skip(n, item)),
        };
        r.map_err(|e| (i, e))?;
    }
    f.end_record().map_err(|e| (props.len(), e))
}

/// Decodes one vertex: returns its coordinates and hands every attribute value to `put`.
#[inline]
fn decode_vertex<F: Fields>(
    f: &mut F,
    fields: &[(PropertyType, Dest)],
    mut put: impl FnMut(Dest, f64),
) -> std::result::Result<[f64; 3], (usize, Bad)> {
    let mut xyz = [0.0; 3];
    for (i, &(kind, dest)) in fields.iter().enumerate() {
        let r = match kind {
            PropertyType::Scalar(t) => f.value(t).map(|v| match dest {
                Dest::Coord(k) => xyz[k] = v,
                Dest::Skip => {}
                other => put(other, v),
            }),
            PropertyType::List { count, item } => list_len(f, count).and_then(|n| f.skip(n, item)),
        };
        r.map_err(|e| (i, e))?;
    }
    f.end_record().map_err(|e| (fields.len(), e))?;
    if let Some(k) = (0..3).find(|&k| !xyz[k].is_finite()) {
        return Err((fields.len(), Bad::NonFinite(k, xyz[k])));
    }
    Ok(xyz)
}

// ---------------------------------------------------------------------------------------------
// Decoding in parallel
// ---------------------------------------------------------------------------------------------

/// One chunk's slices of the output arrays (attribute slices are empty when the attribute is absent).
struct Out<'a> {
    xyz: &'a mut [[i32; 3]],
    intensity: &'a mut [f32],
    rgb: &'a mut [[u16; 3]],
    label: &'a mut [u8],
    scalars: Vec<&'a mut [f32]>,
}

/// The output arrays of the vertex element.
struct Arrays {
    xyz: Vec<[i32; 3]>,
    intensity: Vec<f32>,
    rgb: Vec<[u16; 3]>,
    label: Vec<u8>,
    scalars: Vec<Vec<f32>>,
}

impl Arrays {
    fn new(plan: &Plan, n: usize) -> Arrays {
        let sized = |on: bool| if on { n } else { 0 };
        Arrays {
            xyz: crate::cloud::zeroed(n),
            intensity: vec![0.0; sized(plan.intensity)],
            rgb: vec![[0; 3]; sized(plan.rgb)],
            label: vec![0; sized(plan.label)],
            scalars: plan.scalars.iter().map(|_| vec![0.0; n]).collect(),
        }
    }

    /// Cuts every array into `chunks` pieces of [`CHUNK`] entries (absent attributes give empty pieces).
    fn parts(&mut self, chunks: usize) -> Vec<Out<'_>> {
        fn cut<T>(v: &mut [T], chunks: usize) -> Vec<&mut [T]> {
            let mut parts: Vec<&mut [T]> = v.chunks_mut(CHUNK).collect();
            parts.resize_with(chunks, || &mut []);
            parts
        }
        let mut scalars: Vec<Vec<&mut [f32]>> = (0..chunks).map(|_| Vec::new()).collect();
        for s in self.scalars.iter_mut() {
            for (k, part) in cut(s, chunks).into_iter().enumerate() {
                scalars[k].push(part);
            }
        }
        cut(&mut self.xyz, chunks)
            .into_iter()
            .zip(cut(&mut self.intensity, chunks))
            .zip(cut(&mut self.rgb, chunks))
            .zip(cut(&mut self.label, chunks))
            .zip(scalars)
            .map(|((((xyz, intensity), rgb), label), scalars)| Out { xyz, intensity, rgb, label, scalars })
            .collect()
    }

    fn into_cloud(self, frame: Frame, plan: &Plan) -> PointCloud {
        let mut cloud = PointCloud::new(frame, self.xyz);
        if plan.intensity {
            cloud.set_intensity(self.intensity);
        }
        if plan.rgb {
            cloud.set_rgb(self.rgb);
        }
        if plan.label {
            cloud.set_label(self.label);
        }
        for (name, values) in plan.scalars.iter().zip(self.scalars) {
            cloud.set_scalar(name.clone(), values);
        }
        cloud
    }
}

/// Stores one attribute value of vertex `j` of a chunk.
#[inline]
fn store(out: &mut Out, j: usize, dest: Dest, v: f64) {
    match dest {
        Dest::Intensity => out.intensity[j] = v as f32,
        Dest::Rgb(k, eight_bit) => {
            out.rgb[j][k] = if eight_bit { (v.clamp(0.0, 255.0) as u16) * 257 } else { v.clamp(0.0, 65535.0) as u16 }
        }
        Dest::Label => out.label[j] = v.round().clamp(0.0, 255.0) as u8,
        Dest::Scalar(s) => out.scalars[s][j] = v as f32,
        Dest::Coord(_) | Dest::Skip => {}
    }
}

/// Decodes the vertices of one chunk, starting with a cursor at its first record.
fn decode_chunk<F: Fields>(
    f: &mut F,
    fields: &[(PropertyType, Dest)],
    frame: Frame,
    out: &mut Out,
) -> std::result::Result<(), (usize, usize, Bad)> {
    let origin = frame.origin_quanta();
    for j in 0..out.xyz.len() {
        let xyz = decode_vertex(f, fields, |dest, v| store(out, j, dest, v)).map_err(|(p, e)| (j, p, e))?;
        out.xyz[j] = quantise(origin, xyz).ok_or((j, fields.len(), Bad::OutOfReach))?;
    }
    Ok(())
}

/// World metres to local quanta around `origin`, as [`Frame::local_of_world`] does, but rounding half away
/// from zero by an integer conversion: `f64::round` is a library call on baseline x86-64 and took a quarter
/// of the time of a binary read. (The two differ only within 10⁻²² m of a rounding tie.)
#[inline]
fn quantise(origin: [i64; 3], w: [f64; 3]) -> Option<[i32; 3]> {
    let q = |k: usize| {
        let s = w[k] * crate::cloud::QUANTA_PER_METRE as f64;
        // Bounded like `metres_to_quanta`: far inside i64, and NaN fails the comparison.
        if s.is_nan() || s.abs() >= 9.0e13 {
            return None;
        }
        i32::try_from((s + 0.5f64.copysign(s)) as i64 - origin[k]).ok()
    };
    Some([q(0)?, q(1)?, q(2)?])
}

/// The vertex element's place in the file and how to decode it.
struct VertexData {
    /// Byte offset of the first record of every chunk.
    starts: Vec<usize>,
    count: usize,
    plan: Plan,
}

/// Decodes all vertices in parallel; `cursor` makes a field reader positioned at a byte offset, `locate`
/// turns (vertex index, reason) into an error.
fn decode_all<F: Fields>(
    path: &Path,
    v: &VertexData,
    cursor: impl Fn(usize) -> F + Sync,
    locate: impl Fn(u64, String) -> Error,
) -> Result<PointCloud> {
    let fields = &v.plan.fields;
    let Some(&first_start) = v.starts.first() else {
        return Ok(Arrays::new(&v.plan, 0).into_cloud(Frame::around_quanta([0; 3]), &v.plan));
    };
    let describe = |(j, p, e): (usize, usize, Bad)| locate(j as u64, reason(&v.plan, p, e));
    let first = decode_vertex(&mut cursor(first_start), fields, |_, _| {}).map_err(|(p, e)| describe((0, p, e)))?;
    let frame = Frame::around(first).ok_or_else(|| describe((0, fields.len(), Bad::OutOfReach)))?;
    let progress = crate::progress::bar(v.count as u64, format!("reading {}", super::file_label(path)), false);
    let mut arrays = Arrays::new(&v.plan, v.count);
    let results: Vec<std::result::Result<(), (usize, usize, Bad)>> = arrays
        .parts(v.starts.len())
        .into_par_iter()
        .zip(v.starts.par_iter())
        .enumerate()
        .map(|(c, (mut out, &start))| {
            let r =
                decode_chunk(&mut cursor(start), fields, frame, &mut out).map_err(|(j, p, e)| (c * CHUNK + j, p, e));
            progress.inc(out.xyz.len() as u64);
            r
        })
        .collect();
    progress.finish_and_clear();
    if let Some(e) = results.into_iter().find_map(|r| r.err()) {
        return Err(describe(e));
    }
    Ok(arrays.into_cloud(frame, &v.plan))
}

/// The reason text of a decoding failure at property `p` (== number of properties: after the last one).
fn reason(plan: &Plan, p: usize, e: Bad) -> String {
    let prop = plan.names.get(p).map_or_else(|| "end of record".to_string(), |n| format!("property `{n}`"));
    match e {
        Bad::Truncated => format!("the file ends inside this vertex ({prop}): truncated"),
        Bad::Missing => format!("the line ends before {prop}"),
        Bad::TooMany => format!("more values than the {} vertex properties of the header", plan.names.len()),
        Bad::Malformed(t) => format!("malformed number `{t}` for {prop}"),
        Bad::ListLength(n) => format!("invalid list length {n} for {prop}"),
        Bad::NonFinite(k, v) => format!("coordinate {} is not finite ({v})", ["x", "y", "z"][k]),
        Bad::OutOfReach => format!("vertex lies more than {REACH_METRES:.0} m from the first vertex; split the file"),
    }
}

// ---------------------------------------------------------------------------------------------
// Locating the vertex data
// ---------------------------------------------------------------------------------------------

/// Binary layout: skips the elements before `vertex` and finds the chunk starts of the vertex records.
fn locate_binary<F: Fields>(
    path: &Path,
    header: &Header,
    body: &[u8],
    cursor: impl Fn(usize) -> F,
    pos_of: impl Fn(&F) -> usize,
) -> Result<VertexData> {
    let mut pos = 0usize;
    for e in &header.elements {
        let kinds: Vec<PropertyType> = e.props.iter().map(|p| p.kind).collect();
        let left = (body.len() - pos) as u64;
        if e.name == "vertex" {
            let plan = Plan::of(path, e)?;
            let (count, starts) = match e.fixed_size() {
                Some(size) => fixed_starts(path, e.count, size, left, pos)?,
                None => {
                    check_claimed_count(path, "vertices", e.count, left, e.min_size() as u64)?;
                    let (_, starts) = walk_records(e.count, &kinds, cursor(pos), &pos_of)
                        .map_err(|fail| walk_error(path, e, "vertex", fail))?;
                    (e.count as usize, starts)
                }
            };
            return Ok(VertexData { starts, count, plan });
        }
        pos = match e.fixed_size() {
            Some(size) => {
                let bytes = e.count as u128 * size as u128;
                if bytes > left as u128 {
                    return Err(walk_error(path, e, "record", (left / size.max(1) as u64, 0, Bad::Truncated)));
                }
                pos + bytes as usize
            }
            None => {
                walk_records(e.count, &kinds, cursor(pos), &pos_of)
                    .map_err(|fail| walk_error(path, e, "record", fail))?
                    .0
            }
        };
    }
    Err(Error::in_header(path, "no `element vertex`: the file holds no points"))
}

/// Chunk starts of fixed-size vertex records, after checking that the file holds them all.
fn fixed_starts(path: &Path, count: u64, size: usize, left: u64, pos: usize) -> Result<(usize, Vec<usize>)> {
    let whole = left / size.max(1) as u64;
    if count > whole {
        // Checked before anything is allocated: a corrupt count of 10^12 ends here too.
        return Err(Error::at_record(
            path,
            "vertex",
            whole,
            format!(
                "the file ends inside this vertex: the header claims {count} vertices of {size} bytes but only {left} \
                 bytes of data follow (truncated file or corrupt header)"
            ),
        ));
    }
    let count = count as usize;
    Ok((count, (0..count.div_ceil(CHUNK)).map(|c| pos + c * CHUNK * size).collect()))
}

/// A record that could not be stepped over: its index, the property index and why.
type WalkFailure = (u64, usize, Bad);

/// Walks `count` variable-size records sequentially; returns the end offset and every chunk's start.
fn walk_records<F: Fields>(
    count: u64,
    kinds: &[PropertyType],
    mut f: F,
    pos_of: impl Fn(&F) -> usize,
) -> std::result::Result<(usize, Vec<usize>), WalkFailure> {
    let mut starts = Vec::new();
    for k in 0..count {
        if k.is_multiple_of(CHUNK as u64) {
            starts.push(pos_of(&f));
        }
        skip_record(&mut f, kinds).map_err(|(p, e)| (k, p, e))?;
    }
    Ok((pos_of(&f), starts))
}

/// The error for a record of element `e` that could not be stepped over (`kind` names the record).
fn walk_error(path: &Path, e: &Element, kind: &'static str, (k, p, bad): WalkFailure) -> Error {
    let prop = e.props.get(p).map_or("", |p| p.name.as_str());
    let reason = match bad {
        Bad::Truncated => format!("the file ends inside this {kind} (the header claims {}): truncated", e.count),
        Bad::ListLength(n) => format!("invalid list length {n} for property `{prop}`"),
        other => format!("unreadable property `{prop}`: {other:?}"),
    };
    let reason = if e.name == "vertex" { reason } else { format!("element `{}`: {reason}", e.name) };
    Error::at_record(path, kind, k, reason)
}

/// ASCII layout: skips the lines of elements before `vertex`; returns the vertex data and its first line.
fn locate_ascii(path: &Path, header: &Header, body: &[u8]) -> Result<(VertexData, u64)> {
    let mut pos = 0usize;
    let mut line = header.lines + 1;
    for e in &header.elements {
        let (end, starts, found) = walk_lines(body, pos, e.count);
        if e.name == "vertex" {
            let plan = Plan::of(path, e)?;
            let scalars = e.props.len().max(1) as u64;
            // An ASCII vertex needs at least one digit and one separator per property.
            check_claimed_count(path, "vertices", e.count, (body.len() - pos) as u64, 2 * scalars)?;
            if found < e.count {
                return Err(ended_early(path, line + found, found, e));
            }
            return Ok((VertexData { starts, count: e.count as usize, plan }, line));
        }
        if found < e.count {
            return Err(ended_early(path, line + found, found, e));
        }
        pos = end;
        line += e.count;
    }
    Err(Error::in_header(path, "no `element vertex`: the file holds no points"))
}

fn ended_early(path: &Path, line: u64, found: u64, e: &Element) -> Error {
    Error::at_line(
        path,
        line,
        format!("the file ends after {found} of the {} `{}` records the header claims: truncated", e.count, e.name),
    )
}

/// Steps over up to `count` lines from `pos`; returns the end offset, the start of every chunk of lines
/// and how many lines were found.
fn walk_lines(b: &[u8], mut pos: usize, count: u64) -> (usize, Vec<usize>, u64) {
    let mut starts = Vec::new();
    let mut k = 0u64;
    while k < count && pos < b.len() {
        if k.is_multiple_of(CHUNK as u64) {
            starts.push(pos);
        }
        pos = memchr::memchr(b'\n', &b[pos..]).map_or(b.len(), |e| pos + e + 1);
        k += 1;
    }
    (pos, starts, k)
}

// ---------------------------------------------------------------------------------------------
// Reading
// ---------------------------------------------------------------------------------------------

/// Reads the vertices of a PLY file.
pub fn read(path: &Path) -> Result<PointCloud> {
    super::with_bytes(path, |map| {
        if map.is_empty() {
            return Err(Error::at_line(path, 1, "not a PLY file: the file is empty"));
        }
        parse_bytes(path, map)
    })
}

/// Parses PLY bytes (the body of [`read`]).
fn parse_bytes(path: &Path, b: &[u8]) -> Result<PointCloud> {
    let header = parse_header(path, b)?;
    let body = &b[header.body..];
    match header.encoding {
        Encoding::BinaryLe => read_binary::<false>(path, &header, body),
        Encoding::BinaryBe => read_binary::<true>(path, &header, body),
        Encoding::Ascii => {
            let (v, first_line) = locate_ascii(path, &header, body)?;
            decode_all(
                path,
                &v,
                |pos| TextFields { b: body, pos },
                |j, r| Error::at_line(path, first_line + j, format!("vertex {j}: {r}")),
            )
        }
    }
}

fn read_binary<const BIG: bool>(path: &Path, header: &Header, body: &[u8]) -> Result<PointCloud> {
    let cursor = |pos| BinFields::<BIG> { b: body, pos };
    let v = locate_binary(path, header, body, cursor, |f| f.pos)?;
    decode_all(path, &v, cursor, |j, r| Error::at_record(path, "vertex", j, r))
}

// ---------------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------------

/// The attribute layout of written records.
struct Layout {
    rgb8: bool,
    /// Property names of the scalar fields, made unique and unambiguous for readers.
    scalar_names: Vec<String>,
    record: usize,
}

impl Layout {
    fn of(cloud: &PointCloud) -> Layout {
        let rgb8 = cloud.rgb().is_some_and(|c| c.iter().all(|p| p.iter().all(|v| v % 257 == 0)));
        let mut used: Vec<String> =
            ["x", "y", "z", "intensity", "red", "green", "blue", "label"].map(String::from).into();
        let scalar_names = cloud.scalars().iter().map(|s| unique_name(&s.name, &mut used)).collect();
        let record = 24
            + 4 * usize::from(cloud.intensity().is_some())
            + cloud.rgb().map_or(0, |_| if rgb8 { 3 } else { 6 })
            + usize::from(cloud.label().is_some())
            + 4 * cloud.scalars().len();
        Layout { rgb8, scalar_names, record }
    }
}

/// A property name for a scalar field that no PLY reader will take for a coordinate, colour, intensity
/// or label, and that no other property has (whitespace would break the header line).
fn unique_name(name: &str, used: &mut Vec<String>) -> String {
    let mut n: String = name.chars().map(|c| if c.is_whitespace() { '_' } else { c }).collect();
    if n.is_empty() {
        n.push_str("scalar");
    }
    while role_of(&n) != Role::Other || used.iter().any(|u| u.eq_ignore_ascii_case(&n)) {
        n.push('_');
    }
    used.push(n.clone());
    n
}

fn header_text(cloud: &PointCloud, layout: &Layout) -> String {
    let mut h = format!(
        "ply\nformat binary_little_endian 1.0\ncomment asbuilt {}\nelement vertex {}\n\
         property double x\nproperty double y\nproperty double z\n",
        crate::VERSION,
        cloud.len()
    );
    if cloud.intensity().is_some() {
        h.push_str("property float intensity\n");
    }
    if cloud.rgb().is_some() {
        let t = if layout.rgb8 { "uchar" } else { "ushort" };
        for c in ["red", "green", "blue"] {
            h.push_str(&format!("property {t} {c}\n"));
        }
    }
    if cloud.label().is_some() {
        h.push_str("property uchar label\n");
    }
    for n in &layout.scalar_names {
        h.push_str(&format!("property float {n}\n"));
    }
    h.push_str("end_header\n");
    h
}

/// Appends the binary records of points `range`.
fn encode(cloud: &PointCloud, layout: &Layout, range: std::ops::Range<usize>, out: &mut Vec<u8>) {
    for i in range {
        for v in cloud.world(i) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        if let Some(it) = cloud.intensity() {
            out.extend_from_slice(&it[i].to_le_bytes());
        }
        if let Some(c) = cloud.rgb() {
            for v in c[i] {
                if layout.rgb8 {
                    out.push((v / 257) as u8);
                } else {
                    out.extend_from_slice(&v.to_le_bytes());
                }
            }
        }
        if let Some(l) = cloud.label() {
            out.push(l[i]);
        }
        for s in cloud.scalars() {
            out.extend_from_slice(&s.values[i].to_le_bytes());
        }
    }
}

/// Writes the cloud as binary little-endian PLY; records are encoded in parallel, a bounded number of
/// blocks at a time, and written in order.
pub fn write<W: Write>(w: &mut W, cloud: &PointCloud) -> std::io::Result<()> {
    let layout = Layout::of(cloud);
    w.write_all(header_text(cloud, &layout).as_bytes())?;
    super::write_blocks(w, cloud.len(), layout.record, |range, out| encode(cloud, &layout, range, out))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(b: &[u8]) -> Result<PointCloud> {
        parse_bytes(Path::new("t.ply"), b)
    }
    fn err(b: &[u8]) -> String {
        parse(b).unwrap_err().to_string()
    }

    #[test]
    fn header_errors_name_the_line() {
        assert_eq!(err(b"plx\n"), "t.ply:1: not a PLY file: the first line must be `ply`");
        assert_eq!(
            err(b"ply\nformat binary_middle_endian 1.0\nend_header\n"),
            "t.ply:2: unknown PLY format `binary_middle_endian` (expected ascii, binary_little_endian or binary_big_endian)"
        );
        assert_eq!(err(b"ply\nformat ascii 2.0\n"), "t.ply:2: unsupported PLY version `2.0` (only 1.0 is defined)");
        assert_eq!(
            err(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n"),
            "t.ply:4: unknown property type `float128`"
        );
        assert_eq!(
            err(b"ply\nformat ascii 1.0\nelement vertex 1\n"),
            "t.ply: header: no `end_header` line: the header is incomplete"
        );
        assert_eq!(
            err(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty int x\nproperty int y\nproperty int z\nend_header\n1 2 3\n"),
            "t.ply: header: property `x` has type int; coordinates must be float or double"
        );
    }

    #[test]
    fn ascii_with_lists_preceding_elements_and_roles() {
        let text = b"ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nobj_info none\r\n\
            element material 2\r\nproperty list uchar int ids\r\n\
            element vertex 2\r\nproperty float x\r\nproperty float y\r\nproperty double z\r\n\
            property list uchar float tex\r\nproperty uchar diffuse_red\r\nproperty uchar diffuse_green\r\n\
            property uchar diffuse_blue\r\nproperty float scalar_intensity\r\nproperty float nx\r\nproperty int class\r\n\
            element face 1\r\nproperty list uchar int vertex_indices\r\nend_header\r\n\
            3 1 2 3\r\n0\r\n\
            1.5 2.5 3.25 2 0.1 0.2 255 0 7 0.5 -1 6\r\n\
            4 5 6 0 1 2 3 0.25 1 2\r\n3 0 1 1\r\n";
        let c = parse(text).unwrap();
        assert_eq!(c.len(), 2);
        assert_eq!(c.world(0), [1.5, 2.5, 3.25]);
        assert_eq!(c.world(1), [4.0, 5.0, 6.0]);
        assert_eq!(c.rgb().unwrap(), &[[65535, 0, 7 * 257], [257, 2 * 257, 3 * 257]]);
        assert_eq!(c.intensity().unwrap(), &[0.5, 0.25]);
        assert_eq!(c.scalar("nx").unwrap(), &[-1.0, 1.0]);
        assert_eq!(c.label().unwrap(), &[6, 2]);
    }

    #[test]
    fn float_colours_stay_scalars() {
        let text = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n\
            property float red\nproperty float green\nproperty float blue\nend_header\n1 2 3 0.5 0.25 1\n";
        let c = parse(text).unwrap();
        assert!(c.rgb().is_none());
        assert_eq!(c.scalar("green").unwrap(), &[0.25]);
    }

    #[test]
    fn binary_list_truncation_names_the_vertex() {
        let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\n\
            property float z\nproperty list uchar int ids\nend_header\n"
            .to_vec();
        for v in [1f32, 2.0, 3.0] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.push(0);
        for v in [4f32, 5.0, 6.0] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.push(200); // claims 200 ints that are not there
        assert_eq!(err(&b), "t.ply: vertex 1: the file ends inside this vertex (the header claims 2): truncated");
        b.pop();
        b.push(0);
        let c = parse(&b).unwrap();
        assert_eq!(c.world(1), [4.0, 5.0, 6.0]);
        // A negative length of a signed count type.
        let at = b.windows(14).position(|w| w == b"list uchar int").unwrap();
        b[at..at + 14].copy_from_slice(b"list char  int");
        b.pop();
        b.push(0xff);
        assert_eq!(err(&b), "t.ply: vertex 1: invalid list length -1 for property `ids`");
    }

    /// Every prefix and many single-byte corruptions of valid files parse or fail cleanly, never panic.
    #[test]
    fn truncated_and_corrupted_files_never_panic() {
        let mut files = Vec::new();
        for format in ["binary_little_endian", "binary_big_endian"] {
            let mut b = format!(
                "ply\nformat {format} 1.0\nelement pre 1\nproperty list uchar short p\nelement vertex 2\n\
                 property double x\nproperty double y\nproperty float z\nproperty list uchar int ids\n\
                 property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n"
            )
            .into_bytes();
            let big = format.ends_with("big_endian");
            let f64b = |v: f64| if big { v.to_be_bytes() } else { v.to_le_bytes() };
            let f32b = |v: f32| if big { v.to_be_bytes() } else { v.to_le_bytes() };
            b.extend_from_slice(&[1, 0, 7]);
            for (x, n) in [(500000.25, 1u8), (500001.5, 0)] {
                b.extend_from_slice(&f64b(x));
                b.extend_from_slice(&f64b(6600000.0));
                b.extend_from_slice(&f32b(12.5));
                b.push(n);
                b.extend(std::iter::repeat_n(0u8, 4 * n as usize));
                b.extend_from_slice(&[1, 2, 3]);
            }
            files.push(b);
        }
        files.push(
            b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n\
              property list uchar int ids\nproperty uchar label\nend_header\n1 2 3 2 4 5 6\n7 8 9 0 1\n"
                .to_vec(),
        );
        for bytes in files {
            assert!(parse(&bytes).is_ok(), "{:?}", parse(&bytes));
            // (An ASCII file is complete without its final newline.)
            let complete = usize::from(bytes.starts_with(b"ply\nformat ascii"));
            for cut in 0..bytes.len() - complete {
                assert!(parse(&bytes[..cut]).is_err(), "prefix of {cut} bytes accepted");
            }
            for i in 0..bytes.len() {
                for junk in [0u8, 0xff, 0x7f, b'\n', b' ', b'9', b'-'] {
                    let mut b = bytes.clone();
                    b[i] = junk;
                    let _ = parse(&b);
                }
            }
        }
    }

    #[test]
    fn fast_quantisation_agrees_with_the_frame() {
        let frame = Frame::around([512345.6789, 6612345.6789, 250.1234]).unwrap();
        let mut x = 0.123456789f64;
        for i in 0..10_000 {
            x = (x * 3.987654321 + 0.1).fract();
            let w = [512300.0 + x * 100.0, 6612300.0 - x * 77.0, -(i as f64) * 1.00000499 + x];
            assert_eq!(quantise(frame.origin_quanta(), w), frame.local_of_world(w), "{w:?}");
        }
        assert_eq!(quantise(frame.origin_quanta(), [f64::NAN, 0.0, 0.0]), None);
        assert_eq!(quantise(frame.origin_quanta(), [512345.0 + 30_000.0, 6612345.0, 250.0]), None);
        assert_eq!(quantise(frame.origin_quanta(), [512346.00001, 6612345.99999, 250.0]), Some([1, -1, 0]));
    }

    #[test]
    fn unique_scalar_names_avoid_roles_and_duplicates() {
        let mut used = vec!["x".to_string()];
        assert_eq!(unique_name("reflectance", &mut used), "reflectance_");
        assert_eq!(unique_name("my field", &mut used), "my_field");
        assert_eq!(unique_name("my_field", &mut used), "my_field_");
    }
}
