//! The dependency rule of the module map (see the crate docs), checked on the source text so that it cannot
//! silently regress: a module of the library may import only modules listed before it in [`ORDER`], so the
//! imports follow the pipeline and form no cycle; the synthetic generator comes last, a leaf that no
//! production module imports; and of the binary's commands only the synth-facing ones use it.

use std::path::{Path, PathBuf};

/// The top-level modules of the library in dependency order: each may import only those before it.
const ORDER: [&str; 16] = [
    "error", "progress", "base", "cloud", "config", "element", "prep", "segment", "fit", "model", "ifc", "formats",
    "export", "inspect", "pipeline", "synth",
];

/// The commands of the binary (`src/cli/`) that may use `synth`: the ones that generate a synthetic survey
/// (`fit --truth` reads a truth record through `fit::truth`, which needs no generator).
const SYNTH_COMMANDS: [&str; 2] = ["synth.rs", "demo.rs"];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The top-level modules a source text names after `root::` (`crate` or `asbuilt`), comments left out:
/// `root::a::…` and each item of `root::{a::…, b}`. Macro invocations (`crate::entities!`) name no module.
fn imports(text: &str, root: &str) -> Vec<(usize, String)> {
    let pat = format!("{root}::");
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let code = line.trim_start();
        if code.starts_with("//") {
            continue;
        }
        let mut rest = code;
        while let Some(i) = rest.find(&pat) {
            let before = rest[..i].chars().next_back();
            rest = &rest[i + pat.len()..];
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue; // `foo_crate::` or the like
            }
            let idents: Vec<&str> = if let Some(group) = rest.strip_prefix('{') {
                let end = group.find('}').unwrap_or(group.len());
                group[..end].split(',').map(|item| item.trim().split("::").next().unwrap_or("")).collect()
            } else {
                let end = rest.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(rest.len());
                if rest[end..].starts_with('!') { vec![] } else { vec![&rest[..end]] }
            };
            for id in idents {
                // Items of the crate root (`Error`, `Result`, `VERSION`, `PointCloud`) are no module.
                if id.starts_with(|c: char| c.is_ascii_lowercase()) && id != "self" {
                    out.push((n + 1, id.to_string()));
                }
            }
        }
    }
    out
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Every import under `src` that breaks the order, and how many library files were read.
fn violations(src: &Path) -> (usize, Vec<String>) {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let mut broken = Vec::new();
    let mut seen = 0;
    for f in &files {
        let rel = f.strip_prefix(src).unwrap();
        let top = rel.components().next().unwrap().as_os_str().to_string_lossy();
        let module = top.strip_suffix(".rs").unwrap_or(&top).to_string();
        if ["lib", "main", "cli", "layering"].contains(&module.as_str()) {
            continue;
        }
        let Some(rank) = ORDER.iter().position(|m| *m == module) else {
            broken.push(format!("{}: module `{module}` is not placed in layering::ORDER", rel.display()));
            continue;
        };
        seen += 1;
        let text = std::fs::read_to_string(f).unwrap();
        for (line, used) in imports(&text, "crate") {
            match ORDER.iter().position(|m| *m == used) {
                Some(r) if r < rank || used == module => {}
                Some(_) => broken.push(format!("{}:{line}: `{module}` imports the later `{used}`", rel.display())),
                None => broken.push(format!("{}:{line}: `crate::{used}` is not a module in ORDER", rel.display())),
            }
        }
    }
    (seen, broken)
}

#[test]
fn library_modules_import_only_earlier_modules() {
    let (seen, broken) = violations(&src());
    assert!(seen > 50, "only {seen} library files found under {}", src().display());
    assert!(broken.is_empty(), "dependency rule broken:\n{}", broken.join("\n"));
}

#[test]
fn a_planted_backward_import_is_found() {
    let dir = std::env::temp_dir().join(format!("asbuilt-layering-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("ifc")).unwrap();
    std::fs::write(dir.join("ifc/read.rs"), "use crate::model::Model;\nuse crate::inspect::Report;\n").unwrap();
    std::fs::write(dir.join("synth.rs"), "use crate::{inspect, pipeline::run};\n").unwrap();
    std::fs::write(dir.join("novel.rs"), "").unwrap();
    let (seen, broken) = violations(&dir);
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(seen, 2);
    assert_eq!(
        broken,
        [
            "ifc/read.rs:2: `ifc` imports the later `inspect`",
            "novel.rs: module `novel` is not placed in layering::ORDER"
        ]
    );
}

#[test]
fn only_the_synth_facing_commands_use_synth() {
    let mut files = Vec::new();
    rust_files(&src().join("cli"), &mut files);
    files.push(src().join("main.rs"));
    assert!(files.len() > 10, "the binary's sources are missing under {}", src().display());
    let mut broken = Vec::new();
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy();
        let text = std::fs::read_to_string(f).unwrap();
        for (line, used) in imports(&text, "asbuilt") {
            if used == "synth" && !SYNTH_COMMANDS.contains(&name.as_ref()) {
                broken.push(format!("{}:{line}", f.display()));
            }
        }
    }
    assert!(broken.is_empty(), "asbuilt::synth used outside {SYNTH_COMMANDS:?}:\n{}", broken.join("\n"));
}

#[test]
fn the_scanner_sees_paths_groups_and_skips_comments_and_macros() {
    let text = "use crate::{base::rng, Error, model::Model};\n// crate::synth in a comment\nlet x = \
                crate::ifc::guid::derive(a, b);\ncrate::entities! {\nmy_crate::x";
    let found: Vec<String> = imports(text, "crate").into_iter().map(|(_, m)| m).collect();
    assert_eq!(found, ["base", "model", "ifc"]);
}
