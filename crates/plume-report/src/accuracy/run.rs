//! One simulation run: a fresh world of one engine (plume or rapier) holding the
//! scene, stepped to a given time.

use crate::error::ReportError;
use crate::Engine;
use glam::DVec3;
use plume_core::{ArticulationId, ArticulationModel, ArticulationSpec, Frame, FrameSource, World};
use plume_rapier::{RapierId, RapierWorld};
use std::time::Instant;

/// How `duration` is covered with steps of `dt`: `full` steps of `dt`, then one
/// shorter step `last` if `dt` does not divide `duration`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Schedule {
    pub full: u64,
    pub last: Option<f64>,
    pub dt: f64,
}

impl Schedule {
    pub fn new(duration: f64, dt: f64) -> Self {
        let n = duration / dt;
        // A remainder below 1e-9 steps is round-off in `duration / dt` (1/15 · 150 is
        // not exactly 10 in f64), not a step that was meant.
        let full = if (n - n.round()).abs() < 1e-9 {
            n.round()
        } else {
            n.floor()
        };
        let rest = duration - full * dt;
        let last = (rest > 1e-9 * dt).then_some(rest);
        Self {
            full: full as u64,
            last,
            dt,
        }
    }

    /// Number of world steps.
    pub fn steps(&self) -> u64 {
        self.full + u64::from(self.last.is_some())
    }
}

/// A step failed: the world stopped at `time` — for plume, the start of the failed
/// step; for rapier, whose state is checked after steps, the time at that check (the
/// end of the step, or of the timed stretch, where q or q̇ was first seen not finite).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Diverged {
    pub time: f64,
    pub reason: String,
}

/// The world a run steps. Both are kilobytes, and a sweep holds one run at a time:
/// boxing either would only add an indirection to every timed step.
#[allow(clippy::large_enum_variant)]
enum Sim {
    Plume { world: World, id: ArticulationId },
    Rapier { world: RapierWorld, id: RapierId },
}

/// One articulation in a fresh world of one engine, ready to step, and the frame its
/// state is read into.
pub(crate) struct Run {
    sim: Sim,
    frame: Frame,
}

impl Run {
    /// The scene in `engine`, to be stepped at `dt` (rapier fixes its step when the
    /// world is made; plume takes it per step).
    pub fn new(
        spec: &ArticulationSpec,
        gravity: DVec3,
        engine: Engine,
        dt: f64,
    ) -> Result<Self, ReportError> {
        let sim = match engine {
            Engine::Plume(integrator) => {
                let mut world = World::new(gravity);
                let id = world.add_articulation(spec)?;
                world.set_integrator(integrator);
                // Build the chain buffers now, so that a timed run does not include
                // it. A failure here (q̈ not finite at the initial state) shows again
                // at the first step, where it is recorded.
                let _ = world.forward();
                Sim::Plume { world, id }
            }
            Engine::Rapier { substeps } => {
                let (mut world, id) = RapierWorld::from_spec(spec, gravity, dt)?;
                world.set_substeps(substeps);
                Sim::Rapier { world, id }
            }
        };
        let mut run = Self {
            sim,
            frame: Frame::default(),
        };
        // Builders check the initial state: nothing non-finite to find here.
        let _ = run.read();
        Ok(run)
    }

    /// The model of the articulation, as the engine describes it.
    pub fn model(&self) -> ArticulationModel {
        match &self.sim {
            Sim::Plume { world, id } => world.model(*id).clone(),
            Sim::Rapier { world, id } => FrameSource::model(world, *id),
        }
    }

    /// Read the state into the frame, and check it: plume checks its own state in
    /// every step, rapier does not, so its q and q̇ are checked here.
    fn read(&mut self) -> Result<(), Diverged> {
        match &self.sim {
            Sim::Plume { world, id } => world.read_joints(*id, &mut self.frame),
            Sim::Rapier { world, id } => {
                world.read_joints(*id, &mut self.frame);
                let f = &self.frame;
                if !f.q.iter().chain(&f.qd).all(|x| x.is_finite()) {
                    return Err(Diverged {
                        time: world.time(),
                        reason: "rapier's q or q̇ is not finite".into(),
                    });
                }
            }
        }
        Ok(())
    }

