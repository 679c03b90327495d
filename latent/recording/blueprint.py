"""The default blueprint saved in every recording: a layout chosen from the experiment's shape.

The layout is first built as a small tree (`Split`, `TabSet`, `Pane`) and then turned into a
Rerun 0.41 blueprint (`to_blueprint`); the same tree gives the screen rectangle of every maze
panel shown when the file opens (`maze_panel_rects`), which the browser test samples pixels in.

Shape rules
-----------
Traces whose labels are ``<agent>/<group>`` (the latent-learning experiments: ``Q-learning/HR``,
``Q-learning/HNR``, ...) are *grouped* by agent; other traces each stand alone. A curve's other
chosen runs (labels ``<curve>/runs/<r>``, e.g. a run that did not adapt) are further tabs beside
its maze panel, titled by their outcome, and their cumulative reward joins the "this run" plots;
the first trace of a curve is the one laid out (for a latent group, its median run).

Top area, the mazes:

- alone, up to `MAX_COLUMNS` traces: one column per trace, side by side: the maze panel
  (``maze/grid`` + ``values`` + ``policy`` + ``trail`` + ``position``) above, for model-based
  agents, tabs of the model views (``model/known``; for dyna-q+ also ``model/tau_max`` and
  ``model/tau_mean``; in a slippery world ``model/intended``); more traces: rows of up to `MAX_COLUMNS` tab sets, the maze panel the
  first tab and the model views the others;
- grouped: one column per agent with its groups (HR, HNR, HNR-R) stacked in it; a model-based
  agent's group is a tab set whose first tab is the maze panel and the others its model views;
- a wide maze (``cols > 2 * rows``, e.g. the 6 x 30 Tolman-Honzik maze) puts the columns into
  tabs, one per agent (or one per trace when alone), so each maze panel spans the full width.

Bottom area, the curves (each plot's x range is fixed from step 0 to its longest trace's end):

- "cumulative reward: mean of runs, 95% band": one plot per agent when grouped, else one plot for
  up to `MAX_CURVES_PER_PLOT` traces, each trace's mean and its band (3 series a trace);
- tabs below it: "steps per episode" and "this run: cumulative reward", run 0 only, same split;
- when no trace carries the mean of runs (a single run, ``latent record --runs 1``), there is no
  mean plot: "this run: cumulative reward" takes its place and "steps per episode" is below it;
- the event log on the right.

The side panels (blueprint tree, selection) start collapsed and the time panel as its compact
bar, on the ``step`` timeline. Rerun 0.41's blueprint cannot place the time cursor: the
``TimePanel`` archetype holds timeline, play state, loop mode, fps, speed and a time selection,
no cursor; paused, the viewer opens at step 0, otherwise (the default, kept here) it follows the
data to the last step. Where the maze changes, the time selection marks the steps from the
switch on, so the informative stretch is highlighted on the time bar.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

from latent.agents.registry import MODEL_BASED_AGENTS, SR_AGENTS
from latent.recording.trace import CheckedTrace, entity_prefix, split_run_label

TRAIL_STEPS = 20  # the trail shows the last TRAIL_STEPS steps before the time cursor
MAX_CURVES_PER_PLOT = 3  # x 3 series (mean, band low, band high): at most 9 series in a plot
MAX_COLUMNS = 3  # maze columns side by side at 1600 px before titles would be cut


@dataclass(frozen=True)
class Shown:
    """What the layout needs to know of a trace: its label, its agent, its entity prefix."""

    label: str
    agent: str
    steps: int | None = None  # length of the trace, if known (sets its plots' x range)
    outcome: str | None = None  # "run 2: did not adapt": which run this is and what came of it
    extra: tuple[Shown, ...] = ()  # the curve's other chosen runs (labels <curve>/runs/<r>)
    intended: bool = False  # the trace logs model/intended (a slippery world)
    band: bool = True  # the trace logs curves/mean_cumulative (the mean of runs; not for a single run)

    @property
    def prefix(self) -> str:
        return entity_prefix(self.label)


@dataclass(frozen=True)
class Pane:
    """One view. ``maze_of`` is the label of the trace whose maze panel this is, else None."""

    name: str
    make: Callable[[], object] = field(repr=False)  # -> an rrb view
    maze_of: str | None = None


@dataclass(frozen=True)
class Split:
    """Children side by side (``horizontal``) or stacked, sized by ``shares``."""

    horizontal: bool
    parts: tuple
    shares: tuple[float, ...] | None = None
    name: str | None = None


@dataclass(frozen=True)
class TabSet:
    """Children as tabs; the first one is shown when the file opens."""

    parts: tuple
    name: str | None = None


Node = Pane | Split | TabSet


@dataclass(frozen=True)
class Layout:
    """The layout tree plus the time panel's settings."""

    root: Node
    timeline: str = "step"
    time_selection: tuple[int, int] | None = None


