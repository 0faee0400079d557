//! Pass 3 (outward): link accelerations and joint accelerations q̈.

use super::inertias::joint_column;
use crate::chain::LinkKind;
use crate::chain::{Layout, LinkScratch};
use crate::spatial::fma::MulAdd;
use crate::spatial::Motion;

/// For each link, parent first: `a' = X_up·a_λ + c`, `q̈ = (u − Uᵀ·a') / D`,
/// `a = a' + S·q̈`, for member `lane`. The world row holds `a_base`.
#[inline(always)]
pub(crate) fn run<M: MulAdd>(
    layout: &Layout,
    lane: usize,
    a_base: Motion,
    scratch: &mut [LinkScratch],
    qdd: &mut [f64],
) {
    let lanes = layout.lanes;
    scratch[0].a = a_base;
    // The previous link's acceleration, kept in registers: in a chain it is the
    // parent's, and reading it back from the scratch row just written would wait on
    // the store.
    let mut a_prev = a_base;
    for i in 0..layout.n {
        let kind = layout.kind[i];
        let parent = layout.parent_block[i];
        let k = (i + 1) * lanes + lane;
        let a_parent = if parent == i {
            a_prev
        } else {
            scratch[parent].a
        };
        let s = &mut scratch[i + 1];
        let mut a = if kind == LinkKind::RevoluteAligned {
            s.x_up.apply_motion_rz_m::<M>(a_parent)
        } else {
            s.x_up.apply_motion_m::<M>(a_parent)
        } + s.c;
        match kind {
            LinkKind::RevoluteAligned | LinkKind::Revolute => {
                let qdd_k = (s.u - a.dot(joint_column(kind, &s.ia))) * s.d_inv;
                a.ang.z += qdd_k;
                qdd[k] = qdd_k;
            }
            LinkKind::Prismatic => {
                let qdd_k = (s.u - a.dot(joint_column(kind, &s.ia))) * s.d_inv;
                a.lin.z += qdd_k;
                qdd[k] = qdd_k;
            }
            LinkKind::Fixed => {}
        }
        s.a = a;
        a_prev = a;
    }
}
