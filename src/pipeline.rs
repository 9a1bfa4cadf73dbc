//! The stages chained: station scans → registered, cleaned, segmented element clouds ([`run_stations`]),
//! element clouds → fitted definitions → solids → model files and inspection ([`run_segmented`]), as
//! `asbuilt run` and `asbuilt demo` do it. Each stage is the library function its own subcommand calls; this module only
//! sequences them, names the output files and records what each stage did and how long it took.

use crate::config::{Config, OutputFormat};
use crate::element::ElementSet;
use crate::error::{Error, Result};
use crate::export::{Exporter, ModelFormat};
use crate::formats::gltf;
use crate::ifc::{self, time_stamp};
use crate::model::{self, Model};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What one stage did.
#[derive(Debug, Clone, Serialize)]
pub struct Stage {
    /// `register`, `clean`, `segment`, `fit`, `model`, `inspect`, `export` or `bcf`.
    pub name: &'static str,
    /// Wall time, s. Printed; written into run.json only when asked ([`RunReport::with_timings`]), so
    /// that outputs stay byte-identical run to run.
    #[serde(skip)]
    pub seconds: f64,
    /// [`seconds`](Self::seconds) rounded to 1 ms as written into run.json; `None` (not written) unless
    /// [`RunReport::with_timings`] asked for it.
    #[serde(rename = "seconds", skip_serializing_if = "Option::is_none")]
    pub recorded_seconds: Option<f64>,
    /// One line on what the stage produced ("12 solids, 345.6 m³").
    pub summary: String,
}

/// The outcome of a run.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// The asbuilt version ([`crate::VERSION`]).
    pub tool_version: &'static str,
    /// The folder of element clouds that was fitted (the input of [`run_segmented`], or the `segmented/`
    /// folder [`run_stations`] wrote).
    pub segmented: PathBuf,
    /// The stages in the order they ran.
    pub stages: Vec<Stage>,
    /// Files written, in order.
    pub files: Vec<PathBuf>,
    /// Every stage's warnings (skipped files, left-out elements, fit quality), each a sentence naming what it
    /// is about.
    pub warnings: Vec<String>,
    /// Sum of the stages' wall times, s, with [`RunReport::with_timings`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub total_seconds: Option<f64>,
}

impl RunReport {
    /// The report with every stage's wall time (and their total) in what is written: `run --timings`.
    pub fn with_timings(mut self) -> RunReport {
        for s in &mut self.stages {
            s.recorded_seconds = Some((s.seconds * 1e3).round() / 1e3);
        }
        self.total_seconds = Some((self.stages.iter().map(|s| s.seconds).sum::<f64>() * 1e3).round() / 1e3);
        self
    }
}

/// Runs `f` as stage `name` and records it.
fn stage<T>(stages: &mut Vec<Stage>, name: &'static str, f: impl FnOnce() -> Result<(T, String)>) -> Result<T> {
    let t = Instant::now();
    let (value, summary) = f()?;
    stages.push(Stage { name, seconds: t.elapsed().as_secs_f64(), recorded_seconds: None, summary });
    Ok(value)
}

/// The model file names written for the configured formats: `bridge.ifc` (IFC4), `bridge_ifc4x3.ifc`,
/// `bridge.glb`, …, each with the IFC schema it is written in. Every configurable format is written (the
/// match has no wildcard, so a new one must say where it goes).
fn model_outputs(cfg: &Config, out: &Path) -> Vec<(ModelFormat, ifc::Schema, PathBuf)> {
    let mut files = Vec::new();
    for f in &cfg.output.formats {
        let (format, schema, name) = match f {
            OutputFormat::Ifc4 => (ModelFormat::Ifc, ifc::Schema::Ifc4, "bridge.ifc"),
            OutputFormat::Ifc4x3 => (ModelFormat::Ifc, ifc::Schema::Ifc4x3, "bridge_ifc4x3.ifc"),
            OutputFormat::Glb => (ModelFormat::Glb, ifc::Schema::Ifc4, "bridge.glb"),
            OutputFormat::Gltf => (ModelFormat::Gltf, ifc::Schema::Ifc4, "bridge.gltf"),
            OutputFormat::Usd => (ModelFormat::Usda, ifc::Schema::Ifc4, "bridge.usda"),
            // Written by the fit stage (characteristic values), or always (elements.json).
            OutputFormat::Xlsx | OutputFormat::Csv | OutputFormat::Json => continue,
        };
        files.push((format, schema, out.join(name)));
    }
    files
}

