//! Pass 2 (inward): articulated inertias and bias forces, accumulated into parents.

use crate::chain::LinkKind;
use crate::chain::{ChainState, JointInputs, Layout, LinkConst, LinkScratch};
use crate::spatial::fma::MulAdd;
use crate::spatial::{ArticulatedInertia, Force};
use glam::DVec3;

/// For each link of member `lane`, children first: `U`, `D`, `u`, then hand the articulated inertia
/// and bias force, with this joint's freedom removed, to the parent. The joint force is
/// `τ − c·q̇ − k·(q − rest)` with each term present only if its switch is on; armature
/// adds to `D`. With `h > 0` springs and dampers are implicit over a step `h`
/// (see [`super::forward_dynamics_implicit`]).
#[inline(always)]
pub(crate) fn run<
    M: MulAdd,
    const TAU: bool,
    const DAMP: bool,
    const SPRING: bool,
    const ARM: bool,
>(
    layout: &Layout,
    lane: usize,
    consts: &[LinkConst],
    inputs: &JointInputs,
    state: &ChainState,
    h: f64,
    scratch: &mut [LinkScratch],
) {
    let lanes = layout.lanes;
    let (q, qd) = (&state.q, &state.qd);
    for i in (0..layout.n).rev() {
        let kind = layout.kind[i];
        let parent = layout.parent_block[i];
        let k = (i + 1) * lanes + lane;
        let s = &mut scratch[i + 1];
        let mut tau = 0.0;
        // Joint-local inertia from taking springs and dampers implicitly (h > 0).
        let mut d_implicit = 0.0;
        if TAU {
            tau += inputs.tau[k];
        }
        if DAMP {
            let c = inputs.damping[k];
            tau -= c * qd[k];
            d_implicit += h * c;
        }
        if SPRING {
            let stiffness = inputs.stiffness[k];
            tau -= stiffness * (q[k] + h * qd[k] - inputs.rest[k]);
            d_implicit += h * h * stiffness;
        }
        let ia_s = joint_column(kind, &s.ia);
        let (d, u) = match kind {
            LinkKind::RevoluteAligned | LinkKind::Revolute => (s.ia.a.zz, tau - s.pa.ang.z),
            LinkKind::Prismatic => (s.ia.c.zz, tau - s.pa.lin.z),
            LinkKind::Fixed => (1.0, 0.0),
        };
        let d = if ARM { d + inputs.armature[k] } else { d };
        let d = if DAMP || SPRING { d + d_implicit } else { d };
        let d_inv = 1.0 / d;
        s.d_inv = d_inv;
        s.u = u;
        if parent == 0 {
            continue; // a root: the world takes no inertia
        }
        // Without armature or implicit joint terms D = Sᵀ·Iᴬ·S exactly, and a
        // revolute link's projected inertia has a zero row and column to exploit.
        let exact_d = !ARM && !DAMP && !SPRING;
        let x_up = s.x_up;
        let (to_parent, pa) = match kind {
            LinkKind::Fixed => (s.ia.congruence_to_parent_m::<M>(&x_up), s.pa),
            LinkKind::RevoluteAligned | LinkKind::Revolute if exact_d => {
                let ia = s.ia.project_revolute_z::<M>(ia_s, d_inv);
                let pa = (s.pa + ia.mul_motion_xy::<M>(s.c)).axpy_m::<M>(ia_s, u * d_inv);
                let to_parent = if kind == LinkKind::RevoluteAligned {
                    ia.congruence_rz_to_parent::<M>(&x_up)
                } else {
                    ia.congruence_to_parent::<M>(&x_up)
                };
                (to_parent, pa)
            }
            _ => {
                let ia = s.ia.sub_rank_one(ia_s, d_inv);
                let pa = s.pa + ia.mul_motion(s.c) + ia_s * (u * d_inv);
                let to_parent = if kind == LinkKind::RevoluteAligned {
                    ia.congruence_rz_to_parent(&x_up)
                } else {
                    ia.congruence_to_parent_m::<M>(&x_up)
                };
                (to_parent, pa)
            }
        };
        let pa_parent = x_up.apply_transpose_force_m::<M>(pa);
        let p = &mut scratch[parent];
        if layout.first_child[i] {
            p.ia = to_parent.plus_rigid(&consts[parent * lanes + lane].inertia);
        } else {
            p.ia.add_assign(&to_parent);
        }
        p.pa += pa_parent;
    }
}

/// `U = Iᴬ·S`: column 2 (revolute) or 5 (prismatic) of `Iᴬ = [[A, B], [Bᵀ, C]]`, zero
/// for a fixed joint.
#[inline(always)]
pub(crate) fn joint_column(kind: LinkKind, ia: &ArticulatedInertia) -> Force {
    match kind {
        LinkKind::RevoluteAligned | LinkKind::Revolute => {
            let b = &ia.b;
            Force::new(ia.a.col_z(), DVec3::new(b.x_axis.z, b.y_axis.z, b.z_axis.z))
        }
        LinkKind::Prismatic => Force::new(ia.b.z_axis, ia.c.col_z()),
        LinkKind::Fixed => Force::ZERO,
    }
}
