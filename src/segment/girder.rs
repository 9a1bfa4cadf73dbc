//! The girder: its plan footprint and axis, its underside (soffit) raster, and the deck-furniture test.
//!
//! Why rasters: the girder is the one large element whose plan footprint is elevated everywhere, and a box
//! girder is a section swept along an axis, so per plan cell its underside and its deck top are single
//! heights. Rasters of the lowest high points (the soffit) and of the top (the deck, with railings and lamp
//! posts removed by a morphological opening, which keeps planar surfaces and cuts narrow raised ones)
//! separate it from the piers below and the furniture above with two comparisons per point.

use super::grid::{self, Grid};
use rayon::prelude::*;

/// Cells of the girder footprint: the largest (by points) plan-connected region of cells with at least
/// three high points, closed by one cell and with its holes (pier tops, occlusion) filled.
pub fn footprint(g: &Grid, h: &[f64], cand: &[bool], high: f64) -> Option<Vec<bool>> {
    let count: Vec<usize> =
        g.per_cell(|pts| pts.iter().filter(|&&i| cand[i as usize] && h[i as usize] >= high).count());
    let on: Vec<bool> = count.iter().map(|&k| k >= 3).collect();
    let (id, m) = grid::components(&on, g.nx, g.ny);
    let mut weight = vec![0usize; m];
    for c in 0..g.cell_count() {
        if id[c] != u32::MAX {
            weight[id[c] as usize] += count[c];
        }
    }
    let best = (0..m).max_by_key(|&k| (weight[k], std::cmp::Reverse(k)))? as u32;
    let mut f: Vec<f64> = id.iter().map(|&k| if k == best { 1.0 } else { f64::NAN }).collect();
    // Closing by one cell: dilation then erosion of the indicator.
    let dil = grid::extreme_filter(&f, g.nx, g.ny, 1, true);
    let dil: Vec<f64> = dil.iter().map(|v| if v.is_nan() { 0.0 } else { *v }).collect();
    let ero = grid::extreme_filter(&dil, g.nx, g.ny, 1, false);
    for c in 0..g.cell_count() {
        f[c] = if ero[c] >= 1.0 || id[c] == best { 1.0 } else { f64::NAN };
    }
    // Holes: outside cells not connected to the grid border.
    let outside: Vec<bool> = f.iter().map(|v| v.is_nan()).collect();
    let (oid, _) = grid::components(&outside, g.nx, g.ny);
    let mut border = std::collections::BTreeSet::new();
    for c in 0..g.cell_count() {
        let (i, j) = (c % g.nx, c / g.nx);
        if outside[c] && (i == 0 || j == 0 || i == g.nx - 1 || j == g.ny - 1) {
            border.insert(oid[c]);
        }
    }
    Some((0..g.cell_count()).map(|c| !outside[c] || !border.contains(&oid[c])).collect())
}

/// Robust principal direction of the footprint cells (local origin, unit direction with a positive x
/// component — east in a projected frame).
pub fn axis(g: &Grid, in_f: &[bool]) -> Option<([f64; 2], [f64; 2])> {
    let centres = (0..g.cell_count())
        .filter(|&c| in_f[c])
        .map(|c| [g.x0 + ((c % g.nx) as f64 + 0.5) * g.cell, g.y0 + ((c / g.nx) as f64 + 0.5) * g.cell]);
    let (o, d) = crate::base::robust::footprint_direction(centres, g.cell)?;
    let d = if d[0] < 0.0 || (d[0] == 0.0 && d[1] < 0.0) { [-d[0], -d[1]] } else { d };
    Some((o, d))
}

/// Thickness of the bottom layer of a cell whose mean height stands for the soffit there, m.
const SOFFIT_LAYER: f64 = 0.1;

