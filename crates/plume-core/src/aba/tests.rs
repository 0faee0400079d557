//! Lanes = one member at a time, bit for bit, for every lane width, joint kind and
//! joint component.
//!
//! Two kinds of check. The *portable* tests build the groups for eight and four lanes
//! whatever this CPU has and run them through the portable lane types with fused
//! multiply-adds, so they prove on any machine that the one source gives every lane
//! exactly the single-member result. The *hardware* tests step through `World` on
//! each fused path this CPU runs (`scalar`, `avx2`, `avx512`) and compare q, q̇, q̈
//! after many steps; a path the CPU lacks is reported as skipped (or fails, where
//! `PLUME_TEST_REQUIRE_SIMD` requires it). The baseline path is checked to rounding.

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
    /// The tree has its spherical and free links (else 1-dof and fixed ones only,
    /// which run the passes compiled without the multi-dof bodies).
    multi: bool,
}

/// All sixteen combinations of the four components, with and without multi-dof links.
fn component_sets() -> impl Iterator<Item = Components> {
    (0..32u8).map(|bits| Components {
        tau: bits & 1 != 0,
        damping: bits & 2 != 0,
        spring: bits & 4 != 0,
        armature: bits & 8 != 0,
        multi: bits & 16 != 0,
    })
}

/// A branching tree with every joint kind the passes tell apart: z-aligned and
/// general revolute, prismatic, fixed, spherical, and a second root on a free joint.
/// Bodies, angles, rates and inputs vary with `seed`, so no two members compute the
/// same numbers. With `tau`, some links also carry external forces. Without `multi`,
/// the spherical and free links and those below them are left out.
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
        (
            "s",
            Some("b"),
            Joint::spherical().at(DVec3::new(0.1, -0.4, 0.0), tilt),
        ),
        (
            "k",
            Some("s"),
            Joint::revolute(skew).at(DVec3::new(0.0, -0.3, 0.05), DVec3::ZERO),
        ),
        (
            "fr",
            None,
            Joint::free().at(DVec3::new(1.0, 0.5, 0.0), tilt),
        ),
        (
            "h",
            Some("fr"),
            Joint::spherical().at(DVec3::new(0.0, -0.2, 0.1), DVec3::ZERO),
        ),
    ];
    let mut spec = ArticulationSpec::new();
    for (i, (name, parent, joint)) in links.into_iter().enumerate() {
        if !with.multi && ["s", "k", "fr", "h"].contains(&name) {
            continue;
        }
        let i = i as f64;
        let mut link = LinkSpec::new(name, body(i), joint);
        if let Some(p) = parent {
            link = link.parent(p);
        }
        if joint.kind == crate::JointKind::Fixed {
            spec = spec.link(link); // a weld has no state and no joint components
            continue;
        }
        let nv = joint.kind.nv();
        let per_dof =
            |f: &dyn Fn(f64) -> f64| -> Vec<f64> { (0..nv).map(|j| f(j as f64)).collect() };
        if joint.kind.is_multi() {
            // A unit quaternion that varies with the seed, after the position.
            let (half, axis) = (
                0.2 + 0.1 * (t + i).sin(),
                DVec3::new(0.3, 1.0, -0.5).normalize(),
            );
            let quat = axis * half.sin();
            let mut q: Vec<f64> = (0..joint.kind.nq() - 4)
                .map(|j| 0.1 * (t + j as f64).cos())
                .collect();
            q.extend([quat.x, quat.y, quat.z, half.cos()]);
            link = link.q(q).qd(per_dof(&|j| 0.7 * (0.5 * t - i + j).cos()));
        } else {
            link = link
                .q(0.3 * (t + i).sin() + 0.1 * i)
                .qd(1.5 * (0.5 * t - i).cos());
        }
        if with.tau {
            link = link.tau(per_dof(&|j| 0.2 * (t * i + j).cos()));
            if ["e", "k", "h"].contains(&name) {
                let f = DVec3::new(0.3 * t.cos(), -0.5, 0.2 * i);
                link = link.external(f, DVec3::new(0.05, 0.1 * t.sin(), -0.02), None);
            }
        }
        if with.damping {
            link = link.damping(per_dof(&|j| 0.05 + 0.01 * (i + j)));
        }
        if with.spring && !joint.kind.is_multi() {
            link = link.spring(2.0 + t, 0.1 * i);
        }
        if with.armature && !joint.kind.is_multi() {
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

/// One member in a world of its own, on the fused one-at-a-time path (whatever
/// `PLUME_SIMD` says; on a CPU without FMA that is the baseline, and the tests that
/// compare with it skip).
fn alone(seed: usize, with: Components) -> World {
    let mut w = World::new(GRAVITY);
    w.set_simd(Simd::Scalar);
    w.add_articulation(&tree(seed, with)).unwrap();
    w
}

#[test]
fn every_lane_width_gives_each_member_its_single_member_bits() {
    for with in component_sets() {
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
    let lanes = match simd {
        Simd::Avx512 => [8, 4],
        Simd::Avx2 => [0, 12],
        _ => [0, 0],
    };
    assert_eq!(all.members_in_lanes(), lanes, "{simd}");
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

/// Whether this CPU runs `simd`; if not, says so on stderr (written past the test
/// harness's capture, so a passing run's log shows what it left out), or fails where
/// `PLUME_TEST_REQUIRE_SIMD` names `simd` or a wider path (for CI machines that must
/// run it).
fn runs(simd: Simd) -> bool {
    if Simd::detected() >= simd {
        return true;
    }
    let required = std::env::var("PLUME_TEST_REQUIRE_SIMD").ok();
    if let Some(need) = required.as_deref().and_then(Simd::from_name) {
        assert!(
            need < simd,
            "PLUME_TEST_REQUIRE_SIMD={need}, but this CPU lacks {simd}"
        );
    }
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "skipped: this CPU lacks {simd} (it has {})",
        Simd::detected()
    );
    false
}

#[test]
fn hardware_lanes_step_bit_for_bit_as_each_member_alone() {
    for simd in [Simd::Scalar, Simd::Avx2, Simd::Avx512] {
        if runs(simd) {
            for with in component_sets() {
                steps_match_alone(simd, with);
            }
        }
    }
}

#[test]
fn baseline_differs_from_the_fused_paths_only_by_rounding() {
    if !runs(Simd::Scalar) {
        return;
    }
    let with = Components {
        tau: true,
        damping: true,
        spring: true,
        armature: true,
        multi: true,
    };
    let (mut fused, mut plain) = (together(with), together(with));
    fused.set_simd(Simd::detected());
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
