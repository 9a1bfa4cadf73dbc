//! The run's figures against independent truth: the report's statistics recomputed from the deviation
//! cloud it wrote, the terrain's plan area against the surveyed rectangle of the synthetic site, and the
//! findings and BCF viewpoints against the planted defects of truth.json.

use super::{json, runs, unzip};
use asbuilt::cloud::io::{ReadOptions, read};

#[test]
fn report_statistics_recomputed_from_the_deviation_cloud() {
    let out = &runs().one;
    let report = json(&out.join("inspect/report.json"));
    let cloud = read(&out.join("inspect/deviation.ply"), &ReadOptions::default()).unwrap();
    // PLY keeps the writer's `scalar_` prefix on the way back in.
    let dev = cloud.scalar("scalar_deviation").or(cloud.scalar("deviation")).expect("a deviation per point");
    let compared: Vec<f64> = dev.iter().filter(|d| d.is_finite()).map(|&d| d as f64).collect();
    assert_eq!(cloud.len() as u64, report["counts"]["total"].as_u64().unwrap());
    assert_eq!(compared.len() as u64, report["counts"]["compared"].as_u64().unwrap());
    let n = compared.len() as f64;
    let rms = (compared.iter().map(|d| d * d).sum::<f64>() / n).sqrt() * 1e3;
    let avg = compared.iter().sum::<f64>() / n * 1e3;
    let tol = compared
        .iter()
        .filter(|d| d.abs() * 1e3 <= report["parameters"]["tolerances"]["girder_mm"].as_f64().unwrap())
        .count();
    let all = &report["bridge_stats"]["all"];
    // The cloud stores f32 metres: 2⁻²⁴ relative, far below the 10⁻⁵ allowed here.
    let close = |a: f64, b: f64, what: &str| assert!((a - b).abs() <= 1e-5 * b.abs().max(1.0), "{what}: {a} vs {b}");
    close(rms, all["rms_mm"].as_f64().unwrap(), "RMS (mm)");
    close(avg, all["avg_mm"].as_f64().unwrap(), "mean (mm)");
    assert!(tol > 0 && rms > 0.0);
}

/// Area of a simple polygon in plan (shoelace).
fn area(p: &[[f64; 2]]) -> f64 {
    (0..p.len()).map(|i| p[i][0] * p[(i + 1) % p.len()][1] - p[(i + 1) % p.len()][0] * p[i][1]).sum::<f64>().abs() / 2.0
}

