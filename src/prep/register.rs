//! Multi-station registration: every station into one frame, coarse to fine, with a global refinement.
//!
//! # Frames and numbers
//! A station's cloud comes in its own file frame (the scanner frame for PTX/E57 without applied poses or
//! for `asbuilt synth --misregister`, or already the project frame). Its *pose* maps those coordinates
//! (metres) to the world. All arithmetic runs in `f64` in a common frame whose origin is the reference
//! station's centre rounded to whole metres, on body coordinates relative to each station's own box centre:
//! raw projected coordinates (E ≈ 5·10⁵, N ≈ 6.6·10⁶) never enter a sum of squares or an `f32`.
//!
//! # Datum
//! Point clouds fix only where stations are *relative to each other*. The reference station (the first,
//! unless told otherwise) is held at its initial pose — in practice the station set up over control or
//! resected on targets — and every other pose is solved for. A set-up where every station carries its own
//! GNSS/compass pose to a few centimetres therefore gets a network consistent to the millimetre whose
//! absolute placement is that of the reference station.
//!
//! # Procedure
//! 1. Pyramid per station: voxel centroids at each level's size (finest from the points, coarser from the
//!    finer level), PCA normals (k nearest neighbours) per level, a k-d tree per level. Sphere targets
//!    ([`super::targets`]) are found in every station; the ones two stations saw (grouped by where the
//!    initial poses put them) tie those stations point to point in every ICP iteration below.
//! 2. Placement: the reference first, then repeatedly the unplaced station whose box overlaps the placed
//!    ones most, registered over the coarser levels against the union of the placed stations (they stay
//!    fixed).
//! 3. Global refinement: the finer levels again with every station but the reference free, all pairs
//!    solved jointly ([`super::icp`]), so no station inherits the error of the one placed before it.
//!    Directions of the joint system the overlap does not determine keep their value (warning). A
//!    station whose planar samples find partners in the others less than 20 % of the time at the first
//!    refinement level, and that shares fewer than three targets with them, is put back to its initial
//!    pose and held (warning).
//!
//! # Why targets
//! Surfaces alone do not tie every set-up. The deck stations of the synthetic bridges share only lamp and
//! railing posts with the ground stations: at the *true* poses, the point-to-plane optimum of those
//! matches is 13–17 mm off vertically (mixed pixels and thin rails), and set free they drift by decimetres.
//! Ground stations across the bridge share the soffit and pier ends, which fix the across-bridge
//! direction only through grazing views of rounded corners: on the small preset the optimum lies 7–9 mm
//! from the truth. Shared targets fix both: with them every synthetic station, the deck stations too,
//! comes back within 0.2 mm and 0.001° (dade and small presets, `tests/prep_register.rs`).

use super::Pose;
use super::icp::{self, Iso, Level, Surface, V3};
use crate::cloud::{Frame, PointCloud};
use crate::error::{Error, Result};
use nalgebra::{Point3, Rotation3, Translation3, UnitQuaternion};
use rayon::prelude::*;
use serde::Serialize;

/// Options of [`register`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegisterOptions {
    /// Pyramid levels, coarse to fine.
    pub levels: Vec<Level>,
    /// Neighbours of the PCA normals.
    pub normal_k: usize,
    /// Correspondence sources per ordered pair of stations and level: the pair's overlap, evenly thinned.
    pub pair_samples: usize,
    /// Iterations per level at most.
    pub max_iterations: usize,
    /// How many of the finest levels the global refinement runs again with all stations free.
    pub global_levels: usize,
    /// The station (0-based) held at its initial pose: the datum.
    pub reference: usize,
    /// Radius of the sphere targets to find and tie the stations with, m; `None`: cloud-to-cloud only.
    pub target_radius: Option<f64>,
}

