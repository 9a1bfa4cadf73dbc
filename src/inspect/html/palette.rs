//! The deviation palette every figure, the coloured clouds and the glTF layer share.

/// The stops of [`colour`]: deviation in units of the tolerance, sRGB 0–255 (linear in between, clamped
/// beyond the ends).
pub const COLOUR_STOPS: [(f64, [f64; 3]); 5] = [
    (-2.0, [0.0, 0.0, 255.0]),
    (-1.0, [0.0, 200.0, 255.0]),
    (0.0, [0.0, 190.0, 0.0]),
    (1.0, [255.0, 220.0, 0.0]),
    (2.0, [255.0, 0.0, 0.0]),
];

/// Colour of a deviation `t` in units of its tolerance: blue (≤ −2) – cyan (−1) – green (0) – yellow (+1)
/// – red (≥ +2), the usual inspection palette.
pub fn colour(t: f64) -> [u8; 3] {
    const STOPS: [(f64, [f64; 3]); 5] = COLOUR_STOPS;
    let t = if t.is_finite() { t.clamp(-2.0, 2.0) } else { 0.0 };
    let k = STOPS.windows(2).position(|w| t <= w[1].0).unwrap_or(3);
    let ((t0, a), (t1, b)) = (STOPS[k], STOPS[k + 1]);
    let f = (t - t0) / (t1 - t0);
    [0, 1, 2].map(|c| (a[c] + f * (b[c] - a[c])).round() as u8)
}

/// Colour of points not compared.
pub const GREY: [u8; 3] = [160, 160, 160];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_runs_blue_green_red() {
        assert_eq!(colour(-5.0), [0, 0, 255]);
        assert_eq!(colour(0.0), [0, 190, 0]);
        assert_eq!(colour(2.0), [255, 0, 0]);
        assert_eq!(colour(1.0), [255, 220, 0]);
    }
}
