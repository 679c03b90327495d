"""A graph world (:mod:`latent.world.graphs`) as a Gymnasium environment: :class:`GraphEnv`.

The dynamics are the compiled loop's (:mod:`latent.run.loop`) on the graph's tables: four action
slots (a state's labelled actions in order, repeated when it has fewer than four); entering a state
pays its reward (of the phase in force); entering a terminal state ends the episode
(``terminated=True``). An action with several outcomes draws one from ``np_random`` (one uniform
``u``, the first outcome whose running sum of probabilities exceeds ``u``). The clock is
:class:`latent.world.env.MazeEnv`'s, one code for both (:class:`latent.world.clocked_env.ClockedEnv`):
the graph changes after ``switch_step`` *global* steps,
``reset()`` keeps the clock, ``reset(seed=...)`` or ``options={"restart": True}`` restarts it, and
episode e starts at the start list of the phase in force, entry e mod n.

Observations (``obs``): ``"index"`` (default, ``Discrete(S)``) or ``"onehot"``
(:mod:`latent.world.observations`). ``info``: ``state`` (the state's name), ``episode``, ``step``,
``phase``. Options: ``graph`` (a built-in graph name, ``latent mazes``, or a ``.graph`` path),
``switch_step``, ``reward_from_episode``, ``max_episode_steps``, ``obs``, ``render_mode``
(``"ansi"``: the graph's text drawing with the agent's state marked ``@``).
Registered ids: ``latent/MomennejadReward-v0``, ``latent/MomennejadTransition-v0``,
``latent/MomennejadControl-v0`` (:data:`latent.world.env_ids.REGISTERED`).
"""

from __future__ import annotations

from typing import Any

from gymnasium import spaces

from latent.world.clocked_env import ClockedEnv
from latent.world.graphs import Graph, load_graph
from latent.world.observations import check_obs, obs_space, observe


class GraphEnv(ClockedEnv):
    """A ``latent`` graph world as a Gymnasium environment (module docstring)."""

    metadata = {"render_modes": ["ansi"], "render_fps": 4}

    def __init__(
        self,
        graph: str | Graph = "momennejad-reward",
        *,
        switch_step: int | None = None,
        reward_from_episode: int | None = 1,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        obs: str = "index",
    ) -> None:
        self._init_clock(switch_step, reward_from_episode, max_episode_steps, render_mode)
        self.graph: Graph = graph if isinstance(graph, Graph) else load_graph(graph)
        self.maze = self.graph  # the name the Python runner reads n_states from
        self.obs = check_obs(obs, grid=False)
        self.action_space = spaces.Discrete(4)
        self.observation_space = obs_space(self.obs, self.graph.n_states)
        self._outcomes = self.graph.outcomes
        deterministic = all(len(outs) == 1 for phase in self._outcomes for state in phase for outs in state)
        table = [[[outs[0][0] for outs in state] for state in phase] for phase in self._outcomes]
        self._set_tables(table if deterministic else None, self.graph.reward.tolist(), self.graph.terminal.tolist())
        self._starts = [list(map(int, s)) for s in self.graph.starts]
        self._s = self._starts[0][0]

    def _info(self) -> dict[str, Any]:
        return {"state": self.graph.states[self._s], "episode": self._episode, "step": self._t, "phase": self.phase}

    def _observe(self, s: int):
        return observe(self.obs, s, self.graph.n_states)

    def _start_state(self) -> int:
        starts = self._starts[self.phase]
        return starts[self._episode % len(starts)]

    def _move(self, phase: int, move: int) -> int:
        """One draw ``u`` from ``np_random`` when the action has several outcomes (module docstring)."""
        outs = self._outcomes[phase][self._s][move]
        s2 = outs[0][0]
        if len(outs) > 1:
            u, acc = self.np_random.random(), 0.0
            s2 = outs[-1][0]
            for target, p in outs:
                acc += p
                if u < acc:
                    s2 = target
                    break
        return s2

    def _render_ansi(self) -> str:
        lines = self.graph.lines(self.phase)
        mark = [("@ " if s == self._s else "  ") + line for s, line in enumerate(lines)]
        return "\n".join([*mark, self._status()]) + "\n"
