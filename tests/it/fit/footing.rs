//! Cylindrical footing fitting: centre and radius per slice within 3 mm of the truth, with ground clutter,
//! outliers and a partly seen mantle.

use super::support::*;
use asbuilt::config::FoundationFit;
use asbuilt::element::Geometry;
use asbuilt::fit::{Fitter, Points, footing::FootingFitter};

#[test]
fn footing_circles_match_truth_on_three_seeds() {
    let place = Placement::new(0.0);
    for (seed, arc) in [(1u64, std::f64::consts::TAU), (2, 4.0), (3, 2.5)] {
        let (centre, radius, height) = ([-48.06, -45.5], 5.5, 3.5);
        let cloud = footing_cloud(centre, radius, height, arc, seed, 40_000);
        let cfg = FoundationFit::default();
        let defs = FootingFitter { cfg: &cfg }.fit(&Points::from_world(&cloud), 1).expect("footing fits");
        let Geometry::DrumFooting(f) = &defs[0].geometry else { panic!("footing") };
        let truth = place.to_world([centre[0], centre[1], 0.0]);
        let (mut worst_c, mut worst_r) = (0.0f64, 0.0f64);
        for c in &f.circles {
            worst_c = worst_c.max((c.centre[0] - truth[0]).hypot(c.centre[1] - truth[1]));
            worst_r = worst_r.max((c.radius - radius).abs());
            assert!(c.residual_rms < 0.004, "residual {:.2} mm", c.residual_rms * 1e3);
        }
        eprintln!(
            "footing seed {seed} arc {arc:.1} rad: {} circles, centre max {:.2} mm, radius max {:.2} mm, z {:.3}…{:.3}",
            f.circles.len(),
            worst_c * 1e3,
            worst_r * 1e3,
            f.z_min - truth[2],
            f.z_max - truth[2]
        );
        assert_eq!(f.circles.len(), 7);
        assert!(worst_c <= 0.003 && worst_r <= 0.003);
        assert!((f.z_min - truth[2]).abs() < 0.02 && (f.z_max - truth[2] - height).abs() < 0.02);
    }
}
