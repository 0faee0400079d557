//! The configuration spaces of spherical and free joints: SO(3) and SE(3), with
//! configurations stored as Pinocchio stores them (`[qx, qy, qz, qw]` and
//! `[x, y, z, qx, qy, qz, qw]`) and velocities as body twists (`[ω]`, `[v, ω]`).
//!
//! - [`integrate`] is `q ⊕ δ`: the configuration reached from `q` by following the
//!   constant body twist `δ` for unit time, `q·exp(δ)` (Pinocchio's `integrate`).
//!   1-dof joints add.
//! - [`dexpinv`] maps a body velocity ξ at `q ⊕ Θ` to the rate of `Θ`
//!   (`Θ̇ = dexp⁻¹_{−Θ}(ξ)`), which Runge–Kutta stages combine so that every stage,
//!   and the step, is `q₀ ⊕ (a combination of tangent vectors)` (Munthe-Kaas).
//!
//! These run in the integrators, once per step per coordinate, in `f64`.

use super::JointKind;
use glam::{DMat3, DQuat, DVec3};

/// The rotation matrix of the unit quaternion `[qx, qy, qz, qw]`.
pub fn rotation(q: &[f64]) -> DMat3 {
    DMat3::from_quat(quat(q))
}

fn quat(q: &[f64]) -> DQuat {
    DQuat::from_xyzw(q[0], q[1], q[2], q[3])
}

fn store(q: DQuat, out: &mut [f64]) {
    out[..4].copy_from_slice(&[q.x, q.y, q.z, q.w]);
}

fn vec3(v: &[f64]) -> DVec3 {
    DVec3::new(v[0], v[1], v[2])
}

/// The scalars of the exponentials for `θ = |ω|`, all even functions of `θ`:
/// `k = sin(θ/2)/θ` and `c = cos(θ/2)` (the SO(3) exponential as a quaternion),
/// `a = (1 − cos θ)/θ²` and `b = (θ − sin θ)/θ³` (the SE(3) one's translation).
struct ExpScalars {
    k: f64,
    c: f64,
    a: f64,
    b: f64,
}

/// Evaluates `c₀ + c₁·x + … + c₆·x⁶` by Estrin's scheme, as pairs `cᵢ + cᵢ₊₁·x`
/// combined with `x²` and `x⁴`: three dependent levels of products instead of
/// Horner's six (a single joint's step is a chain of latencies). Plain multiplies
/// and adds: this code is built for the baseline target, where `f64::mul_add` is a
/// library call.
#[inline(always)]
fn poly6(x: f64, c: &[f64; 7]) -> f64 {
    let x2 = x * x;
    let x4 = x2 * x2;
    let (p01, p23, p45) = (c[0] + c[1] * x, c[2] + c[3] * x, c[4] + c[5] * x);
    (p01 + x2 * p23) + x4 * (p45 + x2 * c[6])
}

