//! How the hot loops multiply and add.
//!
//! Rust evaluates `a·b + c` as written: a multiply, a rounding, an add, a rounding.
//! Where the CPU has fused multiply-add, one instruction does both with a single
//! rounding. The passes are compiled once for each [`MulAdd`] (see `aba::run`): with
//! [`Fused`] in the build that runs on FMA hardware, with [`Separate`] in the
//! baseline build, where `f64::mul_add` would be a slow library call. The two agree
//! to rounding; everything outside the passes uses [`Separate`], which evaluates
//! exactly as the plain expressions did.

use glam::DVec3;

/// `a·b + c`, fused or not.
pub(crate) trait MulAdd: Copy {
    /// `a·b + c`.
    fn mul_add(a: f64, b: f64, c: f64) -> f64;
}

/// Multiply, round, add, round.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Separate;

/// One fused multiply-add, one rounding.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Fused;

impl MulAdd for Separate {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}

impl MulAdd for Fused {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}

/// `a·b` as `(a.x b.x + a.y b.y) + a.z b.z`.
#[inline(always)]
pub(crate) fn dot<M: MulAdd>(a: DVec3, b: DVec3) -> f64 {
    M::mul_add(a.z, b.z, M::mul_add(a.y, b.y, a.x * b.x))
}

/// `a × b`.
#[inline(always)]
pub(crate) fn cross<M: MulAdd>(a: DVec3, b: DVec3) -> DVec3 {
    DVec3::new(
        M::mul_add(a.y, b.z, -(a.z * b.y)),
        M::mul_add(a.z, b.x, -(a.x * b.z)),
        M::mul_add(a.x, b.y, -(a.y * b.x)),
    )
}

/// `a × b + t`, each component two multiply-adds on `t`.
#[inline(always)]
pub(crate) fn cross_add<M: MulAdd>(a: DVec3, b: DVec3, t: DVec3) -> DVec3 {
    DVec3::new(
        M::mul_add(a.y, b.z, M::mul_add(-a.z, b.y, t.x)),
        M::mul_add(a.z, b.x, M::mul_add(-a.x, b.z, t.y)),
        M::mul_add(a.x, b.y, M::mul_add(-a.y, b.x, t.z)),
    )
}

/// `x·s + y`.
#[inline(always)]
pub(crate) fn axpy<M: MulAdd>(x: DVec3, s: f64, y: DVec3) -> DVec3 {
    DVec3::new(
        M::mul_add(x.x, s, y.x),
        M::mul_add(x.y, s, y.y),
        M::mul_add(x.z, s, y.z),
    )
}

/// `E·v` for `E` with columns `c0, c1, c2`: `(c0 v.x + c1 v.y) + c2 v.z`.
#[inline(always)]
pub(crate) fn mat_vec<M: MulAdd>(c0: DVec3, c1: DVec3, c2: DVec3, v: DVec3) -> DVec3 {
    axpy::<M>(c2, v.z, axpy::<M>(c1, v.y, c0 * v.x))
}
