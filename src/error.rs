//! One error type for the whole toolkit.
//!
//! Every error that stems from user input names the file and, where it makes sense, the line
//! (text formats), the record (binary formats: point index, scan index) or the byte offset, plus a
//! reason a person can act on. The binary prints it and exits non-zero; nothing panics on bad input.

use std::fmt;
use std::path::{Path, PathBuf};

/// Where in an input file something went wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Location {
    /// Nowhere in particular (whole-file problems such as an unknown extension).
    File,
    /// 1-based line number of a text file.
    Line(u64),
    /// 0-based record (point, element, scan) of a binary file, with what kind of record it is.
    Record {
        /// What a record is in this format ("point", "scan", "element"), for the message.
        kind: &'static str,
        /// 0-based index of the record.
        index: u64,
    },
    /// The file header.
    Header,
    /// A byte offset into a binary file.
    Byte(u64),
    /// A key in a configuration file (dotted path).
    Key(String),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::File => Ok(()),
            Location::Line(n) => write!(f, ":{n}"),
            Location::Record { kind, index } => write!(f, ": {kind} {index}"),
            Location::Header => write!(f, ": header"),
            Location::Byte(b) => write!(f, ": byte {b}"),
            Location::Key(k) => write!(f, ": key `{k}`"),
        }
    }
}

/// Every error of the library; its `Display` is the one-line message the binary prints.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The operating system refused an operation on a file.
    #[error("{}: {action}: {source}", path.display())]
    Io {
        /// The file or folder the operation was on.
        path: PathBuf,
        /// What was attempted ("read", "write", "create folder", …), for the message.
        action: &'static str,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The content of an input file is wrong.
    #[error("{}{location}: {reason}", path.display())]
    Input {
        /// The input file.
        path: PathBuf,
        /// Where in the file.
        location: Location,
        /// What is wrong, in words a person can act on.
        reason: String,
    },
    /// The user asked for something that cannot be done (bad flag combination, unsupported option).
    #[error("{0}")]
    Usage(String),
    /// An invariant of asbuilt itself broke (a serialiser refused a value it built, an index it made lost
    /// an entry): a bug to report, not something the user can fix by changing the input. The message says
    /// which invariant.
    #[error("internal error (please report): {0}")]
    Internal(String),
}

/// The library's result type, with [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// An [`Error::Io`] for `action` ("read", "write", …) on `path`.
    pub fn io(path: &Path, action: &'static str, source: std::io::Error) -> Self {
        Error::Io { path: path.to_path_buf(), action, source }
    }
    /// An [`Error::Input`] at `location` of `path`.
    pub fn input(path: &Path, location: Location, reason: impl Into<String>) -> Self {
        Error::Input { path: path.to_path_buf(), location, reason: reason.into() }
    }
    /// An [`Error::Input`] at 1-based `line` of a text file.
    pub fn at_line(path: &Path, line: u64, reason: impl Into<String>) -> Self {
        Self::input(path, Location::Line(line), reason)
    }
    /// An [`Error::Input`] at 0-based record `index` (a `kind`: "point", "scan", …) of a binary file.
    pub fn at_record(path: &Path, kind: &'static str, index: u64, reason: impl Into<String>) -> Self {
        Self::input(path, Location::Record { kind, index }, reason)
    }
    /// An [`Error::Input`] in the header of `path`.
    pub fn in_header(path: &Path, reason: impl Into<String>) -> Self {
        Self::input(path, Location::Header, reason)
    }
    /// An [`Error::Input`] about `path` as a whole (no line or record to name).
    pub fn in_file(path: &Path, reason: impl Into<String>) -> Self {
        Self::input(path, Location::File, reason)
    }
    /// An [`Error::Internal`]: `what` names the invariant that broke.
    pub fn internal(what: impl Into<String>) -> Self {
        Error::Internal(what.into())
    }
}

thread_local! {
    /// Depth of [`guard_panics`] calls on this thread: panics inside are expected and reported as errors.
    static GUARDED: std::cell::Cell<u32> = const { std::cell::Cell::new(0) };
}

/// Runs a call into a third-party decoder that may panic on corrupt input (the `laz` decoders assert on
/// impossible symbols, the `e57` crate indexes without checks) and turns a panic into `Err(None)`, so bad
/// input stays an error with a file name instead of a crash. The panic hook of [`install_panic_hook`]
/// keeps such expected panics off stderr.
pub fn guard_panics<T, E>(f: impl FnOnce() -> std::result::Result<T, E>) -> std::result::Result<T, Option<E>> {
    GUARDED.with(|g| g.set(g.get() + 1));
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    GUARDED.with(|g| g.set(g.get() - 1));
    match r {
        Ok(r) => r.map_err(Some),
        Err(_) => Err(None),
    }
}

/// Installs a panic hook that stays silent for panics caught by [`guard_panics`] and reports all others
/// as the default hook does.
pub fn install_panic_hook() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if GUARDED.with(|g| g.get()) == 0 {
            default(info);
        }
    }));
}
