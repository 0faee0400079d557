//! Integrators: reference trajectories, convergence order, the adaptive tolerance,
//! and bounded energy for the symplectic implicit midpoint.

mod common;

use common::{fixture_dir, read_json, Scene};
use plume::{Integrator, World};

fn scene(name: &str) -> Scene {
    read_json(&fixture_dir().join("scenes").join(name))
}

fn read_traj(name: &str) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(fixture_dir().join("traj").join(name)).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

/// State `(q, qd)` after `t_end` seconds at step `dt` with `integrator`.
fn run(scene: &Scene, q0: Option<&[f64]>, integrator: Integrator, dt: f64, t_end: f64) -> Vec<f64> {
    let (mut world, id) = scene.world();
    if let Some(q0) = q0 {
        world.set_q(id, q0).unwrap();
    }
    world.set_integrator(integrator);
    let steps = (t_end / dt).round() as usize;
    for _ in 0..steps {
        world.step(dt).unwrap();
    }
    [world.q(id), world.qd(id)].concat()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn rk4_reproduces_the_reference_trajectories() {
    for (s, t) in [
        (
            "pendulum1_045deg.json",
            "pendulum1_045deg__pin_rk4_dt60.csv",
        ),
        (
            "pendulum2_045deg.json",
            "pendulum2_045deg__pin_rk4_dt60.csv",
        ),
    ] {
        let sc = scene(s);
        let (mut world, id) = sc.world();
        world.set_integrator(Integrator::Rk4);
        let dof = world.dof(id);
        let rows = read_traj(t);
        for (i, row) in rows.iter().take(301).enumerate() {
            let (q, qd) = (world.q(id), world.qd(id));
            for j in 0..dof {
                // Same map in f64 on both sides; 1e-9 rad over 5 s is the reference's bound.
                assert!((q[j] - row[1 + j]).abs() <= 1e-9, "{s} step {i} q{j}");
                assert!(
                    (qd[j] - row[1 + dof + j]).abs() <= 1e-8,
                    "{s} step {i} qd{j}"
                );
            }
            world.step(sc.dt).unwrap();
        }
    }
}

/// The slope of log(error) against log(dt) from a halving sweep.
fn observed_order(integrator: Integrator) -> f64 {
    // A smooth, non-chaotic case: the double pendulum at a small amplitude over 1 s.
    let sc = scene("pendulum2_045deg.json");
    let q0 = [0.3, -0.2];
    let reference = run(&sc, Some(&q0), Integrator::Rk4, 1.0 / 6400.0, 1.0);
    let check = run(&sc, Some(&q0), Integrator::Rk4, 1.0 / 12800.0, 1.0);
    // The reference must itself be converged far below the errors measured.
    assert!(max_diff(&reference, &check) < 1e-12);
    let dts = [1.0 / 50.0, 1.0 / 100.0, 1.0 / 200.0, 1.0 / 400.0];
    let errors: Vec<f64> = dts
        .iter()
        .map(|&dt| max_diff(&run(&sc, Some(&q0), integrator, dt, 1.0), &reference))
        .collect();
    let (lx, ly): (Vec<f64>, Vec<f64>) = dts
        .iter()
        .zip(&errors)
        .map(|(d, e)| (d.ln(), e.ln()))
        .unzip();
    let (mx, my) = (lx.iter().sum::<f64>() / 4.0, ly.iter().sum::<f64>() / 4.0);
    let slope = lx
        .iter()
        .zip(&ly)
        .map(|(x, y)| (x - mx) * (y - my))
        .sum::<f64>()
        / lx.iter().map(|x| (x - mx).powi(2)).sum::<f64>();
    println!("{}: errors {errors:?}, order {slope:.3}", integrator.name());
    slope
}

#[test]
fn convergence_orders() {
    // Least-squares slope over four halvings, within ±0.3 of the theoretical order.
    for (integrator, order) in [
        (Integrator::SemiImplicitEuler, 1.0),
        (Integrator::ExplicitEuler, 1.0),
        (Integrator::Rk4, 4.0),
        (Integrator::ImplicitMidpoint, 2.0),
        (Integrator::ImplicitEuler, 1.0),
        (Integrator::Gauss4, 4.0),
    ] {
        let p = observed_order(integrator);
        assert!(
            (p - order).abs() <= 0.3,
            "{}: order {p}, expected {order}",
            integrator.name()
        );
    }
}

#[test]
fn adaptive_integrator_meets_its_tolerance() {
    // The 45° double pendulum over 2 s at a coarse world step of 1/30 s: the global
    // error stays within a small multiple of the per-substep tolerance, and tightens
    // with it.
    let sc = scene("pendulum2_045deg.json");
    let reference = run(&sc, None, Integrator::Rk4, 1.0 / 12800.0, 2.0);
    for tol in [1e-6, 1e-8, 1e-10] {
        let got = run(
            &sc,
            None,
            Integrator::DormandPrince { tol },
            1.0 / 30.0,
            2.0,
        );
        let err = max_diff(&got, &reference);
        println!("dopri5 tol {tol:e}: error {err:.3e}");
        assert!(err <= 100.0 * tol, "tol {tol:e}: error {err:e}");
    }
}

#[test]
fn implicit_midpoint_keeps_energy_bounded_on_the_135_degree_double_pendulum() {
    // 10⁵ steps at dt = 1/60 (≈ 28 min of simulated time). A symplectic method has
    // no secular drift: the worst |ΔE| over the whole run stays within a small factor
    // of the worst over the first tenth, and far below semi-implicit Euler's.
    let sc = scene("pendulum2_045deg.json");
    let (mut world, id) = sc.world();
    world.set_q(id, &[135f64.to_radians(), 0.0]).unwrap();
    world.set_integrator(Integrator::ImplicitMidpoint);
    let mgl = 9.81 * std::f64::consts::FRAC_1_SQRT_2;
    let e0 = world.energy(id).total();
    let (mut early, mut all) = (0.0f64, 0.0f64);
    for i in 0..100_000 {
        world.step(1.0 / 60.0).unwrap();
        let de = ((world.energy(id).total() - e0) / mgl).abs();
        all = all.max(de);
        if i < 10_000 {
            early = early.max(de);
        }
    }
    println!("implicit midpoint, 135°: max |ΔE| first 10⁴ steps {early:.4}, all 10⁵ steps {all:.4} m·g·L");
    assert!(all <= 2.0 * early, "energy error grew: {early} then {all}");
    assert!(all < 1.0, "max |ΔE| = {all} m·g·L");
}

#[test]
fn gauss4_keeps_energy_bounded_at_fourth_order_on_the_135_degree_double_pendulum() {
    // 600 s at dt = 1/60 and 1/120: no secular drift (the worst |ΔE| over the whole run
    // within a small factor of the worst over the first tenth), and the bound shrinks
    // by the fourth power of the step.
    let mgl = 9.81 * std::f64::consts::FRAC_1_SQRT_2;
    let worst = |dt: f64| {
        let (mut world, id) = scene("pendulum2_045deg.json").world();
        world.set_q(id, &[135f64.to_radians(), 0.0]).unwrap();
        world.set_integrator(Integrator::Gauss4);
        let e0 = world.energy(id).total();
        let steps = (600.0 / dt).round() as usize;
        let (mut early, mut all) = (0.0f64, 0.0f64);
        for i in 0..steps {
            world.step(dt).unwrap();
            let de = ((world.energy(id).total() - e0) / mgl).abs();
            all = all.max(de);
            if i < steps / 10 {
                early = early.max(de);
            }
        }
        println!(
            "gauss4 at 1/{:.0}, 135°: max |ΔE| first 60 s {early:.2e}, 600 s {all:.2e} m·g·L",
            1.0 / dt
        );
        assert!(all <= 2.0 * early, "energy error grew: {early} then {all}");
        all
    };
    let (coarse, fine) = (worst(1.0 / 60.0), worst(1.0 / 120.0));
    // Measured: 2.9e-3 and 5.7e-5 m·g·L (implicit midpoint: 0.17 and 0.036). The
    // bounds leave a factor ~2 for the chaotic trajectory's other paths (rounding in a
    // different build changes which close passes the run makes).
    assert!(coarse < 6e-3, "max |ΔE| at 1/60 = {coarse} m·g·L");
    assert!(fine < 1.2e-4, "max |ΔE| at 1/120 = {fine} m·g·L");
    // Halving dt shrinks it by ≥ 2⁴ (measured ×50: 1/60 is not yet asymptotic).
    assert!(fine * 16.0 <= coarse, "{coarse} then {fine}");
}

#[test]
fn integrator_names_round_trip() {
    for i in Integrator::ALL {
        assert_eq!(i.name().parse::<Integrator>(), Ok(i));
    }
    assert!("verlet"
        .parse::<Integrator>()
        .unwrap_err()
        .contains("semi-implicit-euler"));
    let _ = World::new(glam::DVec3::ZERO); // every integrator is usable on any world
}