/// Fits every element cloud of `segmented` (kinds from the file names), writes `elements.json` and the
/// characteristic values, models the solids and writes the model files the configuration asks for.
pub fn run_segmented(
    cfg: &Config,
    read: &crate::cloud::io::ReadOptions,
    segmented: &Path,
    out: &Path,
) -> Result<(RunReport, ElementSet, Model, crate::inspect::report::InspectReport)> {
    run_segmented_with(cfg, read, segmented, out, crate::fit::OnFailure::Abort)
}

/// [`run_segmented`] with a policy for elements that cannot be fitted.
fn run_segmented_with(
    cfg: &Config,
    read: &crate::cloud::io::ReadOptions,
    segmented: &Path,
    out: &Path,
    on_failure: crate::fit::OnFailure,
) -> Result<(RunReport, ElementSet, Model, crate::inspect::report::InspectReport)> {
    let mut stages = Vec::new();
    let mut files = Vec::new();
    let mut warnings = Vec::new();
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, "create folder", e))?;

    let mut job_files: Vec<PathBuf> = Vec::new();
    let set = stage(&mut stages, "fit", || {
        let (jobs, other) = crate::fit::scan_folder(segmented)?;
        job_files = jobs.iter().map(|(_, f)| f.clone()).collect();
        for o in other {
            warnings.push(format!("skipped {}: the name does not start with an element kind", o.display()));
        }
        if jobs.is_empty() {
            return Err(Error::Usage(format!(
                "{}: no girder*, pier*, foundation*/footing* or terrain*/ground* point clouds",
                segmented.display()
            )));
        }
        for (_, f) in &jobs {
            crate::base::atomic::protect_input(f);
        }
        let project = (cfg.project.name.as_str(), cfg.project.epsg);
        let (mut set, left_out) = crate::fit::fit_files_with(&jobs, read, &cfg.fit, project, on_failure)?;
        warnings.extend(left_out);
        set.alignment = crate::ifc::fit_alignment(&set);
        let summary = format!("{} elements from {} files", set.elements.len(), jobs.len());
        Ok((set, summary))
    })?;
    for e in &set.elements {
        warnings.extend(e.quality.warnings.iter().map(|w| format!("{}: {w}", e.id)));
    }
    let elements_path = out.join("elements.json");
    set.write(&elements_path)?;
    files.push(elements_path);
    if cfg.output.formats.contains(&OutputFormat::Xlsx) {
        let path = out.join("characteristic_values.xlsx");
        if crate::fit::table::write_workbook(&path, &set)? {
            files.push(path);
        }
    }
    if cfg.output.formats.contains(&OutputFormat::Csv) {
        let path = out.join("characteristic_values.csv");
        crate::fit::table::write_csv(&path, &set)?;
        files.push(path);
    }

    let model = stage(&mut stages, "model", || {
        let mut m =
            model::build(&set, &model::ModelOptions::from_config(cfg)).map_err(|e| e.at(&out.join("elements.json")))?;
        m.epsg = cfg.project.epsg;
        let volume: f64 = m.solids.iter().filter_map(|s| s.quantities.volume).sum();
        let summary = format!("{} solids, {volume:.1} m³", m.solids.len());
        Ok((m, summary))
    })?;

    let mut snapshot_points = Vec::new();
    let inspection = stage(&mut stages, "inspect", || {
        let reference = crate::inspect::Reference::from_model(&model);
        cfg.findings.check().map_err(crate::Error::Usage)?;
        // The railing check needs the deck furniture, which the element clouds leave out: segmentation's
        // labelled.las holds every point with its label. Read and let go before the element clouds, so
        // the two are never held at once.
        let labelled = segmented.join("labelled.las");
        let railing = if labelled.is_file() {
            let all = crate::cloud::io::read(&labelled, read)?;
            crate::inspect::railings::find(&reference, &all, cfg.findings.railing_min_gap_m)
        } else {
            crate::inspect::railings::Gaps::default()
        };
        let cloud = merged(&job_files, read)?;
        let slabs = crate::inspect::Slab::defaults(Some(&set), &reference, crate::inspect::Slab::HALF_WIDTH);
        let opts = crate::inspect::InspectOptions {
            tolerances: cfg.tolerances.clone(),
            findings: cfg.findings.clone(),
            slabs,
            ..crate::inspect::InspectOptions::default()
        };
        let scans: Vec<String> = job_files.iter().map(|p| p.display().to_string()).collect();
        let mut ins = crate::inspect::inspect(&reference, &cloud, &opts, "elements.json", &scans);
        (ins.report.railing_gaps, ins.report.railing_unseen) = (railing.gaps, railing.unseen);
        let coloured = crate::inspect::output::deviation_cloud(&reference, &cloud, &ins);
        files.extend(crate::inspect::output::write_outputs(&reference, &coloured, &ins, &out.join("inspect"))?);
        let layer = crate::inspect::output::gltf_layer(&reference, &cloud, &ins, cfg.output.deviation_points);
        snapshot_points = crate::inspect::bcf::finding_points(&coloured, &ins.report.findings);
        let c = &ins.report.counts;
        let summary = match &ins.report.bridge_stats.all {
            Some(st) => format!(
                "{} of {} points compared: RMS {:.1} mm, {:.1} % within tolerance",
                c.compared, c.total, st.rms_mm, st.in_tol_pct
            ),
            None => format!("none of {} points within the cut-off", c.total),
        };
        let summary = format!(
            "{summary}; {} findings, {} railing gaps, {} piers clear of the soffit",
            ins.report.findings.len(),
            ins.report.railing_gaps.len(),
            crate::inspect::bcf::clear_piers(&ins.report).count()
        );
        Ok(((ins.report, layer), summary))
    })?;
    let (inspection, layer) = inspection;

    let outputs = model_outputs(cfg, out);
    stage(&mut stages, "export", || {
        let options = ifc::ExportOptions {
            deviations: deviations(&inspection, &cfg.tolerances.class),
            ..ifc::ExportOptions::from_config(cfg, "elements.json", false)
        };
        for (format, schema, path) in &outputs {
            let container = match format {
                ModelFormat::Glb => Some(gltf::Container::Glb),
                ModelFormat::Gltf => Some(gltf::Container::Embedded),
                _ => None,
            };
            match (container, &layer) {
                (Some(container), Some(_)) => {
                    gltf::Gltf { options: options.clone(), container, points: layer.clone() }.export(&model, path)?
                }
                _ => format.exporter_in(&options, *schema).export(&model, path)?,
            }
        }
        let names: Vec<String> =
            outputs.iter().map(|(_, _, p)| p.file_name().unwrap_or_default().to_string_lossy().into_owned()).collect();
        Ok(((), names.join(", ")))
    })?;
    files.extend(outputs.iter().map(|(_, _, p)| p.clone()));
    if layer.as_ref().is_some_and(|l| !l.positions.is_empty()) {
        files.extend(
            outputs
                .iter()
                .filter(|(f, _, _)| matches!(f, ModelFormat::Glb | ModelFormat::Gltf))
                .map(|(_, _, p)| gltf::deviation_path(p)),
        );
    }

    // The findings as BCF topics on the (first) IFC file written.
    if let Some((_, _, ifc)) = outputs.iter().find(|(f, _, _)| *f == ModelFormat::Ifc) {
        let path = out.join("findings.bcf");
        stage(&mut stages, "bcf", || {
            let guids: Vec<String> = crate::inspect::bcf::topic_elements(&inspection)
                .iter()
                .map(|e| crate::ifc::guid::derive(&inspection.bridge, e))
                .collect();
            let model_ref = crate::inspect::bcf::ModelRef::from_ifc(ifc, &inspection.bridge, &guids)?;
            let points = |k: usize| snapshot_points.get(k).cloned().unwrap_or_default();
            let topics = crate::inspect::bcf::write(
                &path,
                crate::inspect::bcf::Version::V3_0,
                &inspection,
                &model_ref,
                &time_stamp(false),
                points,
            )?;
            Ok(((), format!("{} topics on {}", topics.len(), model_ref.file_name)))
        })?;
        files.push(path);
    }

    let report = RunReport {
        tool_version: crate::VERSION,
        segmented: segmented.to_path_buf(),
        stages,
        files,
        warnings,
        total_seconds: None,
    };
    Ok((report, set, model, inspection))
}

