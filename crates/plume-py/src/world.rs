//! `plume.World`: one articulation, stepped from Python.
//!
//! The class owns a plume-core world holding the scene's articulation, the scene itself
//! (for `reset()` and for traces) and the time step. State goes in and out as float64
//! numpy arrays in joint (dof) order, copied on read (see [`crate::arrays`]).

use crate::arrays;
use crate::errors::{catch, guarded, state_error, step_error, trace_error, Failure};
use crate::record::{Recording, Trace};
use crate::scene;
use crate::stepping;
use numpy::{PyArray1, PyArray2, PyArray3};
use plume_core::ecs::Entity;
use plume_core::{reference, ArticulationId, JointLimit, JointSpring, Limits, World as Sim};
use plume_scene::Scene;
use plume_trace::{Outputs, Pace, TraceWriter};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// `(ddq_dq, ddq_dqd, minv)`, each (nv, nv).
type Triple<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
);

/// Up to this many steps, `step(n)` keeps the GIL (releasing it costs more than a step).
const INLINE_STEPS: u64 = 16;

/// A simulated articulation: the scene's links, joints and state.
///
/// Create one with `plume.load(path)` or `World.from_toml(text)`. State arrays (`q`,
/// `qd`, `qdd`, `tau`) are float64 numpy arrays in joint order (`joint_names`), copied
/// on every read; assign any array-like of the right shape to `q`, `qd` or `tau`.
///
/// One thread at a time: while `step(n)` runs without the GIL, another thread touching
/// the same World gets RuntimeError ("Already mutably borrowed"), never a torn state.
#[pyclass(module = "plume", name = "World")]
pub struct World {
    pub(crate) sim: Sim,
    pub(crate) id: ArticulationId,
    pub(crate) scene: Scene,
    pub(crate) dt: f64,
    pub(crate) trace: Option<Trace>,
    /// Tokens handed to recordings, so that a stale `Recording` never closes a newer one.
    pub(crate) traces_started: u64,
    joint_names: Vec<String>,
    link_names: Vec<String>,
}

impl World {
    /// The link named `link_name`, or ValueError naming it.
    fn link(&self, link_name: &str) -> PyResult<Entity> {
        self.sim
            .link_by_name(self.id, link_name)
            .ok_or_else(|| PyValueError::new_err(format!("link_name: no link \"{link_name}\"")))
    }

    /// A world holding `scene`'s articulation at its initial state.
    pub fn new(scene: Scene) -> PyResult<Self> {
        let (sim, ids) = scene::build(&scene, 1)?;
        Ok(Self {
            sim,
            id: ids[0],
            dt: scene.dt,
            joint_names: scene::joint_names(&scene),
            link_names: scene::link_names(&scene),
            scene,
            trace: None,
            traces_started: 0,
        })
    }

    fn set_state(
        &mut self,
        value: &Bound<'_, PyAny>,
        quantity: &'static str,
        set: fn(&mut Sim, ArticulationId, &[f64]) -> Result<(), plume_core::StateError>,
    ) -> PyResult<()> {
        let n = if quantity == "q" {
            self.nq()
        } else {
            self.nv()
        };
        let v = arrays::read(value, quantity, &[n])?;
        guarded(|| set(&mut self.sim, self.id, &v))?.map_err(state_error)
    }

    /// Write the current state to the trace, if one is recording.
    fn write_frame(&mut self) -> PyResult<()> {
        if let Some(t) = &mut self.trace {
            guarded(|| t.writer.write_frame(&self.sim, self.id))?.map_err(trace_error)?;
        }
        Ok(())
    }
}

