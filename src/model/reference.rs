//! The model surfaces an inspection compares a scan against, in the model's local frame.
//!
//! Built from a [`Model`] in memory ([`Reference::from_model`]) or read back from asbuilt's own IFC
//! ([`crate::ifc::read`]); kept here, beside the model, so that the IFC reader and the inspection both depend
//! on it and not on each other. The BVH over it is built by inspection ([`crate::inspect`]).

use super::{LocalFrame, Model};
use crate::base::mesh::Mesh;
use crate::cloud::{PointCloud, QUANTA_PER_METRE, QUANTUM};
use crate::element::{AlignmentDef, ElementClass};

/// One element to compare against.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceSolid {
    /// The solid's stable id.
    pub id: String,
    /// The solid's name people recognise.
    pub name: String,
    /// The solid's class, which its tolerances and statistics follow.
    pub class: ElementClass,
    /// Closed outward solid, or an upward open surface (terrain), local coordinates.
    pub mesh: Mesh,
}

/// The model surfaces in a local frame near the origin.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// Bridge name.
    pub bridge: String,
    /// The frame the meshes are local to.
    pub frame: LocalFrame,
    /// One per modelled element.
    pub elements: Vec<ReferenceSolid>,
    /// The girder alignment (world coordinates), when the model holds one: findings name their chainage
    /// along it. Without it they take a straight axis through the girder's surfaces.
    pub alignment: Option<AlignmentDef>,
}

impl Reference {
    /// The solids of a model (the tessellation of exact cylinders).
    pub fn from_model(m: &Model) -> Reference {
        let elements = m
            .solids
            .iter()
            .map(|s| ReferenceSolid {
                id: s.id.clone(),
                name: s.name.clone(),
                class: s.class,
                mesh: s.body.mesh().clone(),
            })
            .collect();
        Reference { bridge: m.bridge.clone(), frame: m.frame, elements, alignment: m.alignment.clone() }
    }

    /// Local coordinates of cloud point `i`, exact to f64 rounding: whole-quantum differences first, so
    /// no projected coordinate (E ≈ 5·10⁵, N ≈ 6.6·10⁶ m) ever meets a float.
    pub fn local_of(&self, cloud: &PointCloud, i: usize) -> [f64; 3] {
        let q = cloud.world_quanta(i);
        let o = self.frame.origin.map(|v| (v * QUANTA_PER_METRE as f64).round() as i64);
        let d = [0, 1, 2].map(|k| (q[k] - o[k]) as f64 * QUANTUM);
        let (s, c) = self.frame.rotation.sin_cos();
        if self.frame.rotation == 0.0 { d } else { [c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]] }
    }
}
