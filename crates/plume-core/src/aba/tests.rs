//! Lanes = one member at a time, bit for bit, for every lane width, joint kind and
//! joint component.
//!
//! Two kinds of check. The *portable* tests build the groups for eight and four lanes
//! whatever this CPU has and run them through the portable lane types with fused
//! multiply-adds, so they prove on any machine that the one source gives every lane
//! exactly the single-member result. The *hardware* tests step through `World` on
//! each path this CPU runs and compare q, q̇, q̈ after many steps; a path the CPU lacks
//! is reported as skipped.

use crate::simd::Simd;
use crate::{ArticulationSpec, Body, Joint, LinkSpec, World};
use glam::{DMat3, DVec3};

/// Which optional joint components the test trees carry.
#[derive(Clone, Copy, Debug)]
struct Components {
    tau: bool,
    damping: bool,
    spring: bool,
    armature: bool,
}

/// Every combination worth telling apart: none, each alone, all together.
const COMPONENT_SETS: [Components; 6] = [
    Components::NONE,
    Components {
        tau: true,
        ..Components::NONE
    },
    Components {
        damping: true,
        ..Components::NONE
    },
    Components {
        spring: true,
        ..Components::NONE
    },
    Components {
        armature: true,
        ..Components::NONE
    },
    Components {
        tau: true,
        damping: true,
        spring: true,
        armature: true,
    },
];

impl Components {
    const NONE: Self = Self {
        tau: false,
        damping: false,
        spring: false,
        armature: false,
    };
}

/// A branching tree with every joint kind the passes tell apart: z-aligned and
/// general revolute, prismatic, fixed. Bodies, angles, rates and inputs vary with
/// `seed`, so no two members compute the same numbers.
fn tree(seed: usize, with: Components) -> ArticulationSpec {
    let t = seed as f64;
    let body = |i: f64| {
        Body::new(
            0.5 + 0.3 * ((t + i) * 0.7).sin().abs(),
            DVec3::new(0.05 * (t - i).cos(), -0.25, 0.03 * i),
            DMat3::from_diagonal(DVec3::new(0.011 + 0.001 * i, 0.009 + 0.0005 * t, 0.012)),
        )
    };
    let skew = DVec3::new(1.0, 0.3, 1.0).normalize();
    let tilt = DVec3::new(0.2, -0.4, 0.1);
    // (name, parent, joint): c is a second child of a, f a fixed weld under d.
    let links = [
        ("a", None, Joint::revolute(DVec3::Z)),
        (
            "b",
            Some("a"),
            Joint::revolute(DVec3::X).at(DVec3::new(0.0, -0.5, 0.0), DVec3::ZERO),
        ),
        (
            "c",
            Some("a"),
            Joint::prismatic(DVec3::Y).at(DVec3::new(0.2, -0.4, 0.0), tilt),
        ),
        (
            "d",
            Some("b"),
            Joint::revolute(skew).at(DVec3::new(0.0, -0.5, 0.1), DVec3::ZERO),
        ),
        (
            "f",
            Some("d"),
            Joint::fixed().at(DVec3::new(0.1, -0.2, 0.0), tilt),
        ),
        (
            "e",
            Some("f"),
            Joint::revolute(DVec3::Z).at(DVec3::new(0.0, -0.3, 0.0), DVec3::ZERO),
        ),
        (
            "g",
            Some("c"),
            Joint::revolute(DVec3::Z).at(DVec3::new(0.0, -0.3, 0.0), DVec3::ZERO),
        ),
    ];
    let mut spec = ArticulationSpec::new();
    for (i, (name, parent, joint)) in links.into_iter().enumerate() {
        let i = i as f64;
        let mut link = LinkSpec::new(name, body(i), joint);
        if let Some(p) = parent {
            link = link.parent(p);
        }
        if joint.kind == crate::JointKind::Fixed {
            spec = spec.link(link); // a weld has no state and no joint components
            continue;
        }
        link = link
            .q(0.3 * (t + i).sin() + 0.1 * i)
            .qd(1.5 * (0.5 * t - i).cos());
        if with.tau {
            link = link.tau(0.2 * (t * i).cos());
        }
        if with.damping {
            link = link.damping(0.05 + 0.01 * i);
        }
        if with.spring {
            link = link.spring(2.0 + t, 0.1 * i);
        }
        if with.armature {
            link = link.armature(0.01 * (1.0 + i));
        }
        spec = spec.link(link);
    }
    spec
}

fn bits(v: Vec<f64>) -> Vec<u64> {
    v.into_iter().map(f64::to_bits).collect()
}

