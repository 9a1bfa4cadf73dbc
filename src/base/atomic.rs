//! All-or-nothing file writes.
//!
//! Output goes to a hidden temporary file in the destination folder, is flushed and synced, then
//! renamed over the destination — a crash or an error leaves either the old file or the new one, never
//! half of one. Registering the inputs of a run lets writers refuse to replace them.
//!
//! # Inputs are compared by identity
//! An input is remembered by what the file *is* (device and inode, which every path to it shares: `..`,
//! symbolic links, hard links, bind mounts), not by a canonical path string. Canonicalising fails while an
//! output folder does not exist yet (`seg/new/../pier_2.ply` has no canonical form before `seg/new` is
//! created), which is how such an output used to slip past the guard. The check runs on the destination
//! as given before anything is created, and again after its folders exist, then on the folder's identity
//! plus the file name (so a destination that does not exist yet but names an input's place — an input
//! that another writer of this run already moved away — is refused too).
//!
//! # Transactions
//! A command that writes several files (a `run`: elements.json, the workbook, IFC, glTF, reports) opens a
//! [`Transaction`]: every write of the process then stops at its synced temporary file, and
//! [`Transaction::commit`] renames them all into place only when the command succeeded. A failing command
//! leaves the previous outputs as they were, all of them, instead of a new elements.json beside an old IFC.
//! Dropping an uncommitted transaction deletes its temporary files.
//!
//! # Stale temporary files
//! A process killed mid-write leaves `.NAME.PID.partial`. Before writing `NAME`, a later run removes
//! those of its folder whose process no longer exists and which belong to the same user: they are dead
//! copies of the file this run is about to write, so no one else can own them.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// What a file is, whatever path leads to it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Identity {
    dev: u64,
    ino: u64,
}

#[cfg(unix)]
fn identity(path: &Path) -> Option<Identity> {
    use std::os::unix::fs::MetadataExt;
    // `metadata` follows symbolic links: a link to an input is the input.
    let m = std::fs::metadata(path).ok()?;
    Some(Identity { dev: m.dev(), ino: m.ino() })
}

#[cfg(not(unix))]
fn identity(path: &Path) -> Option<Identity> {
    // No inode numbers: fall back on the canonical path, hashed into the same shape.
    use std::hash::{Hash, Hasher};
    let p = path.canonicalize().ok()?;
    let mut h = std::collections::hash_map::DefaultHasher::new();
    p.hash(&mut h);
    Some(Identity { dev: 0, ino: h.finish() })
}

/// An input of this run: the file itself and, when it has one, its folder and name.
#[derive(Debug, Clone)]
struct Input {
    file: Identity,
    place: Option<(Identity, std::ffi::OsString)>,
    shown: PathBuf,
}

static INPUTS: Mutex<Vec<Input>> = Mutex::new(Vec::new());

fn inputs() -> std::sync::MutexGuard<'static, Vec<Input>> {
    // A panic while holding the lock cannot leave the list half-written (pushes are atomic), so a
    // poisoned lock is still a good list.
    INPUTS.lock().unwrap_or_else(|p| p.into_inner())
}

/// The folder of `path` (`.` for a bare name).
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Where `path` lives: its folder's identity and its file name, when both exist.
fn place(path: &Path) -> Option<(Identity, std::ffi::OsString)> {
    let name = path.file_name()?.to_os_string();
    Some((identity(folder_of(path))?, name))
}

/// Records a file as an input of this run: no writer of this process may replace it, through any path.
pub fn protect_input(path: &Path) {
    let Some(file) = identity(path) else { return };
    let place = if path.is_dir() { None } else { place(path) };
    inputs().push(Input { file, place, shown: path.to_path_buf() });
}

/// The input `path` stands for, if any.
fn input_behind(path: &Path) -> Option<PathBuf> {
    let list = inputs();
    if list.is_empty() {
        return None;
    }
    if let Some(id) = identity(path)
        && let Some(i) = list.iter().find(|i| i.file == id)
    {
        return Some(i.shown.clone());
    }
    // `..` after a folder that does not exist resolves only once the folder does; `place` is checked
    // by the caller again after creating folders.
    let here = place(path)?;
    list.iter().find(|i| i.place.as_ref() == Some(&here)).map(|i| i.shown.clone())
}

