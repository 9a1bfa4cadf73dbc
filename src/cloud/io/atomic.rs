//! All-or-nothing file writes.
//!
//! Output goes to a hidden temporary file in the destination folder, is flushed and synced, then
//! renamed over the destination — a crash or an error leaves either the old file or the new one, never
//! half of one. Registering the inputs of a run lets writers refuse to replace them.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

static INPUTS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Records a file as an input of this run: no writer of this process may replace it.
pub fn protect_input(path: &Path) {
    if let Ok(p) = path.canonicalize() {
        INPUTS.lock().expect("input list").push(p);
    }
}

fn is_protected(path: &Path) -> bool {
    let Ok(p) = path.canonicalize() else { return false };
    INPUTS.lock().expect("input list").contains(&p)
}

/// Fails if `path` is an input of this run.
pub fn check_not_input(path: &Path) -> Result<()> {
    if is_protected(path) {
        return Err(Error::Usage(format!("refusing to overwrite input file {}", path.display())));
    }
    Ok(())
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.partial", std::process::id()))
}

/// Writes `path` through `body`, which receives a buffered writer; the file appears only when `body`
/// succeeded and everything is on disk.
pub fn write_with<F>(path: &Path, body: F) -> Result<()>
where
    F: FnOnce(&mut BufWriter<&File>) -> Result<()>,
{
    write_file_with(path, |file| {
        let mut w = BufWriter::with_capacity(1 << 20, file);
        body(&mut w)?;
        w.flush().map_err(|e| Error::io(path, "write", e))?;
        Ok(())
    })
}

/// Like [`write_with`] but hands the raw file to `body` (for libraries that buffer or seek themselves).
pub fn write_file_with<F>(path: &Path, body: F) -> Result<()>
where
    F: FnOnce(&File) -> Result<()>,
{
    check_not_input(path)?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "create folder", e))?;
    }
    let tmp = temp_path(path);
    let result = (|| {
        let file = File::create(&tmp).map_err(|e| Error::io(&tmp, "create", e))?;
        body(&file)?;
        file.sync_all().map_err(|e| Error::io(&tmp, "sync", e))?;
        std::fs::rename(&tmp, path).map_err(|e| Error::io(path, "rename into place", e))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes bytes all-or-nothing.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    write_with(path, |w| w.write_all(bytes).map_err(|e| Error::io(path, "write", e)))
}

/// Maps an I/O error of a writer into the crate error for `path`.
pub fn werr(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| Error::io(path, "write", e)
}
