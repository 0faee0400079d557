//! The implicit schemes (backward Euler, implicit midpoint, 2-stage Gauss–Legendre)
//! end each step on the root of their own equations, checked with plume's `forward`
//! at the end (or middle, or stage) states: whatever Jacobian the Newton iteration
//! uses, the root is what must be right.

mod common;

use common::Rng;
use plume::{ArticulationId, Integrator, World};

fn scaled(x: &[f64], s: f64) -> Vec<f64> {
    x.iter().map(|x| s * x).collect()
}

fn max_abs(x: impl IntoIterator<Item = f64>) -> f64 {
    x.into_iter().fold(0.0, |a, x| a.max(x.abs()))
}

/// q̈ of the articulation at `(q, q̇)` (its τ as set), leaving it there.
fn qdd_at(world: &mut World, id: ArticulationId, q: &[f64], qd: &[f64]) -> Vec<f64> {
    world.set_q(id, q).unwrap();
    world.set_qd(id, qd).unwrap();
    world.forward().unwrap();
    world.qdd(id)
}

#[test]
fn each_implicit_step_lands_on_the_root_of_its_equation() {
    // Random trees with every joint kind and component (free or spherical roots,
    // damping, springs, armature, τ, external forces), 2–13 links (so 6 to ~40
    // unknowns: below 10 the Newton matrix comes from differences, from 10 from the
    // derivative sweeps), at dt = 1/60.
    let mut rng = Rng::new(0x1A9E);
    let h = 1.0 / 60.0;
    for trial in 0..12 {
        let n = 2 + trial;
        for integrator in [Integrator::ImplicitEuler, Integrator::ImplicitMidpoint] {
            let mut world = World::new(common::random_gravity(&mut rng));
            let id = world
                .add_articulation(&common::random_full_tree(&mut rng, n))
                .unwrap();
            let nv = world.nv(id);
            let qd: Vec<f64> = (0..nv).map(|_| rng.uniform(-2.0, 2.0)).collect();
            let tau: Vec<f64> = (0..nv).map(|_| rng.uniform(-3.0, 3.0)).collect();
            world.set_qd(id, &qd).unwrap();
            world.set_tau(id, &tau).unwrap();
            world.set_integrator(integrator);
            let (q0, qd0) = (world.q(id), world.qd(id));
            world.step(h).unwrap();
            let (q1, qd1) = (world.q(id), world.qd(id));
            // u: the velocity the step solved for; the state q̈ is taken at.
            let (u, theta) = match integrator {
                Integrator::ImplicitEuler => (qd1.clone(), 1.0),
                _ => (
                    qd0.iter().zip(&qd1).map(|(a, b)| 0.5 * (a + b)).collect(),
                    0.5,
                ),
            };
            let at = common::integrate(&world, id, &q0, &scaled(&u, theta * h));
            let q_end = common::integrate(&world, id, &q0, &scaled(&u, h));
            let qdd = qdd_at(&mut world, id, &at, &u);
            let residual = max_abs((0..nv).map(|i| u[i] - qd0[i] - theta * h * qdd[i]));
            let moved = max_abs(q_end.iter().zip(&q1).map(|(a, b)| a - b));
            let scale = 1.0 + max_abs(u.iter().copied());
            println!(
                "{} tree {trial} ({n} links): |R| = {residual:.1e}, |q₁ − q₀ ⊕ h·u| = {moved:.1e}",
                integrator.name()
            );
            // The iteration stops when its update is below 1e-12·(1 + |u|); the update
            // of a converging Newton iteration bounds the residual left times |∂R/∂u|,
            // of order 1 here (h·|∂q̈/∂q̇| and h²·|∂q̈/∂q| ≲ 1 at dt = 1/60), and q̈ is
            // recomputed in a fresh world: 1e-10 leaves two orders for both.
            assert!(
                residual <= 1e-10 * scale,
                "{}: residual {residual:e}",
                integrator.name()
            );
            // The end configuration is q₀ ⊕ h·u to rounding (unit quaternions).
            assert!(
                moved <= 1e-13 * scale,
                "{}: q₁ off by {moved:e}",
                integrator.name()
            );
        }
    }
}

