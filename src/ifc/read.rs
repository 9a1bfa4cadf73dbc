//! Reads an IFC file back into the inspection [`Reference`] (`asbuilt inspect --model bridge.ifc`): asbuilt's
//! own IFC4 / IFC 4.3, or a model another tool wrote (Revit, Bonsai, Tekla, GeometryGym, an IFC opened in one
//! of them and exported again).
//!
//! The file is parsed by [`super::step_read`]; its units by [`super::units`]. Every physical element
//! (see [`class_of`]: beams, members, slabs and plates are compared as girder; columns, walls and piers as
//! pier; footings and piles as foundation; geographic elements and earthworks as terrain; every other
//! element class as "other", named in the report) is resolved:
//! - the items asbuilt writes are read here, to the very triangles the model built: the IfcLocalPlacement
//!   chain (each an IfcAxis2Placement3D) into one rigid transform; IfcTriangulatedFaceSet (an
//!   IfcCartesianPointList3D and 1-based CoordIndex) and IfcExtrudedAreaSolid of an IfcCircleProfileDef,
//!   tessellated by [`crate::model::circle_prism`] with the model's [`CIRCLE_SAGITTA`] (0.1 mm, in the
//!   file's length unit, so that a model re-exported in millimetres gives the very same polygon);
//! - a product with any other body item, or with openings, is meshed by the geometry kernel
//!   ([`super::kernel`]: extruded and revolved profiles of every kind, face sets, breps, mapped items,
//!   booleans, alignment-based sections);
//! - lengths are put in metres by the file's length unit (SI prefix or conversion-based unit), and the
//!   model coordinates in the frame of the IfcMapConversion (Eastings, Northings, OrthogonalHeight in the
//!   IfcProjectedCRS's MapUnit, rotation from XAxisAbscissa / XAxisOrdinate, Scale from the file's length unit
//!   to the map unit; in IFC2X3 the property sets ePSet_MapConversion and ePSet_ProjectedCRS), which is the
//!   frame the writer took them from.
//!
//! The element id is the Tag (the writer's element id), else the GlobalId; the name the Name, the class
//! follows the entity type. An element that cannot be read is left out with a warning naming its `#id`,
//! class, representation type and the items or profiles that stopped it; a file without any usable element
//! is an error that lists them all.

use super::step_read::{self, Data, Instance, Value};
use super::{kernel, units};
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
    reference(&data, &text).map_err(|reason| Error::in_file(path, reason))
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

/// The triangles of one representation item in its own coordinates, where it is one of the two items
/// asbuilt writes (`None` otherwise: the geometry kernel meshes it).
fn item_mesh(data: &Data, id: u32, metres_per_unit: f64) -> W<Option<Mesh>> {
    let i = data.get(id).ok_or_else(|| format!("#{id} is referenced but not defined"))?;
    match i.keyword.as_str() {
        "IFCTRIANGULATEDFACESET" if face_set_is_plain(i) => face_set(data, i).map(Some),
        "IFCEXTRUDEDAREASOLID" if swept_circle(data, i) => extruded_circle(data, i, metres_per_unit).map(Some),
        _ => Ok(None),
    }
}

/// An IfcTriangulatedFaceSet as asbuilt writes it: no PnIndex remapping the points.
fn face_set_is_plain(i: &Instance) -> bool {
    matches!(i.attributes.get(4), None | Some(Value::Null))
}