    /// Take the steps of `schedule`, calling `after_step` with (q, q̇) after each.
    pub fn advance(
        &mut self,
        schedule: &Schedule,
        mut after_step: impl FnMut(&[f64], &[f64]),
    ) -> Result<(), Diverged> {
        let steps = std::iter::repeat_n(schedule.dt, schedule.full as usize);
        for h in steps.chain(schedule.last) {
            self.step(h)?;
            self.read()?;
            after_step(&self.frame.q, &self.frame.qd);
        }
        Ok(())
    }

    /// Take the steps of `schedule` in `chunks` consecutive stretches of (nearly) equal
    /// step counts and return the wall time of each, s. rapier's state is checked at
    /// the end of each stretch, outside the clock (a non-finite state stays so).
    pub fn advance_timed(
        &mut self,
        schedule: &Schedule,
        chunks: u64,
    ) -> Result<Vec<f64>, Diverged> {
        let n = schedule.full;
        let chunks = chunks.clamp(1, n.max(1));
        let mut times = Vec::with_capacity(chunks as usize);
        for k in 0..chunks {
            let (from, to) = (k * n / chunks, (k + 1) * n / chunks);
            let start = Instant::now();
            for _ in from..to {
                self.step(schedule.dt)?;
            }
            if k + 1 == chunks {
                if let Some(h) = schedule.last {
                    self.step(h)?;
                }
            }
            times.push(start.elapsed().as_secs_f64());
            self.read()?;
        }
        Ok(times)
    }

    /// Wall time of one step of `dt`, s: the fastest of 5 batches of 32 steps, so that
    /// another process taking the core during one batch does not inflate it. Stops at
    /// a failed step (the measured run records it) and returns 0 if no batch finished.
    pub fn seconds_per_step(&mut self, dt: f64) -> f64 {
        const BATCHES: usize = 5;
        const STEPS: u32 = 32;
        let mut best = f64::INFINITY;
        for _ in 0..BATCHES {
            let start = Instant::now();
            for _ in 0..STEPS {
                if self.step(dt).is_err() {
                    return if best.is_finite() { best } else { 0.0 };
                }
            }
            best = best.min(start.elapsed().as_secs_f64() / f64::from(STEPS));
            if self.read().is_err() {
                return best;
            }
        }
        best
    }

    fn step(&mut self, dt: f64) -> Result<(), Diverged> {
        match &mut self.sim {
            Sim::Plume { world, .. } => world.step(dt).map_err(|e| Diverged {
                time: world.time(),
                reason: e.to_string(),
            }),
            Sim::Rapier { world, .. } => {
                if world.h() != dt {
                    world.set_h(dt).map_err(|e| Diverged {
                        time: world.time(),
                        reason: e.to_string(),
                    })?;
                }
                world.step();
                Ok(())
            }
        }
    }

    /// The state `(q, q̇)` as one vector, q first (as last read: after a step of
    /// [`Run::advance`] or a stretch of [`Run::advance_timed`]).
    pub fn state(&self) -> Vec<f64> {
        let mut x = self.frame.q.clone();
        x.extend_from_slice(&self.frame.qd);
        x
    }

    /// (q, q̇) as last read.
    pub fn q_qd(&self) -> (&[f64], &[f64]) {
        (&self.frame.q, &self.frame.qd)
    }
}

/// The max-norm of `a − b`.
pub(crate) fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_covers_the_duration() {
        let s = Schedule::new(10.0, 1.0 / 15.0);
        assert_eq!((s.full, s.last), (150, None));
        let s = Schedule::new(1.0, 0.3);
        assert_eq!(s.full, 3);
        // 1 − 3·0.3 in f64: exact to round-off of one subtraction.
        assert!((s.last.unwrap() - 0.1).abs() < 1e-15);
        assert_eq!(s.steps(), 4);
    }
}
