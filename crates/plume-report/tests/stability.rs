//! The stress scenes (`scenes/stress/` at the repository root) and the stability
//! report: each scene under the default integrator at dt = 1/60 either stays stable
//! within a stated bound or is caught diverging with the expected error; implicit
//! joint springs and dampers stay stable over k ∈ [0, 1e9], c ∈ [0, 1e6]; no step
//! ever leaves a non-finite value in the world.
//!
//! Everything runs in the test profile (opt-level 2) in a few seconds: rapier only on
//! a two-link scene, the 1000-link chain only as far as it takes to diverge.

use glam::{DMat3, DVec3};
use plume_core::{
    reference, ArticulationSpec, Body, Integrator, Joint, LinkSpec, StepError, World,
};
use plume_report::{
    load_stress_scenes, stability, EnergyScale, Engine, StabilityOptions, StabilityReport,
    StabilityStatus, StressScene,
};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const SIE: Integrator = Integrator::SemiImplicitEuler;
const DT: f64 = 1.0 / 60.0;
const GRAVITY: DVec3 = DVec3::new(0.0, -9.81, 0.0);

fn stress_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/stress")
}

/// The shipped stress scenes, the 1000-link chain's horizon cut to 0.5 s: under
/// semi-implicit Euler it diverges within 0.2 s, and every step of it costs a few ms
/// (the ABA plus a dense energy evaluation over 1000 links).
fn scenes() -> &'static [StressScene] {
    static SCENES: OnceLock<Vec<StressScene>> = OnceLock::new();
    SCENES.get_or_init(|| {
        let mut scenes = load_stress_scenes(stress_dir()).unwrap_or_else(|e| panic!("{e}"));
        for s in &mut scenes {
            if s.name == "chain_1000" {
                s.horizon = 0.5;
            }
        }
        scenes
    })
}

fn scene(name: &str) -> &'static StressScene {
    scenes()
        .iter()
        .find(|s| s.name == name)
        .unwrap_or_else(|| panic!("no stress scene {name}"))
}

/// Every stress scene under semi-implicit Euler and RK4 at 1/60 s (and the
/// double pendulum at its own 1/10 s), plume only, over each scene's horizon.
fn default_report() -> &'static StabilityReport {
    static REPORT: OnceLock<StabilityReport> = OnceLock::new();
    REPORT.get_or_init(|| {
        let options = StabilityOptions {
            dts: vec![DT],
            integrators: vec![SIE, Integrator::Rk4],
            rapier: false,
            ..StabilityOptions::default()
        };
        stability(scenes(), &options).unwrap()
    })
}

fn row(name: &str, integrator: Integrator, dt: f64) -> &'static plume_report::StabilityRow {
    default_report()
        .row(name, Engine::Plume(integrator), dt)
        .unwrap_or_else(|| panic!("no row {name} {} {dt}", integrator.name()))
}

/// Assert that `name` ran stable under semi-implicit Euler at 1/60 s, with an energy
/// gain of at most `gain` energy scales, and return the row.
fn stable(name: &str, gain: f64) -> &'static plume_report::StabilityRow {
    let r = row(name, SIE, DT);
    assert_eq!(r.status, StabilityStatus::Stable, "{name}: {r:?}");
    let g = r.energy_gain.unwrap();
    assert!(g <= gain, "{name}: energy gain {g:e} > {gain:e} E_s");
    r
}

/// Assert that `name` diverged with |q̇| over the report's bound, between `after` and
/// `before` s, and return the time.
fn diverged_at_qd_limit(name: &str, integrator: Integrator, after: f64, before: f64) -> f64 {
    let r = row(name, integrator, DT);
    match &r.status {
        StabilityStatus::Diverged {
            time,
            error: StepError::LimitExceeded {
                quantity, limit, ..
            },
        } => {
            assert_eq!(*quantity, "qd", "{name}");
            assert_eq!(*limit, StabilityOptions::default().max_qd, "{name}");
            assert!(
                (after..before).contains(time),
                "{name}: diverged at {time} s"
            );
            *time
        }
        other => panic!("{name}: expected |q̇| over the limit, got {other:?}"),
    }
}

