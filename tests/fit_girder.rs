//! Box-girder fitting against known truth: intersection points of measured and inferred vertices,
//! occlusion, ragged ends, clutter and automatic segmentation.

mod fit_support;

use asbuilt::config::GirderFit;
use asbuilt::element::{ElementDef, Geometry, VertexStatus};
use asbuilt::fit::{Fitter, Points, girder::GirderFitter};
use fit_support::*;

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
                    eprintln!("IP{} {:?} s {:.2} dy {:.1} dz {:.1}", j + 1, v.status, l[0], (l[1] - truth[0]) * 1e3, (l[2] - truth[1]) * 1e3);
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
