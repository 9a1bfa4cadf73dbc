//! ASPRS LAS 1.0–1.4 and LAZ.
//!
//! # Reading
//! The header (and, for LAZ, the decompression) comes from the `las` crate; the point records of an
//! uncompressed file are decoded here, straight from a memory map and in parallel, because the crate's
//! per-record path is several times slower than the 10-million-points-in-0.3-s budget. Both paths share
//! one record decoder ([`Decoder`]), so LAS and LAZ give identical clouds.
//!
//! - **Coordinates** go into the cloud frame exactly: when the scale is a whole number of 10 µm quanta and
//!   the offset a whole number of quanta (the usual 0.01 / 0.001 / 0.0001 m scales with any sane offset),
//!   `quanta = raw × k + offset_quanta` is computed in integers; otherwise `raw × scale + offset` in `f64`
//!   is rounded to the nearest quantum. The frame origin is the centre of the header bounds rounded to whole
//!   metres (the first point when the bounds are absent or do not contain it).
//! - **Attributes**: intensity (`u16` → `f32`, raw counts), colour (16 bit) when the point format has it,
//!   classification → label. A column that is zero for every point is left out: that is what writers store
//!   when the attribute was not recorded, and keeping it would invent black colours or zero intensities.
//!   Extra bytes described by an Extra Bytes VLR become named scalar fields ([`super::las_extra`]). GPS
//!   time, returns and scan angle are ignored.
//! - **Bad input**: a header claiming more points than the file can hold is refused before anything is
//!   allocated (for LAZ, whose records have no fixed size, a count beyond what its chunks can hold is
//!   refused, see [`MIN_RECORD`], and nothing is ever pre-allocated from the header; a fixed chunk size
//!   beyond the point count is read as the count, see [`laz_chunk_patch`]). Errors name the file and the
//!   point.
//! - **Plausibility**: LAZ carries no checksum, so a flipped byte in the compressed points decodes to other,
//!   wrong points without any error from the decompressor. Every decoded point must lie within the
//!   header's bounds, widened by three scale steps (writers round the bounds from scaled or unscaled
//!   coordinates, half a step either way) plus one 10 µm quantum (our rounding); the first point outside is
//!   named and the file refused. Bounds left all zero (writers that never fill them) or inverted are no
//!   evidence and are not checked against. Scale factors of zero or non-finite scales / offsets are refused,
//!   and so are geographic files (longitude / latitude in degrees, see [`check_transforms`]): read as metres
//!   they would be quantised to 10 µm, which is up to 0.55 m on the ground.
//!
//! # Writing
//! LAS 1.4 with point format 0 (no colour) or 2 (colour); formats 6 / 7 when a label exceeds 31, the
//! largest classification the legacy formats hold. Offsets are the cloud frame origin and the scale is
//! 10 µm, the cloud's own quantum, so a record's X is exactly the point's local offset and a round trip
//! is lossless. Scalar fields go out as f32 LAS 1.4 extra bytes with their Extra Bytes VLR. Intensity: see
//! [`intensity_to_u16`]. Every point is written as return 1 of 1. The header
//! carries no date, a nil GUID and `asbuilt <version>` as generating software, so the same cloud always
//! gives the same bytes.

use crate::base::atomic;
use crate::cloud::io::{check_claimed_count, las_extra};
use crate::cloud::{Frame, PointCloud, QUANTA_PER_METRE, Quanta, REACH_METRES, metres_to_quanta};
use crate::error::{Error, Result};
use rayon::prelude::*;
use std::io::Cursor;
use std::path::Path;

/// Bytes of the smallest point record (format 0). LAZ stores the first point of every chunk raw, so a
/// chunk takes at least this much of the file: that bounds the chunk count, and with the fixed chunk
/// size of the LAZ record, the point count (compression ratios alone bound nothing: constant points
/// compress to over 100 per byte).
const MIN_RECORD: u64 = 20;

/// Largest quanta per raw unit of an exact axis ([`Axis::new`]): 10⁹ (a 10 km scale), so that
/// 2³¹ × 10⁹ plus any offset below 10¹⁴ quanta fits i64 with room to spare.
const MAX_EXACT_PER_UNIT: f64 = 1.0e9;

/// Points decoded per parallel work unit (and per LAZ batch ÷ 16).
const CHUNK: usize = 1 << 16;

// ---------------------------------------------------------------------------------------------
// Record decoding
// ---------------------------------------------------------------------------------------------

/// How one axis of a raw record becomes world quanta.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Axis {
    /// `quanta = raw × per_unit + offset`, exact integer arithmetic.
    Exact { per_unit: i64, offset: Quanta },
    /// `metres = raw × scale + offset` in `f64`, then rounded to a quantum.
    Float { scale: f64, offset: f64 },
}

impl Axis {
    fn new(t: las::Transform) -> Axis {
        let per_unit = t.scale * QUANTA_PER_METRE as f64;
        let offset = t.offset * QUANTA_PER_METRE as f64;
        let whole = |v: f64, tol: f64| v.is_finite() && (v - v.round()).abs() <= tol && v.abs() < 9.0e13;
        // Exact only while raw × per_unit + offset stays inside i64 for every i32 raw value: a scale of up to
        // 10 km a unit (no real file comes near; a hostile one goes to the float path, whose range check
        // refuses it instead of overflowing).
        if (0.5..=MAX_EXACT_PER_UNIT).contains(&per_unit) && whole(per_unit, 1e-9 * per_unit) && whole(offset, 1e-6) {
            Axis::Exact { per_unit: per_unit.round() as i64, offset: offset.round() as i64 }
        } else {
            Axis::Float { scale: t.scale, offset: t.offset }
        }
    }

    #[inline]
    fn quanta(self, raw: i32) -> Option<Quanta> {
        match self {
            Axis::Exact { per_unit, offset } => Some(raw as i64 * per_unit + offset),
            Axis::Float { scale, offset } => metres_to_quanta(raw as f64 * scale + offset),
        }
    }

