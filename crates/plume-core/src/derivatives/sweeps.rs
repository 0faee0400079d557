//! The sweeps over the tree: `M`, the bias forces `h`, and the analytical derivatives
//! of inverse dynamics `∂ID/∂q`, `∂ID/∂q̇` at `(q, q̇, q̈)` (Carpentier & Mansard,
//! *Analytical derivatives of rigid body dynamics algorithms*, RSS 2018, Algorithm 1).
//!
//! Everything here is in **world coordinates** about the world origin (prefix `o` in
//! Pinocchio): a joint's columns `s` are then the same vectors for every link below
//! it, and moving joint `c` by `δ` moves its whole subtree rigidly by `s_c·δ`. That
//! rigid motion changes a world-frame force `f` by `s_c ×* f` (the covariant part);
//! what is left is carried by three columns per degree of freedom (link `i`, parent
//! `λ`):
//!
//! - `dv_dq = v_λ × s_c`: the change of every subtree velocity the rigid motion does
//!   not explain (`∂v_k/∂q_c = s_c × v_k + dv_dq`);
//! - `da_dq = a_λ × s_c + v_λ × dv_dq`, the same for accelerations (gravity is in it,
//!   as the fictitious base acceleration `a₀ = −g`);
//! - `da_dqd = v_i × s_c + dv_dq`, `∂a_k/∂q̇_c − s_c × v_k`.
//!
//! Each subtree's composite inertia `Ic`, its velocity term
//! `dIc = Σ (v ×* I − I·v× + (I·v)×̄*)` (how `v ×* I·v` changes with a velocity
//! offset) and its net force `F` then give
//!
//! ```text
//! ∂F/∂q_c = Ic·da_dq + dIc·dv_dq + dEc·s_c  (+ s_c ×* F for the rows above the joint)
//! ∂F/∂q̇_c = Ic·da_dqd + dIc·s_c
//! ∂τ_m/∂x = s_mᵀ·∂F/∂x,   M_mc = s_mᵀ·Ic·s_c,   h_m = s_mᵀ·F(q̈ = 0),
//! ```
//!
//! where for a row `m` at or below column `c` the subtree is `m`'s (and the covariant
//! part cancels against the turning of `s_m`), for a row above it `c`'s. `dEc` is the
//! external forces' part: fixed in the world, not in the link, the rigid motion moves
//! their point of action without turning them, `[ω × n + p × (ω × f); ω × f]` for
//! `s_c = [ω; ·]`, less the covariant part.
//!
//! Four sweeps: outward kinematics, inward composites (`M`, `h`), outward
//! accelerations at q̈, inward derivatives. Each pair of related joints is visited
//! from the lower one walking up its ancestors: O(n·depth). The ancestors' columns
//! come in runs of consecutive coordinates (a chain's are one run), and the columns'
//! vectors are also kept component by component ([`Soa`]), so the dot products of
//! one lower joint with a whole run are one loop along the run, which vectorises.
//! Multi-dof joints are their columns side by side, the child frame's (`q ⊕ δ` moves
//! the child frame by `exp(δ)`), so tangent-space derivatives come out with no
//! special case.

use crate::model::ArticulationModel;
use crate::reference::dense::{Mat6, Vec6};
use glam::{DMat3, DVec3};
use std::ops::Range;

/// One link's world-frame terms.
struct Link {
    parent: Option<usize>,
    /// Its velocity coordinates (columns).
    cols: Range<usize>,
    v: Vec6,
    /// The velocity-product acceleration `v × S·q̇`.
    c: Vec6,
    /// `a` at q̈ = 0, then at q̈.
    a: Vec6,
    inertia: Mat6,
    /// `v ×* I·v − f_ext`.
    bias: Vec6,
    /// `Ic`, `dIc`, `dEc`: the link's own, summed over the subtree by the inward sweep.
    ic: Mat6,
    dic: Mat6,
    dec: Option<Mat6>,
    /// The subtree's net force.
    f: Vec6,
}

/// One column `s_c` (world coordinates) and its sweep columns.
#[derive(Clone, Copy, Default)]
struct Column {
    s: Vec6,
    dv_dq: Vec6,
    da_dq: Vec6,
    da_dqd: Vec6,
    ic_s: Vec6,
    /// `∂F/∂q_c` (with the covariant part, as the rows above read it), `∂F/∂q̇_c`.
    df_dq: Vec6,
    df_dqd: Vec6,
}

/// Column vectors component by component: component `k` of field `f`'s vector of
/// column `c` at `(f·6 + k)·nv + c`.
struct Soa {
    data: Vec<f64>,
    nv: usize,
}

