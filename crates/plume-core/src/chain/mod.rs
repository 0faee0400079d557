//! The flattened chain buffers that the three passes stream over.
//!
//! The chain builder ([`build`]) turns each articulation's [`ArticulationModel`] into
//! per-link records in parent-before-child order, once per structural change of the
//! world (never per step). Articulations with the same topology (same parent array,
//! same joint kinds) and the same optional components share one [`ChainGroup`].
//!
//! Joint state and inputs are laid out *coordinate-major*: row `k = c·lanes + member`
//! holds coordinate `c` of a member, so the same coordinate of every member sits side
//! by side and one 256-bit (512-bit) load fetches it for four (eight) members. Link
//! `i`'s configuration starts at coordinate `q_at[i]` and its velocity at `v_at[i]`;
//! 1-dof and fixed links take one coordinate each (a fixed one stays 0), spherical
//! ones 4 and 3, free ones 7 and 6. In a group without multi-dof joints both are
//! `i`: row `i·lanes + member` is link `i`, as the passes read it.
//!
//! The link constants are kept once, in the lane layout the passes read: the members
//! are split into [`Segments`] — blocks of eight, then of four, then single members,
//! as far as the group's [`Simd`] path goes — and each segment holds its constants as
//! [`LinkConst`]s of its own lane type, link-major (`consts[i·blocks + b]` is link `i`
//! of block `b`). A single articulation is one segment of one member: an array of
//! per-link records.
//!
//! Each link frame is re-based at build time so that its joint axis is +z; inertias
//! and transforms are stored in those frames.
//!
//! [`ArticulationModel`]: crate::model::ArticulationModel

mod build;
mod limits;

pub(crate) use build::{build_groups, CHUNK_LINKS};
pub(crate) use limits::{EffortRow, LimitRow, LimitRows};

use crate::ecs::Entity;
use crate::joint::multi;
pub(crate) use crate::joint::multi::MultiScratch;
pub(crate) use crate::joint::z_aligned::LinkKind;
use crate::simd::Simd;
use crate::spatial::{
    ArticulatedInertia, Force, Lane, Motion, RigidInertia, Transform, F4, F8, M3,
};
use glam::DMat3;

/// Which optional joint components a group carries. Each selects a specialised
/// instance of the passes, so an absent component costs nothing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Features {
    /// Some link has an applied joint force.
    pub tau: bool,
    /// Some link has viscous damping.
    pub damping: bool,
    /// Some link has a joint spring.
    pub spring: bool,
    /// Some link has armature.
    pub armature: bool,
    /// Some link has an external force.
    pub external: bool,
    /// Some link has a joint limit. Its stop is folded into the spring and damper inputs
    /// (see [`LimitRows`]), which the group then holds whether or not `spring` and
    /// `damping` are set; the passes switch them on for the steps a stop is engaged.
    pub limit: bool,
}

