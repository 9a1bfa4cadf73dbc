//! Accuracy and speed of fitting and modelling on the reference-scale `dade` preset, against the synthetic
//! truth, over several scenes (seed, bearing, corner radius, a missing girder side, a curved axis):
//!
//! - characteristic points (girder IPs, pier corners) against the truth's sharp points, measured and
//!   inferred apart (issue 4: RMS ≤ 5 mm and max ≤ 20 mm measured, RMS ≤ 20 mm inferred; footing centre
//!   and radius within 3 mm; terrain TIN ≤ 30 mm RMS);
//! - the model's solids against the visible truth surfaces (issue 5: RMS ≤ 5 mm for girder, piers and
//!   foundation, largest ≤ 30 mm; terrain RMS ≤ 30 mm);
//! - the time to fit all elements of a ≈5 M-point scan (issue 4: under 10 s).
//!
//! `cargo bench --bench accuracy` runs all scenes; `cargo bench --bench accuracy -- 2` only scene 2;
//! `cargo bench --bench accuracy -- layouts` the layout presets (three-span, viaduct, mixed4) on three seeds
//! each instead (issue 16): element kinds against the truth's, and each class's exposed-surface errors.
//! With `ASBUILT_BENCH_OUT=DIR` the fitted elements are written as DIR/scene_K_elements.json.
//! Girder and pier fillet radii are fitted and modelled (the truth's corners are rounded with the scene's radius).

// Benchmark driver, run by hand on generated data: a failed unwrap stops the run with its message.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use asbuilt::config::Fit;
use asbuilt::element::ElementSet;
use asbuilt::fit;
use asbuilt::fit::truth as compare;
use asbuilt::model;
use asbuilt::synth::{self, Preset, SynthOptions, accuracy};
use std::time::Instant;

struct Scene {
    seed: u64,
    azimuth_deg: f64,
    fillet_radius: Option<f64>,
    missing_side: bool,
    /// Plan radius of a curved bridge, m.
    plan_radius: Option<f64>,
}

const SCENES: [Scene; 6] = [
    Scene { seed: 1, azimuth_deg: 48.0, fillet_radius: None, missing_side: false, plan_radius: None },
    Scene { seed: 2, azimuth_deg: 112.0, fillet_radius: None, missing_side: true, plan_radius: None },
    Scene { seed: 3, azimuth_deg: 20.0, fillet_radius: Some(0.05), missing_side: false, plan_radius: None },
    Scene { seed: 4, azimuth_deg: 300.0, fillet_radius: Some(0.15), missing_side: false, plan_radius: None },
    // Curved in plan: 7 m off the chord over the 130 m girder, turning left; then right with a side missing.
    Scene { seed: 5, azimuth_deg: 150.0, fillet_radius: None, missing_side: false, plan_radius: Some(300.0) },
    Scene { seed: 6, azimuth_deg: 75.0, fillet_radius: None, missing_side: true, plan_radius: Some(-500.0) },
];

