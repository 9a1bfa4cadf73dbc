//! The plan grid every raster step of segmentation shares: cell geometry, the points of each cell (a
//! counting sort, so per-cell work runs in parallel without a spatial tree), and raster operations —
//! min/max filters (morphology), hole filling, connected components.
//!
//! Rasters are `Vec<f64>` with NaN for "no value"; every filter ignores NaN cells, so empty cells (occlusion,
//! beyond the scan) never pull a surface up or down.

use rayon::prelude::*;

/// A regular plan grid over local coordinates.
#[derive(Debug, Clone)]
pub struct Grid {
    pub x0: f64,
    pub y0: f64,
    pub cell: f64,
    pub nx: usize,
    pub ny: usize,
    /// `order[start[c]..start[c + 1]]` are the points of cell `c`, in increasing index.
    pub start: Vec<u32>,
    pub order: Vec<u32>,
    /// Cell of every point.
    pub cell_of: Vec<u32>,
}

/// Most cells a grid may have: beyond it the cell is enlarged (a scan kilometres wide).
const MAX_CELLS: f64 = 6.0e7;

impl Grid {
    /// A grid over the plan extent of `xyz` (local metres) with cells of about `cell` metres.
    pub fn new(xyz: &[[f64; 3]], cell: f64) -> Grid {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in xyz {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if xyz.is_empty() {
            lo = [0.0; 2];
            hi = [0.0; 2];
        }
        let area = (hi[0] - lo[0] + cell) * (hi[1] - lo[1] + cell);
        let cell = if area / (cell * cell) > MAX_CELLS { (area / MAX_CELLS).sqrt() } else { cell };
        let nx = ((hi[0] - lo[0]) / cell).floor() as usize + 1;
        let ny = ((hi[1] - lo[1]) / cell).floor() as usize + 1;
        let cell_of: Vec<u32> = xyz
            .par_iter()
            .map(|p| {
                let i = (((p[0] - lo[0]) / cell) as usize).min(nx - 1);
                let j = (((p[1] - lo[1]) / cell) as usize).min(ny - 1);
                (j * nx + i) as u32
            })
            .collect();
        let mut start = vec![0u32; nx * ny + 1];
        for &c in &cell_of {
            start[c as usize + 1] += 1;
        }
        for k in 1..start.len() {
            start[k] += start[k - 1];
        }
        let mut fill = start.clone();
        let mut order = vec![0u32; xyz.len()];
        for (i, &c) in cell_of.iter().enumerate() {
            order[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        Grid { x0: lo[0], y0: lo[1], cell, nx, ny, start, order, cell_of }
    }

    /// Number of cells (`nx × ny`), the range of cell indices.
    pub fn cell_count(&self) -> usize {
        self.nx * self.ny
    }

    /// Points of cell `c`.
    pub fn points(&self, c: usize) -> &[u32] {
        &self.order[self.start[c] as usize..self.start[c + 1] as usize]
    }

    /// Plan centre of cell `c`.
    pub fn centre(&self, c: usize) -> [f64; 2] {
        [self.x0 + ((c % self.nx) as f64 + 0.5) * self.cell, self.y0 + ((c / self.nx) as f64 + 0.5) * self.cell]
    }

    /// Cell of a plan position, `None` outside the grid.
    pub fn cell_at(&self, x: f64, y: f64) -> Option<usize> {
        let (i, j) = ((x - self.x0) / self.cell, (y - self.y0) / self.cell);
        (i >= 0.0 && j >= 0.0 && (i as usize) < self.nx && (j as usize) < self.ny)
            .then(|| j as usize * self.nx + i as usize)
    }

    /// Cells of the plan box `[x0, x1] × [y0, y1]` (clipped to the grid).
    pub fn cells_in(&self, lo: [f64; 2], hi: [f64; 2]) -> impl Iterator<Item = usize> + '_ {
        let ci = |v: f64, o: f64, n: usize| (((v - o) / self.cell).floor().max(0.0) as usize).min(n - 1);
        let (i0, i1) = (ci(lo[0], self.x0, self.nx), ci(hi[0], self.x0, self.nx));
        let (j0, j1) = (ci(lo[1], self.y0, self.ny), ci(hi[1], self.y0, self.ny));
        (j0..=j1).flat_map(move |j| (i0..=i1).map(move |i| j * self.nx + i))
    }

    /// Raster value at a plan position by bilinear interpolation between cell centres (NaN neighbours
    /// fall back to the nearest cell's value).
    pub fn bilinear(&self, r: &[f64], x: f64, y: f64) -> f64 {
        let u = ((x - self.x0) / self.cell - 0.5).clamp(0.0, (self.nx - 1) as f64);
        let v = ((y - self.y0) / self.cell - 0.5).clamp(0.0, (self.ny - 1) as f64);
        let (i, j) = (u.floor() as usize, v.floor() as usize);
        let (i1, j1) = ((i + 1).min(self.nx - 1), (j + 1).min(self.ny - 1));
        let (fu, fv) = (u - i as f64, v - j as f64);
        let q = [r[j * self.nx + i], r[j * self.nx + i1], r[j1 * self.nx + i], r[j1 * self.nx + i1]];
        if q.iter().any(|z| z.is_nan()) {
            let near = r[(v.round() as usize).min(self.ny - 1) * self.nx + (u.round() as usize).min(self.nx - 1)];
            return if near.is_nan() { q.iter().copied().find(|z| !z.is_nan()).unwrap_or(f64::NAN) } else { near };
        }
        (q[0] * (1.0 - fu) + q[1] * fu) * (1.0 - fv) + (q[2] * (1.0 - fu) + q[3] * fu) * fv
    }

    /// A per-cell value computed in parallel from each cell's points.
    pub fn per_cell<T: Send>(&self, f: impl Fn(&[u32]) -> T + Sync) -> Vec<T> {
        (0..self.cell_count()).into_par_iter().map(|c| f(self.points(c))).collect()
    }
}

/// Min (`max = false`) or max filter over a (2r+1)² window, NaN cells ignored; separable, each line by
/// van Herk / Gil–Werman (three comparisons per cell whatever the window), lines in parallel.
pub fn extreme_filter(r: &[f64], nx: usize, ny: usize, radius: usize, max: bool) -> Vec<f64> {
    let empty = if max { f64::NEG_INFINITY } else { f64::INFINITY };
    let src: Vec<f64> = r.iter().map(|&v| if v.is_nan() { empty } else { v }).collect();
    let rows = filter_lines(&src, ny, nx, nx, 1, radius, max, empty);
    let both = filter_lines(&rows, nx, ny, 1, nx, radius, max, empty);
    both.into_iter().map(|v| if v == empty { f64::NAN } else { v }).collect()
}

/// One separable pass of [`extreme_filter`] over `n_lines` lines of `len` cells.
#[allow(clippy::too_many_arguments)]
fn filter_lines(
    src: &[f64],
    n_lines: usize,
    len: usize,
    stride_line: usize,
    stride_el: usize,
    radius: usize,
    max: bool,
    empty: f64,
) -> Vec<f64> {
    let pick = |a: f64, b: f64| if max { a.max(b) } else { a.min(b) };
    let w = 2 * radius + 1;
    let lines: Vec<Vec<f64>> = (0..n_lines)
        .into_par_iter()
        .map(|l| {
            // Padded line: `radius` empties on both sides, rounded up to whole blocks of w.
            let padded_len = (len + 2 * radius).div_ceil(w) * w;
            let mut line = vec![empty; padded_len];
            for k in 0..len {
                line[radius + k] = src[l * stride_line + k * stride_el];
            }
            let (mut g, mut h) = (line.clone(), line.clone());
            for b in (0..padded_len).step_by(w) {
                for k in b + 1..b + w {
                    g[k] = pick(g[k - 1], line[k]);
                }
                for k in (b..b + w - 1).rev() {
                    h[k] = pick(h[k + 1], line[k]);
                }
            }
            // Window [k, k + w - 1] of the padded line is centred on cell k of the original.
            (0..len).map(|k| pick(h[k], g[k + w - 1])).collect()
        })
        .collect();
    let mut out = vec![empty; src.len()];
    for (l, line) in lines.into_iter().enumerate() {
        for (k, v) in line.into_iter().enumerate() {
            out[l * stride_line + k * stride_el] = v;
        }
    }
    out
}

/// Morphological opening (erosion then dilation): removes raised features narrower than the window and
/// keeps planar surfaces exactly (a window's radius in from the edge of the data).
pub fn opening(r: &[f64], nx: usize, ny: usize, radius: usize) -> Vec<f64> {
    let mut eroded = extreme_filter(r, nx, ny, radius, false);
    // Cells without data must not lend the eroded values of their neighbours to the dilation.
    for (e, v) in eroded.iter_mut().zip(r) {
        if v.is_nan() {
            *e = f64::NAN;
        }
    }
    let mut opened = extreme_filter(&eroded, nx, ny, radius, true);
    for (o, v) in opened.iter_mut().zip(r) {
        if v.is_nan() {
            *o = f64::NAN;
        }
    }
    opened
}

/// Fills NaN cells where `fill` allows, ring by ring from the valid cells inwards (breadth first), each
/// with the mean of its already valid 8-neighbours: deterministic and linear in the cell count.
pub fn fill_holes(r: &mut [f64], nx: usize, ny: usize, fill: impl Fn(usize) -> bool) {
    let mut front: Vec<usize> =
        (0..r.len()).filter(|&c| r[c].is_nan() && fill(c) && neighbours(c, nx, ny).any(|n| !r[n].is_nan())).collect();
    let mut queued = vec![false; r.len()];
    for &c in &front {
        queued[c] = true;
    }
    while !front.is_empty() {
        let values: Vec<f64> = front
            .iter()
            .map(|&c| {
                let (s, n) =
                    neighbours(c, nx, ny).filter(|&n| !r[n].is_nan()).fold((0.0, 0), |(s, k), n| (s + r[n], k + 1));
                s / n as f64
            })
            .collect();
        for (&c, v) in front.iter().zip(values) {
            r[c] = v;
        }
        let mut next = Vec::new();
        for &c in &front {
            for n in neighbours(c, nx, ny) {
                if r[n].is_nan() && !queued[n] && fill(n) {
                    queued[n] = true;
                    next.push(n);
                }
            }
        }
        next.sort_unstable();
        front = next;
    }
}

/// The 8-neighbours of cell `c`.
pub fn neighbours(c: usize, nx: usize, ny: usize) -> impl Iterator<Item = usize> {
    let (i, j) = ((c % nx) as i64, (c / nx) as i64);
    (-1i64..=1)
        .flat_map(move |dj| (-1i64..=1).map(move |di| (i + di, j + dj)))
        .filter(move |&(a, b)| a >= 0 && b >= 0 && (a as usize) < nx && (b as usize) < ny && (a, b) != (i, j))
        .map(move |(a, b)| b as usize * nx + a as usize)
}

/// 8-connected components of the cells where `on` holds: a component id per cell (`u32::MAX` off),
/// numbered in order of their first cell.
pub fn components(on: &[bool], nx: usize, ny: usize) -> (Vec<u32>, usize) {
    let mut id = vec![u32::MAX; on.len()];
    let mut n = 0u32;
    let mut stack = Vec::new();
    for c in 0..on.len() {
        if !on[c] || id[c] != u32::MAX {
            continue;
        }
        id[c] = n;
        stack.push(c);
        while let Some(k) = stack.pop() {
            for m in neighbours(k, nx, ny) {
                if on[m] && id[m] == u32::MAX {
                    id[m] = n;
                    stack.push(m);
                }
            }
        }
        n += 1;
    }
    (id, n as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opening_keeps_planes_and_removes_narrow_peaks() {
        let (nx, ny) = (20, 10);
        let mut r: Vec<f64> = (0..nx * ny).map(|c| 0.1 * (c % nx) as f64 + 0.05 * (c / nx) as f64).collect();
        let plane = r.clone();
        r[5 * nx + 7] += 3.0;
        r[2 * nx + 3] = f64::NAN;
        let o = opening(&r, nx, ny, 2);
        // Exact at least the window's radius in from the raster's edge (truncated windows cut there).
        for c in (0..nx * ny).filter(|c| (2..nx - 2).contains(&(c % nx)) && (2..ny - 2).contains(&(c / nx))) {
            if c != 2 * nx + 3 && c != 5 * nx + 7 {
                assert!((o[c] - plane[c]).abs() < 1e-12, "cell {c}: {} vs {}", o[c], plane[c]);
            }
        }
        // The peak is cut to the plane's next cells, and the empty cell stays empty.
        assert!(o[5 * nx + 7] - plane[5 * nx + 7] <= 0.1);
        assert!(o[2 * nx + 3].is_nan());
    }

    #[test]
    fn holes_fill_and_components_split() {
        let (nx, ny) = (6, 4);
        let mut r = vec![1.0; nx * ny];
        r[7] = f64::NAN;
        r[8] = f64::NAN;
        fill_holes(&mut r, nx, ny, |_| true);
        assert!(r.iter().all(|v| (*v - 1.0).abs() < 1e-12));
        let on: Vec<bool> = (0..nx * ny).map(|c| c % nx < 2 || c % nx == 5).collect();
        let (_, n) = components(&on, nx, ny);
        assert_eq!(n, 2);
    }
}
