"""The phase protocol: a task is a maze, its reward locations and a sequence of phases, each a
stretch of steps or trials in one world; the agent (its values, model, memory) is carried from
one phase to the next. Designed once for every phased experiment (Russek et al. 2017's three
revaluation tasks; Menezes, Zeng & Cheng's pre-exposure designs later).

**A reward location** is a free cell of the maze, named (``R1``, ``G``). As in Russek et al.'s
simulations (their code, evanrussek/Predictive-Representations-PLOS-CB-2017, ``makegame2.m``:
every reward location has one action, into an absorbing state, that pays the location's reward),
entering a location does not end the trial: every action from it leads to the location's *exit*, an
extra state (index ``rows * cols + i`` for location i) that pays the location's current magnitude on
entry and ends the trial. By default every location is such a terminal in every phase, rewarded or
not (their exploration trials end at either location of the maze task); a phase's ``terminals``
names the ones that are (the others are plain cells in that phase: Menezes et al.'s pre-exposure
designs). Differences from theirs: our location has four actions, all into its exit, where theirs
has one; a reward is paid on entering the exit, as ours are on entering a state. A task may instead
pay a location's reward on entering the location itself (``reward_on: entry``; its exit then pays
nothing): what a design needs whose locations are plain cells in some phases, since an agent that
predicts states (the SR) otherwise never meets, in those phases, the exit that carries the reward.

**A phase** (:class:`Phase`) gives:

- ``world``: 0 for the map's cells before its switch, 1 after (``X`` cells closed, ``O`` opened;
  the map format of :mod:`latent.world.mazes`);
- ``rewards``: the magnitude of each location from this phase on (unnamed locations keep theirs;
  every location starts at 0);
- ``terminals``: the locations that end a trial in this phase (default: all of them);
- ``steps`` (a stretch: episodes from ``starts[0]`` that restart there after each exit, stopped
  after exactly that many steps, mid-episode or not: Russek et al.'s exploration) or ``trials``
  (``trials`` episodes, each from the next of ``starts`` in turn, cut after ``trial_steps`` steps:
  their notification "drops" with ``trial_steps: 1``, their learning trials);
- ``counted_at`` (optional, trials only): a trial that ends at another location is not counted and
  is run again from the same start (their policy-revaluation learning phase counts a trial only if
  it ends at R1 or at its cap), at most ``MAX_REPEATS`` times the phase's trials in all;
- ``replay``: after the phase, the agent replays ``replay`` samples from its memory with no real step
  (an agent setting of the experiment, :func:`latent.tasks.run.run_task`; Russek et al.'s
  ``dyna_update(model, game, nsamples)`` after each notification);
- ``test``: the location the phase tests. Its measures are taken before its first trial (the
  values the earlier phases left: the paper's criterion) and after each trial
  (:mod:`latent.analysis.revaluation`).

A position is a location's name, ``S`` (the map's start) or ``[row, col]`` (0-based).

Bad input (:func:`check_task`), each one line naming the key: an unknown location or position, a
position on a wall, a test phase whose location cannot be reached from its start in its world (a
change that makes the goal unreachable), a test phase with no decision point (no cell on any
shortest path from its start to its location where three or more moves lead to different cells:
the test would ask no choice of the agent).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from latent.common.errors import ConfigError
from latent.run.loop import Segment
from latent.world.grid import bfs_distances
from latent.world.mazes import Maze
from latent.world.transitions import world_of

MAX_REPEATS = 10  # a counted_at phase runs at most this many times its trials
REPLAYING = frozenset({"dyna-q", "dyna-q+", "sr-dyna"})  # the agents with a memory to replay offline


@dataclass(frozen=True)
class Phase:
    name: str
    world: int
    rewards: tuple[tuple[str, float], ...]
    terminals: tuple[str, ...] | None  # None: every location
    steps: int | None
    trials: int | None
    trial_steps: int
    starts: tuple[int, ...]  # cells
    counted_at: str | None
    replay: bool
    test: str | None


@dataclass(frozen=True)
class Task:
    maze: str
    locations: tuple[tuple[str, int], ...]  # (name, cell), in the order of their exits
    phases: tuple[Phase, ...]
    reward_on: str = "exit"  # or "entry": paid on entering the location's cell

    @property
    def names(self) -> list[str]:
        return [n for n, _ in self.locations]

    def index(self, name: str) -> int:
        return self.names.index(name)

    def max_steps(self) -> int:
        """An upper bound on a run's steps (the trace buffer's size)."""
        total = 0
        for p in self.phases:
            if p.steps is not None:
                total += p.steps
            else:
                total += p.trials * p.trial_steps * (MAX_REPEATS if p.counted_at else 1)
        return total


def _maze(task: Task) -> Maze:
    return world_of(task.maze).maze


def n_states(task: Task) -> int:
    return _maze(task).n_states + len(task.locations)


def magnitudes(task: Task) -> list[np.ndarray]:
    """The magnitude of every location in force during each phase."""
    current = np.zeros(len(task.locations))
    out = []
    for p in task.phases:
        for name, value in p.rewards:
            current[task.index(name)] = value
        out.append(current.copy())
    return out


def segment(task: Task, phase: Phase, magnitude: np.ndarray, start: int) -> Segment:
    """The compiled loop's world for ``phase`` (see the module docstring: locations lead to exits)."""
    world = world_of(task.maze)
    cells = world.maze.n_states
    n = cells + len(task.locations)
    table = np.empty((n, 4), dtype=np.int32)
    table[:cells] = world.next_state[phase.world]
    reward = np.zeros(n, dtype=np.float64)
    terminal = np.zeros(n, dtype=np.bool_)
    neighbours = np.full((n, 5), -1, dtype=np.int32)
    neighbours[:cells] = world.neighbours
    for i, (name, cell) in enumerate(task.locations):
        exit_ = cells + i
        if phase.terminals is None or name in phase.terminals:
            table[cell, :] = exit_
        table[exit_, :] = exit_
        reward[cell if task.reward_on == "entry" else exit_] = magnitude[i]
        terminal[exit_] = True
        neighbours[exit_, :2] = (exit_, cell)
    return Segment(
        next_state=table,
        reward=reward,
        terminal=terminal,
        neighbours=neighbours,
        start=int(start),
        goal=int(task.locations[0][1]),
        optimal_limit=0,
        starts=np.array([start], dtype=np.int32),  # every episode of the stretch restarts there
    )


