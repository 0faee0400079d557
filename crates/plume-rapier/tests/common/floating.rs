//! The floating-base fixtures (`tests/fixtures/aba_floating/*.json` at the workspace
//! root, format in `tests/fixtures/README.md`): Pinocchio 4.1's `aba` on 40 random
//! trees, most with a free root, with ball, revolute and prismatic joints below, some
//! massless links and some external forces. The scene reader is the shared one
//! (`tests/common/fixtures.rs`, `FloatingScene`).

use super::{fixture_dir, read_json, External, FloatingScene};
use glam::DVec3;
use plume_core::ArticulationSpec;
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

impl FloatingFixture {
    pub fn gravity(&self) -> DVec3 {
        self.scene.gravity.into()
    }

    pub fn spec(&self) -> ArticulationSpec {
        self.scene.spec(&self.external)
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
