//! Run one scene in plume and in rapier side by side, and summarise how far apart they
//! end up and how long each took.
//!
//! Two passes per engine, so that measuring never distorts the other result: a *timed*
//! pass that only steps (capped at [`TIMING_BUDGET`] of wall time per engine, so a slow
//! engine on a long scene still answers quickly), and a *recorded* pass that steps the
//! whole duration and keeps every step's state for the table and for a trace.

use crate::{RapierError, RapierWorld};
use glam::{DQuat, DVec3};
use plume_core::{
    ArticulationModel, ArticulationSpec, Frame, FrameSource, Integrator, JointKind, Recorder, World,
};
use std::fmt;
use std::time::{Duration, Instant};

/// Wall-time cap of each engine's timed pass.
pub const TIMING_BUDGET: Duration = Duration::from_secs(2);

/// How [`compare_with`] runs the two engines.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompareOptions {
    /// plume's integrator (default: semi-implicit Euler, the scheme rapier's step is a
    /// variant of).
    pub integrator: Integrator,
    /// rapier substeps per step (default 1: both integrate with the same h).
    pub substeps: usize,
    /// Keep every step's link poses in the samples (for a trace); the rest of each
    /// frame is always kept.
    pub record_poses: bool,
}

impl Default for CompareOptions {
    fn default() -> Self {
        Self {
            integrator: Integrator::SemiImplicitEuler,
            substeps: 1,
            record_poses: true,
        }
    }
}

/// One engine's run.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// `"plume"` or `"rapier"`.
    pub engine: &'static str,
    /// The state at t = 0 and after every step (link poses left empty unless
    /// [`CompareOptions::record_poses`]).
    pub samples: Vec<Frame>,
    /// Steps in the timed pass.
    pub timed_steps: u64,
    /// Mean wall time per step of the timed pass.
    pub wall_per_step: Duration,
    /// Why the recorded pass stopped before the end, if it did.
    pub stopped: Option<String>,
}

/// The largest joint-coordinate difference between the engines up to a time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiffRow {
    /// The time, s.
    pub t: f64,
    /// max over the compared quantities ([`Comparison::joint_names`]) and over steps
    /// in [0, t] of their difference between the engines (rad or m: see `joint`).
    pub max_dq: f64,
    /// The compared quantity (index into [`Comparison::joint_names`]) where that
    /// maximum occurred; `None` without joints.
    pub joint: Option<usize>,
}

/// One quantity the engines are compared on.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Measure {
    /// A 1-dof joint's coordinate at this index of q: |Δq|.
    Coordinate(usize),
    /// A free joint's position at this index of q: |Δ[x, y, z]|.
    Position(usize),
    /// A quaternion at this index of q: the angle of the rotation between the two
    /// orientations, `2·atan2(|vec(q₁⁻¹·q₂)|, |w|)` (the same for q and −q).
    Rotation(usize),
}

impl Measure {
    fn unit(self) -> &'static str {
        match self {
            Measure::Position(_) => "m",
            _ => "rad",
        }
    }

    fn difference(self, a: &[f64], b: &[f64]) -> f64 {
        match self {
            Measure::Coordinate(i) => (a[i] - b[i]).abs(),
            Measure::Position(i) => {
                let p = |q: &[f64]| DVec3::new(q[i], q[i + 1], q[i + 2]);
                p(a).distance(p(b))
            }
            Measure::Rotation(i) => {
                let r = |q: &[f64]| DQuat::from_xyzw(q[i], q[i + 1], q[i + 2], q[i + 3]);
                let d = r(a).conjugate() * r(b);
                2.0 * DVec3::new(d.x, d.y, d.z).length().atan2(d.w.abs())
            }
        }
    }
}

/// The compared quantities of a model with their names: a 1-dof joint's coordinate
/// (its link's name, rad or m), a ball joint's orientation (`hip.rotation`, rad), a
/// free joint's position and orientation (`pelvis.position`, m; `pelvis.rotation`).
fn measures(model: &ArticulationModel) -> Vec<(String, Measure)> {
    let mut out = Vec::new();
    for l in &model.links {
        let Some(i) = l.q_index else { continue };
        match l.joint.kind {
            JointKind::Spherical => {
                out.push((format!("{}.rotation", l.name), Measure::Rotation(i)))
            }
            JointKind::Free => {
                out.push((format!("{}.position", l.name), Measure::Position(i)));
                out.push((format!("{}.rotation", l.name), Measure::Rotation(i + 3)));
            }
            _ => out.push((l.name.clone(), Measure::Coordinate(i))),
        }
    }
    out
}

