"""Rerun recordings of maze runs, built in bulk from per-step `RunResult` arrays.

`write_recording` turns one maze plus one or more `AgentTrace` objects into a single ``.rrd`` file
(Rerun SDK 0.41). Everything that varies in time is sent with ``send_columns`` (one call per entity,
no Python loop over steps). Nothing here runs inside the simulation kernel.

Timelines
---------
``step``
    Sequence timeline, the global step count. Step ``t >= 1`` is the state of things *after* step
    ``t`` was taken (index ``t - 1`` of the per-step arrays); step ``0`` is the initial state
    (start cell, initial Q).
``episode``
    Sequence timeline carried next to ``step`` by every temporal row: the 0-based index of the
    episode the step belongs to (step 0 belongs to the first episode). On this timeline the
    ``episode_length`` curve is the book's "steps per episode" plot (Figure 8.2).

Pixel coordinates
-----------------
All maze images are ``rows x cols`` pixels, one pixel per cell, so cell ``s = row * cols + col``
covers ``[col, col + 1] x [row, row + 1]`` in 2D scene units and its centre is
``(col + 0.5, row + 0.5)``. Points and arrows are logged in these coordinates so that they overlay
the images.

Entity paths
------------
``maze`` (static)
    ``AnnotationContext`` of the maze classes: 0 free (transparent), 1 wall, 2 start, 3 goal,
    4 "free, closes at the switch", 5 "wall, opens at the switch". Applies to ``maze/**``.
``maze/initial`` (static)
    ``SegmentationImage`` of the maze as it is before any switch (classes 0-5; 4 and 5 mark the
    cells that will change). Static data shadows temporal data of the same entity in Rerun, which
    is why the layout that changes lives on a separate entity:
``maze/grid``
    ``SegmentationImage`` of the current maze, the one the default views draw. Static (same image
    as ``maze/initial``) when the maze never changes; otherwise temporal, logged at step 0 with the
    initial layout and again at exactly ``step = switch_step`` with the new walls (classes 0-3
    only: closed cells are walls, opened cells are free). Wall cells are opaque, free cells
    transparent, so the layers below stay visible.
``events``
    ``TextLog``: the switch ("the maze changes after step N ...", level WARN) at ``switch_step``.

Per trace, under ``agents/<label>`` (each ``/``-separated part of the label is escaped with
``rr.escape_entity_path_part``; e.g. ``dyna-q+`` becomes ``agents/dyna-q\\+``):

``agents/<label>/position``
    ``Points2D``, one point per step at the cell centre: the start cell (``states[0]``) at step 0,
    then at step ``t`` the cell reached, ``next_states[t - 1]`` (the goal on the step an episode
    ends there; the next step starts from the start cell again).
``agents/<label>/trail``
    The same points, smaller; the default blueprint shows them over the last 20 steps (a
    per-entity visible time range), so one sees the recent path.
``agents/<label>/values``
    ``DepthImage`` (float32, ``colormap`` viridis, ``depth_range`` fixed to the min/max over all
    snapshots of the trace) of ``max_a Q(s, a)`` per cell, at each ``q_steps[i]``. A snapshot
    identical to the previous one is not logged again (latest-at gives the same image).
``agents/<label>/policy``
    ``Arrows2D`` of the greedy policy at each ``q_steps[i]``: from each cell centre one arrow per
    action whose Q equals the cell's maximum exactly; no arrow where all four actions are equal
    (e.g. untouched cells, the goal), and none in cells that are walls at that step. Rows equal to
    the previous row are not repeated.
``agents/<label>/model`` (static, model-based agents only: dyna-q, dyna-q+, prioritized-sweeping)
    ``AnnotationContext`` for ``model/known``: class ``m`` (0-15) is the set of actions whose bit is
    set in ``m`` (bit ``a`` = action ``a``; 0 up, 1 down, 2 left, 3 right), coloured by how many
    are known.
``agents/<label>/model/known``
    ``SegmentationImage``: per cell the bitmask of the actions tried there so far, i.e. which
    ``(s, a)`` pairs the model holds (derived from ``states``/``actions``, not from the agent's
    internals). Logged at step 0 (empty) and at each step where a pair is tried for the first
    time. Hovering a cell names the known actions.
``agents/<label>/model/tau_max``, ``agents/<label>/model/tau_mean`` (dyna-q+ only)
    ``DepthImage`` float32, per cell the max / mean over the 4 actions of
    ``tau = step - last step the pair was tried``, where the actions of a visited cell that were
    never tried count as last tried at step 0 (the book's footnote). NaN for cells where the agent
    never acted (not in the model). Logged at every step from 1 to T, unless ``T * cells`` exceeds
    ``TAU_CELL_BUDGET``; then every k-th step (smallest k that fits) plus the last step.
``agents/<label>/curves/cumulative_reward``
    ``Scalars``: this run's cumulative reward at steps 1..T.
``agents/<label>/curves/mean_cumulative`` (if given)
    ``Scalars``: the mean over all runs of the cumulative reward, steps 1..T.
``agents/<label>/curves/ci`` (if given)
    ``Scalars`` with two series (``ci_low``, ``ci_high``): the 95 % interval of that mean.
``agents/<label>/curves/episode_length``
    ``Scalars``: length in steps of each finished episode, logged at the step that ended it (and
    at its episode index on the ``episode`` timeline). An episode is finished when the next step
    belongs to a later episode, or, for the last step, when it reached the goal.
``agents/<label>/events``
    ``TextLog``: each finished episode ("episode e ended at step t after n steps, return r",
    level INFO); the reward onset (``reward_onset_episode``, level WARN) at the first step of that
    episode, if given and present in the trace.

Default blueprint (saved in the file)
-------------------------------------
Top row, side by side, one column per trace: a 2D view of ``maze/grid`` + ``values`` + ``policy``
+ ``trail`` + ``position``; below it, for model-based agents, tabs with ``model/known`` (and for
dyna-q+ ``model/tau_max`` and ``model/tau_mean``) under the maze and the position. Bottom row: two
time-series views (cumulative reward: run, mean and interval of every trace; episode lengths) and
the event log beside them. The time panel opens on the ``step`` timeline.

No telemetry: writing a file starts no viewer and no network sink. Rerun 0.41 has no environment
variable that turns analytics off; its analytics live in the viewer / ``rerun`` CLI and are governed
by ``rerun analytics disable`` (they are also off when ``CI`` is set). ``spawn=True`` starts the
viewer, which follows that setting.
"""

