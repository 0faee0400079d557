//! `plume run`: load, step, record, summarise.
//!
//! Every value from the command line is checked before the world is built, so that bad
//! input exits 2 without leaving a trace behind. From the moment the trace exists,
//! every way out — the last step, divergence, Ctrl-C, an error — goes through the same
//! ending: write the last state if it is not in the trace yet, record the outcome,
//! finish the file.

use crate::{RunArgs, EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_FAILED, EXIT_INTERRUPTED};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use plume_core::components::LinkName;
use plume_core::{ArticulationId, Energy, Integrator, Limits, StepError, World};
use plume_scene::{integrator_names, Scene};
use plume_trace::{Outputs, Pace, TraceError, TraceWriter};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Runs shorter than this get no progress bar.
const PROGRESS_AFTER: Duration = Duration::from_millis(300);
/// Steps between looks at the clock and the progress bar.
const CHECK_EVERY: u64 = 256;

/// How a run ended.
enum Ending {
    Completed,
    Diverged(String),
    Interrupted,
}

pub fn run(args: &RunArgs) -> u8 {
    let (scene, steps, speed) = match prepare(args) {
        Ok(x) => x,
        Err(message) => {
            eprintln!("error: {message}");
            return EXIT_BAD_INPUT;
        }
    };
    let (mut world, id) = match scene.build() {
        Ok(w) => w,
        Err(e) => {
            eprintln!("error: {}: {e}", scene.file);
            return EXIT_BAD_INPUT;
        }
    };
    // |q̈| above --max-qdd is divergence: the world's own bound, which refuses the step
    // and keeps the last state within it.
    world.set_limits(Limits {
        max_qdd: args.max_qdd,
        ..world.limits()
    });
    if !args.quiet {
        for note in &scene.notes {
            eprintln!("note: {}: {note}", scene.file);
        }
    }
    let outputs = Outputs {
        file: match (&args.out, args.live) {
            (Some(out), _) => Some(out.clone()),
            (None, false) => Some(default_out(&scene)),
            (None, true) => None,
        },
        live_port: args.live.then_some(args.port),
    };
    let mut rec = match TraceWriter::open(&outputs, &scene) {
        Ok(trace) => TraceStats {
            trace,
            stats: Stats::default(),
        },
        Err(e) => {
            eprintln!("error: cannot write the trace: {e}");
            return EXIT_FAILED;
        }
    };
    if let Some(port) = rec.trace.live_port() {
        // Printed even with --quiet: it is how to reach the run (and, with --port 0,
        // which port it got).
        eprintln!(
            "live view: ws://{}:{port} (Foxglove: Open connection → Foxglove WebSocket)",
            plume_trace::LIVE_HOST
        );
    }
    let interrupted = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&interrupted);
    if let Err(e) = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst)) {
        eprintln!("warning: Ctrl-C will not finish the trace cleanly: {e}");
    }

    let started = Instant::now();
    let run = Run {
        args,
        scene: &scene,
        steps,
        speed,
    };
    let result = simulate(&run, &mut world, id, &mut rec, &interrupted);
    let wall = started.elapsed();
    let (ending, stats) = match rec.finish(result, &world, id) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("error: cannot write the trace: {e}");
            return EXIT_FAILED;
        }
    };
    if !args.quiet {
        if let Some(note) = effort_note(&mut world) {
            eprintln!("note: {}: {note}", scene.file);
        }
        let out = outputs.file.as_deref();
        print!("{}", summary(&scene, out, steps, &world, &stats, wall));
    }
    let t = world.time();
    match ending {
        Ending::Completed => 0,
        Ending::Diverged(why) => {
            // The world's q̈ limit is the CLI's --max-qdd: say which option moves it.
            let hint = if why.contains("|qdd|") {
                " (--max-qdd)"
            } else {
                ""
            };
            eprintln!("error: diverged: {why}{hint}");
            eprintln!("the trace ends at the last finite state (t = {t:.6} s)");
            EXIT_DIVERGED
        }
        Ending::Interrupted => {
            eprintln!("interrupted at t = {t:.6} s; the trace is finished");
            EXIT_INTERRUPTED
        }
    }
}