def is_wide(rows: int, cols: int) -> bool:
    """A wide maze gets full-width panels: more than twice as many columns as rows."""
    return cols > 2 * rows


def _group_of(label: str) -> tuple[str, str] | None:
    parts = split_run_label(label)[0].split("/")
    return (parts[0], parts[1]) if len(parts) == 2 else None


def group_traces(shown: Sequence[Shown]) -> list[tuple[str | None, list[Shown]]]:
    """``[(agent, traces)]`` when every label is ``agent/group`` (in first-seen order), else
    ``[(None, [trace])]`` per trace."""
    if shown and all(_group_of(c.label) for c in shown):
        groups: dict[str, list[Shown]] = {}
        for c in shown:
            groups.setdefault(_group_of(c.label)[0], []).append(c)  # type: ignore[index]
        return list(groups.items())
    return [(None, [c]) for c in shown]


def _chunks(items: list, n: int) -> list[list]:
    return [items[i : i + n] for i in range(0, len(items), n)]


def build_layout(
    shown: Sequence[Shown], rows: int, cols: int, switch_step: int | None = None, n_steps: int | None = None
) -> Layout:
    """The layout tree for traces ``shown`` on a ``rows x cols`` maze (rules: module docstring);
    ``n_steps`` is the longest trace's length, ``switch_step`` as in `write_recording`."""
    import rerun as rr
    import rerun.blueprint as rrb

    bounds = rrb.VisualBounds2D(x_range=[0.0, float(cols)], y_range=[0.0, float(rows)])
    groups = group_traces(shown)
    grouped = groups[0][0] is not None
    wide = is_wide(rows, cols)

    def spatial(name: str, contents: list[str], overrides: dict | None = None) -> Callable[[], object]:
        return lambda: rrb.Spatial2DView(
            name=name, origin="/", contents=contents, visual_bounds=bounds, overrides=overrides
        )

    def title_of(c: Shown, grouped_title: bool = False) -> str:
        """The curve's label (``a / b`` when grouped), with ``, run r`` for a run other than 0."""
        curve, run = split_run_label(c.label)
        curve = curve.replace("/", " / ") if grouped_title else curve
        return curve if run is None else f"{curve}, run {run}"

    def with_runs(c: Shown, first: Node) -> Node:
        """``first`` (the curve's maze panel or its tabs) followed by its other chosen runs' maze
        panels, titled by their outcome, as tabs."""
        if not c.extra:
            return first
        more = tuple(maze_pane(x, x.outcome or title_of(x), short=True) for x in c.extra)
        return TabSet((*first.parts, *more)) if isinstance(first, TabSet) else TabSet((first, *more))

    def maze_pane(c: Shown, title: str, short: bool = False) -> Pane:
        p = "/" + c.prefix
        trail = {
            f"{p}/trail": [
                rrb.VisibleTimeRanges(
                    timeline="step",
                    start=rr.TimeRangeBoundary.cursor_relative(seq=-TRAIL_STEPS),
                    end=rr.TimeRangeBoundary.cursor_relative(),
                ),
                rr.Points2D.from_fields().visualizer(),
            ]
        }
        name = f"{title}: max Q" if short else f"{title}: max Q, greedy policy"  # short: shares a tab bar
        contents = ["/maze/grid", f"{p}/values", f"{p}/policy", f"{p}/trail", f"{p}/position"]
        return Pane(name, spatial(name, contents, trail), maze_of=c.label)

    def model_panes(c: Shown) -> list[Pane]:
        p = "/" + c.prefix
        sr = [  # what an SR agent holds (latent.recording.sr_views), as further tabs
            Pane(title, spatial(title, ["/maze/grid", f"{p}/sr/{what}", f"{p}/position"]))
            for what, title in (("field", "SR of the current cell"), ("w", "reward weights w"))
            if c.agent in SR_AGENTS
        ]
        if c.agent not in MODEL_BASED_AGENTS:
            return sr
        whats = [("known", "known (s, a)")]
        if c.agent == "dyna-q+":
            whats += [("tau_max", "tau max"), ("tau_mean", "tau mean")]
        if c.intended:
            whats += [("intended", "P(intended move)")]
        return [
            Pane(title, spatial(title, ["/maze/grid", f"{p}/model/{what}", f"{p}/position"])) for what, title in whats
        ] + sr

    # --- top area: mazes
    def cell(c: Shown, title: str) -> Node:
        """A maze panel with its model views as further tabs (and the curve's other chosen runs)."""
        model = model_panes(c)
        top = maze_pane(c, title, short=True)
        return with_runs(c, TabSet((top, *model)) if model else top)

    columns: list[Node] = []
    if not grouped and len(groups) > MAX_COLUMNS:
        # more traces than fit side by side: rows of at most MAX_COLUMNS tab sets
        rows_of = _chunks([c for _, (c,) in groups], MAX_COLUMNS)
        mazes: Node = Split(False, tuple(Split(True, tuple(cell(c, title_of(c)) for c in part)) for part in rows_of))
    else:
        for agent, traces in groups:
            if agent is None:
                (c,) = traces
                model = model_panes(c)
                top = with_runs(c, maze_pane(c, title_of(c)))
                columns.append(
                    Split(False, (top, TabSet(tuple(model))), (3, 2), name=c.label)
                    if model
                    else Split(False, (top,), name=c.label)
                )
            else:
                columns.append(Split(False, tuple(cell(c, title_of(c, True)) for c in traces), name=agent))
        mazes = TabSet(tuple(columns)) if wide else Split(True, tuple(columns))

    # --- bottom area: curves
    plot_groups = (
        [(agent, traces) for agent, traces in groups]
        if grouped
        else [(None, part) for part in _chunks([c for _, ts in groups for c in ts], MAX_CURVES_PER_PLOT)]
    )

    def x_axis(traces: list[Shown]):  # noqa: ANN202
        """From step 0 to the plot's longest trace (all steps if a length is unknown)."""
        known = [c.steps for c in traces if c.steps is not None]
        end = (
            rr.TimeRangeBoundary.absolute(seq=max(known))
            if known and len(known) == len(traces)
            else rr.TimeRangeBoundary.infinite()
        )
        return rrb.TimeAxis(view_range=rr.TimeRange(start=rr.TimeRangeBoundary.absolute(seq=0), end=end))

    def series(name: str, contents: list[str], corner: str, traces: list[Shown]) -> Pane:
        return Pane(
            name,
            lambda: rrb.TimeSeriesView(
                name=name,
                origin="/",
                contents=contents,
                axis_x=x_axis(traces),
                plot_legend=rrb.PlotLegend(corner=corner),
            ),
        )

    def row(measure: str, entities: tuple[str, ...], corner: str, runs: bool = False) -> Node:
        """One plot per plot group; ``runs``: the curves' other chosen runs too."""
        plots = []
        for agent, traces in plot_groups:
            name = measure if agent is None else f"{agent}: {measure}"
            every = [x for c in traces for x in ((c, *c.extra) if runs else (c,))]
            plots.append(series(name, [f"/{c.prefix}/curves/{e}" for c in every for e in entities], corner, every))
        return plots[0] if len(plots) == 1 else Split(True, tuple(plots), name=measure)

    mean = row("mean cumulative reward", ("mean_cumulative", "ci"), "LeftTop")
    lengths = row("steps per episode, this run", ("episode_length",), "RightTop")
    this_run = row(
        "cumulative reward, this run" if not any(c.extra for c in shown) else "cumulative reward, the runs shown",
        ("cumulative_reward",),
        "LeftTop",
        runs=True,
    )
    log = Pane(
        "events",
        lambda: rrb.TextLogView(
            name="events",
            origin="/",
            contents=["/events", *(f"/{x.prefix}/events" for c in shown for x in (c, *c.extra))],
        ),
    )
    if any(c.band for c in shown):
        curves = Split(True, (Split(False, (mean, TabSet((lengths, this_run))), (1, 1)), log), (3, 1))
    else:  # a single run (no mean of runs to show): its own cumulative reward takes the mean's place
        curves = Split(True, (Split(False, (this_run, lengths), (1, 1)), log), (3, 1))

    selection = None
    if switch_step is not None and n_steps is not None and n_steps > switch_step:
        selection = (int(switch_step), int(n_steps))
    return Layout(Split(False, (mazes, curves), (1, 1) if grouped else (3, 2)), time_selection=selection)


