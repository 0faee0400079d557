//! Pass 4 (mimic joints): the exact reduced dynamics of joints that follow others,
//! run only by groups with mimic couplings that are not all pairs of siblings (those
//! are solved inside passes 2 and 3, [`super::pairs`]).
//!
//! Passes 1–3 solve the full tree, each follower a joint of its own that applies no
//! force: `q̈₀ = M̃⁻¹·(τ − h)`, with `M̃` the mass matrix plus the implicit joint terms,
//! factored by pass 2. Coupling `j` (follower `f`, leader `l`, `q_f = m·q_l + o`)
//! asks `q̈_f = m·q̈_l`, a row `cⱼ·q̈ = 0` with `cⱼ = e_f − m·e_l` (the map `G` from
//! the independent joints to all of them is constant, so there is no velocity term).
//! The couplings' forces act along the rows, `τ_c = Cᵀ·λ`, so
//!
//! `q̈ = q̈₀ + Σⱼ λⱼ·yⱼ`, with `yⱼ = M̃⁻¹·cⱼᵀ` and `(C·Y)·λ = −C·q̈₀`,
//!
//! where `C·Y = C·M̃⁻¹·Cᵀ` is `k×k` and positive definite. Since `C·G = 0`, this is
//! the reduced dynamics `Gᵀ·M̃·G·q̈ = Gᵀ·(τ − h)` exactly: no penalty, no drift.
//!
//! Each `yⱼ` is one more inward and outward sweep over pass 2's factors (`U`, `D⁻¹`,
//! `X_up`, all still in the block's scratch): the inward sweep carries only the bias
//! force of the unit joint forces `cⱼ`, `pᴬ_λ += Xᵀ·(pᴬ + U·u/D)` with
//! `u = cⱼ − Sᵀ·pᴬ` (no inertia: it is pass 2's), the outward one is pass 3 from rest
//! without gravity. O(n) per coupling, then a `k×k` solve per lane: never a
//! factorisation of the whole tree.

use super::accelerations;
use super::isa::Isa;
use super::Block;
use crate::chain::{Coupling, LaneScratch, LinkKind, LinkScratch, MultiScratch};
use crate::joint::multi;
use crate::joint::z_aligned::{ia_s, s_t, with_kind};
use crate::spatial::{Force, Lane, Motion};

/// Correct the block's `q̈` (passes 1–3 done) for the group's couplings; `DAMP` as
/// for [`accelerations::run`]. Called through [`Isa::mimic`], compiled once per
/// instruction set.
#[inline(always)]
pub(crate) fn run<M: Isa, L: Lane, const MULTI: bool, const DAMP: bool>(
    blk: &Block<L>,
    y: &mut [f64],
    scratch: &mut LaneScratch<L>,
    qdd: &mut [f64],
) {
    let layout = blk.layout;
    let (lanes, k) = (layout.lanes, layout.couplings.len());
    let stride = layout.nv * lanes;
    let gain = |j: usize| blk.gain(j);
    for (j, c) in layout.couplings.iter().enumerate() {
        unit_forces_inward::<M, L, MULTI, DAMP>(blk, c, gain(j), scratch);
        let y_j = &mut y[j * stride..(j + 1) * stride];
        accelerations::run::<M, L, MULTI, DAMP, false>(blk, Motion::zero(), scratch, y_j);
    }
    // [C·Y | −C·q̈₀], row i: cᵢ·x = x_f − mᵢ·x_l.
    let row = |x: &[f64], c: &Coupling, g: L| {
        L::load(x, blk.v_row(c.follower)) - g * L::load(x, blk.v_row(c.leader))
    };
    let sys = &mut scratch.mimic;
    for (i, c) in layout.couplings.iter().enumerate() {
        let g = gain(i);
        for j in 0..k {
            sys[i * (k + 1) + j] = row(&y[j * stride..], c, g);
        }
        sys[i * (k + 1) + k] = L::splat(0.0) - row(qdd, c, g);
    }
    solve(sys, k);
    // q̈ = q̈₀ + Σⱼ λⱼ·yⱼ on every velocity row of the block.
    for coord in 0..layout.nv {
        let r = coord * lanes + blk.member;
        let mut x = L::load(qdd, r);
        for j in 0..k {
            x = M::mul_add(sys[j * (k + 1) + k], L::load(y, j * stride + r), x);
        }
        x.store(qdd, r);
    }
    // Each follower exactly on its leader (the correction leaves rounding).
    for (j, c) in layout.couplings.iter().enumerate() {
        (gain(j) * L::load(qdd, blk.v_row(c.leader))).store(qdd, blk.v_row(c.follower));
    }
}

