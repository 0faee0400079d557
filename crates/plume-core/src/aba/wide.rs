//! The three passes for four members at once.
//!
//! A group of same-topology articulations is laid out link-major, so link `i` of
//! members `4b..4b + 4` sits in four adjacent rows: one 256-bit load each. These
//! passes run the scalar passes' arithmetic on [`F4`] lanes, for the groups that
//! [`Wide`] exists for (revolute joints only, no damping, springs or armature, at
//! least four members, AVX2 + FMA). They are the scalar passes' `Fused` instance
//! operation for operation (same operands, same order, fused where it fuses), so every
//! member's q̈ is bit for bit what the scalar passes give it alone; the tests below
//! check exactly that. Members past the last full block of four go through the
//! scalar passes.
//!
//! [`F4`]: crate::spatial::lanes::F4

use crate::chain::{ChainState, JointInputs, Layout, LinkKind, Wide, WideConst, WideScratch};
use crate::spatial::lanes::{fma, Ia, Sv, F4, M3, S3, V3};
use crate::spatial::trig::sin_cos4;
use crate::spatial::Motion;

/// The three passes over every full block of four members; returns how many members
/// they covered (the scalar passes take the rest).
///
/// Compiled with AVX2 and FMA, and kept out of line: one instance per `TAU`, instead
/// of a copy inlined into each of the scalar passes' sixteen feature sets, which
/// made the crate slow to compile.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
pub(crate) fn passes<const TAU: bool>(
    layout: &Layout,
    wide: &mut Wide,
    inputs: &JointInputs,
    state: &mut ChainState,
    a_base: Motion,
) -> usize {
    let Wide {
        blocks,
        consts,
        scratch,
    } = wide;
    for b in 0..*blocks {
        let block = Block {
            layout,
            consts,
            b,
            blocks: *blocks,
        };
        block.velocities(&state.q, &state.qd, scratch);
        block.inertias::<TAU>(inputs, scratch);
        block.accelerations(a_base, scratch, &mut state.qdd);
    }
    4 * *blocks
}

/// One block of four members.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
struct Block<'a> {
    layout: &'a Layout,
    consts: &'a [WideConst],
    b: usize,
    blocks: usize,
}

