//! Rigid-body and articulated-body inertias.

use super::fma::{axpy, cross_add, dot, MulAdd, Separate};
use super::{skew, Force, Motion, Sym3, Transform};
use glam::{DMat3, DVec3};

/// The spatial inertia of one rigid body about a frame's origin:
/// `[[Ī_O, [h]×], [[h]×ᵀ, m·1]]` with `h = m·c`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidInertia {
    /// Mass m.
    pub mass: f64,
    /// First mass moment `h = m·c` (c: centre of mass in this frame).
    pub h: DVec3,
    /// Rotational inertia about the frame origin, `Ī_O = I_c + m ([c]×[c]×ᵀ)`.
    pub i_o: Sym3,
}

impl RigidInertia {
    /// From mass, centre of mass `com` and rotational inertia `i_com` about the com,
    /// all in this frame (parallel-axis theorem).
    pub fn from_com(mass: f64, com: DVec3, i_com: DMat3) -> Self {
        let cx = skew(com);
        Self {
            mass,
            h: com * mass,
            i_o: Sym3::from_mat(&(i_com + cx * cx.transpose() * mass)),
        }
    }

    /// `I·v`: the momentum of the body moving with `v`.
    #[inline]
    pub fn mul_motion(&self, v: Motion) -> Force {
        Force {
            ang: self.i_o.mul_vec(v.ang) + self.h.cross(v.lin),
            lin: v.lin * self.mass - self.h.cross(v.ang),
        }
    }

    /// [`Self::mul_motion`] with the multiply-adds of `M`, each cross product fused
    /// into the sum it ends in.
    #[inline(always)]
    pub(crate) fn mul_motion_m<M: MulAdd>(&self, v: Motion) -> Force {
        Force {
            ang: cross_add::<M>(self.h, v.lin, self.i_o.mul_vec_m::<M>(v.ang)),
            // −h × ω = ω × h
            lin: cross_add::<M>(v.ang, self.h, v.lin * self.mass),
        }
    }
}

/// A symmetric 6×6 inertia (rigid or articulated) as three 3×3 blocks
/// `[[A, B], [Bᵀ, C]]` with A and C symmetric.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ArticulatedInertia {
    /// Angular–angular block.
    pub a: Sym3,
    /// Angular–linear block.
    pub b: DMat3,
    /// Linear–linear block.
    pub c: Sym3,
}

impl From<RigidInertia> for ArticulatedInertia {
    #[inline]
    fn from(i: RigidInertia) -> Self {
        Self {
            a: i.i_o,
            b: skew(i.h),
            c: Sym3::scalar(i.mass),
        }
    }
}

impl ArticulatedInertia {
    /// The zero inertia.
    pub const ZERO: Self = Self {
        a: Sym3::ZERO,
        b: DMat3::ZERO,
        c: Sym3::ZERO,
    };

    /// As a dense 6×6 matrix, row-major (for tests and diagnostics).
    pub fn to_dense(&self) -> [[f64; 6]; 6] {
        let (a, b, c) = (self.a.to_mat(), self.b, self.c.to_mat());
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
        Force {
            ang: self.a.mul_vec(v.ang) + self.b * v.lin,
            lin: self.b.transpose() * v.ang + self.c.mul_vec(v.lin),
        }
    }

    /// `self += other`.
    #[inline]
    pub fn add_assign(&mut self, other: &Self) {
        self.a += other.a;
        self.b += other.b;
        self.c += other.c;
    }

