//! Planted defects (`asbuilt synth --defect …`), so a test can show that a real defect is found.
//!
//! - `spall:ELEMENT:FACE:AT:AREA:DEPTH` — a flat-bottomed recess of DEPTH mm over a square of AREA m² on
//!   FACE of ELEMENT (`girder`, `pier_2`, `foundation`), centred AT: the chainage (local x, m) on the
//!   girder, the height above the element's lowest point (m) on the others. FACE is `left`, `right`,
//!   `underside`, `top`, `start` or `end` (model frame: x along the axis, y left, z up).
//! - `bulge:ELEMENT:FACE:AT:AREA:HEIGHT` — the same standing HEIGHT mm proud of the face.
//! - `railing:SIDE:FROM:LENGTH` — the railing on SIDE (`left`, `right`) missing over LENGTH m from
//!   chainage FROM: every post and rail piece wholly inside is taken out of the scene before scanning.
//! - `settle:PIER:MM` — pier PIER (`pier_1` …) sunk by MM mm: its solid moved down before scanning, so its
//!   top (cast against the soffit) follows the soffit MM mm below it, and a slot that high opens there.
//!
//! Spalls and bulges move the returns near the patch, after scanning, along their own rays to where the
//! beam would meet a box-shaped recess DEPTH deep (or a box HEIGHT proud of the face): the recess's floor
//! or far wall, the box's top or sides. The deviation of a floor or top return from the face is the planted
//! depth plus the scanner's noise; a slanting station leaves part of the floor in the shadow of the near
//! wall, and catches the far wall at depths between 0 and DEPTH, as on a real spall.
//! Every defect's truth (where, how large, how many returns it moved) goes into truth.json `defects`.

use super::label;
use super::mesh::{Mesh, V3};
use super::scanner::{RawScan, Station};
use super::scene::{Element, Scene};
use crate::element::ElementClass;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// One defect as asked for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Defect {
    /// A flat-bottomed recess (`spall:…`).
    Spall {
        /// Element name: `girder`, `pier_2`, `foundation`, …
        element: String,
        /// `left`, `right`, `underside`, `top`, `start` or `end` (model frame).
        face: String,
        /// Centre: chainage (local x, m) on the girder, height above the element's lowest point (m) else.
        at: f64,
        /// Area of the square patch, m² (0.001–25).
        area_m2: f64,
        /// Depth behind the face, mm (1–500).
        depth_mm: f64,
    },
    /// A raised patch (`bulge:…`).
    Bulge {
        /// Element name, as for [`Defect::Spall`].
        element: String,
        /// Face, as for [`Defect::Spall`].
        face: String,
        /// Centre, as for [`Defect::Spall`].
        at: f64,
        /// Area of the square patch, m² (0.001–25).
        area_m2: f64,
        /// Height in front of the face, mm (1–500).
        height_mm: f64,
    },
    /// A missing stretch of railing (`railing:…`).
    Railing {
        /// `left` or `right` (of the axis, looking along it).
        side: String,
        /// Chainage where the gap starts, m.
        from: f64,
        /// Length of the gap, m.
        length: f64,
    },
    /// A settled pier (`settle:…`).
    Settle {
        /// Pier name: `pier_1` …
        pier: String,
        /// How far it sank, mm (0–1000).
        offset_mm: f64,
    },
}

impl std::str::FromStr for Defect {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Defect, String> {
        let parts: Vec<&str> = s.split(':').collect();
        let num = |k: usize, what: &str| -> std::result::Result<f64, String> {
            let v: f64 = parts
                .get(k)
                .ok_or(format!("'{s}': {what} missing"))?
                .parse()
                .map_err(|_| format!("'{s}': {what} is not a number"))?;
            if v.is_finite() { Ok(v) } else { Err(format!("'{s}': {what} is not finite")) }
        };
        let want =
            |n: usize, form: &str| if parts.len() == n { Ok(()) } else { Err(format!("'{s}': expected {form}")) };
        let d = match parts[0] {
            "spall" | "bulge" => {
                want(6, &format!("{}:ELEMENT:FACE:AT:AREA_M2:MM", parts[0]))?;
                let (element, face, at, area_m2, mm) =
                    (parts[1].to_string(), parts[2].to_string(), num(3, "AT")?, num(4, "AREA")?, num(5, "MM")?);
                if parts[0] == "spall" {
                    Defect::Spall { element, face, at, area_m2, depth_mm: mm }
                } else {
                    Defect::Bulge { element, face, at, area_m2, height_mm: mm }
                }
            }
            "railing" => {
                want(4, "railing:SIDE:FROM:LENGTH")?;
                Defect::Railing { side: parts[1].into(), from: num(2, "FROM")?, length: num(3, "LENGTH")? }
            }
            "settle" => {
                want(3, "settle:PIER:MM")?;
                Defect::Settle { pier: parts[1].into(), offset_mm: num(2, "MM")? }
            }
            k => return Err(format!("'{s}': unknown defect '{k}' (spall, bulge, railing, settle)")),
        };
        d.check().map(|_| d)
    }
}