/// Topology and membership of a group, shared by all its members.
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    /// Number of links per member.
    pub n: usize,
    /// Number of members (articulations) side by side.
    pub lanes: usize,
    /// The code path the group runs (never wider than the CPU allows).
    pub simd: Simd,
    /// Per link: the parent's scratch row, `parent + 1`, or 0 for the world (the
    /// parent's own state rows are block `parent`, its constants link `parent`).
    pub parent_block: Vec<usize>,
    /// Per link: how the passes treat it.
    pub kind: Vec<LinkKind>,
    /// Per link: some link has it as parent. A leaf's articulated inertia is its rigid
    /// inertia, set in the outward pass; any other link's is set by its first child.
    pub has_children: Vec<bool>,
    /// Per link: no later link shares its parent, so it is the first of its siblings
    /// to reach the parent in the inward pass, and sets the parent's articulated
    /// inertia (its rigid inertia plus this child's part) instead of adding to it.
    pub first_child: Vec<bool>,
    /// Optional components present.
    pub features: Features,
    /// Per link: its first configuration coordinate.
    pub q_at: Vec<usize>,
    /// Per link: its first velocity coordinate.
    pub v_at: Vec<usize>,
    /// Velocity coordinates per member.
    pub nv: usize,
    /// Per link: its index among the multi-dof links (their factor's scratch row);
    /// unused for other links.
    pub multi_at: Vec<usize>,
    /// Number of multi-dof links per member (0: the group has none).
    pub multi: usize,
    /// Per velocity coordinate: its link.
    pub v_link: Vec<usize>,
    /// Per configuration coordinate: its link.
    pub q_link: Vec<usize>,
    /// Link entity of link `i` of member `m`, at `i·lanes + m`.
    pub entity: Vec<Entity>,
    /// Per link and member (`i·lanes + m`), the rotation that re-based its frame
    /// (link axes = re-based axes · `rebaseᵀ`); kept only with external forces, whose
    /// points are given in the link's own frame.
    pub rebase: Vec<DMat3>,
    /// The mimic couplings (empty: none), the same in every member; their multipliers
    /// and offsets are per member, in [`MimicRows`].
    pub couplings: Vec<Coupling>,
    /// The couplings as pairs of siblings (see [`crate::aba::pairs`]), closing member
    /// descending: every coupling when each ties a leader to a follower of the same
    /// parent and no joint is in two; else empty, and the mimic pass runs them.
    pub pairs: Vec<Pair>,
    /// Where the outward pass sets a pair member's `q̈` to the pair's: each member of
    /// [`Self::pairs`] once, link ascending.
    pub pair_fixes: Vec<PairFix>,
}

/// A coupling whose leader and follower share a parent: one joint of one coordinate
/// (the leader's) over two bodies, `open` the member the inward pass reaches first
/// (the later link), `close` the other.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Pair {
    /// Index of the coupling (its multiplier's row in [`MimicRows`]).
    pub coupling: usize,
    pub open: usize,
    pub close: usize,
    /// The follower is the `open` member (else the `close` one).
    pub follower_opens: bool,
}

impl Pair {
    /// The pairs of `couplings` in a tree of `parents`, or none if some coupling is
    /// not a pair of siblings or some joint is in two couplings.
    pub fn of(parents: &[Option<usize>], couplings: &[Coupling]) -> (Vec<Pair>, Vec<PairFix>) {
        let mut taken = vec![false; parents.len()];
        let mut pairs = Vec::with_capacity(couplings.len());
        for (coupling, c) in couplings.iter().enumerate() {
            let (f, l) = (c.follower, c.leader);
            if parents[f] != parents[l] || taken[f] || taken[l] {
                return (Vec::new(), Vec::new());
            }
            (taken[f], taken[l]) = (true, true);
            pairs.push(Pair {
                coupling,
                open: f.max(l),
                close: f.min(l),
                follower_opens: f > l,
            });
        }
        pairs.sort_by_key(|p| std::cmp::Reverse(p.close));
        let mut fixes: Vec<PairFix> = (0..pairs.len())
            .flat_map(|pair| [true, false].map(|close| PairFix { pair, close }))
            .collect();
        fixes.sort_by_key(|f| f.link(&pairs));
        (pairs, fixes)
    }
}

/// One member of pair `pair` in the outward pass: its `close` member (which computes
/// the pair's `θ̈`) or its `open` one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct PairFix {
    pub pair: usize,
    pub close: bool,
}

impl PairFix {
    /// The member's link.
    pub fn link(&self, pairs: &[Pair]) -> usize {
        let p = &pairs[self.pair];
        if self.close {
            p.close
        } else {
            p.open
        }
    }
}

/// A pair's joint in the parent's frame, from the inward pass to the outward one:
/// `Ū = Σ wₓ·Xₓᵀ·Uₓ`, `1/D`, `ū = Σ wₓ·(uₓ − Uₓᵀ·cₓ)`, and the pair's `θ̈`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PairScratch<L: Lane> {
    pub u_col: Force<L>,
    pub d_inv: L,
    pub u: L,
    pub qdd: L,
}

impl<L: Lane> Default for PairScratch<L> {
    fn default() -> Self {
        Self {
            u_col: Force::zero(),
            d_inv: L::default(),
            u: L::default(),
            qdd: L::default(),
        }
    }
}