#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
impl Block<'_> {
    /// Row of link `i`'s first lane in the per-row arrays (q, q̇, q̈, τ).
    #[inline(always)]
    fn row(&self, i: usize) -> usize {
        (i + 1) * self.layout.lanes + 4 * self.b
    }

    /// Constants of the link in scratch row `row` (`i + 1`).
    #[inline(always)]
    fn consts(&self, row: usize) -> &WideConst {
        &self.consts[row * self.blocks + self.b]
    }

    /// Pass 1, as `velocities::run`.
    #[inline(always)]
    fn velocities(&self, q: &[f64], qd: &[f64], scratch: &mut [WideScratch]) {
        for i in 0..self.layout.n {
            let kind = self.layout.kind[i];
            let parent = self.layout.parent_block[i];
            let k = self.row(i);
            let link = self.consts(i + 1);
            let aligned = kind == LinkKind::RevoluteAligned;
            let (sin, cos) = sin_cos4(F4::load(q, k));
            // X_up's rotation: Rz(q)ᵀ·E_tree, each column turned in its x–y plane.
            let turn = |v: V3| turn_z(cos, sin, v);
            let e = if aligned {
                M3::default()
            } else {
                M3 {
                    x_axis: turn(link.e.x_axis),
                    y_axis: turn(link.e.y_axis),
                    z_axis: turn(link.e.z_axis),
                }
            };
            let mut v = if parent == 0 {
                Sv::ZERO
            } else if aligned {
                motion_rz(cos, sin, link.r, scratch[parent].v)
            } else {
                motion(&e, link.r, scratch[parent].v)
            };
            let qd = F4::load(qd, k);
            let cross_z = |w: V3| V3::new(w.y * qd, -w.x * qd, F4::splat(0.0));
            let c = Sv {
                ang: cross_z(v.ang),
                lin: cross_z(v.lin),
            };
            v.ang.z += qd;
            // `RigidInertia::mul_motion_m`, then `Motion::cross_force_m`.
            let f = Sv {
                ang: link.h.cross_add_f(v.lin, link.i_o.mul_vec_f(v.ang)),
                lin: v.ang.cross_add_f(link.h, v.lin.scale(link.mass)),
            };
            let pa = Sv {
                ang: v.ang.cross_add_f(f.ang, v.lin.cross_f(f.lin)),
                lin: v.ang.cross_f(f.lin),
            };
            let s = &mut scratch[i + 1];
            s.cos = cos;
            s.sin = sin;
            s.e = e;
            s.v = v;
            s.c = c;
            if !self.layout.has_children[i] {
                s.ia = rigid(link);
            }
            s.pa = pa;
        }
    }

    /// Pass 2, as `inertias::run` without damping, springs or armature (so
    /// `D = Sᵀ·Iᴬ·S` exactly and the projected inertia has its zero row and column).
    #[inline(always)]
    fn inertias<const TAU: bool>(&self, inputs: &JointInputs, scratch: &mut [WideScratch]) {
        for i in (0..self.layout.n).rev() {
            let kind = self.layout.kind[i];
            let parent = self.layout.parent_block[i];
            let k = self.row(i);
            let link = self.consts(i + 1);
            let s = &mut scratch[i + 1];
            let mut tau = F4::splat(0.0);
            if TAU {
                tau += F4::load(&inputs.tau, k);
            }
            let ia_s = joint_column(&s.ia);
            let d = s.ia.a.zz;
            let u = tau - s.pa.ang.z;
            let d_inv = F4::splat(1.0) / d;
            s.d_inv = d_inv;
            s.u = u;
            if parent == 0 {
                continue;
            }
            let ia = Projected::new(&s.ia, ia_s, d_inv);
            let m = ia.mul_motion_xy(s.c);
            // `Force::axpy_m`.
            let (scaled, p) = (u * d_inv, s.pa + m);
            let pa = Sv {
                ang: ia_s.ang.axpy_f(scaled, p.ang),
                lin: ia_s.lin.axpy_f(scaled, p.lin),
            };
            let (cos, sin) = (s.cos, s.sin);
            let e = if kind == LinkKind::RevoluteAligned {
                rz(cos, sin)
            } else {
                s.e
            };
            let to_parent = if kind == LinkKind::RevoluteAligned {
                ia.congruence(&e, link.r, ia.c.rotate_rz_f(cos, sin))
            } else {
                ia.congruence(&e, link.r, ia.c.rotate_t_f(&e))
            };
            // `Transform::apply_transpose_force_m`.
            let lin = e.mul_t_vec_f(pa.lin);
            let pa_parent = Sv {
                ang: e.mul_t_vec_f(pa.ang) + link.r.cross_f(lin),
                lin,
            };
            let p = &mut scratch[parent];
            if self.layout.first_child[i] {
                p.ia = plus_rigid(to_parent, self.consts(parent));
            } else {
                p.ia.add_assign(&to_parent);
            }
            p.pa = p.pa + pa_parent;
        }
    }

    /// Pass 3, as `accelerations::run`.
    #[inline(always)]
    fn accelerations(&self, a_base: Motion, scratch: &mut [WideScratch], qdd: &mut [f64]) {
        let f = |x: f64| F4::splat(x);
        let v = |w: glam::DVec3| V3::new(f(w.x), f(w.y), f(w.z));
        scratch[0].a = Sv {
            ang: v(a_base.ang),
            lin: v(a_base.lin),
        };
        for i in 0..self.layout.n {
            let kind = self.layout.kind[i];
            let parent = self.layout.parent_block[i];
            let k = self.row(i);
            let r = self.consts(i + 1).r;
            let a_parent = scratch[parent].a;
            let s = &mut scratch[i + 1];
            let mut a = if kind == LinkKind::RevoluteAligned {
                motion_rz(s.cos, s.sin, r, a_parent)
            } else {
                motion(&s.e, r, a_parent)
            } + s.c;
            let u = joint_column(&s.ia);
            // `Motion::dot`: unfused.
            let qdd_k = (s.u - (a.ang.dot(u.ang) + a.lin.dot(u.lin))) * s.d_inv;
            a.ang.z += qdd_k;
            qdd_k.store(qdd, k);
            s.a = a;
        }
    }
}

/// `Rz(q)ᵀ` with its zeros, as `joint::x_up_rz` writes it.
#[inline(always)]
fn rz(cos: F4, sin: F4) -> M3 {
    let (zero, one) = (F4::splat(0.0), F4::splat(1.0));
    M3 {
        x_axis: V3::new(cos, -sin, zero),
        y_axis: V3::new(sin, cos, zero),
        z_axis: V3::new(zero, zero, one),
    }
}