#[test]
fn every_stress_scene_loads_and_says_what_it_stresses() {
    let names: Vec<&str> = scenes().iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "chain_1000",
            "double_pendulum_dt10",
            "gyroscopic_spin",
            "heavy_damping",
            "mass_ratio",
            "motorised_arm_torques",
            "ragdoll",
            "stiff_spring",
            "tumbling_box",
            "weightless_tip",
        ]
    );
    // Each file opens with a comment that names its stress, in the numbers the
    // assertions below (and the next test) hold the scene to.
    let stresses = [
        ("chain_1000", "A 1000-link chain released from horizontal"),
        ("double_pendulum_dt10", "stepped at dt = 1/10 s"),
        (
            "gyroscopic_spin",
            "spinning at 100 rad/s about a non-principal axis",
        ),
        ("heavy_damping", "c·dt/I = 100 at dt = 1/60"),
        ("mass_ratio", "Mass ratio 1e4 both ways"),
        (
            "motorised_arm_torques",
            "motors apply 150, 60 and\n# 10 N·m",
        ),
        ("ragdoll", "ragdoll of 16 bodies"),
        ("stiff_spring", "ω·dt ≈ 40 at dt = 1/60"),
        ("tumbling_box", "about its intermediate axis y"),
        ("weightless_tip", "a third link of 1e-9 kg"),
    ];
    for (name, stress) in stresses {
        let text = std::fs::read_to_string(stress_dir().join(format!("{name}.toml"))).unwrap();
        let comment: String = text
            .lines()
            .take_while(|l| l.starts_with('#'))
            .map(|l| format!("{l}\n"))
            .collect();
        assert!(
            comment.contains(stress),
            "{name}: its opening comment says {stress:?}"
        );
    }
    assert_eq!(scene("ragdoll").spec.links.len(), 16);
    let torques: Vec<f64> = scene("motorised_arm_torques").spec.links[1..]
        .iter()
        .map(|l| l.tau.as_ref().unwrap()[0])
        .collect();
    assert_eq!(torques, [150.0, 60.0, 10.0]);
    let chain = scene("chain_1000");
    assert_eq!(chain.spec.links.len(), 1000);
    // Released from horizontal: the top joint at 90°, the rest straight.
    assert_eq!(chain.spec.links[0].q, [std::f64::consts::FRAC_PI_2]);
    assert!(chain.spec.links[1..]
        .iter()
        .all(|l| l.q.iter().all(|&q| q == 0.0)));
    // The file's own horizon (the test cuts it): 2 s, as documented.
    assert_eq!(
        StressScene::load(stress_dir().join("chain_1000.toml"))
            .unwrap()
            .horizon,
        2.0
    );
    assert_eq!(scene("double_pendulum_dt10").dt, 0.1);
    let masses: Vec<f64> = scene("mass_ratio")
        .spec
        .links
        .iter()
        .map(|l| l.body.mass)
        .collect();
    assert_eq!(masses, [1e4, 1.0, 1e4, 1.0], "1e4 both ways");
    assert_eq!(scene("gyroscopic_spin").spec.links[2].qd, [100.0]);
    assert_eq!(scene("weightless_tip").spec.links[2].body.mass, 1e-9);
}

