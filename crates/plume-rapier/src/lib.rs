//! # plume-rapier
//!
//! rapier3d is the engine plume is measured against. This crate puts any plume
//! articulation into rapier as a *multibody* — rapier's reduced-coordinate
//! articulations, the closest thing it has to plume — so that a user choosing between
//! the two can run the same scene in both and see accuracy and speed side by side.
//!
//! A comparison is only fair if both engines simulate the same system with the same
//! step, so the builder ([`RapierWorld`]) undoes the rapier defaults that would make
//! them differ: the 0.1 joint damping rapier gives every angular dof, the four substeps
//! it splits each step into, the mass properties it only computes at the first step.
//! What still differs is by design and documented where it shows: rapier treats the
//! velocity-product (Coriolis, gyroscopic) and damping terms implicitly and guards
//! against energy gain, plume's semi-implicit Euler evaluates them explicitly; rapier
//! solves a dense `n×n` system per step, plume runs the O(n) ABA.
//!
//! - [`RapierWorld`]: plume articulations as rapier multibodies, f64 (the default,
//!   [`crate::f64`]) or f32 (`crate::f32`, behind the `f32` feature).
//! - [`compare()`]: run a scene in both and get a [`Comparison`] whose `Display` is
//!   the table `plume compare` prints, and whose samples hold both trajectories (a
//!   [`plume_core::Frame`] per step: q, q̇, q̈, τ, energy, momentum and link poses) for
//!   a trace. [`compare_with`] takes plume's
//!   integrator and rapier's substeps.
//!
//! This crate depends on the core crate, never the other way round.
#![warn(missing_docs)]

mod compare;
mod error;
pub mod f64;
mod inertia;

#[cfg(feature = "f32")]
pub mod f32;

pub use compare::{
    compare, compare_with, energy_unit, CompareOptions, Comparison, DiffRow, Run, TIMING_BUDGET,
};
pub use error::RapierError;
pub use f64::{LinkVelocity, RapierId, RapierWorld};

/// The README's example, run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
