//! USD export of a [`Model`] as one USDA text layer, for Omniverse-style digital-twin platforms and usdview.
//!
//! Stage metadata: `metersPerUnit = 1`, `upAxis = "Z"` (the model's own axes, no turn needed), and
//! `defaultPrim` the bridge, so the file can be referenced as an asset. Prims: the bridge Xform (kind
//! component) → one Xform per element group (Superstructure, Substructure, Terrain, see [`super::scene`]) →
//! one `Mesh` per element with points, faceVertexCounts, faceVertexIndices, extent, `subdivisionScheme =
//! "none"` (faceted solids, not a subdivision cage) and a constant display colour. Prim names are the element
//! ids made into USD identifiers; the element names go into `displayName`.
//!
//! Each mesh carries custom attributes in the `asbuilt:` namespace: id, class, IFC class and GlobalId, and
//! every IFC property and quantity as `asbuilt:<set>:<property>`, with the IFC file's values. The bridge
//! prim carries the georeference (CRS, whole-metre projected origin, rotation). Points are 32-bit floats in
//! the local frame (metres near the origin), as in the IFC and glTF files. The output is deterministic: the
//! same model gives the same bytes, and no time stamp is written.

use super::scene::{self, Group, Scene, SceneNode};
use crate::Result;
use crate::model::Exporter;
use crate::model::Model;
use crate::model::semantics::{self, ExportOptions};
use serde_json::Value;
use std::collections::BTreeSet;
use std::fmt::Write;
use std::path::Path;

/// The USDA exporter.
#[derive(Debug, Clone, PartialEq)]
pub struct Usd {
    /// As for the IFC file: the custom attributes are the IFC file's property sets.
    pub options: ExportOptions,
}

impl Exporter for Usd {
    fn export(&self, model: &Model, path: &Path) -> Result<()> {
        let text = self.text(model, path)?;
        crate::base::atomic::write_bytes(path, text.as_bytes())
    }
}

impl Usd {
    /// The layer text (`path` names the output in errors).
    pub fn text(&self, model: &Model, path: &Path) -> Result<String> {
        let scene = scene::describe(model, &self.options, path)?;
        Ok(layer(&scene))
    }
}

/// Name of the bridge prim (the default prim); the bridge's own name is its displayName.
pub const ROOT: &str = "Bridge";

fn layer(scene: &Scene) -> String {
    let model = scene.model;
    let mut out = String::new();
    out.push_str("#usda 1.0\n(\n");
    let _ = writeln!(out, "    defaultPrim = \"{ROOT}\"");
    let _ = writeln!(
        out,
        "    doc = {}",
        quote(&format!("As-built model of {}, written by asbuilt {}", model.bridge, crate::VERSION))
    );
    out.push_str("    metersPerUnit = 1\n    upAxis = \"Z\"\n)\n\n");
    let _ = writeln!(
        out,
        "def Xform \"{ROOT}\" (\n    displayName = {}\n    kind = \"component\"\n)\n{{",
        quote(&model.bridge)
    );
    let f = &model.frame;
    let crs = semantics::crs_name(model.epsg);
    attribute(&mut out, 1, "string", "asbuilt:crs", &quote(&crs));
    attribute(&mut out, 1, "string", "asbuilt:ifcProjectGlobalId", &quote(&scene.project_global_id));
    attribute(
        &mut out,
        1,
        "double3",
        "asbuilt:origin",
        &format!("({}, {}, {})", f.origin[0], f.origin[1], f.origin[2]),
    );
    attribute(&mut out, 1, "double", "asbuilt:rotationDegrees", &f.rotation.to_degrees().to_string());
    for g in &scene.groups {
        group(&mut out, g);
    }
    out.push_str("}\n");
    out
}

fn group(out: &mut String, g: &Group) {
    let _ = write!(out, "\n    def Xform \"{}\"\n    {{\n", g.name);
    let mut taken = BTreeSet::new();
    for (i, e) in g.elements.iter().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        let base = identifier(&e.solid.id);
        let name = (1..)
            .map(|k| if k == 1 { base.clone() } else { format!("{base}_{k}") })
            .find(|n| !taken.contains(n))
            .unwrap_or(base);
        mesh(out, &name, e);
        taken.insert(name);
    }
    out.push_str("    }\n");
}