    fn metres(self, raw: i32) -> f64 {
        match self {
            Axis::Exact { per_unit, offset } => (raw as i64 * per_unit + offset) as f64 / QUANTA_PER_METRE as f64,
            Axis::Float { scale, offset } => raw as f64 * scale + offset,
        }
    }
}

/// Decodes point records of one point format into cloud columns.
#[derive(Debug, Clone)]
struct Decoder {
    stride: usize,
    axes: [Axis; 3],
    frame: Frame,
    /// Byte of the classification and the mask of its bits (5 bits in legacy formats).
    class_at: usize,
    class_mask: u8,
    rgb_at: Option<usize>,
}

/// Output slices for a run of records; all the same length.
struct Columns<'a> {
    xyz: &'a mut [[i32; 3]],
    intensity: &'a mut [f32],
    rgb: &'a mut [[u16; 3]],
    label: &'a mut [u8],
}

/// Which attribute columns held a non-zero value.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Seen {
    intensity: bool,
    rgb: bool,
    label: bool,
}

impl Seen {
    fn or(self, o: Seen) -> Seen {
        Seen { intensity: self.intensity | o.intensity, rgb: self.rgb | o.rgb, label: self.label | o.label }
    }
}

#[inline]
fn le_i32(r: &[u8], at: usize) -> i32 {
    i32::from_le_bytes([r[at], r[at + 1], r[at + 2], r[at + 3]])
}
#[inline]
fn le_u16(r: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([r[at], r[at + 1]])
}

impl Decoder {
    /// A decoder for `format` with records of `stride` bytes (format length plus extra bytes).
    fn new(
        format: &las::point::Format,
        stride: usize,
        transforms: &las::Vector<las::Transform>,
        frame: Frame,
    ) -> Decoder {
        let rgb_at = format.has_color.then_some(if format.is_extended {
            30
        } else if format.has_gps_time {
            28
        } else {
            20
        });
        let (class_at, class_mask) = if format.is_extended { (16, 0xff) } else { (15, 0x1f) };
        Decoder {
            stride,
            axes: [Axis::new(transforms.x), Axis::new(transforms.y), Axis::new(transforms.z)],
            frame,
            class_at,
            class_mask,
            rgb_at,
        }
    }

    /// Smallest record this decoder may index into without going out of bounds.
    fn min_stride(&self) -> usize {
        (self.class_at + 1).max(self.rgb_at.map_or(0, |c| c + 6)).max(20)
    }

    fn world_quanta(&self, r: &[u8]) -> Option<[Quanta; 3]> {
        Some([
            self.axes[0].quanta(le_i32(r, 0))?,
            self.axes[1].quanta(le_i32(r, 4))?,
            self.axes[2].quanta(le_i32(r, 8))?,
        ])
    }

    /// World coordinates of a record in metres (for choosing the frame and for messages).
    fn world(&self, r: &[u8]) -> [f64; 3] {
        [self.axes[0].metres(le_i32(r, 0)), self.axes[1].metres(le_i32(r, 4)), self.axes[2].metres(le_i32(r, 8))]
    }

    /// Decodes `bytes` (whole records) into `out`; on failure, the index (within `bytes`) of the bad record.
    /// Decodes `bytes` (whole records) into `out`; on failure, the index (within `bytes`) of the bad record.
    fn decode_run(&self, bytes: &[u8], out: Columns) -> std::result::Result<Seen, usize> {
        // The common case (every axis exact) skips the per-axis dispatch and the i64 → quanta → local
        // round trip: local = raw × k + (offset − origin), checked once for the i32 range.
        if let [
            Axis::Exact { per_unit: kx, offset: ox },
            Axis::Exact { per_unit: ky, offset: oy },
            Axis::Exact { per_unit: kz, offset: oz },
        ] = self.axes
        {
            let o = self.frame.origin_quanta();
            let (dx, dy, dz) = (ox - o[0], oy - o[1], oz - o[2]);
            self.decode_with(bytes, out, |r| {
                let x = i32::try_from(le_i32(r, 0) as i64 * kx + dx).ok()?;
                let y = i32::try_from(le_i32(r, 4) as i64 * ky + dy).ok()?;
                let z = i32::try_from(le_i32(r, 8) as i64 * kz + dz).ok()?;
                Some([x, y, z])
            })
        } else {
            self.decode_with(bytes, out, |r| self.world_quanta(r).and_then(|q| self.frame.local_of_quanta(q)))
        }
    }

    #[inline(always)]
    fn decode_with(
        &self,
        bytes: &[u8],
        out: Columns,
        local: impl Fn(&[u8]) -> Option<[i32; 3]>,
    ) -> std::result::Result<Seen, usize> {
        let mut seen = Seen::default();
        let records = bytes.chunks_exact(self.stride);
        let zipped = records
            .zip(out.xyz.iter_mut())
            .zip(out.intensity.iter_mut())
            .zip(out.label.iter_mut())
            .zip(out.rgb.iter_mut());
        for (i, ((((r, xyz), intensity), label), rgb)) in zipped.enumerate() {
            *xyz = local(r).ok_or(i)?;
            let it = le_u16(r, 12);
            *intensity = it as f32;
            *label = r[self.class_at] & self.class_mask;
            seen.intensity |= it != 0;
            seen.label |= *label != 0;
            if let Some(c) = self.rgb_at {
                *rgb = [le_u16(r, c), le_u16(r, c + 2), le_u16(r, c + 4)];
                seen.rgb |= *rgb != [0; 3];
            }
        }
        Ok(seen)
    }

