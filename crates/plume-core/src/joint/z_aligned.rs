//! The joint models in z-aligned link frames, as the passes use them: every joint
//! axis is +z, so the motion subspace `S` is a unit column, `Sᵀ` picks one entry and
//! `X_J(q)` is a turn about z or a shift along it.
//!
//! Each function takes the link's [`LinkKind`] and does that kind's arithmetic; the
//! passes call these instead of matching on the kind themselves, so their loop bodies
//! read like the book's lines. A group's members share their kinds, so every branch
//! here is the same in every lane.

use crate::spatial::fma::MulAdd;
use crate::spatial::transform::{rz_t, turn_z};
use crate::spatial::{ArticulatedInertia, Force, Lane, Motion, Transform, M3, V3};

/// How the passes treat a link: its joint kind, with revolute joints split by the
/// shape of their tree transform.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum LinkKind {
    /// Revolute, and the link frame at `q = 0` has its parent's axes
    /// (`E_tree = 1`, as in a planar chain): `X_up`'s rotation is `Rz(q)ᵀ` alone, so
    /// motions and inertias turn in the x–y plane only.
    RevoluteAligned,
    /// Revolute with a general tree rotation.
    Revolute,
    /// Prismatic.
    Prismatic,
    /// Fixed.
    Fixed,
    /// Spherical (3 dof; its arithmetic is in `joint::multi`).
    Spherical,
    /// Free (6 dof; its arithmetic is in `joint::multi`).
    Free,
}

impl LinkKind {
    /// The kind numbered `k` by [`with_kind!`].
    #[inline(always)]
    pub const fn from_index(k: u8) -> LinkKind {
        match k {
            0 => LinkKind::RevoluteAligned,
            1 => LinkKind::Revolute,
            2 => LinkKind::Prismatic,
            3 => LinkKind::Fixed,
            4 => LinkKind::Spherical,
            _ => LinkKind::Free,
        }
    }

    /// A spherical or free joint.
    #[inline(always)]
    pub const fn is_multi(self) -> bool {
        matches!(self, LinkKind::Spherical | LinkKind::Free)
    }

    /// Configuration rows per member in the chain buffers (a fixed joint keeps one,
    /// always 0, so that 1-dof chains need no index table).
    pub const fn q_rows(self) -> usize {
        match self {
            LinkKind::Spherical => 4,
            LinkKind::Free => 7,
            _ => 1,
        }
    }

    /// Velocity rows per member (as [`Self::q_rows`]).
    pub const fn v_rows(self) -> usize {
        match self {
            LinkKind::Spherical => 3,
            LinkKind::Free => 6,
            _ => 1,
        }
    }
}

/// `with_kind!(kind, K, MULTI => expr)`: `expr` with `K` a constant `u8` naming
/// `kind` (`LinkKind::from_index(K)` gives it back), one copy of `expr` per kind.
/// `MULTI` (a constant) says whether the spherical and free kinds get a copy: a group
/// without multi-dof links runs passes compiled without them.
///
/// Why: a pass whose loop body matches on a run-time kind picks *which fields* of an
/// inertia to read by that value, and LLVM vectorises the choice of address across
/// lanes into gathers. A body compiled per kind reads fixed fields. And the
/// multi-dof bodies, present in a loop, cost the 1-dof scenes a few per cent (code
/// size and register allocation over the whole loop) even when never taken.
macro_rules! with_kind {
    ($kind:expr, $k:ident, $multi:expr => $body:expr) => {
        match $kind {
            $crate::joint::z_aligned::LinkKind::RevoluteAligned => {
                const $k: u8 = 0;
                $body
            }
            $crate::joint::z_aligned::LinkKind::Revolute => {
                const $k: u8 = 1;
                $body
            }
            $crate::joint::z_aligned::LinkKind::Prismatic => {
                const $k: u8 = 2;
                $body
            }
            $crate::joint::z_aligned::LinkKind::Fixed => {
                const $k: u8 = 3;
                $body
            }
            $crate::joint::z_aligned::LinkKind::Spherical if $multi => {
                const $k: u8 = 4;
                $body
            }
            $crate::joint::z_aligned::LinkKind::Free if $multi => {
                const $k: u8 = 5;
                $body
            }
            // A group's `multi` counts its multi-dof links, and its passes are
            // chosen by it (`aba::run`).
            _ => unreachable!("a multi-dof link in passes built without them"),
        }
    };
}
pub(crate) use with_kind;