/// The fields of [`Soa`].
const S: usize = 0;
const DV_DQ: usize = 1;
const DA_DQD: usize = 2;
const DA_DQ: usize = 3;

impl Soa {
    fn new(nv: usize) -> Self {
        Soa {
            data: vec![0.0; 4 * 6 * nv],
            nv,
        }
    }

    fn set(&mut self, field: usize, c: usize, x: &Vec6) {
        for (k, &x) in x.iter().enumerate() {
            self.data[(field * 6 + k) * self.nv + c] = x;
        }
    }

    /// `out[t] += x·v(lo + t)` for every `t`, `v(c)` field `field`'s vector of column
    /// `c`: the dot products of `x` with a run of consecutive columns from `lo`.
    #[inline]
    fn add_dots(&self, out: &mut [f64], x: &Vec6, field: usize, lo: usize) {
        let len = out.len();
        let comp = |k: usize| {
            let at = (field * 6 + k) * self.nv + lo;
            &self.data[at..at + len]
        };
        let (c0, c1, c2, c3, c4, c5) = (comp(0), comp(1), comp(2), comp(3), comp(4), comp(5));
        for t in 0..len {
            out[t] += x[0] * c0[t]
                + x[1] * c1[t]
                + x[2] * c2[t]
                + x[3] * c3[t]
                + x[4] * c4[t]
                + x[5] * c5[t];
        }
    }
}

/// The columns of each link's ancestors as runs of consecutive coordinates, nearest
/// first, all links' in one list: link `i`'s are `runs[at[i]..at[i + 1]]`.
struct AncestorRuns {
    runs: Vec<Range<usize>>,
    at: Vec<usize>,
}

impl AncestorRuns {
    fn new(model: &ArticulationModel) -> Self {
        let (mut runs, mut at): (Vec<Range<usize>>, _) = (Vec::new(), vec![0]);
        for l in &model.links {
            let first = runs.len();
            let mut up = l.parent;
            while let Some(j) = up {
                let cols = model.links[j].v_range();
                let this_link = runs.len() > first;
                match runs.last_mut() {
                    Some(run) if this_link && cols.end == run.start => run.start = cols.start,
                    _ if !cols.is_empty() => runs.push(cols),
                    _ => {}
                }
                up = model.links[j].parent;
            }
            at.push(runs.len());
        }
        AncestorRuns { runs, at }
    }

    fn of(&self, i: usize) -> &[Range<usize>] {
        &self.runs[self.at[i]..self.at[i + 1]]
    }
}

/// The tree at `(q, q̇)`: kinematics, `M` and `h` (row-major), ready for
/// [`Sweeps::derivatives`] once q̈ is known.
pub(super) struct Sweeps {
    links: Vec<Link>,
    cols: Vec<Column>,
    soa: Soa,
    ancestors: AncestorRuns,
    nv: usize,
    /// The fictitious base acceleration `[0; −g]`.
    a0: Vec6,
    /// `M(q)` with armature, row-major `nv × nv`.
    pub mass: Vec<f64>,
    /// `h(q, q̇) = ID(q, q̇, 0)`: gravity, velocity products, external forces.
    pub bias: Vec<f64>,
}

/// `∂ID/∂q` and `∂ID/∂q̇`, row-major `nv × nv` (row `i` is `τᵢ`).
pub(super) struct IdDerivatives {
    pub dq: Vec<f64>,
    pub dqd: Vec<f64>,
}

