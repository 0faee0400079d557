//! Derivatives of forward dynamics: `∂q̈/∂q`, `∂q̈/∂q̇` and `∂q̈/∂τ = M⁻¹`, analytically.
//!
//! Why: trajectory optimisation, MPC and implicit integrators need them, and finite
//! differences cost `2·nv` forward solves per matrix and lose half the digits.
//!
//! How (Carpentier & Mansard 2018, as Pinocchio's `computeABADerivatives`): forward
//! dynamics solves `ID(q, q̇, q̈) = τ + passive(q, q̇)`, with `ID` inverse dynamics
//! (RNEA, armature and external forces included). Differentiating that identity at
//! the solution `q̈`,
//!
//! ```text
//! ∂q̈/∂q = −M⁻¹·(∂ID/∂q + K),   ∂q̈/∂q̇ = −M⁻¹·(∂ID/∂q̇ + B),   ∂q̈/∂τ = M⁻¹,
//! ```
//!
//! with `K`, `B` the joint springs' stiffnesses and the dampers on the diagonal
//! (`passive = −B·q̇ − K·(q − rest)`; an engaged joint-limit stop is one more spring
//! and damper). `M`, `h` and then `∂ID/∂q`, `∂ID/∂q̇` at q̈ come from four sweeps over
//! the tree (`sweeps`, O(n·depth)), `M⁻¹` and the two products from a dense Cholesky
//! solve (`solve`, O(n³), since a chain's `M⁻¹` is dense; with fused multiply-adds
//! where the CPU has them).
//!
//! Conventions: row `i` of each matrix belongs to `q̈ᵢ`, column `j` to the `j`-th
//! velocity coordinate. For spherical and free joints `∂/∂q` is taken in the tangent
//! space, `∂q̈(q ⊕ δ)/∂δ` at `δ = 0` with `⊕` = [`crate::joint::lie::integrate`]
//! (Pinocchio's convention), so every matrix is `nv × nv`. External forces are held
//! fixed in the world, where the world holds them. With mimic joints the matrices are
//! over the independent joints: the full tree's, reduced by the coupling `G`
//! (`Gᵀ·∂ID·G`, `Gᵀ·M·G`).
//!
//! Effort limits: `M⁻¹` is `∂q̈/∂τ` for the τ the passes apply; a τ held at its
//! effort limit does not move q̈ at all, which these matrices do not show.

mod solve;
mod sweeps;

pub(crate) use solve::{lu_factor, lu_solve};

use crate::model::ArticulationModel;
use crate::simd::Simd;
use crate::StateError;
use glam::DVec3;
use sweeps::Sweeps;

/// `∂q̈/∂q`, `∂q̈/∂q̇` and `M⁻¹` at one state, row-major `nv × nv` (row `i` is `q̈ᵢ`).
#[derive(Clone, Debug, PartialEq)]
pub struct Derivatives {
    /// Velocity coordinates (rows and columns of each matrix).
    pub nv: usize,
    /// q̈ at the state, the point the derivatives are taken at.
    pub qdd: Vec<f64>,
    /// `∂q̈/∂q` (tangent space for spherical and free joints).
    pub ddq_dq: Vec<f64>,
    /// `∂q̈/∂q̇`.
    pub ddq_dqd: Vec<f64>,
    /// `M⁻¹ = ∂q̈/∂τ`.
    pub minv: Vec<f64>,
}

impl Derivatives {
    /// Entry `(i, j)` of `m`, one of this struct's matrices.
    pub fn at(&self, m: &[f64], i: usize, j: usize) -> f64 {
        m[i * self.nv + j]
    }
}

/// A joint-limit stop engaged at the state: a spring of `stiffness` with its rest at
/// the end and a damper, on velocity coordinate `v` (see [`crate::JointLimit`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Stop {
    pub v: usize,
    pub stiffness: f64,
    pub damping: f64,
    pub rest: f64,
}

