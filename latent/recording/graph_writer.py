"""Rerun recordings of runs in graph worlds (``latent/world/graphs.py``: the ``.graph`` format).

The grid writer (:mod:`latent.recording.writer`) draws a maze as an image; a graph has no cells, so
here the states are points placed by :mod:`latent.recording.graph_layout` (breadth-first depth from
the starts, stated there), the actions arrows between them, and the agent's values the colour of
its states. Same timelines as the grid writer (``step``, with ``episode`` beside it; step 0 is the
initial state, step ``t`` the state after step ``t`` was taken), same bulk logging
(``send_columns``), same ``curves`` (:mod:`latent.recording.curves`). Rerun SDK 0.41.

Entity paths
------------
``graphs/<world>/nodes``
    ``Points2D``: one point per state at its layout position; the start states blue, the terminal
    states gold, the others grey; hovering names the state, its reward on entering and whether it
    is a start or terminal. Static when the switch changes neither rewards nor starts, else logged
    at step 0 and again at exactly ``step = switch_step``.
``graphs/<world>/edges``
    ``Arrows2D``: every distinct (state, action, outcome) of the phase in force, from rim to rim,
    labelled with its action (and probability, for one of several outcomes); labels are shown
    when some state has a choice. Static, or logged at step 0 and at ``switch_step`` when the
    switch changes an edge. ``<world>`` is the world as the run names it (a built-in name or a file path), escaped as one
    entity path part.
``events``
    ``TextLog``: the switch (what changes: rewards, edges, starts), level WARN, at ``switch_step``.

Per trace, under ``agents/<label>`` (escaped as in the grid writer):

``agents/<label>/values``
    ``Points2D`` over the states: colour ``V(s) = max_a Q(s, a)`` on a viridis ramp over the
    trace's min..max (:func:`latent.recording.graph_layout.colours`), label ``<state>: <V>`` (with
    ``r=<reward>`` where entering pays; shown on hover), at every ``q_steps[i]`` whose values
    differ from the previous snapshot.
``agents/<label>/value_labels``
    ``Points2D``: the same labels, shown, on tiny points just below each state (text on the
    coloured disc itself is unreadable), at the same steps.
``agents/<label>/position``
    ``Points2D``, one point per step at the state's position: ``states[0]`` at step 0, then
    ``next_states[t - 1]`` at step ``t`` (the terminal state on the step an episode ends there).
``agents/<label>/move``
    ``Arrows2D``: at step ``t`` the edge just taken, ``states[t - 1] -> next_states[t - 1]``.
``agents/<label>/curves/...``
    ``cumulative_reward``, ``mean_cumulative`` and ``ci`` (if the trace has them),
    ``episode_length``: as in the grid writer. An episode is finished when the next step belongs to
    a later episode, or, for the last step, when it entered a terminal state.
``agents/<label>/events``
    ``TextLog``: the trace's outcome at step 0 (if given), each finished episode (INFO).

The default blueprint is :func:`graph_blueprint`.
"""

from __future__ import annotations

import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from latent.recording.blueprint import group_traces, shown_traces
from latent.recording.curves import PALETTE, log_curves, rgba
from latent.recording.derive import dedupe_rows, max4
from latent.recording.graph_layout import NODE_RADIUS, arrows, bounds, colours, edges, positions
from latent.recording.trace import CheckedTrace, RecordError, check_trace, entity_prefix, flush, split_run_label
from latent.world.graphs import Graph

_START, _TERMINAL, _PLAIN = (30, 144, 255, 255), (255, 200, 0, 255), (150, 150, 150, 255)
MAX_PANELS_PER_ROW = 4
MAX_LEGEND_TRACES = 3  # a plot of more traces hides its legend (it would cover the plot)
LABEL_GAP = 0.3  # scene units between a state's rim and its value label


def graph_entity(name: str) -> str:
    import rerun as rr

    return f"graphs/{rr.escape_entity_path_part(str(name))}"


