//! `asbuilt check-ids`: an IFC file against an IDS 1.0 file, delegated to ifctester in a Python environment.
//!
//! Why delegate: ifctester (IfcOpenShell) is the implementation the IDS 1.0 test suite is developed against;
//! the facets (entity with predefined type / ObjectType, attribute, classification, property with
//! data types and XSD restrictions, material, partOf over six relations) and their edge cases would be a
//! second, less tested checker here, on top of a second STEP reader. asbuilt only finds or makes the
//! environment, runs the check and prints the table.

use super::Context;
use asbuilt::base::atomic;
use asbuilt::{Error, Result};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The ifctester and IfcOpenShell versions installed into a managed environment (as tests/python pins them).
const PACKAGES: [&str; 2] = ["ifctester==0.9.0", "ifcopenshell==0.9.0.post1"];
const RUNNER: &str = include_str!("check_ids.py");

/// Check an IFC model against an IDS 1.0 file (buildingSMART Information Delivery Specification) and print
/// a pass/fail table per specification; exits 1 when a specification fails.
///
/// The check runs in ifctester. The Python interpreter is, in this order: --python, $ASBUILT_PYTHON,
/// ./.venv/bin/python, the managed environment in ~/.cache/asbuilt/ids-venv (created with
/// ifctester 0.9.0 when none of them has ifctester and python3 exists). A specification whose ifcVersion
/// does not list the model's schema does not apply to it (IDS 1.0) and is shown as n/a.
#[derive(clap::Args)]
#[command(after_help = "Examples:\n  \
    asbuilt check-ids out/bridge.ifc templates/ids/asbuilt-bridge.ids\n  \
    asbuilt check-ids out/bridge_ifc4x3.ifc authority.ids --json > ids-result.json")]
pub struct Args {
    /// The IFC model (IFC4 or IFC4X3).
    model: PathBuf,
    /// The IDS 1.0 file (asbuilt's delivery guarantees: templates/ids/asbuilt-bridge.ids).
    ids: PathBuf,
    /// Python interpreter with ifctester to use.
    #[arg(long, value_name = "FILE")]
    python: Option<PathBuf>,
    /// Print the result as JSON instead of the table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Deserialize, serde::Serialize)]
struct Outcome {
    schema: String,
    ids: String,
    specifications: Vec<Spec>,
}

#[derive(Debug, Deserialize, serde::Serialize)]
struct Spec {
    name: String,
    ifc_versions: Vec<String>,
    applies: bool,
    status: Option<bool>,
    applicable_elements: usize,
    failed_requirements: Vec<Failed>,
}

#[derive(Debug, Deserialize, serde::Serialize)]
struct Failed {
    requirement: String,
    failures: usize,
    first: String,
}

pub fn run(_ctx: &Context, a: Args) -> Result<()> {
    for p in [&a.model, &a.ids] {
        if !p.is_file() {
            return Err(Error::Usage(format!("{}: no such file", p.display())));
        }
    }
    atomic::protect_input(&a.model);
    let python = find_python(a.python.as_deref())?;
    let out = Command::new(&python)
        .arg("-c")
        .arg(RUNNER)
        .arg(&a.model)
        .arg(&a.ids)
        .output()
        .map_err(|e| Error::Usage(format!("{}: cannot run: {e}", python.display())))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let last = err.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("");
        return Err(Error::Usage(format!(
            "ifctester could not check {} against {}: {last}",
            a.model.display(),
            a.ids.display()
        )));
    }
    let outcome: Outcome =
        serde_json::from_slice(&out.stdout).map_err(|e| Error::Usage(format!("unexpected ifctester output: {e}")))?;
    if a.json {
        super::print_json(&outcome)?;
    } else {
        print!("{}", table(&outcome));
    }
    if outcome.specifications.iter().any(|s| s.status == Some(false)) {
        std::process::exit(1);
    }
    Ok(())
}

/// The pass/fail table, with the first failing element of each failed requirement.
fn table(o: &Outcome) -> String {
    let width = o.specifications.iter().map(|s| s.name.chars().count()).max().unwrap_or(13).max(13);
    let mut t = format!("{} ({}):\n{:<width$}  result  elements\n", o.ids, o.schema, "specification");
    for s in &o.specifications {
        let result = match s.status {
            Some(true) => "pass",
            Some(false) => "FAIL",
            None => "n/a",
        };
        let elements =
            if s.applies { s.applicable_elements.to_string() } else { format!("(for {})", s.ifc_versions.join(", ")) };
        t += &format!("{:<width$}  {result:<6}  {elements}\n", s.name);
        for f in &s.failed_requirements {
            t += &format!("{:<width$}    - {} ({} failing; first: {})\n", "", f.requirement, f.failures, f.first);
        }
    }
    let failed = o.specifications.iter().filter(|s| s.status == Some(false)).count();
    let passed = o.specifications.iter().filter(|s| s.status == Some(true)).count();
    t += &format!("{passed} passed, {failed} failed\n");
    t
}

fn has_ifctester(python: &Path) -> bool {
    Command::new(python).args(["-c", "import ifctester, ifcopenshell"]).output().is_ok_and(|o| o.status.success())
}

fn managed_env() -> Option<PathBuf> {
    let cache = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?;
    Some(cache.join("asbuilt").join("ids-venv"))
}

/// The interpreter to run ifctester with; creates the managed environment when needed.
fn find_python(explicit: Option<&Path>) -> Result<PathBuf> {
    if let Some(p) = explicit {
        return if has_ifctester(p) {
            Ok(p.to_path_buf())
        } else {
            Err(Error::Usage(format!("--python {}: cannot import ifctester and ifcopenshell with it", p.display())))
        };
    }
    let env = managed_env();
    let candidates = [
        std::env::var_os("ASBUILT_PYTHON").map(PathBuf::from),
        Some(PathBuf::from(".venv/bin/python")),
        env.as_ref().map(|e| e.join("bin/python")),
    ];
    if let Some(p) = candidates.iter().flatten().find(|p| has_ifctester(p)) {
        return Ok(p.clone());
    }
    let Some(env) = env else {
        return Err(Error::Usage(
            "no HOME or XDG_CACHE_HOME for the managed ifctester environment; use --python".into(),
        ));
    };
    let python3 = Command::new("python3").arg("--version").output();
    if !python3.is_ok_and(|o| o.status.success()) {
        return Err(Error::Usage(
            "check-ids runs the IDS check in ifctester (Python), and no python3 was found: install Python 3.9 or later, or point --python / ASBUILT_PYTHON at an interpreter that has ifctester".into(),
        ));
    }
    eprintln!("creating {} with {} (once)", env.display(), PACKAGES.join(", "));
    let ok = |c: &mut Command| c.status().is_ok_and(|s| s.success());
    if !ok(Command::new("python3").arg("-m").arg("venv").arg(&env))
        || !ok(Command::new(env.join("bin/pip"))
            .args(["install", "--quiet", "--disable-pip-version-check"])
            .args(PACKAGES))
    {
        return Err(Error::Usage(format!(
            "could not create the ifctester environment {} (python3 -m venv, then pip install {})",
            env.display(),
            PACKAGES.join(" ")
        )));
    }
    Ok(env.join("bin/python"))
}
