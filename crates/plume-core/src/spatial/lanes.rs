//! Four members at once: `f64` arithmetic across four lanes, for the passes that
//! step four same-topology articulations side by side (`aba::wide`).
//!
//! [`F4`] is four doubles with element-wise operators; compiled in the AVX2 + FMA
//! build of the passes, each operator is one 256-bit instruction. Every operation
//! here is the lane-wise twin of one in the scalar spatial algebra, with the same
//! operands in the same order and fused exactly where the scalar `Fused` kernels
//! fuse, so each lane's result is bit for bit what the scalar passes give that
//! member (`aba::wide`'s tests check this).

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

/// Whether this CPU runs the AVX2 + FMA build of the passes, the only one that uses
/// four lanes (without 256-bit registers, four lanes would only cost more).
#[inline]
pub(crate) fn accelerated() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Four lanes of `f64`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub(crate) struct F4(pub [f64; 4]);

impl F4 {
    /// All four lanes `x`.
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        Self([x; 4])
    }

    /// Lanes `at..at + 4` of `values`.
    #[inline(always)]
    pub fn load(values: &[f64], at: usize) -> Self {
        let v: &[f64; 4] = values[at..at + 4].try_into().expect("four lanes");
        Self(*v)
    }

    /// Write the lanes to `values[at..at + 4]`.
    #[inline(always)]
    pub fn store(self, values: &mut [f64], at: usize) {
        values[at..at + 4].copy_from_slice(&self.0);
    }

    /// `self·b + c` with one rounding per lane.
    #[inline(always)]
    pub fn mul_add(self, b: F4, c: F4) -> F4 {
        let mut out = [0.0; 4];
        for (o, ((x, y), z)) in out.iter_mut().zip(self.0.iter().zip(b.0).zip(c.0)) {
            *o = x.mul_add(y, z);
        }
        F4(out)
    }

    /// Lane by lane `f`.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> F4 {
        F4(self.0.map(f))
    }
}

