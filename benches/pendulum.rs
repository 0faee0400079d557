//! One step (ABA + semi-implicit Euler, through the ECS gather/scatter) of the thesis
//! single and double pendulum. `cargo bench --bench pendulum`.

mod common;

use common::{criterion, thesis_pendulum, time_steps, world_of, DT};
use criterion::{criterion_group, criterion_main, Criterion};

fn pendulums(c: &mut Criterion) {
    let mut g = c.benchmark_group("pendulum_step");
    for (name, n) in [("single", 1), ("double", 2)] {
        let mut world = world_of(&thesis_pendulum(n), 1, DT);
        g.bench_function(name, |b| {
            b.iter_custom(|iters| time_steps(&mut world, DT, iters))
        });
    }
    g.finish();
}

criterion_group! { name = benches; config = criterion(); targets = pendulums }
criterion_main!(benches);
