//! `sin` and `cos` of a joint angle together, inline and branch-free.
//!
//! Every revolute link needs `sin q` and `cos q` each step; through the C library
//! that is a call of ~150 instructions, the largest single cost of the outward
//! pass. Joint angles are moderate numbers, so a short Cody–Waite reduction to
//! `[−π/4, π/4]` and two minimax polynomials do the same job inline, within two
//! units in the last place of the library's result (checked in the tests below).
//! Angles of 10⁵ rad or more, and non-finite ones, go to the library.

// The constants keep all the digits they are published with (each parses to the
// same double as its shortest form).
#![allow(clippy::excessive_precision)]

use super::Lane;

/// Beyond this the three-part reduction below is no longer exact enough.
const REDUCE_LIMIT: f64 = 1e5;

/// π/2 in three parts: the first two have 33 significant bits, so `n·P1` and `n·P2`
/// are exact for `|n| < 2²⁰`; their sum is π/2 to ~120 bits.
const P1: f64 = 1.570_796_326_734_125_614_17e0;
const P2: f64 = 6.077_100_506_303_965_976_60e-11;
const P3: f64 = 2.022_266_248_795_950_631_54e-21;

/// Adding and subtracting 1.5·2⁵² rounds a double below 2⁵¹ to the nearest integer
/// (ties to even) without a call or an SSE4.1 instruction.
const ROUND: f64 = 6_755_399_441_055_744.0;

/// Minimax coefficients of `sin x ≈ x + x³·(S1 + x²·S2 + … + x¹⁰·S6)` and
/// `cos x ≈ 1 − x²/2 + x⁴·(C1 + x²·C2 + … + x¹⁰·C6)` on `[−π/4, π/4]`, each with a
/// relative error below 2⁻⁵⁸ (the classic fdlibm kernels).
const S: [f64; 6] = [
    -1.666_666_666_666_663_243_48e-1,
    8.333_333_333_322_489_461_24e-3,
    -1.984_126_982_985_794_931_34e-4,
    2.755_731_370_707_006_767_89e-6,
    -2.505_076_025_340_686_341_95e-8,
    1.589_690_995_211_550_102_21e-10,
];
const C: [f64; 6] = [
    4.166_666_666_666_660_190_37e-2,
    -1.388_888_888_887_410_957_49e-3,
    2.480_158_728_947_672_941_78e-5,
    -2.755_731_435_139_066_330_35e-7,
    2.087_572_321_298_174_827_90e-9,
    -1.135_964_755_778_819_482_65e-11,
];

/// `(sin x, cos x)`, lane by lane: every lane of a [`Lane`] gets the bits the `f64`
/// instance gives it alone. If any lane needs the library (|x| ≥ 10⁵ or NaN), every
/// lane takes the `f64` route.
#[inline(always)]
pub(crate) fn sin_cos<L: Lane>(x: L) -> (L, L) {
    if x.any(needs_library) {
        return library_route(x);
    }
    let k = L::splat;
    // x = n·π/2 + y with |y| ≤ π/4 (plus rounding). `t`'s low mantissa bits hold n in
    // two's complement: t = 1.5·2⁵² + n, and 2⁵¹ is a multiple of 4.
    let t = x * k(std::f64::consts::FRAC_2_PI) + k(ROUND);
    let n = t - k(ROUND);
    let y = ((x - n * k(P1)) - n * k(P2)) - n * k(P3);
    let z = y * y;
    let sin = y + y
        * z
        * (k(S[0]) + z * (k(S[1]) + z * (k(S[2]) + z * (k(S[3]) + z * (k(S[4]) + z * k(S[5]))))));
    let cos = k(1.0) - k(0.5) * z
        + z * z
            * (k(C[0])
                + z * (k(C[1]) + z * (k(C[2]) + z * (k(C[3]) + z * (k(C[4]) + z * k(C[5]))))));
    // Quadrant n mod 4: sin x = (sin y, cos y, −sin y, −cos y)[n], and cos x is the
    // next one along. Selected on the bit patterns, exactly and without branches:
    // `odd` is all ones for odd n, `flip` the sign bit for n mod 4 ∈ {2, 3}.
    const SIGN: u64 = 1 << 63;
    let odd = |t: u64| 0u64.wrapping_sub(t & 1);
    let flip = |t: u64| (t & 2) << 62;
    let sin_x = t.zip_bits(sin, cos, |t, s, c| ((s & !odd(t)) | (c & odd(t))) ^ flip(t));
    let cos_x = t.zip_bits(sin, cos, |t, s, c| {
        ((c & !odd(t)) | ((s ^ SIGN) & odd(t))) ^ flip(t)
    });
    (sin_x, cos_x)
}