impl Default for RegisterOptions {
    fn default() -> Self {
        RegisterOptions {
            levels: vec![
                // 4 cm at the finest: planes are planes at any density, and a 2 cm level costs 3× the
                // normals for no measurable gain (0.3 mm either way on the dade bench).
                Level { voxel: 0.25, max_distance: 0.6 },
                Level { voxel: 0.1, max_distance: 0.25 },
                Level { voxel: 0.04, max_distance: 0.1 },
            ],
            normal_k: 12,
            pair_samples: 8_000,
            max_iterations: 20,
            global_levels: 2,
            reference: 0,
            target_radius: Some(DEFAULT_TARGET_RADIUS),
        }
    }
}

/// 145 mm spheres, the common size for terrestrial scans up to ~50 m (and `asbuilt synth`'s).
pub const DEFAULT_TARGET_RADIUS: f64 = 0.0725;

/// The rigid correction registration applied to a station: final pose ∘ initial pose⁻¹.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Correction {
    /// Displacement of the station's centre, world axes, mm.
    pub translation_mm: [f64; 3],
    /// Its length, mm.
    pub distance_mm: f64,
    /// Rotation angle, degrees.
    pub rotation_deg: f64,
}

/// What registration did to one station.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StationReport {
    /// 0-based position in the input.
    pub station: usize,
    /// Points of the station scan.
    pub points: usize,
    /// Held fixed as the datum.
    pub reference: bool,
    /// RMS of the inlier point-to-plane residuals against the other stations at the finest level, mm.
    pub rms_mm: f64,
    /// Share of the station's planar finest-level samples that found a correspondence in another station.
    pub overlap: f64,
    /// Correspondences (inliers) at the finest level.
    pub correspondences: usize,
    /// ICP iterations the station was free in, all stages.
    pub iterations: usize,
    /// Sphere targets found in the station, and how many of them another station saw too.
    pub targets_found: usize,
    /// Of [`targets_found`](Self::targets_found), those another station saw too (tie points).
    pub targets_shared: usize,
    /// RMS of the gaps between this station's target centres and the other stations' once registered, mm;
    /// `None` when it shares no target.
    pub target_rms_mm: Option<f64>,
    /// How far registration moved the station from its initial pose.
    pub correction: Correction,
    /// The registered pose: station file coordinates → world.
    pub pose: Pose,
}

/// Registration result without the merged cloud.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Alignment {
    /// One report per station, in input order.
    pub stations: Vec<StationReport>,
    /// Stations too weakly overlapping to move, directions the overlap does not fix, targets seen
    /// twice in one station: each a sentence naming the station.
    pub warnings: Vec<String>,
    /// The options registration ran with.
    pub options: RegisterOptions,
}

/// Registered stations merged into one cloud.
#[derive(Debug, Clone)]
pub struct Registered {
    /// All stations in the world, in input order; scalar `station` holds the 0-based station index.
    pub cloud: PointCloud,
    /// Poses and statistics per station.
    pub alignment: Alignment,
}

/// A station prepared for ICP: where its body coordinates sit in its file frame, and its pyramid.
struct Body {
    /// File-frame coordinates of the body origin (frame origin + box centre), m.
    anchor: V3,
    levels: Vec<Option<Surface>>,
    /// Sphere target centres, body coordinates.
    targets: Vec<V3>,
}

fn body(cloud: &PointCloud, opts: &RegisterOptions) -> Result<Body> {
    // The box from the integer offsets: local(i) = offset × quantum is monotone, so these are exactly the
    // bounds of the f64 points, and the body points' box is theirs shifted.
    let (lo, hi) = quanta_box(cloud.raw());
    let q = |v: i32| v as f64 * crate::cloud::QUANTUM;
    let (lo, hi) = (lo.map(q), hi.map(q));
    let centre: [f64; 3] = [0, 1, 2].map(|k| (lo[k] + hi[k]) / 2.0);
    let pts: Vec<[f64; 3]> = (0..cloud.len())
        .into_par_iter()
        .map(|i| {
            let p = cloud.local(i);
            [0, 1, 2].map(|k| p[k] - centre[k])
        })
        .collect();
    let o = cloud.frame().origin();
    let anchor = V3::new(o[0] + centre[0], o[1] + centre[1], o[2] + centre[2]);
    let body_box = (V3::from([0, 1, 2].map(|k| lo[k] - centre[k])), V3::from([0, 1, 2].map(|k| hi[k] - centre[k])));
    let viewpoint = scanner(body_box, -anchor);
    // Each level's centroids from the finer level's, then all levels' surfaces at once.
    let mut sets: Vec<Vec<[f64; 3]>> = Vec::with_capacity(opts.levels.len());
    for level in opts.levels.iter().rev() {
        let c = super::voxel::centroids(sets.last().map_or(&pts, |f| f), level.voxel)?;
        sets.push(c);
    }
    let mut levels: Vec<Option<Surface>> =
        sets.into_par_iter().map(|c| Surface::build(c, opts.normal_k, viewpoint)).collect();
    levels.reverse();
    let targets = opts
        .target_radius
        .map_or_else(Vec::new, |r| super::targets::detect(&pts, viewpoint, r).into_iter().map(|s| s.centre).collect());
    Ok(Body { anchor, levels, targets })
}

