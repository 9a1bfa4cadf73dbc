//! `asbuilt demo`: the whole job on the embedded default — a synthetic scan of a reference-scale bridge.

use super::Context;
use asbuilt::cloud::io::ReadOptions;
use asbuilt::synth::{self, Preset, SynthOptions};
use asbuilt::{Result, pipeline};
use std::path::PathBuf;
use std::time::Instant;

/// Scan a synthetic box-girder bridge, fit it, model it and write the IFC, glTF, USD and characteristic
/// values — then, because the scan is synthetic, measure the model against the known truth.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  asbuilt demo\n  asbuilt demo --preset small --out demo-small\n  asbuilt demo --seed 3 --points 3000000\n\n\
    Writes into --out: synth/ (the scan, its truth and previews), elements.json, characteristic_values.xlsx,\n\
    bridge.ifc (IFC4), bridge_ifc4x3.ifc (IFC 4.3), bridge.glb, bridge.usda and run.json. Open bridge.ifc in any IFC viewer (IfcOpenShell/Bonsai,\n\
    BIMvision, Revit), bridge.glb in a glTF viewer, bridge.usda in usdview."
)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = "demo-out")]
    out: PathBuf,
    /// Built-in bridge: dade (130 m, 6 piers, the reference's scale), small (30 m, 2 piers), or a
    /// multi-span layout (three-span, viaduct, mixed4; see `asbuilt synth --help`).
    #[arg(long, value_enum, default_value_t = Preset::Dade)]
    preset: Preset,
    /// Random seed of the synthetic scan.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// About this many points in the synthetic scan.
    #[arg(long, default_value_t = 5_000_000)]
    points: u64,
    /// EPSG code written as the IFC georeference. The synthetic scans are in ETRS89 / UTM zone 32N
    /// (EPSG:25832): origin E 500 000 (the zone's central meridian, 9° E), N 6 600 000 (about 59.5° N, in
    /// southern Norway, where the NPRA tolerances the inspection uses apply); 0 writes none.
    #[arg(long, default_value_t = SYNTH_EPSG)]
    epsg: u32,
}

/// The CRS of `asbuilt synth`'s projected coordinates (see [`Args::epsg`]).
pub const SYNTH_EPSG: u32 = 25832;

pub fn run(ctx: &Context, a: Args) -> Result<()> {
    let mut cfg = ctx.config()?.config;
    cfg.project.epsg = a.epsg;
    if cfg.project.epsg == 0 {
        eprintln!("{}", asbuilt::ifc::no_crs_warning());
    }
    // The demo shows every model format: USD and the IFC 4.3 file besides the configured ones.
    for f in [asbuilt::config::OutputFormat::Usd, asbuilt::config::OutputFormat::Ifc4x3] {
        if !cfg.output.formats.contains(&f) {
            cfg.output.formats.push(f);
        }
    }
    let t = Instant::now();
    let opts = SynthOptions { preset: a.preset, seed: a.seed, points: Some(a.points), ..SynthOptions::default() };
    let s = synth::generate(&opts)?;
    let scan_dir = a.out.join("synth");
    synth::write_outputs(&s, &scan_dir)?;
    println!(
        "synth    {:>7.2} s  {} points from {} stations",
        t.elapsed().as_secs_f64(),
        s.merged.len(),
        s.station_clouds.len()
    );
    let (report, set, _, deviation) =
        pipeline::run_segmented(&cfg, &ReadOptions::default(), &scan_dir.join("segmented"), &a.out)?;
    pipeline::write_report(&report, &a.out)?;
    super::run::print_report(&report);
    let used: u64 = set.elements.iter().map(|e| e.quality.points_used).sum();
    println!("{} elements fitted from {used} points", set.elements.len());
    println!("\nDeviation of the scan from the model (what an inspector would see; report in inspect/report.html):");
    for c in &deviation.classes {
        if let Some(st) = c.stats.structural.as_ref().or(c.stats.all.as_ref()) {
            println!(
                "  {:<10} ±{:>3} mm  avg {:+6.2}  RMS {:6.2}  std {:6.2} mm  {:5.1} % within tolerance",
                format!("{:?}", c.class).to_lowercase(),
                c.tolerance_mm,
                st.avg_mm,
                st.rms_mm,
                st.std_dev_mm,
                st.in_tol_pct
            );
        }
    }
    println!(
        "\nError of the fitted characteristic points against the synthetic truth (known only because the scan is synthetic):"
    );
    for e in asbuilt::fit::truth::errors(&set, &s.truth.elements()) {
        println!(
            "  {:<10} {:<8} {:>6} values  RMS {:>6.1} mm  max {:>6.1} mm",
            format!("{:?}", e.class).to_lowercase(),
            e.what,
            e.count,
            e.rms_mm,
            e.max_mm
        );
    }
    println!(
        "\nOpen {} in an IFC viewer, {} in a glTF viewer.",
        a.out.join("bridge.ifc").display(),
        a.out.join("bridge.glb").display()
    );
    Ok(())
}
