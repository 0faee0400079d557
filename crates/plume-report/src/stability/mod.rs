//! The stability report: does each engine survive each stress scene at each step size?
//!
//! The accuracy report asks how *well* an integrator does on a well-behaved scene; this
//! one asks whether it *survives* a hard one — stiff springs, heavy damping, mass ratios
//! of 1e4, a near-weightless link, a fast gyroscopic rotor, a 1000-link chain — and, if
//! not, when and how it fails. Every [`StressScene`] is run with every engine (plume's
//! integrators and rapier3d-f64 at the same step h, one substep per step) at every
//! time step (1/15, 1/60 and 1/240 s by default, plus the scene's own dt) over the
//! scene's horizon, each run from a fresh world.
//!
//! The statuses are defined on [`stability`] (the module is private; its items are
//! re-exported at the crate root).
//!
//! ## Flow
//! [`StressScene`]s (from scene files, [`load_stress_scenes`]) → `measure` (one run per
//! scene × engine × dt, budgeted) → [`StabilityReport`] → `table` (CSV, markdown) and
//! `grid` (an SVG/PNG grid of statuses). Nothing mutates a scene.

use crate::Engine;

mod grid;
mod measure;
mod options;
mod report;
mod run;
mod scale;
mod scene;
mod table;

pub(crate) use options::sorted_dts;
pub use options::{stability_dts, StabilityOptions};
pub(crate) use report::short;
pub use report::{SceneSummary, StabilityReport, StabilityRow, StabilityStatus};
pub use run::stability;
pub use scale::EnergyScale;
pub use scene::{load_stress_scenes, StressScene};