/// The scanner's position in body coordinates, when the file is in the scanner's own frame: its origin
/// (`origin`, body coordinates) then lies among the points, within their box. A file already moved into a
/// project frame has its origin kilometres away and gives `None`: its normals stay unoriented.
fn scanner((lo, hi): (V3, V3), origin: V3) -> Option<V3> {
    (0..3).all(|k| origin[k] >= lo[k] - 1.0 && origin[k] <= hi[k] + 1.0).then_some(origin)
}

/// Per-axis minimum and maximum of integer offsets (zeros for none).
fn quanta_box(raw: &[[i32; 3]]) -> ([i32; 3], [i32; 3]) {
    let first = raw.first().copied().unwrap_or([0; 3]);
    raw.par_iter()
        .fold(|| (first, first), |(lo, hi), p| ([0, 1, 2].map(|k| lo[k].min(p[k])), [0, 1, 2].map(|k| hi[k].max(p[k]))))
        .reduce(
            || (first, first),
            |a, b| ([0, 1, 2].map(|k| a.0[k].min(b.0[k])), [0, 1, 2].map(|k| a.1[k].max(b.1[k]))),
        )
}

/// A pose's rotation as a unit quaternion, re-orthonormalised (poses come from text files).
fn unit_rotation(p: &Pose, what: usize) -> Result<UnitQuaternion<f64>> {
    let m = p.matrix();
    if !m.iter().all(|v| v.is_finite())
        || (m.determinant() - 1.0).abs() > 1e-3
        || !p.translation.iter().all(|v| v.is_finite())
    {
        return Err(Error::Usage(format!(
            "register: the initial pose of station {} is not a rotation and a translation",
            what + 1
        )));
    }
    Ok(UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&m)))
}

/// Initial body → common-frame pose: `world = R (anchor + b) + t`, common = world − origin.
fn to_common(p: &Pose, b: &Body, origin: V3, k: usize) -> Result<Iso> {
    let r = unit_rotation(p, k)?;
    let t = r * b.anchor + V3::from(p.translation) - origin;
    Ok(Iso::from_parts(Translation3::from(t), r))
}

fn to_pose(iso: &Iso, b: &Body, origin: V3) -> Pose {
    let r = iso.rotation.to_rotation_matrix();
    let m = r.matrix();
    let t = iso.translation.vector + origin - r * b.anchor;
    Pose { rotation: [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]]), translation: [t.x, t.y, t.z] }
}

