//! The stability report: does each engine survive each stress scene at each step size?
//!
//! The accuracy report asks how *well* an integrator does on a well-behaved scene; this
//! one asks whether it *survives* a hard one — stiff springs, heavy damping, mass ratios
//! of 1e4, a near-weightless link, a fast gyroscopic rotor, a 1000-link chain — and, if
//! not, when and how it fails. Every [`StressScene`] is run with every engine (plume's
//! integrators and rapier3d-f64 at the same step h, one substep per step) at every
//! time step (1/15, 1/60 and 1/240 s by default, plus the scene's own dt) over the
//! scene's horizon, each run from a fresh world.
//!
//! The statuses are defined on [`stability`] (the module is private; its items are
//! re-exported at the crate root).
//!
//! ## Flow
//! [`StressScene`]s (from scene files, [`load_stress_scenes`]) → `measure` (one run per
//! scene × engine × dt, budgeted) → [`StabilityReport`] → `table` (CSV, markdown) and
//! `grid` (an SVG/PNG grid of statuses). Nothing mutates a scene.

mod grid;
mod measure;
mod scale;
mod table;

pub use scale::EnergyScale;

use crate::error::ReportError;
use crate::labels::{dt_label, integrator_label};
use crate::progress::{Progress, Tracker};
use glam::DVec3;
use plume_core::{ArticulationSpec, Integrator, StepError};
use std::path::Path;

/// One scene of the stability report: an articulation under gravity, with the dt its
/// file was written for and the horizon it is run over.
#[derive(Clone, Debug, PartialEq)]
pub struct StressScene {
    /// Name used in tables and charts (a file's stem, e.g. `stiff_spring`).
    pub name: String,
    /// The articulation.
    pub spec: ArticulationSpec,
    /// Gravity in the world frame, m/s².
    pub gravity: DVec3,
    /// The scene's own time step, s; also run when
    /// [`StabilityOptions::include_scene_dt`] is set.
    pub dt: f64,
    /// How long each run lasts, s (capped by [`StabilityOptions::max_horizon`]).
    pub horizon: f64,
}

impl StressScene {
    /// A scene with dt = 1/60 s and a 10 s horizon.
    pub fn new(name: impl Into<String>, spec: ArticulationSpec, gravity: DVec3) -> Self {
        Self {
            name: name.into(),
            spec,
            gravity,
            dt: 1.0 / 60.0,
            horizon: 10.0,
        }
    }

    /// A loaded scene file: its articulation and gravity, its `dt`, and its `duration`
    /// as the horizon.
    pub fn from_scene(name: impl Into<String>, scene: &plume_scene::Scene) -> Self {
        Self {
            name: name.into(),
            spec: scene.spec.clone(),
            gravity: scene.gravity,
            dt: scene.dt,
            horizon: scene.duration,
        }
    }

    /// Read a scene file ([`plume_scene::Scene::load`]); its name is the file stem.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ReportError> {
        let path = path.as_ref();
        let scene = plume_scene::Scene::load(path)?;
        let name = path
            .file_stem()
            .map_or_else(|| scene.file.clone(), |s| s.to_string_lossy().into_owned());
        Ok(Self::from_scene(name, &scene))
    }
}

/// Every `*.toml` scene in `dir` (not recursing), sorted by file name — how `plume
/// report stability` finds `scenes/stress/`.
pub fn load_stress_scenes(dir: impl AsRef<Path>) -> Result<Vec<StressScene>, ReportError> {
    let dir = dir.as_ref();
    let io = |source| ReportError::Io {
        path: dir.to_owned(),
        source,
    };
    let mut paths = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io)? {
        let path = entry.map_err(io)?.path();
        if path.is_file() && path.extension().is_some_and(|e| e == "toml") {
            paths.push(path);
        }
    }
    paths.sort();
    paths.iter().map(StressScene::load).collect()
}

/// What steps a scene: one of plume's integrators, or rapier.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Engine {
    /// plume with this integrator (implicit joint springs and dampers on, the default).
    Plume(Integrator),
    /// rapier3d-f64 through [`plume_rapier::RapierWorld`]: a multibody, one substep of
    /// h per step.
    Rapier,
}

