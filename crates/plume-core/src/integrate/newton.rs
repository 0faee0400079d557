//! Newton's method for the implicit Runge–Kutta schemes, with the analytical Jacobian.
//!
//! Implicit midpoint, backward Euler and 2-stage Gauss–Legendre are collocation
//! methods on `(q, q̇)` with a Butcher matrix `a` ([`Tableau`]). Their unknowns are
//! the stage velocities `Vᵢ`, at the stage configurations `Qᵢ = q₀ ⊕ h·Σⱼ aᵢⱼVⱼ`:
//!
//! ```text
//! Rᵢ(V) = Vᵢ − q̇₀ − h·Σⱼ aᵢⱼ·q̈(Qⱼ, Vⱼ) = 0.
//! ```
//!
//! With `K = ∂ID/∂q + K_spring` and `B = ∂ID/∂q̇ + D` (the slopes of the force balance,
//! [`crate::derivatives`]), `∂q̈/∂q = −M⁻¹·K` and `∂q̈/∂q̇ = −M⁻¹·B`. Taking them at
//! one point for every stage (simplified Newton),
//!
//! ```text
//! ∂R/∂V = (I ⊗ M)⁻¹·N,   N = I ⊗ M + h·a ⊗ B + h²·a² ⊗ K,
//! ```
//!
//! and a Newton step is `Δ = −N⁻¹·(I ⊗ M)·R`: one dense LU of `N` (`s·nv` square) per
//! articulation, O((s·nv)³), and no `M⁻¹`. For one stage, `a = [θ]`: `N = M + θh·B +
//! (θh)²·K` (θ = ½ midpoint, 1 Euler). Below [`ANALYTIC_FROM`] unknowns the one-stage
//! schemes form `∂R/∂V` by forward differences instead (`n + 1` evaluations cost less
//! than the sweeps there). A step's iteration starts from the matrices the world's
//! last step converged with when h, the scheme and the unknowns are the same and
//! nothing but τ was written since (simplified Newton across steps: forming them
//! costs O(n³), an iteration O(n²)); else it forms them where it starts, at the last
//! stage's point. It forms them again at the current iterate whenever an iteration
//! fails to halve the update or needs a shorter step, and takes an update from
//! matrices not formed in that iteration (kept from the last step, or formed earlier
//! in this one) as converged only when it is at most half the one before (the first
//! update from kept matrices never: they were formed at another state); each step is
//! shortened by
//! backtracking until it lowers the residual. A failed world step puts the kept
//! matrices back ([`Scratch::restore`]), so a world goes on after it as if it had
//! never been tried. For spherical and free joints `∂Qᵢ/∂V`
//! takes the right Jacobian of the exponential map as the identity (exact at zero
//! offset): that changes the steps the iteration takes, not the root it converges to.
//! With mimic joints the unknowns are the independent coordinates: `M`, `B` and `K`
//! become `Gᵀ·M·G`, `Gᵀ·B·G` and `Gᵀ·K·G`, and each follower moves with its leader.

use super::{IntegrateError, Scratch};
use crate::aba::forward_dynamics;
use crate::chain::{ChainGroup, Layout, EXTERNAL};
use crate::components::{ExternalForce, JointSpring};
use crate::derivatives::{lu_factor, lu_solve, reduce, slopes};
use crate::model::ArticulationModel;
use crate::simd::Simd;
use crate::spatial::Motion;
use glam::DVec3;

/// Iteration stops when the largest update is below `TOL·(1 + max|V|)`.
const TOL: f64 = 1e-12;
const MAX_ITERATIONS: usize = 50;

/// An implicit Runge–Kutta scheme on `(q, q̇)` with `stages` stages: its Butcher
/// matrix `a` (row-major), its weights `b`
/// (`q₁ = q₀ ⊕ h·Σ bᵢVᵢ`), and `d = bᵀ·a⁻¹`, which gives the end velocity from the
/// stages without another evaluation: `q̇₁ = q̇₀ + Σ dᵢ·(Vᵢ − q̇₀)` (from `Rᵢ = 0`,
/// `h·a·F = V − q̇₀`).
pub(super) struct Tableau {
    pub stages: usize,
    pub a: &'static [f64],
    pub b: &'static [f64],
    pub d: &'static [f64],
}

