//! # plume-report
//!
//! How accurate, how fast and how energy-faithful is each of plume's integrators (and
//! rapier3d-f64, plume's reference engine) on a given scene? [`accuracy`] answers with
//! a work-precision sweep: for every [`Engine`] and time step it measures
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
//! How it works is in the [`accuracy()`] module's outline (`src/accuracy/`).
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

mod accuracy;
mod draw;
mod energy;
mod engine;
mod error;
mod labels;
mod progress;
mod stability;

pub use accuracy::{
    accuracy, default_dts, AccuracyOptions, AccuracyReport, ReferenceCheck, Row, Status,
    REFERENCE_REFINEMENT, REFERENCE_TOLERANCE, UNRESOLVED_FACTOR,
};
pub use energy::{EnergyBasis, EnergyUnit};
pub use engine::Engine;
pub use error::ReportError;
pub use labels::{dt_label, integrator_label};
pub use progress::{Progress, ProgressUpdate};
pub use stability::{
    load_stress_scenes, stability, stability_dts, EnergyScale, SceneSummary, StabilityOptions,
    StabilityReport, StabilityRow, StabilityStatus, StressScene,
};