/// The result of [`compare()`]: both runs and the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Step h of both engines, s.
    pub dt: f64,
    /// Requested duration, s.
    pub duration: f64,
    /// plume's integrator.
    pub integrator: Integrator,
    /// rapier substeps per step.
    pub substeps: usize,
    /// Link names, parent-before-child (the order of [`Frame::link_poses`]).
    pub link_names: Vec<String>,
    /// Names of the compared quantities, joint after joint: a 1-dof joint's coordinate
    /// (its link's name), a ball joint's orientation (`<link>.rotation`: the angle
    /// between the engines' orientations), a free joint's position and orientation
    /// (`<link>.position`: the distance between the engines' positions;
    /// `<link>.rotation`).
    pub joint_names: Vec<String>,
    /// Unit of each compared quantity: "rad" (revolute joints, orientations) or "m"
    /// (prismatic joints, positions).
    pub joint_units: Vec<&'static str>,
    /// Degrees of freedom (the length of [`Frame::qd`]).
    pub dof: usize,
    /// The energy unit m·g·L in J (see [`energy_unit`]), or `None` when the scene has
    /// none (no gravity, or every centre of mass on its joint): drift is then in J.
    pub energy_unit: Option<f64>,
    /// plume's run.
    pub plume: Run,
    /// rapier's run.
    pub rapier: Run,
    /// max |Δq| up to 1 s, 10 s and the end (times past the common run are left out).
    pub rows: Vec<DiffRow>,
}

impl Comparison {
    /// max |E − E₀| of a run over its recorded steps, in units of m·g·L (J if none).
    pub fn energy_drift(&self, run: &Run) -> f64 {
        let e0 = run.samples.first().map_or(0.0, |s| s.energy.total());
        let drift = run
            .samples
            .iter()
            .map(|s| (s.energy.total() - e0).abs())
            .fold(0.0, f64::max);
        drift / self.energy_unit.unwrap_or(1.0)
    }

    /// rapier's wall time per step over plume's.
    pub fn speed_ratio(&self) -> f64 {
        self.rapier.wall_per_step.as_secs_f64() / self.plume.wall_per_step.as_secs_f64()
    }
}

/// The energy unit of a scene: the largest `mᵢ·|g|·|cᵢ|` over its links, with `cᵢ`
/// the link's centre of mass in its own frame (its distance from its joint). For the
/// thesis pendulums this is one cube's m·g·L = 1·9.81·0.7071 = 6.94 J, the unit the
/// project's tests use. `None` if it is zero.
pub fn energy_unit(model: &ArticulationModel, gravity: DVec3) -> Option<f64> {
    let unit = model
        .links
        .iter()
        .map(|l| l.body.mass * gravity.length() * l.body.com.length())
        .fold(0.0, f64::max);
    (unit > 0.0).then_some(unit)
}

/// Run `spec` under `gravity` for `duration` s at step `dt` in plume (semi-implicit
/// Euler) and in rapier (one substep per step), and compare. Joint limits are left
/// out of both (each engine models a stop its own way); an effort limit clamps the
/// scene's τ in both (rapier takes [`ArticulationModel::applied_forces`]).
pub fn compare(
    spec: &ArticulationSpec,
    gravity: DVec3,
    dt: f64,
    duration: f64,
) -> Result<Comparison, RapierError> {
    compare_with(spec, gravity, dt, duration, &CompareOptions::default())
}

