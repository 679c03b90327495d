"""Phased tasks (latent.tasks, kind phased): Russek et al. (2017)'s maps against hand-counted routes,
the phase runner against a value-iteration oracle and hand-provable outcomes, the measures on
hand-worked walks, and the bad inputs the issue names (one line naming the key)."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from latent.analysis.revaluation import first_true, greedy_walk, median_criterion
from latent.common.errors import ConfigError
from latent.world.grid import bfs_distances
from latent.world.transitions import world_of
from pipeline.estimates import Estimates
from pipeline.experiments import load_params
from pipeline.kinds import phased

PARAMS = load_params(Path(__file__).parents[1] / "params.yaml")["experiments"]
DATA = Path(__file__).parent / "data"


def _exp(name: str, runs: int | None = None, agents: tuple[str, ...] | None = None, groups: bool = True, **changes):
    raw = copy.deepcopy(PARAMS[name])
    if not groups:
        raw.pop("groups", None)
    if runs is not None:
        raw["runs"] = runs
    if agents is not None:
        raw["agents"] = {k: v for k, v in raw["agents"].items() if k in agents}
    raw.update(changes)
    return phased.parse(name, raw, f"experiments.{name}")


def _cell(maze, r, c):
    return r * maze.cols + c


def test_russek_maps_match_hand_counted_routes():
    """Hand-counted from the authors' free-cell lists: detour direct route 9 moves, 13 around the
    barrier (the upper detour); maze S -> R1 19 moves, S -> R2 20 moves (R2's 20 * 0.9^20 beats
    R1's 10 * 0.9^19: the policy-revaluation task's premise)."""
    detour = world_of("russek-detour")
    m = detour.maze
    start, goal = m.start, m.goal
    assert bfs_distances(detour.next_state[0], start)[goal] == 9
    assert bfs_distances(detour.next_state[1], start)[goal] == 13
    maze = world_of("russek-maze")
    d = bfs_distances(maze.next_state[0], maze.maze.start)
    assert d[maze.maze.goal] == 19
    assert d[_cell(maze.maze, 8, 9)] == 20
    assert 20 * 0.9**20 > 10 * 0.9**19


def test_greedy_walk_hand_worked():
    """A 1 x 4 corridor 0-1-2-3 (3 the target), actions up, down, left, right."""
    table = np.array([[0, 0, 0, 1], [1, 1, 0, 2], [2, 2, 1, 3], [3, 3, 2, 3]])
    q = np.zeros((4, 4))
    assert greedy_walk(q, table, 0, 3) == -1  # all equal: up, stays put, a loop
    q[:, 3] = 1.0
    assert greedy_walk(q, table, 0, 3) == 3
    q[1] = [0, 0, 2, 1]  # left at cell 1: back to 0, then right again: a loop
    assert greedy_walk(q, table, 0, 3) == -1
    runs = np.zeros((3, 4, 4))
    runs[:, :, 3] = 1.0
    runs[0, 1] = [0, 0, 2, 1]  # one run of three loops: the median still walks right
    assert median_criterion(runs, table, 0, 3)["moves"] == 3
    assert first_true(np.array([[False, True, True], [False, False, False]])).tolist() == [1, 3]


def test_compiled_greedy_walk_equals_the_python_walk():
    """latent.tasks.walk.greedy_moves (the phased runs' walk) against revaluation.greedy_walk on
    random tables (with exits: rows that stay put) and values drawn from {0, 1, 2} (many ties, so the
    first-maximum rule is exercised), a NaN now and then."""
    from latent.tasks.walk import greedy_moves

    rng = np.random.default_rng(20261222)
    reached = 0
    for _ in range(400):
        n = int(rng.integers(2, 12))
        table = rng.integers(0, n, size=(n, 4)).astype(np.int32)
        for s in rng.choice(n, size=int(rng.integers(0, 3)), replace=True):
            table[s] = s
        q = rng.integers(0, 3, size=(n, 4)).astype(np.float64)
        if rng.random() < 0.1:
            q[rng.integers(n), rng.integers(4)] = np.nan
        start, target = (int(x) for x in rng.integers(0, n, size=2))
        want = greedy_walk(q, table, start, target)
        assert greedy_moves(q, table, start, target) == want, (table, q, start, target)
        reached += want >= 0
    assert 40 < reached < 360  # both outcomes well represented


def _value_iteration(table, reward, terminal, gamma, observed):
    """Q* of a deterministic table, restricted to the observed pairs' fixed point: an observed
    pair backs up from the max over the observed pairs of its successor (what Dyna-Q's model knows)."""
    q = np.zeros(table.shape)
    for _ in range(2000):
        v = np.where(observed, q, -np.inf).max(axis=1)
        v[~np.isfinite(v)] = 0.0
        new = np.where(terminal[table], reward[table], reward[table] + gamma * v[table])
        new = np.where(observed, new, 0.0)
        if np.abs(new - q).max() < 1e-13:
            break
        q = new
    return q


def test_replay_converges_to_value_iteration_on_the_learned_model():
    """Dyna-Q after exploring and a notification, then many replayed samples: its values on every
    pair it has observed equal value iteration on the true world restricted to those pairs (the
    model of a deterministic world is the world where it has been seen)."""
    from latent.tasks.phases import magnitudes, segment
    from latent.tasks.run import run_task

    exp = _exp("russek-detour", runs=2, agents=("Dyna-Q (replay 10000)",))
    task = exp.settings["tasks"][None]
    spec = exp.settings["agents"]["Dyna-Q (replay 10000)"]
    res = run_task(task, spec["agent"], spec["params"], 2, 5, replay=200_000)
    learned = res.tests[0]  # after the learning trials and their replay, before the barrier
    seg = segment(task, task.phases[1], magnitudes(task)[1], task.phases[1].starts[0])
    gamma = spec["params"].gamma
    for r in range(2):
        q = learned.q_before[r]
        observed = q != 0.0  # every observed pair of this connected world has a value > 0 after replay
        expected = _value_iteration(seg.next_state, seg.reward, seg.terminal, gamma, observed)
        assert observed.sum() > 100
        assert np.abs(q - expected)[observed].max() < 1e-9


def test_sr_dyna_replay_converges_to_value_iteration_with_its_reward_weights():
    """SR-Dyna after exploring and 20 drops at R1, then many replayed samples with the greedy policy:
    Q = M w on every observed pair equals value iteration on the true world restricted to those
    pairs, with the reward of entering a state its weight w: 0 everywhere but R1's exit, where 20
    updates w += alpha_w (10 - w) leave it (computed here the same way)."""
    from latent.tasks.phases import magnitudes, segment
    from latent.tasks.run import run_task

    exp = _exp("russek-latent", runs=2, agents=("SR-Dyna (replay 10000)",), groups=False)
    task = exp.settings["tasks"][None]
    spec = exp.settings["agents"]["SR-Dyna (replay 10000)"]
    res = run_task(task, spec["agent"], spec["params"], 2, 3, replay=100_000)
    seg = segment(task, task.phases[1], magnitudes(task)[1], task.phases[1].starts[0])
    w = np.zeros(seg.next_state.shape[0])
    exit_r1 = world_of("russek-maze").maze.n_states + task.index("R1")
    for _ in range(20):
        w[exit_r1] += spec["params"].alpha_w * (10.0 - w[exit_r1])
    for r in range(2):
        q = res.tests[0].q_before[r]
        observed = q != 0.0
        expected = _value_iteration(seg.next_state, w, seg.terminal, spec["params"].gamma, observed)
        assert observed.sum() > 100
        assert np.abs(q - expected)[observed].max() < 1e-9


def test_q_learning_cannot_solve_latent_learning_at_once():
    """Hand-provable: exploration pays nothing, the notification only updates Q at R1, so every
    other value is 0 before the test and the greedy walk (first maximal action: up) fails."""
    exp = _exp("russek-latent", runs=3, agents=("Q-learning",), groups=False)
    est = Estimates(200, 0, exp.name)
    _, metrics = phased.aggregate(exp, {}, est)
    assert metrics["agents"]["Q-learning"]["test"]["at_once"]["mean"] == 0.0
    assert metrics["paper"]["Q-learning"]["test"]["reaches"] is False


def test_claim_targets_are_what_aggregate_writes_and_replay_pairs():
    from pipeline.claims import metric_paths

    exp = _exp("russek-detour", runs=3, agents=("Dyna-Q (replay 10)", "Dyna-Q (replay 10000)"))
    _, metrics = phased.aggregate(exp, {}, Estimates(200, 0, exp.name))
    targets = phased.claim_targets(exp)
    for label in targets.curves:
        assert set(targets.metrics) == set(metric_paths(metrics["agents"][label]))
    assert list(metrics["paired"]) == ["Dyna-Q (replay 10000) - Dyna-Q (replay 10)"]


def test_a_change_that_makes_the_goal_unreachable_is_one_line():
    """R is reached along the top row before X closes; after it, only through G, whose exit ends
    every trial: the test at R after the change is refused, naming the phase's key."""
    raw = {
        "kind": "phased",
        "maze": str(DATA / "phased-cutoff.txt"),
        "locations": {"G": "G", "R": [0, 6]},
        "runs": 2,
        "seed": 1,
        "phases": [
            {"name": "explore", "steps": 10},
            {"name": "before", "test": "R", "trials": 0},
            {"name": "after", "world": "after", "test": "R", "trials": 1},
        ],
        "agents": {"Q": {"agent": "q-learning"}},
    }
    with pytest.raises(ConfigError, match=r"phases\[2\] \(after\)\.test: the location R .*cannot be reached"):
        phased.parse("x", raw, "experiments.x")


def test_a_test_with_no_decision_point_is_one_line():
    raw = {
        "kind": "phased",
        "maze": str(DATA / "corridor.txt"),
        "locations": {"G": "G"},
        "runs": 2,
        "seed": 1,
        "phases": [{"name": "explore", "steps": 10}, {"name": "probe", "test": "G", "trials": 1}],
        "agents": {"Q": {"agent": "q-learning"}},
    }
    with pytest.raises(ConfigError, match=r"phases\[1\] \(probe\)\.test: no decision point"):
        phased.parse("x", raw, "experiments.x")


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"locations": {"R1": [0, 0]}}, r"locations\.R1: \[0, 0\] is a wall"),
        ({"phases": [{"name": "t", "test": "R9", "trials": 1}]}, r"phases\[0\]\.test: unknown location"),
        ({"phases": [{"name": "t", "steps": 5, "trials": 1}]}, r"phases\[0\]: give exactly one of steps or trials"),
    ],
)
def test_bad_keys_are_named(change, match):
    raw = copy.deepcopy(PARAMS["russek-latent"])
    raw.update(change)
    with pytest.raises(ConfigError, match=match):
        phased.parse("x", raw, "experiments.x")


