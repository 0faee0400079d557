//! Shared test helpers: the fixture scene reader and one seeded random-tree generator.
#![allow(dead_code)] // each test binary uses a different subset of these helpers

mod fixtures;
#[allow(unused_imports)] // as for dead_code: not every test binary reads fixtures
pub use fixtures::*;

use glam::{DMat3, DQuat, DVec3};
use plume::joint::lie;
use plume::{ArticulationId, ArticulationSpec, Body, Joint, LinkSpec, World};

/// SplitMix64: a tiny seeded generator, so every random test is reproducible.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    pub fn vec3(&mut self, r: f64) -> DVec3 {
        DVec3::new(
            self.uniform(-r, r),
            self.uniform(-r, r),
            self.uniform(-r, r),
        )
    }
    pub fn unit(&mut self) -> DVec3 {
        loop {
            let v = self.vec3(1.0);
            if v.length() > 0.1 {
                return v.normalize();
            }
        }
    }
}

/// Which optional joint components a random tree gets.
#[derive(Clone, Copy, Default)]
pub struct Extras {
    pub damping: bool,
    pub spring: bool,
    pub armature: bool,
    pub fixed: bool,
}

/// A random tree of `n` links: each link's parent is a random earlier link or the
/// world, joint kinds mixed (fixed ones too with `extras.fixed`), random axes,
/// offsets, masses 0.1–10 and valid inertias (principal moments from random
/// semi-axes, randomly rotated), random state and forces.
pub fn random_tree(rng: &mut Rng, n: usize, extras: Extras) -> ArticulationSpec {
    let mut spec = ArticulationSpec::new();
    for i in 0..n {
        let axis = rng.unit();
        let roll = rng.uniform(0.0, 1.0);
        let joint = if extras.fixed && i > 0 && roll < 0.2 {
            Joint::fixed()
        } else if roll < 0.6 {
            Joint::revolute(axis)
        } else {
            Joint::prismatic(axis)
        }
        .at(rng.vec3(1.0), rng.vec3(3.0));
        let mass = 10f64.powf(rng.uniform(-1.0, 1.0));
        // Principal moments of a solid ellipsoid with semi-axes a, b, c: always valid.
        let (a, b, c) = (
            rng.uniform(0.1, 1.0),
            rng.uniform(0.1, 1.0),
            rng.uniform(0.1, 1.0),
        );
        let d = DVec3::new(b * b + c * c, a * a + c * c, a * a + b * b) * (mass / 5.0);
        let r = glam::DMat3::from_quat(glam::DQuat::from_scaled_axis(rng.vec3(3.0)));
        let inertia = r * glam::DMat3::from_diagonal(d) * r.transpose();
        let body = Body::new(mass, rng.vec3(0.5), inertia);
        let mut link = LinkSpec::new(format!("l{i}"), body, joint);
        if joint.kind != plume::JointKind::Fixed {
            link = link
                .q(rng.uniform(-2.0, 2.0))
                .qd(rng.uniform(-2.0, 2.0))
                .tau(rng.uniform(-5.0, 5.0));
            if extras.damping {
                link = link.damping(rng.uniform(0.0, 2.0));
            }
            if extras.spring {
                link = link.spring(rng.uniform(0.0, 20.0), rng.uniform(-1.0, 1.0));
            }
            if extras.armature {
                link = link.armature(rng.uniform(0.0, 0.5));
            }
        }
        let parent = rng.below(i + 1); // 0 = world, p = link p − 1
        if parent > 0 {
            link = link.parent(format!("l{}", parent - 1));
        }
        spec = spec.link(link);
    }
    spec
}

pub fn random_gravity(rng: &mut Rng) -> DVec3 {
    rng.vec3(10.0)
}

/// A random tree with every kind of joint and every optional component: a free or
/// spherical root, then spherical, revolute, prismatic and fixed joints, damping,
/// springs, armature, and world-fixed external forces.
pub fn random_full_tree(rng: &mut Rng, n: usize) -> ArticulationSpec {
    let mut spec = ArticulationSpec::new();
    for i in 0..n {
        let roll = rng.uniform(0.0, 1.0);
        let joint = match i {
            0 if roll < 0.5 => Joint::free(),
            0 => Joint::spherical(),
            _ if roll < 0.25 => Joint::spherical(),
            _ if roll < 0.35 => Joint::fixed(),
            _ if roll < 0.75 => Joint::revolute(rng.unit()),
            _ => Joint::prismatic(rng.unit()),
        }
        .at(rng.vec3(0.5), rng.vec3(3.0));
        let mass = 10f64.powf(rng.uniform(-0.5, 0.5));
        let d = DVec3::new(
            rng.uniform(0.2, 1.0),
            rng.uniform(0.2, 1.0),
            rng.uniform(0.2, 1.0),
        );
        let moments = DVec3::new(d.y + d.z, d.x + d.z, d.x + d.y) * (mass / 10.0);
        let r = DMat3::from_quat(DQuat::from_scaled_axis(rng.vec3(3.0)));
        let body = Body::new(
            mass,
            rng.vec3(0.3),
            r * DMat3::from_diagonal(moments) * r.transpose(),
        );
        let mut link = LinkSpec::new(format!("l{i}"), body, joint);
        let nv = joint.kind.nv();
        if nv > 0 {
            let damping: Vec<f64> = (0..nv).map(|_| rng.uniform(0.0, 1.0)).collect();
            link = link.damping(damping.as_slice());
            if nv == 1 {
                // Springs and armature are on 1-dof joints.
                link = link
                    .spring(rng.uniform(0.0, 10.0), rng.uniform(-1.0, 1.0))
                    .armature(rng.uniform(0.0, 0.2));
            }
        }
        if rng.uniform(0.0, 1.0) < 0.4 {
            link = link.external(rng.vec3(5.0), rng.vec3(1.0), Some(rng.vec3(0.5)));
        }
        if i > 0 {
            link = link.parent(format!("l{}", rng.below(i)));
        }
        spec = spec.link(link);
    }
    spec
}

/// `q ⊕ δ` over a whole articulation.
pub fn integrate(world: &World, id: ArticulationId, q: &[f64], delta: &[f64]) -> Vec<f64> {
    let model = world.model(id);
    let mut out = q.to_vec();
    for l in &model.links {
        if let (Some(iq), Some(iv)) = (l.q_index, l.v_index) {
            let (nq, nv) = (l.joint.kind.nq(), l.joint.kind.nv());
            lie::integrate(
                l.joint.kind,
                &q[iq..iq + nq],
                &delta[iv..iv + nv],
                &mut out[iq..iq + nq],
            );
        }
    }
    out
}