impl Sweeps {
    /// Kinematics, composites, `M` and `h` of `model` (no mimic joints) at `(q, q̇)`.
    pub fn new(model: &ArticulationModel, gravity: DVec3, q: &[f64], qd: &[f64]) -> Self {
        debug_assert!(!model.has_mimic(), "the caller sweeps the full tree");
        let n = model.nv;
        let mut links: Vec<Link> = Vec::with_capacity(model.links.len());
        let mut cols = vec![Column::default(); n];
        let mut soa = Soa::new(n);
        let mut poses: Vec<(DMat3, DVec3)> = Vec::with_capacity(model.links.len());
        let a0 = vec6(DVec3::ZERO, -gravity);
        // Outward: poses, columns, velocities, inertias and bias forces.
        for l in &model.links {
            let (r_local, p_local) = l.joint.transform(&q[l.q_range()]).pose();
            let (rotation, origin) = match l.parent {
                None => (r_local, p_local),
                Some(p) => {
                    let (rp, pp) = poses[p];
                    (rp * r_local, pp + rp * p_local)
                }
            };
            poses.push((rotation, origin));
            let (v_p, a_p) = l
                .parent
                .map_or(([0.0; 6], a0), |p| (links[p].v, links[p].a));
            let range = l.v_range();
            let mut v_j = [0.0; 6];
            for (col, m) in cols[range.clone()]
                .iter_mut()
                .zip(l.joint.motion_subspace())
            {
                let w = rotation * DVec3::from(m.ang);
                // [R ω; R v + p × R ω]: the child-frame column about the world origin.
                col.s = vec6(w, rotation * DVec3::from(m.lin) + origin.cross(w));
            }
            for (col, &x) in cols[range.clone()].iter().zip(&qd[range.clone()]) {
                v_j = axpy(v_j, &col.s, x);
            }
            let v = add(&v_p, &v_j);
            let c = cross_motion(&v, &v_j);
            for (col, k) in cols[range.clone()].iter_mut().zip(range.clone()) {
                col.dv_dq = cross_motion(&v_p, &col.s);
                col.da_dqd = add(&cross_motion(&v, &col.s), &col.dv_dq);
                soa.set(S, k, &col.s);
                soa.set(DV_DQ, k, &col.dv_dq);
                soa.set(DA_DQD, k, &col.da_dqd);
            }
            let b = &l.body;
            let inertia = crate::reference::dense::rigid_inertia(
                b.mass,
                origin + rotation * b.com,
                rotation * b.inertia * rotation.transpose(),
            );
            let h = mul_vec(&inertia, &v);
            let mut bias = cross_force(&v, &h);
            let mut dec = None;
            if let Some(e) = &l.external {
                let p = origin + rotation * e.point;
                let wrench = vec6(e.torque + p.cross(e.force), e.force);
                bias = sub(&bias, &wrench);
                dec = Some(external_turn(e.torque, e.force, p));
            }
            links.push(Link {
                parent: l.parent,
                cols: range,
                v,
                c,
                a: add(&a_p, &c),
                inertia,
                bias,
                ic: inertia,
                dic: velocity_term(&inertia, &v, &h),
                dec,
                f: [0.0; 6],
            });
        }
        // Inward at q̈ = 0: composites, h, and M (CRBA in world coordinates).
        let mut mass = vec![0.0; n * n];
        let mut bias = vec![0.0; n];
        let ancestors = AncestorRuns::new(model);
        for i in (0..links.len()).rev() {
            let link = &mut links[i];
            link.f = add(&link.f, &add(&mul_vec(&link.inertia, &link.a), &link.bias));
            for c in link.cols.clone() {
                cols[c].ic_s = mul_vec(&link.ic, &cols[c].s);
                bias[c] = dot(&cols[c].s, &link.f);
            }
            let own = link.cols.clone();
            for r in own.clone() {
                for c in own.clone() {
                    mass[r * n + c] = dot(&cols[r].s, &cols[c].ic_s);
                }
            }
            // M_rc = s_rᵀ·Ic·s_c for the ancestors' columns r: along row c, mirrored.
            for run in ancestors.of(i) {
                for c in own.clone() {
                    let row = &mut mass[c * n + run.start..c * n + run.end];
                    soa.add_dots(row, &cols[c].ic_s, S, run.start);
                    for r in run.clone() {
                        mass[r * n + c] = mass[c * n + r];
                    }
                }
            }
            if let Some(p) = links[i].parent {
                let (lo, hi) = links.split_at_mut(i);
                let (parent, child) = (&mut lo[p], &hi[0]);
                add_mat(&mut parent.ic, &child.ic);
                add_mat(&mut parent.dic, &child.dic);
                if let Some(dec) = &child.dec {
                    add_mat(parent.dec.get_or_insert([[0.0; 6]; 6]), dec);
                }
                parent.f = add(&parent.f, &child.f);
            }
        }
        for l in &model.links {
            if let (Some(j), Some(arm)) = (l.v_index, l.armature) {
                mass[j * n + j] += arm;
            }
        }
        Sweeps {
            links,
            cols,
            soa,
            ancestors,
            nv: n,
            a0,
            mass,
            bias,
        }
    }

