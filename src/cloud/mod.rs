//! Point clouds at projected-coordinate scale.
//!
//! # Why fixed-point local coordinates
//! Scans arrive in projected coordinates (E ≈ 5·10⁵ m, N ≈ 6.6·10⁶ m). `f32` alone loses ~0.5 m there,
//! and `f64` per coordinate doubles the memory of a 23-million-point bridge. A [`PointCloud`] keeps one
//! `i64` origin and per point three `i32` offsets in units of [`QUANTUM`] = 10 µm:
//! - precision is uniform over the whole cloud (≤ 5 µm rounding, far below the 1.2 mm scanner noise),
//!   unlike `f32` whose step grows with the distance from the origin;
//! - the reach is ±21.4 km around the origin, more than any bridge site;
//! - decimal inputs with up to five decimals (Geomagic / MATLAB exports use four) are stored *exactly*,
//!   so an XYZ → XYZ round trip is lossless, and integer parsing is faster than float parsing;
//! - 12 bytes per point, like `f32`.
//!
//! Algorithms work in metres relative to the origin ([`PointCloud::local`]) with `f64` arithmetic, and
//! only come back to world coordinates ([`PointCloud::world`]) at the edges (export, reports).

pub mod io;
pub mod stats;

use serde::Serialize;

/// A zero-filled vector of `n` values for a reader to fill, with transparent huge pages asked for.
///
/// Readers write hundreds of megabytes into fresh memory; with 4 KiB pages that is one page fault per
/// 4 KiB (30 000 for 10 M points), with 2 MiB pages a handful — 12 % of a 10 M-point ASCII read here.
/// The hint changes nothing but the page size, and is skipped off Linux or for small vectors.
#[allow(unsafe_code)] // libc::madvise, a page-size hint on the vector's own memory
pub fn zeroed<T: Copy + Default>(n: usize) -> Vec<T> {
    let mut v = vec![T::default(); n];
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 1 << 21;
        let bytes = n * std::mem::size_of::<T>();
        let ptr = v.as_mut_ptr() as usize;
        let (start, end) = ((ptr + HUGE - 1) & !(HUGE - 1), (ptr + bytes) & !(HUGE - 1));
        if end > start {
            // SAFETY: the range lies inside the vector's own allocation; MADV_HUGEPAGE only changes how
            // the kernel backs untouched pages, never their contents, and a failure is harmless.
            unsafe { libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE) };
        }
    }
    v
}

/// Metres per local integer unit (10 µm).
pub const QUANTUM: f64 = 1e-5;
/// Local integer units per metre.
pub const QUANTA_PER_METRE: i64 = 100_000;

/// A coordinate expressed in quanta relative to nothing: `metres × 10⁵` as an integer.
pub type Quanta = i64;

/// Converts metres to quanta, rounding to the nearest 10 µm; `None` for non-finite or absurd values.
pub fn metres_to_quanta(m: f64) -> Option<Quanta> {
    let q = (m * QUANTA_PER_METRE as f64).round();
    // 10¹⁴ quanta is 10⁹ m: beyond any projected coordinate, and safely inside i64 and f64's exact range.
    // The ASCII parser's integer path takes at most nine integer digits for the same bound.
    (q.is_finite() && q.abs() < 1.0e14).then_some(q as i64)
}

/// Converts quanta to metres; exact to the last bit f64 can hold.
pub fn quanta_to_metres(q: Quanta) -> f64 {
    q as f64 / QUANTA_PER_METRE as f64
}

/// The frame of a cloud: an origin in quanta, on whole metres so that re-basing clouds is exact and
/// human-readable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frame {
    origin: [Quanta; 3],
}

impl Frame {
    /// A frame whose origin is `world` rounded to whole metres.
    pub fn around(world: [f64; 3]) -> Option<Frame> {
        let mut origin = [0; 3];
        for (o, w) in origin.iter_mut().zip(world) {
            *o = metres_to_quanta(w.round())?;
        }
        Some(Frame { origin })
    }
    /// A frame whose origin is the given quanta rounded to whole metres.
    pub fn around_quanta(q: [Quanta; 3]) -> Frame {
        let r = |v: Quanta| (v as f64 / QUANTA_PER_METRE as f64).round() as i64 * QUANTA_PER_METRE;
        Frame { origin: [r(q[0]), r(q[1]), r(q[2])] }
    }
    /// The origin in quanta (exact; whole metres).
    pub fn origin_quanta(&self) -> [Quanta; 3] {
        self.origin
    }
    /// The origin in metres.
    pub fn origin(&self) -> [f64; 3] {
        self.origin.map(quanta_to_metres)
    }
    /// Local offset of a world point given in quanta, or `None` if it is out of the ±21 km reach.
    #[inline]
    pub fn local_of_quanta(&self, q: [Quanta; 3]) -> Option<[i32; 3]> {
        let x = i32::try_from(q[0] - self.origin[0]).ok()?;
        let y = i32::try_from(q[1] - self.origin[1]).ok()?;
        let z = i32::try_from(q[2] - self.origin[2]).ok()?;
        Some([x, y, z])
    }
    /// Local offset of a world point in metres (rounded to 10 µm), or `None` if non-finite or out of reach.
    #[inline]
    pub fn local_of_world(&self, w: [f64; 3]) -> Option<[i32; 3]> {
        self.local_of_quanta([metres_to_quanta(w[0])?, metres_to_quanta(w[1])?, metres_to_quanta(w[2])?])
    }
}

