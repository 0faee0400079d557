//! The lane types every kernel is written over: one `f64`, or four or eight of them
//! side by side.
//!
//! Why: articulations of the same topology run through the passes together, one per
//! lane, so a group of eight double pendulums costs about what one does. The spatial
//! types ([`super::V3`], [`super::Motion`], [`super::ArticulatedInertia`], …) are
//! generic over a [`Lane`], and the passes are written once for all of them.
//!
//! [`F4`] and [`F8`] are plain arrays with element-wise operators. Compiled in a
//! function built with AVX2 (AVX-512), LLVM turns each operator into one 256-bit
//! (512-bit) instruction; anywhere else they are correct, only slower. Every operator
//! is the IEEE operation lane by lane, and [`Lane::fma`] is `f64::mul_add` lane by
//! lane, so a lane computes exactly what the `f64` instance of the same kernel
//! computes: the tests rely on it to prove lanes = scalar bit for bit on any CPU.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// A number type the kernels compute with: `f64` or `WIDTH` of them in lanes.
pub trait Lane:
    Copy
    + Default
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + Send
    + Sync
    + 'static
{
    /// How many `f64` lanes.
    const WIDTH: usize;

    /// Every lane `x`.
    fn splat(x: f64) -> Self;

    /// `self·b + c`, one rounding per lane.
    fn fma(self, b: Self, c: Self) -> Self;

    /// Lanes from `values[at..at + WIDTH]`.
    fn load(values: &[f64], at: usize) -> Self;

    /// Write the lanes to `values[at..at + WIDTH]`.
    fn store(self, values: &mut [f64], at: usize);

    /// Lane `i`.
    fn lane(self, i: usize) -> f64;

    /// Lane `i` is `f(i)`.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;

    /// Lane by lane, `f` on the bit patterns of `self`, `b` and `c` (integer work on
    /// the same registers, for exact selections without branches).
    fn zip_bits(self, b: Self, c: Self, f: impl Fn(u64, u64, u64) -> u64) -> Self;

    /// Whether `f` holds for some lane (every lane is tested, without branching).
    fn any(self, f: impl Fn(f64) -> bool) -> bool;
}

impl Lane for f64 {
    const WIDTH: usize = 1;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }

    #[inline(always)]
    fn fma(self, b: Self, c: Self) -> Self {
        self.mul_add(b, c)
    }

    #[inline(always)]
    fn load(values: &[f64], at: usize) -> Self {
        values[at]
    }

    #[inline(always)]
    fn store(self, values: &mut [f64], at: usize) {
        values[at] = self;
    }

    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }

    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }

    #[inline(always)]
    fn zip_bits(self, b: Self, c: Self, f: impl Fn(u64, u64, u64) -> u64) -> Self {
        f64::from_bits(f(self.to_bits(), b.to_bits(), c.to_bits()))
    }

    #[inline(always)]
    fn any(self, f: impl Fn(f64) -> bool) -> bool {
        f(self)
    }
}

