//! One stability run: a fresh world (plume or rapier) stepped over the horizon, its
//! state checked and its energy recorded after every step, within a wall-time budget.

use super::{EnergyScale, SceneSummary, StabilityOptions, StabilityRow};
use super::{StabilityStatus, StressScene};
use crate::energy::EnergyMeter;
use crate::error::ReportError;
use crate::Engine;
use plume_core::model::ModelLink;
use plume_core::{
    ArticulationModel, Frame, FrameSource, Limits, Recorder, StepAt, StepError, World,
};
use plume_rapier::RapierWorld;
use std::ops::Range;
use std::time::{Duration, Instant};

/// A run is judged against its budget only once it has spent this fraction of it, so
/// that the projection rests on more than the first step's timer noise — unless that
/// first step alone already took this long.
const PROJECT_AFTER: f64 = 1.0 / 20.0;

/// Everything the runs of one scene share.
pub(crate) struct Plan<'a> {
    pub scene: &'a StressScene,
    pub dts: Vec<f64>,
    horizon: f64,
    options: &'a StabilityOptions,
    meter: EnergyMeter,
    scale: EnergyScale,
    dissipative: bool,
    /// The link of each configuration and each velocity coordinate (for rapier's
    /// errors: with ball or free joints nq ≠ nv).
    coordinate_links: CoordinateLinks,
    links: usize,
}

impl<'a> Plan<'a> {
    pub fn new(scene: &'a StressScene, options: &'a StabilityOptions) -> Result<Self, ReportError> {
        let mut world = World::new(scene.gravity);
        let id = world.add_articulation(&scene.spec)?;
        Ok(Self {
            scene,
            dts: options.dts_for(scene),
            horizon: scene.horizon.min(options.max_horizon),
            options,
            meter: EnergyMeter::new(world.model(id), scene.gravity),
            scale: EnergyScale::of(&scene.spec, scene.gravity)?,
            dissipative: scene
                .spec
                .links
                .iter()
                .any(|l| l.damping.iter().flatten().any(|&c| c > 0.0)),
            coordinate_links: CoordinateLinks::of(&world.model(id)),
            links: scene.spec.links.len(),
        })
    }

    pub fn summary(&self) -> SceneSummary {
        SceneSummary {
            name: self.scene.name.clone(),
            links: self.links,
            dof: self.coordinate_links.v.len(),
            horizon: self.horizon,
            dts: self.dts.clone(),
            energy_scale: self.scale,
            dissipative: self.dissipative,
        }
    }

    fn steps(&self, dt: f64) -> u64 {
        ((self.horizon / dt).round() as u64).max(1)
    }

    fn row(&self, engine: Engine, dt: f64, status: StabilityStatus) -> StabilityRow {
        StabilityRow {
            scene: self.scene.name.clone(),
            engine,
            dt,
            horizon: self.horizon,
            status,
            steps: 0,
            energy_gain: None,
            energy_loss: None,
            max_qd: None,
            wall_s: 0.0,
        }
    }

    /// The row of a run not started because a run at a larger dt was too slow.
    pub fn not_started(&self, engine: Engine, dt: f64, seconds_per_step: f64) -> StabilityRow {
        let status = StabilityStatus::Skipped {
            seconds_per_step,
            estimated_s: seconds_per_step * self.steps(dt) as f64,
            time: 0.0,
        };
        self.row(engine, dt, status)
    }