/// [`compare()`] with explicit options.
pub fn compare_with(
    spec: &ArticulationSpec,
    gravity: DVec3,
    dt: f64,
    duration: f64,
    options: &CompareOptions,
) -> Result<Comparison, RapierError> {
    for (quantity, value) in [("dt", dt), ("duration", duration)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(RapierError::InvalidSetting { quantity, value });
        }
    }
    let steps = ((duration / dt).round() as u64).max(1);
    // Both engines run without joint limits: rapier's are velocity constraints and
    // plume's spring-damper stops, two models of a stop that would blur a comparison
    // of the dynamics between the stops.
    let spec = &ArticulationSpec {
        links: spec
            .links
            .iter()
            .map(|l| plume_core::LinkSpec {
                limit: None,
                ..l.clone()
            })
            .collect(),
    };
    let plume_world = || -> Result<_, RapierError> {
        let mut w = World::new(gravity);
        w.set_integrator(options.integrator);
        let id = w.add_articulation(spec)?;
        Ok((w, id))
    };
    let rapier_world = || -> Result<_, RapierError> {
        let (mut w, id) = RapierWorld::from_spec(spec, gravity, dt)?;
        w.set_substeps(options.substeps);
        Ok((w, id))
    };
    // Build both first, so a scene either engine rejects fails before any running.
    let (mut pw, pid) = plume_world()?;
    let (mut rw, _) = rapier_world()?;

    let plume = {
        let (timed_steps, wall_per_step) = time_steps(steps, || pw.step(dt).is_ok());
        let (w, id) = plume_world()?;
        let step = |w: &mut World| w.step(dt).map_err(|e| e.to_string());
        let (samples, stopped) = record_run(w, id, steps, step, options);
        Run {
            engine: "plume",
            samples,
            timed_steps,
            wall_per_step,
            stopped,
        }
    };
    let rapier = {
        let (timed_steps, wall_per_step) = time_steps(steps, || {
            rw.step();
            true
        });
        let (w, id) = rapier_world()?;
        let step = |w: &mut RapierWorld| {
            w.step();
            Ok(())
        };
        let (samples, stopped) = record_run(w, id, steps, step, options);
        Run {
            engine: "rapier",
            samples,
            timed_steps,
            wall_per_step,
            stopped,
        }
    };

    let model = pw.model(pid);
    let measures = measures(&model);
    let common = plume.samples.len().min(rapier.samples.len());
    let end = (common - 1) as f64 * dt;
    // The running maximum over steps and compared quantities, and the one that set it.
    let mut running: (f64, Option<usize>) = (0.0, None);
    let mut max_dq = Vec::with_capacity(common);
    for (a, b) in plume.samples.iter().zip(&rapier.samples) {
        for (j, (_, m)) in measures.iter().enumerate() {
            let d = m.difference(&a.q, &b.q);
            if running.1.is_none() || d > running.0 {
                running = (d, Some(j));
            }
        }
        max_dq.push(running);
    }
    let at = |t: f64| {
        let (max_dq, joint) = max_dq[((t / dt).round() as usize).min(common - 1)];
        DiffRow { t, max_dq, joint }
    };
    let mut rows: Vec<DiffRow> = [1.0, 10.0]
        .into_iter()
        .filter(|&t| t < end - 0.5 * dt)
        .map(at)
        .collect();
    rows.push(at(end));

    Ok(Comparison {
        dt,
        duration,
        integrator: options.integrator,
        substeps: rw.substeps(),
        link_names: model.links.iter().map(|l| l.name.clone()).collect(),
        joint_names: measures.iter().map(|(n, _)| n.clone()).collect(),
        joint_units: measures
            .iter()
            .map(|&(_, m)| match m {
                Measure::Coordinate(i) if prismatic_at(&model, i) => "m",
                m => m.unit(),
            })
            .collect(),
        dof: model.nv,
        energy_unit: energy_unit(&model, gravity),
        plume,
        rapier,
        rows,
    })
}

/// Whether the 1-dof coordinate at index `i` of q is a prismatic joint's.
fn prismatic_at(model: &ArticulationModel, i: usize) -> bool {
    model
        .links
        .iter()
        .any(|l| l.q_index == Some(i) && l.joint.kind == JointKind::Prismatic)
}

/// Step up to `steps` times or until [`TIMING_BUDGET`] is spent (checked every 32
/// steps, so the clock costs nothing per step); stop early if a step fails.
fn time_steps(steps: u64, mut step: impl FnMut() -> bool) -> (u64, Duration) {
    let start = Instant::now();
    let mut done = 0;
    'outer: while done < steps {
        for _ in 0..(steps - done).min(32) {
            if !step() {
                break 'outer;
            }
            done += 1;
        }
        if start.elapsed() > TIMING_BUDGET {
            break;
        }
    }
    let wall = start.elapsed();
    (done, wall / done.max(1) as u32)
}

