//! Box-girder fitting against known truth: intersection points of measured and inferred vertices,
//! occlusion, ragged ends, clutter and automatic segmentation.

use super::support::*;
use asbuilt::config::GirderFit;
use asbuilt::element::{ElementDef, Geometry, VertexStatus};
use asbuilt::fit::{Fitter, Points, girder::GirderFitter};

/// Errors (m) of measured and inferred vertices against the truth sharp points at each vertex's station.
struct Errors {
    measured: Vec<f64>,
    inferred: Vec<f64>,
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|e| e * e).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

fn errors(defs: &[ElementDef], g: &Girder, place: &Placement) -> Errors {
    let mut e = Errors { measured: Vec::new(), inferred: Vec::new() };
    for d in defs {
        let Geometry::GirderSegment(seg) = &d.geometry else { panic!("girder segment expected") };
        let dir = place.direction();
        let same = seg.axis.direction[0] * dir[0] + seg.axis.direction[1] * dir[1] > 0.0;
        for sec in &seg.sections {
            for (j, v) in sec.points.iter().enumerate() {
                let l = place.to_local(v.p);
                let truth = g.sharp(l[0])[if same { j } else { 8 - j }];
                let err = (l[1] - truth[0]).hypot(l[2] - truth[1]);
                if std::env::var("DBG").is_ok() {
                    eprintln!(
                        "IP{} {:?} s {:.2} dy {:.1} dz {:.1}",
                        j + 1,
                        v.status,
                        l[0],
                        (l[1] - truth[0]) * 1e3,
                        (l[2] - truth[1]) * 1e3
                    );
                }
                match v.status {
                    VertexStatus::Measured => e.measured.push(err),
                    VertexStatus::Inferred => e.inferred.push(err),
                }
            }
        }
    }
    e
}

fn scan(seed: u64, azimuth_deg: f64) -> GirderScan {
    GirderScan { seed, azimuth_deg, density: 120.0, outliers: 0.02, railings: true, missing_side: false, ragged: 0.8 }
}

fn fit(cloud: &[[f64; 3]]) -> Vec<ElementDef> {
    let cfg = GirderFit::default();
    GirderFitter { cfg: &cfg }.fit(&Points::from_world(cloud), 1).expect("girder fits")
}

#[test]
fn girder_intersection_points_match_truth_on_three_seeds() {
    let g = Girder::reference(40.0);
    for (seed, az) in [(1, 40.0), (2, 75.0), (3, 130.0)] {
        let s = scan(seed, az);
        let defs = fit(&girder_cloud(&g, &s));
        let e = errors(&defs, &g, &Placement::new(az));
        eprintln!(
            "seed {seed} az {az}: {} segments, measured n={} rms={:.2} mm max={:.2} mm; inferred n={} rms={:.2} mm",
            defs.len(),
            e.measured.len(),
            rms(&e.measured) * 1e3,
            max(&e.measured) * 1e3,
            e.inferred.len(),
            rms(&e.inferred) * 1e3
        );
        assert!(e.measured.len() > 9 * 30, "too few measured vertices: {}", e.measured.len());
        assert!(rms(&e.measured) <= 0.005, "measured RMS {:.2} mm", rms(&e.measured) * 1e3);
        assert!(max(&e.measured) <= 0.020, "measured max {:.2} mm", max(&e.measured) * 1e3);
        assert!(rms(&e.inferred) <= 0.020, "inferred RMS {:.2} mm", rms(&e.inferred) * 1e3);
    }
}

fn sections(defs: &[ElementDef]) -> Vec<&asbuilt::element::GirderSegment> {
    defs.iter().map(|d| if let Geometry::GirderSegment(s) = &d.geometry { s } else { panic!("segment") }).collect()
}