/// A mimic joint of the full tree the passes run: link `follower` moves as
/// `multiplier·q_leader + offset`, `leader` being no follower (both 1-dof links).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Coupling {
    pub follower: usize,
    pub leader: usize,
}

/// The couplings' numbers per member, and the passes' room for `M̃⁻¹·cⱼ`.
#[derive(Clone, Debug, Default)]
pub(crate) struct MimicRows {
    /// Multiplier of coupling `j` of member `m` at `j·lanes + m`.
    pub gain: Vec<f64>,
    /// Offset, as `gain`.
    pub offset: Vec<f64>,
    /// `M̃⁻¹·cⱼ` for coupling `j`: `nv·lanes` rows laid out as `q̈`, at `j·nv·lanes`.
    pub y: Vec<f64>,
}

impl MimicRows {
    /// Put every follower exactly where its leader says: `q_f = m·q_l + o`,
    /// `q̇_f = m·q̇_l`, `q̈_f = m·q̈_l` (the passes make `q̈` obey it to rounding, and
    /// integration would let `q` drift by it).
    pub fn project(&self, layout: &Layout, state: &mut ChainState) {
        let lanes = layout.lanes;
        for (j, c) in layout.couplings.iter().enumerate() {
            let (qf, ql) = (
                layout.q_at[c.follower] * lanes,
                layout.q_at[c.leader] * lanes,
            );
            let (vf, vl) = (
                layout.v_at[c.follower] * lanes,
                layout.v_at[c.leader] * lanes,
            );
            for m in 0..lanes {
                let (gain, offset) = (self.gain[j * lanes + m], self.offset[j * lanes + m]);
                state.q[qf + m] = gain * state.q[ql + m] + offset;
                state.qd[vf + m] = gain * state.qd[vl + m];
                state.qdd[vf + m] = gain * state.qdd[vl + m];
            }
        }
    }
}

impl Layout {
    /// The entity whose configuration is at row `k` of `q`.
    pub fn entity_of_q_row(&self, k: usize) -> Entity {
        self.entity[self.q_link[k / self.lanes] * self.lanes + k % self.lanes]
    }

    /// The entity whose velocity is at row `k` of `q̇` (and `q̈`, `τ`).
    pub fn entity_of_v_row(&self, k: usize) -> Entity {
        self.entity[self.v_link[k / self.lanes] * self.lanes + k % self.lanes]
    }

    /// `q ← base ⊕ h·v` (see [`crate::joint::lie::integrate`]) for every member, with
    /// `base` the current `q` when `None`: plain sums in a group without multi-dof
    /// joints.
    pub fn integrate(&self, q: &mut [f64], base: Option<&[f64]>, v: &[f64], h: f64) {
        if let Some(b) = base {
            q.copy_from_slice(b);
        }
        if self.multi == 0 {
            q.iter_mut().zip(v).for_each(|(q, v)| *q += h * v);
            return;
        }
        use crate::joint::lie::{se3_step, so3_step};
        use glam::{DQuat, DVec3};
        let lanes = self.lanes;
        for (i, &kind) in self.kind.iter().enumerate() {
            let (q0, v0) = (self.q_at[i] * lanes, self.v_at[i] * lanes);
            // Coordinate c of member m.
            let (qc, vc) = (|c: usize| q0 + c * lanes, |c: usize| v0 + c * lanes);
            for m in 0..lanes {
                let vec =
                    |c: usize| DVec3::new(v[vc(c) + m], v[vc(c + 1) + m], v[vc(c + 2) + m]) * h;
                let quat = |q: &[f64], c: usize| {
                    DQuat::from_xyzw(
                        q[qc(c) + m],
                        q[qc(c + 1) + m],
                        q[qc(c + 2) + m],
                        q[qc(c + 3) + m],
                    )
                };
                let store = |q: &mut [f64], c: usize, x: &[f64]| {
                    for (j, x) in x.iter().enumerate() {
                        q[qc(c + j) + m] = *x;
                    }
                };
                match kind {
                    LinkKind::Spherical => {
                        let r = so3_step(quat(q, 0), vec(0));
                        store(q, 0, &r.to_array());
                    }
                    LinkKind::Free => {
                        let p = DVec3::new(q[qc(0) + m], q[qc(1) + m], q[qc(2) + m]);
                        let (p, r) = se3_step(p, quat(q, 3), vec(0), vec(3));
                        store(q, 0, &p.to_array());
                        store(q, 3, &r.to_array());
                    }
                    _ => q[q0 + m] += h * v[v0 + m],
                }
            }
        }
    }

