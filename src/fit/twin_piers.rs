//! Twin piers: rectangular piers whose corresponding faces line up (pointing the same way, at the same
//! station along that direction, of the same length) are taken for one design, cast in one formwork, so
//! they share that dimension: an end support's pair of walls across their thickness, and the end piers at
//! the two ends of a bridge on the same side across their width. Mirrored piers are one design set the
//! other way round: faces of the same length pointing away from each other, as the end supports of a
//! symmetric bridge turn their abutment faces to opposite ends, and an end support's two walls their
//! outer sides to opposite edges of the deck. A face no station saw is placed
//! from its neighbouring faces ([`Pier::faces`]); where they show no rounded corner, a radius beyond
//! where their points end: at least that far out ([`FaceSight::UnseenAtLeast`]), and farther wherever the
//! view was blocked before the corner. On the foreign p4 scan an end pier's side faces were
//! seen to 0.36 m short of its abutment-side face, its twin's to 0.12 m short, and at the other end of
//! the bridge the mirrored pair's to 0.27 m and 0.01 m short. So across an unseen face a pier is made
//! as thick as the thickest of its twins and mirrors is across the same face, when that one is thicker;
//! never thinner, because the unseen face's own placement is a lower bound. A face placed from the
//! corners its neighbours show is an estimate either way, and stays (on the dense synthetic scans,
//! taking the thicker twin there made the inferred corners worse: 5.2 to 5.7 mm RMS on the demo).

use crate::base::robust::{P2, dot, sub};
use crate::element::{ElementDef, FaceSight, Geometry, Pier, PierSection, VertexStatus};

/// Faces of twins point the same way within this angle, degrees.
const PARALLEL_DEG: f64 = 3.0;
/// The twins' face lengths (the section's other side) agree within this share: the same formwork.
const SAME_LENGTH: f64 = 0.05;

/// One face of a pier in plan, from its middle section.
#[derive(Debug, Clone, Copy)]
struct PlanFace {
    /// Outward unit normal.
    normal: P2,
    /// Distance to the opposite face, m.
    thickness: f64,
    /// Length of the face, m.
    length: f64,
}

/// A rectangular pier as the twin search sees it.
struct Standing {
    /// Index in the element list.
    at: usize,
    centre: P2,
    faces: [PlanFace; 4],
    sight: [FaceSight; 4],
}

fn plan(c: [f64; 3]) -> P2 {
    [c[0], c[1]]
}

/// The plan faces of a section: face k runs from corner k to corner k + 1.
fn plan_faces(s: &PierSection) -> Option<(P2, [PlanFace; 4])> {
    let c: [P2; 4] = std::array::from_fn(|j| plan(s.corners[j].p));
    let centre = [c.iter().map(|p| p[0]).sum::<f64>() / 4.0, c.iter().map(|p| p[1]).sum::<f64>() / 4.0];
    let mut faces = [PlanFace { normal: [0.0; 2], thickness: 0.0, length: 0.0 }; 4];
    for (k, f) in faces.iter_mut().enumerate() {
        let (a, b) = (c[k], c[(k + 1) % 4]);
        let d = sub(b, a);
        let length = d[0].hypot(d[1]);
        if !(length > 1e-6) {
            return None;
        }
        let mut normal = [d[1] / length, -d[0] / length];
        if dot(normal, sub(a, centre)) < 0.0 {
            normal = [-normal[0], -normal[1]];
        }
        let (o1, o2) = (c[(k + 2) % 4], c[(k + 3) % 4]);
        let opposite = (dot(sub(a, o1), normal) + dot(sub(b, o2), normal)) / 2.0;
        *f = PlanFace { normal, thickness: opposite, length };
    }
    Some((centre, faces))
}

fn standing(at: usize, e: &ElementDef) -> Option<Standing> {
    let Geometry::Pier(p) = &e.geometry else { return None };
    let mid = p.sections.get(p.sections.len() / 2)?;
    let (centre, faces) = plan_faces(mid)?;
    Some(Standing { at, centre, faces, sight: p.faces })
}