impl World {
    /// Open a trace on `outputs` (paced at real time × `speed`, if given): the current
    /// state now, then every step.
    fn open_trace(
        slf: Bound<'_, Self>,
        outputs: Outputs,
        speed: Option<f64>,
    ) -> PyResult<Recording> {
        let py = slf.py();
        let (token, port) = {
            let mut w = slf.borrow_mut();
            if let Some(t) = &w.trace {
                return Err(PyRuntimeError::new_err(format!(
                    "already recording to {}",
                    t.describe()
                )));
            }
            w.traces_started += 1;
            let token = w.traces_started;
            let writer = guarded(|| TraceWriter::open(&outputs, &w.scene))?.map_err(trace_error)?;
            let port = writer.live_port();
            let pace = speed.and_then(|k| Pace::new(k, w.sim.time()));
            w.trace = Some(Trace {
                token,
                writer,
                pace,
            });
            // As the CLI does: q̈ at the current state, for the first message; if that
            // fails, the trace holds the state and the outcome, and the error is raised.
            if let Err(e) = catch(|| w.sim.forward()).map_err(|e| e.into_pyerr(py))? {
                crate::record::close(&mut w, token, "diverged", &e.to_string())?;
                return Err(step_error(py, e));
            }
            w.write_frame()?;
            (token, port)
        };
        Ok(Recording::new(slf.unbind(), token, outputs.file, port))
    }
}

/// Two vectors, as `momentum()` returns them.
type Pair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

#[pymethods]
impl World {
    /// A world from a TOML scene given as text. `file` names the text in error messages.
    /// Raises ValueError (with line and field path) for an invalid scene.
    #[staticmethod]
    #[pyo3(signature = (text, file = "<string>"))]
    fn from_toml(text: &str, file: &str) -> PyResult<Self> {
        Self::new(scene::from_toml(text, file)?)
    }

    /// A world from a URDF robot given as text (see `plume.load` for the settings a
    /// URDF scene gets). Raises ValueError for an invalid robot.
    #[staticmethod]
    #[pyo3(signature = (text, file = "<string>"))]
    fn from_urdf(text: &str, file: &str) -> PyResult<Self> {
        Self::new(scene::from_urdf(text, file)?)
    }

