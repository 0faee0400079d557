//! Plücker coordinate transforms.

use super::fma::{cross, dot, mat_vec, MulAdd, Separate};
use super::{Force, Motion};
use glam::{DMat3, DVec3};

/// A Plücker transform `X` from frame A to frame B.
///
/// `e` rotates A coordinates into B coordinates; `r` is B's origin in A coordinates.
/// Motions map as `X·m = [E ω; E (v − r × ω)]`; forces go back from B to A with
/// `Xᵀ·f = [Eᵀ n + r × Eᵀ f; Eᵀ f]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Rotation from A coordinates to B coordinates.
    pub e: DMat3,
    /// Origin of B expressed in A.
    pub r: DVec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    /// The identity transform.
    pub const IDENTITY: Self = Self {
        e: DMat3::IDENTITY,
        r: DVec3::ZERO,
    };

    /// The transform into a frame B whose pose in A is `rotation` (B's axes in A
    /// coordinates, as columns) and `translation` (B's origin in A).
    #[inline]
    pub fn from_pose(rotation: DMat3, translation: DVec3) -> Self {
        Self {
            e: rotation.transpose(),
            r: translation,
        }
    }

    /// `X·m`: a motion in A coordinates expressed in B coordinates.
    #[inline]
    pub fn apply_motion(&self, m: Motion) -> Motion {
        self.apply_motion_m::<Separate>(m)
    }

    /// [`Self::apply_motion`] with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn apply_motion_m<M: MulAdd>(&self, m: Motion) -> Motion {
        let e = &self.e;
        let rot = |v: DVec3| mat_vec::<M>(e.x_axis, e.y_axis, e.z_axis, v);
        Motion {
            ang: rot(m.ang),
            lin: rot(m.lin - cross::<M>(self.r, m.ang)),
        }
    }

    /// [`Self::apply_motion`] for `E = Rz(q)ᵀ` (see
    /// [`super::ArticulatedInertia::congruence_rz_to_parent`]): 8 multiplies instead of 18.
    #[inline]
    pub fn apply_motion_rz(&self, m: Motion) -> Motion {
        self.apply_motion_rz_m::<Separate>(m)
    }

    /// [`Self::apply_motion_rz`] with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn apply_motion_rz_m<M: MulAdd>(&self, m: Motion) -> Motion {
        let (c, s) = (self.e.x_axis.x, self.e.y_axis.x);
        Motion {
            ang: turn_z::<M>(c, s, m.ang),
            lin: turn_z::<M>(c, s, m.lin - cross::<M>(self.r, m.ang)),
        }
    }

    /// `Xᵀ·f`: a force in B coordinates expressed in A coordinates.
    #[inline]
    pub fn apply_transpose_force(&self, f: Force) -> Force {
        self.apply_transpose_force_m::<Separate>(f)
    }

    /// [`Self::apply_transpose_force`] with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn apply_transpose_force_m<M: MulAdd>(&self, f: Force) -> Force {
        let e = &self.e;
        // Eᵀ·v: the dot products of E's columns with v.
        let rot_t = |v: DVec3| {
            DVec3::new(
                dot::<M>(e.x_axis, v),
                dot::<M>(e.y_axis, v),
                dot::<M>(e.z_axis, v),
            )
        };
        let lin = rot_t(f.lin);
        Force {
            ang: rot_t(f.ang) + cross::<M>(self.r, lin),
            lin,
        }
    }

    /// The composition `self · inner` (apply `inner` first): for `inner` A→B and
    /// `self` B→C, the transform A→C.
    #[inline]
    pub fn compose(&self, inner: &Transform) -> Transform {
        Transform {
            e: self.e * inner.e,
            r: inner.r + inner.e.transpose() * self.r,
        }
    }

    /// The pose of frame B in frame A: (rotation with B's axes as columns, origin).
    #[inline]
    pub fn pose(&self) -> (DMat3, DVec3) {
        (self.e.transpose(), self.r)
    }
}

/// `Rz(q)ᵀ·v` for `c = cos q`, `s = sin q`: `(c v.x + s v.y, c v.y − s v.x, v.z)`.
#[inline(always)]
pub(crate) fn turn_z<M: MulAdd>(c: f64, s: f64, v: DVec3) -> DVec3 {
    DVec3::new(
        M::mul_add(c, v.x, s * v.y),
        M::mul_add(c, v.y, -(s * v.x)),
        v.z,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rz_form_matches_the_general_one() {
        let x = Transform {
            e: DMat3::from_rotation_z(0.8).transpose(),
            r: DVec3::new(0.4, -1.2, 0.3),
        };
        let m = Motion::new(DVec3::new(0.3, -0.7, 1.1), DVec3::new(-2.0, 0.5, 0.9));
        let close = |a: DVec3, b: DVec3| (a - b).abs().max_element() < 1e-15;
        let (g, z) = (x.apply_motion(m), x.apply_motion_rz(m));
        assert!(close(g.ang, z.ang) && close(g.lin, z.lin), "{g:?} vs {z:?}");
    }
}
