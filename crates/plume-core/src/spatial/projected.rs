//! The projected inertia of a +z revolute joint, kept with its known zeros.

use super::fma::{axpy, dot, MulAdd};
use super::transform::rz_t;
use super::{ArticulatedInertia, Force, Lane, Motion, Sym3, Transform, M3, V3};

/// The projected inertia `Iᵃ = Iᴬ − U·Uᵀ/D` of a +z revolute joint (see
/// [`ArticulatedInertia::project_revolute_z`]): `[[A, B], [Bᵀ, C]]` with A's only
/// non-zero entries in its x–y block and B's only non-zero rows x and y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ProjectedRevolute<L> {
    /// A's entry (0, 0).
    pub xx: L,
    /// A's entries (0, 1) and (1, 0).
    pub xy: L,
    /// A's entry (1, 1).
    pub yy: L,
    /// Row 0 of B.
    pub b0: V3<L>,
    /// Row 1 of B.
    pub b1: V3<L>,
    /// The linear block C (full).
    pub c: Sym3<L>,
}

impl<L: Lane> ArticulatedInertia<L> {
    /// `Iᴬ − U·Uᵀ/D` for a +z revolute joint with `D = Sᵀ·Iᴬ·S` exactly (no armature
    /// or implicit joint terms), `U = Iᴬ·S` the angular-z column: the projected
    /// inertia `Iᵃ`, kept with its known zeros.
    ///
    /// `Iᵃ·S = U − U·(D/D) = 0`, so the angular-z row and column of `Iᵃ` vanish: A keeps
    /// only its x–y block and B only its x and y rows. Dropping them is exact (computing
    /// them would give rounding noise around zero) and leaves 15 entries of 21, which
    /// [`ProjectedRevolute::congruence_to_parent`] carries to the parent for less.
    #[inline(always)]
    pub(crate) fn project_revolute_z<M: MulAdd>(
        &self,
        u: Force<L>,
        d_inv: L,
    ) -> ProjectedRevolute<L> {
        let (a, b, c) = (&self.a, &self.b, &self.c);
        let ua = u.ang * d_inv;
        let ul = u.lin * d_inv;
        let f = M::mul_add;
        ProjectedRevolute {
            xx: f(-ua.x, u.ang.x, a.xx),
            xy: f(-ua.x, u.ang.y, a.xy),
            yy: f(-ua.y, u.ang.y, a.yy),
            b0: axpy::<M, L>(u.lin, -ua.x, b.row(0)),
            b1: axpy::<M, L>(u.lin, -ua.y, b.row(1)),
            c: Sym3 {
                xx: f(-ul.x, u.lin.x, c.xx),
                yy: f(-ul.y, u.lin.y, c.yy),
                zz: f(-ul.z, u.lin.z, c.zz),
                xy: f(-ul.x, u.lin.y, c.xy),
                xz: f(-ul.x, u.lin.z, c.xz),
                yz: f(-ul.y, u.lin.z, c.yz),
            },
        }
    }
}

impl<L: Lane> ProjectedRevolute<L> {
    /// As a general articulated inertia (the zeros written out), for tests.
    #[cfg(test)]
    pub fn expanded(&self) -> ArticulatedInertia<L> {
        let o = L::splat(0.0);
        ArticulatedInertia {
            a: Sym3 {
                xx: self.xx,
                xy: self.xy,
                yy: self.yy,
                ..Sym3::zero()
            },
            b: M3::from_cols(
                V3::new(self.b0.x, self.b1.x, o),
                V3::new(self.b0.y, self.b1.y, o),
                V3::new(self.b0.z, self.b1.z, o),
            ),
            c: self.c,
        }
    }

    /// `Iᵃ·m` for a motion whose z components are zero (the velocity product
    /// `c = v ×m S q̇` of a +z revolute joint).
    #[inline(always)]
    pub fn mul_motion_xy<M: MulAdd>(&self, m: Motion<L>) -> Force<L> {
        let (w, v) = (m.ang, m.lin);
        let c = &self.c;
        let f = M::mul_add;
        Force {
            ang: V3::new(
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
                L::splat(0.0),
            ),
            lin: axpy::<M, L>(
                self.b1,
                w.y,
                axpy::<M, L>(
                    self.b0,
                    w.x,
                    V3::new(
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
    pub fn congruence_to_parent<M: MulAdd>(&self, x: &Transform<L>) -> ArticulatedInertia<L> {
        let e = &x.e;
        let (a1, b1) = self.rotate_ab::<M>(e);
        ArticulatedInertia::shifted::<M>(a1, b1, self.c.rotate_t_m::<M>(e), x.r)
    }

    /// [`Self::congruence_to_parent`] for `E = Rz(q)ᵀ` (precondition, not checked:
    /// see [`ArticulatedInertia::congruence_rz_to_parent_m`]): the rotated A keeps its
    /// x–y block and B its x and y rows.
    #[inline(always)]
    pub fn congruence_rz_to_parent<M: MulAdd>(&self, x: &Transform<L>) -> ArticulatedInertia<L> {
        let (c, s) = (x.e.x_axis.x, x.e.y_axis.x);
        let (a1, b1) = self.rotate_ab::<M>(&rz_t(c, s));
        ArticulatedInertia::shifted::<M>(a1, b1, self.c.rotate_rz_m::<M>(c, s), x.r)
    }

    /// `Eᵀ·A·E` and `Eᵀ·B·E` from the non-zero parts of A and B.
    #[inline(always)]
    fn rotate_ab<M: MulAdd>(&self, e: &M3<L>) -> (Sym3<L>, M3<L>) {
        let (r0, r1) = (e.row(0), e.row(1));
        let w0 = axpy::<M, L>(r1, self.xy, r0 * self.xx);
        let w1 = axpy::<M, L>(r1, self.yy, r0 * self.xy);
        let f = M::mul_add;
        let a1 = Sym3 {
            xx: f(r1.x, w1.x, r0.x * w0.x),
            yy: f(r1.y, w1.y, r0.y * w0.y),
            zz: f(r1.z, w1.z, r0.z * w0.z),
            xy: f(r1.x, w1.y, r0.x * w0.y),
            xz: f(r1.x, w1.z, r0.x * w0.z),
            yz: f(r1.y, w1.z, r0.y * w0.z),
        };
        let et = |b: V3<L>| {
            V3::new(
                dot::<M, L>(e.x_axis, b),
                dot::<M, L>(e.y_axis, b),
                dot::<M, L>(e.z_axis, b),
            )
        };
        let (p0, p1) = (et(self.b0), et(self.b1));
        let b1 = M3::from_cols(
            axpy::<M, L>(r1, p1.x, r0 * p0.x),
            axpy::<M, L>(r1, p1.y, r0 * p0.y),
            axpy::<M, L>(r1, p1.z, r0 * p0.z),
        );
        (a1, b1)
    }
}