/// Whether face `m` of `b` is the twin of face `k` of `a` (pointing the same way, at the same station
/// along it: centres apart by less than half the thickness) or its mirror (pointing the opposite way,
/// each pier behind the other's face), and of the same length.
fn alike_face(a: &Standing, k: usize, b: &Standing, m: usize) -> bool {
    let (fa, fb) = (a.faces[k], b.faces[m]);
    let parallel = PARALLEL_DEG.to_radians().cos();
    let along = dot(sub(b.centre, a.centre), fa.normal);
    let twin = dot(fa.normal, fb.normal) > parallel && along.abs() < 0.5 * fa.thickness.max(fb.thickness);
    let mirror = dot(fa.normal, fb.normal) < -parallel && along < 0.0;
    (twin || mirror) && (fa.length - fb.length).abs() <= SAME_LENGTH * fa.length.max(fb.length)
}

/// Moves face `k` of every section of `p` out by `by` along its normal: its two corners slide along the
/// neighbouring faces. The axis moves with the centre.
fn move_face(p: &mut Pier, k: usize, by: f64) {
    let mut shift = [0.0; 2];
    for s in &mut p.sections {
        let Some((_, faces)) = plan_faces(s) else { continue };
        let n = faces[k].normal;
        shift = [n[0] * by / 2.0, n[1] * by / 2.0];
        for (corner, from) in [(k, (k + 3) % 4), ((k + 1) % 4, (k + 2) % 4)] {
            let d = sub(plan(s.corners[corner].p), plan(s.corners[from].p));
            let along = dot(d, n);
            if along.abs() < 1e-9 {
                continue;
            }
            let t = by / along;
            let v = &mut s.corners[corner];
            v.p[0] += d[0] * t;
            v.p[1] += d[1] * t;
            v.status = VertexStatus::Inferred;
        }
    }
    p.axis.origin[0] += shift[0];
    p.axis.origin[1] += shift[1];
}

