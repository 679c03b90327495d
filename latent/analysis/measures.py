"""Per-run measures of the change and episode protocols, as pure functions on ``runs x T`` arrays.

Definitions (the pipeline writes them into every ``metrics.json`` beside the numbers, see
:data:`DEFINITIONS`):

- *cumulative reward* at step t: goals reached in steps 1..t, per run (the paper's Figs 5-6 and
  Sutton & Barto's Figs 8.4-8.5 plot its mean over runs against time steps).
- *reward after the switch*: cumulative reward at the last step minus that at the switch step.
- *adapted* (changing mazes): a run adapted if, after the switch, it completed an episode that
  entered a cell opened at the switch: in the blocking maze that is reaching the goal through the
  new gap, in the shortcut maze taking the shortcut.
- *switched* (changing mazes): a run switched to the new route if at least half of its last 10
  episodes completed after the switch entered a cell opened at the switch (the book's "switched to
  the shortcut", p. 168: a policy change, not a lucky exploratory pass).
- *stranded* (changing mazes): a run is stranded if, when the maze changes, it stands on a cell
  that closes at the switch (the cell reached at step ``switch_step``: it starts step
  ``switch_step + 1`` inside the new wall).
- *steps per episode* (episode protocols, Fig 8.2): steps of episode i, over the runs that
  completed it.
- *episodes to plateau*: the first episode from which the mean steps per episode stays within 10%
  (either side) of its mean over the last 10 episodes (the book reads this off Fig 8.2 by eye).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from latent.analysis.stats import Statistic
from latent.run.results import padded_cumsum

DEFINITIONS = {
    "cumulative_reward": "goals reached in steps 1..t, mean over runs, 95% percentile bootstrap over runs",
    "reward_after_switch": "cumulative reward at the last step minus cumulative reward at the switch step",
    "adapted_fraction": "fraction of runs that, after the switch, completed an episode entering a cell opened at the switch",
    "switched_fraction": "fraction of runs in which at least half of the last 10 episodes completed after the switch entered a cell opened at the switch",
    "episodes_to_plateau": "first episode from which the mean steps per episode stays within 10% (either side) of its mean over the last 10 episodes; the interval bootstraps runs and recomputes it",
    "steps_per_episode": "steps of episode i, mean over the runs that completed it",
    "first_optimal_episode": "per run, the first episode (1-based) whose length equals the BFS shortest path; runs that never do are left out (see n)",
    "last10_steps_per_episode": "per run, mean steps over its last 10 completed episodes",
}


@dataclass(frozen=True)
class CurveRuns:
    """One curve's raw runs as padded ``runs x T`` matrices (-1 padding) plus real lengths."""

    label: str
    rewards: np.ndarray
    states: np.ndarray
    next_states: np.ndarray
    episodes: np.ndarray
    lengths: np.ndarray
    n_episodes: np.ndarray | None = None  # (runs,) completed episodes, as the kernel counted them
    updates: np.ndarray | None = None  # (runs,) Q-updates, real and planning
    reached_optimal: np.ndarray | None = None  # (runs,) bool: stopped by the until_optimal check
    q_final: np.ndarray | None = None  # (runs, S, 4) each run's Q table at its end (None with totals_only)

    @classmethod
    def of(cls, label: str, result) -> CurveRuns:
        """The runs of a :class:`latent.run.simulate.RunResult`."""
        return cls(
            label,
            result.rewards,
            result.states,
            result.next_states,
            result.episodes,
            result.lengths,
            result.n_episodes,
            result.updates,
            result.reached_optimal,
            result.q_final,
        )


def cumulative(c: CurveRuns) -> np.ndarray:
    """(runs, T) cumulative reward; a run that ended early carries its total on flat (its padding,
    -1 past ``lengths``, is masked by step, not by sign: a graph's negative reward counts)."""
    return padded_cumsum(c.rewards, c.lengths)