impl Engine {
    /// The integrator's label ([`integrator_label`]) or `rapier-f64`.
    pub fn label(&self) -> String {
        match self {
            Engine::Plume(i) => integrator_label(*i),
            Engine::Rapier => "rapier-f64".into(),
        }
    }
}

/// The default time steps of the stability report: 1/15, 1/60 and 1/240 s.
pub fn stability_dts() -> Vec<f64> {
    vec![1.0 / 15.0, 1.0 / 60.0, 1.0 / 240.0]
}

/// Settings of [`stability`]. The default is the issue's report: every integrator and
/// rapier, dt ∈ {1/15, 1/60, 1/240} s plus each scene's own, each scene's horizon.
#[derive(Clone, Debug)]
pub struct StabilityOptions {
    /// Time steps run for every scene, s.
    pub dts: Vec<f64>,
    /// Also run each scene at its own [`StressScene::dt`] (if not already in `dts`).
    pub include_scene_dt: bool,
    /// plume's integrators, in report order.
    pub integrators: Vec<Integrator>,
    /// Also run rapier3d-f64 at every dt.
    pub rapier: bool,
    /// Upper bound on every scene's horizon, s (`f64::INFINITY`: the scenes' own).
    pub max_horizon: f64,
    /// Wall-time budget of one run, s: a run projected to take longer is stopped and
    /// reported [`StabilityStatus::Skipped`].
    pub budget_s: f64,
    /// |q̇| bound (rad/s or m/s) past which a step counts as diverged
    /// ([`plume_core::World::set_limits`]). The default, 1e4, is 100 times the fastest
    /// joint of any stress scene (the 100 rad/s rotor): a run that gets there has
    /// blown up, and stopping it there saves stepping on to infinity.
    pub max_qd: f64,
    /// Energy gain, in energy scales ([`EnergyScale`]), above which a finished run is
    /// [`StabilityStatus::Drifting`]. The default 0.1: a tenth of what the scene has to
    /// exchange, more than any scheme gains where it is usable (semi-implicit Euler on
    /// the stress scenes at dt = 1/60 gains at most 0.06), and an error no-one would
    /// mistake for the scene's physics.
    pub drift_tolerance: f64,
    /// Where to report progress (one update per run).
    pub progress: Progress,
}

impl Default for StabilityOptions {
    fn default() -> Self {
        Self {
            dts: stability_dts(),
            include_scene_dt: true,
            integrators: Integrator::ALL.to_vec(),
            rapier: true,
            max_horizon: f64::INFINITY,
            // A run of a small scene takes milliseconds; only the 1000-link chain under
            // implicit midpoint, dopri5 or rapier gets near this. 5 s caps what they can
            // cost (each is stopped once, then not started at smaller dt) and keeps the
            // whole default report under two minutes on the project machine.
            budget_s: 5.0,
            max_qd: 1e4,
            drift_tolerance: 0.1,
            progress: Progress::Hidden,
        }
    }
}

impl StabilityOptions {
    /// The engines run, in report order: the integrators, then rapier.
    pub fn engines(&self) -> Vec<Engine> {
        let mut out: Vec<Engine> = self.integrators.iter().map(|&i| Engine::Plume(i)).collect();
        if self.rapier {
            out.push(Engine::Rapier);
        }
        out
    }

    /// The time steps `scene` is run at, largest first.
    pub fn dts_for(&self, scene: &StressScene) -> Vec<f64> {
        let mut dts = self.dts.clone();
        if self.include_scene_dt {
            dts.push(scene.dt);
        }
        sorted_dts(dts)
    }
}

/// Largest first, without near-duplicates (relative 1e-9: 1/60 typed as 0.01666… in a
/// scene file is the 1/60 of the options).
fn sorted_dts(mut dts: Vec<f64>) -> Vec<f64> {
    dts.sort_by(|a, b| b.total_cmp(a));
    dts.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs());
    dts
}

