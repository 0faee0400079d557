//! The chain builder: models → link-major chain groups, with joint axes re-based to +z.

use super::{
    ChainGroup, ChainState, Features, JointInputs, Layout, LinkConst, LinkKind, LinkScratch, Wide,
    WideConst, WideScratch,
};
use crate::joint::{JointKind, Placement};
use crate::model::ArticulationModel;
use crate::spatial::lanes::{self, F4, M3, S3, V3};
use crate::spatial::{RigidInertia, Transform};
use crate::ArticulationId;
use glam::{DMat3, DQuat, DVec3};
use std::collections::HashMap;

/// Group the articulations by (topology, features) and build each group.
pub(crate) fn build_groups(models: &[(ArticulationId, ArticulationModel)]) -> Vec<ChainGroup> {
    type Key = (Vec<Option<usize>>, Vec<LinkKind>, Features);
    let mut order: Vec<Key> = Vec::new();
    let mut members: HashMap<Key, Vec<usize>> = HashMap::new();
    let frames: Vec<Vec<LinkConst>> = models.iter().map(|(_, m)| link_consts(m)).collect();
    for (m, (_, model)) in models.iter().enumerate() {
        let key = (
            model.links.iter().map(|l| l.parent).collect(),
            model
                .links
                .iter()
                .zip(&frames[m])
                .map(|(l, c)| link_kind(l.joint.kind, c))
                .collect(),
            features_of(model),
        );
        members.entry(key.clone()).or_insert_with(|| {
            order.push(key.clone());
            Vec::new()
        });
        members.get_mut(&key).expect("just inserted").push(m);
    }
    order
        .into_iter()
        .map(|key| {
            let ms = &members[&key];
            let group: Vec<_> = ms
                .iter()
                .map(|&m| (&models[m].1, frames[m].as_slice()))
                .collect();
            build_group(key.1, key.2, group)
        })
        .collect()
}

fn features_of(model: &ArticulationModel) -> Features {
    let any = |f: fn(&crate::model::ModelLink) -> bool| model.links.iter().any(f);
    Features {
        tau: any(|l| l.tau.is_some()),
        damping: any(|l| l.damping.is_some()),
        spring: any(|l| l.spring.is_some()),
        armature: any(|l| l.armature.is_some()),
    }
}

/// The rotation that re-bases a link frame so its joint axis becomes +z (the identity
/// when the axis already is +z, and for fixed joints).
fn rebase(kind: JointKind, axis: DVec3) -> DMat3 {
    if kind == JointKind::Fixed || axis == DVec3::Z {
        DMat3::IDENTITY
    } else {
        DMat3::from_quat(DQuat::from_rotation_arc(DVec3::Z, axis))
    }
}

/// A link's kind for the passes.
fn link_kind(kind: JointKind, c: &LinkConst) -> LinkKind {
    match kind {
        JointKind::Revolute if c.x_tree.e == DMat3::IDENTITY => LinkKind::RevoluteAligned,
        JointKind::Revolute => LinkKind::Revolute,
        JointKind::Prismatic => LinkKind::Prismatic,
        JointKind::Fixed => LinkKind::Fixed,
    }
}

