//! Analytical derivatives of inverse dynamics, `∂τ/∂q` and `∂τ/∂q̇` at `(q, q̇, q̈)`
//! (Carpentier & Mansard, *Analytical derivatives of rigid body dynamics algorithms*,
//! RSS 2018, Algorithm 1).
//!
//! Everything here is in **world coordinates** about the world origin (prefix `o` in
//! Pinocchio): a joint's columns `s` are then the same vectors for every link
//! below it, and moving joint `c` by `δ` moves its whole subtree rigidly by `s_c·δ`.
//! That rigid motion changes a world-frame force by `s_c ×* f` (a covariant part),
//! and what is left is carried by three columns per degree of freedom, one outward
//! sweep computing them (for link `i` with parent `λ`):
//!
//! - `dv_dq = v_λ × s_c`: the change of every subtree velocity not explained by the
//!   rigid motion (`∂v_k/∂q_c = s_c × v_k + dv_dq`);
//! - `da_dq = a_λ × s_c + v_λ × dv_dq`, the same for accelerations (with the
//!   fictitious base acceleration `a₀ = −g`, gravity is in it);
//! - `da_dqd = v_i × s_c + dv_dq`, `∂a_k/∂q̇_c − s_c × v_k`.
//!
//! The inward sweep accumulates each subtree's composite inertia `Ic`, the
//! velocity-dependent `dIc = Σ (v ×* I − I·v× + (I·v)×̄*)` (how `v ×* I v` changes
//! with the velocity offset) and its net force `F`, and reads
//!
//! ```text
//! ∂F/∂q_c  = Ic·da_dq + dIc·dv_dq + dE·s_c  (+ s_c ×* F for the rows above the joint)
//! ∂F/∂q̇_c  = Ic·da_dqd + dIc·s_c
//! ∂τ_m/∂x  = s_mᵀ·∂F/∂x,
//! ```
//!
//! where for a row `m` below column `c` the subtree is `m`'s (and the covariant part
//! cancels against the turning of `s_m`), and for a row above it the subtree is `c`'s.
//! `dE` is the external forces' part: they are fixed in the world, not in the link, so
//! the rigid motion moves their point of action without turning them, a change
//! `[ω × n + p × (ω × f); ω × f]` for `s_c = [ω; ·]`, minus the covariant part.
//!
//! Each pair of related joints is visited once, from the lower one, walking up its
//! ancestors: O(n·depth) spatial dot products. Multi-dof joints are their columns in
//! a row, the child frame's (`q ⊕ δ` moves the child frame by `exp(δ)`), so the
//! tangent-space derivative comes out with no special case.

use crate::model::ArticulationModel;
use crate::reference::dense::{self, Mat6, Vec6};
use crate::reference::forward_kinematics;
use glam::{DMat3, DVec3};

/// `∂τ/∂q` and `∂τ/∂q̇`, row-major `nv × nv`: row `i` is `τᵢ`.
pub(super) struct RneaDerivatives {
    pub dtau_dq: Vec<f64>,
    pub dtau_dqd: Vec<f64>,
}

/// One column `s_c` of a joint (world coordinates) and its three sweep columns.
struct Column {
    /// The velocity index of the column.
    index: usize,
    s: Vec6,
    dv_dq: Vec6,
    da_dq: Vec6,
    da_dqd: Vec6,
    /// `∂F/∂q_c` (with the covariant part, as the rows above the joint read it) and
    /// `∂F/∂q̇_c`, filled by the inward sweep.
    df_dq: Vec6,
    df_dqd: Vec6,
}

/// Per link: rigid inertia, `dI`, `dE` and net force, in world coordinates, then
/// accumulated over the subtree by the inward sweep.
struct LinkSums {
    ic: Mat6,
    dic: Mat6,
    de: Option<Mat6>,
    f: Vec6,
}

