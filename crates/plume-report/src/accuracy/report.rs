//! The result of a sweep, [`AccuracyReport`], and its text forms: CSV and markdown.

use super::reference::ReferenceCheck;
use crate::energy::EnergyUnit;
use crate::error::ReportError;
use crate::labels::dt_label;
use crate::Engine;
use std::fmt::Write as _;
use std::path::Path;

/// How one (engine, dt) combination ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    /// Every run finished and the error is resolved by the reference.
    Ok,
    /// A step failed at simulated time `time` (s); values measured by runs that
    /// finished before are kept.
    Diverged {
        /// Simulated time at the start of the failed step, s.
        time: f64,
        /// The step error.
        reason: String,
    },
    /// Not run: its calibrated cost exceeded [`crate::AccuracyOptions::budget_s`].
    Skipped {
        /// The estimated wall time, s.
        estimated_s: f64,
    },
    /// The reference did not converge and this row's error is within
    /// [`crate::UNRESOLVED_FACTOR`] of the reference's own disagreement (or there is
    /// no reference state): the error is an upper bound at best. Wall time and energy
    /// drift do not depend on the reference and stay valid.
    ReferenceNotConverged,
    /// Not run: rapier cannot build the scene (plume-rapier says why).
    Unsupported {
        /// plume-rapier's error.
        reason: String,
    },
}

impl Status {
    /// A one-word name: `ok`, `diverged`, `skipped`, `reference-not-converged` or
    /// `unsupported`.
    pub fn name(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Diverged { .. } => "diverged",
            Status::Skipped { .. } => "skipped",
            Status::ReferenceNotConverged => "reference-not-converged",
            Status::Unsupported { .. } => "unsupported",
        }
    }

    /// Detail for a human: when it diverged, how long it would have taken.
    pub fn detail(&self) -> String {
        match self {
            Status::Ok => String::new(),
            Status::Diverged { time, reason } => format!("at t = {time:.3} s: {reason}"),
            Status::Skipped { estimated_s } => format!("estimated {estimated_s:.1} s"),
            Status::ReferenceNotConverged => "error below the reference's accuracy".into(),
            Status::Unsupported { reason } => reason.clone(),
        }
    }
}

/// One (engine, dt) combination.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// What stepped the scene: a plume integrator or rapier.
    pub engine: Engine,
    /// The time step, s.
    pub dt: f64,
    /// `max(|q − q_ref|, |q̇ − q̇_ref|)` over every dof at the horizon (rad and rad/s
    /// for revolute joints, m and m/s for prismatic ones); `None` if the run did not
    /// reach the horizon or there is no reference state.
    pub error: Option<f64>,
    /// Wall time per simulated second, s/s, over the horizon: each timed run is cut
    /// into 16 stretches, and the fastest repeat of each stretch counts (so that
    /// another process briefly taking the core does not).
    pub wall_per_sim_s: Option<f64>,
    /// `max |E − E₀|` over the long horizon (every step), in
    /// [`AccuracyReport::energy_unit`]s; `None` if that run did not finish.
    pub energy_drift: Option<f64>,
    /// `E(T) − E₀` at the end of the long horizon, signed, in energy units.
    pub energy_end: Option<f64>,
    /// How it ended.
    pub status: Status,
}

/// The result of [`crate::accuracy`].
#[derive(Clone, Debug, PartialEq)]
pub struct AccuracyReport {
    /// The scene's name ([`crate::AccuracyOptions::title`]).
    pub title: String,
    /// Where the error is measured, s.
    pub horizon: f64,
    /// Over how long the energy drift is measured, s.
    pub long_horizon: f64,
    /// The conserved energy at the start, J (see [`crate::EnergyUnit`] for what it
    /// counts).
    pub initial_energy: f64,
    /// What energy drifts are divided by.
    pub energy_unit: EnergyUnit,
    /// Whether the scene has joint damping: then the energy falls physically and the
    /// drift is not purely the integrator's.
    pub dissipative: bool,
    /// The reference trajectory's convergence check.
    pub reference: ReferenceCheck,
    /// One row per (engine, dt), engines outer, in the options' order
    /// ([`crate::AccuracyOptions::engines`]).
    pub rows: Vec<Row>,
}

/// `-` for a missing value, else three significant digits.
fn sci(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.2e}"))
}

/// Energy values: plain with three decimals where readable, else scientific.
fn energy(v: Option<f64>) -> String {
    match v {
        None => "-".into(),
        Some(v) if v != 0.0 && v.abs() < 1e-2 => format!("{v:+.2e}"),
        Some(v) => format!("{v:+.3}"),
    }
}

