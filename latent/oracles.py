"""Independent oracles: value iteration for Q* on a known deterministic maze.

Q*(s, a) = r(s, a) + gamma * max_b Q*(s', b), with r = 1 on entering the goal and no bootstrap from
it (the goal is terminal), iterated to a fixed point (Sutton & Barto 2018, section 4.4, page 83).
It uses only the transition table, never an agent.
"""

from __future__ import annotations

import numpy as np

from latent.world import World


def value_iteration(world: World, gamma: float, phase: int = 0, tol: float = 1e-12, max_iter: int = 100_000) -> np.ndarray:
    table = world.next_state[phase]
    goal = world.maze.goal
    terminal = table == goal
    reward = terminal.astype(np.float64)
    q = np.zeros(table.shape, dtype=np.float64)
    for _ in range(max_iter):
        v = q.max(axis=1)
        new = reward + np.where(terminal, 0.0, gamma * v[table])
        new[goal] = 0.0
        if np.max(np.abs(new - q)) < tol:
            return new
        q = new
    return q