/// The numbers the scene comments quote: ω·dt ≈ 40 for the stiff elbow, c·dt/I ≈ 100
/// for the heavy damper, a non-principal spin axis.
#[test]
fn the_stress_scenes_are_as_stiff_as_their_comments_say() {
    // Stiff spring: with the upper rod swinging freely, the elbow mode of the
    // linearised system is ω² = k·(M⁻¹)₂₂ (gravity adds ~10 N·m/rad next to k = 1e5).
    let s = scene("stiff_spring");
    let mut world = World::new(s.gravity);
    let id = world.add_articulation(&s.spec).unwrap();
    let m = reference::crba(&world.model(id), &world.q(id));
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let k = s.spec.links[1].spring.unwrap().stiffness;
    let omega = (k * m[0][0] / det).sqrt();
    assert!((omega * DT - 40.0).abs() < 1.0, "ω·dt = {}", omega * DT);

    // Heavy damping: c·dt / I for the lower rod about its joint (I = M₂₂).
    let s = scene("heavy_damping");
    let mut world = World::new(s.gravity);
    let id = world.add_articulation(&s.spec).unwrap();
    let m = reference::crba(&world.model(id), &world.q(id));
    let c = s.spec.links[1].damping.as_ref().unwrap()[0];
    assert!(
        (c * DT / m[1][1] - 100.0).abs() < 1.0,
        "c·dt/I = {}",
        c * DT / m[1][1]
    );

    // The rotor spins about z, which is not a principal axis of its inertia.
    let rotor = &scene("gyroscopic_spin").spec.links[2];
    let i = rotor.body.inertia;
    assert_eq!(rotor.joint.axis, DVec3::Z);
    assert!((i * DVec3::Z).cross(DVec3::Z).length() > 4e-4);
}

// --- Each scene under the default integrator at dt = 1/60 s. -----------------------

#[test]
fn chain_1000_diverges_under_semi_implicit_euler() {
    // Joint modes near 2000 rad/s (ω·dt ≈ 30) are far past semi-implicit Euler's
    // ω·dt < 2: the whip blows up within a tenth of a second of falling (seen: 0.117 s,
    // 7 steps); 0.05–0.3 s leaves room for libm differences in those few steps.
    diverged_at_qd_limit("chain_1000", SIE, 0.05, 0.3);
    // The state at the failed step was not kept: every value seen was finite.
    assert!(row("chain_1000", SIE, DT).max_qd.unwrap() <= 1e4);
}

#[test]
fn double_pendulum_is_stable_at_60_hz_and_drifts_at_10_hz() {
    // Semi-implicit Euler's energy error on this non-separable system is first order
    // in dt: seen 0.035 E_s over 10 s at 1/60 s. 0.05 bounds it with a 40 % margin.
    stable("double_pendulum_dt10", 0.05);
    // At the scene's own 1/10 s the same error is ~6× larger per step and compounds:
    // seen 1.05 E_s, finite throughout — drifting, not diverged.
    let r = row("double_pendulum_dt10", SIE, 0.1);
    assert_eq!(r.status, StabilityStatus::Drifting, "{r:?}");
    assert!(r.energy_gain.unwrap() > 0.5, "{r:?}");
    // RK4 (fourth order) at 1/10 s creates no energy (seen 0; it loses 8e-4 E_s).
    let r = row("double_pendulum_dt10", Integrator::Rk4, 0.1);
    assert_eq!(r.status, StabilityStatus::Stable, "{r:?}");
}

#[test]
fn gyroscopic_spin_diverges_under_semi_implicit_euler_but_not_rk4() {
    // Semi-implicit Euler evaluates the velocity-product (gyroscopic) terms at the
    // start of the step; the rotor turns 1.67 rad a step, and its imbalance torque
    // pumps the gimbal until |q̇| passes 1e4 rad/s (seen at 2.13 s). The window is
    // wide: the growth is exponential, its onset depends on round-off.
    diverged_at_qd_limit("gyroscopic_spin", SIE, 0.5, 10.0);
    // The scene itself is sound: RK4 at the same dt stays within 0.05 E_s (seen 0.019)
    // and keeps the rotor near its 100 rad/s (seen 102).
    let r = row("gyroscopic_spin", Integrator::Rk4, DT);
    assert_eq!(r.status, StabilityStatus::Stable, "{r:?}");
    assert!(r.energy_gain.unwrap() < 0.05, "{r:?}");
    assert!(r.max_qd.unwrap() < 110.0, "{r:?}");
}