/// An IfcExtrudedAreaSolid of an IfcCircleProfileDef, the profile asbuilt writes.
fn swept_circle(data: &Data, i: &Instance) -> bool {
    i.attributes
        .first()
        .and_then(Value::reference)
        .and_then(|p| data.get(p))
        .is_some_and(|p| p.keyword == "IFCCIRCLEPROFILEDEF")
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
fn extruded_circle(data: &Data, i: &Instance, metres_per_unit: f64) -> W<Mesh> {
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
    let sagitta = CIRCLE_SAGITTA / metres_per_unit;
    let mut mesh = circle_prism(radius, sweep, sagitta).map_err(|e| format!("#{}: {e}", i.id))?;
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

/// The 'Body' shape representation of a product (or its only one).
fn body_representation<'a>(data: &'a Data, product: &Instance) -> W<&'a Instance> {
    let shape = reference_at(product, 6)?.ok_or("it has no Representation")?;
    let shape = entity(data, shape, &["IFCPRODUCTDEFINITIONSHAPE"])?;
    let reps: Vec<&Instance> = attr(shape, 2)?
        .list()
        .ok_or_else(|| format!("#{} Representations should be a list", shape.id))?
        .iter()
        .filter_map(Value::reference)
        .map(|r| entity(data, r, &["IFCSHAPEREPRESENTATION"]))
        .collect::<W<_>>()?;
    match reps.iter().find(|r| text_at(r, 1).as_deref() == Some("Body")) {
        Some(r) => Ok(*r),
        None if reps.len() == 1 => Ok(reps[0]),
        None => Err(format!("#{} has no 'Body' shape representation", shape.id)),
    }
}

fn items(rep: &Instance) -> W<Vec<u32>> {
    Ok(attr(rep, 3)?
        .list()
        .ok_or_else(|| format!("#{} Items should be a list", rep.id))?
        .iter()
        .filter_map(Value::reference)
        .collect())
}

/// What a body holds, for the messages: its RepresentationType and each item's type, with the profile of
/// a swept solid and the source of a mapped item (`'SweptSolid' #40 IFCEXTRUDEDAREASOLID of
/// IFCISHAPEPROFILEDEF`).
fn describe(data: &Data, rep: &Instance) -> String {
    let kind = text_at(rep, 2).map_or_else(|| "no RepresentationType".into(), |t| format!("'{t}'"));
    let items: Vec<String> = items(rep).unwrap_or_default().iter().map(|&i| describe_item(data, i, 0)).collect();
    format!("body #{} {kind}: {}", rep.id, items.join(", "))
}

fn describe_item(data: &Data, id: u32, depth: usize) -> String {
    let Some(i) = data.get(id) else { return format!("#{id} (undefined)") };
    let of = |k: usize| i.attributes.get(k).and_then(Value::reference).and_then(|r| data.get(r));
    match i.keyword.as_str() {
        "IFCMAPPEDITEM" if depth < 4 => {
            let source = of(0).and_then(|m| m.attributes.get(1)).and_then(Value::reference).and_then(|r| data.get(r));
            let inner = source.map(|r| items(r).unwrap_or_default()).unwrap_or_default();
            let inner: Vec<String> = inner.iter().map(|&k| describe_item(data, k, depth + 1)).collect();
            format!("#{id} IFCMAPPEDITEM of ({})", inner.join(", "))
        }
        k if k.ends_with("AREASOLID") || k.ends_with("AREASOLIDTAPERED") => match of(0) {
            Some(p) => format!("#{id} {k} of {}", p.keyword),
            None => format!("#{id} {k}"),
        },
        k => format!("#{id} {k}"),
    }
}

/// The body of a product in model coordinates (file units), where every item is one asbuilt writes and it
/// has no opening; `None` when the geometry kernel is needed.
fn own_body(data: &Data, product: &Instance, rep: &Instance, metres_per_unit: f64) -> W<Option<Mesh>> {
    let mut meshes = Vec::new();
    for item in items(rep)? {
        match item_mesh(data, item, metres_per_unit)? {
            Some(m) => meshes.push(m),
            None => return Ok(None),
        }
    }
    let placement = reference_at(product, 5)?.map(|p| local_placement(data, p)).transpose()?.unwrap_or(IDENTITY);
    let mut mesh = Mesh::default();
    for mut m in meshes {
        transform(&mut m, &placement);
        let base = mesh.vertices.len() as u32;
        mesh.vertices.extend(m.vertices);
        mesh.triangles.extend(m.triangles.iter().map(|t| t.map(|k| k + base)));
    }
    if mesh.triangles.is_empty() {
        return Err(format!("body #{} has no item", rep.id));
    }
    Ok(Some(mesh))
}

/// The parameters of a map conversion as written, in file and map units.
struct Conversion {
    /// What it was read from, for messages (`#12 IfcMapConversion`, `ePSet_MapConversion #40`).
    source: String,
    origin: [f64; 3],
    abscissa: f64,
    ordinate: f64,
    scale: Option<f64>,
    /// IfcMapConversionScaled's FactorX, FactorY, FactorZ (else 1): the grid's scale per axis.
    factors: [f64; 3],
    /// Metres per map unit, where the CRS names one.
    map_unit: Option<f64>,
}

