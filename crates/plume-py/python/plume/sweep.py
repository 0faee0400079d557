"""Sweeps: one scene over many variations, on this machine's cores or a Ray cluster.

    >>> import plume.sweep
    >>> out = plume.sweep.run("scenes/double_pendulum_45.toml",
    ...                       [{"q": [a, 0.0]} for a in (0.1, 0.5, 1.0)], steps=600)
    >>> out["q"].shape, out["status"]
    ((3, 601, 2), ['completed', 'completed', 'completed'])

Each variation is a dict with any of ``q`` (nq,), ``qd`` (nv,), ``tau`` ((nv,) held, or
(steps, nv) one row a step), ``dt`` and ``integrator``; what it leaves out is the
scene's. The result holds one array per recorded quantity, shape (len(variations),
steps + 1, nq or nv), row 0 the initial state, and ``status``: per variation
"completed" or the divergence message (``World.step``'s), its rows after the failed step
NaN. The values are bit for bit those of stepping each variation alone in a ``World``.

Variations that share dt and integrator run together as ``Batch`` rollouts, in chunks
spread over worker processes (``backend="local"``) or Ray tasks (``backend="ray"``,
on whatever cluster ``ray.init()`` connects to; ``pip install plume[ray]``). A batch
steps its copies in SIMD lanes with each copy's arithmetic its own, so a chunk gives
each variation the bits it gives alone. Dormand–Prince and implicit midpoint choose
their substeps and iterations for a whole batch (implicit Euler too), so their variations run one per
batch. A copy that diverges stops its batch; the chunk then runs again without it.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from . import Batch, DivergenceError, World

__all__ = ["run"]

KEYS = ("q", "qd", "tau", "dt", "integrator")
# Integrators whose step decisions are shared by a batch's copies (see above).
ALONE = ("dopri5", "implicit-midpoint", "implicit-euler", "gauss4")


def run(
    scene,
    variations,
    steps,
    backend="local",
    record=("q", "qd"),
    chunk=None,
    workers=None,
    progress=False,
):
    """Run every variation of ``scene`` for ``steps`` steps; see the module docstring.

    ``scene`` is a scene file path (TOML or URDF) or TOML text. ``chunk`` is the number
    of variations per batch (default: enough for two chunks per worker); ``workers``
    the local processes (default: every core). ``progress=True`` shows a tqdm bar of
    chunks (if tqdm is installed). Ctrl-C stops the sweep: the KeyboardInterrupt's
    ``partial`` is the result so far, the variations not run marked "not run".
    """
    text, urdf = _scene_text(scene)
    steps = _steps(steps)
    record = _record(record)
    world, checker = _world(text, urdf), _world(text, urdf)
    variations = [_variation(k, v, world, checker, steps) for k, v in enumerate(variations)]
    out = {name: np.full((len(variations), steps + 1, _width(world, name)), np.nan) for name in record}
    out["status"] = ["not run"] * len(variations)
    tasks = _tasks(text, urdf, variations, steps, record, chunk, workers, world.integrator)
    if backend == "local":
        results = _local(tasks, workers)
    elif backend == "ray":
        results = _ray(tasks)
    else:
        raise ValueError(f"backend: expected 'local' or 'ray', got {backend!r}")
    bar = _bar(progress, len(tasks))
    try:
        for indices, arrays, status in results:
            for name in record:
                out[name][indices] = arrays[name]
            for k, s in zip(indices, status):
                out["status"][k] = s
            if bar is not None:
                bar.update(1)
    except KeyboardInterrupt as e:
        e.partial = out
        raise
    finally:
        if bar is not None:
            bar.close()
        close = getattr(results, "close", None)
        if close is not None:
            close()
    return out


def run_chunk(text, urdf, dt, integrator, variations, steps, record):
    """Run one chunk of variations (all with this dt and integrator) as a Batch.

    Returns (indices, {name: (n, steps + 1, width) array}, status). A copy that
    diverges gets its rows up to the failed step and the message; the others run again
    without it, from the start, so that every copy's steps are its own.
    """
    indices = [v["index"] for v in variations]
    world = _world(text, urdf)
    arrays = {name: np.full((len(variations), steps + 1, _width(world, name)), np.nan) for name in record}
    status = ["completed"] * len(variations)
    live = list(range(len(variations)))
    while live:
        batch = Batch(world, len(live), threads=1)
        if dt is not None:
            batch.dt = dt
        if integrator is not None:
            batch.integrator = integrator
        batch.q = np.array([variations[k]["q"] for k in live])
        batch.qd = np.array([variations[k]["qd"] for k in live])
        taus = [variations[k]["tau"] for k in live]
        if all(t.ndim == 1 for t in taus):  # all held: no (steps, count, nv) array
            held, tau = True, np.array(taus)
        else:
            held, tau = False, np.stack([np.broadcast_to(t, (steps, t.shape[-1])) for t in taus], axis=1)
        try:
            got = batch.rollout(tau, steps=steps if held else None, record=record)
        except DivergenceError as e:
            # A solver failure names no copy; it only happens to integrators run alone.
            copy = 0 if e.copy is None else e.copy
            failed = live[copy]
            for name in record:
                arrays[name][failed, : e.rows_valid] = e.rollout[name][:, copy]
            status[failed] = str(e).removeprefix(f"copy {e.copy}: ") if e.copy is not None else str(e)
            live.remove(failed)
            continue
        for name in record:
            arrays[name][live] = np.swapaxes(got[name], 0, 1)
        break
    return indices, arrays, status


def _scene_text(scene):
    """The scene as text, and whether it is URDF: workers build from the text, so a
    cluster needs no shared files."""
    if isinstance(scene, os.PathLike) or (isinstance(scene, str) and "\n" not in scene and Path(scene).is_file()):
        path = Path(scene)
        return path.read_text(), path.suffix.lower() == ".urdf"
    if isinstance(scene, str):
        return scene, False
    raise TypeError("scene: expected a scene file path or TOML text")


def _world(text, urdf):
    return World.from_urdf(text) if urdf else World.from_toml(text)


def _steps(steps):
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 0:
        raise ValueError(f"steps: expected an integer ≥ 0, got {steps!r}")
    return int(steps)


def _record(record):
    names = (record,) if isinstance(record, str) else tuple(record)
    for name in names:
        if name not in ("q", "qd", "qdd", "tau"):
            raise ValueError(f"record: unknown quantity {name!r} (expected 'q', 'qd', 'qdd' or 'tau')")
    return tuple(dict.fromkeys(names))


def _width(world, name):
    return world.nq if name == "q" else world.nv


def _variation(k, v, world, checker, steps):
    """One variation, checked and filled in with the scene's values."""
    if not isinstance(v, dict):
        raise TypeError(f"variations[{k}]: expected a dict, got {type(v).__name__}")
    for key in v:
        if key not in KEYS:
            raise ValueError(f"variations[{k}]: unknown key {key!r} (expected one of {', '.join(KEYS)})")

    def vector(key, default, n):
        a = np.asarray(v.get(key, default), dtype=np.float64)
        if a.shape != (n,):
            raise ValueError(f"variations[{k}].{key}: expected shape ({n},), got {a.shape}")
        return a

    tau = np.asarray(v.get("tau", world.tau), dtype=np.float64)
    if tau.shape not in ((world.nv,), (steps, world.nv)):
        raise ValueError(
            f"variations[{k}].tau: expected shape ({world.nv},) or ({steps}, {world.nv}), got {tau.shape}"
        )
    dt = v.get("dt")
    if dt is not None and not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise ValueError(f"variations[{k}].dt: must be finite and > 0 (got {dt!r})")
    integrator = v.get("integrator")
    if integrator is not None:
        try:
            checker.integrator = integrator  # the bindings' own parser
        except (TypeError, ValueError) as e:
            raise ValueError(f"variations[{k}].integrator: {e}") from None
    return {
        "index": k,
        "q": vector("q", world.q, world.nq),
        "qd": vector("qd", world.qd, world.nv),
        "tau": tau,
        "dt": None if dt is None else float(dt),
        "integrator": integrator,
    }


