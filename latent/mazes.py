"""Mazes are data: a plain-text map format, the built-in maps, and a validating parser.

Map format (one character per cell, one line per row; every row the same length):

====  ===================================================================
``.`` free cell
``#`` wall
``S`` start (exactly one)
``G`` goal (exactly one)
``X`` free before the switch, wall after it ("closes")
``O`` wall before the switch, free after it ("opens")
``^`` one-way door: a free cell entered and left only moving up
``v`` likewise down; ``<`` left; ``>`` right
====  ===================================================================

Lines beginning with ``;`` are comments (built-in maps cite their source there); blank lines
before or after the grid are ignored. The switch *step* is not part of the map: it belongs to
the experiment config, so the blocking and shortcut problems differ only in their map data.

Bad maps raise :class:`~latent.errors.MazeError` with one line ``file:line:col: problem`` for an
unknown character, ragged rows, a missing or repeated start or goal, a goal that cannot be
reached from the start before or after the switch, a cell the agent can reach but not leave
towards the goal (only one-way doors can make one), or a cell the agent may stand on at the switch
from which the changed maze never leads to the goal.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from latent.errors import MazeError
from latent.grid import bfs_distances, reverse_bfs_distances, transition_table

FREE, WALL, START, GOAL, CLOSES, OPENS = ".", "#", "S", "G", "X", "O"
DOORS = "^v<>"  # in the order of the actions: up, down, left, right
CELL_CHARS = {FREE, WALL, START, GOAL, CLOSES, OPENS, *DOORS}
COMMENT = ";"


@dataclass(frozen=True, eq=False)
class Maze:
    """A parsed maze: geometry plus the walls before (phase 0) and after (phase 1) the switch."""

    name: str
    rows: int
    cols: int
    start: int
    goal: int
    walls: np.ndarray  # (2, rows * cols) bool: walls[phase, cell]
    header: str = ""
    source: str = ""
    doors: np.ndarray | None = None  # (rows * cols,) int8: the one direction of a door cell, -1 elsewhere

    def __post_init__(self) -> None:
        if self.doors is None:
            object.__setattr__(self, "doors", np.full(self.rows * self.cols, -1, dtype=np.int8))

    def table(self, phase: int) -> np.ndarray:
        """The transition table of one phase (see :mod:`latent.grid`)."""
        return transition_table(self.rows, self.cols, self.walls[phase], self.doors)

    @property
    def n_states(self) -> int:
        return self.rows * self.cols

    @property
    def changes(self) -> bool:
        """True when the maze has cells that change at the switch."""
        return bool((self.walls[0] != self.walls[1]).any())

    def cell(self, s: int) -> tuple[int, int]:
        return divmod(int(s), self.cols)

    def lines(self, phase: int = 0) -> list[str]:
        """The map drawn for one phase with ``.``/``#``/``S``/``G`` only."""
        out = []
        for r in range(self.rows):
            row = []
            for c in range(self.cols):
                s = r * self.cols + c
                row.append(START if s == self.start else GOAL if s == self.goal else WALL if self.walls[phase, s]
                           else DOORS[self.doors[s]] if self.doors[s] >= 0 else FREE)
            out.append("".join(row))
        return out


def builtin_names() -> list[str]:
    """Names of the maps shipped with the package."""
    folder = resources.files("latent") / "maps"
    return sorted(p.name[: -len(".txt")] for p in folder.iterdir() if p.name.endswith(".txt"))


def load_maze(name_or_path: str) -> Maze:
    """A built-in maze by name, or a user's map file by path."""
    if name_or_path in builtin_names():
        text = (resources.files("latent") / "maps" / f"{name_or_path}.txt").read_text()
        return parse_maze(text, name=name_or_path, source=f"{name_or_path}.txt")
    path = Path(name_or_path)
    if not path.is_file():
        raise MazeError(
            f"{name_or_path}: no such maze (built-ins: {', '.join(builtin_names())}; or give a map file path)"
        )
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise MazeError(f"{name_or_path}: cannot read map file ({exc.__class__.__name__})") from None
    return parse_maze(text, name=path.stem, source=str(path))


