//! How the hot loops multiply and add.
//!
//! Rust evaluates `a·b + c` as written: a multiply, a rounding, an add, a rounding.
//! Where the CPU has fused multiply-add, one instruction does both with a single
//! rounding. The passes are compiled once for each [`MulAdd`] (see `aba::run`): with
//! [`Fused`] in the builds that run on FMA hardware, with [`Separate`] in the
//! baseline build, where `f64::mul_add` would be a slow library call. The two agree
//! to rounding, not to the bit; within one of them every lane width gives the same
//! bits. Everything outside the passes uses [`Separate`], which evaluates exactly as
//! the plain expressions do.

use super::{Lane, V3};

/// `a·b + c`, fused or not, for any lane type.
pub(crate) trait MulAdd: Copy + 'static {
    /// `a·b + c`.
    fn mul_add<L: Lane>(a: L, b: L, c: L) -> L;
}

/// Multiply, round, add, round.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Separate;

/// One fused multiply-add, one rounding.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Fused;

impl MulAdd for Separate {
    #[inline(always)]
    fn mul_add<L: Lane>(a: L, b: L, c: L) -> L {
        a * b + c
    }
}

impl MulAdd for Fused {
    #[inline(always)]
    fn mul_add<L: Lane>(a: L, b: L, c: L) -> L {
        a.fma(b, c)
    }
}

/// `a·b` as `(a.x b.x + a.y b.y) + a.z b.z`.
#[inline(always)]
pub(crate) fn dot<M: MulAdd, L: Lane>(a: V3<L>, b: V3<L>) -> L {
    M::mul_add(a.z, b.z, M::mul_add(a.y, b.y, a.x * b.x))
}

/// `a × b`.
#[inline(always)]
pub(crate) fn cross<M: MulAdd, L: Lane>(a: V3<L>, b: V3<L>) -> V3<L> {
    V3::new(
        M::mul_add(a.y, b.z, -(a.z * b.y)),
        M::mul_add(a.z, b.x, -(a.x * b.z)),
        M::mul_add(a.x, b.y, -(a.y * b.x)),
    )
}

/// `a × b + t`, each component two multiply-adds on `t`.
#[inline(always)]
pub(crate) fn cross_add<M: MulAdd, L: Lane>(a: V3<L>, b: V3<L>, t: V3<L>) -> V3<L> {
    V3::new(
        M::mul_add(a.y, b.z, M::mul_add(-a.z, b.y, t.x)),
        M::mul_add(a.z, b.x, M::mul_add(-a.x, b.z, t.y)),
        M::mul_add(a.x, b.y, M::mul_add(-a.y, b.x, t.z)),
    )
}

/// `x·s + y`.
#[inline(always)]
pub(crate) fn axpy<M: MulAdd, L: Lane>(x: V3<L>, s: L, y: V3<L>) -> V3<L> {
    V3::new(
        M::mul_add(x.x, s, y.x),
        M::mul_add(x.y, s, y.y),
        M::mul_add(x.z, s, y.z),
    )
}

/// `E·v` for `E` with columns `c0, c1, c2`: `(c0 v.x + c1 v.y) + c2 v.z`.
#[inline(always)]
pub(crate) fn mat_vec<M: MulAdd, L: Lane>(c0: V3<L>, c1: V3<L>, c2: V3<L>, v: V3<L>) -> V3<L> {
    axpy::<M, L>(c2, v.z, axpy::<M, L>(c1, v.y, c0 * v.x))
}

/// `Eᵀ·v`: the dot products of E's columns with `v`.
#[inline(always)]
pub(crate) fn mat_t_vec<M: MulAdd, L: Lane>(c0: V3<L>, c1: V3<L>, c2: V3<L>, v: V3<L>) -> V3<L> {
    V3::new(dot::<M, L>(c0, v), dot::<M, L>(c1, v), dot::<M, L>(c2, v))
}
