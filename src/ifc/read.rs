//! Reads asbuilt's own IFC4 back into the inspection [`Reference`] (`asbuilt inspect --model bridge.ifc`).
//!
//! The file is parsed by [`super::step_read`]; then every IfcBeam, IfcColumn, IfcFooting and
//! IfcGeographicElement is resolved the way [`super::ifc4`] writes it:
//! - its IfcLocalPlacement chain (each an IfcAxis2Placement3D: Location, Axis, RefDirection) into one
//!   rigid transform;
//! - the items of its 'Body' IfcShapeRepresentation into triangles: IfcTriangulatedFaceSet (an
//!   IfcCartesianPointList3D and 1-based CoordIndex) and IfcExtrudedAreaSolid of an IfcCircleProfileDef,
//!   tessellated by [`crate::model::circle_prism`] with the model's [`CIRCLE_SAGITTA`] (0.1 mm: the chord
//!   error stays under a tenth of a millimetre, and the triangles are the very ones the model built);
//! - the local coordinates are put in the frame of the IfcMapConversion (Eastings, Northings,
//!   OrthogonalHeight, rotation from XAxisAbscissa / XAxisOrdinate; Scale applied to the local
//!   coordinates), which is the frame the writer took them from.
//!
//! The element id is the Tag (the writer's element id), the name the Name, the class the entity type.
//! An element or item it does not understand is left out with a warning naming its `#id`; a file without
//! any usable element is an error.

use super::step_read::{self, Data, Instance, Value};
use crate::base::mesh::{Mesh, cross, dot, norm};
use crate::element::ElementClass;
use crate::model::reference::{Reference, ReferenceSolid};
use crate::model::{CIRCLE_SAGITTA, LocalFrame, circle_prism};
use crate::{Error, Result};
use std::path::Path;

/// The model read from an IFC file, and what was left out.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The elements' meshes and the frame, as inspection compares them with the scan.
    pub reference: Reference,
    /// What was left out or assumed (a body item that could not be read, no IfcMapConversion), for the user.
    pub warnings: Vec<String>,
}

/// Reads `path` (asbuilt's IFC4) into a reference for inspection.
pub fn read(path: &Path) -> Result<Loaded> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, "read", e))?;
    let text = String::from_utf8_lossy(&bytes);
    let data = step_read::parse(&text).map_err(|e| Error::at_line(path, e.line, e.reason))?;
    reference(&data).map_err(|reason| Error::in_file(path, reason))
}

/// A rigid transform: `p ↦ origin + x·p₀ + y·p₁ + z·p₂`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Placement {
    axes: [[f64; 3]; 3],
    origin: [f64; 3],
}

const IDENTITY: Placement = Placement { axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], origin: [0.0; 3] };

impl Placement {
    fn direction(&self, p: [f64; 3]) -> [f64; 3] {
        let [x, y, z] = self.axes;
        // Written so that the identity gives back p bit for bit (1·v + 0 + 0).
        [0, 1, 2].map(|k| x[k] * p[0] + y[k] * p[1] + z[k] * p[2])
    }
    fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let d = self.direction(p);
        [0, 1, 2].map(|k| self.origin[k] + d[k])
    }
    /// `self ∘ inner`: inner first.
    fn then(&self, inner: &Placement) -> Placement {
        Placement { axes: inner.axes.map(|a| self.direction(a)), origin: self.apply(inner.origin) }
    }
    fn mirrors(&self) -> bool {
        dot(cross(self.axes[0], self.axes[1]), self.axes[2]) < 0.0
    }
}

type W<T> = std::result::Result<T, String>;

/// The instance `id`, of one of the `keywords`.
fn entity<'a>(data: &'a Data, id: u32, keywords: &[&str]) -> W<&'a Instance> {
    let i = data.get(id).ok_or_else(|| format!("#{id} is referenced but not defined"))?;
    if keywords.contains(&i.keyword.as_str()) {
        Ok(i)
    } else {
        Err(format!("#{id} is {}, expected {}", i.keyword, keywords.join(" or ")))
    }
}

