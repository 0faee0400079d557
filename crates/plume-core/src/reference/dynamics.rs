//! Inverse dynamics (RNEA), the mass matrix (CRBA) and a dense forward-dynamics solve.

use super::dense::{self, Mat6, Vec6};
use super::ArticulationModel;
use glam::DVec3;

/// Per link: `X_up` (parent → link), the columns of `S`, rigid inertia, all dense.
pub(super) struct DenseLinks {
    pub x_up: Vec<Mat6>,
    pub s: Vec<Vec<Vec6>>,
    pub inertia: Vec<Mat6>,
}

impl DenseLinks {
    pub fn new(model: &ArticulationModel, q: &[f64]) -> Self {
        Self {
            x_up: model
                .links
                .iter()
                .map(|l| dense::motion_transform(&l.joint.transform(&q[l.q_range()])))
                .collect(),
            s: model
                .links
                .iter()
                .map(|l| {
                    let cols = l.joint.motion_subspace();
                    cols.iter()
                        .map(|s| dense::vec6(s.ang.into(), s.lin.into()))
                        .collect()
                })
                .collect(),
            inertia: model
                .links
                .iter()
                .map(|l| dense::rigid_inertia(l.body.mass, l.body.com, l.body.inertia))
                .collect(),
        }
    }

    /// `S·x` for link `i`, with `x` its slice of a velocity-sized vector.
    pub fn s_times(&self, i: usize, x: &[f64]) -> Vec6 {
        self.s[i].iter().zip(x).fold([0.0; 6], |acc, (s, &xj)| {
            dense::add(&acc, &dense::scale(s, xj))
        })
    }
}

/// Every link's external force as a wrench in its own frame (`[n; f]` about the link
/// origin), zero where it has none.
pub(super) fn external_wrenches(model: &ArticulationModel, q: &[f64]) -> Vec<Vec6> {
    if !model.has_external_forces() {
        return vec![[0.0; 6]; model.links.len()];
    }
    let poses = super::forward_kinematics(model, q);
    model
        .links
        .iter()
        .zip(&poses)
        .map(|(l, pose)| {
            l.external.map_or([0.0; 6], |e| {
                let (n, f) = e.in_link_frame(pose.rotation);
                dense::vec6(n, f)
            })
        })
        .collect()
}