    /// `ξ ← dexp⁻¹_{−Θ}(ξ)` per multi-dof joint of every member (the tangent rate that
    /// Runge–Kutta stages combine; see [`crate::joint::lie::dexpinv`]); nothing in a
    /// group without multi-dof joints.
    #[allow(clippy::needless_range_loop)] // as in `integrate`
    pub fn dexpinv(&self, theta: &[f64], xi: &mut [f64]) {
        if self.multi == 0 {
            return;
        }
        let lanes = self.lanes;
        let (mut t, mut x) = ([0.0; 6], [0.0; 6]);
        for (i, &kind) in self.kind.iter().enumerate() {
            if !kind.is_multi() {
                continue;
            }
            let (v0, nv) = (self.v_at[i] * lanes, kind.v_rows());
            for m in 0..lanes {
                for c in 0..nv {
                    t[c] = theta[v0 + c * lanes + m];
                    x[c] = xi[v0 + c * lanes + m];
                }
                crate::joint::lie::dexpinv(multi_kind(kind), &t[..nv], &mut x[..nv]);
                for c in 0..nv {
                    xi[v0 + c * lanes + m] = x[c];
                }
            }
        }
    }
}

/// The joint kind of a multi-dof link kind.
fn multi_kind(kind: LinkKind) -> crate::joint::JointKind {
    if kind == LinkKind::Free {
        crate::joint::JointKind::Free
    } else {
        crate::joint::JointKind::Spherical
    }
}

/// Constants of one link, in its re-based frame, for one member or `L::WIDTH`
/// members side by side.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct LinkConst<L: Lane = f64> {
    /// Transform from the parent frame to this link's frame at `q = 0`.
    pub x_tree: Transform<L>,
    /// The link's rigid-body inertia about its frame origin (the starting value of
    /// `Iᴬ` every step).
    pub inertia: RigidInertia<L>,
}

impl<L: Lane> LinkConst<L> {
    /// Lane `l` of `self` is `lane(l)`.
    fn from_lanes(lane: impl Fn(usize) -> LinkConst) -> Self {
        let f = |get: &dyn Fn(&LinkConst) -> f64| L::from_fn(|l| get(&lane(l)));
        let v = |get: &dyn Fn(&LinkConst) -> crate::spatial::V3| {
            crate::spatial::V3::new(f(&|c| get(c).x), f(&|c| get(c).y), f(&|c| get(c).z))
        };
        LinkConst {
            x_tree: Transform {
                e: crate::spatial::M3::from_cols(
                    v(&|c| c.x_tree.e.x_axis),
                    v(&|c| c.x_tree.e.y_axis),
                    v(&|c| c.x_tree.e.z_axis),
                ),
                r: v(&|c| c.x_tree.r),
            },
            inertia: RigidInertia {
                mass: f(&|c| c.inertia.mass),
                h: v(&|c| c.inertia.h),
                i_o: crate::spatial::Sym3 {
                    xx: f(&|c| c.inertia.i_o.xx),
                    yy: f(&|c| c.inertia.i_o.yy),
                    zz: f(&|c| c.inertia.i_o.zz),
                    xy: f(&|c| c.inertia.i_o.xy),
                    xz: f(&|c| c.inertia.i_o.xz),
                    yz: f(&|c| c.inertia.i_o.yz),
                },
            },
        }
    }
}