/// Registers the stations and reports per station; poses only, no merged cloud.
///
/// `initial[k]` maps station k's file coordinates to the world (identity when the files are already in a
/// common frame, e.g. E57/PTX whose poses the reader applied). Needs initial poses within roughly half the
/// coarsest level's maximum distance (0.3 m, a few tenths of a degree by default): ICP refines, it does not
/// search.
pub fn align(stations: &[PointCloud], initial: &[Pose], opts: &RegisterOptions) -> Result<Alignment> {
    let n = stations.len();
    if n == 0 || initial.len() != n {
        return Err(Error::Usage(format!("register: {n} stations but {} initial poses", initial.len())));
    }
    if opts.reference >= n || opts.levels.is_empty() {
        return Err(Error::Usage(format!("register: reference station {} of {n}", opts.reference + 1)));
    }
    // Stations in parallel as well as within: each pyramid has sequential parts (boxes, tree builds).
    let bodies: Vec<Body> = stations.par_iter().map(|c| body(c, opts)).collect::<Result<_>>()?;
    let r0 = unit_rotation(&initial[opts.reference], opts.reference)?;
    let world0 = r0 * bodies[opts.reference].anchor + V3::from(initial[opts.reference].translation);
    let origin = V3::from(
        Frame::around([world0.x, world0.y, world0.z])
            .ok_or_else(|| Error::Usage("register: reference pose out of range".into()))?
            .origin(),
    );
    let start: Vec<Iso> = (0..n).map(|k| to_common(&initial[k], &bodies[k], origin, k)).collect::<Result<_>>()?;
    let mut poses = start.clone();
    let mut iterations = vec![0usize; n];
    let mut warnings = Vec::new();
    let empty = Surface::empty()?;
    let level_surfaces =
        |l: usize| -> Vec<&Surface> { bodies.iter().map(|b| b.levels[l].as_ref().unwrap_or(&empty)).collect() };
    let (ties, tie_warnings) = tie_targets(&bodies, &start);
    warnings.extend(tie_warnings);
    let shared: Vec<usize> = (0..n).map(|k| shared_targets(&ties, k)).collect();
    let schedule = |l: usize| icp::Schedule {
        level: opts.levels[l],
        pair_samples: opts.pair_samples,
        max_iterations: opts.max_iterations,
    };

    // Placement: each station against the union of those placed before it, over the coarser levels.
    let coarse = opts.levels.len().saturating_sub(opts.global_levels).max(1);
    let mut placed = vec![false; n];
    placed[opts.reference] = true;
    while let Some(next) = next_station(&bodies, &poses, &placed) {
        let mut active = placed.clone();
        active[next] = true;
        let free: Vec<bool> = (0..n).map(|k| k == next).collect();
        for l in 0..coarse {
            iterations[next] +=
                icp::run_level(&level_surfaces(l), &ties, &mut poses, &active, &free, schedule(l))?.iterations;
        }
        placed[next] = true;
    }
    // Global refinement: all stations but the reference free, the finer levels again, jointly. The
    // directions a station's overlap does not determine keep their initial value and are reported. A
    // station whose planar samples find partners in the others too rarely, both as a share of its own and
    // beside a typical station (a deck station sharing only lamp posts with the ground stations), and
    // that shares fewer than three targets with them is not trusted to move at all: it goes back to its
    // initial pose, held, and the refinement runs again without it.
    let mut free: Vec<bool> = (0..n).map(|k| k != opts.reference).collect();
    let mut last = None;
    let first = opts.levels.len().saturating_sub(opts.global_levels.max(1));
    let mut l = first;
    while l < opts.levels.len() {
        let before = poses.clone();
        let run = icp::run_level(&level_surfaces(l), &ties, &mut poses, &vec![true; n], &free, schedule(l))?;
        for (k, it) in iterations.iter_mut().enumerate() {
            if free[k] {
                *it += run.iterations;
            }
        }
        // Weak stations are found at the first global level; they go back to their initial pose and the
        // level runs again from where it started without them moving. Three shared targets fix a station
        // whatever its surfaces overlap.
        let typical = typical_partners(&run.fits);
        let weak: Vec<usize> = (0..n)
            .filter(|&k| free[k] && shared[k] < 3 && run.fits.get(k).is_some_and(|f| weak_overlap(f, typical)))
            .collect();
        if l == first && !weak.is_empty() {
            for &k in &weak {
                free[k] = false;
                warnings.push(format!(
                    "station {}: only {:.1} % of its planar samples ({}, against {typical:.0} for a typical station) overlap the other stations, too little to register it; kept at its initial pose",
                    k + 1,
                    run.fits[k].overlap() * 100.0,
                    run.fits[k].matched
                ));
            }
            poses = (0..n).map(|k| if free[k] || k == opts.reference { before[k] } else { start[k] }).collect();
            continue;
        }
        last = Some(run);
        l += 1;
    }
    let (fits, held) = last.map_or_else(|| (Vec::new(), Vec::new()), |r| (r.fits, r.degenerate));
    warnings.extend(degeneracy_warnings(&held));
    let reports = (0..n)
        .map(|k| {
            let fit = fits.get(k).cloned().unwrap_or_default();
            if fit.overlap() < 0.05 && shared[k] < 3 {
                warnings.push(format!(
                    "station {}: only {:.1} % of its planar samples overlap another station; its pose is uncertain",
                    k + 1,
                    fit.overlap() * 100.0
                ));
            }
            let d = poses[k].translation.vector - start[k].translation.vector;
            StationReport {
                station: k,
                points: stations[k].len(),
                reference: k == opts.reference,
                rms_mm: fit.rms() * 1e3,
                overlap: fit.overlap(),
                correspondences: fit.inliers,
                iterations: iterations[k],
                targets_found: bodies[k].targets.len(),
                targets_shared: shared[k],
                target_rms_mm: tie_rms(&ties, &poses, k).map(|r| r * 1e3),
                correction: Correction {
                    translation_mm: [d.x * 1e3, d.y * 1e3, d.z * 1e3],
                    distance_mm: d.norm() * 1e3,
                    rotation_deg: poses[k].rotation.angle_to(&start[k].rotation).to_degrees(),
                },
                pose: to_pose(&poses[k], &bodies[k], origin),
            }
        })
        .collect();
    Ok(Alignment { stations: reports, warnings, options: opts.clone() })
}

