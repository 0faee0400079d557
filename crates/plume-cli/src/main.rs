//! `plume`: check a scene file, or run it and write an MCAP trace for Foxglove.
//!
//! The command only wires the parts together — [`plume_scene`] reads and checks the
//! file, plume-core steps the world, [`plume_trace`] records it — so that everything it
//! does is also reachable from code. What it adds is what a person at a terminal needs:
//! messages that say where a file is wrong, a progress bar, a summary, Ctrl-C that still
//! leaves a readable trace, and exit codes a script can test:
//!
//! | code | meaning |
//! |---|---|
//! | 0 | ok |
//! | 1 | the trace could not be written |
//! | 2 | bad input: the scene file or a command-line value (the message names the field) |
//! | 3 | the simulation diverged (the trace keeps the last finite state) |
//! | 130 | interrupted by Ctrl-C (SIGINT); the trace is finished and readable |
//!
//! ## Subcommands
//! - `plume check SCENE`: validate a scene; print its tree, dof count and components.
//! - `plume run SCENE [--duration S | --steps N] [--dt H] [--integrator NAME] [--out FILE]`:
//!   step it and write an MCAP trace. `--live [--port P] [--speed K|max]` serves the run
//!   to Foxglove as it steps (WebSocket on 127.0.0.1, at real time × K), and writes the
//!   trace too if `--out` is given.
//! - `plume report accuracy SCENE`: error against run time for every integrator.
//! - `plume compare SCENE [--duration S] [--out FILE]`: run it in plume and in rapier3d
//!   (`plume_rapier`) and print how far apart they end up (max |Δq| at 1 s, 10 s and the
//!   end), each one's energy drift in m·g·L and wall time per step, and the ratio; the
//!   trace (`<scene-stem>-compare.mcap`) holds both runs, `/plume/...` and `/rapier/...`,
//!   for Foxglove to overlay. Exit 3 if either engine stopped early.

mod check;
mod compare;
mod report;
mod run;

use clap::{Args, Parser, Subcommand};
use plume_scene::Scene;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Exit code: the trace could not be written.
pub const EXIT_FAILED: u8 = 1;
/// Exit code: bad input.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code: the simulation diverged.
pub const EXIT_DIVERGED: u8 = 3;
/// Exit code: interrupted by SIGINT (128 + 2, the shell's convention).
pub const EXIT_INTERRUPTED: u8 = 130;

#[derive(Parser)]
#[command(
    name = "plume",
    version,
    about = "Forward dynamics of articulated rigid bodies: run a scene, write an MCAP trace"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene (TOML or URDF) and write an MCAP trace.
    Run(RunArgs),
    /// Validate a scene and print its articulation tree, dof count and components.
    Check {
        /// The scene file (`.toml` or `.urdf`).
        scene: PathBuf,
        #[command(flatten)]
        load: LoadArgs,
    },
    /// Reports over a scene.
    #[command(subcommand)]
    Report(ReportKind),
    /// Run a scene in plume and in rapier3d: print the joint-angle difference, energy
    /// drift and wall time per step of each, and write both runs into one MCAP trace.
    Compare(CompareArgs),
}

#[derive(Subcommand)]
enum ReportKind {
    /// Error against run time for every integrator and rapier3d-f64 (1 and 4 substeps)
    /// over a sweep of dt (1/15 … 1/3840), plus energy drift: accuracy.csv,
    /// accuracy.svg/png, energy.svg/png and a markdown table on stdout.
    Accuracy(ReportArgs),
    /// Every stress scene × every integrator × dt ∈ {1/15, 1/60, 1/240} (and
    /// rapier-f64 at the same h): stable / drifting / diverged, energy drift, max |q̇|,
    /// wall time; stability.csv, stability.md, stability.svg/png and a table on stdout.
    Stability(StabilityArgs),
}