def _tasks(text, urdf, variations, steps, record, chunk, workers, default_integrator):
    """The chunks: variations grouped by (dt, integrator), split into batches."""
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1):
        raise ValueError(f"chunk: expected an integer ≥ 1, got {chunk!r}")
    groups = {}
    for v in variations:
        groups.setdefault((v["dt"], v["integrator"]), []).append(v)
    cores = workers or os.cpu_count() or 1
    tasks = []
    for (dt, integrator), members in groups.items():
        alone = (integrator or default_integrator) in ALONE
        size = 1 if alone else chunk or max(1, math.ceil(len(variations) / (2 * cores)))
        for at in range(0, len(members), size):
            tasks.append((text, urdf, dt, integrator, members[at : at + size], steps, record))
    return tasks


def _local(tasks, workers):
    """Run the chunks in worker processes, yielding results as they finish."""
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from multiprocessing import get_context

    # spawn, not fork: the parent may hold plume's thread pool.
    pool = ProcessPoolExecutor(max_workers=workers or os.cpu_count(), mp_context=get_context("spawn"))
    futures = [pool.submit(run_chunk, *t) for t in tasks]
    try:
        for f in as_completed(futures):
            yield f.result()
    except BaseException:
        # Stopped early (Ctrl-C here or in the caller, a chunk's error): drop the
        # queued chunks and stop the running ones rather than wait for them.
        pool.shutdown(wait=False, cancel_futures=True)
        for process in list((getattr(pool, "_processes", None) or {}).values()):
            process.terminate()
        raise
    pool.shutdown(wait=True)


def _ray(tasks):
    """Run the chunks as Ray tasks on the cluster ``ray.init()`` connects to."""
    try:
        import ray
    except ImportError:
        raise ImportError(
            'backend="ray" needs Ray: pip install "plume[ray]" (or pip install ray)'
        ) from None
    if not ray.is_initialized():
        ray.init()
    remote = ray.remote(run_chunk)
    pending = [remote.remote(*t) for t in tasks]
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            yield ray.get(done[0])
    except BaseException:
        for ref in pending:  # stopped early (Ctrl-C, a chunk's error): stop what is left
            ray.cancel(ref, force=True)
        raise


def _bar(on, total):
    if not on:
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        import warnings

        warnings.warn("progress=True: install tqdm for a progress bar", stacklevel=3)
        return None
    return tqdm(total=total, unit="chunk", desc="sweep")
