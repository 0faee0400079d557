//! `plume compare`: the same scene in plume and in rapier3d, side by side.
//!
//! [`plume_rapier::compare_with`] does the work — both runs, timed and recorded — and
//! its `Comparison` prints the table. This file adds the trace: both recorded runs in
//! one MCAP file, `/plume/...` and `/rapier/...`, so that Foxglove overlays the joint
//! angles, the energies and the two articulations in one 3D panel.
//!
//! The runs record q, q̇, energy and link poses, not q̈, so the trace's `acceleration`
//! is q̈ at the initial state for t = 0 (each engine's own forward dynamics) and the
//! step's mean (q̇ₖ − q̇ₖ₋₁)/h after it: for both engines' semi-implicit Euler that is
//! exactly the q̈ the step used, the same value `plume run` writes (for rapier's ball
//! and free joints up to O(h): rapier keeps their velocity in the parent-side joint
//! frame, and the trace's q̇ is plume's, in the child frame).
//!
//! The scene and `--duration` are checked, and rapier must accept the scene, before the
//! trace is created: bad input exits 2 and leaves no file behind. Once the trace exists,
//! every way out — done, an engine stopping early, Ctrl-C, a write error — finishes it.
//! Each engine's states go in up to its last finite one (`/energy` is JSON, which has no NaN or ∞, and a non-finite pose draws nothing), and an
//! engine that stopped early, or whose trace was cut there, makes the exit code 3.

use crate::{CompareArgs, EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_FAILED, EXIT_INTERRUPTED};
use plume_core::Frame;
use plume_rapier::{CompareOptions, Comparison, RapierWorld, Run};
use plume_scene::Scene;
use plume_trace::{CompareTraceWriter, Overlay, TraceError};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// plume's links in the 3D panel: orange, a little transparent so that the overlap shows.
const PLUME_COLOR: [f64; 4] = [0.95, 0.55, 0.15, 0.7];
/// rapier's links: blue.
const RAPIER_COLOR: [f64; 4] = [0.2, 0.5, 0.95, 0.7];

pub fn compare(args: &CompareArgs) -> u8 {
    let scene = match prepare(args) {
        Ok(s) => s,
        Err(message) => {
            eprintln!("error: {message}");
            return EXIT_BAD_INPUT;
        }
    };
    for note in &scene.notes {
        eprintln!("note: {}: {note}", scene.file);
    }
    let options = CompareOptions {
        integrator: scene.integrator,
        record_poses: true,
        ..Default::default()
    };
    let (g, dt, duration) = (scene.gravity, scene.dt, scene.duration);
    let comparison = match plume_rapier::compare_with(&scene.spec, g, dt, duration, &options) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {}: {e}", scene.file);
            return EXIT_BAD_INPUT;
        }
    };
    print!("{comparison}");

    let out = args.out.clone().unwrap_or_else(|| default_out(&scene));
    let interrupted = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&interrupted);
    if let Err(e) = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst)) {
        eprintln!("warning: Ctrl-C will not finish the trace cleanly: {e}");
    }
    let ended = match write_trace(&out, &scene, &comparison, &interrupted) {
        Ok(Written::Interrupted) => {
            eprintln!("interrupted; the trace is finished");
            return EXIT_INTERRUPTED;
        }
        Ok(Written::Done { ended_early }) => ended_early,
        Err(e) => {
            eprintln!("error: cannot write the trace: {e}");
            return EXIT_FAILED;
        }
    };
    eprintln!("wrote {}", out.display());
    match ended {
        Some(why) => {
            eprintln!("error: {why}");
            EXIT_DIVERGED
        }
        None => 0,
    }
}

/// Load the scene and apply `--duration`; every error is bad input.
fn prepare(args: &CompareArgs) -> Result<Scene, String> {
    let mut scene = Scene::load(&args.scene).map_err(|e| e.to_string())?;
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(format!("--duration: must be finite and > 0 (got {d})"));
        }
        scene.duration = d;
    }
    Ok(scene)
}

/// `<scene-stem>-compare.mcap` in the current directory.
fn default_out(scene: &Scene) -> PathBuf {
    let stem = Path::new(&scene.file)
        .file_stem()
        .map_or("trace".into(), |s| s.to_string_lossy());
    PathBuf::from(format!("{stem}-compare.mcap"))
}

/// How writing the trace ended.
enum Written {
    /// Both runs are in; `ended_early` says which engine stopped before the end (its
    /// run, or its trace at the first state that is not finite), if any.
    Done { ended_early: Option<String> },
    /// Ctrl-C; the file is finished.
    Interrupted,
}

/// Whether every number of a state can go into the trace (`/energy` is JSON, which has no NaN or ∞, and a non-finite pose draws nothing).
fn finite(s: &Frame) -> bool {
    let e = &s.energy;
    let numbers = s.q.iter().chain(&s.qd).chain(&s.qdd);
    numbers
        .chain([&e.kinetic, &e.potential])
        .all(|x| x.is_finite())
        && (e.kinetic + e.potential).is_finite()
        && s.link_poses
            .iter()
            .all(|p| p.rotation.is_finite() && p.translation.is_finite())
}

