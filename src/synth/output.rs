//! Writing a synthetic survey to a folder (layout in the [module docs](super)).

use super::{Synthetic, label};
use crate::base::atomic;
use crate::cloud::PointCloud;
use crate::cloud::io::{self, WriteOptions};
use crate::error::{Error, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Writes every file of the survey under `out_dir`; returns their paths in writing order.
pub fn write_outputs(s: &Synthetic, out_dir: &Path) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let opts = WriteOptions::default();
    let mut cloud = |path: PathBuf, c: &PointCloud| -> Result<()> {
        io::write(&path, c, &opts)?;
        written.push(path);
        Ok(())
    };
    for f in s.options.merged_formats() {
        cloud(out_dir.join(format!("scan.{}", f.name())), &s.merged)?;
    }
    for (rec, c) in s.stations.iter().zip(&s.station_clouds) {
        cloud(out_dir.join(&rec.file), c)?;
    }
    for (name, c) in &s.segmented {
        cloud(out_dir.join(format!("segmented/{name}.{}", s.options.part_format().name())), c)?;
    }
    let stations_json = StationsFile {
        angular_step_deg: s.angular_step_deg,
        frame_note: "pose maps a station file's coordinates to world (E, N, H); frame `world` files are already registered",
        stations: &s.stations,
    };
    written.push(json(&out_dir.join("stations.json"), &stations_json)?);
    let truth_file = TruthFile {
        options: &s.options,
        params: &s.params,
        angular_step_deg: s.angular_step_deg,
        scan: summary(s),
        truth: &s.truth,
    };
    written.push(json(&out_dir.join("truth.json"), &truth_file)?);
    let pl = s.truth.placement;
    for (name, mesh) in &s.meshes {
        let path = out_dir.join(format!("truth/{name}.ply"));
        super::mesh::write_ply(&path, mesh, &format!("asbuilt synth truth surface: {name}"), |v| pl.to_world(v))?;
        written.push(path);
    }
    for (view, file) in [(View::Top, "preview_top.png"), (View::Side, "preview_side.png")] {
        let path = out_dir.join(file);
        preview(s, view, &path)?;
        written.push(path);
    }
    Ok(written)
}

#[derive(Serialize)]
struct StationsFile<'a> {
    angular_step_deg: f64,
    frame_note: &'static str,
    stations: &'a [super::StationRecord],
}

#[derive(Serialize)]
struct TruthFile<'a> {
    options: &'a super::SynthOptions,
    params: &'a super::BridgeParams,
    angular_step_deg: f64,
    scan: ScanSummary,
    truth: &'a super::Truth,
}

#[derive(Serialize)]
struct ScanSummary {
    points: usize,
    /// (label code, name, points) for every code present.
    points_per_label: Vec<(u8, String, usize)>,
}

fn summary(s: &Synthetic) -> ScanSummary {
    let mut counts = [0usize; 256];
    for &l in s.merged.label().unwrap_or(&[]) {
        counts[l as usize] += 1;
    }
    let names = label::table(s.params.piers.len(), s.params.footings.len());
    let points_per_label = names
        .into_iter()
        .filter(|n| counts[n.code as usize] > 0)
        .map(|n| (n.code, n.name, counts[n.code as usize]))
        .collect();
    ScanSummary { points: s.merged.len(), points_per_label }
}

fn json(path: &Path, value: &impl Serialize) -> Result<PathBuf> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::internal(format!("{}: JSON serialisation: {e}", path.display())))?;
    text.push('\n');
    atomic::write_bytes(path, text.as_bytes())?;
    Ok(path.to_path_buf())
}

#[derive(Clone, Copy, PartialEq)]
enum View {
    /// Plan: along the axis → right, left of the axis → up.
    Top,
    /// Elevation from the right side: along the axis → right, height → up.
    Side,
}

/// Display colour of a label.
fn colour(code: u8) -> [f32; 3] {
    match code {
        label::TERRAIN => [0.55, 0.45, 0.3],
        label::VEGETATION => [0.2, 0.7, 0.2],
        label::GIRDER => [0.75, 0.75, 0.8],
        c if label::is_footing(c) => [0.9, 0.6, 0.2],
        label::RAILING | label::LAMP => [0.3, 0.6, 1.0],
        label::VEHICLE => [1.0, 0.2, 0.8],
        label::MIXED | label::OUTLIER => [1.0, 0.1, 0.1],
        _ => [0.95, 0.9, 0.4], // piers
    }
}

const PREVIEW_WIDTH: usize = 1600;

/// A point-density picture of the merged scan in the bridge frame: colour by label, brightness by the
/// logarithm of the points per pixel, so shadows (no points) are black and uneven density shows.
fn preview(s: &Synthetic, view: View, path: &Path) -> Result<()> {
    let pl = s.truth.placement;
    let [x0, x1, y0, y1] = super::field::roi(&s.params).unwrap_or_else(|| super::bridge::terrain_extent(&s.params));
    let (z0, z1) = (
        s.truth.terrain.min_z - pl.origin[2] - 1.0,
        s.params.section.crown_height + s.params.clutter.lamp_height + 2.0,
    );
    let (v0, v1) = match view {
        View::Top => (y0, y1),
        View::Side => (z0, z1),
    };
    let scale = PREVIEW_WIDTH as f64 / (x1 - x0);
    let height = (((v1 - v0) * scale).ceil() as usize).clamp(1, 4 * PREVIEW_WIDTH);
    let mut count = vec![0u32; PREVIEW_WIDTH * height];
    let mut sum = vec![[0f32; 3]; PREVIEW_WIDTH * height];
    let labels = s.merged.label().unwrap_or(&[]);
    for (i, &code) in labels.iter().enumerate() {
        let p = pl.to_local(s.merged.world(i));
        let v = if view == View::Top { p.y } else { p.z };
        let (cx, cy) = ((p.x - x0) * scale, (v1 - v) * scale);
        if cx >= 0.0 && cy >= 0.0 && (cx as usize) < PREVIEW_WIDTH && (cy as usize) < height {
            let k = cy as usize * PREVIEW_WIDTH + cx as usize;
            count[k] += 1;
            let c = colour(code);
            for j in 0..3 {
                sum[k][j] += c[j];
            }
        }
    }
    let max = count.iter().copied().max().unwrap_or(1).max(1) as f32;
    let mut rgb = Vec::with_capacity(count.len() * 3);
    for (n, c) in count.iter().zip(&sum) {
        let bright = if *n == 0 { 0.0 } else { 0.25 + 0.75 * (1.0 + *n as f32).ln() / (1.0 + max).ln() };
        for ch in c {
            rgb.push((ch / (*n).max(1) as f32 * bright * 255.0).round().clamp(0.0, 255.0) as u8);
        }
    }
    atomic::write_with(path, |w| {
        let perr = |e: png::EncodingError| Error::internal(format!("{}: PNG encoding: {e}", path.display()));
        let mut enc = png::Encoder::new(w, PREVIEW_WIDTH as u32, height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(perr)?;
        writer.write_image_data(&rgb).map_err(perr)?;
        writer.finish().map_err(perr)
    })
}
