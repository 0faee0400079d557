//! Backward (implicit) Euler, solved by Newton's method with the analytical Jacobian.

use super::newton::Tableau;

/// `q̇₁ = q̇₀ + h·q̈(q₁, q̇₁)`, `q₁ = q₀ ⊕ h·q̇₁` (`a = [1]`): `q̇₁` solves
/// `q̇₁ − q̇₀ − h·q̈(q₀ ⊕ h·q̇₁, q̇₁) = 0`. First order and L-stable: a mode far faster
/// than `1/h` is damped out within a step instead of blowing up, so stiff chains run
/// at large steps (losing the energy those modes carry; the scheme is dissipative
/// everywhere, by `O(h)`).
pub(super) const TABLEAU: Tableau = Tableau {
    stages: 1,
    a: &[1.0],
    b: &[1.0],
    d: &[1.0],
};
