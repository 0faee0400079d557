//! Spherical and free joints as the passes use them, for any lane width.
//!
//! Their motion subspaces are constant in the child frame (`q̇` is the body twist):
//! a spherical joint's `S` selects the three angular components, a free joint's is
//! the identity, linear first (Pinocchio's order). So `U = Iᴬ·S` is three or six
//! columns of `Iᴬ`, `D = Sᵀ·U` a 3×3 or 6×6 block, and the velocity product is
//! `c = v ×m S q̇`.
//!
//! `D` (positive definite for a joint that moves mass with an inertia it can turn;
//! checked at build for links without children) is inverted explicitly, by
//! adjugates of 3×3 blocks: a spherical joint's `D` is one such block, a free
//! joint's is inverted blockwise through the Schur complement of its angular block.
//! Each block costs one division and the products around it are independent of one
//! another, where an `L·Δ·Lᵀ` factor and its solves are chains of `N` dependent
//! divisions and substitutions. Then `Iᵃ = Iᴬ − Y·Uᵀ` with `Y = U·D⁻¹`, and
//! `q̈ = D⁻¹·(u − Uᵀ·a')` is a matrix-vector product; the same code serves both
//! kinds, every lane width and either multiply-add.
//!
//! `N` is the joint's degrees of freedom (3 or 6); `FREE` tells the two kinds apart.
//! The loops index as the formulas do (`D⁻¹[j][k]`), hence the lint allowance.
#![allow(clippy::needless_range_loop)]

use crate::spatial::fma::MulAdd;
use crate::spatial::{
    ArticulatedInertia, Force, Lane, Motion, RigidInertia, Sym3, Transform, M3, V3,
};

/// One multi-dof joint's `D⁻¹` and `u`, from the inward pass to the outward one
/// (entries past the joint's `N` stay unused).
#[derive(Clone, Copy, Debug)]
pub(crate) struct MultiScratch<L: Lane> {
    /// `D⁻¹`, symmetric, in the joint's velocity coordinates.
    pub d_inv: [[L; 6]; 6],
    /// `u = τ − Sᵀ·pᴬ`.
    pub u: [L; 6],
}

