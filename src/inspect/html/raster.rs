//! Deviation-coloured rasters of the scan (plan, elevation), embedded in the page as PNG images.

use super::palette::{GREY, colour};
use crate::cloud::PointCloud;
use crate::inspect::{Deviations, Reference, primary};

/// Width of the plan and elevation images, px.
const VIEW_WIDTH: usize = 1000;

/// A plan or elevation image: each pixel shows the deviation of largest |d / tolerance| that falls in
/// it (defects must not be averaged away), grey where only points not compared fall.
pub struct View {
    /// Pixels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// 8-bit RGB triples, row by row from the top.
    pub rgb: Vec<u8>,
}

/// Horizontal unit direction of the largest spread of the points (the bridge axis, whatever its bearing).
fn principal_direction(pts: &[[f64; 3]]) -> [f64; 2] {
    let n = pts.len().max(1) as f64;
    let (mx, my) = (pts.iter().map(|p| p[0]).sum::<f64>() / n, pts.iter().map(|p| p[1]).sum::<f64>() / n);
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in pts {
        let (dx, dy) = (p[0] - mx, p[1] - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    [angle.cos(), angle.sin()]
}

/// Plan (along × across) and elevation (along × height) of the scan coloured by deviation.
pub fn views(
    reference: &Reference,
    cloud: &PointCloud,
    d: &Deviations,
    structural: Option<&[bool]>,
    tol: &[f64],
) -> [View; 2] {
    let pts: Vec<[f64; 3]> = (0..cloud.len()).map(|i| reference.local_of(cloud, i)).collect();
    // The girder's points give the bridge axis (the terrain around it may spread wider the other way).
    let of_class = |want: Option<crate::element::ElementClass>| -> Vec<[f64; 3]> {
        let keep = |i: usize| {
            primary(d, structural, i) && want.is_none_or(|c| reference.elements[d.element[i] as usize].class == c)
        };
        pts.iter().enumerate().filter(|&(i, _)| keep(i)).map(|(_, p)| *p).collect()
    };
    let girder = of_class(Some(crate::element::ElementClass::Girder));
    let axis_points = if girder.len() >= 2 { girder } else { of_class(None) };
    let [cx, cy] = principal_direction(if axis_points.len() < 2 { &pts } else { &axis_points });
    let along = |p: &[f64; 3]| p[0] * cx + p[1] * cy;
    let across = |p: &[f64; 3]| -p[0] * cy + p[1] * cx;
    let top = raster(&pts, d, structural, tol, &along, &across);
    let side = raster(&pts, d, structural, tol, &along, &|p: &[f64; 3]| p[2]);
    [top, side]
}

fn raster(
    pts: &[[f64; 3]],
    d: &Deviations,
    structural: Option<&[bool]>,
    tol: &[f64],
    u: &dyn Fn(&[f64; 3]) -> f64,
    v: &dyn Fn(&[f64; 3]) -> f64,
) -> View {
    let (mut ulo, mut uhi, mut vlo, mut vhi) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for p in pts {
        ulo = ulo.min(u(p));
        uhi = uhi.max(u(p));
        vlo = vlo.min(v(p));
        vhi = vhi.max(v(p));
    }
    let width = VIEW_WIDTH;
    let scale = width as f64 / (uhi - ulo).max(1e-6);
    let height = (((vhi - vlo) * scale).ceil() as usize).clamp(40, 600);
    let vscale = (height as f64 / (vhi - vlo).max(1e-6)).min(scale);
    let mut best = vec![f64::NAN; width * height];
    let mut seen = vec![false; width * height];
    for (i, p) in pts.iter().enumerate() {
        if !(u(p).is_finite() && v(p).is_finite()) {
            continue;
        }
        let x = (((u(p) - ulo) * scale) as usize).min(width - 1);
        let y = height - 1 - (((v(p) - vlo) * vscale) as usize).min(height - 1);
        let k = y * width + x;
        seen[k] = true;
        if primary(d, structural, i) {
            let t = d.distance[i] / tol[d.element[i] as usize];
            if best[k].is_nan() || t.abs() > best[k].abs() {
                best[k] = t;
            }
        }
    }
    let rgb = best
        .iter()
        .zip(&seen)
        .flat_map(|(&t, &s)| {
            if !t.is_nan() {
                colour(t)
            } else if s {
                GREY
            } else {
                [255, 255, 255]
            }
        })
        .collect();
    View { width, height, rgb }
}

/// PNG bytes of a view.
pub fn png(v: &View) -> Vec<u8> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, v.width as u32, v.height as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    // Writing into memory cannot fail but for a size mismatch, which the raster rules out.
    if let Ok(mut w) = enc.write_header() {
        let _ = w.write_image_data(&v.rgb);
    }
    out
}