fn attr(i: &Instance, k: usize) -> W<&Value> {
    i.attributes.get(k).ok_or_else(|| {
        format!("#{} {} has {} attributes, attribute {} missing", i.id, i.keyword, i.attributes.len(), k + 1)
    })
}

fn reference_at(i: &Instance, k: usize) -> W<Option<u32>> {
    match attr(i, k)? {
        Value::Null => Ok(None),
        v => v
            .reference()
            .map(Some)
            .ok_or_else(|| format!("#{} {}: attribute {} should be a reference", i.id, i.keyword, k + 1)),
    }
}

fn number_at(i: &Instance, k: usize) -> W<Option<f64>> {
    match attr(i, k)? {
        Value::Null => Ok(None),
        v => v
            .number()
            .filter(|x| x.is_finite())
            .map(Some)
            .ok_or_else(|| format!("#{} {}: attribute {} should be a number", i.id, i.keyword, k + 1)),
    }
}

fn text_at(i: &Instance, k: usize) -> Option<String> {
    i.attributes.get(k).and_then(Value::text).map(String::from)
}

/// A list of numbers of length `n`.
fn numbers(v: &Value, n: usize, what: &str) -> W<Vec<f64>> {
    let l = v.list().ok_or_else(|| format!("{what} should be a list"))?;
    let out: Vec<f64> = l.iter().filter_map(Value::number).collect();
    if out.len() != l.len() || !(1..=n).contains(&out.len()) || out.iter().any(|x| !x.is_finite()) {
        return Err(format!("{what} should hold 1 to {n} finite numbers"));
    }
    Ok(out)
}

fn point(data: &Data, id: u32) -> W<[f64; 3]> {
    let p = entity(data, id, &["IFCCARTESIANPOINT"])?;
    let c = numbers(attr(p, 0)?, 3, &format!("#{id} coordinates"))?;
    Ok([c[0], c.get(1).copied().unwrap_or(0.0), c.get(2).copied().unwrap_or(0.0)])
}

fn direction(data: &Data, id: u32) -> W<[f64; 3]> {
    let d = entity(data, id, &["IFCDIRECTION"])?;
    let c = numbers(attr(d, 0)?, 3, &format!("#{id} direction ratios"))?;
    let v = [c[0], c.get(1).copied().unwrap_or(0.0), c.get(2).copied().unwrap_or(0.0)];
    let n = norm(v);
    if n == 0.0 {
        return Err(format!("#{id} is a zero direction"));
    }
    // Unit vectors as written stay exact.
    Ok(if n == 1.0 { v } else { v.map(|c| c / n) })
}

/// IfcAxis2Placement3D: z = Axis (default +z), x = RefDirection made normal to z (default +x), y = z × x.
fn axis2_placement(data: &Data, id: u32) -> W<Placement> {
    let a = entity(data, id, &["IFCAXIS2PLACEMENT3D"])?;
    let origin = point(data, reference_at(a, 0)?.ok_or_else(|| format!("#{id} has no Location"))?)?;
    let z = reference_at(a, 1)?.map(|d| direction(data, d)).transpose()?.unwrap_or([0.0, 0.0, 1.0]);
    let r = reference_at(a, 2)?.map(|d| direction(data, d)).transpose()?.unwrap_or([1.0, 0.0, 0.0]);
    let along = dot(r, z);
    let x = if along == 0.0 { r } else { [0, 1, 2].map(|k| r[k] - along * z[k]) };
    let n = norm(x);
    if n < 1e-9 {
        return Err(format!("#{id}: RefDirection is parallel to Axis"));
    }
    let x = if n == 1.0 { x } else { x.map(|c| c / n) };
    Ok(Placement { axes: [x, cross(z, x), z], origin })
}