from __future__ import annotations

import math
import uuid
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from latent.errors import LatentError

__all__ = [
    "RecordError",
    "AgentTrace",
    "write_recording",
    "entity_prefix",
    "greedy_mask",
    "known_action_masks",
    "model_tau",
    "episode_ends",
    "MAZE_CLASSES",
    "MODEL_BASED_AGENTS",
    "TAU_CELL_BUDGET",
]


class RecordError(LatentError, ValueError):
    """Inconsistent input to `write_recording` (a `LatentError`, and a `ValueError`)."""


AGENTS = ("q-learning", "dyna-q", "dyna-q+", "prioritized-sweeping")
MODEL_BASED_AGENTS = frozenset({"dyna-q", "dyna-q+", "prioritized-sweeping"})

FREE, WALL, START, GOAL, CLOSES, OPENS = range(6)
# (class id, label, RGBA colour)
MAZE_CLASSES: tuple[tuple[int, str, tuple[int, int, int, int]], ...] = (
    (FREE, "free", (0, 0, 0, 0)),
    (WALL, "wall", (45, 45, 50, 255)),
    (START, "start", (30, 144, 255, 150)),
    (GOAL, "goal", (255, 200, 0, 190)),
    (CLOSES, "free, closes at the switch", (255, 110, 0, 150)),
    (OPENS, "wall, opens at the switch", (95, 95, 150, 255)),
)

ACTION_NAMES = ("up", "down", "left", "right")
# (d col, d row) in pixel coordinates for actions 0 up, 1 down, 2 left, 3 right
_ACTION_DIRS = np.array([[0.0, -1.0], [0.0, 1.0], [-1.0, 0.0], [1.0, 0.0]], dtype=np.float32)
_ARROW_LENGTH = 0.42

# Upper bound on (number of logged tau images) x (cells) per tau entity (float32: 4 bytes each).
TAU_CELL_BUDGET = 1_000_000
TRAIL_STEPS = 20

_PALETTE = (
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
)
_KNOWN_COLOURS = ((0, 0, 0, 0), (253, 231, 37, 110), (94, 201, 98, 130), (33, 145, 140, 150), (59, 82, 139, 170))


# eq=False: the fields are numpy arrays, for which a generated __eq__ would be ambiguous.
@dataclass(frozen=True, eq=False)
class AgentTrace:
    """One run of one agent, as per-step arrays (see DEVELOPERS.md for the conventions)."""

    label: str  # entity-path-safe, e.g. "dyna-q" or "dyna-q/HNR-R"
    agent: str  # "q-learning" | "dyna-q" | "dyna-q+" | "prioritized-sweeping"
    states: np.ndarray  # (T,) int, cell before acting at global step t+1
    actions: np.ndarray  # (T,) int 0..3
    rewards: np.ndarray  # (T,) float/int, reward received at that step
    next_states: np.ndarray  # (T,) int, cell reached (the goal if the episode ended there)
    episodes: np.ndarray  # (T,) int, 0-based episode index of each step
    q_steps: np.ndarray  # (n,) int, global step after which each snapshot was taken (0 = initial Q)
    q_values: np.ndarray  # (n, S, 4) float, Q snapshots
    mean_cumulative: np.ndarray | None = None  # (T,) mean over all runs of cumulative reward
    ci_low: np.ndarray | None = None  # (T,) 95% interval of that mean
    ci_high: np.ndarray | None = None
    reward_onset_episode: int | None = None  # latent-learning experiments: first rewarded episode


