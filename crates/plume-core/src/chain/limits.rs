//! Joint limits as one-sided stops, folded into a group's spring and damper inputs.
//!
//! A limited joint's stop is a spring with its rest on the end it is past or about to
//! pass, and a damper, present only for a step that starts past that end or whose
//! predicted position `q + dt·q̇` lies past it. The first condition keeps a stiff stop
//! engaged while the joint sits in it: on the prediction alone, a stop that puts the
//! joint back on its end in one step would let go the next step, and the joint would
//! chatter on the end. The passes already take joint springs and dampers implicitly (they add
//! `h·b + h²·k` to `D`), so the stop needs no pass of its own: before each step
//! [`LimitRows::apply`] writes, for each limited row, the joint's own spring and
//! damping (its *base*, as the ECS gave them) plus the stop's, if it is engaged. Two
//! springs on one coordinate are one spring:
//! `k₁(q − r₁) + k₂(q − r₂) = (k₁ + k₂)(q − (k₁r₁ + k₂r₂)/(k₁ + k₂))`.
//!
//! Effort limits ([`EffortRow`]) clamp the applied τ rows after each gather.
//!
//! The passes run with springs and dampers switched on only for a step in which some
//! stop of the group is engaged ([`LimitRows::engaged`]); in every other step they are
//! the passes of the same group without limits, so a limit that is not reached changes
//! no bit of the motion and costs only a check of the limited rows: from
//! `SCREEN_FROM` rows on, a screen over contiguous rows without a branch per row
//! (`LimitRow::stop`'s four comparisons each, [`Screen`]); below, row by row. (Members that
//! share a group share the switch: a step in which one member's stop engages runs the
//! spring-damper passes for all of them, equal to the plain ones to rounding.) A group
//! without limits has no rows and pays nothing.

use super::JointInputs;
use crate::ecs::Entity;

/// One limited 1-dof joint of one member: its rows and its stop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LimitRow {
    /// Configuration row (into `ChainState::q`).
    pub q: usize,
    /// Velocity row (into `ChainState::qd` and the joint inputs).
    pub v: usize,
    pub lower: f64,
    pub upper: f64,
    /// The stop's stiffness and damping; `None`: the default for the step.
    pub stiffness: Option<f64>,
    pub damping: Option<f64>,
    /// The joint's inertia `M_ii` that the default stop is scaled by.
    pub inertia: f64,
    /// The joint's own damping, stiffness and rest (what the ECS gave).
    pub base: [f64; 3],
    /// The stop was engaged for the last step: its inputs hold base plus stop.
    pub engaged: bool,
}

/// One effort-limited 1-dof joint of one member: its τ row, clamped to ±`effort`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct EffortRow {
    /// Velocity row (into the joint inputs' `tau`).
    pub v: usize,
    pub effort: f64,
    /// The link, to name it when a clamp is reported.
    pub link: Entity,
}

/// The first joint force an [`LimitRows::clamp_efforts`] clamped, and how many it
/// clamped in all.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Clamped {
    pub link: Entity,
    pub tau: f64,
    pub effort: f64,
    pub count: u64,
}

/// Every limited joint of a group.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct LimitRows {
    rows: Vec<LimitRow>,
    pub efforts: Vec<EffortRow>,
    /// Some stop is engaged for the current step (set by [`Self::apply`]): the passes
    /// take the spring and damper inputs.
    pub engaged: bool,
    screen: Screen,
}

/// The limited rows' ends laid out as the state is, for one check per step that runs
/// without a branch over contiguous rows: the rows of one link's coordinate, one per
/// member of the group, are consecutive in the chain state, and so are those of
/// consecutive 1-dof links, so limited links one after the other are one run of rows
/// (a member without the limit has the ends ±∞).
#[derive(Clone, Debug, Default, PartialEq)]
struct Screen {
    runs: Vec<Run>,
    /// Each run's ends, run after run.
    lower: Vec<f64>,
    upper: Vec<f64>,
}

/// `len` consecutive configuration rows from `q` and velocity rows from `v`, whose
/// ends start at `at` in [`Screen::lower`] and [`Screen::upper`].
#[derive(Clone, Copy, Debug, PartialEq)]
struct Run {
    q: usize,
    v: usize,
    at: usize,
    len: usize,
}

