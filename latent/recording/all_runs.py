"""``latent record --all-runs``: every run of a batch in one recording.

Every run ``r`` is logged under ``agents/<agent>/runs/<r>``: its ``position`` at every step and its
``curves/cumulative_reward`` (cheap: two numbers and one scalar per step, from the batch's arrays,
no re-simulation) and its outcome (:mod:`latent.analysis.outcomes`) as the position's label and an
event at step 0. The first :data:`DETAILED_RUNS` runs (of those chosen) are recorded in full
(values, policy, trail and, for model-based agents, the model entities: re-simulated alone with Q snapshots, the same streams), the
half of a single run's snapshot budget :data:`~latent.recording.from_config.SNAPSHOT_CELL_BUDGET`
and of its model budget :data:`~latent.recording.derive.TAU_CELL_BUDGET` (Dyna-Q+), shared
between them.
Budget of the whole file: :data:`STEP_BUDGET` run-steps (about 10 MB); runs beyond it are left out
with a warning. Measured (load about 20 on 2 cores): blocking, 3000 steps, 100 Dyna-Q runs:
11.6 MB, of which 2.6 MB the 8 detailed runs.
The mean of all runs with its 95% band rides on the first run.

Layout (:func:`all_runs_blueprint`): tabs on top, first a grid of small panels (maze + position,
one per run, :data:`PANELS_PER_PAGE` to a tab, titled with the run's outcome), then one full
panel per detailed run; below, the detailed runs' cumulative reward (at most
:data:`DETAILED_RUNS` series), the mean of all runs with its band, and the event log. Any other
run's curve is in the file under its entity path, for the viewer to add.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from latent.recording.from_config import (
    MAX_DETAILED_RUNS,
    SNAPSHOT_CELL_BUDGET,
    _folder_for,
    mean_cumulative,
    trace_for,
)
from latent.recording.trace import AgentTrace, entity_prefix, run_label
from latent.run.simulate import RunConfig, world_for
from latent.storage.cache import cached_simulate

DETAILED_RUNS = MAX_DETAILED_RUNS
PANELS_PER_PAGE = 25
# Run-steps (sum of the recorded runs' lengths) of one file: about 33 bytes each in the .rrd
# (position, cumulative reward, two timelines), so about 10 MB, plus the detailed runs.
STEP_BUDGET = 300_000


def within_budget(chosen: Sequence[tuple[int, str]], lengths: np.ndarray, budget: int = STEP_BUDGET) -> int:
    """How many of ``chosen`` (in order) fit ``budget`` run-steps (at least the detailed ones)."""
    used = np.cumsum([int(lengths[r]) for r, _ in chosen])
    return max(min(len(chosen), DETAILED_RUNS), int(np.searchsorted(used, budget, side="right")))


def light_trace(config: RunConfig, result, run: int, outcome: str, n_cells: int) -> AgentTrace:
    """Run ``run`` of the batch ``result`` as a trace with ``detail=False`` (no snapshots)."""
    n = int(result.lengths[run])
    return AgentTrace(
        label=run_label(config.agent, run),
        agent=config.agent,
        states=result.states[run, :n],
        actions=result.actions[run, :n],
        rewards=result.rewards[run, :n],
        next_states=result.next_states[run, :n],
        episodes=result.episodes[run, :n],
        q_steps=np.zeros(0, np.int64),
        q_values=np.zeros((0, n_cells, 4)),
        outcome=outcome,
        detail=False,
    )


def all_runs_blueprint(traces: Sequence[AgentTrace], rows: int, cols: int):  # noqa: ANN201
    """The layout of an ``--all-runs`` recording (module docstring)."""
    import rerun as rr
    import rerun.blueprint as rrb

    from latent.recording.blueprint import TRAIL_STEPS

    bounds = rrb.VisualBounds2D(x_range=[0.0, float(cols)], y_range=[0.0, float(rows)])
    wide = cols > 2 * rows
    pages = []
    for i in range(0, len(traces), PANELS_PER_PAGE):
        page = traces[i : i + PANELS_PER_PAGE]
        # The panel's title names the run and its outcome; the point's label would hide the maze.
        panels = [
            rrb.Spatial2DView(
                name=t.outcome or t.label,
                origin="/",
                visual_bounds=bounds,
                contents=["/maze/grid", f"/{entity_prefix(t.label)}/position"],
                overrides={f"/{entity_prefix(t.label)}/position": rr.Points2D.from_fields(show_labels=False)},
            )
            for t in page
        ]
        first, last = page[0].label.rsplit("/", 1)[-1], page[-1].label.rsplit("/", 1)[-1]
        pages.append(rrb.Grid(*panels, grid_columns=2 if wide else 5, name=f"runs {first}-{last}"))
    detailed = [t for t in traces if t.detail]
    full = []
    for t in detailed:
        p = "/" + entity_prefix(t.label)
        contents = ["/maze/grid", f"{p}/values", f"{p}/policy", f"{p}/trail", f"{p}/position"]
        full.append(
            rrb.Spatial2DView(
                name=t.outcome or t.label,
                origin="/",
                visual_bounds=bounds,
                contents=contents,
                overrides={
                    f"{p}/trail": [
                        rrb.VisibleTimeRanges(
                            timeline="step",
                            start=rr.TimeRangeBoundary.cursor_relative(seq=-TRAIL_STEPS),
                            end=rr.TimeRangeBoundary.cursor_relative(),
                        ),
                        rr.Points2D.from_fields().visualizer(),
                    ]
                },
            )
        )
    runs_plot = rrb.TimeSeriesView(
        name="detailed runs: cumulative reward",
        origin="/",
        contents=[f"/{entity_prefix(t.label)}/curves/cumulative_reward" for t in detailed],
    )
    mean_plot = rrb.TimeSeriesView(
        name="mean of all runs, 95% band",
        origin="/",
        contents=[
            f"/{entity_prefix(t.label)}/curves/{what}" for t in detailed[:1] for what in ("mean_cumulative", "ci")
        ],
    )
    log = rrb.TextLogView(
        name="events", origin="/", contents=["/events", *(f"/{entity_prefix(t.label)}/events" for t in detailed)]
    )
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Tabs(*pages, *full),
            rrb.Horizontal(rrb.Tabs(runs_plot, mean_plot), log, column_shares=[3, 2]),
            row_shares=[3, 2],
        ),
        rrb.BlueprintPanel(state="collapsed"),  # the panels' titles need the width (run and outcome)
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline="step", state="collapsed"),
    )


def record_all_runs(
    config: RunConfig,
    output: str | Path,
    chosen: Sequence[tuple[int, str]],
    snapshot_every: int | None = None,
    spawn: bool = False,
) -> Path:
    """``chosen`` runs ``(run, outcome text)`` of ``config`` into one file (module docstring).

    When their steps exceed :data:`STEP_BUDGET`, only the first that fit are recorded, with a
    warning on stderr naming how many."""
    import sys

    from latent.recording.from_config import record
    from latent.run.simulate import world_of

    if world_of(config.maze).is_graph:  # its panels are maze images (all_runs_blueprint)
        from latent.common.errors import ConfigError

        raise ConfigError(f"--all-runs: {config.maze} is a graph world; record its runs with --run or --where")
    path = _folder_for(output)
    result, _ = cached_simulate(config)
    fit = within_budget(chosen, result.lengths)
    if fit < len(chosen):
        print(
            f"latent: warning: --all-runs: the first {fit} of {len(chosen)} runs fit the budget of {STEP_BUDGET:,} "
            f"run-steps (about 10 MB); pick others with --where and --limit",
            file=sys.stderr,
        )
        chosen = list(chosen)[:fit]
    n_cells = world_for(config).maze.n_states
    detailed = {r for r, _ in list(chosen)[:DETAILED_RUNS]}
    # Half of a single run's budgets, shared by the detailed runs: the other half of the file is the
    # positions and rewards of every run (STEP_BUDGET).
    share = 2 * max(1, len(detailed))
    budget = SNAPSHOT_CELL_BUDGET // share
    band = mean_cumulative(config, int(result.lengths.max())) if config.runs > 1 else None
    traces = []
    for r, text in chosen:
        if r in detailed:
            first = not traces
            traces.append(
                trace_for(
                    config,
                    run_label(config.agent, r),
                    r,
                    snapshot_every,
                    band=band if first else None,
                    outcome=text,
                    budget=budget,
                    with_band=False,
                    share=share,
                )
            )
        else:
            traces.append(light_trace(config, result, r, text, n_cells))
    maze = world_of(config.maze).maze
    record(
        path,
        config.maze,
        config.switch_step,
        traces,
        spawn=spawn,
        blueprint=all_runs_blueprint(traces, maze.rows, maze.cols),
    )
    return path
