//! Rectangular pier fitting against known corners: constant and flaring piers, bushes at the foot,
//! outliers, arbitrary orientation.

use super::support::*;
use asbuilt::config::PierFit;
use asbuilt::element::{ExtentSource, Geometry, VertexStatus};
use asbuilt::fit::{Fitter, Points, pier::PierFitter};

/// Per corner: distance of a fitted corner from the nearest truth corner at its height.
fn corner_errors(p: &asbuilt::element::Pier, shape: &PierShape, place: &Placement) -> (Vec<f64>, Vec<f64>) {
    let (mut measured, mut inferred) = (Vec::new(), Vec::new());
    for s in &p.sections {
        for v in &s.corners {
            let l = place.to_local(v.p);
            let truth = shape.corners(l[2]);
            let e = truth.iter().map(|t| (t[0] - l[0]).hypot(t[1] - l[1])).fold(f64::INFINITY, f64::min);
            if v.status == VertexStatus::Measured { measured.push(e) } else { inferred.push(e) }
        }
    }
    (measured, inferred)
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|e| e * e).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

fn fit(shape: &PierShape, seed: u64, bushes: bool) -> asbuilt::element::Pier {
    let cloud = pier_cloud(shape, seed, 400.0, bushes);
    let cfg = PierFit::default();
    let defs = PierFitter { cfg: &cfg }.fit(&Points::from_world(&cloud), 2).expect("pier fits");
    assert_eq!(defs.len(), 1);
    assert_eq!(defs[0].id, "pier_2");
    let Geometry::Pier(p) = defs[0].geometry.clone() else { panic!("pier") };
    p
}

#[test]
fn pier_corners_match_truth_on_three_seeds() {
    let place = Placement::new(0.0);
    for (seed, rot, flare) in [(1u64, 38.0, 0.0), (2, 121.0, 0.0), (3, 75.0, 3.0)] {
        let shape =
            PierShape { centre: [3.0, -2.0], rotation_deg: rot, along: [5.9, 5.9 + flare], across: 2.2, height: 12.0 };
        let p = fit(&shape, seed, true);
        let (m, i) = corner_errors(&p, &shape, &place);
        let max = m.iter().copied().fold(0.0, f64::max);
        eprintln!(
            "pier seed {seed} rot {rot} flare {flare}: {} sections, measured n={} rms={:.2} mm max={:.2} mm, inferred n={} rms={:.2} mm",
            p.sections.len(),
            m.len(),
            rms(&m) * 1e3,
            max * 1e3,
            i.len(),
            rms(&i) * 1e3
        );
        assert!(p.sections.len() >= 40, "{} sections", p.sections.len());
        assert!(rms(&m) <= 0.005 && max <= 0.020, "measured rms {:.2} max {:.2} mm", rms(&m) * 1e3, max * 1e3);
        assert!(rms(&i) <= 0.020, "inferred rms {:.2} mm", rms(&i) * 1e3);
        // Axis vertical, extents from the cloud's extremes.
        assert!(p.axis.direction[2] > 0.9999, "{:?}", p.axis.direction);
        assert_eq!((p.bottom.source, p.top.source), (ExtentSource::CloudExtreme, ExtentSource::CloudExtreme));
        assert!(
            (p.top.station - p.bottom.station - 12.0).abs() < 0.15,
            "height {:.3}",
            p.top.station - p.bottom.station
        );
    }
}

#[test]
fn a_face_hidden_over_the_lower_part_is_inferred() {
    let place = Placement::new(0.0);
    let shape = PierShape { centre: [0.0, 0.0], rotation_deg: 20.0, along: [5.9, 5.9], across: 2.2, height: 10.0 };
    let mut cloud = pier_cloud(&shape, 9, 400.0, false);
    // Hide the face between corners 2 and 3 (one long side) below 4 m.
    let c = shape.corners(0.0);
    let (a, b) = (c[2], c[3]);
    let n = {
        let d = [b[0] - a[0], b[1] - a[1]];
        let l = d[0].hypot(d[1]);
        [-d[1] / l, d[0] / l]
    };
    cloud.retain(|w| {
        let l = place.to_local(*w);
        let off = (l[0] - a[0]) * n[0] + (l[1] - a[1]) * n[1];
        !(l[2] < 4.0 && off.abs() < 0.05)
    });
    let cfg = PierFit::default();
    let defs = PierFitter { cfg: &cfg }.fit(&Points::from_world(&cloud), 1).expect("pier fits");
    let Geometry::Pier(p) = &defs[0].geometry else { panic!() };
    let low: Vec<_> = p.sections.iter().filter(|s| place.to_local(s.corners[0].p)[2] < 3.8).collect();
    assert!(!low.is_empty());
    assert!(
        low.iter().all(|s| s.corners.iter().filter(|v| v.status == VertexStatus::Inferred).count() == 2),
        "two corners inferred low down"
    );
    let (m, i) = corner_errors(p, &shape, &place);
    eprintln!("hidden face: measured rms {:.2} mm, inferred n={} rms {:.2} mm", rms(&m) * 1e3, i.len(), rms(&i) * 1e3);
    assert!(rms(&i) <= 0.020 && rms(&m) <= 0.005);
    assert!(defs[0].quality.inferred_share > 0.1 && !defs[0].quality.warnings.is_empty());
}
