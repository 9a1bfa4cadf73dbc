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
    let centres = (0..g.cell_count()).filter(|&c| in_f[c]).map(|c| g.centre(c));
    let (o, d) = crate::base::robust::footprint_direction(centres, g.cell)?;
    let d = if d[0] < 0.0 || (d[0] == 0.0 && d[1] < 0.0) { [-d[0], -d[1]] } else { d };
    Some((o, d))
}

/// The footprint spanned across the axis: every cell between the leftmost and the rightmost footprint cell
/// of its station (stations binned at the cell size) joins it.
///
/// Why: the girder is one section swept along the axis, so at any station it covers one interval across.
/// Its cells are those where its high points were seen, and over an end pier little of it is: the pier
/// hides the soffit above it from the ground stations, and none sees the deck top. What remains there is
/// the cantilevers' edges, seen from the side, so the footprint ends in two prongs, open towards the
/// deck end (the hole fill leaves such a gap alone: it reaches the border). On foreign p4 (a quarter of
/// the reference density) both prongs ran 9 m beyond the interior cells at each end, and the end piers
/// stood wholly outside the footprint: their seed clusters (350–510 points) were dropped as unanchored.
pub fn span_across(g: &Grid, in_f: &[bool], (o, d): &([f64; 2], [f64; 2])) -> Vec<bool> {
    let station_offset = |c: usize| {
        let p = g.centre(c);
        let (x, y) = (p[0] - o[0], p[1] - o[1]);
        ((x * d[0] + y * d[1]) / g.cell, -x * d[1] + y * d[0])
    };
    let mut span: std::collections::BTreeMap<i64, (f64, f64)> = std::collections::BTreeMap::new();
    for c in (0..g.cell_count()).filter(|&c| in_f[c]) {
        let (s, t) = station_offset(c);
        let e = span.entry(s.floor() as i64).or_insert((t, t));
        *e = (e.0.min(t), e.1.max(t));
    }
    (0..g.cell_count())
        .into_par_iter()
        .map(|c| {
            in_f[c] || {
                let (s, t) = station_offset(c);
                span.get(&(s.floor() as i64)).is_some_and(|&(lo, hi)| t >= lo && t <= hi)
            }
        })
        .collect()
}

/// Thickness of the bottom layer of a cell whose mean height stands for the soffit there, m.
const SOFFIT_LAYER: f64 = 0.1;

/// Per footprint cell the girder's underside: the mean height of the bottom 10 cm of its high points
/// (unbiased on a sloping soffit, unlike the minimum), cells at piers left out, dips (mixed pixels,
/// stray returns) rejected against the 5×5 median. Gaps take the lowest of the nearest values across and
/// along the axis ([`fill_gap`]) — the girder is a section swept along it, so at one station the soffit is
/// flat or cross-sloped, while along the axis it kinks over the piers (haunches), where an interpolating
/// fill would lift it.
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
        let filled: Vec<(usize, f64)> = (0..g.cell_count())
            .into_par_iter()
            .filter(|&c| in_f[c] && s[c].is_nan())
            .filter_map(|c| fill_gap(g, &s, c, *d).map(|v| (c, v)))
            .collect();
        for (c, v) in filled {
            s[c] = v;
        }
    }
    grid::fill_holes(&mut s, g.nx, g.ny, |c| in_f[c]);
    s
}

/// Farthest a gap in the soffit raster is bridged, m.
const GAP_REACH: f64 = 30.0;

/// The soffit at cell `c` from the nearest valid cells on both sides across the axis and on both sides
/// along it: the lowest of those found.
///
/// Why the lowest rather than a blend: a box section's bottom slab is its lowest face and the
/// cantilevers' undersides stand higher, so a gap between the two (the web, where it stands over a pier
/// and the cells round the pier are left out) blends to nearly the cantilever's height and cuts the web
/// off the girder. On foreign p1 from the raw stations the girder's web over both end piers went to noise
/// that way, and the fitted girder ended 0.34 and 0.6 m short. Where the sides agree (a flat or cross-
/// falling bottom slab over a wall) the two differ by centimetres.
///
/// Why along the axis too: over an end pier the bottom slab is hidden at every cell across (the pier
/// under it, the deck end beyond it), and the only sides across are the cantilevers' edges; the slab seen
/// in the span beside the pier is the nearest evidence of its height. Along the axis the soffit kinks over
/// the piers (haunches), but a nearest value, unlike an interpolation, never lifts it there: over a wall,
/// the lowest neighbour is the slab beside it, at the haunch's foot.
fn fill_gap(g: &Grid, s: &[f64], c: usize, along: [f64; 2]) -> Option<f64> {
    let [x, y] = g.centre(c);
    let across = [-along[1], along[0]];
    let side = |dir: [f64; 2], sign: f64| {
        let steps = (GAP_REACH / (0.5 * g.cell)) as usize;
        (1..=steps).find_map(|k| {
            let t = k as f64 * 0.5 * g.cell;
            let cell = g.cell_at(x + sign * t * dir[0], y + sign * t * dir[1])?;
            (!s[cell].is_nan()).then_some(s[cell])
        })
    };
    [(across, 1.0), (across, -1.0), (along, 1.0), (along, -1.0)]
        .into_iter()
        .filter_map(|(dir, sign)| side(dir, sign))
        .reduce(f64::min)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A deck 20 m long along x, 12 m wide, whose last 4 m at x > 16 were seen only along its two edges
    /// (the prongs an end pier leaves): spanned across, the prongs' stations are whole, and nothing is added
    /// beyond the deck's end or outside its edges.
    #[test]
    fn a_footprint_spans_between_its_edges_at_each_station() {
        let xyz: Vec<[f64; 3]> =
            (0..=40).flat_map(|i| (0..=24).map(move |j| [i as f64 * 0.5, j as f64 * 0.5, 0.0])).collect();
        let g = Grid::new(&xyz, 0.5);
        let deck = |p: [f64; 2]| p[0] < 18.0 && (1.0..11.0).contains(&p[1]);
        let seen = |p: [f64; 2]| deck(p) && (p[0] < 16.0 || p[1] < 2.0 || p[1] > 10.0);
        let in_f: Vec<bool> = (0..g.cell_count()).map(|c| seen(g.centre(c))).collect();
        let spanned = span_across(&g, &in_f, &([0.0, 6.0], [1.0, 0.0]));
        for (c, &s) in spanned.iter().enumerate() {
            assert_eq!(s, deck(g.centre(c)), "cell at {:?}", g.centre(c));
        }
    }
}
