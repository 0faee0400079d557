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
    /// The slowest pace: a simulated second per 1000 s of wall time (slower, a step
    /// would sleep for minutes out of reach of Ctrl-C).
    pub const MIN_SPEED: f64 = 1e-3;

    /// Real time × `speed`, from simulated time `t` now. `None` unless `speed` is
    /// finite and at least [`MIN_SPEED`](Self::MIN_SPEED).
    pub fn new(speed: f64, t: f64) -> Option<Self> {
        (speed.is_finite() && speed >= Self::MIN_SPEED).then(|| Pace {
            wall_per_sim: 1.0 / speed,
            anchor: (Instant::now(), t),
        })
    }

    /// Sleep until simulated time `t` is due; if it is overdue, it is due now.
    pub fn keep(&mut self, t: f64) {
        let (wall0, t0) = self.anchor;
        let ahead = ((t - t0) * self.wall_per_sim).clamp(0.0, 1e6);
        let due = wall0 + Duration::from_secs_f64(ahead);
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        } else {
            self.anchor = (now, t);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pace_sleeps_to_real_time_and_does_not_make_up_a_pause() {
        assert!(Pace::new(0.0, 0.0).is_none() && Pace::new(f64::NAN, 0.0).is_none());
        assert!(Pace::new(Pace::MIN_SPEED / 2.0, 0.0).is_none());
        // 10× real time: 0.5 simulated seconds are due 50 ms after the start.
        let mut pace = Pace::new(10.0, 0.0).unwrap();
        let start = Instant::now();
        pace.keep(0.5);
        assert!(start.elapsed() >= Duration::from_millis(50));
        // A pause: the next instant is overdue, so it is due now (no sleep), and the
        // one after it 10 ms later.
        std::thread::sleep(Duration::from_millis(200));
        let resumed = Instant::now();
        pace.keep(0.6);
        let after_overdue = resumed.elapsed();
        pace.keep(0.7);
        assert!(
            after_overdue < Duration::from_millis(5),
            "{after_overdue:?}"
        );
        assert!(resumed.elapsed() >= Duration::from_millis(10));
    }
}
