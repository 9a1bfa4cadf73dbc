//! Modelling: lofted solids are closed and outward, their volumes agree with independent computations,
//! segments share their junctions, piers reach their extents, footings are exact cylinders or lofts.

// Test code: a failed unwrap is a failed test with its message (clippy.toml allows it in #[test]s,
// not in the helpers beside them).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use asbuilt::base::mesh::{Topology, polygon_area};
use asbuilt::element::*;
use asbuilt::model::{self, Body, ModelOptions, sample};
use std::f64::consts::PI;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn solid<'a>(m: &'a model::Model, id: &str) -> &'a model::Solid {
    m.solids.iter().find(|s| s.id == id).unwrap_or_else(|| panic!("no solid {id}"))
}

/// The exact girder volume between stations `a` and `b` by composite Simpson integration of the closed-form
/// section area — independent of the mesh.
fn exact_girder_volume(a: f64, b: f64) -> f64 {
    let n = 2000;
    let h = (b - a) / n as f64;
    (0..=n)
        .map(|k| {
            let w = if k == 0 || k == n {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            w * sample::section_area(a + k as f64 * h)
        })
        .sum::<f64>()
        * h
        / 3.0
}

#[test]
fn sample_bridge_models_into_checked_solids() {
    let set = sample::small_bridge();
    let m = model::build(&set, &ModelOptions::default()).unwrap();
    assert_eq!(m.solids.len(), 7);
    assert_eq!(m.frame.origin, [512346.0, 6612345.0, 248.0]);
    for s in &m.solids {
        let kind = if s.class == ElementClass::Terrain { Topology::Surface } else { Topology::Solid };
        assert_eq!(s.body.mesh().check(kind), Ok(()), "{}", s.id);
        assert!(s.body.mesh().min_angle() >= 0.3, "{}", s.id);
    }
}

#[test]
fn girder_volumes_match_the_exact_section_integral() {
    let m = model::build(&sample::small_bridge(), &ModelOptions::default()).unwrap();
    let mut total = 0.0;
    for k in 0..3 {
        let s = solid(&m, &format!("girder_segment_{}", k + 1));
        let (a, b) = (sample::SEGMENT_ENDS[k], sample::SEGMENT_ENDS[k + 1]);
        let v = s.quantities.volume.unwrap();
        // Against the prismatoid formula per pair of sections (what a straight loft between them is)…
        let stations: Vec<f64> = (0..=((b - a) / sample::SECTION_SPACING) as usize)
            .map(|i| a + i as f64 * sample::SECTION_SPACING)
            .collect();
        let prismatoids = prismatoid_sum(&stations);
        assert!(rel(v, prismatoids) < 1e-6, "segment {}: {v} vs {prismatoids}", k + 1);
        // …and against the exact solid: straight lofting of a parabolic depth every 2.5 m loses < 0.02 %.
        let exact = exact_girder_volume(a, b);
        assert!(rel(v, exact) < 2e-4, "segment {}: {v} vs {exact}", k + 1);
        assert!((s.quantities.length - (b - a)).abs() < 1e-9);
        for (i, area) in s.quantities.section_areas.iter().enumerate() {
            let u = a + i as f64 * sample::SECTION_SPACING;
            assert!((area - sample::section_area(u)).abs() < 1e-7, "section {i}: {area}");
        }
        total += v;
    }
    assert!(rel(total, exact_girder_volume(0.0, 130.0)) < 2e-4);
}

#[test]
fn consecutive_segments_share_their_boundary_section() {
    let m = model::build(&sample::small_bridge(), &ModelOptions::default()).unwrap();
    let ring = |id: &str, last: bool| {
        let mesh = solid(&m, id).body.mesh();
        let n = mesh.vertices.len();
        if last { mesh.vertices[n - 9..].to_vec() } else { mesh.vertices[..9].to_vec() }
    };
    assert_eq!(ring("girder_segment_1", true), ring("girder_segment_2", false));
    assert_eq!(ring("girder_segment_2", true), ring("girder_segment_3", false));
}

#[test]
fn a_gap_between_segments_is_closed_by_the_previous_segment() {
    let mut set = sample::small_bridge();
    // Drop the last two sections of segment 1: a 5 m gap to segment 2.
    if let Geometry::GirderSegment(g) = &mut set.elements[0].geometry {
        g.sections.truncate(g.sections.len() - 2);
    }
    let m = model::build(&set, &ModelOptions::default()).unwrap();
    let s1 = solid(&m, "girder_segment_1");
    assert!((s1.quantities.length - 40.0).abs() < 1e-9, "{}", s1.quantities.length);
    // The gap is lofted straight from the section at 35 m to segment 2's first section at 40 m.
    let mut stations: Vec<f64> = (0..=14).map(|i| i as f64 * 2.5).collect();
    stations.push(40.0);
    let expect = prismatoid_sum(&stations);
    assert!(rel(s1.quantities.volume.unwrap(), expect) < 1e-6, "{} vs {expect}", s1.quantities.volume.unwrap());
    assert_eq!(s1.quantities.section_areas.len(), 16);
}

/// Σ h/6 (A0 + 4 Am + A1) over consecutive stations, from the closed-form sections.
fn prismatoid_sum(stations: &[f64]) -> f64 {
    stations
        .windows(2)
        .map(|w| {
            (w[1] - w[0]) / 6.0 * (sample::section_area(w[0]) + 4.0 * mid_area(w[0], w[1]) + sample::section_area(w[1]))
        })
        .sum()
}

/// Area of the vertex-wise average of the sections at `a` and `b` (the mid-section of a straight loft).
fn mid_area(a: f64, b: f64) -> f64 {
    let (p, q) = (sample::section_yz(a), sample::section_yz(b));
    let ring: Vec<[f64; 3]> = (0..9).map(|i| [0.0, (p[i][0] + q[i][0]) / 2.0, (p[i][1] + q[i][1]) / 2.0]).collect();
    polygon_area(&ring)
}

#[test]
fn piers_run_from_foundation_to_soffit_and_are_exact_boxes() {
    let m = model::build(&sample::small_bridge(), &ModelOptions::default()).unwrap();
    for (k, u) in sample::PIER_STATIONS.iter().enumerate() {
        let s = solid(&m, &format!("pier_{}", k + 1));
        let height = sample::MID[2] - sample::depth(*u) - sample::FOOTING_Z[1];
        assert!((s.quantities.length - height).abs() < 1e-12);
        let exact = sample::PIER_SIZE[0] * sample::PIER_SIZE[1] * height;
        assert!(rel(s.quantities.volume.unwrap(), exact) < 1e-9, "{} vs {exact}", s.quantities.volume.unwrap());
        let zs: Vec<f64> = s.body.mesh().vertices.iter().map(|p| p[2] + m.frame.origin[2]).collect();
        let (lo, hi) = zs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), z| (a.min(*z), b.max(*z)));
        assert!((lo - sample::FOOTING_Z[1]).abs() < 1e-9 && (hi - (sample::FOOTING_Z[1] + height)).abs() < 1e-9);
        let perimeter = 2.0 * (sample::PIER_SIZE[0] + sample::PIER_SIZE[1]);
        assert!(rel(s.quantities.outer_surface_area, perimeter * height) < 1e-9);
    }
}