/// Load the scene and apply the command-line overrides; every error is bad input.
/// Also returns the step count and the live run's speed (× real time; `None`: as fast
/// as it steps).
fn prepare(args: &RunArgs) -> Result<(Scene, u64, Option<f64>), String> {
    let mut scene = args.load.load(&args.scene)?;
    if let Some(dt) = args.dt {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(format!("--dt: must be finite and > 0 (got {dt})"));
        }
        scene.dt = dt;
    }
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(format!("--duration: must be finite and > 0 (got {d})"));
        }
        scene.duration = d;
    }
    if let Some(name) = &args.integrator {
        scene.integrator = Integrator::from_name(name).ok_or_else(|| {
            let known = integrator_names();
            format!("--integrator: unknown integrator \"{name}\" (known: {known})")
        })?;
    }
    if args.max_qdd.is_nan() || args.max_qdd <= 0.0 {
        return Err(format!("--max-qdd: must be > 0 (got {})", args.max_qdd));
    }
    // plume-core reads it for every world it makes, and would ignore a bad one.
    if let Ok(n) = std::env::var("PLUME_THREADS") {
        if !n.trim().parse::<usize>().is_ok_and(|n| n >= 1) {
            return Err(format!(
                "PLUME_THREADS: must be a whole number ≥ 1 (got \"{n}\")"
            ));
        }
    }
    let pace = match (args.live, args.speed.trim()) {
        (false, _) | (true, "max") => None,
        (true, k) => match k.parse::<f64>() {
            Ok(k) if Pace::new(k, 0.0).is_some() => Some(k),
            _ => {
                return Err(format!(
                    "--speed: must be a number ≥ {} or `max` (got \"{}\")",
                    Pace::MIN_SPEED,
                    args.speed
                ))
            }
        },
    };
    let steps = args
        .steps
        .unwrap_or_else(|| Scene::steps_for(scene.duration, scene.dt));
    Ok((scene, steps, pace))
}

/// `<scene-stem>.mcap` in the current directory.
fn default_out(scene: &Scene) -> PathBuf {
    let stem = Path::new(&scene.file)
        .file_stem()
        .map_or("trace".into(), |s| s.to_string_lossy());
    PathBuf::from(format!("{stem}.mcap"))
}

/// Energies seen in the trace.
#[derive(Default)]
struct Stats {
    start: Option<Energy>,
    end: Option<Energy>,
    max_drift: f64,
    frames: u64,
}

/// The trace, and what the summary needs from the frames written to it.
struct TraceStats {
    trace: TraceWriter,
    stats: Stats,
}

impl TraceStats {
    /// Write the world's current state (once per instant) and note its energy.
    fn frame(&mut self, world: &World, id: ArticulationId) -> Result<(), TraceError> {
        if let Some(e) = self.trace.write_frame(world, id)? {
            let start = *self.stats.start.get_or_insert(e);
            self.stats.max_drift = self.stats.max_drift.max((e.total() - start.total()).abs());
            self.stats.end = Some(e);
        }
        Ok(())
    }

    /// The common ending: keep the last state, record the outcome, finish the file.
    fn finish(
        mut self,
        result: Result<Ending, TraceError>,
        world: &World,
        id: ArticulationId,
    ) -> Result<(Ending, Stats), TraceError> {
        let ending = result?;
        // A failed step leaves the world at its last finite state: make it the last frame.
        self.frame(world, id)?;
        let (status, detail) = match &ending {
            Ending::Completed => ("completed", String::new()),
            Ending::Diverged(why) => ("diverged", why.clone()),
            Ending::Interrupted => (
                "interrupted",
                format!("SIGINT at t = {:.6} s", world.time()),
            ),
        };
        self.trace.record_outcome(status, &detail)?;
        self.stats.frames = self.trace.finish()?.frames;
        Ok((ending, self.stats))
    }
}

/// What a run is asked to do.
struct Run<'a> {
    args: &'a RunArgs,
    scene: &'a Scene,
    steps: u64,
    /// A live run's speed, × real time (`None`: no pacing).
    speed: Option<f64>,
}