/// Targets of different stations closer than this once placed by the initial poses are the same target:
/// well above the initial poses' error (centimetres), well below the spacing of targets (metres).
const SAME_TARGET: f64 = 0.5;

/// The targets every station saw, grouped across stations by where the initial poses put them, as ties:
/// every pair of stations that saw a target. A group with two centres from one station (two targets
/// closer than [`SAME_TARGET`], or a pose too far off) is ambiguous and left out with a warning.
fn tie_targets(bodies: &[Body], start: &[Iso]) -> (Vec<icp::Tie>, Vec<String>) {
    let seen: Vec<(usize, V3, V3)> = bodies
        .iter()
        .enumerate()
        .flat_map(|(k, b)| b.targets.iter().map(move |t| (k, *t, (start[k] * Point3::from(*t)).coords)))
        .collect();
    // Union–find over all detections, linking those of different stations within SAME_TARGET.
    let mut sets = crate::base::sets::Sets::new(seen.len());
    for i in 0..seen.len() {
        for j in i + 1..seen.len() {
            if seen[i].0 != seen[j].0 && (seen[i].2 - seen[j].2).norm() < SAME_TARGET {
                sets.join(i as u32, j as u32);
            }
        }
    }
    let mut groups: std::collections::BTreeMap<u32, Vec<usize>> = Default::default();
    for i in 0..seen.len() {
        groups.entry(sets.root(i as u32)).or_default().push(i);
    }
    let (mut ties, mut warnings) = (Vec::new(), Vec::new());
    for members in groups.values().filter(|m| m.len() > 1) {
        let mut stations: Vec<usize> = members.iter().map(|&i| seen[i].0).collect();
        stations.sort();
        if stations.windows(2).any(|w| w[0] == w[1]) {
            let c = seen[members[0]].2;
            warnings.push(format!(
                "a target near ({:.1}, {:.1}, {:.1}) m from the reference appears twice in one station; not used",
                c.x, c.y, c.z
            ));
            continue;
        }
        let weight = 2.0 / members.len() as f64;
        for (x, &i) in members.iter().enumerate() {
            for &j in &members[x + 1..] {
                ties.push(icp::Tie { a: seen[i].0, b: seen[j].0, in_a: seen[i].1, in_b: seen[j].1, weight });
            }
        }
    }
    (ties, warnings)
}

