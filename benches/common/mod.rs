//! Worlds shared by the benchmarks.
#![allow(dead_code)] // each bench uses a subset

use criterion::Criterion;
use glam::{DMat3, DVec3};
use plume::{ArticulationSpec, Body, Joint, LinkSpec, World};
use std::time::Duration;

/// The step of the pendulum scenes: the thesis's 60 Hz.
pub const DT: f64 = 1.0 / 60.0;

/// The step of the chain scenes. Their links are light and long: at 1/60 s
/// semi-implicit Euler blows a 128-link chain up within 3 s, and from then on a step
/// computes with NaN and angles of 1e200 (the C library's slow path for sin), which
/// says nothing about the cost of a step. At 1 ms every chain up to 1024 links stays
/// bounded over the 1000 steps between restores; [`time_steps`] panics otherwise.
pub const CHAIN_H: f64 = 1e-3;

/// Short runs: the machine has 2 cores and benchmarks must stay quick.
pub fn criterion() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sample_size(30)
}

/// The thesis cube: mass 1, inertia 1/6, hung corner to corner.
pub fn cube() -> Body {
    Body::new(
        1.0,
        DVec3::new(0.0, -std::f64::consts::FRAC_1_SQRT_2, 0.0),
        DMat3::from_diagonal(DVec3::splat(1.0 / 6.0)),
    )
}

/// The thesis pendulum with `n` cubes (1 or 2), first joint at 45°.
pub fn thesis_pendulum(n: usize) -> ArticulationSpec {
    let mut spec = ArticulationSpec::new();
    for i in 0..n {
        let at = DVec3::new(
            0.0,
            if i == 0 {
                0.0
            } else {
                -std::f64::consts::SQRT_2
            },
            0.0,
        );
        let mut link = LinkSpec::new(
            format!("link{}", i + 1),
            cube(),
            Joint::revolute(DVec3::Z).at(at, DVec3::ZERO),
        );
        if i == 0 {
            link = link.q(std::f64::consts::FRAC_PI_4);
        } else {
            link = link.parent(format!("link{i}"));
        }
        spec = spec.link(link);
    }
    spec
}

/// A chain of `n` links with joint axes cycling through z, x and a skew axis (so the
/// re-basing and the general 3D path are exercised), each joint 0.5 m below the last,
/// started slightly bent. `damping`: give every joint viscous damping.
pub fn chain(n: usize, damping: bool) -> ArticulationSpec {
    let axes = [DVec3::Z, DVec3::X, DVec3::new(1.0, 0.0, 1.0).normalize()];
    let body = Body::new(
        0.5,
        DVec3::new(0.0, -0.25, 0.0),
        DMat3::from_diagonal(DVec3::new(0.011, 0.002, 0.011)),
    );
    let mut spec = ArticulationSpec::new();
    for i in 0..n {
        let at = DVec3::new(0.0, if i == 0 { 0.0 } else { -0.5 }, 0.0);
        let mut link = LinkSpec::new(
            format!("l{i}"),
            body,
            Joint::revolute(axes[i % 3]).at(at, DVec3::ZERO),
        )
        .q(0.05);
        if i > 0 {
            link = link.parent(format!("l{}", i - 1));
        }
        if damping {
            link = link.damping(0.05);
        }
        spec = spec.link(link);
    }
    spec
}

/// Time `iters` steps of `h` of `world`, restoring its initial state every 1000 steps
/// (outside the timed region), so that long benchmark runs measure steps of the
/// scene as written rather than of a state that semi-implicit Euler has driven far
/// away (the thesis double pendulum at dt = 1/60 blows up after ~400 s).
///
/// # Panics
/// If a timed step fails: the benchmark would be timing a diverged state.
pub fn time_steps(world: &mut World, h: f64, iters: u64) -> Duration {
    let ids: Vec<_> = world.articulation_ids().collect();
    let initial: Vec<_> = ids.iter().map(|&id| (world.q(id), world.qd(id))).collect();
    let mut total = Duration::ZERO;
    let mut left = iters;
    while left > 0 {
        let block = left.min(1000);
        let start = std::time::Instant::now();
        let mut failed = None;
        for _ in 0..block {
            if let Err(e) = std::hint::black_box(&mut *world).step(h) {
                failed = Some(e);
            }
        }
        total += start.elapsed();
        if let Some(e) = failed {
            panic!("a timed step failed, so this would time a diverged state: {e}");
        }
        left -= block;
        for (&id, (q, qd)) in ids.iter().zip(&initial) {
            world.set_q(id, q).unwrap();
            world.set_qd(id, qd).unwrap();
        }
    }
    total
}

/// A world holding `count` copies of `spec`, stepped once by `h`.
pub fn world_of(spec: &ArticulationSpec, count: usize, h: f64) -> World {
    let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
    for _ in 0..count {
        world
            .add_articulation(spec)
            .expect("benchmark scenes are valid");
    }
    world.step(h).expect("first step");
    world
}

/// The CPU's model name, as `/proc/cpuinfo` gives it (or "unknown").
pub fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|info| {
            info.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

/// Rounds of the interleaved ratio measurements.
pub const ROUNDS: usize = 301;

/// The time ratio of `block` steps of `b` to `block` steps of `a`, over [`ROUNDS`]
/// rounds run back to back in alternating order (so that the machine's drift falls on
/// both alike): `(median, lower quartile, upper quartile)`.
pub fn interleaved_ratio(a: &mut World, b: &mut World, block: u64) -> (f64, f64, f64) {
    interleaved_ratio_at(a, b, CHAIN_H, block, ROUNDS)
}

/// [`interleaved_ratio`] with steps of `h`, over `rounds` rounds (odd).
pub fn interleaved_ratio_at(
    a: &mut World,
    b: &mut World,
    h: f64,
    block: u64,
    rounds: usize,
) -> (f64, f64, f64) {
    let time = |w: &mut World| -> Duration { time_steps(w, h, block) };
    let mut ratios: Vec<f64> = (0..rounds)
        .map(|r| {
            let (ta, tb) = if r % 2 == 0 {
                let ta = time(a);
                (ta, time(b))
            } else {
                let tb = time(b);
                (time(a), tb)
            };
            tb.as_secs_f64() / ta.as_secs_f64()
        })
        .collect();
    ratios.sort_by(f64::total_cmp);
    let q = |f: f64| ratios[((rounds - 1) as f64 * f) as usize];
    (q(0.5), q(0.25), q(0.75))
}
