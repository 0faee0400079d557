//! Mimic couplings between siblings, inside passes 2 and 3.
//!
//! A leader and its follower that share a parent (a gripper's two fingers) move as
//! one joint of one coordinate `θ = q_l` spanning two bodies, with weights `w_l = 1`
//! and `w_f = m` (`q_f = m·q_l + o`, so `q̈_f = m·θ̈`). The articulated body algorithm
//! holds for such a joint as it stands: with each member's `U = Iᴬ·S` carried to the
//! parent's frame, `Ūₓ = Xₓᵀ·Uₓ`, and `u'ₓ = uₓ − Uₓᵀ·cₓ`,
//!
//! `Ū = Σ wₓ·Ūₓ`,  `D = Σ wₓ²·Dₓ`,  `ū = Σ wₓ·u'ₓ`;
//!
//! the parent receives `Σ Xₓᵀ·Iᴬₓ·Xₓ − Ū·Ūᵀ/D` and `Σ Xₓᵀ·(pᴬₓ + Iᴬₓ·cₓ) + Ū·ū/D`, and
//! the outward pass takes `θ̈ = (ū − Ūᵀ·a_λ)/D`, `q̈ₓ = wₓ·θ̈`, `aₓ = Xₓ·a_λ + cₓ + S·q̈ₓ`.
//! This is the reduced dynamics `Gᵀ·M̃·G·q̈ = Gᵀ·(τ − h)` of the mimic pass
//! ([`super::mimic`]) exactly: a follower's damping, spring, armature and engaged
//! stop are in its `Dₓ` and `uₓ`, weighted as `G` weighs them.
//!
//! The passes run each member as a joint of its own, as every link, and this module
//! corrects what the parent got once both members have handed it their parts. Each
//! subtracted `Ūₓ·Ūₓᵀ/Dₓ`, and the pair's `Ū·Ūᵀ/D` is due: a rank-2 correction
//! `Σₓᵧ Kₓᵧ·Ūₓ·Ūᵧᵀ` with `K = diag(1/Dₓ) − w·wᵀ/D`, whose entries have closed forms
//! free of cancellation (`K_aa = w_b²·D_b/(D_a·D)`, `K_ab = −w_a·w_b/D`). In the
//! outward pass each member's `q̈` and `a` are replaced by the pair's right after the
//! member's own body, before its children read `a`.
//!
//! A group runs this instead of the mimic pass when every coupling is such a pair and
//! no joint is in two ([`crate::chain::Layout::pairs`]): O(1) per pair and pass
//! instead of two sweeps of the tree per coupling.

use super::Block;
use crate::chain::{LaneScratch, Pair, PairFix, PairScratch};
use crate::joint::z_aligned::{add_s, ia_s};
use crate::spatial::fma::MulAdd;
use crate::spatial::{Lane, Motion};

/// The weights `(w_open, w_close)` of pair `p` whose multiplier is `gain`: 1 for the
/// leader, the multiplier for the follower.
#[inline(always)]
fn weights<L: Lane>(p: &Pair, gain: L) -> (L, L) {
    if p.follower_opens {
        (gain, L::splat(1.0))
    } else {
        (L::splat(1.0), gain)
    }
}