/// How one run ended (defined precisely on [`stability`]).
#[derive(Clone, Debug, PartialEq)]
pub enum StabilityStatus {
    /// Every step finished; the energy gain stayed within the tolerance.
    Stable,
    /// Every step finished; the energy gain exceeded the tolerance.
    Drifting,
    /// A step failed.
    Diverged {
        /// Simulated time at the start of the failed step, s.
        time: f64,
        /// Why (for rapier: the same variants, built from its state).
        error: StepError,
    },
    /// Stopped (or not started) because it would exceed the wall-time budget.
    Skipped {
        /// Wall time per step, s: measured in this run, or in the run at a larger dt
        /// that was stopped (then this run was not started).
        seconds_per_step: f64,
        /// Projected wall time of the whole run, s.
        estimated_s: f64,
        /// Simulated time reached when it was stopped, s (0 if not started).
        time: f64,
    },
}

impl StabilityStatus {
    /// `stable`, `drifting`, `diverged` or `skipped`.
    pub fn name(&self) -> &'static str {
        match self {
            StabilityStatus::Stable => "stable",
            StabilityStatus::Drifting => "drifting",
            StabilityStatus::Diverged { .. } => "diverged",
            StabilityStatus::Skipped { .. } => "skipped",
        }
    }

    /// For a human: when and why it diverged, how slow a skipped run was.
    pub fn detail(&self) -> String {
        match self {
            StabilityStatus::Stable | StabilityStatus::Drifting => String::new(),
            StabilityStatus::Diverged { time, error } => format!("at t = {time:.3} s: {error}"),
            StabilityStatus::Skipped {
                seconds_per_step,
                estimated_s,
                time,
            } => format!(
                "too slow: ~{} s/step, ~{estimated_s:.0} s for the run (stopped at t = {time:.3} s)",
                short(*seconds_per_step)
            ),
        }
    }
}

/// Two significant digits, plain where readable.
fn short(v: f64) -> String {
    if v != 0.0 && !(1e-2..1e3).contains(&v.abs()) {
        format!("{v:.1e}")
    } else {
        format!("{v:.2}")
    }
}

/// One run: a scene, an engine, a time step.
#[derive(Clone, Debug, PartialEq)]
pub struct StabilityRow {
    /// The scene's name.
    pub scene: String,
    /// The engine.
    pub engine: Engine,
    /// The time step, s.
    pub dt: f64,
    /// The horizon, s.
    pub horizon: f64,
    /// How it ended.
    pub status: StabilityStatus,
    /// Steps taken (the failed one not counted).
    pub steps: u64,
    /// The energy the integrator created over the steps taken, in the scene's
    /// [`EnergyScale`]s — what decides stable against drifting: `max (E − E₀)` for a
    /// conservative scene, `max (E − min over earlier steps of E)` (the largest rise)
    /// for a dissipative one. E counts what the exact dynamics conserve: kinetic and
    /// gravitational energy, armature, springs and `−τ·q` for constant joint forces.
    /// `None` if no step was taken.
    pub energy_gain: Option<f64>,
    /// The energy lost, `max (E₀ − E)`, in energy scales, for a conservative scene: an
    /// integrator's numerical damping (of a stiff mode it cannot resolve, say).
    /// Reported, not judged: losing energy is not instability. `None` for a
    /// dissipative scene (its loss is physics) or if no step was taken.
    pub energy_loss: Option<f64>,
    /// The largest |q̇| over every dof and step taken (rad/s or m/s); `None` if no step
    /// was taken.
    pub max_qd: Option<f64>,
    /// Wall time spent stepping, s (building the world and measuring energy not
    /// counted).
    pub wall_s: f64,
}

/// What a report says about each scene.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneSummary {
    /// The scene's name.
    pub name: String,
    /// Links in its articulation.
    pub links: usize,
    /// Degrees of freedom.
    pub dof: usize,
    /// Its horizon in this report, s.
    pub horizon: f64,
    /// The time steps it was run at, s, largest first.
    pub dts: Vec<f64>,
    /// The unit of its energy gains and losses.
    pub energy_scale: EnergyScale,
    /// Whether it has joint damping (then the energy gain is the largest rise).
    pub dissipative: bool,
}

