//! Automatic segmentation measured on `asbuilt synth` truth labels (small preset, several seeds, bearings,
//! outliers), and the segmented folder fed to `asbuilt fit`.

// Test code: a failed unwrap is a failed test with its message (clippy.toml allows it in #[test]s,
// not in the helpers beside them).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use asbuilt::PointCloud;
use asbuilt::segment::{self, SegmentOptions, truth};
use asbuilt::synth::{self, Preset, SynthOptions};

use crate::common;
use common::scratch;

/// The scan with its labels taken away, and the truth labels.
fn scene(opts: SynthOptions) -> (PointCloud, Vec<u8>, usize) {
    let s = synth::generate(&SynthOptions { preset: Preset::Small, ..opts }).expect("small preset");
    let truth = s.merged.label().expect("truth labels").to_vec();
    let mut cloud = s.merged.clone();
    cloud.set_label(vec![0; cloud.len()]);
    (cloud, truth, s.params.piers.len())
}

fn check(opts: SynthOptions) {
    let what = format!("seed {} azimuth {} outliers {}", opts.seed, opts.azimuth_deg, opts.outliers);
    let (cloud, truth_labels, piers) = scene(opts);
    let seg = segment::segment(&cloud, &SegmentOptions::default()).expect("segments");
    let scores = truth::compare(&truth_labels, &seg.labels);
    eprintln!("{what}\n{}", truth::table(&scores));
    assert_eq!(seg.report.piers.len(), piers, "{what}: piers found");
    assert_eq!(seg.report.footings.len(), 1, "{what}: footings found");
    for s in &scores {
        let need = match s.class.as_str() {
            "girder" => 0.98,
            c if c.starts_with("pier_") => 0.98,
            "foundation" | "terrain" => 0.95,
            other => panic!("unexpected class {other}"),
        };
        assert!(
            s.precision >= need && s.recall >= need,
            "{what}: {} precision {:.4} recall {:.4} (need {need})",
            s.class,
            s.precision,
            s.recall
        );
    }
    // The input's labels are never read: segmenting the labelled scan gives the same answer.
    let mut labelled = cloud.clone();
    labelled.set_label(truth_labels);
    let again = segment::segment(&labelled, &SegmentOptions::default()).unwrap();
    assert!(again.labels == seg.labels, "{what}: labels of the input changed the result");
}

#[test]
fn small_preset_seed_1_meets_the_accuracy_targets() {
    check(SynthOptions { seed: 1, ..SynthOptions::default() });
}

#[test]
fn other_bearing_with_outliers_meets_the_accuracy_targets() {
    check(SynthOptions { seed: 2, azimuth_deg: 137.0, outliers: 0.01, ..SynthOptions::default() });
}

#[test]
fn third_seed_and_bearing_meet_the_accuracy_targets() {
    check(SynthOptions {
        seed: 3,
        azimuth_deg: 291.5,
        origin_e: 612_345.0,
        origin_n: 6_512_345.0,
        ..SynthOptions::default()
    });
}

#[test]
fn segment_cli_folder_fits_with_the_right_pier_count() {
    let d = scratch("segment", "cli");
    let s = synth::generate(&SynthOptions { preset: Preset::Small, seed: 4, ..SynthOptions::default() }).unwrap();
    asbuilt::cloud::io::write(&d.join("scan.las"), &s.merged, &Default::default()).unwrap();

    let o = crate::common::command()
        .args(["--quiet", "segment", "scan.las", "--out", "seg", "--json", "--truth-labels"])
        .current_dir(&d)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["report"]["piers"].as_array().unwrap().len(), 2);
    for row in v["truth"].as_array().unwrap() {
        assert!(row["recall"].as_f64().unwrap() >= 0.95, "{row}");
    }
    for f in ["girder.ply", "pier_1.ply", "pier_2.ply", "foundation.ply", "terrain.ply", "labelled.las", "segment.json"]
    {
        assert!(d.join("seg").join(f).is_file(), "{f} written");
    }
    // The labelled cloud carries the segmentation's codes for every input point.
    let labelled = asbuilt::cloud::io::read(&d.join("seg/labelled.las"), &Default::default()).unwrap();
    assert_eq!(labelled.len(), s.merged.len());
    assert!(labelled.label().unwrap().iter().any(|&c| c == segment::code::pier(2)));
    let o = crate::common::command()
        .args(["--quiet", "fit", "--segmented", "seg", "--out", "elements.json"])
        .current_dir(&d)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let set: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("elements.json")).unwrap()).unwrap();
    let ids: Vec<&str> = set["elements"].as_array().unwrap().iter().map(|e| e["id"].as_str().unwrap()).collect();
    assert_eq!(ids.iter().filter(|i| i.starts_with("pier_")).count(), 2, "{ids:?}");
    assert!(ids.iter().any(|i| i.starts_with("footing_")) && ids.iter().any(|i| i.starts_with("terrain_")), "{ids:?}");
    // Same input, same files, whatever the thread count: every file of the folder, byte for byte (the
    // first run above used the default pool; this one a single thread).
    let o = crate::common::bin()
        .args(["segment", "scan.las", "--out", "seg2", "--json", "--truth-labels"])
        .current_dir(&d)
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", crate::common::stderr(&o));
    let names = |dir: &str| {
        let mut v: Vec<String> =
            std::fs::read_dir(d.join(dir)).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into()).collect();
        v.sort();
        v
    };
    assert_eq!(names("seg"), names("seg2"));
    assert!(names("seg").len() >= 7, "{:?}", names("seg"));
    for f in names("seg") {
        let (a, b) = (std::fs::read(d.join("seg").join(&f)).unwrap(), std::fs::read(d.join("seg2").join(&f)).unwrap());
        assert!(!a.is_empty() && a == b, "{f} differs between the two runs");
    }
}