/// Each link's constants in re-based frames: `X_tree` from the parent's re-based
/// frame and the body's inertia in its own.
fn link_consts(model: &ArticulationModel) -> Vec<LinkConst> {
    let rebases: Vec<DMat3> = model
        .links
        .iter()
        .map(|l| rebase(l.joint.kind, l.joint.axis))
        .collect();
    model
        .links
        .iter()
        .zip(&rebases)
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
    kind: Vec<LinkKind>,
    features: Features,
    members: Vec<(&ArticulationModel, &[LinkConst])>,
) -> ChainGroup {
    let first = members[0].0;
    let n = first.links.len();
    let lanes = members.len();
    let rows = (n + 1) * lanes;
    let world = LinkConst {
        x_tree: Transform::IDENTITY,
        inertia: RigidInertia::from_com(0.0, DVec3::ZERO, DMat3::ZERO),
    };
    let mut consts = vec![world; rows];
    let mut entity = vec![first.links[0].entity; rows];
    for (lane, (model, link_consts)) in members.iter().enumerate() {
        for (i, (link, c)) in model.links.iter().zip(link_consts.iter()).enumerate() {
            let k = (i + 1) * lanes + lane;
            consts[k] = *c;
            entity[k] = link.entity;
        }
    }
    let on = |f: bool| if f { vec![0.0; rows] } else { Vec::new() };
    let parents: Vec<Option<usize>> = first.links.iter().map(|l| l.parent).collect();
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
    let wide = wide_copy(&kind, features, lanes, &consts);
    ChainGroup {
        layout: Layout {
            n,
            lanes,
            parent_block: parents.iter().map(|p| p.map_or(0, |p| p + 1)).collect(),
            kind,
            has_children,
            first_child,
            features,
            entity,
        },
        consts,
        inputs: JointInputs {
            tau: on(features.tau),
            damping: on(features.damping),
            stiffness: on(features.spring),
            rest: on(features.spring),
            armature: on(features.armature),
        },
        state: ChainState {
            q: vec![0.0; rows],
            qd: vec![0.0; rows],
            qdd: vec![0.0; rows],
        },
        scratch: vec![LinkScratch::default(); n + 1],
        saved: ChainState {
            q: vec![0.0; rows],
            qd: vec![0.0; rows],
            qdd: vec![0.0; rows],
        },
        wide,
    }
}

/// The four-lane copy of a group's constants, if the four-lane passes apply: at least
/// four members, revolute joints only, no damping, spring or armature (whose
/// implicit terms the four-lane passes do not carry), on a CPU with AVX2 and FMA.
fn wide_copy(
    kind: &[LinkKind],
    features: Features,
    lanes: usize,
    consts: &[LinkConst],
) -> Option<Wide> {
    let revolute = kind
        .iter()
        .all(|k| matches!(k, LinkKind::RevoluteAligned | LinkKind::Revolute));
    let plain = !features.damping && !features.spring && !features.armature;
    if lanes < 4 || !revolute || !plain || !lanes::accelerated() {
        return None;
    }
    let blocks = lanes / 4;
    let n = kind.len();
    let mut wide = vec![WideConst::default(); (n + 1) * blocks];
    for row in 1..=n {
        for b in 0..blocks {
            let at = |lane: usize| &consts[row * lanes + 4 * b + lane];
            let f = |get: &dyn Fn(&LinkConst) -> f64| F4([0, 1, 2, 3].map(|l| get(at(l))));
            let v = |get: &dyn Fn(&LinkConst) -> DVec3| {
                V3::new(f(&|c| get(c).x), f(&|c| get(c).y), f(&|c| get(c).z))
            };
            wide[row * blocks + b] = WideConst {
                e: M3 {
                    x_axis: v(&|c| c.x_tree.e.x_axis),
                    y_axis: v(&|c| c.x_tree.e.y_axis),
                    z_axis: v(&|c| c.x_tree.e.z_axis),
                },
                r: v(&|c| c.x_tree.r),
                mass: f(&|c| c.inertia.mass),
                h: v(&|c| c.inertia.h),
                i_o: S3 {
                    xx: f(&|c| c.inertia.i_o.xx),
                    yy: f(&|c| c.inertia.i_o.yy),
                    zz: f(&|c| c.inertia.i_o.zz),
                    xy: f(&|c| c.inertia.i_o.xy),
                    xz: f(&|c| c.inertia.i_o.xz),
                    yz: f(&|c| c.inertia.i_o.yz),
                },
            };
        }
    }
    Some(Wide {
        blocks,
        consts: wide,
        scratch: vec![WideScratch::default(); n + 1],
    })
}
