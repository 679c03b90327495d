"""Measures of a revaluation test (Russek et al. 2017's tasks; :mod:`latent.tasks`): does the
agent's greedy policy, as the earlier phases left it, lead from the test's start to its location?

- **The paper's criterion** (Russek et al. 2017, Figs 3-6: "median value function and implied
  policy"; their code's ``displaypolicyQ(game, median(Q, 2))``): one greedy walk on the elementwise
  median of the action values over runs; one yes or no for all runs.
- **Ours, per run**: the greedy walk on each run's own values (``at_once``: the fraction of runs
  whose walk reaches the location before any test trial); the first test trial's steps and whether
  it ended at the location (the agent acting epsilon-greedily and learning); the mean steps per test
trial (the learning speed Menezes et al. compare across pre-exposure designs); the trials to recover,
  the first trial after which the run's greedy walk reaches the location (0 = at once; a run that
  never does is censored at trials + 1 and counted in ``recovered``); and whether the greedy walk
  still reaches after the last trial (``kept``: ``recovered`` counts a run whose walk reached once
  and was lost again, as SR-Dyna's after Menezes et al.'s continuous pre-exposure, a run that
  ``kept`` does not).

The greedy walk (:func:`greedy_walk`) takes the first maximal action in the order up, down, left,
right (``np.argmax``), the rule of the kernel's ``greedy_reaches`` (:mod:`latent.run.loop`), so
all-equal values walk up: an agent that has no values at a cell does not reach by luck. It fails on
entering another location (its exit ends the trial), on revisiting a cell (a deterministic walk
then loops) or after as many moves as there are states.
"""

from __future__ import annotations

import numpy as np


def greedy_path(q: np.ndarray, table: np.ndarray, start: int, target: int) -> tuple[list[int], bool]:
    """The cells of the greedy walk from ``start`` (see the module docstring) and whether it entered
    ``target`` (its last cell then)."""
    s, path = int(start), [int(start)]
    for _ in range(table.shape[0]):
        s = int(table[s, int(np.argmax(q[s]))])
        if s == target:
            return [*path, s], True
        if s in path or (table[s] == s).all():  # a loop, or an exit: the trial ended elsewhere
            return path, False
        path.append(s)
    return path, False


def greedy_walk(q: np.ndarray, table: np.ndarray, start: int, target: int) -> int:
    """Moves of the greedy walk from ``start`` until it enters ``target``; -1 if it never does."""
    path, reached = greedy_path(q, table, start, target)
    return len(path) - 1 if reached else -1


def first_true(flags: np.ndarray) -> np.ndarray:
    """Per row, the first column index that is True; ``flags.shape[1]`` where none is."""
    any_ = flags.any(axis=1)
    return np.where(any_, flags.argmax(axis=1), flags.shape[1])


def test_measures(q_before, lengths, ends, greedy, target_index: int) -> dict[str, np.ndarray]:
    """Per-run measures of one test (arrays over runs; see the module docstring)."""
    out = {"at_once": greedy[:, 0].astype(float)}
    if lengths.shape[1]:
        out["first_trial_steps"] = lengths[:, 0].astype(float)
        out["first_trial_reached"] = (ends[:, 0] == target_index).astype(float)
        out["mean_trial_steps"] = lengths.mean(axis=1).astype(float)
        out["trials_to_recover"] = first_true(greedy).astype(float)
        out["recovered"] = greedy.any(axis=1).astype(float)
        out["kept"] = greedy[:, -1].astype(float)
    return out


def median_criterion(q_before: np.ndarray, table: np.ndarray, start: int, target: int) -> dict:
    """The paper's criterion: the greedy walk on the median of the values over runs."""
    path, reached = greedy_path(np.median(q_before, axis=0), table, start, target)
    return {"reaches": reached, "moves": len(path) - 1 if reached else -1, "path": path}
