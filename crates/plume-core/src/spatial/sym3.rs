//! Symmetric 3×3 matrices, stored as their six distinct entries.

use super::fma::{dot, mat_vec, MulAdd, Separate};
use glam::{DMat3, DVec3};
use std::ops::{Add, AddAssign, Sub};

/// A symmetric 3×3 matrix `[[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]`.
///
/// The diagonal blocks of a spatial inertia are symmetric; keeping six numbers
/// instead of nine saves a third of the work where the inertia is carried to the
/// parent in the inward pass, the hottest loop of the algorithm.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sym3 {
    /// Entry (0, 0).
    pub xx: f64,
    /// Entry (1, 1).
    pub yy: f64,
    /// Entry (2, 2).
    pub zz: f64,
    /// Entries (0, 1) and (1, 0).
    pub xy: f64,
    /// Entries (0, 2) and (2, 0).
    pub xz: f64,
    /// Entries (1, 2) and (2, 1).
    pub yz: f64,
}

impl Sym3 {
    /// The zero matrix.
    pub const ZERO: Self = Self {
        xx: 0.0,
        yy: 0.0,
        zz: 0.0,
        xy: 0.0,
        xz: 0.0,
        yz: 0.0,
    };

    /// `s·1`.
    #[inline]
    pub fn scalar(s: f64) -> Self {
        Self {
            xx: s,
            yy: s,
            zz: s,
            ..Self::ZERO
        }
    }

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
        DMat3::from_cols(self.col_x(), self.col_y(), self.col_z())
    }

    /// Column 0.
    #[inline]
    pub fn col_x(&self) -> DVec3 {
        DVec3::new(self.xx, self.xy, self.xz)
    }

    /// Column 1.
    #[inline]
    pub fn col_y(&self) -> DVec3 {
        DVec3::new(self.xy, self.yy, self.yz)
    }

    /// Column 2 (the column `S` picks for a +z joint axis).
    #[inline]
    pub fn col_z(&self) -> DVec3 {
        DVec3::new(self.xz, self.yz, self.zz)
    }

    /// `S·v`.
    #[inline]
    pub fn mul_vec(&self, v: DVec3) -> DVec3 {
        self.mul_vec_m::<Separate>(v)
    }

    /// [`Self::mul_vec`] with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn mul_vec_m<M: MulAdd>(&self, v: DVec3) -> DVec3 {
        mat_vec::<M>(self.col_x(), self.col_y(), self.col_z(), v)
    }

    /// `Eᵀ·S·E`: `S` expressed in the frame whose coordinates `E` maps *from*.
    #[inline(always)]
    pub fn rotate_t(&self, e: &DMat3) -> Self {
        self.rotate_t_m::<Separate>(e)
    }

    /// [`Self::rotate_t`] with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn rotate_t_m<M: MulAdd>(&self, e: &DMat3) -> Self {
        // T = S·E column by column, then only the upper triangle of Eᵀ·T.
        let t0 = self.mul_vec_m::<M>(e.x_axis);
        let t1 = self.mul_vec_m::<M>(e.y_axis);
        let t2 = self.mul_vec_m::<M>(e.z_axis);
        Self {
            xx: dot::<M>(e.x_axis, t0),
            yy: dot::<M>(e.y_axis, t1),
            zz: dot::<M>(e.z_axis, t2),
            xy: dot::<M>(e.x_axis, t1),
            xz: dot::<M>(e.x_axis, t2),
            yz: dot::<M>(e.y_axis, t2),
        }
    }

    /// `Rz·S·Rzᵀ` for `Rz` the rotation about z with cosine `c` and sine `s`: only the
    /// x and y rows and columns mix.
    #[inline(always)]
    pub fn rotate_rz(&self, c: f64, s: f64) -> Self {
        self.rotate_rz_m::<Separate>(c, s)
    }

    /// [`Self::rotate_rz`] with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn rotate_rz_m<M: MulAdd>(&self, c: f64, s: f64) -> Self {
        let (cc, ss, cs) = (c * c, s * s, c * s);
        let cs2 = 2.0 * cs;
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

    /// `self − s·a·aᵀ` (a symmetric rank-one downdate).
    #[inline]
    pub fn sub_outer(&self, a: DVec3, s: f64) -> Self {
        let b = a * s;
        Self {
            xx: self.xx - b.x * a.x,
            yy: self.yy - b.y * a.y,
            zz: self.zz - b.z * a.z,
            xy: self.xy - b.x * a.y,
            xz: self.xz - b.x * a.z,
            yz: self.yz - b.y * a.z,
        }
    }
}

impl Add for Sym3 {
    type Output = Sym3;
    #[inline]
    fn add(self, o: Sym3) -> Sym3 {
        Sym3 {
            xx: self.xx + o.xx,
            yy: self.yy + o.yy,
            zz: self.zz + o.zz,
            xy: self.xy + o.xy,
            xz: self.xz + o.xz,
            yz: self.yz + o.yz,
        }
    }
}

impl Sub for Sym3 {
    type Output = Sym3;
    #[inline]
    fn sub(self, o: Sym3) -> Sym3 {
        Sym3 {
            xx: self.xx - o.xx,
            yy: self.yy - o.yy,
            zz: self.zz - o.zz,
            xy: self.xy - o.xy,
            xz: self.xz - o.xz,
            yz: self.yz - o.yz,
        }
    }
}

impl AddAssign for Sym3 {
    #[inline]
    fn add_assign(&mut self, o: Sym3) {
        *self = *self + o;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotate_t_matches_dense_product() {
        let m = DMat3::from_cols(
            DVec3::new(2.0, 0.3, -0.1),
            DVec3::new(0.3, 1.5, 0.2),
            DVec3::new(-0.1, 0.2, 1.1),
        );
        let e = DMat3::from_rotation_y(0.7) * DMat3::from_rotation_x(-1.3);
        let want = e.transpose() * m * e;
        let got = Sym3::from_mat(&m).rotate_t(&e).to_mat();
        // Same products summed in another order: a few ulp of O(1) entries.
        assert!(got.abs_diff_eq(want, 1e-14), "{got} vs {want}");
        let fused = Sym3::from_mat(&m)
            .rotate_t_m::<super::super::fma::Fused>(&e)
            .to_mat();
        assert!(fused.abs_diff_eq(want, 1e-14), "{fused} vs {want}");
    }
}