impl Tableau {
    fn a(&self, i: usize, j: usize) -> f64 {
        self.a[i * self.stages + j]
    }

    /// `(a²)ᵢₖ`.
    fn a2(&self, i: usize, k: usize) -> f64 {
        (0..self.stages).map(|j| self.a(i, j) * self.a(j, k)).sum()
    }
}

/// How a group's velocity rows map to the Newton unknowns (the same in every member).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Unknowns {
    /// Per unknown: its velocity coordinate in the group (rows `c·lanes + m`).
    group: Vec<usize>,
    /// Per unknown: its velocity coordinate in the full tree.
    tree: Vec<usize>,
    /// Per mimic follower: its group coordinate, its tree coordinate, its coupling
    /// and the unknown its leader is.
    follow: Vec<(usize, usize, usize, usize)>,
    /// Velocity coordinates of the full tree.
    nv_tree: usize,
}

impl Unknowns {
    fn new(layout: &Layout, tree: &ArticulationModel) -> Self {
        let mut u = Unknowns {
            nv_tree: tree.nv,
            ..Default::default()
        };
        let follower = |i: usize| layout.couplings.iter().position(|c| c.follower == i);
        for (i, l) in tree.links.iter().enumerate() {
            let Some(v) = l.v_index else { continue }; // fixed: no unknown, stays 0
            if follower(i).is_none() {
                for c in 0..l.joint.kind.nv() {
                    u.group.push(layout.v_at[i] + c);
                    u.tree.push(v + c);
                }
            }
        }
        for (j, c) in layout.couplings.iter().enumerate() {
            let (f, l) = (&tree.links[c.follower], &tree.links[c.leader]);
            let (Some(vf), Some(vl)) = (f.v_index, l.v_index) else {
                continue;
            };
            let leader = u
                .tree
                .iter()
                .position(|&t| t == vl)
                .expect("a leader is free");
            u.follow.push((layout.v_at[c.follower], vf, j, leader));
        }
        u
    }

    fn len(&self) -> usize {
        self.group.len()
    }
}

/// Take one step of `h` with scheme `t`: solve `R(V) = 0` for the group's members and
/// write the step's end state, with q̈ at its start.
pub(super) fn step(
    g: &mut ChainGroup,
    s: &mut Scratch,
    a_base: Motion,
    h: f64,
    t: &Tableau,
) -> Result<(), IntegrateError> {
    solve(g, s, a_base, h, t)?;
    let rows = s.qd0.len();
    let (v, st) = (&s.stage_v, &mut g.state);
    let mut tangent = std::mem::take(&mut s.delta);
    for (r, x) in tangent[..rows].iter_mut().enumerate() {
        *x = (0..t.stages).map(|i| t.b[i] * v[i * rows + r]).sum();
    }
    g.layout
        .integrate(&mut st.q, Some(&s.q0), &tangent[..rows], h);
    for (r, qd) in st.qd.iter_mut().enumerate() {
        let qd0 = s.qd0[r];
        *qd = qd0
            + (0..t.stages)
                .map(|i| t.d[i] * (v[i * rows + r] - qd0))
                .sum::<f64>();
    }
    st.qdd.copy_from_slice(&s.qdd0);
    s.delta = tangent;
    Ok(())
}