/// Below `θ² = 1/4` (`|ω| < 500 rad/s` at a 1 ms step) the scalars are their Taylor
/// series in `θ²` to the sixth power, without a square root, sine, cosine or
/// division: the first left-out term at `θ² = 1/4` is below 1e-17 of the sum
/// (`k`'s 1.4e-21 of 0.5, `c`'s 4.3e-20, `b`'s 1.7e-19 of 1/6); `a = 2k²` since
/// `1 − cos θ = 2 sin²(θ/2)`. Above, the library's sine and cosine of `θ/2` serve all
/// four.
#[inline]
fn exp_scalars(w: DVec3) -> ExpScalars {
    let t2 = w.length_squared();
    if t2 < 0.25 {
        // sin(θ/2)/θ = Σ (−1)ⁿ θ²ⁿ / (2²ⁿ⁺¹ (2n+1)!)
        const K: [f64; 7] = [
            1.0 / 2.0,
            -1.0 / 48.0,
            1.0 / 3840.0,
            -1.0 / 645_120.0,
            1.0 / 185_794_560.0,
            -1.0 / 81_749_606_400.0,
            1.0 / 51_011_754_393_600.0,
        ];
        // cos(θ/2) = Σ (−1)ⁿ θ²ⁿ / (2²ⁿ (2n)!)
        const C: [f64; 7] = [
            1.0,
            -1.0 / 8.0,
            1.0 / 384.0,
            -1.0 / 46_080.0,
            1.0 / 10_321_920.0,
            -1.0 / 3_715_891_200.0,
            1.0 / 1_961_990_553_600.0,
        ];
        // (θ − sin θ)/θ³ = Σ (−1)ⁿ θ²ⁿ / (2n+3)!
        const B: [f64; 7] = [
            1.0 / 6.0,
            -1.0 / 120.0,
            1.0 / 5040.0,
            -1.0 / 362_880.0,
            1.0 / 39_916_800.0,
            -1.0 / 6_227_020_800.0,
            1.0 / 1_307_674_368_000.0,
        ];
        let k = poly6(t2, &K);
        return ExpScalars {
            k,
            c: poly6(t2, &C),
            a: 2.0 * k * k,
            b: poly6(t2, &B),
        };
    }
    let theta = t2.sqrt();
    let (s, c) = (0.5 * theta).sin_cos();
    ExpScalars {
        k: s / theta,
        c,
        a: 2.0 * s * s / t2,
        b: (theta - 2.0 * s * c) / (t2 * theta),
    }
}

/// `exp(ω)` on SO(3), as a unit quaternion.
fn exp3(w: DVec3, e: &ExpScalars) -> DQuat {
    DQuat::from_xyzw(e.k * w.x, e.k * w.y, e.k * w.z, e.c)
}

/// `V(ω)` applied to `v`: the translation of `exp([v, ω])` on SE(3),
/// `v + (1 − cos θ)/θ²·ω×v + (θ − sin θ)/θ³·ω×(ω×v)`.
fn exp6_translation(v: DVec3, w: DVec3, e: &ExpScalars) -> DVec3 {
    let wv = w.cross(v);
    v + e.a * wv + e.b * w.cross(wv)
}

/// `out = q ⊕ δ` for one joint of `kind`: `q` has `kind.nq()` entries, `δ`
/// `kind.nv()`. The quaternion is renormalised (one Newton step on its norm), so
/// configurations stay unit to round-off over any run; it keeps the sign of `q`'s.
pub fn integrate(kind: JointKind, q: &[f64], delta: &[f64], out: &mut [f64]) {
    match kind {
        JointKind::Spherical => {
            let r = so3_step(quat(q), vec3(delta));
            store(r, out);
        }
        JointKind::Free => {
            let (p, r) = se3_step(vec3(q), quat(&q[3..7]), vec3(delta), vec3(&delta[3..6]));
            out[..3].copy_from_slice(&p.to_array());
            store(r, &mut out[3..7]);
        }
        JointKind::Fixed => {}
        JointKind::Revolute | JointKind::Prismatic => out[0] = q[0] + delta[0],
    }
}

/// A spherical joint's `r ⊕ ω = r·exp(ω)`, renormalised (see [`integrate`]).
#[inline(always)]
pub(crate) fn so3_step(r: DQuat, w: DVec3) -> DQuat {
    normalized(r * exp3(w, &exp_scalars(w)))
}

/// A free joint's `(p, r) ⊕ [v, ω]`: `p + r·V(ω)·v` and `r·exp(ω)`, renormalised
/// (see [`integrate`]).
#[inline(always)]
pub(crate) fn se3_step(p: DVec3, r: DQuat, v: DVec3, w: DVec3) -> (DVec3, DQuat) {
    let e = exp_scalars(w);
    (
        p + r * exp6_translation(v, w, &e),
        normalized(r * exp3(w, &e)),
    )
}

/// `q` scaled to unit norm with one Newton step, `q·(3 − |q|²)/2`: exact to
/// round-off when `q` is within ~1e-8 of unit, as every product of unit quaternions is.
fn normalized(q: DQuat) -> DQuat {
    q * (0.5 * (3.0 - q.length_squared()))
}

