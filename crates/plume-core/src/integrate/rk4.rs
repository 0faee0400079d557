//! Classic fourth-order Runge–Kutta.

use super::Scratch;
use crate::aba::forward_dynamics;
use crate::chain::ChainGroup;
use crate::spatial::Motion;

/// With `y = (q, q̇)`, `f(y) = (q̇, q̈(q, q̇))`:
/// `k₁ = f(y₀)`, `k₂ = f(y₀ + h/2·k₁)`, `k₃ = f(y₀ + h/2·k₂)`, `k₄ = f(y₀ + h·k₃)`,
/// `y₁ = y₀ + h/6·(k₁ + 2k₂ + 2k₃ + k₄)`. The group's state arrays are the
/// evaluation point of each stage.
///
/// Multi-dof joints (Munthe-Kaas): each stage's configuration is `q₀ ⊕ Θ` with `Θ`
/// the stage's combination of tangent rates, and a stage's rate is its body velocity
/// mapped by `dexp⁻¹_{−Θ}` (the identity for 1-dof joints), so the scheme keeps its
/// order on SO(3) and SE(3).
pub(super) fn step(g: &mut ChainGroup, s: &mut Scratch, a_base: Motion, h: f64) {
    s.save_start(g);
    for stage in 0..4 {
        if stage > 0 {
            let c = if stage == 3 { h } else { 0.5 * h };
            let st = &mut g.state;
            if g.layout.multi > 0 {
                for (t, k) in s.theta.iter_mut().zip(&s.kq[stage - 1]) {
                    *t = c * k;
                }
            }
            g.layout
                .integrate(&mut st.q, Some(&s.q0), &s.kq[stage - 1], c);
            for r in 0..st.qd.len() {
                st.qd[r] = s.qd0[r] + c * s.kqd[stage - 1][r];
            }
        }
        s.kq[stage].copy_from_slice(&g.state.qd);
        if stage > 0 {
            g.layout.dexpinv(&s.theta, &mut s.kq[stage]);
        }
        forward_dynamics(g, a_base);
        s.kqd[stage].copy_from_slice(&g.state.qdd);
    }
    let st = &mut g.state;
    for r in 0..st.qd.len() {
        let kq = s.kq[0][r] + 2.0 * s.kq[1][r] + 2.0 * s.kq[2][r] + s.kq[3][r];
        let kqd = s.kqd[0][r] + 2.0 * s.kqd[1][r] + 2.0 * s.kqd[2][r] + s.kqd[3][r];
        s.theta[r] = kq;
        st.qd[r] = s.qd0[r] + h / 6.0 * kqd;
    }
    g.layout
        .integrate(&mut st.q, Some(&s.q0), &s.theta, h / 6.0);
    st.qdd.copy_from_slice(&s.kqd[0]);
}