/// The target CRS's map unit (metres per unit), where it is an IfcProjectedCRS naming one.
fn target_map_unit(data: &Data, operation: &Instance) -> W<Option<f64>> {
    let crs = reference_at(operation, 1)?.and_then(|c| data.get(c)).filter(|c| c.keyword == "IFCPROJECTEDCRS");
    Ok(crs.map(|c| units::map_unit(data, c)).transpose()?.flatten())
}

/// The first coordinate operation (IFC4, IFC 4.3): IfcMapConversion, IfcMapConversionScaled, or an
/// IfcRigidOperation in lengths (one in angles goes to a geographic CRS: no projected frame, `None`).
fn map_conversion_entity(data: &Data, warnings: &mut Vec<String>) -> W<Option<Conversion>> {
    const OPERATIONS: [&str; 3] = ["IFCMAPCONVERSION", "IFCMAPCONVERSIONSCALED", "IFCRIGIDOPERATION"];
    let Some(m) = data.instances.values().filter(|i| OPERATIONS.contains(&i.keyword.as_str())).min_by_key(|i| i.id)
    else {
        return Ok(None);
    };
    let id = m.id;
    if m.keyword == "IFCRIGIDOPERATION" {
        let length = |k: usize| match m.attributes.get(k) {
            Some(Value::Typed(t, v)) if t == "IFCLENGTHMEASURE" => v.number(),
            Some(v) => v.number(),
            None => None,
        };
        let (Some(e), Some(n)) = (length(2), length(3)) else {
            warnings.push(format!(
                "#{id} IfcRigidOperation gives geographic angles, not a projected frame: the model coordinates \
                 are taken as projected coordinates"
            ));
            return Ok(None);
        };
        return Ok(Some(Conversion {
            source: format!("#{id} IfcRigidOperation"),
            origin: [e, n, number_at(m, 4)?.unwrap_or(0.0)],
            abscissa: 1.0,
            ordinate: 0.0,
            scale: Some(1.0),
            factors: [1.0; 3],
            map_unit: target_map_unit(data, m)?,
        }));
    }
    let need = |k: usize, what: &str| number_at(m, k)?.ok_or_else(|| format!("#{id} IfcMapConversion has no {what}"));
    let origin = [need(2, "Eastings")?, need(3, "Northings")?, need(4, "OrthogonalHeight")?];
    let factors = if m.keyword == "IFCMAPCONVERSIONSCALED" {
        let f = [number_at(m, 8)?, number_at(m, 9)?, number_at(m, 10)?].map(|x| x.unwrap_or(1.0));
        if f.iter().any(|x| !(*x > 0.0)) {
            return Err(format!("#{id} IfcMapConversionScaled: FactorX, FactorY, FactorZ must be positive"));
        }
        f
    } else {
        [1.0; 3]
    };
    Ok(Some(Conversion {
        source: format!("#{id} {}", if factors == [1.0; 3] { "IfcMapConversion" } else { "IfcMapConversionScaled" }),
        origin,
        abscissa: number_at(m, 5)?.unwrap_or(1.0),
        ordinate: number_at(m, 6)?.unwrap_or(0.0),
        scale: number_at(m, 7)?,
        factors,
        map_unit: target_map_unit(data, m)?,
    }))
}

/// The single values of the first property set named `name`, by property name.
fn property_set(data: &Data, name: &str) -> Option<(u32, std::collections::HashMap<String, Value>)> {
    let set = data
        .instances
        .values()
        .filter(|i| i.keyword == "IFCPROPERTYSET" && text_at(i, 2).as_deref() == Some(name))
        .min_by_key(|i| i.id)?;
    let values = set
        .attributes
        .get(4)
        .and_then(Value::list)
        .unwrap_or_default()
        .iter()
        .filter_map(Value::reference)
        .filter_map(|r| data.get(r))
        .filter(|p| p.keyword == "IFCPROPERTYSINGLEVALUE")
        .filter_map(|p| Some((text_at(p, 0)?, p.attributes.get(2)?.clone())))
        .collect();
    Some((set.id, values))
}

