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
    ``TAU_CELL_BUDGET // share`` (the trace's ``share``, 1 unless the file holds several chosen
    runs); then every k-th step (smallest k that fits) plus the last step.
``agents/<label>/model/intended`` (model-based agents in a slippery world: traces with ``intended_next``)
    ``DepthImage`` float32 in [0, 1], per cell the mean over its tried actions of the model's
    probability that the action goes where it was meant to (:func:`~latent.recording.derive.model_intended`,
    recomputed from the steps with the trace's ``model`` and ``model_decay``): about 1 - slip for
    a count model that has seen enough, 0 or 1 per pair for ``last``. NaN where no action was tried.
    Logged at the steps of ``tau_max`` (the same budget).
``agents/<label>/sr/field``, ``agents/<label>/sr/w`` (SR agents): :mod:`latent.recording.sr_views`.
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
    ``TextLog``: the trace's ``outcome`` (which run of the batch, what came of it), if given, at
    step 0 (it is also the ``position`` point's label, shown next to it); each finished episode ("episode e ended at step t after n steps, return r",
    level INFO); the reward onset (``reward_onset_episode``, level WARN) at the first step of that
    episode, if given and present in the trace.

A trace with ``detail=False`` (the runs beyond the detailed subset of an ``--all-runs``
recording, :mod:`latent.recording.all_runs`) logs only ``position``, ``events`` (its outcome) and
``curves/cumulative_reward``. Runs other than run 0 of a curve are labelled ``<curve>/runs/<r>``, so
they live under ``agents/<curve>/runs/<r>``.

The default layout is in :mod:`latent.recording.blueprint`; ``blueprint=`` replaces it.

No telemetry: writing a file starts no viewer and no network sink. Rerun 0.41 has no environment
variable that turns analytics off; its analytics live in the viewer / ``rerun`` CLI and are governed
by ``rerun analytics disable`` (they are also off when ``CI`` is set). ``spawn=True`` starts the
viewer, which follows that setting.
"""

from __future__ import annotations

import uuid
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from latent.agents.registry import MODEL_BASED_AGENTS
from latent.common.constants import (
    ACTION_DELTAS,
    ACTION_NAMES,
    CELL_CLASS_NAMES,
    CELL_CLOSES,
    CELL_FREE,
    CELL_GOAL,
    CELL_OPENS,
    CELL_START,
    CELL_WALL,
)
from latent.recording.blueprint import Shown, group_traces
from latent.recording.blueprint import blueprint as default_blueprint
from latent.recording.curves import PALETTE, log_curves, rgba
from latent.recording.derive import (
    TAU_CELL_BUDGET,
    dedupe_rows,
    episode_ends,
    greedy_mask,
    known_action_masks,
    max4,
    maze_layouts,
    model_intended,
    model_tau,
    tau_steps,
)
from latent.recording.sr_views import log_sr
from latent.recording.trace import AgentTrace, CheckedTrace, RecordError, check_trace, flush

_CELL_COLOURS: dict[int, tuple[int, int, int, int]] = {
    CELL_FREE: (0, 0, 0, 0),
    CELL_WALL: (45, 45, 50, 255),
    CELL_START: (30, 144, 255, 150),
    CELL_GOAL: (255, 200, 0, 190),
    CELL_CLOSES: (255, 110, 0, 150),
    CELL_OPENS: (95, 95, 150, 255),
}
# (class id, label, RGBA colour): the maze's AnnotationContext
MAZE_CLASSES: tuple[tuple[int, str, tuple[int, int, int, int]], ...] = tuple(
    (cls, name, _CELL_COLOURS[cls]) for cls, name in CELL_CLASS_NAMES.items()
)


# (d col, d row) in pixel coordinates for actions 0 up, 1 down, 2 left, 3 right
_ACTION_DIRS = np.array([[dc, dr] for dr, dc in ACTION_DELTAS], dtype=np.float32)
_ARROW_LENGTH = 0.42

_PALETTE = PALETTE
_KNOWN_COLOURS = ((0, 0, 0, 0), (253, 231, 37, 110), (94, 201, 98, 130), (33, 145, 140, 150), (59, 82, 139, 170))


# ----------------------------------------------------------------------------------------------
# Logging


def _static(rec, path: str, archetype) -> None:  # noqa: ANN001
    rec.log(path, archetype, static=True, strict=True)


def _send(rec, path: str, indexes: list, columns) -> None:  # noqa: ANN001
    rec.send_columns(path, indexes=indexes, columns=columns, strict=True)


def _buffers(images: np.ndarray) -> np.ndarray:
    """(n, ...) images as (n, bytes) uint8 rows, the form ``*.columns(buffer=...)`` takes."""
    images = np.ascontiguousarray(images)
    return images.view(np.uint8).reshape(len(images), -1)


def _episode_events(c: CheckedTrace, name: str, goal: int) -> tuple[np.ndarray, list[str], list[str]]:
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
            texts.append(
                f"{name}: episode {int(c.episodes[e])} ended at step {int(e) + 1} after {int(n)} steps, "
                f"return {r:g}{how}"
            )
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


def _log_trace(rec, c: CheckedTrace, k: int, *, rows: int, cols: int, goal: int, walls_at) -> None:  # noqa: ANN001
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
        for what, radius, alpha, order in (("position", 0.3, 255, 40.0), ("trail", 0.12, 140, 35.0))[: 1 + tr.detail]:
            style = rr.Points2D.from_fields(radii=radius, colors=[rgba(colour, alpha)], draw_order=order)
            if what == "position" and tr.outcome:
                style = rr.Points2D.from_fields(
                    radii=radius, colors=[rgba(colour, alpha)], draw_order=order, labels=[tr.outcome], show_labels=True
                )
            _static(rec, f"{p}/{what}", style)
            _send(rec, f"{p}/{what}", idx(steps), rr.Points2D.columns(positions=where))

    if tr.outcome:
        _send(
            rec,
            f"{p}/events",
            idx(np.zeros(1, np.int64)),
            rr.TextLog.columns(text=[f"{name}: {tr.outcome}"], level=["INFO"]),
        )
    if not tr.detail:  # the cheap part of an --all-runs recording: position and cumulative reward
        if T:
            _static(
                rec,
                f"{p}/curves/cumulative_reward",
                rr.SeriesLines(colors=[rgba(colour)], widths=[1.0], names=[f"{name}: this run"]),
            )
            _send(
                rec,
                f"{p}/curves/cumulative_reward",
                idx(np.arange(1, T + 1, dtype=np.int64)),
                rr.Scalars.columns(scalars=np.cumsum(c.rewards)),
            )
        return

    # --- values and policy
    if len(c.q_steps):
        vmax64 = max4(c.q_values)  # (n, S)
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
        keep = dedupe_rows(vmax)
        _send(rec, f"{p}/values", idx(c.q_steps[keep]), rr.DepthImage.columns(buffer=_buffers(vmax[keep])))

        mask = greedy_mask(c.q_values, walls_at(c.q_steps))
        keep = dedupe_rows(mask)
        kk, ss, aa = np.nonzero(mask[keep])
        arrows = rr.Arrows2D.columns(origins=centres[ss], vectors=_ACTION_DIRS[aa] * _ARROW_LENGTH)
        _static(rec, f"{p}/policy", rr.Arrows2D.from_fields(radii=0.05, colors=[[235, 235, 235, 255]], draw_order=30.0))
        _send(rec, f"{p}/policy", idx(c.q_steps[keep]), arrows.partition(np.bincount(kk, minlength=len(keep))))
        if tr.sr_fields is not None and len(tr.sr_fields) == len(c.q_steps):  # SR agents: latent.recording.sr_views
            log_sr(rec, p, tr.sr_fields, tr.sr_weights, c.q_steps, idx, f32)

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
            tsteps = tau_steps(T, S, TAU_CELL_BUDGET // max(1, int(tr.share)))
            tau_max, tau_mean = model_tau(c.states, c.actions, S, tsteps)
            style = rr.DepthImage.from_fields(
                format=f32, meter=1.0, colormap="inferno", depth_range=[0.0, float(T)], draw_order=0.0
            )
            for what, img in (("tau_max", tau_max), ("tau_mean", tau_mean)):
                _static(rec, f"{p}/model/{what}", style)
                _send(rec, f"{p}/model/{what}", idx(tsteps), rr.DepthImage.columns(buffer=_buffers(img)))
        if tr.intended_next is not None and T:
            if len(tr.intended_next) < T:
                raise RecordError(f"trace {tr.label!r}: intended_next has length {len(tr.intended_next)}, expected {T}")
            isteps = tau_steps(T, S, TAU_CELL_BUDGET // max(1, int(tr.share)))
            img = model_intended(
                c.states,
                c.actions,
                c.next_states,
                np.asarray(tr.intended_next)[:T],
                S,
                isteps,
                tr.model,
                tr.model_decay,
            )
            style = rr.DepthImage.from_fields(
                format=f32, meter=1.0, colormap="viridis", depth_range=[0.0, 1.0], draw_order=0.0
            )
            _static(rec, f"{p}/model/intended", style)
            _send(rec, f"{p}/model/intended", idx(isteps), rr.DepthImage.columns(buffer=_buffers(img)))

    # --- curves
    if not T:
        return
    log_curves(rec, p, tr, c.rewards, episode_ends(c.episodes, c.next_states, goal), colour, idx)

    # --- text events
    ev_steps, ev_text, ev_level = _episode_events(c, name, goal)
    if len(ev_steps):
        _send(rec, f"{p}/events", idx(ev_steps), rr.TextLog.columns(text=ev_text, level=ev_level))


def _colour_indexes(checked: Sequence[CheckedTrace]) -> list[int]:
    """Palette index of each trace: its place among its agent's groups when the traces are
    grouped (so HR, HNR and HNR-R have the same colours in every agent's plot), else its order."""
    groups = group_traces([Shown(c.trace.label, c.trace.agent) for c in checked])
    if groups and groups[0][0] is not None:
        place = {s.label: i for _, members in groups for i, s in enumerate(members)}
        return [place[c.trace.label] for c in checked]
    return list(range(len(checked)))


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
    blueprint=None,  # noqa: ANN001 - an rrb.Blueprint replacing the default layout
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
    checked = [check_trace(tr, S) for tr in traces]
    prefixes = [c.prefix for c in checked]
    if len(set(prefixes)) != len(prefixes):
        raise RecordError(f"trace labels must be distinct: {[c.trace.label for c in checked]}")

    def walls_at(steps: np.ndarray) -> np.ndarray:
        """(len(steps), S) walls shown at those steps (the new walls from ``switch_step`` on)."""
        after_switch = np.zeros(len(steps), bool) if switch_step is None else np.asarray(steps) >= switch_step
        return np.where(after_switch[:, None], walls_after[None, :], walls_before[None, :])

    initial, after = maze_layouts(walls_before, walls_after, start, goal)
    if blueprint is None:
        n_steps = max((len(c.states) for c in checked), default=0)
        blueprint = default_blueprint(checked, rows, cols, switch_step, n_steps)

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
            _send(
                rec,
                "events",
                [rr.TimeColumn("step", sequence=[switch_step])],
                rr.TextLog.columns(text=[text], level=["WARN"]),
            )
        for c, k in zip(checked, _colour_indexes(checked), strict=True):
            _log_trace(rec, c, k, rows=rows, cols=cols, goal=goal, walls_at=walls_at)
        flush(rec)  # a failed file writer is one line (RecordingNotWritten), a sink that never drains too
    finally:
        rec.disconnect()
