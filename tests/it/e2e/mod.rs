//! `asbuilt run` end to end on one small synthetic survey with two planted defects, run twice, with one
//! and with two worker threads. The survey's truth (truth.json: the bridge's parameters, the planted
//! defects' centres) is what the outputs are held to, never asbuilt's own report alone.
//!
//! The project name carries an apostrophe and a non-ASCII letter, as real bridge names do ("Pont de
//! l'Île"): it must reach every output intact.

use crate::common::{bin, run_ok, scratch, stderr};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

mod determinism;
mod names;
mod truth;

/// The bridge name of the runs: an apostrophe (STEP doubles it) and a letter outside ASCII (STEP writes
/// it as `\X2\00CE\X0\`).
pub const NAME: &str = "Pont de l'Île";

/// Every output format `run` can write.
const FORMATS: &str = r#"output.formats=["ifc4","ifc4x3","glb","gltf","usd","xlsx","csv","json"]"#;

pub struct Runs {
    /// The synthetic survey: segmented/, truth.json.
    pub synth: PathBuf,
    /// `run`'s output folder with `RAYON_NUM_THREADS=1` and with `=2`.
    pub one: PathBuf,
    pub two: PathBuf,
}

/// The survey and both runs, made once for every test of this module.
pub fn runs() -> &'static Runs {
    static RUNS: OnceLock<Runs> = OnceLock::new();
    RUNS.get_or_init(|| {
        let d = scratch("e2e", "runs");
        // A girder spall and a pier bulge, as in tests/python/test_bcf.py; a coarser step keeps it quick.
        run_ok(
            &[
                "synth",
                "--preset",
                "small",
                "--step",
                "0.3",
                "--out",
                "synth",
                "--defect",
                "spall:girder:left:8:0.4:40",
                "--defect",
                "bulge:pier_1:left:2:0.3:30",
            ],
            &d,
        );
        let mut outs = Vec::new();
        for threads in ["1", "2"] {
            // Same relative paths from two folders, so paths written into run.json and report.json agree.
            let cwd = d.join(format!("threads{threads}"));
            std::fs::create_dir_all(&cwd).unwrap();
            let name = format!("project.name={NAME}");
            let args = ["--set", &name, "--set", FORMATS, "run", "--segmented", "../synth/segmented", "--out", "out"];
            let o = bin()
                .args(args)
                .args(["--epsg", "25832"])
                .current_dir(&cwd)
                .env("RAYON_NUM_THREADS", threads)
                .output()
                .expect("asbuilt runs");
            assert!(o.status.success(), "run with {threads} thread(s): {}", stderr(&o));
            outs.push(cwd.join("out"));
        }
        let two = outs.pop().unwrap();
        let one = outs.pop().unwrap();
        Runs { synth: d.join("synth"), one, two }
    })
}

pub fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Every file under `dir`, relative path → bytes, in a stable order.
pub fn files(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                todo.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

/// The entries of a zip archive (xlsx, BCF), name → bytes.
pub fn unzip(bytes: &[u8]) -> Vec<(String, Vec<u8>)> {
    use std::io::Read;
    let mut z = zip::ZipArchive::new(std::io::Cursor::new(bytes)).expect("a zip archive");
    (0..z.len())
        .map(|i| {
            let mut f = z.by_index(i).unwrap();
            let mut v = Vec::new();
            f.read_to_end(&mut v).unwrap();
            (f.name().map(|n| n.to_string()).unwrap_or_default(), v)
        })
        .collect()
}
