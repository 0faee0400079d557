//! Mimic joints: the passes' constrained q̈ against the reduced dense dynamics
//! (`Gᵀ·M·G` from CRBA and `Gᵀ·h` from RNEA of the full tree, the reference module's
//! own route), an analytic pair of pendulums, lanes bit for bit, followers exact
//! after stepping, and the errors. The Pinocchio fixtures are in
//! `crates/plume-scene/tests/mimic.rs` (they are URDF files).

#![allow(clippy::needless_range_loop)]

mod common;

use common::{random_gravity, random_tree, rel_err, Extras, Rng};
use glam::{DMat3, DVec3};
use plume::components::{JointPosition, JointVelocity};
use plume::reference::{crba, energy, rnea};
use plume::{
    ArticulationId, ArticulationSpec, Body, BuildError, Integrator, Joint, JointKind, LinkSpec,
    MimicSpec, World,
};

/// Turn about half the 1-dof joints of `spec` into followers of another 1-dof joint
/// of the same kind: in a random order, each may follow one earlier in that order
/// (which may itself follow another: chains), so no cycle forms. Returns how many.
fn add_mimics(rng: &mut Rng, spec: &mut ArticulationSpec) -> usize {
    let one_dof = |k: JointKind| matches!(k, JointKind::Revolute | JointKind::Prismatic);
    let mut order: Vec<usize> = (0..spec.links.len())
        .filter(|&i| one_dof(spec.links[i].joint.kind))
        .collect();
    for i in (1..order.len()).rev() {
        order.swap(i, rng.below(i + 1));
    }
    let mut count = 0;
    for pos in 1..order.len() {
        let i = order[pos];
        let kind = spec.links[i].joint.kind;
        let same: Vec<usize> = order[..pos]
            .iter()
            .copied()
            .filter(|&j| spec.links[j].joint.kind == kind)
            .collect();
        if same.is_empty() || rng.uniform(0.0, 1.0) < 0.5 {
            continue;
        }
        let leader = spec.links[same[rng.below(same.len())]].name.clone();
        make_follower(rng, &mut spec.links[i], leader);
        count += 1;
    }
    count
}

/// Make `link` follow `leader` with a random multiplier and offset, dropping the
/// state and force a follower does not take.
fn make_follower(rng: &mut Rng, link: &mut LinkSpec, leader: String) {
    link.q.clear();
    link.qd.clear();
    link.tau = None;
    link.mimic = Some(MimicSpec {
        joint: leader,
        multiplier: rng.uniform(-2.0, 2.0),
        offset: rng.uniform(-0.5, 0.5),
    });
}

/// Make one of each of some pairs of siblings (1-dof children of one parent, the world
/// included, of the same kind) follow the other, each joint in one pair at most: every
/// coupling is then a pair of siblings, which the passes solve inside passes 2 and 3
/// (`aba::pairs`) instead of the mimic pass. Returns how many.
fn add_sibling_mimics(rng: &mut Rng, spec: &mut ArticulationSpec) -> usize {
    let one_dof = |k: JointKind| matches!(k, JointKind::Revolute | JointKind::Prismatic);
    let mut count = 0;
    let mut taken = vec![false; spec.links.len()];
    for a in 0..spec.links.len() {
        for b in a + 1..spec.links.len() {
            let (la, lb) = (&spec.links[a], &spec.links[b]);
            let pair = la.parent == lb.parent
                && one_dof(la.joint.kind)
                && la.joint.kind == lb.joint.kind
                && !taken[a]
                && !taken[b];
            if !pair || rng.uniform(0.0, 1.0) < 0.3 {
                continue;
            }
            (taken[a], taken[b]) = (true, true);
            let (leader, follower) = if rng.uniform(0.0, 1.0) < 0.5 {
                (a, b)
            } else {
                (b, a)
            };
            let leader = spec.links[leader].name.clone();
            make_follower(rng, &mut spec.links[follower], leader);
            count += 1;
        }
    }
    count
}