#[test]
fn heavy_damping_only_loses_energy() {
    // With the dampers implicit every step dissipates c·q̇²·dt, and nothing else moves
    // the energy at this creep: the energy never rises (seen exactly 0). 1e-9 E_s
    // allows for round-off in the energy's evaluation (~1e-15 of 10 J).
    let r = stable("heavy_damping", 1e-9);
    // Overdamped creep: the lower rod's 2 rad/s start is damped within a step, then
    // the chain slides at ~m·g·d/c ≈ 0.005–0.03 rad/s. Seen 0.0285.
    assert!(r.max_qd.unwrap() < 0.1, "{r:?}");
    // RK4 has no implicit damper: c·dt/I = 100 is far past its stability limit.
    diverged_at_qd_limit("heavy_damping", Integrator::Rk4, 0.0, 0.1);
}

#[test]
fn mass_ratio_chain_is_stable() {
    // The 1e4 mass ratios stress round-off, not stability: the energy error is
    // semi-implicit Euler's usual first-order one (seen 0.058 E_s over 10 s); 0.08
    // bounds it with a 35 % margin for a chaotic 4-link trajectory.
    let r = stable("mass_ratio", 0.08);
    // Joint speeds stay at what the swing gives (seen 7.5 rad/s).
    assert!(r.max_qd.unwrap() < 20.0, "{r:?}");
}

#[test]
fn motorised_arm_spins_up_to_its_motor_limits() {
    // Dissipative with the torques' potential counted: the energy only falls (seen
    // exactly 0 rise); 1e-9 E_s for round-off as above.
    let r = stable("motorised_arm_torques", 1e-9);
    // Each joint spins up towards τ/c (50, 40, 40 rad/s relative); the shaking carriage
    // and the arm's coupling leave the fastest joint near that (seen 39 rad/s).
    let qd = r.max_qd.unwrap();
    assert!((30.0..60.0).contains(&qd), "max |q̇| = {qd}");
}

#[test]
fn stiff_spring_is_stable_and_its_stiff_mode_is_damped_away() {
    // The implicit spring makes semi-implicit Euler stable at ω·dt = 40, at the price
    // of damping the elbow mode it cannot resolve: no energy is created (seen exactly
    // 0: the spring's energy drains from the first step, faster than the slow swing's
    // first-order error could add any back; 1e-3 E_s would be a tenth of that error)…
    let r = stable("stiff_spring", 1e-3);
    // …and the spring's initial ½·k·q₀² = 5.25 J (0.349 E_s) is what is lost (seen
    // 0.351: the spring's, plus the slow swing's small error).
    let s = EnergyScale::of(&scene("stiff_spring").spec, GRAVITY).unwrap();
    let spring_share = s.spring / s.joules;
    let loss = r.energy_loss.unwrap();
    assert!(
        (loss - spring_share).abs() < 0.01,
        "lost {loss}, spring {spring_share}"
    );
    // Speeds stay those of the swing (seen 1.9 rad/s), never the elbow's ω·q₀ = 24.
    assert!(r.max_qd.unwrap() < 5.0, "{r:?}");
}

#[test]
fn weightless_tip_neither_destabilises_nor_disturbs_the_cubes() {
    // D of the tip joint is ~1e-11 kg·m²; semi-implicit Euler divides by it every step
    // and stays finite. The energy error is the cubes' (seen 0.0348 E_s, as on the
    // double pendulum without the tip)…
    let r = stable("weightless_tip", 0.05);
    let bare = row("double_pendulum_dt10", SIE, DT);
    // …to 1e-3 E_s: the tip's 1e-9 kg reaches the cubes' motion only at 1e-9 relative,
    // amplified over 10 s of a mildly chaotic swing.
    let d = (r.energy_gain.unwrap() - bare.energy_gain.unwrap()).abs();
    assert!(d < 1e-3, "tip changed the gain by {d}");
    // The tip swings with the cubes' accelerations (q̈ ~ a/d), not faster: seen 5.9 rad/s.
    assert!(r.max_qd.unwrap() < 20.0, "{r:?}");
}

// --- Implicit springs and dampers over k ∈ [0, 1e9], c ∈ [0, 1e6]. -----------------

