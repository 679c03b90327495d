"""Measures of the non-deterministic worlds (issue 9), as pure functions on arrays and a world.

- *limit*: the expected reward per step of the stochastic MDP's optimal policy (value iteration,
  :func:`latent.analysis.oracles.stochastic_value_iteration`) followed epsilon-greedily with the agents'
  own epsilon (:func:`latent.analysis.oracles.reward_rate`): what a perfect learner with the same
  exploration earns, so a curve reads as a fraction of what is possible.
- *value error*: per run, the max and the mean of |V(s) - V*(s)| over the cells reachable from the
  start (goal excluded), V = max_a Q(s, a) of the run's final Q table and V* of the slippery MDP
  of the phase the run ended in, with the run's gamma. The real test of "a better model": the
  reward curve mixes the model with exploration and luck, the value error does not.
"""

from __future__ import annotations

import numpy as np

from latent.analysis.oracles import epsilon_greedy_policy, reward_rate, stochastic_value_iteration
from latent.world.grid import bfs_distances
from latent.world.transitions import World


def reachable_cells(world: World, phase: int) -> np.ndarray:
    """(S,) bool: cells the agent can reach from the start in ``phase``, the goal excluded."""
    mask = bfs_distances(world.next_state[phase], world.maze.start) >= 0
    mask[world.maze.goal] = False
    return mask


def limit_reward_rate(world: World, gamma: float, epsilon: float, slip: float, phase: int = 0) -> float:
    """Reward per step of the epsilon-greedy policy on Q* of the slippery maze (see the module)."""
    q_star = stochastic_value_iteration(world, gamma, slip, phase)
    return reward_rate(world, epsilon_greedy_policy(q_star, epsilon), slip, phase)


def optimal_values(world: World, gamma: float, slip: float, phase: int) -> np.ndarray:
    """(S,) V* = max_a Q*(s, a) of the slippery maze of ``phase`` (value iteration)."""
    return stochastic_value_iteration(world, gamma, slip, phase).max(axis=1)


def value_errors(
    q_final: np.ndarray, world: World, gamma: float, slip: float, phase: int, v_star: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Per run (``q_final`` is runs x S x 4): (max, mean) |V - V*| over :func:`reachable_cells`.
    ``v_star``: :func:`optimal_values` of the same world, gamma, slip and phase when the caller
    already has it (it is computed here otherwise)."""
    if v_star is None:
        v_star = optimal_values(world, gamma, slip, phase)
    cells = reachable_cells(world, phase)
    err = np.abs(q_final.max(axis=2)[:, cells] - v_star[cells])
    return err.max(axis=1), err.mean(axis=1)
