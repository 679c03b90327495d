"""From run configs to recordings: the glue between the runner and :mod:`latent.recording.writer`.

The recorder lives beside the simulation: a run is re-simulated alone (``simulate_one``, the same
streams as run ``run_index`` of the batch, so the same steps) with Q snapshots, and its raw arrays
are handed to :func:`latent.recording.writer.write_recording`, which logs them in bulk. The kernel is never
slowed by recording.

Q snapshots are kept every step when that fits a budget of :data:`SNAPSHOT_CELL_BUDGET` cell
values per trace, else every k-th step with the smallest k that fits (recorded in the file by the
``q_steps`` the snapshots carry).
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from latent.agents.registry import MODEL_BASED_AGENTS
from latent.analysis.stats import bootstrap_mean_ci
from latent.common.errors import LatentError
from latent.recording.trace import AgentTrace, run_label
from latent.recording.writer import write_recording
from latent.run.simulate import RunConfig, simulate_one, world_for, world_of
from latent.storage.cache import cached_simulate

SNAPSHOT_CELL_BUDGET = 1_000_000  # snapshots x cells per trace (x4 actions, float32: about 16 MB raw)
RESAMPLES = 1000
MAX_DETAILED_RUNS = 8  # runs recorded with values, policy and model in one file (--run / --where / --all-runs)


def snapshot_interval(steps: int, n_cells: int, budget: int = SNAPSHOT_CELL_BUDGET) -> int:
    """Smallest k such that snapshots every k steps fit ``budget`` cell values."""
    return max(1, math.ceil(steps * n_cells / budget))


def mean_cumulative(config: RunConfig, length: int, seed: int = 0) -> dict[str, np.ndarray]:
    """Mean over all runs of the cumulative reward at steps 1..length, with a 95% bootstrap band.

    Runs of an episode protocol that ended earlier carry their total on flat.
    """
    result, _ = cached_simulate(config)
    cum = result.cumulative_reward()  # padding counts 0: runs that ended early carry on flat
    if cum.shape[1] < length:
        cum = np.concatenate([cum, np.repeat(cum[:, -1:], length - cum.shape[1], axis=1)], axis=1)
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, zlib.crc32(config.agent.encode())])))
    return bootstrap_mean_ci(cum[:, :length], rng, resamples=RESAMPLES)


def trace_for(
    config: RunConfig,
    label: str,
    run_index: int = 0,
    snapshot_every: int | None = None,
    band: dict[str, np.ndarray] | None = None,
    outcome: str | None = None,
    budget: int = SNAPSHOT_CELL_BUDGET,
    with_band: bool = True,
    share: int = 1,
) -> AgentTrace:
    """One run of ``config`` as an :class:`AgentTrace`, against the mean of all its runs.

    ``band`` (``mean``/``low``/``high`` per step, e.g. from the pipeline's ``cumulative.csv``) is
    computed here from the cached batch when not given, there is more than one run and
    ``with_band``. ``outcome`` names the run and what came of it (see :class:`AgentTrace`);
    ``budget`` is the snapshot budget of this trace when ``snapshot_every`` is not given, ``share``
    its share of the model budget (see :class:`AgentTrace`).
    """
    n_cells = world_for(config).maze.n_states
    if snapshot_every is None:
        length = config.steps if config.steps is not None else len(simulate_one(config, run_index).states)
        snapshot_every = snapshot_interval(length, n_cells, budget)
    run = simulate_one(config, run_index, snapshot_every=snapshot_every)
    T = len(run.states)
    if band is None and config.runs > 1 and with_band:
        band = mean_cumulative(config, T)
    if band is not None:
        band = {k: np.asarray(band[k], dtype=np.float64)[:T] for k in ("mean", "low", "high")}
    onset = config.reward_from_episode
    intended = None
    if config.slip > 0 and config.agent in MODEL_BASED_AGENTS:
        steps = np.arange(1, T + 1)
        phase = (steps > config.switch_step).astype(np.int64) if config.switch_step else np.zeros(T, dtype=np.int64)
        intended = world_for(config).next_state[phase, run.states, run.actions]
    return AgentTrace(
        label=label,
        agent=config.agent,
        states=run.states,
        actions=run.actions,
        rewards=run.rewards,
        next_states=run.next_states,
        episodes=run.episodes,
        q_steps=run.snapshot_steps,
        q_values=run.snapshots.astype(np.float32),
        mean_cumulative=None if band is None else band["mean"],
        ci_low=None if band is None else band["low"],
        ci_high=None if band is None else band["high"],
        reward_onset_episode=None if onset in (None, 1) else onset - 1,
        outcome=outcome,
        share=share,
        intended_next=intended,
        model=getattr(config.params, "model", "last"),
        model_decay=getattr(config.params, "model_decay", 1.0),  # Python agents have neither
        sr_fields=None if run.extras is None else run.extras.get("sr_field"),
        sr_weights=None if run.extras is None else run.extras.get("sr_w"),
        world=config.maze,
    )


def record(
    path: str | Path | None,
    maze_name: str,
    switch_step: int | None,
    traces: Sequence[AgentTrace],
    spawn: bool = False,
    blueprint=None,
) -> None:  # noqa: ANN001
    """Write ``traces`` of runs on the maze ``maze_name`` (a built-in name or a map file) to ``path``
    (``blueprint``: a layout replacing the default one)."""
    maze = world_of(maze_name).maze
    if world_of(maze_name).is_graph:  # latent.recording.graph_writer: every trace's own graph
        from latent.recording.graph_writer import write_graph_recording

        names = dict.fromkeys([maze_name, *(tr.world for tr in traces if tr.world is not None)])
        graphs = {name: world_of(name).maze for name in names}
        if not all(world_of(name).is_graph for name in names):
            raise LatentError(f"{maze_name}: a recording holds runs on graphs or on one maze, not both")
        write_graph_recording(
            path,
            graphs=graphs,
            world=maze_name,
            switch_step=switch_step,
            traces=traces,
            spawn=spawn,
            blueprint=blueprint,
        )
        return
    write_recording(
        path,
        maze_name=maze.name,
        rows=maze.rows,
        cols=maze.cols,
        walls_before=maze.walls[0],
        walls_after=maze.walls[1],
        start=maze.start,
        goal=maze.goal,
        switch_step=switch_step,
        traces=traces,
        spawn=spawn,
        blueprint=blueprint,
    )


def _folder_for(output: str | Path) -> Path:
    path = Path(output)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise LatentError(f"{path}: cannot create its folder ({exc.strerror})") from None
    return path


def record_single(
    config: RunConfig, output: str | Path, snapshot_every: int | None = None, spawn: bool = False, run_index: int = 0
) -> Path:
    """``latent record``: one run of ``config`` (run ``run_index``, default 0) into ``output``."""
    path = _folder_for(output)
    trace = trace_for(config, config.agent, run_index, snapshot_every)
    record(path, config.maze, config.switch_step, [trace], spawn=spawn)
    return path


def record_runs(
    config: RunConfig,
    output: str | Path,
    chosen: Sequence[tuple[int, str]],
    snapshot_every: int | None = None,
    spawn: bool = False,
) -> Path:
    """``latent record --run R / --where``: the ``chosen`` runs ``(run, outcome text)`` of ``config``,
    each as it ran in the batch (``simulate_one``: the same streams), labelled
    ``<agent>/runs/<r>``. The budgets are shared: each of n traces gets ``SNAPSHOT_CELL_BUDGET // n``
    snapshot cells and ``TAU_CELL_BUDGET // n`` model cells."""
    if len(chosen) > MAX_DETAILED_RUNS:
        raise LatentError(
            f"--run/--where: {len(chosen)} runs chosen; at most {MAX_DETAILED_RUNS} are recorded in "
            f"detail (add --limit N, or use --all-runs for positions of every run)"
        )
    path = _folder_for(output)
    budget = SNAPSHOT_CELL_BUDGET // max(1, len(chosen))
    band = mean_cumulative(config, _run_length(config)) if config.runs > 1 else None
    # The mean of all runs and its band ride on the first trace only (one copy in the plot).
    traces = [
        trace_for(
            config,
            run_label(config.agent, r),
            r,
            snapshot_every,
            band=band if i == 0 else None,
            outcome=text,
            budget=budget,
            with_band=False,
            share=len(chosen),
        )
        for i, (r, text) in enumerate(chosen)
    ]
    record(path, config.maze, config.switch_step, traces, spawn=spawn)
    return path


def _run_length(config: RunConfig) -> int:
    """The longest run of the batch (its steps for a fixed-steps protocol)."""
    if config.steps is not None:
        return int(config.steps)
    result, _ = cached_simulate(config)
    return int(result.lengths.max())
