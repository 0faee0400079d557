//! The cost of the derivatives of forward dynamics (`World::derivatives`: ∂q̈/∂q, ∂q̈/∂q̇
//! and M⁻¹) against one evaluation of q̈ (`World::forward`) on the same world, on the
//! benchmark chains (random-looking axes cycling through z, x and a skew one) and the
//! shipped Panda (7 arm joints and one finger; the mimic twin fixed). The ratio of
//! the two medians, in one run, is the figure of merit. `cargo bench --bench derivatives`.

mod common;

use common::{chain, criterion, world_of, CHAIN_H};
use criterion::{criterion_group, criterion_main, Criterion};
use plume::{ArticulationSpec, Joint, Simd, World};
use std::hint::black_box;

/// The shipped Panda at its ready pose, the mimic finger welded in place.
fn panda() -> ArticulationSpec {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/panda.urdf");
    let mut spec = plume_scene::Scene::load(path)
        .expect("the shipped Panda loads")
        .spec;
    let ready = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785, 0.02];
    for (l, q) in spec
        .links
        .iter_mut()
        .filter(|l| l.mimic.is_none())
        .zip(ready)
    {
        l.q = vec![q];
    }
    for l in &mut spec.links {
        l.limit = None;
        if l.mimic.is_some() {
            let origin = l.joint.origin;
            l.joint = Joint::fixed();
            l.joint.origin = origin;
            l.mimic = None;
            l.damping = None;
        }
    }
    spec
}

fn derivatives(c: &mut Criterion) {
    println!(
        "CPU: {}; widest path: {}",
        common::cpu_name(),
        Simd::detected()
    );
    let cases = [
        ("chain8", chain(8, true)),
        ("chain32", chain(32, true)),
        ("chain128", chain(128, true)),
        ("panda", panda()),
    ];
    for (name, spec) in cases {
        let mut g = c.benchmark_group(format!("derivatives_{name}"));
        let mut world: World = world_of(&spec, 1, CHAIN_H);
        let id = world.articulation_ids().next().unwrap();
        g.bench_function("forward", |b| {
            b.iter(|| black_box(&mut world).forward().unwrap())
        });
        g.bench_function("derivatives", |b| {
            b.iter(|| black_box(black_box(&mut world).derivatives(id).unwrap()))
        });
        g.finish();
    }
}

criterion_group! { name = benches; config = criterion(); targets = derivatives }
criterion_main!(benches);
