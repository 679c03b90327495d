"""Totals-only runs (``totals_only``, the protocol of the updates-until-optimal kind) against full
runs: the loop then keeps no per-step arrays (:func:`latent.run.compiled.run_compiled`'s
``keep_steps``), and every total must still be the full run's; and the BFS shortest path that sets
the ``until_optimal`` limit, computed once per world and phase, against a plain breadth-first search."""

from __future__ import annotations

from collections import deque
from dataclasses import replace

from conftest import maze_texts
from hypothesis import given, settings
from hypothesis import strategies as st

from latent.agents.params import AgentParams
from latent.run.simulate import RunConfig, simulate
from latent.world.mazes import parse_maze
from latent.world.transitions import build_world


def plain_bfs(table, start: int, goal: int) -> int:
    """Fewest moves from start to goal under ``table`` (-1: unreachable), a textbook queue."""
    dist = {start: 0}
    todo = deque([start])
    while todo:
        s = todo.popleft()
        if s == goal:
            return dist[s]
        for a in range(4):
            s2 = int(table[s, a])
            if s2 not in dist:
                dist[s2] = dist[s] + 1
                todo.append(s2)
    return -1


@settings(max_examples=25)
@given(text=maze_texts(), order=st.permutations([0, 1, 0, 1]))
def test_shortest_path_length_of_each_phase_is_a_plain_bfs_whatever_the_order_asked(text, order):
    world = build_world(parse_maze(text))
    for phase in order:
        expected = plain_bfs(world.next_state[phase], world.maze.start, int(world.maze.goal))
        assert world.shortest_path_length(phase) == expected


@settings(max_examples=12)
@given(
    text=maze_texts(max_side=5),
    seed=st.integers(0, 2**32 - 1),
    agent=st.sampled_from(["q-learning", "dyna-q", "prioritized-sweeping"]),
    switch=st.one_of(st.none(), st.integers(1, 399)),
    episodes=st.booleans(),
)
def test_a_totals_only_run_has_the_full_runs_totals(tmp_path_factory, text, seed, agent, switch, episodes):
    path = tmp_path_factory.mktemp("m") / "m.txt"
    path.write_text(text)
    values = {"alpha": 0.5, "gamma": 0.95, "epsilon": 0.1}
    if agent != "q-learning":
        values["planning_steps"] = 3
    if agent == "prioritized-sweeping":
        values["theta"] = 1e-4
    protocol = {"episodes": 40, "max_steps": 400} if episodes else {"steps": 400}
    full = RunConfig(
        maze=str(path),
        agent=agent,
        params=AgentParams.from_mapping(agent, values),
        switch_step=switch,
        until_optimal=0.2,
        seed=seed,
        runs=3,
        **protocol,
    )
    a = simulate(full, workers=1)
    b = simulate(replace(full, totals_only=True), workers=1)
    assert b.states.shape == (3, 0)
    for name in ("lengths", "n_episodes", "updates", "reached_optimal"):
        assert getattr(a, name).tolist() == getattr(b, name).tolist(), name