/// A pier tapering linearly from 3 × 2 m to 2 × 1.5 m, fitted only between 2 m and 6 m, extents at 0 and 10 m:
/// the regression extends it exactly, and the frustum volume follows the prismatoid formula.
#[test]
fn tapered_pier_is_extended_by_regression() {
    let size = |s: f64| (3.0 - 0.1 * s, 2.0 - 0.05 * s);
    let origin = [512300.25, 6612300.75, 250.0];
    let sections = (0..9)
        .map(|k| {
            let s = 2.0 + 0.5 * k as f64;
            let (a, b) = size(s);
            let c = |x: f64, y: f64| Vertex {
                p: [origin[0] + x, origin[1] + y, origin[2] + s],
                status: VertexStatus::Measured,
            };
            PierSection {
                station: s,
                corners: [c(-a / 2.0, -b / 2.0), c(a / 2.0, -b / 2.0), c(a / 2.0, b / 2.0), c(-a / 2.0, b / 2.0)],
            }
        })
        .collect();
    let pier = ElementDef {
        id: "pier_9".into(),
        name: "Pier 9".into(),
        geometry: Geometry::Pier(Pier {
            index: 9,
            axis: Axis { origin, direction: [0.0, 0.0, 1.0] },
            sections,
            bottom: Extent { station: 0.0, source: ExtentSource::Terrain },
            top: Extent { station: 10.0, source: ExtentSource::GirderSoffit },
            fillet_radii: None,
            told_fillet: None,
            faces: Default::default(),
        }),
        quality: FitQuality::default(),
        provenance: Provenance::default(),
    };
    let m = model::build(&ElementSet::new("T", 0, vec![pier]), &ModelOptions::default()).unwrap();
    let q = &m.solids[0].quantities;
    let area = |s: f64| size(s).0 * size(s).1;
    let prismatoid = 10.0 / 6.0 * (area(0.0) + 4.0 * area(5.0) + area(10.0));
    // Exact up to the 6e-11 m resolution of f64 at E≈5e5 (amplified by the extrapolation).
    assert!(rel(q.volume.unwrap(), prismatoid) < 1e-9, "{} vs {prismatoid}", q.volume.unwrap());
    assert!((q.section_areas[0] - area(0.0)).abs() < 1e-8);
    assert!((q.section_areas[q.section_areas.len() - 1] - area(10.0)).abs() < 1e-8);
}

