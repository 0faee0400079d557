//! # plume-core
//!
//! Forward dynamics of articulated rigid bodies — chains and trees of links joined by
//! revolute, prismatic, fixed, spherical and free (floating) joints, with external
//! forces — with Featherstone's articulated body
//! algorithm (ABA) running over data-oriented storage.
//!
//! ## How the parts fit (data flows one way)
//! - [`ecs`]: a small archetype ECS; links are entities, their [`components`] live in
//!   structure-of-arrays chunks. It knows nothing of dynamics.
//! - [`articulation`]: describe an articulation ([`ArticulationSpec`]), validated
//!   before it enters the world.
//! - [`spatial`]: 6D motion, force, inertia and transform types.
//! - [`joint`]: per-kind joint transforms and motion subspaces.
//! - [`simd`]: which instruction set and lane width the passes run with, chosen at
//!   run time.
//! - [`model`]: a read-only snapshot of one articulation.
//! - `chain` (internal): the chain builder, flattening articulations into link-major
//!   buffers once per structural change (or change of code path, [`Simd`]).
//! - `aba` (internal): the three passes — velocities, articulated inertias,
//!   accelerations — written once over a lane type, so one source steps one
//!   articulation or four or eight same-shape ones at once.
//! - [`derivatives`]: ∂q̈/∂q, ∂q̈/∂q̇ and M⁻¹, analytically (RNEA derivatives and a
//!   dense solve).
//! - [`integrate`]: time integrators.
//! - [`reference`]: RNEA, CRBA, energy and forward kinematics, simple and dense: the
//!   oracles the fast path is tested against.
//! - [`World`]: ties them together — gather state from the ECS, integrate, check,
//!   scatter back (when the ECS is next looked at) — with the chain groups shared out
//!   over threads ([`World::set_threads`]) when a world is large enough to pay for them.
//! - [`frame`]: one articulation's state at one instant ([`Frame`]) as any engine's
//!   [`FrameSource`] gives it — what traces, comparisons and reports read, recorded by a
//!   [`Recorder`] without allocating after the first frame.
//!
//! Everything is f64, SI units, and in link coordinates unless a name says otherwise.
#![warn(missing_docs)]

mod aba;
pub mod articulation;
mod chain;
pub mod components;
pub mod derivatives;
pub mod ecs;
pub mod error;
pub mod frame;
pub mod integrate;
pub mod joint;
pub mod model;
pub mod reference;
pub mod simd;
pub mod spatial;
mod world;

pub use articulation::{ArticulationSpec, LinkSpec, MimicSpec};
pub use components::ArticulationId;
pub use components::{Body, EffortLimit, JointLimit, JointSpring, Mimic};
pub use derivatives::Derivatives;
pub use error::{BuildError, StateError, StepAt, StepError};
pub use frame::{Frame, FrameSource, Momentum, Recorder};
pub use integrate::Integrator;
pub use joint::{Joint, JointKind, Placement};
pub use model::ArticulationModel;
pub use reference::Energy;
pub use simd::Simd;
pub use world::{EffortClamp, Limits, StateField, World, BYTES_PER_LINK};
