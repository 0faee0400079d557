//! What a joint kind costs, in one run: the same body on a revolute, a spherical and
//! a free joint (one step each, ABA + semi-implicit Euler through the ECS), and
//! 16-link chains of revolute and of spherical joints (throughput in links: criterion's
//! elem/s inverts to ns per link-step). The targets are ratios within this
//! run: free-body step ≤ 2× and spherical link-step ≤ 1.5× the revolute ones.
//! `cargo bench --bench joint_kinds`.

mod common;

use common::{criterion, time_steps, world_of, CHAIN_H};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glam::{DMat3, DVec3};
use plume::{ArticulationSpec, Body, Joint, LinkSpec, Simd};

/// A rod-like link, its centre of mass 0.25 m below its joint.
fn rod() -> Body {
    Body::new(
        0.5,
        DVec3::new(0.0, -0.25, 0.0),
        DMat3::from_diagonal(DVec3::new(0.011, 0.002, 0.011)),
    )
}

/// `n` rods hung from one another, each joint 0.5 m below the last, on `joint`,
/// started off the vertical (`q` for revolute, the matching quaternion otherwise).
fn chain(n: usize, joint: Joint) -> ArticulationSpec {
    let mut spec = ArticulationSpec::new();
    // 0.05 rad about (1, 0, 1)/√2.
    let (s, c) = (
        0.025f64.sin() * std::f64::consts::FRAC_1_SQRT_2,
        0.025f64.cos(),
    );
    for i in 0..n {
        let at = DVec3::new(0.0, if i == 0 { 0.0 } else { -0.5 }, 0.0);
        let mut link = LinkSpec::new(format!("l{i}"), rod(), joint.at(at, DVec3::ZERO));
        link = match joint.kind {
            plume::JointKind::Spherical => link.q([s, 0.0, s, c]),
            plume::JointKind::Free => link.q([0.0, 0.0, 0.0, s, 0.0, s, c]),
            _ => link.q(0.05),
        };
        if i > 0 {
            link = link.parent(format!("l{}", i - 1));
        }
        spec = spec.link(link);
    }
    spec
}

fn kinds(c: &mut Criterion) {
    println!(
        "CPU: {}; widest path: {}",
        common::cpu_name(),
        Simd::detected()
    );
    let mut g = c.benchmark_group("one_body_step");
    for (name, joint) in [
        ("revolute", Joint::revolute(DVec3::Z)),
        ("spherical", Joint::spherical()),
        ("free", Joint::free()),
    ] {
        let mut world = world_of(&chain(1, joint), 1, CHAIN_H);
        g.bench_function(name, |b| {
            b.iter_custom(|iters| time_steps(&mut world, CHAIN_H, iters))
        });
    }
    g.finish();

    let mut g = c.benchmark_group("chain_16");
    g.throughput(Throughput::Elements(16));
    for (name, joint) in [
        ("revolute", Joint::revolute(DVec3::Z)),
        ("spherical", Joint::spherical()),
    ] {
        let mut world = world_of(&chain(16, joint), 1, CHAIN_H);
        g.bench_function(name, |b| {
            b.iter_custom(|iters| time_steps(&mut world, CHAIN_H, iters))
        });
    }
    g.finish();
}

criterion_group! { name = benches; config = criterion(); targets = kinds }
criterion_main!(benches);
