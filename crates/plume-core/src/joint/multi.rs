//! Spherical and free joints as the passes use them, for any lane width.
//!
//! Their motion subspaces are constant in the child frame (`q̇` is the body twist):
//! a spherical joint's `S` selects the three angular components, a free joint's is
//! the identity, linear first (Pinocchio's order). So `U = Iᴬ·S` is three or six
//! columns of `Iᴬ`, `D = Sᵀ·U` a 3×3 or 6×6 block, and the velocity product is
//! `c = v ×m S q̇`.
//!
//! `D` is factored as `L·Δ·Lᵀ` (unit lower-triangular `L`, diagonal `Δ`; `D` is
//! positive definite for a joint that moves mass). Then `U·D⁻¹·Uᵀ = Y·Δ⁻¹·Yᵀ` with
//! `Y = U·L⁻ᵀ`, so the inertia handed to the parent is `Iᴬ` minus `N` rank-one terms
//! and the same code serves both kinds, every lane width and either multiply-add.
//!
//! `N` is the joint's degrees of freedom (3 or 6); `FREE` tells the two kinds apart.
//! The loops index as the formulas do (`L[i][k]·Δ[k]`), hence the lint allowance.
#![allow(clippy::needless_range_loop)]

use crate::spatial::fma::MulAdd;
use crate::spatial::{ArticulatedInertia, Force, Lane, Motion, Sym3, Transform, M3, V3};

/// The factor of one multi-dof joint's `D` and its `u`, from the inward pass to the
/// outward one (entries past the joint's `N` stay unused).
#[derive(Clone, Copy, Debug)]
pub(crate) struct MultiScratch<L: Lane> {
    /// Strictly lower part of `L` (`l[i][j]`, `j < i`).
    pub l: [[L; 6]; 6],
    /// `1/Δⱼ`.
    pub d_inv: [L; 6],
    /// `u = τ − Sᵀ·pᴬ`.
    pub u: [L; 6],
}

impl<L: Lane> Default for MultiScratch<L> {
    fn default() -> Self {
        Self {
            l: [[L::default(); 6]; 6],
            d_inv: [L::default(); 6],
            u: [L::default(); 6],
        }
    }
}

/// `R(q)ᵀ` for the unit quaternion `(x, y, z, w)`: the joint's rotation from joint
/// frame to child frame coordinates.
#[inline(always)]
fn quat_rotation_t<L: Lane>(x: L, y: L, z: L, w: L) -> M3<L> {
    let two = L::splat(2.0);
    let one = L::splat(1.0);
    let (xx, yy, zz) = (x * x, y * y, z * z);
    let (xy, xz, yz) = (x * y, x * z, y * z);
    let (wx, wy, wz) = (w * x, w * y, w * z);
    // R's rows are Rᵀ's columns.
    M3::from_cols(
        V3::new(one - two * (yy + zz), two * (xy - wz), two * (xz + wy)),
        V3::new(two * (xy + wz), one - two * (xx + zz), two * (yz - wx)),
        V3::new(two * (xz - wy), two * (yz + wx), one - two * (xx + yy)),
    )
}

/// `X_up = X_J(q)·X_tree` with `X_J` the joint's rotation (and, for a free joint, its
/// translation): `E = R(q)ᵀ·E_tree`, `r = r_tree + E_treeᵀ·p`. `q` holds the joint's
/// coordinates (4 or 7).
#[inline(always)]
pub(crate) fn x_up<M: MulAdd, L: Lane, const FREE: bool>(
    x_tree: &Transform<L>,
    q: &[L; 7],
) -> Transform<L> {
    let o = if FREE { 3 } else { 0 };
    let e_j = quat_rotation_t(q[o], q[o + 1], q[o + 2], q[o + 3]);
    let e = &x_tree.e;
    let rot =
        |v: V3<L>| crate::spatial::fma::mat_vec::<M, L>(e_j.x_axis, e_j.y_axis, e_j.z_axis, v);
    let e_up = M3::from_cols(rot(e.x_axis), rot(e.y_axis), rot(e.z_axis));
    let r = if FREE {
        let p = V3::new(q[0], q[1], q[2]);
        x_tree.r + crate::spatial::fma::mat_t_vec::<M, L>(e.x_axis, e.y_axis, e.z_axis, p)
    } else {
        x_tree.r
    };
    Transform { e: e_up, r }
}