/// Solve `R(V) = 0` for the group's members; the stages are left in `s.stage_v`
/// (stage `i` at rows `i·rows..`) and q̈ at the start of the step in `s.qdd0`.
fn solve(
    g: &mut ChainGroup,
    s: &mut Scratch,
    a_base: Motion,
    h: f64,
    t: &Tableau,
) -> Result<(), IntegrateError> {
    assert_eq!(
        s.trees.len(),
        g.layout.lanes,
        "the world gives every member its tree"
    );
    let (lanes, rows, st) = (g.layout.lanes, g.state.qd.len(), t.stages);
    if s.unknowns.nv_tree != s.trees[0].nv || s.unknowns.group.is_empty() {
        s.unknowns = Unknowns::new(&g.layout, &s.trees[0]);
    }
    let n = s.unknowns.len();
    let sn = st * n;
    // Kept matrices start this step if they were formed for the same h, scheme and
    // unknowns. A stale start costs iterations, never the root: the iteration forms
    // them anew at the iterate as soon as they stop halving the update.
    let key = (h.to_bits(), t.a, n);
    let mut refresh = s.kept != Some(key);
    if refresh {
        s.back_up_kept(); // before the resize below can cut them
    }
    s.kept = None;
    s.jac.resize(lanes * sn * sn, 0.0);
    s.mass.resize(lanes * n * n, 0.0);
    s.pivots.resize(lanes * sn, 0);
    for buf in [&mut s.stage_v, &mut s.stage_f, &mut s.delta, &mut s.saved] {
        buf.resize(st * rows, 0.0);
    }
    s.save_start(g);
    forward_dynamics(g, a_base);
    s.qdd0.copy_from_slice(&g.state.qdd);
    // Start every stage from V = q̇₀: for stiff joints the explicit predictor
    // q̇₀ + θh·q̈₀ lands far from the solution (hundreds of rad/s for a spring with
    // ω·dt ≈ 40).
    for i in 0..st {
        s.stage_v[i * rows..(i + 1) * rows].copy_from_slice(&s.qd0);
    }
    let gravity = -DVec3::from(a_base.lin);
    let (mut residual, mut last) = (f64::INFINITY, f64::INFINITY);
    s.rhs.resize(sn, 0.0);
    s.sol.resize(sn, 0.0);
    let (mut b, mut y) = (std::mem::take(&mut s.rhs), std::mem::take(&mut s.sol));
    // Δ per stage and velocity row goes into `s.delta`, V before the step into `s.saved`.
    eval_stages(g, s, a_base, h, t);
    let mut norm = residual_norm(g, s, h, t);
    for iteration in 0..MAX_ITERATIONS {
        let fresh = refresh;
        if refresh {
            s.back_up_kept();
            s.forms += 1;
        }
        if refresh && (st > 1 || analytic(n)) {
            form(g, s, gravity, h, t);
        } else if refresh {
            form_by_differences(g, s, a_base, h * t.a[0]);
        }
        // Δ = N⁻¹·(I ⊗ M)·(−R) per member, at the unknowns; followers move with leaders.
        let (mut max_step, mut max_u) = (0.0f64, 0.0f64);
        for m in 0..lanes {
            for i in 0..st {
                for k in 0..n {
                    let r = i * rows + s.unknowns.group[k] * lanes + m;
                    b[i * n + k] = -residual_at(s, h, t, i, r);
                }
            }
            let mass = &s.mass[m * n * n..(m + 1) * n * n];
            for i in 0..st {
                for k in 0..n {
                    y[i * n + k] = mass[k * n..(k + 1) * n]
                        .iter()
                        .zip(&b[i * n..(i + 1) * n])
                        .map(|(a, x)| a * x)
                        .sum();
                }
            }
            lu_solve(
                &s.jac[m * sn * sn..(m + 1) * sn * sn],
                &s.pivots[m * sn..(m + 1) * sn],
                &mut y,
                sn,
            );
            for i in 0..st {
                let at = |c: usize| i * rows + c * lanes + m;
                for k in 0..n {
                    let (r, d) = (at(s.unknowns.group[k]), y[i * n + k]);
                    s.delta[r] = d;
                    max_step = max_step.max(d.abs());
                    max_u = max_u.max((s.stage_v[r] + d).abs());
                }
                for &(f, _, j, leader) in &s.unknowns.follow {
                    s.delta[at(f)] = g.mimic.gain[j * lanes + m] * y[i * n + leader];
                }
            }
        }
        residual = max_step;
        if !max_step.is_finite() {
            if fresh {
                break;
            }
            // Kept matrices that give no finite step here: form them at this iterate
            // (still V: nothing was added) and try again.
            refresh = true;
            continue;
        }
        // An update from matrices not formed in this iteration says the root is
        // reached only where they are seen to contract: not on the step's first (kept
        // matrices were formed at another state), and only when it is at most half
        // the last one. A chord iteration
        // whose steps shrink by ρ ≤ ½ is within one step of its root; one that barely
        // contracts can take small steps far from it.
        let contracting = fresh || (iteration > 0 && max_step <= 0.5 * last);
        if max_step <= TOL * (1.0 + max_u) && contracting {
            add_scaled(&mut s.stage_v, &s.delta, 1.0);
            (s.rhs, s.sol) = (b, y);
            s.kept = Some(key);
            return Ok(());
        }
        // Backtracking: take the largest λ = 1, ½, ¼, … whose step lowers max|R| by
        // at least λ/4 of it (or leaves it at the tolerance, or the smallest tried).
        // Far from the root, where the linear model of R does not hold (a rope released
        // from rest at ω·dt ≫ 1), a full Newton step can overshoot without bound.
        s.saved.copy_from_slice(&s.stage_v);
        let mut lambda = 1.0;
        loop {
            s.stage_v.copy_from_slice(&s.saved);
            add_scaled(&mut s.stage_v, &s.delta, lambda);
            eval_stages(g, s, a_base, h, t);
            let trial = residual_norm(g, s, h, t);
            // A residual already at the tolerance's level is rounding: take the step.
            let floor = TOL * (1.0 + max_u);
            if trial <= (1.0 - 0.25 * lambda) * norm || trial <= floor || lambda < MIN_LAMBDA {
                norm = trial;
                break;
            }
            lambda *= 0.5;
        }
        // A step that had to be shortened, or one that did not halve the last one
        // taken with the same matrices, asks for matrices at the new iterate.
        refresh = lambda < 1.0 || (!fresh && max_step > 0.5 * last);
        last = lambda * max_step;
    }
    (s.rhs, s.sol) = (b, y);
    Err(IntegrateError::NotConverged {
        iterations: MAX_ITERATIONS,
        residual,
    })
}