/// Two 1 kg, 0.5 m rods from q = (0.5, 0.3), both joints with spring `k` (rest 0) and
/// damper `c`.
fn sprung_rods(k: f64, c: f64) -> ArticulationSpec {
    let rod = Body::new(
        1.0,
        DVec3::new(0.0, -0.25, 0.0),
        DMat3::from_diagonal(DVec3::new(1.0 / 48.0, 2e-4, 1.0 / 48.0)),
    );
    let joint = |l: LinkSpec| {
        let l = if k > 0.0 { l.spring(k, 0.0) } else { l };
        if c > 0.0 {
            l.damping(c)
        } else {
            l
        }
    };
    let elbow = Joint::revolute(DVec3::Z).at(DVec3::new(0.0, -0.5, 0.0), DVec3::ZERO);
    ArticulationSpec::new()
        .link(joint(
            LinkSpec::new("upper", rod, Joint::revolute(DVec3::Z)).q(0.5),
        ))
        .link(joint(
            LinkSpec::new("lower", rod, elbow).parent("upper").q(0.3),
        ))
}

const STIFFNESS: [f64; 6] = [0.0, 1.0, 1e2, 1e4, 1e6, 1e9];
const DAMPING: [f64; 6] = [0.0, 1e-2, 1.0, 1e2, 1e4, 1e6];

#[test]
fn implicit_springs_and_dampers_are_stable_for_any_stiffness_and_damping() {
    let scenes: Vec<StressScene> = STIFFNESS
        .iter()
        .flat_map(|&k| DAMPING.iter().map(move |&c| (k, c)))
        .map(|(k, c)| {
            let mut s = StressScene::new(format!("k={k:e} c={c:e}"), sprung_rods(k, c), GRAVITY);
            s.horizon = 5.0;
            s
        })
        .collect();
    let options = StabilityOptions {
        dts: vec![DT],
        include_scene_dt: false,
        integrators: vec![SIE],
        rapier: false,
        ..StabilityOptions::default()
    };
    let report = stability(&scenes, &options).unwrap();
    for r in &report.rows {
        // At k = 1e9 the joints' ω·dt is ~2000 and at c = 1e6 c·dt/I ~ 1e5: every
        // combination finishes, and creates no more energy than semi-implicit Euler's
        // first-order error on the free rods (k = c = 0: seen 0.016 E_s over 5 s, the
        // most of any; with k ≥ 100 or c ≥ 1 the gain is exactly 0). 0.03 E_s bounds
        // that with a factor 2 of margin.
        assert_eq!(r.status, StabilityStatus::Stable, "{}: {r:?}", r.scene);
        let gain = r.energy_gain.unwrap();
        assert!(gain < 0.03, "{}: gained {gain} E_s", r.scene);
        // No joint moves faster than the implicit spring's first step: as k → ∞ it
        // pulls q₀ = 0.5 rad to rest in one step, q̇₁ → −q₀/dt = −30 rad/s (seen
        // 29.9999 at k = 1e9). 1 rad/s more allows for gravity and the coupling.
        let qd = r.max_qd.unwrap();
        assert!(qd < 31.0, "{}: max |q̇| = {qd}", r.scene);
    }
}

#[test]
fn explicit_springs_and_dampers_diverge_where_implicit_ones_do_not() {
    // The plain map is unstable once ω·dt > 2 (k = 1e6: ω·dt ≈ 60) or c·dt/I > 2
    // (c = 1e4: ~2000): the same scenes as above blow up, and the world says so.
    for (k, c) in [(1e6, 0.0), (0.0, 1e4)] {
        let mut world = World::new(GRAVITY);
        let id = world.add_articulation(&sprung_rods(k, c)).unwrap();
        world.set_implicit_joints(false);
        let error = (0..600)
            .find_map(|_| world.step(DT).err())
            .unwrap_or_else(|| panic!("k = {k}, c = {c}: no divergence in 10 s"));
        assert!(
            matches!(error, StepError::NonFinite { .. }),
            "k = {k}, c = {c}: {error}"
        );
        assert!(world
            .q(id)
            .iter()
            .chain(&world.qd(id))
            .all(|x| x.is_finite()));
    }
}

// --- No NaN ever leaves a step. ------------------------------------------------------

