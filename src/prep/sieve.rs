//! The innermost loop of the whole-cloud k-NN ([`super::knn::Grid`]): the squared distances from one
//! query to a run of integer points, keeping those within a threshold.
//!
//! It runs about 150 times per point of a cloud (10 M points: 1.5 billion distances), so it is worth
//! its own module: a portable scalar loop with no branch to mispredict, and an AVX-512 kernel that does
//! 8 points per step, chosen at run time when the CPU has AVX-512F. Both give the same output exactly
//! (integer arithmetic; tested against each other).

/// Writes to the front of `out`, in order, the squared distances (in squared coordinate units) from `q`
/// to those of `pts` within `worst` (inclusive); how many. Coordinates are non-negative and below 2³¹,
/// as in the grid. Panics if `out` is shorter than `pts`.
#[inline]
#[allow(unsafe_code)] // the AVX-512 kernel's call, behind its feature check
pub fn sieve(pts: &[[i32; 3]], q: [i32; 3], worst: u64, out: &mut [u64]) -> usize {
    assert!(out.len() >= pts.len(), "sieve: {} slots for {} points", out.len(), pts.len());
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: the CPU has AVX-512F (checked just above), and `out` has room for every point.
        return unsafe { avx512::sieve(pts, q, worst, out) };
    }
    scalar(pts, q, worst, out)
}

/// Every distance is written and kept by advancing the end: no branch on the threshold.
fn scalar(pts: &[[i32; 3]], q: [i32; 3], worst: u64, out: &mut [u64]) -> usize {
    let mut m = 0;
    for p in pts {
        let d: u64 = (0..3).map(|a| (p[a] as i64 - q[a] as i64).pow(2) as u64).sum();
        out[m] = d;
        m += (d <= worst) as usize;
    }
    m
}

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)] // intrinsics and masked loads/stores through raw pointers: the kernel's substance
mod avx512 {
    use std::arch::x86_64::*;

    /// [`super::scalar`] 8 points at a time: the 24 coordinates of 8 points (two masked loads, so the
    /// tail reads nothing past the slice) are split into x, y, z by permutes, widened to 64 bits, and
    /// the squares taken by a signed 32 × 32 → 64-bit multiply (a difference of two coordinates in
    /// [0, 2³¹) fits 32 bits signed; three squares below 2⁶² sum below 2⁶⁴). The lanes within `worst`
    /// are stored compressed.
    ///
    /// # Safety
    /// The CPU must support AVX-512F, and `out.len() >= pts.len()`.
    #[target_feature(enable = "avx512f")]
    pub unsafe fn sieve(pts: &[[i32; 3]], q: [i32; 3], worst: u64, out: &mut [u64]) -> usize {
        let n = pts.len();
        let base = pts.as_ptr() as *const i32;
        let [qx, qy, qz] = q.map(|v| _mm512_set1_epi64(v as i64));
        let w = _mm512_set1_epi64(worst as i64);
        let ix = _mm512_setr_epi32(0, 3, 6, 9, 12, 15, 18, 21, 0, 0, 0, 0, 0, 0, 0, 0);
        let iy = _mm512_setr_epi32(1, 4, 7, 10, 13, 16, 19, 22, 0, 0, 0, 0, 0, 0, 0, 0);
        let iz = _mm512_setr_epi32(2, 5, 8, 11, 14, 17, 20, 23, 0, 0, 0, 0, 0, 0, 0, 0);
        let mut m = 0usize;
        let mut i = 0usize;
        while i < n {
            let left = (n - i).min(8);
            let words = 3 * left;
            let lo_mask: __mmask16 = if words >= 16 { 0xffff } else { (1u16 << words) - 1 };
            let hi_mask: __mmask16 = if words > 16 { (1u16 << (words - 16)) - 1 } else { 0 };
            // SAFETY: masked-off lanes are neither read nor faulted on; the unmasked ones lie inside
            // `pts` (3 words per point, `left` points from point i). The second address may lie past
            // the slice when its mask is empty, hence `wrapping_add`.
            let (a, b) = unsafe {
                let p = base.add(3 * i);
                (_mm512_maskz_loadu_epi32(lo_mask, p), _mm512_maskz_loadu_epi32(hi_mask, p.wrapping_add(16)))
            };
            let axis = |idx: __m512i, qa: __m512i| {
                let v = _mm512_cvtepi32_epi64(_mm512_castsi512_si256(_mm512_permutex2var_epi32(a, idx, b)));
                let d = _mm512_sub_epi64(v, qa);
                _mm512_mul_epi32(d, d)
            };
            let d = _mm512_add_epi64(_mm512_add_epi64(axis(ix, qx), axis(iy, qy)), axis(iz, qz));
            let lanes: __mmask8 = if left == 8 { 0xff } else { (1u8 << left) - 1 };
            let keep = _mm512_mask_cmple_epu64_mask(lanes, d, w);
            // SAFETY: at most `left` lanes are stored at `m`, and m + left ≤ i + left ≤ n ≤ out.len().
            unsafe { _mm512_mask_compressstoreu_epi64(out.as_mut_ptr().add(m) as *mut _, keep, d) };
            m += keep.count_ones() as usize;
            i += 8;
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every run length up to 40 (all tails), coordinates at both ends of the range, thresholds at,
    /// below and above actual distances (ties kept): the dispatched kernel equals the scalar loop and
    /// the definition.
    #[test]
    fn sieve_equals_the_scalar_loop_on_every_tail_and_extreme() {
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        let top = i32::MAX;
        for n in 0..=40usize {
            let pts: Vec<[i32; 3]> = (0..n)
                .map(|_| {
                    [0; 3].map(|_| match next() % 4 {
                        0 => 0,
                        1 => top,
                        _ => (next() % 2000) as i32,
                    })
                })
                .collect();
            for q in [[0, 0, 0], [top, top, top], [1000, 1000, 1000], [0, top, 5]] {
                let all: Vec<u64> =
                    pts.iter().map(|p| (0..3).map(|a| (p[a] as i64 - q[a] as i64).pow(2) as u64).sum()).collect();
                let mut worsts = vec![0, u64::MAX, 1_000_000];
                worsts.extend(all.iter().take(3).copied());
                for worst in worsts {
                    let (mut a, mut b) = (vec![0; n], vec![0; n]);
                    let (ma, mb) = (sieve(&pts, q, worst, &mut a), scalar(&pts, q, worst, &mut b));
                    let want: Vec<u64> = all.iter().copied().filter(|&d| d <= worst).collect();
                    assert_eq!((&a[..ma], &b[..mb]), (&want[..], &want[..]), "n = {n}, q = {q:?}, worst = {worst}");
                }
            }
        }
    }
}