def test_table(task: Task, phase: Phase) -> np.ndarray:
    """The transition table of ``phase``'s world with the exits (what greedy walks use)."""
    return segment(task, phase, np.zeros(len(task.locations)), phase.starts[0]).next_state


def decision_points(table: np.ndarray, start: int, target: int) -> np.ndarray:
    """Cells on a shortest path from ``start`` to ``target`` (target excluded) from which three or
    more moves lead to three or more different cells other than the cell itself."""
    ahead = bfs_distances(table, start)
    d = ahead[target]
    if d < 0:
        return np.zeros(0, dtype=np.int64)
    back = np.array([bfs_distances(table, s)[target] for s in range(table.shape[0])])
    on_path = (ahead >= 0) & (back >= 0) & (ahead + back == d)
    on_path[target] = False
    cells = np.flatnonzero(on_path)
    branching = [c for c in cells if len({int(x) for x in table[c]} - {int(c)}) >= 3]
    return np.array(branching, dtype=np.int64)


def check_task(task: Task, where: str) -> None:
    """Refuse a task that cannot test what it claims to (see the module docstring)."""
    maze = _maze(task)
    for i, p in enumerate(task.phases):
        at = f"{where}.phases[{i}] ({p.name})"
        for s in p.starts:
            if s < maze.n_states and maze.walls[p.world][s]:
                raise ConfigError(f"{at}.starts: {divmod(s, maze.cols)} is a wall in this phase's world")
        if p.test is None:
            continue
        table = test_table(task, p)
        target = task.locations[task.index(p.test)][1]
        start = p.starts[0]
        if bfs_distances(table, start)[target] < 0:
            raise ConfigError(
                f"{at}.test: the location {p.test} {divmod(target, maze.cols)} cannot be reached from the "
                f"start {divmod(start, maze.cols)} in this phase's world (the change makes the goal unreachable)"
            )
        if decision_points(table, start, target).size == 0:
            raise ConfigError(
                f"{at}.test: no decision point between the start {divmod(start, maze.cols)} and {p.test} "
                "(no cell on a shortest path where three or more moves lead to different cells)"
            )


def rewarded_before(task: Task, test_name: str) -> bool:
    """Does any phase before the test ``test_name`` give a reward (so its values can be other than 0)?"""
    for phase in task.phases:
        if phase.name == test_name:
            return False
        if any(v > 0 for _, v in phase.rewards):
            return True
    return False
