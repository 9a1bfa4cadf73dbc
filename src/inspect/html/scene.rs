//! The data of the page's 3D view (templates/viewer.js draws it): the model's triangles, a deterministic
//! selection of the scan's points with their deviations, and a flag at each cluster's largest gap, all in
//! the model's local frame as little-endian float32 / uint arrays, base64 in the page.
//!
//! The view shows at most [`POINTS`] points, so that a 5 M-point scan's report opens in well under 3 s
//! and stays small; the statistics use every point. The selection keeps, per cell of a 3D grid whose
//! edge is chosen to leave at most that many cells, the point of largest |deviation / tolerance| (a
//! structural point before clutter), so a defect is not thinned away and the density is even.

use super::escape;
use crate::element::ElementClass;
use crate::inspect::report::InspectReport;
use crate::inspect::{CLASSES, Deviations, Reference, class_name};
use std::collections::HashMap;

/// Most scan points the 3D view shows.
pub const POINTS: usize = 250_000;

/// Layer of a shown point: its element's class (its place in [`CLASSES`]), or clutter (the one after them;
/// the page reads it as `meta.classes.length`).
const CLUTTER_LAYER: u8 = CLASSES.len() as u8;

/// The 3D view's data, ready for the page.
pub struct Scene {
    /// Everything but the arrays, as JSON.
    meta: serde_json::Value,
    /// Base64 arrays by name.
    arrays: Vec<(&'static str, String)>,
}

fn f32_bytes(v: impl Iterator<Item = f64>) -> Vec<u8> {
    v.flat_map(|x| (x as f32).to_le_bytes()).collect()
}

/// A class's layer: its place in [`CLASSES`].
fn layer_of(class: ElementClass) -> u8 {
    match class {
        ElementClass::Girder => 0,
        ElementClass::Pier => 1,
        ElementClass::Foundation => 2,
        ElementClass::Terrain => 3,
        ElementClass::Other => 4,
    }
}

/// The shown points, in point order: per grid cell the compared point ranked first by (structural,
/// |t|), the cell edge grown until at most [`POINTS`] cells are occupied.
fn select(local: &[[f64; 3]], t: &[f64], d: &Deviations) -> Vec<u32> {
    let compared: Vec<u32> = (0..local.len() as u32).filter(|&i| d.compared(i as usize)).collect();
    if compared.len() <= POINTS {
        return compared;
    }
    let rank = |i: u32| {
        let t = t[i as usize];
        if t.is_nan() { -1.0 } else { t.abs() }
    };
    let mut cell = 0.02;
    loop {
        let mut best: HashMap<[i64; 3], u32> = HashMap::with_capacity(2 * POINTS);
        for &i in &compared {
            let key = local[i as usize].map(|v| (v / cell).floor() as i64);
            let e = best.entry(key).or_insert(i);
            if rank(i) > rank(*e) {
                *e = i;
            }
        }
        if best.len() <= POINTS {
            let mut out: Vec<u32> = best.into_values().collect();
            out.sort_unstable();
            return out;
        }
        // Occupied cells of a surface scan fall with the square of the edge.
        cell *= (best.len() as f64 / POINTS as f64).sqrt().max(1.05) * 1.02;
    }
}

/// The 3D view of `report`: `local` and `t` as the pictures have them (t NaN for clutter).
pub fn scene(reference: &Reference, report: &InspectReport, local: &[[f64; 3]], t: &[f64], d: &Deviations) -> Scene {
    let shown = select(local, t, d);
    let structural = |i: u32| !t[i as usize].is_nan();
    let (mut vertices, mut indices, mut ranges) = (Vec::new(), Vec::new(), Vec::new());
    for e in &reference.elements {
        let base = (vertices.len() / 3) as u32;
        vertices.extend(e.mesh.vertices.iter().flatten().copied());
        let first = indices.len();
        indices.extend(e.mesh.triangles.iter().flatten().map(|&k| base + k));
        ranges.push(serde_json::json!({
            "id": e.id, "name": e.name, "class": class_name(e.class), "layer": layer_of(e.class),
            "first": first, "count": indices.len() - first,
        }));
    }
    let points: Vec<f64> = shown.iter().flat_map(|&i| local[i as usize]).collect();
    let deviation = shown.iter().map(|&i| d.distance[i as usize] * 1e3);
    let element: Vec<u8> = shown.iter().flat_map(|&i| (d.element[i as usize] as u16).to_le_bytes()).collect();
    let layer: Vec<u8> = shown
        .iter()
        .map(|&i| {
            if structural(i) {
                layer_of(reference.elements[d.element[i as usize] as usize].class)
            } else {
                CLUTTER_LAYER
            }
        })
        .collect();
    let flags: Vec<serde_json::Value> = report
        .clusters
        .iter()
        .enumerate()
        .map(|(k, c)| {
            serde_json::json!({
                "n": k + 1, "element": c.element, "at": reference.frame.to_local(c.max_gap_at),
                "gap_mm": (c.max_gap_mm * 10.0).round() / 10.0, "mean_mm": (c.mean_mm * 10.0).round() / 10.0, "points": c.points,
            })
        })
        .collect();
    let tolerances: Vec<f64> =
        CLASSES.iter().map(|&c| crate::inspect::tolerance(&report.parameters.tolerances, c) * 1e3).collect();
    let meta = serde_json::json!({
        "frame": { "origin": reference.frame.origin, "rotation": reference.frame.rotation },
        "elements": ranges,
        "classes": CLASSES.iter().map(|&c| class_name(c)).collect::<Vec<_>>(),
        "tolerances_mm": tolerances,
        "stops": super::COLOUR_STOPS,
        "points": shown.len(),
        "compared": report.counts.compared,
        "flags": flags,
    });
    let b64 = crate::base::base64::encode;
    let arrays = vec![
        ("vertices", b64(&f32_bytes(vertices.into_iter()))),
        ("indices", b64(&indices.iter().flat_map(|k: &u32| k.to_le_bytes()).collect::<Vec<u8>>())),
        ("points", b64(&f32_bytes(points.into_iter()))),
        ("deviation", b64(&f32_bytes(deviation))),
        ("element", b64(&element)),
        ("layer", b64(&layer)),
    ];
    Scene { meta, arrays }
}

/// The viewer script, vendored with the crate: a WebGL2 viewer of its own (see its header for why).
const VIEWER: &str = include_str!("../../../templates/viewer.js");

/// The 3D view's markup: its container, its data and its script.
pub fn html(s: &Scene) -> String {
    // `<` never occurs in JSON outside strings; escaped inside them, no text can close the script element.
    let meta = s.meta.to_string().replace('<', "\\u003c");
    let arrays: String = s
        .arrays
        .iter()
        .map(|(name, data)| format!("<script type=\"application/octet-stream\" id=\"scene-{name}\">{data}</script>"))
        .collect();
    format!(
        "<div id=\"view3d\" aria-label=\"{}\"></div><script type=\"application/json\" id=\"scene-meta\">{meta}</script>{arrays}<script>{VIEWER}</script>",
        escape("3D view of the model and the deviation-coloured scan")
    )
}
