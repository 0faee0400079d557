//! Derivatives of forward dynamics (`World::derivatives`) against Pinocchio and
//! against central differences of plume's own `forward`.
//!
//! `tests/fixtures/aba_derivatives/*.json` (copied unchanged from the project's shared
//! reference fixtures; format in `tests/fixtures/README.md`): Pinocchio 4.1's
//! `computeABADerivatives` at the states of the 1-dof fixtures (`aba_NNN`) and the
//! floating ones (`floating_NNN`: free and spherical joints, massless links,
//! external forces), tangent-space derivatives for the multi-dof joints.

mod common;

use common::{integrate, External, FloatingScene, Rng, Scene};
use glam::{DMat3, DVec3};
use plume::{
    ArticulationId, ArticulationSpec, Body, Derivatives, Joint, JointLimit, LinkSpec, World,
};
use serde::Deserialize;

#[derive(Deserialize)]
struct Fixture {
    kind: String,
    scene: serde_json::Value,
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
    #[serde(default)]
    external: Vec<External>,
    qdd: Vec<f64>,
    ddq_dq: Vec<Vec<f64>>,
    ddq_dv: Vec<Vec<f64>>,
    #[serde(rename = "Minv")]
    minv: Vec<Vec<f64>>,
    /// Whether `ddq_dq` is Pinocchio's analytical one (false where external forces
    /// are fixed in the world: there it is a central difference).
    #[serde(default = "yes")]
    ddq_dq_is_analytic: bool,
    #[serde(default)]
    ddq_dq_fd_noise: f64,
    /// The source fixture's file name.
    source: String,
}

fn yes() -> bool {
    true
}

impl Fixture {
    /// cond(M) at the fixture's state, from its source fixture.
    fn cond_m(&self) -> f64 {
        let dir = if self.kind == "aba" {
            "aba"
        } else {
            "aba_floating"
        };
        let path = common::fixture_dir().join(dir).join(&self.source);
        let source: serde_json::Value = common::read_json(&path);
        source["cond_M"]
            .as_f64()
            .expect("every source fixture has cond_M")
    }

    fn world(&self) -> (World, ArticulationId) {
        let (mut world, id) = if self.kind == "aba" {
            let scene: Scene = serde_json::from_value(self.scene.clone()).unwrap();
            scene.world()
        } else {
            let scene: FloatingScene = serde_json::from_value(self.scene.clone()).unwrap();
            let mut world = World::new(scene.gravity.into());
            let id = world.add_articulation(&scene.spec(&self.external)).unwrap();
            (world, id)
        };
        world.set_q(id, &self.q).unwrap();
        world.set_qd(id, &self.qd).unwrap();
        world.set_tau(id, &self.tau).unwrap();
        (world, id)
    }
}

fn fixtures() -> Vec<(String, Fixture)> {
    let dir = common::fixture_dir().join("aba_derivatives");
    let mut out: Vec<(String, Fixture)> = std::fs::read_dir(&dir)
        .expect("fixtures present")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, common::read_json(&p))
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    assert_eq!(out.len(), 97, "every derivative fixture is read");
    out
}