/// Record `world`'s articulation `id` at t = 0 and after each of up to `steps` steps;
/// stop at a failed step or at a state that is not finite (rapier's step does not check
/// its own). Returns the frames and why it stopped early, if it did.
fn record_run<S: FrameSource>(
    mut world: S,
    id: S::Id,
    steps: u64,
    mut step: impl FnMut(&mut S) -> Result<(), String>,
    options: &CompareOptions,
) -> (Vec<Frame>, Option<String>) {
    let mut recorder = Recorder::new(&world, id);
    let keep = |recorder: &mut Recorder<S>, world: &S| {
        let mut frame = recorder.record(world).clone();
        if !options.record_poses {
            frame.link_poses = Vec::new();
        }
        frame
    };
    let mut samples = vec![keep(&mut recorder, &world)];
    for _ in 0..steps {
        if let Err(why) = step(&mut world) {
            return (samples, Some(why));
        }
        let frame = keep(&mut recorder, &world);
        if let Some(x) = frame.q.iter().chain(&frame.qd).find(|x| !x.is_finite()) {
            return (
                samples,
                Some(format!("t = {} s: state not finite ({x})", frame.t)),
            );
        }
        samples.push(frame);
    }
    (samples, None)
}

/// A time in s, rounded to the ms (step sums like 720 · (1/60) land a few ulp off).
fn seconds(t: f64) -> String {
    format!("{} s", (t * 1e3).round() / 1e3)
}

/// A duration as ns, µs or ms with three significant digits.
fn wall(d: Duration) -> String {
    let s = d.as_secs_f64();
    if s < 1e-6 {
        format!("{:.0} ns", s * 1e9)
    } else if s < 1e-3 {
        format!("{:.3} µs", s * 1e6)
    } else {
        format!("{:.3} ms", s * 1e3)
    }
}

impl fmt::Display for Comparison {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let steps = self.plume.samples.len().max(self.rapier.samples.len()) - 1;
        let per_s = 1.0 / self.dt;
        let h = if (per_s - per_s.round()).abs() < 1e-9 * per_s {
            format!("1/{} s", per_s.round())
        } else {
            format!("{} s", self.dt)
        };
        writeln!(
            f,
            "plume vs rapier3d-f64: {} links, {} dof, h = {h}, {steps} steps",
            self.link_names.len(),
            self.dof,
        )?;
        let substeps = match self.substeps {
            1 => "one substep per step, so both integrate with h".to_owned(),
            n => format!("{n} substeps of h/{n} per step"),
        };
        writeln!(
            f,
            "  plume: {}; rapier: multibody, {substeps}",
            self.integrator.name()
        )?;
        writeln!(
            f,
            "joint-coordinate difference, max |q_plume − q_rapier| over [0, t]:"
        )?;
        if self.joint_names.iter().any(|n| n.ends_with(".rotation")) {
            writeln!(
                f,
                "  (ball and free joints: the angle between the orientations, the distance between the positions)"
            )?;
        }
        for r in &self.rows {
            match r.joint {
                Some(j) => writeln!(
                    f,
                    "  t = {:<8} {:.3e} {:<3} ({})",
                    seconds(r.t),
                    r.max_dq,
                    self.joint_units[j],
                    self.joint_names[j]
                )?,
                None => writeln!(f, "  t = {:<8} {:.3e}", seconds(r.t), r.max_dq)?,
            }
        }
        match self.energy_unit {
            Some(u) => writeln!(f, "energy drift, max |E − E₀| in m·g·L = {u:.4} J:")?,
            None => writeln!(f, "energy drift, max |E − E₀| in J:")?,
        }
        for run in [&self.plume, &self.rapier] {
            writeln!(f, "  {:<8} {:.3e}", run.engine, self.energy_drift(run))?;
        }
        writeln!(f, "wall time per step:")?;
        for run in [&self.plume, &self.rapier] {
            writeln!(
                f,
                "  {:<8} {:>12}   ({} steps timed)",
                run.engine,
                wall(run.wall_per_step),
                run.timed_steps
            )?;
        }
        writeln!(f, "  ratio    {:.1}× (rapier / plume)", self.speed_ratio())?;
        for run in [&self.plume, &self.rapier] {
            if let Some(why) = &run.stopped {
                writeln!(f, "note: {} stopped early: {why}", run.engine)?;
            }
        }
        Ok(())
    }
}