/// Make link `i` a ball (`free = false`) or free joint with a random state and
/// wrench, keeping its damping (one value for every dof) and dropping what such a
/// joint does not take.
fn make_multi(rng: &mut Rng, link: &mut LinkSpec, free: bool) {
    let origin = link.joint.origin;
    link.joint = if free {
        Joint::free()
    } else {
        Joint::spherical()
    };
    link.joint.origin = origin;
    let nv = link.joint.kind.nv();
    link.q.clear();
    link.qd = (0..nv).map(|_| rng.uniform(-1.0, 1.0)).collect();
    link.tau = Some((0..nv).map(|_| rng.uniform(-3.0, 3.0)).collect());
    link.spring = None;
    link.armature = None;
}

/// A random tree with mimic joints (and, with `multi`, a free root and a ball joint
/// below it), its world and q̈ from the passes; the coupling count.
fn random_world(
    seed: u64,
    extras: Extras,
    multi: bool,
) -> (World, ArticulationId, Vec<f64>, usize) {
    random_world_with(seed, extras, multi, add_mimics)
}

/// [`random_world`] with its followers made by `mimics`.
fn random_world_with(
    seed: u64,
    extras: Extras,
    multi: bool,
    mimics: fn(&mut Rng, &mut ArticulationSpec) -> usize,
) -> (World, ArticulationId, Vec<f64>, usize) {
    let mut rng = Rng::new(seed);
    let n = 3 + (seed as usize % 10);
    let mut spec = random_tree(&mut rng, n, extras);
    if multi {
        make_multi(&mut rng, &mut spec.links[0], true);
        if let Some(i) = (1..n).find(|&i| spec.links[i].joint.kind != JointKind::Fixed) {
            make_multi(&mut rng, &mut spec.links[i], false);
        }
    }
    let couplings = mimics(&mut rng, &mut spec);
    let mut world = World::new(random_gravity(&mut rng));
    let id = world.add_articulation(&spec).unwrap();
    world.forward().unwrap();
    let qdd = world.qdd(id);
    (world, id, qdd, couplings)
}

fn mat_vec(m: &[Vec<f64>], x: &[f64]) -> Vec<f64> {
    m.iter()
        .map(|row| row.iter().zip(x).map(|(a, b)| a * b).sum())
        .collect()
}

