//! A rapier world read through plume's [`Recorder`]: the frame holds what the
//! `RapierWorld` getters return (the same readers, so to the bit), its energy and
//! momentum agree with plume's reference formulas at rapier's state, and recording a
//! frame after the first allocates nothing (counted by a per-thread counting allocator).

mod common;
#[path = "../../../tests/common/allocations.rs"]
mod counting;

use counting::{allocations, Counting};

use common::{chain, floating_fixtures, thesis_pendulum};
use glam::DVec3;
use plume_core::{reference, ArticulationSpec, Recorder};
use plume_rapier::RapierWorld;

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn scenes() -> Vec<(String, ArticulationSpec, DVec3)> {
    let g = DVec3::new(0.0, -9.81, 0.0);
    let mut out = vec![
        ("double pendulum".to_owned(), thesis_pendulum(2, 2.356), g),
        ("chain".to_owned(), chain(8), g),
    ];
    // Free and ball joints, with forces on them.
    for (name, f) in floating_fixtures().into_iter().take(3) {
        out.push((name, f.spec(), f.gravity()));
    }
    out
}

#[test]
fn a_rapier_frame_holds_rapiers_state_and_plumes_energy_at_it() {
    for (name, spec, gravity) in scenes() {
        let (mut world, id) = RapierWorld::from_spec(&spec, gravity, 1.0 / 240.0).unwrap();
        for _ in 0..10 {
            world.step();
        }
        let mut recorder = Recorder::new(&world, id);
        let frame = recorder.record(&world).clone();
        assert_eq!(frame.t, world.time(), "{name}");
        assert_eq!(frame.q, world.q(id), "{name}");
        assert_eq!(frame.qd, world.qd(id), "{name}");
        assert_eq!(frame.qdd, world.qdd(id), "{name}");
        assert_eq!(frame.tau, world.tau(id), "{name}");
        assert_eq!(
            frame.link_poses,
            world.link_poses(id),
            "{name}: rapier's own poses"
        );
        assert!(frame.qd.iter().any(|&v| v != 0.0), "{name}: moving");
        // plume's formula at rapier's state, summed another way (see tests/frames.rs at
        // the workspace root): round-off, 1e-12 of the magnitude with room to spare.
        let model = world.model(id).unwrap();
        let e = reference::energy(model, gravity, &frame.q, &frame.qd);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + b.abs());
        assert!(close(frame.energy.kinetic, e.kinetic), "{name}");
        assert!(close(frame.energy.potential, e.potential), "{name}");
        let (linear, angular) = reference::momentum(model, &frame.q, &frame.qd);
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
fn recording_a_rapier_frame_after_the_first_allocates_nothing() {
    for (name, spec, gravity) in scenes() {
        let (mut world, id) = RapierWorld::from_spec(&spec, gravity, 1.0 / 240.0).unwrap();
        let mut recorder = Recorder::new(&world, id);
        recorder.record(&world);
        for _ in 0..3 {
            world.step();
            let before = allocations();
            recorder.record(&world);
            let made = allocations() - before;
            assert_eq!(made, 0, "{name}: recording allocated {made} times");
        }
    }
}