def _to_rrb(node: Node):  # noqa: ANN202
    import rerun.blueprint as rrb

    if isinstance(node, Pane):
        return node.make()
    parts = [_to_rrb(p) for p in node.parts]
    if isinstance(node, TabSet):
        return rrb.Tabs(*parts, name=node.name)
    shares = list(node.shares) if node.shares else None
    if node.horizontal:
        return rrb.Horizontal(*parts, column_shares=shares, name=node.name)
    return rrb.Vertical(*parts, row_shares=shares, name=node.name)


def to_blueprint(layout: Layout):  # noqa: ANN201
    """The Rerun blueprint of a layout."""
    import rerun.blueprint as rrb
    from rerun.encodings import AbsoluteTimeRange

    selection = None if layout.time_selection is None else AbsoluteTimeRange(*layout.time_selection)
    return rrb.Blueprint(
        _to_rrb(layout.root),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline=layout.timeline, state="collapsed", time_selection=selection),
    )


def blueprint(
    checked: Sequence[CheckedTrace], rows: int, cols: int, switch_step: int | None = None, n_steps: int | None = None
):  # noqa: ANN201
    """The default blueprint of a recording of ``checked`` on a ``rows x cols`` maze."""
    return to_blueprint(build_layout(shown_traces(checked), rows, cols, switch_step, n_steps))


