//! Identities between independent algorithms on seeded random trees:
//! ABA (the fast passes) against RNEA and CRBA (the dense reference algorithms).

// Matrix entries read more clearly by index than through iterator chains.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{random_gravity, random_tree, rel_err, Extras, Rng};
use plume::reference::{crba, energy, rnea};
use plume::World;

const SEEDS: u64 = 40;

fn mat_vec(m: &[Vec<f64>], x: &[f64]) -> Vec<f64> {
    m.iter()
        .map(|row| row.iter().zip(x).map(|(a, b)| a * b).sum())
        .collect()
}

/// Build a random world and return it with its q̈ from the fast path.
fn random_world(seed: u64, n: usize, extras: Extras) -> (World, plume::ArticulationId, Vec<f64>) {
    let mut rng = Rng::new(seed);
    let spec = random_tree(&mut rng, n, extras);
    let mut world = World::new(random_gravity(&mut rng));
    let id = world.add_articulation(&spec).unwrap();
    world.forward().unwrap();
    let qdd = world.qdd(id);
    (world, id, qdd)
}

fn all_extras() -> [Extras; 3] {
    [
        Extras::default(),
        Extras {
            fixed: true,
            ..Extras::default()
        },
        Extras {
            damping: true,
            spring: true,
            armature: true,
            fixed: true,
        },
    ]
}

#[test]
fn mass_matrix_times_qdd_plus_bias_is_tau() {
    // M(q)·q̈ + h(q, q̇) = τ + passive(q, q̇), M from CRBA, h from RNEA at q̈ = 0, q̈ from ABA.
    // Bound: 1e-11 relative to max|τ|. The three algorithms are O(n) or O(n³) sums of
    // products of O(1–100) numbers over ≤ 12 links: round-off is ~1e-13, and these
    // random trees have cond(M) up to ~1e5.
    for extras in all_extras() {
        for seed in 0..SEEDS {
            let n = 1 + (seed as usize % 12);
            let (world, id, qdd) = random_world(seed, n, extras);
            let model = world.model(id);
            let (q, qd, tau) = (world.q(id), world.qd(id), world.tau(id));
            let m = crba(&model, &q);
            let h = rnea(&model, world.gravity(), &q, &qd, &vec![0.0; model.nv]);
            let passive = model.passive_forces(&q, &qd);
            let lhs: Vec<f64> = mat_vec(&m, &qdd)
                .iter()
                .zip(&h)
                .map(|(a, b)| a + b)
                .collect();
            let rhs: Vec<f64> = tau.iter().zip(&passive).map(|(a, b)| a + b).collect();
            let err = rel_err(&lhs, &rhs);
            assert!(err < 1e-11, "seed {seed}, n {n}: |M q̈ + h − τ| rel {err:e}");
        }
    }
}

#[test]
fn rnea_of_aba_returns_tau() {
    // RNEA(q, q̇, ABA(q, q̇, τ)) = τ + passive; same bound and reasoning as above.
    for extras in all_extras() {
        for seed in 100..100 + SEEDS {
            let n = 1 + (seed as usize % 15);
            let (world, id, qdd) = random_world(seed, n, extras);
            let model = world.model(id);
            let (q, qd, tau) = (world.q(id), world.qd(id), world.tau(id));
            let back = rnea(&model, world.gravity(), &q, &qd, &qdd);
            let passive = model.passive_forces(&q, &qd);
            let want: Vec<f64> = tau.iter().zip(&passive).map(|(a, b)| a + b).collect();
            let err = rel_err(&back, &want);
            assert!(
                err < 1e-11,
                "seed {seed}, n {n}: RNEA(ABA) vs τ rel {err:e}"
            );
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    for seed in 200..200 + SEEDS {
        let (world, id, _) = random_world(seed, 1 + seed as usize % 12, all_extras()[2]);
        let m = crba(&world.model(id), &world.q(id));
        let n = m.len();
        for i in 0..n {
            for j in 0..n {
                // CRBA fills both triangles from one value: exact symmetry.
                assert_eq!(m[i][j], m[j][i], "seed {seed}: M[{i}][{j}]");
            }
        }
        // Positive definite: Cholesky succeeds with positive pivots.
        let mut l = m.clone();
        for j in 0..n {
            let d = l[j][j] - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
            assert!(d > 0.0, "seed {seed}: pivot {j} = {d}");
            l[j][j] = d.sqrt();
            for i in j + 1..n {
                l[i][j] = (l[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>()) / l[j][j];
            }
        }
    }
}

#[test]
fn kinetic_energy_is_half_qd_m_qd() {
    // ½ Σ vᵀ I v (link velocities) against ½ q̇ᵀ M q̇ (CRBA), no armature (armature adds
    // rotor energy to M only). 1e-12 relative: two short sums of the same products.
    for seed in 300..300 + SEEDS {
        let (world, id, _) = random_world(
            seed,
            1 + seed as usize % 12,
            Extras {
                fixed: true,
                ..Extras::default()
            },
        );
        let model = world.model(id);
        let (q, qd) = (world.q(id), world.qd(id));
        let m = crba(&model, &q);
        let quad: f64 = 0.5
            * qd.iter()
                .zip(mat_vec(&m, &qd))
                .map(|(a, b)| a * b)
                .sum::<f64>();
        let ke = energy(&model, world.gravity(), &q, &qd).kinetic;
        assert!(
            (quad - ke).abs() <= 1e-12 * ke.abs().max(1.0),
            "seed {seed}: {quad} vs {ke}"
        );
    }
}

#[test]
fn several_articulations_in_one_world_do_not_interact() {
    // Three random trees in one world, two of the same topology (they share a chain
    // group, side by side in lanes): each gets exactly the q̈ it gets alone.
    let mut rng = Rng::new(7);
    let gravity = random_gravity(&mut rng);
    let a = random_tree(&mut Rng::new(11), 6, Extras::default());
    let mut b = a.clone();
    b.links[2].q[0] += 0.5;
    b.links[4].qd[0] -= 1.0;
    let c = random_tree(&mut Rng::new(12), 9, all_extras()[2]);
    let mut together = World::new(gravity);
    let ids: Vec<_> = [&a, &b, &c]
        .iter()
        .map(|s| together.add_articulation(s).unwrap())
        .collect();
    together.forward().unwrap();
    for (spec, id) in [&a, &b, &c].iter().zip(ids) {
        let mut alone = World::new(gravity);
        let solo = alone.add_articulation(spec).unwrap();
        alone.forward().unwrap();
        // Same arithmetic in the same order: identical bits.
        assert_eq!(together.qdd(id), alone.qdd(solo));
    }
}