#[test]
fn bare_ground_and_empty_clouds_give_warnings_not_panics() {
    let pts: Vec<[f64; 3]> = (0..10_000)
        .map(|k| {
            [500_000.0 + (k % 100) as f64 * 0.2, 6_600_000.0 + (k / 100) as f64 * 0.2, 150.0 + 0.01 * (k % 100) as f64]
        })
        .collect();
    let flat = PointCloud::from_world(&pts).unwrap();
    let seg = segment::segment(&flat, &SegmentOptions::default()).unwrap();
    assert!(seg.labels.iter().all(|&c| c == segment::code::TERRAIN));
    assert!(!seg.report.warnings.is_empty());
    let empty = PointCloud::from_world(&[]).unwrap();
    assert!(
        segment::segment(&empty, &SegmentOptions::default())
            .unwrap()
            .report
            .warnings
            .iter()
            .any(|w| w.contains("empty"))
    );
    let bad = SegmentOptions { cell: 0.0, ..SegmentOptions::default() };
    assert!(segment::segment(&flat, &bad).unwrap_err().to_string().contains("segment.cell"));
}

/// The foreign scans beside the crate (`../shared/foreign-scans`), when they are there (CI copies them);
/// `ASBUILT_FOREIGN_SCANS` names the folder for a checkout that sits elsewhere (a git worktree).
fn foreign(case: &str) -> Option<std::path::PathBuf> {
    let root = std::env::var_os("ASBUILT_FOREIGN_SCANS")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/foreign-scans"));
    let d = root.join(case);
    if d.join("merged.laz").is_file() && d.join("segmented").is_dir() {
        Some(d)
    } else {
        eprintln!("skipped: {} is absent (the foreign scans sit in ../shared beside the crate)", d.display());
        None
    }
}

/// A point's world position at the files' 0.1 mm resolution: the key matching hand clouds to the merged scan.
fn key(c: &PointCloud, i: usize) -> [i64; 3] {
    c.world(i).map(|v| (v * 1e4).round() as i64)
}

/// The hand clouds of a foreign case's piers and footing.
const HAND_PIERS_AND_FOOTING: [&str; 7] = ["pier_1", "pier_2", "pier_3", "pier_4", "pier_5", "pier_6", "foundation"];

/// Each hand cloud of `names` paired with the segmented element holding most of its points (each element
/// paired once), matched point by point: (hand name, element, precision, recall), printed as it goes.
fn hand_scores(
    dir: &std::path::Path,
    cloud: &PointCloud,
    seg: &segment::Segmentation,
    names: &[&str],
) -> Vec<(String, String, f64, f64)> {
    // Only points segmentation did not give the girder need looking up: a hand pier or footing point
    // missing from the map was taken for the girder, which is no share of any pier or the footing.
    let row: std::collections::HashMap<[i64; 3], usize> = (0..cloud.len())
        .filter(|&i| !matches!(seg.labels[i], segment::code::GIRDER | segment::code::RAILING | segment::code::LAMP))
        .map(|i| (key(cloud, i), i))
        .collect();
    let element = |c: u8| -> Option<String> {
        use segment::code;
        match c {
            code::GIRDER | code::RAILING | code::LAMP => Some("girder".into()),
            code::FOUNDATION => Some("foundation".into()),
            c => code::pier_of(c).map(|k| format!("pier_{k}")),
        }
    };
    let mut found: std::collections::BTreeMap<String, usize> = std::collections::BTreeMap::new();
    for &l in &seg.labels {
        if let Some(e) = element(l) {
            *found.entry(e).or_default() += 1;
        }
    }
    let mut paired = std::collections::BTreeSet::new();
    let mut scores = Vec::new();
    for &name in names {
        let hand = asbuilt::cloud::io::read(&dir.join("segmented").join(format!("{name}.laz")), &Default::default())
            .expect("hand cloud");
        let mut shared: std::collections::BTreeMap<String, usize> = std::collections::BTreeMap::new();
        for i in 0..hand.len() {
            if let Some(e) = row
                .get(&key(&hand, i))
                .and_then(|&r| element(seg.labels[r]))
                .filter(|e| e.split('_').next() == name.split('_').next())
            {
                *shared.entry(e).or_default() += 1;
            }
        }
        let (best, n) = shared
            .into_iter()
            .max_by_key(|&(_, n)| n)
            .unwrap_or_else(|| panic!("{name}: no segmented element holds its points"));
        assert!(paired.insert(best.clone()), "{name}: {best} already stands for another hand element");
        let (precision, recall) = (n as f64 / found[&best] as f64, n as f64 / hand.len() as f64);
        eprintln!("{name:<10} → {best:<10} precision {:6.2} %  recall {:6.2} %", 100.0 * precision, 100.0 * recall);
        scores.push((name.to_string(), best, precision, recall));
    }
    scores
}