def test_q_learning_with_replay_is_refused():
    raw = copy.deepcopy(PARAMS["russek-latent"])
    raw["agents"]["Q-learning"]["replay"] = 10
    with pytest.raises(ConfigError, match=r"agents\.Q-learning\.replay: q-learning has no memory"):
        phased.parse("x", raw, "experiments.x")


def test_groups_override_and_skip_phases_and_terminals_make_plain_cells():
    from latent.tasks.phases import magnitudes, segment

    exp = _exp("menezes-tolman-honzik", runs=2, agents=("Q-learning",))
    tasks = exp.settings["tasks"]
    assert [p.name for p in tasks["none"].phases] == ["learning"]
    assert [p.name for p in tasks["targeted"].phases] == ["pre-exposure", "learning"]
    cont = tasks["continuous"]
    pre = cont.phases[0]
    assert pre.terminals == ()
    seg = segment(cont, pre, magnitudes(cont)[0], pre.starts[0])
    world = world_of("tolman-honzik")
    g = world.maze.goal
    assert (seg.next_state[g] == world.next_state[0][g]).all()  # G is a plain cell here
    seg = segment(cont, cont.phases[1], magnitudes(cont)[1], pre.starts[0])
    assert (seg.next_state[g] == world.maze.n_states).all()  # and G's exit in the learning phase
    assert seg.reward[g] == 1.0 and seg.reward[world.maze.n_states] == 0.0  # reward_on: entry
    raw = copy.deepcopy(PARAMS["menezes-tolman-honzik"])
    raw["groups"]["none"] = {"pre-exposur": "skip"}
    with pytest.raises(ConfigError, match=r"groups\.none\.pre-exposur: no phase of that name"):
        phased.parse("x", raw, "experiments.x")