#[test]
fn no_step_leaves_a_non_finite_value_in_the_world() {
    // No |q̇| limit here: a blow-up runs on to infinity and NaN, which is what the
    // world's finiteness check must catch. Every scene with every integrator at 1/15
    // and 1/60 s for up to 5 s (the 1000-link chain: the three explicit schemes, 20
    // steps, by when they have all failed at 1/15 s).
    let mut non_finite = 0;
    for s in scenes() {
        let chain = s.spec.links.len() > 100;
        for integrator in Integrator::ALL {
            // The implicit schemes' dense LU is O(n³) per Newton matrix: 1000 links
            // are for the stability report's budget, not this test.
            let implicit_on_chain = matches!(
                integrator,
                Integrator::DormandPrince { .. }
                    | Integrator::ImplicitMidpoint
                    | Integrator::ImplicitEuler
                    | Integrator::Gauss4
            );
            if chain && implicit_on_chain {
                continue;
            }
            for dt in [1.0 / 15.0, DT] {
                let mut world = World::new(s.gravity);
                let id = world.add_articulation(&s.spec).unwrap();
                world.set_integrator(integrator);
                let steps = if chain { 20 } else { (5.0 / dt) as usize };
                for _ in 0..steps {
                    let before = (world.q(id), world.qd(id), world.qdd(id), world.time());
                    match world.step(dt) {
                        Ok(()) => {
                            let after = [world.q(id), world.qd(id), world.qdd(id)];
                            assert!(
                                after.iter().flatten().all(|x| x.is_finite()),
                                "{} {} dt {dt}: a step returned Ok with a non-finite state",
                                s.name,
                                integrator.name()
                            );
                        }
                        Err(e) => {
                            // The failed step left the world as it was.
                            let after = (world.q(id), world.qd(id), world.qdd(id), world.time());
                            assert_eq!(after, before, "{} {}: {e}", s.name, integrator.name());
                            non_finite += usize::from(matches!(e, StepError::NonFinite { .. }));
                            break;
                        }
                    }
                }
            }
        }
    }
    // The check was exercised: the explicit schemes on the stiff scenes overflow, and
    // so do a few implicit-midpoint solves (seen: 28 runs ended non-finite).
    assert!(non_finite >= 20, "only {non_finite} runs ended non-finite");
}

// --- rapier, the budget, the report's forms. ----------------------------------------

#[test]
fn rapier_damps_the_stiff_spring_like_plume_and_survives_heavy_damping() {
    let options = StabilityOptions {
        dts: vec![DT],
        include_scene_dt: false,
        integrators: vec![],
        rapier: true,
        max_horizon: 2.0,
        ..StabilityOptions::default()
    };
    let scenes = [
        scene("stiff_spring").clone(),
        scene("heavy_damping").clone(),
    ];
    let report = stability(&scenes, &options).unwrap();
    for r in &report.rows {
        // rapier also takes springs and dampers implicitly: stable, and no energy
        // created (seen exactly 0 on both; 1e-3 E_s would be visible in any plot).
        assert_eq!(r.status, StabilityStatus::Stable, "{r:?}");
        assert!(r.energy_gain.unwrap() < 1e-3, "{r:?}");
    }
    // It too loses the elbow's spring energy: 0.349 E_s of spring, seen 0.351 lost in
    // 2 s (the rest is the slow swing's own error), as plume does.
    let r = report.row("stiff_spring", Engine::RAPIER, DT).unwrap();
    let s = EnergyScale::of(&scenes[0].spec, GRAVITY).unwrap();
    let loss = r.energy_loss.unwrap();
    assert!((loss - s.spring / s.joules).abs() < 0.01, "{r:?}");
}

