//! The accuracy sweep on the thesis double pendulum (two unit cubes hung corner to
//! corner, first joint at 45°), built by hand through plume-core.

use glam::{DMat3, DVec3};
use plume_core::{ArticulationSpec, Body, Integrator, Joint, LinkSpec};
use plume_report::{
    accuracy, AccuracyOptions, AccuracyReport, EnergyBasis, Engine, Progress, ProgressUpdate,
    ReportError, Status,
};
use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_4, SQRT_2};
use std::sync::{Arc, Mutex, OnceLock};

const GRAVITY: DVec3 = DVec3::new(0.0, -9.81, 0.0);

fn cube() -> Body {
    Body::new(
        1.0,
        DVec3::new(0.0, -FRAC_1_SQRT_2, 0.0),
        DMat3::from_diagonal(DVec3::splat(1.0 / 6.0)),
    )
}

fn double_pendulum(q1: f64) -> ArticulationSpec {
    let elbow = Joint::revolute(DVec3::Z).at(DVec3::new(0.0, -SQRT_2, 0.0), DVec3::ZERO);
    ArticulationSpec::new()
        .link(LinkSpec::new("upper", cube(), Joint::revolute(DVec3::Z)).q(q1))
        .link(LinkSpec::new("lower", cube(), elbow).parent("upper"))
}

const DTS: [f64; 3] = [1.0 / 60.0, 1.0 / 120.0, 1.0 / 240.0];

/// Every engine (plume's integrators, rapier with 1 and 4 substeps) at three dts over
/// 2 s, with the progress updates it sent. Shared by the tests below (computed once).
fn small_sweep() -> &'static (AccuracyReport, Vec<ProgressUpdate>) {
    static SWEEP: OnceLock<(AccuracyReport, Vec<ProgressUpdate>)> = OnceLock::new();
    SWEEP.get_or_init(|| {
        let updates = Arc::new(Mutex::new(Vec::new()));
        let sink = updates.clone();
        let options = AccuracyOptions {
            title: "double pendulum 45°".into(),
            horizon: 2.0,
            long_horizon: 2.0,
            dts: DTS.to_vec(),
            repeats: 1,
            progress: Progress::Callback(Arc::new(move |u| sink.lock().unwrap().push(u.clone()))),
            ..AccuracyOptions::default()
        };
        let report = accuracy(&double_pendulum(FRAC_PI_4), GRAVITY, &options).unwrap();
        let updates = updates.lock().unwrap().clone();
        (report, updates)
    })
}

fn error(report: &AccuracyReport, engine: impl Into<Engine>, dt: f64) -> f64 {
    let engine = engine.into();
    let row = report.row(engine, dt).unwrap();
    assert_eq!(row.status, Status::Ok, "{} at {dt}", engine.label());
    row.error.unwrap()
}

/// The engines of the default options, in report order.
fn engines() -> Vec<Engine> {
    AccuracyOptions::default().engines()
}

#[test]
fn errors_shrink_with_dt_at_each_integrators_order() {
    let (report, _) = small_sweep();
    // Halving dt divides a p-th order method's error by ~2^p in the asymptotic range.
    // Require ¾ of that: over 2 s from 45° the schemes are close to asymptotic at
    // 1/60 s (measured ratios: 1.85–1.93 semi-implicit Euler, 2.7–3.2 explicit Euler,
    // 4.0 implicit midpoint, 15.5–15.8 RK4).
    for (integrator, order) in [
        (Integrator::SemiImplicitEuler, 1),
        (Integrator::ExplicitEuler, 1),
        (Integrator::ImplicitMidpoint, 2),
        (Integrator::Rk4, 4),
    ] {
        let e: Vec<f64> = DTS
            .iter()
            .map(|&dt| error(report, integrator, dt))
            .collect();
        for pair in e.windows(2) {
            let ratio = pair[0] / pair[1];
            assert!(
                ratio > 0.75 * f64::from(1u32 << order),
                "{}: errors {e:?}, ratio {ratio}",
                integrator.name()
            );
        }
    }
    // Dormand–Prince adapts its own substeps to a per-step tolerance of 1e-8; a
    // smaller outer dt caps the substep, so the error shrinks but at no fixed order
    // (measured 5.5e-8, 1.4e-9, 4.0e-11). It must shrink and stay within 100× the
    // tolerance over 2 s.
    let dopri = Integrator::DormandPrince { tol: 1e-8 };
    let e: Vec<f64> = DTS.iter().map(|&dt| error(report, dopri, dt)).collect();
    assert!(e.windows(2).all(|p| p[1] < p[0]), "dopri5 errors {e:?}");
    assert!(e[0] < 1e-6, "dopri5 errors {e:?}");
}

