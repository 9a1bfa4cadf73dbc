//! glTF 2.0 export of a [`Model`] (binary GLB, or one .gltf with the buffer embedded), through `gltf-json`.
//!
//! For web viewers, game engines and digital-twin platforms. The node tree is bridge → Superstructure /
//! Substructure / Terrain → one node per element with one mesh; nodes and meshes are named after the
//! elements, and each mesh's `extras` holds the element's IFC GlobalId, class and property / quantity sets
//! (the same values as the IFC file, see [`super::scene`]).
//!
//! Coordinates are the model's local frame (metres, whole-metre projected offset removed) so that the
//! 32-bit floats of glTF keep ~10 µm precision; the offset, rotation and CRS are in the asset's `extras`.
//! glTF is Y-up and the model Z-up: vertices are turned by −90° about x, (x, y, z) → (x, z, −y), a proper
//! rotation, so the outward counter-clockwise winding of the solids stays outward.
//!
//! No NORMAL attribute: the meshes share vertices between faces, so smooth per-vertex normals would round
//! the girder edges, and glTF requires viewers to shade flat when normals are absent — exactly right for
//! these faceted solids, and without tripling the vertex count.
//!
//! Optional deviation layer ([`PointLayer`], from `asbuilt inspect`'s results), in its own file beside the
//! model ([`deviation_path`]: `bridge_deviation.glb` next to `bridge.glb`), so that the model file holds the
//! model only: `<model-viewer>` and most glTF viewers show every node of a scene and cannot hide one, and
//! 200 000 points cover the model. The layer file has the same bridge node (same name, same frame), with one
//! node under it with one POINTS primitive — POSITION in the same Y-up local frame as the meshes, COLOR_0 the report's
//! deviation colours (float RGB, converted from sRGB to the linear values glTF vertex colours are) — and
//! the colour scale in the node's extras.

use super::scene::{self, Scene, SceneNode};
use crate::element::ElementClass;
use crate::model::Exporter;
use crate::model::Model;
use crate::model::semantics::ExportOptions;
use crate::{Error, Result};
use gltf_json as json;
use json::validation::{Checked::Valid, USize64};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// How the buffer is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Container {
    /// One binary .glb file (JSON chunk + BIN chunk).
    Glb,
    /// One .gltf JSON file with the buffer as a base64 data URI (readable, ~33 % larger).
    Embedded,
}

/// The glTF 2.0 exporter.
#[derive(Debug, Clone, PartialEq)]
pub struct Gltf {
    /// As for the IFC file: the property sets in `extras` are the IFC file's.
    pub options: ExportOptions,
    /// GLB or one .gltf with the buffer embedded.
    pub container: Container,
    /// The scan coloured by deviation, written as a POINTS layer in its own file ([`deviation_path`]) when
    /// given.
    pub points: Option<PointLayer>,
}

/// Scan points for the deviation layer.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PointLayer {
    /// Node and mesh name.
    pub name: String,
    /// Model-local Z-up coordinates (the model's frame), m.
    pub positions: Vec<[f64; 3]>,
    /// sRGB colours, one per point.
    pub colours: Vec<[u8; 3]>,
    /// The node's extras (the colour scale).
    pub extras: Value,
}

/// An sRGB 0–255 component as the linear 0–1 value glTF vertex colours hold (IEC 61966-2-1).
pub fn srgb_to_linear(c: u8) -> f32 {
    let v = f64::from(c) / 255.0;
    (if v <= 0.04045 { v / 12.92 } else { ((v + 0.055) / 1.055).powf(2.4) }) as f32
}

impl Exporter for Gltf {
    fn export(&self, model: &Model, path: &Path) -> Result<()> {
        let bytes = self.bytes(model, path)?;
        crate::base::atomic::write_bytes(path, &bytes)?;
        if let Some(layer) = self.deviation_bytes(model, path)? {
            crate::base::atomic::write_bytes(&deviation_path(path), &layer)?;
        }
        Ok(())
    }
}

/// Where the deviation layer of the model file `path` goes: `bridge.glb` → `bridge_deviation.glb`.
pub fn deviation_path(path: &Path) -> std::path::PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    path.with_file_name(format!("{stem}_deviation{ext}"))
}

