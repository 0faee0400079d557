//! Threads: a world stepped on 1, 2 and 3 threads gives the same bits, for every
//! integrator (Dormand–Prince with rejected substeps too); with a fixed-step integrator
//! each articulation gives the bits it gives alone in a world (so splitting a batch into
//! groups changes nothing there); a failing step reports the error one thread reports
//! and puts the whole world back; small worlds stay on one thread.

mod common;

use common::{random_tree, Extras, Rng};
use glam::DVec3;
use plume::{ArticulationId, ArticulationSpec, Integrator, Limits, StepError, World};

/// `spec` with every link name (and parent reference) prefixed by `m{k}_`, so an error's
/// link name says which member it came from.
fn named(spec: &ArticulationSpec, k: usize) -> ArticulationSpec {
    let mut s = spec.clone();
    for l in &mut s.links {
        l.name = format!("m{k}_{}", l.name);
        if let Some(p) = &mut l.parent {
            *p = format!("m{k}_{p}");
        }
    }
    s
}

/// `spec` with a new random state and τ on every 1-dof joint.
fn restate(rng: &mut Rng, spec: &ArticulationSpec) -> ArticulationSpec {
    let mut s = spec.clone();
    for l in s.links.iter_mut().filter(|l| l.joint.kind.nv() == 1) {
        l.q = vec![rng.uniform(-2.0, 2.0)];
        l.qd = vec![rng.uniform(-2.0, 2.0)];
        l.tau = Some(vec![rng.uniform(-5.0, 5.0)]);
    }
    s
}

/// 1300 two-link trees (three groups: 512, 512, 276), 70 twelve-link trees with fixed
/// joints, damping, springs and armature (one group) and one 40-link tree: 3480 links
/// in five groups, enough that a step goes to the threads.
fn members() -> Vec<ArticulationSpec> {
    let mut rng = Rng::new(11);
    let pair = random_tree(&mut rng, 2, Extras::default());
    let extras = Extras {
        damping: true,
        spring: true,
        armature: true,
        fixed: true,
    };
    let twelve = random_tree(&mut rng, 12, extras);
    let long = random_tree(&mut rng, 40, Extras::default());
    let mut all: Vec<ArticulationSpec> = (0..1300).map(|_| restate(&mut rng, &pair)).collect();
    all.extend((0..70).map(|_| restate(&mut rng, &twelve)));
    all.push(long);
    all.into_iter()
        .enumerate()
        .map(|(k, s)| named(&s, k))
        .collect()
}

const GRAVITY: DVec3 = DVec3::new(0.3, -9.81, 0.2);

fn world(specs: &[ArticulationSpec], threads: usize) -> (World, Vec<ArticulationId>) {
    let mut w = World::new(GRAVITY);
    w.set_threads(threads);
    let ids = specs
        .iter()
        .map(|s| w.add_articulation(s).unwrap())
        .collect();
    (w, ids)
}

fn bits(w: &World, id: ArticulationId) -> Vec<u64> {
    [w.q(id), w.qd(id), w.qdd(id)]
        .concat()
        .into_iter()
        .map(f64::to_bits)
        .collect()
}

/// (integrator, dt, whether a member's result is its own alone): Dormand–Prince and
/// implicit midpoint decide their substeps and iterations once per group, so a member's
/// result depends on its group. At dt = 0.05 Dormand–Prince takes many substeps a step.
const INTEGRATORS: [(Integrator, f64, bool); 6] = [
    (Integrator::SemiImplicitEuler, 1e-3, true),
    (Integrator::ExplicitEuler, 1e-3, true),
    (Integrator::Rk4, 1e-3, true),
    (Integrator::DormandPrince { tol: 1e-8 }, 1e-3, false),
    (Integrator::DormandPrince { tol: 1e-8 }, 0.05, false),
    (Integrator::ImplicitMidpoint, 1e-3, false),
];

#[test]
fn every_thread_count_gives_the_bits_of_one_thread_and_of_each_member_alone() {
    let specs = members();
    let steps = 5;
    for (integrator, dt, own) in INTEGRATORS {
        let run = |threads: usize| {
            let (mut w, ids) = world(&specs, threads);
            w.set_integrator(integrator);
            for _ in 0..steps {
                w.step(dt).unwrap();
            }
            let parallel = w.parallel_steps();
            (
                ids.iter().map(|&id| bits(&w, id)).collect::<Vec<_>>(),
                parallel,
            )
        };
        let (one, parallel) = run(1);
        assert_eq!(
            parallel, 0,
            "{integrator:?}: one thread never goes parallel"
        );
        for threads in [2, 3] {
            let (many, parallel) = run(threads);
            // Every step must have gone to the pool, or this compares one thread with itself.
            assert_eq!(parallel, steps, "{integrator:?}, {threads} threads");
            for (k, (a, b)) in one.iter().zip(&many).enumerate() {
                assert_eq!(a, b, "{integrator:?}, {threads} threads: member {k}");
            }
        }
        if !own {
            continue;
        }
        // The first and last of each group, and the long tree, alone in a world.
        for k in [0, 511, 512, 1299, 1300, 1363, 1364, 1369, 1370] {
            let (mut w, ids) = world(&specs[k..=k], 1);
            w.set_integrator(integrator);
            for _ in 0..steps {
                w.step(dt).unwrap();
            }
            assert_eq!(bits(&w, ids[0]), one[k], "{integrator:?}: member {k} alone");
        }
    }
}