fn mesh(out: &mut String, name: &str, e: &SceneNode) {
    let s = e.solid;
    let m = &e.mesh;
    let points: Vec<[f32; 3]> = m.vertices.iter().map(|p| p.map(|c| c as f32)).collect();
    let _ = write!(
        out,
        "        def Mesh \"{name}\" (\n            displayName = {}\n        )\n        {{\n",
        quote(&s.name)
    );
    let (_, colour, double_sided) = scene::appearance(s.class);
    let d = 3;
    if double_sided {
        attribute(out, d, "uniform bool", "doubleSided", "1");
    }
    if let Some((lo, hi)) = scene::bounds(&points) {
        attribute(out, d, "float3[]", "extent", &format!("[{}, {}]", tuple(lo), tuple(hi)));
    }
    attribute(out, d, "int[]", "faceVertexCounts", &list(m.triangles.iter().map(|_| "3".to_string())));
    attribute(out, d, "int[]", "faceVertexIndices", &list(m.triangles.iter().flatten().map(u32::to_string)));
    attribute(out, d, "uniform token", "orientation", "\"rightHanded\"");
    attribute(out, d, "point3f[]", "points", &list(points.iter().map(|&p| tuple(p))));
    let _ = writeln!(
        out,
        "{}color3f[] primvars:displayColor = [{}] (\n{}    interpolation = \"constant\"\n{})",
        indent(d),
        tuple(colour),
        indent(d),
        indent(d)
    );
    attribute(out, d, "uniform token", "subdivisionScheme", "\"none\"");
    for (key, value) in
        [("id", &s.id), ("ifcClass", &e.ifc_class.to_string()), ("ifcGlobalId", &e.global_id), ("name", &s.name)]
    {
        attribute(out, d, "string", &format!("asbuilt:{key}"), &quote(value));
    }
    let class = serde_json::to_value(s.class).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default();
    attribute(out, d, "string", "asbuilt:class", &quote(&class));
    for (set, props) in &e.property_sets {
        for (prop, value) in props {
            if let Some((t, v)) = typed(value) {
                attribute(out, d, t, &format!("asbuilt:{}:{}", identifier(set), identifier(prop)), &v);
            }
        }
    }
    out.push_str("        }\n");
}

/// The USD type and literal of a property value; `None` for values USD attributes cannot hold (null,
/// objects, mixed lists).
fn typed(v: &Value) -> Option<(&'static str, String)> {
    match v {
        Value::Bool(b) => Some(("bool", if *b { "1" } else { "0" }.into())),
        Value::Number(n) if n.is_i64() => Some(("int64", n.to_string())),
        Value::Number(n) if n.is_u64() => Some(("uint64", n.to_string())),
        Value::Number(n) => n.as_f64().filter(|x| x.is_finite()).map(|x| ("double", x.to_string())),
        Value::String(s) => Some(("string", quote(s))),
        Value::Array(items) => {
            let strings: Option<Vec<String>> = items.iter().map(|i| i.as_str().map(quote)).collect();
            strings.map(|s| ("string[]", format!("[{}]", s.join(", "))))
        }
        Value::Null | Value::Object(_) => None,
    }
}

fn attribute(out: &mut String, depth: usize, type_name: &str, name: &str, value: &str) {
    let custom = if name.starts_with("asbuilt:") { "custom " } else { "" };
    let _ = writeln!(out, "{}{custom}{type_name} {name} = {value}", indent(depth));
}

fn indent(depth: usize) -> String {
    "    ".repeat(depth)
}

fn tuple(p: [f32; 3]) -> String {
    format!("({}, {}, {})", p[0], p[1], p[2])
}

fn list(items: impl Iterator<Item = String>) -> String {
    format!("[{}]", items.collect::<Vec<_>>().join(", "))
}

/// A USDA string literal: double quotes, with backslash, quote and control characters escaped.
pub fn quote(s: &str) -> String {
    let mut q = String::with_capacity(s.len() + 2);
    q.push('"');
    for c in s.chars() {
        match c {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            '\n' => q.push_str("\\n"),
            '\r' => q.push_str("\\r"),
            '\t' => q.push_str("\\t"),
            c if c.is_control() => {
                let _ = write!(q, "\\x{:02x}", c as u32);
            }
            c => q.push(c),
        }
    }
    q.push('"');
    q
}

/// A valid USD prim or property name part: letters, digits and `_`, not starting with a digit.
pub fn identifier(s: &str) -> String {
    let mut id: String = s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect();
    if id.is_empty() || id.starts_with(|c: char| c.is_ascii_digit()) {
        id.insert(0, '_');
    }
    id
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identifiers_and_strings() {
        assert_eq!(identifier("girder_segment_1"), "girder_segment_1");
        assert_eq!(identifier("1st pier/ä"), "_1st_pier__");
        assert_eq!(identifier(""), "_");
        assert_eq!(quote("a \"b\" \\ c\nd\u{1}ü"), "\"a \\\"b\\\" \\\\ c\\nd\\x01ü\"");
    }

    #[test]
    fn property_values_get_usd_types() {
        assert_eq!(typed(&serde_json::json!(true)), Some(("bool", "1".into())));
        assert_eq!(typed(&serde_json::json!(-3)), Some(("int64", "-3".into())));
        assert_eq!(typed(&serde_json::json!(2.5)), Some(("double", "2.5".into())));
        assert_eq!(typed(&serde_json::json!(["EXISTING"])), Some(("string[]", "[\"EXISTING\"]".into())));
        assert_eq!(typed(&serde_json::json!([1])), None);
        assert_eq!(typed(&Value::Null), None);
    }
}