/// `ξ ← dexp⁻¹_{−Θ}(ξ) = ξ + ½[Θ, ξ] + 1/12·[Θ, [Θ, ξ]] − 1/720·[Θ, [Θ, [Θ, [Θ, ξ]]]]`
/// for one joint (the Lie bracket of so(3) or se(3); identity for 1-dof joints). The
/// series is cut after the fourth bracket: with `Θ = O(h)` the next term is
/// `O(h⁶)·ξ`, below every Runge–Kutta scheme here.
pub fn dexpinv(kind: JointKind, theta: &[f64], xi: &mut [f64]) {
    match kind {
        JointKind::Spherical => {
            let t = vec3(theta);
            let ad = |x: DVec3| t.cross(x);
            let x = vec3(xi);
            let a1 = ad(x);
            let a2 = ad(a1);
            let a4 = ad(ad(a2));
            let r = x + 0.5 * a1 + a2 / 12.0 - a4 / 720.0;
            xi[..3].copy_from_slice(&r.to_array());
        }
        JointKind::Free => {
            let (tv, tw) = (vec3(theta), vec3(&theta[3..6]));
            // ad_Θ [v; ω] = [ω_Θ × v + v_Θ × ω; ω_Θ × ω]
            let ad = |(v, w): (DVec3, DVec3)| (tw.cross(v) + tv.cross(w), tw.cross(w));
            let x = (vec3(xi), vec3(&xi[3..6]));
            let a1 = ad(x);
            let a2 = ad(a1);
            let a4 = ad(ad(a2));
            let v = x.0 + 0.5 * a1.0 + a2.0 / 12.0 - a4.0 / 720.0;
            let w = x.1 + 0.5 * a1.1 + a2.1 / 12.0 - a4.1 / 720.0;
            xi[..3].copy_from_slice(&v.to_array());
            xi[3..6].copy_from_slice(&w.to_array());
        }
        _ => {}
    }
}