/// The whole IfcLocalPlacement chain of `id` (relative placements, outermost last).
fn local_placement(data: &Data, id: u32) -> W<Placement> {
    let mut chain = Vec::new();
    let mut next = Some(id);
    while let Some(id) = next {
        if chain.len() > 64 {
            return Err(format!("#{id}: IfcLocalPlacement chain longer than 64 (a cycle?)"));
        }
        let p = entity(data, id, &["IFCLOCALPLACEMENT"])?;
        let rel = reference_at(p, 1)?.ok_or_else(|| format!("#{id} has no RelativePlacement"))?;
        chain.push(axis2_placement(data, rel)?);
        next = reference_at(p, 0)?;
    }
    Ok(chain.iter().rev().fold(IDENTITY, |outer, inner| outer.then(inner)))
}

/// The triangles of one representation item in its own coordinates.
fn item_mesh(data: &Data, id: u32) -> W<Mesh> {
    let i = data.get(id).ok_or_else(|| format!("#{id} is referenced but not defined"))?;
    match i.keyword.as_str() {
        "IFCTRIANGULATEDFACESET" => face_set(data, i),
        "IFCEXTRUDEDAREASOLID" => extruded_circle(data, i),
        other => Err(format!(
            "#{id}: {other} is not a body item asbuilt reads (IfcTriangulatedFaceSet, IfcExtrudedAreaSolid)"
        )),
    }
}

fn face_set(data: &Data, i: &Instance) -> W<Mesh> {
    let list = entity(
        data,
        reference_at(i, 0)?.ok_or_else(|| format!("#{} has no Coordinates", i.id))?,
        &["IFCCARTESIANPOINTLIST3D"],
    )?;
    let coords = attr(list, 0)?.list().ok_or_else(|| format!("#{} CoordList should be a list", list.id))?;
    let vertices = coords
        .iter()
        .enumerate()
        .map(|(k, c)| {
            numbers(c, 3, &format!("#{} point {}", list.id, k + 1)).and_then(|v| {
                if v.len() == 3 {
                    Ok([v[0], v[1], v[2]])
                } else {
                    Err(format!("#{} point {} is not 3D", list.id, k + 1))
                }
            })
        })
        .collect::<W<Vec<_>>>()?;
    let index = attr(i, 3)?.list().ok_or_else(|| format!("#{} CoordIndex should be a list", i.id))?;
    let n = vertices.len() as i64;
    let triangles = index
        .iter()
        .enumerate()
        .map(|(k, t)| {
            let t = t
                .list()
                .filter(|t| t.len() == 3)
                .ok_or_else(|| format!("#{} CoordIndex[{}] is not a triple", i.id, k + 1))?;
            let mut out = [0u32; 3];
            for (o, v) in out.iter_mut().zip(t) {
                match v {
                    Value::Integer(j) if (1..=n).contains(j) => *o = (*j - 1) as u32,
                    _ => return Err(format!("#{} CoordIndex[{}] holds {v:?}, not an index 1..{n}", i.id, k + 1)),
                }
            }
            Ok(out)
        })
        .collect::<W<Vec<_>>>()?;
    if triangles.is_empty() {
        return Err(format!("#{} has no triangles", i.id));
    }
    Ok(Mesh { vertices, triangles })
}

/// IfcExtrudedAreaSolid of an IfcCircleProfileDef (optionally placed in its plane), in the solid's Position.
fn extruded_circle(data: &Data, i: &Instance) -> W<Mesh> {
    let profile = entity(
        data,
        reference_at(i, 0)?.ok_or_else(|| format!("#{} has no SweptArea", i.id))?,
        &["IFCCIRCLEPROFILEDEF"],
    )
    .map_err(|e| format!("#{}: {e} (the only profile asbuilt writes)", i.id))?;
    let radius =
        number_at(profile, 3)?.filter(|r| *r > 0.0).ok_or_else(|| format!("#{} has no positive Radius", profile.id))?;
    let in_plane = match reference_at(profile, 2)? {
        None => IDENTITY,
        Some(p) => {
            let a = entity(data, p, &["IFCAXIS2PLACEMENT2D"])?;
            let o = point(data, reference_at(a, 0)?.ok_or_else(|| format!("#{p} has no Location"))?)?;
            Placement { origin: [o[0], o[1], 0.0], ..IDENTITY } // a circle does not turn with its RefDirection
        }
    };
    let position = reference_at(i, 1)?.map(|p| axis2_placement(data, p)).transpose()?.unwrap_or(IDENTITY);
    let dir = direction(data, reference_at(i, 2)?.ok_or_else(|| format!("#{} has no ExtrudedDirection", i.id))?)?;
    let depth = number_at(i, 3)?.filter(|d| *d > 0.0).ok_or_else(|| format!("#{} has no positive Depth", i.id))?;
    let sweep = dir.map(|c| c * depth);
    let mut mesh = circle_prism(radius, sweep, CIRCLE_SAGITTA).map_err(|e| format!("#{}: {e}", i.id))?;
    transform(&mut mesh, &position.then(&in_plane));
    Ok(mesh)
}

