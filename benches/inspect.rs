//! Benchmark of the deviation analysis: signed distance of 10 million scan points to a ~200k-triangle
//! bridge model at raw projected coordinates (E ≈ 5·10⁵, N ≈ 6.6·10⁶ m), the issue's yardstick.
//!
//! `cargo bench --bench inspect [-- POINTS]` times asbuilt's exact f64 search. With `ASBUILT_BENCH_PYTHON`
//! pointing to a Python with open3d and numpy, the same mesh and points go to Open3D's
//! `RaycastingScene.compute_signed_distance` (float32, as Open3D computes) in one run, and the bench
//! prints both times, the ratio and Open3D's error against the exact distances.
//!
//! Model: the `dade` synthetic bridge's girder, piers, foundation and terrain, the coarsest element's triangles split in
//! 4 until there are at least 200k. Points: area-uniform on the surfaces, in random order (no help from
//! scan order), pushed off along the normal by N(0, 5 mm), 5 % of them by up to ±0.3 m.

// Benchmark driver, run by hand on generated data: a failed unwrap stops the run with its message.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use asbuilt::PointCloud;
use asbuilt::base::mesh::Mesh;
use asbuilt::base::rng::Rng;
use asbuilt::inspect::{self, Reference, ReferenceSolid};
use asbuilt::model::LocalFrame;
use asbuilt::synth::{BridgeParams, scene};
use rayon::prelude::*;
use std::time::Instant;

#[path = "support/npy.rs"]
mod npy;
use npy::{f64_bytes, write_npy};

const MIN_TRIANGLES: usize = 200_000;

/// Splits every triangle into four at its edge midpoints (same surface, 4× the triangles).
fn subdivide(m: &Mesh) -> Mesh {
    let mut v = m.vertices.clone();
    let mut mid = std::collections::HashMap::new();
    let mut at = |a: u32, b: u32, v: &mut Vec<[f64; 3]>| -> u32 {
        *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
            let (p, q) = (v[a as usize], v[b as usize]);
            v.push([0, 1, 2].map(|k| (p[k] + q[k]) / 2.0));
            (v.len() - 1) as u32
        })
    };
    let mut t = Vec::with_capacity(m.triangles.len() * 4);
    for &[a, b, c] in &m.triangles {
        let (ab, bc, ca) = (at(a, b, &mut v), at(b, c, &mut v), at(c, a, &mut v));
        t.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    Mesh { vertices: v, triangles: t }
}

fn model() -> Reference {
    let p = BridgeParams::dade();
    let sc = scene::build(&p, 1, &[]);
    let class = asbuilt::synth::accuracy::element_class;
    let mut elements: Vec<ReferenceSolid> = sc
        .elements
        .iter()
        .filter_map(|e| {
            let c = class(&e.name)?;
            let mesh = Mesh {
                vertices: e.mesh.vertices.iter().map(|v| [v.x, v.y, v.z]).collect(),
                triangles: e.mesh.triangles.clone(),
            };
            Some(ReferenceSolid { id: e.name.clone(), name: e.name.clone(), class: c, mesh })
        })
        .collect();
    // Split the element with the fewest triangles per square metre first, until there are enough.
    while elements.iter().map(|e| e.mesh.triangles.len()).sum::<usize>() < MIN_TRIANGLES {
        let density = |e: &ReferenceSolid| e.mesh.triangles.len() as f64 / e.mesh.area().max(1e-9);
        let Some(e) = elements.iter_mut().min_by(|a, b| density(a).total_cmp(&density(b))) else { break };
        e.mesh = subdivide(&e.mesh);
    }
    let pl = asbuilt::synth::SynthOptions::default().placement();
    Reference {
        bridge: "dade".into(),
        frame: LocalFrame { origin: pl.origin, rotation: (90.0 - pl.azimuth_deg).to_radians() },
        elements,
        alignment: None,
    }
}

/// `n` world points near the surfaces, in random order.
fn points(r: &Reference, n: usize) -> Vec<[f64; 3]> {
    let tris: Vec<[[f64; 3]; 3]> = r
        .elements
        .iter()
        .flat_map(|e| e.mesh.triangles.iter().map(|t| t.map(|k| e.mesh.vertices[k as usize])))
        .collect();
    let cross =
        |u: [f64; 3], v: [f64; 3]| [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    let mut cdf = Vec::with_capacity(tris.len());
    let mut total = 0.0;
    for [a, b, c] in &tris {
        let nrm = cross([0, 1, 2].map(|k| b[k] - a[k]), [0, 1, 2].map(|k| c[k] - a[k]));
        total += nrm.iter().map(|x| x * x).sum::<f64>().sqrt();
        cdf.push(total);
    }
    (0..n)
        .into_par_iter()
        .map(|i| {
            let mut rng = Rng::stream(11, 0xBE4C, i as u64);
            let k = cdf.partition_point(|&c| c < rng.uniform() * total).min(tris.len() - 1);
            let [a, b, c] = tris[k];
            let (u, v) = ([0, 1, 2].map(|j| b[j] - a[j]), [0, 1, 2].map(|j| c[j] - a[j]));
            let nrm = cross(u, v);
            let len = nrm.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-300);
            let (mut x, mut y) = (rng.uniform(), rng.uniform());
            if x + y > 1.0 {
                (x, y) = (1.0 - x, 1.0 - y);
            }
            let off = if rng.uniform() < 0.05 { rng.range(-0.3, 0.3) } else { 0.005 * rng.normal() };
            r.frame.to_world([0, 1, 2].map(|j| a[j] + x * u[j] + y * v[j] + off * nrm[j] / len))
        })
        .collect()
}

