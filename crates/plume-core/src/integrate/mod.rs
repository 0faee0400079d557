//! Time integrators: each advances a chain group's state by one step `dt`, calling
//! forward dynamics (`q̈ = f(q, q̇)`, the ABA) as often as its scheme needs. They live
//! side by side here, one small module each. Their work buffers ([`Scratch`]) are sized
//! when the chains are built, so no explicit integrator allocates per step (the
//! implicit ones' Jacobian, [`crate::derivatives`]' sweeps, allocates its own).
//!
//! Every scheme leaves `state.q`, `state.qd` at the end of the step and `state.qdd`
//! holding q̈ at the *start* of the step (the value the step began from).

mod dopri5;
mod explicit_euler;
mod gauss4;
mod implicit_euler;
mod implicit_midpoint;
#[cfg(test)]
mod kept_tests;
mod newton;
mod rk4;
mod semi_implicit_euler;

use crate::chain::ChainGroup;
use crate::model::ArticulationModel;
use crate::spatial::Motion;

/// The integration scheme a [`crate::World`] steps with.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Integrator {
    /// Semi-implicit (symplectic) Euler, the default:
    /// `q̇ ← q̇ + dt·q̈(q, q̇)`, then `q ← q + dt·q̇` with the new q̇.
    /// One evaluation per step; first order; energy is not exactly conserved on
    /// non-separable systems such as the double pendulum. Joint springs and dampers
    /// are taken implicitly unless [`crate::World::set_implicit_joints`] turns it off.
    #[default]
    SemiImplicitEuler,
    /// Explicit (forward) Euler: `q ← q + dt·q̇`, `q̇ ← q̇ + dt·q̈` from the old state.
    /// One evaluation; first order; gains energy on every oscillator.
    ExplicitEuler,
    /// Classic fourth-order Runge–Kutta on `(q, q̇)`. Four evaluations per step.
    Rk4,
    /// Adaptive Dormand–Prince 5(4): internal substeps, sized so that the estimated
    /// local error stays below `tol` (absolute and relative, per coordinate), advance
    /// the world by exactly `dt`. Six evaluations per accepted substep (the seventh is
    /// reused by the next).
    DormandPrince {
        /// Error tolerance per substep.
        tol: f64,
    },
    /// Implicit midpoint: `y₁ = y₀ + h·f((y₀ + y₁)/2)`, second order, symplectic:
    /// energy error stays bounded (no secular drift). Solved by Newton's method on the
    /// midpoint velocity with the analytical Jacobian ([`crate::derivatives`]; below
    /// 10 degrees of freedom by forward differences, which cost less there): one
    /// O(dof³) dense LU per articulation, kept from the world's last step when dt is
    /// the same and nothing but τ was written since (see [`crate::World::step`]), and
    /// formed anew at the iterate whenever an iteration fails to halve the update,
    /// needs a shorter step or gives no finite one; one evaluation per iteration;
    /// iterates until the update is below 1e-12·(1 + |q̇|) (one from matrices not
    /// formed in that iteration must also be at most half the update before it), at
    /// most 50 times.
    ImplicitMidpoint,
    /// Backward (implicit) Euler: `q̇₁ = q̇₀ + h·q̈(q₁, q̇₁)`, `q₁ = q₀ ⊕ h·q̇₁`. First
    /// order, L-stable: modes far faster than `1/dt` are damped out instead of blowing
    /// up, so stiff chains (a long rope, stiff springs) run at large steps, at the cost
    /// of `O(dt)` numerical damping everywhere. Solved as implicit midpoint is, by
    /// Newton's method with the analytical Jacobian, to the same tolerance.
    ImplicitEuler,
    /// 2-stage Gauss–Legendre collocation on `(q, q̇)`: fourth order, symmetric and
    /// A-stable; on the Lagrangian form plume integrates, its energy error stays
    /// bounded like implicit midpoint's (no secular drift), with an `O(dt⁴)` instead of
    /// `O(dt²)` bound. Solved by Newton's method on the two stage velocities with the
    /// analytical Jacobian: one dense LU of twice the articulation's dof, kept and
    /// renewed as implicit midpoint's is, two evaluations per iteration, to the
    /// tolerance of implicit midpoint.
    Gauss4,
}