    /// Advance `n` steps of `dt` with the world's integrator.
    ///
    /// Raises DivergenceError (a RuntimeError naming the step and link) if a step's
    /// result is not finite or exceeds a limit; the world then keeps the state it had
    /// before that step, and earlier steps of this call stay taken. Long runs release
    /// the GIL and can be stopped with Ctrl-C (KeyboardInterrupt, steps kept). While a
    /// recording is open, every step is written to the trace.
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: i64) -> PyResult<()> {
        let n = stepping::count(n)?;
        let (sim, id, dt) = (&mut self.sim, self.id, self.dt);
        match &mut self.trace {
            None => stepping::run(py, n, n > INLINE_STEPS, || {
                catch(|| sim.step(dt))?.map_err(Failure::Step)
            }),
            // A paced step sleeps: never with the GIL held.
            Some(t) => stepping::run(py, n, n > INLINE_STEPS || t.pace.is_some(), || {
                catch(|| sim.step(dt))?.map_err(Failure::Step)?;
                catch(|| t.writer.write_frame(sim, id))?.map_err(Failure::Trace)?;
                if let Some(pace) = &mut t.pace {
                    pace.keep(sim.time());
                }
                Ok(())
            }),
        }
    }

    /// Run `T` steps and return what `record` names, as a dict of float64 arrays
    /// (`plume.rollout` calls this).
    ///
    /// `tau` is (T, nv): row t the τ of step t; or (nv,), held for `steps` steps. The
    /// arrays are (T + 1, nq) for "q" and (T + 1, nv) for "qd", "qdd", "tau"; row 0 is
    /// the state before the first step. As `Batch.rollout` otherwise: without the GIL,
    /// `progress=True` for a tqdm bar, and a DivergenceError or KeyboardInterrupt
    /// carries the rows finished so far (`rollout`, `rows_valid`). Not while a
    /// recording is open (`step()` writes the trace).
    #[pyo3(signature = (tau, steps = None, record = None, progress = false))]
    pub(crate) fn rollout(
        &mut self,
        py: Python<'_>,
        tau: &Bound<'_, PyAny>,
        steps: Option<i64>,
        record: Option<&Bound<'_, PyAny>>,
        progress: bool,
    ) -> PyResult<Py<PyDict>> {
        if self.trace.is_some() {
            return Err(PyRuntimeError::new_err(
                "rollout: a recording is open; step() writes it, rollout() does not",
            ));
        }
        let ids = [self.id];
        let target = crate::rollout::Target {
            sim: &mut self.sim,
            ids: &ids,
            dt: self.dt,
            batched: false,
        };
        let request = crate::rollout::Request {
            tau,
            steps,
            record,
            progress,
        };
        crate::rollout::run(py, target, request)
    }

    /// Compute q̈ at the current state (into `qdd`) without advancing time.
    ///
    /// Raises DivergenceError if q̈ is not finite or exceeds `max_qdd`.
    fn forward(&mut self, py: Python<'_>) -> PyResult<()> {
        catch(|| self.sim.forward())
            .and_then(|r| r.map_err(Failure::Step))
            .map_err(|e| e.into_pyerr(py))
    }

    /// The derivatives of forward dynamics at the current state, analytically:
    /// `(ddq_dq, ddq_dqd, minv)`, each of shape (nv, nv) with row i belonging to q̈ᵢ —
    /// ∂q̈/∂q, ∂q̈/∂q̇ and M⁻¹ = ∂q̈/∂τ. For ball and free joints ∂/∂q is in the tangent
    /// space (a perturbation δ of q by `q ⊕ δ`, as `qd` moves `q`). Joint damping,
    /// springs, armature, τ, external forces and engaged joint-limit stops are included.
    ///
    /// Raises ValueError if the mass matrix is not positive definite at this `q`.
    fn derivatives<'py>(&mut self, py: Python<'py>) -> PyResult<Triple<'py>> {
        let d = guarded(|| self.sim.derivatives(self.id))?.map_err(state_error)?;
        let n = d.nv;
        Ok((
            arrays::matrix(py, n, n, d.ddq_dq)?,
            arrays::matrix(py, n, n, d.ddq_dqd)?,
            arrays::matrix(py, n, n, d.minv)?,
        ))
    }

    /// Return to the scene's initial state at time 0 and to its joints (what the
    /// `set_damping`-style setters changed goes back to the scene's), keeping `dt`, the
    /// integrator and `max_qd`/`max_qdd`. Not allowed while a recording is open (its time would run backwards).
    fn reset(&mut self) -> PyResult<()> {
        if let Some(t) = &self.trace {
            return Err(PyRuntimeError::new_err(format!(
                "cannot reset while recording to {} (close the recording first)",
                t.describe()
            )));
        }
        let (mut sim, ids) = scene::build(&self.scene, 1)?;
        sim.set_integrator(self.sim.integrator());
        sim.set_limits(self.sim.limits());
        sim.set_implicit_joints(self.sim.implicit_joints());
        self.sim = sim;
        self.id = ids[0];
        Ok(())
    }

    /// Joint configuration, shape (nq,): rad or m per 1-dof joint, `[qx, qy, qz, qw]`
    /// per ball joint, `[x, y, z, qx, qy, qz, qw]` per free joint. A copy: assign to
    /// change the state (quaternions must be unit to 1e-6; they are normalised).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::vector(py, self.sim.q(self.id))
    }

    #[setter]
    fn set_q(&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set_state(value, "q", Sim::set_q)
    }

    /// Joint velocities, shape (nv,): rad/s or m/s per 1-dof joint, the body angular
    /// velocity `[wx, wy, wz]` per ball joint, `[vx, vy, vz, wx, wy, wz]` per free
    /// joint (child frame, linear first). A copy: assign to change the state.
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::vector(py, self.sim.qd(self.id))
    }

    #[setter]
    fn set_qd(&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set_state(value, "qd", Sim::set_qd)
    }

    /// Joint accelerations from the last `step()` (q̈ at the start of that step) or
    /// `forward()`, shape (dof,). Read-only.
    #[getter]
    fn qdd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::vector(py, self.sim.qdd(self.id))
    }

    /// Commanded joint forces (N·m or N), shape (dof,), held constant over each step (a
    /// joint with an effort limit applies them clamped to it).
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::vector(py, self.sim.tau(self.id))
    }

    #[setter]
    fn set_tau(&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set_state(value, "tau", Sim::set_tau)
    }

    /// Names of the moving joints in dof order (a TOML link's name, a URDF joint's).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.joint_names.clone()
    }

    /// Every moving joint's configuration by name, mimic joints included (the joints
    /// `q` leaves out, each at `multiplier·q_leader + offset`): a float for a 1-dof
    /// joint, a list of 4 (ball) or 7 (free) floats otherwise, in tree order.
    fn joint_positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        let names = scene::all_joint_names(&self.scene);
        for (name, (_, q)) in names.iter().zip(self.sim.joint_positions(self.id)) {
            if q.len() == 1 {
                out.set_item(name, q[0])?;
            } else {
                out.set_item(name, q)?;
            }
        }
        Ok(out)
    }

    /// Names of every link, parent before child: the order of `link_poses()`.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.link_names.clone()
    }

    /// Number of degrees of freedom: the length of `qd`, `qdd`, `tau` (`nv`).
    #[getter]
    fn dof(&self) -> usize {
        self.nv()
    }

    /// Length of `q` (a ball joint has 4 coordinates, a free joint 7).
    #[getter]
    fn nq(&self) -> usize {
        self.sim.nq(self.id)
    }

    /// Length of `qd`, `qdd` and `tau` (a ball joint has 3, a free joint 6).
    #[getter]
    fn nv(&self) -> usize {
        self.sim.nv(self.id)
    }

    /// Names of the velocity coordinates, one per entry of `qd`, `qdd`, `tau`: a
    /// 1-dof joint's name, `name.wx` … for a ball joint, `name.vx` … `name.wz` for a
    /// free one.
    #[getter]
    fn dof_names(&self) -> Vec<String> {
        self.sim.dof_names(self.id)
    }

    /// Total momentum in world coordinates about the world origin:
    /// (linear (3,) in kg·m/s, angular (3,) in kg·m²/s).
    fn momentum<'py>(&self, py: Python<'py>) -> PyResult<Pair<'py>> {
        let (lin, ang) = guarded(|| self.sim.momentum(self.id))?;
        Ok((
            arrays::vector(py, lin.to_array().to_vec()),
            arrays::vector(py, ang.to_array().to_vec()),
        ))
    }

    /// Hold a force (N) and torque (N·m), both in world coordinates, on the link
    /// `link_name`, the force acting at `point` in the link frame (default: the
    /// link's centre of mass), until changed or cleared.
    #[pyo3(signature = (link_name, force, torque = None, point = None))]
    fn set_external_force(
        &mut self,
        link_name: &str,
        force: &Bound<'_, PyAny>,
        torque: Option<&Bound<'_, PyAny>>,
        point: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let v3 = |v: &Bound<'_, PyAny>, name: &'static str| -> PyResult<glam::DVec3> {
            let a = arrays::read(v, name, &[3])?;
            Ok(glam::DVec3::new(a[0], a[1], a[2]))
        };
        let force = v3(force, "force")?;
        let torque = torque
            .map(|t| v3(t, "torque"))
            .transpose()?
            .unwrap_or_default();
        let point = point.map(|p| v3(p, "point")).transpose()?;
        let link = self.link(link_name)?;
        guarded(|| self.sim.set_external_force(link, force, torque, point))?.map_err(state_error)
    }

    /// Remove every external force.
    fn clear_external_forces(&mut self) -> PyResult<()> {
        guarded(|| self.sim.clear_external_forces())
    }

    /// Set the viscous damping (≥ 0; N·m·s/rad or N·s/m) of the joint of link
    /// `link_name` (1-dof joints), or remove it with None. Until `reset()`, which returns to the scene's.
    fn set_damping(&mut self, link_name: &str, damping: Option<f64>) -> PyResult<()> {
        let link = self.link(link_name)?;
        guarded(|| self.sim.set_damping(link, damping))?.map_err(state_error)
    }

    /// Set a spring (stiffness ≥ 0, N·m/rad or N/m, pulling towards `rest`) on the joint
    /// of link `link_name` (1-dof joints), or remove it with `stiffness=None`.
    #[pyo3(signature = (link_name, stiffness, rest = 0.0))]
    fn set_spring(&mut self, link_name: &str, stiffness: Option<f64>, rest: f64) -> PyResult<()> {
        let link = self.link(link_name)?;
        let spring = stiffness.map(|stiffness| JointSpring { stiffness, rest });
        guarded(|| self.sim.set_spring(link, spring))?.map_err(state_error)
    }

    /// Limit the joint of link `link_name` (1-dof joints) to `limit = (lower, upper)`
    /// (rad or m; `-inf`/`inf` for an open end), a one-sided spring-damper stop past
    /// either end (`stiffness`, `damping`: the default stop if None), or remove the
    /// limit with `limit=None`.
    #[pyo3(signature = (link_name, limit, stiffness = None, damping = None))]
    fn set_limit(
        &mut self,
        link_name: &str,
        limit: Option<(f64, f64)>,
        stiffness: Option<f64>,
        damping: Option<f64>,
    ) -> PyResult<()> {
        let link = self.link(link_name)?;
        let limit = limit.map(|(lower, upper)| JointLimit {
            lower,
            upper,
            stiffness,
            damping,
        });
        guarded(|| self.sim.set_limit(link, limit))?.map_err(state_error)
    }

    /// Clamp the force the joint of link `link_name` applies to ±`effort` (> 0; N·m or
    /// N; 1-dof joints), or remove the clamp with None.
    fn set_effort_limit(&mut self, link_name: &str, effort: Option<f64>) -> PyResult<()> {
        let link = self.link(link_name)?;
        guarded(|| self.sim.set_effort_limit(link, effort))?.map_err(state_error)
    }

    /// Set the armature (≥ 0; kg·m² or kg: a rotor inertia added to the joint's own) of
    /// the joint of link `link_name` (1-dof joints), or remove it with None.
    fn set_armature(&mut self, link_name: &str, armature: Option<f64>) -> PyResult<()> {
        let link = self.link(link_name)?;
        guarded(|| self.sim.set_armature(link, armature))?.map_err(state_error)
    }

    /// Simulated time in s.
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time()
    }

    /// Time step of `step()` in s (the scene's, unless set).
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }

    #[setter]
    fn set_dt(&mut self, dt: f64) -> PyResult<()> {
        self.dt = scene::check_dt(dt)?;
        Ok(())
    }

    /// The integrator's name: 'semi-implicit-euler', 'explicit-euler', 'rk4', 'dopri5'
    /// (tolerance 1e-8), 'implicit-midpoint', 'implicit-euler' or 'gauss4'.
    #[getter]
    fn integrator(&self) -> &'static str {
        self.sim.integrator().name()
    }

    #[setter]
    fn set_integrator(&mut self, name: &str) -> PyResult<()> {
        self.sim.set_integrator(scene::integrator(name)?);
        Ok(())
    }

    /// Largest allowed |q̇| after a step (inf, the default: no limit); beyond it the
    /// step raises DivergenceError.
    #[getter]
    fn max_qd(&self) -> f64 {
        self.sim.limits().max_qd
    }

    #[setter]
    fn set_max_qd(&mut self, value: f64) -> PyResult<()> {
        let limits = Limits {
            max_qd: scene::check_limit("max_qd", value)?,
            ..self.sim.limits()
        };
        self.sim.set_limits(limits);
        Ok(())
    }

    /// Largest allowed |q̈| (default 1e6, as `plume run --max-qdd`; inf: no limit);
    /// beyond it a step raises DivergenceError.
    #[getter]
    fn max_qdd(&self) -> f64 {
        self.sim.limits().max_qdd
    }

    #[setter]
    fn set_max_qdd(&mut self, value: f64) -> PyResult<()> {
        let limits = Limits {
            max_qdd: scene::check_limit("max_qdd", value)?,
            ..self.sim.limits()
        };
        self.sim.set_limits(limits);
        Ok(())
    }

    /// Gravity in the world frame (m/s²), shape (3,).
    #[getter]
    fn gravity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::vector(py, self.sim.gravity().to_array().to_vec())
    }

    /// The scene file's name as given (`<string>` for text).
    #[getter]
    fn scene_file(&self) -> &str {
        &self.scene.file
    }

    /// The scene's text, exactly as loaded.
    #[getter]
    fn scene_text(&self) -> &str {
        &self.scene.source
    }

    /// What plume read but does not simulate, and inertias no real body has (simulated
    /// as given): one line each, as `plume check` prints them.
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.scene.notes.clone()
    }

    /// How many commanded joint forces have been clamped to their effort limit: one per
    /// joint each time the world reads a τ beyond its limit, which it does before the
    /// first step after any change to its state (setting `tau`, `q`, …).
    #[getter]
    fn effort_clamps(&self) -> u64 {
        self.sim.effort_clamps()
    }

    /// (kinetic, potential) energy in J at the current state; potential is −Σ mᵢ g·cᵢ
    /// with cᵢ each link's world centre of mass.
    fn energy(&self) -> PyResult<(f64, f64)> {
        let e = guarded(|| self.sim.energy(self.id))?;
        Ok((e.kinetic, e.potential))
    }

    /// World pose of every link frame (order of `link_names`) as homogeneous
    /// transforms, shape (links, 4, 4): rotation in [:3, :3], position in [:3, 3].
    fn link_poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let poses = guarded(|| self.sim.link_poses(self.id))?;
        let mut data = Vec::with_capacity(poses.len() * 16);
        for p in &poses {
            for r in 0..3 {
                data.extend_from_slice(&p.rotation.row(r).to_array());
                data.push(p.translation[r]);
            }
            data.extend_from_slice(&[0.0, 0.0, 0.0, 1.0]);
        }
        arrays::stack(py, poses.len(), 4, 4, data)
    }

    /// Inverse dynamics (RNEA): the joint forces τ that produce accelerations `qdd` at
    /// `(q, qd)` under the world's gravity, shape (dof,). Includes armature·q̈; excludes
    /// joint springs and damping (passive forces), like Pinocchio's `rnea`.
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let shape = [self.nv()];
        let q = arrays::read(q, "q", &[self.nq()])?;
        let qd = arrays::read(qd, "qd", &shape)?;
        let qdd = arrays::read(qdd, "qdd", &shape)?;
        let gravity = self.sim.gravity();
        let tau = guarded(|| reference::rnea(&self.sim.model(self.id), gravity, &q, &qd, &qdd))?;
        Ok(arrays::vector(py, tau))
    }

    /// The joint-space mass matrix M(q) (CRBA, armature on the diagonal), shape
    /// (dof, dof), at `q` (default: the current q).
    #[pyo3(signature = (q = None))]
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.nv();
        let q = match q {
            Some(q) => arrays::read(q, "q", &[self.nq()])?,
            None => self.sim.q(self.id),
        };
        let m = guarded(|| reference::crba(&self.sim.model(self.id), &q))?;
        arrays::matrix(py, n, n, m.concat())
    }

    /// Record the run to an MCAP trace at `path`, the same file `plume run` writes:
    /// the current state now, then every step, then the outcome when the recording
    /// closes. Use as a context manager:
    ///
    ///     with world.record("run.mcap"):
    ///         world.step(600)
    ///
    /// Raises RuntimeError if a recording is already open, OSError if the file cannot
    /// be written, DivergenceError if q̈ at the current state is not finite.
    fn record(slf: Bound<'_, Self>, path: PathBuf) -> PyResult<Recording> {
        let outputs = Outputs {
            file: Some(path),
            live_port: None,
        };
        Self::open_trace(slf, outputs, None)
    }

    /// Serve the run live to Foxglove over its WebSocket protocol on 127.0.0.1:`port`
    /// (0: any free port; see the handle's `port` and `url`), the same topics as a
    /// trace; also write the trace to `path` if given. While it is open, `step()` keeps
    /// to real time × `speed` (None: as fast as it steps). Use as a context manager:
    ///
    ///     with world.serve(port=8765) as live:
    ///         print("open", live.url, "in Foxglove")
    ///         world.step(600)
    ///
    /// Raises RuntimeError if a recording is already open, ValueError for a speed that
    /// is not ≥ 0.001, OSError if the port cannot be listened on or the file written.
    #[pyo3(signature = (port = 8765, speed = Some(1.0), path = None))]
    fn serve(
        slf: Bound<'_, Self>,
        port: u16,
        speed: Option<f64>,
        path: Option<PathBuf>,
    ) -> PyResult<Recording> {
        let speed = match speed {
            None => None,
            Some(k) if Pace::new(k, 0.0).is_some() => Some(k),
            Some(k) => {
                return Err(PyValueError::new_err(format!(
                    "speed: must be ≥ {} or None (got {k})",
                    Pace::MIN_SPEED
                )))
            }
        };
        let outputs = Outputs {
            file: path,
            live_port: Some(port),
        };
        Self::open_trace(slf, outputs, speed)
    }

    fn __repr__(&self) -> String {
        format!(
            "<plume.World {:?}: dof={}, t={} s, integrator={}>",
            self.scene.file,
            self.dof(),
            self.sim.time(),
            self.integrator()
        )
    }
}
