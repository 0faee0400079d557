//! Slow, obviously-correct reference algorithms: inverse dynamics (RNEA), the
//! joint-space mass matrix (CRBA), energy and forward kinematics.
//!
//! They are public because users want them, and they are the test oracles for the
//! fast passes. So they share as little as possible with [`crate::aba`]: they work on
//! the [`ArticulationModel`] as described (general joint axes, no re-based frames),
//! with dense 6×6 matrices built from the textbook definitions ([`dense`]), and they
//! allocate freely.
//!
//! Conventions: `q` has `nq` entries, `qd`, `qdd`, `tau` have `nv` (see
//! [`crate::joint`] for the coordinates of multi-dof joints); gravity is a world-frame
//! vector; armature is part of the joint-space inertia (`M + diag(armature)`);
//! passive joint forces (damping, springs) are *not* included in RNEA — add
//! [`ArticulationModel::passive_forces`] yourself. With mimic joints every function
//! takes and returns the independent joints' coordinates (the world's `q`, `q̇`, τ):
//! it runs on the full tree ([`ArticulationModel::without_mimic`] at
//! [`ArticulationModel::full_q`], [`ArticulationModel::full_v`]) and hands forces back
//! reduced by `Gᵀ` ([`ArticulationModel::reduce_force`]), so CRBA gives `Gᵀ·M·G`.

pub mod dense;
mod dynamics;
mod kinematics;

pub use dynamics::{crba, forward_dynamics_crba, rnea};
pub use kinematics::{
    com_positions, energy, forward_kinematics, link_velocities, momentum, Energy,
};

use crate::model::ArticulationModel;