/// Options of `plume report stability`.
#[derive(Args)]
pub struct StabilityArgs {
    /// Directory of stress scenes (every `*.toml` directly in it).
    #[arg(long, default_value = "scenes/stress")]
    pub scenes: PathBuf,
    /// Directory to write the CSV, markdown and chart into.
    #[arg(long, short, default_value = "report")]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Options of `plume report accuracy`.
#[derive(Args)]
pub struct ReportArgs {
    /// The scene file (`.toml` or `.urdf`).
    pub scene: PathBuf,
    /// Simulated seconds after which the state error is measured [default: 10].
    #[arg(long, value_name = "S")]
    pub horizon: Option<f64>,
    /// Simulated seconds over which energy drift is measured [default: 60].
    #[arg(long, value_name = "S")]
    pub long_horizon: Option<f64>,
    /// Leave rapier3d-f64 (1 and 4 substeps per step) out of the sweep.
    #[arg(long)]
    pub no_rapier: bool,
    /// Directory to write the CSV and charts into.
    #[arg(long, short, default_value = "report")]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Options of `plume compare`.
#[derive(Args)]
pub struct CompareArgs {
    /// The scene file (`.toml` or `.urdf`).
    pub scene: PathBuf,
    /// Simulated seconds to run [default: the scene's duration].
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Trace file to write [default: the scene file's stem + -compare.mcap, in the current directory].
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

/// How a scene file is read (shared by `run` and `check`).
#[derive(Args, Clone, Copy, Debug, Default)]
pub struct LoadArgs {
    /// For a URDF robot: put its root link on a free joint (6 dof, its inertial
    /// simulated) instead of bolting it to the world.
    #[arg(long)]
    pub floating_base: bool,
    /// Refuse the scene when plume has a note on it (something read but not
    /// simulated, an inertia no real body has): each note becomes an error.
    #[arg(long)]
    pub strict: bool,
}

impl LoadArgs {
    /// Load `path` as these options say; the message is the error to print.
    pub fn load(&self, path: &Path) -> Result<Scene, String> {
        let scene = Scene::load_with(path, self.floating_base).map_err(|e| e.to_string())?;
        if self.strict && !scene.notes.is_empty() {
            let file = &scene.file;
            let notes: Vec<String> = scene.notes.iter().map(|n| format!("{file}: {n}")).collect();
            return Err(format!(
                "{}\n(--strict refuses what plume only notes)",
                notes.join("\nerror: ")
            ));
        }
        Ok(scene)
    }
}

/// Options of `plume run`.
#[derive(Args)]
pub struct RunArgs {
    /// The scene file (`.toml` or `.urdf`).
    pub scene: PathBuf,
    #[command(flatten)]
    pub load: LoadArgs,
    /// Trace file to write [default: the scene file's stem + .mcap, in the current
    /// directory; with --live, none unless given].
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Serve the run live to Foxglove (its WebSocket protocol, on 127.0.0.1), streaming
    /// the trace's topics; paced at real time unless --speed says otherwise.
    #[arg(long)]
    pub live: bool,
    /// The live view's port (0: any free one; the URL printed says which).
    #[arg(long, default_value_t = 8765, requires = "live")]
    pub port: u16,
    /// Pace of a live run: real time × K, or `max` for as fast as it steps.
    #[arg(long, value_name = "K", default_value = "1", requires = "live")]
    pub speed: String,
    /// Number of steps to run [default: the scene's duration / dt].
    #[arg(long, conflicts_with = "duration")]
    pub steps: Option<u64>,
    /// Simulated seconds to run [default: the scene's duration].
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Time step in s [default: the scene's dt].
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Integrator [default: the scene's]: semi-implicit-euler, explicit-euler, rk4, dopri5 (tolerance 1e-8), implicit-midpoint, implicit-euler, gauss4.
    #[arg(long, value_name = "NAME")]
    pub integrator: Option<String>,
    /// Write every K-th step to the trace (the first and last states are always written).
    #[arg(long, value_name = "K", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub log_every: u64,
    /// Treat |q̈| above this as divergence (rad/s² or m/s²).
    #[arg(
        long,
        value_name = "QDD",
        default_value_t = plume_core::Limits::TOOLS.max_qdd,
        allow_negative_numbers = true
    )]
    pub max_qdd: f64,
    /// No progress bar, notes or summary; errors are still reported.
    #[arg(long, short)]
    pub quiet: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let code = match cli.command {
        Command::Run(args) => run::run(&args),
        Command::Check { scene, load } => check::check(&scene, &load),
        Command::Report(ReportKind::Accuracy(args)) => report::accuracy(&args),
        Command::Report(ReportKind::Stability(args)) => report::stability(&args),
        Command::Compare(args) => compare::compare(&args),
    };
    ExitCode::from(code)
}
