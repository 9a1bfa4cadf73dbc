//! Out-of-tolerance regions: the list an inspector works through.
//!
//! Out-of-tolerance points (structural ones when labels are used) fall into grid cells per element;
//! cells that touch (26-neighbourhood) join one cluster. A grid is enough here: clusters are reported at
//! cell resolution anyway, and it keeps the grouping linear in the number of points.

use super::report::Cluster;
use super::stats::{Verdict, verdict};
use super::{Deviations, InspectOptions, Reference, primary};
use crate::base::sets::Sets;
use crate::cloud::PointCloud;
use std::collections::HashMap;

type Cell = (u32, [i64; 3]);

/// The clusters with at least `opts.cluster_min_points` points (largest |gap| first, at most
/// `opts.max_clusters`) and the number of out-of-tolerance points not in a listed cluster.
pub fn find(
    reference: &Reference,
    cloud: &PointCloud,
    d: &Deviations,
    structural: Option<&[bool]>,
    tol: &[f64],
    opts: &InspectOptions,
) -> (Vec<Cluster>, u64) {
    let out: Vec<usize> = (0..cloud.len())
        .filter(|&i| primary(d, structural, i) && verdict(d.distance[i], tol[d.element[i] as usize]) != Verdict::In)
        .collect();
    let cell_size = opts.cluster_cell.max(1e-3);
    let mut cells: HashMap<Cell, usize> = HashMap::new();
    let local: Vec<[f64; 3]> = out.iter().map(|&i| reference.local_of(cloud, i)).collect();
    let cell_of: Vec<usize> = out
        .iter()
        .zip(&local)
        .map(|(&i, p)| {
            let key = (d.element[i], p.map(|v| (v / cell_size).floor() as i64));
            let n = cells.len();
            *cells.entry(key).or_insert(n)
        })
        .collect();
    let mut sets = Sets::new(cells.len());
    for (&(e, c), &id) in &cells {
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(&other) = cells.get(&(e, [c[0] + dx, c[1] + dy, c[2] + dz])) {
                        sets.join(id as u32, other as u32);
                    }
                }
            }
        }
    }
    let mut members: HashMap<u32, Vec<usize>> = HashMap::new();
    for (k, &c) in cell_of.iter().enumerate() {
        members.entry(sets.root(c as u32)).or_default().push(k);
    }
    let mut clusters: Vec<Cluster> = Vec::new();
    let mut scattered = 0u64;
    for ks in members.into_values() {
        if ks.len() < opts.cluster_min_points.max(1) {
            scattered += ks.len() as u64;
            continue;
        }
        clusters.push(describe(reference, d, &out, &local, &ks));
    }
    clusters.sort_by(|a, b| b.max_gap_mm.abs().total_cmp(&a.max_gap_mm.abs()).then(b.points.cmp(&a.points)));
    for c in clusters.iter().skip(opts.max_clusters) {
        scattered += c.points;
    }
    clusters.truncate(opts.max_clusters);
    (clusters, scattered)
}

/// One cluster from its members (`ks` index `out` and `local`).
fn describe(reference: &Reference, d: &Deviations, out: &[usize], local: &[[f64; 3]], ks: &[usize]) -> Cluster {
    let (mut lo, mut hi, mut sum) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3], [0.0; 3]);
    let (mut worst, mut sum_d) = (ks[0], 0.0);
    for &k in ks {
        let p = local[k];
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
            sum[a] += p[a];
        }
        sum_d += d.distance[out[k]];
        if d.distance[out[k]].abs() > d.distance[out[worst]].abs() {
            worst = k;
        }
    }
    let n = ks.len() as f64;
    let e = &reference.elements[d.element[out[ks[0]]] as usize];
    let w = |p: [f64; 3]| reference.frame.to_world(p);
    Cluster {
        element: e.id.clone(),
        class: e.class,
        points: ks.len() as u64,
        centre: w(sum.map(|s| s / n)),
        min: w(lo),
        max: w(hi),
        extent_m: [0, 1, 2].map(|a| hi[a] - lo[a]),
        max_gap_mm: d.distance[out[worst]] * 1e3,
        max_gap_at: w(local[worst]),
        mean_mm: sum_d / n * 1e3,
    }
}