fn simulate(
    run: &Run<'_>,
    world: &mut World,
    id: ArticulationId,
    rec: &mut TraceStats,
    interrupted: &AtomicBool,
) -> Result<Ending, TraceError> {
    let (args, scene, steps) = (run.args, run.scene, run.steps);
    let mut pace = run.speed.and_then(|k| Pace::new(k, world.time()));
    // q̈ at the initial state, before any integration, for the first message.
    if let Err(e) = world.forward() {
        return Ok(Ending::Diverged(e.to_string()));
    }
    rec.frame(world, id)?;
    let show_progress = !args.quiet && std::io::stderr().is_terminal();
    let started = Instant::now();
    let mut bar: Option<ProgressBar> = None;
    let mut ending = Ending::Completed;
    for k in 1..=steps {
        if interrupted.load(Ordering::Relaxed) {
            ending = Ending::Interrupted;
            break;
        }
        match world.step(scene.dt) {
            Ok(()) => {}
            Err(StepError::InvalidDt(dt)) => unreachable!("dt = {dt} was checked before the run"),
            // Non-finite values, |q̈| over --max-qdd, a Newton solve that will not
            // converge, an adaptive substep that vanishes: the run cannot go on from here.
            Err(e) => {
                ending = Ending::Diverged(e.to_string());
                break;
            }
        }
        if k % args.log_every == 0 || k == steps {
            rec.frame(world, id)?;
        }
        if let Some(pace) = &mut pace {
            pace.keep(world.time());
        }
        if k % CHECK_EVERY == 0 && show_progress {
            if bar.is_none() && started.elapsed() > PROGRESS_AFTER {
                bar = Some(progress_bar(steps));
            }
            if let Some(b) = &bar {
                b.set_position(k);
            }
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    Ok(ending)
}

fn progress_bar(steps: u64) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(steps), ProgressDrawTarget::stderr());
    let template = "{bar:40} {pos}/{len} steps, {elapsed} elapsed, eta {eta}";
    bar.set_style(ProgressStyle::with_template(template).expect("a valid template"));
    bar
}

/// The run's note on effort limits, if any clamped a joint force: said once, naming
/// the first joint clamped.
fn effort_note(world: &mut World) -> Option<String> {
    let c = world.first_effort_clamp()?;
    let count = world.effort_clamps();
    let name = world
        .registry()
        .get::<LinkName>(c.link)
        .map_or_else(|| format!("{:?}", c.link), |n| n.0.clone());
    let more = if count > 1 {
        format!(" ({count} joint forces clamped in all)")
    } else {
        String::new()
    };
    Some(format!(
        "link \"{name}\": tau = {} clamped to its effort limit ±{} from t = {} s{more}",
        c.tau, c.effort, c.time
    ))
}

fn summary(
    scene: &Scene,
    out: Option<&Path>,
    steps: u64,
    world: &World,
    stats: &Stats,
    wall: Duration,
) -> String {
    let sim = world.time();
    let wall_s = wall.as_secs_f64();
    let rtf = if wall_s > 0.0 {
        format!("{:.0}×", sim / wall_s)
    } else {
        "∞".to_owned()
    };
    let (dt, integrator) = (scene.dt, scene.integrator.name());
    let mut s = String::new();
    s += &format!("scene             {}\n", scene.file);
    let trace = out.map_or_else(
        || "none (live view only)".into(),
        |p| p.display().to_string(),
    );
    s += &format!("trace             {trace} ({} frames)\n", stats.frames);
    s += &format!(
        "steps             {} of {steps} (dt = {dt} s, {integrator})\n",
        world.steps()
    );
    s += &format!("simulated time    {sim:.6} s\n");
    s += &format!("wall time         {wall_s:.3} s (stepping and writing the trace)\n");
    s += &format!("real-time factor  {rtf}\n");
    if let (Some(e0), Some(e1)) = (stats.start, stats.end) {
        let (e0, e1) = (joules(e0.total()), joules(e1.total()));
        s += &format!("energy            start {e0} J, end {e1} J\n");
        s += &format!(
            "max energy drift  {} J (max |E − E₀| over the logged frames)\n",
            joules(stats.max_drift)
        );
    }
    s
}

/// Six decimals for everyday values, scientific notation for runaway ones.
fn joules(e: f64) -> String {
    if e.abs() < 1e6 {
        format!("{e:.6}")
    } else {
        format!("{e:.6e}")
    }
}
