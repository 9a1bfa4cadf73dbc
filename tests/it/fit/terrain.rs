//! Terrain TIN: accuracy against the truth height field where measured, decimation to the vertical error
//! bound, hole filling flagged, contour lines on their levels — at projected coordinates.

use super::support::*;
use asbuilt::base::robust::Rng;
use asbuilt::config::TerrainFit;
use asbuilt::element::Geometry;
use asbuilt::fit::{
    Fitter, Points,
    terrain::{TerrainFitter, height_at},
};

/// Under the bridge: no ground points here.
fn in_hole(x: f64, y: f64) -> bool {
    (20.0..32.0).contains(&x) && (-6.0..6.0).contains(&y)
}

#[test]
fn terrain_tin_is_accurate_decimated_and_flags_its_holes() {
    let place = Placement::new(0.0);
    let mut rng = Rng::new(21);
    let mut cloud = Vec::new();
    while cloud.len() < 30_000 {
        let (x, y) = (60.0 * uniform(&mut rng), -20.0 + 40.0 * uniform(&mut rng));
        if !in_hole(x, y) {
            cloud.push(place.to_world([x, y, terrain_height(x, y) + SIGMA * gauss(&mut rng)]));
        }
    }
    let cfg = TerrainFit::default();
    let defs = TerrainFitter { cfg: &cfg, around: &Default::default() }
        .fit(&Points::from_world(&cloud), 1)
        .expect("terrain fits");
    let Geometry::Terrain(t) = &defs[0].geometry else { panic!("terrain") };
    // Where measured: the TIN against the truth surface.
    let (mut ss, mut n, mut worst) = (0.0, 0, 0.0f64);
    for _ in 0..2000 {
        let (x, y) = (1.0 + 58.0 * uniform(&mut rng), -19.0 + 38.0 * uniform(&mut rng));
        if in_hole(x, y) {
            continue;
        }
        let w = place.to_world([x, y, 0.0]);
        let z = height_at(t, [w[0], w[1]]).expect("inside the TIN") - place.origin[2];
        let e = z - terrain_height(x, y);
        ss += e * e;
        n += 1;
        worst = worst.max(e.abs());
    }
    let rms = (ss / n as f64).sqrt();
    let filled = t.filled.iter().filter(|&&f| f).count();
    eprintln!(
        "terrain: {} vertices from {} points, {} triangles ({filled} filled), rms {:.1} mm, max {:.1} mm, {} contours",
        t.vertices.len(),
        cloud.len(),
        t.triangles.len(),
        rms * 1e3,
        worst * 1e3,
        t.contours.len()
    );
    assert!(rms <= 0.030 && worst <= 0.06, "rms {:.1} mm max {:.1} mm", rms * 1e3, worst * 1e3);
    assert!(t.vertices.len() * 4 < cloud.len(), "decimated: {} vertices", t.vertices.len());
    assert!(
        defs[0].quality.residual_rms <= cfg.max_error,
        "points within the bound: {:.1} mm",
        defs[0].quality.residual_rms * 1e3
    );
    // Filled triangles lie over the hole and cover it.
    assert!(filled > 0);
    for (tri, _) in t.triangles.iter().zip(&t.filled).filter(|(_, f)| **f) {
        let c = tri.iter().fold([0.0; 3], |a, &i| {
            let v = place.to_local(t.vertices[i as usize]);
            [a[0] + v[0] / 3.0, a[1] + v[1] / 3.0, 0.0]
        });
        assert!((18.0..34.0).contains(&c[0]) && (-8.0..8.0).contains(&c[1]), "filled triangle off the hole at {c:?}");
    }
    // Contours every metre, on their level, on the truth surface within the error bound.
    assert!(t.contours.len() >= 3);
    for c in &t.contours {
        assert!((c.z / cfg.contour_interval - (c.z / cfg.contour_interval).round()).abs() < 1e-9);
        for p in &c.points {
            let l = place.to_local(*p);
            assert!((p[2] - c.z).abs() < 1e-9);
            let near_hole = (19.0..33.0).contains(&l[0]) && (-7.0..7.0).contains(&l[1]);
            let near_rim = !(1.0..59.0).contains(&l[0]) || !(-19.0..19.0).contains(&l[1]);
            if !near_hole && !near_rim {
                assert!(
                    (l[2] - terrain_height(l[0], l[1])).abs() < 0.05,
                    "contour off the surface by {:.3}",
                    l[2] - terrain_height(l[0], l[1])
                );
            }
        }
    }
}

#[test]
fn needles_along_the_outline_are_peeled_without_cracking_the_surface() {
    // A flat 20 m × 20 m patch whose south edge carries nearly collinear points (a scan edge): the
    // Delaunay hull joins them with needle triangles a few millimetres wide.
    let place = Placement::new(0.0);
    let mut rng = Rng::new(5);
    let mut cloud: Vec<[f64; 3]> =
        (0..4000).map(|_| place.to_world([20.0 * uniform(&mut rng), 0.5 + 19.5 * uniform(&mut rng), 0.0])).collect();
    for k in 0..=40 {
        let x = k as f64 * 0.5;
        cloud.push(place.to_world([x, 0.002 * (x * 0.7).sin(), 0.0]));
    }
    let cfg = TerrainFit { max_error: 0.001, ..TerrainFit::default() };
    let defs = TerrainFitter { cfg: &cfg, around: &Default::default() }
        .fit(&Points::from_world(&cloud), 1)
        .expect("terrain fits");
    let Geometry::Terrain(t) = &defs[0].geometry else { panic!("terrain") };
    let v = |i: u32| t.vertices[i as usize];
    let worst = t
        .triangles
        .iter()
        .map(|tr| asbuilt::base::mesh::min_angle_deg(v(tr[0]), v(tr[1]), v(tr[2])))
        .fold(f64::INFINITY, f64::min);
    assert!(worst >= asbuilt::base::mesh::MIN_ANGLE_DEG, "a needle of {worst}° is left");
    assert!(defs[0].quality.warnings.iter().any(|w| w.contains("needle")), "{:?}", defs[0].quality.warnings);
    // No crack: every interior edge still has two triangles, so the area stays close to the patch's.
    let area: f64 = t
        .triangles
        .iter()
        .map(|tr| {
            let (a, b, c) = (v(tr[0]), v(tr[1]), v(tr[2]));
            ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs() / 2.0
        })
        .sum();
    assert!(area > 0.99 * 20.0 * 20.0, "area {area}");
}