/// Pass 2, right after pair `j`'s closing member (so after both members and before
/// their parent): the pair's `Ū`, `1/D`, `ū` into the scratch, and the parent's
/// articulated inertia and bias force corrected from two 1-dof joints to the pair.
#[inline(always)]
pub(crate) fn close_inward<M: MulAdd, L: Lane>(
    blk: &Block<L>,
    j: usize,
    scratch: &mut LaneScratch<L>,
) {
    let layout = blk.layout;
    let p = &layout.pairs[j];
    let (wa, wb) = weights(p, blk.gain(p.coupling));
    let links = &mut scratch.links;
    // (Ūₓ, u'ₓ, 1/Dₓ) of member i.
    let member = |i: usize| {
        let s = &links[i + 1];
        let u_col = ia_s(layout.kind[i], &s.ia);
        let u_prime = s.u - s.c.dot(u_col);
        (s.x_up.apply_transpose_force_m::<M>(u_col), u_prime, s.d_inv)
    };
    let (ua, ra, inv_a) = member(p.open);
    let (ub, rb, inv_b) = member(p.close);
    let one = L::splat(1.0);
    let (da, db) = (one / inv_a, one / inv_b);
    let (wa2_da, wb2_db) = (wa * wa * da, wb * wb * db);
    let d_inv = one / (wa2_da + wb2_db);
    let u_bar = (ua * wa).axpy_m::<M>(ub, wb);
    let r = M::mul_add(wa, ra, wb * rb);
    scratch.pairs[j] = PairScratch {
        u_col: u_bar,
        d_inv,
        u: r,
        qdd: L::splat(0.0),
    };
    let parent = layout.parent_block[p.close];
    if parent == 0 {
        return; // roots: the world takes no inertia
    }
    // Iᴬ_λ += Σ Kₓᵧ·Ūₓ·Ūᵧᵀ, as Iᴬ_λ − yₐ·Ūₐᵀ − y_b·Ū_bᵀ with yₓ = −Σᵧ Kₓᵧ·Ūᵧ.
    let k_aa = wb2_db * inv_a * d_inv;
    let k_bb = wa2_da * inv_b * d_inv;
    let k_ab = wa * wb * d_inv;
    let y_a = (ua * (-k_aa)).axpy_m::<M>(ub, k_ab);
    let y_b = (ub * (-k_bb)).axpy_m::<M>(ua, k_ab);
    let s = &mut links[parent];
    s.ia = s.ia.sub_outer2_m::<M>(y_a, ua).sub_outer2_m::<M>(y_b, ub);
    // pᴬ_λ += Ū·ū/D − Σ Ūₓ·u'ₓ/Dₓ.
    let theta_free = r * d_inv;
    let pa = (ua * (wa * theta_free - ra * inv_a)).axpy_m::<M>(ub, wb * theta_free - rb * inv_b);
    s.pa += pa;
}

/// Pass 3, right after the body of `fix`'s member: at the closing member (the first
/// reached) the pair's `θ̈` from the parent's acceleration; then this member's
/// `q̈ = w·θ̈` into `qdd` and its `a` moved by `S·(q̈ − q̈_own)` from what its own body
/// set. Returns the member's `a`.
#[inline(always)]
pub(crate) fn outward<L: Lane>(
    blk: &Block<L>,
    fix: PairFix,
    scratch: &mut LaneScratch<L>,
    qdd: &mut [f64],
) -> Motion<L> {
    let layout = blk.layout;
    let p = &layout.pairs[fix.pair];
    let (wa, wb) = weights(p, blk.gain(p.coupling));
    let (i, w) = if fix.close {
        let a_parent = scratch.links[layout.parent_block[p.close]].a;
        let ps = &mut scratch.pairs[fix.pair];
        ps.qdd = (ps.u - a_parent.dot(ps.u_col)) * ps.d_inv;
        (p.close, wb)
    } else {
        (p.open, wa)
    };
    let qdd_i = w * scratch.pairs[fix.pair].qdd;
    let row = blk.v_row(i);
    let s = &mut scratch.links[i + 1];
    s.a = add_s(layout.kind[i], s.a, qdd_i - L::load(qdd, row));
    qdd_i.store(qdd, row);
    s.a
}

#[cfg(test)]
mod tests {
    use crate::components::JointLimit;
    use crate::{ArticulationSpec, Body, Joint, LinkSpec, World};
    use glam::{DMat3, DVec3};