const OPEN3D: &str = r#"
import sys, time, numpy as np, open3d as o3d
d = sys.argv[1]
verts, tris, pts, ours = (np.load(f"{d}/{n}.npy") for n in ("vertices", "triangles", "points", "ours"))
o3d.core.Device("CPU:0")
scene = o3d.t.geometry.RaycastingScene()
scene.add_triangles(o3d.core.Tensor(verts.astype(np.float32)), o3d.core.Tensor(tris.astype(np.uint32)))
q = o3d.core.Tensor(pts.astype(np.float32))
scene.compute_distance(q[:1000])  # builds the BVH outside the timing
t = time.perf_counter(); sd = scene.compute_signed_distance(q).numpy(); t_signed = time.perf_counter() - t
t = time.perf_counter(); ud = scene.compute_distance(q).numpy(); t_unsigned = time.perf_counter() - t
err = np.abs(sd.astype(np.float64) - ours) * 1000.0
# The same in coordinates centred on the model (float32 is then good to ~1 µm): Open3D's best case.
o = np.load(f"{d}/origin.npy")
local = o3d.t.geometry.RaycastingScene()
local.add_triangles(o3d.core.Tensor((verts - o).astype(np.float32)), o3d.core.Tensor(tris.astype(np.uint32)))
ql = o3d.core.Tensor((pts - o).astype(np.float32))
local.compute_distance(ql[:1000])
t = time.perf_counter(); sl = local.compute_signed_distance(ql).numpy(); t_local = time.perf_counter() - t
err_local = np.abs(sl.astype(np.float64) - ours) * 1000.0
print(f"{t_signed:.3f} {t_unsigned:.3f} {np.nanmedian(err):.3f} {np.nanpercentile(err, 99):.3f} {np.mean(np.sign(sd) != np.sign(ours)) * 100:.3f} {t_local:.3f} {np.nanpercentile(err_local, 99):.4f}")
"#;

fn main() {
    let n: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(10_000_000);
    let r = model();
    let tri_count: usize = r.elements.iter().map(|e| e.mesh.triangles.len()).sum();
    let world = points(&r, n);
    let cloud = PointCloud::from_world(&world).expect("points within reach");
    let t = Instant::now();
    let index = r.index();
    let t_index = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let d = inspect::deviations(&r, &index, &cloud, 0.5);
    let t_ours = t.elapsed().as_secs_f64();
    let compared = d.element.iter().filter(|&&e| e != inspect::NONE).count();
    println!(
        "asbuilt inspect: {n} points × {tri_count} triangles in {t_ours:.2} s (+ {t_index:.2} s index), {compared} compared, {} threads, f64 exact",
        rayon::current_num_threads()
    );
    let Some(python) = std::env::var_os("ASBUILT_BENCH_PYTHON") else {
        println!("set ASBUILT_BENCH_PYTHON to a Python with open3d to time Open3D side by side");
        return;
    };
    let dir = std::env::temp_dir().join(format!("asbuilt-bench-inspect-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Open3D gets the raw projected coordinates, as a user would hand them over.
    let mut verts = Vec::new();
    let mut tris = Vec::new();
    for e in &r.elements {
        let base = (verts.len() / 3) as u32;
        verts.extend(e.mesh.vertices.iter().flat_map(|v| r.frame.to_world(*v)));
        tris.extend(e.mesh.triangles.iter().flat_map(|t| t.map(|k| k + base)));
    }
    write_npy(&dir.join("vertices.npy"), "<f8", 3, verts.len() / 3, &f64_bytes(verts.into_iter()));
    write_npy(
        &dir.join("triangles.npy"),
        "<u4",
        3,
        tris.len() / 3,
        &tris.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>(),
    );
    write_npy(&dir.join("points.npy"), "<f8", 3, n, &f64_bytes((0..n).flat_map(|i| cloud.world(i))));
    write_npy(&dir.join("origin.npy"), "<f8", 1, 3, &f64_bytes(r.frame.origin.into_iter()));
    write_npy(&dir.join("ours.npy"), "<f8", 1, n, &f64_bytes(d.distance.iter().copied()));
    let out = std::process::Command::new(python).arg("-c").arg(OPEN3D).arg(&dir).output().expect("python runs");
    let _ = std::fs::remove_dir_all(&dir);
    if !out.status.success() {
        println!("open3d failed: {}", String::from_utf8_lossy(&out.stderr));
        return;
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let v: Vec<f64> = text.split_whitespace().filter_map(|x| x.parse().ok()).collect();
    if let [signed, unsigned, median, p99, sign, local, local_p99] = v[..] {
        println!(
            "open3d RaycastingScene: compute_signed_distance {signed:.2} s, compute_distance {unsigned:.2} s (float32, raw coordinates)"
        );
        println!(
            "  open3d error against the exact distances: median {median:.3} mm, p99 {p99:.3} mm, sign differs for {sign:.3} % of points"
        );
        println!(
            "  open3d in model-centred coordinates: compute_signed_distance {local:.2} s, p99 error {local_p99:.4} mm"
        );
        println!(
            "ratio: asbuilt is {:.2}× faster than open3d's signed distance ({:.2}× its unsigned distance; {:.2}× its signed distance in centred coordinates)",
            signed / t_ours,
            unsigned / t_ours,
            local / t_ours
        );
    } else {
        println!("unexpected open3d output: {text}");
    }
}
