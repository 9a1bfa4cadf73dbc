//! `asbuilt bench`: speed measurements, side by side with the established tools.
//!
//! Benchmarks are commands, not timed tests: timings depend on the machine and belong in reports and
//! closing notes, while tests assert correctness.

use asbuilt::cloud::io::{self, ReadOptions, WriteOptions};
use asbuilt::cloud::{Frame, PointCloud, QUANTA_PER_METRE};
use asbuilt::{Error, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Measure reader speed on a generated cloud, and compare with pandas / Open3D / laspy when a Python with
/// them is given (scripts/bench sets one up).
#[derive(clap::Args)]
#[command(
    after_help = "Example (what scripts/bench runs):\n  asbuilt bench io --points 10000000 --python .venv-bench/bin/python"
)]
pub struct Args {
    #[arg(value_enum)]
    what: What,
    /// Points in the generated cloud.
    #[arg(long, default_value_t = 10_000_000)]
    points: usize,
    /// Folder for the generated files (reused when they already hold the requested points).
    #[arg(long, default_value = "bench-out")]
    dir: PathBuf,
    /// Runs per measurement; the best is reported.
    #[arg(long, default_value_t = 3)]
    repeat: usize,
    /// A Python interpreter with pandas / open3d / laspy, to time the peers in the same run.
    #[arg(long)]
    python: Option<PathBuf>,
    /// Machine-readable output.
    #[arg(long)]
    json: bool,
}

#[derive(clap::ValueEnum, Clone, Copy)]
enum What {
    /// Point-cloud readers: ASCII XYZ, binary PLY, LAS.
    Io,
}

#[derive(Serialize)]
struct Row {
    tool: String,
    format: String,
    seconds: f64,
    points: usize,
    mpoints_per_s: f64,
    mb_per_s: f64,
}

#[derive(Serialize)]
struct BenchReport {
    points: usize,
    files: Vec<(String, u64)>,
    rows: Vec<Row>,
    ratios: Vec<(String, f64)>,
    missing_peers: Vec<String>,
}

/// A deterministic cloud shaped like a scanned bridge surface at projected coordinates, 4 decimals.
fn generated(n: usize) -> PointCloud {
    let frame = Frame::around_quanta([512_345, 6_612_345, 250].map(|m| m * QUANTA_PER_METRE));
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let xyz = (0..n)
        .map(|_| {
            let (u, v) = (next() * 130.0, next() * 33.5);
            let z = 18.0 + 0.2 * (v / 33.5 - 0.5).abs() + 3.0 * (u / 130.0 * std::f64::consts::PI).sin();
            // Round to 0.1 mm like a 4-decimal export.
            let q = |m: f64| ((m * 1e4).round() as i32) * 10;
            [q(u - 65.0), q(v - 16.0), q(z - 18.0)]
        })
        .collect();
    PointCloud::new(frame, xyz)
}

