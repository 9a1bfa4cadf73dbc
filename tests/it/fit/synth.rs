//! Fitting the `asbuilt synth` small preset's segmented clouds against its truth (sharp intersection
//! points, pier corners, foundation circle, terrain surface), on several seeds and azimuths.

// Test code: a failed unwrap is a failed test with its message (clippy.toml allows it in #[test]s,
// not in the helpers beside them).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use asbuilt::config::Fit;
use asbuilt::element::ElementClass;
use asbuilt::element::{ElementDef, Geometry, VertexStatus};
use asbuilt::fit::{Points, fit_points};
use asbuilt::synth::{self, Preset, SynthOptions, Synthetic};
use std::path::Path;

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|e| e * e).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

fn fit(s: &Synthetic, name: &str, kind: ElementClass) -> Vec<ElementDef> {
    let (_, cloud) = s.segmented.iter().find(|(n, _)| n == name).expect("segmented element");
    fit_points(kind, &Points::from_cloud(cloud), 1, Path::new(name), &Fit::default()).expect("fits")
}

/// Truth IPs at station `st` of the truth axis, interpolated between truth sections.
fn truth_ips(s: &Synthetic, st: f64) -> [[f64; 3]; 9] {
    let secs = &s.truth.girder.sections;
    let k = secs.iter().rposition(|x| x.station <= st).unwrap_or(0).min(secs.len() - 2);
    let (a, b) = (&secs[k], &secs[k + 1]);
    let t = ((st - a.station) / (b.station - a.station)).clamp(0.0, 1.0);
    std::array::from_fn(|j| std::array::from_fn(|c| a.points[j][c] + t * (b.points[j][c] - a.points[j][c])))
}

/// Station along the truth axis (arc length on a curved bridge) of a world point, and the axis's unit
/// world tangent there.
fn truth_station(s: &Synthetic, w: [f64; 3]) -> (f64, [f64; 2]) {
    let (pl, plan) = (&s.truth.placement, s.params.plan());
    let st = plan.unbend(pl.to_local(w)).x;
    let at = |x: f64| pl.to_world(&plan.bend(nalgebra::Vector3::new(x, 0.0, 0.0)));
    let (a, b) = (at(st - 0.01), at(st + 0.01));
    let l = (b[0] - a[0]).hypot(b[1] - a[1]);
    (st, [(b[0] - a[0]) / l, (b[1] - a[1]) / l])
}

/// (measured, inferred) distances of fitted girder vertices from the truth in the section plane.
fn girder_errors(s: &Synthetic, defs: &[ElementDef]) -> (Vec<f64>, Vec<f64>) {
    let (mut m, mut i) = (Vec::new(), Vec::new());
    for e in defs {
        let Geometry::GirderSegment(g) = &e.geometry else { panic!("segment") };
        let (_, d0) = truth_station(s, g.axis.origin);
        let same = g.axis.direction[0] * d0[0] + g.axis.direction[1] * d0[1] > 0.0;
        for sec in &g.sections {
            for (j, v) in sec.points.iter().enumerate() {
                let (st, d) = truth_station(s, v.p);
                let t = truth_ips(s, st)[if same { j } else { 8 - j }];
                let off = [v.p[0] - t[0], v.p[1] - t[1], v.p[2] - t[2]];
                let along = off[0] * d[0] + off[1] * d[1];
                let err = (off[0] * off[0] + off[1] * off[1] + off[2] * off[2] - along * along).max(0.0).sqrt();
                if v.status == VertexStatus::Measured { m.push(err) } else { i.push(err) }
            }
        }
    }
    (m, i)
}

/// (measured, inferred) horizontal distances of fitted pier corners from the truth corners at their height.
fn pier_errors(s: &Synthetic, k: usize, e: &ElementDef) -> (Vec<f64>, Vec<f64>) {
    let truth = &s.truth.piers[k];
    let Geometry::Pier(p) = &e.geometry else { panic!("pier") };
    let (mut m, mut i) = (Vec::new(), Vec::new());
    for sec in &p.sections {
        for v in &sec.corners {
            // Truth corners at the vertex height, interpolated between the truth sections around it.
            let ts = &truth.sections;
            let Some(k) = ts.windows(2).position(|w| w[0].z <= v.p[2] && v.p[2] <= w[1].z) else { continue };
            let t = (v.p[2] - ts[k].z) / (ts[k + 1].z - ts[k].z);
            let corner =
                |c: usize| [0, 1].map(|x| ts[k].corners[c][x] + t * (ts[k + 1].corners[c][x] - ts[k].corners[c][x]));
            let err = (0..4).map(corner).map(|c| (c[0] - v.p[0]).hypot(c[1] - v.p[1])).fold(f64::INFINITY, f64::min);
            if v.status == VertexStatus::Measured { m.push(err) } else { i.push(err) }
        }
    }
    (m, i)
}

