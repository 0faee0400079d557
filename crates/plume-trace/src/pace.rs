//! Pacing a live view: real time × speed.

use std::time::{Duration, Instant};

/// Keeps a served run at real time × speed: each simulated instant is due
/// `Δt × wall_per_sim` of wall time after the one before, so a run that steps faster
/// sleeps, while a pause between steps (or a step slower than the pace) is not made up
/// by sprinting afterwards.
#[derive(Clone, Copy, Debug)]
pub struct Pace {
    /// Wall seconds per simulated second (1 / speed).
    wall_per_sim: f64,
    /// A wall-clock instant and the simulated time due then.
    anchor: (Instant, f64),
}

impl Pace {
    /// Real time × `speed`, from simulated time `t` now. `None` unless `speed` is
    /// finite and > 0.
    pub fn new(speed: f64, t: f64) -> Option<Self> {
        (speed.is_finite() && speed > 0.0).then(|| Pace {
            wall_per_sim: 1.0 / speed,
            anchor: (Instant::now(), t),
        })
    }

    /// Sleep until simulated time `t` is due; if it is overdue, it is due now.
    pub fn keep(&mut self, t: f64) {
        let (wall0, t0) = self.anchor;
        let ahead = ((t - t0) * self.wall_per_sim).clamp(0.0, 1e9);
        let due = wall0 + Duration::from_secs_f64(ahead);
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        } else {
            self.anchor = (now, t);
        }
    }
}
