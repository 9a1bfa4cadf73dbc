//! Command-line interface. Each subcommand lives in its own module and is a thin layer over the library:
//! parse flags, load the configuration, call the stage, print a human summary or `--json`.

mod bcf;
mod bench;
mod check_ids;
mod clean;
mod convert;
mod demo;
mod export;
mod fit;
mod info;
mod init;
mod inspect;
mod register;
mod run;
mod schema;
mod segment;
mod synth;

use asbuilt::config::{self, Overrides};
use asbuilt::{Error, Result};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "asbuilt",
    version,
    about = "Terrestrial laser scans of existing bridges → as-built BIM models (IFC, glTF, USD, Excel) with deviation reports.",
    long_about = "asbuilt turns terrestrial laser scans of an existing bridge into an as-built BIM model.\n\n\
        The pipeline: station scans → registration and cleaning → segmentation (girder, piers, foundation, terrain) → \
        fitting of characteristic parameters → element definitions (JSON) → solids → IFC4 / IFC 4.3, glTF, USD, Excel → \
        deviation analysis against tolerances.\n\n\
        Each stage is a subcommand, so you can stop, look at (and edit) the intermediate files, and go on.\n\
        Point clouds: .xyz .txt .csv .asc .pts .ptx .ply .las .laz .e57 (chosen by extension, or --format).\n\
        Projected coordinates (E≈5e5, N≈6.6e6 m) are kept to 10 µm.",
    after_help = "Start with `asbuilt init` to write a commented asbuilt.toml, or `asbuilt info SCAN` to look at a scan."
)]
struct Cli {
    /// No progress bars.
    #[arg(long, short, global = true)]
    quiet: bool,
    /// Project configuration (default: ./asbuilt.toml when it exists, else built-in defaults).
    #[arg(long, global = true, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Override a configuration key, e.g. --set fit.girder.slice_spacing=0.25 (repeatable).
    #[arg(long = "set", global = true, value_name = "KEY=VALUE")]
    set: Vec<String>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Demo(demo::Args),
    Run(run::Args),
    Info(info::Args),
    Convert(convert::Args),
    Fit(fit::Args),
    Init(init::Args),
    Schema(schema::Args),
    Synth(synth::Args),
    Bench(bench::Args),
    Export(export::Args),
    Inspect(inspect::Args),
    CheckIds(check_ids::Args),
    Bcf(bcf::Args),
    Segment(segment::Args),
    Register(register::Args),
    Clean(clean::Args),
}

/// What every subcommand gets besides its own flags.
pub struct Context {
    pub config_path: Option<PathBuf>,
    pub overrides: Overrides,
}

impl Context {
    pub fn config(&self) -> Result<config::Loaded> {
        config::load(self.config_path.as_deref(), &self.overrides)
    }
}

#[allow(unsafe_code)] // libc::signal, to restore SIGPIPE's default
pub fn main() -> ExitCode {
    asbuilt::error::install_panic_hook();
    // A closed stdout (`asbuilt info f.ply | head -1`) ends the process quietly, as it does every Unix
    // tool, instead of `println!` panicking on EPIPE (Rust ignores SIGPIPE by default).
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of one signal, before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    asbuilt::progress::set_quiet(cli.quiet);
    // Commands whose outputs belong together write them all or none (see `atomic::Transaction`); the
    // others write one file, or read back what they wrote (demo, synth, bench).
    let transactional = matches!(
        cli.command,
        Command::Run(_)
            | Command::Fit(_)
            | Command::Export(_)
            | Command::Inspect(_)
            | Command::Segment(_)
            | Command::Bcf(_)
            | Command::Clean(_)
            | Command::Convert(_)
    );
    let result = Overrides::parse(&cli.set).and_then(|overrides| {
        let ctx = Context { config_path: cli.config, overrides };
        let tx = if transactional { Some(asbuilt::base::atomic::Transaction::begin()?) } else { None };
        let result = match cli.command {
            Command::Demo(a) => demo::run(&ctx, a),
            Command::Run(a) => run::run(&ctx, a),
            Command::Info(a) => info::run(&ctx, a),
            Command::Convert(a) => convert::run(&ctx, a),
            Command::Fit(a) => fit::run(&ctx, a),
            Command::Init(a) => init::run(a),
            Command::Schema(a) => schema::run(a),
            Command::Synth(a) => synth::run(a),
            Command::Bench(a) => bench::run(a),
            Command::Export(a) => export::run(&ctx, a),
            Command::Inspect(a) => inspect::run(&ctx, a),
            Command::CheckIds(a) => check_ids::run(&ctx, a),
            Command::Bcf(a) => bcf::run(&ctx, a),
            Command::Segment(a) => segment::run(&ctx, a),
            Command::Register(a) => register::run(&ctx, a),
            Command::Clean(a) => clean::run(&ctx, a),
        };
        match (result, tx) {
            (Ok(()), Some(tx)) => tx.commit(),
            (result, _) => result,
        }
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(exit_code(&e))
        }
    }
}

/// 2 for bad input or usage, 1 for everything else (I/O failures, internal errors).
fn exit_code(e: &Error) -> u8 {
    match e {
        Error::Input { .. } | Error::Usage(_) => 2,
        Error::Io { .. } | Error::Internal(_) => 1,
    }
}

/// Prints a value as pretty JSON on stdout.
pub fn print_json<T: serde::Serialize>(v: &T) -> Result<()> {
    let text =
        serde_json::to_string_pretty(v).map_err(|e| Error::internal(format!("JSON output: serialisation: {e}")))?;
    println!("{text}");
    Ok(())
}

/// Read options from the flags shared by every command that reads point clouds.
#[derive(clap::Args, Clone, Default)]
pub struct ReadFlags {
    /// Force the input format instead of guessing from the extension.
    #[arg(long, value_enum)]
    pub format: Option<asbuilt::cloud::io::Format>,
    /// Column meaning of ASCII input, e.g. "x y z intensity r g b" or "x,y,z,_,label" (`_` skips a column).
    #[arg(long, value_name = "LIST")]
    pub columns: Option<String>,
}

impl ReadFlags {
    /// Flags first, then the `[input]` section of the configuration.
    pub fn options(&self, cfg: &config::Config) -> Result<asbuilt::cloud::io::ReadOptions> {
        let columns = match self.columns.as_ref().or(cfg.input.columns.as_ref()) {
            Some(s) => Some(s.parse().map_err(|e: String| Error::Usage(format!("--columns: {e}")))?),
            None => None,
        };
        Ok(asbuilt::cloud::io::ReadOptions { format: self.format.or(cfg.input.format), columns })
    }
}