/// Per-step quantities of one link of the member (or block of members) being
/// computed, in Featherstone's names. A group holds `n + 1` of these per lane width
/// it uses, row 0 for the world: the passes run one block at a time, so its scratch
/// stays in cache across all three passes while the constants and state stream by.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LinkScratch<L: Lane = f64> {
    /// `sin q` and `cos q` (read for revolute joints only).
    pub sin_q: L,
    pub cos_q: L,
    /// `X_up`: parent frame → link frame at the current q.
    pub x_up: Transform<L>,
    /// Link velocity `v`.
    pub v: Motion<L>,
    /// Velocity-product acceleration `c = v ×m (S q̇)`.
    pub c: Motion<L>,
    /// Articulated inertia `Iᴬ`.
    pub ia: ArticulatedInertia<L>,
    /// Articulated bias force `pᴬ`.
    pub pa: Force<L>,
    /// `1 / D` with `D = Sᵀ·U` (+ armature); `U = Iᴬ·S` is a column of `ia`.
    pub d_inv: L,
    /// `u = τ − Sᵀ·pᴬ`.
    pub u: L,
    /// Link acceleration `a`.
    pub a: Motion<L>,
}

impl<L: Lane> Default for LinkScratch<L> {
    fn default() -> Self {
        Self {
            sin_q: L::default(),
            cos_q: L::default(),
            x_up: Transform::default(),
            v: Motion::zero(),
            c: Motion::zero(),
            ia: ArticulatedInertia::default(),
            pa: Force::zero(),
            d_inv: L::default(),
            u: L::default(),
            a: Motion::zero(),
        }
    }
}

/// The members of a group that run `L::WIDTH` at a time, and their constants.
#[derive(Clone, Debug, Default)]
pub(crate) struct Segment<L: Lane> {
    /// The segment's first member.
    pub first: usize,
    /// Number of blocks of `L::WIDTH` members.
    pub blocks: usize,
    /// `consts[i·blocks + b]`: link `i` of block `b`.
    pub consts: Vec<LinkConst<L>>,
    /// `leaf_d_inv[multi_at[i]·blocks + b]`: for a spherical or free link `i` without
    /// children, its joint's `D⁻¹` when undamped (see [`multi::leaf_d_inv`]); zeros for
    /// other multi-dof links.
    pub leaf_d_inv: Vec<[[L; 6]; 6]>,
}

impl<L: Lane> Segment<L> {
    /// Members `first..first + blocks·L::WIDTH` of `all` (indexed `[member][link]`),
    /// whose links are of `kind` and have children where `has_children` says.
    fn new(
        first: usize,
        blocks: usize,
        all: &[&[LinkConst]],
        kind: &[LinkKind],
        has_children: &[bool],
    ) -> Self {
        let n = all.first().map_or(0, |m| m.len());
        let leaf_d_inv = (0..n)
            .filter(|&i| kind[i].is_multi())
            .flat_map(|i| {
                (0..blocks).map(move |b| {
                    let m = first + b * L::WIDTH;
                    let lane = |l: usize| match has_children[i] {
                        true => [[0.0; 6]; 6],
                        false => {
                            multi::leaf_d_inv(kind[i] == LinkKind::Free, &all[m + l][i].inertia)
                        }
                    };
                    let lanes: Vec<_> = (0..L::WIDTH).map(lane).collect();
                    std::array::from_fn(|r| std::array::from_fn(|c| L::from_fn(|l| lanes[l][r][c])))
                })
            })
            .collect();
        // Link-major: link i of every block, then link i + 1.
        let consts = (0..n)
            .flat_map(|i| {
                (0..blocks).map(move |b| {
                    let m = first + b * L::WIDTH;
                    LinkConst::from_lanes(|l| all[m + l][i])
                })
            })
            .collect();
        Self {
            first,
            blocks,
            consts,
            leaf_d_inv,
        }
    }

    /// One past the segment's last member.
    pub fn end(&self) -> usize {
        self.first + self.blocks * L::WIDTH
    }
}

/// A group's members by lane width, widest first: `eight`, then `four`, then `one`
/// (each segment is empty where the group's [`Simd`] path or size leaves it no
/// members).
#[derive(Clone, Debug, Default)]
pub(crate) struct Segments {
    pub eight: Segment<F8>,
    pub four: Segment<F4>,
    pub one: Segment<f64>,
}

