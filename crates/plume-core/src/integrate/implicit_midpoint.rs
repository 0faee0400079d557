//! Implicit midpoint, solved by Newton's method with the analytical Jacobian.

use super::newton::Tableau;

/// `y₁ = y₀ + h·f((y₀ + y₁)/2)`: the one-stage Gauss–Legendre method, `a = [½]`. With
/// the midpoint velocity `w = (q̇₀ + q̇₁)/2` as the stage, `q₁ = q₀ ⊕ h·w`,
/// `q̇₁ = 2w − q̇₀` and `w` solves `w − q̇₀ − h/2·q̈(q₀ ⊕ h/2·w, w) = 0` (`⊕` a sum for
/// 1-dof joints; for multi-dof ones the midpoint lies halfway along the step's
/// geodesic).
pub(super) const TABLEAU: Tableau = Tableau {
    stages: 1,
    a: &[0.5],
    b: &[1.0],
    d: &[2.0],
};