impl Defect {
    /// Refuses sizes no bridge defect has, naming the value.
    pub fn check(&self) -> std::result::Result<(), String> {
        let face_ok = |f: &str| face_dir(f).is_some();
        match self {
            Defect::Spall { face, area_m2, depth_mm: mm, .. } | Defect::Bulge { face, area_m2, height_mm: mm, .. } => {
                if !face_ok(face) {
                    return Err(format!("face '{face}' (left, right, underside, top, start, end)"));
                }
                if !(0.001..=25.0).contains(area_m2) || !(1.0..=500.0).contains(mm) {
                    return Err(format!("area {area_m2} m² (0.001–25) or depth {mm} mm (1–500) out of range"));
                }
            }
            Defect::Railing { side, length, .. } => {
                if !matches!(side.as_str(), "left" | "right") || !(*length > 0.0) {
                    return Err(format!("railing side '{side}' (left, right) and a positive length ({length} m)"));
                }
            }
            Defect::Settle { offset_mm, .. } => {
                if !(0.0 < *offset_mm && *offset_mm <= 1000.0) {
                    return Err(format!("settlement {offset_mm} mm (0–1000)"));
                }
            }
        }
        Ok(())
    }
}

/// The truth of one planted defect, in truth.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Planted {
    /// The defect as asked for.
    pub defect: Defect,
    /// Structural element it is on (the pier that settled; `railings` for a railing).
    pub element: String,
    /// Planted area, m² (spall, bulge); 0 for a railing or a settlement.
    pub area_m2: f64,
    /// Signed depth, mm: negative recess, positive bulge or rise, the settlement negative.
    pub depth_mm: f64,
    /// World E, N, H of the patch centre (spall, bulge) or of the element's changed part.
    pub centre: [f64; 3],
    /// Outward unit normal of the face (model frame), for spall and bulge.
    pub normal: [f64; 3],
    /// Returns moved (spall, bulge) or scene triangles removed / moved (railing, settle).
    pub count: u64,
    /// Length of railing taken out: the extent along the bridge of the pieces removed (the asked-for
    /// stretch less the posts and rails that reach out of it), m; 0 for the other defects.
    #[serde(default)]
    pub length_m: f64,
}

fn face_dir(f: &str) -> Option<V3> {
    Some(match f {
        "left" => V3::new(0.0, 1.0, 0.0),
        "right" => V3::new(0.0, -1.0, 0.0),
        "top" => V3::new(0.0, 0.0, 1.0),
        "underside" => V3::new(0.0, 0.0, -1.0),
        "start" => V3::new(-1.0, 0.0, 0.0),
        "end" => V3::new(1.0, 0.0, 0.0),
        _ => return None,
    })
}

fn bad(s: String) -> Error {
    Error::Usage(format!("synth: --defect {s}"))
}

