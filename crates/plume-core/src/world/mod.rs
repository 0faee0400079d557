//! The physics world: the ECS that holds every link, the chain groups built from it,
//! and the step that runs the passes and the integrator.
//!
//! Data flows one way each step:
//! 1. if the ECS structure changed since the last build, rebuild the chain groups
//!    (and write each link's [`ChainSlot`]);
//! 2. *gather*: if the ECS was written since, stream the state components (q, q̇ and
//!    the optional joint inputs) chunk by chunk out of the ECS into the chain groups;
//! 3. *integrate*: the integrator calls forward dynamics ([`crate::aba`]) on each group;
//! 4. *check*: any non-finite q̈, q̇ or q aborts the step with an error and puts the
//!    state from before the step back;
//! 5. *scatter*: stream q, q̇, q̈ back into the ECS — deferred until something reads
//!    or writes the ECS ([`World::sync`]), so that a run of steps copies once. Reads
//!    through `World` ([`World::q`] and the like) see the newest state either way.
//!
//! The methods of [`World`] live by concern: this file has the type and its settings;
//! `build.rs` spawns articulations and looks their links and names up; `state.rs`
//! reads and writes q, q̇, q̈, τ; `inputs.rs` sets the optional joint inputs (external
//! forces, damping, springs, limits, armature); `step.rs` runs forward dynamics and the
//! step; `rows.rs` is the batched state I/O and `derivatives.rs` the derivative pass.

use crate::chain::{ChainGroup, Features};
use crate::ecs::{Entity, Registry};
use crate::error::StateError;
use crate::integrate::{Integrator, Scratch};
use crate::simd::Simd;
use glam::DVec3;
pub use rows::StateField;
use rows::{PendingTau, RowMap};
use std::collections::HashMap;
pub use systems::Limits;
use systems::Systems;
use threads::Threads;

mod build;
mod derivatives;
mod inputs;
mod rows;
mod state;
mod step;
mod systems;
mod threads;

/// A world of articulated bodies under uniform gravity.
///
/// ```
/// use plume_core::{ArticulationSpec, Body, Joint, LinkSpec, World};
/// use glam::{DMat3, DVec3};
///
/// let mut world = World::new(DVec3::new(0.0, -9.81, 0.0));
/// let body = Body::new(1.0, DVec3::new(0.0, -1.0, 0.0), DMat3::from_diagonal(DVec3::splat(0.01)));
/// let pendulum = world
///     .add_articulation(&ArticulationSpec::new().link(LinkSpec::new("bob", body, Joint::revolute(DVec3::Z)).q(0.1)))
///     .unwrap();
/// world.step(1e-3).unwrap();
/// assert!(world.q(pendulum)[0] < 0.1); // it swings back towards the bottom
/// ```
#[derive(Debug)]
pub struct World {
    registry: Registry,
    gravity: DVec3,
    integrator: Integrator,
    implicit_joints: bool,
    limits: Limits,
    simd: Simd,
    articulations: Vec<Vec<Entity>>,
    groups: Vec<ChainGroup>,
    /// Integrator work buffers, one per group.
    scratch: Vec<Scratch>,
    features: Features,
    systems: Systems,
    /// The ECS was written since the groups last gathered from it.
    ecs_written: bool,
    /// The groups hold a newer q, q̇, q̈ than the ECS (a step or [`World::forward`]
    /// succeeded since the last write-back). The copy back waits until something
    /// reads or writes the ECS ([`World::sync`]), so a run of steps pays for it once.
    ecs_stale: bool,
    built_version: Option<u64>,
    chain_builds: u64,
    steps: u64,
    time: f64,
    /// Each limited joint's `M_ii`, which scales its default stop: taken when its chain
    /// is first built with the limit, and kept (so an unrelated rebuild does not change
    /// the stop mid-run) until the limit or the joint's armature is set again.
    limit_inertia: HashMap<Entity, f64>,
    /// Commanded joint forces clamped to their [`EffortLimit`] so far, and the first.
    effort_clamps: u64,
    first_effort_clamp: Option<EffortClamp>,
    threads: Threads,
    /// The coordinates' rows of the last list of articulations read or written
    /// together ([`World::read_rows`]).
    rows: Option<RowMap>,
    /// τ written together that the ECS has yet to take ([`World::sync`] gives it).
    pending_tau: Option<PendingTau>,
}

/// The memory [`World::add_articulations`] makes sure of per link before it builds:
/// twice the ~1 KiB a stepped double-pendulum link costs (`tests/memory.rs`), since
/// links with more inputs and multi-dof joints cost more.
pub const BYTES_PER_LINK: usize = 2048;

/// A joint force that was clamped to its joint's [`EffortLimit`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EffortClamp {
    /// The link whose joint it was.
    pub link: Entity,
    /// The commanded τ.
    pub tau: f64,
    /// The limit it was clamped to (in magnitude).
    pub effort: f64,
    /// The world's time when it reached the passes.
    pub time: f64,
}

impl World {
    /// An empty world with the given gravity (m/s², world frame).
    pub fn new(gravity: DVec3) -> Self {
        Self {
            registry: Registry::new(),
            gravity,
            integrator: Integrator::default(),
            implicit_joints: true,
            limits: Limits::default(),
            simd: Simd::default_for_process(),
            articulations: Vec::new(),
            groups: Vec::new(),
            scratch: Vec::new(),
            features: Features::default(),
            systems: Systems::default(),
            ecs_written: true,
            ecs_stale: false,
            built_version: None,
            chain_builds: 0,
            steps: 0,
            time: 0.0,
            limit_inertia: HashMap::new(),
            effort_clamps: 0,
            first_effort_clamp: None,
            threads: Threads::new(threads::default_count()),
            rows: None,
            pending_tau: None,
        }
    }

