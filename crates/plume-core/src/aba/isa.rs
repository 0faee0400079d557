//! The instruction sets the passes are compiled for, and the parts of the passes
//! compiled once per instruction set instead of once per feature set.
//!
//! Each pass instance is one function per feature set (τ, damping, spring, armature:
//! 16 of them) and code path, with everything inlined so that its instruction set
//! applies to all of it (`super::run`). The multi-dof joints' arithmetic is the
//! largest part of a link body and depends on fewer switches: their inward step on τ
//! and damping only (springs and armature are refused on them), their outward step on
//! none. Inlined, it was compiled into every one of the 16 instances of every path;
//! here it is compiled out of line once per instruction set, lane width, joint kind
//! and the switches it reads, and called (one call per multi-dof link and pass, next
//! to its 3×3 and 6×6 inversions and downdates).
//!
//! An out-of-line body must be built for its callers' instruction set, or a lane type
//! would reach code compiled for a narrower one (eight lanes of fused multiply-adds
//! as library calls). So the pass's multiply-add parameter is an [`Isa`]: a marker
//! that says both how to multiply and add and which build of the out-of-line parts
//! to call. [`Avx2`] and [`Avx512`] are named only inside the functions compiled with
//! those features (`super::passes_avx2`, `super::passes_avx512`), which run only on
//! CPUs that have them. The mimic couplings' pass (`super::mimic`), which depends on
//! only the multi-dof and damping switches, is out of line the same way.

use super::inertias::{multi_inward, MultiInward};
use super::Block;
use crate::chain::{LaneScratch, MultiScratch};
use crate::joint::multi;
use crate::spatial::fma::{Fused, MulAdd, Separate};
use crate::spatial::{ArticulatedInertia, Force, Lane, Motion};

/// A pass instance's multiply-add and instruction set.
pub(crate) trait Isa: MulAdd {
    /// A spherical (`N = 3`) or free (`N = 6`) link's inward step: its `D` inverted and
    /// what the parent receives (see `inertias::multi_inward`).
    fn multi_inward<L: Lane, const N: usize, const TAU: bool, const DAMP: bool>(
        args: MultiInward<'_, L>,
    ) -> (ArticulatedInertia<L>, Force<L>);

    /// A spherical or free link's outward step: `q̈ = D⁻¹·(u − Uᵀ·a')` and
    /// `a = a' + S·q̈` (see [`multi::accelerate`]; `DAMP`: `D` has a damping term).
    fn multi_outward<L: Lane, const N: usize, const DAMP: bool>(
        a: Motion<L>,
        ia: &ArticulatedInertia<L>,
        factor: &MultiScratch<L>,
    ) -> ([L; 6], Motion<L>);

    /// The mimic couplings' correction of a block's `q̈` (see `super::mimic::run`).
    fn mimic<L: Lane, const MULTI: bool, const DAMP: bool>(
        blk: &Block<'_, L>,
        y: &mut [f64],
        scratch: &mut LaneScratch<L>,
        qdd: &mut [f64],
    );
}

/// `multi::accelerate` with the joint's `U` columns read from `Iᴬ`.
#[inline(always)]
fn outward<L: Lane, const N: usize, const DAMP: bool>(
    a: Motion<L>,
    ia: &ArticulatedInertia<L>,
    factor: &MultiScratch<L>,
) -> ([L; 6], Motion<L>) {
    multi::accelerate::<L, N>(!DAMP, a, &multi::u_cols::<L, N>(ia), factor)
}

/// Declares an instruction-set marker: its multiply-add, and its out-of-line parts
/// compiled with `$features` (none: the baseline target).
macro_rules! isa {
    ($(#[$doc:meta])* $name:ident, $mul_add:ty, $inward:ident, $outward:ident, $mimic:ident $(, $features:literal)?) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug)]
        pub(crate) struct $name;

        impl MulAdd for $name {
            #[inline(always)]
            fn mul_add<L: Lane>(a: L, b: L, c: L) -> L {
                <$mul_add>::mul_add(a, b, c)
            }
        }

        $(#[target_feature(enable = $features)])?
        #[inline(never)]
        fn $inward<L: Lane, const N: usize, const TAU: bool, const DAMP: bool>(
            args: MultiInward<'_, L>,
        ) -> (ArticulatedInertia<L>, Force<L>) {
            multi_inward::<$name, L, N, TAU, DAMP>(args)
        }

        $(#[target_feature(enable = $features)])?
        #[inline(never)]
        fn $outward<L: Lane, const N: usize, const DAMP: bool>(
            a: Motion<L>,
            ia: &ArticulatedInertia<L>,
            factor: &MultiScratch<L>,
        ) -> ([L; 6], Motion<L>) {
            outward::<L, N, DAMP>(a, ia, factor)
        }

        $(#[target_feature(enable = $features)])?
        #[inline(never)]
        fn $mimic<L: Lane, const MULTI: bool, const DAMP: bool>(
            blk: &Block<'_, L>,
            y: &mut [f64],
            scratch: &mut LaneScratch<L>,
            qdd: &mut [f64],
        ) {
            super::mimic::run::<$name, L, MULTI, DAMP>(blk, y, scratch, qdd)
        }

        impl Isa for $name {
            #[inline(always)]
            fn multi_inward<L: Lane, const N: usize, const TAU: bool, const DAMP: bool>(
                args: MultiInward<'_, L>,
            ) -> (ArticulatedInertia<L>, Force<L>) {
                // SAFETY (for the targets with features): this marker is named only
                // in code that runs on CPUs with those features (module doc).
                #[allow(unused_unsafe)]
                unsafe {
                    $inward::<L, N, TAU, DAMP>(args)
                }
            }

            #[inline(always)]
            fn multi_outward<L: Lane, const N: usize, const DAMP: bool>(
                a: Motion<L>,
                ia: &ArticulatedInertia<L>,
                factor: &MultiScratch<L>,
            ) -> ([L; 6], Motion<L>) {
                // SAFETY: as above.
                #[allow(unused_unsafe)]
                unsafe {
                    $outward::<L, N, DAMP>(a, ia, factor)
                }
            }

            #[inline(always)]
            fn mimic<L: Lane, const MULTI: bool, const DAMP: bool>(
                blk: &Block<'_, L>,
                y: &mut [f64],
                scratch: &mut LaneScratch<L>,
                qdd: &mut [f64],
            ) {
                // SAFETY: as above.
                #[allow(unused_unsafe)]
                unsafe {
                    $mimic::<L, MULTI, DAMP>(blk, y, scratch, qdd)
                }
            }
        }
    };
}

isa!(
    /// The baseline target, with separate multiplies and adds (`Simd::Baseline`).
    Baseline, Separate, inward_baseline, outward_baseline, mimic_baseline
);

#[cfg(target_arch = "x86_64")]
isa!(
    /// AVX2 with fused multiply-adds: four lanes, and the single members
    /// (`Simd::Avx2`, `Simd::Scalar`).
    Avx2, Fused, inward_avx2, outward_avx2, mimic_avx2, "avx2,fma"
);

#[cfg(target_arch = "x86_64")]
isa!(
    /// AVX-512: eight lanes (`Simd::Avx512`).
    Avx512, Fused, inward_avx512, outward_avx512, mimic_avx512, "avx512f,avx2,fma"
);

#[cfg(test)]
isa!(
    /// Fused multiply-adds on the baseline target, for every lane width: the tests'
    /// portable run of the fused arithmetic on any CPU.
    Portable, Fused, inward_portable, outward_portable, mimic_portable
);