/// A two-span case's merged scan, segmented: six piers and one footing found, each matched to its hand
/// cloud with precision ≥ 97 % and recall ≥ 75 %. The hand clouds keep the vegetation touching a pier or
/// the footing (up to 11 % of a pier's points), which segmentation separates on purpose, so recall is held
/// to what the structure alone gives; precision is not diluted that way.
fn six_piers_on_one_footing(dir: &std::path::Path) -> (PointCloud, segment::Segmentation) {
    let cloud = asbuilt::cloud::io::read(&dir.join("merged.laz"), &Default::default()).expect("merged.laz");
    let seg = segment::segment(&cloud, &SegmentOptions::default()).expect("segments");
    let sizes: Vec<usize> = seg.report.piers.iter().map(|p| p.points).collect();
    assert_eq!(sizes.len(), 6, "piers found: {sizes:?}");
    assert_eq!(seg.report.footings.len(), 1, "footings found");
    for (name, _, precision, recall) in hand_scores(dir, &cloud, &seg, &HAND_PIERS_AND_FOOTING) {
        assert!(precision >= 0.97 && recall >= 0.75, "{name}: precision {precision:.4} recall {recall:.4}");
    }
    (cloud, seg)
}

/// p1 of the foreign scans (an independent simulator: twin flared mid walls on a cylindrical footing, end
/// piers in bushes, full-dome stations merged and cropped): segmentation finds the six piers and the
/// footing, and each is scored against the surveyor's hand segmentation, matched point by point
/// ([`six_piers_on_one_footing`]). Measured: piers precision ≥ 99.7 %, recall 88–97 %, foundation
/// 100 / 76.5 % (girder, by scripts/score_segment.py: 100.0 / 99.7 %).
#[test]
fn foreign_p1_finds_six_piers_and_the_footing_matching_the_hand_segmentation() {
    let Some(dir) = foreign("p1") else { return };
    let t = std::time::Instant::now();
    let (cloud, seg) = six_piers_on_one_footing(&dir);
    // Each pier's reach against the truth's faces, both ways:
    // - along the girder (its thickness; these are walls across the bridge). An end pier's outer half stands
    //   beyond the girder's footprint (the deck end over it is seen from nowhere), and seeds cut at the
    //   footprint left pier_5 and pier_6 0.55 and 0.9 m short of their outer faces;
    // - across it (its width, the flared walls' widest at the top): the walls flare within the seed band,
    //   and taking the band against the seed's outline left their end faces 0.1–1.1 m out as noise (wall
    //   widths 10.6 m for 11.8 m).
    // A face seen at grazing incidence holds few points, so the third point from either end counts, not a
    // percentile; within the tracking margin (0.15 m). The hand clouds cannot judge this: they keep the
    // bushes beside the piers.
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("truth.json")).expect("truth.json")).expect("JSON");
    let num = |v: &serde_json::Value| v.as_f64().expect("a number");
    let (x0, y0) = (num(&truth["frame"]["X0"]), num(&truth["frame"]["Y0"]));
    let axis = [num(&truth["frame"]["axis_direction_xy"][0]), num(&truth["frame"]["axis_direction_xy"][1])];
    for p in seg.report.piers.iter() {
        let t = truth["piers"]
            .as_array()
            .expect("piers")
            .iter()
            .min_by(|a, b| {
                let gap = |t: &serde_json::Value| {
                    (num(&t["centre_xy"][0]) - p.centre[0]).hypot(num(&t["centre_xy"][1]) - p.centre[1])
                };
                gap(a).total_cmp(&gap(b))
            })
            .expect("a truth pier");
        let code = segment::code::pier(p.index);
        let extent = |d: [f64; 2], centre: f64| {
            let mut u: Vec<f64> = (0..cloud.len())
                .filter(|&i| seg.labels[i] == code)
                .map(|i| {
                    let w = cloud.world(i);
                    (w[0] - x0) * d[0] + (w[1] - y0) * d[1] - centre
                })
                .collect();
            u.sort_by(f64::total_cmp);
            [u[2], u[u.len() - 3]]
        };
        let side = [num(&t["long_side_direction_xy"][0]), num(&t["long_side_direction_xy"][1])];
        let c = [num(&t["centre_xy"][0]) - x0, num(&t["centre_xy"][1]) - y0];
        let at = |d: [f64; 2]| c[0] * d[0] + c[1] * d[1];
        let width = num(&t["width_bottom"]).max(num(&t["width_top"]));
        for (what, d, size) in [("thickness", axis, num(&t["thickness_along_axis"])), ("width", side, width)] {
            let e = extent(d, at(d));
            eprintln!("pier_{} ({}) {what}: {:.3}..{:.3} m, truth ±{:.3}", p.index, t["name"], e[0], e[1], size / 2.0);
            assert!(
                (e[0] + size / 2.0).abs() <= 0.15 && (e[1] - size / 2.0).abs() <= 0.15,
                "pier_{} ({}) {what}: {e:?} m from its centre, truth faces at ±{:.3} m",
                p.index,
                t["name"],
                size / 2.0
            );
        }
    }
    // The girder's webs and bottom slab over the end piers: the soffit raster leaves the cells round a pier
    // out and fills them across the axis; blended towards the cantilevers' undersides it cut the webs off
    // the girder as noise. Counted within 1 m of each end, below the cantilever underside, against the
    // hand cloud: 9 % and 15 % before, 28 % with the lower side taken, 85 % and 69 % since the gap also
    // takes the lowest value along the axis (the slab seen in the span beside the pier).
    let girder = asbuilt::cloud::io::read(&dir.join("segmented").join("girder.laz"), &Default::default())
        .expect("hand girder cloud");
    let slices = truth["girder"]["slices"].as_array().expect("girder slices");
    let half_length = num(&truth["girder"]["length"]) / 2.0;
    for (end, slice) in [(-1.0, slices.first()), (1.0, slices.last())] {
        let slice = slice.expect("a slice");
        let underside = num(&slice["points"][1][2]).min(num(&slice["points"][7][2]));
        let near_end =
            |w: [f64; 3]| end * ((w[0] - x0) * axis[0] + (w[1] - y0) * axis[1]) > half_length - 1.0 && w[2] < underside;
        let hand = (0..girder.len()).filter(|&i| near_end(girder.world(i))).count();
        let mine =
            (0..cloud.len()).filter(|&i| seg.labels[i] == segment::code::GIRDER && near_end(cloud.world(i))).count();
        eprintln!("girder end {end:+}: {mine} web and soffit points within 1 m of the end, hand {hand}");
        assert!(
            hand > 100 && mine as f64 >= 0.6 * hand as f64,
            "girder end {end:+}: {mine} of the hand cloud's {hand}"
        );
    }
    eprintln!("p1 scored in {:.1} s", t.elapsed().as_secs_f64());
}

