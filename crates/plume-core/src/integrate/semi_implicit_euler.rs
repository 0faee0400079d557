//! Semi-implicit Euler.

use crate::aba::forward_dynamics;
use crate::chain::ChainGroup;
use crate::spatial::Motion;

/// `q̇ ← q̇ + dt·q̈(q, q̇)`, then `q ← q + dt·q̇`. World and fixed rows have q̈ = 0
/// and stay at 0, so the loop needs no branch.
pub(super) fn step(g: &mut ChainGroup, a_base: Motion, dt: f64) {
    forward_dynamics(g, a_base);
    let s = &mut g.state;
    for ((q, qd), qdd) in s.q.iter_mut().zip(s.qd.iter_mut()).zip(&s.qdd) {
        *qd += dt * qdd;
        *q += dt * *qd;
    }
}
