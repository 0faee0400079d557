//! Whole trajectories, plume (semi-implicit Euler) against rapier (one substep per
//! step), both at the same h.
//!
//! Both engines take `q̇ ← q̇ + h·q̈`, then `q ← q + h·q̇`. They differ only in the q̈
//! of that update: plume's is the continuous q̈(q, q̇); rapier's is solved with the
//! velocity-product terms implicit, `(M + h·K) q̈ = f`, and falls back to the explicit
//! q̈ when that would gain energy. Where K vanishes (one joint about a fixed axis) the
//! two maps are the same; elsewhere they differ at O(h²) per step, so trajectories
//! separate at O(h) — the tests below state that difference instead of loosening a
//! bound to hide it.

mod common;

use common::*;
use plume_core::{ArticulationSpec, Body, Joint, LinkSpec, World};
use plume_rapier::{energy_unit, RapierWorld};

struct Pair {
    /// max over joints and steps so far of |q_plume − q_rapier|, after each step.
    max_dq: Vec<f64>,
    /// max |E − E₀| over the run, in m·g·L: (plume, rapier).
    drift: (f64, f64),
}

fn run(spec: &ArticulationSpec, h: f64, duration: f64) -> Pair {
    let mut pw = World::new(G);
    let pid = pw.add_articulation(spec).unwrap();
    let (mut rw, rid) = RapierWorld::from_spec(spec, G, h).unwrap();
    let unit = energy_unit(&pw.model(pid), G).unwrap();
    let e0 = pw.energy(pid).total();
    let mut max_dq = Vec::new();
    let (mut m, mut dp, mut dr) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..(duration / h).round() as usize {
        pw.step(h).unwrap();
        rw.step();
        m = m.max(max_abs_diff(&pw.q(pid), &rw.q(rid)));
        max_dq.push(m);
        dp = dp.max((pw.energy(pid).total() - e0).abs());
        dr = dr.max((rw.energy(rid).total() - e0).abs());
    }
    Pair {
        max_dq,
        drift: (dp / unit, dr / unit),
    }
}

#[test]
fn single_pendulums_agree_to_round_off_over_10_s() {
    // One revolute joint about a fixed axis: K = 0, so the two discrete maps are the
    // same and only the round-off of two algorithms (ABA vs a dense solve, ~1e-16 per
    // step) separates them. Measured over 600 steps: 2.6e-15 (45°), 1.5e-14 (135°, where
    // the swing passes close to the top and amplifies more); the bound leaves 65×.
    for q0 in [DEG45, DEG135] {
        let p = run(&thesis_pendulum(1, q0), DT, 10.0);
        let d = *p.max_dq.last().unwrap();
        println!("single pendulum at {q0} rad: max |Δq| over 10 s = {d:e}");
        assert!(d < 1e-12, "{q0}: {d:e}");
        // Same map, same energy error: semi-implicit Euler's bounded oscillation.
        assert!((p.drift.0 - p.drift.1).abs() < 1e-10);
    }
}

#[test]
fn a_tilted_single_pendulum_agrees_too() {
    // A general body on a skew axis: still K = 0 (see `forward_dynamics.rs`).
    let body = Body::from_entries(
        0.8,
        glam::DVec3::new(0.1, -0.5, 0.2),
        [0.05, 0.02, 0.04, 0.01, -0.005, 0.003],
    );
    let spec = ArticulationSpec::new().link(
        LinkSpec::new(
            "bob",
            body,
            Joint::revolute(glam::DVec3::new(0.3, 0.2, 1.0)),
        )
        .q(1.0),
    );
    let d = *run(&spec, DT, 10.0).max_dq.last().unwrap();
    // Round-off only, as above.
    assert!(d < 1e-12, "{d:e}");
}

#[test]
fn double_pendulums_separate_at_first_order_in_h() {
    // Expected difference: rapier's implicit Coriolis terms change each step's q̇ by
    // O(h²), so after 1 s the trajectories are O(h) apart. Measured at h = 1/60:
    // 8.9e-3 rad (45°); halving h halves it.
    let spec = thesis_pendulum(2, DEG45);
    let d_h = run(&spec, DT, 1.0).max_dq.last().copied().unwrap();
    let d_h2 = run(&spec, DT / 2.0, 1.0).max_dq.last().copied().unwrap();
    println!("double pendulum 45°, max |Δq| over 1 s: h = 1/60 {d_h:e}, h = 1/120 {d_h2:e}");
    assert!((3e-3..3e-2).contains(&d_h), "{d_h:e}");
    // First order up to the O(h²) remainder.
    assert!((d_h / d_h2 - 2.0).abs() < 0.2, "ratio {}", d_h / d_h2);
}

#[test]
fn on_the_thesis_double_pendulum_rapier_gains_less_energy() {
    // Expected difference: plume's semi-implicit Euler on the 45° double pendulum at
    // h = 1/60 gains ≈ 2.3 m·g·L over 60 s (the map's own property, documented with
    // the Pinocchio reference trajectories). rapier's implicit velocity products and
    // its energy guard (re-solve explicitly whenever the implicit step would add
    // energy) hold it to a fraction of that: measured max |E − E₀| 2.35 vs 0.38.
    let p = run(&thesis_pendulum(2, DEG45), DT, 60.0);
    println!(
        "energy drift over 60 s, m·g·L: plume {:.4}, rapier {:.4}",
        p.drift.0, p.drift.1
    );
    assert!((2.2..2.5).contains(&p.drift.0), "plume {}", p.drift.0);
    assert!(p.drift.1 < 0.5 * p.drift.0, "rapier {}", p.drift.1);
}

#[test]
fn three_dimensional_chains_separate_at_first_order_in_h() {
    // The bench chain (axes z, x, skew): gyroscopic and Coriolis terms are all present.
    // Same statement as for the double pendulum; measured 5.9e-5 rad after 1 s.
    let spec = chain(4);
    let d_h = run(&spec, DT, 1.0).max_dq.last().copied().unwrap();
    let d_h2 = run(&spec, DT / 2.0, 1.0).max_dq.last().copied().unwrap();
    println!("4-link chain, max |Δq| over 1 s: h = 1/60 {d_h:e}, h = 1/120 {d_h2:e}");
    assert!((1e-5..1e-3).contains(&d_h), "{d_h:e}");
    assert!((d_h / d_h2 - 2.0).abs() < 0.2, "ratio {}", d_h / d_h2);
}