#[test]
fn rapier_converges_to_plumes_reference() {
    // rapier3d-f64 is an independent engine: its multibody state converging to plume's
    // RK4 reference as dt → 0 checks both. Its scheme is first order: halving dt must
    // halve the error (measured ratios 2.000 at both halvings, errors 1.7e-2, 8.5e-3,
    // 4.3e-3 rad at 2 s); [1.8, 2.2] admits a slightly different but still first-order
    // scheme and refuses zeroth or second order.
    let (report, _) = small_sweep();
    let x1: Vec<f64> = DTS
        .iter()
        .map(|&dt| error(report, Engine::RAPIER, dt))
        .collect();
    for pair in x1.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!((1.8..2.2).contains(&ratio), "rapier errors {x1:?}");
    }
    // Four substeps of h/4 are four steps of h/4: rapier-f64-x4 at 1/60 ends where
    // rapier-f64 at 1/240 does (measured: the same bits). 1e-12 relative leaves room
    // for a summation order that differs between the two paths.
    let x4 = error(report, Engine::Rapier { substeps: 4 }, DTS[0]);
    assert!(
        (x4 - x1[2]).abs() <= 1e-12 * x1[2],
        "x4 {x4:e}, x1 at 1/240 {:e}",
        x1[2]
    );
}

#[test]
fn a_scene_rapier_cannot_build_is_reported_unsupported() {
    // A point-mass bob: plume simulates it (its joint's articulated inertia m·r² is
    // positive), rapier reads the zero moments as infinite and refuses it.
    let bob = Body::new(1.0, DVec3::new(0.0, -1.0, 0.0), DMat3::ZERO);
    let spec =
        ArticulationSpec::new().link(LinkSpec::new("bob", bob, Joint::revolute(DVec3::Z)).q(0.5));
    let options = AccuracyOptions {
        horizon: 0.5,
        long_horizon: 0.5,
        dts: vec![1.0 / 60.0],
        integrators: vec![Integrator::Rk4],
        rapier_substeps: vec![1],
        repeats: 1,
        ..AccuracyOptions::default()
    };
    let report = accuracy(&spec, GRAVITY, &options).unwrap();
    assert_eq!(report.rows[0].status, Status::Ok);
    let rapier = &report.rows[1];
    assert_eq!(rapier.engine, Engine::RAPIER);
    match &rapier.status {
        Status::Unsupported { reason } => assert!(reason.contains("\"bob\""), "{reason}"),
        other => panic!("expected unsupported, got {other:?}"),
    }
    assert_eq!((rapier.error, rapier.wall_per_sim_s), (None, None));
    assert!(report.csv().contains("rapier-f64,"), "{}", report.csv());
    assert!(
        report.markdown().contains("| unsupported |"),
        "{}",
        report.markdown()
    );
}

#[test]
fn reference_converges_on_the_45_degree_pendulum() {
    let (report, _) = small_sweep();
    let r = &report.reference;
    assert!(r.converged(), "{r:?}");
    assert_eq!(r.failure, None);
    assert!(r.disagreement <= 1e-10, "{r:?}");
    // The finest swept dt divided by 8 and 16.
    assert_eq!(r.dt, DTS[2] / 8.0);
    assert_eq!(r.dt_check, DTS[2] / 16.0);
}

#[test]
fn energy_unit_is_one_cube_mgl() {
    let (report, _) = small_sweep();
    let unit = &report.energy_unit;
    assert_eq!(
        unit.basis,
        EnergyBasis::MgL {
            link: "upper".into()
        }
    );
    // 1 kg · 9.81 m/s² · (√2/2 m) = 6.9367 J, computed the same way: equal to
    // round-off of two multiplications.
    assert!(
        (unit.joules - 9.81 * FRAC_1_SQRT_2).abs() < 1e-12,
        "{unit:?}"
    );
    assert_eq!(unit.symbol(), "m·g·L");
}

