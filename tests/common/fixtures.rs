//! The fixture scene reader, shared by the root tests and plume-rapier's (which
//! include this file by path): the JSON format of `tests/fixtures/` (see its README).

use glam::DVec3;
use plume_core::{ArticulationId, ArticulationSpec, Body, Joint, LinkSpec, World};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A scene in the fixture JSON format (see `tests/fixtures/README.md`).
#[derive(Deserialize)]
pub struct Scene {
    pub name: String,
    pub gravity: [f64; 3],
    pub dt: f64,
    pub links: Vec<SceneLink>,
}

#[derive(Deserialize)]
pub struct SceneLink {
    pub name: String,
    pub parent: i64,
    pub joint: SceneJoint,
    pub mass: f64,
    pub com: [f64; 3],
    pub inertia: [f64; 6],
    pub q0: f64,
    pub qd0: f64,
    pub tau: f64,
    pub damping: f64,
}

#[derive(Deserialize)]
pub struct SceneJoint {
    #[serde(rename = "type")]
    pub kind: String,
    pub axis: [f64; 3],
    pub origin_xyz: [f64; 3],
    pub origin_rpy: [f64; 3],
}

impl Scene {
    /// The articulation, with q0, qd0 as initial state and tau as constant forces.
    pub fn spec(&self) -> ArticulationSpec {
        let mut spec = ArticulationSpec::new();
        for l in &self.links {
            let axis = DVec3::from(l.joint.axis);
            let joint = match l.joint.kind.as_str() {
                "revolute" => Joint::revolute(axis),
                "prismatic" => Joint::prismatic(axis),
                "fixed" => Joint::fixed(),
                other => panic!("fixture joint type {other}"),
            }
            .at(l.joint.origin_xyz.into(), l.joint.origin_rpy.into());
            let body = Body::from_entries(l.mass, l.com.into(), l.inertia);
            let mut link = LinkSpec::new(&l.name, body, joint).q(l.q0).qd(l.qd0);
            if l.parent >= 0 {
                link = link.parent(&self.links[l.parent as usize].name);
            }
            if l.tau != 0.0 {
                link = link.tau(l.tau);
            }
            if l.damping != 0.0 {
                link = link.damping(l.damping);
            }
            spec = spec.link(link);
        }
        spec
    }

    /// A world holding this scene's one articulation.
    pub fn world(&self) -> (World, ArticulationId) {
        let mut world = World::new(self.gravity.into());
        let id = world
            .add_articulation(&self.spec())
            .expect("fixture scenes are valid");
        (world, id)
    }
}

/// A scene of `tests/fixtures/aba_floating/` (free, spherical and 1-dof joints).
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

impl FloatingScene {
    /// The articulation (Pinocchio's conventions, see `tests/fixtures/README.md`), with
    /// `external` forces on their links.
    pub fn spec(&self, external: &[External]) -> ArticulationSpec {
        let mut spec = ArticulationSpec::new();
        for (i, l) in self.links.iter().enumerate() {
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
                link = link.parent(&self.links[l.parent as usize].name);
            }
            for e in external.iter().filter(|e| e.link == i) {
                link = link.external(e.force.into(), e.torque.into(), Some(e.point.into()));
            }
            spec = spec.link(link);
        }
        spec
    }
}

/// The project's `tests/fixtures/`, found from whichever package the tests belong to.
pub fn fixture_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .map(|d| d.join("tests/fixtures"))
        .find(|d| d.join("aba").is_dir())
        .expect("tests/fixtures/aba above the package")
}

pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> T {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Every ABA fixture file, sorted by name, read as `T` (each test picks its fields).
pub fn read_aba_fixtures<T: serde::de::DeserializeOwned>() -> Vec<(String, T)> {
    let mut paths: Vec<_> = std::fs::read_dir(fixture_dir().join("aba"))
        .expect("tests/fixtures/aba exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    paths.sort();
    assert_eq!(paths.len(), 83, "every fixture file is present");
    paths
        .into_iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            let fixture = read_json(&p);
            (name, fixture)
        })
        .collect()
}

/// max |a − b| / max |b|: the relative error measure the fixtures use.
pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    diff / scale.max(f64::MIN_POSITIVE)
}