/// Reach of a frame, for error messages.
pub const REACH_METRES: f64 = i32::MAX as f64 * QUANTUM;

/// A named per-point scalar field (extra PLY properties, extra text columns, deviations…).
#[derive(Debug, Clone, PartialEq)]
pub struct Scalar {
    /// Field name as in the source file (a PLY property, a column header) or as a stage named it.
    pub name: String,
    /// One value per point of the cloud, in the field's own unit.
    pub values: Vec<f32>,
}

/// Points in one frame, with optional per-point attributes.
///
/// Attribute vectors, when present, always have one entry per point: the fields are private and
/// every mutator keeps them in step.
#[derive(Debug, Clone, PartialEq)]
pub struct PointCloud {
    frame: Frame,
    xyz: Vec<[i32; 3]>,
    intensity: Option<Vec<f32>>,
    rgb: Option<Vec<[u16; 3]>>,
    label: Option<Vec<u8>>,
    scalars: Vec<Scalar>,
}

/// Which optional attributes a cloud carries.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct AttributeSet {
    /// The cloud has an intensity per point.
    pub intensity: bool,
    /// The cloud has a colour per point.
    pub rgb: bool,
    /// The cloud has a class label per point.
    pub label: bool,
    /// Names of the named scalar fields, in their order.
    pub scalars: Vec<String>,
}

/// An axis-aligned box in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Bounds {
    /// Smallest E, N, H, m.
    pub min: [f64; 3],
    /// Largest E, N, H, m.
    pub max: [f64; 3],
}

impl Bounds {
    /// Extent along E, N, H, m.
    pub fn size(&self) -> [f64; 3] {
        [self.max[0] - self.min[0], self.max[1] - self.min[1], self.max[2] - self.min[2]]
    }
}

impl PointCloud {
    /// A cloud from local offsets in a frame.
    pub fn new(frame: Frame, xyz: Vec<[i32; 3]>) -> Self {
        PointCloud { frame, xyz, intensity: None, rgb: None, label: None, scalars: Vec::new() }
    }

    /// An empty cloud in a frame.
    pub fn empty(frame: Frame) -> Self {
        Self::new(frame, Vec::new())
    }

    /// A cloud from world coordinates in metres (origin at the first point, rounded to whole metres).
    /// Returns the index of the first point that is non-finite or out of the frame's reach as the error.
    pub fn from_world(points: &[[f64; 3]]) -> std::result::Result<Self, usize> {
        let frame = match points.first() {
            Some(p) => Frame::around(*p).ok_or(0usize)?,
            None => Frame { origin: [0; 3] },
        };
        let xyz = points
            .iter()
            .enumerate()
            .map(|(i, p)| frame.local_of_world(*p).ok_or(i))
            .collect::<std::result::Result<Vec<_>, usize>>()?;
        Ok(Self::new(frame, xyz))
    }

    /// The frame the local offsets are relative to.
    pub fn frame(&self) -> Frame {
        self.frame
    }
    /// Number of points.
    pub fn len(&self) -> usize {
        self.xyz.len()
    }
    /// Whether the cloud has no points.
    pub fn is_empty(&self) -> bool {
        self.xyz.is_empty()
    }
    /// Raw local offsets in quanta.
    pub fn raw(&self) -> &[[i32; 3]] {
        &self.xyz
    }
    /// Point `i` in metres relative to the frame origin.
    #[inline]
    pub fn local(&self, i: usize) -> [f64; 3] {
        self.xyz[i].map(|v| v as f64 * QUANTUM)
    }
    /// Point `i` in world coordinates (metres).
    #[inline]
    pub fn world(&self, i: usize) -> [f64; 3] {
        let p = self.world_quanta(i);
        p.map(quanta_to_metres)
    }
    /// Point `i` in world coordinates, in quanta (exact).
    #[inline]
    pub fn world_quanta(&self, i: usize) -> [Quanta; 3] {
        let l = self.xyz[i];
        let o = self.frame.origin;
        [o[0] + l[0] as i64, o[1] + l[1] as i64, o[2] + l[2] as i64]
    }
    /// All points as `f32` metres relative to the origin, for k-d trees and other tools that want floats.
    pub fn local_f32(&self) -> Vec<[f32; 3]> {
        self.xyz.iter().map(|p| p.map(|v| (v as f64 * QUANTUM) as f32)).collect()
    }