def episode_ends_graph(episodes: np.ndarray, next_states: np.ndarray, terminal_last: bool) -> np.ndarray:
    """0-based indices of the steps that finished an episode (``terminal_last``: the last step
    entered a terminal state)."""
    episodes = np.asarray(episodes)
    if not len(episodes):
        return np.zeros(0, dtype=np.int64)
    ends = np.flatnonzero(episodes[1:] != episodes[:-1])
    if terminal_last:
        ends = np.append(ends, len(episodes) - 1)
    return ends.astype(np.int64)


def _node_text(graph: Graph, phase: int, s: int) -> str:
    tags = [f"r={graph.reward[phase, s]:g}"] if graph.reward[phase, s] else []
    tags += ["start"] if s in graph.starts[phase] else []
    tags += ["terminal"] if graph.terminal[phase, s] else []
    return graph.states[s] + (f" ({', '.join(tags)})" if tags else "")


def _log_graph(rec, key: str, graph: Graph, switch_step: int | None) -> None:  # noqa: ANN001
    import rerun as rr

    base = graph_entity(key)
    pos = positions(graph)
    phases = (0, 1) if switch_step is not None and graph.changes else (0,)
    at = [0, int(switch_step)] if len(phases) == 2 else []
    choice = any(len(labels) > 1 for labels in graph.labels) or graph.stochastic

    def node_fields(ph: int) -> dict:
        cols = [
            _TERMINAL if graph.terminal[ph, s] else _START if s in graph.starts[ph] else _PLAIN
            for s in range(graph.n_states)
        ]
        return {"colors": cols, "labels": [_node_text(graph, ph, s) for s in range(graph.n_states)]}

    style = {"radii": NODE_RADIUS, "draw_order": 5.0, "show_labels": False}
    node_rows = [node_fields(ph) for ph in phases]
    if len(phases) == 1 or node_rows[0] == node_rows[1]:
        rec.log(f"{base}/nodes", rr.Points2D(pos, **style, **node_rows[0]), static=True, strict=True)
    else:
        rec.log(
            f"{base}/nodes", rr.Points2D.from_fields(radii=NODE_RADIUS, draw_order=5.0, show_labels=False), static=True
        )
        rec.send_columns(
            f"{base}/nodes",
            indexes=[rr.TimeColumn("step", sequence=at)],
            columns=rr.Points2D.columns(
                positions=np.concatenate([pos, pos]),
                colors=[c for r in node_rows for c in r["colors"]],
                labels=[t for r in node_rows for t in r["labels"]],
            ).partition([graph.n_states, graph.n_states]),
            strict=True,
        )
    edge_rows = [edges(graph, ph) for ph in phases]
    arrow_style = {"radii": 0.04, "colors": [[200, 200, 200, 255]], "draw_order": 4.0, "show_labels": choice}
    if len(phases) == 1 or edge_rows[0] == edge_rows[1]:
        o, v = arrows(pos, edge_rows[0])
        rec.log(
            f"{base}/edges",
            rr.Arrows2D(origins=o, vectors=v, labels=[e[2] for e in edge_rows[0]], **arrow_style),
            static=True,
            strict=True,
        )
    else:
        rec.log(f"{base}/edges", rr.Arrows2D.from_fields(**arrow_style), static=True, strict=True)
        ov = [arrows(pos, row) for row in edge_rows]
        rec.send_columns(
            f"{base}/edges",
            indexes=[rr.TimeColumn("step", sequence=at)],
            columns=rr.Arrows2D.columns(
                origins=np.concatenate([o for o, _ in ov]),
                vectors=np.concatenate([v for _, v in ov]),
                labels=[e[2] for row in edge_rows for e in row],
            ).partition([len(row) for row in edge_rows]),
            strict=True,
        )
    if len(phases) == 2:
        rewards = [graph.states[s] for s in np.flatnonzero(graph.reward[0] != graph.reward[1])]
        moved = sorted({graph.states[s] for s, _, _ in set(edge_rows[0]) ^ set(edge_rows[1])})
        what = [f"the reward of {', '.join(rewards)}"] if rewards else []
        what += [f"the edges of {', '.join(moved)}"] if moved else []
        what += ["the start states"] if not np.array_equal(graph.starts[0], graph.starts[1]) else []
        rec.send_columns(
            "events",
            indexes=[rr.TimeColumn("step", sequence=[int(switch_step)])],
            columns=rr.TextLog.columns(
                text=[f"{graph.name}: after step {switch_step} {'; '.join(what) or 'nothing'} changes"], level=["WARN"]
            ),
            strict=True,
        )


