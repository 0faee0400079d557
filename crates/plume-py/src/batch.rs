//! `plume.Batch`: many copies of one scene, stepped together.
//!
//! All copies live in one plume-core world, which groups articulations of the same
//! topology into one link-major chain group — so a batch step is one pass over every
//! copy, not `count` separate worlds. The copies share gravity, integrator and dt, and
//! each has its own state. `Batch.step` releases the GIL for the whole run.

use crate::arrays;
use crate::errors::{catch, guarded, state_error, Failure};
use crate::rollout;
use crate::scene;
use crate::stepping::{self, Stopped};
use crate::world::World;
use numpy::{PyArray2, PyArray3};
use plume_core::{ArticulationId, Limits, StateField, World as Sim};
use plume_scene::Scene;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// `(ddq_dq, ddq_dqd, minv)`, each (count, nv, nv).
type Stacks<'py> = (
    Bound<'py, PyArray3<f64>>,
    Bound<'py, PyArray3<f64>>,
    Bound<'py, PyArray3<f64>>,
);

/// `count` copies of one scene, stepped together: q, qd, qdd and tau are
/// (count, dof) float64 arrays (copies: assign to change the state).
///
/// `scene` is a scene file path (TOML or URDF) or a World (its scene, at the scene's
/// initial state).
#[pyclass(module = "plume", name = "Batch")]
pub struct Batch {
    sim: Sim,
    ids: Vec<ArticulationId>,
    scene: Scene,
    dt: f64,
    /// Length of each copy's q, and of q̇, q̈, τ.
    nq: usize,
    nv: usize,
    joint_names: Vec<String>,
}

impl Batch {
    fn build(scene: Scene, count: i64, threads: Option<i64>) -> PyResult<Self> {
        let count = usize::try_from(count)
            .ok()
            .filter(|&c| c > 0)
            .ok_or_else(|| PyValueError::new_err(format!("count: must be ≥ 1 (got {count})")))?;
        let (mut sim, ids) = scene::build(&scene, count)?;
        if let Some(n) = threads {
            sim.set_threads(thread_count(n)?);
        }
        let joint_names = scene::joint_names(&scene);
        let (nq, nv) = (sim.nq(ids[0]), sim.nv(ids[0]));
        Ok(Self {
            sim,
            ids,
            dt: scene.dt,
            nq,
            nv,
            joint_names,
            scene,
        })
    }

    /// The columns of `quantity`: nq for q, nv for the rest.
    fn width(&self, quantity: &str) -> usize {
        if quantity == "q" {
            self.nq
        } else {
            self.nv
        }
    }

    /// `field` of every copy as a (count, width) array: one copy out of the chain
    /// groups ([`Sim::read_rows`]).
    fn read(&mut self, py: Python<'_>, field: StateField) -> PyResult<Py<PyArray2<f64>>> {
        let width = self.width(field.name());
        let mut data = vec![0.0; self.ids.len() * width];
        let (sim, ids) = (&mut self.sim, &self.ids);
        guarded(|| sim.read_rows(ids, field, &mut data))?.map_err(state_error)?;
        Ok(arrays::matrix(py, self.ids.len(), width, data)?.unbind())
    }

    /// Set `field` of every copy from a (count, width) array (read in place when it is
    /// C-contiguous float64) or a (width,) array for every copy, straight into the
    /// chain groups ([`Sim::write_rows`]).
    fn write(&mut self, value: &Bound<'_, PyAny>, field: StateField) -> PyResult<()> {
        let (count, width) = (self.ids.len(), self.width(field.name()));
        let (sim, ids) = (&mut self.sim, &self.ids);
        arrays::with_rows(value, field.name(), count, width, |data| {
            guarded(|| sim.write_rows(ids, field, data))?.map_err(state_error)
        })
    }
}

#[pymethods]
impl Batch {
    #[new]
    #[pyo3(signature = (scene, count, threads = None))]
    fn new(scene: &Bound<'_, PyAny>, count: i64, threads: Option<i64>) -> PyResult<Self> {
        let scene = if let Ok(world) = scene.cast::<World>() {
            world.borrow().scene.clone()
        } else if let Ok(path) = scene.extract::<PathBuf>() {
            scene::load(&path, false)?
        } else {
            return Err(PyTypeError::new_err(
                "scene: expected a scene file path (str or os.PathLike) or a plume.World",
            ));
        };
        Self::build(scene, count, threads)
    }

    /// A batch from a TOML scene given as text; `file` names it in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, count, file = "<string>", threads = None))]
    fn from_toml(text: &str, count: i64, file: &str, threads: Option<i64>) -> PyResult<Self> {
        Self::build(scene::from_toml(text, file)?, count, threads)
    }

