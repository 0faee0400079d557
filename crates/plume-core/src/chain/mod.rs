//! The flattened chain buffers that the three passes stream over.
//!
//! The chain builder ([`build`]) turns each articulation's [`ArticulationModel`] into
//! per-link records in parent-before-child order, once per structural change of the
//! world (never per step). Articulations with the same topology (same parent array,
//! same joint kinds) and the same optional components share one [`ChainGroup`], laid
//! out *link-major*: row `k = (i + 1)·lanes + lane` holds link `i` of member `lane`,
//! so the same link of every member sits side by side — the layout a batched SIMD pass
//! needs. Rows `0..lanes` stand for the fixed world (zero velocity, gravity as base
//! acceleration), so no pass special-cases a root when reading its parent.
//!
//! Where the four-lane passes apply (`aba::wide`), the group also keeps a [`Wide`]
//! copy of its constants, transposed so that one load fetches a quantity of four
//! members.
//!
//! Each link frame is re-based at build time so that its joint axis is +z
//! ([`crate::joint::x_up_z`]); inertias and transforms are stored in those frames.
//!
//! [`ArticulationModel`]: crate::model::ArticulationModel

mod build;

pub(crate) use build::build_groups;

use crate::ecs::Entity;
use crate::joint::JointKind;
use crate::spatial::lanes::{Ia, Sv, F4, M3, S3, V3};
use crate::spatial::{ArticulatedInertia, Force, Motion, RigidInertia, Transform};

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
}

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
}

impl LinkKind {
    /// The joint kind this refines.
    pub fn joint(self) -> JointKind {
        match self {
            LinkKind::RevoluteAligned | LinkKind::Revolute => JointKind::Revolute,
            LinkKind::Prismatic => JointKind::Prismatic,
            LinkKind::Fixed => JointKind::Fixed,
        }
    }
}

/// Topology and membership of a group, shared by all its members.
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    /// Number of links per member.
    pub n: usize,
    /// Number of members (articulations) side by side.
    pub lanes: usize,
    /// Per link: parent row block, `parent + 1`, or 0 for the world.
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
    /// Link entity at row `k` (world rows hold the first member's root, unused).
    pub entity: Vec<Entity>,
}

impl Layout {
    /// Rows in every per-link array: the world block plus one block per link.
    pub fn rows(&self) -> usize {
        (self.n + 1) * self.lanes
    }
}

/// Constants of one link row, in its re-based frame.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LinkConst {
    /// Transform from the parent frame to this link's frame at `q = 0`.
    pub x_tree: Transform,
    /// The link's rigid-body inertia about its frame origin (the starting value of
    /// `Iᴬ` every step).
    pub inertia: RigidInertia,
}

/// Per-step quantities of one link of the member being computed (Featherstone's
/// names). A group holds `n + 1` of these, row 0 for the world: the passes run member
/// by member, so the scratch of one member stays in cache across all three passes
/// while the group's constants and state stream by.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct LinkScratch {
    /// `X_up`: parent frame → link frame at the current q.
    pub x_up: Transform,
    /// Link velocity `v`.
    pub v: Motion,
    /// Velocity-product acceleration `c = v ×m (S q̇)`.
    pub c: Motion,
    /// Articulated inertia `Iᴬ`.
    pub ia: ArticulatedInertia,
    /// Articulated bias force `pᴬ`.
    pub pa: Force,
    /// `1 / D` with `D = Sᵀ·U` (+ armature); `U = Iᴬ·S` is a column of `ia`.
    pub d_inv: f64,
    /// `u = τ − Sᵀ·pᴬ`.
    pub u: f64,
    /// Link acceleration `a`.
    pub a: Motion,
}

/// Constants of one link of four members (lanes `4b..4b + 4`), lane-wise: the
/// [`LinkConst`]s of those rows, transposed so that the four-lane passes load each
/// quantity of the four members with one instruction.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct WideConst {
    /// `E_tree` (read only for [`LinkKind::Revolute`]).
    pub e: M3,
    /// `r_tree`.
    pub r: V3,
    /// Mass.
    pub mass: F4,
    /// First mass moment.
    pub h: V3,
    /// Rotational inertia about the frame origin.
    pub i_o: S3,
}

/// Per-step quantities of one link of four members (as [`LinkScratch`]).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct WideScratch {
    /// `cos q`, `sin q`.
    pub cos: F4,
    pub sin: F4,
    /// `X_up`'s rotation (only for [`LinkKind::Revolute`]; an aligned link's is
    /// `Rz(q)ᵀ`, from `cos` and `sin`).
    pub e: M3,
    pub v: Sv,
    pub c: Sv,
    pub ia: Ia,
    pub pa: Sv,
    pub d_inv: F4,
    pub u: F4,
    pub a: Sv,
}

/// The four-lane copy of a group's constants and its scratch, for groups the
/// four-lane passes handle (`aba::wide`): members `0..4·blocks` go four at a time,
/// the rest one at a time.
#[derive(Clone, Debug)]
pub(crate) struct Wide {
    /// Number of four-member blocks.
    pub blocks: usize,
    /// Row `(i + 1)·blocks + b`: link `i` of block `b`; rows `0..blocks` are the world.
    pub consts: Vec<WideConst>,
    /// Row `i + 1` for link `i` of the block in hand, row 0 for the world.
    pub scratch: Vec<WideScratch>,
}

/// Joint state by row (world and fixed rows stay 0).
#[derive(Clone, Debug, Default)]
pub(crate) struct ChainState {
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
}

/// Optional joint inputs by row; each is empty unless its feature is on.
#[derive(Clone, Debug, Default)]
pub(crate) struct JointInputs {
    pub tau: Vec<f64>,
    pub damping: Vec<f64>,
    pub stiffness: Vec<f64>,
    pub rest: Vec<f64>,
    pub armature: Vec<f64>,
}

/// One group of same-topology articulations and everything the passes need.
#[derive(Clone, Debug)]
pub(crate) struct ChainGroup {
    pub layout: Layout,
    pub consts: Vec<LinkConst>,
    pub inputs: JointInputs,
    pub state: ChainState,
    /// Row `i + 1` for link `i` of the member in hand, row 0 for the world.
    pub scratch: Vec<LinkScratch>,
    /// The state before the step in progress, to put back if it fails.
    pub saved: ChainState,
    /// The four-lane copy, where the four-lane passes apply.
    pub wide: Option<Wide>,
}

impl ChainGroup {
    /// Remember the current state (no allocation: the buffers have their size).
    pub fn save_state(&mut self) {
        self.saved.q.copy_from_slice(&self.state.q);
        self.saved.qd.copy_from_slice(&self.state.qd);
        self.saved.qdd.copy_from_slice(&self.state.qdd);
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
        if values.len() >= 4 {
            let mut acc = [0.0f64; 4];
            for chunk in chunks {
                for (a, v) in acc.iter_mut().zip(chunk) {
                    *a += v * 0.0;
                }
            }
            sum += (acc[0] + acc[1]) + (acc[2] + acc[3]);
        }
        if sum == 0.0 {
            return None;
        }
        values.iter().position(|v| !v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::ChainGroup;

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
