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

/// `sin(θ/2)`, `cos(θ/2)`, `θ` and `θ²` for `θ = |ω|`: one sine and one cosine
/// serve both exponentials of a free joint. (The library's, dispatched to FMA
/// hardware: the passes' lane-wise `spatial::trig`, compiled here for the baseline
/// target, measured three times slower in the ragdoll benchmark.)
fn half_angle(w: DVec3) -> (f64, f64, f64, f64) {
    let t2 = w.length_squared();
    let theta = t2.sqrt();
    let (s, c) = (0.5 * theta).sin_cos();
    (s, c, theta, t2)
}

/// `exp(ω)` on SO(3), as a unit quaternion, from [`half_angle`].
fn exp3(w: DVec3, (s, c, theta, t2): (f64, f64, f64, f64)) -> DQuat {
    // sin(θ/2)/θ, by its series near 0 (relative error < 1e-17 below 1e-4).
    let k = if theta < 1e-4 {
        0.5 - t2 / 48.0
    } else {
        s / theta
    };
    DQuat::from_xyzw(k * w.x, k * w.y, k * w.z, c)
}

/// `V(ω)` applied to `v`: the translation of `exp([v, ω])` on SE(3),
/// `v + (1 − cos θ)/θ²·ω×v + (θ − sin θ)/θ³·ω×(ω×v)`, with `1 − cos θ = 2 sin²(θ/2)`
/// and `sin θ = 2 sin(θ/2) cos(θ/2)` from [`half_angle`].
fn exp6_translation(v: DVec3, w: DVec3, (s, c, theta, t2): (f64, f64, f64, f64)) -> DVec3 {
    let (a, b) = if theta < 1e-4 {
        // Series: relative error below 1e-17 at θ < 1e-4.
        (0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0)
    } else {
        (2.0 * s * s / t2, (theta - 2.0 * s * c) / (t2 * theta))
    };
    let wv = w.cross(v);
    v + a * wv + b * w.cross(wv)
}

/// `out = q ⊕ δ` for one joint of `kind`: `q` has `kind.nq()` entries, `δ`
/// `kind.nv()`. The quaternion is renormalised (one Newton step on its norm), so
/// configurations stay unit to round-off over any run; it keeps the sign of `q`'s.
pub fn integrate(kind: JointKind, q: &[f64], delta: &[f64], out: &mut [f64]) {
    match kind {
        JointKind::Spherical => {
            let w = vec3(delta);
            let r = quat(q) * exp3(w, half_angle(w));
            store(normalized(r), out);
        }
        JointKind::Free => {
            let r0 = quat(&q[3..7]);
            let w = vec3(&delta[3..6]);
            let half = half_angle(w);
            let p = vec3(q) + r0 * exp6_translation(vec3(delta), w, half);
            let r = r0 * exp3(w, half);
            out[..3].copy_from_slice(&p.to_array());
            store(normalized(r), &mut out[3..7]);
        }
        JointKind::Fixed => {}
        JointKind::Revolute | JointKind::Prismatic => out[0] = q[0] + delta[0],
    }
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