    /// `self + I` for a rigid inertia `I = [[Ī_O, [h]×], [[h]×ᵀ, m·1]]`, adding only its
    /// 15 entries that are not structurally zero (`ArticulatedInertia::from(I)` plus
    /// `self` but for the sign of an exact zero).
    #[inline(always)]
    pub(crate) fn plus_rigid(mut self, i: &RigidInertia) -> Self {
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

    /// `self − U·Uᵀ / d` for the force-like column `u = I·S` (a rank-one downdate that
    /// removes the joint's degree of freedom from the articulated inertia).
    #[inline]
    pub fn sub_rank_one(&self, u: Force, d_inv: f64) -> Self {
        let ua = u.ang * d_inv;
        Self {
            a: self.a.sub_outer(u.ang, d_inv),
            b: self.b - DMat3::from_cols(ua * u.lin.x, ua * u.lin.y, ua * u.lin.z),
            c: self.c.sub_outer(u.lin, d_inv),
        }
    }

    /// `Iᴬ − U·Uᵀ/D` for a +z revolute joint with `D = Sᵀ·Iᴬ·S` exactly (no armature
    /// or implicit joint terms), `U = Iᴬ·S` the angular-z column: the projected
    /// inertia `Iᵃ`, kept with its known zeros.
    ///
    /// `Iᵃ·S = U − U·(D/D) = 0`, so the angular-z row and column of `Iᵃ` vanish: A keeps
    /// only its x–y block and B only its x and y rows. Dropping them is exact (computing
    /// them would give rounding noise around zero) and leaves 15 entries of 21, which
    /// [`ProjectedRevolute::congruence_to_parent`] carries to the parent for less.
    #[inline(always)]
    pub(crate) fn project_revolute_z<M: MulAdd>(&self, u: Force, d_inv: f64) -> ProjectedRevolute {
        let (a, b) = (&self.a, &self.b);
        let ua = u.ang * d_inv;
        let ul = u.lin * d_inv;
        let c = &self.c;
        // Row i of B is (b.x_axis[i], b.y_axis[i], b.z_axis[i]).
        ProjectedRevolute {
            xx: M::mul_add(-ua.x, u.ang.x, a.xx),
            xy: M::mul_add(-ua.x, u.ang.y, a.xy),
            yy: M::mul_add(-ua.y, u.ang.y, a.yy),
            b0: axpy::<M>(u.lin, -ua.x, DVec3::new(b.x_axis.x, b.y_axis.x, b.z_axis.x)),
            b1: axpy::<M>(u.lin, -ua.y, DVec3::new(b.x_axis.y, b.y_axis.y, b.z_axis.y)),
            c: Sym3 {
                xx: M::mul_add(-ul.x, u.lin.x, c.xx),
                yy: M::mul_add(-ul.y, u.lin.y, c.yy),
                zz: M::mul_add(-ul.z, u.lin.z, c.zz),
                xy: M::mul_add(-ul.x, u.lin.y, c.xy),
                xz: M::mul_add(-ul.x, u.lin.z, c.xz),
                yz: M::mul_add(-ul.y, u.lin.z, c.yz),
            },
        }
    }

    /// `Xᵀ · I · X`: this inertia, given in frame B, expressed in frame A for the
    /// transform `x` from A to B. Rotate first (`Eᵀ·block·E`), then shift the origin by
    /// `r`: `A' = A − N − Nᵀ − [r]× C [r]×`, `B' = B + [r]× C`, `C' = C` with
    /// `N = B [r]×`. Products with `[r]×` are written as cross products.
    #[inline(always)]
    pub fn congruence_to_parent(&self, x: &Transform) -> Self {
        self.congruence_to_parent_m::<Separate>(x)
    }

    /// [`Self::congruence_to_parent`] with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn congruence_to_parent_m<M: MulAdd>(&self, x: &Transform) -> Self {
        let e = &x.e;
        let a1 = self.a.rotate_t_m::<M>(e);
        let b1 = e.transpose() * (self.b * *e);
        let c1 = self.c.rotate_t_m::<M>(e);
        Self::shifted::<M>(a1, b1, c1, x.r)
    }