/// IFC2X3's georeferencing (buildingSMART's "User Guide for Geo-referencing in IFC", as Revit writes it):
/// the property sets ePSet_MapConversion and ePSet_ProjectedCRS (MapUnit a unit name such as METRE).
fn map_conversion_pset(data: &Data) -> W<Option<Conversion>> {
    let Some((id, p)) = property_set(data, "ePSet_MapConversion") else { return Ok(None) };
    let number = |k: &str| match p.get(k) {
        Some(Value::Typed(_, v)) => v.number().filter(|x| x.is_finite()),
        Some(v) => v.number().filter(|x| x.is_finite()),
        None => None,
    };
    let need = |k: &str| number(k).ok_or_else(|| format!("ePSet_MapConversion #{id} has no number {k}"));
    let map_unit = property_set(data, "ePSet_ProjectedCRS").and_then(|(crs, q)| {
        let name = q.get("MapUnit").and_then(Value::text)?.to_ascii_uppercase().replace(['_', ' '], "");
        let f = match name.as_str() {
            "METRE" | "METER" | "M" => 1.0,
            "MILLIMETRE" | "MILLIMETER" | "MM" => 1e-3,
            "CENTIMETRE" | "CENTIMETER" | "CM" => 1e-2,
            "FOOT" | "FEET" | "FT" => 0.3048,
            "USSURVEYFOOT" => 1200.0 / 3937.0,
            _ => {
                return Some(Err(format!(
                    "ePSet_ProjectedCRS #{crs}: MapUnit '{name}' is not a length unit asbuilt knows"
                )));
            }
        };
        Some(Ok(f))
    });
    Ok(Some(Conversion {
        source: format!("ePSet_MapConversion #{id}"),
        origin: [need("Eastings")?, need("Northings")?, need("OrthogonalHeight")?],
        abscissa: number("XAxisAbscissa").unwrap_or(1.0),
        ordinate: number("XAxisOrdinate").unwrap_or(0.0),
        scale: number("Scale"),
        factors: [1.0; 3],
        map_unit: map_unit.transpose()?,
    }))
}

/// The frame of the file without georeferencing: asbuilt's 'Asbuilt_Project' origin (written when there is
/// no CRS), else the model coordinates as they are.
fn no_conversion(data: &Data, units: &units::Units, warnings: &mut Vec<String>) -> (LocalFrame, [f64; 3]) {
    let property = |name: &str| {
        data.instances
            .values()
            .filter(|i| i.keyword == "IFCPROPERTYSINGLEVALUE" && text_at(i, 0).as_deref() == Some(name))
            .find_map(|i| match i.attributes.get(2) {
                Some(Value::Typed(t, v)) => {
                    let unit = if t == "IFCLENGTHMEASURE" { units.length } else { 1.0 };
                    v.number().filter(|x| x.is_finite()).map(|x| x * unit)
                }
                _ => None,
            })
    };
    if let (Some(e), Some(n), Some(h)) =
        (property("LocalOriginEastings"), property("LocalOriginNorthings"), property("LocalOriginHeight"))
    {
        warnings.push("no IfcMapConversion (no CRS): the local origin is taken from 'Asbuilt_Project'".into());
        return (LocalFrame { origin: [e, n, h], rotation: property("LocalRotation").unwrap_or(0.0) }, [1.0; 3]);
    }
    warnings.push("no IfcMapConversion: the model coordinates are taken as projected coordinates".into());
    (LocalFrame { origin: [0.0; 3], rotation: 0.0 }, [1.0; 3])
}

