//! Cost of one step of each integrator on the thesis double pendulum (h = 1/60 s)
//! and a 64-link chain (h = 1 ms). `cargo bench --bench integrators`.

mod common;

use common::{chain, criterion, thesis_pendulum, time_steps, world_of, CHAIN_H, DT};
use criterion::{criterion_group, criterion_main, Criterion};
use plume::Integrator;

fn integrators(c: &mut Criterion) {
    for (scene, spec, h) in [
        ("double_pendulum", thesis_pendulum(2), DT),
        ("chain_64", chain(64, false), CHAIN_H),
    ] {
        let mut g = c.benchmark_group(format!("integrator_step/{scene}"));
        for integrator in Integrator::ALL {
            let mut world = world_of(&spec, 1, h);
            world.set_integrator(integrator);
            g.bench_function(integrator.name(), |b| {
                b.iter_custom(|iters| time_steps(&mut world, h, iters))
            });
        }
        g.finish();
    }
}

criterion_group! { name = benches; config = criterion(); targets = integrators }
criterion_main!(benches);
