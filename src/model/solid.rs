//! A modelled element: its body, its quantities computed from that body, and what it carries over from its
//! definition; and the making of one from a body or a loft.

use super::circle::Cylinder;
use super::section::{Section, median_spacing};
use crate::base::loft::{self, Cap};
use crate::base::mesh::{Mesh, Topology, polygon_area};
use crate::element::{ElementClass, ElementDef, FitQuality, Provenance};

/// The shape of a solid.
#[derive(Debug, Clone, PartialEq)]
pub enum Body {
    /// A closed lofted mesh.
    Loft(Mesh),
    /// An exact cylinder; `mesh` is its tessellation (checked like any solid, used by inspection).
    Cylinder {
        /// The cylinder itself (IFC writes it as an extruded circle profile).
        cylinder: Cylinder,
        /// Its closed tessellation.
        mesh: Mesh,
    },
    /// An open surface (terrain); `filled` flags triangles that fill scan holes.
    Surface {
        /// The TIN, triangles counter-clockwise seen from above.
        mesh: Mesh,
        /// Per triangle of `mesh`: whether it fills a hole in the scan.
        filled: Vec<bool>,
    },
}

impl Body {
    /// The triangles of the body, whatever its shape (a cylinder's tessellation).
    pub fn mesh(&self) -> &Mesh {
        match self {
            Body::Loft(m) | Body::Cylinder { mesh: m, .. } | Body::Surface { mesh: m, .. } => m,
        }
    }
}

/// Quantities computed from the body (m, m², m³).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct Quantities {
    /// Along the axis for girders, piers and columns; a footing's longer plan extent (a drum's diameter, a
    /// pad's longer side); 0 for the terrain.
    pub length: f64,
    /// Across a column or footing: its (largest) diameter, a pad's shorter side; none for girders, piers and
    /// the terrain.
    pub width: Option<f64>,
    /// A footing's height, bottom to top; none otherwise.
    pub height: Option<f64>,
    /// Mean cross-section area (volume / length for beams and columns, the base area for footings).
    pub cross_section_area: Option<f64>,
    /// Area of every section the solid was lofted through, in order.
    pub section_areas: Vec<f64>,
    /// Surface without the end faces.
    pub outer_surface_area: f64,
    /// Whole surface.
    pub gross_surface_area: f64,
    /// Enclosed volume; none for the terrain (an open surface).
    pub volume: Option<f64>,
}

/// One modelled element.
#[derive(Debug, Clone, PartialEq)]
pub struct Solid {
    /// The element's stable id (key of derived GUIDs).
    pub id: String,
    /// The element's name people recognise.
    pub name: String,
    /// The element's class.
    pub class: ElementClass,
    /// 1-based number within its class.
    pub index: u32,
    /// Its shape, local coordinates.
    pub body: Body,
    /// Its quantities, computed from `body`.
    pub quantities: Quantities,
    /// The definition's fit quality (with a warning added where modelling left triangles out).
    pub quality: FitQuality,
    /// Where the definition came from.
    pub provenance: Provenance,
    /// Median distance between fitted sections / slices, m (none for terrain).
    pub slice_spacing: Option<f64>,
    /// The sections a lofted body runs through, in order, local coordinates (each ring has the same vertex
    /// count, vertex `j` joined to vertex `j` of the next); empty for cylinders and terrain. IFC4X3 writes
    /// them as the cross-sections of the parametric girder (IfcSectionedSolidHorizontal).
    pub rings: Vec<Vec<[f64; 3]>>,
}

/// Lofts `secs`, checks the mesh, and computes the quantities with `quantities`.
pub(super) fn lofted_solid(
    e: &ElementDef,
    index: u32,
    secs: &[Section],
    cap: Cap,
    quantities: impl Fn(&Mesh, &[Section]) -> Quantities,
) -> Result<Solid, String> {
    if let Some(s) = secs.iter().find(|s| !loft::is_simple(&s.ring)) {
        return Err(format!("the section at station {:.3} m intersects itself (corners out of order?)", s.s));
    }
    let rings: Vec<Vec<[f64; 3]>> = secs.iter().map(|s| s.ring.clone()).collect();
    let mesh = loft::loft(&rings, cap)?;
    mesh.check(Topology::Solid)?;
    let q = quantities(&mesh, secs);
    let mut solid = solid_of(e, index, Body::Loft(mesh), q);
    solid.slice_spacing = median_spacing(secs.iter().map(|s| s.s));
    solid.rings = rings;
    Ok(solid)
}

/// The solid of element `e` with `body` and its `quantities`, number `index` within its class; no slice
/// spacing and no rings until the caller sets them.
pub(super) fn solid_of(e: &ElementDef, index: u32, body: Body, quantities: Quantities) -> Solid {
    Solid {
        id: e.id.clone(),
        name: e.name.clone(),
        class: e.class(),
        index,
        body,
        quantities,
        quality: e.quality.clone(),
        provenance: e.provenance.clone(),
        slice_spacing: None,
        rings: Vec::new(),
    }
}

/// Quantities of a lofted beam or column of axis length `length`.
pub(super) fn beam_quantities(m: &Mesh, secs: &[Section], length: f64) -> Quantities {
    let section_areas: Vec<f64> = secs.iter().map(|s| polygon_area(&s.ring)).collect();
    let ends = section_areas.first().copied().unwrap_or(0.0) + section_areas.last().copied().unwrap_or(0.0);
    let volume = m.volume();
    let area = m.area();
    Quantities {
        length,
        width: None,
        height: None,
        cross_section_area: (length > 0.0).then(|| volume / length),
        section_areas,
        outer_surface_area: area - ends,
        gross_surface_area: area,
        volume: Some(volume),
    }
}