/// Across every face placed as a lower bound, each rectangular pier as thick as its thickest twin or
/// mirror there (see the module docs); says so in the pier's warnings.
pub fn thicken_unseen_faces(elements: &mut [ElementDef]) {
    let piers: Vec<Standing> = elements.iter().enumerate().filter_map(|(i, e)| standing(i, e)).collect();
    let mut moves = Vec::new();
    for a in &piers {
        for k in (0..4).filter(|&k| a.sight[k] == FaceSight::UnseenAtLeast) {
            let alike = piers
                .iter()
                .filter(|b| b.at != a.at)
                .flat_map(|b| (0..4).filter(move |&m| alike_face(a, k, b, m)).map(move |m| (b, b.faces[m].thickness)))
                .max_by(|x, y| x.1.total_cmp(&y.1));
            if let Some((b, thickness)) = alike {
                let by = thickness - a.faces[k].thickness;
                if by > 0.0 {
                    moves.push((a.at, k, by, elements[b.at].id.clone()));
                }
            }
        }
    }
    for (at, k, by, alike) in moves {
        let e = &mut elements[at];
        if let Geometry::Pier(p) = &mut e.geometry {
            move_face(p, k, by);
            e.quality.warnings.push(format!(
                "unseen face {k} placed {:.0} mm farther out: as thick across it as {alike}, alike in plan",
                by * 1e3
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::element::{Axis, Extent, ExtentSource, FitQuality, Provenance, Vertex};

    /// A pier `thick` × 6 m in plan centred at (x, y), faces 0…3 pointing −y, +x, +y, −x, face 1 seen
    /// as `sight`.
    fn pier(id: &str, x: f64, y: f64, thick: f64, sight: FaceSight) -> ElementDef {
        let section = |z: f64| PierSection {
            station: z,
            corners: [[-thick / 2.0, -3.0], [thick / 2.0, -3.0], [thick / 2.0, 3.0], [-thick / 2.0, 3.0]]
                .map(|[u, v]| Vertex { p: [x + u, y + v, z], status: VertexStatus::Measured }),
        };
        ElementDef {
            id: id.into(),
            name: id.into(),
            geometry: Geometry::Pier(Pier {
                index: 1,
                axis: Axis { origin: [x, y, 0.0], direction: [0.0, 0.0, 1.0] },
                sections: vec![section(0.0), section(5.0), section(10.0)],
                bottom: Extent { station: 0.0, source: ExtentSource::Terrain },
                top: Extent { station: 10.0, source: ExtentSource::GirderSoffit },
                fillet_radii: None,
                told_fillet: None,
                faces: [FaceSight::Seen, sight, FaceSight::Seen, FaceSight::Seen],
            }),
            quality: FitQuality::default(),
            provenance: Provenance::default(),
        }
    }

    fn thickness(e: &ElementDef) -> f64 {
        let Geometry::Pier(p) = &e.geometry else { panic!("a pier") };
        p.sections.iter().map(|s| plan_faces(s).unwrap().1[1].thickness).fold(f64::NAN, f64::max)
    }

    #[test]
    fn an_unseen_face_takes_its_twins_thickness_and_never_thins() {
        // An end support's pair 12 m apart across the axis, both +x faces unseen: the thinner is thickened.
        let at_least = FaceSight::UnseenAtLeast;
        let mut e = vec![pier("pier_1", 0.0, 0.0, 2.2, at_least), pier("pier_2", 0.0, 12.0, 2.45, at_least)];
        thicken_unseen_faces(&mut e);
        assert!((thickness(&e[0]) - 2.45).abs() < 1e-9 && (thickness(&e[1]) - 2.45).abs() < 1e-9);
        let Geometry::Pier(p) = &e[0].geometry else { panic!() };
        // The −x face stays; the +x face moved out by 0.25 m; the axis through the new centre.
        assert!(
            (p.sections[1].corners[0].p[0] + 1.1).abs() < 1e-9 && (p.sections[1].corners[1].p[0] - 1.35).abs() < 1e-9
        );
        assert!((p.axis.origin[0] - 0.125).abs() < 1e-9);
        assert_eq!(e[0].quality.warnings.len(), 1, "{:?}", e[0].quality.warnings);
        // Faces seen or placed from corners keep their place, whatever the twin; a pier at another
        // station is no twin.
        for sight in [FaceSight::Seen, FaceSight::UnseenFromCorners] {
            let mut e = vec![pier("pier_1", 0.0, 0.0, 2.2, sight), pier("pier_2", 0.0, 12.0, 2.45, at_least)];
            thicken_unseen_faces(&mut e);
            assert!((thickness(&e[0]) - 2.2).abs() < 1e-9 && (thickness(&e[1]) - 2.45).abs() < 1e-9);
        }
        let mut e = vec![pier("pier_1", 0.0, 0.0, 2.2, at_least), pier("pier_3", 5.0, 12.0, 2.45, FaceSight::Seen)];
        thicken_unseen_faces(&mut e);
        assert!((thickness(&e[0]) - 2.2).abs() < 1e-9);
    }

    #[test]
    fn an_unseen_face_takes_the_thickness_of_its_mirror_at_the_other_end() {
        // The end pier 70 m behind this one's unseen +x face turns its −x face the other way: the same
        // face of the same design. One 70 m ahead would face this one: no mirror.
        let at_least = FaceSight::UnseenAtLeast;
        let mut e = vec![pier("pier_1", 0.0, 0.0, 2.2, at_least), pier("pier_5", -70.0, 0.0, 2.45, FaceSight::Seen)];
        thicken_unseen_faces(&mut e);
        assert!((thickness(&e[0]) - 2.45).abs() < 1e-9, "{}", thickness(&e[0]));
        assert!(e[0].quality.warnings[0].contains("pier_5"), "{:?}", e[0].quality.warnings);
        let mut e = vec![pier("pier_1", 0.0, 0.0, 2.2, at_least), pier("pier_5", 70.0, 0.0, 2.45, FaceSight::Seen)];
        thicken_unseen_faces(&mut e);
        assert!((thickness(&e[0]) - 2.2).abs() < 1e-9, "{}", thickness(&e[0]));
    }
}
