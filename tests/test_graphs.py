"""Graph worlds (latent/world/graphs.py): the parser's errors, random graphs' tables and shortest
paths against an independent BFS, the kernel against the plain-Python transcription on graphs,
the Gymnasium environments with every obs option, and the momennejad kind's pairing."""

from __future__ import annotations

from collections import deque

import gymnasium
import numpy as np
import pytest
import reference_agents
from gymnasium.utils.env_checker import check_env
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import latent  # noqa: F401  (registers the environments)
from latent.common.errors import ConfigError, MazeError
from latent.run.config import RunConfig
from latent.run.settings import setting
from latent.run.simulate import simulate, simulate_one
from latent.run.streams import run_streams
from latent.world.env_ids import GRAPH_REGISTERED, REGISTERED
from latent.world.graph_env import GraphEnv
from latent.world.graphs import builtin_graph_names, parse_graph
from latent.world.grid import bfs_distances
from latent.world.transitions import build_graph_world, world_of

GOOD = "state a\nstate b\nstate t reward 1 terminal\nedge a go b\nedge b go t\nstart a\n"


@pytest.mark.parametrize(
    "text, where, problem",
    [
        ("state a\nedge a go b\nstart a\n", "2:11", "edge to undefined state 'b'"),
        ("state a\nedge x go a\nstart a\n", "2:6", "edge from undefined state 'x'"),
        (
            "state a\nstate t terminal\nedge a go t 0.5\nedge a go a 0.4\nstart a\n",
            "3:13",
            "probabilities of action 'go' at state 'a' sum to 0.9, not 1",
        ),
        ("state a\nstate t terminal\nedge a go t\nedge a go a\nstart a\n", "4:8", "duplicate action label 'go'"),
        ("state a\nstate b\nstate t terminal\nedge a go t\nedge b go b\nstart a\n", "2:1", "state 'b' has no way"),
        ("state a\nstate t terminal\nedge a go t\nstart a\nswitch\nedge a jump t\n", "6:6", "unknown action 'jump'"),
        ("state a\nstate t terminal\nedge a go t\nstart a\nswitch\nreward z 1\n", "6:8", "unknown state 'z'"),
        ("state a\nstate a\n", "2:7", "declared twice"),
        ("state a\nstate t terminal\nedge a go t\n", "3:1", "no 'start' line"),
        ("state a\nstate t terminal\nedge a go t\nstart t\n", "4:7", "start at terminal state"),
        ("state a reward 1.5\n", "1:16", "not an integer"),
        ("state a\nfly a\n", "2:1", "unknown statement 'fly'"),
        ("state a\nstate t terminal\nedge t go a\n", "3:6", "terminal state 't' cannot have edges"),
        (
            "state a\nstate t terminal\nedge a go t\nstart a\nswitch\nedge a go a\n",
            "1:1",
            "no way to a terminal state after the switch",
        ),
        (
            "state a\nstate t terminal\n" + "".join(f"edge a l{i} t\n" for i in range(5)) + "start a\n",
            "7:8",
            "more than 4 actions",
        ),
    ],
)
def test_bad_graphs_name_file_line_column(text, where, problem):
    with pytest.raises(MazeError) as err:
        parse_graph(text, source="g.graph")
    message = str(err.value)
    assert message.startswith(f"g.graph:{where}: "), message
    assert problem in message and "\n" not in message