/// `X_up = X_J(q)·X_tree` from `sin q`, `cos q` (read for revolute joints only).
///
/// Revolute: `X_J = rot(Rz(q)ᵀ)`, so `E = Rz(q)ᵀ·E_tree` (each column of `E_tree`
/// turned in its x–y plane; an aligned link's `E_tree` is 1, so `E = Rz(q)ᵀ`).
/// Prismatic: `X_J = xlt(q ẑ)`, so the origin moves by `q·(E_treeᵀ ẑ)`, the axis seen
/// from the parent.
#[inline(always)]
pub(crate) fn x_up<M: MulAdd, L: Lane>(
    kind: LinkKind,
    x_tree: &Transform<L>,
    q: L,
    sin_q: L,
    cos_q: L,
) -> Transform<L> {
    let (e, r) = (&x_tree.e, x_tree.r);
    match kind {
        LinkKind::RevoluteAligned => Transform {
            e: rz_t(cos_q, sin_q),
            r,
        },
        LinkKind::Revolute => {
            let turn = |v: V3<L>| turn_z::<M, L>(cos_q, sin_q, v);
            Transform {
                e: M3::from_cols(turn(e.x_axis), turn(e.y_axis), turn(e.z_axis)),
                r,
            }
        }
        LinkKind::Prismatic => Transform {
            e: *e,
            r: r + e.row(2) * q,
        },
        // Multi-dof joints go through `joint::multi`.
        LinkKind::Fixed | LinkKind::Spherical | LinkKind::Free => *x_tree,
    }
}

/// `X_up·m`, in a third of the work where `X_up`'s rotation is `Rz(q)ᵀ`.
#[inline(always)]
pub(crate) fn apply_x_up<M: MulAdd, L: Lane>(
    kind: LinkKind,
    x_up: &Transform<L>,
    m: Motion<L>,
) -> Motion<L> {
    if kind == LinkKind::RevoluteAligned {
        x_up.apply_motion_rz_m::<M>(m)
    } else {
        x_up.apply_motion_m::<M>(m)
    }
}

/// The joint's motion added to the velocity carried from the parent, `v = v' + S q̇`,
/// and the velocity product `c = v ×m S q̇` (= `v' ×m S q̇`).
#[inline(always)]
pub(crate) fn add_joint_velocity<L: Lane>(
    kind: LinkKind,
    v: Motion<L>,
    qd: L,
) -> (Motion<L>, Motion<L>) {
    // (x, y, z) × (0, 0, q̇) = (y q̇, −x q̇, 0)
    let cross_z = |w: V3<L>| V3::new(w.y * qd, -w.x * qd, L::splat(0.0));
    let mut v = v;
    let c = match kind {
        LinkKind::RevoluteAligned | LinkKind::Revolute => {
            let c = Motion::new(cross_z(v.ang), cross_z(v.lin));
            v.ang.z += qd;
            c
        }
        LinkKind::Prismatic => {
            let c = Motion::new(V3::zero(), cross_z(v.ang));
            v.lin.z += qd;
            c
        }
        LinkKind::Fixed | LinkKind::Spherical | LinkKind::Free => Motion::zero(),
    };
    (v, c)
}

/// `U = Iᴬ·S`: column 2 (revolute) or 5 (prismatic) of `Iᴬ = [[A, B], [Bᵀ, C]]`, zero
/// for a fixed joint.
#[inline(always)]
pub(crate) fn ia_s<L: Lane>(kind: LinkKind, ia: &ArticulatedInertia<L>) -> Force<L> {
    match kind {
        LinkKind::RevoluteAligned | LinkKind::Revolute => Force::new(ia.a.col_z(), ia.b.row(2)),
        LinkKind::Prismatic => Force::new(ia.b.z_axis, ia.c.col_z()),
        LinkKind::Fixed | LinkKind::Spherical | LinkKind::Free => Force::zero(),
    }
}

