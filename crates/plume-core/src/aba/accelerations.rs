//! Pass 3 (outward): link accelerations and joint accelerations q̈.

use super::isa::Isa;
use super::{pairs, Block};
use crate::chain::{LaneScratch, LinkKind, MultiScratch};
use crate::joint::z_aligned::{add_s, apply_x_up, ia_s, with_kind};
use crate::spatial::{Lane, Motion};

/// For each link, parent first: `a' = X_up·a_λ + c`, `q̈ = (u − Uᵀ·a') / D`,
/// `a = a' + S·q̈`. The world row holds `a_base`. `DAMP`: the multi-dof joints' `D`
/// has a damping term (else a free joint's is `Iᴬ` itself). `BIAS`: add the velocity
/// products `c` (off for the mimic pass's unit forces, which start from rest).
#[inline(always)]
pub(crate) fn run<M: Isa, L: Lane, const MULTI: bool, const DAMP: bool, const BIAS: bool>(
    blk: &Block<L>,
    a_base: Motion,
    scratch: &mut LaneScratch<L>,
    qdd: &mut [f64],
) {
    let layout = blk.layout;
    let a_base = Motion::<L>::splat(a_base);
    scratch.links[0].a = a_base;
    // The previous link's acceleration, kept in registers: in a chain it is the
    // parent's, and reading it back from the scratch row just written would wait on
    // the store.
    let mut a_prev = a_base;
    // The links up to each pair member, then its q̈ and a set to the pair's
    // (`super::pairs`; no pairs: one run over every link). The mimic pass's sweeps
    // (`!BIAS`) belong to groups without pairs.
    let fixes = if BIAS { &layout.pair_fixes[..] } else { &[] };
    let mut start = 0;
    for j in 0..=fixes.len() {
        let end = fixes.get(j).map_or(layout.n, |f| f.link(&layout.pairs) + 1);
        let (links, factors) = (&mut scratch.links[..], &scratch.multi[..]);
        for i in start..end {
            a_prev = with_kind!(layout.kind[i], K, MULTI => link::<M, L, K, DAMP, BIAS>(blk, i, a_prev, links, factors, qdd));
        }
        if let Some(&fix) = fixes.get(j) {
            a_prev = pairs::outward(blk, fix, scratch, qdd);
        }
        start = end;
    }
}

/// [`run`]'s body for link `i`, of kind `K` (see [`with_kind!`]): returns `a`.
#[inline(always)]
fn link<M: Isa, L: Lane, const K: u8, const DAMP: bool, const BIAS: bool>(
    blk: &Block<L>,
    i: usize,
    a_prev: Motion<L>,
    scratch: &mut [crate::chain::LinkScratch<L>],
    factors: &[MultiScratch<L>],
    qdd: &mut [f64],
) -> Motion<L> {
    let kind = LinkKind::from_index(K);
    let (parent, k) = (blk.layout.parent_block[i], blk.v_row(i));
    let a_parent = if parent == i {
        a_prev
    } else {
        scratch[parent].a
    };
    let s = &mut scratch[i + 1];
    // a' = X_up·a_λ + c; q̈ = (u − Uᵀ·a')/D; a = a' + S·q̈
    let mut a = apply_x_up::<M, L>(kind, &s.x_up, a_parent);
    if BIAS {
        a += s.c;
    }
    if kind.is_multi() {
        let f = &factors[blk.layout.multi_at[i]];
        let (x, nv) = if kind == LinkKind::Free {
            (M::multi_outward::<L, 6, DAMP>(a, &s.ia, f), 6)
        } else {
            (M::multi_outward::<L, 3, DAMP>(a, &s.ia, f), 3)
        };
        let (qdd_j, a_new) = x;
        for (j, q) in qdd_j.iter().take(nv).enumerate() {
            q.store(qdd, k + j * blk.layout.lanes);
        }
        a = a_new;
    } else if kind != LinkKind::Fixed {
        let qdd_i = (s.u - a.dot(ia_s(kind, &s.ia))) * s.d_inv;
        qdd_i.store(qdd, k);
        a = add_s(kind, a, qdd_i);
    }
    s.a = a;
    a
}
