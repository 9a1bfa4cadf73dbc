//! The model against the synthetic truth (issue 5): every element of a small-preset scan fitted (fillet
//! radii included) and modelled, then the visible truth surfaces measured against the solids. The
//! reference-scale figures come from `cargo bench --bench accuracy` (dade preset, four scenes).

use asbuilt::config::Fit;
use asbuilt::element::{ElementClass, ElementSet};
use asbuilt::fit::{self, Kind};
use asbuilt::model;
use asbuilt::synth::{self, Preset, SynthOptions, accuracy};

/// Fits and models a synthetic scan; the fitted element set and the model's surface errors.
fn model_errors(opts: &SynthOptions) -> (ElementSet, Vec<accuracy::SurfaceError>) {
    let s = synth::generate(opts).expect("synth");
    let mut cfg = Fit::default();
    cfg.girder.fillets = true;
    cfg.pier.fillets = true;
    let set = ElementSet::new("small", 0, fit::fit_named(&s.segmented, &cfg).expect("fit"));
    let m = model::build(&set, &model::Options { fillets: true, ..model::Options::default() }).expect("model");
    let errors = accuracy::surface_errors(&m, &s);
    (set, errors)
}

fn check(opts: SynthOptions) {
    let (_, errors) = model_errors(&opts);
    for e in &errors {
        eprintln!(
            "seed {} az {}: {:?} n {} missing {} RMS {:.2} mm p99 {:.2} mm max {:.2} mm at {:.3?}",
            opts.seed, opts.azimuth_deg, e.class, e.samples, e.missing, e.rms_mm, e.p99_mm, e.max_mm, e.worst_at
        );
    }
    let classes: Vec<ElementClass> = errors.iter().map(|e| e.class).collect();
    assert_eq!(classes, [ElementClass::Girder, ElementClass::Pier, ElementClass::Foundation, ElementClass::Terrain]);
    for e in &errors {
        assert!(e.samples > 1000 && e.missing == 0, "{e:?}");
        match e.class {
            ElementClass::Terrain => assert!(e.rms_mm <= 30.0, "{e:?}"),
            _ => assert!(e.rms_mm <= 5.0 && e.max_mm <= 30.0, "{e:?}"),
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
        let defs = fit::fit_points(Kind::Pier, &pts, 1, std::path::Path::new(name), &Fit::default())
            .expect("a sparse pier still fits");
        assert_eq!(defs.len(), 1);
        assert!(
            defs[0].quality.warnings.iter().any(|w| w.contains("sparse")),
            "{name}: {:?}",
            defs[0].quality.warnings
        );
    }
}
