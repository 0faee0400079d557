//! The chain builder: models → link-major chain groups, with joint axes re-based to +z.

use super::{
    ChainGroup, ChainState, Coupling, Features, JointInputs, LaneScratch, Layout, LimitRows,
    LinkConst, LinkKind, MimicRows, Pair, ScratchRows, Segment, Segments, EXTERNAL,
};
use crate::ecs::Entity;
use crate::joint::{JointKind, Placement};
use crate::model::ArticulationModel;
use crate::simd::Simd;
use crate::spatial::{RigidInertia, Transform, M3};
use glam::{DMat3, DQuat, DVec3};
use std::collections::HashMap;

/// What grouping needs of one articulation: its parents, link kinds, features and
/// mimic couplings.
type Key = (Vec<Option<usize>>, Vec<LinkKind>, Features, Vec<Coupling>);

/// One articulation on its way into a group: its link entities, constants,
/// re-basing rotations and its couplings' (multiplier, offset).
struct Member {
    entities: Vec<Entity>,
    consts: Vec<LinkConst>,
    rebases: Vec<DMat3>,
    mimic: Vec<(f64, f64)>,
}

/// Group the articulations by (topology, features) and build each group to run on
/// the path `simd`. The models are read one at a time and dropped: building keeps
/// only each member's constants and entities, so a world of many articulations does
/// not hold a second copy of itself while its chains are built.
pub(crate) fn build_groups(
    models: impl Iterator<Item = ArticulationModel>,
    simd: Simd,
) -> Vec<ChainGroup> {
    let mut index: HashMap<Key, usize> = HashMap::new();
    let mut groups: Vec<(Key, Vec<Member>)> = Vec::new();
    for reduced in models {
        // The passes run the full tree; the couplings tie the followers to their leaders.
        let model = reduced.without_mimic();
        let links = reduced.links.iter().enumerate();
        let (couplings, mimic): (Vec<Coupling>, Vec<(f64, f64)>) = links
            .filter_map(|(follower, l)| {
                let m = l.mimic?;
                let leader = m.leader;
                Some((Coupling { follower, leader }, (m.multiplier, m.offset)))
            })
            .unzip();
        let rebases = rebases(&model);
        let consts = link_consts(&model, &rebases);
        let key = (
            model.links.iter().map(|l| l.parent).collect(),
            model
                .links
                .iter()
                .zip(&consts)
                .map(|(l, c)| link_kind(l.joint.kind, c))
                .collect(),
            features_of(&model),
            couplings,
        );
        let member = Member {
            entities: model.links.iter().map(|l| l.entity).collect(),
            consts,
            rebases,
            mimic,
        };
        match index.get(&key) {
            Some(&g) => groups[g].1.push(member),
            None => {
                index.insert(key.clone(), groups.len());
                groups.push((key, vec![member]));
            }
        }
    }
    let mut built = Vec::new();
    for (key, mut members) in groups {
        let size = chunk_members(key.0.len());
        while members.len() > size {
            let rest = members.split_off(size);
            built.push(build_group(key.clone(), members, simd));
            members = rest;
        }
        built.push(build_group(key, members, simd));
    }
    built
}

/// Link-members (links × members) a group holds, about: the unit of work the world's
/// threads share out (a shape of over 128 links still takes eight members a group).
/// About 35 µs of one core's semi-implicit Euler step, so a large batch splits into
/// enough groups to keep every thread busy.
pub(crate) const CHUNK_LINKS: usize = 1024;

/// Members per group for articulations of `n` links: `CHUNK_LINKS / n`, and a multiple
/// of eight (at least eight), so every group but the last is whole blocks of the widest
/// lanes and the last splits into blocks of eight, four and one just as the unsplit
/// batch would. A lane computes a member exactly as a member alone, so for the
/// fixed-step integrators the split changes no result; Dormand–Prince and implicit
/// midpoint take one step-size or iteration decision per group, which the split then
/// takes per chunk of the batch (fixed by the world's contents, not the thread count).
fn chunk_members(n: usize) -> usize {
    (CHUNK_LINKS / n.max(1) / 8).max(1) * 8
}

fn features_of(model: &ArticulationModel) -> Features {
    let any = |f: fn(&crate::model::ModelLink) -> bool| model.links.iter().any(f);
    Features {
        tau: any(|l| l.tau.is_some()),
        damping: any(|l| l.damping.is_some()),
        spring: any(|l| l.spring.is_some()),
        armature: any(|l| l.armature.is_some()),
        external: any(|l| l.external.is_some()),
        limit: any(|l| l.limit.is_some()),
    }
}

/// The rotation that re-bases a link frame so its joint axis becomes +z (the identity
/// when the axis already is +z, and for fixed, spherical and free joints).
fn rebase(kind: JointKind, axis: DVec3) -> DMat3 {
    if !matches!(kind, JointKind::Revolute | JointKind::Prismatic) || axis == DVec3::Z {
        DMat3::IDENTITY
    } else {
        DMat3::from_quat(DQuat::from_rotation_arc(DVec3::Z, axis))
    }
}

/// A link's kind for the passes.
fn link_kind(kind: JointKind, c: &LinkConst) -> LinkKind {
    match kind {
        JointKind::Revolute if c.x_tree.e == M3::identity() => LinkKind::RevoluteAligned,
        JointKind::Revolute => LinkKind::Revolute,
        JointKind::Prismatic => LinkKind::Prismatic,
        JointKind::Fixed => LinkKind::Fixed,
        JointKind::Spherical => LinkKind::Spherical,
        JointKind::Free => LinkKind::Free,
    }
}

fn rebases(model: &ArticulationModel) -> Vec<DMat3> {
    model
        .links
        .iter()
        .map(|l| rebase(l.joint.kind, l.joint.axis))
        .collect()
}

