//! What a mimic joint costs (the target: a Panda step ≤ 1.3× the same arm with
//! the mimic finger fixed, a ratio within this run). `scenes/panda.urdf` as imported
//! (seven arm joints and the leading finger; the second finger mimics the first), and
//! the same robot with the second finger's joint made fixed, both started at the
//! "ready" pose with the joint limits taken out (the arm is not held, and stops it
//! falls onto would be timed too). Also 64 of each in lanes.
//! `cargo bench --bench mimic`.
//!
//! As in `limits.rs`, the ratio is also measured interleaved (blocks of steps of the
//! two worlds alternating, each round in the other order; the median is printed),
//! because criterion's two runs, one after the other, drift apart on a shared machine.

mod common;

use common::{criterion, time_steps, world_of, CHAIN_H};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use plume::{ArticulationSpec, Joint, Simd};

/// The Panda with its fingers half open, and the same arm with the mimic finger fixed.
fn pandas() -> (ArticulationSpec, ArticulationSpec) {
    let (with, fixed, _) = three_pandas();
    (with, fixed)
}

/// [`pandas`], and the arm with the second finger a joint of its own (9 dofs): the
/// mimic pass's own share of the cost is the ratio to this one.
fn three_pandas() -> (ArticulationSpec, ArticulationSpec, ArticulationSpec) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/panda.urdf");
    let mut spec = plume_scene::Scene::load(path)
        .expect("the shipped Panda loads")
        .spec;
    let ready = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785, 0.02];
    let mut moving = spec.links.iter_mut().filter(|l| l.mimic.is_none());
    for (l, q) in moving.by_ref().zip(ready) {
        l.q = vec![q];
    }
    // Unheld, the arm falls through its range within the timed blocks; stops engaged in
    // one world and not the other would time the stops (benches/limits.rs does that).
    for l in &mut spec.links {
        l.limit = None;
    }
    let mut fixed = spec.clone();
    let finger = fixed.links.iter_mut().find(|l| l.mimic.is_some()).unwrap();
    let origin = finger.joint.origin;
    finger.joint = Joint::fixed();
    finger.joint.origin = origin;
    finger.mimic = None;
    finger.damping = None;
    finger.limit = None;
    let mut free = spec.clone();
    let finger = free.links.iter_mut().find(|l| l.mimic.is_some()).unwrap();
    finger.mimic = None;
    (spec, fixed, free)
}

fn mimic(c: &mut Criterion) {
    println!(
        "CPU: {}; widest path: {}",
        common::cpu_name(),
        Simd::detected()
    );
    let (with, without) = pandas();
    for (name, count) in [("panda", 1), ("panda_x64", 64)] {
        let mut g = c.benchmark_group(name);
        g.throughput(Throughput::Elements(count as u64));
        for (case, spec) in [("finger_fixed", &without), ("finger_mimic", &with)] {
            let mut world = world_of(spec, count, CHAIN_H);
            g.bench_function(case, |b| {
                b.iter_custom(|iters| time_steps(&mut world, CHAIN_H, iters))
            });
        }
        g.finish();
    }
}

/// Median, over rounds, of the time ratio of a block of steps with the mimic finger to
/// one with the finger fixed, the two blocks run back to back in alternating order.
fn interleaved(_: &mut Criterion) {
    let (with, without, free) = three_pandas();
    let cases = [
        ("panda", "fixed finger", &without, 1, 500),
        ("panda_x64", "fixed finger", &without, 64, 20),
        ("panda", "finger of its own", &free, 1, 500),
    ];
    for (name, other, spec, count, block) in cases {
        let mut fixed = world_of(spec, count, CHAIN_H);
        let mut mimic = world_of(&with, count, CHAIN_H);
        let (median, low, high) = common::interleaved_ratio(&mut fixed, &mut mimic, block);
        println!(
            "{name}: mimic finger / {other}, interleaved over {} rounds of {block} \
             steps: median {median:.3} (quartiles {low:.3}–{high:.3})",
            common::ROUNDS
        );
    }
}

criterion_group! { name = benches; config = criterion(); targets = mimic, interleaved }
criterion_main!(benches);