/// `$name`: `$n` lanes of `f64`, aligned to their size. The array literals are
/// written out lane by lane (`[op(0), op(1), …]`): a `map` or `from_fn` in these
/// hot operators was seen not to inline.
macro_rules! lanes {
    ($(#[$doc:meta])* $name:ident, $n:literal, $align:literal, [$($i:literal),*]) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        #[repr(C, align($align))]
        pub struct $name(pub [f64; $n]);

        impl Lane for $name {
            const WIDTH: usize = $n;

            #[inline(always)]
            fn splat(x: f64) -> Self {
                Self([x; $n])
            }

            #[inline(always)]
            fn fma(self, b: Self, c: Self) -> Self {
                Self([$(self.0[$i].mul_add(b.0[$i], c.0[$i])),*])
            }

            #[inline(always)]
            fn load(values: &[f64], at: usize) -> Self {
                let v: &[f64; $n] = values[at..at + $n].try_into().expect("one lane each");
                Self(*v)
            }

            #[inline(always)]
            fn store(self, values: &mut [f64], at: usize) {
                values[at..at + $n].copy_from_slice(&self.0);
            }

            #[inline(always)]
            fn lane(self, i: usize) -> f64 {
                self.0[i]
            }

            #[inline(always)]
            fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
                Self([$(f($i)),*])
            }

            #[inline(always)]
            fn zip_bits(self, b: Self, c: Self, f: impl Fn(u64, u64, u64) -> u64) -> Self {
                Self([$(f64::from_bits(f(self.0[$i].to_bits(), b.0[$i].to_bits(), c.0[$i].to_bits()))),*])
            }

            #[inline(always)]
            fn any(self, f: impl Fn(f64) -> bool) -> bool {
                false $(| f(self.0[$i]))*
            }
        }

        lanes!(@op $name, Add, add, +, [$($i),*]);
        lanes!(@op $name, Sub, sub, -, [$($i),*]);
        lanes!(@op $name, Mul, mul, *, [$($i),*]);
        lanes!(@op $name, Div, div, /, [$($i),*]);

        impl Neg for $name {
            type Output = Self;
            #[inline(always)]
            fn neg(self) -> Self {
                Self([$(-self.0[$i]),*])
            }
        }

        impl AddAssign for $name {
            #[inline(always)]
            fn add_assign(&mut self, o: Self) {
                *self = *self + o;
            }
        }

        impl SubAssign for $name {
            #[inline(always)]
            fn sub_assign(&mut self, o: Self) {
                *self = *self - o;
            }
        }
    };
    (@op $name:ident, $trait:ident, $fn:ident, $op:tt, [$($i:literal),*]) => {
        impl $trait for $name {
            type Output = Self;
            #[inline(always)]
            fn $fn(self, o: Self) -> Self {
                Self([$(self.0[$i] $op o.0[$i]),*])
            }
        }
    };
}

lanes!(
    /// Four lanes of `f64`: one 256-bit register where the CPU has AVX2.
    F4, 4, 32, [0, 1, 2, 3]
);
lanes!(
    /// Eight lanes of `f64`: one 512-bit register where the CPU has AVX-512.
    F8, 8, 64, [0, 1, 2, 3, 4, 5, 6, 7]
);

#[cfg(test)]
mod tests {
    use super::*;

    /// Each lane of every operator is the `f64` operation on that lane, to the bit.
    fn lane_wise<L: Lane>() {
        let a = L::from_fn(|i| 0.1 + 1.37 * i as f64);
        let b = L::from_fn(|i| -2.0 / (3.0 + i as f64));
        let c = L::from_fn(|i| 1e-17 * (i as f64 - 2.5));
        let bits = |x: L, f: &dyn Fn(usize) -> f64| {
            for i in 0..L::WIDTH {
                assert_eq!(x.lane(i).to_bits(), f(i).to_bits(), "lane {i}");
            }
        };
        let (la, lb, lc) = (|i| a.lane(i), |i| b.lane(i), |i| c.lane(i));
        bits(a + b, &|i| la(i) + lb(i));
        bits(a - b, &|i| la(i) - lb(i));
        bits(a * b, &|i| la(i) * lb(i));
        bits(a / b, &|i| la(i) / lb(i));
        bits(-a, &|i| -la(i));
        bits(a.fma(b, c), &|i| la(i).mul_add(lb(i), lc(i)));
        bits(a.zip_bits(b, c, |x, y, z| x ^ (y & z)), &|i| {
            f64::from_bits(la(i).to_bits() ^ (lb(i).to_bits() & lc(i).to_bits()))
        });
        for lane in 0..L::WIDTH {
            let one = L::from_fn(|i| if i == lane { 1.0 } else { 0.0 });
            assert!(
                one.any(|x| x == 1.0) && !one.any(|x| x == 2.0),
                "lane {lane}"
            );
        }
        let mut values = vec![0.0; L::WIDTH + 3];
        a.store(&mut values, 2);
        assert_eq!(L::load(&values, 2), a);
        assert_eq!(L::splat(0.5).lane(L::WIDTH - 1), 0.5);
    }

    #[test]
    fn every_width_is_lane_wise_ieee() {
        lane_wise::<f64>();
        lane_wise::<F4>();
        lane_wise::<F8>();
    }
}