    /// Decodes `bytes` into `out` in parallel; on failure the index of the first bad record.
    fn decode(
        &self,
        bytes: &[u8],
        out: Columns,
        progress: &indicatif::ProgressBar,
    ) -> std::result::Result<Seen, usize> {
        let results: Vec<std::result::Result<Seen, usize>> = bytes
            .par_chunks(CHUNK * self.stride)
            .zip(out.xyz.par_chunks_mut(CHUNK))
            .zip(out.intensity.par_chunks_mut(CHUNK))
            .zip(out.rgb.par_chunks_mut(CHUNK))
            .zip(out.label.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(k, ((((b, xyz), intensity), rgb), label))| {
                let r = self.decode_run(b, Columns { xyz, intensity, rgb, label }).map_err(|i| k * CHUNK + i);
                progress.inc((b.len() / self.stride) as u64);
                r
            })
            .collect();
        results.into_iter().try_fold(Seen::default(), |acc, r| r.map(|s| acc.or(s)))
    }

    fn out_of_reach(&self, path: &Path, index: u64, record: Option<&[u8]>) -> Error {
        let reason = match record {
            Some(r) => {
                let w = self.world(r);
                let o = self.frame.origin();
                format!(
                    "coordinates ({:.3}, {:.3}, {:.3}) are not finite or lie more than {REACH_METRES:.0} m from the \
                     cloud origin ({}, {}, {}); split the file",
                    w[0], w[1], w[2], o[0], o[1], o[2]
                )
            }
            None => "coordinates out of reach".to_string(),
        };
        Error::at_record(path, "point", index, reason)
    }
}

/// Growable cloud columns; attributes are dropped at the end when never non-zero.
#[derive(Default)]
struct Builder {
    xyz: Vec<[i32; 3]>,
    intensity: Vec<f32>,
    rgb: Vec<[u16; 3]>,
    label: Vec<u8>,
    seen: Seen,
}

impl Builder {
    /// Columns of `n` points; zero-filled allocations cost nothing until written, so the colour column
    /// of a format without colour never touches memory.
    fn with_len(n: usize) -> Builder {
        use crate::cloud::zeroed;
        Builder { xyz: zeroed(n), intensity: zeroed(n), rgb: zeroed(n), label: zeroed(n), seen: Seen::default() }
    }

    /// Grows every column by `n` and returns the new tails.
    fn grow(&mut self, n: usize) -> Columns<'_> {
        let start = self.xyz.len();
        self.xyz.resize(start + n, [0; 3]);
        self.intensity.resize(start + n, 0.0);
        self.rgb.resize(start + n, [0; 3]);
        self.label.resize(start + n, 0);
        Columns {
            xyz: &mut self.xyz[start..],
            intensity: &mut self.intensity[start..],
            rgb: &mut self.rgb[start..],
            label: &mut self.label[start..],
        }
    }

    fn all(&mut self) -> Columns<'_> {
        Columns { xyz: &mut self.xyz, intensity: &mut self.intensity, rgb: &mut self.rgb, label: &mut self.label }
    }

    fn finish(self, frame: Frame, has_color: bool) -> PointCloud {
        let mut cloud = PointCloud::new(frame, self.xyz);
        if self.seen.intensity {
            cloud.set_intensity(self.intensity);
        }
        if has_color && self.seen.rgb {
            cloud.set_rgb(self.rgb);
        }
        if self.seen.label {
            cloud.set_label(self.label);
        }
        cloud
    }
}

// ---------------------------------------------------------------------------------------------
// Reading
// ---------------------------------------------------------------------------------------------

fn las_err(path: &Path, e: las::Error) -> Error {
    match e {
        las::Error::InvalidFileSignature(_) => Error::in_file(path, "not a LAS/LAZ file (no `LASF` signature)"),
        las::Error::Io(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            Error::in_header(path, "file ends inside the LAS header or its records: truncated")
        }
        other => Error::in_header(path, other.to_string()),
    }
}

/// Reads the fixed part of the header and refuses what the `las` crate would mis-handle: unknown
/// versions and extended records whose claimed length runs past the end of the file (the crate would
/// try to allocate it).
fn check_raw_header(path: &Path, bytes: &[u8]) -> Result<las::raw::Header> {
    if bytes.len() < 4 || &bytes[..4] != b"LASF" {
        return Err(Error::in_file(path, "not a LAS/LAZ file (no `LASF` signature)"));
    }
    let raw = las::raw::Header::read_from(bytes).map_err(|e| las_err(path, e))?;
    let (major, minor) = (raw.version.major, raw.version.minor);
    if major != 1 || minor > 4 {
        return Err(Error::in_header(path, format!("LAS version {major}.{minor} is not supported (1.0–1.4 are)")));
    }
    if let Some(evlr) = raw.evlr.as_ref().filter(|e| e.number_of_evlrs > 0) {
        let start = evlr.start_of_first_evlr;
        let len_at = start.saturating_add(20);
        let claimed = usize::try_from(len_at)
            .ok()
            .and_then(|a| bytes.get(a..a.checked_add(8)?))
            .map(|b| u64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]));
        let fits = claimed.is_some_and(|l| start.saturating_add(60).saturating_add(l) <= bytes.len() as u64);
        if !fits {
            return Err(Error::in_header(
                path,
                format!(
                    "the extended variable-length record at byte {start} runs past the end of the file: truncated or corrupt"
                ),
            ));
        }
    }
    Ok(raw)
}