const GRAVITY: DVec3 = DVec3::new(0.0, -9.81, 0.3);

/// Fifteen members: with eight lanes one block of eight, one of four and three alone;
/// with four lanes three blocks of four and three alone.
const MEMBERS: usize = 15;

fn together(with: Components) -> World {
    let mut w = World::new(GRAVITY);
    for seed in 0..MEMBERS {
        w.add_articulation(&tree(seed, with)).unwrap();
    }
    w
}

fn alone(seed: usize, with: Components) -> World {
    let mut w = World::new(GRAVITY);
    w.add_articulation(&tree(seed, with)).unwrap();
    w
}

#[test]
fn every_lane_width_gives_each_member_its_single_member_bits() {
    for with in COMPONENT_SETS {
        // h > 0: the implicit spring and damper terms as semi-implicit Euler uses them.
        for h in [0.0, 1e-2] {
            for (simd, lanes) in [(Simd::Avx512, [8, 4]), (Simd::Avx2, [0, 12])] {
                let mut all = together(with);
                all.forward_portable(simd, h);
                assert_eq!(all.members_in_lanes(), lanes, "{simd} {with:?}");
                for (seed, id) in all.articulation_ids().enumerate() {
                    let mut one = alone(seed, with);
                    one.forward_portable(Simd::Scalar, h);
                    let only = one.articulation_ids().next().unwrap();
                    let (got, want) = (all.qdd(id), one.qdd(only));
                    assert!(want.iter().all(|a| a.is_finite() && *a != 0.0));
                    assert_eq!(bits(got), bits(want), "{simd} h={h} {with:?} member {seed}");
                }
            }
        }
    }
}

/// Each member's q, q̇, q̈ after 200 steps on `simd`, against each stepped alone.
fn steps_match_alone(simd: Simd, with: Components) {
    let mut all = together(with);
    assert_eq!(all.set_simd(simd), simd);
    let start: Vec<_> = all.articulation_ids().map(|id| all.q(id)).collect();
    let mut singles: Vec<World> = (0..MEMBERS).map(|seed| alone(seed, with)).collect();
    for _ in 0..200 {
        all.step(1e-3).unwrap();
        for w in &mut singles {
            w.step(1e-3).unwrap();
        }
    }
    let lanes = all.members_in_lanes();
    assert_eq!(lanes, [8 * (simd.lanes() / 8), 12 - 8 * (simd.lanes() / 8)]);
    for ((id, w), q0) in all.articulation_ids().zip(&singles).zip(start) {
        let one = w.articulation_ids().next().unwrap();
        assert_eq!(
            bits(all.q(id)),
            bits(w.q(one)),
            "{simd} {with:?} q of {id:?}"
        );
        assert_eq!(
            bits(all.qd(id)),
            bits(w.qd(one)),
            "{simd} {with:?} q̇ of {id:?}"
        );
        assert_eq!(
            bits(all.qdd(id)),
            bits(w.qdd(one)),
            "{simd} {with:?} q̈ of {id:?}"
        );
        // The trees really moved: worlds that never stepped would agree too.
        let q = all.q(id);
        let moved = q.iter().zip(&q0).map(|(a, b)| (a - b).abs());
        assert!(moved.fold(0.0, f64::max) > 1e-3, "{id:?} stayed put");
    }
}

#[test]
fn hardware_lanes_step_bit_for_bit_as_each_member_alone() {
    for simd in [Simd::Avx2, Simd::Avx512] {
        if Simd::detected() < simd {
            println!("skipped: this CPU lacks {simd} (has {})", Simd::detected());
            continue;
        }
        for with in COMPONENT_SETS {
            steps_match_alone(simd, with);
        }
    }
}

#[test]
fn baseline_differs_from_the_fused_paths_only_by_rounding() {
    if Simd::detected() < Simd::Scalar {
        println!("skipped: this CPU has no FMA, so every path is the baseline");
        return;
    }
    let with = COMPONENT_SETS[5];
    let (mut fused, mut plain) = (together(with), together(with));
    plain.set_simd(Simd::Baseline);
    fused.forward().unwrap();
    plain.forward().unwrap();
    let mut differ = 0;
    for id in fused.articulation_ids() {
        for (a, b) in fused.qdd(id).into_iter().zip(plain.qdd(id)) {
            // q̈ of O(10) through a few hundred roundings each way: 1e-12 relative.
            assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{a} vs {b}");
            differ += usize::from(a != b);
        }
    }
    // Fusing changes roundings somewhere: the two paths are really different code.
    assert!(differ > 0);
}