def parse_maze(text: str, *, name: str = "maze", source: str = "<map>") -> Maze:
    """Parse map text (see the module docstring); every error names ``source:line:col``."""
    header: list[str] = []
    grid: list[tuple[int, str]] = []  # (1-based line number, row text)
    blank_after_grid: int | None = None
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.rstrip("\r\n").rstrip()
        if line.startswith(COMMENT):
            if not grid:
                header.append(line[1:].strip())
            continue
        if not line:
            if grid and blank_after_grid is None:
                blank_after_grid = lineno
            continue
        if blank_after_grid is not None:
            raise MazeError(f"{source}:{blank_after_grid}:1: blank line inside the grid")
        grid.append((lineno, line))
    if not grid:
        raise MazeError(f"{source}:1:1: no grid rows found")

    width = len(grid[0][1])
    starts: list[tuple[int, int, int]] = []
    goals: list[tuple[int, int, int]] = []
    rows = len(grid)
    walls = np.zeros((2, rows * width), dtype=bool)
    doors = np.full(rows * width, -1, dtype=np.int8)
    for r, (lineno, line) in enumerate(grid):
        if len(line) != width:
            raise MazeError(
                f"{source}:{lineno}:{min(len(line), width) + 1}: ragged row: {len(line)} columns, "
                f"expected {width} as on line {grid[0][0]}"
            )
        for c, ch in enumerate(line):
            s = r * width + c
            if ch not in CELL_CHARS:
                raise MazeError(
                    f"{source}:{lineno}:{c + 1}: unknown character {ch!r} (expected one of . # S G X O ^ v < >)"
                )
            if ch == WALL:
                walls[:, s] = True
            elif ch == CLOSES:
                walls[1, s] = True
            elif ch == OPENS:
                walls[0, s] = True
            elif ch == START:
                starts.append((lineno, c + 1, s))
            elif ch == GOAL:
                goals.append((lineno, c + 1, s))
            elif ch in DOORS:
                doors[s] = DOORS.index(ch)
    for what, found in (("start 'S'", starts), ("goal 'G'", goals)):
        if not found:
            raise MazeError(f"{source}:{grid[0][0]}:1: no {what} in the grid")
        if len(found) > 1:
            lineno, col, _ = found[1]
            raise MazeError(f"{source}:{lineno}:{col}: more than one {what} (first at line {found[0][0]})")
    start, goal = starts[0][2], goals[0][2]
    maze = Maze(name=name, rows=rows, cols=width, start=start, goal=goal, walls=walls,
                header="\n".join(header), source=source, doors=doors)
    g_line, g_col, _ = goals[0]

    def where(cell: int) -> str:
        r, c = divmod(int(cell), width)
        return f"{source}:{grid[r][0]}:{c + 1}"

    reach = {}
    for phase in (0, 1) if maze.changes else (0,):
        when = "" if not maze.changes else (" before the switch" if phase == 0 else " after the switch")
        table = maze.table(phase)
        reach[phase] = bfs_distances(table, start) >= 0
        if not reach[phase][goal]:
            raise MazeError(f"{source}:{g_line}:{g_col}: goal unreachable from the start{when}")
        to_goal = reverse_bfs_distances(table, goal) >= 0
        trapped = np.flatnonzero(reach[phase] & ~to_goal)
        if trapped.size:
            raise MazeError(f"{where(trapped[0])}: an agent can reach this cell but never the goal from it{when}")
        if phase == 1:
            # Where the agent may stand when the maze changes: anywhere it could reach before.
            stranded = np.flatnonzero(reach[0] & ~to_goal)
            if stranded.size:
                raise MazeError(f"{where(stranded[0])}: an agent on this cell at the switch can never reach the goal after it")
    return maze
