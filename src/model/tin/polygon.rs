//! The best triangulation of the hole a vertex leaves: the polygon of its neighbours, triangulated by
//! dynamic programming (every triangulation of a polygon splits it at one triangle on its first edge, so
//! the best of them is found exactly, in O(n³) for the handful of neighbours a TIN vertex has).

use super::measure::plan_area2;

/// Where plan segments p–q and r–s cross or touch away from their shared ends.
fn segments_meet(p: [f64; 3], q: [f64; 3], r: [f64; 3], s: [f64; 3]) -> bool {
    let side = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| plan_area2(a, b, c);
    let (d1, d2) = (side(p, q, r), side(p, q, s));
    let (d3, d4) = (side(r, s, p), side(r, s, q));
    (d1 * d2 < 0.0) && (d3 * d4 < 0.0)
}

/// Whether triangle (i, k, j) of polygon `ring` (plan points, counter-clockwise) lies inside it: counter-
/// clockwise, no other polygon vertex inside or on it, and no polygon edge crossing its edges.
fn fits(ring: &[[f64; 3]], i: usize, k: usize, j: usize) -> bool {
    let (a, b, c) = (ring[i], ring[k], ring[j]);
    let d = plan_area2(a, b, c);
    if !(d > 0.0) {
        return false;
    }
    let n = ring.len();
    let inside = |q: [f64; 3]| plan_area2(q, b, c) >= 0.0 && plan_area2(a, q, c) >= 0.0 && plan_area2(a, b, q) >= 0.0;
    if (0..n).filter(|&m| m != i && m != k && m != j).any(|m| inside(ring[m])) {
        return false;
    }
    let sides = [(a, b), (b, c), (c, a)];
    !(0..n).any(|m| {
        let (r, s) = (ring[m], ring[(m + 1) % n]);
        sides.iter().any(|&(p, q)| segments_meet(p, q, r, s))
    })
}

/// The triangulation of polygon `ring` (vertex ids, counter-clockwise in plan at `at`) whose worst
/// triangle scores best, with that score; `score` is `None` for a triangle that may not be used. `None`
/// when no triangulation uses only allowed triangles.
pub(super) fn best_triangulation(
    ring: &[u32],
    at: impl Fn(u32) -> [f64; 3],
    score: impl Fn([u32; 3]) -> Option<f64>,
) -> Option<(f64, Vec<[u32; 3]>)> {
    let n = ring.len();
    if n < 3 {
        return None;
    }
    let pts: Vec<[f64; 3]> = ring.iter().map(|&i| at(i)).collect();
    // best[i][j]: the best worst score of the sub-polygon ring[i..=j] closed by j → i, and its split.
    let mut best = vec![vec![None::<(f64, usize)>; n]; n];
    for gap in 2..n {
        for i in 0..n - gap {
            let j = i + gap;
            for k in i + 1..j {
                let side = |x: usize, y: usize| if y == x + 1 { Some(f64::INFINITY) } else { best[x][y].map(|b| b.0) };
                let (Some(l), Some(r)) = (side(i, k), side(k, j)) else { continue };
                if !fits(&pts, i, k, j) {
                    continue;
                }
                let Some(s) = score([ring[i], ring[k], ring[j]]) else { continue };
                let worst = s.min(l).min(r);
                if best[i][j].is_none_or(|b| worst > b.0) {
                    best[i][j] = Some((worst, k));
                }
            }
        }
    }
    let (worst, _) = best[0][n - 1]?;
    let mut out = Vec::with_capacity(n - 2);
    let mut stack = vec![(0, n - 1)];
    while let Some((i, j)) = stack.pop() {
        if j <= i + 1 {
            continue;
        }
        let (_, k) = best[i][j]?;
        out.push([ring[i], ring[k], ring[j]]);
        stack.push((i, k));
        stack.push((k, j));
    }
    Some((worst, out))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_is_split_along_the_diagonal_that_scores_best() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        // Prefer triangles holding vertex 1.
        let (worst, tris) =
            best_triangulation(&[0, 1, 2, 3], |i| p[i as usize], |t| Some(if t.contains(&1) { 2.0 } else { 1.0 }))
                .unwrap();
        assert_eq!(worst, 2.0);
        assert_eq!(tris.len(), 2);
        assert!(tris.iter().all(|t| t.contains(&1)));
    }

    #[test]
    fn a_reflex_corner_is_not_bridged() {
        // An arrow head: vertex 2 is reflex, so the diagonal 1–3 would leave the polygon.
        let p = [[0.0, 0.0, 0.0], [2.0, -1.0, 0.0], [1.0, 0.0, 0.0], [2.0, 1.0, 0.0]];
        let (_, tris) = best_triangulation(&[0, 1, 2, 3], |i| p[i as usize], |_| Some(1.0)).unwrap();
        assert!(tris.iter().all(|t| t.contains(&0) && t.contains(&2)), "{tris:?}");
        assert!(best_triangulation(&[0, 1, 2, 3], |i| p[i as usize], |t| (!t.contains(&2)).then_some(1.0)).is_none());
    }
}