/// Refuses LAZ counts that cannot fit the file: a chunk table with more chunks than the point data can
/// hold (the decompressor allocates the table up front) and, with fixed-size chunks, more points than
/// those chunks hold.
fn check_laz_counts(path: &Path, bytes: &[u8], point_data: u64, header: &las::Header) -> Result<()> {
    let available = (bytes.len() as u64).saturating_sub(point_data);
    let most_chunks = available / MIN_RECORD;
    let read_i64 = |at: u64| {
        let a = usize::try_from(at).ok()?;
        let b = bytes.get(a..a.checked_add(8)?)?;
        Some(i64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]))
    };
    let mut table = read_i64(point_data).unwrap_or(-1);
    if table <= point_data as i64 {
        table = read_i64((bytes.len() as u64).saturating_sub(8)).unwrap_or(-1);
    }
    // A table offset at or before the points means there is none: the decompressor then reads sequentially.
    if table > point_data as i64 {
        let chunks = usize::try_from(table as u64 + 4)
            .ok()
            .and_then(|a| bytes.get(a..a.checked_add(4)?))
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as u64);
        match chunks {
            Some(n) if n <= most_chunks => {}
            Some(n) => {
                return Err(Error::in_header(
                    path,
                    format!(
                        "LAZ chunk table claims {n} chunks but {available} bytes of point data hold at most {most_chunks}: corrupt"
                    ),
                ));
            }
            None => {
                return Err(Error::in_header(
                    path,
                    format!("LAZ chunk table offset {table} lies past the end of the file: truncated"),
                ));
            }
        }
    }
    let vlr = header.laz_vlr().map_err(|e| las_err(path, e))?;
    let claimed = header.number_of_points();
    if !vlr.uses_variable_size_chunks() {
        let chunk = u64::from(vlr.chunk_size());
        let most = most_chunks.saturating_mul(chunk);
        if claimed > most {
            return Err(Error::in_header(
                path,
                format!(
                    "header claims {claimed} points but {available} bytes of LAZ point data hold at most {most} \
                     ({most_chunks} chunks of {chunk}): truncated or corrupt"
                ),
            ));
        }
    }
    Ok(())
}

/// Refuses transforms that cannot give metres: zero or non-finite scales and offsets, and geographic
/// coordinates (longitude / latitude in degrees).
///
/// Geographic is what the CRS records say (a WKT VLR whose CRS is `GEOGCS` / `GEOGCRS`, or GeoTIFF keys
/// with model type 2 = geographic), or, without them, what the numbers say: x / y scales finer than our
/// 10 µm quantum (degree files use 1e-7 or finer; a metric file that fine could not be kept by the cloud
/// anyway) together with bounds inside longitude −180…360 and latitude −90…90.
fn check_transforms(path: &Path, header: &las::Header) -> Result<()> {
    let t = header.transforms();
    for (name, a) in [("x", t.x), ("y", t.y), ("z", t.z)] {
        if !a.scale.is_finite() || a.scale == 0.0 || !a.offset.is_finite() {
            return Err(Error::in_header(
                path,
                format!(
                    "{name} scale factor {} with offset {}: a LAS scale must be a finite, non-zero number",
                    a.scale, a.offset
                ),
            ));
        }
    }
    let b = header.bounds();
    let fine = t.x.scale.abs() < crate::cloud::QUANTUM && t.y.scale.abs() < crate::cloud::QUANTUM;
    let in_degrees = b.min.x >= -180.0 && b.max.x <= 360.0 && b.min.y >= -90.0 && b.max.y <= 90.0;
    if crs_is_geographic(header) == Some(true) || (crs_is_geographic(header).is_none() && fine && in_degrees) {
        return Err(Error::in_header(
            path,
            format!(
                "coordinates look geographic (longitude {:.7}…{:.7}, latitude {:.7}…{:.7} in degrees, scale {:e}): asbuilt \
                 works in metres; reproject the file to a projected CRS first (e.g. ETRS89 / UTM, with PDAL's \
                 filters.reprojection or LAStools' las2las)",
                b.min.x, b.max.x, b.min.y, b.max.y, t.x.scale
            ),
        ));
    }
    Ok(())
}

/// What the file's CRS records say: `Some(true)` geographic, `Some(false)` projected or other, `None` no
/// CRS record.
fn crs_is_geographic(header: &las::Header) -> Option<bool> {
    let vlrs = || header.vlrs().iter().chain(header.evlrs().iter()).filter(|v| v.user_id == "LASF_Projection");
    if let Some(wkt) = vlrs().find(|v| v.record_id == 2112) {
        let text = String::from_utf8_lossy(&wkt.data);
        let t = text.trim_start().to_ascii_uppercase();
        return Some(t.starts_with("GEOGCS") || t.starts_with("GEOGCRS") || t.starts_with("GEODCRS"));
    }
    let keys = vlrs().find(|v| v.record_id == 34735)?;
    let w: Vec<u16> = keys.data.chunks_exact(2).map(|c| u16::from_le_bytes([c[0], c[1]])).collect();
    // Header (version, revision, minor, count), then entries (key, location, count, value).
    let count = usize::from(*w.get(3)?);
    let model = w.get(4..)?.chunks_exact(4).take(count).find(|e| e[0] == 1024)?;
    Some(model[1] == 0 && model[3] == 2)
}

/// The header's bounds in the decoder's local quanta, widened by the tolerance of the module docs;
/// `None` when the bounds are no evidence (all zero, inverted or not finite).
fn bounds_in_frame(header: &las::Header, decoder: &Decoder) -> Option<([i64; 3], [i64; 3])> {
    let b = header.bounds();
    let (lo, hi) = ([b.min.x, b.min.y, b.min.z], [b.max.x, b.max.y, b.max.z]);
    if lo.iter().chain(&hi).all(|&v| v == 0.0)
        || (0..3).any(|k| !(lo[k] <= hi[k]) || !lo[k].is_finite() || !hi[k].is_finite())
    {
        return None;
    }
    let t = header.transforms();
    let scales = [t.x.scale, t.y.scale, t.z.scale];
    let o = decoder.frame.origin_quanta();
    let mut out = ([0i64; 3], [0i64; 3]);
    for k in 0..3 {
        let tol = (3.0 * scales[k].abs() * QUANTA_PER_METRE as f64).ceil() + 1.0;
        let q = |m: f64| (m * QUANTA_PER_METRE as f64).round();
        out.0[k] = (q(lo[k]) - tol).clamp(-9.0e15, 9.0e15) as i64 - o[k];
        out.1[k] = (q(hi[k]) + tol).clamp(-9.0e15, 9.0e15) as i64 - o[k];
    }
    Some(out)
}

