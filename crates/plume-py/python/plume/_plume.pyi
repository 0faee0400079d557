"""Type stubs for the extension module plume._plume (re-exported by plume)."""

import os
import pathlib
from types import TracebackType
from typing import Sequence, Union, final

import numpy as np
from numpy.typing import ArrayLike, NDArray

__version__: str
__all__ = ["Batch", "DivergenceError", "Recording", "World", "__version__", "load", "rollout"]

_Path = Union[str, "os.PathLike[str]"]
_F64 = NDArray[np.float64]

class DivergenceError(RuntimeError):
    """A step whose result is not finite, exceeds a limit, or whose solver failed.

    The world keeps the state it had before the failed step.
    """

    step: int
    """Index of the failed step (0 = the world's first step)."""
    time: float
    """Simulated time at the start of the failed step, s."""
    link: str | None
    """Name of the first offending link (None for a solver failure)."""
    quantity: str | None
    """Which quantity: 'q', 'qd' or 'qdd' (None for a solver failure)."""
    copy: int | None
    """In a Batch: index of the copy that failed (None for a solver failure)."""
    rollout: dict[str, _F64]
    """From a rollout: the rows finished before the failed step (also set on the
    KeyboardInterrupt of a rollout stopped by Ctrl-C)."""
    rows_valid: int
    """From a rollout: how many rows ``rollout`` holds (row 0 and one per step taken)."""

def rollout(
    world: World | _Path,
    tau: ArrayLike,
    steps: int | None = None,
    record: Sequence[str] | str | None = None,
    progress: bool = False,
) -> dict[str, _F64]:
    """Run one world T steps; (T + 1, nq) / (T + 1, nv) arrays of what ``record`` names
    (default ("q", "qd")). ``tau`` is (T, nv), or (nv,) held for ``steps`` steps."""

def load(path: _Path, floating_base: bool = False) -> World:
    """Load a scene file (TOML, or URDF if the name ends in .urdf) into a World.

    With floating_base=True a URDF robot's root link hangs on a free joint (6 dof,
    its inertial simulated) instead of being bolted to the world.

    Raises ValueError for an invalid scene (``file:line: field.path: reason``, as
    ``plume check`` prints it), FileNotFoundError / OSError if it cannot be read.
    """

