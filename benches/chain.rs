//! Chains of n = 1 … 1024 links, 1024 double pendulums in one world, and a plain vs a
//! damped chain. Throughput is in links: criterion's elem/s inverts to ns per
//! link-step. The chains step by 1 ms (see `common::CHAIN_H`), the pendulums by
//! 1/60 s. `cargo bench --bench chain`.

mod common;

use common::{chain, criterion, thesis_pendulum, time_steps, world_of, CHAIN_H, DT};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

fn chains(c: &mut Criterion) {
    let mut g = c.benchmark_group("chain_step");
    for n in (0..=10).map(|p| 1usize << p) {
        let mut world = world_of(&chain(n, false), 1, CHAIN_H);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter_custom(|iters| time_steps(&mut world, CHAIN_H, iters))
        });
    }
    g.finish();
}

fn many_pendulums(c: &mut Criterion) {
    let mut g = c.benchmark_group("double_pendulums_1024");
    let mut world = world_of(&thesis_pendulum(2), 1024, DT);
    g.throughput(Throughput::Elements(2048));
    g.bench_function("step", |b| {
        b.iter_custom(|iters| time_steps(&mut world, DT, iters))
    });
    g.finish();
}

fn damping(c: &mut Criterion) {
    let mut g = c.benchmark_group("chain64_damping");
    g.throughput(Throughput::Elements(64));
    for (name, damped) in [("plain", false), ("damped", true)] {
        let mut world = world_of(&chain(64, damped), 1, CHAIN_H);
        g.bench_function(name, |b| {
            b.iter_custom(|iters| time_steps(&mut world, CHAIN_H, iters))
        });
    }
    g.finish();
}

criterion_group! { name = benches; config = criterion(); targets = chains, many_pendulums, damping }
criterion_main!(benches);