impl Integrator {
    /// Every integrator, with the default tolerance for the adaptive one.
    pub const ALL: [Integrator; 7] = [
        Integrator::SemiImplicitEuler,
        Integrator::ExplicitEuler,
        Integrator::Rk4,
        Integrator::DormandPrince { tol: 1e-8 },
        Integrator::ImplicitMidpoint,
        Integrator::ImplicitEuler,
        Integrator::Gauss4,
    ];

    /// Whether the scheme solves a Newton iteration with the analytical Jacobian, which
    /// sweeps each member's full tree ([`Scratch::trees`]).
    pub(crate) fn is_implicit(self) -> bool {
        matches!(
            self,
            Integrator::ImplicitMidpoint | Integrator::ImplicitEuler | Integrator::Gauss4
        )
    }

    /// The name used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::SemiImplicitEuler => "semi-implicit-euler",
            Integrator::ExplicitEuler => "explicit-euler",
            Integrator::Rk4 => "rk4",
            Integrator::DormandPrince { .. } => "dopri5",
            Integrator::ImplicitMidpoint => "implicit-midpoint",
            Integrator::ImplicitEuler => "implicit-euler",
            Integrator::Gauss4 => "gauss4",
        }
    }

    /// The integrator called `name` (see [`Integrator::name`]); `dopri5` gets
    /// tolerance 1e-8.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|i| i.name() == name)
    }

    /// Advance `group` by `dt`. `implicit_joints`: semi-implicit Euler takes joint
    /// springs and dampers implicitly (the other schemes ignore it).
    pub(crate) fn step(
        self,
        group: &mut ChainGroup,
        scratch: &mut Scratch,
        a_base: Motion,
        dt: f64,
        implicit_joints: bool,
    ) -> Result<(), IntegrateError> {
        scratch.fit(group.state.q.len(), group.state.qd.len(), self);
        match self {
            Integrator::SemiImplicitEuler => {
                semi_implicit_euler::step(group, a_base, dt, implicit_joints)
            }
            Integrator::ExplicitEuler => explicit_euler::step(group, a_base, dt),
            Integrator::Rk4 => rk4::step(group, scratch, a_base, dt),
            Integrator::DormandPrince { tol } => {
                return dopri5::step(group, scratch, a_base, dt, tol)
            }
            Integrator::ImplicitMidpoint => {
                return newton::step(group, scratch, a_base, dt, &implicit_midpoint::TABLEAU)
            }
            Integrator::ImplicitEuler => {
                return newton::step(group, scratch, a_base, dt, &implicit_euler::TABLEAU)
            }
            Integrator::Gauss4 => {
                return newton::step(group, scratch, a_base, dt, &gauss4::TABLEAU)
            }
        }
        Ok(())
    }
}

impl std::str::FromStr for Integrator {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::from_name(s).ok_or_else(|| {
            let names: Vec<_> = Self::ALL.iter().map(|i| i.name()).collect();
            format!(
                "unknown integrator \"{s}\" (expected one of: {})",
                names.join(", ")
            )
        })
    }
}

/// Why an integrator could not take its step.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum IntegrateError {
    /// The implicit solve did not converge.
    NotConverged { iterations: usize, residual: f64 },
    /// The adaptive step size fell below what f64 time can resolve.
    StepTooSmall { h: f64 },
}