/// The smallest step fraction the backtracking tries.
const MIN_LAMBDA: f64 = 1.0 / 1024.0;

fn add_scaled(u: &mut [f64], delta: &[f64], lambda: f64) {
    for (u, d) in u.iter_mut().zip(delta) {
        *u += lambda * d;
    }
}

/// `Rᵢ` at row `r` of the stage arrays (stage `i`'s rows), from the stages' last
/// evaluation.
fn residual_at(s: &Scratch, h: f64, t: &Tableau, i: usize, r: usize) -> f64 {
    let rows = s.qd0.len();
    let c = r - i * rows;
    let f: f64 = (0..t.stages)
        .map(|j| t.a(i, j) * s.stage_f[j * rows + c])
        .sum();
    s.stage_v[r] - s.qd0[c] - h * f
}

/// `max |R|` over the stages and unknowns of every member, from the stages' last
/// evaluation; NaN and ∞ count as ∞.
fn residual_norm(g: &ChainGroup, s: &Scratch, h: f64, t: &Tableau) -> f64 {
    let (lanes, rows) = (g.layout.lanes, s.qd0.len());
    let mut norm = 0.0f64;
    for i in 0..t.stages {
        for &c in &s.unknowns.group {
            for r in c * lanes..(c + 1) * lanes {
                let x = residual_at(s, h, t, i, i * rows + r).abs();
                norm = if x.is_nan() {
                    f64::INFINITY
                } else {
                    norm.max(x)
                };
            }
        }
    }
    norm
}

/// Evaluate q̈ at every stage `(Qᵢ, Vᵢ)` into `s.stage_f`: the group's state is then
/// the last stage's point.
fn eval_stages(g: &mut ChainGroup, s: &mut Scratch, a_base: Motion, h: f64, t: &Tableau) {
    let rows = s.qd0.len();
    for i in 0..t.stages {
        let v = &s.stage_v;
        // Qᵢ's tangent offset h·Σⱼ aᵢⱼVⱼ, built in the state's q̇ rows, then Vᵢ there.
        let st = &mut g.state;
        for (r, x) in st.qd.iter_mut().enumerate() {
            *x = (0..t.stages).map(|j| t.a(i, j) * v[j * rows + r]).sum();
        }
        g.layout.integrate(&mut st.q, Some(&s.q0), &st.qd, h);
        st.qd.copy_from_slice(&v[i * rows..(i + 1) * rows]);
        forward_dynamics(g, a_base);
        s.stage_f[i * rows..(i + 1) * rows].copy_from_slice(&g.state.qdd);
    }
}

