//! Implicit midpoint, solved by simplified Newton iteration.

use super::{IntegrateError, Scratch};
use crate::aba::forward_dynamics;
use crate::chain::ChainGroup;
use crate::spatial::Motion;

/// Iteration stops when the largest update is below `TOL·(1 + max|w|)`.
const TOL: f64 = 1e-12;
const MAX_ITERATIONS: usize = 50;

/// `y₁ = y₀ + h·f((y₀ + y₁)/2)`. With the midpoint velocity `w = (q̇₀ + q̇₁)/2` as
/// unknown, `q₁ = q₀ ⊕ h·w`, `q̇₁ = 2w − q̇₀` and `w` solves
/// `R(w) = w − q̇₀ − h/2·q̈(q₀ ⊕ h/2·w, w) = 0` (`⊕` a sum for 1-dof joints; for
/// multi-dof ones the midpoint lies halfway along the step's geodesic).
///
/// The Jacobian `J = 1 − h/2·∂q̈/∂w` is formed once per step by forward differences
/// (one evaluation per velocity coordinate; the articulations of a group are independent, so one
/// perturbed evaluation fills a column for every lane at once), LU-factorised per
/// articulation, and reused by every iteration.
pub(super) fn step(
    g: &mut ChainGroup,
    s: &mut Scratch,
    a_base: Motion,
    h: f64,
) -> Result<(), IntegrateError> {
    let (n, lanes) = (g.layout.nv, g.layout.lanes);
    let rows = g.state.qd.len();
    if s.jac.len() != lanes * n * n {
        s.jac = vec![0.0; lanes * n * n];
        s.pivots = vec![0; lanes * n];
    }
    s.save_start(g);
    forward_dynamics(g, a_base);
    s.qdd0.copy_from_slice(&g.state.qdd);
    // Start from w = q̇₀: for stiff joints the explicit predictor q̇₀ + h/2·q̈₀ lands far
    // from the solution (hundreds of rad/s for a spring with ω·dt ≈ 40), where the
    // frozen Jacobian no longer describes the residual.
    s.kq[0][..rows].copy_from_slice(&s.qd0[..rows]);
    // a(w) at the predictor, then one perturbed evaluation per coordinate.
    eval_at(g, s, a_base, h, None);
    s.kqd[0].copy_from_slice(&g.state.qdd);
    for j in 0..n {
        eval_at(g, s, a_base, h, Some(j));
        for lane in 0..lanes {
            let r = j * lanes + lane;
            let eps = perturbation(s.kq[0][r]);
            for i in 0..n {
                let ri = i * lanes + lane;
                let da = (g.state.qdd[ri] - s.kqd[0][ri]) / eps;
                s.jac[lane * n * n + i * n + j] = f64::from(u8::from(i == j)) - 0.5 * h * da;
            }
        }
    }
    for lane in 0..lanes {
        let (m, p) = (
            &mut s.jac[lane * n * n..(lane + 1) * n * n],
            &mut s.pivots[lane * n..(lane + 1) * n],
        );
        lu_factor(m, p, n);
    }
    let mut residual = f64::INFINITY;
    for iteration in 0..MAX_ITERATIONS {
        if iteration > 0 {
            eval_at(g, s, a_base, h, None);
            s.kqd[0].copy_from_slice(&g.state.qdd);
        }
        // −R(w) per link row, solved per lane; w += Δ.
        let mut max_step = 0.0f64;
        let mut max_w = 0.0f64;
        for lane in 0..lanes {
            let (a_w, rest) = s.kqd.split_at_mut(1);
            let b = &mut rest[0][..n];
            for (i, bi) in b.iter_mut().enumerate() {
                let r = i * lanes + lane;
                *bi = -(s.kq[0][r] - s.qd0[r] - 0.5 * h * a_w[0][r]);
            }
            lu_solve(
                &s.jac[lane * n * n..(lane + 1) * n * n],
                &s.pivots[lane * n..(lane + 1) * n],
                b,
                n,
            );
            for (i, &d) in b.iter().enumerate() {
                let r = i * lanes + lane;
                s.kq[0][r] += d;
                max_step = max_step.max(d.abs());
                max_w = max_w.max(s.kq[0][r].abs());
            }
        }
        residual = max_step;
        if !max_step.is_finite() {
            break;
        }
        if max_step <= TOL * (1.0 + max_w) {
            let st = &mut g.state;
            g.layout.integrate(&mut st.q, Some(&s.q0), &s.kq[0], h);
            for r in 0..rows {
                st.qd[r] = 2.0 * s.kq[0][r] - s.qd0[r];
            }
            st.qdd.copy_from_slice(&s.qdd0);
            return Ok(());
        }
    }
    Err(IntegrateError::NotConverged {
        iterations: MAX_ITERATIONS,
        residual,
    })
}

fn perturbation(w: f64) -> f64 {
    // √ε·(1 + |w|): balances truncation and round-off of the forward difference.
    1.5e-8 * (1.0 + w.abs())
}

/// Evaluate q̈ at `(q₀ ⊕ h/2·w, w)`, with `w` in `s.kq[0]`; with `Some(j)`,
/// coordinate `j`'s `w` is perturbed (in every lane).
fn eval_at(g: &mut ChainGroup, s: &Scratch, a_base: Motion, h: f64, perturb: Option<usize>) {
    let lanes = g.layout.lanes;
    let st = &mut g.state;
    for r in 0..st.qd.len() {
        let mut w = s.kq[0][r];
        if let Some(j) = perturb {
            if r / lanes == j {
                w += perturbation(w);
            }
        }
        st.qd[r] = w;
    }
    g.layout.integrate(&mut st.q, Some(&s.q0), &st.qd, 0.5 * h);
    forward_dynamics(g, a_base);
}

/// In-place LU factorisation with partial pivoting of the row-major `n×n` matrix `m`.
fn lu_factor(m: &mut [f64], pivots: &mut [usize], n: usize) {
    for k in 0..n {
        let p = (k..n)
            .max_by(|&a, &b| m[a * n + k].abs().total_cmp(&m[b * n + k].abs()))
            .unwrap_or(k);
        pivots[k] = p;
        if p != k {
            for c in 0..n {
                m.swap(k * n + c, p * n + c);
            }
        }
        let d = m[k * n + k];
        for r in k + 1..n {
            let f = m[r * n + k] / d;
            m[r * n + k] = f;
            for c in k + 1..n {
                m[r * n + c] -= f * m[k * n + c];
            }
        }
    }
}

/// Solve `m x = b` in place with the factors from [`lu_factor`].
fn lu_solve(m: &[f64], pivots: &[usize], b: &mut [f64], n: usize) {
    for (k, &p) in pivots.iter().enumerate() {
        b.swap(k, p);
    }
    for r in 0..n {
        let s: f64 = (0..r).map(|c| m[r * n + c] * b[c]).sum();
        b[r] -= s;
    }
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|c| m[r * n + c] * b[c]).sum();
        b[r] = (b[r] - s) / m[r * n + r];
    }
}