/// Refuses the first of `xyz` (points `base…` of the file) outside the header's bounds.
fn check_bounds(path: &Path, header: &las::Header, decoder: &Decoder, xyz: &[[i32; 3]], base: u64) -> Result<()> {
    let Some((lo, hi)) = bounds_in_frame(header, decoder) else { return Ok(()) };
    let outside = |p: &[i32; 3]| (0..3).any(|k| (p[k] as i64) < lo[k] || (p[k] as i64) > hi[k]);
    let Some(i) = xyz.par_iter().position_first(outside) else { return Ok(()) };
    let o = decoder.frame.origin_quanta();
    let w = [0, 1, 2].map(|k| crate::cloud::quanta_to_metres(o[k] + xyz[i][k] as i64));
    let b = header.bounds();
    Err(Error::at_record(
        path,
        "point",
        base + i as u64,
        format!(
            "coordinates ({:.3}, {:.3}, {:.3}) lie outside the header's bounds ({:.3}…{:.3}, {:.3}…{:.3}, {:.3}…{:.3}): \
             corrupt point data, or a writer that left wrong bounds",
            w[0], w[1], w[2], b.min.x, b.max.x, b.min.y, b.max.y, b.min.z, b.max.z
        ),
    ))
}

/// The frame for a file: the header-bounds centre rounded to whole metres, unless the bounds are
/// unusable (non-finite, inverted) or do not reach the first point, then the first point.
fn choose_frame(header: &las::Header, decoder: &Decoder, first: Option<&[u8]>) -> Option<Frame> {
    let b = header.bounds();
    let centre = [(b.min.x + b.max.x) / 2.0, (b.min.y + b.max.y) / 2.0, (b.min.z + b.max.z) / 2.0];
    let sane = b.min.x <= b.max.x && b.min.y <= b.max.y && b.min.z <= b.max.z;
    let from_bounds = sane.then(|| Frame::around(centre)).flatten();
    let Some(first) = first else {
        return from_bounds.or_else(|| Frame::around([0.0; 3]));
    };
    let q = decoder.world_quanta(first);
    match (from_bounds, q) {
        (Some(f), Some(q)) if f.local_of_quanta(q).is_some() => Some(f),
        (_, Some(q)) => Some(Frame::around_quanta(q)),
        (f, None) => f,
    }
}

/// A decoder for the file's point format, not yet placed in a frame; refuses records too short for it.
fn probe_decoder(path: &Path, header: &las::Header) -> Result<Decoder> {
    let format = header.point_format();
    let stride = usize::from(format.len());
    let probe = Decoder::new(format, stride, header.transforms(), Frame::around_quanta([0; 3]));
    if stride < probe.min_stride() {
        return Err(Error::in_header(path, format!("point record length {stride} is too short for its point format")));
    }
    Ok(probe)
}

/// The probe decoder placed in the file's frame ([`choose_frame`]), given the first record if any.
fn framed(path: &Path, header: &las::Header, probe: &Decoder, first: Option<&[u8]>) -> Result<Decoder> {
    let frame = choose_frame(header, probe, first).ok_or_else(|| probe.out_of_reach(path, 0, first))?;
    Ok(Decoder { frame, ..probe.clone() })
}

/// The extra-bytes fields of the file's point records.
fn extra_fields(path: &Path, header: &las::Header) -> Result<Vec<las_extra::Field>> {
    let format = header.point_format();
    let stride = usize::from(format.len());
    las_extra::fields(header.vlrs(), stride - usize::from(format.extra_bytes), stride)
        .map_err(|e| Error::in_header(path, e))
}

/// Appends the values of every extra-bytes field of the records in `bytes` to its column.
fn decode_extras(fields: &[las_extra::Field], bytes: &[u8], stride: usize, columns: &mut [Vec<f32>]) {
    for (f, c) in fields.iter().zip(columns.iter_mut()) {
        c.par_extend(bytes.par_chunks_exact(stride).map(|r| f.value(r)));
    }
}

/// The cloud with the extra-bytes columns as scalar fields.
fn with_extras(mut cloud: PointCloud, fields: &[las_extra::Field], columns: Vec<Vec<f32>>) -> PointCloud {
    for (f, c) in fields.iter().zip(columns) {
        cloud.set_scalar(f.name.clone(), c);
    }
    cloud
}

/// Reads a LAS or LAZ file (the compression flag of the point format decides, not the extension).
pub fn read(path: &Path) -> Result<PointCloud> {
    match super::with_bytes(path, |map| read_mapped(path, map))? {
        Mapped::Points(cloud) => Ok(cloud),
        // The LAZ decompressor wants an owned reader, so the file is opened again for it.
        Mapped::Laz(header, patches) => {
            let file = std::fs::File::open(path).map_err(|e| Error::io(path, "open", e))?;
            read_laz(path, Overlay::new(std::io::BufReader::with_capacity(1 << 20, file), patches), *header)
        }
    }
}

/// What the mapped file gave: the points (uncompressed LAS), or a checked header to decompress from
/// (with the header patches the file needs, see [`vlr_count_patch`] and [`laz_chunk_patch`]).
enum Mapped {
    Points(PointCloud),
    // Boxed: a header is ~400 bytes, and the enum is returned by value.
    Laz(Box<las::Header>, Vec<Patch>),
}

/// Four bytes to read in place of the file's at a byte offset.
type Patch = (u64, [u8; 4]);

/// Byte of the VLR count in the public header block.
const VLR_COUNT_AT: u64 = 100;