def shown_traces(checked: Sequence[CheckedTrace]) -> list[Shown]:
    """One `Shown` per curve (its first trace), carrying the curve's other chosen runs (labels
    ``<curve>/runs/<r>``, :func:`latent.recording.trace.run_label`) in ``extra``."""
    firsts: dict[str, Shown] = {}
    extra: dict[str, list[Shown]] = {}
    for c in checked:
        s = Shown(
            c.trace.label,
            c.trace.agent,
            len(c.states),
            c.trace.outcome,
            intended=c.trace.intended_next is not None,
            band=c.trace.mean_cumulative is not None,
        )
        curve = split_run_label(c.trace.label)[0]
        if curve in firsts:
            extra[curve].append(s)
        else:
            firsts[curve], extra[curve] = s, []
    return [replace(s, extra=tuple(extra[curve])) for curve, s in firsts.items()]


def maze_panel_rects(
    node: Node, rect: tuple[float, float, float, float], header: float = 0.0, gap: float = 0.0
) -> list[tuple[str, tuple[float, float, float, float]]]:
    """``[(label, (x, y, w, h))]``: where the maze panels shown when the file opens (first tabs
    only) draw, given the ``rect`` of the whole layout. ``header`` is the height of a view's title
    bar or of a tab bar, ``gap`` the space between the children of a split (the viewer's chrome)."""
    x, y, w, h = rect
    if isinstance(node, Pane):
        return [] if node.maze_of is None else [(node.maze_of, (x, y + header, w, h - header))]
    if isinstance(node, TabSet):
        if not node.parts:
            return []
        first = node.parts[0]
        inner = rect if isinstance(first, Pane) else (x, y + header, w, h - header)  # a pane's tab is its title
        return maze_panel_rects(first, inner, header, gap)
    n = len(node.parts)
    shares = list(node.shares) if node.shares else [1.0] * n
    total = float(sum(shares))
    room = (w if node.horizontal else h) - gap * (n - 1)
    out = []
    offset = 0.0
    for part, share in zip(node.parts, shares, strict=True):
        size = room * share / total
        sub = (x + offset, y, size, h) if node.horizontal else (x, y + offset, w, size)
        out += maze_panel_rects(part, sub, header, gap)
        offset += size + gap
    return out
