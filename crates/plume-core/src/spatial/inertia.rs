//! Rigid-body and articulated-body inertias.

use super::fma::{axpy, cross, cross_add, mat_vec, MulAdd, Separate};
use super::{Force, Lane, Motion, Sym3, Transform, M3, V3};
use glam::{DMat3, DVec3};

/// The spatial inertia of one rigid body about a frame's origin:
/// `[[Ī_O, [h]×], [[h]×ᵀ, m·1]]` with `h = m·c`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RigidInertia<L = f64> {
    /// Mass m.
    pub mass: L,
    /// First mass moment `h = m·c` (c: centre of mass in this frame).
    pub h: V3<L>,
    /// Rotational inertia about the frame origin, `Ī_O = I_c + m ([c]×[c]×ᵀ)`.
    pub i_o: Sym3<L>,
}

impl RigidInertia {
    /// From mass, centre of mass `com` and rotational inertia `i_com` about the com,
    /// all in this frame (parallel-axis theorem).
    pub fn from_com(mass: f64, com: DVec3, i_com: DMat3) -> Self {
        let cx = super::skew(com);
        Self {
            mass,
            h: (com * mass).into(),
            i_o: Sym3::from_mat(&(i_com + cx * cx.transpose() * mass)),
        }
    }

    /// `I·v`: the momentum of the body moving with `v`.
    #[inline]
    pub fn mul_motion(&self, v: Motion) -> Force {
        self.mul_motion_m::<Separate>(v)
    }
}

impl<L: Lane> RigidInertia<L> {
    /// `I·v` with the multiply-adds of `M`, each cross product fused into the sum it
    /// ends in.
    #[inline(always)]
    pub(crate) fn mul_motion_m<M: MulAdd>(&self, v: Motion<L>) -> Force<L> {
        Force {
            ang: cross_add::<M, L>(self.h, v.lin, self.i_o.mul_vec_m::<M>(v.ang)),
            // −h × ω = ω × h
            lin: cross_add::<M, L>(v.ang, self.h, v.lin * self.mass),
        }
    }
}

/// A symmetric 6×6 inertia (rigid or articulated) as three 3×3 blocks
/// `[[A, B], [Bᵀ, C]]` with A and C symmetric.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ArticulatedInertia<L = f64> {
    /// Angular–angular block.
    pub a: Sym3<L>,
    /// Angular–linear block.
    pub b: M3<L>,
    /// Linear–linear block.
    pub c: Sym3<L>,
}

impl<L: Lane> From<RigidInertia<L>> for ArticulatedInertia<L> {
    #[inline(always)]
    fn from(i: RigidInertia<L>) -> Self {
        let (h, o) = (i.h, L::splat(0.0));
        Self {
            a: i.i_o,
            // [h]×
            b: M3::from_cols(
                V3::new(o, h.z, -h.y),
                V3::new(-h.z, o, h.x),
                V3::new(h.y, -h.x, o),
            ),
            c: Sym3::scalar(i.mass),
        }
    }
}

impl ArticulatedInertia {
    /// As a dense 6×6 matrix, row-major (for tests and diagnostics).
    pub fn to_dense(&self) -> [[f64; 6]; 6] {
        let (a, b, c) = (self.a.to_mat(), DMat3::from(self.b), self.c.to_mat());
        let mut m = [[0.0; 6]; 6];
        for r in 0..3 {
            for k in 0..3 {
                m[r][k] = a.col(k)[r];
                m[r][k + 3] = b.col(k)[r];
                m[r + 3][k] = b.col(r)[k];
                m[r + 3][k + 3] = c.col(k)[r];
            }
        }
        m
    }

    /// `I·v`.
    #[inline]
    pub fn mul_motion(&self, v: Motion) -> Force {
        self.mul_motion_m::<Separate>(v)
    }

    /// `self − U·Uᵀ / d` for the force-like column `u = I·S` (a rank-one downdate that
    /// removes the joint's degree of freedom from the articulated inertia).
    #[inline]
    pub fn sub_rank_one(&self, u: Force, d_inv: f64) -> Self {
        self.sub_rank_one_m::<Separate>(u, d_inv)
    }

