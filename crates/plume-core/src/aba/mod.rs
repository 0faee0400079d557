//! Featherstone's articulated body algorithm (ABA) over a [`ChainGroup`]: three passes,
//! written once for every lane width.
//!
//! 1. [`velocities`] (outward): joint transforms `X_up`, link velocities `v`,
//!    velocity-product accelerations `c`, rigid inertias `Iᴬ = I` and bias forces
//!    `pᴬ = v ×* I·v`.
//! 2. [`inertias`] (inward): `U = Iᴬ·S`, `D = Sᵀ·U`, `u = τ − Sᵀ·pᴬ`; the articulated
//!    inertia and bias force with the joint's freedom removed are carried to the
//!    parent: `Iᴬ_λ += Xᵀ (Iᴬ − U·Uᵀ/D) X`, `pᴬ_λ += Xᵀ (pᴬ + Iᵃ·c + U·u/D)`.
//! 3. [`accelerations`] (outward): `a' = X_up·a_λ + c`, `q̈ = (u − Uᵀ·a')/D`,
//!    `a = a' + S·q̈`, starting from the base acceleration `a₀ = −g` (gravity enters
//!    as a fictitious acceleration of the world).
//!
//! Everything is in (re-based) link coordinates, where `S` is the unit column for
//! +z: a revolute or prismatic joint reads one column of `Iᴬ` and one entry for `D`,
//! never a 6×6 product (the per-kind arithmetic is in `joint::z_aligned`). Names
//! follow the book: `x_up`, `v`, `c`, `ia`, `pa`, `u_col` (U), `d_inv` (1/D), `u`,
//! `a`, `qdd`.
//!
//! **Lanes.** The passes are generic over a [`Lane`]: `f64` steps one member, [`F4`]
//! and [`F8`] step four or eight members of a group at once, one per lane. A group's
//! members share their topology and joint kinds, so every branch is the same in every
//! lane, and each lane performs exactly the `f64` instance's operations in the same
//! order: a member's q̈ is bit for bit what it gets stepped alone with the same
//! multiply-adds (see [`crate::simd`] for what differs between paths).
//!
//! The optional joint components (force, damping, spring, armature) are const
//! generic switches, so a group without them compiles to passes without them.
//! External forces ([`external`]) are one more outward loop between the first two
//! passes, run only by groups that have them. Mimic joints ([`mimic`]) are a fourth
//! pass, one more inward and outward sweep per coupling, run only by groups with
//! couplings; where every coupling ties a leader to a sibling (a gripper's fingers),
//! passes 2 and 3 solve each such pair as one joint instead ([`pairs`]).
//!
//! **Multi-dof joints.** Spherical and free joints (`joint::multi`) run in the same
//! three passes: their `U` has three or six columns, `D` is inverted per step (by
//! 3×3 adjugates; an undamped leaf's once, when its group is built), and their
//! parents receive `Iᴬ − U·D⁻¹·Uᵀ`. A group without them never reaches that code:
//! its passes are compiled without the multi-dof bodies (the `MULTI` switch), and
//! read link `i`'s coordinates at row `i` without the `q_at`, `v_at` tables.
//!
//! [`ChainGroup`]: crate::chain::ChainGroup

pub(crate) mod accelerations;
pub(crate) mod external;
pub(crate) mod inertias;
pub(crate) mod isa;
pub(crate) mod mimic;
pub(crate) mod pairs;
pub(crate) mod velocities;

#[cfg(test)]
mod tests;

use crate::chain::{ChainGroup, GroupLane, Layout, LinkConst};
use crate::simd::Simd;
use crate::spatial::{Lane, Motion};
#[cfg(any(target_arch = "x86_64", test))]
use crate::spatial::{F4, F8};
#[cfg(test)]
use isa::Portable;
#[cfg(target_arch = "x86_64")]
use isa::{Avx2, Avx512};
use isa::{Baseline, Isa};

/// Calls `$run::<TAU, DAMP, SPRING, ARM, MULTI>(g, args…)` for the group's feature
/// set, `MULTI` on when it has spherical or free links.
macro_rules! dispatch_features {
    ($g:expr, $run:ident, $($arg:expr),*) => {
        dispatch_features!(@arms $g, $run, [$($arg),*],
            (false false false false) (false false false true) (false false true false)
            (false false true true) (false true false false) (false true false true)
            (false true true false) (false true true true) (true false false false)
            (true false false true) (true false true false) (true false true true)
            (true true false false) (true true false true) (true true true false)
            (true true true true))
    };
    (@arms $g:expr, $run:ident, $args:tt, $(($t:literal $d:literal $s:literal $a:literal))*) => {{
        let f = $g.layout.features;
        // A step in which a joint limit's stop is engaged takes it as a spring and damper.
        let stops = $g.limits.engaged;
        match (f.tau, f.damping || stops, f.spring || stops, f.armature) {
            $(($t, $d, $s, $a) => dispatch_features!(@call $run, $t $d $s $a, $g, $args),)*
        }
    }};
    (@call $run:ident, $t:literal $d:literal $s:literal $a:literal, $g:expr, [$($arg:expr),*]) => {
        if $g.layout.multi > 0 {
            $run::<$t, $d, $s, $a, true>($g, $($arg),*)
        } else {
            $run::<$t, $d, $s, $a, false>($g, $($arg),*)
        }
    };
}