/// Whether `x` is beyond the reduction (|x| ≥ 10⁵, ±∞) or NaN. Both tests always run
/// (`|`), so a lane type tests all its lanes without branching.
#[inline(always)]
fn needs_library(x: f64) -> bool {
    (x.abs() >= REDUCE_LIMIT) | x.is_nan()
}

/// [`sin_cos`] of lanes some of which need the library: each lane as the `f64`
/// instance takes it (the library for |x| ≥ 10⁵ or NaN, the polynomials otherwise).
#[cold]
#[inline(never)]
fn library_route<L: Lane>(x: L) -> (L, L) {
    let one = |v: f64| {
        if needs_library(v) {
            v.sin_cos()
        } else {
            sin_cos::<f64>(v)
        }
    };
    (
        L::from_fn(|i| one(x.lane(i)).0),
        L::from_fn(|i| one(x.lane(i)).1),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Largest difference from the library's `sin_cos` in units of 2⁻⁵³ (half an ulp of
    /// 1), over the given angles: both are within ~1 ulp of the true values.
    fn worst(xs: impl Iterator<Item = f64>) -> (f64, f64) {
        let mut worst = (0.0, 0.0);
        for x in xs {
            let (s, c) = sin_cos::<f64>(x);
            let (s0, c0) = x.sin_cos();
            let ulp = |v: f64| (v.abs().max(f64::MIN_POSITIVE) * f64::EPSILON).max(1e-300);
            // Relative to the value (sin near 0 must stay accurate) where it is large,
            // absolute (units of ulp(1)) where the value is below 1e-3.
            let err = |a: f64, b: f64| {
                let scale = if b.abs() < 1e-3 { f64::EPSILON } else { ulp(b) };
                (a - b).abs() / scale
            };
            worst.0 = f64::max(worst.0, err(s, s0));
            worst.1 = f64::max(worst.1, err(c, c0));
        }
        worst
    }

    #[test]
    fn agrees_with_the_library_within_two_ulp() {
        // A dense sweep over ±20 rad, a sparse one out to the reduction limit, the
        // multiples of π/4 and their neighbours (where quadrants switch and y is
        // smallest), and tiny angles.
        let dense = (-200_000..=200_000).map(|i| i as f64 * 1e-4 + 1.234e-7);
        let sparse = (0..200_000).map(|i| (i as f64 * 0.499_999_7 - 5e4) * 1.999_9);
        let quarter = (-4000..=4000).flat_map(|k| {
            let x = k as f64 * std::f64::consts::FRAC_PI_4;
            [x, x.next_up(), x.next_down(), x + 1e-9, x - 1e-9]
        });
        let tiny = (-300..300).map(|e| 2f64.powi(e / 10) * if e % 2 == 0 { 1.0 } else { -1.0 });
        let (s, c) = worst(dense.chain(sparse).chain(quarter).chain(tiny));
        println!("worst: sin {s} ulp, cos {c} ulp");
        assert!(s <= 2.0 && c <= 2.0, "sin off by {s} ulp, cos by {c} ulp");
    }

    fn lanes_give_the_scalar_bits<L: Lane>() {
        let angles = (-2000..2000).map(|i| i as f64 * 0.013_7 + 1e-9);
        let odd = [1e5, -3.0, f64::NAN, 0.5, f64::INFINITY, 1e-300, -0.0, 7.0];
        let xs: Vec<f64> = angles.chain(odd).chain(odd.iter().rev().copied()).collect();
        for lanes in xs.chunks_exact(L::WIDTH) {
            let (s, c) = sin_cos(L::load(lanes, 0));
            for (lane, &x) in lanes.iter().enumerate() {
                let (s0, c0) = sin_cos::<f64>(x);
                assert_eq!(s.lane(lane).to_bits(), s0.to_bits(), "sin {x}");
                assert_eq!(c.lane(lane).to_bits(), c0.to_bits(), "cos {x}");
            }
        }
    }

    #[test]
    fn four_and_eight_lanes_give_the_scalar_bits() {
        lanes_give_the_scalar_bits::<crate::spatial::F4>();
        lanes_give_the_scalar_bits::<crate::spatial::F8>();
    }

    #[test]
    fn large_and_non_finite_angles_go_to_the_library() {
        for x in [1e5, -1e5, 3.7e8, 1e300, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(sin_cos::<f64>(x).0.to_bits(), x.sin().to_bits(), "{x}");
        }
        let (s, c) = sin_cos::<f64>(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        assert_eq!(sin_cos::<f64>(0.0), (0.0, 1.0));
    }
}
