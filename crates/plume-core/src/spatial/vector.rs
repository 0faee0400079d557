//! Motion and force vectors.

use super::fma::{axpy, cross, cross_add, MulAdd, Separate};
use super::{Lane, V3};
use std::ops::{Add, AddAssign, Mul, Neg, Sub};

/// A spatial motion vector `[ω; v]`: angular velocity (or acceleration) first, then the
/// linear velocity of the point at the frame origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion<L = f64> {
    /// Angular part ω.
    pub ang: V3<L>,
    /// Linear part v (of the body-fixed point at the frame origin).
    pub lin: V3<L>,
}

/// A spatial force vector `[n; f]`: moment about the frame origin first, then force.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force<L = f64> {
    /// Moment n about the frame origin.
    pub ang: V3<L>,
    /// Force f.
    pub lin: V3<L>,
}

impl<L: Lane> Motion<L> {
    /// Each lane the same `f64` motion `m`.
    #[inline(always)]
    pub fn splat(m: Motion) -> Self {
        Self::new(V3::splat_vec(m.ang), V3::splat_vec(m.lin))
    }

    /// Motion cross product `self ×m m` (the derivative of `m` moving with velocity `self`).
    /// Always inlined: the passes call it for multi-dof joints, and an out-of-line
    /// copy would be built for the baseline target whatever lanes it is given.
    #[inline(always)]
    pub fn cross_motion(self, m: Motion<L>) -> Motion<L> {
        Motion {
            ang: self.ang.cross(m.ang),
            lin: self.ang.cross(m.lin) + self.lin.cross(m.ang),
        }
    }

    /// Force cross product `self ×* f`.
    #[inline]
    pub fn cross_force(self, f: Force<L>) -> Force<L> {
        self.cross_force_m::<Separate>(f)
    }

    /// [`Self::cross_force`] with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn cross_force_m<M: MulAdd>(self, f: Force<L>) -> Force<L> {
        Force {
            ang: cross_add::<M, L>(self.ang, f.ang, cross::<M, L>(self.lin, f.lin)),
            lin: cross::<M, L>(self.ang, f.lin),
        }
    }

    /// The power pairing `self · f` of a motion and a force, unfused.
    #[inline(always)]
    pub fn dot(self, f: Force<L>) -> L {
        self.ang.dot(f.ang) + self.lin.dot(f.lin)
    }
}

impl Motion {
    /// The zero motion.
    pub const ZERO: Self = Self {
        ang: V3 {
            x: 0.0,
            y: 0.0,
            z: 0.0,
        },
        lin: V3 {
            x: 0.0,
            y: 0.0,
            z: 0.0,
        },
    };

    /// True if every component is finite.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.ang.is_finite() && self.lin.is_finite()
    }
}

impl<L: Lane> Force<L> {
    /// `self + s·f` with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn axpy_m<M: MulAdd>(self, f: Force<L>, s: L) -> Force<L> {
        Force {
            ang: axpy::<M, L>(f.ang, s, self.ang),
            lin: axpy::<M, L>(f.lin, s, self.lin),
        }
    }
}

macro_rules! vector_ops {
    ($t:ident) => {
        impl<L: Lane> $t<L> {
            /// From its angular and linear parts.
            #[inline(always)]
            pub fn new(ang: V3<L>, lin: V3<L>) -> Self {
                Self { ang, lin }
            }

            /// All zero.
            #[inline(always)]
            pub fn zero() -> Self {
                Self::new(V3::zero(), V3::zero())
            }
        }
        impl<L: Lane> Add for $t<L> {
            type Output = Self;
            #[inline(always)]
            fn add(self, o: Self) -> Self {
                Self {
                    ang: self.ang + o.ang,
                    lin: self.lin + o.lin,
                }
            }
        }
        impl<L: Lane> Sub for $t<L> {
            type Output = Self;
            #[inline(always)]
            fn sub(self, o: Self) -> Self {
                Self {
                    ang: self.ang - o.ang,
                    lin: self.lin - o.lin,
                }
            }
        }
        impl<L: Lane> AddAssign for $t<L> {
            #[inline(always)]
            fn add_assign(&mut self, o: Self) {
                self.ang += o.ang;
                self.lin += o.lin;
            }
        }
        impl<L: Lane> Neg for $t<L> {
            type Output = Self;
            #[inline(always)]
            fn neg(self) -> Self {
                Self {
                    ang: -self.ang,
                    lin: -self.lin,
                }
            }
        }
        impl<L: Lane> Mul<L> for $t<L> {
            type Output = Self;
            #[inline(always)]
            fn mul(self, s: L) -> Self {
                Self {
                    ang: self.ang * s,
                    lin: self.lin * s,
                }
            }
        }
    };
}
vector_ops!(Motion);
vector_ops!(Force);
