//! LAS 1.4 Extra Bytes: named per-point values after the standard fields of every point record, described
//! by the Extra Bytes VLR (user id `LASF_Spec`, record id 4, one 192-byte descriptor per field).
//!
//! The `las` crate (0.11) carries the bytes (`Format::extra_bytes`, raw VLRs) but does not interpret
//! them, so the descriptors and the values are coded here. Written: every scalar field of the cloud as
//! data type 9 (`float`, f32 like the cloud stores it, NaN kept), named without CloudCompare's PLY prefix
//! `scalar_` (its LAS exporter writes a field called "deviation" where its PLY exporter writes
//! "scalar_deviation"). Read: the scalar data types 1–10 with their scale and offset, as f32; the
//! deprecated array types and undocumented bytes are skipped.

use crate::cloud::PointCloud;

/// User id and record id of the Extra Bytes VLR.
pub const USER_ID: &str = "LASF_Spec";
pub const RECORD_ID: u16 = 4;
/// Bytes of one descriptor.
pub const DESCRIPTOR: usize = 192;
/// Longest field name.
const NAME_LEN: usize = 32;
/// The data type written (`float`).
const FLOAT: u8 = 9;

/// One extra-bytes field: where in the record and how to read it.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    pub name: String,
    pub data_type: u8,
    /// Byte offset within the point record.
    pub offset: usize,
    pub scale: f64,
    pub add: f64,
}

/// Bytes of a value of data type `t` (scalar types 1–10), or of the undocumented bytes (type 0).
fn size(t: u8, options: u8) -> Option<usize> {
    match t {
        0 => Some(usize::from(options)),
        1 | 2 => Some(1),
        3 | 4 => Some(2),
        5 | 6 | 9 => Some(4),
        7 | 8 | 10 => Some(8),
        11..=30 => Some(usize::from((t - 1) / 10 + 1) * [1, 1, 2, 2, 4, 4, 8, 8, 4, 8][usize::from((t - 11) % 10)]),
        _ => None,
    }
}

/// The name a scalar field is written under.
pub fn las_name(name: &str) -> &str {
    let short = name.strip_prefix("scalar_").filter(|s| !s.is_empty()).unwrap_or(name);
    let mut end = short.len().min(NAME_LEN);
    while !short.is_char_boundary(end) {
        end -= 1;
    }
    &short[..end]
}

/// The Extra Bytes VLR describing every scalar field of `cloud` as f32; `None` without scalars.
pub fn vlr(cloud: &PointCloud) -> Option<las::Vlr> {
    if cloud.scalars().is_empty() {
        return None;
    }
    let mut data = Vec::with_capacity(cloud.scalars().len() * DESCRIPTOR);
    for s in cloud.scalars() {
        let mut d = [0u8; DESCRIPTOR];
        d[2] = FLOAT;
        let name = las_name(&s.name).as_bytes();
        d[4..4 + name.len()].copy_from_slice(name);
        let description = b"written by asbuilt";
        d[160..160 + description.len()].copy_from_slice(description);
        data.extend_from_slice(&d);
    }
    Some(las::Vlr { user_id: USER_ID.into(), record_id: RECORD_ID, description: "Extra Bytes".into(), data })
}

/// Bytes each record carries after its standard fields for the scalars of `cloud`.
pub fn record_bytes(cloud: &PointCloud) -> u16 {
    (cloud.scalars().len() * 4) as u16
}

/// Writes the scalars of point `i` into `r[at..]` (f32 little endian, in field order).
pub fn encode(cloud: &PointCloud, i: usize, r: &mut [u8], at: usize) {
    for (k, s) in cloud.scalars().iter().enumerate() {
        r[at + 4 * k..at + 4 * k + 4].copy_from_slice(&s.values[i].to_le_bytes());
    }
}

fn f64_at(d: &[u8], at: usize) -> f64 {
    f64::from_le_bytes(word8(&d[at..]))
}

/// The first 8 bytes of `b` (which indexing checks, as for the shorter fields).
fn word8(b: &[u8]) -> [u8; 8] {
    std::array::from_fn(|i| b[i])
}