/// The derivatives of forward dynamics of `model` at `(q, q̇)` under applied joint
/// forces `tau` (nv entries, as [`ArticulationModel::applied_forces`] gives them),
/// gravity `gravity` and the model's external forces, damping, springs and armature.
///
/// # Errors
/// [`StateError::Length`] if a slice does not fit the model, and
/// [`StateError::Invalid`] if `M(q)` is not positive definite (a subtree without mass
/// at the end of a chain).
///
/// # Example
/// ```
/// use glam::DVec3;
/// use plume_core::{derivatives, ArticulationSpec, Body, Joint, LinkSpec, World};
///
/// // A point mass on a massless rod of length 1: q̈ = −g·sin q.
/// let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
/// let body = Body::new(1.0, DVec3::new(0.0, -1.0, 0.0), glam::DMat3::ZERO);
/// let spec = ArticulationSpec::new().link(LinkSpec::new("bob", body, Joint::revolute(DVec3::Z)));
/// let id = world.add_articulation(&spec).unwrap();
/// world.set_q(id, &[0.3]).unwrap();
/// let d = world.derivatives(id).unwrap();
/// assert!((d.ddq_dq[0] + 9.81 * 0.3f64.cos()).abs() < 1e-12); // ∂q̈/∂q = −g·cos q
/// assert!((d.minv[0] - 1.0).abs() < 1e-12); // M = m·l² = 1
/// # let _ = derivatives::aba_derivatives;
/// ```
pub fn aba_derivatives(
    model: &ArticulationModel,
    gravity: DVec3,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<Derivatives, StateError> {
    derivatives_with_stops(model, gravity, q, qd, tau, &[])
}

/// [`aba_derivatives`] with engaged joint-limit stops.
pub(crate) fn derivatives_with_stops(
    model: &ArticulationModel,
    gravity: DVec3,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    stops: &[Stop],
) -> Result<Derivatives, StateError> {
    for (quantity, got, expected) in [
        ("q", q.len(), model.nq),
        ("qd", qd.len(), model.nv),
        ("tau", tau.len(), model.nv),
    ] {
        if got != expected {
            return Err(StateError::Length {
                quantity,
                expected,
                got,
            });
        }
    }
    let n = model.nv;
    let fused = Simd::detected() >= Simd::Scalar;
    let full = model.has_mimic().then(|| model.without_mimic());
    // The tree to sweep: the full one with mimic joints, reduced by G afterwards
    // (q_full = G·q + o, q̇_full = G·q̇).
    let (tree, q_tree, qd_tree) = match &full {
        Some(full) => (full, model.full_q(q), model.full_v(qd)),
        None => (model, q.to_vec(), qd.to_vec()),
    };
    let g = full.as_ref().map(|f| coupling(model, f.nv));
    let mut sweeps = Sweeps::new(tree, gravity, &q_tree, &qd_tree);
    let (mass, bias) = match &g {
        Some(g) => (reduce(&sweeps.mass, g, n), reduce_vec(&sweeps.bias, g, n)),
        None => (
            std::mem::take(&mut sweeps.mass),
            std::mem::take(&mut sweeps.bias),
        ),
    };

    // q̈ = M⁻¹·(τ + passive − h).
    let minv = solve::spd_inverse(&mass, n, fused).map_err(|(j, d)| StateError::Invalid {
        quantity: "M(q)",
        message: format!(
            "the mass matrix is not positive definite (pivot {j} is {d:e}): \
             some joint moves no mass"
        ),
    })?;
    let mut force = model.passive_forces(q, qd);
    for (f, (t, h)) in force.iter_mut().zip(tau.iter().zip(&bias)) {
        *f += t - h;
    }
    for s in stops {
        force[s.v] -= s.stiffness * (q_of(model, q, s.v) - s.rest) + s.damping * qd[s.v];
    }
    let qdd = mat_vec(&minv, &force, n);

    // ∂ID/∂(q, q̇) + (K, B) at q̈.
    let qdd_tree = match &full {
        Some(_) => model.full_v(&qdd),
        None => qdd.clone(),
    };
    let mut d = sweeps.derivatives(&qdd_tree);
    add_passive_slopes(tree, &mut d.dq, &mut d.dqd);
    let (mut dq, mut dqd) = match &g {
        Some(g) => (reduce(&d.dq, g, n), reduce(&d.dqd, g, n)),
        None => (d.dq, d.dqd),
    };
    for s in stops {
        dq[s.v * n + s.v] += s.stiffness;
        dqd[s.v * n + s.v] += s.damping;
    }
    let (ddq_dq, ddq_dqd) = solve::neg_products(&minv, &dq, &dqd, n, fused);
    Ok(Derivatives {
        nv: n,
        qdd,
        ddq_dq,
        ddq_dqd,
        minv,
    })
}

/// What a Newton iteration on forward dynamics needs of a tree without mimic joints
/// at `(q, q̇, q̈)`, all row-major `nv × nv`: `M` (armature included), and the slopes
/// of the joint-space force balance `ID(q, q̇, q̈) − passive(q, q̇)`, `∂ID/∂q + K` and
/// `∂ID/∂q̇ + B`. Then `∂q̈/∂q = −M⁻¹·dq` and `∂q̈/∂q̇ = −M⁻¹·dqd`; an implicit
/// integrator solves with `M` and these instead of forming `M⁻¹`.
pub(crate) struct Slopes {
    pub mass: Vec<f64>,
    pub dq: Vec<f64>,
    pub dqd: Vec<f64>,
}

/// [`Slopes`] of `tree` (no mimic joints; its damping, springs, armature and external
/// forces as they are meant to act) at `(q, q̇)` and the q̈ forward dynamics gave there.
pub(crate) fn slopes(
    tree: &ArticulationModel,
    gravity: DVec3,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Slopes {
    let mut sweeps = Sweeps::new(tree, gravity, q, qd);
    let mass = std::mem::take(&mut sweeps.mass);
    let mut d = sweeps.derivatives(qdd);
    add_passive_slopes(tree, &mut d.dq, &mut d.dqd);
    Slopes {
        mass,
        dq: d.dq,
        dqd: d.dqd,
    }
}

/// Adds `K` and `B`, `−∂passive/∂q` and `−∂passive/∂q̇` (the joints' springs and
/// dampers, on the diagonal), to `dq` and `dqd` (row-major `nv × nv`).
fn add_passive_slopes(model: &ArticulationModel, dq: &mut [f64], dqd: &mut [f64]) {
    let n = model.nv;
    for l in &model.links {
        let Some(j) = l.v_index else { continue };
        for (c, b) in l.damping.iter().flatten().enumerate() {
            dqd[(j + c) * n + j + c] += b;
        }
        if let Some(s) = l.spring {
            dq[j * n + j] += s.stiffness;
        }
    }
}

/// The configuration of the 1-dof joint at velocity coordinate `v`.
fn q_of(model: &ArticulationModel, q: &[f64], v: usize) -> f64 {
    let l = model.links.iter().find(|l| l.v_index == Some(v));
    l.and_then(|l| l.q_index).map_or(0.0, |iq| q[iq])
}

/// `G` (row-major `nv_full × nv`): column `j` is the full tree's velocity when the
/// independent joint `j` moves at 1.
fn coupling(model: &ArticulationModel, nv_full: usize) -> Vec<f64> {
    let n = model.nv;
    let mut g = vec![0.0; nv_full * n];
    for j in 0..n {
        let mut e = vec![0.0; n];
        e[j] = 1.0;
        for (r, x) in model.full_v(&e).into_iter().enumerate() {
            g[r * n + j] = x;
        }
    }
    g
}

/// `Gᵀ·A·G` for `A` the full tree's `nv_full × nv_full` matrix.
pub(crate) fn reduce(a: &[f64], g: &[f64], n: usize) -> Vec<f64> {
    let nf = g.len() / n.max(1);
    let mut out = vec![0.0; n * n];
    for r in 0..nf {
        for c in 0..nf {
            let arc = a[r * nf + c];
            if arc == 0.0 {
                continue;
            }
            for i in 0..n {
                let gri = g[r * n + i];
                if gri != 0.0 {
                    for j in 0..n {
                        out[i * n + j] += gri * arc * g[c * n + j];
                    }
                }
            }
        }
    }
    out
}

/// `Gᵀ·x` for `x` a vector over the full tree.
fn reduce_vec(x: &[f64], g: &[f64], n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| x.iter().enumerate().map(|(r, xr)| g[r * n + i] * xr).sum())
        .collect()
}

fn mat_vec(m: &[f64], x: &[f64], n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            m[i * n..(i + 1) * n]
                .iter()
                .zip(x)
                .map(|(a, b)| a * b)
                .sum()
        })
        .collect()
}