/// The patch for a header whose VLR count claims more records than fit before the point data (a writer
/// bug seen in the wild): the count of those that do fit, as laspy reads such a file. Without it the
/// `las` crate reads point records as VLRs and fails with "truncated".
fn vlr_count_patch(bytes: &[u8], raw: &las::raw::Header) -> Option<Patch> {
    let end = usize::try_from(raw.offset_to_point_data).ok()?.min(bytes.len());
    let mut pos = usize::from(raw.header_size);
    let mut fit = 0u32;
    while fit < raw.number_of_variable_length_records && pos + 54 <= end {
        let len = usize::from(u16::from_le_bytes([bytes[pos + 20], bytes[pos + 21]]));
        if pos + 54 + len > end {
            break;
        }
        pos += 54 + len;
        fit += 1;
    }
    (fit < raw.number_of_variable_length_records).then_some((VLR_COUNT_AT, fit.to_le_bytes()))
}

/// Byte of the chunk size within the data of the LASzip VLR (after compressor, coder, version and
/// options).
const LAZ_CHUNK_SIZE_AT: usize = 12;

/// The patch for a LAZ file whose fixed chunk size exceeds its point count: the count. All its points
/// are then one chunk either way, so decoding is unchanged, but the `laz` crate's parallel decompressor
/// sizes a buffer for the whole last chunk, and a corrupt chunk size of 3.9 × 10⁹ points in a 536-byte
/// file (found by fuzzing) asked for 78 GB.
fn laz_chunk_patch(bytes: &[u8], raw: &las::raw::Header, header: &las::Header) -> Option<Patch> {
    let vlr = header.laz_vlr().ok()?;
    let claimed = header.number_of_points();
    if vlr.uses_variable_size_chunks() || u64::from(vlr.chunk_size()) <= claimed.max(1) {
        return None;
    }
    let end = usize::try_from(raw.offset_to_point_data).ok()?.min(bytes.len());
    let mut pos = usize::from(raw.header_size);
    while pos + 54 <= end {
        let record_id = u16::from_le_bytes([bytes[pos + 18], bytes[pos + 19]]);
        let len = usize::from(u16::from_le_bytes([bytes[pos + 20], bytes[pos + 21]]));
        if bytes[pos + 2..pos + 18].starts_with(b"laszip encoded") && record_id == 22204 {
            let at = pos + 54 + LAZ_CHUNK_SIZE_AT;
            return (at + 4 <= end).then(|| (at as u64, (claimed.max(1) as u32).to_le_bytes()));
        }
        pos += 54 + len;
    }
    None
}

/// A reader that shows [`Patch`] bytes in place of the underlying ones.
#[derive(Debug)]
struct Overlay<R> {
    inner: R,
    pos: u64,
    patches: Vec<Patch>,
}

impl<R> Overlay<R> {
    fn new(inner: R, patches: Vec<Patch>) -> Self {
        Overlay { inner, pos: 0, patches }
    }
}

impl<R: std::io::Read> std::io::Read for Overlay<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        for &(at, bytes) in self.patches.iter().filter(|(at, _)| self.pos < at + 4 && self.pos + n as u64 > *at) {
            for (k, b) in buf[..n].iter_mut().enumerate() {
                let p = self.pos + k as u64;
                if (at..at + 4).contains(&p) {
                    *b = bytes[(p - at) as usize];
                }
            }
        }
        self.pos += n as u64;
        Ok(n)
    }
}

impl<R: std::io::Seek> std::io::Seek for Overlay<R> {
    fn seek(&mut self, to: std::io::SeekFrom) -> std::io::Result<u64> {
        self.pos = self.inner.seek(to)?;
        Ok(self.pos)
    }
}

fn read_mapped(path: &Path, map: &[u8]) -> Result<Mapped> {
    if map.is_empty() {
        return Err(Error::in_file(path, "empty file, not a LAS/LAZ file"));
    }
    let len = map.len() as u64;
    let raw = check_raw_header(path, map)?;
    let point_data = u64::from(raw.offset_to_point_data);
    if point_data > len {
        return Err(Error::in_header(
            path,
            format!("point data offset {point_data} lies past the end of the {len}-byte file"),
        ));
    }
    let mut patches: Vec<Patch> = vlr_count_patch(map, &raw).into_iter().collect();
    let mut header = las::Header::new(Overlay::new(Cursor::new(map), patches.clone())).map_err(|e| las_err(path, e))?;
    if header.point_format().is_compressed
        && let Some(p) = laz_chunk_patch(map, &raw, &header)
    {
        patches.push(p);
        header = las::Header::new(Overlay::new(Cursor::new(map), patches.clone())).map_err(|e| las_err(path, e))?;
    }
    check_transforms(path, &header)?;
    let format = *header.point_format();
    let stride = usize::from(format.len());
    let claimed = header.number_of_points();
    if format.is_compressed {
        check_laz_counts(path, map, point_data, &header)?;
        return Ok(Mapped::Laz(Box::new(header), patches));
    }
    check_claimed_count(path, "points", claimed, len - point_data, stride as u64)?;
    let n = claimed as usize; // fits: bounded by the file size above.
    let start = point_data as usize;
    let records = &map[start..start + n * stride];
    let probe = probe_decoder(path, &header)?;
    let fields = extra_fields(path, &header)?;
    let decoder = framed(path, &header, &probe, records.get(..stride))?;
    let progress = crate::progress::bar(n as u64, format!("reading {}", super::file_label(path)), false);
    let mut cols = Builder::with_len(n);
    let seen = decoder.decode(records, cols.all(), &progress);
    progress.finish_and_clear();
    cols.seen = seen.map_err(|i| decoder.out_of_reach(path, i as u64, records.get(i * stride..(i + 1) * stride)))?;
    check_bounds(path, &header, &decoder, &cols.xyz, 0)?;
    let mut extras = vec![Vec::with_capacity(n); fields.len()];
    decode_extras(&fields, records, stride, &mut extras);
    Ok(Mapped::Points(with_extras(cols.finish(decoder.frame, format.has_color), &fields, extras)))
}

