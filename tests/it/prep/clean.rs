//! Cleaning filters on hand-made clouds with known outliers.

use crate::common;

use asbuilt::cloud::PointCloud;
use asbuilt::prep::{self, CleanOptions};
use common::Rng;

const E: f64 = 500_000.0;
const N: f64 = 6_600_000.0;

/// A 2 m × 2 m plane at projected coordinates, 2 cm grid with ±1 mm noise: 10 201 points.
fn plane(rng: &mut Rng) -> Vec<[f64; 3]> {
    let mut p = Vec::new();
    for i in 0..=100 {
        for j in 0..=100 {
            p.push([E + i as f64 * 0.02, N + j as f64 * 0.02, 150.0 + 0.001 * rng.signed()]);
        }
    }
    p
}

fn off() -> CleanOptions {
    CleanOptions { sor: None, radius: None, min_cluster: None, voxel: None }
}

fn labelled(pts: &[[f64; 3]], first_outlier: usize) -> PointCloud {
    let mut c = PointCloud::from_world(pts).unwrap();
    c.set_label((0..pts.len()).map(|i| if i < first_outlier { 1 } else { 18 }).collect());
    c.set_intensity((0..pts.len()).map(|i| i as f32).collect());
    c
}

#[test]
fn statistical_filter_removes_exactly_the_isolated_points() {
    let mut rng = Rng(7);
    let mut pts = plane(&mut rng);
    let n = pts.len();
    // 20 isolated points 0.3–1 m above the plane.
    for k in 0..20 {
        pts.push([E + 0.1 + 0.09 * k as f64, N + 1.0, 150.3 + 0.7 * rng.f01()]);
    }
    let c = labelled(&pts, n);
    let out = prep::clean(&c, &CleanOptions { sor: Some((16, 3.0)), ..off() }).unwrap();
    assert_eq!(out.report.steps[0].removed, 20, "{:?}", out.report);
    assert_eq!(out.cloud.len(), n);
    assert!(out.cloud.label().unwrap().iter().all(|&l| l == 1));
    // Attributes and exact coordinates ride along.
    assert_eq!(out.cloud.intensity().unwrap()[n - 1], (n - 1) as f32);
    assert_eq!(out.cloud.world(5), c.world(5));
}

#[test]
fn radius_filter_keeps_dense_points_only() {
    let mut rng = Rng(8);
    let mut pts = plane(&mut rng);
    let n = pts.len();
    pts.extend([[E + 1.0, N + 1.0, 151.0], [E + 1.01, N + 1.0, 151.0], [E - 3.0, N, 150.0]]);
    let out = prep::clean(&labelled(&pts, n), &CleanOptions { radius: Some((0.05, 4)), ..off() }).unwrap();
    assert_eq!(out.report.steps[0].removed, 3);
    assert_eq!(out.cloud.len(), n);
}

#[test]
fn small_far_cluster_is_removed_large_parts_stay() {
    let mut rng = Rng(9);
    let mut pts = plane(&mut rng);
    let n = pts.len();
    // A dense 30-point blob 5 m away: survives SOR-style density tests, but is detached.
    for k in 0..30 {
        pts.push([E + 5.0 + 0.01 * (k % 6) as f64, N + 0.01 * (k / 6) as f64, 150.0]);
    }
    let out = prep::clean(&labelled(&pts, n), &CleanOptions { min_cluster: Some((0.05, 50)), ..off() }).unwrap();
    let s = &out.report.steps[0];
    assert_eq!((s.removed, s.components), (30, Some((2, 1))), "{s:?}");
    assert!(out.cloud.label().unwrap().iter().all(|&l| l == 1));
}

#[test]
fn voxel_grid_keeps_one_point_per_occupied_voxel_deterministically() {
    let mut rng = Rng(10);
    let pts: Vec<[f64; 3]> =
        (0..20_000).map(|_| [E + 3.0 * rng.f01(), N + 2.0 * rng.f01(), 150.0 + rng.f01()]).collect();
    let c = PointCloud::from_world(&pts).unwrap();
    let size = 0.1;
    // Occupied voxels counted independently, on the exact coordinates from the cloud's minimum corner.
    let raw = c.raw();
    let lo = [0, 1, 2].map(|k| raw.iter().map(|p| p[k]).min().unwrap() as i64);
    let cells: std::collections::BTreeSet<[i64; 3]> =
        raw.iter().map(|p| [0, 1, 2].map(|k| (p[k] as i64 - lo[k]) / 10_000)).collect();
    let a = prep::clean(&c, &CleanOptions { voxel: Some(size), ..off() }).unwrap();
    let b = prep::clean(&c, &CleanOptions { voxel: Some(size), ..off() }).unwrap();
    assert_eq!(a.cloud.len(), cells.len());
    assert_eq!(a.cloud, b.cloud);
    // A subset: every output point is an input point.
    let input: std::collections::HashSet<[i64; 3]> = (0..c.len()).map(|i| c.world_quanta(i)).collect();
    assert!((0..a.cloud.len()).all(|i| input.contains(&a.cloud.world_quanta(i))));
}

#[test]
fn steps_chain_and_report_in_order() {
    let mut rng = Rng(11);
    let mut pts = plane(&mut rng);
    pts.push([E + 1.0, N + 1.0, 152.0]);
    let o =
        CleanOptions { sor: Some((8, 2.0)), radius: Some((0.05, 2)), min_cluster: Some((0.05, 10)), voxel: Some(0.05) };
    let out = prep::clean(&PointCloud::from_world(&pts).unwrap(), &o).unwrap();
    let names: Vec<&str> = out.report.steps.iter().map(|s| s.step.as_str()).collect();
    assert_eq!(names, ["statistical", "radius", "min_cluster", "voxel"]);
    let removed: usize = out.report.steps.iter().map(|s| s.removed).sum();
    assert_eq!(out.report.input - removed, out.cloud.len());
    assert!(out.cloud.len() <= 41 * 41 && out.cloud.len() > 1500, "{}", out.cloud.len());
}
