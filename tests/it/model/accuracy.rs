//! The model against the synthetic truth (issue 5): every element of a small-preset scan fitted (fillet
//! radii included) and modelled, then the visible truth surfaces measured against the solids. The
//! reference-scale figures come from `cargo bench --bench accuracy` (dade preset, four scenes).

use asbuilt::config::Fit;
use asbuilt::element::{ElementClass, ElementSet};
use asbuilt::fit;
use asbuilt::model;
use asbuilt::synth::{self, Preset, SynthOptions, accuracy};

/// Fits and models a synthetic scan: the scan and the model.
fn fitted_model(opts: &SynthOptions) -> (synth::Synthetic, model::Model) {
    let s = synth::generate(opts).expect("synth");
    let mut cfg = Fit::default();
    cfg.girder.fillets = true;
    cfg.pier.fillets = true;
    let set = ElementSet::new("small", 0, fit::fit_named(&s.segmented, &cfg).expect("fit"));
    let m =
        model::build(&set, &model::ModelOptions { fillets: true, ..model::ModelOptions::default() }).expect("model");
    (s, m)
}

/// Fits and models a synthetic scan; the model's errors on the exposed truth surfaces.
fn model_errors(opts: &SynthOptions) -> accuracy::Accuracy {
    let (s, m) = fitted_model(opts);
    accuracy::surface_errors(&m, &s)
}

/// One line per element or class: observed and unobserved RMS / p95 / max.
fn describe(e: &accuracy::SurfaceError) -> String {
    let part = |s: &accuracy::Stats| {
        format!(
            "n {:>6} (missing {}) RMS {:6.2} p95 {:6.2} max {:7.2} mm at {:.2?}",
            s.samples, s.missing, s.rms_mm, s.p95_mm, s.max_mm, s.worst_at
        )
    };
    format!("{:<14} observed {} | unobserved {}", e.name, part(&e.observed), part(&e.unobserved))
}

fn check(opts: SynthOptions) {
    let a = model_errors(&opts);
    for e in a.elements.iter().chain(&a.classes) {
        eprintln!("seed {} az {}: {}", opts.seed, opts.azimuth_deg, describe(e));
    }
    let classes: Vec<ElementClass> = a.classes.iter().map(|e| e.class).collect();
    assert_eq!(classes, [ElementClass::Girder, ElementClass::Pier, ElementClass::Foundation, ElementClass::Terrain]);
    for e in &a.classes {
        assert!(e.all.samples > 1000 && e.all.missing == 0, "{}", describe(e));
        match e.class {
            ElementClass::Terrain => assert!(e.all.rms_mm <= 30.0, "{}", describe(e)),
            // Unobserved structure is held to issue 22's 10 mm too (measured 0.2–1.0 mm on both scenes).
            _ => assert!(
                e.observed.rms_mm <= 5.0 && e.observed.max_mm <= 30.0 && e.unobserved.rms_mm <= 10.0,
                "{}",
                describe(e)
            ),
        }
    }
}

#[test]
fn small_preset_models_lie_on_the_visible_truth_surfaces() {
    check(SynthOptions { preset: Preset::Small, seed: 1, ..SynthOptions::default() });
}

#[test]
fn another_seed_bearing_and_corner_radius_too() {
    check(SynthOptions {
        preset: Preset::Small,
        seed: 5,
        azimuth_deg: 203.0,
        fillet_radius: Some(0.06),
        ..SynthOptions::default()
    });
}

/// The girder model's signed errors against its own truth-labelled scan points: the mean signed distance
/// and the vertical offset, in mm. RMS alone cannot see a constant offset of a few millimetres (it adds in
/// quadrature to the scanner noise: a +4 mm height bias on every girder point took the RMS from 1.7 to
/// about 4.4 mm, still inside a 5 mm bound); the mean and the vertical offset see nothing else.
///
/// The vertical offset is the least-squares `b` of `d ≈ −b·n_z` over points on near-horizontal faces
/// (|n_z| > 0.5), `n_z` the vertical component of the outward normal, taken as the central difference of
/// the signed distance along z (±1 cm). A model lifted by `b` puts deck points `b` inside and soffit
/// points `b` outside: the plain mean cancels the two, the fit does not.
fn girder_bias_mm(s: &synth::Synthetic, m: &model::Model) -> (f64, f64, usize) {
    use asbuilt::PointCloud;
    use asbuilt::inspect::{Reference, deviations};
    let labels = s.merged.label().expect("truth labels");
    // Every third girder point: 10⁵ points, a standard error of σ/√n ≈ 0.01 mm.
    let pts: Vec<[f64; 3]> = (0..s.merged.len())
        .filter(|&i| labels[i] == synth::label::GIRDER)
        .step_by(3)
        .map(|i| s.merged.world(i))
        .collect();
    let reference = Reference::from_model(m);
    let index = reference.index();
    let at = |dz: f64| {
        let c = PointCloud::from_world(&pts.iter().map(|p| [p[0], p[1], p[2] + dz]).collect::<Vec<_>>()).unwrap();
        deviations(&reference, &index, &c, 0.1)
    };
    let (d, up, down) = (at(0.0), at(0.01), at(-0.01));
    let girder = |i: usize| {
        d.compared(i)
            && reference.elements[d.element[i] as usize].class == ElementClass::Girder
            && up.compared(i)
            && down.compared(i)
    };
    let (mut sum, mut n, mut num, mut den, mut flat) = (0.0, 0usize, 0.0, 0.0, 0usize);
    for i in (0..pts.len()).filter(|&i| girder(i)) {
        sum += d.distance[i];
        n += 1;
        let nz = (up.distance[i] - down.distance[i]) / 0.02;
        if nz.abs() > 0.5 {
            num -= d.distance[i] * nz;
            den += nz * nz;
            flat += 1;
        }
    }
    assert!(n > 50_000 && flat > 10_000, "{n} girder points compared, {flat} on near-horizontal faces");
    (sum / n as f64 * 1e3, num / den * 1e3, flat)
}