/// Scene changes made before scanning (missing railing, settled pier); the scene is re-indexed when
/// anything changed. Returns the truth of those defects.
pub fn edit_scene(
    defects: &[Defect],
    params: &super::bridge::BridgeParams,
    scene: Scene,
    to_world: impl Fn(V3) -> [f64; 3],
) -> Result<(Scene, Vec<Planted>)> {
    if !defects.iter().any(|d| matches!(d, Defect::Railing { .. } | Defect::Settle { .. })) {
        return Ok((scene, Vec::new()));
    }
    let mut elements: Vec<Element> = scene.elements;
    let mut planted = Vec::new();
    for d in defects {
        match d {
            Defect::Railing { side, from, length } => {
                let e = elements
                    .iter_mut()
                    .find(|e| e.label == label::RAILING)
                    .ok_or_else(|| bad("railing: this bridge has no railings".into()))?;
                let want_left = side == "left";
                let (kept, removed, centre, length_m) = drop_pieces(&e.mesh, |lo, hi| {
                    lo.x >= *from && hi.x <= from + length && ((lo.y + hi.y > 0.0) == want_left)
                });
                if removed == 0 {
                    return Err(bad(format!(
                        "railing:{side}:{from}:{length}: no railing piece lies wholly in that range"
                    )));
                }
                e.mesh = kept;
                planted.push(Planted {
                    defect: d.clone(),
                    element: "railings".into(),
                    area_m2: 0.0,
                    depth_mm: 0.0,
                    centre: to_world(centre),
                    normal: [0.0; 3],
                    count: removed as u64,
                    length_m,
                });
            }
            Defect::Settle { pier, offset_mm } => {
                let e = elements
                    .iter_mut()
                    .find(|e| e.class == Some(ElementClass::Pier) && &e.name == pier)
                    .ok_or_else(|| bad(format!("settle: no pier '{pier}'")))?;
                let built = pier
                    .strip_prefix("pier_")
                    .and_then(|k| k.parse::<usize>().ok())
                    .and_then(|k| params.piers.get(k.wrapping_sub(1)))
                    .ok_or_else(|| bad(format!("settle: no pier '{pier}'")))?;
                e.mesh = super::bridge::settled_pier_mesh(params, built, offset_mm * 1e-3);
                let n = e.mesh.vertices.len().max(1) as f64;
                let c = e.mesh.vertices.iter().fold(V3::zeros(), |a, v| a + v) / n;
                planted.push(Planted {
                    defect: d.clone(),
                    element: pier.clone(),
                    area_m2: 0.0,
                    depth_mm: -offset_mm,
                    centre: to_world(c),
                    normal: [0.0; 3],
                    count: e.mesh.triangles.len() as u64,
                    length_m: 0.0,
                });
            }
            _ => {}
        }
    }
    Ok((super::scene::index(elements), planted))
}

/// The mesh without its connected pieces (shared vertices) whose bounding box `drop(lo, hi)` selects;
/// the number of triangles removed, the centre of what was removed and its extent along x.
fn drop_pieces(m: &Mesh, drop: impl Fn(V3, V3) -> bool) -> (Mesh, usize, V3, f64) {
    let mut sets = crate::base::sets::Sets::new(m.vertices.len());
    for t in &m.triangles {
        sets.join(t[0], t[1]);
        sets.join(t[1], t[2]);
    }
    let mut boxes: std::collections::HashMap<u32, (V3, V3)> = std::collections::HashMap::new();
    for (i, v) in m.vertices.iter().enumerate() {
        let b = boxes.entry(sets.root(i as u32)).or_insert((*v, *v));
        b.0 = b.0.inf(v);
        b.1 = b.1.sup(v);
    }
    let mut out = Mesh::default();
    let (mut removed, mut sum, mut n) = (0, V3::zeros(), 0.0);
    let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut keep_tris = Vec::new();
    for t in &m.triangles {
        let (lo, hi) = boxes[&sets.root(t[0])];
        if drop(lo, hi) {
            removed += 1;
            sum += (lo + hi) / 2.0;
            n += 1.0;
            (x0, x1) = (x0.min(lo.x), x1.max(hi.x));
        } else {
            keep_tris.push(*t);
        }
    }
    out.vertices = m.vertices.clone();
    out.triangles = keep_tris;
    (out, removed, if n > 0.0 { sum / n } else { V3::zeros() }, if n > 0.0 { x1 - x0 } else { 0.0 })
}

