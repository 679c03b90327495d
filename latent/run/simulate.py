"""One generic runner: a :class:`RunConfig` in, raw per-run per-step arrays (:class:`RunResult`) out.

Seeding (reproducible by construction): ``SeedSequence(seed).spawn(runs)`` gives one child per run
index; each child spawns three streams, for acting, planning and slip, each a ``PCG64``
``Generator``. Run r therefore sees the same streams whatever the number of runs, the order in
which runs are executed, the thread or the process; and every agent of an experiment sees the same
streams in run r (common random numbers). Runs are spread over threads: the kernel releases the GIL.
"""

from __future__ import annotations

import contextvars
import os
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from functools import lru_cache

import numpy as np

from latent.agents.python import is_python_agent
from latent.common.errors import ConfigError
from latent.run.config import DEFAULT_MAX_STEPS, RunConfig
from latent.run.results import RunOutput, RunResult, SingleRun
from latent.run.streams import run_streams
from latent.world.transitions import World, world_of

__all__ = [
    "DEFAULT_MAX_STEPS",
    "RunConfig",
    "RunResult",
    "SingleRun",
    "run_streams",
    "simulate",
    "simulate_one",
    "world_for",
    "world_of",
]


def world_for(config: RunConfig) -> World:
    """The config's world; a graph refuses what its tables cannot run (one line, the run not begun)."""
    world = world_of(config.maze)
    if world.is_graph:
        if config.slip:
            raise ConfigError(f"slip: a graph world ({config.maze}) has no directions to slip between; use 0")
        if config.agent == "prioritized-sweeping" and world.neighbours.shape[1] > 5:
            s = int(np.flatnonzero(world.neighbours[:, 5:].max(axis=1) >= 0)[0])
            raise ConfigError(
                f"{config.maze}: state {world.maze.states[s]} has more than 4 predecessors; prioritized sweeping "
                "looks for predecessors in 5 neighbour slots (latent.world.graphs.graph_neighbours)"
            )
        if world.maze.stochastic and not is_python_agent(config.agent):
            raise ConfigError(
                f"{config.maze}: a graph with stochastic actions runs with Python agents and the Gymnasium env only "
                f"(agent {config.agent} runs compiled on deterministic tables)"
            )
    return world


def simulate_one(config: RunConfig, run_index: int = 0, snapshot_every: int = 0) -> SingleRun:
    """Run ``run_index`` of ``config`` alone, keeping Q snapshots every ``snapshot_every`` steps.

    Identical, step for step, to run ``run_index`` of :func:`simulate` (same streams).
    """
    if isinstance(snapshot_every, bool) or not isinstance(snapshot_every, (int, np.integer)) or snapshot_every < 0:
        raise ConfigError(f"snapshot_every: {snapshot_every!r} must be an integer >= 0")
    if isinstance(run_index, bool) or not isinstance(run_index, (int, np.integer)) or not 0 <= run_index < config.runs:
        raise ConfigError(f"run_index: {run_index!r} must be in [0, {config.runs - 1}]")
    return SingleRun.of(_run(config, world_for(config), int(run_index), int(snapshot_every)))


def _run(config: RunConfig, world: World, run_index: int, snapshot_every: int, keep_steps: bool = True) -> RunOutput:
    if is_python_agent(config.agent):
        from latent.run.python_runner import run_python_agent

        return run_python_agent(config, run_index, snapshot_every)
    from latent.run.compiled import run_compiled  # numba loads only where something is simulated

    return run_compiled(config, world, run_index, snapshot_every, keep_steps)


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1))