#[test]
fn forward_on_threads_gives_the_bits_of_one_thread() {
    let specs = members();
    let run = |threads: usize| {
        let (mut w, ids) = world(&specs, threads);
        w.forward().unwrap();
        let out: Vec<_> = ids.iter().map(|&id| bits(&w, id)).collect();
        (out, w.parallel_steps())
    };
    let ((one, p1), (two, p2)) = (run(1), run(2));
    assert_eq!((p1, p2), (0, 1));
    assert_eq!(one, two);
}

/// Members 100 (group 0) and 900 (group 1) get a τ that breaks the q̈ bound (mass ≤ 10,
/// so |q̈| ≫ 1e7). One thread checks group by group, so it reports member 100; every
/// thread count must say the same. Then, with the bound lifted, the same step is taken
/// again and must give the bits of a world that never failed: the failed step put every
/// group (and Dormand–Prince's carried step size) back.
#[test]
fn a_failing_step_reports_what_one_thread_reports_and_restores_every_member() {
    let specs = members();
    let mut reported = Vec::new();
    for threads in [1, 2, 3] {
        let bounded = Limits {
            max_qdd: 1e7,
            ..Limits::default()
        };
        let start = |limits: Limits| {
            let (mut w, ids) = world(&specs, threads);
            w.set_integrator(Integrator::DormandPrince { tol: 1e-8 });
            w.set_limits(limits);
            w.step(1e-3).unwrap();
            w.set_tau(ids[900], &[1e12, 0.0]).unwrap();
            (w, ids)
        };
        let (mut w, ids) = start(bounded);
        // Group 1 alone fails too: the order between the groups is what is tested.
        let alone = w.step(1e-3).unwrap_err().to_string();
        assert!(alone.contains("m900_"), "{alone}");
        w.set_tau(ids[100], &[1e12, 0.0]).unwrap();
        let err = w.step(1e-3).unwrap_err();
        match &err {
            StepError::LimitExceeded {
                link, at, quantity, ..
            } => {
                assert!(link.starts_with("m100_"), "{threads} threads: {err}");
                assert_eq!((at.step, *quantity), (1, "qdd"));
            }
            other => panic!("{threads} threads: expected member 100's q̈, got {other}"),
        }
        assert_eq!(w.steps(), 1, "{threads} threads");
        reported.push(err.to_string());
        // No ECS write in between: the step runs on what the failed steps left.
        w.set_limits(Limits::default());
        w.step(1e-3).unwrap();
        let (mut never, never_ids) = start(Limits::default());
        never.set_tau(never_ids[100], &[1e12, 0.0]).unwrap();
        never.step(1e-3).unwrap();
        for (k, (&a, &b)) in ids.iter().zip(&never_ids).enumerate() {
            assert!(
                bits(&w, a) == bits(&never, b),
                "{threads} threads: member {k}"
            );
        }
    }
    assert!(reported.iter().all(|r| *r == reported[0]), "{reported:?}");
}

#[test]
fn small_worlds_stay_on_the_calling_thread() {
    let mut rng = Rng::new(3);
    let cases = [
        vec![random_tree(&mut rng, 2, Extras::default())],
        vec![random_tree(&mut rng, 64, Extras::default())],
        // 600 two-link trees: two groups but 1200 links, under the threshold.
        vec![random_tree(&mut rng, 2, Extras::default()); 600],
    ];
    for specs in cases {
        let (mut w, _) = world(&specs, 2);
        for _ in 0..3 {
            w.step(1e-3).unwrap();
        }
        assert_eq!(w.parallel_steps(), 0, "{} members", specs.len());
    }
}

#[test]
fn zero_threads_means_the_machines_parallelism() {
    let mut w = World::new(GRAVITY);
    w.set_threads(3);
    assert_eq!(w.threads(), 3);
    w.set_threads(0);
    let available = std::thread::available_parallelism().map_or(1, |n| n.get());
    assert_eq!(w.threads(), available);
}
