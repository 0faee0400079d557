//! plume against rapier3d-f64, in the same criterion groups, on the same scenes, at the
//! same h and the same precision (f64): the thesis double pendulum and 1024 double
//! pendulums in one world (h = 1/60 s), chains of n = 1, 2, 4, …, 128 links (h = 1 ms,
//! see `common::CHAIN_H`), and `scenes/ragdoll.toml` (16 bodies: a free pelvis, seven
//! ball joints, six hinges, every joint damped; its own h = 1 ms). plume steps every
//! pair with semi-implicit Euler (the ragdoll file asks for RK4), the scheme rapier's
//! one-substep step is a variant of. `cargo bench --bench versus_rapier -- ragdoll` runs
//! that pair alone.
//!
//! rapier is configured by `plume_rapier::RapierWorld`: one substep per step
//! (`num_solver_iterations = 1`, so it integrates with h like plume rather than with
//! h/4), the scenes' damping (none) instead of its default 0.1, CCD off (no colliders),
//! sleeping off. Each articulation is its own multibody on its own fixed base.
//!
//! Short runs (the machine is shared): 10 flat samples of ~1 s each per row, which is
//! enough for rapier's 128-link chain (~10 ms a step) and keeps the whole bench within a
//! few minutes. `cargo bench --bench versus_rapier`.

mod common;

use common::{chain, thesis_pendulum, time_steps, world_of, CHAIN_H, DT};
use criterion::measurement::WallTime;
use criterion::{
    criterion_group, criterion_main, BenchmarkGroup, BenchmarkId, Criterion, SamplingMode,
    Throughput,
};
use glam::DVec3;
use plume::ArticulationSpec;
use plume_rapier::RapierWorld;
use std::time::{Duration, Instant};

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .sample_size(10)
}

/// A rapier world holding `count` copies of `spec`, stepped once by `h` (as `world_of`
/// does).
fn rapier_world_of(spec: &ArticulationSpec, count: usize, h: f64) -> RapierWorld {
    let mut world = RapierWorld::new(DVec3::new(0.0, -9.81, 0.0), h).expect("valid h");
    for _ in 0..count {
        world
            .add_articulation(spec)
            .expect("benchmark scenes are valid");
    }
    world.step();
    world
}

/// `common::time_steps` for rapier: time `iters` steps, putting the initial state back
/// every 1000 steps outside the timed region.
fn rapier_time_steps(world: &mut RapierWorld, iters: u64) -> Duration {
    let ids: Vec<_> = world.articulation_ids().collect();
    let initial: Vec<_> = ids.iter().map(|&id| (world.q(id), world.qd(id))).collect();
    let mut total = Duration::ZERO;
    let mut left = iters;
    while left > 0 {
        let block = left.min(1000);
        let start = Instant::now();
        for _ in 0..block {
            std::hint::black_box(&mut *world).step();
        }
        total += start.elapsed();
        left -= block;
        for (&id, (q, qd)) in ids.iter().zip(&initial) {
            world.set_state(id, q, qd).expect("saved state");
        }
    }
    total
}

/// plume then rapier on `count` copies of `spec`, as `plume/<param>` and
/// `rapier_f64/<param>` in `g`.
fn pair(
    g: &mut BenchmarkGroup<'_, WallTime>,
    param: &str,
    spec: &ArticulationSpec,
    count: usize,
    h: f64,
) {
    g.throughput(Throughput::Elements((spec.links.len() * count) as u64));
    let mut plume = world_of(spec, count, h);
    g.bench_function(BenchmarkId::new("plume", param), |b| {
        b.iter_custom(|iters| time_steps(&mut plume, h, iters))
    });
    drop(plume);
    let mut rapier = rapier_world_of(spec, count, h);
    g.bench_function(BenchmarkId::new("rapier_f64", param), |b| {
        b.iter_custom(|iters| rapier_time_steps(&mut rapier, iters))
    });
}

fn double_pendulum(c: &mut Criterion) {
    let mut g = c.benchmark_group("vs_rapier_double_pendulum");
    g.sampling_mode(SamplingMode::Flat);
    pair(&mut g, "1", &thesis_pendulum(2), 1, DT);
    g.finish();
}

fn chains(c: &mut Criterion) {
    let mut g = c.benchmark_group("vs_rapier_chain");
    g.sampling_mode(SamplingMode::Flat);
    for n in (0..=7).map(|p| 1usize << p) {
        pair(&mut g, &n.to_string(), &chain(n, false), 1, CHAIN_H);
    }
    g.finish();
}

fn many_double_pendulums(c: &mut Criterion) {
    let mut g = c.benchmark_group("vs_rapier_double_pendulums");
    g.sampling_mode(SamplingMode::Flat);
    pair(&mut g, "1024", &thesis_pendulum(2), 1024, DT);
    g.finish();
}

fn ragdoll(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/ragdoll.toml");
    let scene = plume_scene::Scene::load(path).expect("the shipped scene loads");
    // `world_of` and `rapier_world_of` put gravity at (0, −9.81, 0): the scene's own.
    assert_eq!(scene.gravity, DVec3::new(0.0, -9.81, 0.0));
    let mut g = c.benchmark_group("vs_rapier_ragdoll");
    g.sampling_mode(SamplingMode::Flat);
    pair(&mut g, "17", &scene.spec, 1, scene.dt);
    g.finish();
}

criterion_group! { name = benches; config = config(); targets = double_pendulum, chains, many_double_pendulums, ragdoll }
criterion_main!(benches);