@final
class World:
    """A simulated articulation: the scene's links, joints and state.

    State arrays are float64, in joint order (``joint_names``), copied on every read;
    assign any array-like of shape (dof,) to ``q``, ``qd`` or ``tau``.
    """

    @staticmethod
    def from_toml(text: str, file: str = "<string>") -> World:
        """A world from a TOML scene given as text; ValueError if it is invalid."""
    @staticmethod
    def from_urdf(text: str, file: str = "<string>") -> World:
        """A world from a URDF robot given as text; ValueError if it is invalid."""
    def step(self, n: int = 1) -> None:
        """Advance n steps of dt; DivergenceError (state kept) if a step fails."""
    def rollout(
        self,
        tau: ArrayLike,
        steps: int | None = None,
        record: Sequence[str] | str | None = None,
        progress: bool = False,
    ) -> dict[str, _F64]:
        """Run T steps without the GIL: τ (T, nv) or (nv,) held for ``steps``; returns
        (T + 1, nq or nv) arrays of what ``record`` names (default ("q", "qd")), row 0
        the state before. A DivergenceError or Ctrl-C's KeyboardInterrupt carries the
        finished rows (``rollout``, ``rows_valid``)."""
    def forward(self) -> None:
        """Compute q̈ at the current state (into qdd) without advancing time."""
    def derivatives(self) -> tuple[_F64, _F64, _F64]:
        """(∂q̈/∂q, ∂q̈/∂q̇, M⁻¹) at the current state, analytically, each (nv, nv) with
        row i for q̈ᵢ; ∂/∂q in the tangent space for ball and free joints."""
    def reset(self) -> None:
        """Return to the scene's initial state at t = 0 and its joints (damping, springs,
        joint limits as the scene has them); keeps dt, integrator, max_qd and max_qdd."""
    @property
    def q(self) -> _F64:
        """Joint positions (rad or m), shape (dof,)."""
    @q.setter
    def q(self, value: ArrayLike) -> None: ...
    @property
    def qd(self) -> _F64:
        """Joint velocities (rad/s or m/s), shape (dof,)."""
    @qd.setter
    def qd(self, value: ArrayLike) -> None: ...
    @property
    def qdd(self) -> _F64:
        """Joint accelerations from the last step or forward(), shape (dof,)."""
    @property
    def tau(self) -> _F64:
        """Commanded joint forces (N·m or N), shape (dof,); a joint with an effort limit
        applies them clamped to it."""
    @tau.setter
    def tau(self, value: ArrayLike) -> None: ...
    @property
    def joint_names(self) -> list[str]:
        """Names of the joints that are degrees of freedom, in dof order (mimic joints,
        which follow others, are in `joint_positions()`)."""
    def joint_positions(self) -> dict[str, float | list[float]]:
        """Every moving joint's configuration by name, mimic joints included (the joints
        `q` leaves out, each at `multiplier·q_leader + offset`): a float for a 1-dof joint,
        a list of 4 (ball) or 7 (free) floats otherwise, in tree order."""
    @property
    def link_names(self) -> list[str]:
        """Names of every link, parent before child (the order of link_poses())."""
    @property
    def dof(self) -> int:
        """Degrees of freedom (nv)."""
    @property
    def nq(self) -> int:
        """Length of q (a ball joint has 4 coordinates, a free joint 7)."""
    @property
    def nv(self) -> int:
        """Length of qd, qdd and tau (a ball joint has 3, a free joint 6)."""
    @property
    def dof_names(self) -> list[str]:
        """Names of the velocity coordinates: a 1-dof joint's name, or name.vx … name.wz."""
    @property
    def time(self) -> float:
        """Simulated time, s."""
    @property
    def dt(self) -> float:
        """Time step of step(), s."""
    @dt.setter
    def dt(self, value: float) -> None: ...
    @property
    def integrator(self) -> str:
        """'semi-implicit-euler', 'explicit-euler', 'rk4', 'dopri5', 'implicit-midpoint', 'implicit-euler' or 'gauss4'."""
    @integrator.setter
    def integrator(self, value: str) -> None: ...
    @property
    def max_qd(self) -> float:
        """Largest allowed |q̇| after a step (inf, the default: none)."""
    @max_qd.setter
    def max_qd(self, value: float) -> None: ...
    @property
    def max_qdd(self) -> float:
        """Largest allowed |q̈| (default 1e6, as ``plume run --max-qdd``; inf: none)."""
    @max_qdd.setter
    def max_qdd(self, value: float) -> None: ...
    @property
    def gravity(self) -> _F64:
        """Gravity in the world frame (m/s²), shape (3,)."""
    @property
    def scene_file(self) -> str:
        """The scene file's name as given ('<string>' for text)."""
    @property
    def scene_text(self) -> str:
        """The scene's text, exactly as loaded."""
    @property
    def notes(self) -> list[str]:
        """What plume read but does not simulate, and inertias no real body has
        (simulated as given): one line each, as `plume check` prints them."""
    @property
    def effort_clamps(self) -> int:
        """How many commanded joint forces have been clamped to their effort limit: one
        per joint each time the world reads a τ beyond its limit, which it does before
        the first step after any change to its state (setting `tau`, `q`, ...)."""
    def energy(self) -> tuple[float, float]:
        """(kinetic, potential) energy in J at the current state."""
    def link_poses(self) -> _F64:
        """World pose of every link frame, shape (links, 4, 4) homogeneous transforms."""
    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> _F64:
        """RNEA: τ producing qdd at (q, qd) under gravity (no springs/damping), shape (dof,)."""
    def mass_matrix(self, q: ArrayLike | None = None) -> _F64:
        """CRBA mass matrix M(q) (armature included), shape (dof, dof); q defaults to the current q."""
    def momentum(self) -> tuple[_F64, _F64]:
        """(linear (3,), angular (3,)) momentum in world coordinates about the world origin."""
    def set_external_force(
        self,
        link_name: str,
        force: ArrayLike,
        torque: ArrayLike | None = None,
        point: ArrayLike | None = None,
    ) -> None:
        """Hold a world-frame force and torque on a link; the force acts at point (link frame, default: its com)."""
    def clear_external_forces(self) -> None:
        """Remove every external force."""
    def set_damping(self, link_name: str, damping: float | None) -> None:
        """Set (>= 0) or remove (None) a 1-dof joint's viscous damping, until reset()."""
    def set_spring(self, link_name: str, stiffness: float | None, rest: float = 0.0) -> None:
        """Set (stiffness >= 0, towards rest) or remove (None) a 1-dof joint's spring."""
    def set_limit(
        self,
        link_name: str,
        limit: tuple[float, float] | None,
        stiffness: float | None = None,
        damping: float | None = None,
    ) -> None:
        """Limit a 1-dof joint to (lower, upper) (-inf/inf for an open end) with a
        spring-damper stop (the default stop if stiffness/damping are None), or remove
        the limit (None)."""
    def set_effort_limit(self, link_name: str, effort: float | None) -> None:
        """Clamp a 1-dof joint's applied force to ±effort (> 0), or remove the clamp (None)."""
    def set_armature(self, link_name: str, armature: float | None) -> None:
        """Set (>= 0) or remove (None) a 1-dof joint's armature (rotor inertia)."""
    def record(self, path: _Path) -> Recording:
        """Record to an MCAP trace at path (the file `plume run` writes); a context manager."""
    def serve(
        self, port: int = 8765, speed: float | None = 1.0, path: _Path | None = None
    ) -> Recording:
        """Serve the run live to Foxglove (WebSocket on 127.0.0.1:port; 0: any free port),
        step() paced at real time × speed (None: unpaced), and write a trace to path if
        given; a context manager."""

