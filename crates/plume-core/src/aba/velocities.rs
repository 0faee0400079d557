//! Pass 1 (outward): joint transforms, velocities, velocity products, bias forces.

use crate::chain::LinkKind;
use crate::chain::{Layout, LinkConst, LinkScratch};
use crate::joint::{x_up_rz_sc, x_up_z_sc};
use crate::spatial::fma::MulAdd;
use crate::spatial::lanes::F4;
use crate::spatial::trig::{self, sin_cos4};
use crate::spatial::Motion;
use glam::DVec3;

/// For each link, parent first: `X_up = X_J(q)·X_tree`, `v = X_up·v_λ + S q̇`,
/// `c = v ×m S q̇`, `Iᴬ = I` (leaves only: a parent's is set by its first child in
/// the inward pass), `pᴬ = v ×* I·v`, for member `lane`. The world row
/// keeps `v = 0`.
#[inline(always)]
pub(crate) fn run<M: MulAdd>(
    layout: &Layout,
    lane: usize,
    consts: &[LinkConst],
    q: &[f64],
    qd: &[f64],
    scratch: &mut [LinkScratch],
) {
    let (lanes, n) = (layout.lanes, layout.n);
    let mut sin_cos = (F4::splat(0.0), F4::splat(0.0));
    for i in 0..n {
        let kind = layout.kind[i];
        let parent = layout.parent_block[i];
        let k = (i + 1) * lanes + lane;
        // sin and cos of four joints at a time, in vector registers: fewer floating-
        // point instructions than one at a time, and bit for bit the scalar `sin_cos`.
        // For a prismatic or fixed joint they are computed and not read. Articulations
        // of fewer than four joints take them one at a time.
        let (s, c) = if n < 4 {
            trig::sin_cos(q[k])
        } else {
            if i % 4 == 0 {
                let at = |j: usize| if i + j < n { q[k + j * lanes] } else { 0.0 };
                sin_cos = sin_cos4(F4([at(0), at(1), at(2), at(3)]));
            }
            (sin_cos.0 .0[i % 4], sin_cos.1 .0[i % 4])
        };
        let aligned = kind == LinkKind::RevoluteAligned;
        let x_up = if aligned {
            x_up_rz_sc(&consts[k].x_tree, s, c)
        } else {
            x_up_z_sc::<M>(kind.joint(), &consts[k].x_tree, q[k], (s, c))
        };
        // A root's parent is the world, at rest: nothing to carry over.
        let mut v = if parent == 0 {
            Motion::ZERO
        } else if aligned {
            x_up.apply_motion_rz_m::<M>(scratch[parent].v)
        } else {
            x_up.apply_motion_m::<M>(scratch[parent].v)
        };
        let qd = qd[k];
        // (x, y, z) × (0, 0, q̇) = (y q̇, −x q̇, 0)
        let cross_z = |w: DVec3| DVec3::new(w.y * qd, -w.x * qd, 0.0);
        let c = match kind {
            LinkKind::RevoluteAligned | LinkKind::Revolute => {
                let c = Motion::new(cross_z(v.ang), cross_z(v.lin));
                v.ang.z += qd;
                c
            }
            LinkKind::Prismatic => {
                let c = Motion::new(DVec3::ZERO, cross_z(v.ang));
                v.lin.z += qd;
                c
            }
            LinkKind::Fixed => Motion::ZERO,
        };
        let link = &consts[k];
        let s = &mut scratch[i + 1];
        s.x_up = x_up;
        s.v = v;
        s.c = c;
        if !layout.has_children[i] {
            s.ia = link.inertia.into();
        }
        s.pa = v.cross_force_m::<M>(link.inertia.mul_motion_m::<M>(v));
    }
}
