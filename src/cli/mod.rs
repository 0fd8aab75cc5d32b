//! The `gonio` command line: the desktop app by default, headless analysis and tracing sub-commands.
//!
//! Every sub-command prints a human table, or JSON on stdout with `--json`; errors go to stderr with
//! a non-zero exit code.

mod accuracy;
mod bench;
mod brdf;
mod gloss_study;
mod goniometer_args;
mod input;
mod measured_args;
mod model;
mod model_choice_args;
mod progress;
mod representative;
mod scales;
mod stability;
mod stats;
mod study;
mod synth;
mod trace_command;

use clap::parser::ValueSource;
use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

pub use input::InputOptions;
pub use stats::{report as stats_report, StatsReport};
pub use trace_command::{file_sha256, trace_report, TraceReport};

/// gonio: a virtual goniometer for paper and print gloss.
#[derive(Debug, Parser)]
#[command(name = "gonio", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Opens the desktop app (the default when no sub-command is given).
    App(AppArgs),
    /// ISO 25178 roughness parameters of a height map.
    Stats(stats::StatsArgs),
    /// Writes a synthetic surface (flat, plane, sine, gaussian, exponential, fractal, paper) as X3P.
    Synth(synth::SynthArgs),
    /// Converts any readable height map to X3P.
    Convert(ConvertArgs),
    /// Multiscale study: Sq and Lc per magnification, or over shrinking windows of one map.
    Scales(scales::ScalesArgs),
    /// The virtual gloss per objective and its dispersion over maps (Tables 2 and 3).
    Gloss(gloss_study::GlossArgs),
    /// Several grades at several objectives as one study: Tables 2 and 3, R² and ranking against
    /// the goniometer (`--demo`: the synthetic grades against the paper's published values).
    Study(study::StudyArgs),
    /// The representative surface for gloss: the window size and step at which the virtual gloss
    /// stops depending on the measured field.
    Representative(representative::RepresentativeArgs),
    /// Ray traces the virtual goniometer on a height map.
    Trace(trace_command::TraceCommandArgs),
    /// The traced BRDF (sr^-1) over the exit hemisphere at several lamp directions, as CSV or in
    /// the ASTM E1392 layout.
    Brdf(brdf::BrdfArgs),
    /// Analytic predictions (Fresnel, Beckmann-Davies, facet model) and the validity report.
    Model(model::ModelArgs),
    /// Times loading, statistics and tracing on this machine.
    Bench(bench::BenchArgs),
    /// Every method's gloss error against its cost on one map (the speed-accuracy chart).
    Accuracy(accuracy::AccuracyArgs),
    /// Where methods fail: six sweeps (incidence, slope, Sq/lambda, spot size, holes, map size)
    /// with every method's value, error, verdict and energy accounting.
    Stability(stability::StabilityArgs),
}

/// Options of the desktop app.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct AppArgs {
    /// Opens this height map instead of the bundled example, or a scene file (.json, as saved by
    /// File > Save scene: surfaces, lamp, receptor and display options).
    #[arg(long)]
    pub surface: Option<PathBuf>,
    /// Lamp polar angle, degrees.
    #[arg(long)]
    pub theta: Option<f64>,
    /// Number of rays.
    #[arg(long)]
    pub rays: Option<usize>,
    /// Waits for the trace to complete, saves the window to this PNG and exits.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct ConvertArgs {
    /// Input height map (any supported format).
    pub input: PathBuf,
    /// Output X3P file.
    pub output: PathBuf,
    #[command(flatten)]
    pub input_options: InputOptions,
}

/// Entry point of the binary.
pub fn main() -> ExitCode {
    let cli = match parse_from(std::env::args_os()) {
        Ok(cli) => cli,
        Err(error) => error.exit(),
    };
    if !matches!(cli.command, None | Some(Command::App(_))) {
        end_quietly_when_the_output_closes();
    }
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("gonio: error: {error:#}");
            ExitCode::FAILURE
        }
    }
}

/// Parses a command line, noting for `gonio trace` which arguments were given on it (they override
/// a replayed configuration or a scene; a default does not).
pub fn parse_from<I, T>(words: I) -> Result<Cli, clap::Error>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let matches = Cli::command().try_get_matches_from(words)?;
    let mut cli = Cli::from_arg_matches(&matches)?;
    if let (Some(Command::Trace(args)), Some(("trace", trace))) =
        (cli.command.as_mut(), matches.subcommand())
    {
        args.given = trace
            .ids()
            .filter(|id| trace.value_source(id.as_str()) == Some(ValueSource::CommandLine))
            .map(|id| id.to_string())
            .collect();
    }
    Ok(cli)
}

/// A sub-command whose output is piped into a program that stops reading (`| head`) ends as Unix
/// tools do, killed by SIGPIPE, instead of panicking on the failed write (Rust ignores SIGPIPE and
/// `println!` panics on the broken pipe). Not for the app: its sockets (X11, Wayland, D-Bus) must
/// see broken pipes as errors.
fn end_quietly_when_the_output_closes() {
    #[cfg(unix)]
    // SAFETY: `signal` only changes this process's disposition of SIGPIPE back to the default; it is
    // called on the main thread before any other thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// Opens the desktop app.
#[cfg(feature = "app")]
fn run_app(args: AppArgs) -> anyhow::Result<()> {
    crate::app::run(crate::app::LaunchOptions {
        surface: args.surface,
        theta: args.theta,
        rays: args.rays,
        screenshot: args.screenshot,
    })
}

/// This build has no window: says how to get one.
#[cfg(not(feature = "app"))]
fn run_app(_: AppArgs) -> anyhow::Result<()> {
    anyhow::bail!(
        "this gonio was built without the desktop app (cargo's --no-default-features); build it \
         with the default features (`cargo run --release`, or `cargo install --path .`) to open \
         the window, or use the sub-commands (`gonio --help`)"
    )
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command.unwrap_or(Command::App(AppArgs::default())) {
        Command::App(args) => run_app(args),
        Command::Stats(args) => stats::run(&args),
        Command::Synth(args) => synth::run(&args),
        Command::Convert(args) => {
            let map = args.input_options.load(&args.input)?;
            crate::formats::write_x3p(&map, &args.output)?;
            println!(
                "wrote {} ({} x {} points)",
                args.output.display(),
                map.nx(),
                map.ny()
            );
            Ok(())
        }
        Command::Scales(args) => scales::run(&args),
        Command::Gloss(args) => gloss_study::run(&args),
        Command::Study(args) => study::run(&args),
        Command::Representative(args) => representative::run(&args),
        Command::Trace(args) => trace_command::run(&args),
        Command::Brdf(args) => brdf::run(&args),
        Command::Model(args) => model::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Accuracy(args) => accuracy::run(&args),
        Command::Stability(args) => stability::run(&args),
    }
}
