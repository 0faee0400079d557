//! The sweep: every (engine, dt) combination measured against the reference.

use super::options::AccuracyOptions;
use super::reference::{self, ReferenceCheck};
use super::report::{AccuracyReport, Row, Status};
use super::run::{max_abs_diff, Run, Schedule};
use crate::energy::{EnergyMeter, EnergyUnit};
use crate::error::ReportError;
use crate::labels::dt_label;
use crate::progress::Tracker;
use crate::Engine;
use glam::DVec3;
use plume_core::{ArticulationSpec, Integrator};
use std::time::Instant;

/// When the reference did not converge, an error below this many times the reference's
/// own disagreement cannot be told from the reference's error: such rows are marked
/// [`Status::ReferenceNotConverged`]. The half-step disagreement estimates the
/// reference's error to within a small factor (it is round-off, amplified, once
/// truncation is negligible); 10 is a safe margin.
pub const UNRESOLVED_FACTOR: f64 = 10.0;

/// A timed run is cut into this many stretches, each timed on its own: the wall time
/// is the sum over stretches of the fastest repeat. 16 timer reads (~25 ns each) cost
/// nothing next to a run of ≥ 150 steps.
const TIMING_CHUNKS: u64 = 16;

/// Measure every engine of `options` (plume's integrators, then rapier3d-f64 at each
/// of `options.rapier_substeps`) at every dt on the articulation `spec` under
/// `gravity`: the state error at the horizon against plume's converged RK4 reference,
/// the wall time per simulated second (best of `options.repeats`), and the energy
/// drift over the long horizon. This is what `plume report accuracy` runs.
///
/// Step failures (divergence) are recorded in each row's [`Status`], not returned as
/// errors, and so is a scene rapier cannot build ([`Status::Unsupported`]); an error
/// means the spec or the options are invalid.
///
/// ```
/// use glam::{DMat3, DVec3};
/// use plume_core::{ArticulationSpec, Body, Integrator, Joint, LinkSpec};
/// use plume_report::{accuracy, AccuracyOptions};
///
/// let body = Body::new(1.0, DVec3::new(0.0, -1.0, 0.0), DMat3::from_diagonal(DVec3::splat(0.01)));
/// let spec = ArticulationSpec::new().link(LinkSpec::new("bob", body, Joint::revolute(DVec3::Z)).q(0.5));
/// let options = AccuracyOptions {
///     horizon: 0.5,
///     long_horizon: 1.0,
///     dts: vec![1.0 / 60.0, 1.0 / 120.0],
///     integrators: vec![Integrator::Rk4],
///     rapier_substeps: vec![],
///     ..AccuracyOptions::default()
/// };
/// let report = accuracy(&spec, DVec3::new(0.0, -9.81, 0.0), &options).unwrap();
/// assert!(report.reference.converged());
/// assert!(report.rows[1].error.unwrap() < report.rows[0].error.unwrap());
/// println!("{}", report.markdown());
/// ```
pub fn accuracy(
    spec: &ArticulationSpec,
    gravity: DVec3,
    options: &AccuracyOptions,
) -> Result<AccuracyReport, ReportError> {
    check_options(options)?;
    let start = Run::new(
        spec,
        gravity,
        Engine::Plume(Integrator::Rk4),
        dt_min(options),
    )?;
    let meter = EnergyMeter::new(start.model(), gravity);
    let (q0, qd0) = start.q_qd();
    let e0 = meter.energy(q0, qd0);
    // Wall time of one energy evaluation: the fastest of 5 batches of 32, as for the
    // steps (see `Run::seconds_per_step`).
    let per_energy = (0..5)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..32 {
                std::hint::black_box(meter.energy(q0, qd0));
            }
            t.elapsed().as_secs_f64() / 32.0
        })
        .fold(f64::INFINITY, f64::min);
    let unit = EnergyUnit::for_scene(spec, gravity, e0);
    let dt_min = dt_min(options);
    let engines = options.engines();
    let repeats = options.repeats.max(1) as u64;
    let work = |dt: f64| {
        repeats * Schedule::new(options.horizon, dt).steps()
            + Schedule::new(options.long_horizon, dt).steps()
    };
    let total = reference::planned_steps(options.horizon, dt_min)
        + engines.len() as u64 * options.dts.iter().map(|&dt| work(dt)).sum::<u64>();
    let mut tracker = Tracker::new(&options.progress, total);

    let (check, x_ref) = reference::reference(
        spec,
        gravity,
        options.horizon,
        dt_min,
        4.0 * options.budget_s,
        &mut tracker,
    )?;
    let sweep = Sweep {
        spec,
        gravity,
        options,
        meter: &meter,
        e0,
        unit: unit.joules,
        per_energy,
        x_ref: x_ref.as_deref(),
    };
    let mut rows = Vec::with_capacity(engines.len() * options.dts.len());
    for &engine in &engines {
        for &dt in &options.dts {
            rows.push(sweep.measure(engine, dt, &mut tracker)?);
        }
    }
    tracker.finish();
    flag_unresolved(&mut rows, &check);
    Ok(AccuracyReport {
        title: options.title.clone(),
        horizon: options.horizon,
        long_horizon: options.long_horizon,
        initial_energy: e0,
        energy_unit: unit,
        dissipative: spec
            .links
            .iter()
            .any(|l| l.damping.iter().flatten().any(|&c| c > 0.0)),
        reference: check,
        rows,
    })
}

fn dt_min(options: &AccuracyOptions) -> f64 {
    options.dts.iter().copied().fold(f64::INFINITY, f64::min)
}