impl Gltf {
    /// The model file's contents, the model only (`path` names the output in errors).
    pub fn bytes(&self, model: &Model, path: &Path) -> Result<Vec<u8>> {
        self.encode(model, path, None)
    }

    /// The deviation layer's file contents, `None` without a layer (or an empty one).
    pub fn deviation_bytes(&self, model: &Model, path: &Path) -> Result<Option<Vec<u8>>> {
        match self.points.as_ref().filter(|l| !l.positions.is_empty()) {
            Some(layer) => self.encode(model, &deviation_path(path), Some(layer)).map(Some),
            None => Ok(None),
        }
    }

    /// The model (`points` = `None`) or the deviation layer alone, in the container asked for.
    fn encode(&self, model: &Model, path: &Path, points: Option<&PointLayer>) -> Result<Vec<u8>> {
        let scene = scene::describe(model, &self.options, path)?;
        let (mut root, bin) = document(&scene, points)
            .map_err(|e| Error::Usage(format!("{}: cannot encode glTF: {e}", path.display())))?;
        let encode = |e: json::Error| Error::internal(format!("{}: glTF JSON serialisation: {e}", path.display()));
        match self.container {
            Container::Glb => glb(&root.to_vec().map_err(encode)?, &bin)
                .map_err(|e| Error::Usage(format!("{}: cannot encode glTF: {e}", path.display()))),
            Container::Embedded => {
                if let Some(b) = root.buffers.first_mut() {
                    b.uri = Some(format!("data:application/octet-stream;base64,{}", crate::base::base64::encode(&bin)));
                }
                let mut text = root.to_vec_pretty().map_err(encode)?;
                text.push(b'\n');
                Ok(text)
            }
        }
    }
}

/// A local Z-up point as a glTF Y-up position.
pub fn y_up(p: [f64; 3]) -> [f32; 3] {
    [p[0] as f32, p[2] as f32, -p[1] as f32]
}

/// The glTF document being assembled and its binary buffer.
struct Builder {
    root: json::Root,
    bin: Vec<u8>,
    materials: BTreeMap<&'static str, json::Index<json::Material>>,
}

type R<T> = std::result::Result<T, String>;

/// The JSON document and its binary buffer: the model of `scene`, or with `points` that layer alone (under
/// a bridge node of the same name, in the same frame).
fn document(scene: &Scene, points: Option<&PointLayer>) -> R<(json::Root, Vec<u8>)> {
    let model = scene.model;
    let mut b = Builder { root: json::Root::default(), bin: Vec::new(), materials: BTreeMap::new() };
    b.root.asset = json::Asset {
        copyright: None,
        extensions: None,
        extras: raw(&serde_json::json!({
            "georeference": scene.georeference(),
            "ifcProjectGlobalId": scene.project_global_id,
            "upAxis": "glTF +Y = model +z (up); glTF +X = model +x; glTF +Z = model -y",
        }))?,
        generator: Some(format!("asbuilt {}", crate::VERSION)),
        min_version: None,
        version: "2.0".into(),
    };
    let mut groups = Vec::new();
    match points {
        Some(layer) => groups.push(b.points(layer)?),
        None => {
            for g in &scene.groups {
                let children = g.elements.iter().map(|e| b.element(e)).collect::<R<Vec<_>>>()?;
                groups.push(b.root.push(json::Node {
                    name: Some(g.name.into()),
                    children: Some(children),
                    ..Default::default()
                }));
            }
        }
    }
    let bridge = b.root.push(json::Node {
        name: Some(model.bridge.clone()),
        children: Some(groups),
        extras: raw(&serde_json::json!({ "ifcProjectGlobalId": scene.project_global_id }))?,
        ..Default::default()
    });
    let s = b.root.push(json::Scene {
        extensions: None,
        extras: None,
        name: Some(model.bridge.clone()),
        nodes: vec![bridge],
    });
    b.root.scene = Some(s);
    if !b.bin.is_empty() {
        b.root.push(json::Buffer {
            byte_length: USize64::from(b.bin.len()),
            name: None,
            uri: None,
            extensions: None,
            extras: None,
        });
    }
    Ok((b.root, b.bin))
}