def completed_episode_lengths(c: CurveRuns, goal: int, max_episode_steps: int | None) -> np.ndarray:
    """(runs, E) steps of each completed episode; NaN where a run did not complete it.

    A run's last episode is completed only if it ended at the goal or at its cap (a run cut off
    by the step budget leaves its last episode unfinished).
    """
    n_runs = len(c.lengths)
    width = int(c.episodes.max()) + 1
    out = np.full((n_runs, width), np.nan)
    for r in range(n_runs):
        n = c.lengths[r]
        counts = np.bincount(c.episodes[r, :n], minlength=width).astype(np.float64)
        last = c.episodes[r, n - 1]
        finished = c.next_states[r, n - 1] == goal or (
            max_episode_steps is not None and counts[last] >= max_episode_steps
        )
        done = last + 1 if finished else last
        out[r, :done] = counts[:done]
    return out


def episodes_through_opened(c: CurveRuns, switch_step: int, opened: np.ndarray, goal: int) -> list[np.ndarray]:
    """Per run, for each episode completed at the goal after the switch (in order): did it enter an
    opened cell after the switch?"""
    out = []
    step = np.arange(1, c.rewards.shape[1] + 1)
    opened_cells = np.flatnonzero(opened)
    for r in range(len(c.lengths)):
        after = (step > switch_step) & (step <= c.lengths[r])
        ep = c.episodes[r]
        entered = after & np.isin(c.next_states[r], opened_cells) & (c.next_states[r] != c.states[r])
        finished = ep[after & (c.next_states[r] == goal)]
        out.append(np.isin(finished, ep[entered]))
    return out


def adapted(c: CurveRuns, switch_step: int, opened: np.ndarray, goal: int) -> np.ndarray:
    """(runs,) 1.0 where, after the switch, an episode that entered an opened cell ended at the goal."""
    return np.array([float(x.any()) for x in episodes_through_opened(c, switch_step, opened, goal)])


def switched(c: CurveRuns, switch_step: int, opened: np.ndarray, goal: int, last: int = 10) -> np.ndarray:
    """(runs,) 1.0 where at least half of the last ``last`` post-switch episodes used an opened cell."""
    return np.array(
        [float(x.size > 0 and x[-last:].mean() >= 0.5) for x in episodes_through_opened(c, switch_step, opened, goal)]
    )


def stranded(c: CurveRuns, switch_step: int, closed: np.ndarray) -> np.ndarray:
    """(runs,) bool: the run stands, when the maze changes (after step ``switch_step``), on a cell
    that closes then (``closed``, (S,) bool): the cell reached at step ``switch_step``, or the first
    state for ``switch_step = 0``. A run shorter than ``switch_step`` never sees the switch: False."""
    n = c.rewards.shape[0]
    if switch_step == 0:
        cell = c.states[:, 0]
        seen = c.lengths > 0
    else:
        width = c.next_states.shape[1]
        cell = c.next_states[:, switch_step - 1] if switch_step <= width else np.full(n, -1)
        seen = c.lengths >= switch_step
    closed_cells = np.asarray(closed, dtype=bool)
    return seen & (cell >= 0) & closed_cells[np.clip(cell, 0, len(closed_cells) - 1)]


def episodes_to_plateau(mean_steps: np.ndarray, tolerance: float = 0.1, last: int = 10) -> int:
    """First episode (1-based) from which ``mean_steps`` stays within ``tolerance`` of its final
    level (the mean of its last ``last`` episodes), on either side."""
    level = np.nanmean(mean_steps[-last:])
    outside = np.flatnonzero(np.abs(mean_steps - level) > tolerance * level)
    return int(outside[-1] + 2) if outside.size else 1


def _plateau_point(lengths: np.ndarray) -> np.ndarray:
    valid = ~np.isnan(lengths)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(valid, lengths, 0.0).sum(axis=0) / valid.sum(axis=0)
    return np.array(float(episodes_to_plateau(mean)))


def _plateau_resampled(weights: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    valid = ~np.isnan(lengths)
    with np.errstate(invalid="ignore", divide="ignore"):
        curves = (weights @ np.where(valid, lengths, 0.0)) / (weights @ valid.astype(np.float64))
    return np.array([episodes_to_plateau(c) for c in curves], dtype=np.float64)


# :func:`episodes_to_plateau` of the mean curve of a ``(runs, episodes)`` table of episode lengths;
# each bootstrap resample of runs gives its own mean curve and plateau episode.
PLATEAU = Statistic(point=_plateau_point, resampled=_plateau_resampled, count=lambda x: np.array(x.shape[0]))
