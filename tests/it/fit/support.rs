//! Test clouds on known surfaces for the fitting tests: a box girder (crowned deck, cantilevers with edge
//! faces, inclined webs, bottom flange, parabolic depth, filleted corners), rectangular piers, a
//! cylindrical footing and a terrain height field — with Gaussian noise, outliers, clutter, missing faces
//! and ragged ends — in projected coordinates, plus the truth to measure fits against.
#![allow(dead_code)]

use asbuilt::base::robust::Rng;

pub const SIGMA: f64 = 0.002;

pub fn uniform(rng: &mut Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

pub fn gauss(rng: &mut Rng) -> f64 {
    let (u, v) = (uniform(rng).max(1e-300), uniform(rng));
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

fn noisy(rng: &mut Rng, p: [f64; 3]) -> [f64; 3] {
    p.map(|x| x + SIGMA * gauss(rng))
}

/// Where a local frame (x along, y to the left, z up) sits in the world.
#[derive(Clone, Copy, Debug)]
pub struct Placement {
    pub origin: [f64; 3],
    pub azimuth_deg: f64,
}

impl Placement {
    pub fn new(azimuth_deg: f64) -> Self {
        Placement { origin: [512345.0, 6612345.0, 250.0], azimuth_deg }
    }
    fn axes(&self) -> ([f64; 2], [f64; 2]) {
        let (s, c) = self.azimuth_deg.to_radians().sin_cos();
        ([s, c], [-c, s])
    }
    pub fn to_world(self, p: [f64; 3]) -> [f64; 3] {
        let (d, n) = self.axes();
        let o = self.origin;
        [o[0] + p[0] * d[0] + p[1] * n[0], o[1] + p[0] * d[1] + p[1] * n[1], o[2] + p[2]]
    }
    pub fn to_local(self, w: [f64; 3]) -> [f64; 3] {
        let (d, n) = self.axes();
        let (e, no) = (w[0] - self.origin[0], w[1] - self.origin[1]);
        [e * d[0] + no * d[1], e * n[0] + no * n[1], w[2] - self.origin[2]]
    }
    pub fn direction(&self) -> [f64; 2] {
        self.axes().0
    }
}

/// The reference box girder's section (figures.md scale): depth 3.2 → 6.7 m parabolically.
#[derive(Clone, Debug)]
pub struct Girder {
    pub length: f64,
    pub half_width: f64,
    pub crown: f64,
    pub cross_slope: f64,
    pub edge_depth: f64,
    pub cantilever_drop: f64,
    pub web_top_half: f64,
    pub web_batter: f64,
    pub fillet: f64,
}

impl Girder {
    pub fn reference(length: f64) -> Girder {
        Girder {
            length,
            half_width: 16.75,
            crown: 19.0,
            cross_slope: 0.02,
            edge_depth: 0.35,
            cantilever_drop: 0.45,
            web_top_half: 13.0,
            web_batter: 0.25,
            fillet: 0.1,
        }
    }
    /// Depth: 3.2 m at station −20 rising parabolically to 6.7 m at station 40 (60 m haunch).
    pub fn depth(&self, s: f64) -> f64 {
        3.2 + 3.5 * ((s + 20.0) / 60.0).clamp(0.0, 1.0).powi(2)
    }
    /// The nine sharp intersection points (y, z) at station `s`, IP1 first, IP1–4 on the left (+y).
    pub fn sharp(&self, s: f64) -> [[f64; 2]; 9] {
        let hw = self.half_width;
        let z5 = self.crown;
        let z4 = z5 - self.cross_slope * hw;
        let z3 = z4 - self.edge_depth;
        let z2 = z3 - self.cantilever_drop;
        let z1 = z5 - self.depth(s);
        let y1 = self.web_top_half - self.web_batter * (z2 - z1);
        let l = [[y1, z1], [self.web_top_half, z2], [hw, z3], [hw, z4]];
        let m = |[y, z]: [f64; 2]| [-y, z];
        [l[0], l[1], l[2], l[3], [0.0, z5], m(l[3]), m(l[2]), m(l[1]), m(l[0])]
    }
}

/// What to put into a girder cloud besides the surface.
#[derive(Clone, Debug)]
pub struct GirderScan {
    pub seed: u64,
    pub azimuth_deg: f64,
    /// Points per m² of surface (faces under 1 m tall get 10×, as a scanner near them would give).
    pub density: f64,
    pub outliers: f64,
    pub railings: bool,
    /// Removes the right edge face and the outer half of the right cantilever underside over the first
    /// half of the span (the reference's missing IP6–IP7 region).
    pub missing_side: bool,
    /// The cloud ends obliquely over this length at both ends (a hand cut).
    pub ragged: f64,
}

/// A point on a corner's fillet instead of the sharp corner, by radial projection from the fillet centre.
fn fillet(p: [f64; 2], v: [f64; 2], prev: [f64; 2], next: [f64; 2], r: f64) -> [f64; 2] {
    let unit = |a: [f64; 2]| {
        let n = a[0].hypot(a[1]);
        [a[0] / n, a[1] / n]
    };
    let (u1, u2) = (unit([prev[0] - v[0], prev[1] - v[1]]), unit([next[0] - v[0], next[1] - v[1]]));
    let cos = (u1[0] * u2[0] + u1[1] * u2[1]).clamp(-1.0, 1.0);
    let half = cos.acos() / 2.0;
    let t = r / half.tan();
    let dist = (p[0] - v[0]).hypot(p[1] - v[1]);
    if dist >= t || half.sin() < 1e-6 {
        return p;
    }
    let b = unit([u1[0] + u2[0], u1[1] + u2[1]]);
    let c = [v[0] + b[0] * r / half.sin(), v[1] + b[1] * r / half.sin()];
    let w = unit([p[0] - c[0], p[1] - c[1]]);
    [c[0] + r * w[0], c[1] + r * w[1]]
}

/// Nearest-corner fillet for a point on face `k` (between vertices k and k+1).
fn on_filleted_face(sec: &[[f64; 2]; 9], k: usize, t: f64, r: f64) -> [f64; 2] {
    let (a, b) = (sec[k], sec[(k + 1) % 9]);
    let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
    let (v, prev, next) = if t < 0.5 { (a, sec[(k + 8) % 9], b) } else { (b, a, sec[(k + 2) % 9]) };
    fillet(p, v, prev, next, r)
}

pub fn girder_cloud(g: &Girder, scan: &GirderScan) -> Vec<[f64; 3]> {
    let mut rng = Rng::new(scan.seed);
    let place = Placement::new(scan.azimuth_deg);
    let nominal = g.sharp(g.length / 2.0);
    let mut out = Vec::new();
    let ragged_end = |y: f64| scan.ragged * (y + g.half_width) / (2.0 * g.half_width);
    for k in 0..9 {
        let (a, b) = (nominal[k], nominal[(k + 1) % 9]);
        let len = (a[0] - b[0]).hypot(a[1] - b[1]);
        let mult = if len < 1.0 { 10.0 } else { 1.0 };
        let n = (scan.density * mult * len * g.length) as usize;
        for _ in 0..n {
            let s = uniform(&mut rng) * g.length;
            let t = uniform(&mut rng);
            let sec = g.sharp(s);
            let [y, z] = on_filleted_face(&sec, k, t, g.fillet);
            if s < ragged_end(y) || s > g.length - scan.ragged + ragged_end(y) {
                continue;
            }
            if scan.missing_side && s < g.length / 2.0 && (k == 5 || (k == 6 && t < 0.5)) {
                continue;
            }
            out.push(place.to_world(noisy(&mut rng, [s, y, z])));
        }
    }
    if scan.railings {
        railings(g, &place, &mut rng, &mut out);
    }
    let n_out = (out.len() as f64 * scan.outliers) as usize;
    for _ in 0..n_out {
        let p = [
            uniform(&mut rng) * g.length,
            (uniform(&mut rng) - 0.5) * 2.0 * g.half_width,
            g.crown - 7.0 + 9.0 * uniform(&mut rng),
        ];
        out.push(place.to_world(p));
    }
    out
}

/// Railing posts every 2 m and a top rail 1.1 m above both deck edges, lamp posts every 15 m.
fn railings(g: &Girder, place: &Placement, rng: &mut Rng, out: &mut Vec<[f64; 3]>) {
    let deck = g.crown - g.cross_slope * g.half_width;
    for side in [-1.0, 1.0] {
        let y = side * (g.half_width - 0.2);
        let mut s = 1.0;
        while s < g.length {
            let h = if (s as i64) % 15 == 1 { 8.0 } else { 1.1 };
            for _ in 0..(300.0 * h) as usize {
                let p = [s + 0.1 * (uniform(rng) - 0.5), y + 0.1 * (uniform(rng) - 0.5), deck + h * uniform(rng)];
                out.push(place.to_world(p));
            }
            s += 2.0;
        }
        for _ in 0..(60.0 * g.length) as usize {
            out.push(place.to_world([uniform(rng) * g.length, y + 0.03 * gauss(rng), deck + 1.1 + 0.03 * gauss(rng)]));
        }
    }
}

/// A rectangular pier: `along` × `across` m, the across size flaring linearly from bottom to top.
#[derive(Clone, Debug)]
pub struct PierShape {
    pub centre: [f64; 2],
    pub rotation_deg: f64,
    pub along: [f64; 2],
    pub across: f64,
    pub height: f64,
}

impl PierShape {
    /// Corners (local x, y) at height z above the bottom, counter-clockwise.
    pub fn corners(&self, z: f64) -> [[f64; 2]; 4] {
        let a = (self.along[0] + (self.along[1] - self.along[0]) * z / self.height) / 2.0;
        let b = self.across / 2.0;
        let (s, c) = self.rotation_deg.to_radians().sin_cos();
        [[-a, -b], [a, -b], [a, b], [-a, b]]
            .map(|[u, v]| [self.centre[0] + u * c - v * s, self.centre[1] + u * s + v * c])
    }
}

/// Pier points: four sharp faces with noise, 2 % outliers around the pier, and (optionally) bushes
/// around the foot.
pub fn pier_cloud(p: &PierShape, seed: u64, per_m2: f64, bushes: bool) -> Vec<[f64; 3]> {
    let mut rng = Rng::new(seed);
    let place = Placement::new(0.0);
    let mut out = Vec::new();
    let perim = 2.0 * (p.along[1] + p.across);
    let n = (per_m2 * perim * p.height) as usize;
    for _ in 0..n {
        let z = uniform(&mut rng) * p.height;
        let c = p.corners(z);
        let k = rng.below(4);
        let t = uniform(&mut rng);
        let (a, b) = (c[k], c[(k + 1) % 4]);
        let xy = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
        out.push(place.to_world(noisy(&mut rng, [xy[0], xy[1], z])));
    }
    if bushes {
        for _ in 0..n / 10 {
            let (ang, r) = (uniform(&mut rng) * std::f64::consts::TAU, p.along[0] / 2.0 + 1.5 * uniform(&mut rng));
            let q = [p.centre[0] + r * ang.cos(), p.centre[1] + r * ang.sin(), 1.2 * uniform(&mut rng)];
            out.push(place.to_world(q));
        }
    }
    for _ in 0..n / 50 {
        let q = [
            p.centre[0] + 8.0 * (uniform(&mut rng) - 0.5),
            p.centre[1] + 8.0 * (uniform(&mut rng) - 0.5),
            p.height * uniform(&mut rng),
        ];
        out.push(place.to_world(q));
    }
    out
}

/// Points on a cylinder mantle seen over `arc` radians, with ground clutter around it and outliers.
pub fn footing_cloud(centre: [f64; 2], radius: f64, height: f64, arc: f64, seed: u64, n: usize) -> Vec<[f64; 3]> {
    let mut rng = Rng::new(seed);
    let place = Placement::new(0.0);
    let mut out = Vec::new();
    for _ in 0..n {
        let (a, z) = (uniform(&mut rng) * arc, uniform(&mut rng) * height);
        out.push(place.to_world(noisy(&mut rng, [centre[0] + radius * a.cos(), centre[1] + radius * a.sin(), z])));
    }
    for _ in 0..n / 20 {
        let (a, r) = (uniform(&mut rng) * std::f64::consts::TAU, radius + 0.2 + 3.0 * uniform(&mut rng));
        out.push(place.to_world([centre[0] + r * a.cos(), centre[1] + r * a.sin(), 0.4 * uniform(&mut rng)]));
    }
    out
}

/// A smooth terrain height field (plane plus an undulation), local coordinates.
pub fn terrain_height(x: f64, y: f64) -> f64 {
    let k = std::f64::consts::TAU / 40.0;
    -1.4 + 0.025 * x + 0.004 * y + 0.4 * (k * x).sin() * (0.7 * k * y).cos()
}
