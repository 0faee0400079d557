//! Batch state I/O (`World::read_rows` / `write_rows`): on a world of mixed
//! articulations (fixed joints, damping, springs, armature, a free root and a ball
//! joint, effort limits, a mimic follower) the flat copies hold exactly what the
//! per-articulation `q`, `qd`, `qdd`, `tau` hold; writing through them steps to the same
//! bits as writing articulation by articulation; the ECS catches up whenever it is next
//! read or written; bad input is refused with the world unchanged; a failing step names
//! its articulation.

mod common;

use common::{random_tree, Extras, Rng};
use glam::{DQuat, DVec3};
use plume::{
    ArticulationId, ArticulationSpec, Joint, JointKind, Limits, MimicSpec, StateError, StateField,
    StepError, World,
};

const FIELDS: [StateField; 4] = [
    StateField::Q,
    StateField::Qd,
    StateField::Qdd,
    StateField::Tau,
];

fn unit_quaternion(rng: &mut Rng) -> Vec<f64> {
    let q = DQuat::from_axis_angle(rng.unit(), rng.uniform(-3.0, 3.0));
    vec![q.x, q.y, q.z, q.w]
}

/// 30 articulations of four shapes, each with its own random state.
fn specs() -> Vec<ArticulationSpec> {
    let mut rng = Rng::new(5);
    let extras = Extras {
        damping: true,
        spring: true,
        armature: true,
        fixed: true,
    };
    let plain = random_tree(&mut rng, 4, extras);
    let mut multi = random_tree(&mut rng, 3, Extras::default());
    multi.links[0].joint = Joint::free();
    multi.links[1].joint = Joint::spherical().at(DVec3::new(0.0, -0.4, 0.0), DVec3::ZERO);
    for l in &mut multi.links[..2] {
        l.damping = None;
        l.spring = None;
        l.armature = None;
    }
    // Every joint of a tree without extras has one dof.
    let mut limited = random_tree(&mut rng, 3, Extras::default());
    for l in &mut limited.links {
        l.effort = Some(0.5);
    }
    let mut mimic = random_tree(&mut rng, 3, Extras::default());
    for l in &mut mimic.links {
        let origin = l.joint.origin;
        l.joint = Joint::revolute(rng.unit());
        l.joint.origin = origin;
    }
    let leader = mimic.links[0].name.clone();
    mimic.links[2].mimic = Some(MimicSpec {
        joint: leader,
        multiplier: -0.7,
        offset: 0.1,
    });
    let follower = &mut mimic.links[2];
    (follower.q, follower.qd, follower.tau) = (Vec::new(), Vec::new(), None);
    let mut all = Vec::new();
    for k in 0..30 {
        let mut s = [&plain, &multi, &limited, &mimic][k % 4].clone();
        for l in s.links.iter_mut().filter(|l| l.mimic.is_none()) {
            let kind = l.joint.kind;
            l.q = match kind {
                JointKind::Free => {
                    [rng.vec3(1.0).to_array().to_vec(), unit_quaternion(&mut rng)].concat()
                }
                JointKind::Spherical => unit_quaternion(&mut rng),
                JointKind::Fixed => Vec::new(),
                _ => vec![rng.uniform(-1.0, 1.0)],
            };
            l.qd = (0..kind.nv()).map(|_| rng.uniform(-1.0, 1.0)).collect();
            l.tau =
                (kind.nv() > 0).then(|| (0..kind.nv()).map(|_| rng.uniform(-2.0, 2.0)).collect());
        }
        all.push(s);
    }
    all
}

fn world() -> (World, Vec<ArticulationId>) {
    world_of(&specs())
}

fn world_of(specs: &[ArticulationSpec]) -> (World, Vec<ArticulationId>) {
    let mut w = World::new(DVec3::new(0.2, -9.81, 0.1));
    w.set_limits(Limits::TOOLS);
    let ids = specs
        .iter()
        .map(|s| w.add_articulation(s).unwrap())
        .collect();
    (w, ids)
}

fn per_id(w: &World, ids: &[ArticulationId], field: StateField) -> Vec<f64> {
    let read = match field {
        StateField::Q => World::q,
        StateField::Qd => World::qd,
        StateField::Qdd => World::qdd,
        StateField::Tau => World::tau,
    };
    ids.iter().flat_map(|&id| read(w, id)).collect()
}