def simulate(
    config: RunConfig,
    *,
    workers: int | None = None,
    progress: Callable[[int], None] | None = None,
    snapshot_every: int = 0,
) -> RunResult:
    """All runs of ``config``, spread over ``workers`` threads (default: all cores; a Python agent's
    runs one after another, in this thread: it holds the GIL).

    ``progress`` (if given) is called with 1 after each finished run. With ``snapshot_every = k``
    the result also holds every run's Q table initially and after every k-th step.
    """
    if isinstance(snapshot_every, bool) or not isinstance(snapshot_every, int) or snapshot_every < 0:
        raise ConfigError(f"snapshot_every: {snapshot_every!r} must be an integer >= 0")
    python = is_python_agent(config.agent)
    if python and (config.until_optimal is not None or config.totals_only):
        raise ConfigError(
            f"agent {config.agent}: until_optimal and totals_only need a built-in agent "
            "(the greedy check runs in the compiled kernel)"
        )
    world = world_for(config)
    _map_large_blocks()
    keep_steps = not (config.totals_only and snapshot_every == 0)  # totals only: the loop writes no steps

    def one(r: int) -> RunOutput:
        out = _run(config, world, r, snapshot_every, keep_steps)
        out.model_next = out.last_tried = out.model_outcomes = out.model_counts = None  # simulate_one's only
        if config.totals_only:  # new empty arrays: a view would keep the run's arrays alive
            for name in ("states", "actions", "rewards", "next_states", "episodes"):
                setattr(out, name, np.empty(0, dtype=getattr(out, name).dtype))
            out.q_final = np.empty((0, 4), dtype=out.q_final.dtype)
        return out

    outs, seconds = _map_runs(config, 1 if python else workers, progress, one)
    return RunResult.stack(config, outs, seconds, snapshot_every, world.maze.n_states)


@lru_cache(maxsize=1)
def _map_large_blocks() -> None:
    """Have glibc serve every block of 64 KiB or more with its own mmap (``mallopt(M_MMAP_THRESHOLD)``),
    so a run's arrays go back to the system when they are freed. By default the threshold grows
    with the blocks freed (up to 32 MiB), runs' arrays then come from the heap, and the heap,
    fragmented by the stacked arrays, never shrinks: ``--runs 200 --steps 100000`` peaked at 2.0x
    its per-step arrays instead of 1.3x. Elsewhere (not glibc) a no-op."""
    try:
        import ctypes

        libc = ctypes.CDLL(None)
        libc.mallopt(ctypes.c_int(-3), ctypes.c_int(1 << 16))  # M_MMAP_THRESHOLD
    except (OSError, AttributeError):
        pass


# Set by latent.run.budget.watch around a job: called with each finished run's length, it raises
# to stop a job whose projected peak passed the memory limit (the runs not started are skipped).
GROWTH_CHECK: contextvars.ContextVar[Callable[[int], None] | None] = contextvars.ContextVar(
    "latent_growth_check", default=None
)


def _map_runs(
    config: RunConfig,
    workers: int | None,
    progress: Callable[[int], None] | None,
    one: Callable[[int], object],
) -> tuple[list, float]:
    """``[one(r) for r in range(runs)]`` over ``workers`` threads, and its wall time (compilation excluded)."""
    workers = workers or default_workers()
    grew = GROWTH_CHECK.get()  # an episode job's re-check as it grows (latent.run.budget.watch)
    stopped = threading.Event()

    def run(r: int):
        if stopped.is_set():  # the job was stopped: the runs not started are skipped
            return None
        res = one(r)
        if grew is not None:
            try:
                grew(int(res.n_steps))
            except BaseException:
                stopped.set()
                raise
        if progress is not None:
            progress(1)
        return res

    warm_up(config)
    t0 = time.perf_counter()
    if workers == 1 or config.runs == 1:
        outs = [run(r) for r in range(config.runs)]
    else:
        with ThreadPoolExecutor(max_workers=workers) as pool:
            outs = list(pool.map(run, range(config.runs)))
    return outs, time.perf_counter() - t0


_WARM: set[str] = set()


def warm_up(config: RunConfig) -> None:
    """Compile (or load from numba's cache) the kernel before timing, on a 1-step run."""
    key = "python" if is_python_agent(config.agent) else config.agent
    if key in _WARM or key == "python":
        return
    tiny = replace(
        config, steps=1, episodes=None, switch_step=None, max_steps=None, runs=1, until_optimal=None, totals_only=False
    )
    _run(tiny, world_for(tiny), 0, 1)
    _WARM.add(key)