#[test]
fn constant_footing_is_an_exact_cylinder() {
    let m = model::build(&sample::small_bridge(), &ModelOptions::default()).unwrap();
    let s = solid(&m, "foundation_1");
    let Body::Cylinder { cylinder, mesh } = &s.body else { panic!("cylinder expected") };
    let (r, h) = (sample::FOOTING_RADIUS, sample::FOOTING_Z[1] - sample::FOOTING_Z[0]);
    assert_eq!((cylinder.radius, cylinder.height), (r, h));
    assert!(rel(s.quantities.volume.unwrap(), PI * r * r * h) < 1e-12);
    assert!(rel(s.quantities.gross_surface_area, 2.0 * PI * r * r + 2.0 * PI * r * h) < 1e-12);
    // The tessellation is the inscribed n-gon prism, within the 0.1 mm sagitta of the circle.
    let n = model::circle_vertices(r, model::CIRCLE_SAGITTA) as f64;
    let ngon = n / 2.0 * r * r * (2.0 * PI / n).sin() * h;
    assert!(rel(mesh.volume(), ngon) < 1e-12);
    assert!(rel(mesh.volume(), PI * r * r * h) < 3e-5);
}

#[test]
fn varying_footing_is_lofted_circles() {
    let mut set = sample::small_bridge();
    let Geometry::DrumFooting(f) = &mut set.elements[5].geometry else { panic!("footing at 5") };
    for (k, c) in f.circles.iter_mut().enumerate() {
        c.radius = 5.5 + 0.01 * k as f64; // 5.50 … 5.54 m: beyond the 10 mm tolerance
    }
    let m = model::build(&set, &ModelOptions::default()).unwrap();
    let s = solid(&m, "foundation_1");
    assert!(matches!(s.body, Body::Loft(_)));
    assert_eq!(s.body.mesh().check(Topology::Solid), Ok(()));
    // Radius linear in z (5.5 at z 248.75, +0.02 / m), extrapolated to both ends: a conical frustum.
    let r = |z: f64| 5.5 + 0.02 * (z - 248.75);
    let (z0, z1) = (sample::FOOTING_Z[0], sample::FOOTING_Z[1]);
    let frustum = PI * (z1 - z0) / 3.0 * (r(z0).powi(2) + r(z0) * r(z1) + r(z1).powi(2));
    // The lofted polygons lie within the 0.1 mm sagitta: less than 3e-5 less area than the circles.
    assert!(rel(s.quantities.volume.unwrap(), frustum) < 3e-5, "{} vs {frustum}", s.quantities.volume.unwrap());
}