/// The per-step scratch of one lane width: `n + 1` link rows, a factor row per
/// multi-dof link, and `n + 1` world rotations where external forces need them (each
/// empty where unused).
#[derive(Clone, Debug, Default)]
pub(crate) struct LaneScratch<L: Lane> {
    pub links: Vec<LinkScratch<L>>,
    pub multi: Vec<MultiScratch<L>>,
    /// `E` from world to link coordinates, row 0 the world's.
    pub world_rot: Vec<M3<L>>,
    /// The mimic couplings' `k×k` system and right side, `k·(k + 1)` entries (empty
    /// without couplings).
    pub mimic: Vec<L>,
    /// One row per pair of siblings ([`Layout::pairs`]).
    pub pairs: Vec<PairScratch<L>>,
}

impl<L: Lane> LaneScratch<L> {
    /// Scratch for a group of `layout`'s shape (`couplings` mimic couplings, `pairs`
    /// of them pairs of siblings), or nothing when `used` is false.
    pub fn new(
        layout_n: usize,
        multi: usize,
        external: bool,
        (couplings, pairs): (usize, usize),
        used: bool,
    ) -> Self {
        if !used {
            return Self::default();
        }
        Self {
            links: vec![Default::default(); layout_n + 1],
            multi: vec![Default::default(); multi],
            world_rot: if external {
                vec![M3::identity(); layout_n + 1]
            } else {
                Vec::new()
            },
            mimic: vec![L::default(); couplings * (couplings + 1)],
            pairs: vec![PairScratch::default(); pairs],
        }
    }
}

/// The scratch of each lane width (each empty where its segment has no members).
#[derive(Clone, Debug, Default)]
pub(crate) struct ScratchRows {
    pub eight: LaneScratch<F8>,
    pub four: LaneScratch<F4>,
    pub one: LaneScratch<f64>,
}

/// A lane type the passes run with: where its segment and scratch live in a group.
pub(crate) trait GroupLane: Lane {
    /// The group's segment of this width.
    fn segment(s: &Segments) -> &Segment<Self>;
    /// The group's scratch of this width.
    fn scratch(s: &mut ScratchRows) -> &mut LaneScratch<Self>;
}

macro_rules! group_lane {
    ($t:ty, $field:ident) => {
        impl GroupLane for $t {
            #[inline(always)]
            fn segment(s: &Segments) -> &Segment<Self> {
                &s.$field
            }
            #[inline(always)]
            fn scratch(s: &mut ScratchRows) -> &mut LaneScratch<Self> {
                &mut s.$field
            }
        }
    };
}
group_lane!(F8, eight);
group_lane!(F4, four);
group_lane!(f64, one);

/// Joint state by row: `q` has `nq·lanes` rows, `qd` and `qdd` `nv·lanes` (fixed
/// rows stay 0).
#[derive(Clone, Debug, Default)]
pub(crate) struct ChainState {
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
}

/// Optional joint inputs by velocity row; each is empty unless its feature is on.
#[derive(Clone, Debug, Default)]
pub(crate) struct JointInputs {
    pub tau: Vec<f64>,
    pub damping: Vec<f64>,
    pub stiffness: Vec<f64>,
    pub rest: Vec<f64>,
    pub armature: Vec<f64>,
    /// External forces: component `c` of link `i` of member `m` at
    /// `(i·EXTERNAL + c)·lanes + m`, the components being the world-frame force and
    /// torque and the point in the re-based link frame.
    pub external: Vec<f64>,
}

/// Components per link of [`JointInputs::external`]: force, torque, point.
pub(crate) const EXTERNAL: usize = 9;

/// One group of same-topology articulations and everything the passes need.
#[derive(Clone, Debug)]
pub(crate) struct ChainGroup {
    pub layout: Layout,
    /// The link constants, once, by lane width.
    pub segments: Segments,
    pub inputs: JointInputs,
    pub state: ChainState,
    pub scratch: ScratchRows,
    /// The state before the step in progress, to put back if it fails.
    pub saved: ChainState,
    /// The limited joints' stops (filled by the world, which knows the components).
    pub limits: LimitRows,
    /// The mimic couplings' numbers and work rows.
    pub mimic: MimicRows,
}

