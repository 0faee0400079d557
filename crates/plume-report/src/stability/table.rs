//! The stability report as text: CSV (one line per run) and markdown (what was
//! measured, the scenes, a status grid, then every run).

use super::{short, StabilityReport, StabilityRow, StabilityStatus};
use crate::error::ReportError;
use crate::labels::dt_label;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn csv_value(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| format!("{v:e}"))
}

/// `-` for a missing value, else three significant digits.
fn sci(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.2e}"))
}

/// The time a run ended early, if it did.
fn stop_time(status: &StabilityStatus) -> Option<f64> {
    match status {
        StabilityStatus::Diverged { time, .. } | StabilityStatus::Skipped { time, .. } => {
            Some(*time)
        }
        _ => None,
    }
}

/// The short name of a step error's kind, for the grid: `non-finite qd`, `qd limit`
/// (no `|`: it would split a markdown table cell).
pub(super) fn error_kind(status: &StabilityStatus) -> String {
    use plume_core::StepError;
    match status {
        StabilityStatus::Diverged { error, .. } => match error {
            StepError::NonFinite { quantity, .. } => format!("non-finite {quantity}"),
            StepError::LimitExceeded { quantity, .. } => format!("{quantity} limit"),
            StepError::NotConverged { .. } => "no convergence".into(),
            StepError::StepTooSmall { .. } => "substep underflow".into(),
            StepError::InvalidDt(_) => "invalid dt".into(),
        },
        _ => String::new(),
    }
}

/// A grid cell: the status and its number.
fn cell(row: &StabilityRow) -> String {
    match &row.status {
        StabilityStatus::Stable => format!("stable {}", sci(row.energy_gain)),
        StabilityStatus::Drifting => format!("**drifting** {}", sci(row.energy_gain)),
        StabilityStatus::Diverged { time, .. } => {
            format!("**diverged** at {time:.2} s ({})", error_kind(&row.status))
        }
        StabilityStatus::Skipped {
            seconds_per_step, ..
        } => format!("skipped (~{} s/step)", short(*seconds_per_step)),
    }
}

impl StabilityReport {
    /// The CSV text: a header line, then one line per run. Columns: `scene`, `engine`
    /// ([`super::Engine::label`]), `dt` (s), `dt_label`, `horizon_s`, `status`
    /// ([`StabilityStatus::name`]), `stopped_at_s` (diverged or skipped runs),
    /// `energy_gain` and `energy_loss` (in energy scales), `energy_scale_j`,
    /// `energy_measure` (`from-e0` or `rise`), `max_qd`, `wall_s`, `steps`, `detail`. A
    /// missing value is an empty field.
    pub fn csv(&self) -> String {
        let mut out = String::from(
            "scene,engine,dt,dt_label,horizon_s,status,stopped_at_s,energy_gain,energy_loss,energy_scale_j,energy_measure,max_qd,wall_s,steps,detail\n",
        );
        for r in &self.rows {
            let scene = self
                .scene(&r.scene)
                .expect("every row's scene is summarised");
            // The detail is free text (a step error): quote it, doubling inner quotes.
            let detail = r.status.detail().replace('"', "\"\"");
            let _ = writeln!(
                out,
                "{},{},{:e},{},{:e},{},{},{},{},{:e},{},{},{:e},{},\"{detail}\"",
                r.scene,
                r.engine.label(),
                r.dt,
                dt_label(r.dt),
                r.horizon,
                r.status.name(),
                csv_value(stop_time(&r.status)),
                csv_value(r.energy_gain),
                csv_value(r.energy_loss),
                scene.energy_scale.joules,
                if scene.dissipative { "rise" } else { "from-e0" },
                csv_value(r.max_qd),
                r.wall_s,
                r.steps,
            );
        }
        out
    }

    /// Write [`StabilityReport::csv`] to `path` (conventionally `stability.csv`).
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<(), ReportError> {
        write_text(path.as_ref(), &self.csv())
    }

    /// Write `stability.csv`, `stability.md` ([`StabilityReport::markdown`]) and the
    /// grid chart (`stability.svg`, `stability.png`) into `dir`, created if missing.
    /// Returns the paths written.
    pub fn write(&self, dir: impl AsRef<Path>) -> Result<Vec<PathBuf>, ReportError> {
        let dir = dir.as_ref();
        let mut written = self.write_chart(dir)?;
        let csv = dir.join("stability.csv");
        self.write_csv(&csv)?;
        let md = dir.join("stability.md");
        write_text(&md, &self.markdown())?;
        written.extend([csv, md]);
        Ok(written)
    }