#[test]
fn terrain_is_an_open_upward_tin() {
    let set = sample::small_bridge();
    let m = model::build(&set, &ModelOptions::default()).unwrap();
    let s = solid(&m, "terrain");
    let Body::Surface { mesh, filled } = &s.body else { panic!("surface expected") };
    assert_eq!(mesh.check(Topology::Surface), Ok(()));
    assert!(mesh.check(Topology::Solid).unwrap_err().contains("not closed"));
    // Cells whose centre lies within 12 m of the foundation: centres (0 | ±10, ±5), 2 triangles each.
    assert_eq!(filled.iter().filter(|f| **f).count(), 12);
    assert!(s.quantities.volume.is_none());
    assert!(s.quantities.gross_surface_area > 150.0 * 80.0);
}

#[test]
fn crown_smoothing_straightens_ip5_and_is_off_by_default() {
    let mut set = sample::small_bridge();
    // A 20 mm bump on the crown of one section: kept by default, smoothed away on request.
    if let Geometry::GirderSegment(g) = &mut set.elements[1].geometry {
        g.sections[4].points[4].p[2] += 0.02;
    }
    let crown_z =
        |m: &model::Model| solid(m, "girder_segment_2").body.mesh().vertices[4 * 9 + 4][2] + m.frame.origin[2];
    let kept = model::build(&set, &ModelOptions::default()).unwrap();
    assert!((crown_z(&kept) - (sample::MID[2] + 0.02)).abs() < 1e-9);
    let smooth = model::build(&set, &ModelOptions { smooth_crown: true, ..ModelOptions::default() }).unwrap();
    assert!((crown_z(&smooth) - sample::MID[2]).abs() < 0.002, "{}", crown_z(&smooth) - sample::MID[2]);
    for s in &smooth.solids {
        let kind = if s.class == ElementClass::Terrain { Topology::Surface } else { Topology::Solid };
        assert_eq!(s.body.mesh().check(kind), Ok(()));
    }
}

#[test]
fn crown_smoothing_follows_a_girder_curved_in_plan() {
    // The sample girder bent onto a 400 m plan radius about its mid-span: every vertex's station and
    // offset become arc length and radial offset, as on a curved alignment (sagitta 5.3 m over 130 m).
    let mut set = sample::small_bridge();
    let (d, l) = sample::girder_frame();
    let r = 400.0;
    let bend = |p: [f64; 3]| {
        let q = [p[0] - sample::MID[0], p[1] - sample::MID[1]];
        let (u, v) = (q[0] * d[0] + q[1] * d[1], q[0] * l[0] + q[1] * l[1]);
        let th = u / r;
        let (x, y) = ((r - v) * th.sin(), r - (r - v) * th.cos());
        [sample::MID[0] + x * d[0] + y * l[0], sample::MID[1] + x * d[1] + y * l[1], p[2]]
    };
    for e in &mut set.elements {
        if let Geometry::GirderSegment(g) = &mut e.geometry {
            for s in &mut g.sections {
                s.points.iter_mut().for_each(|v| v.p = bend(v.p));
            }
        }
    }
    let crowns = |m: &model::Model| -> Vec<[f64; 3]> {
        let body = solid(m, "girder_segment_2").body.mesh();
        (0..4).map(|k| body.vertices[k * 9 + 4]).collect()
    };
    let kept = model::build(&set, &ModelOptions::default()).unwrap();
    let smooth = model::build(&set, &ModelOptions { smooth_crown: true, ..ModelOptions::default() }).unwrap();
    for (a, b) in crowns(&kept).iter().zip(crowns(&smooth)) {
        let moved = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        assert!(moved < 0.001, "the crown of an exactly curved girder moved {moved} m");
    }
}