    /// Advance every copy `n` steps of `dt`, without the GIL.
    ///
    /// Raises DivergenceError naming the step and link if any copy's step fails; every
    /// copy then keeps the state it had before that step. Ctrl-C stops a long run
    /// (KeyboardInterrupt) with the steps taken so far kept.
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: i64) -> PyResult<()> {
        let n = stepping::count(n)?;
        let (sim, dt, ids) = (&mut self.sim, self.dt, &self.ids);
        let run = stepping::run_with(
            py,
            n,
            true,
            || catch(|| sim.step(dt))?.map_err(Failure::Step),
            |_| Ok(()),
        );
        run.map_err(|e| match e {
            Stopped::Failed(Failure::Step(e)) => rollout::batch_error(py, e, ids, true),
            Stopped::Failed(f) => f.into_pyerr(py),
            Stopped::Python(err) => err,
        })
    }

    /// Run `T` steps and return what `record` names, as a dict of float64 arrays.
    ///
    /// `tau` is (T, count, nv): row t the τ of step t; or (count, nv), held for `steps`
    /// steps. The arrays are (T + 1, count, nq) for "q" and (T + 1, count, nv) for "qd",
    /// "qdd", "tau"; row 0 is the state before the first step, and row t + 1 the state
    /// after step t (for "tau": the τ step t applied). The batch starts from its
    /// current state and ends in the last one; τ stays at the last row. Runs without
    /// the GIL, reading `tau` in place (no other thread may write it meanwhile);
    /// `progress=True` shows a tqdm bar (if tqdm is installed).
    ///
    /// A failed step raises DivergenceError naming the copy (`copy`), the step and the
    /// link; Ctrl-C raises KeyboardInterrupt. Either way the exception's `rollout` is
    /// the dict of the rows finished so far (`rows_valid` of them: row 0 and one per
    /// step taken) and the batch keeps the state of the last of them.
    #[pyo3(signature = (tau, steps = None, record = None, progress = false))]
    fn rollout(
        &mut self,
        py: Python<'_>,
        tau: &Bound<'_, PyAny>,
        steps: Option<i64>,
        record: Option<&Bound<'_, PyAny>>,
        progress: bool,
    ) -> PyResult<Py<PyDict>> {
        let target = rollout::Target {
            sim: &mut self.sim,
            ids: &self.ids,
            dt: self.dt,
            batched: true,
        };
        let request = rollout::Request {
            tau,
            steps,
            record,
            progress,
        };
        rollout::run(py, target, request)
    }

    /// Compute q̈ of every copy at its current state without advancing time.
    fn forward(&mut self, py: Python<'_>) -> PyResult<()> {
        catch(|| self.sim.forward())
            .and_then(|r| r.map_err(Failure::Step))
            .map_err(|e| e.into_pyerr(py))
    }

    /// The derivatives of forward dynamics of every copy at its current state:
    /// `(ddq_dq, ddq_dqd, minv)`, each of shape (count, nv, nv), copy by copy as
    /// `World.derivatives()` gives them.
    ///
    /// Raises ValueError naming the copy if a mass matrix is not positive definite.
    fn derivatives<'py>(&mut self, py: Python<'py>) -> PyResult<Stacks<'py>> {
        let (count, n) = (self.ids.len(), self.nv);
        let mut out = [
            Vec::with_capacity(count * n * n),
            Vec::with_capacity(count * n * n),
            Vec::with_capacity(count * n * n),
        ];
        for (copy, &id) in self.ids.iter().enumerate() {
            let d = guarded(|| self.sim.derivatives(id))?
                .map_err(|e| PyValueError::new_err(format!("copy {copy}: {e}")))?;
            out[0].extend(d.ddq_dq);
            out[1].extend(d.ddq_dqd);
            out[2].extend(d.minv);
        }
        let [dq, dqd, minv] = out;
        Ok((
            arrays::stack(py, count, n, n, dq)?,
            arrays::stack(py, count, n, n, dqd)?,
            arrays::stack(py, count, n, n, minv)?,
        ))
    }

    /// Return every copy to the scene's initial state at time 0, keeping `dt`, the
    /// integrator and the limits.
    fn reset(&mut self) -> PyResult<()> {
        let (mut sim, ids) = scene::build(&self.scene, self.ids.len())?;
        sim.set_integrator(self.sim.integrator());
        sim.set_limits(self.sim.limits());
        sim.set_implicit_joints(self.sim.implicit_joints());
        sim.set_threads(self.sim.threads());
        self.sim = sim;
        self.ids = ids;
        Ok(())
    }

    /// Joint positions, shape (count, dof). Assign a (count, dof) array, or a (dof,)
    /// array to give every copy the same values.
    #[getter]
    fn q(&mut self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        self.read(py, StateField::Q)
    }

    #[setter]
    fn set_q(&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.write(value, StateField::Q)
    }

    /// Joint velocities, shape (count, dof); assign like `q`.
    #[getter]
    fn qd(&mut self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        self.read(py, StateField::Qd)
    }

    #[setter]
    fn set_qd(&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.write(value, StateField::Qd)
    }

    /// Joint accelerations from the last step or `forward()`, shape (count, dof).
    #[getter]
    fn qdd(&mut self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        self.read(py, StateField::Qdd)
    }

    /// Applied joint forces, shape (count, dof); assign like `q`.
    #[getter]
    fn tau(&mut self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        self.read(py, StateField::Tau)
    }

    #[setter]
    fn set_tau(&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.write(value, StateField::Tau)
    }

    /// (kinetic, potential) energy of every copy in J, shape (count, 2).
    fn energy(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        let mut data = Vec::with_capacity(2 * self.ids.len());
        guarded(|| {
            for &id in &self.ids {
                let e = self.sim.energy(id);
                data.extend([e.kinetic, e.potential]);
            }
        })?;
        Ok(arrays::matrix(py, self.ids.len(), 2, data)?.unbind())
    }

    /// Number of copies.
    #[getter]
    fn count(&self) -> usize {
        self.ids.len()
    }

    /// Degrees of freedom of each copy.
    #[getter]
    fn dof(&self) -> usize {
        self.nv
    }

    /// Length of each copy's configuration q (a free joint has 7 coordinates).
    #[getter]
    fn nq(&self) -> usize {
        self.nq
    }

    /// Length of each copy's q̇, q̈ and τ (the degrees of freedom).
    #[getter]
    fn nv(&self) -> usize {
        self.nv
    }

    /// Names of the velocity coordinates (the columns of `qd`, `qdd`, `tau`).
    #[getter]
    fn dof_names(&self) -> Vec<String> {
        self.sim.dof_names(self.ids[0])
    }

    /// Hold a world-frame force and torque on link `link_name` of every copy, the
    /// force at `point` in the link frame (default: its centre of mass). Each of
    /// `force`, `torque`, `point` is a (3,) array or a (count, 3) array, one row per
    /// copy.
    #[pyo3(signature = (link_name, force, torque = None, point = None))]
    fn set_external_force(
        &mut self,
        link_name: &str,
        force: &Bound<'_, PyAny>,
        torque: Option<&Bound<'_, PyAny>>,
        point: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let count = self.ids.len();
        let rows =
            |v: Option<&Bound<'_, PyAny>>, name: &'static str| -> PyResult<Option<Vec<Vec<f64>>>> {
                v.map(|v| arrays::read_rows(v, name, count, 3)).transpose()
            };
        let force = rows(Some(force), "force")?.unwrap_or_default();
        let torque = rows(torque, "torque")?;
        let point = rows(point, "point")?;
        for (k, &id) in self.ids.iter().enumerate() {
            let link = self.sim.link_by_name(id, link_name).ok_or_else(|| {
                PyValueError::new_err(format!("link_name: no link \"{link_name}\""))
            })?;
            let v = |r: &[f64]| glam::DVec3::new(r[0], r[1], r[2]);
            let t = torque.as_ref().map_or(glam::DVec3::ZERO, |t| v(&t[k]));
            let p = point.as_ref().map(|p| v(&p[k]));
            let sim = &mut self.sim;
            guarded(|| sim.set_external_force(link, v(&force[k]), t, p))?.map_err(state_error)?;
        }
        Ok(())
    }

    /// Names of the moving joints in dof order (the columns of `q`).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.joint_names.clone()
    }

    /// Simulated time in s.
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time()
    }

    /// Time step in s (the scene's, unless set).
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }

    #[setter]
    fn set_dt(&mut self, dt: f64) -> PyResult<()> {
        self.dt = scene::check_dt(dt)?;
        Ok(())
    }

    /// The integrator's name (see `World.integrator`).
    #[getter]
    fn integrator(&self) -> &'static str {
        self.sim.integrator().name()
    }

    #[setter]
    fn set_integrator(&mut self, name: &str) -> PyResult<()> {
        self.sim.set_integrator(scene::integrator(name)?);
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

    /// Threads a step shares the copies over (default: `PLUME_THREADS`, else the
    /// machine's available parallelism). A batch of under ~2048 links in all steps on
    /// one thread whatever this says; results are bit for bit the same for any count.
    #[getter]
    fn threads(&self) -> usize {
        self.sim.threads()
    }

    #[setter]
    fn set_threads(&mut self, n: i64) -> PyResult<()> {
        self.sim.set_threads(thread_count(n)?);
        Ok(())
    }

    fn __len__(&self) -> usize {
        self.ids.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "<plume.Batch {:?}: count={}, nv={}, t={} s>",
            self.scene.file,
            self.ids.len(),
            self.nv,
            self.sim.time()
        )
    }
}

/// A thread count from Python: a whole number ≥ 1.
fn thread_count(n: i64) -> PyResult<usize> {
    usize::try_from(n)
        .ok()
        .filter(|&n| n >= 1)
        .ok_or_else(|| PyValueError::new_err(format!("threads: must be ≥ 1 (got {n})")))
}