/// q̈ for the group's current `state.q`, `state.qd` into `state.qdd`, with
/// `a_base = [0; −g]` the world's fictitious acceleration (world coordinates).
pub(crate) fn forward_dynamics(g: &mut ChainGroup, a_base: Motion) {
    forward_dynamics_implicit(g, a_base, 0.0);
}

/// [`forward_dynamics`] with the joint springs and dampers taken implicitly over a
/// step `h` of semi-implicit Euler (`h = 0`: explicitly).
///
/// The step uses `q̇₁ = q̇₀ + h·q̈` and `q₁ = q₀ + h·q̇₁`; evaluating the joint force
/// `−b·q̇₁ − k·(q₁ − rest)` at the *end* of the step instead of the start gives
/// `−b·q̇₀ − k·(q₀ + h·q̇₀ − rest) − (h·b + h²·k)·q̈`. The last term is a joint-local
/// inertia: it is added to the joint's `D`, the rest goes into `u`. On a single
/// spring-damper joint this is backward Euler, stable for every k, b ≥ 0 and dt; as
/// h → 0 it is the explicit map. Cost: two multiplies per joint, only in groups that
/// have springs or dampers.
pub(crate) fn forward_dynamics_implicit(g: &mut ChainGroup, a_base: Motion, h: f64) {
    dispatch_features!(g, run, a_base, h);
}

/// The passes for one feature set, on the group's code path.
///
/// The same source is compiled three times: for the baseline target, with AVX2 and
/// FMA (four lanes in 256-bit registers, three-operand instructions, fused
/// multiply-adds), and with AVX-512 (eight lanes in 512-bit registers). Which one
/// runs is the group's [`Simd`] path, chosen at run time and never wider than the CPU.
fn run<
    const TAU: bool,
    const DAMP: bool,
    const SPRING: bool,
    const ARM: bool,
    const MULTI: bool,
>(
    g: &mut ChainGroup,
    a_base: Motion,
    h: f64,
) {
    debug_assert!(
        g.layout.simd <= Simd::detected(),
        "a group built for a path this CPU lacks"
    );
    #[cfg(target_arch = "x86_64")]
    match g.layout.simd {
        // SAFETY: a group's path is never wider than what `Simd::detected` found on
        // this CPU (`World::new` and `World::set_simd` clamp it, and the test-only
        // `World::forward_portable` puts it back), so the CPU has the features each
        // build was compiled with.
        Simd::Avx512 => {
            return unsafe { passes_avx512::<TAU, DAMP, SPRING, ARM, MULTI>(g, a_base, h) }
        }
        // SAFETY: as above.
        Simd::Avx2 | Simd::Scalar => {
            return unsafe { passes_avx2::<TAU, DAMP, SPRING, ARM, MULTI>(g, a_base, h) }
        }
        Simd::Baseline => {}
    }
    passes::<Baseline, f64, TAU, DAMP, SPRING, ARM, MULTI>(g, a_base, h);
}

/// The blocks of eight, then the rest through [`passes_avx2`], compiled with AVX-512.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn passes_avx512<
    const TAU: bool,
    const DAMP: bool,
    const SPRING: bool,
    const ARM: bool,
    const MULTI: bool,
>(
    g: &mut ChainGroup,
    a_base: Motion,
    h: f64,
) {
    passes::<Avx512, F8, TAU, DAMP, SPRING, ARM, MULTI>(g, a_base, h);
    passes_avx2::<TAU, DAMP, SPRING, ARM, MULTI>(g, a_base, h);
}

/// The blocks of four, then the single members, compiled with AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn passes_avx2<
    const TAU: bool,
    const DAMP: bool,
    const SPRING: bool,
    const ARM: bool,
    const MULTI: bool,
>(
    g: &mut ChainGroup,
    a_base: Motion,
    h: f64,
) {
    passes::<Avx2, F4, TAU, DAMP, SPRING, ARM, MULTI>(g, a_base, h);
    passes::<Avx2, f64, TAU, DAMP, SPRING, ARM, MULTI>(g, a_base, h);
}

/// The three passes for every block of the group's `L`-wide segment. Always inlined,
/// so that each caller's instruction set applies to all of it.
#[inline(always)]
fn passes<
    M: Isa,
    L: GroupLane,
    const TAU: bool,
    const DAMP: bool,
    const SPRING: bool,
    const ARM: bool,
    const MULTI: bool,