impl Builder {
    /// The element's node with its mesh.
    fn element(&mut self, e: &SceneNode) -> R<json::Index<json::Node>> {
        let mesh = &e.mesh;
        let positions: Vec<[f32; 3]> = mesh.vertices.iter().map(|&p| y_up(p)).collect();
        let position = self.positions(&positions)?;
        let indices = self.indices(&mesh.triangles);
        let material = self.material(e.solid.class);
        let primitive = json::mesh::Primitive {
            attributes: BTreeMap::from([(Valid(json::mesh::Semantic::Positions), position)]),
            extensions: None,
            extras: None,
            indices: Some(indices),
            material: Some(material),
            mode: Valid(json::mesh::Mode::Triangles),
            targets: None,
        };
        let m = self.root.push(json::Mesh {
            extensions: None,
            extras: raw(&e.info())?,
            name: Some(e.solid.name.clone()),
            primitives: vec![primitive],
            weights: None,
        });
        let extras = raw(&serde_json::json!({ "id": e.solid.id, "ifcGlobalId": e.global_id }))?;
        Ok(self.root.push(json::Node { name: Some(e.solid.name.clone()), mesh: Some(m), extras, ..Default::default() }))
    }

    /// The deviation layer's node: one POINTS primitive with POSITION and COLOR_0.
    fn points(&mut self, layer: &PointLayer) -> R<json::Index<json::Node>> {
        if layer.colours.len() != layer.positions.len() {
            return Err(format!(
                "{}: {} colours for {} points",
                layer.name,
                layer.colours.len(),
                layer.positions.len()
            ));
        }
        let positions: Vec<[f32; 3]> = layer.positions.iter().map(|&p| y_up(p)).collect();
        let position = self.positions(&positions)?;
        let bytes: Vec<u8> = layer.colours.iter().flatten().flat_map(|&c| srgb_to_linear(c).to_le_bytes()).collect();
        let view = self.view(&bytes, json::buffer::Target::ArrayBuffer);
        let colour = self.accessor(
            view,
            layer.colours.len(),
            json::accessor::ComponentType::F32,
            json::accessor::Type::Vec3,
            None,
        );
        let material = self.root.push(json::Material {
            name: Some("Deviation colours".into()),
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                metallic_factor: json::material::StrengthFactor(0.0),
                roughness_factor: json::material::StrengthFactor(1.0),
                ..Default::default()
            },
            ..Default::default()
        });
        let primitive = json::mesh::Primitive {
            attributes: BTreeMap::from([
                (Valid(json::mesh::Semantic::Positions), position),
                (Valid(json::mesh::Semantic::Colors(0)), colour),
            ]),
            extensions: None,
            extras: None,
            indices: None,
            material: Some(material),
            mode: Valid(json::mesh::Mode::Points),
            targets: None,
        };
        let m = self.root.push(json::Mesh {
            extensions: None,
            extras: None,
            name: Some(layer.name.clone()),
            primitives: vec![primitive],
            weights: None,
        });
        Ok(self.root.push(json::Node {
            name: Some(layer.name.clone()),
            mesh: Some(m),
            extras: raw(&layer.extras)?,
            ..Default::default()
        }))
    }

    /// Appends `bytes` as a buffer view (4-byte aligned, as every component type here needs).
    fn view(&mut self, bytes: &[u8], target: json::buffer::Target) -> json::Index<json::buffer::View> {
        self.bin.resize(self.bin.len().next_multiple_of(4), 0);
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: Some(Valid(target)),
            extensions: None,
            extras: None,
        })
    }

    /// A VEC3 float accessor with the exact min / max of the stored values (the validator checks them).
    fn positions(&mut self, p: &[[f32; 3]]) -> R<json::Index<json::Accessor>> {
        let (lo, hi) = scene::bounds(p).ok_or("a mesh has no vertices")?;
        let bytes: Vec<u8> = p.iter().flatten().flat_map(|c| c.to_le_bytes()).collect();
        let view = self.view(&bytes, json::buffer::Target::ArrayBuffer);
        let vec = |v: [f32; 3]| Value::from(v.map(f64::from).to_vec());
        Ok(self.accessor(
            view,
            p.len(),
            json::accessor::ComponentType::F32,
            json::accessor::Type::Vec3,
            Some((vec(lo), vec(hi))),
        ))
    }

    /// A SCALAR u32 index accessor, three per triangle.
    fn indices(&mut self, t: &[[u32; 3]]) -> json::Index<json::Accessor> {
        let bytes: Vec<u8> = t.iter().flatten().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.view(&bytes, json::buffer::Target::ElementArrayBuffer);
        self.accessor(view, t.len() * 3, json::accessor::ComponentType::U32, json::accessor::Type::Scalar, None)
    }

    fn accessor(
        &mut self,
        view: json::Index<json::buffer::View>,
        count: usize,
        component: json::accessor::ComponentType,
        type_: json::accessor::Type,
        min_max: Option<(Value, Value)>,
    ) -> json::Index<json::Accessor> {
        let (min, max) = min_max.unzip();
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: None,
            type_: Valid(type_),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    /// The shared material of a class, created on first use.
    fn material(&mut self, class: ElementClass) -> json::Index<json::Material> {
        let (name, [r, g, b], double_sided) = scene::appearance(class);
        if let Some(&m) = self.materials.get(name) {
            return m;
        }
        let m = self.root.push(json::Material {
            name: Some(name.into()),
            double_sided,
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor([r, g, b, 1.0]),
                metallic_factor: json::material::StrengthFactor(0.0),
                roughness_factor: json::material::StrengthFactor(0.9),
                ..Default::default()
            },
            ..Default::default()
        });
        self.materials.insert(name, m);
        m
    }
}