#[test]
fn a_run_over_budget_is_skipped_and_smaller_dts_are_not_started() {
    let options = StabilityOptions {
        dts: vec![1.0 / 15.0, DT],
        include_scene_dt: false,
        integrators: vec![Integrator::ImplicitMidpoint],
        rapier: false,
        // No step takes under a microsecond: the first one projects past the budget.
        budget_s: 1e-6,
        ..StabilityOptions::default()
    };
    let report = stability(&[scene("weightless_tip").clone()], &options).unwrap();
    let engine = Engine::Plume(Integrator::ImplicitMidpoint);
    let first = report.row("weightless_tip", engine, 1.0 / 15.0).unwrap();
    let StabilityStatus::Skipped {
        seconds_per_step,
        estimated_s,
        time,
    } = first.status
    else {
        panic!("{first:?}")
    };
    assert!(first.steps >= 1 && time > 0.0, "{first:?}");
    assert!(estimated_s > 1e-6 && seconds_per_step > 0.0, "{first:?}");
    let second = report.row("weightless_tip", engine, DT).unwrap();
    assert_eq!(second.steps, 0, "{second:?}");
    assert_eq!(
        second.status,
        StabilityStatus::Skipped {
            seconds_per_step,
            // The measured cost per step times the 600 steps of the 10 s run.
            estimated_s: seconds_per_step * 600.0,
            time: 0.0
        }
    );
}

#[test]
fn the_report_is_written_as_csv_markdown_and_a_grid_chart() {
    let report = default_report();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("plume-report-stability");
    let written = report.write(&dir).unwrap();
    assert_eq!(written.len(), 4);
    let csv = std::fs::read_to_string(dir.join("stability.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 1 + report.rows.len());
    assert!(lines[0].starts_with("scene,engine,dt,dt_label,horizon_s,status,"));
    let columns = lines[0].split(',').count();
    assert_eq!(columns, 15);
    assert!(csv.contains("gyroscopic_spin,semi-implicit-euler,"));
    // Two scenes × engines lines in the grid, one per run in the detail table.
    let md = report.markdown();
    let grid_lines = md
        .lines()
        .filter(|l| l.starts_with("| stiff_spring | rk4 |"))
        .count();
    assert_eq!(grid_lines, 1 + 1, "{md}");
    assert!(md.contains("| dt = 1/10 | dt = 1/60 |"), "{md}");
    assert!(md.contains("**diverged** at 2.13 s (qd limit)"), "{md}");
    let png = std::fs::read(dir.join("stability.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(png.len() > 10_000, "stability.png is {} bytes", png.len());
    let svg = std::fs::read_to_string(dir.join("stability.svg")).unwrap();
    for text in [
        "chain_1000",
        "weightless_tip",
        "semi-implicit-euler",
        "1/60",
        "t=2.13",
    ] {
        assert!(svg.contains(text), "stability.svg lacks {text}");
    }
}

#[test]
fn the_energy_scale_of_the_chain_is_the_whole_rope() {
    // 1000 links of 1 g with coms at 0.5, 1.5, … cm from the root: Σ m·g·d =
    // 1e-3·9.81·(Σ (k + ½)·1 cm) = 9.81·1e-3·0.01·500000 = 49.05 J, the potential a
    // 10 m, 1 kg rope spans from hanging to horizontal (m·g·L/2).
    let s = EnergyScale::of(&scene("chain_1000").spec, GRAVITY).unwrap();
    // Sums of 1000 rounded products: 1e-9 relative is round-off.
    assert!((s.gravity - 49.05).abs() < 49.05 * 1e-9, "{s}");
    assert_eq!(s.joules, s.gravity);
}

#[test]
fn invalid_options_are_errors() {
    let s = [scene("stiff_spring").clone()];
    let bad = |o: StabilityOptions, scenes: &[StressScene]| {
        matches!(
            stability(scenes, &o),
            Err(plume_report::ReportError::Options(_))
        )
    };
    assert!(bad(StabilityOptions::default(), &[]));
    assert!(bad(
        StabilityOptions {
            budget_s: 0.0,
            ..StabilityOptions::default()
        },
        &s
    ));
    assert!(bad(
        StabilityOptions {
            dts: vec![-1.0],
            ..StabilityOptions::default()
        },
        &s
    ));
    assert!(bad(
        StabilityOptions {
            integrators: vec![],
            rapier: false,
            ..StabilityOptions::default()
        },
        &s
    ));
}