#[test]
fn occluded_side_gives_inferred_vertices_not_failures() {
    let g = Girder::reference(40.0);
    let az = 40.0;
    let place = Placement::new(az);
    let s = GirderScan { missing_side: true, ..scan(5, az) };
    let defs = fit(&girder_cloud(&g, &s));
    let e = errors(&defs, &g, &place);
    eprintln!(
        "missing side: measured n={} rms={:.2} mm max={:.2} mm; inferred n={} rms={:.2} mm max={:.2} mm",
        e.measured.len(),
        rms(&e.measured) * 1e3,
        max(&e.measured) * 1e3,
        e.inferred.len(),
        rms(&e.inferred) * 1e3,
        max(&e.inferred) * 1e3
    );
    assert!(
        rms(&e.measured) <= 0.005 && max(&e.measured) <= 0.020,
        "measured {:.2} / {:.2} mm",
        rms(&e.measured) * 1e3,
        max(&e.measured) * 1e3
    );
    assert!(rms(&e.inferred) <= 0.020, "inferred RMS {:.2} mm", rms(&e.inferred) * 1e3);
    // Over the occluded first half IP6 and IP7 (the right edge face's ends) are inferred in every
    // section; over the second half they are mostly measured.
    let (mut first, mut second) = ((0, 0), (0, 0));
    for seg in sections(&defs) {
        for sec in &seg.sections {
            let st = place.to_local(sec.points[4].p)[0];
            let inferred = [5, 6].iter().all(|&j| sec.points[j].status == VertexStatus::Inferred);
            let bucket = if st < 19.0 {
                &mut first
            } else if st > 21.0 {
                &mut second
            } else {
                continue;
            };
            bucket.0 += 1;
            bucket.1 += usize::from(inferred);
        }
    }
    assert_eq!(first.1, first.0, "every section of the occluded half has IP6/IP7 inferred");
    assert!(second.1 * 4 < second.0, "{} of {} sections of the scanned half inferred", second.1, second.0);
    assert!(
        defs.iter().any(|d| d.quality.warnings.iter().any(|w| w.contains("symmetric face"))),
        "the inference is reported"
    );
}

#[test]
fn segments_share_boundaries_and_reach_the_girder_ends() {
    let g = Girder::reference(40.0);
    let az = 40.0;
    let place = Placement::new(az);
    let defs = fit(&girder_cloud(&g, &scan(6, az)));
    let segs = sections(&defs);
    let cfg = GirderFit::default();
    for w in segs.windows(2) {
        assert_eq!(
            w[0].sections.last().unwrap().points,
            w[1].sections[0].points,
            "consecutive segments share their boundary section"
        );
    }
    let lengths: Vec<f64> = segs.iter().map(|s| s.sections.last().unwrap().station).collect();
    eprintln!("segment lengths {lengths:.2?}");
    assert!(
        lengths.iter().all(|&l| l >= cfg.min_segment_length - 1e-9 && l <= cfg.max_segment_length + 1e-9),
        "{lengths:?}"
    );
    // The haunch's curvature cuts the girder well below the longest segment length.
    let mean = lengths.iter().sum::<f64>() / lengths.len() as f64;
    assert!(mean < 0.6 * cfg.max_segment_length, "{lengths:?}");
    let start = place.to_local(segs[0].sections[0].points[4].p)[0];
    let end = place.to_local(segs[segs.len() - 1].sections.last().unwrap().points[4].p)[0];
    assert!(start.abs() < 0.15 && (end - 40.0).abs() < 0.15, "extent {start:.3} … {end:.3} m, girder 0 … 40 m");
    let dropped: usize = defs.iter().map(|d| d.quality.dropped.len()).sum();
    assert!(dropped >= 2, "the ragged ends' slices are dropped ({dropped})");
    for d in &defs {
        for (k, s) in sections(std::slice::from_ref(d))[0].sections.iter().enumerate() {
            assert!(k == 0 || s.station > 0.0);
        }
    }
}

#[test]
fn fillet_radii_are_fitted_where_asked() {
    let g = Girder::reference(40.0);
    let cfg = GirderFit { fillets: true, ..GirderFit::default() };
    let cloud = girder_cloud(&g, &GirderScan { density: 200.0, ..scan(7, 40.0) });
    let defs = GirderFitter { cfg: &cfg }.fit(&Points::from_world(&cloud), 1).unwrap();
    // The generator rounds every corner with r = 0.1 m; IP1/IP9 (web/flange) and IP2/IP8 (web/underside)
    // have plenty of points around them.
    let mut radii = Vec::new();
    for seg in sections(&defs) {
        for sec in &seg.sections {
            if let Some(r) = sec.fillet_radii {
                radii.extend([0usize, 1, 7, 8].iter().map(|&j| r[j]).filter(|&r| r > 0.0));
            }
        }
    }
    radii.sort_by(f64::total_cmp);
    let median = radii[radii.len() / 2];
    eprintln!("fillet radii: n={} median {:.1} mm", radii.len(), median * 1e3);
    assert!(radii.len() > 100 && (median - 0.1).abs() < 0.01, "n={} median {median:.4}", radii.len());
}