/// max |a − b| / max |b| over a row-major `a` and the fixture's rows `b`, with
/// max |b| at least 1e-6: a matrix that vanishes analytically (a lone joint's ∂q̈/∂q̇
/// at rest in its own frame) holds entries of rounding size, ~1e-17, in both.
fn rel_err_matrix(a: &[f64], b: &[Vec<f64>]) -> f64 {
    let b = b.concat();
    let scale = b.iter().fold(1e-6f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(&b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

#[test]
fn derivatives_match_pinocchio_on_every_fixture() {
    let mut worst = [
        (0.0f64, String::new()),
        (0.0, String::new()),
        (0.0, String::new()),
    ];
    for (name, fx) in fixtures() {
        let (mut world, id) = fx.world();
        let d = world.derivatives(id).unwrap();
        assert!(common::rel_err(&d.qdd, &fx.qdd) < 1e-10, "{name}: q̈");
        // Pinocchio's analytical matrices and plume's are two float64 evaluations of
        // the same expressions, apart by rounding times cond(M) (≤ ~1e4 here): 1e-9
        // relative, the bound, which the fixtures' own central differences
        // (~1e-9 off) could not pass on the worse files. Where ∂q̈/∂q is itself a
        // central difference (world-fixed external forces), 10× its step noise, as
        // the fixture README says.
        // On the worst-conditioned trees a product M⁻¹·∂τ loses more: its rounding is
        // up to ~ε·nv·cond(M) of its terms, which can be 100× the result where they
        // cancel (floating_004: 48 dof, cond(M) = 4e4, lands at 4e-9).
        let conditioned = 100.0 * f64::EPSILON * fx.qd.len() as f64 * fx.cond_m();
        let tol_dq = if fx.ddq_dq_is_analytic {
            1e-9
        } else {
            10.0 * fx.ddq_dq_fd_noise.max(1e-9)
        };
        let errs = [
            (rel_err_matrix(&d.ddq_dq, &fx.ddq_dq), tol_dq),
            (rel_err_matrix(&d.ddq_dqd, &fx.ddq_dv), 1e-9),
            (rel_err_matrix(&d.minv, &fx.minv), 1e-9),
        ];
        for (k, ((err, tol), what)) in errs.iter().zip(["∂q̈/∂q", "∂q̈/∂q̇", "M⁻¹"]).enumerate()
        {
            let tol = tol.max(conditioned);
            assert!(
                *err <= tol,
                "{name}: {what} relative error {err:e} > {tol:e}"
            );
            if fx.ddq_dq_is_analytic && *err > worst[k].0 {
                worst[k] = (*err, name.clone());
            }
        }
    }
    println!("worst relative errors against Pinocchio (analytical references): {worst:?}");
}

fn qdd_at(world: &mut World, id: ArticulationId, q: &[f64], qd: &[f64], tau: &[f64]) -> Vec<f64> {
    world.set_q(id, q).unwrap();
    world.set_qd(id, qd).unwrap();
    world.set_tau(id, tau).unwrap();
    world.forward().unwrap();
    world.qdd(id)
}

/// Central differences (step `h`) of `World::forward` in q (tangent space), q̇ and τ:
/// three row-major `nv × nv` matrices.
fn central_differences(world: &mut World, id: ArticulationId, h: f64) -> [Vec<f64>; 3] {
    let (q, qd, tau) = (world.q(id), world.qd(id), world.tau(id));
    let n = qd.len();
    let mut out = [vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n * n]];
    for j in 0..n {
        let mut e = vec![0.0; n];
        let mut column = |world: &mut World, which: usize| {
            e[j] = h;
            let plus = match which {
                0 => qdd_at(world, id, &integrate(world, id, &q, &e), &qd, &tau),
                1 => qdd_at(world, id, &q, &add(&qd, &e), &tau),
                _ => qdd_at(world, id, &q, &qd, &add(&tau, &e)),
            };
            e[j] = -h;
            let minus = match which {
                0 => qdd_at(world, id, &integrate(world, id, &q, &e), &qd, &tau),
                1 => qdd_at(world, id, &q, &add(&qd, &e), &tau),
                _ => qdd_at(world, id, &q, &qd, &add(&tau, &e)),
            };
            e[j] = 0.0;
            (0..n)
                .map(|i| (plus[i] - minus[i]) / (2.0 * h))
                .collect::<Vec<_>>()
        };
        for (which, m) in out.iter_mut().enumerate() {
            for (i, x) in column(world, which).into_iter().enumerate() {
                m[i * n + j] = x;
            }
        }
    }
    qdd_at(world, id, &q, &qd, &tau);
    out
}

fn add(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + y).collect()
}

/// `World::derivatives` against central differences of `World::forward`.
fn check_against_differences(world: &mut World, id: ArticulationId, what: &str) -> Derivatives {
    let d = world.derivatives(id).unwrap();
    let fd = central_differences(world, id, 1e-6);
    for (m, f, name) in [
        (&d.ddq_dq, &fd[0], "∂q̈/∂q"),
        (&d.ddq_dqd, &fd[1], "∂q̈/∂q̇"),
        (&d.minv, &fd[2], "M⁻¹"),
    ] {
        // A central difference with step 1e-6 is off by ~h²·q̈‴ (1e-12) plus rounding
        // ε·|q̈|/h (~1e-10·|q̈|), amplified by cond(M) on these trees (≤ ~1e3): 1e-6
        // relative leaves margin, and a wrong term (a missing spring, a sign, a
        // dropped column) is off by 1e-3 or more.
        let err = common::rel_err(m, f);
        assert!(
            err < 1e-6,
            "{what}: {name} off central differences by {err:e}"
        );
    }
    // The q̈ they are taken at is forward's (two O(n) and O(n³) routes to it, rounding apart).
    let err = common::rel_err(&d.qdd, &world.qdd(id));
    assert!(err < 1e-10, "{what}: q̈ off forward's by {err:e}");
    d
}

/// A random state: q ⊕ (random δ) from the neutral q, random q̇ and τ.
fn randomise(world: &mut World, id: ArticulationId, rng: &mut Rng) {
    let nv = world.nv(id);
    let delta: Vec<f64> = (0..nv).map(|_| rng.uniform(-1.5, 1.5)).collect();
    let q = integrate(world, id, &world.q(id), &delta);
    let qd: Vec<f64> = (0..nv).map(|_| rng.uniform(-2.0, 2.0)).collect();
    let tau: Vec<f64> = (0..nv).map(|_| rng.uniform(-3.0, 3.0)).collect();
    world.set_q(id, &q).unwrap();
    world.set_qd(id, &qd).unwrap();
    world.set_tau(id, &tau).unwrap();
}

#[test]
fn derivatives_match_central_differences_on_random_trees_with_every_component() {
    let mut rng = Rng::new(0xD1FF);
    for trial in 0..12 {
        let n = 2 + trial % 6;
        let mut world = World::new(common::random_gravity(&mut rng));
        let id = world
            .add_articulation(&common::random_full_tree(&mut rng, n))
            .unwrap();
        randomise(&mut world, id, &mut rng);
        check_against_differences(&mut world, id, &format!("tree {trial} ({n} links)"));
    }
}

#[test]
fn derivatives_match_central_differences_on_one_dof_trees() {
    let mut rng = Rng::new(0x1D0F);
    let extras = common::Extras {
        damping: true,
        spring: true,
        armature: true,
        fixed: true,
    };
    for trial in 0..8 {
        let n = 1 + 3 * trial;
        let mut world = World::new(common::random_gravity(&mut rng));
        let id = world
            .add_articulation(&common::random_tree(&mut rng, n, extras))
            .unwrap();
        check_against_differences(&mut world, id, &format!("1-dof tree {trial}"));
    }
}

/// Two links in a chain, the second with a limit `[−0.5, 0.5]`, set to `q1`.
fn limited_pair(q1: f64) -> (World, ArticulationId) {
    let body = Body::new(
        1.0,
        DVec3::new(0.0, -0.5, 0.0),
        DMat3::from_diagonal(DVec3::splat(0.02)),
    );
    let spec = ArticulationSpec::new()
        .link(
            LinkSpec::new("a", body, Joint::revolute(DVec3::Z))
                .q(0.3)
                .qd(0.7),
        )
        .link(
            LinkSpec::new(
                "b",
                body,
                Joint::revolute(DVec3::Z).at(DVec3::new(0.0, -1.0, 0.0), DVec3::ZERO),
            )
            .parent("a")
            .q(q1)
            .qd(-0.4)
            .limit(JointLimit::new(-0.5, 0.5)),
        );
    let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
    let id = world.add_articulation(&spec).unwrap();
    (world, id)
}

#[test]
fn an_engaged_joint_limit_stop_is_a_spring_and_damper_in_the_derivatives() {
    let (mut inside, id) = limited_pair(0.2);
    let free = check_against_differences(&mut inside, id, "within the limit");
    let (mut past, id) = limited_pair(0.8);
    let stopped = check_against_differences(&mut past, id, "past the upper end");
    // The stop pulls joint b back: its own ∂q̈/∂q and ∂q̈/∂q̇ grow far more negative
    // than gravity alone makes them (the default stop is stiff, ω = 120 rad/s).
    assert!(stopped.at(&stopped.ddq_dq, 1, 1) < 100.0 * free.at(&free.ddq_dq, 1, 1).min(-1.0));
    assert!(stopped.at(&stopped.ddq_dqd, 1, 1) < -10.0);
}

#[test]
fn derivatives_with_mimic_joints_are_over_the_independent_joints() {
    let body = Body::new(
        0.5,
        DVec3::new(0.05, -0.2, 0.0),
        DMat3::from_diagonal(DVec3::splat(0.01)),
    );
    let spec = ArticulationSpec::new()
        .link(
            LinkSpec::new("arm", body, Joint::revolute(DVec3::Z))
                .q(0.4)
                .qd(-0.3)
                .tau(0.2),
        )
        .link(
            LinkSpec::new(
                "finger",
                body,
                Joint::prismatic(DVec3::X).at(DVec3::new(0.0, -0.4, 0.0), DVec3::ZERO),
            )
            .parent("arm")
            .q(0.02)
            .qd(0.1)
            .damping(0.3)
            .spring(4.0, 0.0),
        )
        .link(
            LinkSpec::new(
                "twin",
                body,
                Joint::prismatic(DVec3::X).at(DVec3::new(0.0, -0.4, 0.1), DVec3::ZERO),
            )
            .parent("arm")
            .damping(0.2)
            .mimic("finger", -1.0, 0.01),
        );
    let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
    let id = world.add_articulation(&spec).unwrap();
    let d = check_against_differences(&mut world, id, "mimic gripper");
    assert_eq!(d.nv, 2, "the follower is not a coordinate");
}

#[test]
fn a_single_pendulum_has_the_textbook_derivatives() {
    // A point mass m on a massless rod of length l with joint damping b:
    // m·l²·q̈ = −m·g·l·sin q − b·q̇ + τ.
    let (m, l, b, g, q) = (2.0, 0.5, 0.3, 9.81, 0.7);
    let body = Body::new(m, DVec3::new(0.0, -l, 0.0), DMat3::ZERO);
    let spec = ArticulationSpec::new().link(
        LinkSpec::new("bob", body, Joint::revolute(DVec3::Z))
            .q(q)
            .qd(1.3)
            .damping(b),
    );
    let mut world = World::new(DVec3::new(0.0, -g, 0.0));
    let id = world.add_articulation(&spec).unwrap();
    let d = world.derivatives(id).unwrap();
    let inertia = m * l * l;
    // Two or three roundings of quantities of order 1.
    assert!((d.ddq_dq[0] + g / l * q.cos()).abs() < 1e-13);
    assert!((d.ddq_dqd[0] + b / inertia).abs() < 1e-13);
    assert!((d.minv[0] - 1.0 / inertia).abs() < 1e-13);
}