/// Per footprint cell the girder's underside: the mean height of the bottom 10 cm of its high points
/// (unbiased on a sloping soffit, unlike the minimum), cells at piers left out, dips (mixed pixels,
/// stray returns) rejected against the 5×5 median. Gaps are filled across the axis — the girder is a
/// section swept along it, so at one station the soffit is flat or cross-sloped, while along the axis it
/// kinks over the piers (haunches), where an isotropic fill would lift it.
#[allow(clippy::too_many_arguments)]
pub fn soffit_raster(
    g: &Grid,
    xyz: &[[f64; 3]],
    h: &[f64],
    cand: &[bool],
    in_f: &[bool],
    pier: &[bool],
    low: f64,
    axis: Option<&([f64; 2], [f64; 2])>,
) -> Vec<f64> {
    let at_pier: Vec<bool> = g.per_cell(|pts| pts.iter().any(|&i| pier[i as usize]));
    let near_pier: Vec<bool> =
        (0..g.cell_count()).map(|c| at_pier[c] || grid::neighbours(c, g.nx, g.ny).any(|m| at_pier[m])).collect();
    let raw: Vec<f64> = (0..g.cell_count())
        .into_par_iter()
        .map(|c| {
            if !in_f[c] || near_pier[c] {
                return f64::NAN;
            }
            let z: Vec<f64> = g
                .points(c)
                .iter()
                .filter(|&&i| cand[i as usize] && h[i as usize] >= low && !pier[i as usize])
                .map(|&i| xyz[i as usize][2])
                .collect();
            let lo = z.iter().copied().fold(f64::NAN, f64::min);
            let (s, k) = z.iter().filter(|&&v| v <= lo + SOFFIT_LAYER).fold((0.0, 0), |(s, k), v| (s + v, k + 1));
            if k > 0 { s / k as f64 } else { f64::NAN }
        })
        .collect();
    let mut s: Vec<f64> = (0..g.cell_count())
        .into_par_iter()
        .map(|c| {
            if raw[c].is_nan() {
                return f64::NAN;
            }
            let (i, j) = ((c % g.nx) as i64, (c / g.nx) as i64);
            let mut around: Vec<f64> = (-2..=2)
                .flat_map(|dj| (-2..=2).map(move |di| (i + di, j + dj)))
                .filter(|&(a, b)| a >= 0 && b >= 0 && (a as usize) < g.nx && (b as usize) < g.ny)
                .map(|(a, b)| raw[b as usize * g.nx + a as usize])
                .filter(|v| !v.is_nan())
                .collect();
            let med = crate::base::robust::median(&mut around);
            if raw[c] < med - 0.3 { f64::NAN } else { raw[c] }
        })
        .collect();
    if let Some((_, d)) = axis {
        let across = [-d[1], d[0]];
        let filled: Vec<(usize, f64)> = (0..g.cell_count())
            .into_par_iter()
            .filter(|&c| in_f[c] && s[c].is_nan())
            .filter_map(|c| fill_across(g, &s, c, across).map(|v| (c, v)))
            .collect();
        for (c, v) in filled {
            s[c] = v;
        }
    }
    grid::fill_holes(&mut s, g.nx, g.ny, |c| in_f[c]);
    s
}

/// Farthest a gap in the soffit raster is bridged across the axis, m.
const ACROSS_REACH: f64 = 30.0;

/// The soffit at cell `c` from the nearest valid cells on both sides across the axis: the lower of the two
/// (one side's value if only one has data).
///
/// Why the lower rather than a linear blend: a box section's bottom slab is its lowest face and the
/// cantilevers' undersides stand higher, so a gap between the two (the web, where it stands over a pier
/// and the cells round the pier are left out) blends to nearly the cantilever's height and cuts the web
/// off the girder. On foreign p1 from the raw stations the girder's web over both end piers went to noise
/// that way, and the fitted girder ended 0.34 and 0.6 m short. Where the sides agree (a flat or cross-
/// falling bottom slab over a wall) the two differ by centimetres.
fn fill_across(g: &Grid, s: &[f64], c: usize, across: [f64; 2]) -> Option<f64> {
    let (x, y) = (g.x0 + ((c % g.nx) as f64 + 0.5) * g.cell, g.y0 + ((c / g.nx) as f64 + 0.5) * g.cell);
    let side = |sign: f64| {
        let steps = (ACROSS_REACH / (0.5 * g.cell)) as usize;
        (1..=steps).find_map(|k| {
            let t = k as f64 * 0.5 * g.cell;
            let cell = g.cell_at(x + sign * t * across[0], y + sign * t * across[1])?;
            (!s[cell].is_nan()).then(|| (t, s[cell]))
        })
    };
    match (side(1.0), side(-1.0)) {
        (Some((_, v1)), Some((_, v2))) => Some(v1.min(v2)),
        (Some((_, v)), None) | (None, Some((_, v))) => Some(v),
        (None, None) => None,
    }
}

/// Cells (dilated by one) where deck furniture rises more than `lamp_height` over the deck.
pub fn tall_furniture(
    g: &Grid,
    xyz: &[[f64; 3]],
    girder: &[bool],
    deck: &[f64],
    clutter: f64,
    lamp_height: f64,
) -> Vec<bool> {
    let tall: Vec<bool> = (0..g.cell_count())
        .into_par_iter()
        .map(|c| {
            !deck[c].is_nan()
                && g.points(c)
                    .iter()
                    .any(|&i| girder[i as usize] && xyz[i as usize][2] > deck[c] + lamp_height.max(clutter))
        })
        .collect();
    (0..g.cell_count()).map(|c| tall[c] || grid::neighbours(c, g.nx, g.ny).any(|m| tall[m])).collect()
}
