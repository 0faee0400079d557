//! External forces (between passes 1 and 2): each link's world-fixed force and torque,
//! expressed in the link frame, is taken from its bias force, `pᴬ −= f_ext`
//! (Featherstone's `fˣ`). Only groups with external forces run it.

use super::Block;
use crate::chain::{LaneScratch, EXTERNAL};
use crate::spatial::fma::{cross, mat_vec, MulAdd};
use crate::spatial::{Force, Lane, M3, V3};

/// For each link, parent first: the world-to-link rotation `E₀ᵢ = E_up·E₀λ`, then
/// `f = E₀ᵢ·F`, `n = E₀ᵢ·T + p × f` and `pᴬ −= [n; f]`.
#[inline(always)]
pub(crate) fn run<M: MulAdd, L: Lane>(blk: &Block<L>, ext: &[f64], scratch: &mut LaneScratch<L>) {
    let LaneScratch {
        links, world_rot, ..
    } = scratch;
    world_rot[0] = M3::identity();
    for i in 0..blk.layout.n {
        let e_up = links[i + 1].x_up.e;
        let e_parent = world_rot[blk.layout.parent_block[i]];
        let rot = |v: V3<L>| mat_vec::<M, L>(e_up.x_axis, e_up.y_axis, e_up.z_axis, v);
        let e = M3::from_cols(
            rot(e_parent.x_axis),
            rot(e_parent.y_axis),
            rot(e_parent.z_axis),
        );
        world_rot[i + 1] = e;
        let at = |c: usize| L::load(ext, blk.link_row(i, EXTERNAL, c));
        let vec = |c: usize| V3::new(at(c), at(c + 1), at(c + 2));
        let (force, torque, point) = (vec(0), vec(3), vec(6));
        let to_link = |v: V3<L>| mat_vec::<M, L>(e.x_axis, e.y_axis, e.z_axis, v);
        let f = to_link(force);
        let n = to_link(torque) + cross::<M, L>(point, f);
        let s = &mut links[i + 1];
        s.pa = s.pa - Force::new(n, f);
    }
}
