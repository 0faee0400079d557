//! # plume-report
//!
//! How accurate, how fast and how energy-faithful is each of plume's integrators on a
//! given scene? [`accuracy`] answers with a work-precision sweep: for every integrator
//! and time step it measures
//! - the **state error** at a horizon (10 s by default) against a reference trajectory
//!   (RK4 at 1/8 of the finest swept step, checked against half that step:
//!   [`ReferenceCheck`]);
//! - the **wall time** per simulated second (best of a few timed runs);
//! - the **energy drift** `max |E − E₀|` over a long horizon (60 s), in units of the
//!   first link's `m·g·L` ([`EnergyUnit`]).
//!
//! The [`AccuracyReport`] it returns writes `accuracy.csv`
//! ([`AccuracyReport::write_csv`]), a log-log work-precision chart and an
//! energy-drift chart as SVG and PNG ([`AccuracyReport::write_charts`]), and a
//! markdown table ([`AccuracyReport::markdown`]).
//!
//! ## Flow
//! `options` → `reference` (two RK4 runs) → `sweep` (per combination: calibrate
//! against the budget, timed runs via `run`, an energy run via `energy`) →
//! [`AccuracyReport`] → `report` (CSV, markdown) and `charts` (SVG, PNG). Nothing
//! here mutates the scene; every run starts from a fresh [`plume_core::World`].
//!
//! Divergence is data, not failure: a step error ends that combination with
//! [`Status::Diverged`]. Work is capped: a combination whose calibrated cost exceeds
//! [`AccuracyOptions::budget_s`] is [`Status::Skipped`].
//!
//! ## Stability
//! [`stability`] runs a list of [`StressScene`]s (`scenes/stress/`, read by
//! [`load_stress_scenes`]) with every integrator and rapier3d-f64 at dt ∈ {1/15, 1/60,
//! 1/240} s and reports, per run, whether it stayed **stable**, **drifted** (finite but
//! the energy error above a tolerance) or **diverged** (a step failed, and when), with
//! the energy error, the largest |q̇| and the wall time: a [`StabilityReport`] with CSV,
//! markdown and an SVG/PNG grid chart. The definitions are in the module's docs
//! ([`stability()`]).
//!
//! Charts draw their text with DejaVu Sans, shipped in `assets/` (Bitstream Vera
//! licence, `assets/DejaVuSans-LICENSE`), so they render the same on any machine.
#![warn(missing_docs)]

mod charts;
mod energy;
mod error;
mod options;
mod progress;
mod reference;
mod report;
mod run;
mod stability;
mod sweep;

pub use energy::{EnergyBasis, EnergyUnit};
pub use error::ReportError;
pub use options::{default_dts, AccuracyOptions, Progress, ProgressUpdate};
pub use reference::{ReferenceCheck, REFERENCE_REFINEMENT, REFERENCE_TOLERANCE};
pub use report::{dt_label, integrator_label, AccuracyReport, Row, Status};
pub use stability::{
    load_stress_scenes, stability, stability_dts, EnergyScale, Engine, SceneSummary,
    StabilityOptions, StabilityReport, StabilityRow, StabilityStatus, StressScene,
};
pub use sweep::{accuracy, UNRESOLVED_FACTOR};
