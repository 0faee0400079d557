//! Spatial (6D) algebra in Featherstone's Plücker coordinates.
//!
//! Why distinct types: a motion vector (velocity, acceleration) and a force vector
//! (force, momentum) transform differently and have different cross products. Giving
//! each its own type makes `v ×* f` on a motion, or a motion transform applied to a
//! force, a type error instead of a silent bug.
//!
//! Conventions (Featherstone, *Rigid Body Dynamics Algorithms*, ch. 2):
//! - a [`Motion`] is `[ω; v]`, angular part first; a [`Force`] is `[n; f]`, moment first;
//! - a [`Transform`] `X` from frame A to frame B holds `E`, the rotation taking A
//!   coordinates to B coordinates, and `r`, the origin of B in A coordinates, so that
//!   `X·m = [E ω; E (v − r × ω)]`;
//! - a [`RigidInertia`] and an [`ArticulatedInertia`] are 6×6 symmetric inertias about
//!   a frame's origin, kept as 3×3 blocks `[[A, B], [Bᵀ, C]]`.

pub(crate) mod fma;
mod inertia;
pub(crate) mod lanes;
mod sym3;
pub(crate) mod transform;
pub(crate) mod trig;
mod vector;

pub use inertia::{ArticulatedInertia, RigidInertia};
pub use sym3::Sym3;
pub use transform::Transform;
pub use vector::{Force, Motion};

use glam::{DMat3, DVec3};

/// The skew-symmetric matrix `[r]×` with `[r]× x = r × x`.
#[inline]
pub fn skew(r: DVec3) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(0.0, r.z, -r.y),
        DVec3::new(-r.z, 0.0, r.x),
        DVec3::new(r.y, -r.x, 0.0),
    )
}