/// The georeferencing: the frame of the map conversion in metres, and the factors (per model axis) from the
/// file's model coordinates (metres, by its length unit) to that frame (identity without one).
fn map_conversion(data: &Data, units: &units::Units, warnings: &mut Vec<String>) -> W<(LocalFrame, [f64; 3])> {
    let conversion = match map_conversion_entity(data, warnings)? {
        Some(c) => c,
        None => match map_conversion_pset(data)? {
            Some(c) => c,
            None => return Ok(no_conversion(data, units, warnings)),
        },
    };
    let Conversion { source, origin, abscissa: a, ordinate: o, scale, factors, map_unit } = conversion;
    if a == 0.0 && o == 0.0 {
        return Err(format!("{source}: XAxisAbscissa and XAxisOrdinate are both 0"));
    }
    // Without a MapUnit the map is in the project's length unit.
    let map_unit = map_unit.unwrap_or(units.length);
    // Scale takes model coordinates (file units) to map units. A file that leaves it out while its units
    // differ (millimetres to a metre grid, as some exporters write) means the unit ratio, not 1000 times.
    let scale = match scale {
        Some(s) if s > 0.0 => s,
        Some(s) => return Err(format!("{source}: Scale {s} is not positive")),
        None if (units.length / map_unit - 1.0).abs() > 1e-9 => {
            warnings.push(format!(
                "{source} has no Scale while the length unit ({}) is not the map unit: \
                 the unit ratio {} is taken as the Scale",
                units.length_name,
                units.length / map_unit
            ));
            units.length / map_unit
        }
        None => 1.0,
    };
    // Model metres → map metres: divide out the length unit, apply Scale (to map units), then the map unit.
    let factor = scale * map_unit / units.length;
    Ok((LocalFrame { origin: origin.map(|c| c * map_unit), rotation: o.atan2(a) }, factors.map(|f| f * factor)))
}

/// The inspection class of an entity type; `None` for what is not a physical element (spatial structure,
/// openings, annotations, grids, alignments, ports, virtual elements).
///
/// Bridges exported by other tools name their parts in many ways: girders and deck slabs as IfcBeam,
/// IfcMember, IfcSlab or IfcPlate; piers and abutment walls as IfcColumn or IfcWall; footings and piles as
/// IfcFooting, IfcPile, IfcDeepFoundation, IfcCaissonFoundation; the ground as IfcGeographicElement or
/// IfcEarthworksFill. Every other element (a railing, a bearing, a proxy) is compared as "other", under
/// its own name, and an entity type the schema does not know but that carries a shape too.
fn class_of(keyword: &str, has_shape: bool) -> Option<ElementClass> {
    use ifc_lite_core::IfcType as T;
    let t = T::from_str(keyword);
    if matches!(t, T::Unknown(_)) {
        return has_shape.then_some(ElementClass::Other);
    }
    let is = |parents: &[T]| parents.iter().any(|p| t.is_subtype_of(p.clone()));
    if !is(&[T::IfcElement]) || is(&[T::IfcFeatureElementSubtraction, T::IfcVirtualElement]) {
        return None;
    }
    Some(if is(&[T::IfcBeam, T::IfcMember, T::IfcSlab, T::IfcPlate]) {
        ElementClass::Girder
    } else if is(&[T::IfcColumn, T::IfcWall]) {
        ElementClass::Pier
    } else if is(&[T::IfcFooting, T::IfcPile, T::IfcDeepFoundation, T::IfcCaissonFoundation]) {
        ElementClass::Foundation
    } else if is(&[T::IfcGeographicElement, T::IfcEarthworksFill]) {
        ElementClass::Terrain
    } else {
        ElementClass::Other
    })
}

/// A product to read, and how.
struct Product<'a> {
    instance: &'a Instance,
    class: ElementClass,
    body: W<Body>,
}

enum Body {
    /// Read here, in file units.
    Own(Mesh),
    /// Left to the geometry kernel; what it holds, for the message if that fails too.
    Kernel(String),
}

/// What a file without a physical element holds instead: its products with a shape, by entity type.
fn shaped_products(data: &Data) -> String {
    let mut by_type = std::collections::BTreeMap::<&str, usize>::new();
    for i in data.instances.values() {
        let shaped = i.attributes.get(6).and_then(Value::reference).and_then(|r| data.get(r));
        if shaped.is_some_and(|s| s.keyword == "IFCPRODUCTDEFINITIONSHAPE") {
            *by_type.entry(i.keyword.as_str()).or_default() += 1;
        }
    }
    if by_type.is_empty() {
        return "the file holds no product with a shape representation".into();
    }
    let list: Vec<String> = by_type.iter().map(|(k, n)| format!("{n} {k}")).collect();
    format!("the file holds no physical element (IfcElement) with a shape, only {}", list.join(", "))
}

