//! Symmetric 3×3 matrices, stored as their six distinct entries.

use super::fma::{dot, mat_vec, MulAdd, Separate};
use super::{Lane, M3, V3};
use glam::DMat3;
use std::ops::{Add, AddAssign, Sub};

/// A symmetric 3×3 matrix `[[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]`.
///
/// The diagonal blocks of a spatial inertia are symmetric; keeping six numbers
/// instead of nine saves a third of the work where the inertia is carried to the
/// parent in the inward pass, the hottest loop of the algorithm.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sym3<L = f64> {
    /// Entry (0, 0).
    pub xx: L,
    /// Entry (1, 1).
    pub yy: L,
    /// Entry (2, 2).
    pub zz: L,
    /// Entries (0, 1) and (1, 0).
    pub xy: L,
    /// Entries (0, 2) and (2, 0).
    pub xz: L,
    /// Entries (1, 2) and (2, 1).
    pub yz: L,
}

impl Sym3 {
    /// The symmetric part's upper triangle of `m` (exact for a symmetric `m`).
    #[inline]
    pub fn from_mat(m: &DMat3) -> Self {
        Self {
            xx: m.x_axis.x,
            yy: m.y_axis.y,
            zz: m.z_axis.z,
            xy: m.y_axis.x,
            xz: m.z_axis.x,
            yz: m.z_axis.y,
        }
    }

    /// As a full matrix.
    #[inline]
    pub fn to_mat(&self) -> DMat3 {
        M3::from_cols(self.col_x(), self.col_y(), self.col_z()).into()
    }

    /// `S·v`.
    #[inline]
    pub fn mul_vec(&self, v: V3) -> V3 {
        self.mul_vec_m::<Separate>(v)
    }

    /// `Eᵀ·S·E`: `S` expressed in the frame whose coordinates `E` maps *from*.
    #[inline]
    pub fn rotate_t(&self, e: &M3) -> Self {
        self.rotate_t_m::<Separate>(e)
    }

    /// `Rz·S·Rzᵀ` for `Rz` the rotation about z with cosine `c` and sine `s`: only the
    /// x and y rows and columns mix.
    #[inline]
    pub fn rotate_rz(&self, c: f64, s: f64) -> Self {
        self.rotate_rz_m::<Separate>(c, s)
    }

    /// `self − s·a·aᵀ` (a symmetric rank-one downdate).
    #[inline]
    pub fn sub_outer(&self, a: V3, s: f64) -> Self {
        self.sub_outer_m::<Separate>(a, s)
    }
}

impl<L: Lane> Sym3<L> {
    /// The zero matrix.
    #[inline(always)]
    pub fn zero() -> Self {
        Self::scalar(L::splat(0.0))
    }

    /// `s·1`.
    #[inline(always)]
    pub fn scalar(s: L) -> Self {
        let o = L::splat(0.0);
        Self {
            xx: s,
            yy: s,
            zz: s,
            xy: o,
            xz: o,
            yz: o,
        }
    }

    /// Column 0.
    #[inline(always)]
    pub fn col_x(&self) -> V3<L> {
        V3::new(self.xx, self.xy, self.xz)
    }

    /// Column 1.
    #[inline(always)]
    pub fn col_y(&self) -> V3<L> {
        V3::new(self.xy, self.yy, self.yz)
    }

    /// Column 2 (the column `S` picks for a +z joint axis).
    #[inline(always)]
    pub fn col_z(&self) -> V3<L> {
        V3::new(self.xz, self.yz, self.zz)
    }

    /// `S·v` with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn mul_vec_m<M: MulAdd>(&self, v: V3<L>) -> V3<L> {
        mat_vec::<M, L>(self.col_x(), self.col_y(), self.col_z(), v)
    }

    /// `Eᵀ·S·E` with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn rotate_t_m<M: MulAdd>(&self, e: &M3<L>) -> Self {
        // T = S·E column by column, then only the upper triangle of Eᵀ·T.
        let t0 = self.mul_vec_m::<M>(e.x_axis);
        let t1 = self.mul_vec_m::<M>(e.y_axis);
        let t2 = self.mul_vec_m::<M>(e.z_axis);
        Self {
            xx: dot::<M, L>(e.x_axis, t0),
            yy: dot::<M, L>(e.y_axis, t1),
            zz: dot::<M, L>(e.z_axis, t2),
            xy: dot::<M, L>(e.x_axis, t1),
            xz: dot::<M, L>(e.x_axis, t2),
            yz: dot::<M, L>(e.y_axis, t2),
        }
    }

    /// `Rz·S·Rzᵀ` with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn rotate_rz_m<M: MulAdd>(&self, c: L, s: L) -> Self {
        let (cc, ss, cs) = (c * c, s * s, c * s);
        let cs2 = L::splat(2.0) * cs;
        let f = M::mul_add;
        Self {
            xx: f(ss, self.yy, f(-cs2, self.xy, cc * self.xx)),
            yy: f(cc, self.yy, f(cs2, self.xy, ss * self.xx)),
            zz: self.zz,
            xy: f(cc - ss, self.xy, cs * (self.xx - self.yy)),
            xz: f(c, self.xz, -(s * self.yz)),
            yz: f(s, self.xz, c * self.yz),
        }
    }

    /// `self − a·bᵀ` for a product known to be symmetric (a sum of such terms, as
    /// `Y·Uᵀ = U·D⁻¹·Uᵀ` is): its upper triangle, with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn sub_outer2_m<M: MulAdd>(&self, a: V3<L>, b: V3<L>) -> Self {
        let f = M::mul_add;
        Self {
            xx: f(-a.x, b.x, self.xx),
            yy: f(-a.y, b.y, self.yy),
            zz: f(-a.z, b.z, self.zz),
            xy: f(-a.x, b.y, self.xy),
            xz: f(-a.x, b.z, self.xz),
            yz: f(-a.y, b.z, self.yz),
        }
    }

    /// `self − s·a·aᵀ` with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn sub_outer_m<M: MulAdd>(&self, a: V3<L>, s: L) -> Self {
        self.sub_outer2_m::<M>(a * s, a)
    }
}

impl<L: Lane> Add for Sym3<L> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self {
            xx: self.xx + o.xx,
            yy: self.yy + o.yy,
            zz: self.zz + o.zz,
            xy: self.xy + o.xy,
            xz: self.xz + o.xz,
            yz: self.yz + o.yz,
        }
    }
}

impl<L: Lane> Sub for Sym3<L> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self {
            xx: self.xx - o.xx,
            yy: self.yy - o.yy,
            zz: self.zz - o.zz,
            xy: self.xy - o.xy,
            xz: self.xz - o.xz,
            yz: self.yz - o.yz,
        }
    }
}

impl<L: Lane> AddAssign for Sym3<L> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn rotate_t_matches_dense_product() {
        let m = DMat3::from_cols(
            DVec3::new(2.0, 0.3, -0.1),
            DVec3::new(0.3, 1.5, 0.2),
            DVec3::new(-0.1, 0.2, 1.1),
        );
        let e = DMat3::from_rotation_y(0.7) * DMat3::from_rotation_x(-1.3);
        let want = e.transpose() * m * e;
        let got = Sym3::from_mat(&m).rotate_t(&e.into()).to_mat();
        // Same products summed in another order: a few ulp of O(1) entries.
        assert!(got.abs_diff_eq(want, 1e-14), "{got} vs {want}");
        let fused = Sym3::from_mat(&m)
            .rotate_t_m::<super::super::fma::Fused>(&e.into())
            .to_mat();
        assert!(fused.abs_diff_eq(want, 1e-14), "{fused} vs {want}");
    }
}
