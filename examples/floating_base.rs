//! A free-floating base carrying a ball-jointed arm, in zero gravity: a thruster
//! pushes the base for the first second (an external force), then the system coasts.
//! Prints the base position, the arm's swing and the total momentum, which changes
//! only while the thruster fires (by force × time) and is constant afterwards.
//!
//! `cargo run --release --example floating_base`

use glam::{DMat3, DVec3};
use plume::{ArticulationSpec, Body, Integrator, Joint, LinkSpec, World};

fn main() {
    let base = Body::new(
        10.0,
        DVec3::ZERO,
        DMat3::from_diagonal(DVec3::new(0.4, 0.5, 0.6)),
    );
    let rod = Body::new(
        1.0,
        DVec3::new(0.0, 0.0, 0.5),
        DMat3::from_diagonal(DVec3::new(0.09, 0.09, 0.005)),
    );
    let spec = ArticulationSpec::new()
        // The base: a free joint (q = [x, y, z, qx, qy, qz, qw], q̇ = body twist).
        .link(LinkSpec::new("base", base, Joint::free()))
        // The arm: a ball joint on the base's top face, spinning about its own axis.
        .link(
            LinkSpec::new(
                "arm",
                rod,
                Joint::spherical().at(DVec3::new(0.0, 0.0, 0.3), DVec3::ZERO),
            )
            .parent("base")
            .qd([0.5, 0.0, 2.0]),
        );
    let mut world = World::new(DVec3::ZERO);
    world.set_integrator(Integrator::Rk4);
    let id = world.add_articulation(&spec).expect("a valid articulation");
    println!(
        "nq = {}, nv = {}: {:?}",
        world.nq(id),
        world.nv(id),
        world.dof_names(id)
    );
    let base_link = world.links(id)[0];
    // 20 N along +x through the base's centre of mass, world coordinates.
    world
        .set_external_force(base_link, DVec3::new(20.0, 0.0, 0.0), DVec3::ZERO, None)
        .expect("a finite force");
    let dt = 1e-3;
    println!("    t      base x   arm qw    |P| kg·m/s  |L| kg·m²/s");
    for step in 0..=3000 {
        if step == 1000 {
            world.clear_external_forces();
        }
        if step % 500 == 0 {
            let q = world.q(id);
            let (p, l) = world.momentum(id);
            println!(
                "{:5.2}  {:9.4}  {:7.4}  {:11.6}  {:11.6}",
                world.time(),
                q[0],
                q[10],
                p.length(),
                l.length()
            );
        }
        if step < 3000 {
            world.step(dt).expect("a bounded step");
        }
    }
}
