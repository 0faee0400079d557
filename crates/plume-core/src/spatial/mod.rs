//! Spatial (6D) algebra in Featherstone's Plücker coordinates, written once for every
//! lane width.
//!
//! Why distinct types: a motion vector (velocity, acceleration) and a force vector
//! (force, momentum) transform differently and have different cross products. Giving
//! each its own type makes `v ×* f` on a motion, or a motion transform applied to a
//! force, a type error instead of a silent bug.
//!
//! Why generic: every type is generic over a [`Lane`] — one `f64` (the default), or
//! four or eight articulations side by side ([`F4`], [`F8`]) — so the passes that step
//! one articulation and those that step eight at once are the same source. glam
//! stays at the public boundary: `From` converts [`V3`] and [`M3`] to and from
//! `DVec3` and `DMat3`.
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
mod lane;
mod projected;
mod sym3;
pub(crate) mod transform;
pub(crate) mod trig;
mod vec3;
mod vector;

pub use inertia::{ArticulatedInertia, RigidInertia};
pub use lane::{Lane, F4, F8};
pub use sym3::Sym3;
pub use transform::Transform;
pub use vec3::{M3, V3};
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