fn main() {
    let only: Option<usize> = std::env::args().skip(1).find_map(|a| a.parse().ok());
    let mut cfg = Fit::default();
    cfg.girder.fillets = true;
    cfg.pier.fillets = true;
    if std::env::args().any(|a| a == "layouts") {
        return layouts(&cfg);
    }
    for (k, sc) in SCENES.iter().enumerate().filter(|(k, _)| only.is_none_or(|o| o == k + 1)) {
        let opts = SynthOptions {
            preset: Preset::Dade,
            seed: sc.seed,
            azimuth_deg: sc.azimuth_deg,
            fillet_radius: sc.fillet_radius,
            missing_side: sc.missing_side,
            plan_radius: sc.plan_radius,
            ..SynthOptions::default()
        };
        let s = synth::generate(&opts).expect("synth");
        let t = Instant::now();
        let elements = fit::fit_named(&s.segmented, &cfg).expect("fit");
        let fit_s = t.elapsed().as_secs_f64();
        let set = ElementSet::new("dade", 0, elements);
        if let Ok(dir) = std::env::var("ASBUILT_BENCH_OUT") {
            set.write(&std::path::Path::new(&dir).join(format!("scene_{}_elements.json", k + 1)))
                .expect("write elements");
        }
        let t = Instant::now();
        let m = model::build(&set, &model::ModelOptions { fillets: true, ..model::ModelOptions::default() })
            .expect("model");
        let model_s = t.elapsed().as_secs_f64();
        println!(
            "scene {}: seed {} bearing {}° fillet r {} m{}{}: {} points, fit {fit_s:.2} s on {} threads, model {model_s:.2} s",
            k + 1,
            sc.seed,
            sc.azimuth_deg,
            opts.bridge_params().fillet_radius,
            if sc.missing_side { ", girder side missing" } else { "" },
            sc.plan_radius.map_or(String::new(), |r| format!(", plan radius {r} m")),
            s.merged.len(),
            rayon::current_num_threads()
        );
        for e in compare::errors(&set, &s.truth.elements()) {
            println!(
                "  points   {:<10} {:<9} n {:>6}  RMS {:6.2} mm  max {:7.2} mm",
                format!("{:?}", e.class).to_lowercase(),
                e.what,
                e.count,
                e.rms_mm,
                e.max_mm
            );
        }
        let a = accuracy::surface_errors(&m, &s);
        for e in a.classes.iter().chain(&a.elements) {
            let part = |s: &accuracy::Stats| {
                format!(
                    "n {:>7} (missing {}) RMS {:6.2} p95 {:6.2} max {:7.2} mm at {:.2?}",
                    s.samples, s.missing, s.rms_mm, s.p95_mm, s.max_mm, s.worst_at
                )
            };
            println!("  surface  {:<13} observed {} | unobserved {}", e.name, part(&e.observed), part(&e.unobserved));
        }
    }
}

/// Observed ; unobserved RMS / max of one score, mm (a table cell).
fn brief(e: &accuracy::SurfaceError) -> String {
    let part = |s: &accuracy::Stats| {
        if s.samples == 0 { "–".to_string() } else { format!("{:.2} / {:.1}", s.rms_mm, s.max_mm) }
    };
    format!("{} ; {}", part(&e.observed), part(&e.unobserved))
}

/// The layout presets on seeds 1–3 at 1 M points: fitted element kinds against the truth's (rectangular
/// piers, columns, drum footings, pads) and per class, observed | unobserved RMS / max in mm.
fn layouts(cfg: &Fit) {
    println!("| preset | seed | kinds fitted / truth | girder | piers | footings | terrain |");
    println!("|---|---|---|---|---|---|---|");
    for preset in [Preset::ThreeSpan, Preset::Viaduct, Preset::Mixed4] {
        for seed in 1..=3 {
            let opts = SynthOptions { preset, seed, points: Some(1_000_000), ..SynthOptions::default() };
            let s = synth::generate(&opts).expect("synth");
            let set = ElementSet::new("layout", 0, fit::fit_named(&s.segmented, cfg).expect("fit"));
            let m = model::build(&set, &model::ModelOptions { fillets: true, ..model::ModelOptions::default() })
                .expect("model");
            let (got, want) = (compare::fitted_kinds(&set), compare::truth_kinds(&s.truth.elements()));
            let a = accuracy::surface_errors(&m, &s);
            let class = |c| a.class(c).map_or("–".to_string(), brief);
            use asbuilt::element::ElementClass as C;
            println!(
                "| {preset:?} | {seed} | {got:?} / {want:?} | {} | {} | {} | {} |",
                class(C::Girder),
                class(C::Pier),
                class(C::Foundation),
                class(C::Terrain)
            );
            for e in a.elements.iter().filter(|e| e.class == C::Pier) {
                eprintln!("  {preset:?} seed {seed} {:<10} {}", e.name, brief(e));
            }
        }
    }
}