    /// `Xᵀ · I · X`: this inertia, given in frame B, expressed in frame A for the
    /// transform `x` from A to B. Rotate first (`Eᵀ·block·E`), then shift the origin by
    /// `r`: `A' = A − N − Nᵀ − [r]× C [r]×`, `B' = B + [r]× C`, `C' = C` with
    /// `N = B [r]×`. Products with `[r]×` are written as cross products.
    #[inline]
    pub fn congruence_to_parent(&self, x: &Transform) -> Self {
        self.congruence_to_parent_m::<Separate>(x)
    }
}

impl<L: Lane> ArticulatedInertia<L> {
    /// `I·v` with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn mul_motion_m<M: MulAdd>(&self, v: Motion<L>) -> Force<L> {
        let b = &self.b;
        let bt = |w: V3<L>| {
            V3::new(
                super::fma::dot::<M, L>(b.x_axis, w),
                super::fma::dot::<M, L>(b.y_axis, w),
                super::fma::dot::<M, L>(b.z_axis, w),
            )
        };
        Force {
            ang: self.a.mul_vec_m::<M>(v.ang)
                + mat_vec::<M, L>(b.x_axis, b.y_axis, b.z_axis, v.lin),
            lin: bt(v.ang) + self.c.mul_vec_m::<M>(v.lin),
        }
    }

    /// `self = I` for a rigid inertia, field by field: built whole and assigned, the
    /// value went through a stack temporary and a `memcpy` in the passes.
    #[inline(always)]
    pub(crate) fn set_rigid(&mut self, i: &RigidInertia<L>) {
        let (h, o) = (i.h, L::splat(0.0));
        self.a = i.i_o;
        // [h]×
        self.b.x_axis = V3::new(o, h.z, -h.y);
        self.b.y_axis = V3::new(-h.z, o, h.x);
        self.b.z_axis = V3::new(h.y, -h.x, o);
        self.c = Sym3::scalar(i.mass);
    }

    /// `self += other`.
    #[inline(always)]
    pub fn add_assign(&mut self, other: &Self) {
        self.a += other.a;
        self.b = self.b + other.b;
        self.c += other.c;
    }

    /// `self + I` for a rigid inertia `I = [[Ī_O, [h]×], [[h]×ᵀ, m·1]]`, adding only its
    /// 15 entries that are not structurally zero (`ArticulatedInertia::from(I)` plus
    /// `self` but for the sign of an exact zero).
    #[inline(always)]
    pub(crate) fn plus_rigid(mut self, i: &RigidInertia<L>) -> Self {
        self.a += i.i_o;
        let h = i.h;
        // [h]× by columns: (0, h.z, −h.y), (−h.z, 0, h.x), (h.y, −h.x, 0).
        self.b.x_axis.y += h.z;
        self.b.x_axis.z -= h.y;
        self.b.y_axis.x -= h.z;
        self.b.y_axis.z += h.x;
        self.b.z_axis.x += h.y;
        self.b.z_axis.y -= h.x;
        self.c.xx += i.mass;
        self.c.yy += i.mass;
        self.c.zz += i.mass;
        self
    }

    /// [`ArticulatedInertia::sub_rank_one`] with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn sub_rank_one_m<M: MulAdd>(&self, u: Force<L>, d_inv: L) -> Self {
        self.sub_outer2_m::<M>(u * d_inv, u)
    }

    /// `self − y·uᵀ` for force-like columns whose sum of such terms is symmetric
    /// (`Y·Uᵀ = U·D⁻¹·Uᵀ` of a multi-dof joint), with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn sub_outer2_m<M: MulAdd>(&self, y: Force<L>, u: Force<L>) -> Self {
        let ya = -y.ang;
        let b = &self.b;
        Self {
            a: self.a.sub_outer2_m::<M>(y.ang, u.ang),
            b: M3::from_cols(
                axpy::<M, L>(ya, u.lin.x, b.x_axis),
                axpy::<M, L>(ya, u.lin.y, b.y_axis),
                axpy::<M, L>(ya, u.lin.z, b.z_axis),
            ),
            c: self.c.sub_outer2_m::<M>(y.lin, u.lin),
        }
    }

    /// [`ArticulatedInertia::congruence_to_parent`] with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn congruence_to_parent_m<M: MulAdd>(&self, x: &Transform<L>) -> Self {
        let e = &x.e;
        let a1 = self.a.rotate_t_m::<M>(e);
        // Eᵀ·(B·E), column by column.
        let be = |v: V3<L>| mat_vec::<M, L>(self.b.x_axis, self.b.y_axis, self.b.z_axis, v);
        let et = |v: V3<L>| super::fma::mat_t_vec::<M, L>(e.x_axis, e.y_axis, e.z_axis, v);
        let b1 = M3::from_cols(et(be(e.x_axis)), et(be(e.y_axis)), et(be(e.z_axis)));
        let c1 = self.c.rotate_t_m::<M>(e);
        Self::shifted::<M>(a1, b1, c1, x.r)
    }

    /// [`Self::congruence_to_parent_m`] for a transform whose rotation is `E = Rz(q)ᵀ`
    /// (precondition, not checked: a +z revolute joint whose parent frame is aligned
    /// with its own at `q = 0`): `Eᵀ·S·E = Rz·S·Rzᵀ` only mixes the x and y rows and
    /// columns, a third of the work of a general rotation.
    #[inline(always)]
    pub(crate) fn congruence_rz_to_parent_m<M: MulAdd>(&self, x: &Transform<L>) -> Self {
        let (c, s) = (x.e.x_axis.x, x.e.y_axis.x);
        let f = M::mul_add;
        // Rz·v, then the columns of (Rz·B)·Rzᵀ.
        let rz = |v: V3<L>| V3::new(f(c, v.x, -(s * v.y)), f(s, v.x, c * v.y), v.z);
        let (t0, t1, t2) = (rz(self.b.x_axis), rz(self.b.y_axis), rz(self.b.z_axis));
        let b1 = M3::from_cols(
            axpy::<M, L>(t0, c, -(t1 * s)),
            axpy::<M, L>(t0, s, t1 * c),
            t2,
        );
        let (a1, c1) = (self.a.rotate_rz_m::<M>(c, s), self.c.rotate_rz_m::<M>(c, s));
        Self::shifted::<M>(a1, b1, c1, x.r)
    }

    /// The origin shift of the congruence, for blocks already rotated into the
    /// parent's axes: with `K = [r]×`, `B' = B₁ + K·C₁` and
    /// `A' = A₁ − B₁K − (B₁K)ᵀ − K·C₁·K = A₁ − (B₁K)ᵀ − B'K` (as `B₁K + K·C₁·K = B'K`),
    /// so that `K·C₁` is never formed on its own: 42 multiply-adds.
    #[inline(always)]
    pub(crate) fn shifted<M: MulAdd>(a1: Sym3<L>, b1: M3<L>, c1: Sym3<L>, r: V3<L>) -> Self {
        // B' column by column: r × c₁ⱼ + b₁ⱼ.
        let b = M3::from_cols(
            cross_add::<M, L>(r, c1.col_x(), b1.x_axis),
            cross_add::<M, L>(r, c1.col_y(), b1.y_axis),
            cross_add::<M, L>(r, c1.col_z(), b1.z_axis),
        );
        let sub = |t: L, x: V3<L>, j: usize| sub_row_times_cross::<M, L>(t, x, r, j);
        // A'ᵢⱼ = A₁ᵢⱼ − (B₁K)ⱼᵢ − (B'K)ᵢⱼ; B₁ is ready before B'.
        let entry = |t: L, i: usize, j: usize| sub(sub(t, b1.row(j), i), b.row(i), j);
        let a = Sym3 {
            xx: entry(a1.xx, 0, 0),
            yy: entry(a1.yy, 1, 1),
            zz: entry(a1.zz, 2, 2),
            xy: entry(a1.xy, 0, 1),
            xz: entry(a1.xz, 0, 2),
            yz: entry(a1.yz, 1, 2),
        };
        Self { a, b, c: c1 }
    }

    /// [`Self::congruence_to_parent_m`] of `[0, 0; 0, C]`, an inertia with only its
    /// linear block (what a spherical joint leaves of its child, `C − Bᵀ·A⁻¹·B`):
    /// `C₁ = Eᵀ·C·E`, `B' = K·C₁`, `A' = −B'K`, the general congruence without the
    /// products of its zero blocks (which floating point cannot drop by itself).
    #[inline(always)]
    pub(crate) fn linear_congruence_to_parent_m<M: MulAdd>(c: &Sym3<L>, x: &Transform<L>) -> Self {
        let (c1, r) = (c.rotate_t_m::<M>(&x.e), x.r);
        let b = M3::from_cols(
            cross::<M, L>(r, c1.col_x()),
            cross::<M, L>(r, c1.col_y()),
            cross::<M, L>(r, c1.col_z()),
        );
        let entry = |i: usize, j: usize| sub_row_times_cross::<M, L>(L::splat(0.0), b.row(i), r, j);
        let a = Sym3 {
            xx: entry(0, 0),
            yy: entry(1, 1),
            zz: entry(2, 2),
            xy: entry(0, 1),
            xz: entry(0, 2),
            yz: entry(1, 2),
        };
        Self { a, b, c: c1 }
    }
}