#[test]
fn terrain_plan_area_matches_the_surveyed_site() {
    let r = runs();
    let truth = json(&r.synth.join("truth.json"));
    let p = &truth["params"];
    assert!(p["plan_radius"].is_null() && truth["options"]["plan_radius"].is_null(), "a straight bridge");
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    let (length, half) = (f(&p["length"]), f(&p["section"]["half_width"]));
    let (margin, terrain_half) = (f(&p["terrain"]["margin_along"]), f(&p["terrain"]["half_width"]));
    // The synthetic ground spans [−margin, L + margin] × [−half width, +half width] in the bridge frame; the
    // TIN covers it and the region of interest (deck footprint + 15 m, asbuilt's ROI_MARGIN), extrapolated
    // where the ground does not reach. Both are rectangles on the bridge axis: the union's area.
    let roi = 15.0;
    let (s0, s1) = ((-margin).min(-roi), (length + margin).max(length + roi));
    let union = (length + 2.0 * margin) * 2.0 * terrain_half + (length + 2.0 * roi) * 2.0 * (half + roi)
        - (length + 2.0 * margin.min(roi)) * 2.0 * terrain_half.min(half + roi);
    let perimeter = 2.0 * (s1 - s0) + 4.0 * terrain_half.max(half + roi);
    let elements = json(&r.one.join("elements.json"));
    let terrain = elements["elements"].as_array().unwrap().iter().find(|e| e["geometry"]["kind"] == "terrain").unwrap();
    let g = &terrain["geometry"];
    // Plan coordinates about the first vertex: shoelace sums of projected coordinates (E ≈ 5·10⁵ m) would
    // lose the last square centimetres to cancellation.
    let all = g["vertices"].as_array().unwrap();
    let o = [f(&all[0][0]), f(&all[0][1])];
    let v: Vec<[f64; 2]> = all.iter().map(|p| [f(&p[0]) - o[0], f(&p[1]) - o[1]]).collect();
    let tin: f64 = g["triangles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| area(&[0, 1, 2].map(|k| v[t[k].as_u64().unwrap() as usize])))
        .sum();
    // The ground points' hull falls inside the rectangle by about one point spacing at its far edges, where
    // the scan grazes the ground: measured 1.0 % short at this survey's 0.3° step (0.3 % at the default
    // 0.25°), an inset of 0.14 m along the perimeter. Allowed: twice that, a 0.27 m band round the
    // perimeter (2 %). Nothing may lie beyond the site but the fitted deck's mm-level excess (0.1 %). A TIN
    // missing 5 % of its area fails by more than twice the band.
    let band = 2.0 * 0.136;
    let (lo, hi) = (union - band * perimeter, union * 1.001);
    eprintln!("terrain TIN {tin:.2} m² against the site's {union:.2} m² (allowed {lo:.2} … {hi:.2})");
    assert!((lo..=hi).contains(&tin), "TIN plan area {tin:.2} m² outside {lo:.2} … {hi:.2} (site {union:.2} m²)");
    // No triangle missing inside or along the outline: the TIN is one disc. Every edge has one or two
    // triangles, the outline's edges (one triangle) form a single closed loop through distinct vertices, and
    // that loop encloses exactly the triangles' area. A dropped triangle inside leaves a second loop (a
    // hole); one on the outline pinches it (a vertex on the loop twice) or the area band above catches it.
    let tris: Vec<[usize; 3]> =
        g["triangles"].as_array().unwrap().iter().map(|t| [0, 1, 2].map(|k| t[k].as_u64().unwrap() as usize)).collect();
    let mut edges: std::collections::BTreeMap<(usize, usize), usize> = std::collections::BTreeMap::new();
    for t in &tris {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    assert!(edges.values().all(|&n| n <= 2), "an edge with more than two triangles");
    let mut next: std::collections::BTreeMap<usize, Vec<usize>> = std::collections::BTreeMap::new();
    for (&(a, b), _) in edges.iter().filter(|(_, n)| **n == 1) {
        next.entry(a).or_default().push(b);
        next.entry(b).or_default().push(a);
    }
    let pinched = next.iter().filter(|(_, v)| v.len() != 2).count();
    assert_eq!(pinched, 0, "{pinched} outline vertices do not have exactly two outline edges");
    let start = *next.keys().next().expect("an outline");
    let (mut loop_, mut prev, mut at) = (vec![start], usize::MAX, start);
    loop {
        let n = &next[&at];
        let step = if n[0] != prev { n[0] } else { n[1] };
        if step == start {
            break;
        }
        loop_.push(step);
        (prev, at) = (at, step);
    }
    assert_eq!(
        loop_.len(),
        next.len(),
        "the outline is {} loops, not one",
        if loop_.len() < next.len() { "several" } else { "one" }
    );
    let enclosed = area(&loop_.iter().map(|&i| v[i]).collect::<Vec<_>>());
    assert!(
        (enclosed - tin).abs() <= 1e-9 * enclosed,
        "the outline encloses {enclosed:.3} m², the triangles {tin:.3} m²"
    );
}

/// Numbers of a BCF viewpoint's `<Tag><X>…</X><Y>…</Y><Z>…</Z></Tag>`.
fn xyz(xml: &str, tag: &str) -> [f64; 3] {
    let t = &xml[xml.find(&format!("<{tag}>")).unwrap_or_else(|| panic!("no <{tag}>"))..];
    ["X", "Y", "Z"].map(|k| {
        let s = &t[t.find(&format!("<{k}>")).unwrap() + 3..];
        s[..s.find('<').unwrap()].parse().unwrap()
    })
}

#[test]
fn findings_and_bcf_viewpoints_are_on_the_planted_defects() {
    let r = runs();
    let truth = json(&r.synth.join("truth.json"));
    let planted = truth["truth"]["defects"].as_array().unwrap();
    assert_eq!(planted.len(), 2);
    let report = json(&r.one.join("inspect/report.json"));
    let findings = report["findings"].as_array().unwrap();
    // The IFC's local frame: world = offset + local (IfcMapConversion with no rotation, scale 1).
    let ifc = std::fs::read_to_string(r.one.join("bridge.ifc")).unwrap();
    let map = ifc.lines().find(|l| l.contains("=IFCMAPCONVERSION(")).expect("a map conversion");
    let args: Vec<f64> = map[map.find('(').unwrap() + 1..map.rfind(')').unwrap()]
        .split(',')
        .skip(2)
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(args[3..], [1.0, 0.0, 1.0], "no rotation, scale 1: {map}");
    let bcf = unzip(&std::fs::read(r.one.join("findings.bcf")).unwrap());
    let cameras: Vec<([f64; 3], [f64; 3])> = bcf
        .iter()
        .filter(|(n, _)| n.ends_with("viewpoint.bcfv"))
        .map(|(_, b)| {
            let x = String::from_utf8(b.clone()).unwrap();
            (xyz(&x, "CameraViewPoint"), xyz(&x, "CameraDirection"))
        })
        .collect();
    assert_eq!(cameras.len(), findings.len(), "one viewpoint per finding");
    for d in planted {
        let c: Vec<f64> = d["centre"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        let area = d["area_m2"].as_f64().unwrap();
        let sign = d["depth_mm"].as_f64().unwrap().signum();
        // Within the planted patch: its radius as a disc.
        let radius = (area / std::f64::consts::PI).sqrt();
        let class = d["element"].as_str().unwrap().split('_').next().unwrap();
        let near = findings.iter().find(|f| {
            let fc: Vec<f64> = f["centre"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
            let dist = ((0..3).map(|k| (fc[k] - c[k]).powi(2)).sum::<f64>()).sqrt();
            f["element"].as_str().unwrap().starts_with(class)
                && f["depth_mm"].as_f64().unwrap().signum() == sign
                && dist <= radius
        });
        assert!(near.is_some(), "no {class} finding of sign {sign} within {radius:.2} m of the planted {d}");
        // Some viewpoint's ray passes through the planted patch (IFC local coordinates).
        let local = [c[0] - args[0], c[1] - args[1], c[2] - args[2]];
        let miss = cameras
            .iter()
            .map(|(eye, dir)| {
                let to = [0, 1, 2].map(|k| local[k] - eye[k]);
                let n = dir.iter().map(|x| x * x).sum::<f64>().sqrt();
                let along = (0..3).map(|k| to[k] * dir[k]).sum::<f64>() / n;
                let off = ((0..3).map(|k| to[k] * to[k]).sum::<f64>() - along * along).max(0.0).sqrt();
                if along > 0.0 { off } else { f64::INFINITY }
            })
            .fold(f64::INFINITY, f64::min);
        assert!(
            miss <= radius,
            "the nearest view ray passes {miss:.2} m from the planted {class} defect (radius {radius:.2} m)"
        );
    }
}