macro_rules! lane_op {
    ($trait:ident, $fn:ident, $op:tt) => {
        impl $trait for F4 {
            type Output = F4;
            #[inline(always)]
            fn $fn(self, o: F4) -> F4 {
                let mut out = [0.0; 4];
                for (r, (a, b)) in out.iter_mut().zip(self.0.iter().zip(o.0)) {
                    *r = a $op b;
                }
                F4(out)
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        self.map(|x| -x)
    }
}

impl AddAssign for F4 {
    #[inline(always)]
    fn add_assign(&mut self, o: F4) {
        *self = *self + o;
    }
}

/// `a·b + c` fused, lane-wise (the scalar `Fused::mul_add`).
#[inline(always)]
pub(crate) fn fma(a: F4, b: F4, c: F4) -> F4 {
    a.mul_add(b, c)
}

/// A 3-vector of lanes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct V3 {
    pub x: F4,
    pub y: F4,
    pub z: F4,
}

impl V3 {
    /// All zero.
    pub const ZERO: Self = Self {
        x: F4([0.0; 4]),
        y: F4([0.0; 4]),
        z: F4([0.0; 4]),
    };

    #[inline(always)]
    pub fn new(x: F4, y: F4, z: F4) -> Self {
        Self { x, y, z }
    }

    /// Each component times `s`.
    #[inline(always)]
    pub fn scale(self, s: F4) -> Self {
        Self::new(self.x * s, self.y * s, self.z * s)
    }

    /// `(x·x' + y·y') + z·z'`, unfused (glam's `dot`).
    #[inline(always)]
    pub fn dot(self, o: V3) -> F4 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// Fused `dot` (the scalar `fma::dot`).
    #[inline(always)]
    pub fn dot_f(self, o: V3) -> F4 {
        fma(self.z, o.z, fma(self.y, o.y, self.x * o.x))
    }

    /// Fused `cross` (the scalar `fma::cross`).
    #[inline(always)]
    pub fn cross_f(self, o: V3) -> V3 {
        V3::new(
            fma(self.y, o.z, -(self.z * o.y)),
            fma(self.z, o.x, -(self.x * o.z)),
            fma(self.x, o.y, -(self.y * o.x)),
        )
    }

    /// Fused `self × o + t` (the scalar `fma::cross_add`).
    #[inline(always)]
    pub fn cross_add_f(self, o: V3, t: V3) -> V3 {
        V3::new(
            fma(self.y, o.z, fma(-self.z, o.y, t.x)),
            fma(self.z, o.x, fma(-self.x, o.z, t.y)),
            fma(self.x, o.y, fma(-self.y, o.x, t.z)),
        )
    }

    /// Fused `self·s + y` (the scalar `fma::axpy`).
    #[inline(always)]
    pub fn axpy_f(self, s: F4, y: V3) -> V3 {
        V3::new(
            fma(self.x, s, y.x),
            fma(self.y, s, y.y),
            fma(self.z, s, y.z),
        )
    }
}

impl Add for V3 {
    type Output = V3;
    #[inline(always)]
    fn add(self, o: V3) -> V3 {
        V3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl Sub for V3 {
    type Output = V3;
    #[inline(always)]
    fn sub(self, o: V3) -> V3 {
        V3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl Neg for V3 {
    type Output = V3;
    #[inline(always)]
    fn neg(self) -> V3 {
        V3::new(-self.x, -self.y, -self.z)
    }
}

/// A 3×3 matrix of lanes by columns (as glam's `DMat3`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct M3 {
    pub x_axis: V3,
    pub y_axis: V3,
    pub z_axis: V3,
}

impl M3 {
    /// Fused `E·v = (c0 v.x + c1 v.y) + c2 v.z` (the scalar `fma::mat_vec`).
    #[inline(always)]
    pub fn mul_vec_f(&self, v: V3) -> V3 {
        self.z_axis
            .axpy_f(v.z, self.y_axis.axpy_f(v.y, self.x_axis.scale(v.x)))
    }

    /// Fused `Eᵀ·v`: the dot products of the columns with `v`.
    #[inline(always)]
    pub fn mul_t_vec_f(&self, v: V3) -> V3 {
        V3::new(
            self.x_axis.dot_f(v),
            self.y_axis.dot_f(v),
            self.z_axis.dot_f(v),
        )
    }
}

/// A symmetric 3×3 matrix of lanes (as [`super::Sym3`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct S3 {
    pub xx: F4,
    pub yy: F4,
    pub zz: F4,
    pub xy: F4,
    pub xz: F4,
    pub yz: F4,
}

impl S3 {
    #[inline(always)]
    pub fn col_x(&self) -> V3 {
        V3::new(self.xx, self.xy, self.xz)
    }

    #[inline(always)]
    pub fn col_y(&self) -> V3 {
        V3::new(self.xy, self.yy, self.yz)
    }

    #[inline(always)]
    pub fn col_z(&self) -> V3 {
        V3::new(self.xz, self.yz, self.zz)
    }

    /// Fused `S·v` (`Sym3::mul_vec_m::<Fused>`).
    #[inline(always)]
    pub fn mul_vec_f(&self, v: V3) -> V3 {
        let (c0, c1, c2) = (self.col_x(), self.col_y(), self.col_z());
        c2.axpy_f(v.z, c1.axpy_f(v.y, c0.scale(v.x)))
    }

    /// Fused `Eᵀ·S·E` (`Sym3::rotate_t_m::<Fused>`).
    #[inline(always)]
    pub fn rotate_t_f(&self, e: &M3) -> S3 {
        let t0 = self.mul_vec_f(e.x_axis);
        let t1 = self.mul_vec_f(e.y_axis);
        let t2 = self.mul_vec_f(e.z_axis);
        S3 {
            xx: e.x_axis.dot_f(t0),
            yy: e.y_axis.dot_f(t1),
            zz: e.z_axis.dot_f(t2),
            xy: e.x_axis.dot_f(t1),
            xz: e.x_axis.dot_f(t2),
            yz: e.y_axis.dot_f(t2),
        }
    }

    /// Fused `Rz·S·Rzᵀ` (`Sym3::rotate_rz_m::<Fused>`).
    #[inline(always)]
    pub fn rotate_rz_f(&self, c: F4, s: F4) -> S3 {
        let (cc, ss, cs) = (c * c, s * s, c * s);
        let cs2 = F4::splat(2.0) * cs;
        S3 {
            xx: fma(ss, self.yy, fma(-cs2, self.xy, cc * self.xx)),
            yy: fma(cc, self.yy, fma(cs2, self.xy, ss * self.xx)),
            zz: self.zz,
            xy: fma(cc - ss, self.xy, cs * (self.xx - self.yy)),
            xz: fma(c, self.xz, -(s * self.yz)),
            yz: fma(s, self.xz, c * self.yz),
        }
    }
}

impl Add for S3 {
    type Output = S3;
    #[inline(always)]
    fn add(self, o: S3) -> S3 {
        S3 {
            xx: self.xx + o.xx,
            yy: self.yy + o.yy,
            zz: self.zz + o.zz,
            xy: self.xy + o.xy,
            xz: self.xz + o.xz,
            yz: self.yz + o.yz,
        }
    }
}

/// A spatial vector of lanes, angular part first: a motion or a force (the passes
/// keep the two apart by name).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Sv {
    pub ang: V3,
    pub lin: V3,
}

impl Sv {
    /// All zero.
    pub const ZERO: Self = Self {
        ang: V3::ZERO,
        lin: V3::ZERO,
    };
}

impl Add for Sv {
    type Output = Sv;
    #[inline(always)]
    fn add(self, o: Sv) -> Sv {
        Sv {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
}

/// A symmetric 6×6 inertia of lanes (as [`super::ArticulatedInertia`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Ia {
    pub a: S3,
    pub b: M3,
    pub c: S3,
}

impl Ia {
    /// `self += o`.
    #[inline(always)]
    pub fn add_assign(&mut self, o: &Ia) {
        self.a = self.a + o.a;
        self.b = M3 {
            x_axis: self.b.x_axis + o.b.x_axis,
            y_axis: self.b.y_axis + o.b.y_axis,
            z_axis: self.b.z_axis + o.b.z_axis,
        };
        self.c = self.c + o.c;
    }
}