def _log_trace(rec, c: CheckedTrace, k: int, graph: Graph, switch_step: int | None) -> None:  # noqa: ANN001
    import rerun as rr

    p, tr, T = c.prefix, c.trace, len(c.states)
    pos = positions(graph)
    colour = PALETTE[k % len(PALETTE)]
    ep_at = np.concatenate([[c.episodes[0] if T else 0], c.episodes]).astype(np.int64)

    def idx(steps: np.ndarray) -> list:
        steps = np.asarray(steps, dtype=np.int64)
        return [rr.TimeColumn("step", sequence=steps), rr.TimeColumn("episode", sequence=ep_at[steps])]

    def phase_of(steps: np.ndarray) -> np.ndarray:
        return np.zeros(len(steps), np.int64) if switch_step is None else (np.asarray(steps) > switch_step).astype(int)

    if len(c.q_steps):
        v = max4(c.q_values).astype(np.float64)  # (n, S); a state's slots repeat its actions
        keep = dedupe_rows(v)
        lo, hi = float(np.nanmin(v)), float(np.nanmax(v))
        steps = c.q_steps[keep]
        ph = phase_of(steps)
        labels = [
            f"{graph.states[s]}{f' r={graph.reward[q, s]:g}' if graph.reward[q, s] else ''}: {row[s]:.2f}"
            for row, q in zip(v[keep], ph, strict=True)
            for s in range(graph.n_states)
        ]
        style = rr.Points2D.from_fields(radii=NODE_RADIUS * 0.8, draw_order=10.0, show_labels=False)
        rec.log(f"{p}/values", style, static=True, strict=True)
        n = len(keep)
        rec.send_columns(
            f"{p}/values",
            indexes=idx(steps),
            columns=rr.Points2D.columns(
                positions=np.tile(pos, (n, 1)), colors=colours(v[keep], lo, hi).reshape(-1, 4), labels=labels
            ).partition([graph.n_states] * n),
            strict=True,
        )
        # the same text, shown below each state (a label on the coloured disc would be unreadable)
        below = pos + np.array([0.0, NODE_RADIUS + LABEL_GAP], dtype=np.float32)
        style = rr.Points2D.from_fields(radii=0.01, colors=[[60, 60, 60, 255]], draw_order=45.0, show_labels=True)
        rec.log(f"{p}/value_labels", style, static=True, strict=True)
        rec.send_columns(
            f"{p}/value_labels",
            indexes=idx(steps),
            columns=rr.Points2D.columns(positions=np.tile(below, (n, 1)), labels=labels).partition(
                [graph.n_states] * n
            ),
            strict=True,
        )
    if T:
        where = pos[np.concatenate([c.states[:1], c.next_states])]
        rec.log(
            f"{p}/position",
            rr.Points2D.from_fields(radii=0.22, colors=[rgba(colour)], draw_order=40.0),
            static=True,
            strict=True,
        )
        rec.send_columns(
            f"{p}/position", indexes=idx(np.arange(T + 1)), columns=rr.Points2D.columns(positions=where), strict=True
        )
        moves = [(int(a), int(b), "") for a, b in zip(c.states, c.next_states, strict=True)]
        o, vec = arrows(pos, moves)
        rec.log(f"{p}/move", rr.Arrows2D.from_fields(radii=0.08, colors=[rgba(colour)], draw_order=35.0), static=True)
        rec.send_columns(
            f"{p}/move", indexes=idx(np.arange(1, T + 1)), columns=rr.Arrows2D.columns(origins=o, vectors=vec)
        )
    last_phase = int(phase_of(np.array([T]))[0]) if T else 0
    ends = episode_ends_graph(
        c.episodes, c.next_states, bool(T) and bool(graph.terminal[last_phase, c.next_states[-1]])
    )
    log_curves(rec, p, tr, c.rewards, ends, colour, idx)
    texts, steps = ([f"{tr.label}: {tr.outcome}"], [0]) if tr.outcome else ([], [])
    if len(ends):
        starts = np.concatenate([[0], ends[:-1] + 1])
        returns = np.add.reduceat(c.rewards, starts)
        for e, n, r in zip(ends, ends - starts + 1, returns, strict=True):
            texts.append(
                f"{tr.label}: episode {int(c.episodes[e])} ended at step {int(e) + 1} in "
                f"{graph.states[int(c.next_states[e])]} after {int(n)} steps, return {r:g}"
            )
            steps.append(int(e) + 1)
    if texts:
        rec.send_columns(
            f"{p}/events",
            indexes=idx(np.array(steps)),
            columns=rr.TextLog.columns(text=texts, level=["INFO"] * len(texts)),
            strict=True,
        )


