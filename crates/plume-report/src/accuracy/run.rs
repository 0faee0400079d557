//! One simulation run: a fresh world holding the scene, stepped to a given time.

use glam::DVec3;
use plume_core::{ArticulationId, ArticulationSpec, BuildError, Integrator, World};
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

/// A step failed: the world stopped at `time` (the start of the failed step).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Diverged {
    pub time: f64,
    pub reason: String,
}

/// A world holding one articulation, ready to step.
pub(crate) struct Run {
    pub world: World,
    pub id: ArticulationId,
}

impl Run {
    pub fn new(
        spec: &ArticulationSpec,
        gravity: DVec3,
        integrator: Integrator,
    ) -> Result<Self, BuildError> {
        let mut world = World::new(gravity);
        let id = world.add_articulation(spec)?;
        world.set_integrator(integrator);
        // Build the chain buffers now, so that a timed run does not include it.
        // A failure here (q̈ not finite at the initial state) shows again at the
        // first step, where it is recorded.
        let _ = world.forward();
        Ok(Self { world, id })
    }

    /// Take the steps of `schedule`, calling `after_step` after each.
    pub fn advance(
        &mut self,
        schedule: &Schedule,
        mut after_step: impl FnMut(&World, ArticulationId),
    ) -> Result<(), Diverged> {
        for _ in 0..schedule.full {
            self.step(schedule.dt)?;
            after_step(&self.world, self.id);
        }
        if let Some(h) = schedule.last {
            self.step(h)?;
            after_step(&self.world, self.id);
        }
        Ok(())
    }

    /// Take the steps of `schedule` in `chunks` consecutive stretches of (nearly) equal
    /// step counts and return the wall time of each, s.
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
                if self.world.step(dt).is_err() {
                    return if best.is_finite() { best } else { 0.0 };
                }
            }
            best = best.min(start.elapsed().as_secs_f64() / f64::from(STEPS));
        }
        best
    }

    fn step(&mut self, dt: f64) -> Result<(), Diverged> {
        self.world.step(dt).map_err(|e| Diverged {
            time: self.world.time(),
            reason: e.to_string(),
        })
    }

    /// The state `(q, q̇)` as one vector, q first.
    pub fn state(&self) -> Vec<f64> {
        let mut x = self.world.q(self.id);
        x.extend(self.world.qd(self.id));
        x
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