# ----------------------------------------------------------------------------------------------
# Pure helpers (numpy; no logging): also used by the tests.


def entity_prefix(label: str) -> str:
    """Entity path (without leading slash) under which a trace is logged: ``agents/<label>``."""
    import rerun as rr

    parts = str(label).split("/")
    if not label or any(p == "" for p in parts):
        raise RecordError(f"trace label {label!r} must be non-empty parts separated by single '/'")
    return "agents/" + "/".join(rr.escape_entity_path_part(p) for p in parts)


def _max4(q: np.ndarray) -> np.ndarray:
    """``q.max(axis=-1)`` for a last axis of length 4 (much faster than the generic reduction)."""
    return np.maximum(np.maximum(q[..., 0], q[..., 1]), np.maximum(q[..., 2], q[..., 3]))


def greedy_mask(q: np.ndarray, walls: np.ndarray | None = None) -> np.ndarray:
    """Boolean ``(..., S, 4)`` mask of the greedy actions shown as arrows.

    True where ``Q(s, a) == max_a Q(s, a)`` exactly, except in cells where all four actions are
    equal (no preferred action) and in wall cells (``walls`` broadcastable to ``(..., S)``).
    """
    q = np.asarray(q)
    mask = q == _max4(q)[..., None]
    mask &= ~(mask[..., 0] & mask[..., 1] & mask[..., 2] & mask[..., 3])[..., None]
    if walls is not None:
        mask &= ~np.asarray(walls, dtype=bool)[..., None]
    return mask


def episode_ends(episodes: np.ndarray, next_states: np.ndarray, goal: int) -> np.ndarray:
    """Indices ``t`` (0-based) of the steps that finished an episode."""
    episodes = np.asarray(episodes)
    T = len(episodes)
    if T == 0:
        return np.zeros(0, dtype=np.int64)
    ends = np.flatnonzero(episodes[1:] != episodes[:-1])
    if int(next_states[-1]) == int(goal):
        ends = np.append(ends, T - 1)
    return ends.astype(np.int64)


