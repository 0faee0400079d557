//! Property tests over seeded random trees (proptest drives seed and size).

mod common;

use common::{random_gravity, random_tree, Extras, Rng};
use plume::{ArticulationSpec, World};
use proptest::prelude::*;
use std::collections::HashMap;

/// q̈ by link name.
fn qdd_by_name(spec: &ArticulationSpec, gravity: glam::DVec3) -> HashMap<String, f64> {
    let mut world = World::new(gravity);
    let id = world.add_articulation(spec).unwrap();
    world.forward().unwrap();
    world
        .joint_names(id)
        .into_iter()
        .zip(world.qdd(id))
        .collect()
}

/// The same links in another parent-before-child order: repeatedly take a random
/// link whose parent is already placed.
fn shuffled_topological(spec: &ArticulationSpec, rng: &mut Rng) -> ArticulationSpec {
    let mut left: Vec<_> = spec.links.clone();
    let mut placed: Vec<String> = Vec::new();
    let mut out = ArticulationSpec::new();
    while !left.is_empty() {
        let ready: Vec<usize> = (0..left.len())
            .filter(|&i| left[i].parent.as_ref().is_none_or(|p| placed.contains(p)))
            .collect();
        let pick = ready[rng.below(ready.len())];
        let link = left.remove(pick);
        placed.push(link.name.clone());
        out = out.link(link);
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn sibling_order_does_not_change_qdd(seed in any::<u64>(), n in 2usize..16) {
        let mut rng = Rng::new(seed);
        let extras = Extras { fixed: true, damping: true, spring: true, armature: true };
        let spec = random_tree(&mut rng, n, extras);
        let gravity = random_gravity(&mut rng);
        let a = qdd_by_name(&spec, gravity);
        let b = qdd_by_name(&shuffled_topological(&spec, &mut rng), gravity);
        let scale = a.values().fold(1.0f64, |m, x| m.max(x.abs()));
        for (name, qdd) in &a {
            // Reordering siblings reorders the sums into their parent: round-off only,
            // ~1e-15 relative per addition; 1e-11 leaves room for cond(M) up to ~1e4.
            prop_assert!((qdd - b[name]).abs() <= 1e-11 * scale, "{name}: {qdd} vs {}", b[name]);
        }
    }

    #[test]
    fn valid_input_gives_finite_output(seed in any::<u64>(), n in 1usize..24, steps in 1usize..50) {
        let mut rng = Rng::new(seed);
        let spec = random_tree(&mut rng, n, Extras { fixed: true, damping: true, spring: true, armature: true });
        let mut world = World::new(random_gravity(&mut rng));
        let id = world.add_articulation(&spec).unwrap();
        world.forward().unwrap();
        prop_assert!(world.qdd(id).iter().all(|x| x.is_finite()));
        // Every step succeeds: a world's default limits are finiteness alone, and
        // nothing in these trees can overflow f64 within 50 steps of 1 ms (that takes
        // growth by ~1e6 per step; the stiffest mode, a spring of ≤ 20 N·m/rad or a
        // damper of ≤ 2 N·m·s/rad on ≥ 4e-4 kg·m², has h·ω ≤ 0.23 and h·c/I ≤ 5).
        for k in 0..steps {
            let stepped = world.step(1e-3);
            prop_assert!(stepped.is_ok(), "step {k}: {stepped:?}");
        }
        let state = [world.q(id), world.qd(id), world.qdd(id)].concat();
        prop_assert!(state.iter().all(|x| x.is_finite()));
    }
}