/// `X·m` for `E = Rz(q)ᵀ` (`Transform::apply_motion_rz_m::<Fused>`).
#[inline(always)]
fn motion_rz(cos: F4, sin: F4, r: V3, m: Sv) -> Sv {
    Sv {
        ang: turn_z(cos, sin, m.ang),
        lin: turn_z(cos, sin, m.lin - r.cross_f(m.ang)),
    }
}

/// `Rz(q)ᵀ·v` (`transform::turn_z::<Fused>`).
#[inline(always)]
fn turn_z(cos: F4, sin: F4, v: V3) -> V3 {
    V3::new(fma(cos, v.x, sin * v.y), fma(cos, v.y, -(sin * v.x)), v.z)
}

/// `X·m` (`Transform::apply_motion_m::<Fused>`).
#[inline(always)]
fn motion(e: &M3, r: V3, m: Sv) -> Sv {
    Sv {
        ang: e.mul_vec_f(m.ang),
        lin: e.mul_vec_f(m.lin - r.cross_f(m.ang)),
    }
}

/// A rigid inertia as an articulated one (`From<RigidInertia>`).
#[inline(always)]
fn rigid(link: &WideConst) -> Ia {
    let (h, zero) = (link.h, F4::splat(0.0));
    Ia {
        a: link.i_o,
        // skew(h)
        b: M3 {
            x_axis: V3::new(zero, h.z, -h.y),
            y_axis: V3::new(-h.z, zero, h.x),
            z_axis: V3::new(h.y, -h.x, zero),
        },
        c: S3 {
            xx: link.mass,
            yy: link.mass,
            zz: link.mass,
            ..S3::default()
        },
    }
}

/// `ArticulatedInertia::plus_rigid`: `ia` plus the non-zero entries of a rigid inertia.
#[inline(always)]
fn plus_rigid(mut ia: Ia, link: &WideConst) -> Ia {
    ia.a = ia.a + link.i_o;
    let h = link.h;
    ia.b.x_axis.y += h.z;
    ia.b.x_axis.z = ia.b.x_axis.z - h.y;
    ia.b.y_axis.x = ia.b.y_axis.x - h.z;
    ia.b.y_axis.z += h.x;
    ia.b.z_axis.x += h.y;
    ia.b.z_axis.y = ia.b.z_axis.y - h.x;
    ia.c.xx += link.mass;
    ia.c.yy += link.mass;
    ia.c.zz += link.mass;
    ia
}

/// `U = Iᴬ·S` for a +z revolute joint: column 2 of `Iᴬ` (`inertias::joint_column`).
#[inline(always)]
fn joint_column(ia: &Ia) -> Sv {
    let b = &ia.b;
    Sv {
        ang: ia.a.col_z(),
        lin: V3::new(b.x_axis.z, b.y_axis.z, b.z_axis.z),
    }
}

/// `ProjectedRevolute`, four lanes.
struct Projected {
    xx: F4,
    xy: F4,
    yy: F4,
    b0: V3,
    b1: V3,
    c: S3,
}

impl Projected {
    /// `ArticulatedInertia::project_revolute_z::<Fused>`.
    #[inline(always)]
    fn new(ia: &Ia, u: Sv, d_inv: F4) -> Self {
        let (a, b, c) = (&ia.a, &ia.b, &ia.c);
        let ua = u.ang.scale(d_inv);
        let ul = u.lin.scale(d_inv);
        Self {
            xx: fma(-ua.x, u.ang.x, a.xx),
            xy: fma(-ua.x, u.ang.y, a.xy),
            yy: fma(-ua.y, u.ang.y, a.yy),
            b0: u
                .lin
                .axpy_f(-ua.x, V3::new(b.x_axis.x, b.y_axis.x, b.z_axis.x)),
            b1: u
                .lin
                .axpy_f(-ua.y, V3::new(b.x_axis.y, b.y_axis.y, b.z_axis.y)),
            c: S3 {
                xx: fma(-ul.x, u.lin.x, c.xx),
                yy: fma(-ul.y, u.lin.y, c.yy),
                zz: fma(-ul.z, u.lin.z, c.zz),
                xy: fma(-ul.x, u.lin.y, c.xy),
                xz: fma(-ul.x, u.lin.z, c.xz),
                yz: fma(-ul.y, u.lin.z, c.yz),
            },
        }
    }

