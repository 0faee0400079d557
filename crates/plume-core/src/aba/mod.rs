//! Featherstone's articulated body algorithm (ABA) over a [`ChainGroup`]: three passes.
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
//! never a 6×6 product. Names follow the book: `x_up`, `v`, `c`, `ia`, `pa`,
//! `ia_s` (U), `d_inv` (1/D), `u`, `a`, `qdd`.
//!
//! The optional joint components (force, damping, spring, armature) are const
//! generic switches, so a group without them compiles to passes without them.
//!
//! [`wide`] runs the same passes for four members of a group at once, one 256-bit
//! lane each, where the group allows it (revolute joints, no damping, springs or
//! armature, AVX2 + FMA); its results are bit for bit the scalar passes'.
//!
//! [`ChainGroup`]: crate::chain::ChainGroup

pub(crate) mod accelerations;
pub(crate) mod inertias;
pub(crate) mod velocities;
pub(crate) mod wide;

use crate::chain::ChainGroup;
use crate::spatial::fma::{Fused, MulAdd, Separate};
use crate::spatial::Motion;

/// q̈ for the group's current `state.q`, `state.qd` into `state.qdd`, with
/// `a_base = [0; −g]` the world's fictitious acceleration (world coordinates).
pub(crate) fn forward_dynamics(g: &mut ChainGroup, a_base: Motion) {
    forward_dynamics_implicit(g, a_base, 0.0);
}

/// [`forward_dynamics`] with the joint springs and dampers taken implicitly over a
/// step `h` of semi-implicit Euler (`h = 0`: explicitly).
///
/// The step uses `q̇₁ = q̇₀ + h·q̈` and `q₁ = q₀ + h·q̇₁`; evaluating the joint force
/// `−c·q̇₁ − k·(q₁ − rest)` at the *end* of the step instead of the start gives
/// `−c·q̇₀ − k·(q₀ + h·q̇₀ − rest) − (h·c + h²·k)·q̈`. The last term is a joint-local
/// inertia: it is added to the joint's `D`, the rest goes into `u`. On a single
/// spring-damper joint this is backward Euler, stable for every k, c ≥ 0 and dt; as
/// h → 0 it is the explicit map. Cost: two multiplies per joint, only in groups that
/// have springs or dampers.
pub(crate) fn forward_dynamics_implicit(g: &mut ChainGroup, a_base: Motion, h: f64) {
    let f = g.layout.features;
    macro_rules! dispatch {
        ($($t:literal $d:literal $s:literal $a:literal),*) => {
            match (f.tau, f.damping, f.spring, f.armature) {
                $(($t, $d, $s, $a) => run::<$t, $d, $s, $a>(g, a_base, h),)*
            }
        };
    }
    dispatch!(
        false false false false, false false false true, false false true false,
        false false true true, false true false false, false true false true,
        false true true false, false true true true, true false false false,
        true false false true, true false true false, true false true true,
        true true false false, true true false true, true true true false,
        true true true true
    );
}

/// The passes for one feature set, on the fastest instruction set this CPU offers.
///
/// The same source is compiled twice: for the baseline target and, on x86-64, with
/// AVX2 and FMA enabled (three-operand VEX instructions and 256-bit registers cut the
/// passes' instruction count by about a seventh). Which one runs is decided at run
/// time, so a binary built for the baseline still uses them where they exist. Rust
/// never fuses `a·b + c` on its own, so both give the same results bit for bit.
fn run<const TAU: bool, const DAMP: bool, const SPRING: bool, const ARM: bool>(
    g: &mut ChainGroup,
    a_base: Motion,
    h: f64,
) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
        // SAFETY: `passes_avx2_fma` is compiled with AVX2 and FMA enabled; calling it
        // is sound exactly when the CPU has both, which the line above checked.
        unsafe { passes_avx2_fma::<TAU, DAMP, SPRING, ARM>(g, a_base, h) };
        return;
    }
    passes::<Separate, TAU, DAMP, SPRING, ARM>(g, a_base, h, 0);
}

/// [`passes`] compiled with AVX2 and FMA (see [`run`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn passes_avx2_fma<const TAU: bool, const DAMP: bool, const SPRING: bool, const ARM: bool>(
    g: &mut ChainGroup,
    a_base: Motion,
    h: f64,
) {
    // Four members at a time where the group has a four-lane copy (never with damping,
    // springs or armature), the rest one by one.
    let from = match &mut g.wide {
        Some(wide) if !DAMP && !SPRING && !ARM => {
            wide::passes::<TAU>(&g.layout, wide, &g.inputs, &mut g.state, a_base)
        }
        _ => 0,
    };
    passes::<Fused, TAU, DAMP, SPRING, ARM>(g, a_base, h, from);
}

/// The three passes for members `from..` of the group. Always inlined, so that each
/// caller's instruction set applies to all of it.
#[inline(always)]
fn passes<M: MulAdd, const TAU: bool, const DAMP: bool, const SPRING: bool, const ARM: bool>(
    g: &mut ChainGroup,
    a_base: Motion,
    h: f64,
    from: usize,
) {
    let ChainGroup {
        layout,
        consts,
        inputs,
        state,
        scratch,
        saved: _,
        wide: _,
    } = g;
    // Member by member: its n + 1 scratch rows stay in cache through all three passes.
    for lane in from..layout.lanes {
        velocities::run::<M>(layout, lane, consts, &state.q, &state.qd, scratch);
        inertias::run::<M, TAU, DAMP, SPRING, ARM>(layout, lane, consts, inputs, state, h, scratch);
        accelerations::run::<M>(layout, lane, a_base, scratch, &mut state.qdd);
    }
}
