//! Helpers shared by the integration tests.
#![allow(dead_code)]

use asbuilt::ifc;
use asbuilt::model::{self, Model, sample};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// tests/data/elements_small.json: the sample bridge's element definitions (the sample builder's output).
pub fn sample_elements() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/elements_small.json")
}

/// The sample bridge modelled with the default options.
pub fn sample_model() -> Model {
    model::build(&sample::small_bridge(), &model::ModelOptions::default()).unwrap()
}

/// What the model files of the sample carry besides the model, as the default configuration gives it for
/// elements_small.json (concrete class C35/45, not inspected), stamped `time_stamp`.
pub fn export_options(time_stamp: &str) -> ifc::ExportOptions {
    ifc::ExportOptions {
        time_stamp: time_stamp.into(),
        concrete_class: Some("C35/45".into()),
        source: "elements_small.json".into(),
        deviations: Default::default(),
    }
}

/// The `asbuilt` binary cargo built for this test run, with no arguments yet: the one place that names it.
pub fn command() -> Command {
    Command::new(env!("CARGO_BIN_EXE_asbuilt"))
}

/// The binary with progress bars off (`--quiet`), so stderr holds only messages the tests can assert on.
pub fn bin() -> Command {
    let mut c = command();
    c.arg("--quiet");
    c
}

/// Runs `asbuilt --quiet ARGS` in `cwd` and returns what it printed and its exit status.
pub fn run(args: &[&str], cwd: &Path) -> Output {
    bin().args(args).current_dir(cwd).output().expect("the asbuilt binary runs")
}

/// `asbuilt --quiet ARGS` in `cwd` that must exit 0 (the assertion shows its stderr); its output.
pub fn run_ok(args: &[&str], cwd: &Path) -> Output {
    let o = run(args, cwd);
    assert!(o.status.success(), "asbuilt {} failed:\n{}", args.join(" "), stderr(&o));
    o
}

/// The process's stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh, empty folder for one test of one suite (removed and made again, so reruns start clean), under
/// cargo's per-target scratch folder (target/tmp): reruns reuse it and nothing piles up in /tmp.
pub fn scratch(suite: &str, test: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("asbuilt-{suite}-{test}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Small deterministic generator (xorshift64*), so failures reproduce and the tests need no extra crates.
pub struct Rng(pub u64);

impl Rng {
    pub fn u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [0, 1).
    pub fn f01(&mut self) -> f64 {
        (self.u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [-1, 1).
    pub fn signed(&mut self) -> f64 {
        2.0 * self.f01() - 1.0
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f01()
    }
}
