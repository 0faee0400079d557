//! Rigid-body and articulated-body inertias.

use super::{skew, Force, Motion, Transform};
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
    pub i_o: DMat3,
}

impl RigidInertia {
    /// From mass, centre of mass `com` and rotational inertia `i_com` about the com,
    /// all in this frame (parallel-axis theorem).
    pub fn from_com(mass: f64, com: DVec3, i_com: DMat3) -> Self {
        let cx = skew(com);
        Self { mass, h: com * mass, i_o: i_com + cx * cx.transpose() * mass }
    }

    /// `I·v`: the momentum of the body moving with `v`.
    #[inline]
    pub fn mul_motion(&self, v: Motion) -> Force {
        Force {
            ang: self.i_o * v.ang + self.h.cross(v.lin),
            lin: v.lin * self.mass - self.h.cross(v.ang),
        }
    }
}

/// A symmetric 6×6 inertia (rigid or articulated) as three 3×3 blocks
/// `[[A, B], [Bᵀ, C]]` with A and C symmetric.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArticulatedInertia {
    /// Angular–angular block (symmetric).
    pub a: DMat3,
    /// Angular–linear block.
    pub b: DMat3,
    /// Linear–linear block (symmetric).
    pub c: DMat3,
}

impl Default for ArticulatedInertia {
    fn default() -> Self {
        Self::ZERO
    }
}

impl From<RigidInertia> for ArticulatedInertia {
    #[inline]
    fn from(i: RigidInertia) -> Self {
        Self { a: i.i_o, b: skew(i.h), c: DMat3::from_diagonal(DVec3::splat(i.mass)) }
    }
}

impl ArticulatedInertia {
    /// The zero inertia.
    pub const ZERO: Self = Self { a: DMat3::ZERO, b: DMat3::ZERO, c: DMat3::ZERO };

    /// `I·v`.
    #[inline]
    pub fn mul_motion(&self, v: Motion) -> Force {
        Force {
            ang: self.a * v.ang + self.b * v.lin,
            lin: self.b.transpose() * v.ang + self.c * v.lin,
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
        let ul = u.lin * d_inv;
        Self {
            a: self.a - outer(ua, u.ang),
            b: self.b - outer(ua, u.lin),
            c: self.c - outer(ul, u.lin),
        }
    }

    /// `Xᵀ · I · X`: this inertia, given in frame B, expressed in frame A for the
    /// transform `x` from A to B. Rotate first (`Eᵀ·block·E`), then shift the origin by
    /// `r`: `A' = A − N − Nᵀ − [r]× C [r]×`, `B' = B + [r]× C`, `C' = C` with `N = B [r]×`.
    #[inline(always)]
    pub fn congruence_to_parent(&self, x: &Transform) -> Self {
        let e = x.e;
        let et = e.transpose();
        let a1 = et * self.a * e;
        let b1 = et * self.b * e;
        let c1 = et * self.c * e;
        let rx = skew(x.r);
        let n = b1 * rx;
        let m = rx * c1;
        Self { a: a1 - n - n.transpose() - m * rx, b: b1 + m, c: c1 }
    }
}

/// The outer product `a·bᵀ`.
#[inline]
fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}