/// Scales each vertex coordinate by its axis's factor (bit for bit unchanged by factors of 1).
fn scale_axes(mesh: &mut Mesh, k: [f64; 3]) {
    if k != [1.0; 3] {
        mesh.vertices.iter_mut().for_each(|v| *v = [v[0] * k[0], v[1] * k[1], v[2] * k[2]]);
    }
}

fn label(p: &Instance) -> String {
    format!("#{} {} '{}'", p.id, p.keyword, text_at(p, 2).unwrap_or_default())
}

/// The reference held by parsed IFC data (`text` the file it was parsed from, for the geometry kernel);
/// the error says why nothing could be used, element by element.
pub fn reference(data: &Data, text: &str) -> W<Loaded> {
    let mut warnings = Vec::new();
    let units = units::units(data, &mut warnings)?;
    let (frame, factor) = map_conversion(data, &units, &mut warnings)?;
    let hosts: std::collections::HashSet<u32> = data
        .instances
        .values()
        .filter(|i| i.keyword == "IFCRELVOIDSELEMENT")
        .filter_map(|i| i.attributes.get(4).and_then(Value::reference))
        .collect();
    let mut instances: Vec<&Instance> = data.instances.values().collect();
    instances.sort_by_key(|i| i.id);
    let mut products = Vec::new();
    for i in instances {
        let has_shape = i
            .attributes
            .get(6)
            .and_then(Value::reference)
            .and_then(|r| data.get(r))
            .is_some_and(|s| s.keyword == "IFCPRODUCTDEFINITIONSHAPE");
        let Some(class) = class_of(&i.keyword, has_shape) else { continue };
        if !has_shape && matches!(i.attributes.get(6), Some(Value::Null)) {
            continue; // an element with no shape (an assembly whose parts carry it): nothing to compare
        }
        let body = body_representation(data, i).and_then(|rep| match own_body(data, i, rep, units.length)? {
            Some(m) if !hosts.contains(&i.id) => Ok(Body::Own(m)),
            _ => Ok(Body::Kernel(describe(data, rep))),
        });
        products.push(Product { instance: i, class, body });
    }
    let for_kernel: Vec<u32> =
        products.iter().filter(|p| matches!(p.body, Ok(Body::Kernel(_)))).map(|p| p.instance.id).collect();
    let mut kernel_meshes = kernel::meshes(text, &for_kernel, units.length).into_iter();
    let mut elements = Vec::new();
    let mut left_out = Vec::new();
    for p in products {
        let mesh = match p.body {
            Ok(Body::Own(mut m)) => {
                scale_axes(&mut m, factor.map(|f| f * units.length));
                Ok(m)
            }
            Ok(Body::Kernel(what)) => match kernel_meshes.next() {
                Some(Ok(mut m)) => {
                    scale_axes(&mut m, factor);
                    Ok(m)
                }
                Some(Err(e)) => Err(format!("{what}: {e}")),
                None => Err(format!("{what}: not meshed")),
            },
            Err(e) => Err(e),
        };
        match mesh {
            Ok(mesh) => {
                let i = p.instance;
                let name = text_at(i, 2).unwrap_or_default();
                let id = text_at(i, 7).or_else(|| text_at(i, 0)).unwrap_or_else(|| format!("#{}", i.id));
                elements.push(ReferenceSolid { id, name, class: p.class, mesh });
            }
            Err(e) => left_out.push(format!("{} left out: {e}", label(p.instance))),
        }
    }
    if elements.is_empty() {
        let reason = if left_out.is_empty() {
            format!("no usable element: {}", shaped_products(data))
        } else {
            format!("no usable element: {}", left_out.join("; "))
        };
        return Err(reason);
    }
    warnings.extend(left_out);
    let mut projects: Vec<&Instance> = data.instances.values().filter(|i| i.keyword == "IFCPROJECT").collect();
    projects.sort_by_key(|i| i.id);
    let bridge = projects.first().and_then(|p| text_at(p, 2)).unwrap_or_default();
    Ok(Loaded { reference: Reference { bridge, frame, elements, alignment: None }, warnings })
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