/// Where a spall or bulge goes: the centre on the face, the outward normal and two in-plane axes.
fn locate(e: &Element, face: &str, at: f64) -> Option<(V3, V3, V3, V3)> {
    let f = face_dir(face)?;
    let axis = if e.class == Some(ElementClass::Girder) { V3::x() } else { V3::z() };
    let base = if e.class == Some(ElementClass::Girder) {
        0.0
    } else {
        e.mesh.vertices.iter().map(|v| v.z).fold(f64::INFINITY, f64::min)
    };
    let target = base + at;
    // The largest triangle facing that way whose span along the axis holds the position: the web or
    // the pier face, not a chamfer or a cantilever edge.
    let mut best: Option<(f64, V3, V3)> = None;
    for t in &e.mesh.triangles {
        let [a, b, c] = t.map(|i| e.mesh.vertices[i as usize]);
        let cr = (b - a).cross(&(c - a));
        let area = cr.norm() / 2.0;
        let Some(n) = cr.try_normalize(0.0) else { continue };
        let (lo, hi) = (
            [a, b, c].iter().map(|v| v.dot(&axis)).fold(f64::INFINITY, f64::min),
            [a, b, c].iter().map(|v| v.dot(&axis)).fold(f64::NEG_INFINITY, f64::max),
        );
        if n.dot(&f) >= 0.5 && lo <= target && target <= hi && best.is_none_or(|(ba, _, _)| area > ba) {
            best = Some((area, (a + b + c) / 3.0, n));
        }
    }
    let (_, g, n) = best?;
    let u = (axis - n * axis.dot(&n)).try_normalize(1e-9)?;
    let centre = g + u * ((target - g.dot(&axis)) / u.dot(&axis));
    let w = n.cross(&u);
    Some((centre, n, u, w))
}

/// Where a ray that met the face at `q` (patch coordinates: `a`, `b` in the face's plane from the patch
/// centre, `c` along the outward normal, `q.c` = 0) meets a patch of half side `half` displaced by `shift`
/// along the normal, travelling `dir` (`dir.c` < 0, toward the face): the distance along the ray from `q`
/// (negative: before the face), or `None` where the patch does not change the return.
///
/// A recess (`shift` < 0) is a box-shaped cavity: a ray entering its opening runs on to the floor, or
/// first to the cavity's far wall when it comes in at a slant; a ray meeting the face outside the opening
/// is unchanged. A raised patch (`shift` > 0) is a solid box on the face: a ray meets its top or, coming
/// in at a slant, one of its sides, whether or not it would have met the face inside the patch, and the
/// rays it does not cross are unchanged. So a slanting scanner leaves the floor in the shadow of the near
/// wall and catches the far wall, and the moved returns stay within the patch's outline, as on a real
/// spall or bulge.
fn patch_hit(q: [f64; 3], dir: [f64; 3], half: f64, shift: f64) -> Option<f64> {
    let inside = |x: f64| x.abs() <= half;
    // The distance along the ray within which it lies over the patch's outline, per in-plane axis.
    let span = |k: usize| -> (f64, f64) {
        if dir[k] == 0.0 {
            return if inside(q[k]) { (f64::NEG_INFINITY, f64::INFINITY) } else { (f64::INFINITY, f64::NEG_INFINITY) };
        }
        let (s1, s2) = ((-half - q[k]) / dir[k], (half - q[k]) / dir[k]);
        (s1.min(s2), s1.max(s2))
    };
    let ((a0, a1), (b0, b1)) = (span(0), span(1));
    if shift < 0.0 {
        // Into the cavity: the floor at depth |shift|, or the wall where the ray leaves the outline.
        if !(inside(q[0]) && inside(q[1])) {
            return None;
        }
        return Some((shift / dir[2]).min(a1).min(b1));
    }
    // Onto the box: where the ray, before the face, enters the slab of heights 0..shift and the outline.
    let (c0, c1) = (shift / dir[2], 0.0);
    let enter = a0.max(b0).max(c0);
    let leave = a1.min(b1).min(c1);
    (enter <= leave).then_some(enter)
}