    /// The status grid alone: one line per scene × engine, one column per dt; each
    /// cell the status and the energy gain (in energy scales) or when it diverged.
    pub fn markdown_grid(&self) -> String {
        let mut s = String::from("| scene | engine |");
        for &dt in &self.dts {
            let _ = write!(s, " dt = {} |", dt_label(dt));
        }
        s.push_str("\n|---|---|");
        s.push_str(&"---|".repeat(self.dts.len()));
        s.push('\n');
        for scene in &self.scenes {
            for &engine in &self.engines {
                let _ = write!(s, "| {} | {} |", scene.name, engine.label());
                for &dt in &self.dts {
                    let text = self
                        .row(&scene.name, engine, dt)
                        .map_or(String::new(), cell);
                    let _ = write!(s, " {text} |");
                }
                s.push('\n');
            }
        }
        s
    }

    /// A markdown section: the definitions, the scenes and their energy scales, the
    /// status grid ([`StabilityReport::markdown_grid`]), then one line per run.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let dts: Vec<String> = self.dts.iter().map(|&dt| dt_label(dt)).collect();
        let _ = writeln!(
            s,
            "### Stability: {} stress scenes × {} engines × dt ∈ {{{}}} s\n",
            self.scenes.len(),
            self.engines.len(),
            dts.join(", ")
        );
        let _ = writeln!(
            s,
            "- **stable**: every step to the horizon finished and the energy gain stayed ≤ {tol} E_s; \
             **drifting**: every step finished but the energy gain exceeded {tol} E_s; \
             **diverged at t**: the step starting at t failed (non-finite state, |q̇| > {qd:e}, \
             no convergence, substep underflow); **skipped**: projected past the {b} s wall-time \
             budget of a run (runs at smaller dt of the same scene and engine are then not started)",
            tol = self.drift_tolerance,
            qd = self.max_qd,
            b = self.budget_s,
        );
        let _ = writeln!(
            s,
            "- energy gain: the energy the integrator created, max (E − E0) in conservative \
             scenes, the largest rise of E above its running minimum in dissipative ones \
             (damping, marked *rise*); E counts armature, springs and −τ·q; in units of the \
             scene's E_s (gravity span Σ m·g·d, initial kinetic and spring energy, |τ| × 1 rad \
             or m). Energy *lost* in a conservative scene, max (E0 − E), is listed but not \
             judged: damping an unresolved stiff mode is not instability"
        );
        let _ = writeln!(
            s,
            "- rapier-f64: a rapier3d-f64 multibody at the same h, one substep per step, \
             checked like plume after each step; wall time: stepping only\n"
        );
        let _ = writeln!(
            s,
            "| scene | links | dof | horizon [s] | E_s [J] | energy gain |"
        );
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---|");
        for sc in &self.scenes {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} |",
                sc.name,
                sc.links,
                sc.dof,
                sc.horizon,
                short(sc.energy_scale.joules),
                if sc.dissipative { "rise" } else { "E − E0" }
            );
        }
        s.push('\n');
        s.push_str(&self.markdown_grid());
        let _ = writeln!(
            s,
            "\n| scene | engine | dt | status | energy gain [E_s] | energy loss [E_s] | max \\|q̇\\| | wall [s] | steps |"
        );
        let _ = writeln!(s, "|---|---|---:|---|---:|---:|---:|---:|---:|");
        for r in &self.rows {
            let status = match &r.status {
                StabilityStatus::Diverged { time, .. } => {
                    format!("diverged at t = {time:.3} s ({})", error_kind(&r.status))
                }
                StabilityStatus::Skipped {
                    seconds_per_step, ..
                } => format!("skipped (too slow: ~{} s/step)", short(*seconds_per_step)),
                other => other.name().into(),
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {status} | {} | {} | {} | {} | {} |",
                r.scene,
                r.engine.label(),
                dt_label(r.dt),
                sci(r.energy_gain),
                sci(r.energy_loss),
                sci(r.max_qd),
                sci(Some(r.wall_s)),
                r.steps,
            );
        }
        s
    }
}

fn write_text(path: &Path, text: &str) -> Result<(), ReportError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| ReportError::Io {
            path: dir.to_owned(),
            source,
        })?;
    }
    std::fs::write(path, text).map_err(|source| ReportError::Io {
        path: path.to_owned(),
        source,
    })
}