/// `Sᵀ·f`: the entry of a force along the joint's freedom (0 for a fixed joint).
#[inline(always)]
pub(crate) fn s_t<L: Lane>(kind: LinkKind, f: Force<L>) -> L {
    match kind {
        LinkKind::RevoluteAligned | LinkKind::Revolute => f.ang.z,
        LinkKind::Prismatic => f.lin.z,
        LinkKind::Fixed | LinkKind::Spherical | LinkKind::Free => L::splat(0.0),
    }
}

/// `a + S·q̈`.
#[inline(always)]
pub(crate) fn add_s<L: Lane>(kind: LinkKind, mut a: Motion<L>, qdd: L) -> Motion<L> {
    match kind {
        LinkKind::RevoluteAligned | LinkKind::Revolute => a.ang.z += qdd,
        LinkKind::Prismatic => a.lin.z += qdd,
        LinkKind::Fixed | LinkKind::Spherical | LinkKind::Free => {}
    }
    a
}

/// The articulated inertia and bias force with the joint's freedom removed, carried
/// to the parent: `Xᵀ·Iᵃ·X` with `Iᵃ = Iᴬ − U·Uᵀ/D`, and `pᵃ = pᴬ + Iᵃ·c + U·u/D` (in
/// this link's frame; the caller carries it with `Xᵀ`).
///
/// `exact_d`: `D = Sᵀ·U` exactly (no armature, no implicit joint terms). Then a
/// revolute joint's `Iᵃ` has an exactly zero angular-z row and column, and the
/// projected form ([`ArticulatedInertia::project_revolute_z`]) carries 15 entries
/// instead of 21. A fixed joint removes nothing.
#[inline(always)]
#[allow(clippy::too_many_arguments)] // the book's symbols, each a distinct input
pub(crate) fn project_to_parent<M: MulAdd, L: Lane>(
    kind: LinkKind,
    exact_d: bool,
    x_up: &Transform<L>,
    ia: &ArticulatedInertia<L>,
    pa: Force<L>,
    c: Motion<L>,
    u_col: Force<L>,
    u_over_d: L,
    d_inv: L,
) -> (ArticulatedInertia<L>, Force<L>) {
    let aligned = kind == LinkKind::RevoluteAligned;
    match kind {
        LinkKind::Fixed | LinkKind::Spherical | LinkKind::Free => {
            (ia.congruence_to_parent_m::<M>(x_up), pa)
        }
        LinkKind::RevoluteAligned | LinkKind::Revolute if exact_d => {
            let ia_a = ia.project_revolute_z::<M>(u_col, d_inv);
            let pa_a = (pa + ia_a.mul_motion_xy::<M>(c)).axpy_m::<M>(u_col, u_over_d);
            let to_parent = if aligned {
                ia_a.congruence_rz_to_parent::<M>(x_up)
            } else {
                ia_a.congruence_to_parent::<M>(x_up)
            };
            (to_parent, pa_a)
        }
        _ => {
            let ia_a = ia.sub_rank_one_m::<M>(u_col, d_inv);
            let pa_a = (pa + ia_a.mul_motion_m::<M>(c)).axpy_m::<M>(u_col, u_over_d);
            let to_parent = if aligned {
                ia_a.congruence_rz_to_parent_m::<M>(x_up)
            } else {
                ia_a.congruence_to_parent_m::<M>(x_up)
            };
            (to_parent, pa_a)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::LinkKind;

    #[test]
    fn with_kind_names_each_kind_by_its_index() {
        for k in 0..6 {
            let kind = LinkKind::from_index(k);
            assert_eq!(with_kind!(kind, K, true => K), k);
            if !kind.is_multi() {
                assert_eq!(with_kind!(kind, K, false => K), k);
            }
        }
    }

    /// Passes compiled without the multi-dof bodies stop at a multi-dof link instead
    /// of treating it as some other kind.
    #[test]
    #[should_panic(expected = "a multi-dof link in passes built without them")]
    fn one_dof_passes_refuse_a_multi_dof_link() {
        let _ = with_kind!(LinkKind::Free, K, false => K);
    }
}