#[test]
fn fillets_add_arc_vertices_and_reduce_the_section() {
    let mut set = sample::small_bridge();
    for e in &mut set.elements {
        if let Geometry::GirderSegment(g) = &mut e.geometry {
            for s in &mut g.sections {
                s.fillet_radii = Some([0.3, 0.2, 0.05, 0.05, 0.0, 0.05, 0.05, 0.2, 0.3]);
            }
        }
    }
    let sharp = model::build(&set, &ModelOptions::default()).unwrap();
    let round = model::build(&set, &ModelOptions { fillets: true, ..ModelOptions::default() }).unwrap();
    for id in ["girder_segment_1", "girder_segment_2", "girder_segment_3"] {
        let (a, b) = (solid(&sharp, id), solid(&round, id));
        assert_eq!(b.body.mesh().check(Topology::Solid), Ok(()), "{id}");
        // 8 rounded corners (not the crown): 4 pieces at IP1/IP9 (r 0.3 m), 3 at IP2/IP8 (r 0.2 m), one
        // (a chamfer) at the 50 mm edge corners, whose 4-piece arcs would be slivers against the 2.5 m
        // section spacing; then edges over 2 m split.
        assert_eq!(b.quantities.section_areas.len(), a.quantities.section_areas.len());
        let per_ring = b.body.mesh().vertices.len() / a.quantities.section_areas.len();
        assert!(per_ring > 9 + 2 * 4 + 2 * 3 + 4, "{per_ring}");
        for (sa, sb) in a.quantities.section_areas.iter().zip(&b.quantities.section_areas) {
            // Fillets only remove (convex corners) or add (concave IP2/IP8) a few hundredths of a m².
            assert!(sb != sa && (sb - sa).abs() < 0.05, "{sa} → {sb}");
        }
        let (va, vb) = (a.quantities.volume.unwrap(), b.quantities.volume.unwrap());
        assert!(rel(vb, va) < 0.002, "{id}: {va} → {vb}");
    }
}

#[test]
fn bad_sections_are_refused_with_the_element_named() {
    let mut set = sample::small_bridge();
    if let Geometry::Pier(p) = &mut set.elements[3].geometry {
        p.sections[3].corners.swap(1, 2); // a bow-tie section
    }
    let e = model::build(&set, &ModelOptions::default()).unwrap_err();
    assert_eq!((e.element, e.id.as_str()), (3, "pier_1"));
    assert_eq!(e.reason, "the section at station 2.000 m intersects itself (corners out of order?)");
    let reason = e.reason.clone();
    assert_eq!(
        e.at(std::path::Path::new("e.json")).to_string(),
        format!("e.json: key `elements[3]`: pier_1: {reason}")
    );
}

#[test]
fn pier_cut_inside_its_fitted_sections_keeps_only_the_inner_ones() {
    let mut set = sample::small_bridge();
    let Geometry::Pier(p) = &mut set.elements[3].geometry else { panic!("pier at 3") };
    p.bottom.station = 1.2; // a damaged base cut above the first fitted slices
    p.top.station = 8.3;
    let m = model::build(&set, &ModelOptions::default()).unwrap();
    let s = solid(&m, "pier_1");
    let exact = sample::PIER_SIZE[0] * sample::PIER_SIZE[1] * 7.1;
    assert!(rel(s.quantities.volume.unwrap(), exact) < 1e-9);
    // Ends at 1.2 and 8.3; fitted 1.5 … 8.0 in between (nearer than 0.103 m = 5.9 m · tan 1° are dropped).
    assert_eq!(s.quantities.section_areas.len(), 2 + 14);
}