    /// [`Self::congruence_to_parent`] for a transform whose rotation is `E = Rz(q)ᵀ`
    /// (a +z revolute joint whose parent frame is aligned with its own at `q = 0`):
    /// `Eᵀ·S·E = Rz·S·Rzᵀ` only mixes the x and y rows and columns, a third of the
    /// work of a general rotation.
    #[inline(always)]
    pub fn congruence_rz_to_parent(&self, x: &Transform) -> Self {
        let (c, s) = (x.e.x_axis.x, x.e.y_axis.x);
        let rz = |v: DVec3| DVec3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z);
        let (t0, t1, t2) = (rz(self.b.x_axis), rz(self.b.y_axis), rz(self.b.z_axis));
        let b1 = DMat3::from_cols(t0 * c - t1 * s, t0 * s + t1 * c, t2);
        Self::shifted::<Separate>(self.a.rotate_rz(c, s), b1, self.c.rotate_rz(c, s), x.r)
    }

    /// The origin shift of the congruence, for blocks already rotated into the
    /// parent's axes: with `K = [r]×`, `B' = B₁ + K·C₁` and
    /// `A' = A₁ − B₁K − (B₁K)ᵀ − K·C₁·K = A₁ − (B₁K)ᵀ − B'K` (as `B₁K + K·C₁·K = B'K`),
    /// so that `K·C₁` is never formed on its own: 42 multiply-adds.
    #[inline(always)]
    pub(crate) fn shifted<M: MulAdd>(a1: Sym3, b1: DMat3, c1: Sym3, r: DVec3) -> Self {
        // B' column by column: r × c₁ⱼ + b₁ⱼ.
        let b = DMat3::from_cols(
            cross_add::<M>(r, c1.col_x(), b1.x_axis),
            cross_add::<M>(r, c1.col_y(), b1.y_axis),
            cross_add::<M>(r, c1.col_z(), b1.z_axis),
        );
        let row = |m: &DMat3, i: usize| DVec3::new(m.x_axis[i], m.y_axis[i], m.z_axis[i]);
        // t − (X K)ᵢⱼ for row i of X: the row dotted with r × êⱼ.
        let f = M::mul_add;
        let sub = |t: f64, x: DVec3, j: usize| match j {
            0 => f(x.z, r.y, f(-x.y, r.z, t)),
            1 => f(x.x, r.z, f(-x.z, r.x, t)),
            _ => f(x.y, r.x, f(-x.x, r.y, t)),
        };
        // A'ᵢⱼ = A₁ᵢⱼ − (B₁K)ⱼᵢ − (B'K)ᵢⱼ; B₁ is ready before B'.
        let entry = |t: f64, i: usize, j: usize| sub(sub(t, row(&b1, j), i), row(&b, i), j);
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
}

/// The projected inertia `Iᵃ = Iᴬ − U·Uᵀ/D` of a +z revolute joint (see
/// [`ArticulatedInertia::project_revolute_z`]): `[[A, B], [Bᵀ, C]]` with A's only
/// non-zero entries in its x–y block and B's only non-zero rows x and y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ProjectedRevolute {
    /// A's entry (0, 0).
    pub xx: f64,
    /// A's entries (0, 1) and (1, 0).
    pub xy: f64,
    /// A's entry (1, 1).
    pub yy: f64,
    /// Row 0 of B.
    pub b0: DVec3,
    /// Row 1 of B.
    pub b1: DVec3,
    /// The linear block C (full).
    pub c: Sym3,
}

impl ProjectedRevolute {
    /// As a general articulated inertia (the zeros written out), for tests.
    #[cfg(test)]
    pub fn expanded(&self) -> ArticulatedInertia {
        let row = |i: usize| match i {
            0 => self.b0,
            1 => self.b1,
            _ => DVec3::ZERO,
        };
        ArticulatedInertia {
            a: Sym3 {
                xx: self.xx,
                xy: self.xy,
                yy: self.yy,
                ..Sym3::ZERO
            },
            b: DMat3::from_cols(
                DVec3::new(row(0).x, row(1).x, 0.0),
                DVec3::new(row(0).y, row(1).y, 0.0),
                DVec3::new(row(0).z, row(1).z, 0.0),
            ),
            c: self.c,
        }
    }

    /// `Iᵃ·m` for a motion whose z components are zero (the velocity product
    /// `c = v ×m S q̇` of a +z revolute joint).
    #[inline(always)]
    pub fn mul_motion_xy<M: MulAdd>(&self, m: Motion) -> Force {
        let (w, v) = (m.ang, m.lin);
        let c = &self.c;
        let f = M::mul_add;
        Force {
            ang: DVec3::new(
                f(
                    self.b0.y,
                    v.y,
                    f(self.b0.x, v.x, f(self.xy, w.y, self.xx * w.x)),
                ),
                f(
                    self.b1.y,
                    v.y,
                    f(self.b1.x, v.x, f(self.yy, w.y, self.xy * w.x)),
                ),
                0.0,
            ),
            lin: axpy::<M>(
                self.b1,
                w.y,
                axpy::<M>(
                    self.b0,
                    w.x,
                    DVec3::new(
                        f(c.xy, v.y, c.xx * v.x),
                        f(c.yy, v.y, c.xy * v.x),
                        f(c.yz, v.y, c.xz * v.x),
                    ),
                ),
            ),
        }
    }

