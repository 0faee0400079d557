//! Same-shape batches on each code path of the passes, in one run: 1024 thesis double
//! pendulums, 1024 copies of `scenes/motorised_arm.toml` (prismatic + revolute,
//! damping, spring, armature, τ) and 1024 of `scenes/ragdoll.toml` (free pelvis, ball
//! and revolute joints, damping), stepped by semi-implicit Euler. Throughput is in
//! links: criterion's elem/s inverts to ns per link-step. A path this CPU lacks is
//! reported as skipped. `cargo bench --bench lanes`.

mod common;

use common::{criterion, thesis_pendulum, time_steps, world_of, DT};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use plume::{ArticulationSpec, Simd};

/// A shipped scene's articulation and step, as its file describes them.
fn shipped(name: &str) -> (ArticulationSpec, f64) {
    let path = format!("{}/scenes/{name}", env!("CARGO_MANIFEST_DIR"));
    let scene = plume_scene::Scene::load(&path).expect("the shipped scene loads");
    (scene.spec, scene.dt)
}

fn batches(c: &mut Criterion) {
    println!(
        "CPU: {}; widest path: {}",
        common::cpu_name(),
        Simd::detected()
    );
    let (arm, arm_dt) = shipped("motorised_arm.toml");
    let (ragdoll, ragdoll_dt) = shipped("ragdoll.toml");
    let ragdoll_links = ragdoll.links.len() as u64;
    let scenes = [
        ("double_pendulums_1024", thesis_pendulum(2), DT, 2),
        ("motorised_arms_1024", arm, arm_dt, 4),
        ("ragdolls_1024", ragdoll, ragdoll_dt, ragdoll_links),
    ];
    for (name, spec, dt, links) in scenes {
        let mut g = c.benchmark_group(name);
        g.throughput(Throughput::Elements(1024 * links));
        for simd in [Simd::Scalar, Simd::Avx2, Simd::Avx512] {
            if Simd::detected() < simd {
                println!("{name}/{simd}: skipped, this CPU lacks it");
                continue;
            }
            let mut world = world_of(&spec, 1024, dt);
            world.set_simd(simd);
            world.step(dt).expect("first step on this path");
            g.bench_with_input(BenchmarkId::from_parameter(simd), &simd, |b, _| {
                b.iter_custom(|iters| time_steps(&mut world, dt, iters))
            });
        }
        g.finish();
    }
}

criterion_group! { name = benches; config = criterion(); targets = batches }
criterion_main!(benches);
