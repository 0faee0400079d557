//! Implicit midpoint, solved by Newton's method with the analytical Jacobian.

use super::{newton, IntegrateError, Scratch};
use crate::chain::ChainGroup;
use crate::spatial::Motion;

/// `y₁ = y₀ + h·f((y₀ + y₁)/2)`. With the midpoint velocity `w = (q̇₀ + q̇₁)/2` as
/// unknown, `q₁ = q₀ ⊕ h·w`, `q̇₁ = 2w − q̇₀` and `w` solves
/// `w − q̇₀ − h/2·q̈(q₀ ⊕ h/2·w, w) = 0` ([`newton`] with `θ = ½`; `⊕` a sum for
/// 1-dof joints; for multi-dof ones the midpoint lies halfway along the step's
/// geodesic).
pub(super) fn step(
    g: &mut ChainGroup,
    s: &mut Scratch,
    a_base: Motion,
    h: f64,
) -> Result<(), IntegrateError> {
    newton::solve(g, s, a_base, h, 0.5)?;
    let st = &mut g.state;
    g.layout.integrate(&mut st.q, Some(&s.q0), &s.kq[0], h);
    for ((qd, w), qd0) in st.qd.iter_mut().zip(&s.kq[0]).zip(&s.qd0) {
        *qd = 2.0 * w - qd0;
    }
    st.qdd.copy_from_slice(&s.qdd0);
    Ok(())
}
