//! Registration of `asbuilt synth --misregister` stations: recovered poses against the truth.
//!
//! Every station starts from the misregistered pose synth gives it (1–5 cm, 0.01–0.05° off, as a rough
//! GNSS/compass set-up), the reference (station 1) included. Registration is defined only up to the
//! reference's pose (the datum), so results are compared with the truth *in the gauge of the truth*: the
//! recovered network is moved rigidly so that the reference sits at its true pose, then every station
//! must be within 2 mm (scanner position) and 0.005° of its true pose.
//!
//! The survey places sphere targets as `asbuilt synth --misregister` does (railings and tripods under the
//! spans): with them every station, the deck station included, must come back. Without them (surfaces
//! only) the deck station, which shares only railings and lamp posts with the ground stations, is held
//! at its initial pose with a warning, and the ground stations across the bridge end a few millimetres
//! off: their shared surfaces (soffit, pier ends) barely fix the across-bridge direction. Both behaviours
//! are tested.

// Test code: a failed unwrap is a failed test with its message (clippy.toml allows it in #[test]s,
// not in the helpers beside them).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use asbuilt::cloud::{Frame, PointCloud};
use asbuilt::prep::{self, Pose, RegisterOptions};
use asbuilt::synth::{self, Preset, SynthOptions, Synthetic};
use nalgebra::{Matrix3, Vector3};
use std::sync::OnceLock;

fn survey(seed: u64, targets: bool) -> Synthetic {
    let o = SynthOptions {
        preset: Preset::Small,
        misregister: true,
        targets,
        points: Some(150_000),
        seed,
        ..SynthOptions::default()
    };
    synth::generate(&o).expect("synth")
}

/// Seed 3 with targets.
fn shared() -> &'static Synthetic {
    static S: OnceLock<Synthetic> = OnceLock::new();
    S.get_or_init(|| survey(3, true))
}

/// Seed 3 without targets: surfaces only.
fn surfaces_only() -> &'static Synthetic {
    static S: OnceLock<Synthetic> = OnceLock::new();
    S.get_or_init(|| survey(3, false))
}
fn rot(p: &Pose) -> Matrix3<f64> {
    let r = p.rotation;
    Matrix3::new(r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2])
}

/// Rotation angle of a rotation matrix, degrees (clamped: rounding may push the cosine past 1).
fn angle(m: &Matrix3<f64>) -> f64 {
    ((m.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos().to_degrees()
}

/// `a ∘ b` (apply b first).
fn compose(a: &Pose, b: &Pose) -> Pose {
    let r = rot(a) * rot(b);
    let t = rot(a) * Vector3::from(b.translation) + Vector3::from(a.translation);
    Pose { rotation: [0, 1, 2].map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]), translation: [t.x, t.y, t.z] }
}

/// Scanner-position error (mm) and rotation error (degrees) of `got` against `truth`.
fn error(got: &Pose, truth: &Pose) -> (f64, f64) {
    let d = (Vector3::from(got.translation) - Vector3::from(truth.translation)).norm() * 1e3;
    (d, angle(&(rot(got) * rot(truth).transpose())))
}

fn options() -> RegisterOptions {
    RegisterOptions { max_iterations: 40, ..RegisterOptions::default() }
}

fn inverse(p: &Pose) -> Pose {
    let r = rot(p).transpose();
    let t = -(r * Vector3::from(p.translation));
    Pose { rotation: [0, 1, 2].map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]), translation: [t.x, t.y, t.z] }
}

/// Per station (mm, degrees) from the truth after the gauge move that puts the reference on its truth.
fn errors(recovered: &[Pose], s: &Synthetic, reference: usize) -> Vec<(f64, f64)> {
    let gauge = compose(&s.stations[reference].true_pose, &inverse(&recovered[reference]));
    recovered.iter().zip(&s.stations).map(|(got, rec)| error(&compose(&gauge, got), &rec.true_pose)).collect()
}

fn is_deck(s: &Synthetic, k: usize) -> bool {
    s.stations[k].station.kind == "deck"
}

/// Registers from the misregistered poses; checks the ground stations against the truth and that every
/// deck station is either registered as well or held at its initial pose with a warning.
fn register_and_check(s: &Synthetic, deck_too: bool) {
    register_within(s, deck_too, 2.0, 0.005, 1.0);
}

