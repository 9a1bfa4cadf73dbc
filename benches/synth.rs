//! Benchmark of `asbuilt synth`: the issue asks for ~5 million points in under 30 s on a 2-core machine.
//!
//! `cargo bench --bench synth` runs the `dade` preset at 5 million points and prints the time and counts;
//! `cargo bench --bench synth -- POINTS OUT_DIR` takes another target and also writes the outputs (all
//! clouds as XYZ) to look at, previews included; the words `missing-side` and `misregister` among the
//! arguments turn those options on.

// Benchmark driver, run by hand on generated data: a failed unwrap stops the run with its message.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use asbuilt::cloud::io::Format;
use asbuilt::synth::{self, Preset, SynthOptions};
use std::time::Instant;

fn main() {
    let all: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let flag = |name: &str| all.iter().any(|a| a == name);
    let args: Vec<&String> = all.iter().filter(|a| *a != "missing-side" && *a != "misregister").collect();
    let points = args.first().and_then(|a| a.parse().ok()).unwrap_or(5_000_000);
    let opts = SynthOptions {
        preset: Preset::Dade,
        points: Some(points),
        missing_side: flag("missing-side"),
        misregister: flag("misregister"),
        cloud_format: Some(Format::Xyz),
        ..SynthOptions::default()
    };
    let t = Instant::now();
    let s = synth::generate(&opts).expect("generate");
    let secs = t.elapsed().as_secs_f64();
    let rays: u64 = s.stations.iter().map(|r| r.rays).sum();
    println!(
        "synth dade: {} points ({} rays, {} stations, step {:.4}°) in {secs:.1} s on {} threads",
        s.merged.len(),
        rays,
        s.stations.len(),
        s.angular_step_deg,
        rayon::current_num_threads()
    );
    for (name, c) in &s.segmented {
        println!("  {name:12} {:>9} points", c.len());
    }
    if let Some(dir) = args.get(1) {
        let dir = dir.as_str();
        let t = Instant::now();
        let files = synth::write_outputs(&s, std::path::Path::new(dir)).expect("write");
        println!("wrote {} files to {dir} in {:.1} s", files.len(), t.elapsed().as_secs_f64());
    }
}
