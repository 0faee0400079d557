//! 3-vectors and 3×3 matrices over a [`Lane`]: the blocks of every spatial type.
//!
//! They do what glam's `DVec3` and `DMat3` do, in the same order of operations, for
//! any lane type; glam stays at the public boundary (`From` both ways for `f64`).

use super::fma::{self, Separate};
use super::Lane;
use glam::{DMat3, DVec3};
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// A 3-vector of lanes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V3<L = f64> {
    /// x component.
    pub x: L,
    /// y component.
    pub y: L,
    /// z component.
    pub z: L,
}

impl<L: Lane> V3<L> {
    /// From its components.
    #[inline(always)]
    pub fn new(x: L, y: L, z: L) -> Self {
        Self { x, y, z }
    }

    /// All zero.
    #[inline(always)]
    pub fn zero() -> Self {
        Self::splat(0.0)
    }

    /// Every component `s`.
    #[inline(always)]
    pub fn splat(s: f64) -> Self {
        let s = L::splat(s);
        Self::new(s, s, s)
    }

    /// Each lane the same `f64` vector `v`.
    #[inline(always)]
    pub fn splat_vec(v: V3<f64>) -> Self {
        Self::new(L::splat(v.x), L::splat(v.y), L::splat(v.z))
    }

    /// `(x·x' + y·y') + z·z'`, unfused (glam's `dot`, to the bit).
    #[inline(always)]
    pub fn dot(self, o: Self) -> L {
        fma::dot::<Separate, L>(self, o)
    }

    /// The cross product `self × o`, unfused (glam's `cross`, to the bit).
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        fma::cross::<Separate, L>(self, o)
    }

    /// Component `i` (0, 1, 2).
    #[inline(always)]
    pub fn at(self, i: usize) -> L {
        match i {
            0 => self.x,
            1 => self.y,
            _ => self.z,
        }
    }
}

impl V3<f64> {
    /// True if every component is finite.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
}

impl From<DVec3> for V3 {
    #[inline(always)]
    fn from(v: DVec3) -> Self {
        Self::new(v.x, v.y, v.z)
    }
}

impl From<V3> for DVec3 {
    #[inline(always)]
    fn from(v: V3) -> Self {
        DVec3::new(v.x, v.y, v.z)
    }
}

impl<L: Lane> Add for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl<L: Lane> Sub for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl<L: Lane> Neg for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self::new(-self.x, -self.y, -self.z)
    }
}

impl<L: Lane> Mul<L> for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: L) -> Self {
        Self::new(self.x * s, self.y * s, self.z * s)
    }
}

impl<L: Lane> AddAssign for V3<L> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl<L: Lane> SubAssign for V3<L> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

/// A 3×3 matrix of lanes, by columns (as glam's `DMat3`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct M3<L = f64> {
    /// Column 0.
    pub x_axis: V3<L>,
    /// Column 1.
    pub y_axis: V3<L>,
    /// Column 2.
    pub z_axis: V3<L>,
}

impl<L: Lane> M3<L> {
    /// From its columns.
    #[inline(always)]
    pub fn from_cols(x_axis: V3<L>, y_axis: V3<L>, z_axis: V3<L>) -> Self {
        Self {
            x_axis,
            y_axis,
            z_axis,
        }
    }

    /// The identity.
    #[inline(always)]
    pub fn identity() -> Self {
        let (o, l) = (L::splat(0.0), L::splat(1.0));
        Self::from_cols(V3::new(l, o, o), V3::new(o, l, o), V3::new(o, o, l))
    }

    /// Row `i` as a vector.
    #[inline(always)]
    pub fn row(&self, i: usize) -> V3<L> {
        V3::new(self.x_axis.at(i), self.y_axis.at(i), self.z_axis.at(i))
    }

    /// The transpose.
    #[inline(always)]
    pub fn transpose(&self) -> Self {
        Self::from_cols(self.row(0), self.row(1), self.row(2))
    }

    /// `M·v = (c₀ v.x + c₁ v.y) + c₂ v.z`, unfused (glam's, to the bit).
    #[inline(always)]
    pub fn mul_vec(&self, v: V3<L>) -> V3<L> {
        fma::mat_vec::<Separate, L>(self.x_axis, self.y_axis, self.z_axis, v)
    }

    /// The product `self·o`, column by column.
    #[inline(always)]
    pub fn mul_mat(&self, o: &Self) -> Self {
        Self::from_cols(
            self.mul_vec(o.x_axis),
            self.mul_vec(o.y_axis),
            self.mul_vec(o.z_axis),
        )
    }
}

impl From<DMat3> for M3 {
    #[inline(always)]
    fn from(m: DMat3) -> Self {
        Self::from_cols(m.x_axis.into(), m.y_axis.into(), m.z_axis.into())
    }
}

impl From<M3> for DMat3 {
    #[inline(always)]
    fn from(m: M3) -> Self {
        DMat3::from_cols(m.x_axis.into(), m.y_axis.into(), m.z_axis.into())
    }
}

impl<L: Lane> Add for M3<L> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::from_cols(
            self.x_axis + o.x_axis,
            self.y_axis + o.y_axis,
            self.z_axis + o.z_axis,
        )
    }
}

impl<L: Lane> Sub for M3<L> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self::from_cols(
            self.x_axis - o.x_axis,
            self.y_axis - o.y_axis,
            self.z_axis - o.z_axis,
        )
    }
}