/// Per element, the deviation results that go into the IFC: of the structural points where the scan has
/// labels, else of all compared points.
fn deviations(
    r: &crate::inspect::report::InspectReport,
    tolerance_class: &str,
) -> std::collections::BTreeMap<String, ifc::Deviation> {
    r.elements
        .iter()
        .filter_map(|e| {
            let s = e.stats.structural.as_ref().or(e.stats.all.as_ref())?;
            let d = ifc::Deviation {
                tolerance_class: tolerance_class.to_string(),
                tolerance: e.tolerance_mm / 1e3,
                points: s.count,
                mean: s.avg_mm / 1e3,
                rms: s.rms_mm / 1e3,
                std_dev: s.std_dev_mm / 1e3,
                min: s.min_mm / 1e3,
                max: s.max_mm / 1e3,
                in_tolerance: s.in_tol_pct / 100.0,
                over_tolerance: s.over_tol_pct / 100.0,
                under_tolerance: s.under_tol_pct / 100.0,
            };
            Some((e.id.clone(), d))
        })
        .collect()
}

/// The element clouds as one cloud (for the deviation analysis).
fn merged(files: &[PathBuf], read: &crate::cloud::io::ReadOptions) -> Result<crate::cloud::PointCloud> {
    let mut all: Option<crate::cloud::PointCloud> = None;
    for f in files {
        let c = crate::cloud::io::read(f, read)?;
        match all.as_mut() {
            None => all = Some(c),
            Some(m) => m.append(&c).map_err(|i| {
                Error::at_record(f, "point", i as u64, "lies beyond the ±21 km reach of the first file's frame")
            })?,
        }
    }
    all.ok_or_else(|| Error::Usage("no element clouds".into()))
}

