"""Every maze of ``latent`` as a Gymnasium environment: :class:`MazeEnv`.

The dynamics are exactly :mod:`latent.world.transitions`'s (and so the kernel's, :mod:`latent.agents.kernel`): four
actions in the project's order (0 up, 1 down, 2 left, 3 right); a move into a wall, a closed
one-way door or off the grid leaves the agent in place; reward 1 on entering the goal, else 0; the
goal terminates the episode (``terminated=True``) and the next episode starts at the start. A step
is one lookup in the world's transition table ``next_state[phase, s, move]``.

Observations are, by default, the cell index ``s = row * cols + col`` (``Discrete(S)``, walls
included, so the index is the project's everywhere); the ``obs`` option below offers others. ``info`` after ``reset`` and ``step`` holds ``row``, ``col``
(of the observation), ``episode`` (0-based index of the episode the observation belongs to),
``step`` (global steps taken since the world was restarted) and ``phase`` (0 before the switch, 1
after: the maze as it stands now, the one the next move faces).

Options (constructor keywords, also ``gymnasium.make`` keywords):

- ``maze``: a built-in name (``latent mazes``) or a map file path (:func:`latent.world.mazes.load_maze`).
- ``switch_step``: the maze changes after exactly this many *global* steps (see below); ``None``
  never.
- ``slip``: probability that a move goes in a uniformly random *other* direction (drawn from the
  environment's ``np_random`` exactly as the kernel draws from its slip stream).
- ``reward_from_episode``: 1-based; entering the goal pays 1 from that episode on and 0 before
  (the latent-learning protocol's groups: 1 = always, e.g. 11 = from the eleventh trial, ``None``
  = never). The goal ends every episode whether it pays or not.
- ``obs``: what an observation is: ``"index"`` (default, the cell index), ``"onehot"``, ``"coords"``
  (``(row, col)``) or ``"window"`` (the 3 x 3 cells around the agent); the spaces are
  :mod:`latent.world.observations`'s.
- ``max_episode_steps``: truncation (``truncated=True``) after this many steps of an episode, as
  the kernel's cap on a trial. (``gymnasium.make(..., max_episode_steps=N)`` instead wraps the env
  in Gymnasium's ``TimeLimit``, which truncates at the same step.)

**The world's clock, which is not what Gymnasium users assume.** As in the kernel, the maze
changes after ``switch_step`` global steps counted *across episodes*, wherever the agent is then
(mid-episode if need be), and ``reward_from_episode`` counts episodes since the world began. So:

- ``reset()`` (no seed, no options) starts a new episode at the start cell and *keeps* the clock:
  the step count, the episode count and the phase carry on.
- ``reset(seed=...)`` or ``reset(options={"restart": True})`` restarts the world: step 0,
  episode 0, phase 0 (a seed also reseeds ``np_random``, the slip stream, as Gymnasium does).
  The first ``reset`` after construction is always a restart.

A ``reset()`` that abandons an episode mid-way (no goal, no truncation) still starts a new
episode index, as a cap would. Stepping after ``terminated`` or ``truncated`` without a ``reset``
raises ``gymnasium.error.ResetNeeded``.

Registered ids (importing :mod:`latent` registers them; defaults are the experiments' settings
in ``params.yaml``): ``latent/DynaMaze-v0`` (Sutton & Barto Fig 8.2), ``latent/Blocking-v0``
(switch after 1000 steps, Fig 8.4), ``latent/Shortcut-v0`` (switch after 3000, Fig 8.5),
``latent/TMaze-v0`` (trials capped at 2000 steps) and ``latent/TolmanHonzik-v0`` (capped at
10000); every option above can be overridden as a ``gymnasium.make`` keyword.

Render modes: ``"ansi"`` (``latent show``'s drawing of the current phase with the agent as ``@``)
and ``"rgb_array"`` (an ``(rows * 16, cols * 16, 3)`` uint8 image, numpy only: walls dark grey,
free cells white, one-way doors light blue, start green, goal gold, the agent a red square).
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from latent.run.settings import setting
from latent.world.clocked_env import ClockedEnv
from latent.world.env_ids import REGISTERED  # noqa: F401  (the registered ids, re-exported)
from latent.world.mazes import Maze, load_maze
from latent.world.observations import check_obs, obs_space, observe
from latent.world.transitions import World, build_world

CELL_PIXELS = 16
_COLOURS = {
    "wall": (64, 64, 64),
    "free": (255, 255, 255),
    "door": (190, 215, 240),
    "start": (120, 200, 120),
    "goal": (240, 200, 60),
    "agent": (210, 40, 40),
}


class MazeEnv(ClockedEnv):
    """A ``latent`` maze as a Gymnasium environment (see the module docstring for the contract)."""

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 8}

    def __init__(
        self,
        maze: str | Maze = "dyna-maze",
        *,
        switch_step: int | None = None,
        slip: float = 0.0,
        reward_from_episode: int | None = 1,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        obs: str = "index",
    ) -> None:
        switch_step, reward_from_episode, max_episode_steps = self._init_clock(
            switch_step, reward_from_episode, max_episode_steps, render_mode
        )
        slip = setting("slip").parse(slip)
        self.maze: Maze = maze if isinstance(maze, Maze) else load_maze(maze)
        self.world: World = build_world(self.maze)
        self.switch_step = None if switch_step is None else int(switch_step)
        self.slip = float(slip)
        self.reward_from_episode = reward_from_episode
        self.max_episode_steps = max_episode_steps
        self.action_space = spaces.Discrete(4)
        self.obs = check_obs(obs, grid=True)
        self.observation_space = obs_space(self.obs, self.maze.n_states, self.maze.rows, self.maze.cols)
        # 1 on entering the goal, which ends the episode
        self._set_tables(self.world.next_state.tolist(), self.world.reward.tolist(), self.world.terminal.tolist())
        self._slip = self.slip
        self._goal = int(self.maze.goal)
        self._start = int(self.maze.start)
        self._s = self._start

    def _info(self) -> dict[str, int]:
        r, c = divmod(self._s, self.maze.cols)
        return {"row": r, "col": c, "episode": self._episode, "step": self._t, "phase": self.phase}

    def _start_state(self) -> int:
        return self._start

    def _observe(self, s: int):
        """The observation of ``s`` under the ``obs`` option (:mod:`latent.world.observations`)."""
        if self.obs == "index":
            return s
        m = self.maze
        return observe(self.obs, s, m.n_states, cols=m.cols, rows=m.rows, walls=m.walls[self.phase], goal=self._goal)

    # -- rendering -------------------------------------------------------------------------
    def _render_ansi(self) -> str:
        lines = self.maze.lines(self.phase)
        ar, ac = divmod(self._s, self.maze.cols)
        out = []
        for r, line in enumerate(lines):
            row = "".join("@" if (r, c) == (ar, ac) else ch for c, ch in enumerate(line))
            out.append("  " + " ".join(row))
        out.append(self._status())
        return "\n".join(out) + "\n"

    def _render_rgb(self) -> np.ndarray:
        maze, phase = self.maze, self.phase
        cells = np.empty((maze.rows, maze.cols, 3), dtype=np.uint8)
        cells[:] = _COLOURS["free"]
        grid = lambda mask: mask.reshape(maze.rows, maze.cols)  # noqa: E731
        cells[grid(maze.doors >= 0)] = _COLOURS["door"]
        cells[grid(maze.walls[phase])] = _COLOURS["wall"]
        for s, colour in ((maze.start, "start"), (maze.goal, "goal")):
            cells[divmod(int(s), maze.cols)] = _COLOURS[colour]
        image = np.repeat(np.repeat(cells, CELL_PIXELS, axis=0), CELL_PIXELS, axis=1)
        r, c = divmod(self._s, maze.cols)
        m = CELL_PIXELS // 4
        image[r * CELL_PIXELS + m : (r + 1) * CELL_PIXELS - m, c * CELL_PIXELS + m : (c + 1) * CELL_PIXELS - m] = (
            _COLOURS["agent"]
        )
        return image