    /// `Xᵀ · Iᵃ · X` (as [`ArticulatedInertia::congruence_to_parent`]), using the
    /// zeros: with `rᵢ` row i of E, `Eᵀ·A·E = Σ Aᵢⱼ rᵢ rⱼᵀ` over i, j ∈ {x, y} and
    /// `Eᵀ·B·E = Σ rᵢ (Eᵀ bᵢ)ᵀ` over the two non-zero rows `bᵢ` of B.
    #[inline(always)]
    pub fn congruence_to_parent<M: MulAdd>(&self, x: &Transform) -> ArticulatedInertia {
        let e = &x.e;
        let (a1, b1) = self.rotate_ab::<M>(e);
        ArticulatedInertia::shifted::<M>(a1, b1, self.c.rotate_t_m::<M>(e), x.r)
    }

    /// [`Self::congruence_to_parent`] for `E = Rz(q)ᵀ` (see
    /// [`ArticulatedInertia::congruence_rz_to_parent`]): the rotated A keeps its
    /// x–y block and B its x and y rows.
    #[inline(always)]
    pub fn congruence_rz_to_parent<M: MulAdd>(&self, x: &Transform) -> ArticulatedInertia {
        let (c, s) = (x.e.x_axis.x, x.e.y_axis.x);
        // E written out with its zeros, so they fold away.
        let e = DMat3::from_cols(DVec3::new(c, -s, 0.0), DVec3::new(s, c, 0.0), DVec3::Z);
        let (a1, b1) = self.rotate_ab::<M>(&e);
        ArticulatedInertia::shifted::<M>(a1, b1, self.c.rotate_rz_m::<M>(c, s), x.r)
    }