#[test]
fn each_gauss4_step_lands_on_the_root_of_its_stage_equations() {
    // Random trees of 1-dof joints with every component, 2–13 links (4 to 26 stage
    // unknowns), at dt = 1/60. For 1-dof joints the two stage velocities follow from
    // the step's ends: q₁ − q₀ = h·(V₁ + V₂)/2 and q̇₁ − q̇₀ = √3·(V₂ − V₁). Each must
    // solve Vᵢ = q̇₀ + h·Σⱼ aᵢⱼ·q̈(Qⱼ, Vⱼ) with Qᵢ = q₀ + h·Σⱼ aᵢⱼVⱼ.
    let r = 3f64.sqrt() / 6.0;
    let a = [[0.25, 0.25 - r], [0.25 + r, 0.25]];
    let mut rng = Rng::new(0x6A55);
    let h = 1.0 / 60.0;
    let extras = common::Extras {
        damping: true,
        spring: true,
        armature: true,
        fixed: true,
    };
    for trial in 0..12 {
        let n = 2 + trial;
        let mut world = World::new(common::random_gravity(&mut rng));
        let id = world
            .add_articulation(&common::random_tree(&mut rng, n, extras))
            .unwrap();
        let nv = world.nv(id);
        world.set_integrator(Integrator::Gauss4);
        let (q0, qd0) = (world.q(id), world.qd(id));
        world.step(h).unwrap();
        let (q1, qd1) = (world.q(id), world.qd(id));
        let mean: Vec<f64> = (0..nv).map(|i| (q1[i] - q0[i]) / h).collect();
        let half_gap: Vec<f64> = (0..nv)
            .map(|i| (qd1[i] - qd0[i]) / 3f64.sqrt() / 2.0)
            .collect();
        let v = [0, 1].map(|s| -> Vec<f64> {
            let sign = if s == 0 { -1.0 } else { 1.0 };
            (0..nv).map(|i| mean[i] + sign * half_gap[i]).collect()
        });
        let stage_q = |i: usize| -> Vec<f64> {
            (0..nv)
                .map(|c| q0[c] + h * (a[i][0] * v[0][c] + a[i][1] * v[1][c]))
                .collect()
        };
        let f = [0, 1].map(|i| qdd_at(&mut world, id, &stage_q(i), &v[i]));
        let residual = max_abs((0..2).flat_map(|i| {
            let (v, f) = (&v, &f);
            let qd0 = &qd0;
            (0..nv).map(move |c| v[i][c] - qd0[c] - h * (a[i][0] * f[0][c] + a[i][1] * f[1][c]))
        }));
        let scale = 1.0 + max_abs(v.iter().flatten().copied());
        println!("gauss4 tree {trial} ({n} links): |R| = {residual:.1e}");
        // As for the one-stage schemes (1e-10 against a stopping update of
        // 1e-12·(1 + |V|)); recovering the stages from q₁ − q₀ divides its rounding
        // (~1e-16·|q|) by h, ~1e-14 here, well inside.
        assert!(
            residual <= 1e-10 * scale,
            "tree {trial}: residual {residual:e}"
        );
    }
}

#[test]
fn absurd_steps_make_the_newton_solve_give_up_with_an_error() {
    // The double pendulum from 135° at steps of seconds and rates far past anything
    // physical: the solve must end in NotConverged (or a clean non-finite error), never
    // an Ok step with a non-finite state, and implicit midpoint must give up on at
    // least one of these (as the Python bindings' error test expects).
    let scene = plume_scene::Scene::load("scenes/double_pendulum_135.toml").unwrap();
    let mut gave_up = 0;
    let implicit = [
        Integrator::ImplicitMidpoint,
        Integrator::ImplicitEuler,
        Integrator::Gauss4,
    ];
    for integrator in implicit {
        for (dt, qd) in [(0.5, 50.0), (5.0, 0.0), (50.0, 1e3), (50.0, 1e6)] {
            let (mut world, id) = scene.build().unwrap();
            world.set_integrator(integrator);
            world.set_qd(id, &[qd, -qd]).unwrap();
            for _ in 0..5 {
                match world.step(dt) {
                    Ok(()) => assert!(world
                        .q(id)
                        .iter()
                        .chain(&world.qd(id))
                        .all(|x| x.is_finite())),
                    Err(e) => {
                        println!("{} dt {dt} q̇ {qd}: {e}", integrator.name());
                        let midpoint = integrator == Integrator::ImplicitMidpoint;
                        gave_up +=
                            usize::from(midpoint && e.to_string().contains("did not converge"));
                        break;
                    }
                }
            }
        }
    }
    assert!(
        gave_up > 0,
        "no configuration made the midpoint's Newton solve fail"
    );
}
