//! The floating-base fixtures (`tests/fixtures/aba_floating/*.json` at the workspace
//! root, format in `tests/fixtures/README.md`): Pinocchio 4.1's `aba` on 40 random
//! trees, most with a free root, with ball, revolute and prismatic joints below, some
//! massless links and some external forces. The same reader as the root
//! `tests/fixtures_floating.rs`, which is a test binary and cannot be shared.

use super::{fixture_dir, read_json};
use glam::DVec3;
use plume_core::{ArticulationSpec, Body, Joint, LinkSpec};
use serde::Deserialize;

#[derive(Deserialize)]
pub struct FloatingFixture {
    pub scene: FloatingScene,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub tau: Vec<f64>,
    pub external: Vec<External>,
    pub qdd: Vec<f64>,
    pub tol_rel_hint: f64,
    #[serde(rename = "cond_M")]
    pub cond_m: f64,
    pub nq: usize,
    pub nv: usize,
}

#[derive(Deserialize)]
pub struct FloatingScene {
    pub gravity: [f64; 3],
    pub links: Vec<FloatingLink>,
}

#[derive(Deserialize)]
pub struct FloatingLink {
    pub name: String,
    pub parent: i64,
    pub joint: FloatingJoint,
    pub mass: f64,
    pub com: [f64; 3],
    pub inertia: [f64; 6],
}

#[derive(Deserialize)]
pub struct FloatingJoint {
    #[serde(rename = "type")]
    pub kind: String,
    #[serde(default)]
    pub axis: [f64; 3],
    pub origin_xyz: [f64; 3],
    pub origin_rpy: [f64; 3],
}

#[derive(Deserialize)]
pub struct External {
    pub link: usize,
    pub force: [f64; 3],
    pub torque: [f64; 3],
    pub point: [f64; 3],
}

impl FloatingFixture {
    pub fn gravity(&self) -> DVec3 {
        self.scene.gravity.into()
    }

    pub fn spec(&self) -> ArticulationSpec {
        let mut spec = ArticulationSpec::new();
        for (i, l) in self.scene.links.iter().enumerate() {
            let axis = DVec3::from(l.joint.axis);
            let joint = match l.joint.kind.as_str() {
                "revolute" => Joint::revolute(axis),
                "prismatic" => Joint::prismatic(axis),
                "spherical" => Joint::spherical(),
                "free" => Joint::free(),
                other => panic!("fixture joint type {other}"),
            }
            .at(l.joint.origin_xyz.into(), l.joint.origin_rpy.into());
            let body = Body::from_entries(l.mass, l.com.into(), l.inertia);
            let mut link = LinkSpec::new(&l.name, body, joint);
            if l.parent >= 0 {
                link = link.parent(&self.scene.links[l.parent as usize].name);
            }
            for e in self.external.iter().filter(|e| e.link == i) {
                link = link.external(e.force.into(), e.torque.into(), Some(e.point.into()));
            }
            spec = spec.link(link);
        }
        spec
    }
}

pub fn floating_fixtures() -> Vec<(String, FloatingFixture)> {
    let dir = fixture_dir().join("aba_floating");
    let mut out: Vec<(String, FloatingFixture)> = std::fs::read_dir(&dir)
        .expect("fixtures present")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                read_json(&p),
            )
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    assert_eq!(out.len(), 40, "every floating fixture is read");
    out
}
