//! Backward (implicit) Euler, solved by Newton's method with the analytical Jacobian.

use super::{newton, IntegrateError, Scratch};
use crate::chain::ChainGroup;
use crate::spatial::Motion;

/// `q̇₁ = q̇₀ + h·q̈(q₁, q̇₁)`, `q₁ = q₀ ⊕ h·q̇₁`: `q̇₁` solves
/// `q̇₁ − q̇₀ − h·q̈(q₀ ⊕ h·q̇₁, q̇₁) = 0` ([`newton`] with `θ = 1`). First order and
/// L-stable: a mode far faster than `1/h` is damped out within a step instead of
/// blowing up, so stiff chains run at large steps (losing the energy those modes
/// carry; the scheme is dissipative everywhere, by `O(h)`).
pub(super) fn step(
    g: &mut ChainGroup,
    s: &mut Scratch,
    a_base: Motion,
    h: f64,
) -> Result<(), IntegrateError> {
    newton::solve(g, s, a_base, h, 1.0)?;
    let st = &mut g.state;
    g.layout.integrate(&mut st.q, Some(&s.q0), &s.kq[0], h);
    st.qd.copy_from_slice(&s.kq[0]);
    st.qdd.copy_from_slice(&s.qdd0);
    Ok(())
}
