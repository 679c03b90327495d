"""The world: a maze turned into transition tables, built once, so that a step is a lookup.

Dynamics (the paper's and Sutton & Barto's chapter 8 gridworlds): four actions (up, down, left,
right); a move into a wall or off the grid leaves the agent in place; reward 1 on entering the goal,
else 0; the episode ends at the goal (no bootstrapping from it) and the agent restarts at the start.
With ``switch_step = N`` the first N steps use ``next_state[0]`` and every later step
``next_state[1]``, wherever the agent is at that moment (not at the next episode end). A wall blocks
entry, not exit: an agent standing on a cell when it becomes a wall stays there and can step out.
One-way doors (map characters ``^ v < >``) can be entered and left only in their direction.
An optional slip probability p sends the move, with probability p, in a uniformly random *other*
direction; p = 0 (the default and the paper's setting) is deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from latent.common.constants import ACTION_DELTAS
from latent.world.graphs import Graph, graph_neighbours, is_graph, load_graph
from latent.world.grid import bfs_distances, shortest_path_cells
from latent.world.mazes import Maze, load_maze


@dataclass(frozen=True, eq=False)
class World:
    """What the runner needs of a world, per phase (0 before the switch, 1 after): the transition
    table, the reward paid on entering each state and the terminal states (in a maze: 1 on entering
    the goal, the one terminal state), and the start; ``neighbours`` lists each state's grid
    neighbours (where prioritized sweeping looks for model predecessors)."""

    maze: Maze | Graph  # a graph world duck-types the maze's name, n_states, start, goal, changes
    next_state: np.ndarray  # (2, S, 4) int32: next_state[phase, s, a]
    neighbours: np.ndarray  # (S, 5) int32: the cell itself and its 4 grid neighbours (-1 off grid)
    reward: np.ndarray  # (2, S) float64: reward[phase, s] is paid on entering s
    terminal: np.ndarray  # (2, S) bool: an episode ends on entering s
    starts: tuple[np.ndarray, np.ndarray] | None = None  # per phase, start states cycled by episode (graphs)

    @property
    def start(self) -> int:
        return int(self.maze.start)

    def start_states(self, phase: int) -> np.ndarray:
        """int32 start states of a phase: episode e starts at entry e mod n (a maze: its one start)."""
        if self.starts is None:
            return np.array([self.maze.start], dtype=np.int32)
        return self.starts[phase]

    @property
    def is_graph(self) -> bool:
        return getattr(self.maze, "kind", "maze") == "graph"

    def shortest_path_length(self, phase: int = 0) -> int:
        """BFS moves from the start to the goal in ``phase``; computed once per world and phase (every
        run of an ``until_optimal`` protocol asks for it: 7 ms a run at dyna-maze@16)."""
        lengths = self._shortest_lengths
        if phase not in lengths:
            lengths[phase] = int(bfs_distances(self.next_state[phase], self.maze.start)[self.maze.goal])
        return lengths[phase]

    @cached_property
    def _shortest_lengths(self) -> dict[int, int]:
        return {}

    def shortest_path_mask(self, phase: int = 0) -> np.ndarray:
        return shortest_path_cells(self.next_state[phase], self.maze.start, self.maze.goal)

    @cached_property
    def free_cells(self) -> np.ndarray:
        """Cells free in either phase (where an agent can ever stand)."""
        return ~(self.maze.walls[0] & self.maze.walls[1])


def build_world(maze: Maze) -> World:
    """The maze's tables (built once, shared with the maze) and its neighbour lists; O(cells)."""
    cells = np.arange(maze.n_states, dtype=np.int64)
    r, c = np.divmod(cells, maze.cols)
    neighbours = np.full((maze.n_states, 5), -1, dtype=np.int32)
    neighbours[:, 0] = cells
    for a, (dr, dc) in enumerate(ACTION_DELTAS):
        inside = (r + dr >= 0) & (r + dr < maze.rows) & (c + dc >= 0) & (c + dc < maze.cols)
        neighbours[inside, a + 1] = ((r + dr) * maze.cols + c + dc)[inside]
    reward = np.zeros((2, maze.n_states), dtype=np.float64)
    reward[:, maze.goal] = 1.0
    terminal = np.zeros((2, maze.n_states), dtype=np.bool_)
    terminal[:, maze.goal] = True
    return World(maze=maze, next_state=maze.tables, neighbours=neighbours, reward=reward, terminal=terminal)


def build_graph_world(graph: Graph) -> World:
    """A graph's tables (:mod:`latent.world.graphs`): the same arrays a maze compiles to; the
    neighbours of a state are itself and its predecessors in either phase."""
    return World(
        maze=graph,
        next_state=graph.tables,
        neighbours=graph_neighbours(graph),
        reward=graph.reward,
        terminal=graph.terminal,
        starts=graph.starts,
    )


@lru_cache(maxsize=64)
def maze_of(maze: str) -> Maze | Graph:
    """:func:`~latent.world.mazes.load_maze` once per process and name; ``MAZE@f`` scales the cached
    ``MAZE``, so a map file is parsed once however many resolutions of it are asked for. A built-in
    graph name or a ``.graph`` path is :func:`~latent.world.graphs.load_graph`'s."""
    if is_graph(maze):
        return load_graph(maze)
    return load_maze(maze, base=maze_of)


@lru_cache(maxsize=64)
def world_of(maze: str) -> World:
    """The world of a maze name, path or ``MAZE@f``: loaded, validated and tabled once per process."""
    loaded = maze_of(maze)
    return build_graph_world(loaded) if isinstance(loaded, Graph) else build_world(loaded)
