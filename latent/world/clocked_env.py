"""What :class:`latent.world.env.MazeEnv` and :class:`latent.world.graph_env.GraphEnv` share:
:class:`ClockedEnv`, the world's clock and the Gymnasium bookkeeping of ``reset`` and ``step``.

The clock (the kernel's, :mod:`latent.run.loop`): the world changes after ``switch_step`` *global*
steps counted across episodes; ``reward_from_episode`` (1-based) counts episodes since the world
began. ``reset()`` starts a new episode and keeps the clock (an episode abandoned mid-way still
takes a new episode index); ``reset(seed=...)``, ``reset(options={"restart": True})`` and the first
``reset`` after construction restart it: step 0, episode 0, phase 0. ``step`` checks the action
(an integer in 0..3, or a 0-d integer array as ``action_space.contains`` accepts), advances the
clock, slips (with probability ``slip``, from ``np_random``, the move goes in a uniformly random
other direction: the kernel's two draws, in its order), moves (one lookup in the deterministic
table, or, in a world without one, :meth:`ClockedEnv._move`), pays the reward of entering the next
state only from the ``reward_from_episode``-th episode on, ends the episode on entering a terminal
state (the tables of :meth:`ClockedEnv._set_tables`) and truncates (``truncated=True``) after ``max_episode_steps`` steps of
an episode unless the move terminated it. Stepping after the episode ended raises
``gymnasium.error.ResetNeeded``.

A subclass calls :meth:`ClockedEnv._init_clock` at the start of its constructor and
:meth:`ClockedEnv._set_tables` once ``obs`` is set; sets ``_slip`` (0 by default) and the state
``_s``; and defines ``_start_state``, ``_observe``, ``_info``, ``_render_ansi`` (and ``_render_rgb``
if it offers ``"rgb_array"``) and, for a world without a deterministic table, ``_move``.
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium.error import ResetNeeded

from latent.common.errors import ConfigError
from latent.run.settings import setting


class ClockedEnv(gymnasium.Env):
    """The clock, ``reset``, ``step``'s checks and bookkeeping, and ``render``'s dispatch (module docstring)."""

    def _init_clock(
        self,
        switch_step: int | None,
        reward_from_episode: int | None,
        max_episode_steps: int | None,
        render_mode: str | None,
    ) -> tuple[int | None, int | None, int | None]:
        """Check the clock's settings (the run schema's env settings, :mod:`latent.run.settings`: one
        conversion and range check each) and ``render_mode``; start the clock. Returns the parsed
        (switch_step, reward_from_episode, max_episode_steps)."""
        switch_step = setting("switch_step").parse(switch_step)
        reward_from_episode = setting("reward_from_episode").parse(reward_from_episode)
        max_episode_steps = setting("max_episode_steps").parse(max_episode_steps)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode: {render_mode!r} must be one of {', '.join(self.metadata['render_modes'])}")
        self.render_mode = render_mode
        self._switch = switch_step or 0
        self._reward_from = None if reward_from_episode is None else reward_from_episode - 1  # 0-based
        self._cap = max_episode_steps or 0
        self._t = 0
        self._episode = 0
        self._in_episode = 0
        self._done = True
        self._restarted = False
        self._slip = 0.0
        return switch_step, reward_from_episode, max_episode_steps

    def _set_tables(self, next_state: list | None, reward: list, terminal: list) -> None:
        """The world's tables as nested lists, one Python lookup a step: ``next_state[phase][s][move]``
        (None where a move may have several outcomes: :meth:`_move` draws them), ``reward[phase][s]``
        paid and ``terminal[phase][s]`` on entering ``s``."""
        self._next = next_state
        # (terminated, reward) of entering s, in an episode that pays and in one that does not
        self._paid = [list(zip(t, r)) for t, r in zip(terminal, reward)]
        self._unpaid = [[(t, 0.0) for t in row] for row in terminal]
        self._entering = self._unpaid
        self._index = self.obs == "index"  # the observation is the state: no call

    # -- the clock -------------------------------------------------------------------------
    @property
    def global_step(self) -> int:
        """Steps taken since the world was (re)started."""
        return self._t

    @property
    def episode(self) -> int:
        """0-based index of the current episode."""
        return self._episode

    @property
    def phase(self) -> int:
        """0 before the switch, 1 once ``switch_step`` global steps have been taken."""
        return 1 if (self._switch > 0 and self._t >= self._switch) else 0

    def _status(self) -> str:
        """The clock's line under an ``"ansi"`` drawing."""
        return f"  step {self._t}, episode {self._episode}, phase {self.phase}"

    # -- what a subclass defines -------------------------------------------------------------
    def _start_state(self) -> int:
        """The state the episode just begun starts in (the clock already counts it)."""
        raise NotImplementedError

    def _move(self, phase: int, move: int) -> int:
        """The next state of ``move`` from the current state in ``phase`` (the phase the move faces),
        in a world without a deterministic table ``_next``."""
        raise NotImplementedError

    def _observe(self, s: int):
        raise NotImplementedError

    def _info(self) -> dict[str, Any]:
        raise NotImplementedError

    # -- Gymnasium ---------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = options or {}
        unknown = set(options) - {"restart"}
        if unknown:
            raise ConfigError(
                f"reset options: unknown key(s) {', '.join(sorted(map(str, unknown)))} (expected 'restart')"
            )
        if seed is not None or options.get("restart") or not self._restarted:
            self._t = 0
            self._episode = 0
            self._restarted = True
        elif self._in_episode > 0:
            self._episode += 1
        self._in_episode = 0
        paid = self._reward_from is not None and self._episode >= self._reward_from
        self._entering = self._paid if paid else self._unpaid
        self._s = self._start_state()
        self._done = False
        return self._observe(self._s), self._info()

    def step(self, action) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._done:
            raise ResetNeeded("the episode has ended (or never began): call reset() before step()")
        if type(action) is not int:
            if isinstance(action, np.ndarray) and action.shape == () and np.issubdtype(action.dtype, np.integer):
                action = action[()]  # a 0-d integer array, as action_space.contains accepts
            if isinstance(action, (bool, np.bool_)) or not isinstance(action, (int, np.integer)):
                raise ValueError(f"action {action!r} is not an integer in 0..3")
            action = int(action)
        if not 0 <= action < 4:
            raise ValueError(f"action {action} is outside 0..3")
        self._t += 1
        phase = 1 if (self._switch > 0 and self._t > self._switch) else 0
        move = action
        if self._slip > 0.0:
            rng = self.np_random
            if rng.random() < self._slip:  # the kernel's slip draws, in its order
                other = int(rng.random() * 3.0)
                move = other if other < action else other + 1
        table = self._next
        s2 = table[phase][self._s][move] if table is not None else self._move(phase, move)
        terminated, reward = self._entering[phase][s2]
        self._in_episode += 1
        truncated = (not terminated) and self._cap > 0 and self._in_episode >= self._cap
        self._s = s2
        self._done = terminated or truncated
        return (s2 if self._index else self._observe(s2)), reward, terminated, truncated, self._info()

    def render(self):
        if self.render_mode == "ansi":
            return self._render_ansi()
        if self.render_mode == "rgb_array":
            return self._render_rgb()
        return None