@final
class Recording:
    """An open MCAP recording or live view of a World; closes on leaving a with block or
    on close()."""

    @property
    def path(self) -> pathlib.Path | None:
        """The trace file (None: a live view only)."""
    @property
    def port(self) -> int | None:
        """The live view's port on 127.0.0.1 (None: no live view)."""
    @property
    def url(self) -> str | None:
        """The live view's ws://127.0.0.1:PORT address, to open in Foxglove."""
    @property
    def closed(self) -> bool:
        """Whether the trace is finished."""
    @property
    def frames(self) -> int:
        """Frames (time instants) written so far."""
    def close(self) -> None:
        """Finish the trace with outcome 'completed' (closing twice does nothing)."""
    def __enter__(self) -> Recording: ...
    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc_value: BaseException | None,
        traceback: TracebackType | None,
    ) -> bool: ...

@final
class Batch:
    """count copies of one scene stepped together; state arrays are (count, dof)."""

    def __new__(
        cls, scene: _Path | World, count: int, threads: int | None = None
    ) -> Batch:
        """scene: a scene file path or a World (its scene at the initial state).

        threads: how many threads a step shares the copies over (None: PLUME_THREADS,
        else the machine's available parallelism)."""
    @staticmethod
    def from_toml(
        text: str, count: int, file: str = "<string>", threads: int | None = None
    ) -> Batch:
        """A batch from a TOML scene given as text."""
    def step(self, n: int = 1) -> None:
        """Advance every copy n steps of dt without the GIL; DivergenceError if one fails."""
    def rollout(
        self,
        tau: ArrayLike,
        steps: int | None = None,
        record: Sequence[str] | str | None = None,
        progress: bool = False,
    ) -> dict[str, _F64]:
        """Run T steps of every copy without the GIL: τ (T, count, nv) or (count, nv) held
        for ``steps``; returns (T + 1, count, nq or nv) arrays of what ``record`` names
        (default ("q", "qd")), row 0 the state before. A DivergenceError names the copy
        (``copy``) and, like Ctrl-C's KeyboardInterrupt, carries the finished rows
        (``rollout``, ``rows_valid``)."""
    def forward(self) -> None:
        """Compute q̈ of every copy without advancing time."""
    def derivatives(self) -> tuple[_F64, _F64, _F64]:
        """(∂q̈/∂q, ∂q̈/∂q̇, M⁻¹) of every copy, each (count, nv, nv)."""
    def reset(self) -> None:
        """Every copy back to the scene's initial state at t = 0."""
    @property
    def q(self) -> _F64:
        """Joint positions, shape (count, dof); assign (count, dof) or (dof,) for all."""
    @q.setter
    def q(self, value: ArrayLike) -> None: ...
    @property
    def qd(self) -> _F64:
        """Joint velocities, shape (count, dof)."""
    @qd.setter
    def qd(self, value: ArrayLike) -> None: ...
    @property
    def qdd(self) -> _F64:
        """Joint accelerations, shape (count, dof)."""
    @property
    def tau(self) -> _F64:
        """Applied joint forces, shape (count, dof)."""
    @tau.setter
    def tau(self, value: ArrayLike) -> None: ...
    def energy(self) -> _F64:
        """(kinetic, potential) of every copy in J, shape (count, 2)."""
    @property
    def count(self) -> int:
        """Number of copies."""
    @property
    def dof(self) -> int:
        """Degrees of freedom of each copy (nv)."""
    @property
    def nq(self) -> int:
        """Length of each copy's q (the columns of q)."""
    @property
    def nv(self) -> int:
        """Length of each copy's qd, qdd and tau."""
    @property
    def dof_names(self) -> list[str]:
        """Names of the velocity coordinates (the columns of qd, qdd, tau)."""
    def set_external_force(
        self,
        link_name: str,
        force: ArrayLike,
        torque: ArrayLike | None = None,
        point: ArrayLike | None = None,
    ) -> None:
        """Hold a world-frame force and torque on a link of every copy; each a (3,) or (count, 3) array."""
    @property
    def joint_names(self) -> list[str]:
        """Names of the moving joints (the columns of q)."""
    @property
    def time(self) -> float:
        """Simulated time, s."""
    @property
    def dt(self) -> float:
        """Time step, s."""
    @dt.setter
    def dt(self, value: float) -> None: ...
    @property
    def integrator(self) -> str:
        """The integrator's name."""
    @integrator.setter
    def integrator(self, value: str) -> None: ...
    @property
    def max_qdd(self) -> float:
        """Largest allowed |q̈| (default 1e6, as ``plume run --max-qdd``; inf: none)."""
    @max_qdd.setter
    def max_qdd(self, value: float) -> None: ...
    @property
    def threads(self) -> int:
        """Threads a step shares the copies over (≥ 1; under ~2048 links in all, one)."""
    @threads.setter
    def threads(self, value: int) -> None: ...
    def __len__(self) -> int: ...