/// The result of [`stability`].
#[derive(Clone, Debug, PartialEq)]
pub struct StabilityReport {
    /// One summary per scene, in input order.
    pub scenes: Vec<SceneSummary>,
    /// The engines, in report order.
    pub engines: Vec<Engine>,
    /// Every time step any scene was run at, largest first.
    pub dts: Vec<f64>,
    /// One row per run: scenes outer, then engines, then dts largest first.
    pub rows: Vec<StabilityRow>,
    /// [`StabilityOptions::drift_tolerance`] of the run.
    pub drift_tolerance: f64,
    /// [`StabilityOptions::max_qd`] of the run.
    pub max_qd: f64,
    /// [`StabilityOptions::budget_s`] of the run.
    pub budget_s: f64,
}

impl StabilityReport {
    /// The row of `scene` × `engine` at `dt` (dt within 1e-9 relative).
    pub fn row(&self, scene: &str, engine: Engine, dt: f64) -> Option<&StabilityRow> {
        self.rows.iter().find(|r| {
            r.scene == scene && r.engine == engine && (r.dt - dt).abs() <= 1e-9 * dt.abs()
        })
    }

    /// The summary of `scene`.
    pub fn scene(&self, scene: &str) -> Option<&SceneSummary> {
        self.scenes.iter().find(|s| s.name == scene)
    }
}

/// Run every scene with every engine of `options` at every time step. This is what
/// `plume report stability` runs, on every scene in `scenes/stress/`
/// ([`load_stress_scenes`]).
///
/// # What the statuses mean
/// A run takes `round(horizon / dt)` steps. After every step the state is checked and
/// the energy recorded: the *energy gain* is the energy the integrator created
/// ([`StabilityRow::energy_gain`]), in units of the scene's [`EnergyScale`] `E_s`.
/// Then:
/// - **diverged at t**: a step failed: plume returned a [`StepError`] — a non-finite
///   q̈, q̇ or q, |q̇| above [`StabilityOptions::max_qd`] ([`StepError::LimitExceeded`]),
///   an implicit solve that did not converge, an adaptive substep that underflowed — or
///   rapier's state came out non-finite or above the same |q̇| bound (reported as the
///   same [`StepError`] variants). `t` is the simulated time at the start of that step.
///   A run whose |q̇| grows without bound ends here, at the bound.
/// - **drifting**: every step finished, but the energy gain exceeded
///   [`StabilityOptions::drift_tolerance`] (default 0.1 E_s): the run is finite, yet
///   the integrator has created a tenth of the energy the scene has to exchange.
/// - **stable**: every step finished and the energy gain stayed within that tolerance.
/// - **skipped**: the run would take longer than [`StabilityOptions::budget_s`] of wall
///   time (projected from the steps it took), so it was stopped; a run at a smaller dt
///   of the same scene and engine is then not started (it costs at least as much).
///
/// Only a *gain* counts. In a conservative scene it is `max (E − E₀)`; the loss
/// `max (E₀ − E)` is reported beside it ([`StabilityRow::energy_loss`]) but does not
/// make a run drift — damping a stiff mode it cannot resolve is what an implicit
/// scheme is for, and it is bounded. In a *dissipative* scene (any joint damping) the
/// exact energy can only fall, so the gain is the largest rise of the energy above its
/// running minimum, and losing energy is physics. Constant joint forces count as
/// potential (`−τ·q`), so a motor spinning an arm up against its dampers is
/// dissipative, not a source.
///
/// Divergence is data: a failed step ends its run with [`StabilityStatus::Diverged`].
/// An error means a scene does not build or the options are invalid.
///
/// ```
/// use glam::{DMat3, DVec3};
/// use plume_core::{ArticulationSpec, Body, Integrator, Joint, LinkSpec};
/// use plume_report::{stability, Engine, StabilityOptions, StabilityStatus, StressScene};
///
/// // A stiff joint spring: I = 0.08 + 1·0.5² = 0.33 kg·m² about the joint, so
/// // ω = √(k/I) = 1000 rad/s and ω·dt ≈ 17 at dt = 1/60.
/// let rod = Body::new(1.0, DVec3::new(0.0, -0.5, 0.0), DMat3::from_diagonal(DVec3::new(0.08, 0.001, 0.08)));
/// let spec = ArticulationSpec::new()
///     .link(LinkSpec::new("rod", rod, Joint::revolute(DVec3::Z)).q(0.01).spring(3.3e5, 0.0));
/// let scene = StressScene::new("spring", spec, DVec3::new(0.0, -9.81, 0.0));
/// let options = StabilityOptions {
///     dts: vec![1.0 / 60.0],
///     integrators: vec![Integrator::SemiImplicitEuler, Integrator::ExplicitEuler],
///     rapier: false,
///     max_horizon: 1.0,
///     ..StabilityOptions::default()
/// };
/// let report = stability(&[scene], &options).unwrap();
/// let status = |i| &report.row("spring", Engine::Plume(i), 1.0 / 60.0).unwrap().status;
/// assert_eq!(status(Integrator::SemiImplicitEuler), &StabilityStatus::Stable);
/// assert_eq!(status(Integrator::ExplicitEuler).name(), "diverged");
/// println!("{}", report.markdown());
/// ```
pub fn stability(
    scenes: &[StressScene],
    options: &StabilityOptions,
) -> Result<StabilityReport, ReportError> {
    check_options(scenes, options)?;
    let engines = options.engines();
    let plans = scenes
        .iter()
        .map(|s| measure::Plan::new(s, options))
        .collect::<Result<Vec<_>, _>>()?;
    let total: usize = plans.iter().map(|p| p.dts.len() * engines.len()).sum();
    let mut tracker = Tracker::new(&options.progress, total as u64);
    let mut rows = Vec::with_capacity(total);
    for plan in &plans {
        for &engine in &engines {
            // A run stopped for time at one dt would cost at least as much at a smaller
            // one (as many substeps or more over the same horizon): don't start it.
            let mut too_slow: Option<f64> = None;
            for &dt in &plan.dts {
                let stage = format!(
                    "{} {} dt = {}",
                    plan.scene.name,
                    engine.label(),
                    dt_label(dt)
                );
                let row = match too_slow {
                    Some(seconds_per_step) => plan.not_started(engine, dt, seconds_per_step),
                    None => plan.run(engine, dt)?,
                };
                if let StabilityStatus::Skipped {
                    seconds_per_step, ..
                } = row.status
                {
                    too_slow = Some(seconds_per_step);
                }
                rows.push(row);
                tracker.advance(1, &stage);
            }
        }
    }
    tracker.finish();
    Ok(StabilityReport {
        scenes: plans.iter().map(measure::Plan::summary).collect(),
        dts: sorted_dts(plans.iter().flat_map(|p| p.dts.iter().copied()).collect()),
        engines,
        rows,
        drift_tolerance: options.drift_tolerance,
        max_qd: options.max_qd,
        budget_s: options.budget_s,
    })
}

