//! The engine-neutral frame ([`plume::Frame`]) a [`Recorder`] fills from a world:
//! its joint state is the world's to the bit, its energy, momentum and link poses agree
//! with the reference algorithms (computed by separate code), and recording a frame
//! after the first allocates nothing (counted by a per-thread counting allocator).

mod common;
#[path = "common/allocations.rs"]
mod counting;

use counting::{allocations, Counting};

use common::{random_full_tree, random_gravity, random_tree, Extras, Rng};
use glam::{DMat3, DVec3};
use plume::{ArticulationId, ArticulationSpec, Body, Joint, LinkSpec, Recorder, World};

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// A world stepped a few times from a random state, so that q̈ and τ are non-zero.
fn stepped(spec: &ArticulationSpec, gravity: DVec3, rng: &mut Rng) -> (World, ArticulationId) {
    let mut world = World::new(gravity);
    let id = world.add_articulation(spec).unwrap();
    let qd: Vec<f64> = (0..world.nv(id)).map(|_| rng.uniform(-2.0, 2.0)).collect();
    world.set_qd(id, &qd).unwrap();
    for _ in 0..5 {
        world.step(1e-3).unwrap();
    }
    (world, id)
}

/// Two pendulums, the second following the first (`q₂ = −0.5·q₁ + 0.2`), under a
/// third link on the first: a tree whose poses need the full model.
fn mimic_tree() -> ArticulationSpec {
    let body = Body::new(
        1.3,
        DVec3::new(0.1, -0.4, 0.05),
        DMat3::from_diagonal(DVec3::new(0.02, 0.03, 0.04)),
    );
    ArticulationSpec::new()
        .link(
            LinkSpec::new("a", body, Joint::revolute(DVec3::Z))
                .q(0.4)
                .qd(1.0),
        )
        .link(
            LinkSpec::new(
                "b",
                body,
                Joint::revolute(DVec3::Z).at(DVec3::X, DVec3::ZERO),
            )
            .mimic("a", -0.5, 0.2),
        )
        .link(
            LinkSpec::new(
                "c",
                body,
                Joint::prismatic(DVec3::Y).at(DVec3::NEG_Y, DVec3::ZERO),
            )
            .parent("a")
            .q(0.3)
            .qd(-0.7),
        )
}

fn scenes() -> Vec<(String, ArticulationSpec, DVec3)> {
    let mut rng = Rng::new(17);
    let mut out = vec![(
        "mimic".to_owned(),
        mimic_tree(),
        DVec3::new(0.0, -9.81, 0.0),
    )];
    for k in 0..4 {
        let g = random_gravity(&mut rng);
        out.push((
            format!("1-dof tree {k}"),
            random_tree(&mut rng, 12, Extras::default()),
            g,
        ));
        let g = random_gravity(&mut rng);
        out.push((format!("full tree {k}"), random_full_tree(&mut rng, 12), g));
    }
    out
}

#[test]
fn a_frame_holds_the_worlds_state_and_the_reference_energy_momentum_and_poses() {
    let mut rng = Rng::new(5);
    for (name, spec, gravity) in scenes() {
        let (world, id) = stepped(&spec, gravity, &mut rng);
        let mut recorder = Recorder::new(&world, id);
        let frame = recorder.record(&world).clone();
        // Read by the same code as World's getters: equal to the bit.
        assert_eq!(frame.t, world.time(), "{name}");
        assert_eq!(frame.q, world.q(id), "{name}");
        assert_eq!(frame.qd, world.qd(id), "{name}");
        assert_eq!(frame.qdd, world.qdd(id), "{name}");
        assert_eq!(frame.tau, world.tau(id), "{name}");
        assert!(
            frame.qdd.iter().any(|&a| a != 0.0),
            "{name}: q̈ was computed"
        );
        // The sweep composes poses in the order reference::forward_kinematics does,
        // operation for operation (a root's `I·R` and `0 + I·p` are exact): equal.
        assert_eq!(frame.link_poses, world.link_poses(id), "{name}");
        // Energy and momentum: the same quantities summed another way (world-frame
        // point velocities against link-frame 6×6 inertias), so equal to round-off:
        // ~1e-15 relative per term over 12 links of O(1–100) J and kg·m/s; 1e-12 of
        // the magnitude leaves two orders of room and still catches a lost term.
        let reference = world.energy(id);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + b.abs());
        assert!(
            close(frame.energy.kinetic, reference.kinetic),
            "{name}: {frame:?} vs {reference:?}"
        );
        assert!(close(frame.energy.potential, reference.potential), "{name}");
        assert!(reference.kinetic > 0.1, "{name}: moving");
        let (linear, angular) = world.momentum(id);
        for (a, b) in [
            (frame.momentum.linear, linear),
            (frame.momentum.angular, angular),
        ] {
            for k in 0..3 {
                assert!(close(a[k], b[k]), "{name}: momentum {a} vs {b}");
            }
        }
    }
}

#[test]
fn recording_a_frame_after_the_first_allocates_nothing() {
    let mut rng = Rng::new(9);
    for (name, spec, gravity) in scenes() {
        let (mut world, id) = stepped(&spec, gravity, &mut rng);
        let mut recorder = Recorder::new(&world, id);
        recorder.record(&world);
        for _ in 0..3 {
            world.step(1e-3).unwrap();
            let before = allocations();
            let frame = recorder.record(&world);
            let made = allocations() - before;
            assert_eq!(made, 0, "{name}: recording allocated {made} times");
            assert_eq!(frame.t, world.time());
        }
    }
}