    /// Intensity per point in the source's own scale (raw LAS counts, Leica −2048…2047, …); `None` when
    /// the source had none.
    pub fn intensity(&self) -> Option<&[f32]> {
        self.intensity.as_deref()
    }
    /// Colour per point, 16 bit per channel; `None` when the source had none.
    pub fn rgb(&self) -> Option<&[[u16; 3]]> {
        self.rgb.as_deref()
    }
    /// Class label per point (LAS classification codes); `None` when unlabelled.
    pub fn label(&self) -> Option<&[u8]> {
        self.label.as_deref()
    }
    /// The named scalar fields.
    pub fn scalars(&self) -> &[Scalar] {
        &self.scalars
    }
    /// The values of the scalar field `name`, if the cloud has one.
    pub fn scalar(&self, name: &str) -> Option<&[f32]> {
        self.scalars.iter().find(|s| s.name == name).map(|s| s.values.as_slice())
    }

    /// Sets the intensity. Panics if the length differs from the point count (a programming error).
    pub fn set_intensity(&mut self, v: Vec<f32>) {
        assert_eq!(v.len(), self.len(), "intensity length");
        self.intensity = Some(v);
    }
    /// Sets the colours (16 bit per channel, as LAS stores them; 8-bit sources are scaled by 257).
    pub fn set_rgb(&mut self, v: Vec<[u16; 3]>) {
        assert_eq!(v.len(), self.len(), "rgb length");
        self.rgb = Some(v);
    }
    /// Sets the per-point class label (LAS classification codes).
    pub fn set_label(&mut self, v: Vec<u8>) {
        assert_eq!(v.len(), self.len(), "label length");
        self.label = Some(v);
    }
    /// Adds or replaces a named scalar field.
    pub fn set_scalar(&mut self, name: impl Into<String>, values: Vec<f32>) {
        assert_eq!(values.len(), self.len(), "scalar length");
        let name = name.into();
        match self.scalars.iter_mut().find(|s| s.name == name) {
            Some(s) => s.values = values,
            None => self.scalars.push(Scalar { name, values }),
        }
    }

    /// Adds or replaces many named scalar fields (a later one wins over an earlier one of the same name),
    /// in time linear in their number, where one [`set_scalar`](Self::set_scalar) per field would search
    /// the fields so far each time.
    pub fn set_scalars(&mut self, fields: impl IntoIterator<Item = Scalar>) {
        let mut index: std::collections::HashMap<String, usize> =
            self.scalars.iter().enumerate().map(|(i, s)| (s.name.clone(), i)).collect();
        for f in fields {
            assert_eq!(f.values.len(), self.len(), "scalar length");
            match index.get(&f.name) {
                Some(&i) => self.scalars[i].values = f.values,
                None => {
                    index.insert(f.name.clone(), self.scalars.len());
                    self.scalars.push(f);
                }
            }
        }
    }

    /// Which optional attributes the cloud carries.
    pub fn attributes(&self) -> AttributeSet {
        AttributeSet {
            intensity: self.intensity.is_some(),
            rgb: self.rgb.is_some(),
            label: self.label.is_some(),
            scalars: self.scalars.iter().map(|s| s.name.clone()).collect(),
        }
    }

    /// World bounding box, or `None` for an empty cloud.
    pub fn bounds(&self) -> Option<Bounds> {
        let first = *self.xyz.first()?;
        let (lo, hi) = self.xyz.iter().fold((first, first), |(mut lo, mut hi), p| {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
            (lo, hi)
        });
        let o = self.frame.origin;
        let w = |l: [i32; 3]| [0, 1, 2].map(|k| quanta_to_metres(o[k] + l[k] as i64));
        Some(Bounds { min: w(lo), max: w(hi) })
    }

