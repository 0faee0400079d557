//! Plücker coordinate transforms.

use super::fma::{cross, mat_t_vec, mat_vec, MulAdd, Separate};
use super::{Force, Lane, Motion, M3, V3};
use glam::{DMat3, DVec3};

/// A Plücker transform `X` from frame A to frame B.
///
/// `e` rotates A coordinates into B coordinates; `r` is B's origin in A coordinates.
/// Motions map as `X·m = [E ω; E (v − r × ω)]`; forces go back from B to A with
/// `Xᵀ·f = [Eᵀ n + r × Eᵀ f; Eᵀ f]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform<L = f64> {
    /// Rotation from A coordinates to B coordinates.
    pub e: M3<L>,
    /// Origin of B expressed in A.
    pub r: V3<L>,
}

impl<L: Lane> Default for Transform<L> {
    fn default() -> Self {
        Self {
            e: M3::identity(),
            r: V3::zero(),
        }
    }
}

impl Transform {
    /// The identity transform.
    pub fn identity() -> Self {
        Self::default()
    }

    /// The transform into a frame B whose pose in A is `rotation` (B's axes in A
    /// coordinates, as columns) and `translation` (B's origin in A).
    #[inline]
    pub fn from_pose(rotation: DMat3, translation: DVec3) -> Self {
        Self {
            e: rotation.transpose().into(),
            r: translation.into(),
        }
    }

    /// `X·m`: a motion in A coordinates expressed in B coordinates.
    #[inline]
    pub fn apply_motion(&self, m: Motion) -> Motion {
        self.apply_motion_m::<Separate>(m)
    }

    /// `Xᵀ·f`: a force in B coordinates expressed in A coordinates.
    #[inline]
    pub fn apply_transpose_force(&self, f: Force) -> Force {
        self.apply_transpose_force_m::<Separate>(f)
    }

    /// The composition `self · inner` (apply `inner` first): for `inner` A→B and
    /// `self` B→C, the transform A→C.
    #[inline]
    pub fn compose(&self, inner: &Transform) -> Transform {
        Transform {
            e: self.e.mul_mat(&inner.e),
            r: inner.r + inner.e.transpose().mul_vec(self.r),
        }
    }

    /// The pose of frame B in frame A: (rotation with B's axes as columns, origin).
    #[inline]
    pub fn pose(&self) -> (DMat3, DVec3) {
        (self.e.transpose().into(), self.r.into())
    }
}

impl<L: Lane> Transform<L> {
    /// `X·m` with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn apply_motion_m<M: MulAdd>(&self, m: Motion<L>) -> Motion<L> {
        let e = &self.e;
        let rot = |v: V3<L>| mat_vec::<M, L>(e.x_axis, e.y_axis, e.z_axis, v);
        Motion {
            ang: rot(m.ang),
            lin: rot(m.lin - cross::<M, L>(self.r, m.ang)),
        }
    }

    /// `X·m` for a transform whose rotation is `E = Rz(q)ᵀ` (precondition, not
    /// checked: the rest of `e` is ignored): 8 multiplies instead of 18.
    #[inline(always)]
    pub(crate) fn apply_motion_rz_m<M: MulAdd>(&self, m: Motion<L>) -> Motion<L> {
        let (c, s) = (self.e.x_axis.x, self.e.y_axis.x);
        Motion {
            ang: turn_z::<M, L>(c, s, m.ang),
            lin: turn_z::<M, L>(c, s, m.lin - cross::<M, L>(self.r, m.ang)),
        }
    }

    /// `Xᵀ·f` with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn apply_transpose_force_m<M: MulAdd>(&self, f: Force<L>) -> Force<L> {
        let e = &self.e;
        let rot_t = |v: V3<L>| mat_t_vec::<M, L>(e.x_axis, e.y_axis, e.z_axis, v);
        let lin = rot_t(f.lin);
        Force {
            ang: rot_t(f.ang) + cross::<M, L>(self.r, lin),
            lin,
        }
    }
}

/// `Rz(q)ᵀ·v` for `c = cos q`, `s = sin q`: `(c v.x + s v.y, c v.y − s v.x, v.z)`.
#[inline(always)]
pub(crate) fn turn_z<M: MulAdd, L: Lane>(c: L, s: L, v: V3<L>) -> V3<L> {
    V3::new(
        M::mul_add(c, v.x, s * v.y),
        M::mul_add(c, v.y, -(s * v.x)),
        v.z,
    )
}

/// `Rz(q)ᵀ` for `c = cos q`, `s = sin q`, written out with its zeros so that they
/// fold away wherever it is used.
#[inline(always)]
pub(crate) fn rz_t<L: Lane>(c: L, s: L) -> M3<L> {
    let (o, l) = (L::splat(0.0), L::splat(1.0));
    M3::from_cols(V3::new(c, -s, o), V3::new(s, c, o), V3::new(o, o, l))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rz_form_matches_the_general_one() {
        let x = Transform::from_pose(DMat3::from_rotation_z(0.8), DVec3::new(0.4, -1.2, 0.3));
        let m = Motion::new(V3::new(0.3, -0.7, 1.1), V3::new(-2.0, 0.5, 0.9));
        let close = |a: V3, b: V3| (DVec3::from(a - b)).abs().max_element() < 1e-15;
        let (g, z) = (x.apply_motion(m), x.apply_motion_rz_m::<Separate>(m));
        assert!(close(g.ang, z.ang) && close(g.lin, z.lin), "{g:?} vs {z:?}");
    }
}
