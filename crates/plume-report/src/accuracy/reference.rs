//! The reference state at the horizon: RK4 at a step far below the sweep's, checked by
//! halving that step once more.

use super::run::{max_abs_diff, Run, Schedule};
use crate::error::ReportError;
use crate::progress::Tracker;
use crate::Engine;
use glam::DVec3;
use plume_core::{ArticulationSpec, Integrator};

/// The reference is plume's RK4.
const RK4: Engine = Engine::Plume(Integrator::Rk4);

/// The two reference runs must agree to this (max-norm over q and q̇) at the horizon.
/// RK4 at 1/8 of the finest step has 8⁴ ≈ 4000 times less truncation error than RK4
/// in the sweep: with the default sweep (finest 1/3840 s) that is ~1e-16 on the
/// 45° double pendulum over 10 s, so 1e-10 leaves ample room for round-off (the two
/// runs agree to 1.5e-13 there). A trajectory that amplifies round-off past it, as
/// the chaotic 135° double pendulum does (1e-8 over 10 s), fails, and the report says
/// so.
pub const REFERENCE_TOLERANCE: f64 = 1e-10;

/// The reference step is the sweep's finest dt divided by this (if the budget allows).
pub const REFERENCE_REFINEMENT: f64 = 8.0;

/// The reference trajectory and its convergence check.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceCheck {
    /// RK4 step of the first reference run, s.
    pub dt: f64,
    /// RK4 step of the check run (`dt / 2`), s; its state is the reference.
    pub dt_check: f64,
    /// `max |x(dt) − x(dt/2)|` over q and q̇ at the horizon (NaN if a run failed).
    pub disagreement: f64,
    /// The bound the disagreement must stay under ([`REFERENCE_TOLERANCE`]).
    pub tolerance: f64,
    /// A step error in either reference run, if one failed.
    pub failure: Option<String>,
}

impl ReferenceCheck {
    /// Whether both runs finished and agree to the tolerance.
    pub fn converged(&self) -> bool {
        self.failure.is_none() && self.disagreement <= self.tolerance
    }
}

/// Run the reference: RK4 at `dt_min / 8` and `dt_min / 16` up to `horizon`. If the
/// calibrated cost of both runs exceeds `budget_s`, the step is doubled (at most
/// three times, up to `dt_min` itself) and the check says how well that converged.
/// Returns the check and the finer run's state `(q, q̇)`, if both runs finished.
pub(crate) fn reference(
    spec: &ArticulationSpec,
    gravity: DVec3,
    horizon: f64,
    dt_min: f64,
    budget_s: f64,
    tracker: &mut Tracker,
) -> Result<(ReferenceCheck, Option<Vec<f64>>), ReportError> {
    let planned = planned_steps(horizon, dt_min);
    let mut dt = dt_min / REFERENCE_REFINEMENT;
    let per_step = calibrate(spec, gravity, dt)?;
    for _ in 0..3 {
        let steps = (Schedule::new(horizon, dt).steps() * 3) as f64; // dt and dt/2
        if steps * per_step <= budget_s {
            break;
        }
        dt *= 2.0;
    }
    let mut check = ReferenceCheck {
        dt,
        dt_check: dt / 2.0,
        disagreement: f64::NAN,
        tolerance: REFERENCE_TOLERANCE,
        failure: None,
    };
    let mut states = Vec::new();
    let mut counted = 0;
    for (h, label) in [(dt, "reference"), (dt / 2.0, "reference check")] {
        let schedule = Schedule::new(horizon, h);
        let mut run = Run::new(spec, gravity, RK4, h)?;
        let mut since = 0;
        let result = run.advance(&schedule, |_, _| {
            since += 1;
            if since == 1 << 14 {
                tracker.advance(since, label);
                counted += since;
                since = 0;
            }
        });
        tracker.advance(since, label);
        counted += since;
        match result {
            Ok(()) => states.push(run.state()),
            Err(d) => {
                check.failure = Some(format!("RK4 at dt = {h:e} s: {}", d.reason));
                break;
            }
        }
    }
    // Coarsening or a failure leaves planned work undone: count it as done.
    tracker.advance(planned.saturating_sub(counted), "reference");
    if let [coarse, fine] = &states[..] {
        check.disagreement = max_abs_diff(coarse, fine);
        Ok((check, states.pop()))
    } else {
        Ok((check, None))
    }
}

/// Steps the reference takes at the planned step `dt_min / 8` (both runs).
pub(crate) fn planned_steps(horizon: f64, dt_min: f64) -> u64 {
    let dt = dt_min / REFERENCE_REFINEMENT;
    Schedule::new(horizon, dt).steps() + Schedule::new(horizon, dt / 2.0).steps()
}

/// Wall time of one RK4 step at `dt`, from a short run.
fn calibrate(spec: &ArticulationSpec, gravity: DVec3, dt: f64) -> Result<f64, ReportError> {
    Ok(Run::new(spec, gravity, RK4, dt)?.seconds_per_step(dt))
}
