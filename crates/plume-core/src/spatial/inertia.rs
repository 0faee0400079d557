//! Rigid-body and articulated-body inertias.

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

    /// `Xᵀ · I · X`: this inertia, given in frame B, expressed in frame A for the
    /// transform `x` from A to B. Rotate first (`Eᵀ·block·E`), then shift the origin by
    /// `r`: `A' = A − N − Nᵀ − [r]× C [r]×`, `B' = B + [r]× C`, `C' = C` with
    /// `N = B [r]×`. Products with `[r]×` are written as cross products.
    #[inline(always)]
    pub fn congruence_to_parent(&self, x: &Transform) -> Self {
        let e = &x.e;
        let a1 = self.a.rotate_t(e);
        let b1 = e.transpose() * (self.b * *e);
        let c1 = self.c.rotate_t(e);
        Self::shifted(a1, b1, c1, x.r)
    }

    /// [`Self::congruence_to_parent`] for a transform whose rotation is `E = Rz(q)ᵀ`
    /// (a +z revolute joint whose parent frame is aligned with its own at `q = 0`):
    /// `Eᵀ·S·E = Rz·S·Rzᵀ` only mixes the x and y rows and columns, a third of the
    /// work of a general rotation.
    #[inline(always)]
    pub fn congruence_rz_to_parent(&self, x: &Transform) -> Self {
        let (c, s) = (x.e.x_axis.x, x.e.y_axis.x);
        let rot_sym = |m: &Sym3| {
            let (cc, ss, cs) = (c * c, s * s, c * s);
            Sym3 {
                xx: cc * m.xx - 2.0 * cs * m.xy + ss * m.yy,
                yy: ss * m.xx + 2.0 * cs * m.xy + cc * m.yy,
                zz: m.zz,
                xy: cs * (m.xx - m.yy) + (cc - ss) * m.xy,
                xz: c * m.xz - s * m.yz,
                yz: s * m.xz + c * m.yz,
            }
        };
        let rz = |v: DVec3| DVec3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z);
        let (t0, t1, t2) = (rz(self.b.x_axis), rz(self.b.y_axis), rz(self.b.z_axis));
        let b1 = DMat3::from_cols(t0 * c - t1 * s, t0 * s + t1 * c, t2);
        Self::shifted(rot_sym(&self.a), b1, rot_sym(&self.c), x.r)
    }

    /// The origin shift of the congruence, for blocks already rotated into the
    /// parent's axes.
    #[inline(always)]
    fn shifted(a1: Sym3, b1: DMat3, c1: Sym3, r: DVec3) -> Self {
        // M = [r]× C₁, column by column.
        let m = DMat3::from_cols(
            r.cross(c1.col_x()),
            r.cross(c1.col_y()),
            r.cross(c1.col_z()),
        );
        // N = B₁ [r]×: column j is B₁ (r × ê_j).
        let (b0, b1c, b2) = (b1.x_axis, b1.y_axis, b1.z_axis);
        let n0 = b1c * r.z - b2 * r.y;
        let n1 = b2 * r.x - b0 * r.z;
        let n2 = b0 * r.y - b1c * r.x;
        // P = M [r]× (symmetric): the entries of the upper triangle.
        let (m0, m1, m2) = (m.x_axis, m.y_axis, m.z_axis);
        let p0 = m1 * r.z - m2 * r.y;
        let p1 = m2 * r.x - m0 * r.z;
        let p2z = m0.z * r.y - m1.z * r.x;
        let a = Sym3 {
            xx: a1.xx - 2.0 * n0.x - p0.x,
            yy: a1.yy - 2.0 * n1.y - p1.y,
            zz: a1.zz - 2.0 * n2.z - p2z,
            xy: a1.xy - n1.x - n0.y - p1.x,
            xz: a1.xz - n2.x - n0.z - p0.z,
            yz: a1.yz - n2.y - n1.z - p1.z,
        };
        Self {
            a,
            b: b1 + m,
            c: c1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::dense;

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
        for r in 0..6 {
            for c in 0..6 {
                assert!((got_rz[r][c] - want_rz[r][c]).abs() < 1e-14, "rz ({r},{c})");
            }
        }
        for r in 0..6 {
            for c in 0..6 {
                // O(1) entries through ~10 products: 1e-14 is a few ulp.
                assert!(
                    (got[r][c] - want[r][c]).abs() < 1e-14,
                    "({r},{c}): {} vs {}",
                    got[r][c],
                    want[r][c]
                );
            }
        }
    }
}