#[test]
fn overlapping_segment_is_trimmed_at_the_next_segments_first_section() {
    let mut set = sample::small_bridge();
    let reference = model::build(&set, &ModelOptions::default()).unwrap();
    if let Geometry::GirderSegment(g) = &mut set.elements[0].geometry {
        // Segment 1 fitted 5 m into segment 2 (with the segment-2 geometry there).
        for station in [42.5, 45.0] {
            let yz = sample::section_yz(station);
            let points = std::array::from_fn(|i| Vertex {
                p: sample::girder_point(station, yz[i][0], yz[i][1]),
                status: VertexStatus::Measured,
            });
            g.sections.push(GirderSection { station, points, fillet_radii: None });
        }
    }
    let m = model::build(&set, &ModelOptions::default()).unwrap();
    let (a, b) = (solid(&m, "girder_segment_1"), solid(&reference, "girder_segment_1"));
    assert_eq!(a.body.mesh(), b.body.mesh());
    assert_eq!(a.quantities, b.quantities);
}

#[test]
fn footing_slices_in_any_order_and_repeated_heights_loft_cleanly() {
    let mut set = sample::small_bridge();
    let Geometry::DrumFooting(f) = &mut set.elements[5].geometry else { panic!("footing at 5") };
    for (k, c) in f.circles.iter_mut().enumerate() {
        c.radius = 5.5 + 0.01 * k as f64;
    }
    let sorted = model::build(&set, &ModelOptions::default()).unwrap();
    let Geometry::DrumFooting(f) = &mut set.elements[5].geometry else { panic!("footing at 5") };
    f.circles.reverse();
    let twice = f.circles[2];
    f.circles.push(twice);
    let m = model::build(&set, &ModelOptions::default()).unwrap();
    let (a, b) = (solid(&sorted, "foundation_1"), solid(&m, "foundation_1"));
    assert_eq!(b.body.mesh().check(Topology::Solid), Ok(()));
    assert!(rel(a.quantities.volume.unwrap(), b.quantities.volume.unwrap()) < 1e-12);
}

/// Straight lofting of the parabolic depth converges with the square of the section spacing: at the
/// reference workflow's 0.5 m the girder volume is within 1e-5 of the exact integral (2.5 m: ~1.5e-4).
#[test]
fn girder_volume_converges_quadratically_with_section_spacing() {
    let err = |spacing: f64| {
        let m = model::build(&sample::bridge(spacing), &ModelOptions::default()).unwrap();
        let v: f64 =
            m.solids.iter().filter(|s| s.class == ElementClass::Girder).map(|s| s.quantities.volume.unwrap()).sum();
        rel(v, exact_girder_volume(0.0, 130.0))
    };
    let (coarse, fine) = (err(2.5), err(0.5));
    assert!(fine < 1e-5, "{fine}");
    let ratio = coarse / fine;
    assert!((ratio - 25.0).abs() < 1.0, "error ratio {ratio} for 5× finer sections");
}

mod accuracy;
mod tin;

/// A plumb column of `height` m at projected coordinates, its radius `r(t)` for `t` from 0 (foot) to 1.
fn column(height: f64, r: impl Fn(f64) -> f64) -> ElementDef {
    let o = [512345.678, 6612345.678, 250.0];
    let n = 21;
    let sections = (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64;
            let p = [o[0], o[1], o[2] + t * height];
            ColumnSection { station: t * height, centre: Vertex { p, status: VertexStatus::Measured }, radius: r(t) }
        })
        .collect();
    ElementDef {
        id: "pier_5".into(),
        name: "Pier 5".into(),
        geometry: Geometry::Column(Column {
            index: 5,
            axis: Axis { origin: o, direction: [0.0, 0.0, 1.0] },
            sections,
            bottom: Extent { station: 0.0, source: ExtentSource::Foundation },
            top: Extent { station: height, source: ExtentSource::GirderSoffit },
        }),
        quality: FitQuality::default(),
        provenance: Provenance::default(),
    }
}

