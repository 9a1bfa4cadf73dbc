//! IFC GlobalIds: deterministic UUIDv5 from stable keys, compressed to IFC's 22-character base64.
//!
//! The same input must give the same file byte for byte (ifc-notes §2), so no GlobalId is random: each
//! is the UUIDv5 of the project name and a key naming the object ("girder_segment_3", "girder_segment_3/
//! pset/Pset_BeamCommon"), in an asbuilt namespace. The compression is IfcOpenShell's `guid.compress`: the
//! 128 bits big-endian as one 2-bit and twenty-one 6-bit digits of `0-9A-Za-z_$`.

use uuid::Uuid;

const ALPHABET: &[u8; 64] = b"0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz_$";

/// The namespace of asbuilt's GlobalIds (itself a UUIDv5 of a URL, so it is reproducible from this doc).
pub fn namespace() -> Uuid {
    Uuid::new_v5(&Uuid::NAMESPACE_URL, b"https://asbuilt.invalid/ifc/globalid")
}

/// 22-character IFC GlobalId of a UUID.
pub fn compress(u: Uuid) -> String {
    let n = u.as_u128();
    (0..22).rev().map(|i| ALPHABET[((n >> (6 * i)) & 63) as usize] as char).collect()
}

/// The UUID of a 22-character IFC GlobalId; `None` when it is not one.
pub fn decompress(s: &str) -> Option<Uuid> {
    if s.len() != 22 {
        return None;
    }
    let mut n: u128 = 0;
    for (i, c) in s.bytes().enumerate() {
        let v = ALPHABET.iter().position(|&a| a == c)? as u128;
        if i == 0 && v > 3 {
            return None;
        }
        n = (n << 6) | v;
    }
    Some(Uuid::from_u128(n))
}

/// The GlobalId of the object `key` in project `project`.
pub fn derive(project: &str, key: &str) -> String {
    let name = format!("{project}\u{0}{key}");
    compress(Uuid::new_v5(&namespace(), name.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_ifcopenshell_compress() {
        // Expected values from ifcopenshell.guid.compress (IfcOpenShell 0.9.0).
        let cases = [
            ("00000000-0000-0000-0000-000000000000", "0000000000000000000000"),
            ("ffffffff-ffff-ffff-ffff-ffffffffffff", "3$$$$$$$$$$$$$$$$$$$$$"),
            ("3f2504e0-4f89-11d3-9a0c-0305e82c3301", "0$9GJWJuaHqveC0mNeB3C1"),
            ("4cd605e7-afa2-5360-b5b9-c5e9fb5c76f4", "1CrWNdhw9JOBMvnUdxN7Rq"),
        ];
        for (u, g) in cases {
            let u = Uuid::parse_str(u).unwrap();
            assert_eq!(compress(u), g);
            assert_eq!(decompress(g), Some(u));
        }
        assert_eq!(Uuid::new_v5(&Uuid::NAMESPACE_URL, b"x").to_string(), "4cd605e7-afa2-5360-b5b9-c5e9fb5c76f4");
    }

    #[test]
    fn derived_ids_are_stable_and_distinct() {
        let a = derive("Bridge", "pier_1");
        assert_eq!(a, derive("Bridge", "pier_1"));
        assert_ne!(a, derive("Bridge", "pier_2"));
        assert_ne!(a, derive("Other bridge", "pier_1"));
        assert_eq!(a.len(), 22);
        assert!(matches!(a.as_bytes()[0], b'0'..=b'3'));
        assert_eq!(decompress("4000000000000000000000"), None);
        assert_eq!(decompress("000000000000000000000"), None);
        assert_eq!(decompress("000000000000000000000-"), None);
    }
}