def known_action_masks(states: np.ndarray, actions: np.ndarray, n_cells: int,
                       whole_cells: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Which ``(s, a)`` pairs the model holds, as per-cell bitmasks.

    Returns ``(steps, masks)``: ``steps`` (K+1,) is 0 followed by the steps at which a pair was
    tried for the first time, ``masks`` (K+1, n_cells) uint8 holds, after that step, bit ``a`` of
    cell ``s`` set iff action ``a`` has been taken in ``s``. With ``whole_cells`` (Dyna-Q+, whose
    model takes in all four actions of a cell when it is first acted from, the untried ones as
    stay-put with reward 0: the book's footnote) a cell's four bits are set at its first visit.
    """
    states = np.asarray(states, dtype=np.int64)
    actions = np.asarray(actions, dtype=np.int64)
    if whole_cells:
        _, first = np.unique(states, return_index=True)
        first = np.sort(first)
        masks = np.zeros((len(first) + 1, n_cells), dtype=np.uint8)
        masks[np.arange(1, len(first) + 1), states[first]] = 15
        np.bitwise_or.accumulate(masks, axis=0, out=masks)
        return np.concatenate([[0], first + 1]).astype(np.int64), masks
    pair = states * 4 + actions
    _, first = np.unique(pair, return_index=True)
    first = np.sort(first)
    K = len(first)
    masks = np.zeros((K + 1, n_cells), dtype=np.uint8)
    masks[np.arange(1, K + 1), states[first]] = (1 << actions[first]).astype(np.uint8)
    np.bitwise_or.accumulate(masks, axis=0, out=masks)
    steps = np.concatenate([[0], first + 1]).astype(np.int64)
    return steps, masks


def model_tau(
    states: np.ndarray, actions: np.ndarray, n_cells: int, steps: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Dyna-Q+ "time since last tried", reduced per cell, at the given steps.

    For step ``t`` and a cell ``s`` in which the agent has acted at least once by step ``t``,
    ``tau(s, a) = t - last(s, a)`` with ``last(s, a)`` the last step ``<= t`` at which ``a`` was
    taken in ``s``, or 0 if it never was. Returns ``(tau_max, tau_mean)``, each
    ``(len(steps), n_cells)`` float32, NaN for cells not visited by step ``t``.
    """
    states = np.asarray(states, dtype=np.int64)
    actions = np.asarray(actions, dtype=np.int64)
    steps = np.asarray(steps, dtype=np.int64)
    T = len(states)
    big = T + 1
    t_evt = np.arange(1, T + 1, dtype=np.int64)
    order = np.lexsort((t_evt, states))  # by cell, then time
    cell_s, time_s, act_s = states[order], t_evt[order], actions[order]
    offset = cell_s * big
    last = np.empty((T, 4), dtype=np.int64)  # last(cell, a) right after each event, sorted order
    for a in range(4):
        val = np.where(act_s == a, time_s, 0) + offset
        last[:, a] = np.maximum.accumulate(val) - offset if T else val
    min_last = last.min(axis=1) if T else np.zeros(0, np.int64)
    mean_last = last.mean(axis=1) if T else np.zeros(0)
    key = offset + time_s  # ascending
    cells = np.arange(n_cells, dtype=np.int64)
    query = cells[None, :] * big + steps[:, None]
    pos = np.searchsorted(key, query, side="right") - 1
    posc = np.clip(pos, 0, max(T - 1, 0))
    valid = (pos >= 0) & (cell_s[posc] == cells[None, :]) if T else np.zeros(query.shape, bool)
    tau_max = np.full(query.shape, np.nan, dtype=np.float32)
    tau_mean = np.full(query.shape, np.nan, dtype=np.float32)
    if T:
        tt = np.broadcast_to(steps[:, None], query.shape)
        tau_max[valid] = (tt - min_last[posc])[valid]
        tau_mean[valid] = (tt - mean_last[posc])[valid]
    return tau_max, tau_mean


def _maze_layouts(
    walls_before: np.ndarray, walls_after: np.ndarray, start: int, goal: int
) -> tuple[np.ndarray, np.ndarray]:
    """(initial, after) class images as flat uint8 arrays."""
    initial = np.where(walls_before, WALL, FREE).astype(np.uint8)
    initial[~walls_before & walls_after] = CLOSES
    initial[walls_before & ~walls_after] = OPENS
    after = np.where(walls_after, WALL, FREE).astype(np.uint8)
    for img in (initial, after):
        img[start] = START
        img[goal] = GOAL
    return initial, after


def _tau_steps(T: int, n_cells: int) -> np.ndarray:
    if T == 0:
        return np.zeros(0, dtype=np.int64)
    stride = max(1, math.ceil(T * n_cells / TAU_CELL_BUDGET))
    steps = np.arange(1, T + 1, stride, dtype=np.int64)
    if steps[-1] != T:
        steps = np.append(steps, T)
    return steps


def _dedupe_rows(a: np.ndarray) -> np.ndarray:
    """Indices of the rows of ``a`` (n, ...) that differ from the previous row (row 0 always)."""
    if len(a) == 0:
        return np.zeros(0, dtype=np.int64)
    flat = a.reshape(len(a), -1)
    changed = np.ones(len(a), dtype=bool)
    changed[1:] = np.any(flat[1:] != flat[:-1], axis=1)
    return np.flatnonzero(changed)


# ----------------------------------------------------------------------------------------------
# Validation


def _as_int(name: str, a: np.ndarray | None, T: int | None = None) -> np.ndarray:
    if a is None:
        raise RecordError(f"{name} is required")
    a = np.asarray(a)
    if a.ndim != 1:
        raise RecordError(f"{name} must be 1-D, got shape {a.shape}")
    if T is not None and len(a) != T:
        raise RecordError(f"{name} has length {len(a)}, expected {T}")
    if a.size and not np.issubdtype(a.dtype, np.integer):
        if not np.all(np.equal(np.mod(a, 1), 0)):
            raise RecordError(f"{name} must hold integers")
    return a.astype(np.int64)


@dataclass(frozen=True, eq=False)
class _Checked:
    trace: AgentTrace
    prefix: str
    states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_states: np.ndarray
    episodes: np.ndarray
    q_steps: np.ndarray
    q_values: np.ndarray


def _check_trace(tr: AgentTrace, n_cells: int) -> _Checked:
    if tr.agent not in AGENTS:
        raise RecordError(f"trace {tr.label!r}: unknown agent {tr.agent!r}; expected one of {', '.join(AGENTS)}")
    prefix = entity_prefix(tr.label)
    states = _as_int(f"{tr.label}: states", tr.states)
    # Runs padded with -1 (episode protocols): keep the real part.
    if np.any(states < 0):
        T = int(np.argmax(states < 0))
        if np.any(states[T:] >= 0):
            raise RecordError(f"trace {tr.label!r}: states has -1 entries before the end")
    else:
        T = len(states)
    states = states[:T]
    actions = _as_int(f"{tr.label}: actions", np.asarray(tr.actions)[:T], T)
    next_states = _as_int(f"{tr.label}: next_states", np.asarray(tr.next_states)[:T], T)
    episodes = _as_int(f"{tr.label}: episodes", np.asarray(tr.episodes)[:T], T)
    rewards = np.asarray(tr.rewards, dtype=np.float64)[:T]
    if len(rewards) != T or len(np.asarray(tr.actions)) < T:
        raise RecordError(f"trace {tr.label!r}: per-step arrays have different lengths")
    for name, a in (("states", states), ("next_states", next_states)):
        if a.size and (a.min() < 0 or a.max() >= n_cells):
            raise RecordError(f"trace {tr.label!r}: {name} outside 0..{n_cells - 1}")
    if actions.size and (actions.min() < 0 or actions.max() > 3):
        raise RecordError(f"trace {tr.label!r}: actions outside 0..3")
    if episodes.size and np.any(np.diff(episodes) < 0):
        raise RecordError(f"trace {tr.label!r}: episodes must be non-decreasing")
    q_steps = _as_int(f"{tr.label}: q_steps", tr.q_steps)
    q_values = np.asarray(tr.q_values, dtype=np.float64)
    if q_values.shape != (len(q_steps), n_cells, 4):
        raise RecordError(
            f"trace {tr.label!r}: q_values has shape {q_values.shape}, expected {(len(q_steps), n_cells, 4)}"
        )
    if q_steps.size and (q_steps.min() < 0 or q_steps.max() > T or np.any(np.diff(q_steps) < 0)):
        raise RecordError(f"trace {tr.label!r}: q_steps must be non-decreasing and within 0..{T}")
    for name in ("mean_cumulative", "ci_low", "ci_high"):
        a = getattr(tr, name)
        if a is not None and np.asarray(a).shape[0] < T:
            raise RecordError(f"trace {tr.label!r}: {name} has length {np.asarray(a).shape[0]}, expected {T}")
    if (tr.ci_low is None) != (tr.ci_high is None):
        raise RecordError(f"trace {tr.label!r}: give both ci_low and ci_high, or neither")
    return _Checked(tr, prefix, states, actions, rewards, next_states, episodes, q_steps, q_values)


# ----------------------------------------------------------------------------------------------
# Blueprint


def _blueprint(checked: Sequence[_Checked], rows: int, cols: int):  # noqa: ANN202
    import rerun as rr
    import rerun.blueprint as rrb

    bounds = rrb.VisualBounds2D(x_range=[0.0, float(cols)], y_range=[0.0, float(rows)])
    columns = []
    for c in checked:
        p = "/" + c.prefix
        grid = rrb.Spatial2DView(
            name=f"{c.trace.label}: max Q, greedy policy",
            origin="/",
            contents=["/maze/grid", f"{p}/values", f"{p}/policy", f"{p}/trail", f"{p}/position"],
            visual_bounds=bounds,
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
        if c.trace.agent in MODEL_BASED_AGENTS:
            model_views = [
                rrb.Spatial2DView(
                    name=f"{c.trace.label}: known (s, a)",
                    origin="/",
                    contents=["/maze/grid", f"{p}/model/known", f"{p}/position"],
                    visual_bounds=bounds,
                )
            ]
            if c.trace.agent == "dyna-q+":
                for what in ("tau_max", "tau_mean"):
                    model_views.append(
                        rrb.Spatial2DView(
                            name=f"{c.trace.label}: {what.replace('_', ' ')}",
                            origin="/",
                            contents=["/maze/grid", f"{p}/model/{what}", f"{p}/position"],
                            visual_bounds=bounds,
                        )
                    )
            columns.append(rrb.Vertical(grid, rrb.Tabs(*model_views), row_shares=[3, 2]))
        else:
            columns.append(rrb.Vertical(grid))
    cumulative = rrb.TimeSeriesView(
        name="cumulative reward",
        origin="/",
        contents=[
            f"/{c.prefix}/curves/{what}" for c in checked for what in ("cumulative_reward", "mean_cumulative", "ci")
        ],
    )
    lengths = rrb.TimeSeriesView(
        name="steps per episode",
        origin="/",
        contents=[f"/{c.prefix}/curves/episode_length" for c in checked],
    )
    log = rrb.TextLogView(name="events", origin="/", contents=["/events", *(f"/{c.prefix}/events" for c in checked)])
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Horizontal(*columns),
            rrb.Horizontal(rrb.Vertical(cumulative, lengths), log, column_shares=[3, 2]),
            row_shares=[3, 2],
        ),
        rrb.TimePanel(timeline="step"),
        collapse_panels=False,
    )


# ----------------------------------------------------------------------------------------------
# Logging


def _static(rec, path: str, archetype) -> None:  # noqa: ANN001
    rec.log(path, archetype, static=True, strict=True)


def _send(rec, path: str, indexes: list, columns) -> None:  # noqa: ANN001
    rec.send_columns(path, indexes=indexes, columns=columns, strict=True)


def _rgba(rgb: tuple[int, int, int], alpha: int = 255) -> list[int]:
    return [int(rgb[0]), int(rgb[1]), int(rgb[2]), int(alpha)]


def _tint(rgb: tuple[int, int, int], towards_white: float) -> tuple[int, int, int]:
    return tuple(int(v + (255 - v) * towards_white) for v in rgb)  # type: ignore[return-value]


def _buffers(images: np.ndarray) -> np.ndarray:
    """(n, ...) images as (n, bytes) uint8 rows, the form ``*.columns(buffer=...)`` takes."""
    images = np.ascontiguousarray(images)
    return images.view(np.uint8).reshape(len(images), -1)


def _episode_events(c: _Checked, name: str, goal: int) -> tuple[np.ndarray, list[str], list[str]]:
    steps: list[np.ndarray] = []
    texts: list[str] = []
    levels: list[str] = []
    ends = episode_ends(c.episodes, c.next_states, goal)
    if len(ends):
        starts = np.concatenate([[0], ends[:-1] + 1])
        lengths = ends - starts + 1
        returns = np.add.reduceat(c.rewards, starts)
        steps.append(ends + 1)
        for e, n, r in zip(ends, lengths, returns, strict=True):
            how = "" if int(c.next_states[e]) == goal else " (goal not reached)"
            texts.append(f"{name}: episode {int(c.episodes[e])} ended at step {int(e) + 1} after {int(n)} steps, "
                         f"return {r:g}{how}")
            levels.append("INFO")
    onset = c.trace.reward_onset_episode
    if onset is not None:
        hits = np.flatnonzero(c.episodes == int(onset))
        if len(hits):
            steps.append(hits[:1] + 1)
            texts.append(f"{name}: reward onset, episode {int(onset)} is the first rewarded episode")
            levels.append("WARN")
    st = np.concatenate(steps).astype(np.int64) if steps else np.zeros(0, np.int64)
    order = np.argsort(st, kind="stable")
    return st[order], [texts[i] for i in order], [levels[i] for i in order]


def _log_trace(rec, c: _Checked, k: int, *, rows: int, cols: int, goal: int, walls_at) -> None:  # noqa: ANN001
    import rerun as rr

    S = rows * cols
    p = c.prefix
    tr = c.trace
    name = tr.label
    T = len(c.states)
    colour = _PALETTE[k % len(_PALETTE)]
    ep_at = np.concatenate([[c.episodes[0] if T else 0], c.episodes]).astype(np.int64)  # by step 0..T

    def idx(steps: np.ndarray) -> list:
        steps = np.asarray(steps, dtype=np.int64)
        return [rr.TimeColumn("step", sequence=steps), rr.TimeColumn("episode", sequence=ep_at[steps])]

    centres = np.stack([np.arange(S) % cols + 0.5, np.arange(S) // cols + 0.5], axis=1).astype(np.float32)
    f32 = rr.components.ImageFormat(width=cols, height=rows, channel_datatype="F32")
    u8 = rr.components.ImageFormat(width=cols, height=rows, channel_datatype="U8")

    # --- position and trail
    if T:
        steps = np.arange(0, T + 1, dtype=np.int64)
        where = centres[np.concatenate([c.states[:1], c.next_states])]
        for what, radius, alpha, order in (("position", 0.3, 255, 40.0), ("trail", 0.12, 140, 35.0)):
            style = rr.Points2D.from_fields(radii=radius, colors=[_rgba(colour, alpha)], draw_order=order)
            _static(rec, f"{p}/{what}", style)
            _send(rec, f"{p}/{what}", idx(steps), rr.Points2D.columns(positions=where))

    # --- values and policy
    if len(c.q_steps):
        vmax64 = _max4(c.q_values)  # (n, S)
        vmax = vmax64.astype(np.float32)
        lo, hi = float(np.nanmin(vmax64)), float(np.nanmax(vmax64))
        if not (np.isfinite(lo) and np.isfinite(hi)):
            lo, hi = 0.0, 1.0
        if hi <= lo:
            hi = lo + 1.0
        style = rr.DepthImage.from_fields(
            format=f32, meter=1.0, colormap="viridis", depth_range=[lo, hi], draw_order=0.0
        )
        _static(rec, f"{p}/values", style)
        keep = _dedupe_rows(vmax)
        _send(rec, f"{p}/values", idx(c.q_steps[keep]), rr.DepthImage.columns(buffer=_buffers(vmax[keep])))

        mask = greedy_mask(c.q_values, walls_at(c.q_steps))
        keep = _dedupe_rows(mask)
        kk, ss, aa = np.nonzero(mask[keep])
        arrows = rr.Arrows2D.columns(origins=centres[ss], vectors=_ACTION_DIRS[aa] * _ARROW_LENGTH)
        _static(rec, f"{p}/policy", rr.Arrows2D.from_fields(radii=0.05, colors=[[235, 235, 235, 255]], draw_order=30.0))
        _send(rec, f"{p}/policy", idx(c.q_steps[keep]), arrows.partition(np.bincount(kk, minlength=len(keep))))

    # --- model
    if tr.agent in MODEL_BASED_AGENTS:
        ctx = []
        for m in range(16):
            known = [ACTION_NAMES[a] for a in range(4) if m >> a & 1]
            ctx.append((m, "known: " + (", ".join(known) if known else "none"), _KNOWN_COLOURS[len(known)]))
        _static(rec, f"{p}/model", rr.AnnotationContext(ctx))
        ksteps, kmasks = known_action_masks(c.states, c.actions, S, whole_cells=tr.agent == "dyna-q+")
        _static(rec, f"{p}/model/known", rr.SegmentationImage.from_fields(format=u8, opacity=1.0, draw_order=0.0))
        _send(rec, f"{p}/model/known", idx(ksteps), rr.SegmentationImage.columns(buffer=kmasks))
        if tr.agent == "dyna-q+" and T:
            tsteps = _tau_steps(T, S)
            tau_max, tau_mean = model_tau(c.states, c.actions, S, tsteps)
            style = rr.DepthImage.from_fields(
                format=f32, meter=1.0, colormap="inferno", depth_range=[0.0, float(T)], draw_order=0.0
            )
            for what, img in (("tau_max", tau_max), ("tau_mean", tau_mean)):
                _static(rec, f"{p}/model/{what}", style)
                _send(rec, f"{p}/model/{what}", idx(tsteps), rr.DepthImage.columns(buffer=_buffers(img)))

    # --- curves
    if not T:
        return
    steps1 = np.arange(1, T + 1, dtype=np.int64)
    curves = f"{p}/curves"
    run_style = rr.SeriesLines(colors=[_rgba(colour)], widths=[2.0], names=[f"{name}: this run"])
    _static(rec, f"{curves}/cumulative_reward", run_style)
    _send(rec, f"{curves}/cumulative_reward", idx(steps1), rr.Scalars.columns(scalars=np.cumsum(c.rewards)))
    if tr.mean_cumulative is not None:
        mean = np.asarray(tr.mean_cumulative, dtype=np.float64)[:T]
        style = rr.SeriesLines(colors=[_rgba(_tint(colour, 0.35))], widths=[1.5], names=[f"{name}: mean of runs"])
        _static(rec, f"{curves}/mean_cumulative", style)
        _send(rec, f"{curves}/mean_cumulative", idx(steps1), rr.Scalars.columns(scalars=mean))
    if tr.ci_low is not None and tr.ci_high is not None:
        band = np.stack([np.asarray(tr.ci_low, dtype=np.float64)[:T], np.asarray(tr.ci_high, dtype=np.float64)[:T]], 1)
        light = _rgba(_tint(colour, 0.6))
        style = rr.SeriesLines(
            colors=[light, light], widths=[0.75, 0.75], names=[f"{name}: 95% CI low", f"{name}: 95% CI high"]
        )
        _static(rec, f"{curves}/ci", style)
        _send(rec, f"{curves}/ci", idx(steps1), rr.Scalars.columns(scalars=band))
    ends = episode_ends(c.episodes, c.next_states, goal)
    if len(ends):
        lengths = np.diff(np.concatenate([[-1], ends])).astype(np.float64)
        style = rr.SeriesLines(colors=[_rgba(colour)], widths=[1.5], names=[f"{name}: steps per episode"])
        _static(rec, f"{curves}/episode_length", style)
        _send(rec, f"{curves}/episode_length", idx(ends + 1), rr.Scalars.columns(scalars=lengths))

    # --- text events
    ev_steps, ev_text, ev_level = _episode_events(c, name, goal)
    if len(ev_steps):
        _send(rec, f"{p}/events", idx(ev_steps), rr.TextLog.columns(text=ev_text, level=ev_level))


def write_recording(
    path,  # noqa: ANN001 - str | os.PathLike | None (None only with spawn=True)
    *,
    maze_name: str,
    rows: int,
    cols: int,
    walls_before: np.ndarray,
    walls_after: np.ndarray,
    start: int,
    goal: int,
    switch_step: int | None,
    traces: Sequence[AgentTrace],
    application_id: str = "latent",
    spawn: bool = False,
) -> None:
    """Write one ``.rrd`` file holding the maze and every trace (layout: see the module docstring).

    ``walls_*`` are ``(rows * cols,)`` bool; ``walls_after`` equals ``walls_before`` when the maze
    never changes. ``switch_step = N`` means the maze changes after N steps taken. With
    ``spawn=True`` a viewer is spawned and the data streamed to it as well (and only to it if
    ``path`` is None). Raises ``RecordError`` (a ``LatentError`` and ``ValueError``) on inconsistent input.
    """
    import rerun as rr

    rows, cols = int(rows), int(cols)
    if rows <= 0 or cols <= 0:
        raise RecordError(f"rows and cols must be positive, got {rows} x {cols}")
    S = rows * cols
    walls_before = np.asarray(walls_before, dtype=bool).reshape(-1)
    walls_after = np.asarray(walls_after, dtype=bool).reshape(-1)
    if walls_before.shape != (S,) or walls_after.shape != (S,):
        raise RecordError(f"walls_before / walls_after must have {S} cells")
    start, goal = int(start), int(goal)
    if not (0 <= start < S and 0 <= goal < S):
        raise RecordError("start and goal must be cells of the maze")
    if switch_step is not None:
        switch_step = int(switch_step)
        if switch_step < 0:
            raise RecordError("switch_step must be >= 0")
    if path is None and not spawn:
        raise RecordError("path is required unless spawn=True")
    checked = [_check_trace(tr, S) for tr in traces]
    prefixes = [c.prefix for c in checked]
    if len(set(prefixes)) != len(prefixes):
        raise RecordError(f"trace labels must be distinct: {[c.trace.label for c in checked]}")

    def walls_at(steps: np.ndarray) -> np.ndarray:
        """(len(steps), S) walls shown at those steps (the new walls from ``switch_step`` on)."""
        after_switch = np.zeros(len(steps), bool) if switch_step is None else np.asarray(steps) >= switch_step
        return np.where(after_switch[:, None], walls_after[None, :], walls_before[None, :])

    initial, after = _maze_layouts(walls_before, walls_after, start, goal)
    blueprint = _blueprint(checked, rows, cols)

    rec = rr.RecordingStream(application_id, recording_id=uuid.uuid4())
    if spawn:
        sinks = [] if path is None else [rr.FileSink(str(Path(path)))]
        try:
            rec.spawn(connect=False)  # port 9876, the GrpcSink default
            sinks.append(rr.GrpcSink())
        except Exception as exc:  # no viewer binary / no display: keep the file
            if path is None:
                raise RecordError(f"could not spawn a Rerun viewer: {exc}") from exc
            warnings.warn(f"could not spawn a Rerun viewer ({exc}); writing {path} only", stacklevel=2)
        rec.set_sinks(*sinks, default_blueprint=blueprint)
    else:
        rec.save(str(Path(path)), default_blueprint=blueprint)
    try:
        rec.send_recording_name(str(maze_name))
        _static(rec, "maze", rr.AnnotationContext(list(MAZE_CLASSES)))
        layout = rr.SegmentationImage(initial.reshape(rows, cols), opacity=1.0, draw_order=20.0)
        _static(rec, "maze/initial", layout)
        if switch_step is None:
            _static(rec, "maze/grid", layout)
        else:
            u8 = rr.components.ImageFormat(width=cols, height=rows, channel_datatype="U8")
            _static(rec, "maze/grid", rr.SegmentationImage.from_fields(format=u8, opacity=1.0, draw_order=20.0))
            steps = [rr.TimeColumn("step", sequence=[0, switch_step])]
            _send(rec, "maze/grid", steps, rr.SegmentationImage.columns(buffer=np.stack([initial, after])))
            closes = int(np.sum(~walls_before & walls_after))
            opens = int(np.sum(walls_before & ~walls_after))
            text = f"{maze_name}: the maze changes after step {switch_step}: {closes} cells close, {opens} open"
            _send(rec, "events", [rr.TimeColumn("step", sequence=[switch_step])],
                  rr.TextLog.columns(text=[text], level=["WARN"]))
        for k, c in enumerate(checked):
            _log_trace(rec, c, k, rows=rows, cols=cols, goal=goal, walls_at=walls_at)
        rec.flush()
    finally:
        rec.disconnect()