#[test]
fn csv_has_the_expected_columns_and_rows() {
    let (report, _) = small_sweep();
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("plume-report-csv");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("accuracy.csv");
    report.write_csv(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "engine,dt,dt_label,error,wall_per_sim_s,energy_drift,energy_end,energy_unit_j,status,detail"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let engines = engines();
    assert_eq!(rows.len(), engines.len() * DTS.len());
    for (row, (engine, dt)) in rows.iter().zip(
        engines
            .iter()
            .flat_map(|e| DTS.iter().map(move |dt| (e, dt))),
    ) {
        assert_eq!(row.len(), 10, "{row:?}");
        assert_eq!(row[0], engine.label());
        assert_eq!(row[1].parse::<f64>().unwrap(), *dt);
        assert_eq!(row[2], format!("1/{}", (1.0 / dt).round()));
        for value in &row[3..8] {
            let v: f64 = value.parse().unwrap_or_else(|_| panic!("{row:?}"));
            assert!(v.is_finite(), "{row:?}");
        }
        assert_eq!(row[8], "ok");
        assert_eq!(row[9], "\"\"");
    }
}

#[test]
fn charts_are_written_as_svg_and_png() {
    let (report, _) = small_sweep();
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("plume-report-charts");
    let written = report.write_charts(&dir).unwrap();
    assert_eq!(written.len(), 4);
    for name in ["accuracy", "energy"] {
        let png = std::fs::read(dir.join(format!("{name}.png"))).unwrap();
        assert!(png.len() > 10_000, "{name}.png is {} bytes", png.len());
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let svg = std::fs::read_to_string(dir.join(format!("{name}.svg"))).unwrap();
        assert!(svg.starts_with("<svg"), "{name}.svg");
        // Text was laid out: the title, the legend and the axis labels.
        assert!(
            svg.contains("double pendulum 45°"),
            "{name}.svg has no title"
        );
        for series in ["implicit-midpoint", "rapier-f64", "rapier-f64-x4"] {
            assert!(svg.contains(series), "{name}.svg has no legend {series}");
        }
    }
}

#[test]
fn markdown_has_one_table_line_per_row() {
    let (report, _) = small_sweep();
    let md = report.markdown();
    let table: Vec<&str> = md.lines().filter(|l| l.starts_with("| ")).collect();
    assert_eq!(table.len(), 1 + engines().len() * DTS.len(), "{md}");
    assert!(table[0].contains("error at 2 s"), "{md}");
    assert!(md.contains("| rk4 | 1/120 |"), "{md}");
    assert!(md.contains("| rapier-f64-x4 | 1/120 |"), "{md}");
    assert!(md.contains("reference check: converged"), "{md}");
}

#[test]
fn progress_counts_up_to_the_total() {
    let (_, updates) = small_sweep();
    let last = updates.last().expect("progress was reported");
    assert_eq!(last.done, last.total);
    assert!(updates.windows(2).all(|w| w[0].done <= w[1].done));
}

#[test]
fn semi_implicit_euler_at_60_hz_gains_2_3_mgl_over_60_s_from_45_degrees() {
    let options = AccuracyOptions {
        horizon: 1.0,
        long_horizon: 60.0,
        dts: vec![1.0 / 60.0],
        integrators: vec![Integrator::SemiImplicitEuler],
        rapier_substeps: vec![],
        repeats: 1,
        ..AccuracyOptions::default()
    };
    let report = accuracy(&double_pendulum(FRAC_PI_4), GRAVITY, &options).unwrap();
    let row = &report.rows[0];
    assert_eq!(row.status, Status::Ok);
    let end = row.energy_end.unwrap();
    let max = row.energy_drift.unwrap();
    // Measured with independent engines (Pinocchio's ABA and MuJoCo driving the same
    // map): E(60 s) − E0 = +2.2689 m·g·L. plume reproduces the map to round-off, so
    // 0.05 is generous; it only absorbs a different but equally correct summation
    // order in a future ABA.
    assert!((end - 2.2689).abs() < 0.05, "E(60) − E0 = {end} m·g·L");
    // The maximum over the run is at least the end value and, for this steady gain,
    // not much more (measured 2.35).
    assert!(max >= end && max < 2.5, "max |E − E0| = {max} m·g·L");
}

#[test]
fn divergence_is_recorded_as_a_status() {
    // A stiff joint spring under explicit Euler: the map multiplies the oscillation by
    // √(1 + ω²dt²) ≈ 67 per step at ω = 1000 rad/s, dt = 1/15 s, so it overflows
    // within a few hundred steps — well inside the 30 s horizon.
    let body = Body::new(1.0, DVec3::ZERO, DMat3::from_diagonal(DVec3::splat(1.0)));
    let spec = ArticulationSpec::new().link(
        LinkSpec::new("rotor", body, Joint::revolute(DVec3::Z))
            .q(0.1)
            .spring(1e6, 0.0),
    );
    let options = AccuracyOptions {
        horizon: 30.0,
        long_horizon: 30.0,
        dts: vec![1.0 / 15.0],
        integrators: vec![Integrator::ExplicitEuler],
        rapier_substeps: vec![],
        repeats: 1,
        ..AccuracyOptions::default()
    };
    let report = accuracy(&spec, GRAVITY, &options).unwrap();
    let row = &report.rows[0];
    match &row.status {
        Status::Diverged { time, reason } => {
            assert!(*time > 0.0 && *time < 30.0, "{time}");
            assert!(reason.contains("not finite"), "{reason}");
        }
        other => panic!("expected divergence, got {other:?}"),
    }
    assert_eq!(
        (row.error, row.wall_per_sim_s, row.energy_drift),
        (None, None, None)
    );
    assert!(report.markdown().contains("diverged at t = "));
}

#[test]
fn over_budget_combinations_are_skipped() {
    let options = AccuracyOptions {
        horizon: 1.0,
        long_horizon: 1.0,
        dts: vec![1.0 / 60.0, 1.0 / 120.0],
        repeats: 1,
        budget_s: 1e-12,
        ..AccuracyOptions::default()
    };
    let report = accuracy(&double_pendulum(FRAC_PI_4), GRAVITY, &options).unwrap();
    for row in &report.rows {
        assert!(
            matches!(row.status, Status::Skipped { estimated_s } if estimated_s > 0.0),
            "{row:?}"
        );
        assert_eq!(row.error, None);
    }
    // The reference could not afford 1/8 of the finest step either: it coarsened to
    // the finest step itself, which still converges loosely (RK4 error ~1e-7 at 1/120
    // over 1 s), so the check reports it.
    assert_eq!(report.reference.dt, 1.0 / 120.0);
    assert!(!report.reference.converged());
}

#[test]
fn conserved_energy_counts_springs_armature_and_constant_forces() {
    // A pendulum with a joint spring, armature and a constant torque: RK4 at 1/960 s
    // conserves E = T + V + ½aq̇² + ½k(q − rest)² − τq to 1e-12 m·g·L over 2 s
    // (measured); a missing term would show as an O(0.1–1) drift, so 1e-8 separates
    // the two with margin on both sides.
    let spec = ArticulationSpec::new().link(
        LinkSpec::new("arm", cube(), Joint::revolute(DVec3::Z))
            .q(0.8)
            .spring(20.0, 0.3)
            .armature(0.05)
            .tau(1.5),
    );
    let options = AccuracyOptions {
        horizon: 2.0,
        long_horizon: 2.0,
        dts: vec![1.0 / 960.0],
        integrators: vec![Integrator::Rk4],
        rapier_substeps: vec![],
        repeats: 1,
        ..AccuracyOptions::default()
    };
    let report = accuracy(&spec, GRAVITY, &options).unwrap();
    let drift = report.rows[0].energy_drift.unwrap();
    assert!(drift < 1e-8, "drift {drift} m·g·L");
    assert!(!report.dissipative);
}

#[test]
fn invalid_options_are_errors() {
    let spec = double_pendulum(FRAC_PI_4);
    let cases = [
        AccuracyOptions {
            horizon: 0.0,
            ..AccuracyOptions::default()
        },
        AccuracyOptions {
            dts: vec![],
            ..AccuracyOptions::default()
        },
        AccuracyOptions {
            dts: vec![1.0 / 60.0, f64::NAN],
            ..AccuracyOptions::default()
        },
        AccuracyOptions {
            integrators: vec![],
            rapier_substeps: vec![],
            ..AccuracyOptions::default()
        },
        AccuracyOptions {
            rapier_substeps: vec![4, 0],
            ..AccuracyOptions::default()
        },
    ];
    for options in cases {
        let err = accuracy(&spec, GRAVITY, &options).unwrap_err();
        assert!(matches!(err, ReportError::Options(_)), "{err}");
    }
    let empty = ArticulationSpec::new();
    let err = accuracy(&empty, GRAVITY, &AccuracyOptions::default()).unwrap_err();
    assert!(matches!(err, ReportError::Build(_)), "{err}");
}