def graph_pages(checked: Sequence[CheckedTrace]) -> dict[str, list]:
    """``{tab: [Shown]}``: the panels of each tab of :func:`graph_blueprint`, in order. One tab
    ``""`` unless every label is ``<agent>/<group>``: then a tab per group, its agents in order;
    a curve's other chosen runs (labels ``<curve>/runs/<r>``) follow it."""
    grouped = group_traces(shown_traces(checked))
    tabs: dict[str, list] = {}
    for _, members in grouped:
        for s in members:
            group = split_run_label(s.label)[0].split("/", 1)[1] if grouped[0][0] is not None else ""
            tabs.setdefault(group, []).extend((s, *s.extra))
    return tabs


def graph_blueprint(checked: Sequence[CheckedTrace], graphs: Mapping[str, Graph], switch_step: int | None):  # noqa: ANN201
    """The default layout: one 2D panel per trace (its graph's edges and nodes, its values, its
    position and move), in rows of up to :data:`MAX_PANELS_PER_ROW`; below them the curves (the
    mean of all runs with its band only when a trace carries it, else this run's cumulative reward
    first) and the event log. Traces labelled ``<agent>/<group>`` (the pipeline's conditions) get
    one tab per group, its agents side by side. The time selection marks the steps from the switch."""
    import rerun as rr
    import rerun.blueprint as rrb
    from rerun.encodings import AbsoluteTimeRange

    by_label = {c.trace.label: c for c in checked}
    tabs = graph_pages(checked)
    n_steps = max((len(c.states) for c in checked), default=0)

    def panel(s):  # noqa: ANN001, ANN202
        c = by_label[s.label]
        curve, run = split_run_label(s.label)
        g = graphs[c.trace.world]
        x, y = bounds(positions(g))
        base, p = "/" + graph_entity(c.trace.world), "/" + s.prefix
        return rrb.Spatial2DView(
            name=curve.replace("/", " / ") + ("" if run is None else f", run {run}"),
            origin="/",
            contents=[
                f"{base}/edges",
                f"{base}/nodes",
                f"{p}/values",
                f"{p}/value_labels",
                f"{p}/move",
                f"{p}/position",
            ],
            visual_bounds=rrb.VisualBounds2D(x_range=x, y_range=y),
        )

    axis = rrb.TimeAxis(
        view_range=rr.TimeRange(
            start=rr.TimeRangeBoundary.absolute(seq=0), end=rr.TimeRangeBoundary.absolute(seq=max(n_steps, 1))
        )
    )

    def plot(name: str, members: list, what: tuple[str, ...]):  # noqa: ANN202
        contents = [f"/{s.prefix}/curves/{w}" for s in members for w in what]
        legend = rrb.PlotLegend(corner="LeftTop", visible=len(members) <= MAX_LEGEND_TRACES)  # else: hover names
        return rrb.TimeSeriesView(name=name, origin="/", contents=contents, axis_x=axis, plot_legend=legend)

    def page(title: str, members: list):  # noqa: ANN202
        rows = [members[i : i + MAX_PANELS_PER_ROW] for i in range(0, len(members), MAX_PANELS_PER_ROW)]
        top = rrb.Vertical(*(rrb.Horizontal(*(panel(s) for s in row)) for row in rows))
        band = any(by_label[s.label].trace.mean_cumulative is not None for s in members)
        plots = [plot("cumulative reward: mean of runs, 95% band", members, ("mean_cumulative", "ci"))] if band else []
        plots += [
            plot("cumulative reward, this run", members, ("cumulative_reward",)),
            plot("steps per episode, this run", members, ("episode_length",)),
        ]
        log = rrb.TextLogView(
            name="events", origin="/", contents=["/events", *(f"/{s.prefix}/events" for s in members)]
        )
        return rrb.Vertical(
            top, rrb.Horizontal(rrb.Tabs(*plots), log, column_shares=[3, 1]), row_shares=[3, 2], name=title
        )

    pages = [page(t, m) for t, m in tabs.items()]
    root = pages[0] if len(pages) == 1 else rrb.Tabs(*pages)
    selection = (
        AbsoluteTimeRange(int(switch_step), int(n_steps)) if switch_step is not None and n_steps > switch_step else None
    )
    return rrb.Blueprint(
        root,
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline="step", state="collapsed", time_selection=selection),
    )