/// How many distinct targets station `k` shares with the others.
fn shared_targets(ties: &[icp::Tie], k: usize) -> usize {
    let mut mine: Vec<[u64; 3]> = ties
        .iter()
        .filter_map(|t| {
            if t.a == k {
                Some(t.in_a)
            } else if t.b == k {
                Some(t.in_b)
            } else {
                None
            }
        })
        .map(|v| [v.x, v.y, v.z].map(f64::to_bits))
        .collect();
    mine.sort();
    mine.dedup();
    mine.len()
}

/// RMS of the gaps of station `k`'s ties at `poses`, m; `None` without ties.
fn tie_rms(ties: &[icp::Tie], poses: &[Iso], k: usize) -> Option<f64> {
    let gaps: Vec<f64> =
        ties.iter().filter(|t| t.a == k || t.b == k).map(|t| icp::tie_gap(t, poses).norm_squared()).collect();
    (!gaps.is_empty()).then(|| (gaps.iter().sum::<f64>() / gaps.len() as f64).sqrt())
}

/// Share of a station's planar samples that must find partners in the other stations for it to be moved;
/// well-overlapping ground stations reach 0.6–0.7 on the synthetic scans, deck stations 0.01–0.07.
const MIN_OVERLAP: f64 = 0.2;
/// Or the share of a typical station's partners ([`typical_partners`]) it must find. An uncropped
/// full-dome station's samples are mostly far valley that no other station sees at that spacing: on the
/// foreign scans the ground stations matched 13–48 % of theirs; the one at 13 % (11 k samples) was held
/// at its rough pose for that share and stood 44 mm off. The deck stations there found 0.06–0.13 of a
/// typical station's partners.
const MIN_PARTNERS: f64 = 0.25;

/// The median count of planar samples with partners over the stations of a level.
fn typical_partners(fits: &[icp::Fit]) -> f64 {
    let mut m: Vec<f64> = fits.iter().map(|f| f.matched as f64).collect();
    if m.is_empty() { 0.0 } else { crate::base::robust::median(&mut m) }
}

/// Whether a station's overlap is too weak to move it: both a small share of its own samples and few
/// partners beside a typical station's.
fn weak_overlap(fit: &icp::Fit, typical: f64) -> bool {
    fit.overlap() < MIN_OVERLAP && (fit.matched as f64) < MIN_PARTNERS * typical
}

/// One warning per station taking part in a direction the overlap does not determine: which way (world
/// axes), how well the overlap would fix it, and that it kept its initial value.
fn degeneracy_warnings(held: &[icp::Degenerate]) -> Vec<String> {
    let mut out = Vec::new();
    for d in held {
        for (k, w, v) in d.parts.iter().filter(|(_, w, v)| w.norm_squared() + v.norm_squared() > 0.1) {
            let (what, axis) = if v.norm() >= w.norm() {
                ("translation along", v.normalize())
            } else {
                ("rotation about", w.normalize())
            };
            let std = if d.std.is_finite() { format!("±{:.0} mm", d.std * 1e3) } else { "nothing".into() };
            out.push(format!(
                "station {}: its overlap does not determine the {what} ({:.2}, {:.2}, {:.2}) (it would fix it to {std}); kept at the initial pose in that direction",
                k + 1,
                axis.x,
                axis.y,
                axis.z
            ));
        }
    }
    out
}

/// The unplaced station whose world box overlaps the placed stations' boxes most (ties: lowest index).
fn next_station(bodies: &[Body], poses: &[Iso], placed: &[bool]) -> Option<usize> {
    let boxes: Vec<Option<(V3, V3)>> = bodies
        .iter()
        .zip(poses)
        .map(|(b, p)| {
            let s = b.levels.iter().flatten().last()?;
            let w: Vec<V3> = s.points.iter().map(|q| (p * Point3::from(*q)).coords).collect();
            let lo = w.iter().fold(V3::repeat(f64::INFINITY), |m, v| m.inf(v));
            let hi = w.iter().fold(V3::repeat(f64::NEG_INFINITY), |m, v| m.sup(v));
            Some((lo, hi))
        })
        .collect();
    let overlap = |a: &(V3, V3), b: &(V3, V3)| {
        (0..3).map(|k| (a.1[k].min(b.1[k]) - a.0[k].max(b.0[k])).max(0.0)).product::<f64>()
    };
    (0..bodies.len())
        .filter(|&k| !placed[k])
        .map(|k| {
            let v = boxes[k].as_ref().map_or(0.0, |bk| {
                (0..bodies.len())
                    .filter(|&j| placed[j])
                    .filter_map(|j| boxes[j].as_ref())
                    .map(|bj| overlap(bk, bj))
                    .sum()
            });
            (k, v)
        })
        .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
        .map(|(k, _)| k)
}

