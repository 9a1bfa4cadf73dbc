//! The terrain TIN as the model files write it (`model::tin`), on the fitted TIN of a real small-preset
//! scan: the fitted TIN has walls along its outline, slivers on and off the outline, and the cleaned one
//! keeps every bound (no edge under 2 mm, no angle under 1°, the surface within 0.5 mm, the plan lost only
//! to narrow slivers).

use asbuilt::config::Fit;
use asbuilt::element::ElementSet;
use asbuilt::fit;
use asbuilt::model::{self, Body, tin};
use asbuilt::synth::{self, Preset, SynthOptions};

#[test]
fn the_small_presets_terrain_is_written_without_short_edges_or_slivers() {
    let s =
        synth::generate(&SynthOptions { preset: Preset::Small, seed: 1, ..SynthOptions::default() }).expect("synth");
    let set = ElementSet::new("small", 0, fit::fit_named(&s.segmented, &Fit::default()).expect("fit"));
    let m = model::build(&set, &model::ModelOptions::default()).expect("model");
    let Some(Body::Surface { mesh, .. }) = m.solids.iter().map(|s| &s.body).find(|b| matches!(b, Body::Surface { .. }))
    else {
        panic!("no terrain surface");
    };
    let (_, fitted_angle) = tin::quality(mesh);
    assert!(fitted_angle < tin::DISPLAY_MIN_ANGLE_DEG, "the fitted TIN has slivers to clean ({fitted_angle:.3}°)");
    let c = tin::clean(mesh);
    let shift = tin::vertex_shift(mesh, &c.mesh);
    eprintln!(
        "{} → {} triangles: {} walls, {} vertices removed, {} flips, {} left out, {} cuts; {:.4} m² of {:.0} m² lost; \
         shift ≤ {:.3} mm (vertices: {:.3} mm vertically, {:.3} mm in space, {} uncovered); {:?}",
        mesh.triangles.len(),
        c.mesh.triangles.len(),
        c.walls,
        c.removed,
        c.flipped,
        c.left_out,
        c.cuts.len(),
        c.removed_area,
        tin::plan_area(mesh),
        c.max_shift * 1e3,
        shift.vertical * 1e3,
        shift.distance * 1e3,
        shift.uncovered,
        tin::quality(&c.mesh),
    );
    tin::check_bounds(mesh, &c).unwrap();
    assert!(c.walls > 0 && !c.cuts.is_empty(), "the walls and outline slivers of the fitted TIN were handled");
    // The plan lost is a sliver of the whole: under 0.1 %.
    assert!(c.removed_area < 1e-3 * tin::plan_area(mesh), "{} m²", c.removed_area);
}