/// Write both runs, interleaved by time; each engine's up to its last finite state.
fn write_trace(
    out: &Path,
    scene: &Scene,
    c: &Comparison,
    interrupted: &AtomicBool,
) -> Result<Written, TraceError> {
    let engines = [
        Overlay {
            name: c.plume.engine,
            color: PLUME_COLOR,
        },
        Overlay {
            name: c.rapier.engine,
            color: RAPIER_COLOR,
        },
    ];
    let extra = [
        ("duration", format!("{:?}", c.duration)),
        ("rapier_substeps", c.substeps.to_string()),
    ];
    let mut trace = CompareTraceWriter::create(out, scene, &engines, &extra)?;
    let runs = [
        (&c.plume, plume_initial_qdd(scene)),
        (&c.rapier, rapier_initial_qdd(scene, c)),
    ];
    // Frame::link_poses are in the model's link order; the trace wants the scene's.
    let order: Vec<usize> = scene
        .links()
        .iter()
        .map(|l| {
            c.link_names
                .iter()
                .position(|n| *n == l.name)
                .expect("both engines build the scene's links")
        })
        .collect();
    // Per engine, why its run or its trace ended early.
    let mut ended: [Option<String>; 2] = [&c.plume, &c.rapier].map(|r| {
        r.stopped
            .as_ref()
            .map(|why| format!("{} stopped early: {why}", r.engine))
    });
    let mut cut = [false; 2];
    let longest = c.plume.samples.len().max(c.rapier.samples.len());
    // The state written: a recorded frame with the step's mean q̈ and the scene's link
    // order, its vectors reused from state to state.
    let mut state = Frame::default();
    for k in 0..longest {
        if interrupted.load(Ordering::Relaxed) {
            trace.record_outcome("interrupted", "SIGINT while writing the trace")?;
            trace.finish()?;
            return Ok(Written::Interrupted);
        }
        for (engine, (run, qdd0)) in runs.iter().enumerate() {
            let Some(s) = run.samples.get(k).filter(|_| !cut[engine]) else {
                continue;
            };
            state.clone_from(s);
            match k {
                // Without the engine's initial q̈ (its forward dynamics failed there),
                // the frame's own (zeros before any step) keeps the message whole.
                0 if qdd0.is_empty() => {}
                0 => state.qdd.clone_from(qdd0),
                _ => step_mean_qdd(run, k, c.dt, &mut state.qdd),
            }
            if !finite(&state) {
                cut[engine] = true;
                let why = match k {
                    0 => format!("{}: the initial state is not finite", run.engine),
                    _ => format!(
                        "{}'s trace ends at t = {} s, its last finite state",
                        run.engine,
                        run.samples[k - 1].t
                    ),
                };
                ended[engine] = Some(match ended[engine].take() {
                    Some(stopped) => format!("{stopped}; {why}"),
                    None => why,
                });
                continue;
            }
            state.link_poses.clear();
            state
                .link_poses
                .extend(order.iter().map(|&i| s.link_poses[i]));
            trace.write_state(engine, &state)?;
        }
    }
    let ended: Vec<String> = ended.into_iter().flatten().collect();
    let ended_early = (!ended.is_empty()).then(|| ended.join("; "));
    match &ended_early {
        Some(why) => trace.record_outcome("diverged", why)?,
        None => trace.record_outcome("completed", "")?,
    }
    trace.finish()?;
    Ok(Written::Done { ended_early })
}

/// (q̇ₖ − q̇ₖ₋₁)/h: the mean q̈ over the step that ended at sample `k ≥ 1`, over `out`.
fn step_mean_qdd(run: &Run, k: usize, h: f64, out: &mut Vec<f64>) {
    let (now, before) = (&run.samples[k].qd, &run.samples[k - 1].qd);
    out.clear();
    out.extend(now.iter().zip(before).map(|(a, b)| (a - b) / h));
}

/// plume's q̈ at the scene's initial state; empty if the forward dynamics fail there
/// (the run itself then stopped at its first step).
fn plume_initial_qdd(scene: &Scene) -> Vec<f64> {
    match scene.build() {
        Ok((mut world, id)) => match world.forward() {
            Ok(()) => world.qdd(id),
            Err(_) => Vec::new(),
        },
        Err(_) => Vec::new(),
    }
}

/// rapier's q̈ at the scene's initial state ([`RapierWorld::forward`]).
fn rapier_initial_qdd(scene: &Scene, c: &Comparison) -> Vec<f64> {
    match RapierWorld::from_spec(&scene.spec, scene.gravity, c.dt) {
        Ok((mut world, id)) => {
            world.set_substeps(c.substeps);
            world.forward();
            world.qdd(id)
        }
        Err(_) => Vec::new(),
    }
}
