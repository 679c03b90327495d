"""Graph worlds as data: a plain-text directed-graph format, the built-in graphs and a validating parser.

A graph world is a set of named states, each with up to four labelled actions (its out-edges),
rewards paid on entering a state, terminal states, the start states, and changes at the phase
boundary (the switch). It compiles to the same tables as a maze (:class:`latent.world.transitions.World`:
``next_state[phase, s, a]``, ``reward[phase, s]``, ``terminal[phase, s]``), so every agent, the
kernel's and the Python ones, runs on a graph unchanged.

Format (one statement a line; ``;`` starts a comment, to the end of the line; blank lines ignored):

==============================================  ==================================================
``state NAME [reward R] [terminal]``            declare a state (in this order: state 0, 1, ...)
``edge FROM LABEL TO [P]``                      action ``LABEL`` of ``FROM`` leads to ``TO``; with
                                                probability ``P`` when the action has several
                                                outcomes (one line per outcome; they sum to 1)
``start NAME [NAME ...]``                       the start states, one per episode in turn
``switch``                                      what follows changes at the phase boundary
``reward NAME R`` (after ``switch``)            the reward on entering ``NAME`` changes to ``R``
``edge FROM LABEL TO [P]`` (after ``switch``)   replaces the outcomes of an existing action
``start NAME [NAME ...]`` (after ``switch``)    the start states after the switch
==============================================  ==================================================

Names and labels are runs of letters, digits, ``_``, ``-`` and ``.``. Comment lines before the first
statement are the graph's header (the built-in graphs cite their source there).

Semantics (how the four action slots of the kernel are filled): a state's labels take the slots
0, 1, ... in the order their first edge line appears; a state with k < 4 actions repeats them
(slot a is action a mod k), so every slot is a real action (a state with one edge is a forced
move, as in a passive sequence). A terminal state has no edges (its table row stays put; an
episode ends on entering it). Episode e starts at the start list's entry e mod n of the phase in
force (episodes counted from 0 across phases: the kernel's and the env's clock); a switch at the
end of an episode puts the next episode at the new phase's start. Rewards are integers in
-128..127 (the run trace stores a step's reward as int8).

The compiled agents take deterministic tables: a graph with an action of several outcomes runs in
the Gymnasium environment (:class:`latent.world.graph_env.GraphEnv`) and with Python agents; a
built-in agent refuses it with one line (the kernel has no draw for it yet).

Bad graphs raise :class:`~latent.common.errors.MazeError` with one line ``file:line:col: problem``:
an unknown statement, a malformed number, a repeated state, an edge to or from an undefined
state, a repeated action label without probabilities, probabilities that do not sum to 1, more
than four actions at a state, a non-terminal state with no edges or a terminal one with edges, a
non-terminal state from which no terminal can be reached (before or after the switch), no start,
a terminal start, and a change that refers to an unknown state or action.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path

import numpy as np

from latent.common.errors import MazeError

GRAPH_SUFFIX = ".graph"
N_SLOTS = 4  # the kernel's action slots
PROB_TOLERANCE = 1e-9
_NAME = re.compile(r"^[A-Za-z0-9_.\-]+$")


@dataclass(frozen=True, eq=False)
class Graph:
    """A parsed graph world. ``outcomes[phase][s][slot]`` lists ``(target, probability)`` pairs; the
    tables hold the first outcome of each slot (the only one in a deterministic graph)."""

    name: str
    states: tuple[str, ...]
    labels: tuple[tuple[str, ...], ...]  # per state, its action labels in slot order
    outcomes: tuple[tuple[tuple[tuple[tuple[int, float], ...], ...], ...], ...]
    tables: np.ndarray  # (2, S, 4) int32
    reward: np.ndarray  # (2, S) float64, paid on entering
    terminal: np.ndarray  # (2, S) bool
    starts: tuple[np.ndarray, np.ndarray]  # per phase, int32 start states cycled by episode
    header: str = ""
    source: str = ""
    lines_of: dict = field(default_factory=dict)  # state index -> its declaration line (messages)

    kind = "graph"

    @property
    def n_states(self) -> int:
        return len(self.states)

    @property
    def start(self) -> int:
        return int(self.starts[0][0])

    @property
    def goal(self) -> int:
        """The first terminal state with the largest reward before the switch (what ``until_optimal``
        and per-run goal measures look for; a graph may have several terminals)."""
        terms = np.flatnonzero(self.terminal[0])
        return int(terms[np.argmax(self.reward[0, terms])])

    @cached_property
    def changes(self) -> bool:
        return bool(
            (self.tables[0] != self.tables[1]).any()
            or (self.reward[0] != self.reward[1]).any()
            or not np.array_equal(self.starts[0], self.starts[1])
            or self.outcomes[0] != self.outcomes[1]
        )

    @cached_property
    def stochastic(self) -> bool:
        return any(len(o) > 1 for phase in self.outcomes for row in phase for o in row)

    @cached_property
    def walls(self) -> np.ndarray:
        return np.zeros((2, self.n_states), dtype=bool)  # a graph has none (World.free_cells)

    def table(self, phase: int) -> np.ndarray:
        return self.tables[phase]

    def index(self, name: str) -> int:
        return self.states.index(name)

    def lines(self, phase: int = 0) -> list[str]:
        """The graph as text, one state a line: ``NAME [r=R] [terminal]: LABEL -> TO[ (p)], ...``."""
        out = []
        for s, name in enumerate(self.states):
            tags = []
            if self.reward[phase, s]:
                tags.append(f"r={self.reward[phase, s]:g}")
            if self.terminal[phase, s]:
                tags.append("terminal")
            if s in self.starts[phase]:
                tags.append("start")
            edges = []
            for slot, label in enumerate(self.labels[s]):
                outs = self.outcomes[phase][s][slot]
                if len(outs) == 1:
                    edges.append(f"{label} -> {self.states[outs[0][0]]}")
                else:
                    edges.append(f"{label} -> " + " | ".join(f"{self.states[t]} ({p:g})" for t, p in outs))
            head = name + (f" [{', '.join(tags)}]" if tags else "")
            out.append(head + (": " + ", ".join(edges) if edges else ""))
        return out


def builtin_graph_names() -> list[str]:
    """Names of the graphs shipped with the package (``latent/world/maps/*.graph``)."""
    folder = resources.files("latent.world") / "maps"
    return sorted(p.name[: -len(GRAPH_SUFFIX)] for p in folder.iterdir() if p.name.endswith(GRAPH_SUFFIX))


def is_graph(name_or_path: str) -> bool:
    """True for a built-in graph name or a path ending ``.graph``."""
    return name_or_path in builtin_graph_names() or name_or_path.endswith(GRAPH_SUFFIX)


def load_graph(name_or_path: str) -> Graph:
    """A built-in graph by name or a graph file (``.graph``) by path, parsed and validated."""
    if name_or_path in builtin_graph_names():
        text = (resources.files("latent.world") / "maps" / f"{name_or_path}{GRAPH_SUFFIX}").read_text()
        return parse_graph(text, name=name_or_path, source=f"{name_or_path}{GRAPH_SUFFIX}")
    path = Path(name_or_path)
    if path.is_dir():
        raise MazeError(f"{name_or_path}: is a directory, not a graph file")
    if not path.is_file():
        raise MazeError(f"{name_or_path}: no such graph (built-ins: {', '.join(builtin_graph_names())})")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise MazeError(f"{name_or_path}: cannot read graph file ({exc.__class__.__name__})") from None
    return parse_graph(text, name=path.stem, source=str(path))


def _tokens(raw: str) -> list[tuple[int, str]]:
    """(1-based column, token) of a line, the comment cut off."""
    text = raw.split(";", 1)[0]
    return [(m.start() + 1, m.group()) for m in re.finditer(r"\S+", text)]


def _reward(tok: tuple[int, str], where) -> float:
    col, text = tok
    try:
        value = int(text)
    except ValueError:
        raise MazeError(f"{where(col)}: reward {text!r} is not an integer") from None
    if not -128 <= value <= 127:
        raise MazeError(f"{where(col)}: reward {value} is outside -128..127 (the run trace stores rewards as int8)")
    return float(value)


def _probability(tok: tuple[int, str], where) -> float:
    col, text = tok
    try:
        p = float(text)
    except ValueError:
        raise MazeError(f"{where(col)}: probability {text!r} is not a number") from None
    if not 0.0 < p <= 1.0:
        raise MazeError(f"{where(col)}: probability {text} must be in (0, 1]")
    return p


def parse_graph(text: str, *, name: str = "graph", source: str = "<graph>") -> Graph:
    """Parse and validate graph text (module docstring); errors name ``source:line:col``."""
    header: list[str] = []
    states: list[str] = []
    declared: dict[str, int] = {}  # name -> line
    reward0: dict[str, float] = {}
    terminal: set[str] = set()
    # edges[phase][(state, label)] = [(target, p or None, line, col)]; order of labels per state kept
    edges: list[dict[tuple[str, str], list]] = [{}, {}]
    label_order: dict[str, list[str]] = {}
    reward1: dict[str, float] = {}
    starts: list[list[str] | None] = [None, None]
    start_at: list[tuple[int, int] | None] = [None, None]
    changed: set[tuple[str, str]] = set()
    phase = 0
    seen_statement = False
    pending_refs: list[tuple[str, int, int]] = []  # (state name, line, col) to check once all are declared

    for lineno, raw in enumerate(text.splitlines(), start=1):
        stripped = raw.strip()
        if stripped.startswith(";") and not seen_statement:
            header.append(stripped[1:].strip())
            continue
        toks = _tokens(raw)
        if not toks:
            continue
        seen_statement = True

        def where(col: int, lineno: int = lineno) -> str:
            return f"{source}:{lineno}:{col}"

        (kcol, key), args = toks[0], toks[1:]
        for col, tok in args:
            if key in ("state", "edge", "start") and not _NAME.match(tok) and not tok.replace(".", "", 1).isdigit():
                raise MazeError(f"{where(col)}: {tok!r} is not a name (letters, digits, _ - .)")
        if key == "state":
            if phase == 1:
                raise MazeError(f"{where(kcol)}: states are declared before 'switch'")
            if not args:
                raise MazeError(f"{where(kcol)}: 'state' needs a name")
            col, sname = args[0]
            if sname in declared:
                raise MazeError(f"{where(col)}: state {sname!r} declared twice (first on line {declared[sname]})")
            declared[sname] = lineno
            states.append(sname)
            label_order[sname] = []
            rest = args[1:]
            i = 0
            while i < len(rest):
                c, word = rest[i]
                if word == "reward" and i + 1 < len(rest):
                    reward0[sname] = _reward(rest[i + 1], where)
                    i += 2
                elif word == "terminal":
                    terminal.add(sname)
                    i += 1
                else:
                    raise MazeError(f"{where(c)}: unexpected {word!r} (expected 'reward R' or 'terminal')")
        elif key == "edge":
            if len(args) not in (3, 4):
                raise MazeError(f"{where(kcol)}: 'edge' takes FROM LABEL TO [P]")
            (fcol, src), (lcol, label), (tcol, dst) = args[:3]
            p = _probability(args[3], where) if len(args) == 4 else None
            for c, sname in ((fcol, src), (tcol, dst)):
                if sname not in declared:
                    raise MazeError(f"{where(c)}: edge {'from' if c == fcol else 'to'} undefined state {sname!r}")
            if not _NAME.match(label):
                raise MazeError(f"{where(lcol)}: {label!r} is not an action label")
            pair = (src, label)
            if phase == 1:
                if pair not in edges[0]:
                    raise MazeError(f"{where(fcol)}: change of unknown action {label!r} of state {src!r}")
                if pair not in changed:
                    changed.add(pair)
                    edges[1][pair] = []
            else:
                if src in terminal:
                    raise MazeError(f"{where(fcol)}: terminal state {src!r} cannot have edges")
                if pair not in edges[0]:
                    if len(label_order[src]) == N_SLOTS:
                        raise MazeError(
                            f"{where(lcol)}: state {src!r} has more than {N_SLOTS} actions (the kernel's limit)"
                        )
                    label_order[src].append(label)
                    edges[0][pair] = []
            outs = edges[phase][pair]
            if outs and (p is None or outs[-1][1] is None):
                raise MazeError(
                    f"{where(lcol)}: duplicate action label {label!r} at state {src!r} (first on line "
                    f"{outs[0][2]}; give each outcome a probability for a stochastic action)"
                )
            outs.append((dst, p, lineno, args[3][0] if p is not None else tcol))  # the probability's column
        elif key == "start":
            if not args:
                raise MazeError(f"{where(kcol)}: 'start' needs at least one state")
            if starts[phase] is not None:
                raise MazeError(f"{where(kcol)}: a second 'start' line{' after the switch' if phase else ''}")
            for c, sname in args:
                pending_refs.append((sname, lineno, c))
            starts[phase] = [s for _, s in args]
            start_at[phase] = (lineno, args[0][0])
        elif key == "switch":
            if phase == 1:
                raise MazeError(f"{where(kcol)}: a second 'switch'")
            if args:
                raise MazeError(f"{where(args[0][0])}: 'switch' takes nothing after it")
            phase = 1
        elif key == "reward":
            if phase == 0:
                raise MazeError(
                    f"{where(kcol)}: 'reward NAME R' is a change after 'switch' (use 'state NAME reward R')"
                )
            if len(args) != 2:
                raise MazeError(f"{where(kcol)}: 'reward' takes NAME R")
            (c, sname), value = args
            if sname not in declared:
                raise MazeError(f"{where(c)}: change of the reward of unknown state {sname!r}")
            reward1[sname] = _reward(value, where)
        else:
            raise MazeError(f"{where(kcol)}: unknown statement {key!r} (expected state, edge, start, switch, reward)")

    where_end = f"{source}:{max(1, len(text.splitlines()))}:1"
    if not states:
        raise MazeError(f"{source}:1:1: no states declared")
    for sname, lineno, col in pending_refs:
        if sname not in declared:
            raise MazeError(f"{source}:{lineno}:{col}: start at undefined state {sname!r}")
        if sname in terminal:
            raise MazeError(f"{source}:{lineno}:{col}: start at terminal state {sname!r}")
    if starts[0] is None:
        raise MazeError(f"{where_end}: no 'start' line")
    for ph in (0, 1):
        for (src, label), outs in edges[ph].items():
            if outs[0][1] is None:
                continue
            total = sum(p for _, p, _, _ in outs)
            if abs(total - 1.0) > PROB_TOLERANCE:
                lineno, col = outs[0][2], outs[0][3]
                raise MazeError(
                    f"{source}:{lineno}:{col}: probabilities of action {label!r} at state {src!r} sum to {total:g}, not 1"
                )

    index = {s: i for i, s in enumerate(states)}
    n = len(states)
    for sname in states:
        if sname not in terminal and not label_order[sname]:
            raise MazeError(f"{source}:{declared[sname]}:1: state {sname!r} is not terminal and has no edges")

    def phase_outcomes(ph: int):
        merged = dict(edges[0])
        if ph == 1:
            merged.update(edges[1])
        rows = []
        for sname in states:
            labels = label_order[sname]
            rows.append(
                tuple(
                    tuple(
                        (index[d], 1.0 if p is None else p) for d, p, _, _ in merged[(sname, labels[a % len(labels)])]
                    )
                    if labels
                    else ((index[sname], 1.0),)
                    for a in range(N_SLOTS)
                )
            )
        return tuple(rows)

    outcomes = (phase_outcomes(0), phase_outcomes(1))
    tables = np.array([[[row[a][0][0] for a in range(N_SLOTS)] for row in ph] for ph in outcomes], dtype=np.int32)
    reward = np.zeros((2, n), dtype=np.float64)
    for sname, r in reward0.items():
        reward[:, index[sname]] = r
    for sname, r in reward1.items():
        reward[1, index[sname]] = r
    term = np.zeros((2, n), dtype=bool)
    for sname in terminal:
        term[:, index[sname]] = True
    start_arrays = tuple(
        np.array([index[s] for s in (starts[ph] if starts[ph] is not None else starts[0])], dtype=np.int32)
        for ph in (0, 1)
    )
    graph = Graph(
        name=name,
        states=tuple(states),
        labels=tuple(tuple(label_order[s]) for s in states),
        outcomes=outcomes,
        tables=tables,
        reward=reward,
        terminal=term,
        starts=start_arrays,
        header="\n".join(header),
        source=source,
        lines_of={index[s]: declared[s] for s in states},
    )
    _validate(graph, source, start_at)
    return graph


def successors(graph: Graph, phase: int) -> list[set[int]]:
    """Every state's possible next states (any action, any outcome of positive probability)."""
    return [{t for slot in row for t, _ in slot} for row in graph.outcomes[phase]]


def _reach_terminal(graph: Graph, phase: int) -> np.ndarray:
    """Which states have a path (of positive probability) to a terminal state, by reverse search."""
    succ = successors(graph, phase)
    preds: list[list[int]] = [[] for _ in range(graph.n_states)]
    for s, targets in enumerate(succ):
        if not graph.terminal[phase, s]:
            for t in targets:
                preds[t].append(s)
    ok = graph.terminal[phase].copy()
    stack = list(np.flatnonzero(ok))
    while stack:
        t = stack.pop()
        for s in preds[t]:
            if not ok[s]:
                ok[s] = True
                stack.append(s)
    return ok


def _validate(graph: Graph, source: str, start_at) -> None:
    for phase in (0, 1) if graph.changes else (0,):
        ok = _reach_terminal(graph, phase)
        bad = np.flatnonzero(~ok)
        if bad.size:
            s = int(bad[0])
            when = "" if not graph.changes else (" before the switch" if phase == 0 else " after the switch")
            raise MazeError(
                f"{source}:{graph.lines_of[s]}:1: state {graph.states[s]!r} has no way to a terminal state{when}"
            )


NEIGHBOUR_SLOTS = (1, 3, 0, 4, 2)
"""The five slots of ``World.neighbours`` in ascending cell index in a grid (up, left, self, right,
down). Prioritized sweeping keeps each state's predecessors sorted by pair index
(``latent.agents.prioritized.State.preds``), so this placement decides no order of its; it keeps a
graph's rows laid out as a grid's."""


def graph_neighbours(graph: Graph) -> np.ndarray:
    """(S, 5) int32: each state and every state with an edge into it in either phase, placed so that
    prioritized sweeping's slot order (:data:`NEIGHBOUR_SLOTS`) visits them in ascending index, as
    in a grid; -1 pads. A state with more than four predecessors gets a wider row, which prioritized
    sweeping cannot take (:func:`latent.run.simulate.world_for` refuses it with one line)."""
    preds: list[set[int]] = [set() for _ in range(graph.n_states)]
    for phase in (0, 1):
        for s, targets in enumerate(successors(graph, phase)):
            if graph.terminal[phase, s]:
                continue
            for t in targets:
                preds[t].add(s)
    width = max(5, 1 + max((len(p - {s}) for s, p in enumerate(preds)), default=0))
    out = np.full((graph.n_states, width), -1, dtype=np.int32)
    order = list(NEIGHBOUR_SLOTS) + list(range(5, width))
    for s, p in enumerate(preds):
        for slot, y in zip(order, sorted(p | {s}), strict=False):
            out[s, slot] = y
    return out