impl Screen {
    /// From rows in the group's order, each link's rows together, `lanes` to a link.
    fn new(rows: &[LimitRow], lanes: usize) -> Self {
        let mut s = Screen::default();
        let mut block = None;
        for r in rows {
            let start = (r.q - r.q % lanes, r.v - r.v % lanes);
            if block != Some(start) {
                block = Some(start);
                match s.runs.last_mut() {
                    Some(run) if (run.q + run.len, run.v + run.len) == start => run.len += lanes,
                    _ => s.runs.push(Run {
                        q: start.0,
                        v: start.1,
                        at: s.lower.len(),
                        len: lanes,
                    }),
                }
                s.lower
                    .extend(std::iter::repeat_n(f64::NEG_INFINITY, lanes));
                s.upper.extend(std::iter::repeat_n(f64::INFINITY, lanes));
            }
            let at = s.lower.len() - lanes + r.q % lanes;
            (s.lower[at], s.upper[at]) = (r.lower, r.upper);
        }
        s
    }

    /// Whether some row's stop would engage ([`LimitRow::stop`]'s test, row for row:
    /// the same comparisons, so NaN engages nothing here either).
    fn any_past(&self, q: &[f64], qd: &[f64], dt: f64, predict: bool) -> bool {
        let mut past = false;
        for r in &self.runs {
            let ends = self.lower[r.at..][..r.len]
                .iter()
                .zip(&self.upper[r.at..][..r.len]);
            let state = q[r.q..][..r.len].iter().zip(&qd[r.v..][..r.len]);
            for ((&lo, &up), (&x, &v)) in ends.zip(state) {
                let p = if predict { x + dt * v } else { x };
                past |= (x > up) | (p > up) | (x < lo) | (p < lo);
            }
        }
        past
    }
}

impl LimitRow {
    /// The stop's `(stiffness, damping, rest)` for a step of `dt` from `(q, q̇)`, if `q`
    /// or (with `predict`, for a stop taken implicitly) the predicted position
    /// `q + dt·q̇` lies past an end. The default stop is critically damped with time
    /// constant `2·dt` for inertia `M_ii`: `ω = 1/(2·dt)`, `k = M_ii·ω²`,
    /// `b = 2·M_ii·ω`. At `dt = 0` (an evaluation of q̈ alone) the default stop is
    /// taken at the default step.
    fn stop(&self, q: f64, qd: f64, dt: f64, predict: bool) -> Option<(f64, f64, f64)> {
        let predicted = if predict { q + dt * qd } else { q };
        let rest = if q > self.upper || predicted > self.upper {
            self.upper
        } else if q < self.lower || predicted < self.lower {
            self.lower
        } else {
            return None;
        };
        let omega = 0.5 / if dt > 0.0 { dt } else { DEFAULT_DT };
        let k = self.stiffness.unwrap_or(self.inertia * omega * omega);
        let b = self.damping.unwrap_or(2.0 * self.inertia * omega);
        Some((k, b, rest))
    }
}

/// The step the default stop is scaled for when no step is taken (q̈ alone,
/// [`crate::World::forward`]), as documented on [`crate::JointLimit`].
const DEFAULT_DT: f64 = 1.0 / 240.0;

/// The number of limited rows from which [`LimitRows::apply`] screens them first.
const SCREEN_FROM: usize = 8;

impl LimitRows {
    /// The rows of a group whose members are `lanes` wide, in the order the group's
    /// links and members come (each link's rows together).
    pub fn new(rows: Vec<LimitRow>, efforts: Vec<EffortRow>, lanes: usize) -> Self {
        LimitRows {
            screen: Screen::new(&rows, lanes),
            rows,
            efforts,
            engaged: false,
        }
    }

    /// The stop engaged on velocity row `v` at `(q, q̇)` with no step taken, as
    /// [`crate::World::forward`] applies it: `(stiffness, damping, rest)`, or `None`
    /// if the row has no limit or is within it.
    pub fn stop_at(&self, v: usize, q: &[f64], qd: &[f64]) -> Option<(f64, f64, f64)> {
        let row = self.rows.iter().find(|r| r.v == v)?;
        row.stop(q[row.q], qd[row.v], 0.0, false)
    }

    /// Write each limited row's base back, so that the inputs are what the ECS gave
    /// (before a gather, which writes only the rows whose component exists).
    pub fn restore(&self, inputs: &mut JointInputs) {
        for r in &self.rows {
            let [b, k, rest] = r.base;
            inputs.damping[r.v] = b;
            inputs.stiffness[r.v] = k;
            inputs.rest[r.v] = rest;
        }
    }