/// Each link's constants in re-based frames: `X_tree` from the parent's re-based
/// frame and the body's inertia in its own.
fn link_consts(model: &ArticulationModel, rebases: &[DMat3]) -> Vec<LinkConst> {
    model
        .links
        .iter()
        .zip(rebases)
        .map(|(link, &r_a)| {
            let r_ap = link.parent.map_or(DMat3::IDENTITY, |p| rebases[p]);
            let Placement {
                rotation: r_j,
                translation: p_j,
            } = link.joint.origin;
            let x_tree = Transform::from_pose(r_ap.transpose() * r_j * r_a, r_ap.transpose() * p_j);
            let b = &link.body;
            let inertia = RigidInertia::from_com(
                b.mass,
                r_a.transpose() * b.com,
                r_a.transpose() * b.inertia * r_a,
            );
            LinkConst { x_tree, inertia }
        })
        .collect()
}

fn build_group(
    (parents, kind, features, couplings): Key,
    members: Vec<Member>,
    simd: Simd,
) -> ChainGroup {
    let n = parents.len();
    let lanes = members.len();
    let link_rows = n * lanes;
    let mut entity = vec![members[0].entities[0]; link_rows];
    let mut rebase = Vec::new();
    if features.external {
        rebase = vec![DMat3::IDENTITY; link_rows];
    }
    for (lane, member) in members.iter().enumerate() {
        for (i, &e) in member.entities.iter().enumerate() {
            entity[i * lanes + lane] = e;
            if features.external {
                rebase[i * lanes + lane] = member.rebases[i];
            }
        }
    }
    // Coordinates: each link's first configuration and velocity row.
    let (mut q_at, mut v_at, mut multi_at) = (Vec::new(), Vec::new(), Vec::new());
    let (mut q_link, mut v_link) = (Vec::new(), Vec::new());
    let mut multi = 0;
    for (i, k) in kind.iter().enumerate() {
        q_at.push(q_link.len());
        v_at.push(v_link.len());
        q_link.extend(std::iter::repeat_n(i, k.q_rows()));
        v_link.extend(std::iter::repeat_n(i, k.v_rows()));
        multi_at.push(multi);
        multi += usize::from(k.is_multi());
    }
    let (nq, nv) = (q_link.len(), v_link.len());
    let on = |f: bool| if f { vec![0.0; nv * lanes] } else { Vec::new() };
    let mut has_children = vec![false; n];
    let mut first_child = vec![false; n];
    // Walking children first (as the inward pass does), the first child seen of each
    // parent is its first child.
    for i in (0..n).rev() {
        if let Some(p) = parents[i] {
            first_child[i] = !has_children[p];
            has_children[p] = true;
        }
    }
    let k = couplings.len();
    let per_coupling = |get: fn(&(f64, f64)) -> f64| -> Vec<f64> {
        (0..k * lanes)
            .map(|r| get(&members[r % lanes].mimic[r / lanes]))
            .collect()
    };
    let mimic = MimicRows {
        gain: per_coupling(|m| m.0),
        offset: per_coupling(|m| m.1),
        y: vec![0.0; k * nv * lanes],
    };
    let (pairs, pair_fixes) = Pair::of(&parents, &couplings);
    let sizes = (k, pairs.len());
    let consts: Vec<&[LinkConst]> = members.iter().map(|m| m.consts.as_slice()).collect();
    let segments = segments(&consts, simd, &kind, &has_children);
    drop(consts);
    drop(members);
    let scratch = ScratchRows {
        eight: LaneScratch::new(
            n,
            multi,
            features.external,
            sizes,
            segments.eight.blocks > 0,
        ),
        four: LaneScratch::new(n, multi, features.external, sizes, segments.four.blocks > 0),
        one: LaneScratch::new(n, multi, features.external, sizes, segments.one.blocks > 0),
    };
    let state = || ChainState {
        q: vec![0.0; nq * lanes],
        qd: vec![0.0; nv * lanes],
        qdd: vec![0.0; nv * lanes],
    };
    ChainGroup {
        layout: Layout {
            n,
            lanes,
            simd,
            parent_block: parents.iter().map(|p| p.map_or(0, |p| p + 1)).collect(),
            kind,
            has_children,
            first_child,
            features,
            q_at,
            v_at,
            nv,
            multi_at,
            multi,
            v_link,
            q_link,
            entity,
            rebase,
            couplings,
            pairs,
            pair_fixes,
        },
        segments,
        inputs: JointInputs {
            tau: on(features.tau),
            damping: on(features.damping || features.limit),
            stiffness: on(features.spring || features.limit),
            rest: on(features.spring || features.limit),
            armature: on(features.armature),
            external: if features.external {
                vec![0.0; link_rows * EXTERNAL]
            } else {
                Vec::new()
            },
        },
        state: state(),
        scratch,
        saved: state(),
        limits: LimitRows::default(),
        mimic,
    }
}

/// Split the members into blocks of eight, then four, then one, as wide as `simd`
/// goes, and lay each block's constants out in its lane type.
fn segments(all: &[&[LinkConst]], simd: Simd, kind: &[LinkKind], children: &[bool]) -> Segments {
    let count = all.len();
    let eight = if simd.lanes() >= 8 { count / 8 } else { 0 };
    let four = if simd.lanes() >= 4 {
        (count - 8 * eight) / 4
    } else {
        0
    };
    let eight = Segment::new(0, eight, all, kind, children);
    let four = Segment::new(eight.end(), four, all, kind, children);
    let one = Segment::new(four.end(), count - four.end(), all, kind, children);
    Segments { eight, four, one }
}
