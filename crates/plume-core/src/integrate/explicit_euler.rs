//! Explicit (forward) Euler.

use crate::aba::forward_dynamics;
use crate::chain::ChainGroup;
use crate::spatial::Motion;

/// `q ← q ⊕ dt·q̇`, `q̇ ← q̇ + dt·q̈(q, q̇)`, both from the state at the start.
pub(super) fn step(g: &mut ChainGroup, a_base: Motion, dt: f64) {
    forward_dynamics(g, a_base);
    let s = &mut g.state;
    g.layout.integrate(&mut s.q, None, &s.qd, dt);
    for (qd, qdd) in s.qd.iter_mut().zip(&s.qdd) {
        *qd += dt * qdd;
    }
}
