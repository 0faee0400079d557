//! What a sweep measures and how hard it may work: [`AccuracyOptions`].

use crate::progress::Progress;
use crate::Engine;
use plume_core::Integrator;

/// The default dt sweep: 1/15 s halving down to 1/3840 s (nine steps; 1/60 s is the
/// usual game rate, 1/3840 s is 64 substeps of it).
pub fn default_dts() -> Vec<f64> {
    (0..9)
        .map(|k| 1.0 / (15.0 * f64::from(1u32 << k)))
        .collect()
}

/// Settings of an accuracy sweep. `AccuracyOptions::default()` is the full sweep: every
/// integrator, then rapier3d-f64 with 1 and 4 substeps per step, dt from 1/15 s to
/// 1/3840 s, a 10 s horizon for the error and a 60 s one for the energy drift.
#[derive(Clone, Debug)]
pub struct AccuracyOptions {
    /// A name for the scene, used as the table heading and in chart titles.
    pub title: String,
    /// Simulated time (s) at which the state error is measured, and the length of the
    /// timed runs.
    pub horizon: f64,
    /// Simulated time (s) over which the energy drift is measured.
    pub long_horizon: f64,
    /// The time steps to sweep, in s (any order; reported in this order).
    pub dts: Vec<f64>,
    /// plume's integrators to sweep, reported in this order.
    pub integrators: Vec<Integrator>,
    /// rapier3d-f64 runs to sweep after them, one per entry: the substeps per step
    /// (each ≥ 1; empty: no rapier rows). rapier steps the same scene at the same dt,
    /// and is measured against the same plume reference.
    pub rapier_substeps: Vec<usize>,
    /// How many timed runs over the horizon each combination gets (at least 1); per
    /// sixteenth of the run the fastest repeat counts (see [`crate::Row`]).
    pub repeats: usize,
    /// Wall-time budget (s) of one combination (its timed runs plus its energy run), as
    /// estimated from a short calibration run. A combination over budget is not run and
    /// is reported as [`crate::Status::Skipped`]. The reference trajectory may use
    /// four times this budget (it coarsens its step to fit, see
    /// [`crate::ReferenceCheck`]).
    pub budget_s: f64,
    /// Where to report progress.
    pub progress: Progress,
}

impl Default for AccuracyOptions {
    fn default() -> Self {
        Self {
            title: "scene".into(),
            horizon: 10.0,
            long_horizon: 60.0,
            dts: default_dts(),
            integrators: Integrator::ALL.to_vec(),
            rapier_substeps: vec![1, 4],
            repeats: 3,
            // The slowest default combination on the double pendulum (rapier-f64-x4 at
            // 1/3840 s, ~3 s on this project's AMD EPYC; dopri5 there ~2.5 s on a 2 GHz
            // Zen 1 core): 10 s leaves room for a slower machine and stops a 64-link
            // implicit run taking minutes.
            budget_s: 10.0,
            progress: Progress::Hidden,
        }
    }
}

impl AccuracyOptions {
    /// The engines swept, in report order: the integrators, then rapier at each
    /// substep count.
    pub fn engines(&self) -> Vec<Engine> {
        let plume = self.integrators.iter().map(|&i| Engine::Plume(i));
        let rapier = self
            .rapier_substeps
            .iter()
            .map(|&substeps| Engine::Rapier { substeps });
        plume.chain(rapier).collect()
    }
}