/// The joint's motion `S·q̇` from its velocity coordinates.
#[inline(always)]
pub(crate) fn joint_motion<L: Lane, const FREE: bool>(qd: &[L; 6]) -> Motion<L> {
    if FREE {
        Motion::new(V3::new(qd[3], qd[4], qd[5]), V3::new(qd[0], qd[1], qd[2]))
    } else {
        Motion::new(V3::new(qd[0], qd[1], qd[2]), V3::zero())
    }
}

/// `v = v' + S q̇` and `c = v ×m S q̇`.
#[inline(always)]
pub(crate) fn add_joint_velocity<L: Lane, const FREE: bool>(
    v: Motion<L>,
    qd: &[L; 6],
) -> (Motion<L>, Motion<L>) {
    let vj = joint_motion::<L, FREE>(qd);
    let v = v + vj;
    (v, v.cross_motion(vj))
}

/// Column `j` of `U = Iᴬ·S`.
#[inline(always)]
fn u_col<L: Lane, const FREE: bool>(ia: &ArticulatedInertia<L>, j: usize) -> Force<L> {
    let sym_col = |s: &crate::spatial::Sym3<L>, k: usize| match k {
        0 => s.col_x(),
        1 => s.col_y(),
        _ => s.col_z(),
    };
    let b_col = |k: usize| match k {
        0 => ia.b.x_axis,
        1 => ia.b.y_axis,
        _ => ia.b.z_axis,
    };
    if FREE && j < 3 {
        // A linear freedom: [B; C] column j.
        Force::new(b_col(j), sym_col(&ia.c, j))
    } else {
        // An angular freedom: [A; Bᵀ] column k.
        let k = if FREE { j - 3 } else { j };
        Force::new(sym_col(&ia.a, k), ia.b.row(k))
    }
}

/// Entry `j` of `Sᵀ·f`.
#[inline(always)]
fn s_t<L: Lane, const FREE: bool>(f: Force<L>, j: usize) -> L {
    if FREE && j < 3 {
        f.lin.at(j)
    } else {
        f.ang.at(if FREE { j - 3 } else { j })
    }
}

/// The joint's `U` columns.
#[inline(always)]
pub(crate) fn u_cols<L: Lane, const N: usize>(ia: &ArticulatedInertia<L>) -> [Force<L>; N] {
    std::array::from_fn(|j| {
        if N == 6 {
            u_col::<L, true>(ia, j)
        } else {
            u_col::<L, false>(ia, j)
        }
    })
}

/// `Sᵀ·f` as `N` entries.
#[inline(always)]
pub(crate) fn s_t_all<L: Lane, const N: usize>(f: Force<L>) -> [L; N] {
    std::array::from_fn(|j| {
        if N == 6 {
            s_t::<L, true>(f, j)
        } else {
            s_t::<L, false>(f, j)
        }
    })
}

/// `1/Δ`, or NaN where the pivot `Δ` is below 1e-12 of `D`'s diagonal entry `diag`:
/// `D` is then singular to round-off (a spherical joint whose subtree is a point
/// mass, say) and q̈ would be noise; the NaN makes the step fail with an error naming
/// the joint's link instead. Lane by lane, so each lane's result is its own.
#[inline(always)]
fn pivot_inverse<L: Lane>(pivot: L, diag: L) -> L {
    L::from_fn(|l| {
        let (p, d) = (pivot.lane(l), diag.lane(l));
        if p > 1e-12 * d {
            1.0 / p
        } else {
            f64::NAN
        }
    })
}

