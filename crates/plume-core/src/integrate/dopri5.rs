//! Adaptive Dormand–Prince 5(4) (Hairer, Nørsett & Wanner, *Solving ODEs I*, II.5).

use super::{IntegrateError, Scratch};
use crate::aba::forward_dynamics;
use crate::chain::ChainGroup;
use crate::spatial::Motion;

/// Stage coefficients `a_ij` (the system is autonomous, so the nodes `c_i` are not
/// needed); the last row holds the fifth-order solution's weights.
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Fifth-order weights minus the embedded fourth-order ones: the error estimate.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// Advance by exactly `dt` in substeps whose estimated local error (RMS over
/// coordinates, scaled by `tol·(1 + |y|)`) is at most 1. The substep size carries
/// over between calls. The seventh stage is f at the new state (first same as last).
pub(super) fn step(
    g: &mut ChainGroup,
    s: &mut Scratch,
    a_base: Motion,
    dt: f64,
    tol: f64,
) -> Result<(), IntegrateError> {
    let rows = g.state.qd.len();
    let multi = g.layout.multi > 0;
    forward_dynamics(g, a_base);
    s.qdd0.copy_from_slice(&g.state.qdd);
    s.kq[0].copy_from_slice(&g.state.qd);
    s.kqd[0].copy_from_slice(&g.state.qdd);
    let mut h = if s.h > 0.0 { s.h.min(dt) } else { dt };
    let mut t = 0.0;
    while t < dt {
        let last = t + h >= dt * (1.0 - 1e-12);
        let h_step = if last { dt - t } else { h };
        if h_step <= dt * 1e-12 {
            return Err(IntegrateError::StepTooSmall { h: h_step });
        }
        s.save_start(g);
        for stage in 1..7 {
            let st = &mut g.state;
            for r in 0..rows {
                let (mut dq, mut dqd) = (0.0, 0.0);
                for (j, a) in A[stage][..stage].iter().enumerate() {
                    dq += a * s.kq[j][r];
                    dqd += a * s.kqd[j][r];
                }
                // Θ: the stage's tangent offset from q₀ (for 1-dof rows, q − q₀).
                s.theta[r] = h_step * dq;
                st.qd[r] = s.qd0[r] + h_step * dqd;
            }
            g.layout.integrate(&mut st.q, Some(&s.q0), &s.theta, 1.0);
            s.kq[stage].copy_from_slice(&g.state.qd);
            // Multi-dof joints: the rate of Θ (see the Runge–Kutta note in `rk4`).
            g.layout.dexpinv(&s.theta, &mut s.kq[stage]);
            forward_dynamics(g, a_base);
            s.kqd[stage].copy_from_slice(&g.state.qdd);
        }
        // Stage 7 was evaluated at the fifth-order solution: g.state holds y₁.
        let mut sum = 0.0;
        let mut count = 0usize;
        for r in 0..rows {
            let (mut eq, mut eqd) = (0.0, 0.0);
            for (j, e) in E.iter().enumerate() {
                eq += e * s.kq[j][r];
                eqd += e * s.kqd[j][r];
            }
            // A multi-dof group's q and q̇ rows differ: its q error is absolute.
            let sq = if multi {
                tol
            } else {
                tol * (1.0 + s.q0[r].abs().max(g.state.q[r].abs()))
            };
            let sqd = tol * (1.0 + s.qd0[r].abs().max(g.state.qd[r].abs()));
            sum += (h_step * eq / sq).powi(2) + (h_step * eqd / sqd).powi(2);
            count += 2;
        }
        let err = (sum / count.max(1) as f64).sqrt();
        if !err.is_finite() {
            // A non-finite stage: let the world's check report it.
            s.h = h;
            return Ok(());
        }
        let factor = if err == 0.0 {
            5.0
        } else {
            (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
        };
        if err <= 1.0 {
            t += h_step;
            // First same as last: the last stage is the next substep's first (its
            // velocity as it is: at the new q₀, Θ = 0).
            s.kq[0].copy_from_slice(&g.state.qd);
            let (first, rest) = s.kqd.split_at_mut(1);
            first[0].copy_from_slice(&rest[5]);
            if !last {
                h = h_step * factor;
            }
        } else {
            g.state.q.copy_from_slice(&s.q0);
            g.state.qd.copy_from_slice(&s.qd0);
            h = h_step * factor.min(1.0);
        }
    }
    s.h = h;
    g.state.qdd.copy_from_slice(&s.qdd0);
    Ok(())
}