fn time_best<F: FnMut() -> Result<usize>>(repeat: usize, mut f: F) -> Result<(f64, usize)> {
    let mut best = f64::INFINITY;
    let mut n = 0;
    for _ in 0..repeat.max(1) {
        let t = Instant::now();
        n = f()?;
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok((best, n))
}

fn ensure_files(dir: &Path, n: usize) -> Result<[PathBuf; 3]> {
    let files = [dir.join("bench.xyz"), dir.join("bench.ply"), dir.join("bench.las")];
    let stamp = dir.join("points.txt");
    let fresh = std::fs::read_to_string(&stamp).ok().and_then(|s| s.trim().parse::<usize>().ok()) == Some(n)
        && files.iter().all(|f| f.exists());
    if !fresh {
        eprintln!("generating {n} points in {} …", dir.display());
        let cloud = generated(n);
        for f in &files {
            io::write(f, &cloud, &WriteOptions::default())?;
        }
        asbuilt::base::atomic::write_bytes(&stamp, format!("{n}\n").as_bytes())?;
    }
    Ok(files)
}

pub fn run(a: Args) -> Result<()> {
    let What::Io = a.what;
    let files = ensure_files(&a.dir, a.points)?;
    let size = |p: &Path| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0);
    let mut rows = Vec::new();
    let row = |tool: &str, format: &str, secs: f64, points: usize, bytes: u64| Row {
        tool: tool.into(),
        format: format.into(),
        seconds: secs,
        points,
        mpoints_per_s: points as f64 / secs / 1e6,
        mb_per_s: bytes as f64 / secs / 1e6,
    };
    for f in &files {
        let fmt = f.extension().and_then(|e| e.to_str()).unwrap_or("?").to_string();
        let (secs, n) = time_best(a.repeat, || io::read(f, &ReadOptions::default()).map(|c| c.len()))?;
        if n != a.points {
            return Err(Error::Usage(format!("{} read back {n} points, expected {}", f.display(), a.points)));
        }
        rows.push(row("asbuilt", &fmt, secs, n, size(f)));
    }
    let mut missing = Vec::new();
    if let Some(py) = &a.python {
        let (peer_rows, miss) = run_peers(py, &a.dir, a.repeat, &files)?;
        for (tool, fmt, secs, n) in peer_rows {
            // The raw read counts bytes, not points; it is a floor for the PLY file's read time.
            let n = if tool == "raw read" { a.points } else { n };
            let bytes = files
                .iter()
                .find(|f| f.extension().and_then(|e| e.to_str()) == Some(fmt.as_str()))
                .map_or(0, |f| size(f));
            rows.push(row(&tool, &fmt, secs, n, bytes));
        }
        missing = miss;
    }
    let ratios = ratios(&rows);
    let report = BenchReport {
        points: a.points,
        files: files.iter().map(|f| (f.display().to_string(), size(f))).collect(),
        rows,
        ratios,
        missing_peers: missing,
    };
    if a.json {
        return super::print_json(&report);
    }
    println!("{:<10} {:<6} {:>9} {:>10} {:>9}", "tool", "format", "seconds", "Mpoints/s", "MB/s");
    for r in &report.rows {
        println!("{:<10} {:<6} {:>9.3} {:>10.1} {:>9.0}", r.tool, r.format, r.seconds, r.mpoints_per_s, r.mb_per_s);
    }
    for (what, x) in &report.ratios {
        if *x >= 1.0 {
            println!("{what}: asbuilt is {x:.1}× faster");
        } else {
            println!("{what}: asbuilt is {:.1}× slower", 1.0 / x);
        }
    }
    if !report.missing_peers.is_empty() {
        println!("not measured (not installed): {}", report.missing_peers.join(", "));
    }
    Ok(())
}

/// asbuilt's speed-up over each peer on the same format.
fn ratios(rows: &[Row]) -> Vec<(String, f64)> {
    let ours = |fmt: &str| rows.iter().find(|r| r.tool == "asbuilt" && r.format == fmt).map(|r| r.seconds);
    rows.iter()
        .filter(|r| r.tool != "asbuilt" && r.tool != "raw read")
        .filter_map(|r| ours(&r.format).map(|s| (format!("{} vs {}", r.format, r.tool), r.seconds / s)))
        .collect()
}

type PeerRows = (Vec<(String, String, f64, usize)>, Vec<String>);

fn run_peers(py: &Path, dir: &Path, repeat: usize, files: &[PathBuf; 3]) -> Result<PeerRows> {
    let script = dir.join("bench_peers.py");
    asbuilt::base::atomic::write_bytes(&script, include_str!("../../scripts/bench_peers.py").as_bytes())?;
    let out = std::process::Command::new(py)
        .arg(&script)
        .arg(repeat.to_string())
        .args(files.iter())
        .output()
        .map_err(|e| Error::io(py, "run", e))?;
    if !out.status.success() {
        return Err(Error::Usage(format!("peer benchmark failed: {}", String::from_utf8_lossy(&out.stderr))));
    }
    let v: serde_json::Value =
        serde_json::from_slice(&out.stdout).map_err(|e| Error::Usage(format!("peer benchmark output: {e}")))?;
    let mut rows = Vec::new();
    if let Some(t) = v["timings"].as_object() {
        for (k, r) in t {
            let (tool, fmt) = k.split_once('/').unwrap_or((k, "?"));
            rows.push((
                tool.to_string(),
                fmt.to_string(),
                r["seconds"].as_f64().unwrap_or(f64::NAN),
                r["points"].as_u64().unwrap_or(0) as usize,
            ));
        }
    }
    let missing = v["missing"]
        .as_array()
        .map(|a| a.iter().filter_map(|m| m.as_str().map(String::from)).collect())
        .unwrap_or_default();
    Ok((rows, missing))
}