/// Work buffers of the integrators for one chain group, one `Vec` per quantity,
/// each as long as the state array it mirrors (`q0`: the configuration rows; the
/// others: the velocity rows). Sized on first use after a rebuild, never per step.
#[derive(Clone, Debug, Default)]
pub(crate) struct Scratch {
    rows: (usize, usize),
    pub q0: Vec<f64>,
    pub qd0: Vec<f64>,
    pub qdd0: Vec<f64>,
    /// Stage values: `kq[s]` (the tangent rate of q at stage s: q̇ for 1-dof joints)
    /// and `kqd[s]` (q̈ at stage s).
    pub kq: Vec<Vec<f64>>,
    pub kqd: Vec<Vec<f64>>,
    /// A stage's tangent offset `Θ` from `q0` (Runge–Kutta schemes).
    pub theta: Vec<f64>,
    /// Adaptive step size carried between world steps (0 = not yet chosen).
    pub h: f64,
    /// `h` before the world step in progress, to put back if the step fails.
    h_saved: f64,
    /// Per member, its full tree (mimic joints as degrees of freedom): what the
    /// implicit schemes sweep for their Jacobian. Filled by the world for those
    /// schemes only, after a rebuild (which clears the scratch).
    pub trees: Vec<ArticulationModel>,
    /// Which velocity rows the implicit schemes solve for.
    unknowns: newton::Unknowns,
    /// Dense per-member Newton matrices, LU-factorised, and the mass matrices
    /// (implicit schemes).
    jac: Vec<f64>,
    mass: Vec<f64>,
    pivots: Vec<usize>,
    /// What the matrices were formed for (h's bits, the scheme's Butcher matrix, the
    /// unknowns) while they may start the next step's iteration: set when a step
    /// converges with them, cleared by [`Self::forget`].
    kept: Option<(u64, &'static [f64], usize)>,
    /// `kept` as the world step in progress found it, and, once that step formed new
    /// matrices over kept ones, those kept ones: a failed step puts both back, so what
    /// a world does after a failed step never depends on that step.
    kept_saved: Option<(u64, &'static [f64], usize)>,
    backup: (Vec<f64>, Vec<f64>, Vec<usize>),
    backed_up: bool,
    /// How many times the Newton matrices were formed (tests).
    pub forms: u64,
    /// One member's right-hand side and solution over the stages' unknowns (implicit
    /// schemes).
    rhs: Vec<f64>,
    sol: Vec<f64>,
    /// Implicit schemes, per stage `i` at rows `i·rows..`: the stage velocities `Vᵢ`,
    /// q̈ there, the Newton update, and `V` before the update.
    stage_v: Vec<f64>,
    stage_f: Vec<f64>,
    delta: Vec<f64>,
    saved: Vec<f64>,
}

impl Scratch {
    /// Remember what carries over between world steps (the adaptive step size).
    pub fn save(&mut self) {
        self.h_saved = self.h;
        self.kept_saved = self.kept;
        self.backed_up = false;
    }

    /// Go back to the last [`Self::save`], after a failed world step.
    pub fn restore(&mut self) {
        self.h = self.h_saved;
        self.kept = self.kept_saved;
        if std::mem::take(&mut self.backed_up) {
            std::mem::swap(&mut self.jac, &mut self.backup.0);
            std::mem::swap(&mut self.mass, &mut self.backup.1);
            std::mem::swap(&mut self.pivots, &mut self.backup.2);
        }
    }

    /// Let no kept Newton matrices start the next step: after a write to the state or
    /// the model from outside (anything but τ), a step is the one a world just built
    /// in that state takes.
    pub fn forget(&mut self) {
        self.kept = None;
    }

    /// Before the step in progress forms matrices over the kept ones, copy those
    /// (once per world step, into buffers kept for it) for [`Self::restore`].
    fn back_up_kept(&mut self) {
        if self.kept_saved.is_some() && !self.backed_up {
            self.backup.0.clone_from(&self.jac);
            self.backup.1.clone_from(&self.mass);
            self.backup.2.clone_from(&self.pivots);
            self.backed_up = true;
        }
    }

    fn fit(&mut self, q_rows: usize, v_rows: usize, integrator: Integrator) {
        let stages = match integrator {
            Integrator::Rk4 => 4,
            Integrator::DormandPrince { .. } => 7,
            Integrator::ImplicitMidpoint | Integrator::ImplicitEuler | Integrator::Gauss4 => 1,
            _ => 0,
        };
        if self.rows == (q_rows, v_rows) && self.kq.len() >= stages {
            return;
        }
        self.rows = (q_rows, v_rows);
        // The Euler schemes (no stages) keep nothing: no start state to hold.
        let on = |rows: usize| if stages > 0 { rows } else { 0 };
        self.q0 = vec![0.0; on(q_rows)];
        self.qd0 = vec![0.0; on(v_rows)];
        self.qdd0 = vec![0.0; on(v_rows)];
        self.theta = vec![0.0; on(v_rows)];
        self.kq = vec![vec![0.0; v_rows]; stages];
        self.kqd = vec![vec![0.0; v_rows]; stages];
        self.h = 0.0;
    }

    /// Save the group's state as `y₀`.
    fn save_start(&mut self, g: &ChainGroup) {
        self.q0.copy_from_slice(&g.state.q);
        self.qd0.copy_from_slice(&g.state.qd);
    }
}
