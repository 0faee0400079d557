//! The thesis double pendulum (two unit cubes hung corner to corner, first joint at
//! 45°) under semi-implicit Euler at dt = 1/60: prints the state and energy over time.
//!
//! `cargo run --release --example double_pendulum [seconds]`

use glam::{DMat3, DVec3};
use plume::{ArticulationSpec, Body, Joint, LinkSpec, World};

fn main() {
    let seconds: f64 = std::env::args()
        .nth(1)
        .map_or(60.0, |s| s.parse().expect("seconds"));
    let cube = Body::new(
        1.0,
        DVec3::new(0.0, -std::f64::consts::FRAC_1_SQRT_2, 0.0),
        DMat3::from_diagonal(DVec3::splat(1.0 / 6.0)),
    );
    let spec = ArticulationSpec::new()
        .link(
            LinkSpec::new("upper", cube, Joint::revolute(DVec3::Z)).q(std::f64::consts::FRAC_PI_4),
        )
        .link(
            LinkSpec::new(
                "lower",
                cube,
                Joint::revolute(DVec3::Z)
                    .at(DVec3::new(0.0, -std::f64::consts::SQRT_2, 0.0), DVec3::ZERO),
            )
            .parent("upper"),
        );
    let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
    let id = world.add_articulation(&spec).expect("valid articulation");
    let dt = 1.0 / 60.0;
    let mgl = 9.81 * std::f64::consts::FRAC_1_SQRT_2; // m·g·L of one cube, the energy unit
    let e0 = world.energy(id).total();
    println!(
        "{:>8} {:>12} {:>12} {:>12} {:>12} {:>12} {:>14}",
        "t [s]", "q1", "q2", "qd1", "qd2", "E [J]", "(E-E0)/mgL"
    );
    let steps = (seconds / dt).round() as u64;
    for i in 0..=steps {
        if i % 60 == 0 {
            let (q, qd, e) = (world.q(id), world.qd(id), world.energy(id).total());
            println!(
                "{:8.2} {:12.6} {:12.6} {:12.6} {:12.6} {:12.6} {:14.6}",
                world.time(),
                q[0],
                q[1],
                qd[0],
                qd[1],
                e,
                (e - e0) / mgl
            );
        }
        if i < steps {
            if let Err(err) = world.step(dt) {
                eprintln!("stopped: {err}");
                std::process::exit(3);
            }
        }
    }
}