/// Check a quaternion given by a user and scale it to unit norm: `Err(norm)` when
/// its norm is off 1 by more than 1e-6 (a typo, not round-off from printing). One
/// already unit to a few ulp (as every quaternion plume hands out is) is kept as it
/// is, so that writing back a state just read changes no bit.
pub fn normalize_input(q: &mut [f64]) -> Result<(), f64> {
    let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !norm.is_finite() || (norm - 1.0).abs() > 1e-6 {
        return Err(norm);
    }
    if (norm - 1.0).abs() > 4.0 * f64::EPSILON {
        q.iter_mut().for_each(|x| *x /= norm);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn integrate_vec(kind: JointKind, q: &[f64], d: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; q.len()];
        integrate(kind, q, d, &mut out);
        out
    }

    #[test]
    fn series_scalars_match_the_closed_forms() {
        // Against the library's sine and cosine from θ = 0.05 to the series' end at
        // 0.5, to 4 ulp of each scalar (the series' truncation is below 1e-17
        // relative, Horner's round-off a few ulp). The closed forms are written
        // without cancellation where one exists (1 − cos θ = 2 sin²(θ/2)).
        for i in 0..=90 {
            let theta = 0.05 + 0.005 * i as f64 - 1e-12;
            let w = DVec3::new(0.6, -0.8, 0.0) * theta;
            let e = exp_scalars(w);
            let t = w.length();
            let (s, c) = (0.5 * t).sin_cos();
            let close = |got: f64, want: f64, what: &str| {
                assert!(
                    (got - want).abs() <= 4.0 * f64::EPSILON * want.abs(),
                    "{what} at θ = {t}: {got} vs {want}"
                );
            };
            close(e.k, s / t, "k");
            close(e.c, c, "c");
            close(e.a, 2.0 * s * s / (t * t), "a");
            // b's closed form cancels; its error is ~ε/θ² relative.
            let b = (t - t.sin()) / (t * t * t);
            assert!(
                (e.b - b).abs() <= 4.0 * f64::EPSILON * b / (t * t),
                "b at {t}"
            );
        }
    }

    #[test]
    fn integrate_follows_a_constant_body_twist() {
        // A constant body twist for time 1, in 10⁴ tiny steps, lands where one
        // exponential step does: the exponential is the flow (to the steps'
        // round-off, ~1e-4 · ε per step).
        let q0 = [0.3, -0.2, 0.5, 0.0, 0.0, 0.0, 1.0];
        let mut q0 = q0.to_vec();
        let (s, c) = (0.4f64.sin(), 0.4f64.cos());
        q0[3..7].copy_from_slice(&[0.0, s, 0.0, c]);
        let d = [0.7, -1.1, 0.4, 1.3, -0.6, 2.1];
        let once = integrate_vec(JointKind::Free, &q0, &d);
        let mut q = q0.clone();
        let n = 10_000;
        let small: Vec<f64> = d.iter().map(|x| x / n as f64).collect();
        for _ in 0..n {
            q = integrate_vec(JointKind::Free, &q, &small);
        }
        for (a, b) in once.iter().zip(&q) {
            assert!((a - b).abs() < 1e-11, "{once:?} vs {q:?}");
        }
    }

    #[test]
    fn dexpinv_is_the_rate_of_the_tangent_coordinates() {
        // With q(t) = q₀ ⊕ Θ(t), the body velocity ξ at q(t) and Θ̇ = dexpinv(Θ, ξ):
        // a central difference of Θ ↦ q₀ ⊕ Θ along Θ̇ must match following ξ.
        for kind in [JointKind::Spherical, JointKind::Free] {
            let q0 = kind.neutral();
            let theta: Vec<f64> = [0.05, -0.03, 0.04, 0.02, 0.06, -0.05][..kind.nv()].to_vec();
            let xi: Vec<f64> = [0.3, 0.7, -0.2, 0.5, -0.4, 0.9][..kind.nv()].to_vec();
            let mut rate = xi.clone();
            dexpinv(kind, &theta, &mut rate);
            // Derivatives at t = 0 by central differences (step 1e-5: truncation
            // ~1e-10, round-off ~1e-11).
            let eps = 1e-5;
            let path = |t: f64, dir: &[f64]| {
                let th: Vec<f64> = theta.iter().zip(dir).map(|(a, b)| a + t * b).collect();
                integrate_vec(kind, &q0, &th)
            };
            let rate_of = |f: &dyn Fn(f64) -> Vec<f64>| -> Vec<f64> {
                let (p, m) = (f(eps), f(-eps));
                p.iter()
                    .zip(&m)
                    .map(|(a, b)| (a - b) / (2.0 * eps))
                    .collect()
            };
            let q = path(0.0, &rate);
            let following = rate_of(&|t| {
                let step: Vec<f64> = xi.iter().map(|x| x * t).collect();
                integrate_vec(kind, &q, &step)
            });
            let along = rate_of(&|t| path(t, &rate));
            let plain = rate_of(&|t| path(t, &xi));
            let gap = |a: &[f64], b: &[f64]| {
                a.iter()
                    .zip(b)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max)
            };
            assert!(
                gap(&following, &along) < 1e-9,
                "{kind:?}: {following:?} vs {along:?}"
            );
            // And the correction matters: plain ξ is off by O(|Θ|·|ξ|).
            assert!(gap(&following, &plain) > 1e-3, "{kind:?}");
        }
    }

    #[test]
    fn input_quaternions_are_checked_and_normalised() {
        let mut q = [0.0, 0.0, 0.0, 1.0 + 5e-7];
        assert!(normalize_input(&mut q).is_ok());
        assert_eq!(q[3], 1.0);
        // Renormalised by a step (unit to round-off): written back unchanged.
        let stepped = [
            0.051601448111322716,
            0.11124445061103373,
            0.025415849571990664,
            0.9921270066637626,
        ];
        let mut q = stepped;
        assert!(normalize_input(&mut q).is_ok());
        assert_eq!(q, stepped);
        let mut bad = [0.0, 0.0, 0.0, 1.1];
        assert!((normalize_input(&mut bad).unwrap_err() - 1.1).abs() < 1e-15);
    }
}
