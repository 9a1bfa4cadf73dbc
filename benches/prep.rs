//! Benchmark of registration and cleaning against Open3D, on the same data in the same run.
//!
//! `cargo bench --bench prep [-- POINTS] [icp|sor|voxel]… [--repeat N]` (default 10 million points, every
//! task, best of 3) scans the synthetic `dade` bridge with `--misregister` and then times the tasks named
//! (and their Open3D counterparts). Each side runs every task N times in the same process and reports the
//! fastest (and every time): a shared machine's background load otherwise moves single timings by 20–30 %,
//! and the fastest of several is the least disturbed measure of either tool.
//! 1. **ICP of two ≈1 M-point stations**: asbuilt [`prep::align`] (pyramid, normals and all) against
//!    Open3D's point-to-plane `registration_icp` plus its `estimate_normals` on the target. Station 1 is the
//!    fixed datum at its true pose; station 2 starts from its misregistered pose. Open3D gets the clouds
//!    *re-centred* on the frame origin (at raw projected coordinates its float32 / float64 mix returns
//!    fitness 0), asbuilt the raw clouds. Both final errors are measured against synth's true pose. The
//!    scan has no sphere targets and asbuilt does not look for them: surfaces only on both sides.
//! 2. **Statistical outlier removal** of the merged scan, 16 neighbours, σ × 3, against Open3D's
//!    `remove_statistical_outlier(nb_neighbors = 17, std_ratio = 3)` — Open3D counts the point itself
//!    among its neighbours, so 17 there is the same 16 neighbours.
//! 3. **Voxel downsampling** of the merged scan to 2 cm against `voxel_down_sample(0.02)`.
//!
//! Open3D runs when `ASBUILT_BENCH_PYTHON` names a Python with open3d and numpy (/work/main/.venv-bench).

// Benchmark driver, run by hand on generated data: a failed unwrap stops the run with its message.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use asbuilt::PointCloud;
use asbuilt::prep::{self, Pose, RegisterOptions};
use asbuilt::synth::{self, Preset, SynthOptions};
use nalgebra::{Matrix3, Vector3};
use std::time::Instant;

#[path = "support/npy.rs"]
mod npy;
use npy::{f64_bytes, write_npy};

fn rot(p: &Pose) -> Matrix3<f64> {
    let r = p.rotation;
    Matrix3::new(r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2])
}

/// Scanner-position error (mm) and rotation error (degrees).
fn error(r: &Matrix3<f64>, t: &Vector3<f64>, truth: &Pose) -> (f64, f64) {
    let d = (t - Vector3::from(truth.translation)).norm() * 1e3;
    (d, angle(&(r * rot(truth).transpose())))
}

/// Rotation angle of a rotation matrix, degrees (clamped: rounding may push the cosine past 1).
fn angle(m: &Matrix3<f64>) -> f64 {
    ((m.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos().to_degrees()
}

/// `target` points evenly spread over the station (all of them when it has fewer). A whole-number step
/// would halve a station only a little over the target (1.004 M → 502 k).
fn thin(c: &PointCloud, target: usize) -> PointCloud {
    let n = c.len().max(1);
    c.filter(|i| target >= n || (i * target) / n != ((i + 1) * target) / n)
}

const OPEN3D: &str = r#"
import sys, time, json, numpy as np, open3d as o3d
d = sys.argv[1]
out = {}
tasks = sys.argv[2].split(",")
repeat = int(sys.argv[3])
def best(f):
  """The fastest of `repeat` runs of f (seconds), every time, and the last result."""
  times = []
  for _ in range(repeat):
    t0 = time.perf_counter(); r = f(); times.append(time.perf_counter() - t0)
  return min(times), times, r
if "icp" in tasks:
  src, tgt = np.load(f"{d}/icp_source.npy"), np.load(f"{d}/icp_target.npy")
  runs = []
  for _ in range(repeat):
    s = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(src))
    t = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(tgt))
    t0 = time.perf_counter()
    t.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=0.1, max_nn=30))
    t1 = time.perf_counter()
    reg = o3d.pipelines.registration.registration_icp(s, t, 0.1, np.eye(4),
        o3d.pipelines.registration.TransformationEstimationPointToPlane(),
        o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=50))
    t2 = time.perf_counter()
    runs.append({"normals": t1 - t0, "icp": t2 - t1, "fitness": reg.fitness, "rmse": reg.inlier_rmse, "T": np.asarray(reg.transformation).tolist()})
    del s, t
  out["icp"] = min(runs, key=lambda r: r["normals"] + r["icp"])
  out["icp"]["all"] = [r["normals"] + r["icp"] for r in runs]
if "sor" in tasks or "voxel" in tasks:
  pts = np.load(f"{d}/merged.npy")
  pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