/// The readable fields of the Extra Bytes VLR among `vlrs`, placed after `base` bytes of standard fields;
/// the error says why the descriptors do not fit records of `stride` bytes.
pub fn fields<'a>(
    vlrs: impl IntoIterator<Item = &'a las::Vlr>,
    base: usize,
    stride: usize,
) -> Result<Vec<Field>, String> {
    let Some(v) = vlrs.into_iter().find(|v| v.user_id == USER_ID && v.record_id == RECORD_ID) else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    let mut offset = base;
    for (k, d) in v.data.chunks(DESCRIPTOR).enumerate() {
        if d.len() < DESCRIPTOR {
            return Err(format!("extra bytes descriptor {k} is {} bytes, not {DESCRIPTOR}", d.len()));
        }
        let (t, options) = (d[2], d[3]);
        let n = size(t, options).ok_or_else(|| format!("extra bytes descriptor {k} has the unknown data type {t}"))?;
        if offset + n > stride {
            return Err(format!("extra bytes field {k} runs past the {stride}-byte point record"));
        }
        if (1..=10).contains(&t) {
            let name_bytes = &d[4..4 + NAME_LEN];
            let end = name_bytes.iter().position(|&b| b == 0).unwrap_or(NAME_LEN);
            let name = String::from_utf8_lossy(&name_bytes[..end]).into_owned();
            let scale = if options & 8 != 0 { f64_at(d, 112) } else { 1.0 };
            let add = if options & 16 != 0 { f64_at(d, 136) } else { 0.0 };
            let name = if name.is_empty() { format!("extra_{k}") } else { name };
            out.push(Field { name, data_type: t, offset, scale, add });
        }
        offset += n;
    }
    Ok(out)
}

impl Field {
    /// The value of this field in record `r`.
    pub fn value(&self, r: &[u8]) -> f32 {
        let b = &r[self.offset..];
        let raw = match self.data_type {
            1 => f64::from(b[0]),
            2 => f64::from(b[0] as i8),
            3 => f64::from(u16::from_le_bytes([b[0], b[1]])),
            4 => f64::from(i16::from_le_bytes([b[0], b[1]])),
            5 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            6 => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            7 => u64::from_le_bytes(word8(b)) as f64,
            8 => i64::from_le_bytes(word8(b)) as f64,
            9 => {
                let v = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
                if self.scale == 1.0 && self.add == 0.0 {
                    return v; // bit for bit, NaN included
                }
                f64::from(v)
            }
            _ => f64_at(b, 0),
        };
        (raw * self.scale + self.add) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_drop_the_ply_prefix_and_fit_32_bytes() {
        assert_eq!(las_name("scalar_deviation"), "deviation");
        assert_eq!(las_name("deviation"), "deviation");
        assert_eq!(las_name("scalar_"), "scalar_");
        assert_eq!(las_name(&"ø".repeat(20)).len(), 32);
    }

    #[test]
    fn descriptors_place_fields_after_each_other_and_skip_unknown_bytes() {
        let mut data = Vec::new();
        for (t, options, name) in [(0u8, 3u8, ""), (4, 8 | 16, "h"), (9, 0, "d")] {
            let mut d = [0u8; DESCRIPTOR];
            d[2] = t;
            d[3] = options;
            d[4..4 + name.len()].copy_from_slice(name.as_bytes());
            d[112..120].copy_from_slice(&0.01f64.to_le_bytes());
            d[136..144].copy_from_slice(&100.0f64.to_le_bytes());
            data.extend_from_slice(&d);
        }
        let v = las::Vlr { user_id: USER_ID.into(), record_id: RECORD_ID, description: String::new(), data };
        let f = fields([&v], 20, 29).unwrap();
        assert_eq!(f.iter().map(|f| (f.name.as_str(), f.offset)).collect::<Vec<_>>(), [("h", 23), ("d", 25)]);
        let mut r = vec![0u8; 29];
        r[23..25].copy_from_slice(&(-250i16).to_le_bytes());
        r[25..29].copy_from_slice(&1.5f32.to_le_bytes());
        assert_eq!((f[0].value(&r), f[1].value(&r)), (97.5, 1.5));
        assert!(fields([&v], 20, 28).unwrap_err().contains("runs past"));
    }
}