    /// `ProjectedRevolute::mul_motion_xy::<Fused>`.
    #[inline(always)]
    fn mul_motion_xy(&self, m: Sv) -> Sv {
        let (w, v, c) = (m.ang, m.lin, &self.c);
        Sv {
            ang: V3::new(
                fma(
                    self.b0.y,
                    v.y,
                    fma(self.b0.x, v.x, fma(self.xy, w.y, self.xx * w.x)),
                ),
                fma(
                    self.b1.y,
                    v.y,
                    fma(self.b1.x, v.x, fma(self.yy, w.y, self.xy * w.x)),
                ),
                F4::splat(0.0),
            ),
            lin: self.b1.axpy_f(
                w.y,
                self.b0.axpy_f(
                    w.x,
                    V3::new(
                        fma(c.xy, v.y, c.xx * v.x),
                        fma(c.yy, v.y, c.xy * v.x),
                        fma(c.yz, v.y, c.xz * v.x),
                    ),
                ),
            ),
        }
    }

    /// `Xᵀ·Iᵃ·X` with C already rotated into the parent's axes (`c1`):
    /// `ProjectedRevolute::congruence_to_parent::<Fused>` and its `rz` form.
    #[inline(always)]
    fn congruence(&self, e: &M3, r: V3, c1: S3) -> Ia {
        let (a1, b1) = self.rotate_ab(e);
        shifted(a1, b1, c1, r)
    }

    /// `ProjectedRevolute::rotate_ab::<Fused>`.
    #[inline(always)]
    fn rotate_ab(&self, e: &M3) -> (S3, M3) {
        let r0 = V3::new(e.x_axis.x, e.y_axis.x, e.z_axis.x);
        let r1 = V3::new(e.x_axis.y, e.y_axis.y, e.z_axis.y);
        let w0 = r1.axpy_f(self.xy, r0.scale(self.xx));
        let w1 = r1.axpy_f(self.yy, r0.scale(self.xy));
        let a1 = S3 {
            xx: fma(r1.x, w1.x, r0.x * w0.x),
            yy: fma(r1.y, w1.y, r0.y * w0.y),
            zz: fma(r1.z, w1.z, r0.z * w0.z),
            xy: fma(r1.x, w1.y, r0.x * w0.y),
            xz: fma(r1.x, w1.z, r0.x * w0.z),
            yz: fma(r1.y, w1.z, r0.y * w0.z),
        };
        let p0 = e.mul_t_vec_f(self.b0);
        let p1 = e.mul_t_vec_f(self.b1);
        let b1 = M3 {
            x_axis: r1.axpy_f(p1.x, r0.scale(p0.x)),
            y_axis: r1.axpy_f(p1.y, r0.scale(p0.y)),
            z_axis: r1.axpy_f(p1.z, r0.scale(p0.z)),
        };
        (a1, b1)
    }
}

/// `ArticulatedInertia::shifted::<Fused>`: the origin shift of the congruence.
#[inline(always)]
fn shifted(a1: S3, b1: M3, c1: S3, r: V3) -> Ia {
    let b = M3 {
        x_axis: r.cross_add_f(c1.col_x(), b1.x_axis),
        y_axis: r.cross_add_f(c1.col_y(), b1.y_axis),
        z_axis: r.cross_add_f(c1.col_z(), b1.z_axis),
    };
    let row = |m: &M3, i: usize| {
        let at = |v: V3| [v.x, v.y, v.z][i];
        V3::new(at(m.x_axis), at(m.y_axis), at(m.z_axis))
    };
    let sub = |t: F4, x: V3, j: usize| match j {
        0 => fma(x.z, r.y, fma(-x.y, r.z, t)),
        1 => fma(x.x, r.z, fma(-x.z, r.x, t)),
        _ => fma(x.y, r.x, fma(-x.x, r.y, t)),
    };
    let entry = |t: F4, i: usize, j: usize| sub(sub(t, row(&b1, j), i), row(&b, i), j);
    Ia {
        a: S3 {
            xx: entry(a1.xx, 0, 0),
            yy: entry(a1.yy, 1, 1),
            zz: entry(a1.zz, 2, 2),
            xy: entry(a1.xy, 0, 1),
            xz: entry(a1.xz, 0, 2),
            yz: entry(a1.yz, 1, 2),
        },
        b,
        c: c1,
    }
}

