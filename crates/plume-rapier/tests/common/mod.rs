//! Shared helpers: the fixture reader and the thesis scenes.
//!
//! The fixtures are the project's Pinocchio 4.1 reference files in the root
//! `tests/fixtures/` (format in its README); they are read in place rather than copied.
#![allow(dead_code)] // each test binary uses a different subset

use glam::{DMat3, DVec3};
use plume_core::{ArticulationSpec, Body, Joint, LinkSpec, World};
use serde::Deserialize;
use std::path::{Path, PathBuf};

pub const G: DVec3 = DVec3::new(0.0, -9.81, 0.0);
pub const DT: f64 = 1.0 / 60.0;
/// The thesis pendulums' starting angles.
pub const DEG45: f64 = std::f64::consts::FRAC_PI_4;
pub const DEG135: f64 = 3.0 * std::f64::consts::FRAC_PI_4;

/// A scene in the fixture JSON format.
#[derive(Deserialize)]
pub struct Scene {
    pub gravity: [f64; 3],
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
}

/// An ABA fixture: one state and the reference q̈ there.
#[derive(Deserialize)]
pub struct AbaFixture {
    pub scene: Scene,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub tau: Vec<f64>,
    pub qdd_longdouble: Vec<f64>,
    #[serde(rename = "cond_M")]
    pub cond_m: f64,
}

pub fn fixture_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures")
}

pub fn aba_fixtures() -> Vec<(String, AbaFixture)> {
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
            let text = std::fs::read_to_string(&p).unwrap();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, serde_json::from_str(&text).unwrap())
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

pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// The thesis cube: mass 1, inertia 1/6, hung corner to corner.
pub fn cube() -> Body {
    Body::new(
        1.0,
        DVec3::new(0.0, -std::f64::consts::FRAC_1_SQRT_2, 0.0),
        DMat3::from_diagonal(DVec3::splat(1.0 / 6.0)),
    )
}

/// The thesis pendulum with `n` cubes, first joint at `q0` rad.
pub fn thesis_pendulum(n: usize, q0: f64) -> ArticulationSpec {
    let mut spec = ArticulationSpec::new();
    for i in 0..n {
        let y = if i == 0 {
            0.0
        } else {
            -std::f64::consts::SQRT_2
        };
        let joint = Joint::revolute(DVec3::Z).at(DVec3::new(0.0, y, 0.0), DVec3::ZERO);
        let mut link = LinkSpec::new(format!("link{}", i + 1), cube(), joint);
        if i == 0 {
            link = link.q(q0);
        } else {
            link = link.parent(format!("link{i}"));
        }
        spec = spec.link(link);
    }
    spec
}

/// The benchmarks' chain: `n` links with joint axes cycling through z, x and a skew
/// axis, each joint 0.5 m below the last, started slightly bent.
pub fn chain(n: usize) -> ArticulationSpec {
    let axes = [DVec3::Z, DVec3::X, DVec3::new(1.0, 0.0, 1.0).normalize()];
    let body = Body::new(
        0.5,
        DVec3::new(0.0, -0.25, 0.0),
        DMat3::from_diagonal(DVec3::new(0.011, 0.002, 0.011)),
    );
    let mut spec = ArticulationSpec::new();
    for i in 0..n {
        let at = DVec3::new(0.0, if i == 0 { 0.0 } else { -0.5 }, 0.0);
        let joint = Joint::revolute(axes[i % 3]).at(at, DVec3::ZERO);
        let mut link = LinkSpec::new(format!("l{i}"), body, joint).q(0.05);
        if i > 0 {
            link = link.parent(format!("l{}", i - 1));
        }
        spec = spec.link(link);
    }
    spec
}

/// plume's q̈ at the spec's initial state.
pub fn plume_qdd(spec: &ArticulationSpec, gravity: DVec3) -> Vec<f64> {
    let mut w = World::new(gravity);
    let id = w.add_articulation(spec).unwrap();
    w.forward().unwrap();
    w.qdd(id)
}
