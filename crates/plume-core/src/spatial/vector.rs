//! Motion and force vectors.

use super::fma::{axpy, cross, cross_add, MulAdd};
use glam::DVec3;
use std::ops::{Add, AddAssign, Mul, Neg, Sub};

/// A spatial motion vector `[ω; v]`: angular velocity (or acceleration) first, then the
/// linear velocity of the point at the frame origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// Angular part ω.
    pub ang: DVec3,
    /// Linear part v (of the body-fixed point at the frame origin).
    pub lin: DVec3,
}

/// A spatial force vector `[n; f]`: moment about the frame origin first, then force.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    /// Moment n about the frame origin.
    pub ang: DVec3,
    /// Force f.
    pub lin: DVec3,
}

impl Motion {
    /// The zero motion.
    pub const ZERO: Self = Self {
        ang: DVec3::ZERO,
        lin: DVec3::ZERO,
    };

    /// A motion from its angular and linear parts.
    #[inline]
    pub const fn new(ang: DVec3, lin: DVec3) -> Self {
        Self { ang, lin }
    }

    /// Motion cross product `self ×m m` (the derivative of `m` moving with velocity `self`).
    #[inline]
    pub fn cross_motion(self, m: Motion) -> Motion {
        Motion {
            ang: self.ang.cross(m.ang),
            lin: self.ang.cross(m.lin) + self.lin.cross(m.ang),
        }
    }

    /// Force cross product `self ×* f`.
    #[inline]
    pub fn cross_force(self, f: Force) -> Force {
        Force {
            ang: self.ang.cross(f.ang) + self.lin.cross(f.lin),
            lin: self.ang.cross(f.lin),
        }
    }

    /// [`Self::cross_force`] with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn cross_force_m<M: MulAdd>(self, f: Force) -> Force {
        Force {
            ang: cross_add::<M>(self.ang, f.ang, cross::<M>(self.lin, f.lin)),
            lin: cross::<M>(self.ang, f.lin),
        }
    }

    /// The power pairing `self · f` of a motion and a force.
    #[inline]
    pub fn dot(self, f: Force) -> f64 {
        self.ang.dot(f.ang) + self.lin.dot(f.lin)
    }

    /// True if every component is finite.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.ang.is_finite() && self.lin.is_finite()
    }
}

impl Force {
    /// The zero force.
    pub const ZERO: Self = Self {
        ang: DVec3::ZERO,
        lin: DVec3::ZERO,
    };

    /// `self + s·f` with the multiply-adds of `M`.
    #[inline(always)]
    pub(crate) fn axpy_m<M: MulAdd>(self, f: Force, s: f64) -> Force {
        Force {
            ang: axpy::<M>(f.ang, s, self.ang),
            lin: axpy::<M>(f.lin, s, self.lin),
        }
    }

    /// A force from its moment and linear parts.
    #[inline]
    pub const fn new(ang: DVec3, lin: DVec3) -> Self {
        Self { ang, lin }
    }
}

macro_rules! vector_ops {
    ($t:ty) => {
        impl Add for $t {
            type Output = $t;
            #[inline]
            fn add(self, o: $t) -> $t {
                Self {
                    ang: self.ang + o.ang,
                    lin: self.lin + o.lin,
                }
            }
        }
        impl Sub for $t {
            type Output = $t;
            #[inline]
            fn sub(self, o: $t) -> $t {
                Self {
                    ang: self.ang - o.ang,
                    lin: self.lin - o.lin,
                }
            }
        }
        impl AddAssign for $t {
            #[inline]
            fn add_assign(&mut self, o: $t) {
                self.ang += o.ang;
                self.lin += o.lin;
            }
        }
        impl Neg for $t {
            type Output = $t;
            #[inline]
            fn neg(self) -> $t {
                Self {
                    ang: -self.ang,
                    lin: -self.lin,
                }
            }
        }
        impl Mul<f64> for $t {
            type Output = $t;
            #[inline]
            fn mul(self, s: f64) -> $t {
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
