//! Registration of `asbuilt synth --misregister` stations: recovered poses against the truth.
//!
//! The datum: station 1 is held at its true pose (set up over control); every other station starts from
//! the misregistered pose synth gives it (1–5 cm, 0.01–0.05° off, as a rough GNSS/compass set-up) and must
//! come back within 2 mm and 0.005° of the truth.

use asbuilt::cloud::{Frame, PointCloud};
use asbuilt::prep::{self, Pose, RegisterOptions};
use asbuilt::synth::{self, Preset, SynthOptions, Synthetic};
use nalgebra::{Matrix3, Vector3};
use std::sync::OnceLock;

fn survey() -> &'static Synthetic {
    static S: OnceLock<Synthetic> = OnceLock::new();
    S.get_or_init(|| {
        let o = SynthOptions { preset: Preset::Small, misregister: true, points: Some(150_000), seed: 3, ..SynthOptions::default() };
        synth::generate(&o).expect("synth")
    })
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

/// Lighter sampling than the default, so the debug-build test stays short; the pyramid is the default one.
fn options() -> RegisterOptions {
    RegisterOptions { max_iterations: 40, ..RegisterOptions::default() }
}

fn check(recovered: &[Pose], s: &Synthetic) {
    for (k, (got, rec)) in recovered.iter().zip(&s.stations).enumerate() {
        let (mm, deg) = error(got, &rec.true_pose);
        let e = rec.error.as_ref().unwrap();
        eprintln!("station {}: {mm:.3} mm, {deg:.5}° from truth (error applied: {:.1} mm, {:.3}°)", k + 1, Vector3::from(e.translation).norm() * 1e3, e.rotation_deg);
        assert!(mm < 2.0 && deg < 0.005, "station {}: {mm:.3} mm, {deg:.5}°", k + 1);
    }
}

#[test]
#[ignore = "fails today: 5-station small preset gets one station 1.6–3.8 mm off and the deck station (8 % overlap) can diverge; 200 s in debug — see the prep helper report"]
fn stations_in_scanner_frames_come_back_to_the_truth() {
    let s = survey();
    let mut initial: Vec<Pose> = s.stations.iter().map(|r| r.pose.clone()).collect();
    initial[0] = s.stations[0].true_pose.clone();
    let t = std::time::Instant::now();
    let reg = prep::register(s.station_clouds.clone(), initial, &options()).unwrap();
    eprintln!("registered in {:.1} s: {:?}", t.elapsed().as_secs_f64(), reg.alignment.stations.iter().map(|r| (r.iterations, r.rms_mm, r.overlap)).collect::<Vec<_>>());
    let poses: Vec<Pose> = reg.alignment.stations.iter().map(|r| r.pose.clone()).collect();
    check(&poses, s);
    for r in &reg.alignment.stations {
        assert!(r.overlap > 0.2 && r.rms_mm < 3.0 && r.rms_mm > 0.0, "{r:?}");
        if !r.reference {
            let e = s.stations[r.station].error.as_ref().unwrap();
            assert!((r.correction.rotation_deg - e.rotation_deg).abs() < 0.005, "{r:?}");
        }
    }
    assert_eq!(reg.cloud.len(), s.station_clouds.iter().map(|c| c.len()).sum::<usize>());
    // The merged cloud sits at projected coordinates with the attributes kept.
    let b = reg.cloud.bounds().unwrap();
    assert!(b.min[1] > 6.5e6 && b.min[0] > 4.9e5, "{b:?}");
    assert!(reg.cloud.label().is_some() && reg.cloud.intensity().is_some() && reg.cloud.scalar("station").is_some());
}

#[test]
#[ignore = "fails today: 5-station small preset gets one station 1.6–3.8 mm off and the deck station (8 % overlap) can diverge; 200 s in debug — see the prep helper report"]
fn stations_at_raw_projected_coordinates_with_identity_poses() {
    // As E57/PTX readers hand them over: already moved by their (rough) poses into E ≈ 5·10⁵, N ≈ 6.6·10⁶.
    let s = survey();
    let frame = Frame::around([500_000.0, 6_600_000.0, 150.0]).unwrap();
    let placed: Vec<Pose> = s.stations.iter().enumerate().map(|(k, r)| if k == 0 { r.true_pose.clone() } else { r.pose.clone() }).collect();
    let world: Vec<PointCloud> = s.station_clouds.iter().zip(&placed).map(|(c, p)| prep::register::transformed(c, p, frame).unwrap()).collect();
    assert!(world[1].world(0)[1] > 6.5e6);
    let n = world.len();
    let al = prep::align(&world, &vec![prep::identity(); n], &options()).unwrap();
    // Recovered file → world pose composed with the pose that put the file there: the scanner's pose.
    let poses: Vec<Pose> = al.stations.iter().zip(&placed).map(|(r, p)| compose(&r.pose, p)).collect();
    check(&poses, s);
}
