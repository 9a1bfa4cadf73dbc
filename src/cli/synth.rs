//! `asbuilt synth`: a synthetic laser scan of a box-girder bridge with known truth.

use asbuilt::synth::{self, LayoutChoice, Preset, SynthOptions};
use asbuilt::{Error, Result};
use serde::Serialize;
use std::path::PathBuf;

/// Simulate terrestrial laser scans of a parametric box-girder bridge, with ground truth.
///
/// Stations on the ground and the deck scan a regular azimuth/elevation grid with first-return occlusion,
/// range noise (1.2 mm + 10 ppm), mixed pixels at depth jumps and clutter (railings, lamp posts,
/// vegetation, a vehicle). Writes the merged scan, per-station scans, the scan split by element (as hand
/// segmentation would), truth.json with every sharp intersection point, truth meshes and PNG previews.
/// The same seed gives byte-identical files.
#[derive(clap::Args)]
#[command(after_help = "Examples:\n  \
    asbuilt synth --preset small --out synth-small\n  \
    asbuilt synth --preset dade --points 5000000 --missing-side --out dade\n  \
    asbuilt synth --preset dade --misregister --seed 7 --out dade-misregistered\n  \
    asbuilt synth --preset dade --field --density 0.25 --seed 3 --out dade-field-sparse\n  \
    asbuilt synth --preset viaduct --points 2000000 --out viaduct\n  \
    asbuilt synth --layout random --seed 12 --points 1000000 --out random-12\n\n\
    Layouts: small and dade are two-span bridges (a haunch over twin mid piers on one cylindrical\n\
    foundation, an end pier pair at each end). three-span, viaduct and mixed4 are multi-span layouts, and\n\
    --layout random draws one from the seed: 1-8 spans, constant or haunched depth (one haunch per\n\
    interior support), end pier pairs at both ends and per interior support a single wall (flared or\n\
    not), twin walls or 1-3 circular columns (straight or tapered) on no footing, a cylinder or a\n\
    rectangular spread footing. Their stations spread along the whole length: both sides, the deck and\n\
    under every span. truth.json then lists the supports (pier and footing kind, element names), column\n\
    circles per slice, and footings (cylinder centre and radius, or pad corners); with several footings\n\
    they are segmented as foundation_K.\n\n\
    Output: scan.las + scan.xyz (merged, truth label as classification), stations/station_K.ply,\n\
    stations.json (poses, applied errors), segmented/{girder,pier_K,foundation,terrain}.ply, truth.json,\n\
    truth/<element>.ply, preview_top.png, preview_side.png.")]