/// Fits every element of one small-preset scene and checks it against the truth.
fn check_scene(seed: u64, azimuth: f64, missing_side: bool, plan_radius: Option<f64>) {
    {
        let opts = SynthOptions {
            preset: Preset::Small,
            seed,
            azimuth_deg: azimuth,
            missing_side,
            plan_radius,
            ..SynthOptions::default()
        };
        let s = synth::generate(&opts).expect("small preset");
        let girder = fit(&s, "girder", ElementClass::Girder);
        let (gm, gi) = girder_errors(&s, &girder);
        eprintln!(
            "seed {seed} az {azimuth} missing {missing_side} plan radius {plan_radius:?}: girder measured n={} rms {:.2} max {:.2} mm; inferred n={} rms {:.2} mm",
            gm.len(),
            rms(&gm) * 1e3,
            max(&gm) * 1e3,
            gi.len(),
            rms(&gi) * 1e3
        );
        assert!(gm.len() > 200 && rms(&gm) <= 0.005 && max(&gm) <= 0.020 && rms(&gi) <= 0.020);
        let mut all = girder;
        for k in 0..s.truth.piers.len() {
            let name = &s.truth.piers[k].name;
            let pier = fit(&s, name, ElementClass::Pier).remove(0);
            let (pm, pi) = pier_errors(&s, k, &pier);
            eprintln!(
                "  {name}: measured n={} rms {:.2} max {:.2} mm; inferred n={} rms {:.2} mm",
                pm.len(),
                rms(&pm) * 1e3,
                max(&pm) * 1e3,
                pi.len(),
                rms(&pi) * 1e3
            );
            assert!(pm.len() > 20 && rms(&pm) <= 0.005 && max(&pm) <= 0.020 && rms(&pi) <= 0.020);
            all.push(ElementDef { id: format!("pier_{}", k + 1), ..pier });
        }
        let ft = s.truth.foundation.as_ref().expect("small preset has a foundation");
        let footing = fit(&s, "foundation", ElementClass::Foundation).remove(0);
        let Geometry::DrumFooting(f) = &footing.geometry else { panic!() };
        let dc = f
            .circles
            .iter()
            .map(|c| (c.centre[0] - ft.centre[0]).hypot(c.centre[1] - ft.centre[1]))
            .fold(0.0, f64::max);
        let dr = f.circles.iter().map(|c| (c.radius - ft.radius).abs()).fold(0.0, f64::max);
        eprintln!(
            "  foundation: {} circles, centre max {:.2} mm, radius max {:.2} mm, top {:+.1} mm",
            f.circles.len(),
            dc * 1e3,
            dr * 1e3,
            (f.z_max - ft.top_z) * 1e3
        );
        assert!(dc <= 0.003 && dr <= 0.003);
        all.push(footing);
        // Pier ends from the neighbours: the soffit above, the foundation below.
        asbuilt::fit::pier::attach_extents(&mut all);
        for (k, t) in s.truth.piers.iter().enumerate() {
            let Some(Geometry::Pier(p)) = all.iter().find(|e| e.id == format!("pier_{}", k + 1)).map(|e| &e.geometry)
            else {
                panic!()
            };
            let z = |st: f64| p.axis.origin[2] + st * p.axis.direction[2];
            // The top: the highest soffit over the pier (the haunch rises towards its ends), not the
            // soffit at its centre (`top_z`).
            let top = synth::bridge::highest_soffit(&s.params, &s.params.piers[k]) + s.truth.placement.origin[2];
            eprintln!(
                "  {}: bottom {:?} {:+.1} mm, top {:?} {:+.1} mm",
                t.name,
                p.bottom.source,
                (z(p.bottom.station) - t.ground_z) * 1e3,
                p.top.source,
                (z(p.top.station) - top) * 1e3
            );
            assert!((z(p.top.station) - top).abs() < 0.02 && (z(p.bottom.station) - t.ground_z).abs() < 0.03);
        }
        // Terrain: the TIN against the truth height field at the ground points' positions.
        let terrain = fit(&s, "terrain", ElementClass::Terrain).remove(0);
        let Geometry::Terrain(t) = &terrain.geometry else { panic!() };
        let (_, ground) = s.segmented.iter().find(|(n, _)| n == "terrain").unwrap();
        let mut errs = Vec::new();
        let labels = ground.label().expect("synth labels");
        for i in (0..ground.len()).step_by((ground.len() / 3000).max(1)).filter(|&i| labels[i] == synth::label::TERRAIN)
        {
            let w = ground.world(i);
            if let Some(z) = asbuilt::fit::terrain::height_at(t, [w[0], w[1]]) {
                let l = s.params.plan().unbend(s.truth.placement.to_local(w));
                errs.push(z - s.truth.placement.origin[2] - s.params.terrain.height(l.x, l.y));
            }
        }
        eprintln!(
            "  terrain: {} vertices, {} triangles, TIN vs truth rms {:.1} mm (n={})",
            t.vertices.len(),
            t.triangles.len(),
            rms(&errs) * 1e3,
            errs.len()
        );
        assert!(rms(&errs) <= 0.030);
    }
}

#[test]
fn small_preset_seed_1_fits_within_the_accuracy_targets() {
    check_scene(1, 48.0, false, None);
}

#[test]
fn small_preset_seed_2_with_a_missing_side_fits_within_the_accuracy_targets() {
    check_scene(2, 112.0, true, None);
}

#[test]
fn small_preset_seed_3_fits_within_the_accuracy_targets() {
    check_scene(3, 20.0, false, None);
}

#[test]
fn small_preset_curved_in_plan_fits_within_the_accuracy_targets() {
    // A 90 m radius turning right: the 30 m girder's axis bends 1.2 m off its chord.
    check_scene(4, 300.0, false, Some(-90.0));
}

#[test]
fn small_preset_curved_left_with_a_missing_side_fits_within_the_accuracy_targets() {
    check_scene(5, 170.0, true, Some(150.0));
}