fn rows(w: &mut World, ids: &[ArticulationId], field: StateField) -> Vec<f64> {
    let mut out = vec![f64::NAN; w.rows_len(ids, field)];
    w.read_rows(ids, field, &mut out).unwrap();
    out
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// A new random value for every coordinate of `field`, unit quaternions where the
/// configuration has them (read off the current q: a quaternion's entries are those
/// whose joint is multi-dof).
fn random_values(
    rng: &mut Rng,
    w: &mut World,
    ids: &[ArticulationId],
    field: StateField,
) -> Vec<f64> {
    let mut v: Vec<f64> = (0..w.rows_len(ids, field))
        .map(|_| rng.uniform(-1.0, 1.0))
        .collect();
    if field == StateField::Q {
        let mut at = 0;
        for &id in ids {
            for l in &w.model(id).links {
                let (nq, multi) = (l.joint.kind.nq(), l.joint.kind.is_multi());
                if l.mimic.is_some() || nq == 0 {
                    continue;
                }
                if multi {
                    v[at + nq - 4..at + nq].copy_from_slice(&unit_quaternion(rng));
                }
                at += nq;
            }
        }
        assert_eq!(at, v.len());
    }
    v
}

#[test]
fn flat_reads_hold_what_the_per_articulation_reads_hold() {
    reads_match(world());
    // Without effort limits τ is read from the groups, not per articulation.
    let unlimited: Vec<_> = specs()
        .into_iter()
        .filter(|s| s.links[0].effort.is_none())
        .collect();
    assert!(unlimited.len() < 30);
    reads_match(world_of(&unlimited));
}

fn reads_match((mut w, ids): (World, Vec<ArticulationId>)) {
    // Before any step (the ECS is the newest copy), after steps (the groups are), and
    // for a subset in another order (a second map).
    let subset: Vec<ArticulationId> = ids.iter().rev().step_by(3).copied().collect();
    for steps in [0, 1, 25] {
        for _ in 0..steps {
            w.step(1e-3).unwrap();
        }
        for list in [&ids, &subset] {
            for field in FIELDS {
                let want = per_id(&w, list, field);
                assert_eq!(
                    bits(&rows(&mut w, list, field)),
                    bits(&want),
                    "{field:?} after {steps}"
                );
            }
        }
    }
}

#[test]
fn flat_writes_step_to_the_bits_of_per_articulation_writes() {
    let (mut flat, ids) = world();
    let (mut each, _) = world();
    let mut rng = Rng::new(9);
    let mut last = (0, 0);
    for round in 0..4 {
        // τ every round, q and q̇ every other: a rollout's pattern.
        let mut fields = vec![StateField::Tau];
        if round % 2 == 0 {
            fields.extend([StateField::Q, StateField::Qd]);
        }
        for field in fields {
            let v = random_values(&mut rng, &mut flat, &ids, field);
            flat.write_rows(&ids, field, &v).unwrap();
            let mut at = 0;
            for &id in &ids {
                let n = if field == StateField::Q {
                    each.nq(id)
                } else {
                    each.nv(id)
                };
                let part = &v[at..at + n];
                match field {
                    StateField::Q => each.set_q(id, part),
                    StateField::Qd => each.set_qd(id, part),
                    _ => each.set_tau(id, part),
                }
                .unwrap();
                at += n;
            }
        }
        for _ in 0..10 {
            flat.step(1e-3).unwrap();
            each.step(1e-3).unwrap();
        }
        for field in FIELDS {
            assert_eq!(
                bits(&per_id(&flat, &ids, field)),
                bits(&per_id(&each, &ids, field)),
                "{field:?}, round {round}"
            );
        }
        // Each τ written is clamped and counted once, as the per-articulation path
        // counts it. (Round 0 differs by the scene's own τ: the flat world's first write
        // gathers it first, and counts its clamps, before writing over it.)
        let clamps = (flat.effort_clamps(), each.effort_clamps());
        if round > 0 {
            assert_eq!(clamps.0 - last.0, clamps.1 - last.1, "round {round}");
            assert!(clamps.1 > last.1, "the limited copies were clamped");
        }
        last = clamps;
    }
    // Followers are placed from their leaders: the mimic copies' q differ from what
    // was written only through the coupling, and both worlds agree on it (above).
}

#[test]
fn the_ecs_takes_flat_tau_before_anything_reads_or_writes_it() {
    let (mut w, ids) = world();
    let mut rng = Rng::new(3);
    let tau = random_values(&mut rng, &mut w, &ids, StateField::Tau);
    w.write_rows(&ids, StateField::Tau, &tau).unwrap();
    // Read per articulation while it is pending: the commanded values (the limited
    // copies' groups hold them clamped).
    assert_eq!(bits(&per_id(&w, &ids, StateField::Tau)), bits(&tau));
    // A per-articulation write syncs the ECS first; the next step then gathers τ
    // from it: it must be the flat τ, not the scene's.
    let q0 = w.q(ids[0]);
    w.set_q(ids[0], &q0).unwrap();
    assert_eq!(bits(&per_id(&w, &ids, StateField::Tau)), bits(&tau));
    let (mut each, _) = world();
    let mut at = 0;
    for &id in &ids {
        let n = each.nv(id);
        each.set_tau(id, &tau[at..at + n]).unwrap();
        at += n;
    }
    for _ in 0..5 {
        w.step(1e-3).unwrap();
        each.step(1e-3).unwrap();
    }
    assert_eq!(
        bits(&per_id(&w, &ids, StateField::Q)),
        bits(&per_id(&each, &ids, StateField::Q))
    );
}

#[test]
fn a_first_flat_tau_on_links_without_forces_adds_them() {
    let mut w = World::new(DVec3::new(0.0, -9.81, 0.0));
    let mut spec = random_tree(&mut Rng::new(2), 3, Extras::default());
    spec.links.iter_mut().for_each(|l| l.tau = None);
    let ids: Vec<_> = (0..4).map(|_| w.add_articulation(&spec).unwrap()).collect();
    let tau: Vec<f64> = (0..w.rows_len(&ids, StateField::Tau))
        .map(|k| k as f64 * 0.1)
        .collect();
    w.write_rows(&ids, StateField::Tau, &tau).unwrap();
    assert_eq!(bits(&rows(&mut w, &ids, StateField::Tau)), bits(&tau));
    // The read rebuilt the groups with the added components; from then on writes go
    // straight into them.
    let builds = w.chain_builds();
    for _ in 0..3 {
        w.step(1e-3).unwrap();
        w.write_rows(&ids, StateField::Tau, &tau).unwrap();
    }
    assert_eq!(w.chain_builds(), builds);
    assert_eq!(bits(&per_id(&w, &ids, StateField::Tau)), bits(&tau));
}

#[test]
fn bad_flat_input_is_refused_and_the_world_is_unchanged() {
    let (mut w, ids) = world();
    w.step(1e-3).unwrap();
    let before: Vec<Vec<f64>> = FIELDS.iter().map(|&f| per_id(&w, &ids, f)).collect();
    let n = w.rows_len(&ids, StateField::Qd);
    assert_eq!(
        w.write_rows(&ids, StateField::Qd, &vec![0.0; n + 1]),
        Err(StateError::Length {
            quantity: "qd",
            expected: n,
            got: n + 1
        })
    );
    let mut v = vec![0.0; n];
    v[7] = f64::NAN;
    assert!(matches!(
        w.write_rows(&ids, StateField::Tau, &v),
        Err(StateError::NonFinite {
            quantity: "tau",
            index: 7,
            ..
        })
    ));
    assert!(matches!(
        w.write_rows(&ids, StateField::Qdd, &vec![0.0; n]),
        Err(StateError::Invalid {
            quantity: "qdd",
            ..
        })
    ));
    // The second copy is a free root: q[3..7] of it is its quaternion.
    let mut q = per_id(&w, &ids, StateField::Q);
    let at = w.nq(ids[0]) + 3;
    q[at..at + 4].copy_from_slice(&[0.0, 0.0, 0.0, 2.0]);
    match w.write_rows(&ids, StateField::Q, &q) {
        Err(StateError::NotUnit { index, norm, .. }) => assert_eq!((index, norm), (at, 2.0)),
        other => panic!("{other:?}"),
    }
    // An id of a larger world names no articulation here.
    let (mut larger, _) = world();
    let extra = larger.add_articulation(&specs()[0]).unwrap();
    assert!(matches!(
        w.read_rows(&[extra], StateField::Q, &mut [0.0; 4]),
        Err(StateError::NotFound(_))
    ));
    for (f, b) in FIELDS.iter().zip(&before) {
        assert_eq!(bits(&per_id(&w, &ids, *f)), bits(b), "{f:?}");
    }
}

#[test]
fn a_failing_step_names_the_articulation() {
    let (mut w, ids) = world();
    let mut tau = per_id(&w, &ids, StateField::Tau);
    // A huge τ on the first joint of copy 12 (a plain tree) only.
    let at: usize = ids[..12].iter().map(|&id| w.nv(id)).sum();
    tau[at] = 1e30;
    w.write_rows(&ids, StateField::Tau, &tau).unwrap();
    match w.step(1e-3) {
        Err(StepError::LimitExceeded { articulation, .. }) => assert_eq!(articulation, 12),
        other => panic!("{other:?}"),
    }
}
