//! Shared helpers: the fixture reader and the thesis scenes.
//!
//! The fixtures are the project's Pinocchio 4.1 reference files in the root
//! `tests/fixtures/` (format in its README); they are read in place rather than copied.
#![allow(dead_code)] // each test binary uses a different subset

use glam::{DMat3, DVec3};
use plume_core::{ArticulationSpec, Body, Joint, LinkSpec, World};
use serde::Deserialize;

#[path = "../../../../tests/common/fixtures.rs"]
mod fixtures;
#[allow(unused_imports)] // as for dead_code: not every test binary reads fixtures
pub use fixtures::*;
mod floating;
#[allow(unused_imports)]
pub use floating::*;

pub const G: DVec3 = DVec3::new(0.0, -9.81, 0.0);
pub const DT: f64 = 1.0 / 60.0;
/// The thesis pendulums' starting angles.
pub const DEG45: f64 = std::f64::consts::FRAC_PI_4;
pub const DEG135: f64 = 3.0 * std::f64::consts::FRAC_PI_4;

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

pub fn aba_fixtures() -> Vec<(String, AbaFixture)> {
    read_aba_fixtures()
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
