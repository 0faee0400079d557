//! Linearise a double pendulum about its upright equilibrium with the analytical
//! derivatives of forward dynamics, the state-space model an LQR or MPC controller is
//! built from:
//!
//! ```text
//! d/dt [δq; δq̇] = A·[δq; δq̇] + B·δτ,   A = [[0, 1], [∂q̈/∂q, ∂q̈/∂q̇]],   B = [[0], [M⁻¹]]
//! ```
//!
//! then check the model: from a small tilt, one step of the linear model against a
//! step of the simulation.
//!
//! `cargo run --release --example derivatives`

use glam::{DMat3, DVec3};
use plume::{ArticulationSpec, Body, Integrator, Joint, LinkSpec, World};

fn main() {
    let cube = Body::new(
        1.0,
        DVec3::new(0.0, -std::f64::consts::FRAC_1_SQRT_2, 0.0),
        DMat3::from_diagonal(DVec3::splat(1.0 / 6.0)),
    );
    // Upright: the first joint turned by π, the second straight.
    let spec = ArticulationSpec::new()
        .link(LinkSpec::new("upper", cube, Joint::revolute(DVec3::Z)).q(std::f64::consts::PI))
        .link(
            LinkSpec::new(
                "lower",
                cube,
                Joint::revolute(DVec3::Z)
                    .at(DVec3::new(0.0, -std::f64::consts::SQRT_2, 0.0), DVec3::ZERO),
            )
            .parent("upper")
            .damping(0.05),
        );
    let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
    world.set_integrator(Integrator::Rk4);
    let id = world.add_articulation(&spec).expect("a valid articulation");

    let d = world.derivatives(id).expect("M is positive definite");
    let n = d.nv;
    println!("q̈ at the equilibrium: {:?}", d.qdd);
    for (name, m) in [
        ("∂q̈/∂q", &d.ddq_dq),
        ("∂q̈/∂q̇", &d.ddq_dqd),
        ("M⁻¹", &d.minv),
    ] {
        println!("{name}:");
        for row in m.chunks(n) {
            println!("  {row:+.4?}");
        }
    }

    // Tilt the upper link by 1 mrad and compare one 1 ms step of the linear model
    // (δq̇ ← δq̇ + dt·(∂q̈/∂q·δq + ∂q̈/∂q̇·δq̇)) with the simulation's.
    let (dt, tilt) = (1e-3, 1e-3);
    let mut q = world.q(id);
    q[0] += tilt;
    world.set_q(id, &q).unwrap();
    world.step(dt).unwrap();
    let predicted: Vec<f64> = (0..n).map(|i| dt * d.ddq_dq[i * n] * tilt).collect();
    println!("after one step from a {tilt} rad tilt:");
    let show = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:+.6e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!("  linear model q̇ = [{}]", show(&predicted));
    println!("  simulation   q̇ = [{}]", show(&world.qd(id)));
    println!("(they agree to second order in the tilt and first order in dt)");
}