if "sor" in tasks:
  t, times, (_, kept) = best(lambda: pc.remove_statistical_outlier(nb_neighbors=17, std_ratio=3.0))
  out["sor"] = {"seconds": t, "all": times, "kept": len(kept), "kept_idx_sum": int(np.asarray(kept, dtype=np.int64).sum())}
if "voxel" in tasks:
  t, times, v = best(lambda: pc.voxel_down_sample(0.02))
  out["voxel"] = {"seconds": t, "all": times, "points": len(v.points)}
print(json.dumps(out))
"#;

/// The fastest of `repeat` runs of `f` (seconds), its result and every time.
fn best_of<T>(repeat: usize, mut f: impl FnMut() -> T) -> (f64, T, Vec<f64>) {
    let mut times = Vec::new();
    let mut best: Option<(f64, T)> = None;
    for _ in 0..repeat.max(1) {
        let t = Instant::now();
        let r = f();
        let s = t.elapsed().as_secs_f64();
        times.push(s);
        if best.as_ref().is_none_or(|b| s < b.0) {
            best = Some((s, r));
        }
    }
    let (s, r) = best.expect("at least one run");
    (s, r, times)
}

/// Times as "1.23, 1.31, 1.27 s".
fn list(times: &[f64]) -> String {
    times.iter().map(|t| format!("{t:.2}")).collect::<Vec<_>>().join(", ") + " s"
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let repeat_at = args.iter().position(|a| a == "--repeat");
    let repeat: usize =
        repeat_at.and_then(|i| args.get(i + 1)).map(|v| v.parse().expect("--repeat N: a whole number")).unwrap_or(3);
    let positional: Vec<&String> = args
        .iter()
        .enumerate()
        .filter(|(i, _)| repeat_at.is_none_or(|r| *i != r && *i != r + 1))
        .map(|(_, a)| a)
        .collect();
    let n: u64 = positional.iter().find_map(|a| a.parse().ok()).unwrap_or(10_000_000);
    let named: Vec<String> =
        positional.iter().filter(|a| ["icp", "sor", "voxel"].contains(&a.as_str())).map(|a| a.to_string()).collect();
    let run = |task: &str| named.is_empty() || named.iter().any(|a| a == task);
    let tasks: Vec<&str> = ["icp", "sor", "voxel"].into_iter().filter(|t| run(t)).collect();
    let threads = rayon::current_num_threads();
    let t = Instant::now();
    let s = synth::generate(&SynthOptions {
        preset: Preset::Dade,
        misregister: true,
        points: Some(n),
        ..SynthOptions::default()
    })
    .expect("synth");
    println!(
        "synth dade --misregister: {} points, {} stations in {:.1} s ({threads} threads); every task best of {repeat}",
        s.merged.len(),
        s.stations.len(),
        t.elapsed().as_secs_f64()
    );

    // 1. Two stations: the two largest ground stations next to each other (first two in synth's layout).
    let (a, b) = (0usize, 1usize);
    let ca = thin(&s.station_clouds[a], 1_000_000);
    let cb = thin(&s.station_clouds[b], 1_000_000);
    let (true_a, rough_b, true_b) =
        (s.stations[a].true_pose.clone(), s.stations[b].pose.clone(), &s.stations[b].true_pose);
    let (e0_mm, e0_deg) = error(&rot(&rough_b), &Vector3::from(rough_b.translation), true_b);
    let mut t_ours = f64::NAN;
    if run("icp") {
        let (best, al, times) = best_of(repeat, || {
            prep::align(
                &[ca.clone(), cb.clone()],
                &[true_a.clone(), rough_b.clone()],
                &RegisterOptions { target_radius: None, ..RegisterOptions::default() },
            )
            .expect("align")
        });
        t_ours = best;
        let got = &al.stations[1].pose;
        let (mm, deg) = error(&rot(got), &Vector3::from(got.translation), true_b);
        println!(
            "asbuilt ICP: stations {} + {} ({} + {} points), start {e0_mm:.1} mm / {e0_deg:.4}° off → {mm:.3} mm / {deg:.5}° from truth in {t_ours:.2} s (normals included; runs {}), rms {:.2} mm, overlap {:.0} %",
            a + 1,
            b + 1,
            ca.len(),
            cb.len(),
            list(&times),
            al.stations[1].rms_mm,
            al.stations[1].overlap * 100.0
        );
    }

    // 2. and 3. on the merged scan.
    let merged = &s.merged;
    let (mut kept, mut t_sor) = (Vec::new(), f64::NAN);
    if run("sor") {
        let (best, (k, threshold), times) = best_of(repeat, || prep::clean::statistical(merged, 16, 3.0));
        (t_sor, kept) = (best, k);
        println!(
            "asbuilt statistical outlier removal: {} points, k = 16, σ × 3: {} removed (threshold {:.1} mm) in {t_sor:.2} s (runs {})",
            merged.len(),
            merged.len() - kept.len(),
            threshold * 1e3,
            list(&times)
        );
    }
    let mut t_vox = f64::NAN;
    if run("voxel") {
        let (best, vox, times) = best_of(repeat, || prep::voxel::representatives(merged, 0.02).expect("voxel"));
        t_vox = best;
        println!(
            "asbuilt voxel downsampling 2 cm: {} → {} points in {t_vox:.2} s (runs {})",
            merged.len(),
            vox.len(),
            list(&times)
        );
    }

    let Some(python) = std::env::var_os("ASBUILT_BENCH_PYTHON") else {
        println!("set ASBUILT_BENCH_PYTHON to a Python with open3d to time Open3D side by side");
        return;
    };
    let dir = std::env::temp_dir().join(format!("asbuilt-bench-prep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let o = Vector3::from(merged.frame().origin());
    let world = |c: &PointCloud, p: &Pose| -> Vec<f64> {
        (0..c.len())
            .flat_map(|i| {
                let w = rot(p) * Vector3::from(c.world(i)) + Vector3::from(p.translation) - o;
                [w.x, w.y, w.z]
            })
            .collect()
    };
    if run("icp") {
        write_npy(&dir.join("icp_target.npy"), "<f8", 3, ca.len(), &f64_bytes(world(&ca, &true_a).into_iter()));
        write_npy(&dir.join("icp_source.npy"), "<f8", 3, cb.len(), &f64_bytes(world(&cb, &rough_b).into_iter()));
    }
    if run("sor") || run("voxel") {
        write_npy(
            &dir.join("merged.npy"),
            "<f8",
            3,
            merged.len(),
            &f64_bytes((0..merged.len()).flat_map(|i| merged.world(i))),
        );
    }
    let out = std::process::Command::new(python)
        .arg("-c")
        .arg(OPEN3D)
        .arg(&dir)
        .arg(tasks.join(","))
        .arg(repeat.to_string())
        .output()
        .expect("python runs");
    let _ = std::fs::remove_dir_all(&dir);
    if !out.status.success() {
        println!("open3d failed: {}", String::from_utf8_lossy(&out.stderr));
        return;
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("open3d json");
    let all = |task: &serde_json::Value| -> Vec<f64> {
        task["all"].as_array().map(|a| a.iter().filter_map(|t| t.as_f64()).collect()).unwrap_or_default()
    };
    if run("icp") {
        let icp = &v["icp"];
        let tm: Vec<Vec<f64>> = serde_json::from_value(icp["T"].clone()).unwrap();
        let rt = Matrix3::from_fn(|i, j| tm[i][j]);
        let tt = Vector3::new(tm[0][3], tm[1][3], tm[2][3]);
        // Open3D moved the re-centred rough cloud: world = T (P_rough(b) − o) + o.
        let r = rt * rot(&rough_b);
        let tr = rt * (Vector3::from(rough_b.translation) - o) + tt + o;
        let (o_mm, o_deg) = error(&r, &tr, true_b);
        let (o_n, o_icp) = (icp["normals"].as_f64().unwrap(), icp["icp"].as_f64().unwrap());
        println!(
            "open3d ICP (re-centred): estimate_normals {o_n:.2} s + point-to-plane registration_icp {o_icp:.2} s = {:.2} s (runs {}), fitness {:.3}, {o_mm:.3} mm / {o_deg:.5}° from truth",
            o_n + o_icp,
            list(&all(icp)),
            icp["fitness"].as_f64().unwrap()
        );
        println!(
            "ratio ICP: asbuilt is {:.2}× faster than open3d (normals included on both sides)",
            (o_n + o_icp) / t_ours
        );
    }
    if run("sor") {
        let sor = &v["sor"];
        let (o_sor, o_kept) = (sor["seconds"].as_f64().unwrap(), sor["kept"].as_u64().unwrap());
        let same = o_kept as usize == kept.len()
            && sor["kept_idx_sum"].as_u64().unwrap() == kept.iter().map(|&i| i as u64).sum::<u64>();
        println!(
            "open3d remove_statistical_outlier: {o_sor:.2} s (runs {}), {} removed ({})",
            list(&all(sor)),
            merged.len() as u64 - o_kept,
            if same { "the same points as asbuilt" } else { "not the same set as asbuilt" }
        );
        println!("ratio SOR: asbuilt is {:.2}× faster than open3d", o_sor / t_sor);
    }
    if run("voxel") {
        let vx = &v["voxel"];
        let o_vox = vx["seconds"].as_f64().unwrap();
        println!(
            "open3d voxel_down_sample 2 cm: {o_vox:.2} s (runs {}), {} points (centroids; asbuilt keeps measured points)",
            list(&all(vx)),
            vx["points"].as_u64().unwrap()
        );
        println!("ratio voxel: asbuilt is {:.2}× faster than open3d", o_vox / t_vox);
    }
}
