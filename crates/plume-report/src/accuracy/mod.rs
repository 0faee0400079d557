//! The accuracy report: a work-precision sweep of every integrator, and of rapier3d-f64,
//! over a scene.
//!
//! ## Flow
//! `options` → `reference` (two RK4 runs) → `sweep` (per combination: calibrate
//! against the budget, timed runs via `run`, an energy run via the crate's energy
//! meter) → [`AccuracyReport`] → `report` (CSV, markdown) and `charts` (SVG, PNG).
//! Nothing here mutates the scene; every run starts from a fresh
//! [`plume_core::World`] (or [`plume_rapier::RapierWorld`] for rapier's rows).

mod charts;
mod options;
mod reference;
mod report;
mod run;
mod sweep;

pub use options::{default_dts, AccuracyOptions};
pub use reference::{ReferenceCheck, REFERENCE_REFINEMENT, REFERENCE_TOLERANCE};
pub use report::{AccuracyReport, Row, Status};
pub use sweep::{accuracy, UNRESOLVED_FACTOR};