fn transform(mesh: &mut Mesh, p: &Placement) {
    if *p == IDENTITY {
        return;
    }
    for v in &mut mesh.vertices {
        *v = p.apply(*v);
    }
    if p.mirrors() {
        mesh.flip();
    }
}

/// The 'Body' representation of a product (or its only one), as one mesh in model coordinates.
fn body(data: &Data, product: &Instance, warnings: &mut Vec<String>) -> W<Mesh> {
    let shape = reference_at(product, 6)?.ok_or("it has no Representation")?;
    let shape = entity(data, shape, &["IFCPRODUCTDEFINITIONSHAPE"])?;
    let reps: Vec<&Instance> = attr(shape, 2)?
        .list()
        .ok_or_else(|| format!("#{} Representations should be a list", shape.id))?
        .iter()
        .filter_map(Value::reference)
        .map(|r| entity(data, r, &["IFCSHAPEREPRESENTATION"]))
        .collect::<W<_>>()?;
    let rep = match reps.iter().find(|r| text_at(r, 1).as_deref() == Some("Body")) {
        Some(r) => *r,
        None if reps.len() == 1 => reps[0],
        None => return Err(format!("#{} has no 'Body' shape representation", shape.id)),
    };
    let placement = reference_at(product, 5)?.map(|p| local_placement(data, p)).transpose()?.unwrap_or(IDENTITY);
    let mut mesh = Mesh::default();
    for item in attr(rep, 3)?
        .list()
        .ok_or_else(|| format!("#{} Items should be a list", rep.id))?
        .iter()
        .filter_map(Value::reference)
    {
        match item_mesh(data, item) {
            Ok(mut m) => {
                transform(&mut m, &placement);
                let base = mesh.vertices.len() as u32;
                mesh.vertices.extend(m.vertices);
                mesh.triangles.extend(m.triangles.iter().map(|t| t.map(|k| k + base)));
            }
            Err(e) => warnings.push(format!("#{} {}: body item left out: {e}", product.id, product.keyword)),
        }
    }
    if mesh.triangles.is_empty() {
        return Err(format!("#{} has no body item asbuilt reads", rep.id));
    }
    Ok(mesh)
}

/// The georeferencing: frame of the first IfcMapConversion and its scale (identity without one).
fn map_conversion(data: &Data, warnings: &mut Vec<String>) -> W<(LocalFrame, f64)> {
    let mut ids: Vec<u32> = data.instances.values().filter(|i| i.keyword == "IFCMAPCONVERSION").map(|i| i.id).collect();
    ids.sort_unstable();
    let Some(&id) = ids.first() else {
        // asbuilt writes no IfcMapConversion without a CRS; the local origin is then in 'Asbuilt_Project'.
        let property = |name: &str| {
            data.instances
                .values()
                .filter(|i| i.keyword == "IFCPROPERTYSINGLEVALUE" && text_at(i, 0).as_deref() == Some(name))
                .find_map(|i| match i.attributes.get(2) {
                    Some(Value::Typed(_, v)) => v.number().filter(|x| x.is_finite()),
                    _ => None,
                })
        };
        if let (Some(e), Some(n), Some(h)) =
            (property("LocalOriginEastings"), property("LocalOriginNorthings"), property("LocalOriginHeight"))
        {
            warnings.push("no IfcMapConversion (no CRS): the local origin is taken from 'Asbuilt_Project'".into());
            return Ok((LocalFrame { origin: [e, n, h], rotation: property("LocalRotation").unwrap_or(0.0) }, 1.0));
        }
        warnings.push("no IfcMapConversion: the model coordinates are taken as projected coordinates".into());
        return Ok((LocalFrame { origin: [0.0; 3], rotation: 0.0 }, 1.0));
    };
    let m = &data.instances[&id];
    let need = |k: usize, what: &str| number_at(m, k)?.ok_or_else(|| format!("#{id} IfcMapConversion has no {what}"));
    let origin = [need(2, "Eastings")?, need(3, "Northings")?, need(4, "OrthogonalHeight")?];
    let (a, o) = (number_at(m, 5)?.unwrap_or(1.0), number_at(m, 6)?.unwrap_or(0.0));
    if a == 0.0 && o == 0.0 {
        return Err(format!("#{id} IfcMapConversion: XAxisAbscissa and XAxisOrdinate are both 0"));
    }
    let scale = number_at(m, 7)?.unwrap_or(1.0);
    if !(scale > 0.0) {
        return Err(format!("#{id} IfcMapConversion: Scale {scale} is not positive"));
    }
    Ok((LocalFrame { origin, rotation: o.atan2(a) }, scale))
}