#[test]
fn columns_are_exact_cylinders_or_lofted_frustums_without_needles() {
    // A tall straight column is one exact cylinder whose tessellation has no needle triangles (a 15 m
    // mantle in one band of 25 mm edges would have 0.1° ones); a tapered one is lofted and holds the
    // frustum's volume.
    let straight =
        model::build(&ElementSet::new("T", 0, vec![column(15.0, |_| 0.8)]), &ModelOptions::default()).unwrap();
    let s = solid(&straight, "pier_5");
    let Body::Cylinder { cylinder, mesh } = &s.body else { panic!("not a cylinder: {:?}", s.body) };
    assert!((cylinder.radius - 0.8).abs() < 1e-12 && (cylinder.height - 15.0).abs() < 1e-9);
    assert_eq!(mesh.check(Topology::Solid), Ok(()));
    assert!(mesh.min_angle() >= 0.3, "smallest angle {:.3}°", mesh.min_angle());
    assert!(rel(s.quantities.volume.unwrap(), PI * 0.64 * 15.0) < 1e-12);
    assert_eq!(s.class, ElementClass::Pier);

    let tapered =
        model::build(&ElementSet::new("T", 0, vec![column(12.0, |t| 0.9 - 0.2 * t)]), &ModelOptions::default())
            .unwrap();
    let s = solid(&tapered, "pier_5");
    assert!(matches!(s.body, Body::Loft(_)), "a tapered column is lofted");
    // The inscribed polygons stay within the 0.1 mm sagitta of the circles: 2 × 0.1 mm / 0.7 m of the area.
    let frustum = PI * 12.0 / 3.0 * (0.81 + 0.9 * 0.7 + 0.49);
    assert!(rel(s.quantities.volume.unwrap(), frustum) < 3e-4, "{} vs {frustum}", s.quantities.volume.unwrap());
}

#[test]
fn a_pad_footing_is_the_box_of_its_rectangle() {
    let (a, b, h) = (6.3, 12.0, 1.5);
    let (o, d) = ([512345.678, 6612345.678], [0.6f64, 0.8f64]);
    let at = |u: f64, v: f64| [o[0] + u * d[0] - v * d[1], o[1] + u * d[1] + v * d[0]];
    let pad = ElementDef {
        id: "footing_2".into(),
        name: "Footing 2".into(),
        geometry: Geometry::PadFooting(PadFooting {
            index: 2,
            corners: [at(0.0, 0.0), at(a, 0.0), at(a, b), at(0.0, b)],
            corner_status: [VertexStatus::Measured; 4],
            z_min: 120.0,
            z_max: 120.0 + h,
        }),
        quality: FitQuality::default(),
        provenance: Provenance::default(),
    };
    let set = ElementSet::new("T", 0, vec![pad]);
    assert_eq!(set.validate(), Ok(()));
    let m = model::build(&set, &ModelOptions::default()).unwrap();
    let s = solid(&m, "footing_2");
    assert_eq!(s.class, ElementClass::Foundation);
    assert_eq!(s.body.mesh().check(Topology::Solid), Ok(()));
    assert!(rel(s.quantities.volume.unwrap(), a * b * h) < 1e-9);
    assert!((s.quantities.length - b).abs() < 1e-9 && (s.quantities.width.unwrap() - a).abs() < 1e-9);
    // Corners going clockwise are refused with the key named.
    let mut cw = set.clone();
    if let Geometry::PadFooting(p) = &mut cw.elements[0].geometry {
        p.corners.reverse();
    }
    assert_eq!(cw.validate().unwrap_err().0, "elements[0].geometry.corners");
}
