//! Semi-implicit Euler.

use crate::aba::forward_dynamics_implicit;
use crate::chain::ChainGroup;
use crate::spatial::Motion;

/// `q̇ ← q̇ + dt·q̈(q, q̇)`, then `q ← q ⊕ dt·q̇` (a sum for 1-dof joints). Fixed
/// rows have q̈ = 0 and stay at 0, so the loop needs no branch. With `implicit_joints`, joint springs
/// and dampers are evaluated at the end of the step (see
/// [`crate::aba::forward_dynamics_implicit`]).
pub(super) fn step(g: &mut ChainGroup, a_base: Motion, dt: f64, implicit_joints: bool) {
    forward_dynamics_implicit(g, a_base, if implicit_joints { dt } else { 0.0 });
    let s = &mut g.state;
    if g.layout.multi == 0 {
        for ((q, qd), qdd) in s.q.iter_mut().zip(s.qd.iter_mut()).zip(&s.qdd) {
            *qd += dt * qdd;
            *q += dt * *qd;
        }
        return;
    }
    for (qd, qdd) in s.qd.iter_mut().zip(&s.qdd) {
        *qd += dt * qdd;
    }
    g.layout.integrate(&mut s.q, None, &s.qd, dt);
}
