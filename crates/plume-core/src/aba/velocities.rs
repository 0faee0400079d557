//! Pass 1 (outward): joint transforms, velocities, velocity products, bias forces.

use super::Block;
use crate::chain::{LinkKind, LinkScratch};
use crate::joint::multi;
use crate::joint::z_aligned::{add_joint_velocity, apply_x_up, with_kind, x_up};
use crate::spatial::fma::MulAdd;
use crate::spatial::trig::sin_cos;
use crate::spatial::{Lane, Motion, F4};

/// `sin q` and `cos q` of every joint of the block into its scratch rows, before the
/// pass proper. A block of lanes takes each link's lanes at once; a single member
/// takes four of its joints at a time in vector registers (bit for bit the same
/// values, in fewer floating-point instructions). For a prismatic or fixed joint they
/// are computed and not read.
#[inline(always)]
pub(crate) fn joint_sin_cos<L: Lane>(blk: &Block<L>, q: &[f64], scratch: &mut [LinkScratch<L>]) {
    let n = blk.layout.n;
    if L::WIDTH >= 4 || n < 4 {
        for i in 0..n {
            let (sin_q, cos_q) = sin_cos(L::load(q, blk.q_row(i)));
            scratch[i + 1].sin_q = sin_q;
            scratch[i + 1].cos_q = cos_q;
        }
        return;
    }
    for first in (0..n).step_by(4) {
        let at = |j: usize| {
            if first + j < n {
                q[blk.q_row(first + j)]
            } else {
                0.0
            }
        };
        let (sin_q, cos_q) = sin_cos(F4([at(0), at(1), at(2), at(3)]));
        for j in 0..(n - first).min(4) {
            let s = &mut scratch[first + j + 1];
            s.sin_q = L::splat(sin_q.0[j]);
            s.cos_q = L::splat(cos_q.0[j]);
        }
    }
}

/// For each link, parent first: `X_up = X_J(q)·X_tree`, `v = X_up·v_λ + S q̇`,
/// `c = v ×m S q̇`, `Iᴬ = I` (leaves only: a parent's is set by its first child in
/// the inward pass), `pᴬ = v ×* I·v`. The world row keeps `v = 0`.
#[inline(always)]
pub(crate) fn run<M: MulAdd, L: Lane, const MULTI: bool>(
    blk: &Block<L>,
    q: &[f64],
    qd: &[f64],
    scratch: &mut [LinkScratch<L>],
) {
    for i in 0..blk.layout.n {
        with_kind!(blk.layout.kind[i], K, MULTI => link::<M, L, K>(blk, i, q, qd, scratch));
    }
}

/// [`run`]'s body for link `i`, of kind `K` (see [`with_kind!`]).
#[inline(always)]
fn link<M: MulAdd, L: Lane, const K: u8>(
    blk: &Block<L>,
    i: usize,
    q: &[f64],
    qd: &[f64],
    scratch: &mut [LinkScratch<L>],
) {
    let kind = LinkKind::from_index(K);
    let parent = blk.layout.parent_block[i];
    let link = blk.link(i);
    let s = &scratch[i + 1];
    let x_up = if kind.is_multi() {
        let q = blk.load_coords::<7>(q, blk.q_row(i), kind.q_rows());
        if kind == LinkKind::Free {
            multi::x_up::<M, L, true>(&link.x_tree, &q)
        } else {
            multi::x_up::<M, L, false>(&link.x_tree, &q)
        }
    } else {
        x_up::<M, L>(
            kind,
            &link.x_tree,
            L::load(q, blk.q_row(i)),
            s.sin_q,
            s.cos_q,
        )
    };
    // A root's parent is the world, at rest: nothing to carry over.
    let v_parent = if parent == 0 {
        Motion::zero()
    } else {
        apply_x_up::<M, L>(kind, &x_up, scratch[parent].v)
    };
    // v = X_up·v_λ + S·q̇, c = v ×m S·q̇
    let (v, c) = match kind {
        LinkKind::Free => {
            let qd = blk.load_coords::<6>(qd, blk.v_row(i), 6);
            multi::add_joint_velocity::<L, true>(v_parent, &qd)
        }
        LinkKind::Spherical => {
            let qd = blk.load_coords::<6>(qd, blk.v_row(i), 3);
            multi::add_joint_velocity::<L, false>(v_parent, &qd)
        }
        _ => add_joint_velocity(kind, v_parent, L::load(qd, blk.v_row(i))),
    };
    let s = &mut scratch[i + 1];
    s.x_up = x_up;
    s.v = v;
    s.c = c;
    if !blk.layout.has_children[i] {
        s.ia.set_rigid(&link.inertia);
    }
    // pᴬ = v ×* I·v
    s.pa = v.cross_force_m::<M>(link.inertia.mul_motion_m::<M>(v));
}