/// Bounds: measured on the two scenes below, mean signed error +0.036 / +0.018 mm and vertical offset
/// +0.027 / +0.023 mm (seed 1 / seed 5, 9·10⁴ points on flat faces each). Allowed: 1 mm, a quarter of the
/// 4 mm bias that must be caught and over 25 times what was measured, so the bound is about the bug, not
/// the noise (σ/√n of the 2 mm scanner noise is 0.01 mm here).
#[test]
fn the_girder_model_has_no_mean_or_vertical_bias() {
    for opts in [
        SynthOptions { preset: Preset::Small, seed: 1, ..SynthOptions::default() },
        SynthOptions { preset: Preset::Small, seed: 5, azimuth_deg: 203.0, ..SynthOptions::default() },
    ] {
        let (s, m) = fitted_model(&opts);
        let (mean, vertical, flat) = girder_bias_mm(&s, &m);
        eprintln!(
            "seed {}: girder mean signed error {mean:+.3} mm, vertical offset {vertical:+.3} mm ({flat} points on flat faces)",
            opts.seed
        );
        assert!(mean.abs() <= 1.0, "seed {}: mean signed error {mean:+.3} mm", opts.seed);
        assert!(vertical.abs() <= 1.0, "seed {}: vertical offset {vertical:+.3} mm", opts.seed);
    }
}

#[test]
fn a_sparse_scan_still_gives_every_pier_with_warnings() {
    // Four times the default angular step: too few points per slice for the configured pier slices.
    let s = synth::generate(&SynthOptions {
        preset: Preset::Small,
        seed: 2,
        angular_step_deg: Some(0.8),
        ..SynthOptions::default()
    })
    .expect("synth");
    for (name, cloud) in s.segmented.iter().filter(|(n, _)| n.starts_with("pier")) {
        let pts = fit::Points::from_cloud(cloud);
        let defs = fit::fit_points(ElementClass::Pier, &pts, 1, std::path::Path::new(name), &Fit::default())
            .expect("a sparse pier still fits");
        assert_eq!(defs.len(), 1);
        assert!(
            defs[0].quality.warnings.iter().any(|w| w.contains("sparse")),
            "{name}: {:?}",
            defs[0].quality.warnings
        );
    }
}

/// A layout preset or a random layout, fitted from its hand-segmented clouds: every pier and footing
/// of the kind the truth has, and the model within the issue-16 targets on the exposed truth surfaces.
fn check_layout(opts: SynthOptions, what: &str) {
    let s = synth::generate(&opts).expect("synth");
    let cfg = Fit::default();
    let set = ElementSet::new(what, 0, fit::fit_named(&s.segmented, &cfg).expect("fit"));
    let m = model::build(&set, &model::ModelOptions::default()).expect("model");
    let truth = &s.truth;
    let want = fit::truth::truth_kinds(&truth.elements());
    let a = accuracy::surface_errors(&m, &s);
    for e in a.elements.iter().chain(&a.classes) {
        eprintln!("{what}: {}", describe(e));
    }
    assert_eq!(
        fit::truth::fitted_kinds(&set),
        want,
        "{what}: [rectangular piers, columns, cylinders, pads] fitted vs truth"
    );
    // The girder: where no station sees it, within issue 22's 10 mm RMS; and no face lost over a support
    // (before faces were looked for afresh along the girder, mixed4 kept the haunch's soffit over its first
    // span, 474 mm off on this seed and 1.3 m on seeds 2 and 3; 39 mm at most now, 93 mm on the viaduct).
    let girder = a.class(ElementClass::Girder).expect("a girder");
    assert!(girder.unobserved.rms_mm <= 10.0 && girder.unobserved.max_mm <= 150.0, "{what}: {}", describe(girder));
    // Columns and footings meet the issue-16 targets already; rectangular end piers whose outer face no
    // station sees, the girder's observed faces over mixed4's supports and the terrain do not yet (see
    // issue 16's notes).
    let columns: Vec<&str> =
        truth.piers.iter().filter(|p| p.shape == synth::truth::PierShape::Circle).map(|p| p.name.as_str()).collect();
    for e in a.elements.iter().filter(|e| e.class == ElementClass::Foundation || columns.contains(&e.name.as_str())) {
        assert!(e.observed.samples > 100 && e.observed.rms_mm <= 3.0, "{what}: {}", describe(e));
        assert!(e.unobserved.rms_mm <= 10.0, "{what}: {}", describe(e));
    }
}

#[test]
fn layout_presets_fit_every_support_kind() {
    // Viaduct seed 3 holds a pad whose principal axis turned 5.5° off and whose unseen sides then
    // followed that estimate (corners 1.5 m off); mixed4 seeds 2 and 3 have the like, 16° off.
    for (preset, seed, what) in [
        (Preset::ThreeSpan, 1, "three-span"),
        (Preset::Viaduct, 1, "viaduct"),
        (Preset::Viaduct, 3, "viaduct seed 3"),
        (Preset::Mixed4, 1, "mixed4"),
    ] {
        check_layout(SynthOptions { preset, seed, points: Some(1_000_000), ..SynthOptions::default() }, what);
    }
}