/// Reads the points of a LAZ file in batches through the `las` crate's decompressor; the columns grow
/// with what is actually decoded, never with what the header claims.
fn read_laz<R: std::io::Read + std::io::Seek + Send + Sync + 'static>(
    path: &Path,
    reader_input: R,
    header: las::Header,
) -> Result<PointCloud> {
    let format = *header.point_format();
    let claimed = header.number_of_points();
    let mut reader = crate::error::guard_panics(|| las::Reader::new(reader_input)).map_err(|e| match e {
        Some(e) => las_err(path, e),
        None => Error::in_header(path, "corrupt LAZ chunk table (the LAZ decoder gave up)"),
    })?;
    let stride = usize::from(format.len());
    let probe = probe_decoder(path, &header)?;
    let fields = extra_fields(path, &header)?;
    let mut extras = vec![Vec::new(); fields.len()];
    let progress = crate::progress::bar(claimed, format!("reading {}", super::file_label(path)), false);
    let mut batch = las::PointDataBuilder::new().for_header(&header).build();
    let mut cols = Builder::default();
    let mut decoder: Option<Decoder> = None;
    // One fixed-size chunk per batch, so that a decoder failure names the chunk (and its points) it
    // happened in; variable-size chunks (and absurd chunk sizes) fall back to 1 M-point batches.
    let chunk = header.laz_vlr().ok().filter(|v| !v.uses_variable_size_chunks()).map(|v| u64::from(v.chunk_size()));
    let batch_len = chunk.filter(|&c| c > 0 && c <= (CHUNK * 16) as u64).unwrap_or((CHUNK * 16) as u64);
    let mut done = 0u64;
    while done < claimed {
        let got = crate::error::guard_panics(|| reader.fill_points(batch_len.min(claimed - done), &mut batch))
            .map_err(|e| {
                let reason = match e {
                    Some(las::Error::Io(io)) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
                        "file ends here: truncated".to_string()
                    }
                    Some(other) => format!("cannot decompress: {other}"),
                    None => "corrupt compressed data (the LAZ decoder gave up)".to_string(),
                };
                let last = (done + batch_len).min(claimed) - 1;
                let place = match chunk {
                    Some(c) if c == batch_len => format!("in LAZ chunk {} (points {done}–{last})", done / c),
                    _ => format!("in points {done}–{last}"),
                };
                Error::at_record(path, "point", done, format!("{reason} {place}"))
            })?;
        if got == 0 {
            break;
        }
        let bytes = batch.raw_bytes();
        let d = match decoder {
            Some(ref d) => d,
            None => decoder.insert(framed(path, &header, &probe, bytes.get(..stride))?),
        };
        let start = cols.xyz.len();
        let seen = d.decode(bytes, cols.grow(got as usize), &progress);
        cols.seen = cols
            .seen
            .or(seen.map_err(|i| d.out_of_reach(path, done + i as u64, bytes.get(i * stride..(i + 1) * stride)))?);
        check_bounds(path, &header, d, &cols.xyz[start..], done)?;
        decode_extras(&fields, bytes, stride, &mut extras);
        done += got;
    }
    progress.finish_and_clear();
    let frame = match decoder {
        Some(d) => d.frame,
        None => choose_frame(&header, &probe, None).unwrap_or_else(|| Frame::around_quanta([0; 3])),
    };
    Ok(with_extras(cols.finish(frame, format.has_color), &fields, extras))
}

// ---------------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------------

/// Converts cloud intensities to LAS `u16` counts.
///
/// Clouds carry intensity either as raw counts (LAS, PTS, most text files) or normalised to 0–1 (E57
/// as read here, some text exports). A column whose values all lie in 0–1 and that has at least one
/// fractional value is taken as normalised and scaled by 65535; anything else is rounded and clamped to
/// 0–65535 (negative PTS reflectances become 0). Integer columns of only 0 and 1 stay counts.
pub fn intensity_to_u16(values: &[f32]) -> Vec<u16> {
    let normalised = values.iter().all(|v| (0.0..=1.0).contains(v)) && values.iter().any(|v| v.fract() != 0.0);
    let scale = if normalised { 65535.0 } else { 1.0 };
    values.iter().map(|&v| (v * scale).round().clamp(0.0, 65535.0) as u16).collect()
}

/// The point format a cloud is written with: colour or not, legacy or extended classification.
fn write_format(cloud: &PointCloud, compressed: bool) -> Result<las::point::Format> {
    let extended = cloud.label().is_some_and(|l| l.iter().any(|&c| c > 31));
    let n = match (extended, cloud.rgb().is_some()) {
        (false, false) => 0,
        (false, true) => 2,
        (true, false) => 6,
        (true, true) => 7,
    };
    let mut format = las::point::Format::new(n).map_err(|e| Error::Usage(e.to_string()))?;
    format.is_compressed = compressed;
    format.extra_bytes = las_extra::record_bytes(cloud);
    Ok(format)
}

fn write_header(format: las::point::Format, cloud: &PointCloud) -> std::result::Result<las::Header, las::Error> {
    let origin = cloud.frame().origin();
    let t = |offset: f64| las::Transform { scale: 1.0 / QUANTA_PER_METRE as f64, offset };
    let mut b = las::Builder::default();
    b.version = las::Version::new(1, 4);
    b.point_format = format;
    b.transforms = las::Vector { x: t(origin[0]), y: t(origin[1]), z: t(origin[2]) };
    b.generating_software = format!("asbuilt {}", env!("CARGO_PKG_VERSION"));
    b.system_identifier = "asbuilt".to_string();
    b.date = None;
    b.guid = Default::default();
    b.vlrs.extend(las_extra::vlr(cloud));
    b.into_header()
}

