//! Running the report: every scene × engine × time step ([`stability`]).

use super::*;
use crate::error::ReportError;
use crate::labels::dt_label;
use crate::progress::Tracker;

/// Run every scene with every engine of `options` at every time step. This is what
/// `plume report stability` runs, on every scene in `scenes/stress/`
/// ([`load_stress_scenes`]).
///
/// # What the statuses mean
/// A run takes `round(horizon / dt)` steps. After every step the state is checked and
/// the energy recorded: the *energy gain* is the energy the integrator created
/// ([`StabilityRow::energy_gain`]), in units of the scene's [`EnergyScale`] `E_s`.
/// Then:
/// - **diverged at t**: a step failed: plume returned a [`StepError`](plume_core::StepError) — a non-finite
///   q̈, q̇ or q, |q̇| above [`StabilityOptions::max_qd`] ([`StepError::LimitExceeded`](plume_core::StepError::LimitExceeded)),
///   an implicit solve that did not converge, an adaptive substep that underflowed — or
///   rapier's state came out non-finite or above the same |q̇| bound (reported as the
///   same [`StepError`](plume_core::StepError) variants). `t` is the simulated time at the start of that step.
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