fn check_options(o: &AccuracyOptions) -> Result<(), ReportError> {
    let bad = |what: String| Err(ReportError::Options(what));
    for (name, t) in [("horizon", o.horizon), ("long horizon", o.long_horizon)] {
        if !(t.is_finite() && t > 0.0) {
            return bad(format!("{name} must be finite and > 0 (got {t})"));
        }
    }
    if o.dts.is_empty() {
        return bad("no time step to sweep".into());
    }
    if let Some(dt) = o.dts.iter().find(|dt| !(dt.is_finite() && **dt > 0.0)) {
        return bad(format!("time step {dt} must be finite and > 0"));
    }
    if o.integrators.is_empty() && o.rapier_substeps.is_empty() {
        return bad("no engine to sweep".into());
    }
    if o.rapier_substeps.contains(&0) {
        return bad("rapier substeps must be ≥ 1 (got 0)".into());
    }
    if o.budget_s.is_nan() || o.budget_s <= 0.0 {
        return bad(format!("budget must be > 0 s (got {})", o.budget_s));
    }
    Ok(())
}

/// What every combination shares.
struct Sweep<'a> {
    spec: &'a ArticulationSpec,
    gravity: DVec3,
    options: &'a AccuracyOptions,
    meter: &'a EnergyMeter,
    e0: f64,
    unit: f64,
    /// Wall time of one energy evaluation, s.
    per_energy: f64,
    x_ref: Option<&'a [f64]>,
}

impl Sweep<'_> {
    fn run(&self, engine: Engine, dt: f64) -> Result<Run, ReportError> {
        Run::new(self.spec, self.gravity, engine, dt)
    }

    /// One row: timed runs over the horizon (the first also gives the error), then one
    /// untimed run over the long horizon for the energy.
    fn measure(&self, engine: Engine, dt: f64, tracker: &mut Tracker) -> Result<Row, ReportError> {
        let o = self.options;
        let label = engine.label();
        let stage = |what: &str| format!("{label} dt = {}: {what}", dt_label(dt));
        let short = Schedule::new(o.horizon, dt);
        let long = Schedule::new(o.long_horizon, dt);
        let repeats = o.repeats.max(1);
        let mut row = Row {
            engine,
            dt,
            error: None,
            wall_per_sim_s: None,
            energy_drift: None,
            energy_end: None,
            status: Status::Ok,
        };
        let work = repeats as u64 * short.steps() + long.steps();

        // A scene rapier cannot build (a mimic joint, say) is reported, not an error
        // of the whole sweep; plume's builder checked the spec already.
        let per_step = match self.calibrate(engine, dt) {
            Ok(s) => s,
            Err(ReportError::Rapier(e)) => {
                row.status = Status::Unsupported {
                    reason: e.to_string(),
                };
                tracker.advance(work, &stage("unsupported"));
                return Ok(row);
            }
            Err(e) => return Err(e),
        };
        let estimated_s = per_step * work as f64 + self.per_energy * long.steps() as f64;
        if estimated_s > o.budget_s {
            row.status = Status::Skipped { estimated_s };
            tracker.advance(work, &stage("skipped"));
            return Ok(row);
        }

        // Per chunk, the fastest repeat; summed. Another process that takes the core
        // for a moment slows one stretch of one repeat, and another repeat covers it.
        let mut best: Vec<f64> = Vec::new();
        let mut counted = 0;
        for i in 0..repeats {
            let mut run = self.run(engine, dt)?;
            let result = run.advance_timed(&short, TIMING_CHUNKS);
            tracker.advance(short.steps(), &stage("timing"));
            counted += short.steps();
            let times = match result {
                Ok(times) => times,
                Err(d) => {
                    row.status = Status::Diverged {
                        time: d.time,
                        reason: d.reason,
                    };
                    tracker.advance(work - counted, &stage("diverged"));
                    return Ok(row);
                }
            };
            if i == 0 {
                best = times;
                row.error = self.x_ref.map(|x| max_abs_diff(&run.state(), x));
            } else {
                for (b, t) in best.iter_mut().zip(times) {
                    *b = b.min(t);
                }
            }
        }
        row.wall_per_sim_s = Some(best.iter().sum::<f64>() / o.horizon);

        let mut run = self.run(engine, dt)?;
        let (mut max, mut last, mut since) = (0.0f64, self.e0, 0u64);
        let result = run.advance(&long, |q, qd| {
            last = self.meter.energy(q, qd);
            max = max.max((last - self.e0).abs());
            since += 1;
            if since == 1 << 12 {
                tracker.advance(since, &stage("energy"));
                counted += since;
                since = 0;
            }
        });
        tracker.advance(since, &stage("energy"));
        counted += since;
        match result {
            Ok(()) => {
                row.energy_drift = Some(max / self.unit);
                row.energy_end = Some((last - self.e0) / self.unit);
            }
            Err(d) => {
                row.status = Status::Diverged {
                    time: d.time,
                    reason: d.reason,
                };
                tracker.advance(work - counted, &stage("diverged"));
            }
        }
        Ok(row)
    }

    /// Wall time of one step, from a short run ([`Run::seconds_per_step`]).
    fn calibrate(&self, engine: Engine, dt: f64) -> Result<f64, ReportError> {
        Ok(self.run(engine, dt)?.seconds_per_step(dt))
    }
}

/// Mark the rows whose error the reference cannot resolve (see [`UNRESOLVED_FACTOR`]).
fn flag_unresolved(rows: &mut [Row], check: &ReferenceCheck) {
    if check.converged() {
        return;
    }
    for row in rows.iter_mut().filter(|r| r.status == Status::Ok) {
        let resolved = row.error.is_some_and(|e| {
            check.disagreement.is_finite() && e >= UNRESOLVED_FACTOR * check.disagreement
        });
        if !resolved {
            row.status = Status::ReferenceNotConverged;
        }
    }
}
