//! Energy drift of each integrator on the thesis double pendulum (45° and 135°) at
//! dt = 1/60 over 60 s, in units of m·g·L of one cube (6.94 J).
//!
//! `cargo run --release --example integrators`

use glam::{DMat3, DVec3};
use plume::{ArticulationSpec, Body, Integrator, Joint, LinkSpec, World};
use std::f64::consts::{FRAC_1_SQRT_2, SQRT_2};

fn main() {
    let cube = Body::new(
        1.0,
        DVec3::new(0.0, -FRAC_1_SQRT_2, 0.0),
        DMat3::from_diagonal(DVec3::splat(1.0 / 6.0)),
    );
    let mgl = 9.81 * FRAC_1_SQRT_2;
    println!(
        "{:<22} {:>14} {:>14}",
        "integrator", "45°: max|ΔE|", "135°: max|ΔE|"
    );
    for integrator in Integrator::ALL {
        let mut cells = Vec::new();
        for deg in [45.0f64, 135.0] {
            let spec = ArticulationSpec::new()
                .link(LinkSpec::new("upper", cube, Joint::revolute(DVec3::Z)).q(deg.to_radians()))
                .link(
                    LinkSpec::new(
                        "lower",
                        cube,
                        Joint::revolute(DVec3::Z).at(DVec3::new(0.0, -SQRT_2, 0.0), DVec3::ZERO),
                    )
                    .parent("upper"),
                );
            let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
            world.set_integrator(integrator);
            let id = world.add_articulation(&spec).expect("valid");
            let e0 = world.energy(id).total();
            let mut drift = 0.0f64;
            let mut status = String::new();
            for _ in 0..3600 {
                if let Err(e) = world.step(1.0 / 60.0) {
                    status = format!(" (stopped: {e})");
                    break;
                }
                drift = drift.max((world.energy(id).total() - e0).abs() / mgl);
            }
            cells.push(format!("{drift:.3e}{status}"));
        }
        println!(
            "{:<22} {:>14} {:>14}",
            integrator.name(),
            cells[0],
            cells[1]
        );
    }
}
