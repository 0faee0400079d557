//! Classic fourth-order Runge–Kutta.

use super::Scratch;
use crate::aba::forward_dynamics;
use crate::chain::ChainGroup;
use crate::spatial::Motion;

/// With `y = (q, q̇)`, `f(y) = (q̇, q̈(q, q̇))`:
/// `k₁ = f(y₀)`, `k₂ = f(y₀ + h/2·k₁)`, `k₃ = f(y₀ + h/2·k₂)`, `k₄ = f(y₀ + h·k₃)`,
/// `y₁ = y₀ + h/6·(k₁ + 2k₂ + 2k₃ + k₄)`. The group's state arrays are the
/// evaluation point of each stage.
pub(super) fn step(g: &mut ChainGroup, s: &mut Scratch, a_base: Motion, h: f64) {
    s.save_start(g);
    for stage in 0..4 {
        if stage > 0 {
            let c = if stage == 3 { h } else { 0.5 * h };
            let st = &mut g.state;
            for r in 0..st.q.len() {
                st.q[r] = s.q0[r] + c * s.kq[stage - 1][r];
                st.qd[r] = s.qd0[r] + c * s.kqd[stage - 1][r];
            }
        }
        s.kq[stage].copy_from_slice(&g.state.qd);
        forward_dynamics(g, a_base);
        s.kqd[stage].copy_from_slice(&g.state.qdd);
    }
    let st = &mut g.state;
    for r in 0..st.q.len() {
        let kq = s.kq[0][r] + 2.0 * s.kq[1][r] + 2.0 * s.kq[2][r] + s.kq[3][r];
        let kqd = s.kqd[0][r] + 2.0 * s.kqd[1][r] + 2.0 * s.kqd[2][r] + s.kqd[3][r];
        st.q[r] = s.q0[r] + h / 6.0 * kq;
        st.qd[r] = s.qd0[r] + h / 6.0 * kqd;
    }
    st.qdd.copy_from_slice(&s.kqd[0]);
}
