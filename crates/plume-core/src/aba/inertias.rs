//! Pass 2 (inward): articulated inertias and bias forces, accumulated into parents.

use super::isa::Isa;
use super::{pairs, Block};
use crate::chain::{ChainState, JointInputs, LaneScratch, LinkKind, LinkScratch, MultiScratch};
use crate::joint::multi;
use crate::joint::z_aligned::{ia_s, project_to_parent, s_t, with_kind};
use crate::spatial::fma::MulAdd;
use crate::spatial::{ArticulatedInertia, Force, Lane};

/// For each link, children first: `U = Iᴬ·S`, `D = Sᵀ·U`, `u = τ − Sᵀ·pᴬ`, then hand
/// the articulated inertia and bias force, with this joint's freedom removed, to the
/// parent: `Iᴬ_λ += Xᵀ·Iᵃ·X`, `pᴬ_λ += Xᵀ·pᵃ`. The joint force is
/// `τ − b·q̇ − k·(q − rest)` with each term present only if its switch is on; armature
/// adds to `D`. With `h > 0` springs and dampers are implicit over a step `h` (see
/// [`super::forward_dynamics_implicit`]).
#[inline(always)]
pub(crate) fn run<
    M: Isa,
    L: Lane,
    const TAU: bool,
    const DAMP: bool,
    const SPRING: bool,
    const ARM: bool,
    const MULTI: bool,
>(
    blk: &Block<L>,
    inputs: &JointInputs,
    state: &ChainState,
    h: f64,
    scratch: &mut LaneScratch<L>,
) {
    let layout = blk.layout;
    // Without armature or implicit joint terms D = Sᵀ·Iᴬ·S exactly, and a revolute
    // link's projected inertia has a zero row and column to exploit.
    let exact_d = !ARM && !DAMP && !SPRING;
    // The links down to each pair's closing member, then the pair's correction
    // (`super::pairs`; no pairs: one run over every link).
    let mut end = layout.n;
    for j in 0..=layout.pairs.len() {
        let start = layout.pairs.get(j).map_or(0, |p| p.close);
        let (links, factors) = (&mut scratch.links[..], &mut scratch.multi[..]);
        for i in (start..end).rev() {
            with_kind!(layout.kind[i], K, MULTI => link::<M, L, K, TAU, DAMP, SPRING, ARM>(
                blk, i, inputs, state, h, exact_d, links, factors,
            ));
        }
        if j < layout.pairs.len() {
            pairs::close_inward::<M, L>(blk, j, scratch);
        }
        end = start;
    }
}

/// [`run`]'s body for link `i`, of kind `K` (see [`with_kind!`]).
#[inline(always)]
#[allow(clippy::too_many_arguments)] // the pass's inputs, each distinct
fn link<
    M: Isa,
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
    factors: &mut [MultiScratch<L>],
) {
    let kind = LinkKind::from_index(K);
    let layout = blk.layout;
    let (parent, k) = (layout.parent_block[i], blk.v_row(i));
    if kind.is_multi() {
        let args = MultiInward {
            blk,
            i,
            inputs,
            state,
            h,
            scratch,
            factor: &mut factors[layout.multi_at[i]],
        };
        let (ia, pa) = if kind == LinkKind::Free {
            M::multi_inward::<L, 6, TAU, DAMP>(args)
        } else {
            M::multi_inward::<L, 3, TAU, DAMP>(args)
        };
        if parent != 0 {
            hand_to_parent(blk, i, ia, pa, scratch);
        }
        return;
    }
    let (tau, armature, d_implicit) =
        joint_terms::<L, TAU, DAMP, SPRING, ARM>(inputs, state, k, blk.q_row(i), h);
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
    hand_to_parent(blk, i, ia_to_parent, pa_to_parent, scratch);
}

