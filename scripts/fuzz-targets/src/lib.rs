//! One function per fuzz target: hand the bytes to a reader of asbuilt and let it return `Ok` or `Err`.
//! A panic, an abort (allocation failure), a hang or a crash is a finding; an error is the right answer
//! to bad input.
//!
//! The point-cloud readers take paths (they memory-map), so the bytes go to a file in /dev/shm (RAM) named
//! by the target's extension.

use std::path::{Path, PathBuf};

/// The targets, by name: what `scripts/fuzz` runs.
pub const TARGETS: &[&str] = &["ascii", "pts", "ptx", "ply", "las", "laz", "e57", "ifc", "elements", "config"];

fn scratch(ext: &str) -> PathBuf {
    let dir = if Path::new("/dev/shm").is_dir() { PathBuf::from("/dev/shm") } else { std::env::temp_dir() };
    dir.join(format!("asbuilt-fuzz-{}.{ext}", std::process::id()))
}

fn through_file<T>(ext: &str, data: &[u8], read: impl FnOnce(&Path) -> asbuilt::Result<T>) {
    let path = scratch(ext);
    if std::fs::write(&path, data).is_ok() {
        let _ = read(&path);
    }
}

/// Runs one input through `target`; unknown names panic (a usage error of the harness itself).
pub fn run(target: &str, data: &[u8]) {
    use asbuilt::cloud::io::{self, ReadOptions};
    let cloud = |ext: &str| through_file(ext, data, |p| io::read(p, &ReadOptions::default()));
    match target {
        "ascii" => cloud("xyz"),
        "pts" => cloud("pts"),
        "ptx" => cloud("ptx"),
        "ply" => cloud("ply"),
        "las" => cloud("las"),
        "laz" => cloud("laz"),
        "e57" => cloud("e57"),
        "ifc" => through_file("ifc", data, asbuilt::ifc::read::read),
        "elements" => through_file("json", data, asbuilt::element::ElementSet::read),
        "config" => {
            if let Ok(text) = std::str::from_utf8(data) {
                let _ = asbuilt::config::parse(Path::new("fuzz.toml"), text, &asbuilt::config::Overrides::default());
            }
        }
        other => panic!("unknown fuzz target `{other}` (known: {})", TARGETS.join(", ")),
    }
}

/// The target of a binary named `fuzz_NAME`.
pub fn target_of_binary() -> String {
    let exe = std::env::args().next().unwrap_or_default();
    let name = Path::new(&exe).file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    name.strip_prefix("fuzz_").unwrap_or(&name).to_string()
}

/// Replaying inputs without AFL: every file named, or every file of every folder named.
pub mod replay {
    /// Runs each input through `target`, printing its name first so a crash shows which one.
    pub fn main(target: &str) {
        let mut n = 0;
        for arg in std::env::args().skip(1) {
            let p = std::path::PathBuf::from(arg);
            let mut files: Vec<_> = if p.is_dir() {
                std::fs::read_dir(&p).into_iter().flatten().flatten().map(|e| e.path()).filter(|f| f.is_file()).collect()
            } else {
                vec![p]
            };
            files.sort();
            for f in files {
                let data = std::fs::read(&f).unwrap_or_default();
                eprintln!("{target}: {}", f.display());
                super::run(target, &data);
                n += 1;
            }
        }
        eprintln!("{target}: {n} inputs, no crash");
    }
}