/// Registers the stations and merges them into one world cloud (attributes kept, scalar `station` added).
pub fn register(stations: Vec<PointCloud>, initial: Vec<Pose>, opts: &RegisterOptions) -> Result<Registered> {
    let alignment = align(&stations, &initial, opts)?;
    let r0 = &alignment.stations[opts.reference].pose;
    let c0 = stations[opts.reference].bounds().map_or([0.0; 3], |b| [0, 1, 2].map(|k| (b.min[k] + b.max[k]) / 2.0));
    let frame = Frame::around(r0.apply(c0)).ok_or_else(|| Error::Usage("register: result out of range".into()))?;
    let mut merged = PointCloud::empty(frame);
    for (k, (cloud, rep)) in stations.iter().zip(&alignment.stations).enumerate() {
        let mut moved = transformed(cloud, &rep.pose, frame).ok_or_else(|| {
            Error::Usage(format!("register: station {} lands beyond the ±21 km reach of the merged frame", k + 1))
        })?;
        moved.set_scalar("station", vec![k as f32; moved.len()]);
        merged.append(&moved).map_err(|_| Error::Usage(format!("register: station {} out of reach", k + 1)))?;
    }
    Ok(Registered { cloud: merged, alignment })
}

/// `cloud` moved by `pose` into `frame`, attributes kept. The pose is applied to coordinates relative to
/// the cloud's own origin and the result re-based on `frame` in f64 of small numbers, then rounded to the
/// 10 µm quantum.
pub fn transformed(cloud: &PointCloud, pose: &Pose, frame: Frame) -> Option<PointCloud> {
    let r = pose.matrix();
    let o = V3::from(cloud.frame().origin());
    let shift = r * o + V3::from(pose.translation) - V3::from(frame.origin());
    let xyz: Option<Vec<[i32; 3]>> = (0..cloud.len())
        .into_par_iter()
        .map(|i| {
            let w = r * V3::from(cloud.local(i)) + shift;
            let q = |v: f64| {
                let x = (v * crate::cloud::QUANTA_PER_METRE as f64).round();
                (x.abs() < i32::MAX as f64).then_some(x as i32)
            };
            Some([q(w.x)?, q(w.y)?, q(w.z)?])
        })
        .collect();
    Some(cloud.with_coordinates(frame, xyz?))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fit(matched: usize, samples: usize) -> icp::Fit {
        icp::Fit { matched, samples, ..Default::default() }
    }

    #[test]
    fn a_full_dome_station_with_a_typical_overlap_is_not_weak_for_its_small_share() {
        // Foreign p2's first global level: the ground stations match 16–29 k of 53–96 k samples, one of
        // them only 11 k of 85 k (13 %); the two deck stations 2.6 k of 70 k.
        let ground = [(16179, 53038), (22073, 55022), (11309, 84713), (26363, 65060), (28608, 60164), (20053, 95512)];
        let deck = [(2649, 71652), (2651, 68144)];
        let fits: Vec<icp::Fit> = ground.into_iter().chain(deck).map(|(m, s)| fit(m, s)).collect();
        let typical = typical_partners(&fits);
        let weak: Vec<usize> = (0..fits.len()).filter(|&k| weak_overlap(&fits[k], typical)).collect();
        assert_eq!(weak, vec![6, 7], "typical {typical}");
        // A station whose share is large is never weak, however few its samples.
        assert!(!weak_overlap(&fit(300, 1000), typical));
    }
}
