//! Circles as polygons and exact vertical cylinders: the tessellation shared by circular columns, drum
//! footings and the IFC reader's extruded circle profiles, so all of them give the same triangles.

use super::{Body, Quantities};
use crate::base::loft::{self, Cap};
use crate::base::mesh::{self, Mesh, Topology, norm};

/// Default largest gap between a circle and the polygon that stands for it (sagitta), m: 0.1 mm, so the
/// tessellation of a footing biases the deviation analysis by less than a tenth of a millimetre.
pub const CIRCLE_SAGITTA: f64 = 1e-4;

/// An exact vertical cylinder (a footing of constant radius), local coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Cylinder {
    /// Centre of the bottom face.
    pub base: [f64; 3],
    /// Radius, m.
    pub radius: f64,
    /// Height of the top face above the base, m.
    pub height: f64,
}

impl Cylinder {
    /// The closed tessellation: [`circle_prism`] moved to the base.
    pub fn mesh(&self, sagitta: f64) -> Result<Mesh, String> {
        let mut m = circle_prism(self.radius, [0.0, 0.0, self.height], sagitta)?;
        for v in &mut m.vertices {
            *v = mesh::add(*v, self.base);
        }
        Ok(m)
    }
}

/// `n` points of the horizontal circle of radius `r` about `c`, counter-clockwise from +x.
pub fn circle_ring(c: [f64; 3], r: f64, n: usize) -> Vec<[f64; 3]> {
    (0..n)
        .map(|j| {
            let a = std::f64::consts::TAU * j as f64 / n as f64;
            [c[0] + r * a.cos(), c[1] + r * a.sin(), c[2]]
        })
        .collect()
}

/// Vertices per circle so the polygon stays within `sagitta` of the circle (a multiple of 4, at least 16).
pub fn circle_vertices(radius: f64, sagitta: f64) -> usize {
    let half = (1.0 - (sagitta / radius).min(1.0)).acos();
    let n = (std::f64::consts::PI / half.max(1e-3)).ceil() as usize;
    n.div_ceil(4).max(4) * 4
}

/// Longest side band of a circle prism in edge lengths of its polygon.
const PRISM_ASPECT: f64 = 50.0;

/// The closed, outward prism of the circle of `radius` about the origin in the xy plane swept by `sweep`
/// (an extrusion): [`circle_vertices`] per ring for the `sagitta`, fan caps from the ring centres. Shared by
/// the model's cylinders and the IFC reader's extruded circle profiles, so both give the same triangles.
pub fn circle_prism(radius: f64, sweep: [f64; 3], sagitta: f64) -> Result<Mesh, String> {
    if !(radius > 0.0) || sweep[2] == 0.0 {
        return Err(format!(
            "a circle prism needs a positive radius and a sweep out of its plane (radius {radius}, sweep {sweep:?})"
        ));
    }
    let n = circle_vertices(radius, sagitta);
    let base = circle_ring([0.0; 3], radius, n);
    // A tall prism in one band would have needle side triangles (a 15 m column with 25 mm edges: 0.1°):
    // intermediate rings keep every side triangle's smallest angle above about 1°.
    let edge = std::f64::consts::TAU * radius / n as f64;
    let bands = (norm(sweep) / (PRISM_ASPECT * edge)).ceil().max(1.0) as usize;
    let rings: Vec<Vec<[f64; 3]>> = (0..=bands)
        .map(|k| {
            let t = mesh::scale(sweep, k as f64 / bands as f64);
            base.iter().map(|p| mesh::add(*p, t)).collect()
        })
        .collect();
    let mut m = loft::loft(&rings, Cap::Fan)?;
    if sweep[2] < 0.0 {
        m.flip();
    }
    Ok(m)
}

/// The body of an exact cylinder (its tessellation checked) and its quantities as a footing's: length and
/// width the diameter, the height, areas and volume from the radius.
pub(super) fn exact_cylinder(cylinder: Cylinder, sagitta: f64) -> Result<(Body, Quantities), String> {
    let mesh = cylinder.mesh(sagitta)?;
    mesh.check(Topology::Solid)?;
    let (r, height) = (cylinder.radius, cylinder.height);
    let area = std::f64::consts::PI * r * r;
    let lateral = std::f64::consts::TAU * r * height;
    let quantities = Quantities {
        length: 2.0 * r,
        width: Some(2.0 * r),
        height: Some(height),
        cross_section_area: Some(area),
        section_areas: vec![area, area],
        outer_surface_area: lateral,
        gross_surface_area: lateral + 2.0 * area,
        volume: Some(area * height),
    };
    Ok((Body::Cylinder { cylinder, mesh }, quantities))
}