/// `N = I ⊗ M + h·a ⊗ B + h²·a² ⊗ K` and `M` over the unknowns, per member at the
/// group's state, `N` LU-factorised.
fn form(g: &ChainGroup, s: &mut Scratch, gravity: DVec3, h: f64, t: &Tableau) {
    let (n, st) = (s.unknowns.len(), t.stages);
    let sn = st * n;
    for m in 0..g.layout.lanes {
        let [mass, dqd, dq] = matrices(g, &mut s.trees[m], &s.unknowns, m, gravity);
        let jac = &mut s.jac[m * sn * sn..(m + 1) * sn * sn];
        for i in 0..st {
            for k in 0..st {
                let (eye, ha, h2a2) = (
                    f64::from(u8::from(i == k)),
                    h * t.a(i, k),
                    h * h * t.a2(i, k),
                );
                for p in 0..n {
                    for c in 0..n {
                        let e = p * n + c;
                        jac[(i * n + p) * sn + k * n + c] =
                            eye * mass[e] + ha * dqd[e] + h2a2 * dq[e];
                    }
                }
            }
        }
        s.mass[m * n * n..(m + 1) * n * n].copy_from_slice(&mass);
        lu_factor(jac, &mut s.pivots[m * sn..(m + 1) * sn], sn, fused());
    }
}

/// `[M, B, K]` of member `m` over the unknowns, row-major, at the group's state.
fn matrices(
    g: &ChainGroup,
    tree: &mut ArticulationModel,
    u: &Unknowns,
    m: usize,
    gravity: DVec3,
) -> [Vec<f64>; 3] {
    take_inputs(tree, g, m);
    let [q, qd, qdd] = member_state(tree, g, m);
    let sl = slopes(tree, gravity, &q, &qd, &qdd);
    if u.follow.is_empty() {
        // The unknowns are the tree's coordinates in order.
        [sl.mass, sl.dqd, sl.dq]
    } else {
        let c = coupling(u, g, m);
        [&sl.mass, &sl.dqd, &sl.dq].map(|x| reduce(x, &c, u.len()))
    }
}

/// Unknowns per articulation from which the one-stage schemes use the analytical
/// Jacobian. Below, the `n + 1` evaluations of forward differences cost less than one
/// pass of the derivative sweeps, which allocate their work arrays per call: measured
/// on one articulation of the 64-link chain scene cut to n links, implicit midpoint at
/// 1/240 s, the differences are 1.7× faster at 2 links, even at 6–8, and 1.3× slower at
/// 12 (README, Derivatives). The differences also keep the SIMD lanes of a batch,
/// which the per-member sweeps do not: for batches the crossover lies higher (not
/// measured). Gauss–Legendre always takes the analytical Jacobian (differences would
/// need `2n` evaluations per stage point to separate `K` from `B`).
const ANALYTIC_FROM: usize = 10;

/// Whether the LU takes the AVX2 + FMA build (the CPU has them).
fn fused() -> bool {
    Simd::detected() >= Simd::Scalar
}

fn analytic(n: usize) -> bool {
    n >= ANALYTIC_FROM
}

/// Backward Euler's tableau, which [`form_by_differences`] evaluates at `θh`.
const ONE: Tableau = Tableau {
    stages: 1,
    a: &[1.0],
    b: &[1.0],
    d: &[1.0],
};