/// Element classes by entity type.
fn class_of(keyword: &str) -> Option<ElementClass> {
    match keyword {
        "IFCBEAM" => Some(ElementClass::Girder),
        "IFCCOLUMN" => Some(ElementClass::Pier),
        "IFCFOOTING" => Some(ElementClass::Foundation),
        "IFCGEOGRAPHICELEMENT" => Some(ElementClass::Terrain),
        _ => None,
    }
}

/// The reference held by parsed IFC data; the error says why nothing could be used.
pub fn reference(data: &Data) -> W<Loaded> {
    let mut warnings = Vec::new();
    let (frame, scale) = map_conversion(data, &mut warnings)?;
    let mut products: Vec<(&Instance, ElementClass)> =
        data.instances.values().filter_map(|i| class_of(&i.keyword).map(|c| (i, c))).collect();
    products.sort_by_key(|(i, _)| i.id);
    let mut elements = Vec::new();
    for (p, class) in products {
        match body(data, p, &mut warnings) {
            Ok(mut mesh) => {
                if scale != 1.0 {
                    mesh.vertices.iter_mut().for_each(|v| *v = v.map(|c| c * scale));
                }
                let name = text_at(p, 2).unwrap_or_default();
                let id = text_at(p, 7).or_else(|| text_at(p, 0)).unwrap_or_else(|| format!("#{}", p.id));
                elements.push(ReferenceSolid { id, name, class, mesh });
            }
            Err(e) => {
                warnings.push(format!("#{} {} '{}' left out: {e}", p.id, p.keyword, text_at(p, 2).unwrap_or_default()))
            }
        }
    }
    if elements.is_empty() {
        let mut reason =
            "no usable element (IfcBeam, IfcColumn, IfcFooting or IfcGeographicElement with a body asbuilt reads)"
                .to_string();
        if !warnings.is_empty() {
            reason = format!("{reason}: {}", warnings.join("; "));
        }
        return Err(reason);
    }
    let mut projects: Vec<&Instance> = data.instances.values().filter(|i| i.keyword == "IFCPROJECT").collect();
    projects.sort_by_key(|i| i.id);
    let bridge = projects.first().and_then(|p| text_at(p, 2)).unwrap_or_default();
    Ok(Loaded { reference: Reference { bridge, frame, elements }, warnings })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placements_compose_inner_first_and_the_identity_is_exact() {
        let turn = Placement { axes: [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], origin: [10.0, 0.0, 0.0] };
        let shift = Placement { origin: [1.0, 2.0, 3.0], ..IDENTITY };
        assert_eq!(turn.then(&shift).apply([0.0; 3]), [8.0, 1.0, 3.0]);
        let p = [0.1 + 0.2, -1e-300, 6.6e6];
        assert_eq!(IDENTITY.apply(p).map(f64::to_bits), p.map(f64::to_bits));
        assert!(!turn.mirrors());
    }
}