    /// An arm whose hand carries a gripper (two prismatic fingers, the second following
    /// the first, a revolute tip below it) and a pair of revolute roots beside it, the
    /// earlier one following the later: pairs whose follower opens and closes, with a
    /// subtree below a member, and the world as the parent. With `extras`, every joint
    /// has damping, a spring and armature, and the gripper's follower sits past a stop.
    fn gripper(extras: bool) -> ArticulationSpec {
        let body = |m: f64, y: f64| {
            let i = DMat3::from_diagonal(DVec3::new(0.02, 0.011, 0.017) * m);
            Body::new(m, DVec3::new(0.03, y, -0.02), i)
        };
        let at = |x: f64, y: f64| DVec3::new(x, y, 0.05);
        let tilt = DVec3::new(0.3, -0.2, 0.4);
        let links = [
            LinkSpec::new("base", body(2.0, -0.2), Joint::revolute(DVec3::Z)),
            LinkSpec::new(
                "hand",
                body(0.8, -0.1),
                Joint::revolute(DVec3::X).at(at(0.0, -0.4), tilt),
            )
            .parent("base"),
            LinkSpec::new(
                "finger0",
                body(0.1, -0.05),
                Joint::prismatic(DVec3::Y).at(at(0.02, -0.1), DVec3::ZERO),
            )
            .parent("hand"),
            LinkSpec::new(
                "finger1",
                body(0.12, -0.05),
                Joint::prismatic(DVec3::NEG_Y).at(at(-0.02, -0.1), tilt),
            )
            .parent("hand")
            .mimic("finger0", -1.3, 0.01),
            LinkSpec::new(
                "tip",
                body(0.05, -0.02),
                Joint::revolute(DVec3::new(1.0, 1.0, 0.0).normalize()).at(at(0.0, -0.05), tilt),
            )
            .parent("finger1"),
            LinkSpec::new(
                "twin0",
                body(0.6, -0.3),
                Joint::revolute(DVec3::Y).at(at(0.5, 0.0), tilt),
            )
            .mimic("twin1", 0.7, -0.2),
            LinkSpec::new(
                "twin1",
                body(0.9, -0.25),
                Joint::revolute(DVec3::new(0.0, 1.0, 1.0).normalize())
                    .at(at(-0.5, 0.0), DVec3::ZERO),
            ),
        ];
        let mut spec = ArticulationSpec::new();
        for (i, mut l) in links.into_iter().enumerate() {
            let x = i as f64;
            if l.mimic.is_none() {
                l = l.q(0.3 - 0.2 * x).qd(0.5 * x - 1.0).tau(0.4 * x - 1.1);
            }
            if extras {
                l = l
                    .damping(0.2 + 0.1 * x)
                    .spring(3.0 + x, 0.1)
                    .armature(0.01 * x);
                if l.name == "finger1" {
                    l = l.limit(JointLimit::new(-0.01, 0.0));
                }
            }
            spec = spec.link(l);
        }
        spec
    }

    fn qdd(spec: &ArticulationSpec, pairs: bool) -> Vec<f64> {
        let mut world = World::new(DVec3::new(0.4, -9.81, 0.3));
        let id = world.add_articulation(spec).unwrap();
        if !pairs {
            assert_eq!(
                world.without_pairs(),
                2,
                "the gripper's couplings are pairs"
            );
        }
        world.forward().unwrap();
        world.qdd(id)
    }

    /// The pairs inside passes 2 and 3 against the mimic pass (two sweeps and a k×k
    /// solve on the full tree's factors), on the same tree, with and without every
    /// joint component (and an engaged stop on a follower).
    #[test]
    fn pairs_of_siblings_match_the_mimic_pass() {
        for extras in [false, true] {
            let spec = gripper(extras);
            let (inside, after) = (qdd(&spec, true), qdd(&spec, false));
            let scale = after.iter().fold(1.0f64, |m, x| m.max(x.abs()));
            let err = inside
                .iter()
                .zip(&after)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
                / scale;
            // Two exact routes to the same reduced dynamics, each O(n) operations on a
            // 7-link tree whose inertias span 0.05–2 kg: they differ by rounding, a few
            // ε times the largest q̈.
            assert!(
                err < 1e-13,
                "extras {extras}: {inside:?} vs {after:?} ({err:e})"
            );
        }
    }
}