fn csv_value(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| format!("{v:e}"))
}

impl AccuracyReport {
    /// The row of `engine` at `dt` (exact match of both).
    pub fn row(&self, engine: Engine, dt: f64) -> Option<&Row> {
        self.rows.iter().find(|r| r.engine == engine && r.dt == dt)
    }

    /// The CSV text: a header line, then one line per row. Columns: `engine`
    /// ([`Engine::label`]: `rk4`, `rapier-f64`, `rapier-f64-x4`, …), `dt`
    /// (s), `dt_label`, `error`, `wall_per_sim_s`, `energy_drift`, `energy_end` (both in
    /// energy units), `energy_unit_j` (the unit in J, the same on every line),
    /// `status`, `detail`. A missing value is an empty field.
    pub fn csv(&self) -> String {
        let mut out = String::from(
            "engine,dt,dt_label,error,wall_per_sim_s,energy_drift,energy_end,energy_unit_j,status,detail\n",
        );
        for r in &self.rows {
            // The detail is free text (a step error): quote it, doubling inner quotes.
            let detail = r.status.detail().replace('"', "\"\"");
            let _ = writeln!(
                out,
                "{},{:e},{},{},{},{},{},{:e},{},\"{detail}\"",
                r.engine.label(),
                r.dt,
                dt_label(r.dt),
                csv_value(r.error),
                csv_value(r.wall_per_sim_s),
                csv_value(r.energy_drift),
                csv_value(r.energy_end),
                self.energy_unit.joules,
                r.status.name(),
            );
        }
        out
    }

    /// Write [`AccuracyReport::csv`] to `path` (conventionally `accuracy.csv`).
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<(), ReportError> {
        let path = path.as_ref();
        std::fs::write(path, self.csv()).map_err(|source| ReportError::Io {
            path: path.to_owned(),
            source,
        })
    }

    /// A markdown section: what was measured, the reference check, then one table row
    /// per combination.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let unit = self.energy_unit.symbol();
        let r = &self.reference;
        let _ = writeln!(s, "### Accuracy: {}\n", self.title);
        let _ = writeln!(
            s,
            "- error: max over q and q̇ of |x − x_ref| at t = {} s; x_ref from RK4 at dt = {:.3e} s",
            self.horizon, r.dt_check
        );
        let verdict = match &r.failure {
            Some(f) => format!("**not converged**: {f}"),
            None if r.converged() => format!(
                "converged: agrees with dt = {:.3e} s to {:.1e} ≤ {:.0e}",
                r.dt, r.disagreement, r.tolerance
            ),
            None => format!(
                "**not converged**: differs from dt = {:.3e} s by {:.1e} > {:.0e}; \
                 errors below {:.0e} are marked",
                r.dt,
                r.disagreement,
                r.tolerance,
                crate::UNRESOLVED_FACTOR * r.disagreement
            ),
        };
        let _ = writeln!(s, "- reference check: {verdict}");
        let _ = writeln!(
            s,
            "- wall time: per simulated second, over {} s; per sixteenth of the run the fastest of the repeats counts",
            self.horizon
        );
        if self
            .rows
            .iter()
            .any(|r| matches!(r.engine, Engine::Rapier { .. }))
        {
            let _ = writeln!(
                s,
                "- rapier-f64: a rapier3d-f64 multibody stepped at the same dt (`-xN`: N \
                 substeps per step), measured against the same reference"
            );
        }
        let _ = writeln!(
            s,
            "- energy: over {} s, in {} (E0 = {:.4} J){}\n",
            self.long_horizon,
            self.energy_unit,
            self.initial_energy,
            if self.dissipative {
                "; the scene has damping, so part of the drift is physical"
            } else {
                ""
            }
        );
        let _ = writeln!(
            s,
            "| engine | dt | error at {h} s | wall s per sim s | max \\|E−E0\\| [{unit}] | E({l} s)−E0 [{unit}] | status |",
            h = self.horizon,
            l = self.long_horizon,
        );
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---|");
        for row in &self.rows {
            let status = match &row.status {
                Status::Diverged { time, .. } => format!("diverged at t = {time:.2} s"),
                Status::Skipped { estimated_s } => format!("skipped (≈ {estimated_s:.0} s)"),
                other => other.name().into(),
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {status} |",
                row.engine.label(),
                dt_label(row.dt),
                sci(row.error),
                sci(row.wall_per_sim_s),
                sci(row.energy_drift),
                energy(row.energy_end),
            );
        }
        s
    }
}