/// Encodes points `range` of the cloud as raw records of `format` (on-disk layout, scale 10 µm, offset
/// the frame origin: X is the local offset itself).
fn encode(
    cloud: &PointCloud,
    intensity: Option<&[u16]>,
    format: &las::point::Format,
    range: std::ops::Range<usize>,
) -> Vec<u8> {
    let stride = usize::from(format.len());
    let probe = Decoder::new(format, stride, &las::Vector::default(), cloud.frame());
    let mut out = vec![0u8; range.len() * stride];
    let start = range.start;
    out.par_chunks_mut(stride).enumerate().for_each(|(k, r)| {
        let i = start + k;
        let p = cloud.raw()[i];
        for (a, v) in p.iter().enumerate() {
            r[4 * a..4 * a + 4].copy_from_slice(&v.to_le_bytes());
        }
        if let Some(it) = intensity {
            r[12..14].copy_from_slice(&it[i].to_le_bytes());
        }
        // Return 1 of 1: bits 0–2 / 3–5 (legacy) or 0–3 / 4–7 (extended) of byte 14.
        r[14] = if format.is_extended { 0x11 } else { 0x09 };
        if let Some(l) = cloud.label() {
            r[probe.class_at] = l[i] & probe.class_mask;
        }
        if let (Some(c), Some(rgb)) = (probe.rgb_at, cloud.rgb()) {
            for (k, v) in rgb[i].iter().enumerate() {
                r[c + 2 * k..c + 2 * k + 2].copy_from_slice(&v.to_le_bytes());
            }
        }
        las_extra::encode(cloud, i, r, stride - usize::from(format.extra_bytes));
    });
    out
}

/// Writes a cloud as LAS 1.4, or LAZ when `compressed`; the file appears only when complete.
pub fn write(path: &Path, cloud: &PointCloud, compressed: bool) -> Result<()> {
    let format = write_format(cloud, compressed)?;
    let header = write_header(format, cloud)
        .map_err(|e| Error::Usage(format!("{}: cannot build a LAS header: {e}", path.display())))?;
    let intensity = cloud.intensity().map(intensity_to_u16);
    let werr = |e: las::Error| match e {
        las::Error::Io(io) => Error::io(path, "write", io),
        other => Error::Usage(format!("{}: cannot write LAS: {other}", path.display())),
    };
    atomic::write_file_with(path, |file| {
        let owned = file.try_clone().map_err(|e| Error::io(path, "write", e))?;
        let mut writer =
            las::Writer::new(std::io::BufWriter::with_capacity(1 << 20, owned), header.clone()).map_err(werr)?;
        let progress = crate::progress::bar(cloud.len() as u64, format!("writing {}", super::file_label(path)), false);
        let written = (|| {
            for start in (0..cloud.len()).step_by(CHUNK * 16) {
                let end = (start + CHUNK * 16).min(cloud.len());
                let bytes = encode(cloud, intensity.as_deref(), &format, start..end);
                let mut slab_format = format;
                slab_format.is_compressed = false;
                let data = las::PointDataBuilder::new()
                    .with_format(slab_format)
                    .with_transforms(*header.transforms())
                    .build_from_bytes(bytes)
                    .map_err(werr)?;
                writer.write_points(&data).map_err(werr)?;
                progress.inc((end - start) as u64);
            }
            Ok(())
        })();
        progress.finish_and_clear();
        // The `las` writer closes itself on drop and panics when that fails (a full disk): after an error,
        // and for the closing write itself, the drop runs inside `guard_panics`.
        let unwritable =
            || Error::io(path, "write", std::io::Error::other("the LAS writer could not finish the file (disk full?)"));
        if let Err(e) = written {
            let _ = crate::error::guard_panics(move || {
                drop(writer);
                Ok::<(), ()>(())
            });
            return Err(e);
        }
        let buffered =
            crate::error::guard_panics(move || writer.into_inner()).map_err(|e| e.map_or_else(unwritable, werr))?;
        buffered.into_inner().map_err(|e| Error::io(path, "write", e.into_error()))?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_axis_matches_float_axis() {
        let t = las::Transform { scale: 0.001, offset: 512000.0 };
        let exact = Axis::new(t);
        assert_eq!(exact, Axis::Exact { per_unit: 100, offset: 51_200_000_000 });
        let float = Axis::Float { scale: t.scale, offset: t.offset };
        for raw in [-2_000_000_000, -12345, 0, 1, 345_679, 2_000_000_000] {
            assert_eq!(exact.quanta(raw), float.quanta(raw), "raw {raw}");
        }
        // A scale that is no whole number of quanta falls back to floats.
        assert!(matches!(Axis::new(las::Transform { scale: 0.3e-5, offset: 0.0 }), Axis::Float { .. }));
        assert!(matches!(Axis::new(las::Transform { scale: 0.01, offset: 0.123456 }), Axis::Float { .. }));
    }

    #[test]
    fn intensity_conversion_detects_normalised_values() {
        assert_eq!(intensity_to_u16(&[0.0, 0.5, 1.0]), vec![0, 32768, 65535]);
        assert_eq!(intensity_to_u16(&[0.0, 1.0, 1.0]), vec![0, 1, 1]);
        assert_eq!(intensity_to_u16(&[-5.0, 300.4, 70000.0]), vec![0, 300, 65535]);
    }

    #[test]
    fn write_format_follows_attributes() {
        let mut c = PointCloud::from_world(&[[1.0, 2.0, 3.0]]).unwrap();
        assert_eq!(write_format(&c, false).unwrap().to_u8().unwrap(), 0);
        c.set_rgb(vec![[1, 2, 3]]);
        assert_eq!(write_format(&c, false).unwrap().to_u8().unwrap(), 2);
        c.set_label(vec![40]);
        assert_eq!(write_format(&c, true).unwrap().to_u8().unwrap() & 0x3f, 7);
    }
}