/// Writes `run.json` (no times, so it is reproducible) into `out`.
pub fn write_report(report: &RunReport, out: &Path) -> Result<PathBuf> {
    let path = out.join("run.json");
    let mut text = serde_json::to_string_pretty(report)
        .map_err(|e| Error::internal(format!("run report: JSON serialisation: {e}")))?;
    text.push('\n');
    crate::base::atomic::write_bytes(&path, text.as_bytes())?;
    Ok(path)
}

/// From station scans to the model with no hand work: registration of the stations into one frame
/// (skipped for a single, already merged scan without poses), cleaning, segmentation into
/// `out/segmented/`, then [`run_segmented`] on that folder. The report lists every stage.
///
/// `poses` are the stations' initial poses (file coordinates → world, e.g. from a total-station set-up
/// or `asbuilt synth`'s stations.json); without them every station starts where its file puts it (E57
/// and PTX poses are applied by the readers).
pub fn run_stations(
    cfg: &Config,
    read: &crate::cloud::io::ReadOptions,
    inputs: &[PathBuf],
    poses: Option<Vec<crate::prep::Pose>>,
    out: &Path,
) -> Result<(RunReport, ElementSet, Model, crate::inspect::report::InspectReport)> {
    use crate::prep;
    let mut stages = Vec::new();
    let mut warnings = Vec::new();
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, "create folder", e))?;
    for p in inputs {
        crate::base::atomic::protect_input(p);
    }
    let merged = stage(&mut stages, "register", || {
        let mut clouds = inputs.iter().map(|p| crate::cloud::io::read(p, read)).collect::<Result<Vec<_>>>()?;
        if clouds.len() == 1 && poses.is_none() {
            let c = clouds.remove(0);
            let summary = format!("one scan of {} points: nothing to register", c.len());
            return Ok((c, summary));
        }
        let initial = poses.clone().unwrap_or_else(|| vec![prep::identity(); clouds.len()]);
        if initial.len() != clouds.len() {
            return Err(Error::Usage(format!("{} initial poses for {} stations", initial.len(), clouds.len())));
        }
        let reg = prep::register(clouds, initial, &prep::RegisterOptions::default())?;
        warnings.extend(reg.alignment.warnings.iter().cloned());
        let s = &reg.alignment.stations;
        let largest = s.iter().map(|r| r.correction.distance_mm).fold(0.0, f64::max);
        let rms = s.iter().filter(|r| !r.reference).map(|r| r.rms_mm).fold(0.0, f64::max);
        let summary = format!(
            "{} stations, {} points; corrections up to {largest:.1} mm, residual RMS up to {rms:.2} mm",
            s.len(),
            reg.cloud.len()
        );
        Ok((reg.cloud, summary))
    })?;
    let cleaned = stage(&mut stages, "clean", || {
        let c = prep::clean(&merged, &prep::CleanOptions::from_config(&cfg.clean))?;
        let summary = format!("{} of {} points kept", c.cloud.len(), c.report.input);
        Ok((c.cloud, summary))
    })?;
    drop(merged);
    let dir = out.join("segmented");
    stage(&mut stages, "segment", || {
        let seg = crate::segment::segment(&cleaned, &cfg.segment)?;
        warnings.extend(seg.report.warnings.iter().cloned());
        crate::segment::write_folder(&cleaned, &seg, &dir)?;
        let summary =
            format!("{} piers, {} footings into {}", seg.report.piers.len(), seg.report.footings.len(), dir.display());
        Ok(((), summary))
    })?;
    drop(cleaned);
    // The fit below reads the segmented clouds back: they must be in place (a segmentation that
    // succeeded is a consistent output of its own; the model files still appear all together).
    crate::base::atomic::Transaction::commit_so_far()?;
    let (mut report, set, model, inspection) = run_segmented_with(
        cfg,
        &crate::cloud::io::ReadOptions::default(),
        &dir,
        out,
        crate::fit::OnFailure::LeaveOutPiersAndFootings,
    )?;
    stages.append(&mut report.stages);
    report.stages = stages;
    warnings.append(&mut report.warnings);
    report.warnings = warnings;
    Ok((report, set, model, inspection))
}