    /// Appends `other`, re-based into this cloud's frame. Attributes present in only one of the two are
    /// filled with zeros for the other's points (a merged scan where one station lacks colour stays usable).
    /// Fails with the index of the first point of `other` that falls out of this frame's reach.
    pub fn append(&mut self, other: &PointCloud) -> std::result::Result<(), usize> {
        let n0 = self.len();
        let n1 = other.len();
        let mut moved = Vec::with_capacity(n1);
        for i in 0..n1 {
            moved.push(self.frame.local_of_quanta(other.world_quanta(i)).ok_or(i)?);
        }
        self.xyz.extend(moved);
        merge_attr(&mut self.intensity, other.intensity.as_deref(), n0, n1, 0.0);
        merge_attr(&mut self.rgb, other.rgb.as_deref(), n0, n1, [0; 3]);
        merge_attr(&mut self.label, other.label.as_deref(), n0, n1, 0);
        for s in &mut self.scalars {
            match other.scalar(&s.name) {
                Some(v) => s.values.extend_from_slice(v),
                None => s.values.resize(n0 + n1, 0.0),
            }
        }
        for s in &other.scalars {
            if self.scalar(&s.name).is_none() {
                let mut values = vec![0.0; n0];
                values.extend_from_slice(&s.values);
                self.scalars.push(Scalar { name: s.name.clone(), values });
            }
        }
        Ok(())
    }

    /// The same points' attributes with new coordinates (one per point) in `frame`: a rigidly moved copy.
    pub fn with_coordinates(&self, frame: Frame, xyz: Vec<[i32; 3]>) -> PointCloud {
        assert_eq!(xyz.len(), self.len(), "coordinate count");
        PointCloud {
            frame,
            xyz,
            intensity: self.intensity.clone(),
            rgb: self.rgb.clone(),
            label: self.label.clone(),
            scalars: self.scalars.clone(),
        }
    }

    /// A new cloud with the points whose index `keep` returns true for, attributes carried along.
    pub fn filter(&self, keep: impl Fn(usize) -> bool) -> PointCloud {
        let idx: Vec<usize> = (0..self.len()).filter(|&i| keep(i)).collect();
        self.select(&idx)
    }

    /// A new cloud with the given points, in the given order.
    pub fn select(&self, idx: &[usize]) -> PointCloud {
        fn pick<T: Copy>(v: &[T], idx: &[usize]) -> Vec<T> {
            idx.iter().map(|&i| v[i]).collect()
        }
        PointCloud {
            frame: self.frame,
            xyz: pick(&self.xyz, idx),
            intensity: self.intensity.as_deref().map(|v| pick(v, idx)),
            rgb: self.rgb.as_deref().map(|v| pick(v, idx)),
            label: self.label.as_deref().map(|v| pick(v, idx)),
            scalars: self
                .scalars
                .iter()
                .map(|s| Scalar { name: s.name.clone(), values: pick(&s.values, idx) })
                .collect(),
        }
    }
}

fn merge_attr<T: Copy>(mine: &mut Option<Vec<T>>, theirs: Option<&[T]>, n0: usize, n1: usize, zero: T) {
    match (mine.as_mut(), theirs) {
        (Some(m), Some(t)) => m.extend_from_slice(t),
        (Some(m), None) => m.resize(n0 + n1, zero),
        (None, Some(t)) => {
            let mut m = vec![zero; n0];
            m.extend_from_slice(t);
            *mine = Some(m);
        }
        (None, None) => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projected_coordinates_survive_to_10_micrometres() {
        let pts = [[512345.6789, 6612345.6789, 250.1234], [512400.12345, 6612290.98765, 180.5]];
        let c = PointCloud::from_world(&pts).unwrap();
        for (i, p) in pts.iter().enumerate() {
            let w = c.world(i);
            for k in 0..3 {
                assert!((w[k] - p[k]).abs() < 5.1e-6, "axis {k}: {} vs {}", w[k], p[k]);
            }
        }
        // Decimal values with ≤ 5 decimals are exact.
        assert_eq!(c.world(0), pts[0]);
    }

    #[test]
    fn out_of_reach_points_are_refused() {
        let pts = [[500000.0, 6600000.0, 0.0], [500000.0 + 30_000.0, 6600000.0, 0.0]];
        assert_eq!(PointCloud::from_world(&pts), Err(1));
        assert_eq!(PointCloud::from_world(&[[f64::NAN, 0.0, 0.0]]), Err(0));
    }

    #[test]
    fn append_rebases_and_fills_missing_attributes() {
        let mut a = PointCloud::from_world(&[[500000.5, 6600000.25, 10.0]]).unwrap();
        let mut b = PointCloud::from_world(&[[500100.75, 6600200.5, 12.0]]).unwrap();
        b.set_intensity(vec![0.5]);
        a.append(&b).unwrap();
        assert_eq!(a.world(1), [500100.75, 6600200.5, 12.0]);
        assert_eq!(a.intensity(), Some(&[0.0, 0.5][..]));
        let bb = a.bounds().unwrap();
        assert_eq!(bb.min, [500000.5, 6600000.25, 10.0]);
        assert_eq!(bb.max, [500100.75, 6600200.5, 12.0]);
    }
}