/// Factor `D = Sᵀ·U + diag(extra)` as `L·Δ·Lᵀ` into `out` (with `out.u = u`).
#[inline(always)]
pub(crate) fn factor<L: Lane, const N: usize>(
    u: &[Force<L>; N],
    extra: &[L; N],
    u_vec: [L; N],
    out: &mut MultiScratch<L>,
) {
    let mut d = [L::default(); 6];
    for j in 0..N {
        let col = s_t_all::<L, N>(u[j]);
        // Row j of the lower triangle: D[i][j] for i ≥ j, minus what earlier pivots
        // took.
        let mut dj = col[j] + extra[j];
        for k in 0..j {
            dj -= out.l[j][k] * out.l[j][k] * d[k];
        }
        d[j] = dj;
        let dj_inv = pivot_inverse(dj, col[j] + extra[j]);
        out.d_inv[j] = dj_inv;
        for i in j + 1..N {
            let mut lij = col[i];
            for k in 0..j {
                lij -= out.l[i][k] * out.l[j][k] * d[k];
            }
            out.l[i][j] = lij * dj_inv;
        }
    }
    out.u[..N].copy_from_slice(&u_vec);
}

/// `Iᵃ = Iᴬ − U·D⁻¹·Uᵀ` and `pᵃ = pᴬ + Iᵃ·c + U·D⁻¹·u`, the articulated inertia and
/// bias force with the joint's freedoms removed (in this link's frame), through
/// `Y = U·L⁻ᵀ` and `z = L⁻¹·u`: `N` rank-one downdates `Yₖ·Yₖᵀ/Δₖ`. `exact_d`: `D`
/// is `Sᵀ·Iᴬ·S` with nothing added (no damping term).
#[inline(always)]
pub(crate) fn remove_freedoms<M: MulAdd, L: Lane, const N: usize>(
    exact_d: bool,
    ia: &ArticulatedInertia<L>,
    pa: Force<L>,
    c: Motion<L>,
    u: &[Force<L>; N],
    f: &MultiScratch<L>,
) -> (ArticulatedInertia<L>, Force<L>) {
    let mut y = *u;
    let mut z = [L::default(); 6];
    z[..N].copy_from_slice(&f.u[..N]);
    for k in 0..N {
        for j in 0..k {
            let l = f.l[k][j];
            y[k] = Force::new(y[k].ang - y[j].ang * l, y[k].lin - y[j].lin * l);
            z[k] -= l * z[j];
        }
    }
    let ia_a = if N == 3 && exact_d {
        // A spherical joint with D = A exactly: U = [A; Bᵀ], so Iᴬ − U·A⁻¹·Uᵀ is
        // [0, 0; 0, C − Bᵀ·A⁻¹·B]. Only the linear block is downdated; the others
        // are exact zeros instead of round-off.
        let mut c = ia.c;
        for k in 0..N {
            c = c.sub_outer_m::<M>(y[k].lin, f.d_inv[k]);
        }
        ArticulatedInertia {
            a: Sym3::zero(),
            b: M3::from_cols(V3::zero(), V3::zero(), V3::zero()),
            c,
        }
    } else {
        let mut ia_a = *ia;
        for k in 0..N {
            ia_a = ia_a.sub_rank_one_m::<M>(y[k], f.d_inv[k]);
        }
        ia_a
    };
    let mut pa_a = pa + ia_a.mul_motion_m::<M>(c);
    for k in 0..N {
        pa_a = pa_a.axpy_m::<M>(y[k], z[k] * f.d_inv[k]);
    }
    (ia_a, pa_a)
}

/// `q̈ = D⁻¹·(u − Uᵀ·a')` from the factor, and `a = a' + S·q̈`.
#[inline(always)]
pub(crate) fn accelerate<L: Lane, const N: usize>(
    a: Motion<L>,
    u: &[Force<L>; N],
    f: &MultiScratch<L>,
) -> ([L; 6], Motion<L>) {
    let mut x = [L::default(); 6];
    for j in 0..N {
        let mut r = f.u[j] - a.dot(u[j]);
        for k in 0..j {
            r -= f.l[j][k] * x[k];
        }
        x[j] = r;
    }
    for j in 0..N {
        x[j] = x[j] * f.d_inv[j];
    }
    for j in (0..N).rev() {
        let mut r = x[j];
        for k in j + 1..N {
            r -= f.l[k][j] * x[k];
        }
        x[j] = r;
    }
    let a = a + if N == 6 {
        joint_motion::<L, true>(&x)
    } else {
        joint_motion::<L, false>(&x)
    };
    (x, a)
}
