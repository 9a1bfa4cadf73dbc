//! Ground surface by a progressive morphological filter (Zhang et al. 2003) on the grid of lowest points.
//!
//! Why this filter: it needs no normals or neighbour queries (one raster of cell minima and separable
//! min/max filters, milliseconds for 10⁵ cells), it is deterministic, and it has one physical parameter
//! pair — the steepest terrain slope and the widest object standing on it. Openings with growing windows
//! remove raised things narrower than the window (vehicles, bushes, the foundation, cells where only the
//! girder was seen because the terrain under it is occluded), while a plane or a gentle slope survives an
//! opening unchanged; a cell is non-ground once it stands above the opened surface by more than the
//! height a terrain of that slope could rise across the window.
//! Isolated low cells (below-ground noise) are lifted to their neighbours' median first, because an
//! opening cannot remove pits. Non-ground and empty cells are filled from the ground cells around them,
//! so the surface exists under the foundation and the occluded strip below the girder too.

use super::grid::{self, Grid};

/// Raised-feature height below which nothing is flagged at the smallest window, over the tolerance, m.
const DH0_OVER_TOLERANCE: f64 = 0.1;
/// Cap of the height threshold at large windows, m: lower than any girder clearance, higher than the
/// gentle curvature an opening of terrain cuts.
const DH_MAX: f64 = 2.5;

/// The ground surface: per cell the terrain height (local metres), filled everywhere.
pub struct Ground {
    pub surface: Vec<f64>,
}

pub fn filter(grid: &Grid, xyz: &[[f64; 3]], max_slope: f64, max_window: f64, tolerance: f64) -> Ground {
    let (nx, ny) = (grid.nx, grid.ny);
    let mut zmin: Vec<f64> = grid.per_cell(|pts| pts.iter().map(|&i| xyz[i as usize][2]).fold(f64::NAN, f64::min));
    lift_pits(&mut zmin, nx, ny, tolerance + DH0_OVER_TOLERANCE);
    let dh0 = tolerance + DH0_OVER_TOLERANCE;
    let mut flagged = vec![false; zmin.len()];
    let mut surface = zmin.clone();
    let max_radius = ((max_window / 2.0) / grid.cell).ceil().max(1.0) as usize;
    let mut radius = 1usize;
    let mut prev_width = grid.cell;
    loop {
        let r = radius.min(max_radius);
        let width = (2 * r + 1) as f64 * grid.cell;
        let opened = grid::opening(&surface, nx, ny, r);
        let dh = (dh0 + max_slope * (width - prev_width)).min(DH_MAX);
        for c in 0..surface.len() {
            if !surface[c].is_nan() && surface[c] - opened[c] > dh {
                flagged[c] = true;
            }
        }
        surface = opened;
        prev_width = width;
        if r == max_radius {
            break;
        }
        radius *= 2;
    }
    let mut g: Vec<f64> = (0..zmin.len()).map(|c| if flagged[c] { f64::NAN } else { zmin[c] }).collect();
    grid::fill_holes(&mut g, nx, ny, |_| true);
    if g.iter().all(|v| v.is_nan()) {
        g.iter_mut().for_each(|v| *v = 0.0);
    }
    Ground { surface: g }
}

/// Raises cells more than `dh` below the median of their valid neighbours to that median.
fn lift_pits(z: &mut [f64], nx: usize, ny: usize, dh: f64) {
    let lifted: Vec<(usize, f64)> = (0..z.len())
        .filter(|&c| !z[c].is_nan())
        .filter_map(|c| {
            let mut n: Vec<f64> = grid::neighbours(c, nx, ny).map(|m| z[m]).filter(|v| !v.is_nan()).collect();
            if n.len() < 3 {
                return None;
            }
            let med = crate::base::robust::median(&mut n);
            (z[c] < med - dh).then_some((c, med))
        })
        .collect();
    for (c, v) in lifted {
        z[c] = v;
    }
}