/// Fails if `path` is an input of this run (the same file through any path).
pub fn check_not_input(path: &Path) -> Result<()> {
    match input_behind(path) {
        Some(input) if input == path => {
            Err(Error::Usage(format!("refusing to overwrite input file {}", path.display())))
        }
        Some(input) => Err(Error::Usage(format!(
            "refusing to overwrite input file {} (the output {} is the same file)",
            input.display(),
            path.display()
        ))),
        None => Ok(()),
    }
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.partial", std::process::id()))
}

/// Removes `.NAME.PID.partial` files beside `path` left by processes that no longer exist and belonged
/// to this user (see the module docs). Failures are ignored: a stale file is untidy, not wrong.
#[cfg(unix)]
#[allow(unsafe_code)] // libc::geteuid and libc::kill(pid, 0): queries with no memory effect
fn remove_stale_partials(path: &Path) {
    use std::os::unix::fs::MetadataExt;
    let Some(name) = path.file_name().map(|n| n.to_string_lossy().into_owned()) else { return };
    let prefix = format!(".{name}.");
    let Ok(entries) = std::fs::read_dir(folder_of(path)) else { return };
    // SAFETY: geteuid has no preconditions and cannot fail.
    let me = unsafe { libc::geteuid() };
    for e in entries.flatten() {
        let file_name = e.file_name();
        let Some(rest) =
            file_name.to_str().and_then(|f| f.strip_prefix(&prefix)).and_then(|r| r.strip_suffix(".partial"))
        else {
            continue;
        };
        let Ok(pid) = rest.parse::<i32>() else { continue };
        if pid <= 0 || pid as u32 == std::process::id() {
            continue;
        }
        let Ok(meta) = e.path().symlink_metadata() else { continue };
        if !meta.is_file() || meta.uid() != me {
            continue;
        }
        // SAFETY: signal 0 sends nothing; it only asks whether the process exists.
        let alive =
            unsafe { libc::kill(pid, 0) } == 0 || std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH);
        if !alive {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

#[cfg(not(unix))]
fn remove_stale_partials(_path: &Path) {}

// ---------------------------------------------------------------------------------------------
// Transactions
// ---------------------------------------------------------------------------------------------

/// Files written while a transaction is open: (temporary file, destination), in write order.
static STAGED: Mutex<Option<Vec<(PathBuf, PathBuf)>>> = Mutex::new(None);

fn staged() -> std::sync::MutexGuard<'static, Option<Vec<(PathBuf, PathBuf)>>> {
    STAGED.lock().unwrap_or_else(|p| p.into_inner())
}

/// All writes of the process between [`Transaction::begin`] and [`Transaction::commit`] appear together,
/// or not at all (see the module docs).
#[must_use = "an uncommitted transaction discards its files when dropped"]
pub struct Transaction {
    open: bool,
}

impl Transaction {
    /// Opens the transaction; fails if one is open already (they do not nest).
    pub fn begin() -> Result<Transaction> {
        let mut s = staged();
        if s.is_some() {
            return Err(Error::internal("a write transaction is already open on this thread"));
        }
        *s = Some(Vec::new());
        Ok(Transaction { open: true })
    }

    /// Moves every file written so far into place, keeping the transaction open for more (a command
    /// that reads back what an earlier stage wrote commits that stage first).
    pub fn commit_so_far() -> Result<()> {
        let files = match staged().as_mut() {
            Some(list) => std::mem::take(list),
            None => return Ok(()),
        };
        move_into_place(files)
    }

    /// Moves every written file into place and closes the transaction.
    pub fn commit(mut self) -> Result<()> {
        self.open = false;
        let files = staged().take().unwrap_or_default();
        move_into_place(files)
    }
}

fn move_into_place(files: Vec<(PathBuf, PathBuf)>) -> Result<()> {
    let mut result = Ok(());
    for (tmp, dest) in files {
        if result.is_ok() {
            result = std::fs::rename(&tmp, &dest).map_err(|e| Error::io(&dest, "rename into place", e));
        }
        if result.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
    }
    result
}

impl Drop for Transaction {
    fn drop(&mut self) {
        if self.open
            && let Some(files) = staged().take()
        {
            for (tmp, _) in files {
                let _ = std::fs::remove_file(tmp);
            }
        }
    }
}

/// The file to read for `path` in this process: the finished temporary file when `path` was written in
/// the open transaction and is not in place yet, else `path` itself (a stage that reads what an earlier
/// stage of the same command wrote, as the BCF step reads the IFC file).
pub fn pending(path: &Path) -> PathBuf {
    let s = staged();
    s.as_ref()
        .and_then(|list| list.iter().rev().find(|(_, dest)| dest == path))
        .map_or_else(|| path.to_path_buf(), |(tmp, _)| tmp.clone())
}

/// Hands a finished temporary file to the open transaction, or renames it into place.
fn finish(tmp: PathBuf, path: &Path) -> Result<()> {
    let mut s = staged();
    match s.as_mut() {
        Some(list) => {
            // Writing the same destination twice keeps the one temporary file (same name), listed once.
            if !list.iter().any(|(t, _)| *t == tmp) {
                list.push((tmp, path.to_path_buf()));
            }
            Ok(())
        }
        None => {
            drop(s);
            std::fs::rename(&tmp, path).map_err(|e| Error::io(path, "rename into place", e))
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------------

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
    if path.is_dir() {
        return Err(Error::Usage(format!("{} is a folder; give a file name to write", path.display())));
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "create folder", e))?;
    }
    // Now that the folders exist, `..` and links in the path resolve: check again.
    check_not_input(path)?;
    remove_stale_partials(path);
    let tmp = temp_path(path);
    let result = (|| {
        let file = File::create(&tmp).map_err(|e| Error::io(&tmp, "create", e))?;
        body(&file)?;
        file.sync_all().map_err(|e| Error::io(&tmp, "sync", e))?;
        drop(file);
        finish(tmp.clone(), path)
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

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("asbuilt-atomic-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn inputs_are_refused_through_dotdot_links_and_hard_links() {
        let d = scratch("identity");
        let input = d.join("q.xyz");
        std::fs::write(&input, "1 2 3\n").unwrap();
        protect_input(&input);
        for other in [d.join("sub/../q.xyz"), d.join("new/deeper/../../q.xyz")] {
            let e = write_bytes(&other, b"x").unwrap_err().to_string();
            assert!(e.contains("refusing to overwrite input file"), "{e}");
        }
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(&input, d.join("link.xyz")).unwrap();
            std::fs::hard_link(&input, d.join("hard.xyz")).unwrap();
            assert!(write_bytes(&d.join("link.xyz"), b"x").is_err());
            assert!(write_bytes(&d.join("hard.xyz"), b"x").is_err());
        }
        assert_eq!(std::fs::read_to_string(&input).unwrap(), "1 2 3\n");
        write_bytes(&d.join("other.xyz"), b"fine").unwrap();
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn stale_partials_of_dead_processes_are_removed() {
        let d = scratch("stale");
        // PID 2^22 + 1 is above Linux's largest PID (pid_max ≤ 2^22), so no such process exists.
        let dead = d.join(".out.txt.4194305.partial");
        let unrelated = d.join(".other.txt.4194305.partial");
        std::fs::write(&dead, "half").unwrap();
        std::fs::write(&unrelated, "half").unwrap();
        write_bytes(&d.join("out.txt"), b"whole").unwrap();
        assert!(!dead.exists(), "the dead run's partial file of out.txt is gone");
        assert!(unrelated.exists(), "partial files of other names are not this write's");
        let _ = std::fs::remove_dir_all(&d);
    }
}
