//! Inverse dynamics (RNEA), the mass matrix (CRBA) and a dense forward-dynamics solve.

use super::dense::{self, Mat6, Vec6};
use super::ArticulationModel;
use glam::DVec3;

/// Per link: `X_up` (parent → link), `S`, rigid inertia, all dense.
pub(super) struct DenseLinks {
    pub x_up: Vec<Mat6>,
    pub s: Vec<Vec6>,
    pub inertia: Vec<Mat6>,
}

impl DenseLinks {
    pub fn new(model: &ArticulationModel, q: &[f64]) -> Self {
        let qi = |l: &crate::model::ModelLink| l.dof.map_or(0.0, |j| q[j]);
        Self {
            x_up: model
                .links
                .iter()
                .map(|l| dense::motion_transform(&l.joint.transform(qi(l))))
                .collect(),
            s: model
                .links
                .iter()
                .map(|l| {
                    let s = l.joint.motion_subspace();
                    dense::vec6(s.ang.into(), s.lin.into())
                })
                .collect(),
            inertia: model
                .links
                .iter()
                .map(|l| dense::rigid_inertia(l.body.mass, l.body.com, l.body.inertia))
                .collect(),
        }
    }
}

fn dof_value(v: &[f64], dof: Option<usize>) -> f64 {
    dof.map_or(0.0, |j| v[j])
}

/// Inverse dynamics by the recursive Newton–Euler algorithm (Featherstone Table 5.1):
/// the joint forces τ that produce `qdd` at `(q, qd)` under `gravity`, including
/// armature·q̈ and excluding passive joint forces.
pub fn rnea(
    model: &ArticulationModel,
    gravity: DVec3,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Vec<f64> {
    let d = DenseLinks::new(model, q);
    let n = model.links.len();
    let a0 = dense::vec6(DVec3::ZERO, -gravity);
    let mut v = vec![[0.0; 6]; n];
    let mut a = vec![[0.0; 6]; n];
    let mut f = vec![[0.0; 6]; n];
    for (i, l) in model.links.iter().enumerate() {
        let (vp, ap) = l.parent.map_or(([0.0; 6], a0), |p| (v[p], a[p]));
        let vj = dense::scale(&d.s[i], dof_value(qd, l.dof));
        v[i] = dense::add(&dense::mul_vec(&d.x_up[i], &vp), &vj);
        a[i] = dense::add(
            &dense::add(
                &dense::mul_vec(&d.x_up[i], &ap),
                &dense::scale(&d.s[i], dof_value(qdd, l.dof)),
            ),
            &dense::mul_vec(&dense::crm(&v[i]), &vj),
        );
        let iv = dense::mul_vec(&d.inertia[i], &v[i]);
        f[i] = dense::add(
            &dense::mul_vec(&d.inertia[i], &a[i]),
            &dense::mul_vec(&dense::crf(&v[i]), &iv),
        );
    }
    let mut tau = vec![0.0; model.dof];
    for (i, l) in model.links.iter().enumerate().rev() {
        if let Some(j) = l.dof {
            tau[j] = dense::dot(&d.s[i], &f[i]) + l.armature.unwrap_or(0.0) * qdd[j];
        }
        if let Some(p) = l.parent {
            let fp = dense::mul_t_vec(&d.x_up[i], &f[i]);
            f[p] = dense::add(&f[p], &fp);
        }
    }
    tau
}

/// The joint-space mass matrix `M(q)` by the composite rigid body algorithm
/// (Featherstone Table 6.2), with armature on the diagonal. Row-major, dof × dof.
pub fn crba(model: &ArticulationModel, q: &[f64]) -> Vec<Vec<f64>> {
    let d = DenseLinks::new(model, q);
    let mut ic = d.inertia.clone();
    let mut m = vec![vec![0.0; model.dof]; model.dof];
    for (i, l) in model.links.iter().enumerate().rev() {
        if let Some(p) = l.parent {
            let add = dense::congruence(&d.x_up[i], &ic[i]);
            for r in 0..6 {
                for c in 0..6 {
                    ic[p][r][c] += add[r][c];
                }
            }
        }
        let Some(di) = l.dof else { continue };
        let mut force = dense::mul_vec(&ic[i], &d.s[i]);
        m[di][di] = dense::dot(&d.s[i], &force) + l.armature.unwrap_or(0.0);
        let mut j = i;
        while let Some(p) = model.links[j].parent {
            force = dense::mul_t_vec(&d.x_up[j], &force);
            j = p;
            if let Some(dj) = model.links[j].dof {
                let h = dense::dot(&force, &d.s[j]);
                m[di][dj] = h;
                m[dj][di] = h;
            }
        }
    }
    m
}

/// Forward dynamics by the dense route: `M(q)·q̈ = τ + passive(q, q̇) − h(q, q̇)` with M
/// from [`crba`], `h = rnea(q, q̇, 0)` and a Cholesky solve. O(n³); an oracle for ABA.
pub fn forward_dynamics_crba(
    model: &ArticulationModel,
    gravity: DVec3,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Vec<f64> {
    let n = model.dof;
    let h = rnea(model, gravity, q, qd, &vec![0.0; n]);
    let passive = model.passive_forces(q, qd);
    let rhs: Vec<f64> = (0..n).map(|i| tau[i] + passive[i] - h[i]).collect();
    cholesky_solve(crba(model, q), rhs)
}

/// Solve `M x = b` for symmetric positive-definite M (plain Cholesky).
fn cholesky_solve(mut m: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for j in 0..n {
        let d = (m[j][j] - m[j][..j].iter().map(|x| x * x).sum::<f64>()).sqrt();
        m[j][j] = d;
        for i in j + 1..n {
            let s: f64 = m[i][..j].iter().zip(&m[j][..j]).map(|(a, b)| a * b).sum();
            m[i][j] = (m[i][j] - s) / d;
        }
    }
    for i in 0..n {
        let s: f64 = (0..i).map(|k| m[i][k] * b[k]).sum();
        b[i] = (b[i] - s) / m[i][i];
    }
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|k| m[k][i] * b[k]).sum();
        b[i] = (b[i] - s) / m[i][i];
    }
    b
}