fn check_options(scenes: &[StressScene], o: &StabilityOptions) -> Result<(), ReportError> {
    let bad = |what: String| Err(ReportError::Options(what));
    if scenes.is_empty() {
        return bad("no scene to run".into());
    }
    if o.dts.is_empty() && !o.include_scene_dt {
        return bad("no time step to run".into());
    }
    let positive = |v: f64| v.is_finite() && v > 0.0;
    for s in scenes {
        if !positive(s.dt) || !positive(s.horizon) {
            return bad(format!(
                "scene {}: dt ({}) and horizon ({}) must be finite and > 0",
                s.name, s.dt, s.horizon
            ));
        }
    }
    if let Some(dt) = o.dts.iter().find(|&&dt| !positive(dt)) {
        return bad(format!("time step {dt} must be finite and > 0"));
    }
    if o.integrators.is_empty() && !o.rapier {
        return bad("no engine to run".into());
    }
    for (name, v) in [
        ("max horizon", o.max_horizon),
        ("budget", o.budget_s),
        ("max |qd|", o.max_qd),
        ("drift tolerance", o.drift_tolerance),
    ] {
        // Infinity is allowed: no cap.
        if v.is_nan() || v <= 0.0 {
            return bad(format!("{name} must be > 0 (got {v})"));
        }
    }
    Ok(())
}