/// Inverse dynamics by the recursive Newton–Euler algorithm (Featherstone Table 5.1):
/// the joint forces τ that produce `qdd` at `(q, qd)` under `gravity` and the links'
/// external forces (so `τ = M·q̈ + h − Jᵀ·f_ext`), including armature·q̈ and excluding
/// passive joint forces. With mimic joints, the reduced `Gᵀ·τ` of the full tree
/// moving as `G·q̇`, `G·q̈`.
pub fn rnea(
    model: &ArticulationModel,
    gravity: DVec3,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Vec<f64> {
    if model.has_mimic() {
        // The full tree's τ, as the independent joints feel it: Gᵀ·τ(q, G·q̇, G·q̈).
        let (full, v, a) = (model.without_mimic(), model.full_v(qd), model.full_v(qdd));
        return model.reduce_force(&rnea(&full, gravity, &model.full_q(q), &v, &a));
    }
    let d = DenseLinks::new(model, q);
    let ext = external_wrenches(model, q);
    let n = model.links.len();
    let a0 = dense::vec6(DVec3::ZERO, -gravity);
    let mut v = vec![[0.0; 6]; n];
    let mut a = vec![[0.0; 6]; n];
    let mut f = vec![[0.0; 6]; n];
    for (i, l) in model.links.iter().enumerate() {
        let (vp, ap) = l.parent.map_or(([0.0; 6], a0), |p| (v[p], a[p]));
        let vj = d.s_times(i, &qd[l.v_range()]);
        v[i] = dense::add(&dense::mul_vec(&d.x_up[i], &vp), &vj);
        a[i] = dense::add(
            &dense::add(
                &dense::mul_vec(&d.x_up[i], &ap),
                &d.s_times(i, &qdd[l.v_range()]),
            ),
            &dense::mul_vec(&dense::crm(&v[i]), &vj),
        );
        let iv = dense::mul_vec(&d.inertia[i], &v[i]);
        f[i] = dense::add(
            &dense::add(
                &dense::mul_vec(&d.inertia[i], &a[i]),
                &dense::mul_vec(&dense::crf(&v[i]), &iv),
            ),
            &dense::scale(&ext[i], -1.0),
        );
    }
    let mut tau = vec![0.0; model.nv];
    for (i, l) in model.links.iter().enumerate().rev() {
        if let Some(j) = l.v_index {
            for (k, s) in d.s[i].iter().enumerate() {
                tau[j + k] = dense::dot(s, &f[i]);
            }
            tau[j] += l.armature.unwrap_or(0.0) * qdd[j];
        }
        if let Some(p) = l.parent {
            let fp = dense::mul_t_vec(&d.x_up[i], &f[i]);
            f[p] = dense::add(&f[p], &fp);
        }
    }
    tau
}

/// The joint-space mass matrix `M(q)` by the composite rigid body algorithm
/// (Featherstone Table 6.2), with armature on the diagonal. Row-major, nv × nv; with
/// mimic joints the reduced `Gᵀ·M·G` over the independent joints.
pub fn crba(model: &ArticulationModel, q: &[f64]) -> Vec<Vec<f64>> {
    if model.has_mimic() {
        return reduced_crba(model, q);
    }
    let d = DenseLinks::new(model, q);
    let mut ic = d.inertia.clone();
    let mut m = vec![vec![0.0; model.nv]; model.nv];
    for (i, l) in model.links.iter().enumerate().rev() {
        if let Some(p) = l.parent {
            let add = dense::congruence(&d.x_up[i], &ic[i]);
            for r in 0..6 {
                for c in 0..6 {
                    ic[p][r][c] += add[r][c];
                }
            }
        }
        let Some(vi) = l.v_index else { continue };
        for (a, sa) in d.s[i].iter().enumerate() {
            let mut force = dense::mul_vec(&ic[i], sa);
            for (b, sb) in d.s[i].iter().enumerate() {
                m[vi + a][vi + b] = dense::dot(sb, &force);
            }
            let mut j = i;
            while let Some(p) = model.links[j].parent {
                force = dense::mul_t_vec(&d.x_up[j], &force);
                j = p;
                let Some(vj) = model.links[j].v_index else {
                    continue;
                };
                for (b, sb) in d.s[j].iter().enumerate() {
                    let h = dense::dot(&force, sb);
                    m[vi + a][vj + b] = h;
                    m[vj + b][vi + a] = h;
                }
            }
        }
        m[vi][vi] += l.armature.unwrap_or(0.0);
    }
    m
}

/// `Gᵀ·M·G` with `M` the full tree's mass matrix ([`ArticulationModel::without_mimic`])
/// and `G` the map from the independent joints' velocities to all of them.
fn reduced_crba(model: &ArticulationModel, q: &[f64]) -> Vec<Vec<f64>> {
    let m = crba(&model.without_mimic(), &model.full_q(q));
    let g: Vec<Vec<f64>> = (0..model.nv)
        .map(|j| {
            let mut e = vec![0.0; model.nv];
            e[j] = 1.0;
            model.full_v(&e) // column j of G
        })
        .collect();
    let mg: Vec<Vec<f64>> = g
        .iter()
        .map(|col| {
            (0..m.len())
                .map(|r| (0..m.len()).map(|k| m[r][k] * col[k]).sum())
                .collect()
        })
        .collect();
    (0..model.nv)
        .map(|a| {
            (0..model.nv)
                .map(|b| (0..m.len()).map(|k| g[a][k] * mg[b][k]).sum())
                .collect()
        })
        .collect()
}

/// Forward dynamics by the dense route: `M(q)·q̈ = τ + passive(q, q̇) − h(q, q̇)` with M
/// from [`crba`], `h = rnea(q, q̇, 0)` (external forces included) and a Cholesky
/// solve. O(n³); an oracle for ABA.
pub fn forward_dynamics_crba(
    model: &ArticulationModel,
    gravity: DVec3,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Vec<f64> {
    let n = model.nv;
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
