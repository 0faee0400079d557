//! The thesis's single and double pendulum at 45°, dt = 1/60, semi-implicit Euler,
//! against reference trajectories computed with Pinocchio's ABA driving the same map
//! (`tests/fixtures/traj/*__pin_semi_euler_dt60.csv`; MuJoCo's Euler integrator gives
//! the same map to 1e-11). The scenes are `tests/fixtures/scenes/pendulum{1,2}_045deg.json`.

mod common;

use common::{fixture_dir, read_json, Scene};

/// Rows of a trajectory CSV: `t, q1[, q2], qd1[, qd2], E`.
fn read_traj(name: &str) -> Vec<Vec<f64>> {
    let path = fixture_dir().join("traj").join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

fn check(scene_file: &str, traj_file: &str) {
    let scene: Scene = read_json(&fixture_dir().join("scenes").join(scene_file));
    let (mut world, id) = scene.world();
    let rows = read_traj(traj_file);
    let dof = world.dof(id);
    let steps = (5.0 / scene.dt).round() as usize; // the first 5 s
    let mut worst = 0.0f64;
    for (i, row) in rows.iter().take(steps + 1).enumerate() {
        let q = world.q(id);
        let qd = world.qd(id);
        for j in 0..dof {
            let dq = (q[j] - row[1 + j]).abs();
            let dqd = (qd[j] - row[1 + dof + j]).abs();
            worst = worst.max(dq);
            // Same map, f64 on both sides: differences come only from round-off in two
            // ABA implementations, amplified by the chaotic double pendulum. Measured
            // over 5 s: 2.2e-16 rad (single), 1.5e-15 rad (double); the README says
            // 2e-15 rad, and this holds it to that.
            assert!(
                dq <= 2e-15,
                "{scene_file} step {i}: q{j} {} vs {} (Δ {dq:e})",
                q[j],
                row[1 + j]
            );
            assert!(dqd <= 1e-8, "{scene_file} step {i}: qd{j} Δ {dqd:e}");
        }
        let e = world.energy(id).total();
        let de = (e - row[1 + 2 * dof]).abs();
        assert!(
            de <= 1e-8,
            "{scene_file} step {i}: energy {e} vs {} (Δ {de:e})",
            row[1 + 2 * dof]
        );
        world.step(scene.dt).unwrap();
    }
    println!("{scene_file}: max |Δq| over 5 s = {worst:e}");
}

#[test]
fn single_pendulum_45_matches_reference_semi_implicit_euler() {
    check(
        "pendulum1_045deg.json",
        "pendulum1_045deg__pin_semi_euler_dt60.csv",
    );
}

#[test]
fn double_pendulum_45_matches_reference_semi_implicit_euler() {
    check(
        "pendulum2_045deg.json",
        "pendulum2_045deg__pin_semi_euler_dt60.csv",
    );
}

#[test]
fn double_pendulum_45_gains_energy_under_semi_implicit_euler() {
    // A property of the integrator, not a bug: the reference map gains ≈ +2.3 m·g·L
    // over 60 s (m·g·L = 6.94 J). plume's map must show the same drift as the
    // reference trajectory's energy column at the end.
    let scene: Scene = read_json(&fixture_dir().join("scenes/pendulum2_045deg.json"));
    let rows = read_traj("pendulum2_045deg__pin_semi_euler_dt60.csv");
    let (mut world, id) = scene.world();
    let e0 = world.energy(id).total();
    for _ in 1..rows.len() {
        world.step(scene.dt).unwrap();
    }
    let mgl = 1.0 * 9.81 * std::f64::consts::FRAC_1_SQRT_2;
    let drift = (world.energy(id).total() - e0) / mgl;
    let want = (rows.last().unwrap()[5] - rows[0][5]) / mgl;
    println!(
        "energy drift over {} s: plume {drift:.9} m·g·L, reference {want:.9} m·g·L",
        world.time()
    );
    // The two maps agree to 2e-15 rad over the first 5 s (`check`); over 60 s the 45° double
    // pendulum stays close enough that the final energies agree to 1e-6 m·g·L
    // (measured: identical to 9 digits). A gain of ≈ 2.27 m·g·L is expected.
    assert!(
        drift > 2.0,
        "semi-implicit Euler should gain energy here: {drift}"
    );
    assert!(
        (drift - want).abs() < 1e-6,
        "drift {drift} vs reference {want}"
    );
}