    /// Gravity in the world frame.
    pub fn gravity(&self) -> DVec3 {
        self.gravity
    }

    /// Change gravity (takes effect at the next step).
    pub fn set_gravity(&mut self, gravity: DVec3) {
        self.gravity = gravity;
        self.forget_newton();
    }

    /// The integrator in use.
    pub fn integrator(&self) -> Integrator {
        self.integrator
    }

    /// Choose the integrator.
    pub fn set_integrator(&mut self, integrator: Integrator) {
        self.integrator = integrator;
        self.forget_newton();
    }

    /// Let no Newton matrices kept from the last step start the next one: after a
    /// write of the state or the model, an implicit step is the one a world just built
    /// in that state takes (the kept matrices would change it within the Newton
    /// tolerance).
    fn forget_newton(&mut self) {
        self.scratch.iter_mut().for_each(Scratch::forget);
    }

    /// Whether semi-implicit Euler takes joint springs and dampers implicitly.
    pub fn implicit_joints(&self) -> bool {
        self.implicit_joints
    }

    /// Take joint springs and dampers implicitly under semi-implicit Euler (the
    /// default, `true`: stable for any stiffness and damping at any dt) or explicitly
    /// (`false`: the plain map, unstable once `ω·dt` exceeds 2).
    pub fn set_implicit_joints(&mut self, on: bool) {
        self.implicit_joints = on;
    }

    /// The bounds every step is checked against.
    pub fn limits(&self) -> Limits {
        self.limits
    }

    /// Set the bounds every step is checked against (besides finiteness): a step whose
    /// |q̇| or |q̈| exceeds them returns [`StepError::LimitExceeded`] and keeps the
    /// previous state. The check is one pass over the step's values.
    pub fn set_limits(&mut self, limits: Limits) {
        self.limits = limits;
    }

    /// The code path the passes run ([`Simd`]): by default the widest this CPU has,
    /// or `PLUME_SIMD` where that is set.
    pub fn simd(&self) -> Simd {
        self.simd
    }

    /// Run the passes on `simd`, or on the widest path this CPU has if it lacks
    /// `simd`'s instructions; returns the path taken. Results are bit for bit the same
    /// on every path but [`Simd::Baseline`] (see [`crate::simd`]); the chain buffers are
    /// rebuilt for the new lane width before the next step, which also restarts what
    /// the integrators carry between steps (dopri5's adaptive step size).
    ///
    /// ```
    /// use plume_core::{Simd, World};
    ///
    /// let mut world = World::new(glam::DVec3::new(0.0, -9.81, 0.0));
    /// // Four lanes at most, e.g. to compare with the eight-lane path in one run.
    /// let path = world.set_simd(Simd::Avx2);
    /// assert!(path <= Simd::Avx2 && path == world.simd());
    /// ```
    pub fn set_simd(&mut self, simd: Simd) -> Simd {
        let simd = simd.min(Simd::detected());
        if simd != self.simd {
            self.sync(); // the rebuild gathers the state from the ECS
            self.simd = simd;
            self.built_version = None;
        }
        simd
    }

    /// How many threads [`World::step`] and [`World::forward`] share the work over: at
    /// first `PLUME_THREADS` when it is a whole number ≥ 1, else the machine's
    /// available parallelism.
    pub fn threads(&self) -> usize {
        self.threads.count()
    }

    /// Step on up to `threads` threads (0: the machine's available parallelism).
    ///
    /// The unit of work is a chain group: the articulations of one shape, split into
    /// groups of about 1024 links each (at least eight articulations). A world with too
    /// little work for threads to pay (under 2048 links in all, or a single group), or a
    /// step called from a rayon worker thread, runs on the calling thread whatever this
    /// says. Results are bit for bit the same for every thread count, and so is the
    /// error a failing step reports.
    pub fn set_threads(&mut self, threads: usize) {
        self.threads.set_count(if threads == 0 {
            threads::available()
        } else {
            threads
        });
    }

    /// How many steps and [`World::forward`] calls so far ran on more than one thread.
    pub fn parallel_steps(&self) -> u64 {
        self.threads.parallel_runs
    }

    /// Simulated time in s (the sum of the dt of every successful step).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Number of successful steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// How many times the flattened chain buffers have been built: once before the
    /// first step, then once after each structural change (adding an articulation,
    /// adding or removing an optional joint component) or change of [`World::set_simd`]
    /// path — never per step.
    pub fn chain_builds(&self) -> u64 {
        self.chain_builds
    }

    /// Read-only access to the ECS, for queries over the link components. Takes
    /// `&mut self` because it first writes the newest q, q̇, q̈ into their components
    /// ([`World::sync`]), so what it shows is current.
    pub fn registry(&mut self) -> &Registry {
        self.sync();
        &self.registry
    }
}

fn finite(quantity: &'static str, v: f64) -> Result<(), StateError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(StateError::NonFinite {
            quantity,
            index: 0,
            value: v,
        })
    }
}

fn non_negative(quantity: &'static str, v: f64) -> Result<(), StateError> {
    finite(quantity, v)?;
    if v < 0.0 {
        return Err(StateError::Negative { quantity, value: v });
    }
    Ok(())
}
