//! What the stability report runs: engines, time steps, budgets ([`StabilityOptions`]).

use super::*;
use crate::progress::Progress;
use plume_core::Integrator;

/// The default time steps of the stability report: 1/15, 1/60 and 1/240 s.
pub fn stability_dts() -> Vec<f64> {
    vec![1.0 / 15.0, 1.0 / 60.0, 1.0 / 240.0]
}

/// Settings of [`stability`]. The default is the report: every integrator and
/// rapier, dt ∈ {1/15, 1/60, 1/240} s plus each scene's own, each scene's horizon.
#[derive(Clone, Debug)]
pub struct StabilityOptions {
    /// Time steps run for every scene, s.
    pub dts: Vec<f64>,
    /// Also run each scene at its own [`StressScene::dt`] (if not already in `dts`).
    pub include_scene_dt: bool,
    /// plume's integrators, in report order.
    pub integrators: Vec<Integrator>,
    /// Also run rapier3d-f64 at every dt, one substep per step ([`Engine::RAPIER`]).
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
            out.push(Engine::RAPIER);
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
pub(crate) fn sorted_dts(mut dts: Vec<f64>) -> Vec<f64> {
    dts.sort_by(|a, b| b.total_cmp(a));
    dts.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs());
    dts
}