/// As [`register_and_check`] with the tolerance given: every checked station within `mm` and `deg` of the
/// truth and at most `share` of its initial error.
fn register_within(s: &Synthetic, deck_too: bool, tol_mm: f64, tol_deg: f64, share: f64) {
    let initial: Vec<Pose> = s.stations.iter().map(|r| r.pose.clone()).collect();
    let reg = prep::register(s.station_clouds.clone(), initial.clone(), &options()).unwrap();
    let poses: Vec<Pose> = reg.alignment.stations.iter().map(|r| r.pose.clone()).collect();
    let errs = errors(&poses, s, 0);
    let start = errors(&initial, s, 0);
    for (k, ((mm, deg), (mm0, deg0))) in errs.iter().zip(&start).enumerate() {
        eprintln!(
            "seed {} station {} ({}): {mm:.3} mm, {deg:.5}° from truth (initial {mm0:.1} mm, {deg0:.4}°)",
            s.options.seed,
            k + 1,
            s.stations[k].station.kind
        );
    }
    for (k, &(mm, deg)) in errs.iter().enumerate() {
        if deck_too || !is_deck(s, k) {
            let (mm0, deg0) = start[k];
            let ok = k == 0 || (mm < tol_mm && deg < tol_deg && mm <= share * mm0 && deg <= share * deg0);
            assert!(
                ok,
                "seed {} station {}: {mm:.3} mm, {deg:.5}° (initial {mm0:.1} mm, {deg0:.4}°)",
                s.options.seed,
                k + 1
            );
            continue;
        }
        let rep = &reg.alignment.stations[k];
        let held = rep.correction.distance_mm < 1e-6 && rep.correction.rotation_deg < 1e-9;
        let warned = reg.alignment.warnings.iter().any(|w| w.starts_with(&format!("station {}:", k + 1)));
        assert!(
            (mm < 2.0 && deg < 0.005) || (held && warned),
            "deck station {}: {mm:.3} mm off, neither registered nor held with a warning: {rep:?}",
            k + 1
        );
    }
    for r in reg.alignment.stations.iter().filter(|r| !is_deck(s, r.station)) {
        assert!(r.overlap > 0.2 && r.rms_mm < 3.0 && r.rms_mm > 0.0, "{r:?}");
    }
    assert_eq!(reg.cloud.len(), s.station_clouds.iter().map(|c| c.len()).sum::<usize>());
    // The merged cloud sits at projected coordinates with the attributes kept.
    let b = reg.cloud.bounds().unwrap();
    assert!(b.min[1] > 6.5e6 && b.min[0] > 4.9e5, "{b:?}");
    assert!(reg.cloud.label().is_some() && reg.cloud.intensity().is_some() && reg.cloud.scalar("station").is_some());
}

#[test]
fn with_targets_every_station_the_deck_too_comes_back_within_2_mm_and_0_005_degrees() {
    register_and_check(shared(), true);
    for seed in [1, 2] {
        register_and_check(&survey(seed, true), true);
    }
}

/// Cloud to cloud only, what the surfaces alone achieve, as a test that fails on any regression: every
/// ground station within 5 mm and 0.005° of the truth and at most a quarter of its initial error away;
/// the deck station held with a warning.
#[test]
fn without_targets_ground_stations_come_back_to_within_5_mm_and_the_deck_is_held_with_a_warning() {
    let s = surfaces_only();
    assert!(s.station_clouds.iter().all(|c| c.label().unwrap().iter().all(|&l| l != synth::label::TARGET)));
    register_within(s, false, 5.0, 0.005, 0.25);
}

#[test]
fn every_target_a_station_fine_scanned_is_found_within_half_a_millimetre_of_its_centre() {
    let s = shared();
    assert!(s.truth.targets.len() >= 8, "{} targets", s.truth.targets.len());
    for (k, (cloud, rec)) in s.station_clouds.iter().zip(&s.stations).enumerate() {
        let pts: Vec<[f64; 3]> = (0..cloud.len()).map(|i| cloud.world(i)).collect();
        // The files are in the scanner's own frame: the scanner sits at their origin.
        let found = prep::targets::detect(&pts, Some(Vector3::zeros()), prep::register::DEFAULT_TARGET_RADIUS);
        // Targets with returns in this station's file (labelled), to compare the count with.
        let labels = cloud.label().unwrap();
        let seen = s
            .truth
            .targets
            .iter()
            .filter(|t| {
                let c = Vector3::from(t.centre);
                (0..cloud.len())
                    .filter(|&i| labels[i] == synth::label::TARGET)
                    .any(|i| (apply(&rec.true_pose, cloud.world(i)) - c).norm() < 0.1)
            })
            .count();
        assert!(found.len() == seen && seen >= 3, "station {}: {} found, {seen} scanned", k + 1, found.len());
        for f in &found {
            let w = apply(&rec.true_pose, [f.centre.x, f.centre.y, f.centre.z]);
            let err =
                s.truth.targets.iter().map(|t| (w - Vector3::from(t.centre)).norm()).fold(f64::INFINITY, f64::min);
            assert!(
                err < 5e-4 && f.rms < 2e-3 && f.points > 100,
                "station {}: target {f:?} {:.2} mm from the nearest true centre",
                k + 1,
                err * 1e3
            );
        }
    }
}

fn apply(p: &Pose, x: [f64; 3]) -> Vector3<f64> {
    rot(p) * Vector3::from(x) + Vector3::from(p.translation)
}

#[test]
fn stations_at_raw_projected_coordinates_with_identity_poses() {
    // As E57/PTX readers hand them over: already moved by their (rough) poses into E ≈ 5·10⁵, N ≈ 6.6·10⁶.
    // Normals cannot be oriented (no scanner position), the ground stations must still come back.
    let s = shared();
    let frame = Frame::around([500_000.0, 6_600_000.0, 150.0]).unwrap();
    let placed: Vec<Pose> = s.stations.iter().map(|r| r.pose.clone()).collect();
    let world: Vec<PointCloud> =
        s.station_clouds.iter().zip(&placed).map(|(c, p)| prep::register::transformed(c, p, frame).unwrap()).collect();
    assert!(world[1].world(0)[1] > 6.5e6);
    let n = world.len();
    let al = prep::align(&world, &vec![prep::identity(); n], &options()).unwrap();
    // Recovered file → world pose composed with the pose that put the file there: the scanner's pose.
    let poses: Vec<Pose> = al.stations.iter().zip(&placed).map(|(r, p)| compose(&r.pose, p)).collect();
    for (k, (mm, deg)) in errors(&poses, s, 0).into_iter().enumerate().filter(|&(k, _)| !is_deck(s, k)) {
        assert!(mm < 2.0 && deg < 0.005, "station {}: {mm:.3} mm, {deg:.5}°", k + 1);
    }
}
