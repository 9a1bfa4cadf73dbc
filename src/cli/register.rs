//! `asbuilt register`: station scans into one frame, merged.

use super::{Context, ReadFlags, print_json};
use asbuilt::base::atomic;
use asbuilt::cloud::io::{self, WriteOptions};
use asbuilt::prep::{self, Pose, RegisterOptions};
use asbuilt::{Error, Result};
use std::path::{Path, PathBuf};

/// Register station scans into one frame and write the merged cloud.
///
/// Multi-station point-to-plane ICP: PCA normals, Tukey-robust residuals (outliers, vegetation and
/// mixed pixels weigh nothing), a coarse-to-fine voxel pyramid (25 → 4 cm) whose correspondence distance
/// shrinks level by level (only overlapping parts pair up), each station placed against the ones already
/// placed, then all stations refined jointly so errors do not pile up along the chain. Works at raw
/// projected coordinates: all arithmetic is f64 relative to the stations' own centres.
///
/// Initial poses: the files' own (E57 and PTX poses are applied on reading, so those stations are already
/// in one frame: give no --poses), or --poses. ICP refines poses good to a few decimetres and tenths of a
/// degree (a GNSS/compass set-up, targets, a rough manual alignment); it does not search from nothing.
/// The reference station stays where its initial pose puts it: it is the datum.
///
/// Sphere targets: every station's cloud is searched for spheres of --target-radius (145 mm spheres by
/// default); a target two stations saw ties them point to point, with more weight than their surfaces.
/// Survey with shared targets where stations share little surface — a deck station and the ground
/// stations, two sides of a bridge: three shared targets fix a station on their own.
#[derive(clap::Args)]
#[command(after_help = "Examples:\n  \
    asbuilt register st1.e57 st2.e57 st3.e57 --out merged.las\n  \
    asbuilt synth --preset small --misregister --out sm\n  \
    asbuilt register sm/stations/station_*.ply --poses sm/stations.json --out merged.ply --json\n\n\
    Per station it reports the RMS of the point-to-plane residuals against the other stations, the overlap\n\
    (share of its planar samples that found a partner), the sphere targets it shares with other stations\n\
    and found in all, the RMS gap of its target centres to theirs, the ICP iterations and the correction applied\n\
    (translation in mm, rotation in degrees). --json adds the registered poses (file → world).\n\
    The merged cloud keeps every attribute and adds a `station` scalar (PLY; LAS has no extra bytes yet).")]
pub struct Args {
    /// Station scans, one file per station, any supported format.
    #[arg(required = true, num_args = 1.., value_name = "STATION")]
    stations: Vec<PathBuf>,
    /// The merged, registered cloud (.ply .las .laz .xyz).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Initial poses (file coordinates → world), one per station in the order given: the stations.json of
    /// `asbuilt synth` (its `pose` entries; a station whose `frame` is `world` is already registered and starts at
    /// identity), stations whose `pose` is a 4 × 4 row-major matrix (PTX,
    /// CloudCompare, Cyclone), or a JSON list of either form ({"rotation": 3×3 rows, "translation": [E, N, H]}).
    /// Without it every station starts at identity (files already in one frame).
    #[arg(long, value_name = "JSON")]
    poses: Option<PathBuf>,
    /// The station held fixed as the datum, 1-based.
    #[arg(long, default_value_t = 1, value_name = "K")]
    reference: usize,
    /// Voxel size of the finest pyramid level, m (coarser levels: 2.5× and 6.25× of it).
    #[arg(long, default_value_t = 0.04, value_name = "M")]
    voxel: f64,
    /// Farthest correspondence at the coarsest level, m (shrinks with the voxel size).
    #[arg(long, default_value_t = 0.6, value_name = "M")]
    max_distance: f64,
    /// Radius of the sphere targets to find, m.
    #[arg(long, default_value_t = prep::register::DEFAULT_TARGET_RADIUS, value_name = "M")]
    target_radius: f64,
    /// Do not look for sphere targets: surfaces only (cloud to cloud).
    #[arg(long)]
    no_targets: bool,
    #[command(flatten)]
    read: ReadFlags,
    /// Print the per-station report and the poses as JSON on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(serde::Deserialize)]
#[serde(untagged)]
enum PoseFile {
    Synth { stations: Vec<SynthStation> },
    List(Vec<PoseSpec>),
}

#[derive(serde::Deserialize)]
struct SynthStation {
    pose: PoseSpec,
    /// Which frame the station's file is written in: `asbuilt synth` writes registered files (`world`)
    /// unless `--misregister`, and still records each scanner's pose; applying that pose to a file
    /// already in world coordinates would place it twice.
    #[serde(default)]
    frame: StationFrame,
}

#[derive(serde::Deserialize, Default, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum StationFrame {
    /// File coordinates are the scanner's own: the pose maps them to world (`scanner` in other simulators'
    /// station lists).
    #[default]
    #[serde(alias = "scanner")]
    Station,
    /// File coordinates are world coordinates already: the initial pose is identity.
    World,
}

impl SynthStation {
    fn initial_pose(self) -> PoseSpec {
        match self.frame {
            StationFrame::Station => self.pose,
            StationFrame::World => PoseSpec::Parts(prep::identity()),
        }
    }
}

/// A pose as written: asbuilt's {"rotation", "translation"}, or a 4 × 4 row-major homogeneous matrix
/// (file coordinates → world) as PTX headers, CloudCompare and Cyclone give it.
#[derive(serde::Deserialize)]
#[serde(untagged)]
enum PoseSpec {
    Parts(Pose),
    Matrix([[f64; 4]; 4]),
}

