//! Pass 2 (inward): articulated inertias and bias forces, accumulated into parents.

use super::Block;
use crate::chain::{ChainState, JointInputs, LinkKind, LinkScratch};
use crate::joint::z_aligned::{ia_s, project_to_parent, s_t, with_kind};
use crate::spatial::fma::MulAdd;
use crate::spatial::Lane;

/// For each link, children first: `U = Iᴬ·S`, `D = Sᵀ·U`, `u = τ − Sᵀ·pᴬ`, then hand
/// the articulated inertia and bias force, with this joint's freedom removed, to the
/// parent: `Iᴬ_λ += Xᵀ·Iᵃ·X`, `pᴬ_λ += Xᵀ·pᵃ`. The joint force is
/// `τ − b·q̇ − k·(q − rest)` with each term present only if its switch is on; armature
/// adds to `D`. With `h > 0` springs and dampers are implicit over a step `h` (see
/// [`super::forward_dynamics_implicit`]).
#[inline(always)]
pub(crate) fn run<
    M: MulAdd,
    L: Lane,
    const TAU: bool,
    const DAMP: bool,
    const SPRING: bool,
    const ARM: bool,
>(
    blk: &Block<L>,
    inputs: &JointInputs,
    state: &ChainState,
    h: f64,
    scratch: &mut [LinkScratch<L>],
) {
    let layout = blk.layout;
    // Without armature or implicit joint terms D = Sᵀ·Iᴬ·S exactly, and a revolute
    // link's projected inertia has a zero row and column to exploit.
    let exact_d = !ARM && !DAMP && !SPRING;
    for i in (0..layout.n).rev() {
        with_kind!(layout.kind[i], K => link::<M, L, K, TAU, DAMP, SPRING, ARM>(
            blk, i, inputs, state, h, exact_d, scratch,
        ));
    }
}

/// [`run`]'s body for link `i`, of kind `K` (see [`with_kind!`]).
#[inline(always)]
fn link<
    M: MulAdd,
    L: Lane,
    const K: u8,
    const TAU: bool,
    const DAMP: bool,
    const SPRING: bool,
    const ARM: bool,
>(
    blk: &Block<L>,
    i: usize,
    inputs: &JointInputs,
    state: &ChainState,
    h: f64,
    exact_d: bool,
    scratch: &mut [LinkScratch<L>],
) {
    let kind = LinkKind::from_index(K);
    let layout = blk.layout;
    let (parent, k) = (layout.parent_block[i], blk.row(i));
    let (tau, armature, d_implicit) = joint_terms::<L, TAU, DAMP, SPRING, ARM>(inputs, state, k, h);
    let s = &mut scratch[i + 1];
    // U = Iᴬ·S; D = Sᵀ·U (+ armature and implicit joint terms); u = τ − Sᵀ·pᴬ.
    let u_col = ia_s(kind, &s.ia);
    let (d, u) = if kind == LinkKind::Fixed {
        (L::splat(1.0), L::splat(0.0))
    } else {
        (s_t(kind, u_col), tau - s_t(kind, s.pa))
    };
    let d = if ARM { d + armature } else { d };
    let d = if DAMP || SPRING { d + d_implicit } else { d };
    let d_inv = L::splat(1.0) / d;
    s.d_inv = d_inv;
    s.u = u;
    if parent == 0 {
        return; // a root: the world takes no inertia
    }
    // Iᵃ = Iᴬ − U·Uᵀ/D and pᵃ = pᴬ + Iᵃ·c + U·u/D; then Iᴬ_λ += Xᵀ·Iᵃ·X, pᴬ_λ += Xᵀ·pᵃ.
    let x_up = s.x_up;
    let (ia_to_parent, pa) = project_to_parent::<M, L>(
        kind,
        exact_d,
        &x_up,
        &s.ia,
        s.pa,
        s.c,
        u_col,
        u * d_inv,
        d_inv,
    );
    let pa_to_parent = x_up.apply_transpose_force_m::<M>(pa);
    let p = &mut scratch[parent];
    if layout.first_child[i] {
        p.ia = ia_to_parent.plus_rigid(&blk.link(parent - 1).inertia);
    } else {
        p.ia.add_assign(&ia_to_parent);
    }
    p.pa += pa_to_parent;
}

/// The joint force `τ − b·q̇ − k·(q + h·q̇ − rest)` at row `k`, and what the joint adds
/// to `D`: its armature, and `h·b + h²·k` from taking the spring and damper implicitly.
/// Each term is there only if its switch is on (else zero).
#[inline(always)]
fn joint_terms<L: Lane, const TAU: bool, const DAMP: bool, const SPRING: bool, const ARM: bool>(
    inputs: &JointInputs,
    state: &ChainState,
    k: usize,
    h: f64,
) -> (L, L, L) {
    let (q, qd) = (&state.q, &state.qd);
    let h = L::splat(h);
    let mut tau = L::splat(0.0);
    let mut d_implicit = L::splat(0.0);
    if TAU {
        tau += L::load(&inputs.tau, k);
    }
    if DAMP {
        let b = L::load(&inputs.damping, k);
        tau -= b * L::load(qd, k);
        d_implicit += h * b;
    }
    if SPRING {
        let stiffness = L::load(&inputs.stiffness, k);
        let stretch = L::load(q, k) + h * L::load(qd, k) - L::load(&inputs.rest, k);
        tau -= stiffness * stretch;
        d_implicit += h * h * stiffness;
    }
    let armature = if ARM {
        L::load(&inputs.armature, k)
    } else {
        L::splat(0.0)
    };
    (tau, armature, d_implicit)
}