    /// Run `engine` at `dt` over the horizon.
    pub fn run(&self, engine: Engine, dt: f64) -> Result<StabilityRow, ReportError> {
        let limits = Limits {
            max_qd: self.options.max_qd,
            max_qdd: f64::INFINITY,
        };
        match engine {
            Engine::Plume(integrator) => {
                let mut world = World::new(self.scene.gravity);
                let id = world.add_articulation(&self.scene.spec)?;
                world.set_integrator(integrator);
                world.set_limits(limits);
                // Build the chain buffers before the clock starts. A failure here
                // (q̈ not finite at the initial state) shows again at the first step.
                let _ = world.forward();
                // plume's step checks its own state.
                let step = |w: &mut World| w.step(dt);
                Ok(self.drive(engine, dt, world, id, step, |_, _| Ok(())))
            }
            Engine::Rapier { substeps } => {
                let (mut world, id) =
                    RapierWorld::from_spec(&self.scene.spec, self.scene.gravity, dt)?;
                world.set_substeps(substeps);
                let step = |w: &mut RapierWorld| {
                    w.step();
                    Ok(())
                };
                let names = &self.coordinate_links;
                let check = |frame: &Frame, at| plume_checks(frame, at, names, limits.max_qd);
                Ok(self.drive(engine, dt, world, id, step, check))
            }
        }
    }

    /// Step `world` to the horizon (or a failure, or the budget), recording and
    /// `check`ing its state after every step; only `step` is timed.
    fn drive<S: FrameSource>(
        &self,
        engine: Engine,
        dt: f64,
        mut world: S,
        id: S::Id,
        mut step: impl FnMut(&mut S) -> Result<(), StepError>,
        check: impl Fn(&Frame, StepAt) -> Result<(), StepError>,
    ) -> StabilityRow {
        let steps = self.steps(dt);
        let budget = self.options.budget_s;
        let mut recorder = Recorder::new(&world, id);
        let f0 = recorder.record(&world);
        let mut watch = EnergyWatch::new(self.meter.of_frame(f0), self.dissipative);
        let mut max_qd = 0.0f64;
        let mut stepping = Duration::ZERO;
        let mut status = None;
        let mut done = 0;
        let start = Instant::now();
        while done < steps {
            let at = StepAt {
                step: done,
                time: world.time(),
            };
            let t = Instant::now();
            let result = step(&mut world);
            stepping += t.elapsed();
            let frame = recorder.record(&world);
            if let Err(error) = result.and_then(|()| check(frame, at)) {
                status = Some(StabilityStatus::Diverged {
                    time: at.time,
                    error,
                });
                break;
            }
            done += 1;
            watch.observe(self.meter.of_frame(frame));
            max_qd = frame.qd.iter().fold(max_qd, |m, v| m.max(v.abs()));
            let spent = start.elapsed().as_secs_f64();
            let projected = spent / done as f64 * steps as f64;
            if done < steps && spent > PROJECT_AFTER * budget && projected > budget {
                status = Some(StabilityStatus::Skipped {
                    seconds_per_step: stepping.as_secs_f64() / done as f64,
                    estimated_s: projected,
                    time: frame.t,
                });
                break;
            }
        }
        let gain = watch.gain / self.scale.joules;
        let status = status.unwrap_or(if gain <= self.options.drift_tolerance {
            StabilityStatus::Stable
        } else {
            StabilityStatus::Drifting
        });
        let loss = (!self.dissipative).then_some(watch.loss / self.scale.joules);
        StabilityRow {
            steps: done,
            energy_gain: (done > 0).then_some(gain),
            energy_loss: loss.filter(|_| done > 0),
            max_qd: (done > 0).then_some(max_qd),
            wall_s: stepping.as_secs_f64(),
            ..self.row(engine, dt, status)
        }
    }
}

/// The energy gain and loss of a run so far (see [`StabilityRow::energy_gain`]).
struct EnergyWatch {
    e0: f64,
    dissipative: bool,
    /// The lowest energy so far.
    low: f64,
    /// The gain so far, J.
    gain: f64,
    /// The loss so far (conservative scenes), J.
    loss: f64,
}

impl EnergyWatch {
    fn new(e0: f64, dissipative: bool) -> Self {
        Self {
            e0,
            dissipative,
            low: e0,
            gain: 0.0,
            loss: 0.0,
        }
    }