/// One-stage schemes (`a = [θ]`, `th = θh`): `J = ∂R/∂V` by forward differences, one
/// evaluation per unknown (in every member at once: they are independent),
/// LU-factorised, with `M = I` so that the step `Δ = −J⁻¹·R` takes the same path as
/// the analytical one. Needs the group's state at the iterate and leaves its q̈ there.
fn form_by_differences(g: &mut ChainGroup, s: &mut Scratch, a_base: Motion, th: f64) {
    let (lanes, n) = (g.layout.lanes, s.unknowns.len());
    // V and its q̈, kept while the columns are evaluated (`s.delta` is free until the
    // step is solved for).
    s.saved.copy_from_slice(&s.stage_v);
    s.delta.copy_from_slice(&s.stage_f);
    for k in 0..n {
        let col = s.unknowns.group[k];
        for m in 0..lanes {
            let eps = perturbation(s.saved[col * lanes + m]);
            s.stage_v[col * lanes + m] += eps;
            for &(f, _, j, leader) in &s.unknowns.follow {
                if leader == k {
                    s.stage_v[f * lanes + m] += g.mimic.gain[j * lanes + m] * eps;
                }
            }
        }
        // Q = q₀ ⊕ θh·V: the one-stage tableau with `a = 1` at a step of θh.
        eval_stages(g, s, a_base, th, &ONE);
        for m in 0..lanes {
            let eps = perturbation(s.saved[col * lanes + m]);
            for i in 0..n {
                let r = s.unknowns.group[i] * lanes + m;
                let da = (s.stage_f[r] - s.delta[r]) / eps;
                s.jac[m * n * n + i * n + k] = f64::from(u8::from(i == k)) - th * da;
            }
        }
        s.stage_v.copy_from_slice(&s.saved);
    }
    s.stage_f.copy_from_slice(&s.delta);
    for m in 0..lanes {
        let mass = &mut s.mass[m * n * n..(m + 1) * n * n];
        mass.fill(0.0);
        for i in 0..n {
            mass[i * n + i] = 1.0;
        }
        lu_factor(
            &mut s.jac[m * n * n..(m + 1) * n * n],
            &mut s.pivots[m * n..(m + 1) * n],
            n,
            fused(),
        );
    }
}

fn perturbation(u: f64) -> f64 {
    // √ε·(1 + |u|): balances truncation and round-off of the forward difference.
    1.5e-8 * (1.0 + u.abs())
}

/// `G` of member `m` (row-major `nv_tree × unknowns`): the tree's velocity when one
/// unknown moves at 1.
fn coupling(u: &Unknowns, g: &ChainGroup, m: usize) -> Vec<f64> {
    let n = u.len();
    let mut c = vec![0.0; u.nv_tree * n];
    for (k, &t) in u.tree.iter().enumerate() {
        c[t * n + k] = 1.0;
    }
    for &(_, t, j, leader) in &u.follow {
        c[t * n + leader] = g.mimic.gain[j * g.layout.lanes + m];
    }
    c
}

/// Member `m`'s q, q̇ and q̈ in the tree's coordinates, from the group's rows.
fn member_state(tree: &ArticulationModel, g: &ChainGroup, m: usize) -> [Vec<f64>; 3] {
    let (l, st) = (&g.layout, &g.state);
    let lanes = l.lanes;
    let (mut q, mut qd, mut qdd) = (vec![0.0; tree.nq], vec![0.0; tree.nv], vec![0.0; tree.nv]);
    for (i, link) in tree.links.iter().enumerate() {
        for (c, t) in link.q_range().enumerate() {
            q[t] = st.q[(l.q_at[i] + c) * lanes + m];
        }
        for (c, t) in link.v_range().enumerate() {
            let r = (l.v_at[i] + c) * lanes + m;
            (qd[t], qdd[t]) = (st.qd[r], st.qdd[r]);
        }
    }
    [q, qd, qdd]
}