pub struct Args {
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// Built-in bridge: dade (130 m, 6 piers, the reference's scale), small (30 m, 2 piers, for tests),
    /// three-span (walls on rectangular footings, constant depth), viaduct (5 spans on pairs of tapered
    /// columns with rectangular footings) or mixed4 (4 haunched spans: twin walls on a cylinder, three
    /// columns on a pad, a wall on a pad).
    #[arg(long, value_enum, default_value_t = Preset::Dade)]
    preset: Preset,
    /// random: draw the layout (spans, depth law, pier and footing kind per support, every dimension)
    /// from --seed instead of using the preset; the same seed gives the same bridge.
    #[arg(long, value_enum, value_name = "KIND")]
    layout: Option<LayoutChoice>,
    /// Options as a JSON file (every field of the synth options, e.g. a full custom bridge); flags override it.
    #[arg(long, value_name = "FILE")]
    options: Option<PathBuf>,
    /// Random seed (noise, clutter, station errors; with --layout random, the bridge too).
    #[arg(long)]
    seed: Option<u64>,
    /// About this many points in the merged scan (sets the angular step).
    #[arg(long)]
    points: Option<u64>,
    /// Angular step of every station, degrees (ignored with --points).
    #[arg(long, value_name = "DEG")]
    step: Option<f64>,
    /// Remove one cantilever edge region over half the span from every station (as in the reference scan).
    #[arg(long)]
    missing_side: bool,
    /// Hide a whole girder side, web and cantilever, over half the span from every station (a river or a
    /// steep bank beside the bridge); the fit must carry the seen side over.
    #[arg(long)]
    unseen_side: bool,
    /// Give each station a small rigid error and write stations in their own frames. The survey then also
    /// places registration targets (145 mm spheres on the railings and on tripods under the spans) and
    /// every station fine-scans the ones it sees, as a surveyor does for set-ups that share little
    /// surface (deck and ground stations); truth.json lists their centres.
    #[arg(long)]
    misregister: bool,
    /// With --misregister: no registration targets (cloud-to-cloud registration only).
    #[arg(long, requires = "misregister")]
    no_targets: bool,
    /// Share of returns replaced by scattered outliers (0–0.5).
    #[arg(long)]
    outliers: Option<f64>,
    /// Corner fillet radius of girder and piers, m.
    #[arg(long, value_name = "M")]
    fillet: Option<f64>,
    /// Bearing of the bridge axis, degrees clockwise from grid north.
    #[arg(long, value_name = "DEG")]
    azimuth: Option<f64>,
    /// Bend the bridge axis in plan on a circular arc of this radius, m: positive turns left, negative right
    /// (default: the preset's straight axis). Piers and the foundation stay rectangular and round, set square
    /// to the axis at their station.
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    plan_radius: Option<f64>,
    /// Plant a defect (repeatable): spall:ELEMENT:FACE:AT:AREA_M2:DEPTH_MM, bulge:ELEMENT:FACE:AT:AREA_M2:HEIGHT_MM,
    /// railing:SIDE:FROM:LENGTH, settle:PIER:MM (see synth::defects); its truth goes into truth.json.
    #[arg(long, value_name = "SPEC")]
    defect: Vec<asbuilt::synth::defects::Defect>,
    /// Every field phenomenon at once: --dome --valley --shrubs --twin-walls --van.
    #[arg(long)]
    field: bool,
    /// Full-dome stations (360°, −60…90° elevation) to full range, at drawn distances from the deck; the
    /// station clouds stay uncropped, the merged scan is cropped to the deck footprint + 15 m.
    #[arg(long)]
    dome: bool,
    /// A wide valley (a few bridge lengths each way) rising towards both deck ends and beyond, with
    /// mounds, a ripple and a levelled pad round each footing.
    #[arg(long)]
    valley: bool,
    /// Porous shrubs (leaves filling a crown, so beams reach into it) against the pier feet, round the
    /// foundation and scattered nearby; labelled vegetation (4).
    #[arg(long)]
    shrubs: bool,
    /// The piers on the foundation become two walls across the axis with a small gap, flaring upward.
    #[arg(long)]
    twin_walls: bool,
    /// A van (label 66) parked under the deck near a pier, at any heading.
    #[arg(long)]
    van: bool,
    /// Point density relative to the preset's step (or --step, or --points): 0.25 gives a quarter of the
    /// points (the step twice as coarse).
    #[arg(long, value_name = "SHARE")]
    density: Option<f64>,
    /// Print a JSON summary on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Summary {
    out: PathBuf,
    angular_step_deg: f64,
    stations: usize,
    points: usize,
    elements: Vec<(String, usize)>,
    files: Vec<PathBuf>,
}

fn options(a: &Args) -> Result<SynthOptions> {
    let mut o = match &a.options {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| Error::io(p, "read", e))?;
            serde_json::from_str(&text).map_err(|e| Error::at_line(p, e.line() as u64, e.to_string()))?
        }
        None => SynthOptions { preset: a.preset, ..SynthOptions::default() },
    };
    if a.options.is_some() && a.preset != Preset::Dade {
        o.preset = a.preset;
    }
    o.layout = a.layout.or(o.layout);
    o.seed = a.seed.unwrap_or(o.seed);
    o.points = a.points.or(o.points);
    o.angular_step_deg = a.step.or(o.angular_step_deg);
    o.missing_side |= a.missing_side;
    o.unseen_side |= a.unseen_side;
    o.misregister |= a.misregister;
    o.targets = (o.targets || a.misregister) && !a.no_targets;
    o.outliers = a.outliers.unwrap_or(o.outliers);
    o.fillet_radius = a.fillet.or(o.fillet_radius);
    o.azimuth_deg = a.azimuth.unwrap_or(o.azimuth_deg);
    o.plan_radius = a.plan_radius.or(o.plan_radius);
    o.defects.extend(a.defect.iter().cloned());
    let f = &mut o.field;
    f.dome |= a.dome || a.field;
    f.valley |= a.valley || a.field;
    f.shrubs |= a.shrubs || a.field;
    f.twin_walls |= a.twin_walls || a.field;
    f.van |= a.van || a.field;
    o.density = a.density.or(o.density);
    Ok(o)
}

pub fn run(a: Args) -> Result<()> {
    let opts = options(&a)?;
    let s = synth::generate(&opts)?;
    let files = synth::write_outputs(&s, &a.out)?;
    let summary = Summary {
        out: a.out.clone(),
        angular_step_deg: s.angular_step_deg,
        stations: s.station_clouds.len(),
        points: s.merged.len(),
        elements: s.segmented.iter().map(|(n, c)| (n.clone(), c.len())).collect(),
        files,
    };
    if a.json {
        return super::print_json(&summary);
    }
    println!(
        "{} points from {} stations (angular step {:.3}°) in {}",
        summary.points,
        summary.stations,
        summary.angular_step_deg,
        a.out.display()
    );
    for (name, n) in &summary.elements {
        println!("  {name:<12} {n:>10} points");
    }
    println!("{} files written; truth in {}", summary.files.len(), a.out.join("truth.json").display());
    Ok(())
}
