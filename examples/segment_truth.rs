//! Precision/recall and time of `segment::segment` on synthetic scans: `cargo run --release --example
//! segment_truth -- [small|dade] [SEEDS...] [segment.KEY=VALUE...]` (default: small, seeds 1 2 3;
//! `CONFUSION=1` prints found × truth counts).

// Example driver, run by hand on generated data: a failed unwrap stops the run with its message.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use asbuilt::segment::{self, SegmentOptions};
use asbuilt::synth::{self, Preset, SynthOptions};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let preset = if args.first().map(String::as_str) == Some("dade") { Preset::Dade } else { Preset::Small };
    let seeds: Vec<u64> = args.iter().skip(1).filter_map(|s| s.parse().ok()).collect();
    let sets: Vec<String> = args.iter().filter(|a| a.contains('=')).cloned().collect();
    let overrides = asbuilt::config::Overrides::parse(&sets).expect("KEY=VALUE");
    let opts: SegmentOptions =
        asbuilt::config::parse(std::path::Path::new("(args)"), "", &overrides).expect("options").segment;
    let seeds = if seeds.is_empty() { vec![1, 2, 3] } else { seeds };
    for seed in seeds {
        let s = synth::generate(&SynthOptions { preset, seed, ..SynthOptions::default() }).expect("synth");
        let truth = s.merged.label().expect("truth").to_vec();
        let mut cloud = s.merged.clone();
        cloud.set_label(vec![0; cloud.len()]);
        let t = Instant::now();
        let seg = segment::segment(&cloud, &opts).expect("segment");
        let dt = t.elapsed().as_secs_f64();
        println!(
            "{preset:?} seed {seed}: {} points, segmented in {dt:.2} s, {} piers, {} footings",
            cloud.len(),
            seg.report.piers.len(),
            seg.report.footings.len()
        );
        print!("{}", segment::truth::table(&segment::truth::compare(&truth, &seg.labels)));
        if std::env::var_os("CONFUSION").is_some() {
            let mut m = std::collections::BTreeMap::new();
            for (&t, &p) in truth.iter().zip(&seg.labels) {
                *m.entry((p, t)).or_insert(0usize) += 1;
            }
            for ((p, t), k) in m {
                println!("  found {:>3} truth {:>3}: {k}", p, t);
            }
        }
        for w in &seg.report.warnings {
            println!("  warning: {w}");
        }
    }
}
