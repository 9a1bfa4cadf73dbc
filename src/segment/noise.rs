//! Isolated points (scattered outliers, mixed pixels strung along a ray between two surfaces): points
//! whose voxel and its 26 neighbours hold fewer than a handful of points.
//!
//! A surface sampled at spacing s puts about (3v/s)² points in a 3×3×3 block of voxels of edge v, a
//! return hanging in the air almost none; counting in a hash of voxels is linear in the point count and
//! needs no k-d tree, which matters at 10⁷ points.

use rayon::prelude::*;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// A multiply-xor hasher for packed voxel keys (SipHash is several times slower and needs no
/// protection from adversarial keys here).
#[derive(Default)]
struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x100_0000_01B3);
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (v ^ (v >> 29)).wrapping_mul(0xBF58_476D_1CE4_E5B9) ^ (v >> 32);
    }
}

type VoxelMap = HashMap<u64, u32, BuildHasherDefault<KeyHasher>>;

fn key(i: i64, j: i64, k: i64) -> u64 {
    const M: i64 = (1 << 21) - 1;
    (((i & M) as u64) << 42) | (((j & M) as u64) << 21) | ((k & M) as u64)
}

/// `true` for every point of `idx` that is isolated at voxel edge `voxel`.
pub fn isolated(xyz: &[[f64; 3]], idx: &[u32], voxel: f64, min_neighbours: u32) -> Vec<bool> {
    let vox = |p: &[f64; 3]| [0, 1, 2].map(|k| (p[k] / voxel).floor() as i64);
    let keys: Vec<[i64; 3]> = idx.par_iter().map(|&i| vox(&xyz[i as usize])).collect();
    let mut map = VoxelMap::default();
    for v in &keys {
        *map.entry(key(v[0], v[1], v[2])).or_default() += 1;
    }
    keys.par_iter()
        .map(|v| {
            let mut n = 0u32;
            for di in -1..=1 {
                for dj in -1..=1 {
                    for dk in -1..=1 {
                        n += map.get(&key(v[0] + di, v[1] + dj, v[2] + dk)).copied().unwrap_or(0);
                    }
                }
            }
            n < min_neighbours
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lone_point_is_isolated_and_a_plane_is_not() {
        let mut xyz: Vec<[f64; 3]> = (0..400).map(|k| [(k % 20) as f64 * 0.05, (k / 20) as f64 * 0.05, 0.0]).collect();
        xyz.push([0.5, 0.5, 3.0]);
        let idx: Vec<u32> = (0..xyz.len() as u32).collect();
        let iso = isolated(&xyz, &idx, 0.25, 4);
        assert!(iso[400]);
        assert_eq!(iso.iter().filter(|&&b| b).count(), 1);
    }
}