/// `∂τ/∂q` and `∂τ/∂q̇` of [`crate::reference::rnea`] (passive joint forces
/// excluded) at `(q, qd, qdd)`, for a model without mimic joints.
pub(super) fn rnea_derivatives(
    model: &ArticulationModel,
    gravity: DVec3,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> RneaDerivatives {
    debug_assert!(!model.has_mimic(), "reduced by the caller");
    let n = model.nv;
    let poses = forward_kinematics(model, q);
    let mut cols: Vec<Vec<Column>> = Vec::with_capacity(model.links.len());
    let mut sums: Vec<LinkSums> = Vec::with_capacity(model.links.len());
    let mut v: Vec<Vec6> = Vec::with_capacity(model.links.len());
    let mut a: Vec<Vec6> = Vec::with_capacity(model.links.len());
    let a0 = dense::vec6(DVec3::ZERO, -gravity);

    // Outward: velocities, accelerations, the sweep columns and each link's terms.
    for (i, l) in model.links.iter().enumerate() {
        let (v_p, a_p) = l.parent.map_or(([0.0; 6], a0), |p| (v[p], a[p]));
        let pose = poses[i];
        let s_world: Vec<Vec6> = l
            .joint
            .motion_subspace()
            .iter()
            .map(|m| to_world(pose.rotation, pose.translation, m.ang.into(), m.lin.into()))
            .collect();
        let at = l.v_index.unwrap_or(0);
        let mut v_j = [0.0; 6];
        let mut a_j = [0.0; 6];
        for (c, s) in s_world.iter().enumerate() {
            v_j = axpy(&v_j, s, qd[at + c]);
            a_j = axpy(&a_j, s, qdd[at + c]);
        }
        let v_i = dense::add(&v_p, &v_j);
        // a = a_λ + S·q̈ + v × S·q̇ (the child-fixed columns turn with the child).
        let a_i = dense::add(&dense::add(&a_p, &a_j), &cross_motion(&v_i, &v_j));
        let joint_cols = s_world
            .into_iter()
            .enumerate()
            .map(|(c, s)| {
                let dv_dq = cross_motion(&v_p, &s);
                let da_dq = dense::add(&cross_motion(&a_p, &s), &cross_motion(&v_p, &dv_dq));
                let da_dqd = dense::add(&cross_motion(&v_i, &s), &dv_dq);
                Column {
                    index: at + c,
                    s,
                    dv_dq,
                    da_dq,
                    da_dqd,
                    df_dq: [0.0; 6],
                    df_dqd: [0.0; 6],
                }
            })
            .collect();
        sums.push(link_terms(l, pose.rotation, pose.translation, &v_i, &a_i));
        cols.push(joint_cols);
        v.push(v_i);
        a.push(a_i);
    }

    let mut out = RneaDerivatives {
        dtau_dq: vec![0.0; n * n],
        dtau_dqd: vec![0.0; n * n],
    };
    // Inward: each link's subtree is complete when it is reached.
    for i in (0..model.links.len()).rev() {
        let s = &sums[i];
        for col in &mut cols[i] {
            col.df_dq = dense::add(
                &dense::mul_vec(&s.ic, &col.da_dq),
                &dense::mul_vec(&s.dic, &col.dv_dq),
            );
            if let Some(de) = &s.de {
                col.df_dq = dense::add(&col.df_dq, &dense::mul_vec(de, &col.s));
            }
            col.df_dqd = dense::add(
                &dense::mul_vec(&s.ic, &col.da_dqd),
                &dense::mul_vec(&s.dic, &col.s),
            );
        }
        // Rows and columns of the joint itself: the subtree is its own.
        for row in &cols[i] {
            for col in &cols[i] {
                let at = row.index * n + col.index;
                out.dtau_dq[at] = dense::dot(&row.s, &col.df_dq);
                out.dtau_dqd[at] = dense::dot(&row.s, &col.df_dqd);
            }
        }
        // For the rows above, ∂F/∂q_c gains the covariant turn of the subtree's force.
        for col in &mut cols[i] {
            col.df_dq = dense::add(&col.df_dq, &cross_force(&col.s, &s.f));
        }
        // This joint's rows against every ancestor's columns, and theirs against its.
        let own_rows: Vec<(usize, Vec6, Vec6, Option<Vec6>)> = cols[i]
            .iter()
            .map(|r| {
                let dic_t_s = dense::mul_t_vec(&s.dic, &r.s);
                let de_t_s = s.de.as_ref().map(|de| dense::mul_t_vec(de, &r.s));
                (r.index, dense::mul_vec(&s.ic, &r.s), dic_t_s, de_t_s)
            })
            .collect();
        let mut up = model.links[i].parent;
        while let Some(j) = up {
            for anc in &cols[j] {
                for (m, ic_s, dic_t_s, de_t_s) in &own_rows {
                    // τ_m (below) by q_j (above): the subtree is m's.
                    let mut dq = dense::dot(ic_s, &anc.da_dq) + dense::dot(dic_t_s, &anc.dv_dq);
                    if let Some(de_t_s) = de_t_s {
                        dq += dense::dot(de_t_s, &anc.s);
                    }
                    let below = m * n + anc.index;
                    out.dtau_dq[below] = dq;
                    out.dtau_dqd[below] =
                        dense::dot(ic_s, &anc.da_dqd) + dense::dot(dic_t_s, &anc.s);
                }
                for col in &cols[i] {
                    // τ_j (above) by q_c (below): the subtree is c's.
                    let above = anc.index * n + col.index;
                    out.dtau_dq[above] = dense::dot(&anc.s, &col.df_dq);
                    out.dtau_dqd[above] = dense::dot(&anc.s, &col.df_dqd);
                }
            }
            up = model.links[j].parent;
        }
        if let Some(p) = model.links[i].parent {
            let (lo, hi) = sums.split_at_mut(i);
            let (parent, child) = (&mut lo[p], &hi[0]);
            add_mat(&mut parent.ic, &child.ic);
            add_mat(&mut parent.dic, &child.dic);
            if let Some(de) = &child.de {
                add_mat(parent.de.get_or_insert([[0.0; 6]; 6]), de);
            }
            parent.f = dense::add(&parent.f, &child.f);
        }
    }
    out
}

/// Link `l`'s own world-frame terms at world velocity `v`, acceleration `a`: its
/// inertia `I`, `dI = v ×* I − I·v× + (I·v)×̄*`, the external forces' `dE` and its
/// force `f = I·a + v ×* I·v − f_ext`.
fn link_terms(
    l: &crate::model::ModelLink,
    rotation: DMat3,
    origin: DVec3,
    v: &Vec6,
    a: &Vec6,
) -> LinkSums {
    let b = &l.body;
    let ic = dense::rigid_inertia(
        b.mass,
        origin + rotation * b.com,
        rotation * b.inertia * rotation.transpose(),
    );
    let h = dense::mul_vec(&ic, v);
    let mut dic = dense::mul(&dense::crf(v), &ic);
    let i_crm = dense::mul(&ic, &dense::crm(v));
    let h_bar = cross_force_bar(&h);
    for r in 0..6 {
        for c in 0..6 {
            dic[r][c] += h_bar[r][c] - i_crm[r][c];
        }
    }
    let mut f = dense::add(&dense::mul_vec(&ic, a), &cross_force(v, &h));
    let mut de = None;
    if let Some(e) = &l.external {
        let p = origin + rotation * e.point;
        let wrench = dense::vec6(e.torque + p.cross(e.force), e.force);
        f = dense::add(&f, &dense::scale(&wrench, -1.0));
        de = Some(external_turn(e.torque, e.force, p));
    }
    LinkSums { ic, dic, de, f }
}

/// `dE` of a world-fixed force `f` at world point `p` with torque `n`: the change of
/// `−f_ext` under a rigid motion `[ω; ·]` less the covariant `[ω; ·] ×* (−f_ext)`,
/// `[ω × n + p × (ω × f); ω × f]`, as a matrix acting on `[ω; ·]`.
fn external_turn(n: DVec3, f: DVec3, p: DVec3) -> Mat6 {
    let mut m = [[0.0; 6]; 6];
    for c in 0..3 {
        let w = DVec3::from_array(std::array::from_fn(|k| f64::from(u8::from(k == c))));
        let top = w.cross(n) + p.cross(w.cross(f));
        let bottom = w.cross(f);
        for r in 0..3 {
            m[r][c] = top[r];
            m[r + 3][c] = bottom[r];
        }
    }
    m
}

/// A child-frame column `[ω; v]` (at the child origin, child axes) in world
/// coordinates about the world origin: `[R ω; R v + p × R ω]`.
fn to_world(rotation: DMat3, origin: DVec3, ang: DVec3, lin: DVec3) -> Vec6 {
    let w = rotation * ang;
    dense::vec6(w, rotation * lin + origin.cross(w))
}

fn split(x: &Vec6) -> (DVec3, DVec3) {
    (DVec3::new(x[0], x[1], x[2]), DVec3::new(x[3], x[4], x[5]))
}

/// `x × y` of two motions.
fn cross_motion(x: &Vec6, y: &Vec6) -> Vec6 {
    let ((w, u), (wy, uy)) = (split(x), split(y));
    dense::vec6(w.cross(wy), w.cross(uy) + u.cross(wy))
}

/// `x ×* f` of a motion and a force.
fn cross_force(x: &Vec6, f: &Vec6) -> Vec6 {
    let ((w, u), (n, fl)) = (split(x), split(f));
    dense::vec6(w.cross(n) + u.cross(fl), w.cross(fl))
}

/// The matrix of `m ↦ m ×* h` for a fixed force `h = [n; f]`:
/// `[[−[n]×, −[f]×], [−[f]×, 0]]`.
fn cross_force_bar(h: &Vec6) -> Mat6 {
    let (n, f) = split(h);
    let mut m = [[0.0; 6]; 6];
    for c in 0..3 {
        let e = DVec3::from_array(std::array::from_fn(|k| f64::from(u8::from(k == c))));
        let (tl, tr, bl) = (e.cross(n), e.cross(f), e.cross(f));
        for r in 0..3 {
            m[r][c] = tl[r];
            m[r][c + 3] = tr[r];
            m[r + 3][c] = bl[r];
        }
    }
    m
}

fn axpy(y: &Vec6, x: &Vec6, s: f64) -> Vec6 {
    std::array::from_fn(|k| y[k] + x[k] * s)
}

fn add_mat(into: &mut Mat6, m: &Mat6) {
    for (r, row) in into.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x += m[r][c];
        }
    }
}
