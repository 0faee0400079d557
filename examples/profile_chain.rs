//! A fixed amount of stepping work for profilers: `N` thesis cubes in a chain (all
//! joints about z), stepped `STEPS` times at dt = 1e-4. Prints the mean wall time per
//! step; run it under `perf record` or `valgrind --tool=callgrind` to see where a
//! step's time goes (callgrind's instruction counts repeat exactly run to run).
//!
//! `cargo run --release --example profile_chain -- [N=1] [STEPS=2000000/N] [COPIES=1] [AXES=z]`
//! (COPIES chains side by side in one world; AXES `mixed` cycles the joint axes through
//! z, x and a skew axis, as the `chain` benchmark does, for the general 3D path).

use glam::{DMat3, DVec3};
use plume::{ArticulationSpec, Body, Joint, LinkSpec, World};
use std::f64::consts::{FRAC_1_SQRT_2, SQRT_2};

fn main() {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let mixed = argv.get(3).is_some_and(|a| a == "mixed");
    let mut args = argv
        .iter()
        .take(3)
        .map(|s| s.parse::<usize>().expect("a whole number"));
    let n = args.next().unwrap_or(1).max(1);
    let steps = args.next().unwrap_or(2_000_000 / n);
    let copies = args.next().unwrap_or(1).max(1);
    let cube = Body::new(
        1.0,
        DVec3::new(0.0, -FRAC_1_SQRT_2, 0.0),
        DMat3::from_diagonal(DVec3::splat(1.0 / 6.0)),
    );
    let axes = [DVec3::Z, DVec3::X, DVec3::new(1.0, 0.0, 1.0).normalize()];
    let mut spec = ArticulationSpec::new();
    for i in 0..n {
        let at = DVec3::new(0.0, if i == 0 { 0.0 } else { -SQRT_2 }, 0.0);
        let mut link = LinkSpec::new(
            format!("l{i}"),
            cube,
            Joint::revolute(if mixed { axes[i % 3] } else { DVec3::Z }).at(at, DVec3::ZERO),
        )
        .q(0.1);
        if i > 0 {
            link = link.parent(format!("l{}", i - 1));
        }
        spec = spec.link(link);
    }
    let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
    for _ in 0..copies {
        world.add_articulation(&spec).expect("valid chain");
    }
    let start = std::time::Instant::now();
    for _ in 0..steps {
        // A failed (diverged) step does the same work; keep timing.
        let _ = world.step(1e-4);
    }
    println!(
        "{:.1} ns/step",
        start.elapsed().as_nanos() as f64 / steps as f64
    );
}