/// The inward sweep for the unit joint forces of coupling `c` (1 on the follower,
/// `−gain` on the leader, 0 elsewhere): each link's `u` (into the scratch, where the
/// outward pass reads it) and the bias force it hands on. Links after both joints
/// carry nothing and only get `u = 0`.
#[inline(always)]
fn unit_forces_inward<M: Isa, L: Lane, const MULTI: bool, const DAMP: bool>(
    blk: &Block<L>,
    c: &Coupling,
    gain: L,
    scratch: &mut LaneScratch<L>,
) {
    let layout = blk.layout;
    let last = c.follower.max(c.leader);
    let (links, factors) = (&mut scratch.links[..], &mut scratch.multi[..]);
    for s in &mut links[1..=last + 1] {
        s.pa = Force::zero();
    }
    for i in last + 1..layout.n {
        links[i + 1].u = L::splat(0.0);
        if layout.kind[i].is_multi() {
            factors[layout.multi_at[i]].u = [L::splat(0.0); 6];
        }
    }
    for i in (0..=last).rev() {
        let force = if i == c.follower {
            L::splat(1.0)
        } else if i == c.leader {
            L::splat(0.0) - gain
        } else {
            L::splat(0.0)
        };
        with_kind!(layout.kind[i], K, MULTI => link::<M, L, K, DAMP>(blk, i, force, links, factors));
    }
}

/// [`unit_forces_inward`]'s body for link `i` of kind `K`, whose joint force is
/// `force` (a multi-dof joint's is 0: couplings tie 1-dof joints); `DAMP` as for
/// [`accelerations::run`].
#[inline(always)]
fn link<M: Isa, L: Lane, const K: u8, const DAMP: bool>(
    blk: &Block<L>,
    i: usize,
    force: L,
    links: &mut [LinkScratch<L>],
    factors: &mut [MultiScratch<L>],
) {
    let kind = LinkKind::from_index(K);
    let layout = blk.layout;
    let s = &mut links[i + 1];
    let pa = s.pa;
    // pᵃ = pᴬ + U·D⁻¹·u with u = τ − Sᵀ·pᴬ.
    let handed = match kind {
        LinkKind::Fixed => pa,
        LinkKind::Spherical | LinkKind::Free => {
            let f = &mut factors[layout.multi_at[i]];
            let exact_d = !DAMP;
            if kind == LinkKind::Free {
                multi::unit_bias::<M, L, 6>(exact_d, &s.ia, pa, f)
            } else {
                multi::unit_bias::<M, L, 3>(exact_d, &s.ia, pa, f)
            }
        }
        _ => {
            let u = force - s_t(kind, pa);
            s.u = u;
            pa.axpy_m::<M>(ia_s(kind, &s.ia), u * s.d_inv)
        }
    };
    let parent = layout.parent_block[i];
    if parent != 0 {
        let to_parent = s.x_up.apply_transpose_force_m::<M>(handed);
        links[parent].pa += to_parent;
    }
}

/// Solve the `k×k` system in `sys` (row-major with the right side as column `k`,
/// positive definite) in place, lane by lane: Gaussian elimination without pivoting,
/// the solution left in column `k`.
#[inline(always)]
fn solve<L: Lane>(sys: &mut [L], k: usize) {
    let at = |i: usize, j: usize| i * (k + 1) + j;
    for p in 0..k {
        let inv = L::splat(1.0) / sys[at(p, p)];
        for i in p + 1..k {
            let f = sys[at(i, p)] * inv;
            for j in p..=k {
                sys[at(i, j)] = sys[at(i, j)] - f * sys[at(p, j)];
            }
        }
    }
    for i in (0..k).rev() {
        let mut x = sys[at(i, k)];
        for j in i + 1..k {
            x -= sys[at(i, j)] * sys[at(j, k)];
        }
        sys[at(i, k)] = x / sys[at(i, i)];
    }
}