/// `t − (X·K)ᵢⱼ` for row `x` of `X` and `K = [r]×`: the row dotted with `r × êⱼ`.
#[inline(always)]
fn sub_row_times_cross<M: MulAdd, L: Lane>(t: L, x: V3<L>, r: V3<L>, j: usize) -> L {
    let f = M::mul_add;
    match j {
        0 => f(x.z, r.y, f(-x.y, r.z, t)),
        1 => f(x.x, r.z, f(-x.z, r.x, t)),
        _ => f(x.y, r.x, f(-x.x, r.y, t)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::dense;
    use crate::spatial::fma::Fused;

    fn assert_close(got: &[[f64; 6]; 6], want: &[[f64; 6]; 6], tol: f64, what: &str) {
        for r in 0..6 {
            for c in 0..6 {
                assert!(
                    (got[r][c] - want[r][c]).abs() < tol,
                    "{what} ({r},{c}): {} vs {}",
                    got[r][c],
                    want[r][c]
                );
            }
        }
    }

    fn v(x: f64, y: f64, z: f64) -> V3 {
        V3::new(x, y, z)
    }

    /// The transform into a frame with pose `rotation`, `translation` (glam inputs).
    fn pose(rotation: DMat3, translation: V3) -> Transform {
        Transform::from_pose(rotation, translation.into())
    }

    fn body(mass: f64, com: DVec3, diag: [f64; 3], off: [f64; 3]) -> RigidInertia {
        let [xx, yy, zz] = diag;
        let [xy, xz, yz] = off;
        RigidInertia::from_com(
            mass,
            com,
            DMat3::from_cols(
                DVec3::new(xx, xy, xz),
                DVec3::new(xy, yy, yz),
                DVec3::new(xz, yz, zz),
            ),
        )
    }

    fn max_diff(a: V3, b: V3) -> f64 {
        DVec3::from(a - b).abs().max_element()
    }

    #[test]
    fn projected_revolute_matches_the_general_downdate_and_congruence() {
        projected_revolute_case::<Separate>();
        projected_revolute_case::<Fused>();
    }

    fn projected_revolute_case<M: MulAdd>() {
        let body = body(
            1.7,
            DVec3::new(-0.2, 0.4, 0.3),
            [0.5, 0.35, 0.25],
            [0.02, -0.01, 0.04],
        );
        // A non-rigid articulated inertia: a rigid one plus a downdate from a child.
        let ia = ArticulatedInertia::from(body)
            .sub_rank_one(Force::new(v(0.1, -0.2, 0.15), v(0.3, 0.1, -0.2)), 0.9);
        let u = Force::new(ia.a.col_z(), ia.b.row(2));
        let d_inv = 1.0 / ia.a.zz;
        let general = ia.sub_rank_one(u, d_inv);
        let projected = ia.project_revolute_z::<M>(u, d_inv);
        let (g, p) = (general.to_dense(), projected.expanded().to_dense());
        // The general downdate leaves rounding noise where the projection has exact
        // zeros: O(1) entries, a few ulp.
        assert_close(&g, &p, 1e-15, "downdate");
        let x = pose(
            (DMat3::from_rotation_z(-0.7) * DMat3::from_rotation_y(0.9)).transpose(),
            v(0.3, -0.6, 0.45),
        );
        let want = dense::congruence(&dense::motion_transform(&x), &g);
        let got = projected.congruence_to_parent::<M>(&x).to_dense();
        // As for the general congruence: a few ulp of O(1) entries.
        assert_close(&got, &want, 1e-14, "projected");
        let rz = pose(DMat3::from_rotation_z(1.3), x.r);
        let want_rz = dense::congruence(&dense::motion_transform(&rz), &g);
        let got_rz = projected.congruence_rz_to_parent::<M>(&rz).to_dense();
        assert_close(&got_rz, &want_rz, 1e-14, "rz");
        let m = Motion::new(v(0.3, -1.1, 0.0), v(-0.4, 0.8, 0.0));
        let (fg, fp) = (general.mul_motion(m), projected.mul_motion_xy::<M>(m));
        assert!(max_diff(fg.ang, fp.ang) < 1e-15, "{fg:?} vs {fp:?}");
        assert!(max_diff(fg.lin, fp.lin) < 1e-15, "{fg:?} vs {fp:?}");
    }

    #[test]
    fn congruence_matches_dense_algebra() {
        congruence_case::<Separate>();
        congruence_case::<Fused>();
    }

    fn congruence_case<M: MulAdd>() {
        let body = body(
            2.5,
            DVec3::new(0.3, -0.2, 0.7),
            [0.4, 0.3, 0.2],
            [0.01, -0.02, 0.03],
        );
        let ia = ArticulatedInertia::from(body)
            .sub_rank_one(Force::new(v(0.1, 0.2, 0.3), v(-0.3, 0.1, 0.05)), 0.7);
        let x = pose(
            (DMat3::from_rotation_z(0.4) * DMat3::from_rotation_x(1.2)).transpose(),
            v(0.5, -1.0, 0.25),
        );
        let want = dense::congruence(&dense::motion_transform(&x), &ia.to_dense());
        // O(1) entries through ~10 products: 1e-14 is a few ulp.
        let got = ia.congruence_to_parent_m::<M>(&x).to_dense();
        assert_close(&got, &want, 1e-14, "general");
        // Only the linear block (what a spherical joint hands on): the same result
        // as the dense congruence of [0, 0; 0, C], to the same few ulp.
        let linear = ArticulatedInertia {
            a: Sym3::zero(),
            b: M3::from_cols(V3::zero(), V3::zero(), V3::zero()),
            c: ia.c,
        };
        let want_lin = dense::congruence(&dense::motion_transform(&x), &linear.to_dense());
        let got_lin = ArticulatedInertia::linear_congruence_to_parent_m::<M>(&ia.c, &x).to_dense();
        assert_close(&got_lin, &want_lin, 1e-14, "linear");
        let rz = pose(DMat3::from_rotation_z(0.9), x.r);
        let want_rz = dense::congruence(&dense::motion_transform(&rz), &ia.to_dense());
        let got_rz = ia.congruence_rz_to_parent_m::<M>(&rz).to_dense();
        assert_close(&got_rz, &want_rz, 1e-14, "rz");
        // I·m against the dense product: a few ulp of O(1) entries.
        let m = Motion::new(v(0.3, -1.1, 0.4), v(-0.4, 0.8, 0.2));
        let f = ia.mul_motion_m::<M>(m);
        let dense_f = dense::mul_vec(&ia.to_dense(), &[0.3, -1.1, 0.4, -0.4, 0.8, 0.2]);
        let got_f = [f.ang.x, f.ang.y, f.ang.z, f.lin.x, f.lin.y, f.lin.z];
        for (a, b) in got_f.iter().zip(dense_f) {
            assert!((a - b).abs() < 1e-15, "{got_f:?} vs {dense_f:?}");
        }
    }
}