    /// `∂ID/∂q` and `∂ID/∂q̇` at the sweeps' `(q, q̇)` and `qdd` (passive joint forces
    /// excluded, so armature and springs play no part).
    pub fn derivatives(mut self, qdd: &[f64]) -> IdDerivatives {
        let n = self.nv;
        let a0 = self.a0;
        let (links, cols, soa) = (&mut self.links, &mut self.cols, &mut self.soa);
        // Outward: accelerations at q̈, da_dq, and each link's own force.
        for i in 0..links.len() {
            let (v_p, a_p) = links[i]
                .parent
                .map_or(([0.0; 6], a0), |p| (links[p].v, links[p].a));
            let link = &mut links[i];
            let mut a = add(&a_p, &link.c);
            for c in link.cols.clone() {
                let col = &mut cols[c];
                a = axpy(a, &col.s, qdd[c]);
                col.da_dq = add(&cross_motion(&a_p, &col.s), &cross_motion(&v_p, &col.dv_dq));
                soa.set(DA_DQ, c, &col.da_dq);
            }
            link.a = a;
            link.f = add(&mul_vec(&link.inertia, &a), &link.bias);
        }
        let mut out = IdDerivatives {
            dq: vec![0.0; n * n],
            dqd: vec![0.0; n * n],
        };
        // Inward: each subtree's force is complete when its root is reached.
        let mut upper = vec![0.0; n];
        for i in (0..links.len()).rev() {
            let link = &links[i];
            let own = link.cols.clone();
            for col in &mut cols[own.clone()] {
                col.df_dq = add(
                    &mul_vec(&link.ic, &col.da_dq),
                    &mul_vec(&link.dic, &col.dv_dq),
                );
                if let Some(dec) = &link.dec {
                    col.df_dq = add(&col.df_dq, &mul_vec(dec, &col.s));
                }
                col.df_dqd = add(&mul_vec(&link.ic, &col.da_dqd), &mul_vec(&link.dic, &col.s));
            }
            // The joint's own block: the subtree is its own.
            for r in own.clone() {
                for c in own.clone() {
                    out.dq[r * n + c] = dot(&cols[r].s, &cols[c].df_dq);
                    out.dqd[r * n + c] = dot(&cols[r].s, &cols[c].df_dqd);
                }
            }
            // For the rows above, ∂F/∂q_c gains the covariant turn of the subtree's force.
            for col in &mut cols[own.clone()] {
                col.df_dq = add(&col.df_dq, &cross_force(&col.s, &link.f));
            }
            // Rows `m` of this joint read their subtree's Ic·s_m, dIcᵀ·s_m, dEcᵀ·s_m.
            // (At most six rows: a free joint's.)
            let mut rows = [(0, [0.0; 6], [0.0; 6], None); 6];
            for (row, m) in rows.iter_mut().zip(own.clone()) {
                let s = &cols[m].s;
                let dec = link.dec.as_ref().map(|d| mul_t_vec(d, s));
                *row = (m, cols[m].ic_s, mul_t_vec(&link.dic, s), dec);
            }
            let rows = &rows[..own.len()];
            for run in self.ancestors.of(i) {
                let (lo, hi) = (run.start, run.end);
                for (m, ic_s, dic_s, dec_s) in rows {
                    // τ_m (below) by q_a, q̇_a (above): m's subtree.
                    let row = &mut out.dq[m * n + lo..m * n + hi];
                    soa.add_dots(row, ic_s, DA_DQ, lo);
                    soa.add_dots(row, dic_s, DV_DQ, lo);
                    if let Some(dec_s) = dec_s {
                        soa.add_dots(row, dec_s, S, lo);
                    }
                    let row = &mut out.dqd[m * n + lo..m * n + hi];
                    soa.add_dots(row, ic_s, DA_DQD, lo);
                    soa.add_dots(row, dic_s, S, lo);
                }
                for c in own.clone() {
                    // τ_a (above) by q_c, q̇_c (below): c's subtree, down column c.
                    for (df, into) in [
                        (&cols[c].df_dq, &mut out.dq),
                        (&cols[c].df_dqd, &mut out.dqd),
                    ] {
                        let col = &mut upper[..hi - lo];
                        col.fill(0.0);
                        soa.add_dots(col, df, S, lo);
                        for (a, &x) in run.clone().zip(col.iter()) {
                            into[a * n + c] = x;
                        }
                    }
                }
            }
            if let Some(p) = link.parent {
                let f = link.f;
                links[p].f = add(&links[p].f, &f);
            }
        }
        out
    }
}

/// `dI = v ×* I − I·v× + (I·v)×̄*` of a rigid inertia `I` at velocity `v`, `h = I·v`.
/// With `I` symmetric, `I·v× = −(v ×* I)ᵀ`, so `dI = X + Xᵀ + h×̄*` with `X = v ×* I`.
fn velocity_term(inertia: &Mat6, v: &Vec6, h: &Vec6) -> Mat6 {
    let mut x = [[0.0; 6]; 6];
    for c in 0..6 {
        let col: Vec6 = std::array::from_fn(|r| inertia[r][c]);
        let vc = cross_force(v, &col);
        for r in 0..6 {
            x[r][c] = vc[r];
        }
    }
    let bar = cross_force_bar(h);
    std::array::from_fn(|r| std::array::from_fn(|c| x[r][c] + x[c][r] + bar[r][c]))
}