fn extras() -> [Extras; 2] {
    [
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

/// `Gᵀ·M·G·q̈ + Gᵀ·h = τ + Gᵀ·passive` with the passes' q̈: the reduced dynamics,
/// every term from the dense reference algorithms of the full tree.
/// Returns how many couplings were drawn.
fn check_identity(multi: bool, mimics: fn(&mut Rng, &mut ArticulationSpec) -> usize) -> usize {
    let mut total = 0;
    for extras in extras() {
        for seed in 0..40 {
            let (world, id, qdd, couplings) = random_world_with(seed, extras, multi, mimics);
            total += couplings;
            let model = world.model(id);
            let (q, qd, tau) = (world.q(id), world.qd(id), world.tau(id));
            assert_eq!(qdd.len(), model.nv);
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
            // As for the identities without mimic joints (tests/identities.rs, 1e-11 at
            // cond(M) up to ~1e5), with a tenfold margin for multipliers up to 2, which
            // scale entries of Gᵀ·M·G by up to 4 per coupling along a chain.
            assert!(
                err < 1e-10,
                "seed {seed} ({couplings} couplings): rel {err:e}"
            );
        }
    }
    total
}

// About a quarter of the 1-dof joints become followers: ~85 of 80 trees' ~340 with a
// free root and a ball joint, ~130 without.
#[test]
fn reduced_dynamics_hold_for_trees_of_one_dof_joints() {
    let total = check_identity(false, add_mimics);
    assert!(total > 60, "only {total} couplings were drawn");
}

#[test]
fn reduced_dynamics_hold_below_free_and_ball_joints() {
    let total = check_identity(true, add_mimics);
    assert!(total > 60, "only {total} couplings were drawn");
}

/// Pairs of sibling joints, solved inside passes 2 and 3, against the same dense
/// reduced dynamics.
#[test]
fn reduced_dynamics_hold_for_pairs_of_siblings() {
    // Fewer than the followers above: a tree of 3–12 links has few pairs of siblings
    // of one kind (27 pairs in the 80 trees without multi-dof joints).
    for multi in [false, true] {
        let total = check_identity(multi, add_sibling_mimics);
        assert!(total > 20, "only {total} pairs were drawn");
    }
}

/// Two pendulums side by side, the second following the first with multiplier `k`:
/// one degree of freedom with inertia `I₁ + k²·I₂` and torque `τ₁ + k·τ₂`, each
/// `τᵢ = −mᵢ·g·rᵢ·sin qᵢ` (bobs at distance rᵢ below their axes, which are parallel
/// and horizontal).
#[test]
fn a_mimic_pair_of_pendulums_moves_as_its_analytic_one_dof_system() {
    let g = 9.81;
    let (m1, r1, m2, r2) = (1.3, 0.7, 0.4, 0.9);
    let (k, offset) = (-1.6, 0.25);
    let bob = |m: f64, r: f64| Body::new(m, DVec3::new(0.0, -r, 0.0), DMat3::ZERO);
    let spec = ArticulationSpec::new()
        .link(
            LinkSpec::new("a", bob(m1, r1), Joint::revolute(DVec3::Z))
                .q(0.4)
                .qd(0.3),
        )
        .link(
            LinkSpec::new(
                "b",
                bob(m2, r2),
                Joint::revolute(DVec3::Z).at(DVec3::X, DVec3::ZERO),
            )
            .mimic("a", k, offset),
        );
    let mut world = World::new(DVec3::new(0.0, -g, 0.0));
    let id = world.add_articulation(&spec).unwrap();
    assert_eq!(world.dof(id), 1);
    world.forward().unwrap();
    let q = 0.4;
    let inertia = m1 * r1 * r1 + k * k * m2 * r2 * r2;
    let torque = -m1 * g * r1 * f64::sin(q) - k * m2 * g * r2 * f64::sin(k * q + offset);
    let want = torque / inertia;
    let got = world.qdd(id)[0];
    // A handful of products of O(1) numbers: round-off of a few ulp.
    assert!((got - want).abs() < 1e-14, "q̈ {got} vs analytic {want}");
    let positions = world.joint_positions(id);
    assert_eq!(positions[1], ("b".to_owned(), vec![k * 0.4 + offset]));
    // The ECS copy of the follower is where its leader puts it, after a new q too.
    let b = world.link_by_name(id, "b").unwrap();
    world.set_q(id, &[-0.2]).unwrap();
    world.set_qd(id, &[0.7]).unwrap();
    let reg = world.registry();
    assert_eq!(reg.get::<JointPosition>(b).unwrap().0, k * -0.2 + offset);
    assert_eq!(reg.get::<JointVelocity>(b).unwrap().0, k * 0.7);
    // A follower applies no τ, so it takes no effort limit.
    let err = world.set_effort_limit(b, Some(1.0)).unwrap_err();
    assert!(
        err.to_string().contains("mimic joint applies no τ"),
        "{err}"
    );
}

/// Members of one group step four or eight at a time; each lane's q̈ is bit for bit
/// what its member gets alone.
#[test]
fn mimic_groups_in_lanes_match_each_member_alone_bit_for_bit() {
    lanes_match_alone(add_mimics);
    lanes_match_alone(add_sibling_mimics);
}

fn lanes_match_alone(mimics: fn(&mut Rng, &mut ArticulationSpec) -> usize) {
    let mut rng = Rng::new(7);
    let mut base = random_tree(
        &mut rng,
        9,
        Extras {
            damping: true,
            ..Extras::default()
        },
    );
    make_multi(&mut rng, &mut base.links[0], true);
    assert!(mimics(&mut rng, &mut base) >= 2);
    let members: Vec<ArticulationSpec> = (0..13)
        .map(|_| {
            let mut s = base.clone();
            for l in &mut s.links {
                if let Some(m) = &mut l.mimic {
                    m.multiplier = rng.uniform(-2.0, 2.0);
                    m.offset = rng.uniform(-0.5, 0.5);
                } else if l.joint.kind.nv() == 1 {
                    l.q = vec![rng.uniform(-2.0, 2.0)];
                    l.qd = vec![rng.uniform(-2.0, 2.0)];
                    l.tau = Some(vec![rng.uniform(-5.0, 5.0)]);
                }
            }
            s
        })
        .collect();
    let gravity = DVec3::new(0.3, -9.81, 0.2);
    let mut all = World::new(gravity);
    let ids: Vec<_> = members
        .iter()
        .map(|s| all.add_articulation(s).unwrap())
        .collect();
    all.forward().unwrap();
    for (s, &id) in members.iter().zip(&ids) {
        let mut alone = World::new(gravity);
        let one = alone.add_articulation(s).unwrap();
        alone.forward().unwrap();
        let bits = |v: Vec<f64>| v.into_iter().map(f64::to_bits).collect::<Vec<_>>();
        assert_eq!(
            bits(all.qdd(id)),
            bits(alone.qdd(one)),
            "member {}",
            id.index()
        );
    }
}

/// After many steps of every integrator each follower is exactly where its leader
/// puts it (no drift), and the run is finite.
#[test]
fn followers_stay_exactly_on_their_leaders() {
    for integrator in Integrator::ALL {
        let (mut world, id, _, couplings) = random_world(3, Extras::default(), false);
        assert!(couplings > 0);
        world.set_integrator(integrator);
        for _ in 0..500 {
            world.step(1e-3).unwrap();
        }
        let model = world.model(id);
        let full = model.full_q(&world.q(id));
        let positions = world.joint_positions(id);
        let mut at = 0;
        for l in model
            .links
            .iter()
            .filter(|l| l.joint.kind != JointKind::Fixed)
        {
            let n = l.joint.kind.nq();
            assert_eq!(
                positions.iter().find(|p| p.0 == l.name).unwrap().1,
                full[at..at + n]
            );
            if let Some(m) = l.mimic {
                let leader = world
                    .joint_positions(id)
                    .into_iter()
                    .find(|p| p.0 == model.links[m.leader].name)
                    .unwrap()
                    .1[0];
                assert_eq!(
                    full[at],
                    m.multiplier * leader + m.offset,
                    "{integrator:?}: {}",
                    l.name
                );
            }
            at += n;
        }
        assert!(world.q(id).iter().all(|x| x.is_finite()));
    }
}

/// With no damping and no τ, semi-implicit Euler on the reduced system keeps the
/// energy within a band that shrinks with the step (no secular gain).
#[test]
fn a_conservative_tree_with_mimic_joints_keeps_its_energy() {
    let drift = |dt: f64| {
        let mut rng = Rng::new(11);
        let mut spec = random_tree(&mut rng, 6, Extras::default());
        for l in &mut spec.links {
            l.tau = None;
        }
        assert!(add_mimics(&mut rng, &mut spec) > 0);
        let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
        let id = world.add_articulation(&spec).unwrap();
        let e0 = world.energy(id).total();
        let mut worst = 0.0f64;
        for _ in 0..(2.0 / dt) as usize {
            world.step(dt).unwrap();
            let model = world.model(id);
            let e = energy(&model, world.gravity(), &world.q(id), &world.qd(id)).total();
            worst = worst.max((e - e0).abs());
        }
        worst
    };
    let (coarse, fine) = (drift(1e-3), drift(5e-4));
    // First order: halving the step about halves the band (1.5–2.6 allows for the
    // band's own wobble); a scheme that gained energy would not shrink it.
    let ratio = coarse / fine;
    assert!(
        (1.5..2.6).contains(&ratio),
        "energy band {coarse:e} at 1e-3, {fine:e} at 5e-4"
    );
}

fn refused(spec: ArticulationSpec, link: &str, field: &str, reason: &str) {
    match World::new(DVec3::ZERO).add_articulation(&spec) {
        Err(BuildError::Field {
            link: l,
            field: f,
            reason: r,
        }) => {
            assert_eq!((l.as_str(), f), (link, field), "{r}");
            assert!(r.contains(reason), "{r}");
        }
        other => panic!("expected {link}.{field}: {reason}, got {other:?}"),
    }
}

#[test]
fn bad_mimic_joints_are_refused_naming_the_joint() {
    let body = Body::new(
        1.0,
        DVec3::new(0.0, -0.5, 0.0),
        DMat3::from_diagonal(DVec3::splat(0.01)),
    );
    let rev = |name: &str| LinkSpec::new(name, body, Joint::revolute(DVec3::Z));
    let two = |b: LinkSpec| ArticulationSpec::new().link(rev("a")).link(b.parent("a"));
    refused(
        two(rev("b").mimic("nobody", 1.0, 0.0)),
        "b",
        "mimic.joint",
        "no link \"nobody\"",
    );
    refused(
        two(rev("b").mimic("b", 1.0, 0.0)),
        "b",
        "mimic.joint",
        "cycle: b → b",
    );
    let cycle = ArticulationSpec::new()
        .link(rev("a").mimic("c", 1.0, 0.0))
        .link(rev("b").parent("a").mimic("a", 1.0, 0.0))
        .link(rev("c").parent("b").mimic("b", 1.0, 0.0));
    refused(cycle, "a", "mimic.joint", "cycle: a → c → b → a");
    // A follower of a cycle it is not on: the cycle is reported at its own link.
    let beyond = ArticulationSpec::new()
        .link(rev("a").mimic("b", 1.0, 0.0))
        .link(rev("b").parent("a").mimic("c", 1.0, 0.0))
        .link(rev("c").parent("b").mimic("b", 1.0, 0.0));
    refused(beyond, "b", "mimic.joint", "cycle: b → c → b");
    let slide = LinkSpec::new("b", body, Joint::prismatic(DVec3::X)).mimic("a", 1.0, 0.0);
    refused(
        two(slide),
        "b",
        "mimic.joint",
        "a prismatic joint can only mimic a prismatic one",
    );
    let ball = LinkSpec::new("b", body, Joint::spherical()).mimic("a", 1.0, 0.0);
    refused(
        two(ball),
        "b",
        "mimic",
        "only a revolute or prismatic joint can mimic",
    );
    let fixed = ArticulationSpec::new()
        .link(rev("a"))
        .link(LinkSpec::new("w", body, Joint::fixed()).parent("a"))
        .link(rev("b").parent("w").mimic("w", 1.0, 0.0));
    refused(fixed, "b", "mimic.joint", "\"w\" is a fixed joint");
    refused(
        two(rev("b").mimic("a", f64::NAN, 0.0)),
        "b",
        "mimic.multiplier",
        "not finite",
    );
    refused(
        two(rev("b").mimic("a", 1.0, f64::INFINITY)),
        "b",
        "mimic.offset",
        "not finite",
    );
    refused(
        two(rev("b").tau(1.0).mimic("a", 1.0, 0.0)),
        "b",
        "tau",
        "no tau of its own",
    );
    refused(
        two(rev("b").q(0.3).mimic("a", 1.0, 0.0)),
        "b",
        "q",
        "no q of its own",
    );
}
