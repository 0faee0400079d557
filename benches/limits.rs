//! What joint limits cost when no joint reaches its end (the target: ≤ 1.05× the
//! same scene without limits, a ratio within this run). Each scene is run with and
//! without a limit of ±10 rad on every joint, far outside the motion: the thesis double
//! pendulum, a 16-link chain, and 64 double pendulums in lanes.
//! `cargo bench --bench limits`.
//!
//! A step of the double pendulum takes ~250 ns, and on a shared machine criterion's two
//! runs, one after the other, drift apart by ±40 % between repeats. The ratio is
//! therefore also measured interleaved: blocks of steps of the two worlds alternate
//! (each round in the other order) and the median of the rounds' ratios is printed.

mod common;

use common::{chain, criterion, thesis_pendulum, time_steps, world_of, CHAIN_H};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use plume::{ArticulationSpec, JointLimit, Simd};

/// `spec` with every joint limited to ±10 rad (never reached by these scenes).
fn limited(spec: &ArticulationSpec) -> ArticulationSpec {
    ArticulationSpec {
        links: spec
            .links
            .iter()
            .map(|l| l.clone().limit(JointLimit::new(-10.0, 10.0)))
            .collect(),
    }
}

fn limits(c: &mut Criterion) {
    println!(
        "CPU: {}; widest path: {}",
        common::cpu_name(),
        Simd::detected()
    );
    for (name, spec, count, links) in [
        ("double_pendulum", thesis_pendulum(2), 1, 2),
        ("chain_16", chain(16, false), 1, 16),
        ("double_pendulum_x64", thesis_pendulum(2), 64, 128),
    ] {
        let mut g = c.benchmark_group(name);
        g.throughput(Throughput::Elements(links));
        // One after the other in the same run; repeat the run to see the machine drift.
        for (case, spec) in [("without", spec.clone()), ("with_limits", limited(&spec))] {
            let mut world = world_of(&spec, count, CHAIN_H);
            g.bench_function(case, |b| {
                b.iter_custom(|iters| time_steps(&mut world, CHAIN_H, iters))
            });
        }
        g.finish();
    }
}

/// Median, over rounds, of the time ratio of a block of steps with limits to one
/// without, the two blocks run back to back in alternating order.
fn interleaved(_: &mut Criterion) {
    for (name, spec, count, block) in [
        ("double_pendulum", thesis_pendulum(2), 1, 2000),
        ("chain_16", chain(16, false), 1, 300),
        ("double_pendulum_x64", thesis_pendulum(2), 64, 200),
    ] {
        let mut without = world_of(&spec, count, CHAIN_H);
        let mut with = world_of(&limited(&spec), count, CHAIN_H);
        let (median, low, high) = common::interleaved_ratio(&mut without, &mut with, block);
        println!(
            "{name}: with limits / without, interleaved over {} rounds of {block} steps: \
             median {median:.3} (quartiles {low:.3}–{high:.3})",
            common::ROUNDS
        );
    }
}

criterion_group! { name = benches; config = criterion(); targets = limits, interleaved }
criterion_main!(benches);
