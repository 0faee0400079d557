//! Threads: `World::step` on 1 and 2 threads, for 4096 thesis double pendulums (eight
//! groups of 512, shared out over the threads) and for a single double pendulum and a
//! single 64-link chain (by 1 ms; one group each, stepped on the calling thread whatever the
//! thread count: they must not get slower for having threads). Semi-implicit Euler.
//! Besides criterion's times, each case prints the ratio of its 1-thread time to its
//! 2-thread time, measured interleaved. `cargo bench --bench threads`.

mod common;

use common::{
    chain, criterion, interleaved_ratio_at, thesis_pendulum, time_steps, world_of, CHAIN_H, DT,
};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

fn threads(c: &mut Criterion) {
    println!(
        "CPU: {}; {} threads available",
        common::cpu_name(),
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    // (name, spec, copies, step, steps per timed block of the ratio, rounds). A block
    // starts from a state written back (`time_steps`), whose gather from the ECS is on
    // one thread: 400 steps of the batch make it ~1 % of the block.
    let cases = [
        (
            "double_pendulums_4096",
            thesis_pendulum(2),
            4096,
            DT,
            400,
            61,
        ),
        ("double_pendulum", thesis_pendulum(2), 1, DT, 20_000, 301),
        ("chain_64", chain(64, false), 1, CHAIN_H, 1000, 301),
    ];
    for (name, spec, count, dt, block, rounds) in cases {
        let mut worlds = [1, 2].map(|t| {
            let mut w = world_of(&spec, count, dt);
            w.set_threads(t);
            w
        });
        let mut g = c.benchmark_group(name);
        g.throughput(Throughput::Elements((count * spec.links.len()) as u64));
        for w in &mut worlds {
            let t = w.threads();
            g.bench_with_input(BenchmarkId::new("threads", t), &t, |b, _| {
                b.iter_custom(|iters| time_steps(w, dt, iters))
            });
        }
        g.finish();
        let [one, two] = &mut worlds;
        let parallel = two.parallel_steps() > 0;
        let (median, lo, hi) = interleaved_ratio_at(two, one, dt, block, rounds);
        println!(
            "{name}: 1-thread time / 2-thread time = {median:.3} (quartiles {lo:.3}–{hi:.3}); \
             the 2-thread world {}",
            if parallel {
                "ran on the pool"
            } else {
                "stayed on the calling thread"
            }
        );
    }
}

criterion_group! { name = benches; config = criterion(); targets = threads }
criterion_main!(benches);
