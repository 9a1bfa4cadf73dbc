//! Deviation-coloured rasters of the scan (plan, elevation, the summary's thumbnail, the element cards'
//! pictures), embedded in the page as PNG images.

use super::palette::{GREY, colour};

/// A picture of the scan: each pixel shows the deviation of largest |d / tolerance| that falls in it
/// (defects must not be averaged away), grey where only points not compared (or clutter) fall.
pub struct View {
    /// Pixels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// 8-bit RGB triples, row by row from the top.
    pub rgb: Vec<u8>,
}

/// Horizontal unit direction of the largest spread of points `idx` (the bridge axis, whatever its bearing;
/// a wall's length).
pub fn principal_direction(local: &[[f64; 3]], idx: &[u32]) -> [f64; 2] {
    let n = idx.len().max(1) as f64;
    let (mut mx, mut my) = (0.0, 0.0);
    for &i in idx {
        mx += local[i as usize][0] / n;
        my += local[i as usize][1] / n;
    }
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for &i in idx {
        let p = local[i as usize];
        let (dx, dy) = (p[0] - mx, p[1] - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    [angle.cos(), angle.sin()]
}

/// A picture's map from its plane (metres along two axes) to pixels, kept so that marks can be drawn over it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    u0: f64,
    v0: f64,
    su: f64,
    sv: f64,
    width: usize,
    height: usize,
}

impl Placement {
    /// The pixel (column, row from the top) of a plane position, unclamped: outside the picture it lies
    /// off the image.
    pub fn pixel(&self, u: f64, v: f64) -> [f64; 2] {
        [(u - self.u0) * self.su, self.height as f64 - (v - self.v0) * self.sv]
    }

    /// Whether a pixel lies on the picture.
    pub fn holds(&self, px: [f64; 2]) -> bool {
        (0.0..=self.width as f64).contains(&px[0]) && (0.0..=self.height as f64).contains(&px[1])
    }
}

/// A plane to draw on: two horizontal directions (`across` unused by an elevation) and whether the
/// vertical axis is height (elevation) or across (plan).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    along: [f64; 2],
    elevation: bool,
}

impl Plane {
    /// Plan (along × across) over `along`.
    pub fn plan(along: [f64; 2]) -> Plane {
        Plane { along, elevation: false }
    }

    /// Elevation (along × height) over `along`.
    pub fn elevation(along: [f64; 2]) -> Plane {
        Plane { along, elevation: true }
    }

    /// Position on the plane of a local point, m.
    pub fn uv(&self, p: &[f64; 3]) -> [f64; 2] {
        let [cx, cy] = self.along;
        let u = p[0] * cx + p[1] * cy;
        [u, if self.elevation { p[2] } else { -p[0] * cy + p[1] * cx }]
    }
}

/// The largest picture size: pictures keep the plane's aspect within it, but never get thinner than
/// `min` pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Most pixels per row.
    pub width: usize,
    /// Most rows.
    pub height: usize,
    /// Fewest pixels either way.
    pub min: usize,
}

/// The picture of points `idx` on `plane`: each pixel shows the deviation of largest |t| that falls into it
/// (`t`: the deviation in tolerances, NaN where the point is drawn grey), white where no point falls.
pub fn raster(local: &[[f64; 3]], t: &[f64], idx: &[u32], plane: Plane, frame: Frame) -> (View, Placement) {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for &i in idx {
        let q = plane.uv(&local[i as usize]);
        for k in 0..2 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    let span = [0, 1].map(|k| (hi[k] - lo[k]).max(1e-6));
    let scale = (frame.width as f64 / span[0]).min(frame.height as f64 / span[1]);
    let size = |k: usize, most: usize| ((span[k] * scale).ceil() as usize).clamp(frame.min.min(most), most);
    let (width, height) = (size(0, frame.width), size(1, frame.height));
    let place = Placement { u0: lo[0], v0: lo[1], su: scale, sv: scale, width, height };
    let mut best = vec![f64::NAN; width * height];
    let mut seen = vec![false; width * height];
    for &i in idx {
        let [u, v] = plane.uv(&local[i as usize]);
        if !(u.is_finite() && v.is_finite()) {
            continue;
        }
        let x = (((u - lo[0]) * scale) as usize).min(width - 1);
        let y = height - 1 - (((v - lo[1]) * scale) as usize).min(height - 1);
        let k = y * width + x;
        seen[k] = true;
        let ti = t[i as usize];
        if !ti.is_nan() && (best[k].is_nan() || ti.abs() > best[k].abs()) {
            best[k] = ti;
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
    (View { width, height, rgb }, place)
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