def test_dyna_q_acts_as_q_learning_until_the_first_reward():
    """Without reward Dyna-Q's planning leaves every value at 0 and it draws its actions from the same
    acting stream as Q-learning, so their first rewarded trial is the same walk, step for step."""
    from latent.tasks.run import run_task

    exp = _exp("menezes-tolman-honzik", runs=3, agents=("Q-learning", "Dyna-Q"))
    task = exp.settings["tasks"]["targeted"]
    out = {}
    for label in ("Q-learning/targeted", "Dyna-Q/targeted"):
        c = exp.settings["agents"][label]
        out[label] = run_task(task, c["agent"], c["params"], 3, 11).tests[0]
    q, d = out["Q-learning/targeted"], out["Dyna-Q/targeted"]
    assert (q.lengths[:, 0] == d.lengths[:, 0]).all()
    assert (q.lengths[:, 0] > 42).all()  # a real walk (42 moves is the shortest path), not an empty trial
    assert (q.lengths[:, 1:] != d.lengths[:, 1:]).any()  # and they part after it


def test_the_validate_stage_refuses_a_bad_task_in_one_line_exit_2(tmp_path):
    """Through the pipeline: a test whose location the change cuts off stops the validate stage
    (which every other stage waits for) with one line naming the key, status 2, nothing written."""
    import os
    import subprocess
    import sys

    import yaml

    raw = {
        "kind": "phased",
        "maze": str(DATA / "phased-cutoff.txt"),
        "locations": {"G": "G", "R": [0, 6]},
        "runs": 2,
        "seed": 1,
        "phases": [{"name": "explore", "steps": 10}, {"name": "after", "world": "after", "test": "R", "trials": 1}],
        "agents": {"Q": {"agent": "q-learning"}},
    }
    (tmp_path / "params.yaml").write_text(yaml.safe_dump({"experiments": {"bad-task": raw}}))
    (tmp_path / "claims.yaml").write_text("{}\n")
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": str(root) + os.pathsep + os.environ.get("PYTHONPATH", ""), "CI": "1"}
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline.validate"], cwd=tmp_path, capture_output=True, text=True, env=env
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert "experiments.bad-task.phases[1] (after).test: the location R" in proc.stderr
    assert not (tmp_path / "results").exists()


