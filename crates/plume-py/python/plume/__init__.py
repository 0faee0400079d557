"""plume: forward dynamics of articulated rigid bodies (Featherstone's ABA) from Python.

    >>> import plume
    >>> world = plume.load("scenes/double_pendulum_45.toml")
    >>> world.step(60)                      # one second at dt = 1/60 s
    >>> world.q, world.qd                   # float64 arrays in joint order
    >>> kinetic, potential = world.energy()

- ``plume.load(path)`` / ``World.from_toml(text)``: a scene (TOML or URDF) as a World.
- ``World``: ``step(n)``, ``forward()``, ``reset()``; state ``q``, ``qd``, ``qdd``,
  ``tau``; ``energy()``, ``link_poses()``, ``inverse_dynamics()``, ``mass_matrix()``;
  ``record(path)`` writes the MCAP trace ``plume run`` writes.
- ``Batch(scene, count)``: many copies stepped together, state as (count, dof) arrays;
  ``Batch.rollout(tau, steps)`` runs T steps without the GIL and returns the states as
  (T + 1, count, dof) arrays; ``plume.rollout(world, tau)`` does the same for one world.
- ``DivergenceError`` (a RuntimeError): a step whose result is not finite, or beyond
  ``max_qdd`` (default 1e6 rad/s² or m/s², as ``plume run --max-qdd``; ``inf`` lifts it)
  or ``max_qd`` (default: none).

State arrays are copies (plume's state lives in its ECS): read ``world.q`` once per step,
not once per element.
"""

from ._plume import Batch, DivergenceError, Recording, World, __version__, load, rollout

__all__ = ["Batch", "DivergenceError", "Recording", "World", "__version__", "load", "rollout"]

