//! 2-stage Gauss–Legendre collocation, solved by Newton's method with the analytical
//! Jacobian.

use super::newton::Tableau;

/// √3/6.
const R: f64 = 0.288_675_134_594_812_9;

/// The collocation method at the Gauss points `c = ½ ∓ √3/6`: order 4 (the highest
/// of any 2-stage Runge–Kutta method), symmetric and A-stable (Hairer, Nørsett &
/// Wanner, *Solving ODEs I*, §II.7). `a = [[¼, ¼ − √3/6], [¼ + √3/6, ¼]]`,
/// `b = [½, ½]`, and `d = bᵀ·a⁻¹ = [−√3, √3]`: `q̇₁ = q̇₀ + √3·(V₂ − V₁)`.
///
/// Why it and not a composition of implicit midpoint: Yoshida's triple jump and
/// Suzuki's five-fold one take negative substeps (so are not A-stable) and solve 3 or
/// 5 Newton problems per step to this method's one of twice the size. Measured on
/// the 135° double pendulum over 600 s (worst |E − E₀| in m·g·L), at dt = 1/60: triple
/// jump 1.6e-2, Suzuki 1.8e-3, this 2.9e-3; at 1/120: triple jump 1.1e-3, Suzuki
/// 9.4e-5, this 5.7e-5, where it also takes 0.50 s of wall time to Suzuki's 0.78 s.
pub(super) const TABLEAU: Tableau = Tableau {
    stages: 2,
    a: &[0.25, 0.25 - R, 0.25 + R, 0.25],
    b: &[0.5, 0.5],
    d: &[-6.0 * R, 6.0 * R],
};