def write_graph_recording(
    path,  # noqa: ANN001 - str | os.PathLike
    *,
    graphs: Mapping[str, Graph],
    world: str,
    switch_step: int | None,
    traces: Sequence,
    application_id: str = "latent",
    spawn: bool = False,
    blueprint=None,  # noqa: ANN001
) -> None:
    """Write one ``.rrd`` of ``traces`` run in graph worlds (layout: the module docstring).

    ``graphs`` maps a world name to its parsed graph; a trace runs on ``graphs[trace.world]``,
    or ``graphs[world]`` when its ``world`` is None. Raises ``RecordError`` on inconsistent input
    (a trace on an unknown graph, arrays that do not fit its states)."""
    import dataclasses

    import rerun as rr

    if world not in graphs:
        raise RecordError(f"world {world!r} is not among the graphs given")
    if switch_step is not None and int(switch_step) < 0:
        raise RecordError("switch_step must be >= 0")
    fixed = [tr if tr.world is not None else dataclasses.replace(tr, world=world) for tr in traces]
    for tr in fixed:
        if tr.world not in graphs:
            raise RecordError(f"trace {tr.label!r}: graph {tr.world!r} is not among the graphs given")
    checked = [check_trace(tr, graphs[tr.world].n_states) for tr in fixed]
    prefixes = [c.prefix for c in checked]
    if len(set(prefixes)) != len(prefixes):
        raise RecordError(f"trace labels must be distinct: {[c.trace.label for c in checked]}")
    if blueprint is None:
        blueprint = graph_blueprint(checked, graphs, switch_step)
    rec = rr.RecordingStream(application_id, recording_id=uuid.uuid4())
    if spawn:
        rec.spawn(connect=False)
        rec.set_sinks(rr.FileSink(str(Path(path))), rr.GrpcSink(), default_blueprint=blueprint)
    else:
        rec.save(str(Path(path)), default_blueprint=blueprint)
    try:
        rec.send_recording_name(str(graphs[world].name))
        for name in dict.fromkeys(tr.world for tr in fixed):
            _log_graph(rec, name, graphs[name], switch_step)
        agents = list(dict.fromkeys(c.trace.label.split("/")[0] for c in checked))
        for c in checked:  # one colour per agent label (the part before a '/'), in every tab
            _log_trace(rec, c, agents.index(c.trace.label.split("/")[0]), graphs[c.trace.world], switch_step)
        flush(rec)
    finally:
        rec.disconnect()


__all__ = [
    "entity_prefix",
    "episode_ends_graph",
    "graph_blueprint",
    "graph_pages",
    "graph_entity",
    "write_graph_recording",
]