>(
    g: &mut ChainGroup,
    a_base: Motion,
    h: f64,
) {
    let ChainGroup {
        layout,
        segments,
        inputs,
        state,
        scratch,
        saved: _,
        limits: _,
        mimic,
    } = g;
    let segment = L::segment(segments);
    let scratch = L::scratch(scratch);
    // Block by block: its n + 1 scratch rows stay in cache through all three passes.
    for b in 0..segment.blocks {
        let blk = Block {
            layout,
            consts: &segment.consts,
            leaf_d_inv: &segment.leaf_d_inv,
            blocks: segment.blocks,
            b,
            member: segment.first + b * L::WIDTH,
            one_dof: !MULTI,
            gain: &mimic.gain,
        };
        velocities::joint_sin_cos(&blk, &state.q, &mut scratch.links);
        velocities::run::<M, L, MULTI>(&blk, &state.q, &state.qd, &mut scratch.links);
        if layout.features.external {
            external::run::<M, L>(&blk, &inputs.external, scratch);
        }
        inertias::run::<M, L, TAU, DAMP, SPRING, ARM, MULTI>(&blk, inputs, state, h, scratch);
        accelerations::run::<M, L, MULTI, DAMP, true>(&blk, a_base, scratch, &mut state.qdd);
        if !layout.couplings.is_empty() && layout.pairs.is_empty() {
            M::mimic::<L, MULTI, DAMP>(&blk, &mut mimic.y, scratch, &mut state.qdd);
        }
    }
}

/// One block of `L::WIDTH` members of a group (one member for `f64`): where its
/// constants and its rows of the state arrays are.
pub(crate) struct Block<'a, L: Lane> {
    pub layout: &'a Layout,
    /// The segment's constants, `consts[i·blocks + b]` for link `i` of block `b`.
    consts: &'a [LinkConst<L>],
    /// The segment's prepared `D⁻¹` of multi-dof leaves, as `consts`.
    leaf_d_inv: &'a [[[L; 6]; 6]],
    blocks: usize,
    b: usize,
    /// The block's first member.
    member: usize,
    /// Every link has one coordinate (no multi-dof links): link `i`'s coordinates
    /// are row `i` of `q` and `q̇`, without a look-up in `q_at`, `v_at`. A constant
    /// in each pass instance.
    one_dof: bool,
    /// The group's coupling multipliers ([`crate::chain::MimicRows::gain`]).
    gain: &'a [f64],
}

impl<L: Lane> Block<'_, L> {
    /// Row of the first lane of link `i`'s first configuration coordinate in `q`
    /// (coordinate `c` is `c·lanes` further).
    #[inline(always)]
    pub fn q_row(&self, i: usize) -> usize {
        let at = if self.one_dof { i } else { self.layout.q_at[i] };
        at * self.layout.lanes + self.member
    }

    /// Row of the first lane of link `i`'s first velocity coordinate in `q̇`, `q̈` and
    /// the joint inputs.
    #[inline(always)]
    pub fn v_row(&self, i: usize) -> usize {
        let at = if self.one_dof { i } else { self.layout.v_at[i] };
        at * self.layout.lanes + self.member
    }

    /// Row of the first lane of link `i` in a link-indexed array of `per_link`
    /// components per link, component `c`.
    #[inline(always)]
    pub fn link_row(&self, i: usize, per_link: usize, c: usize) -> usize {
        (i * per_link + c) * self.layout.lanes + self.member
    }

    /// Coordinates `at, at + lanes, …` (`n` of them, the rest 0) of `values`.
    #[inline(always)]
    pub fn load_coords<const N: usize>(&self, values: &[f64], at: usize, n: usize) -> [L; N] {
        std::array::from_fn(|c| {
            if c < n {
                L::load(values, at + c * self.layout.lanes)
            } else {
                L::splat(0.0)
            }
        })
    }

    /// The prepared `D⁻¹` of multi-dof link `i`, if it is a leaf (see
    /// [`crate::joint::multi::leaf_d_inv`]).
    #[inline(always)]
    pub fn leaf_d_inv(&self, i: usize) -> &[[L; 6]; 6] {
        &self.leaf_d_inv[self.layout.multi_at[i] * self.blocks + self.b]
    }

    /// The multiplier of coupling `j`.
    #[inline(always)]
    pub fn gain(&self, j: usize) -> L {
        L::load(self.gain, j * self.layout.lanes + self.member)
    }

    /// Constants of link `i`.
    #[inline(always)]
    pub fn link(&self, i: usize) -> &LinkConst<L> {
        &self.consts[i * self.blocks + self.b]
    }
}

/// Forward dynamics through every segment of the group with the portable lane types
/// and fused multiply-adds, compiled for the baseline target: the same arithmetic as
/// the AVX2 and AVX-512 builds, runnable on any CPU (slowly), so the tests can prove
/// every lane width bit for bit against the single-member passes.
#[cfg(test)]
pub(crate) fn forward_dynamics_portable(g: &mut ChainGroup, a_base: Motion, h: f64) {
    fn all<
        const TAU: bool,
        const DAMP: bool,
        const SPRING: bool,
        const ARM: bool,
        const MULTI: bool,
    >(
        g: &mut ChainGroup,
        a_base: Motion,
        h: f64,
    ) {
        passes::<Portable, F8, TAU, DAMP, SPRING, ARM, MULTI>(g, a_base, h);
        passes::<Portable, F4, TAU, DAMP, SPRING, ARM, MULTI>(g, a_base, h);
        passes::<Portable, f64, TAU, DAMP, SPRING, ARM, MULTI>(g, a_base, h);
    }
    dispatch_features!(g, all, a_base, h);
}