/// `extras` holding `v`.
fn raw(v: &Value) -> R<json::Extras> {
    serde_json::value::to_raw_value(v).map(Some).map_err(|e| e.to_string())
}

/// The GLB container: 12-byte header, the JSON chunk padded with spaces and the BIN chunk padded with
/// zeros to 4 bytes (glTF 2.0 §4.4). The BIN chunk is left out when there is no binary data. Lengths are
/// 32-bit: a model beyond 4 GiB is refused rather than written with a wrapped length.
pub fn glb(json: &[u8], bin: &[u8]) -> R<Vec<u8>> {
    let pad = |n: usize| n.next_multiple_of(4);
    let total = 12 + 8 + pad(json.len()) + if bin.is_empty() { 0 } else { 8 + pad(bin.len()) };
    let length = u32::try_from(total).map_err(|_| format!("{total} bytes exceed the 4 GiB a GLB file can hold"))?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&length.to_le_bytes());
    let mut chunk = |kind: &[u8; 4], data: &[u8], fill: u8| {
        out.extend_from_slice(&(pad(data.len()) as u32).to_le_bytes());
        out.extend_from_slice(kind);
        out.extend_from_slice(data);
        out.resize(out.len() + pad(data.len()) - data.len(), fill);
    };
    chunk(b"JSON", json, b' ');
    if !bin.is_empty() {
        chunk(b"BIN\0", bin, 0);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glb_chunks_are_padded_and_sized() {
        let g = glb(b"{}", &[1, 2, 3, 4, 5]).unwrap();
        assert_eq!(&g[..4], b"glTF");
        assert_eq!(u32::from_le_bytes(g[8..12].try_into().unwrap()) as usize, g.len());
        assert_eq!(g.len(), 12 + 8 + 4 + 8 + 8);
        assert_eq!(&g[12..24], &[4, 0, 0, 0, b'J', b'S', b'O', b'N', b'{', b'}', b' ', b' ']);
        assert_eq!(&g[24..32], &[8, 0, 0, 0, b'B', b'I', b'N', 0]);
        assert_eq!(&g[32..], &[1, 2, 3, 4, 5, 0, 0, 0]);
    }

    #[test]
    fn y_up_is_a_proper_rotation() {
        assert_eq!(y_up([1.0, 2.0, 3.0]), [1.0, 3.0, -2.0]);
        // Right-handed before and after: y_up(x) × y_up(y) = y_up(z), so windings keep their sense.
        let [x, y, z] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]].map(|a| y_up(a).map(f64::from));
        assert_eq!(crate::base::mesh::cross(x, y), z);
    }
}