impl<L: Lane> Default for MultiScratch<L> {
    fn default() -> Self {
        Self {
            d_inv: [[L::default(); 6]; 6],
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

/// A 3×3 block, by rows.
type Block3<L> = [[L; 3]; 3];

/// The symmetric block `s` (plus `extra` on its diagonal) by rows.
#[inline(always)]
fn block_of<L: Lane>(s: &Sym3<L>, extra: &[L]) -> Block3<L> {
    [
        [s.xx + extra[0], s.xy, s.xz],
        [s.xy, s.yy + extra[1], s.yz],
        [s.xz, s.yz, s.zz + extra[2]],
    ]
}

/// The inverse of a symmetric 3×3 block `d` (its upper triangle is read) by its
/// adjugate, or NaN where `d` is not positive definite beyond round-off: where a
/// pivot of its `L·Δ·Lᵀ` elimination (`Δ = xx, c_zz/xx, det/c_zz`, `c_zz` the
/// leading 2×2 minor) is not above 1e-12 of the matching entry of `diag` — `D`'s
/// diagonal. `D` is then singular to round-off (a spherical joint whose subtree is a
/// point mass, say) and q̈ would be noise; the NaN makes the step fail with an error
/// naming the joint's link instead. Lane by lane, so each lane's result is its own.
#[inline(always)]
fn inverse3<L: Lane>(d: &Block3<L>, diag: [L; 3]) -> Block3<L> {
    let [[xx, xy, xz], [_, yy, yz], [_, _, zz]] = *d;
    let c_xx = yy * zz - yz * yz;
    let c_yy = xx * zz - xz * xz;
    let c_zz = xx * yy - xy * xy;
    let c_xy = xz * yz - xy * zz;
    let c_xz = xy * yz - xz * yy;
    let c_yz = xy * xz - xx * yz;
    let det = xx * c_xx + xy * c_xy + xz * c_xz;
    let inv = L::splat(1.0) / det;
    let k = L::from_fn(|l| {
        let (xx, c_zz, det) = (xx.lane(l), c_zz.lane(l), det.lane(l));
        let positive = xx > 1e-12 * diag[0].lane(l)
            && c_zz > 1e-12 * diag[1].lane(l) * xx
            && det > 1e-12 * diag[2].lane(l) * c_zz;
        if positive {
            inv.lane(l)
        } else {
            f64::NAN
        }
    });
    [
        [c_xx * k, c_xy * k, c_xz * k],
        [c_xy * k, c_yy * k, c_yz * k],
        [c_xz * k, c_yz * k, c_zz * k],
    ]
}

/// `D = Sᵀ·Iᴬ·S + diag(extra)` inverted into `out` (with `out.u = u`). A spherical
/// joint's `D` is `A + diag(extra)`. A free joint's, in its coordinates (linear
/// first), is `[C', Bᵀ; B, A']` (`A' = A + diag(extra[3..])`, `C' = C +
/// diag(extra[..3])`); with `K = A'⁻¹·B` and the Schur complement `Σ = C' − Bᵀ·K`,
/// `D⁻¹ = [Σ⁻¹, −Σ⁻¹·Kᵀ; −K·Σ⁻¹, A'⁻¹ + K·Σ⁻¹·Kᵀ]`. Its pivots are checked against
/// `D`'s diagonal, as an elimination of the angular coordinates first would.
#[inline(always)]
pub(crate) fn invert<L: Lane, const N: usize>(
    ia: &ArticulatedInertia<L>,
    extra: &[L; N],
    u_vec: [L; N],
    out: &mut MultiScratch<L>,
) {
    let diag = |m: &Block3<L>| [m[0][0], m[1][1], m[2][2]];
    if N == 3 {
        let d = block_of(&ia.a, &extra[..]);
        let inv = inverse3(&d, diag(&d));
        for r in 0..3 {
            out.d_inv[r][..3].copy_from_slice(&inv[r]);
        }
    } else {
        let a = block_of(&ia.a, &extra[3..]);
        let c = block_of(&ia.c, &extra[..3]);
        // B[r][s]: row r (angular), column s (linear).
        let b_cols = [ia.b.x_axis, ia.b.y_axis, ia.b.z_axis];
        let b = |r: usize, s: usize| b_cols[s].at(r);
        let a_inv = inverse3(&a, diag(&a));
        let k: Block3<L> = std::array::from_fn(|r| {
            std::array::from_fn(|s| {
                (0..3).fold(L::splat(0.0), |acc, j| acc + a_inv[r][j] * b(j, s))
            })
        });
        let schur: Block3<L> = std::array::from_fn(|r| {
            std::array::from_fn(|s| (0..3).fold(c[r][s], |acc, j| acc - b(j, r) * k[j][s]))
        });
        let s_inv = inverse3(&schur, diag(&c));
        // −Σ⁻¹·Kᵀ: rows linear, columns angular.
        let lin_ang: Block3<L> = std::array::from_fn(|r| {
            std::array::from_fn(|s| {
                (0..3).fold(L::splat(0.0), |acc, j| acc - s_inv[r][j] * k[s][j])
            })
        });
        for r in 0..3 {
            for s in 0..3 {
                out.d_inv[r][s] = s_inv[r][s];
                out.d_inv[r][3 + s] = lin_ang[r][s];
                out.d_inv[3 + s][r] = lin_ang[r][s];
            }
            // A'⁻¹ − K·(−Σ⁻¹·Kᵀ), upper triangle mirrored.
            for s in r..3 {
                let e = (0..3).fold(a_inv[r][s], |acc, j| acc - k[r][j] * lin_ang[j][s]);
                out.d_inv[3 + r][3 + s] = e;
                out.d_inv[3 + s][3 + r] = e;
            }
        }
    }
    out.u[..N].copy_from_slice(&u_vec);
}

/// `D⁻¹` of an undamped spherical (`free` false) or free joint whose child has no
/// children: `D` is then a block of the child's rigid inertia, constant in its frame,
/// so it is inverted once, when the group is built, by [`invert`] itself (which has
/// no fused operations, so every build of it gives these bits). A `D` that is not
/// positive definite gives NaN, which fails the step as inverting it there would.
pub(crate) fn leaf_d_inv(free: bool, inertia: &RigidInertia) -> [[f64; 6]; 6] {
    let ia = ArticulatedInertia::from(*inertia);
    let mut f = MultiScratch::<f64>::default();
    if free {
        invert::<f64, 6>(&ia, &[0.0; 6], [0.0; 6], &mut f);
    } else {
        invert::<f64, 3>(&ia, &[0.0; 3], [0.0; 3], &mut f);
    }
    f.d_inv
}

/// `x = D⁻¹·r`.
#[inline(always)]
fn solve<L: Lane, const N: usize>(f: &MultiScratch<L>, r: &[L; N]) -> [L; N] {
    std::array::from_fn(|j| (1..N).fold(f.d_inv[j][0] * r[0], |acc, k| acc + f.d_inv[j][k] * r[k]))
}

/// `Iᵃ = Iᴬ − U·D⁻¹·Uᵀ` and `pᵃ = pᴬ + Iᵃ·c + U·D⁻¹·u`, the articulated inertia and
/// bias force with the joint's freedoms removed, handed to the parent: returns
/// `Xᵀ·Iᵃ·X` and `Xᵀ·pᵃ`. `exact_d`: `D` is `Sᵀ·Iᴬ·S` with nothing added (no damping
/// term), and `Iᵃ` has exact zeros, kept out of the arithmetic: a free joint's
/// `U·D⁻¹·Uᵀ` is `Iᴬ` itself, so `Iᵃ = 0` and `pᵃ = S·τ`; a spherical joint's `Iᵃ` is
/// `[0, 0; 0, C − Bᵀ·A⁻¹·B]`.
#[inline(always)]
pub(crate) fn remove_freedoms<M: MulAdd, L: Lane, const N: usize>(
    exact_d: bool,
    x_up: &Transform<L>,
    ia: &ArticulatedInertia<L>,
    pa: Force<L>,
    c: Motion<L>,
    u: &[Force<L>; N],
    f: &MultiScratch<L>,
) -> (ArticulatedInertia<L>, Force<L>) {
    if N == 6 && exact_d {
        // u = τ − pᴬ, so pᵃ = pᴬ + u = τ, as a wrench.
        let tau = Force::new(
            V3::new(f.u[3], f.u[4], f.u[5]),
            V3::new(f.u[0], f.u[1], f.u[2]),
        ) + pa;
        return (
            ArticulatedInertia::default(),
            x_up.apply_transpose_force_m::<M>(tau),
        );
    }
    // Y = U·D⁻¹, column by column.
    let y: [Force<L>; N] = std::array::from_fn(|k| {
        (1..N).fold(u[0] * f.d_inv[0][k], |acc, j| {
            acc.axpy_m::<M>(u[j], f.d_inv[j][k])
        })
    });
    let (ia_to_parent, mut pa_a) = if N == 3 && exact_d {
        let mut c_a = ia.c;
        for k in 0..N {
            c_a = c_a.sub_outer2_m::<M>(y[k].lin, u[k].lin);
        }
        // Iᵃ·c = [0; Cᵃ·c_lin].
        let pa_a = Force::new(pa.ang, pa.lin + c_a.mul_vec_m::<M>(c.lin));
        (
            ArticulatedInertia::linear_congruence_to_parent_m::<M>(&c_a, x_up),
            pa_a,
        )
    } else {
        let mut ia_a = *ia;
        for k in 0..N {
            ia_a = ia_a.sub_outer2_m::<M>(y[k], u[k]);
        }
        (
            ia_a.congruence_to_parent_m::<M>(x_up),
            pa + ia_a.mul_motion_m::<M>(c),
        )
    };
    for k in 0..N {
        pa_a = pa_a.axpy_m::<M>(y[k], f.u[k]);
    }
    (ia_to_parent, x_up.apply_transpose_force_m::<M>(pa_a))
}

/// A multi-dof link whose joint applies no force, under the bias force `pᴬ` alone:
/// `u = −Sᵀ·pᴬ` into `f.u`, and returns `pᴬ + U·D⁻¹·u`, what it hands its parent
/// (in its own frame; `exact_d` as for [`remove_freedoms`], whose bias part this is).
#[inline(always)]
pub(crate) fn unit_bias<M: MulAdd, L: Lane, const N: usize>(
    exact_d: bool,
    ia: &ArticulatedInertia<L>,
    pa: Force<L>,
    f: &mut MultiScratch<L>,
) -> Force<L> {
    let s_pa = s_t_all::<L, N>(pa);
    for j in 0..N {
        f.u[j] = L::splat(0.0) - s_pa[j];
    }
    if N == 6 && exact_d {
        // U·D⁻¹ = S: the joint takes all of it.
        return Force::zero();
    }
    let u = u_cols::<L, N>(ia);
    let mut out = pa;
    for k in 0..N {
        let y_k = (1..N).fold(u[0] * f.d_inv[0][k], |acc, j| {
            acc.axpy_m::<M>(u[j], f.d_inv[j][k])
        });
        out = out.axpy_m::<M>(y_k, f.u[k]);
    }
    out
}

/// `q̈ = D⁻¹·(u − Uᵀ·a')` and `a = a' + S·q̈`.
/// `exact_d`: `D` is `Sᵀ·Iᴬ·S` with nothing added; a free joint's `U` and `D` are
/// then both `Iᴬ` (`S = 1`), so `D⁻¹·Uᵀ·a' = a'`: `q̈ = D⁻¹·u − a'` and `a = D⁻¹·u`,
/// without the product `Uᵀ·a'`.
#[inline(always)]
pub(crate) fn accelerate<L: Lane, const N: usize>(
    exact_d: bool,
    a: Motion<L>,
    u: &[Force<L>; N],
    f: &MultiScratch<L>,
) -> ([L; 6], Motion<L>) {
    if N == 6 && exact_d {
        let u_vec: [L; N] = std::array::from_fn(|j| f.u[j]);
        let mut x = [L::default(); 6];
        x.copy_from_slice(&solve::<L, N>(f, &u_vec));
        // a' in the joint's coordinates, linear first.
        let a_j = [a.lin.x, a.lin.y, a.lin.z, a.ang.x, a.ang.y, a.ang.z];
        return (
            std::array::from_fn(|j| x[j] - a_j[j]),
            joint_motion::<L, true>(&x),
        );
    }
    let r: [L; N] = std::array::from_fn(|j| f.u[j] - a.dot(u[j]));
    let qdd = solve::<L, N>(f, &r);
    let mut x = [L::default(); 6];
    x[..N].copy_from_slice(&qdd);
    let a = a + if N == 6 {
        joint_motion::<L, true>(&x)
    } else {
        joint_motion::<L, false>(&x)
    };
    (x, a)
}

#[cfg(test)]
mod tests {
    use super::leaf_d_inv;
    use crate::spatial::{ArticulatedInertia, RigidInertia};
    use glam::{DMat3, DVec3};

    fn body(mass: f64) -> RigidInertia {
        let i_com = DMat3::from_cols(
            DVec3::new(0.04, 0.003, -0.002),
            DVec3::new(0.003, 0.05, 0.001),
            DVec3::new(-0.002, 0.001, 0.03),
        );
        RigidInertia::from_com(mass, DVec3::new(0.1, -0.2, 0.05), i_com * mass)
    }

    /// A leaf's prepared `D⁻¹` times its `D` (the rigid inertia in the joint's
    /// coordinates: linear first for a free joint, the angular block for a ball).
    #[test]
    fn a_leafs_prepared_d_inverse_inverts_its_rigid_inertia() {
        let dense = ArticulatedInertia::from(body(1.7)).to_dense(); // angular first
                                                                    // Joint coordinate j of a free joint is row (j + 3) % 6 of the dense matrix.
        let free_d = |r: usize, c: usize| dense[(r + 3) % 6][(c + 3) % 6];
        for (free, n) in [(true, 6), (false, 3)] {
            let d_inv = leaf_d_inv(free, &body(1.7));
            let d = |r: usize, c: usize| if free { free_d(r, c) } else { dense[r][c] };
            for r in 0..n {
                for c in 0..n {
                    let p: f64 = (0..n).map(|k| d_inv[r][k] * d(k, c)).sum();
                    let want = if r == c { 1.0 } else { 0.0 };
                    // Entries of D from 1e-3 to 2, of D⁻¹ up to ~1e3: products of O(1)
                    // summed six at a time, a few hundred ulp of 1.
                    assert!((p - want).abs() < 1e-12, "free={free} ({r},{c}): {p}");
                }
            }
        }
    }

    /// A massless leaf has no `D⁻¹`: NaN, which fails the step naming its link.
    #[test]
    fn a_massless_leaf_has_no_d_inverse() {
        let massless = RigidInertia::from_com(0.0, DVec3::ZERO, DMat3::ZERO);
        for free in [true, false] {
            assert!(leaf_d_inv(free, &massless)[0][0].is_nan(), "free={free}");
        }
    }
}