/// `dE` of a world-fixed force `f` at world point `p` with torque `n`: the change of
/// `−f_ext` under a rigid motion `[ω; ·]` less the covariant `[ω; ·] ×* (−f_ext)`,
/// `[ω × n + p × (ω × f); ω × f]`, as a matrix acting on `[ω; ·]`.
fn external_turn(n: DVec3, f: DVec3, p: DVec3) -> Mat6 {
    // Column c for ω = e_c: [e_c × n + p × (e_c × f); e_c × f].
    let cols: [Vec6; 3] = std::array::from_fn(|c| {
        let w = unit(c);
        vec6(w.cross(n) + p.cross(w.cross(f)), w.cross(f))
    });
    std::array::from_fn(|r| std::array::from_fn(|c| if c < 3 { cols[c][r] } else { 0.0 }))
}

/// The matrix of `m ↦ m ×* h` for a fixed force `h = [n; f]`:
/// `[[−[n]×, −[f]×], [−[f]×, 0]]`.
fn cross_force_bar(h: &Vec6) -> Mat6 {
    let (n, f) = split(h);
    // Column c: e_c ×* h for the unit motion e_c, [ω × n; ω × f] or [u × f; 0].
    let cols: [Vec6; 6] = std::array::from_fn(|c| {
        let e = unit(c % 3);
        if c < 3 {
            vec6(e.cross(n), e.cross(f))
        } else {
            vec6(e.cross(f), DVec3::ZERO)
        }
    });
    std::array::from_fn(|r| std::array::from_fn(|c| cols[c][r]))
}

fn unit(c: usize) -> DVec3 {
    DVec3::from_array(std::array::from_fn(|k| f64::from(u8::from(k == c))))
}

fn vec6(ang: DVec3, lin: DVec3) -> Vec6 {
    [ang.x, ang.y, ang.z, lin.x, lin.y, lin.z]
}

fn split(x: &Vec6) -> (DVec3, DVec3) {
    (DVec3::new(x[0], x[1], x[2]), DVec3::new(x[3], x[4], x[5]))
}

/// `x × y` of two motions.
fn cross_motion(x: &Vec6, y: &Vec6) -> Vec6 {
    let ((w, u), (wy, uy)) = (split(x), split(y));
    vec6(w.cross(wy), w.cross(uy) + u.cross(wy))
}

/// `x ×* f` of a motion and a force.
fn cross_force(x: &Vec6, f: &Vec6) -> Vec6 {
    let ((w, u), (n, fl)) = (split(x), split(f));
    vec6(w.cross(n) + u.cross(fl), w.cross(fl))
}

#[inline]
fn mul_vec(a: &Mat6, x: &Vec6) -> Vec6 {
    std::array::from_fn(|r| {
        let row = &a[r];
        row[0] * x[0]
            + row[1] * x[1]
            + row[2] * x[2]
            + row[3] * x[3]
            + row[4] * x[4]
            + row[5] * x[5]
    })
}

#[inline]
fn mul_t_vec(a: &Mat6, x: &Vec6) -> Vec6 {
    let mut out = [0.0; 6];
    for (row, &xr) in a.iter().zip(x) {
        for (o, &e) in out.iter_mut().zip(row) {
            *o += e * xr;
        }
    }
    out
}

#[inline]
fn dot(x: &Vec6, y: &Vec6) -> f64 {
    x[0] * y[0] + x[1] * y[1] + x[2] * y[2] + x[3] * y[3] + x[4] * y[4] + x[5] * y[5]
}

#[inline]
fn add(x: &Vec6, y: &Vec6) -> Vec6 {
    std::array::from_fn(|k| x[k] + y[k])
}

#[inline]
fn sub(x: &Vec6, y: &Vec6) -> Vec6 {
    std::array::from_fn(|k| x[k] - y[k])
}

#[inline]
fn axpy(y: Vec6, x: &Vec6, s: f64) -> Vec6 {
    std::array::from_fn(|k| y[k] + x[k] * s)
}

fn add_mat(into: &mut Mat6, m: &Mat6) {
    for (row, m) in into.iter_mut().zip(m) {
        for (x, y) in row.iter_mut().zip(m) {
            *x += y;
        }
    }
}