/// p2 of the foreign scans (scanner-frame stations with rough poses, registered and merged): its twin mid
/// walls are seen only along their narrow ends at mid-height, so one of them came out as two piers. Its
/// ends join through the columns its long faces return (`pier::join_fragments`). Measured: piers precision
/// ≥ 99.9 %, recall 88–99 %; foundation 99.97 / 89.3 %.
#[test]
fn foreign_p2_keeps_each_twin_wall_whole() {
    let Some(dir) = foreign("p2") else { return };
    six_piers_on_one_footing(&dir);
}

/// p4 of the foreign scans, at a quarter of p1's density: over the end piers the girder is seen only along
/// the cantilevers' edges, so its footprint ended in two prongs and all four end piers stood outside it,
/// dropped as unanchored (4 of 6 piers found, the walls' halves). Spanned across its stations, the footprint
/// holds them. The twin walls' faces return a point or two per square metre there, which the fixed voxel
/// count took for strays (29 % and a third of the walls' returns), and one wall came out as two halves;
/// judged against their own neighbourhood (`noise::on_sparse_surface`) they stay whole, and the footing
/// gets its top back (`drop_feet_off_footings`). Measured: piers precision ≥ 99.9 %, recall 81.6–93.8 %;
/// foundation 99.8 / 92.5 % (before: end piers 71–82 % recall, foundation 83 %, walls not scored).
#[test]
fn foreign_p4_at_a_quarter_density_finds_six_piers_and_the_footing() {
    let Some(dir) = foreign("p4") else { return };
    six_piers_on_one_footing(&dir);
}