    /// `Eᵀ·A·E` and `Eᵀ·B·E` from the non-zero parts of A and B.
    #[inline(always)]
    fn rotate_ab<M: MulAdd>(&self, e: &DMat3) -> (Sym3, DMat3) {
        let r0 = DVec3::new(e.x_axis.x, e.y_axis.x, e.z_axis.x);
        let r1 = DVec3::new(e.x_axis.y, e.y_axis.y, e.z_axis.y);
        let w0 = axpy::<M>(r1, self.xy, r0 * self.xx);
        let w1 = axpy::<M>(r1, self.yy, r0 * self.xy);
        let f = M::mul_add;
        let a1 = Sym3 {
            xx: f(r1.x, w1.x, r0.x * w0.x),
            yy: f(r1.y, w1.y, r0.y * w0.y),
            zz: f(r1.z, w1.z, r0.z * w0.z),
            xy: f(r1.x, w1.y, r0.x * w0.y),
            xz: f(r1.x, w1.z, r0.x * w0.z),
            yz: f(r1.y, w1.z, r0.y * w0.z),
        };
        let p0 = DVec3::new(
            dot::<M>(e.x_axis, self.b0),
            dot::<M>(e.y_axis, self.b0),
            dot::<M>(e.z_axis, self.b0),
        );
        let p1 = DVec3::new(
            dot::<M>(e.x_axis, self.b1),
            dot::<M>(e.y_axis, self.b1),
            dot::<M>(e.z_axis, self.b1),
        );
        let b1 = DMat3::from_cols(
            axpy::<M>(r1, p1.x, r0 * p0.x),
            axpy::<M>(r1, p1.y, r0 * p0.y),
            axpy::<M>(r1, p1.z, r0 * p0.z),
        );
        (a1, b1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::dense;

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

    #[test]
    fn projected_revolute_matches_the_general_downdate_and_congruence() {
        projected_revolute_case::<Separate>();
        projected_revolute_case::<super::super::fma::Fused>();
    }

    fn projected_revolute_case<M: MulAdd>() {
        let body = RigidInertia::from_com(
            1.7,
            DVec3::new(-0.2, 0.4, 0.3),
            DMat3::from_cols(
                DVec3::new(0.5, 0.02, -0.01),
                DVec3::new(0.02, 0.35, 0.04),
                DVec3::new(-0.01, 0.04, 0.25),
            ),
        );
        // A non-rigid articulated inertia: a rigid one plus a downdate from a child.
        let ia = ArticulatedInertia::from(body).sub_rank_one(
            Force::new(DVec3::new(0.1, -0.2, 0.15), DVec3::new(0.3, 0.1, -0.2)),
            0.9,
        );
        let u = Force::new(
            ia.a.col_z(),
            DVec3::new(ia.b.x_axis.z, ia.b.y_axis.z, ia.b.z_axis.z),
        );
        let d_inv = 1.0 / ia.a.zz;
        let general = ia.sub_rank_one(u, d_inv);
        let projected = ia.project_revolute_z::<M>(u, d_inv);
        let (g, p) = (general.to_dense(), projected.expanded().to_dense());
        for r in 0..6 {
            for c in 0..6 {
                // The general downdate leaves rounding noise where the projection has
                // exact zeros: O(1) entries, a few ulp.
                assert!((g[r][c] - p[r][c]).abs() < 1e-15, "downdate ({r},{c})");
            }
        }
        let x = Transform {
            e: DMat3::from_rotation_z(-0.7) * DMat3::from_rotation_y(0.9),
            r: DVec3::new(0.3, -0.6, 0.45),
        };
        let want = dense::congruence(&dense::motion_transform(&x), &g);
        let got = projected.congruence_to_parent::<M>(&x).to_dense();
        let rz = Transform {
            e: DMat3::from_rotation_z(1.3).transpose(),
            r: x.r,
        };
        let want_rz = dense::congruence(&dense::motion_transform(&rz), &g);
        let got_rz = projected.congruence_rz_to_parent::<M>(&rz).to_dense();
        assert_close(&got_rz, &want_rz, 1e-14, "rz");
        let m = Motion::new(DVec3::new(0.3, -1.1, 0.0), DVec3::new(-0.4, 0.8, 0.0));
        let (fg, fp) = (general.mul_motion(m), projected.mul_motion_xy::<M>(m));
        assert!(
            (fg.ang - fp.ang).abs().max_element() < 1e-15,
            "{fg:?} vs {fp:?}"
        );
        assert!(
            (fg.lin - fp.lin).abs().max_element() < 1e-15,
            "{fg:?} vs {fp:?}"
        );
        // As for the general congruence: a few ulp of O(1) entries.
        assert_close(&got, &want, 1e-14, "projected");
    }

    #[test]
    fn congruence_matches_dense_algebra() {
        let body = RigidInertia::from_com(
            2.5,
            DVec3::new(0.3, -0.2, 0.7),
            DMat3::from_cols(
                DVec3::new(0.4, 0.01, -0.02),
                DVec3::new(0.01, 0.3, 0.03),
                DVec3::new(-0.02, 0.03, 0.2),
            ),
        );
        let ia = ArticulatedInertia::from(body).sub_rank_one(
            Force::new(DVec3::new(0.1, 0.2, 0.3), DVec3::new(-0.3, 0.1, 0.05)),
            0.7,
        );
        let x = Transform {
            e: DMat3::from_rotation_z(0.4) * DMat3::from_rotation_x(1.2),
            r: DVec3::new(0.5, -1.0, 0.25),
        };
        let want = dense::congruence(&dense::motion_transform(&x), &ia.to_dense());
        let got = ia.congruence_to_parent(&x).to_dense();
        let rz = Transform {
            e: DMat3::from_rotation_z(0.9).transpose(),
            r: x.r,
        };
        let want_rz = dense::congruence(&dense::motion_transform(&rz), &ia.to_dense());
        let got_rz = ia.congruence_rz_to_parent(&rz).to_dense();
        assert_close(&got_rz, &want_rz, 1e-14, "rz");
        // O(1) entries through ~10 products: 1e-14 is a few ulp.
        assert_close(&got, &want, 1e-14, "general");
    }
}