/// Put member `m`'s joint inputs, as the passes apply them this step (an engaged
/// stop folded into the spring and damper), into its tree: what may change between
/// steps without a rebuild.
fn take_inputs(tree: &mut ArticulationModel, g: &ChainGroup, m: usize) {
    let (l, inputs) = (&g.layout, &g.inputs);
    let lanes = l.lanes;
    for (i, link) in tree.links.iter_mut().enumerate() {
        let row = |c: usize| (l.v_at[i] + c) * lanes + m;
        let nv = link.v_range().len();
        if nv > 0 && !inputs.damping.is_empty() {
            link.damping = Some((0..nv).map(|c| inputs.damping[row(c)]).collect());
        }
        if nv == 1 && !inputs.stiffness.is_empty() {
            link.spring = Some(JointSpring {
                stiffness: inputs.stiffness[row(0)],
                rest: inputs.rest[row(0)],
            });
        }
        if nv == 1 && !inputs.armature.is_empty() {
            link.armature = Some(inputs.armature[row(0)]);
        }
        if !inputs.external.is_empty() {
            let x = |c: usize| inputs.external[(i * EXTERNAL + c) * lanes + m];
            let v3 = |c: usize| DVec3::new(x(c), x(c + 1), x(c + 2));
            link.external = Some(ExternalForce {
                force: v3(0),
                torque: v3(3),
                // The group keeps the point in the re-based frame.
                point: l.rebase[i * lanes + m] * v3(6),
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::Integrator;
    use crate::{ArticulationSpec, Body, Joint, JointLimit, LinkSpec, World};
    use glam::DMat3;

    /// A branching tree of 1-dof joints with every joint input: a skew revolute, a
    /// prismatic and a fixed joint, damping, springs, armature, an external force, a
    /// mimic follower, and a limited joint set past its limit (its stop engaged).
    /// `seed` varies the state, so the members of one group differ.
    fn tree(seed: f64) -> ArticulationSpec {
        let body = |i: f64| {
            Body::new(
                0.6 + 0.2 * i,
                DVec3::new(0.04 * i, -0.3, 0.02),
                DMat3::from_diagonal(DVec3::new(0.02, 0.015 + 0.002 * i, 0.018)),
            )
        };
        let at = |y: f64, x: f64| (DVec3::new(x, y, 0.05), DVec3::new(0.1, 0.2, -0.3));
        let skew = DVec3::new(1.0, 0.4, 0.8).normalize();
        let (p1, r1) = at(-0.5, 0.1);
        let (p2, r2) = at(-0.4, -0.1);
        ArticulationSpec::new()
            .link(
                LinkSpec::new("a", body(0.0), Joint::revolute(DVec3::Z))
                    .q(0.3 + 0.1 * seed)
                    .qd(0.8 - seed)
                    .damping(0.2)
                    .spring(3.0, 0.1)
                    .armature(0.05),
            )
            .link(
                LinkSpec::new("b", body(1.0), Joint::revolute(skew).at(p1, r1))
                    .parent("a")
                    .q(-0.6)
                    .qd(1.1 + 0.3 * seed)
                    .external(
                        DVec3::new(0.5, -1.0, 0.2),
                        DVec3::new(0.0, 0.1, 0.3),
                        Some(DVec3::X * 0.1),
                    ),
            )
            .link(
                LinkSpec::new("c", body(2.0), Joint::prismatic(DVec3::X).at(p2, r2))
                    .parent("a")
                    .q(0.05)
                    .qd(-0.4)
                    .damping(0.5)
                    .spring(20.0, 0.0),
            )
            .link(
                LinkSpec::new("d", body(3.0), Joint::prismatic(DVec3::X).at(p2, -r2))
                    .parent("a")
                    .damping(0.1)
                    .mimic("c", -0.7, 0.02),
            )
            .link(LinkSpec::new("e", body(1.5), Joint::fixed().at(p1, r2)).parent("b"))
            .link(
                LinkSpec::new("f", body(0.5), Joint::revolute(DVec3::Y).at(p2, r1))
                    .parent("e")
                    .q(0.9 + 0.05 * seed)
                    .qd(0.5)
                    .limit(JointLimit::new(-0.5, 0.5)),
            )
    }

    /// `R(u)` at the unknowns of every member, row `k·lanes + m`, for the one-stage
    /// scheme with `a = [θ]` and `th = θh`; `g`'s state is left at `(q₀ ⊕ θh·u, u)`.
    fn residual(
        g: &mut ChainGroup,
        s: &mut Scratch,
        a_base: Motion,
        th: f64,
        u: &[f64],
    ) -> Vec<f64> {
        let lanes = g.layout.lanes;
        s.stage_v.copy_from_slice(u);
        eval_stages(g, s, a_base, th, &ONE);
        let mut r = Vec::new();
        for &c in &s.unknowns.group {
            for m in 0..lanes {
                let row = c * lanes + m;
                r.push(u[row] - s.qd0[row] - th * g.state.qdd[row]);
            }
        }
        r
    }

    #[test]
    fn newton_matrix_is_the_mass_matrix_times_the_residuals_jacobian() {
        // N = M·∂R/∂u, with ∂R/∂u by central differences of forward dynamics, for the
        // midpoint's and Euler's θh at two step sizes, on three members at once.
        let mut world = World::new(DVec3::new(0.3, -9.81, 0.1));
        for seed in 0..3 {
            world.add_articulation(&tree(f64::from(seed))).unwrap();
        }
        let (groups, scratch, a_base) = world.implicit_parts();
        let gravity = -DVec3::from(a_base.lin);
        let [(g, s)] = [(&mut groups[0], &mut scratch[0])];
        let lanes = g.layout.lanes;
        assert_eq!(lanes, 3, "one group of three members");
        g.limits.apply(
            &mut g.inputs,
            &g.state.q.clone(),
            &g.state.qd.clone(),
            0.01,
            false,
        );
        s.fit(g.state.q.len(), g.state.qd.len(), Integrator::ImplicitEuler);
        s.unknowns = Unknowns::new(&g.layout, &s.trees[0]);
        for buf in [&mut s.stage_v, &mut s.stage_f] {
            buf.resize(g.state.qd.len(), 0.0);
        }
        let n = s.unknowns.len();
        assert_eq!(
            n, 4,
            "a, b, c and f: the follower and the weld are no unknowns"
        );
        s.save_start(g);
        for th in [0.5 / 60.0, 1.0 / 60.0, 0.1] {
            // A point away from q̇₀, with the followers on their leaders.
            let mut u = s.qd0.clone();
            for (k, &c) in s.unknowns.group.clone().iter().enumerate() {
                for m in 0..lanes {
                    u[c * lanes + m] += 0.3 * (k as f64 + 1.0) - 0.2 * m as f64;
                }
            }
            let (follow, group) = (s.unknowns.follow.clone(), s.unknowns.group.clone());
            let tie = |u: &mut [f64], g: &ChainGroup| {
                for &(f, _, j, leader) in &follow {
                    let l = group[leader];
                    for m in 0..lanes {
                        u[f * lanes + m] = g.mimic.gain[j * lanes + m] * u[l * lanes + m];
                    }
                }
            };
            tie(&mut u, g);
            let _ = residual(g, s, a_base, th, &u);
            let unknowns = s.unknowns.clone();
            let got: Vec<(Vec<f64>, Vec<f64>)> = (0..lanes)
                .map(|m| {
                    let [mass, dqd, dq] = matrices(g, &mut s.trees[m], &unknowns, m, gravity);
                    let newton = (0..mass.len())
                        .map(|e| mass[e] + th * dqd[e] + th * th * dq[e])
                        .collect();
                    (newton, mass)
                })
                .collect();
            // ∂R/∂u column k, every member at once. Central differences with step ε:
            // truncation ~ε²·|R'''| ≈ 1e-12, round-off ~1e-16·|R|/ε ≈ 1e-10.
            let mut jac = vec![0.0; lanes * n * n];
            for k in 0..n {
                let eps = 1e-5;
                let mut shifted = |sign: f64| {
                    let mut v = u.clone();
                    for m in 0..lanes {
                        v[unknowns.group[k] * lanes + m] += sign * eps;
                    }
                    tie(&mut v, g);
                    residual(g, s, a_base, th, &v)
                };
                let (plus, minus) = (shifted(1.0), shifted(-1.0));
                for i in 0..n {
                    for m in 0..lanes {
                        let r = i * lanes + m;
                        jac[m * n * n + i * n + k] = (plus[r] - minus[r]) / (2.0 * eps);
                    }
                }
            }
            for (m, (newton, mass)) in got.iter().enumerate() {
                let fd = &jac[m * n * n..(m + 1) * n * n];
                let scale = newton.iter().fold(0.0f64, |a, x| a.max(x.abs()));
                let mut err = 0.0f64;
                for i in 0..n {
                    for j in 0..n {
                        let mj: f64 = (0..n).map(|c| mass[i * n + c] * fd[c * n + j]).sum();
                        err = err.max((mj - newton[i * n + j]).abs());
                    }
                }
                println!("θh {th}: member {m}, |N − M·J| = {err:.2e} of {scale:.2e}");
                // 1e-7: three orders above the differences' error of ~1e-10.
                assert!(
                    err <= 1e-7 * scale,
                    "θh {th}, member {m}: {err:e} of {scale:e}"
                );
            }
        }
    }
}