#[cfg(test)]
mod tests {
    use crate::spatial::lanes;
    use crate::{ArticulationSpec, Body, Joint, LinkSpec, World};
    use glam::{DMat3, DVec3};

    /// A branching tree of z-aligned and general revolute joints, its bodies, angles,
    /// rates and (if `tau`) joint forces varied by `seed`.
    fn tree(seed: usize, tau: bool) -> ArticulationSpec {
        let t = seed as f64;
        let body = |i: f64| {
            Body::new(
                0.5 + 0.3 * ((t + i) * 0.7).sin().abs(),
                DVec3::new(0.05 * (t - i).cos(), -0.25, 0.03 * i),
                DMat3::from_diagonal(DVec3::new(0.011 + 0.001 * i, 0.009 + 0.0005 * t, 0.012)),
            )
        };
        let skew = DVec3::new(1.0, 0.3, 1.0).normalize();
        // (name, parent, axis, offset): link 2 is a second child of link 0.
        let links = [
            ("a", None, DVec3::Z, DVec3::ZERO),
            ("b", Some("a"), DVec3::X, DVec3::new(0.0, -0.5, 0.0)),
            ("c", Some("a"), DVec3::Z, DVec3::new(0.2, -0.4, 0.0)),
            ("d", Some("b"), skew, DVec3::new(0.0, -0.5, 0.1)),
            ("e", Some("d"), DVec3::Z, DVec3::new(0.0, -0.3, 0.0)),
        ];
        let mut spec = ArticulationSpec::new();
        for (i, (name, parent, axis, at)) in links.into_iter().enumerate() {
            let i = i as f64;
            let mut link = LinkSpec::new(name, body(i), Joint::revolute(axis).at(at, DVec3::ZERO))
                .q(0.3 * (t + i).sin() + 0.1 * i)
                .qd(1.5 * (0.5 * t - i).cos());
            if tau {
                link = link.tau(0.2 * (t * i).cos());
            }
            if let Some(p) = parent {
                link = link.parent(p);
            }
            spec = spec.link(link);
        }
        spec
    }

    fn bits(v: Vec<f64>) -> Vec<u64> {
        v.into_iter().map(f64::to_bits).collect()
    }

    /// Nine members (two blocks of four and one left over) stepped together give, bit
    /// for bit, what each gives stepped alone through the scalar passes.
    fn members_match_alone(tau: bool) {
        let gravity = DVec3::new(0.0, -9.81, 0.3);
        let mut together = World::new(gravity);
        let ids: Vec<_> = (0..9)
            .map(|seed| together.add_articulation(&tree(seed, tau)).unwrap())
            .collect();
        let mut alone: Vec<World> = (0..9)
            .map(|seed| {
                let mut w = World::new(gravity);
                w.add_articulation(&tree(seed, tau)).unwrap();
                w
            })
            .collect();
        let start: Vec<_> = ids.iter().map(|&id| together.q(id)).collect();
        for _ in 0..200 {
            together.step(1e-3).unwrap();
            for w in &mut alone {
                w.step(1e-3).unwrap();
            }
        }
        // The group went through the four-lane passes exactly where the CPU runs them.
        assert_eq!(
            together.four_lane_groups(),
            usize::from(lanes::accelerated())
        );
        assert!(alone.iter().all(|w| w.four_lane_groups() == 0));
        for (&id, w) in ids.iter().zip(&alone) {
            let one = w.articulation_ids().next().unwrap();
            assert_eq!(bits(together.q(id)), bits(w.q(one)), "q of {id:?}");
            assert_eq!(bits(together.qd(id)), bits(w.qd(one)), "q̇ of {id:?}");
            assert_eq!(bits(together.qdd(id)), bits(w.qdd(one)), "q̈ of {id:?}");
        }
        // And the trees really moved: worlds that never stepped would agree too.
        for (id, q0) in ids.iter().zip(start) {
            let q = together.q(*id);
            let moved = q.iter().zip(&q0).map(|(a, b)| (a - b).abs());
            assert!(moved.fold(0.0, f64::max) > 1e-3, "{id:?} stayed put");
        }
    }

    #[test]
    fn four_lanes_are_bit_for_bit_the_scalar_passes() {
        members_match_alone(false);
    }

    #[test]
    fn four_lanes_carry_joint_forces_bit_for_bit() {
        members_match_alone(true);
    }
}