/// `Iᴬ_λ += Iᵃ`, `pᴬ_λ += pᵃ` (both already in the parent's frame); the first child
/// to arrive starts the parent's sum from its rigid inertia.
#[inline(always)]
fn hand_to_parent<L: Lane>(
    blk: &Block<L>,
    i: usize,
    ia: ArticulatedInertia<L>,
    pa: Force<L>,
    scratch: &mut [LinkScratch<L>],
) {
    let parent = blk.layout.parent_block[i];
    let p = &mut scratch[parent];
    if blk.layout.first_child[i] {
        p.ia = ia.plus_rigid(&blk.link(parent - 1).inertia);
    } else {
        p.ia.add_assign(&ia);
    }
    p.pa += pa;
}

/// A multi-dof link's inward step's inputs, one value to cross the out-of-line call
/// (see [`super::isa`]).
pub(crate) struct MultiInward<'a, L: Lane> {
    pub blk: &'a Block<'a, L>,
    /// The link.
    pub i: usize,
    pub inputs: &'a JointInputs,
    pub state: &'a ChainState,
    /// The implicit step (see [`super::forward_dynamics_implicit`]).
    pub h: f64,
    pub scratch: &'a [LinkScratch<L>],
    /// Where `D⁻¹` and `u` go.
    pub factor: &'a mut MultiScratch<L>,
}

/// A spherical (`N = 3`) or free (`N = 6`) link: `U`, `D = Sᵀ·U + h·diag(b)`,
/// `u = τ − b∘q̇ − Sᵀ·pᴬ`, `D⁻¹` and `u` into `factor`; returns what the parent gets,
/// `Xᵀ·Iᵃ·X` and `Xᵀ·pᵃ` (meaningful only below a link: a root hands nothing on).
/// Called through [`Isa::multi_inward`], compiled once per instruction set.
#[inline(always)]
pub(crate) fn multi_inward<
    M: MulAdd,
    L: Lane,
    const N: usize,
    const TAU: bool,
    const DAMP: bool,
>(
    args: MultiInward<'_, L>,
) -> (ArticulatedInertia<L>, Force<L>) {
    let MultiInward {
        blk,
        i,
        inputs,
        state,
        h,
        scratch,
        factor,
    } = args;
    let k = blk.v_row(i);
    let s = &scratch[i + 1];
    let u = multi::u_cols::<L, N>(&s.ia);
    let mut tau: [L; N] = if TAU {
        blk.load_coords::<N>(&inputs.tau, k, N)
    } else {
        [L::splat(0.0); N]
    };
    let mut extra = [L::splat(0.0); N];
    if DAMP {
        let b = blk.load_coords::<N>(&inputs.damping, k, N);
        let qd = blk.load_coords::<N>(&state.qd, k, N);
        for j in 0..N {
            tau[j] -= b[j] * qd[j];
            extra[j] += L::splat(h) * b[j];
        }
    }
    let s_pa = multi::s_t_all::<L, N>(s.pa);
    let u_vec: [L; N] = std::array::from_fn(|j| tau[j] - s_pa[j]);
    if !DAMP && !blk.layout.has_children[i] {
        // A leaf's D is a block of its rigid inertia: inverted when the group was built.
        let d_inv = blk.leaf_d_inv(i);
        for (row, from) in factor.d_inv.iter_mut().zip(d_inv).take(N) {
            row[..N].copy_from_slice(&from[..N]);
        }
        factor.u[..N].copy_from_slice(&u_vec);
    } else {
        multi::invert::<L, N>(&s.ia, &extra, u_vec, factor);
    }
    if blk.layout.parent_block[i] == 0 {
        return (ArticulatedInertia::default(), Force::zero());
    }
    multi::remove_freedoms::<M, L, N>(!DAMP, &s.x_up, &s.ia, s.pa, s.c, &u, factor)
}

/// The joint force `τ − b·q̇ − k·(q + h·q̇ − rest)` at velocity row `k` (configuration
/// row `kq`), and what the joint adds to `D`: its armature, and `h·b + h²·k` from
/// taking the spring and damper implicitly. Each term is there only if its switch is
/// on (else zero).
#[inline(always)]
fn joint_terms<L: Lane, const TAU: bool, const DAMP: bool, const SPRING: bool, const ARM: bool>(
    inputs: &JointInputs,
    state: &ChainState,
    k: usize,
    kq: usize,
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
        let stretch = L::load(q, kq) + h * L::load(qd, k) - L::load(&inputs.rest, k);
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
