//! What the stability report found: a status per run ([`StabilityStatus`],
//! [`StabilityRow`]), per scene ([`SceneSummary`]), and the whole [`StabilityReport`].

use super::*;
use plume_core::StepError;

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
pub(crate) fn short(v: f64) -> String {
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