impl PoseSpec {
    /// The rigid pose; a matrix whose last row is not (0, 0, 0, 1) is projective, not a pose, and refused
    /// (row-major is asked for: a column-major matrix puts the translation in that row).
    fn pose(self, k: usize) -> std::result::Result<Pose, String> {
        match self {
            PoseSpec::Parts(p) => Ok(p),
            PoseSpec::Matrix(m) => {
                let last = m[3];
                let off = last[0].abs().max(last[1].abs()).max(last[2].abs()).max((last[3] - 1.0).abs());
                if !(off <= 1e-9) {
                    return Err(format!(
                        "pose {}: the last row of a 4 × 4 matrix must be 0 0 0 1 (row-major, file → world), found {:?}",
                        k + 1,
                        last
                    ));
                }
                Ok(Pose {
                    rotation: [0, 1, 2].map(|i| [m[i][0], m[i][1], m[i][2]]),
                    translation: [m[0][3], m[1][3], m[2][3]],
                })
            }
        }
    }
}

pub(crate) fn read_poses(path: &Path, n: usize) -> Result<Vec<Pose>> {
    atomic::protect_input(path);
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, "read", e))?;
    let specs = match serde_json::from_str::<PoseFile>(&text) {
        Ok(PoseFile::Synth { stations }) => stations.into_iter().map(SynthStation::initial_pose).collect::<Vec<_>>(),
        Ok(PoseFile::List(p)) => p,
        Err(e) => {
            return Err(Error::in_file(
                path,
                format!(
                    "not a pose list (rotation + translation, or 4 × 4 row-major matrices) nor stations with a pose: {e}"
                ),
            ));
        }
    };
    let poses = specs
        .into_iter()
        .enumerate()
        .map(|(k, s)| s.pose(k))
        .collect::<std::result::Result<Vec<_>, _>>()
        .map_err(|e| Error::in_file(path, e))?;
    if poses.len() != n {
        return Err(Error::in_file(path, format!("{} poses for {n} stations", poses.len())));
    }
    Ok(poses)
}

/// The pyramid from the finest voxel and the coarsest correspondence distance.
fn options(a: &Args) -> Result<RegisterOptions> {
    if !(a.voxel.is_finite() && a.voxel >= 0.001 && a.max_distance.is_finite() && a.max_distance > a.voxel) {
        return Err(Error::Usage(format!(
            "register: --voxel {} must be ≥ 1 mm and below --max-distance {}",
            a.voxel, a.max_distance
        )));
    }
    let mut o = RegisterOptions::default();
    let (v0, d0) = (o.levels.last().map_or(0.04, |l| l.voxel), o.levels[0].max_distance);
    for l in &mut o.levels {
        l.voxel *= a.voxel / v0;
        l.max_distance *= a.max_distance / d0;
    }
    if !(a.target_radius.is_finite() && a.target_radius >= 0.01 && a.target_radius <= 1.0) {
        return Err(Error::Usage(format!(
            "register: --target-radius {} m is not a sphere target's (0.01–1 m)",
            a.target_radius
        )));
    }
    o.target_radius = (!a.no_targets).then_some(a.target_radius);
    o.reference = a.reference.checked_sub(1).filter(|&r| r < a.stations.len()).ok_or_else(|| {
        Error::Usage(format!("register: --reference {} is not one of the {} stations", a.reference, a.stations.len()))
    })?;
    Ok(o)
}

pub fn run(ctx: &Context, a: Args) -> Result<()> {
    let cfg = ctx.config()?.config;
    let opts = options(&a)?;
    let read = a.read.options(&cfg)?;
    let initial = match &a.poses {
        Some(p) => read_poses(p, a.stations.len())?,
        None => vec![prep::identity(); a.stations.len()],
    };
    let bar = asbuilt::progress::bar(a.stations.len() as u64, "reading stations", false);
    let mut clouds = Vec::new();
    for f in &a.stations {
        atomic::protect_input(f);
        clouds.push(io::read(f, &read)?);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let bar = asbuilt::progress::bar(1, "registering (ICP)", false);
    bar.tick();
    let reg = prep::register(clouds, initial, &opts)?;
    bar.finish_and_clear();
    io::write(&a.out, &reg.cloud, &WriteOptions::default())?;
    for w in &reg.alignment.warnings {
        eprintln!("warning: {w}");
    }
    if a.json {
        return print_json(&reg.alignment);
    }
    println!("station  points     rms mm  overlap  targets  target gap mm  iterations  correction mm  correction °");
    for (s, f) in reg.alignment.stations.iter().zip(&a.stations) {
        println!(
            "{:>3}{} {:>10} {:>9.2} {:>7.1} % {:>4}/{:<3} {:>13} {:>11} {:>14.2} {:>13.4}  {}",
            s.station + 1,
            if s.reference { "*" } else { " " },
            s.points,
            s.rms_mm,
            s.overlap * 100.0,
            s.targets_shared,
            s.targets_found,
            s.target_rms_mm.map_or("-".into(), |r| format!("{r:.2}")),
            s.iterations,
            s.correction.distance_mm,
            s.correction.rotation_deg,
            f.display()
        );
    }
    println!("* reference (datum); {} points written to {}", reg.cloud.len(), a.out.display());
    Ok(())
}
