//! IFC export end to end in Rust: the sample elements file, the written file's structure, determinism,
//! georeferencing numbers, refusal of bad input. (IfcOpenShell re-reads the file in tests/python/test_ifc.py.)

use asbuilt::element::ElementSet;
use asbuilt::export::ifc::{self, Ifc4};
use asbuilt::model::{self, Options, sample};
use std::path::{Path, PathBuf};
use std::process::Command;

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/elements_small.json")
}

fn tempdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("asbuilt-ifc-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// tests/data/elements_small.json is the sample builder's output; `ASBUILT_REGENERATE=1` rewrites it.
#[test]
fn sample_elements_file_equals_the_builder() {
    let built = sample::small_bridge();
    if std::env::var_os("ASBUILT_REGENERATE").is_some() {
        built.write(&data()).unwrap();
    }
    let read = ElementSet::read(&data()).unwrap();
    assert_eq!(read, built, "regenerate with ASBUILT_REGENERATE=1 cargo test --test ifc");
}