    /// Take each limited row's base from the inputs (after a gather).
    pub fn capture(&mut self, inputs: &JointInputs) {
        for r in &mut self.rows {
            r.base = [inputs.damping[r.v], inputs.stiffness[r.v], inputs.rest[r.v]];
        }
    }

    /// Clamp each effort-limited row's applied τ to ±effort (after a gather, which
    /// writes the commanded τ). A group without joint forces has no τ rows to clamp.
    pub fn clamp_efforts(&self, inputs: &mut JointInputs) -> Option<Clamped> {
        if inputs.tau.is_empty() {
            return None;
        }
        let mut clamped: Option<Clamped> = None;
        for r in &self.efforts {
            let tau = inputs.tau[r.v];
            if tau.abs() > r.effort {
                inputs.tau[r.v] = r.effort.copysign(tau);
                match &mut clamped {
                    Some(c) => c.count += 1,
                    None => {
                        clamped = Some(Clamped {
                            link: r.link,
                            tau,
                            effort: r.effort,
                            count: 1,
                        })
                    }
                }
            }
        }
        clamped
    }

    /// Set each limited row's damping and spring for a step of `dt` from `(q, q̇)`:
    /// the base, plus the stop where it is engaged (`predict`: see [`LimitRow::stop`]).
    /// A row whose stop is not engaged now and was not for the last step is not
    /// written, and while no stop was engaged a group of `SCREEN_FROM` rows or more
    /// first screens them together ([`Screen`]): most steps then cost the four
    /// comparisons per row, without a branch per row.
    pub fn apply(
        &mut self,
        inputs: &mut JointInputs,
        q: &[f64],
        qd: &[f64],
        dt: f64,
        predict: bool,
    ) {
        // A handful of rows is cheaper to check one by one: on the thesis pendulum's two
        // limited joints the screen's loop cost more than it saved (1.07–1.09× the
        // unlimited step against 1.02–1.03× row by row, `cargo bench --bench limits`).
        let screened = self.rows.len() >= SCREEN_FROM;
        if screened && !self.engaged && !self.screen.any_past(q, qd, dt, predict) {
            return; // no row engages now or did for the last step: nothing to write
        }
        self.engaged = false;
        for r in &mut self.rows {
            let stop = r.stop(q[r.q], qd[r.v], dt, predict);
            if stop.is_none() && !r.engaged {
                continue; // the inputs hold the base already
            }
            r.engaged = stop.is_some();
            self.engaged |= r.engaged;
            let [b0, k0, rest0] = r.base;
            let (b, k, rest) = match stop {
                None => (b0, k0, rest0),
                Some((ks, bs, rs)) => {
                    let k = k0 + ks;
                    let rest = if k > 0.0 {
                        (k0 * rest0 + ks * rs) / k
                    } else {
                        rs
                    };
                    (b0 + bs, k, rest)
                }
            };
            inputs.damping[r.v] = b;
            inputs.stiffness[r.v] = k;
            inputs.rest[r.v] = rest;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(lower: f64, upper: f64) -> LimitRow {
        LimitRow {
            q: 0,
            v: 0,
            lower,
            upper,
            stiffness: None,
            damping: None,
            inertia: 2.0,
            base: [0.0; 3],
            engaged: false,
        }
    }

    #[test]
    fn a_stop_engages_only_past_an_end_and_is_critically_damped_by_default() {
        let r = row(-1.0, 1.0);
        let dt = 0.01;
        assert_eq!(r.stop(0.0, 50.0, dt, true), None); // predicted 0.5: inside
        assert_eq!(r.stop(0.99, -5.0, dt, true), None); // leaving the upper end
                                                        // Still past the end but leaving it: held until back inside.
        assert_eq!(r.stop(1.01, -5.0, dt, true).map(|s| s.2), Some(1.0));
        // Taken explicitly, a stop waits until the joint is past the end.
        assert_eq!(r.stop(0.99, 2.0, dt, false), None);
        let (k, b, rest) = r.stop(0.99, 2.0, dt, true).expect("predicted 1.01 > 1");
        assert_eq!(rest, 1.0);
        // b² = 4·k·M: critical damping; √(k/M) = 1/(2·dt): time constant 2·dt.
        assert!((b * b - 4.0 * k * r.inertia).abs() <= 1e-9 * b * b);
        assert!(((k / r.inertia).sqrt() * 2.0 * dt - 1.0).abs() < 1e-12);
        let (_, _, rest) = r.stop(-1.2, 0.0, dt, false).expect("past the lower end");
        assert_eq!(rest, -1.0);
    }

    #[test]
    fn a_stop_adds_to_the_joints_own_spring_as_one_spring() {
        let rows = vec![LimitRow {
            stiffness: Some(30.0),
            damping: Some(4.0),
            ..row(f64::NEG_INFINITY, 1.0)
        }];
        let mut rows = LimitRows::new(rows, vec![], 1);
        let mut inputs = JointInputs {
            tau: vec![],
            damping: vec![0.5],
            stiffness: vec![10.0],
            rest: vec![0.2],
            armature: vec![],
            external: vec![],
        };
        rows.capture(&inputs);
        rows.apply(&mut inputs, &[1.5], &[0.0], 0.01, true);
        assert!(rows.engaged);
        assert_eq!(inputs.damping[0], 4.5);
        assert_eq!(inputs.stiffness[0], 40.0);
        // 10·(q − 0.2) + 30·(q − 1) = 40·(q − 0.8)
        assert!((inputs.rest[0] - 0.8).abs() < 1e-15);
        // Back inside: the joint's own spring and damper alone.
        rows.apply(&mut inputs, &[0.0], &[0.0], 0.01, true);
        assert!(!rows.engaged);
        assert_eq!(
            (inputs.damping[0], inputs.stiffness[0], inputs.rest[0]),
            (0.5, 10.0, 0.2)
        );
    }

    #[test]
    fn the_screen_engages_exactly_where_some_rows_stop_does() {
        // Three limited links of a group four members wide, configuration rows offset
        // from velocity rows (as after a ball joint), a gap before the third (two runs),
        // one member unlimited per link, and states that hit each comparison, NaN and
        // ±∞ included.
        let lanes = 4;
        let mut rows = Vec::new();
        for (link, (lower, upper)) in [(-1.0, 1.0), (f64::NEG_INFINITY, 0.5), (-0.2, 2.0)]
            .into_iter()
            .enumerate()
        {
            for m in (0..lanes).filter(|&m| m != link) {
                rows.push(LimitRow {
                    q: (link + 2 + usize::from(link == 2)) * lanes + m,
                    v: (link + 1) * lanes + m,
                    ..row(lower, upper)
                });
            }
        }
        let limits = LimitRows::new(rows.clone(), vec![], lanes);
        assert_eq!(limits.screen.runs.len(), 2);
        let values = [
            0.0,
            0.49,
            0.51,
            -0.21,
            1.5,
            -1.5,
            3.0,
            -3.0,
            80.0,
            -80.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut seed = 7u64;
        let mut pick = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            values[(seed >> 33) as usize % values.len()]
        };
        let (mut engaged, mut free) = (0, 0);
        for _ in 0..4000 {
            let q: Vec<f64> = (0..6 * lanes).map(|_| pick() * 0.1).collect();
            let qd: Vec<f64> = (0..4 * lanes).map(|_| pick()).collect();
            for (dt, predict) in [(0.01, true), (0.01, false), (0.0, true)] {
                let rowwise = rows
                    .iter()
                    .any(|r| r.stop(q[r.q], qd[r.v], dt, predict).is_some());
                assert_eq!(limits.screen.any_past(&q, &qd, dt, predict), rowwise);
                *if rowwise { &mut engaged } else { &mut free } += 1;
            }
        }
        // Both answers were seen often (the check is not vacuous either way).
        assert!(
            engaged > 1000 && free > 100,
            "{engaged} engaged, {free} free"
        );
    }

    #[test]
    fn an_effort_limit_clamps_only_what_exceeds_it_and_counts_the_clamps() {
        let link = |i| Entity::from_raw_parts(i, 0);
        let efforts = (0..3)
            .map(|i| EffortRow {
                v: i as usize,
                effort: 2.0,
                link: link(i),
            })
            .collect();
        let rows = LimitRows::new(vec![], efforts, 1);
        let mut inputs = JointInputs {
            tau: vec![1.5, -7.0, 9.0, 100.0],
            damping: vec![],
            stiffness: vec![],
            rest: vec![],
            armature: vec![],
            external: vec![],
        };
        let c = rows.clamp_efforts(&mut inputs).expect("two rows exceed 2");
        // Row 3 has no effort limit; rows 1 and 2 keep their sign.
        assert_eq!(inputs.tau, [1.5, -2.0, 2.0, 100.0]);
        assert_eq!((c.link, c.tau, c.effort, c.count), (link(1), -7.0, 2.0, 2));
        assert_eq!(rows.clamp_efforts(&mut inputs), None, "now inside");
    }
}