def test_the_cli_prints_one_line_and_exits_2(tmp_path, capsys):
    from latent.cli import main

    path = tmp_path / "bad.graph"
    path.write_text("state a\nedge a go b\nstart a\n")
    assert main(["show", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith(f"{path}:2:11: edge to undefined state 'b'") and "\n" not in err


@st.composite
def graphs(draw):
    """A random valid graph as text and as its own adjacency (the oracle): states 0..n-1, the last
    ones terminal; each non-terminal state has a first edge to a higher-numbered state (so a terminal
    is always reachable) and up to three more to any state."""
    n = draw(st.integers(3, 8))
    n_term = draw(st.integers(1, 2))
    adj: dict[int, list[int]] = {}
    lines = [
        f"state s{i}" + (f" reward {draw(st.integers(-5, 5))} terminal" if i >= n - n_term else "") for i in range(n)
    ]
    for i in range(n - n_term):
        targets = [draw(st.integers(i + 1, n - 1))] + draw(st.lists(st.integers(0, n - 1), max_size=3))
        adj[i] = targets
        lines += [f"edge s{i} a{j} s{t}" for j, t in enumerate(targets)]
    start = draw(st.integers(0, n - n_term - 1))
    lines.append(f"start s{start}")
    return "\n".join(lines) + "\n", n, n_term, adj, start


def _bfs(adj, n, start):
    dist = [-1] * n
    dist[start] = 0
    queue = deque([start])
    while queue:
        s = queue.popleft()
        for t in adj.get(s, []):
            if dist[t] < 0:
                dist[t] = dist[s] + 1
                queue.append(t)
    return dist


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(graphs())
def test_random_graphs_tables_and_shortest_paths_match_an_independent_bfs(g):
    text, n, n_term, adj, start = g
    graph = parse_graph(text)
    world = build_graph_world(graph)
    for s in range(n):
        targets = adj.get(s)
        for a in range(4):
            want = s if targets is None else targets[a % len(targets)]  # the slot rule; terminals stay put
            assert world.next_state[0, s, a] == want
    assert list(bfs_distances(world.next_state[0], start)) == _bfs(adj, n, start)
    assert world.terminal[0].sum() == n_term and world.start == start


def _transcribed(agent, world, values, steps, switch, seed):
    """The plain-Python agent of tests/reference_agents.py driven over the graph's tables, with the
    start rule of latent.world.graphs (episode e starts at the phase's start list, entry e mod n)."""
    act, plan, _ = run_streams(seed, 0)
    if agent.startswith("sr-") or agent == "mbv":
        learner = reference_agents.SuccessorReference() if agent != "mbv" else reference_agents.MBVReference()
        learner.reset_run(world.maze.n_states, 4, {"agent": agent, **values}, (act, plan))
    else:
        learner = reference_agents.BookAgent()
        learner.reset_run(world.maze.n_states, 4, {"agent": agent, "model": "last", **values}, (act, plan))
    episode, states = 0, []
    s = int(world.start_states(0)[0])
    for t in range(1, steps + 1):
        phase = 1 if (switch is not None and t > switch) else 0
        a = learner.act(s)
        s2 = int(world.next_state[phase, s, a])
        terminal = bool(world.terminal[phase, s2])
        learner.learn(s, a, float(world.reward[phase, s2]), s2, terminal)
        states.append(s)
        if terminal:
            episode += 1
            nxt = 1 if (switch is not None and t >= switch) else 0
            starts = world.start_states(nxt)
            s = int(starts[episode % len(starts)])
        else:
            s = s2
    return states, learner.q_values()


@pytest.mark.parametrize(
    "agent, values",
    [
        ("q-learning", {"alpha": 0.5, "gamma": 0.9, "epsilon": 0.2}),
        ("dyna-q", {"alpha": 0.5, "gamma": 0.9, "epsilon": 0.2, "planning_steps": 5}),
        ("prioritized-sweeping", {"alpha": 0.5, "gamma": 0.9, "epsilon": 0.2, "planning_steps": 5, "theta": 1e-4}),
        ("sr-td", {"alpha": 0.5, "alpha_w": 0.5, "gamma": 0.9, "epsilon": 0.2}),
        ("sr-dyna", {"alpha": 0.5, "alpha_w": 0.5, "gamma": 0.9, "epsilon": 0.2, "planning_steps": 3}),
        ("sr-mb", {"alpha_w": 0.5, "gamma": 0.9, "epsilon": 0.2}),
        ("mbv", {"gamma": 0.9, "epsilon": 0.2}),
    ],
)
@pytest.mark.parametrize("graph", ["momennejad-transition", "momennejad-reward"])
def test_kernel_equals_the_transcription_on_graphs(agent, values, graph):
    config = RunConfig.build(graph, agent, values, {"steps": 60, "switch_step": 40, "runs": 1, "seed": 3})
    fast = simulate_one(config)
    if agent.startswith("sr-"):
        book = values
    elif agent == "mbv":
        book = {
            "sweep_tolerance": setting("sweep_tolerance").default,
            "max_sweeps": setting("max_sweeps").default,
            **values,
        }
    else:
        book = {
            "planning_steps": 0,
            "kappa": 0.0,
            "theta": 0.0,
            "planning_sample": "pairs",
            "model_decay": 1.0,
            **values,
        }
    states, q = _transcribed(agent, world_of(graph), book, 60, 40, 3)
    assert fast.states.tolist() == states
    assert np.array_equal(fast.q_final, q)


def test_learning_config_is_the_first_phase_of_every_condition():
    """The momennejad kind reads the end-of-learning values from a config that stops at the switch:
    step for step the first phase of the full runs (the Q snapshot at the switch)."""
    values = {"alpha": 0.5, "gamma": 0.9, "epsilon": 0.1, "planning_steps": 10}
    learn = simulate(RunConfig.build("momennejad-control", "dyna-q", values, {"steps": 80, "runs": 3, "seed": 7}))
    for graph in ("momennejad-reward", "momennejad-transition"):
        full = RunConfig.build(graph, "dyna-q", values, {"steps": 120, "switch_step": 80, "runs": 3, "seed": 7})
        for r in range(3):
            one = simulate_one(full, r, snapshot_every=80)
            assert np.array_equal(one.snapshots[1], learn.q_final[r])
            assert one.states[80] in (2, 3)  # the first relearning trial starts at a middle state


@pytest.mark.parametrize("env_id", sorted(GRAPH_REGISTERED))
@pytest.mark.parametrize("obs", ["index", "onehot"])
def test_graph_envs_pass_check_env(env_id, obs):
    env = gymnasium.make(env_id, obs=obs)
    check_env(env.unwrapped, skip_render_check=True)
    o, info = env.reset(seed=0)
    assert env.observation_space.contains(o) and info["state"] == "1"


@pytest.mark.parametrize("env_id", sorted(REGISTERED))
@pytest.mark.parametrize("obs", ["onehot", "coords", "window"])
def test_every_maze_env_takes_every_obs(env_id, obs):
    env = gymnasium.make(env_id, obs=obs).unwrapped
    check_env(env, skip_render_check=True)
    o, info = env.reset(seed=0)
    s = env._s
    if obs == "onehot":
        assert int(np.argmax(o)) == s and o.sum() == 1
    elif obs == "coords":
        assert tuple(o) == (info["row"], info["col"])
    else:
        maze = env.maze
        assert o.shape == (3, 3) and o[1, 1] == 0
        r, c = info["row"], info["col"]
        up = (
            1
            if r == 0 or maze.walls[0][(r - 1) * maze.cols + c]
            else (2 if (r - 1) * maze.cols + c == maze.goal else 0)
        )
        assert o[0, 1] == up


def test_obs_options_refused_with_one_line():
    with pytest.raises(ConfigError, match="obs: 'pixels' must be one of index, onehot, coords, window"):
        gymnasium.make("latent/Blocking-v0", obs="pixels")
    with pytest.raises(ConfigError, match="coords and window are for mazes"):
        GraphEnv("momennejad-reward", obs="coords")


def test_graph_env_replays_the_kernels_trajectory():
    """The env's dynamics are the kernel's: the kernel's actions replayed in the env give its states."""
    config = RunConfig.build(
        "momennejad-transition", "q-learning", {"epsilon": 0.3}, {"steps": 50, "switch_step": 30, "runs": 1}
    )
    run = simulate_one(config)
    env = GraphEnv("momennejad-transition", switch_step=30)
    s, _ = env.reset(seed=0)
    for t in range(50):
        assert s == run.states[t]
        s2, r, terminated, _, _ = env.step(int(run.actions[t]))
        assert s2 == run.next_states[t] and r == run.rewards[t]
        s = env.reset()[0] if terminated else s2


def test_stochastic_graphs_run_in_the_env_and_are_refused_by_the_kernel(tmp_path):
    path = tmp_path / "coin.graph"
    path.write_text(
        "state a\nstate h reward 1 terminal\nstate t terminal\nedge a flip h 0.25\nedge a flip t 0.75\nstart a\n"
    )
    env = GraphEnv(str(path))
    env.reset(seed=1)
    heads = 0
    for _ in range(400):
        _, r, _, _, _ = env.step(0)
        heads += r
        env.reset()
    assert 60 < heads < 140  # 100 expected; 5 standard deviations is about 43
    with pytest.raises(ConfigError, match="stochastic actions"):
        simulate(RunConfig.build(str(path), "q-learning", {}, {"steps": 10, "runs": 1}))


def test_builtin_graphs_and_kind_claim_targets():
    from pipeline.claims import metric_paths
    from pipeline.estimates import Estimates
    from pipeline.kinds import momennejad
    from pipeline.runs import CurveRuns

    assert {"momennejad-control", "momennejad-reward", "momennejad-transition"} <= set(builtin_graph_names())
    raw = {
        "kind": "momennejad",
        "learning_trials": 4,
        "relearning_trials": 2,
        "runs": 4,
        "seed": 1,
        "agents": {"Q": {"agent": "q-learning"}, "D": {"agent": "dyna-q", "planning_steps": 5}},
    }
    exp = momennejad.parse("m", raw, "params.yaml: experiments.m")
    assert exp.switch_step == 8 and {c.config.steps for c in exp.curves} == {8, 10}
    runs = {c.label: CurveRuns.of(c.label, simulate(c.config)) for c in exp.curves}
    _, metrics = momennejad.aggregate(exp, runs, Estimates(200, 0, "m"))
    assert set(momennejad.claim_targets(exp).metrics) <= set(metric_paths(metrics["agents"]["Q"]))
    assert metrics["agents"]["Q"]["reward_minus_control"]["mean"] == 0.0  # model-free: state 1 never revisited
    from pipeline.claims import load_claims

    section = momennejad.report(
        {"m": metrics}, type("Context", (), {"claims": {"m": load_claims()["momennejad-2017"]}})
    )
    assert "| Q |" in section["m"] and "**Claim**" in section["m"]
    with pytest.raises(ConfigError, match="learning_trials: 3 must be an even integer"):
        momennejad.parse("m", {**raw, "learning_trials": 3}, "params.yaml: experiments.m")


def test_cumulative_reward_counts_a_graphs_negative_rewards(tmp_path):
    """Runs are padded with -1 past their ends; the cumulative curves mask the padding by step, so
    a graph's reward of -1 is summed (before, it was dropped with the padding). Oracle: the plain
    sum of each run's own rewards, worked step by step."""
    from latent.analysis.measures import CurveRuns, cumulative

    path = tmp_path / "cost.graph"
    path.write_text("state a\nstate b reward -1\nstate c reward 1 terminal\nedge a go b\nedge b go c\nstart a\n")
    config = RunConfig.build(str(path), "q-learning", {}, {"steps": 7, "runs": 2})
    result = simulate(config)
    rewards = result.rewards[0]
    assert list(rewards[:4]) == [-1, 1, -1, 1]  # a -> b costs 1, b -> c pays 1, again
    by_hand = np.cumsum(rewards[: result.lengths[0]].astype(float))
    assert np.array_equal(result.cumulative_reward()[0, : result.lengths[0]], by_hand)
    assert np.array_equal(cumulative(CurveRuns.of("q", result))[0, : result.lengths[0]], by_hand)
    padded = result.rewards.copy()
    padded[0, 5:] = -1  # as if run 0 had ended after 5 steps: its total carries on flat
    short = result.__class__(**{**vars(result), "rewards": padded, "lengths": np.array([5, 7])})
    assert list(short.cumulative_reward()[0]) == list(np.cumsum(rewards[:5].astype(float))) + [by_hand[4]] * 2