/// Moves the returns of every spall and bulge patch (after scanning, per station) and gives their truth.
pub fn apply(
    defects: &[Defect],
    scene: &Scene,
    stations: &[Station],
    raws: &mut [RawScan],
    to_world: impl Fn(V3) -> [f64; 3],
) -> Result<Vec<Planted>> {
    let mut planted = Vec::new();
    for d in defects {
        let (element, face, at, area, signed_mm) = match d {
            Defect::Spall { element, face, at, area_m2, depth_mm } => (element, face, *at, *area_m2, -depth_mm),
            Defect::Bulge { element, face, at, area_m2, height_mm } => (element, face, *at, *area_m2, *height_mm),
            _ => continue,
        };
        let e = scene
            .elements
            .iter()
            .find(|e| &e.name == element && e.class.is_some_and(|c| c != ElementClass::Terrain))
            .ok_or_else(|| bad(format!("{element}: no such structural element (girder, pier_K, foundation)")))?;
        let (c, n, u, w) = locate(e, face, at).ok_or_else(|| bad(format!("{element}: no {face} face at {at} m")))?;
        let half = area.sqrt() / 2.0;
        let shift = signed_mm * 1e-3;
        // A slanting ray can meet a raised patch's side well outside its outline: ten heights covers
        // incidences up to 84°.
        let reach = half + if shift > 0.0 { 10.0 * shift } else { 0.0 };
        let mut moved = 0u64;
        for (st, raw) in stations.iter().zip(raws.iter_mut()) {
            let o = V3::from(st.position);
            for (k, p) in raw.points.iter_mut().enumerate() {
                if raw.labels[k] != e.label {
                    continue;
                }
                let r = *p - c;
                if r.dot(&n).abs() > 0.05 || r.dot(&u).abs() > reach || r.dot(&w).abs() > reach {
                    continue;
                }
                let ray = (*p - o).normalize();
                let cos = ray.dot(&n);
                if cos >= 0.0 {
                    continue;
                }
                // The noiseless meeting with the face plane; the return keeps its range error along the ray.
                let face_at = *p - ray * (r.dot(&n) / cos);
                let q = face_at - c;
                let local = |v: V3| [v.dot(&u), v.dot(&w), v.dot(&n)];
                if let Some(s) = patch_hit(local(q), local(ray), half, shift) {
                    *p += ray * s;
                    moved += 1;
                }
            }
        }
        if moved == 0 {
            return Err(bad(format!(
                "{element}:{face}:{at}: no scan return falls on the patch (not seen from any station?)"
            )));
        }
        planted.push(Planted {
            defect: d.clone(),
            element: element.clone(),
            area_m2: area,
            depth_mm: signed_mm,
            centre: to_world(c),
            normal: n.into(),
            count: moved,
            length_m: 0.0,
        });
    }
    Ok(planted)
}

#[cfg(test)]
mod tests {
    use super::patch_hit;

    const S: f64 = std::f64::consts::FRAC_1_SQRT_2;

    #[test]
    fn a_recess_takes_a_slanting_ray_to_its_floor_or_its_far_wall() {
        // Straight in at the centre: the floor, 25 mm behind the face.
        assert!((patch_hit([0.0, 0.0, 0.0], [0.0, 0.0, -1.0], 0.25, -0.025).unwrap() - 0.025).abs() < 1e-12);
        // At 45°, 0.2 m from the centre: 25 mm in along the face before the floor, within the outline.
        let s = patch_hit([0.2, 0.0, 0.0], [S, 0.0, -S], 0.25, -0.025).unwrap();
        assert!((s * S - 0.025).abs() < 1e-12);
        // 10 mm from the far edge: the far wall, 10 mm deep.
        let s = patch_hit([0.24, 0.0, 0.0], [S, 0.0, -S], 0.25, -0.025).unwrap();
        assert!((s * S - 0.01).abs() < 1e-12);
        // Outside the opening the face is unchanged.
        assert_eq!(patch_hit([0.26, 0.0, 0.0], [S, 0.0, -S], 0.25, -0.025), None);
    }

    #[test]
    fn a_raised_patch_catches_slanting_rays_on_its_top_and_sides() {
        // Straight in: the top, 30 mm before the face.
        assert!((patch_hit([0.1, 0.0, 0.0], [0.0, 0.0, -1.0], 0.25, 0.03).unwrap() + 0.03).abs() < 1e-12);
        // A ray meeting the face 20 mm past the far edge came over the patch: its top caught it (the face
        // there lies in the patch's shadow).
        let s = patch_hit([0.27, 0.0, 0.0], [S, 0.0, -S], 0.25, 0.03).unwrap();
        assert!((-s * S - 0.03).abs() < 1e-12, "{s}");
        // The same ray from the other side passes clear of it.
        assert_eq!(patch_hit([-0.27, 0.0, 0.0], [S, 0.0, -S], 0.25, 0.03), None);
        // Within the outline, 10 mm from the edge it comes in over: it meets that side, 10 mm up.
        let s = patch_hit([-0.24, 0.0, 0.0], [S, 0.0, -S], 0.25, 0.03).unwrap();
        assert!((-s * S - 0.01).abs() < 1e-12, "{s}");
    }
}