impl ChainGroup {
    /// Remember the current state (no allocation: the buffers have their size).
    pub fn save_state(&mut self) {
        self.saved.q.copy_from_slice(&self.state.q);
        self.saved.qd.copy_from_slice(&self.state.qd);
        self.saved.qdd.copy_from_slice(&self.state.qdd);
    }

    /// Put the followers of mimic couplings exactly on their leaders (see
    /// [`MimicRows::project`]); nothing in a group without couplings.
    pub fn project_mimic(&mut self) {
        if !self.layout.couplings.is_empty() {
            self.mimic.project(&self.layout, &mut self.state);
        }
    }

    /// Go back to the state of the last [`Self::save_state`].
    pub fn restore_state(&mut self) {
        self.state.q.copy_from_slice(&self.saved.q);
        self.state.qd.copy_from_slice(&self.saved.qd);
        self.state.qdd.copy_from_slice(&self.saved.qdd);
    }

    /// The first row whose `values` entry is not finite, if any.
    ///
    /// One pass that adds up `v·0` (NaN exactly where `v` is ±∞ or NaN, so no false
    /// alarm from finite values that would overflow a plain sum) into four independent
    /// sums, which the compiler keeps in vector registers: a single running sum would
    /// be a chain of dependent adds, ~4 cycles each, a noticeable part of a step of
    /// 1024 double pendulums. The search runs only on failure.
    pub fn first_non_finite(values: &[f64]) -> Option<usize> {
        if values.len() < 8 {
            return values.iter().position(|v| !v.is_finite());
        }
        let chunks = values.chunks_exact(4);
        let mut sum = chunks.remainder().iter().fold(0.0, |s, v| s + v * 0.0);
        let mut acc = [0.0f64; 4];
        for chunk in chunks {
            for (a, v) in acc.iter_mut().zip(chunk) {
                *a += v * 0.0;
            }
        }
        sum += (acc[0] + acc[1]) + (acc[2] + acc[3]);
        if sum == 0.0 {
            return None;
        }
        values.iter().position(|v| !v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::{ChainGroup, Coupling, Pair, PairFix};

    #[test]
    fn couplings_are_pairs_only_when_every_one_ties_two_siblings_once() {
        // 0 → {1, 2, 3}, 3 → {4, 5}, and 6 a second root beside 0.
        let parents = [None, Some(0), Some(0), Some(0), Some(3), Some(3), None];
        let c = |follower, leader| Coupling { follower, leader };
        let (pairs, fixes) = Pair::of(&parents, &[c(2, 1), c(4, 5), c(0, 6)]);
        let pair = |coupling, open, close, follower_opens| Pair {
            coupling,
            open,
            close,
            follower_opens,
        };
        assert_eq!(
            pairs,
            [
                pair(1, 5, 4, false),
                pair(0, 2, 1, true),
                pair(2, 6, 0, false)
            ]
        );
        let fix = |pair, close| PairFix { pair, close };
        assert_eq!(
            fixes,
            [
                fix(2, true),
                fix(1, true),
                fix(1, false),
                fix(0, true),
                fix(0, false),
                fix(2, false)
            ]
        );
        // A follower below its leader, across branches, or a leader with two followers.
        for couplings in [vec![c(4, 3)], vec![c(4, 1)], vec![c(2, 1), c(3, 1)]] {
            assert_eq!(Pair::of(&parents, &couplings), (Vec::new(), Vec::new()));
        }
    }

    #[test]
    fn first_non_finite_finds_each_kind_anywhere_and_ignores_huge_finite_values() {
        // Sums of these would overflow to ∞; v·0 does not.
        let mut values = vec![f64::MAX; 21];
        assert_eq!(ChainGroup::first_non_finite(&values), None);
        assert_eq!(ChainGroup::first_non_finite(&[]), None);
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            // In the chunked part and in the remainder.
            for at in [0, 7, 8, 15, 16, 20] {
                values[at] = bad;
                assert_eq!(
                    ChainGroup::first_non_finite(&values),
                    Some(at),
                    "{bad} at {at}"
                );
                values[at] = -1.0;
            }
        }
    }
}