def test_kept_sees_a_route_learned_and_lost():
    """``recovered`` counts a run whose greedy walk reached once; ``kept`` only one that still reaches
    after the last trial (hand-made flags: run 0 learns and loses the route, as SR-Dyna after
    continuous pre-exposure in menezes-tolman-honzik; run 1 learns and keeps it; run 2 never)."""
    from latent.analysis.revaluation import test_measures as measures

    greedy = np.array([[0, 1, 1, 0, 0], [0, 0, 1, 1, 1], [0, 0, 0, 0, 0]], dtype=bool)
    lengths = np.full((3, 4), 10)
    ends = np.zeros((3, 4), dtype=np.int64)
    out = measures(np.zeros((3, 2, 4)), lengths, ends, greedy, 0)
    assert out["recovered"].tolist() == [1.0, 1.0, 0.0]
    assert out["trials_to_recover"].tolist() == [1.0, 2.0, 5.0]
    assert out["kept"].tolist() == [0.0, 1.0, 0.0]


def test_runs_over_threads_equal_runs_one_after_another():
    """Each run has its own state, values, trace and streams and writes only its row: the arrays do
    not depend on the threads (russek-policy: counted_at repeats, offline replay, two families)."""
    from latent.tasks.run import run_task

    exp = _exp("russek-policy", runs=5, agents=("Dyna-Q (replay 10)", "SR-Dyna (replay 10)"), groups=False)
    for label, c in exp.settings["agents"].items():
        task = exp.settings["tasks"][c["group"]]
        one, many = (run_task(task, c["agent"], c["params"], 5, 3, c["replay"], workers=w) for w in (1, 3))
        assert one.updates.tobytes() == many.updates.tobytes(), label
        for a, b in zip(one.tests, many.tests, strict=True):
            for f in ("q_before", "lengths", "ends", "greedy", "greedy_length"):
                x, y = getattr(a, f), getattr(b, f)
                assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes(), (label, f)
        assert len({row.tobytes() for row in one.tests[-1].q_before}) == 5, label  # five different runs


def test_phased_runs_come_back_from_the_results_cache_bit_for_bit():
    """A curve's arrays saved and loaded (the conftest's own empty cache) are the computed ones, with
    their dtypes; another parameter value is another entry."""
    from latent.agents.params import AgentParams
    from latent.tasks.run import cached_run_task

    exp = _exp("russek-detour", runs=2, agents=("Dyna-Q (replay 10)",), groups=False)
    (c,) = exp.settings["agents"].values()
    task = exp.settings["tasks"][c["group"]]
    args = (task, c["agent"], c["params"], 2, 5, c["replay"])
    first, cached = cached_run_task(*args)
    again, hit = cached_run_task(*args)
    assert (cached, hit) == (False, True)
    assert again.updates.tobytes() == first.updates.tobytes() and again.updates.dtype == first.updates.dtype
    for a, b in zip(first.tests, again.tests, strict=True):
        assert (a.phase, a.target) == (b.phase, b.target)
        for f in ("q_before", "lengths", "ends", "greedy", "greedy_length"):
            x, y = getattr(a, f), getattr(b, f)
            assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes(), f
    other = AgentParams.from_mapping(c["agent"], {**c["params"].relevant(c["agent"]), "alpha": 0.25})
    assert cached_run_task(task, c["agent"], other, 2, 5, c["replay"])[1] is False
    assert cached_run_task(task, c["agent"], c["params"], 3, 5, c["replay"])[1] is False