    fn observe(&mut self, e: f64) {
        if !e.is_finite() {
            // A finite state whose energy overflows: as much gained as can be.
            self.gain = f64::INFINITY;
            return;
        }
        self.low = self.low.min(e);
        let gain = if self.dissipative {
            e - self.low
        } else {
            e - self.e0
        };
        self.gain = self.gain.max(gain);
        self.loss = self.loss.max(self.e0 - e);
    }
}

/// The link that owns each coordinate of q (`q`) and of q̇, q̈ (`v`).
struct CoordinateLinks {
    q: Vec<String>,
    v: Vec<String>,
}

impl CoordinateLinks {
    fn of(model: &ArticulationModel) -> Self {
        let per = |range: fn(&ModelLink) -> Range<usize>| -> Vec<String> {
            model
                .links
                .iter()
                .flat_map(|l| std::iter::repeat_n(l.name.clone(), range(l).len()))
                .collect()
        };
        Self {
            q: per(ModelLink::q_range),
            v: per(ModelLink::v_range),
        }
    }
}

/// plume's per-step checks (finite q̈, q̇, q; |q̇| bound) on a state of an engine that
/// makes none of its own (rapier), reported as the [`StepError`] plume would return.
fn plume_checks(
    frame: &Frame,
    at: StepAt,
    names: &CoordinateLinks,
    max_qd: f64,
) -> Result<(), StepError> {
    for (quantity, values) in [("qdd", &frame.qdd), ("qd", &frame.qd), ("q", &frame.q)] {
        let names = if quantity == "q" { &names.q } else { &names.v };
        let link = |k: usize| names.get(k).cloned().unwrap_or_default();
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return Err(StepError::NonFinite {
                at,
                link: link(k),
                articulation: 0, // the rapier world holds one
                quantity,
                value: values[k],
            });
        }
        if quantity == "qd" {
            if let Some(k) = values.iter().position(|v| v.abs() > max_qd) {
                return Err(StepError::LimitExceeded {
                    at,
                    link: link(k),
                    articulation: 0, // the rapier world holds one
                    quantity,
                    value: values[k],
                    limit: max_qd,
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_watch_counts_gain_and_loss() {
        let mut w = EnergyWatch::new(10.0, true);
        for e in [9.0, 5.0, 6.0, 2.0, 2.5] {
            w.observe(e);
        }
        // Dissipative: falling is physics; the worst rise is 5 → 6.
        assert_eq!(w.gain, 1.0);
        let mut w = EnergyWatch::new(10.0, false);
        for e in [9.0, 12.5, 7.0, 10.0] {
            w.observe(e);
        }
        // Conservative: measured from E₀ both ways.
        assert_eq!((w.gain, w.loss), (2.5, 3.0));
    }

    #[test]
    fn coordinates_are_named_by_their_links_when_nq_differs_from_nv() {
        // A free body carrying a ball-jointed link: q has 7 + 4 coordinates, q̇ 6 + 3.
        let body = plume_core::Body::new(1.0, glam::DVec3::ZERO, glam::DMat3::IDENTITY);
        let spec = plume_core::ArticulationSpec::new()
            .link(plume_core::LinkSpec::new(
                "base",
                body,
                plume_core::Joint::free(),
            ))
            .link(
                plume_core::LinkSpec::new("arm", body, plume_core::Joint::spherical())
                    .parent("base"),
            );
        let scene = StressScene::new("floating", spec, glam::DVec3::ZERO);
        let options = StabilityOptions::default();
        let plan = Plan::new(&scene, &options).unwrap();
        assert_eq!(plan.summary().dof, 9);
        let names = &plan.coordinate_links;
        let (base, arm) = ("base".to_owned(), "arm".to_owned());
        assert_eq!(names.q[6], base);
        assert_eq!(names.q[7], arm);
        assert_eq!(names.v[5], base);
        assert_eq!(names.v[6], arm);
        assert_eq!((names.q.len(), names.v.len()), (11, 9));
    }
}
