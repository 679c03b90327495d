"""Sweeps (latent.sweeps, `latent sweep`): grid expansion, points, measures against independent
loops and the library's measures, intervals as the pipeline's, the client's point cache, one-line errors with exit 2."""

from __future__ import annotations

import itertools
import json
import re
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli
from hypothesis import given, settings
from hypothesis import strategies as st

from latent.agents.params import AgentParams
from latent.analysis import measures
from latent.analysis.latent_learning import blind_cells
from latent.analysis.measures import PLATEAU, CurveRuns
from latent.common.errors import ConfigError
from latent.run.simulate import RunConfig, simulate, world_for
from latent.storage.cache import load_point
from latent.sweeps.execute import PointTask, compute_point, point_key, run_sweep
from latent.sweeps.grid import expand_values, parse_grid
from latent.sweeps.metrics import default_metrics
from latent.sweeps.spec import MAX_POINTS, Sweep, sweep_from_params
from pipeline.estimates import Estimates

BLOCKING = RunConfig(
    maze="blocking",
    agent="dyna-q",
    params=AgentParams(alpha=1.0, planning_steps=5),
    steps=1500,
    switch_step=500,
    runs=6,
    seed=11,
)


# ------------------------------------------------------------------------------------------ grids


def test_shorthands_expand_as_documented():
    assert expand_values("range(0, 10, 3)", "g") == [0, 3, 6, 9]
    assert expand_values("range(4)", "g") == [0, 1, 2, 3]
    assert expand_values("logspace(1e-5, 1e-1, 5)", "g") == [1e-5, 1e-4, 1e-3, 1e-2, 1e-1]  # endpoints are values
    assert expand_values("linspace(0, 1, 5)", "g") == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert expand_values("0.05, 0.1,0.2", "g") == ["0.05", "0.1", "0.2"]
    assert expand_values([0, "range(1, 3)", 50], "g") == [0, 1, 2, 50]
    assert parse_grid({"planning-steps": "0,5", "epsilon": "logspace(0.01, 0.1, 2)"}, "--grid") == (
        ("planning_steps", (0, 5)),
        ("epsilon", (0.01, 0.1)),
    )


@pytest.mark.parametrize(
    "grid, message",
    [
        ({}, "empty grid"),
        ({"nope": [1]}, "--grid nope: unknown grid key"),
        ({"epsilon": []}, "--grid epsilon: no values"),
        ({"epsilon": "logspace(0, 1, 3)"}, "endpoints must be > 0"),
        ({"planning_steps": "range(0, 5, 0)"}, "step must not be 0"),
        ({"planning_steps": [1.5]}, "--grid planning_steps: 1.5 is not an integer"),
        ({"epsilon": ["x"]}, "--grid epsilon: 'x' is not a number"),
        ({"epsilon": [0.1, 0.1]}, "repeated"),
    ],
)
def test_bad_grids_name_the_key(grid, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace("[", r"\[")):
        parse_grid(grid, "--grid")


@settings(max_examples=25)
@given(
    ks=st.lists(st.integers(0, 60), min_size=1, max_size=4, unique=True),
    eps=st.lists(st.sampled_from([0.0, 0.01, 0.05, 0.1, 0.3, 1.0]), min_size=1, max_size=3, unique=True),
    alphas=st.lists(st.sampled_from([0.1, 0.5, 1.0]), min_size=1, max_size=2, unique=True),
)
def test_points_are_the_cartesian_product_of_the_base_with_each_value(ks, eps, alphas):
    sweep = Sweep(
        "p",
        BLOCKING,
        parse_grid({"planning_steps": ks, "epsilon": eps, "alpha": alphas}, "--grid"),
        ("final_cumulative_reward",),
    )
    points = sweep.points()
    assert len(points) == sweep.size == len(ks) * len(eps) * len(alphas)
    assert [tuple(p.params.values()) for p in points] == list(itertools.product(ks, eps, alphas))  # first key slowest
    for p in points:
        c = p.main
        assert (c.params.planning_steps, c.params.epsilon, c.params.alpha) == tuple(p.params.values())
        # everything else is the base's: same maze, protocol, runs and root seed (seeds never depend on order)
        assert (c.maze, c.steps, c.switch_step, c.runs, c.seed, c.params.gamma) == (
            BLOCKING.maze,
            BLOCKING.steps,
            BLOCKING.switch_step,
            BLOCKING.runs,
            BLOCKING.seed,
            BLOCKING.params.gamma,
        )
    assert len({point_key(PointTask(p, sweep.metrics)) for p in points}) == len(points)


def test_values_outside_an_agents_range_and_metrics_that_do_not_apply_are_rejected():
    def check(grid, metrics=("final_cumulative_reward",), base=BLOCKING):
        return Sweep("x", base, parse_grid(grid, "--grid"), metrics).check()

    with pytest.raises(ConfigError, match=r"--grid epsilon: 1.5 must be in \[0, 1\]"):
        check({"epsilon": [0.1, 1.5]})
    with pytest.raises(ConfigError, match="--grid kappa: not a parameter of dyna-q"):
        check({"kappa": [0.1]})
    with pytest.raises(ConfigError, match="--grid switch_step=1500"):
        check({"switch_step": [100, 1500]})
    with pytest.raises(ConfigError, match=f"above the cap of {MAX_POINTS}"):
        check({"planning_steps": list(range(MAX_POINTS + 1))})
    assert (
        len(
            Sweep(
                "x",
                BLOCKING,
                parse_grid({"planning_steps": list(range(MAX_POINTS + 1))}, "--grid"),
                ("final_cumulative_reward",),
            ).check(yes=True)
        )
        == MAX_POINTS + 1
    )
    episodes = RunConfig(maze="dyna-maze", agent="dyna-q", params=AgentParams(planning_steps=5), episodes=5, runs=2)
    with pytest.raises(ConfigError, match="metric adapted_fraction: needs a steps protocol"):
        check({"epsilon": [0.1]}, ("adapted_fraction",), episodes)
    with pytest.raises(ConfigError, match="needs at least 12 episodes"):
        check({"epsilon": [0.1]}, ("latent_index_vs_hr",), episodes)
    assert default_metrics(BLOCKING) == (
        "final_cumulative_reward",
        "reward_after_switch",
        "adapted_fraction",
        "switched_fraction",
    )
    assert default_metrics(episodes) == ("episodes_to_plateau", "first_optimal_episode", "last10_steps_per_episode")


# --------------------------------------------------------------------------------------- measures


def _adapted_switched_by_loop(result) -> tuple[list[float], list[float]]:
    """Oracle: walk each run step by step, tracking whether the current episode entered an opened cell."""
    maze = world_for(result.config).maze
    opened = set(np.flatnonzero(maze.walls[0] & ~maze.walls[1]).tolist())
    adapted, switched = [], []
    for r in range(result.runs):
        through, used = [], False
        for t in range(int(result.lengths[r])):
            step = t + 1
            s, s2 = int(result.states[r, t]), int(result.next_states[r, t])
            if step <= result.config.switch_step:
                used = False
                continue
            if s2 in opened and s2 != s:
                used = True
            if s2 == maze.goal:
                # an episode straddling the switch counts only its post-switch steps
                through.append(used)
                used = False
        adapted.append(float(any(through)))
        last = through[-10:]
        switched.append(float(bool(last) and sum(last) / len(last) >= 0.5))
    return adapted, switched


@pytest.mark.parametrize(
    "maze, switch, agent, k",
    [("blocking", 500, "dyna-q", 5), ("shortcut", 700, "dyna-q+", 5), ("blocking", 400, "q-learning", 0)],
)
def test_switch_measures_equal_a_step_by_step_loop_and_the_pipeline(maze, switch, agent, k):
    params = AgentParams(alpha=1.0, planning_steps=k, kappa=1e-3) if agent != "q-learning" else AgentParams(alpha=1.0)
    config = RunConfig(maze=maze, agent=agent, params=params, steps=2000, switch_step=switch, runs=8, seed=3)
    sweep = Sweep("m", config, parse_grid({"epsilon": [0.1]}, "--grid"), default_metrics(config))
    point = sweep.check()[0]
    out = compute_point(PointTask(point, sweep.metrics))
    result = simulate(config, workers=1)
    adapted, switched = _adapted_switched_by_loop(result)
    assert out["data"]["adapted_fraction"].tolist() == adapted
    assert out["data"]["switched_fraction"].tolist() == switched
    cum = np.cumsum(result.rewards, axis=1)
    assert out["data"]["reward_after_switch"].tolist() == (cum[:, -1] - cum[:, switch - 1]).tolist()
    assert out["data"]["final_cumulative_reward"].tolist() == result.rewards.sum(axis=1).tolist()
    # the library's measures, as the pipeline's steps kind calls them
    c = CurveRuns.of("x", result)
    m = world_for(config).maze
    opened = m.walls[0] & ~m.walls[1]
    assert measures.adapted(c, switch, opened, m.goal).tolist() == adapted
    assert measures.switched(c, switch, opened, m.goal).tolist() == switched


def test_episode_measures_and_intervals_equal_the_pipelines():
    config = RunConfig(
        maze="dyna-maze", agent="dyna-q", params=AgentParams(planning_steps=5), episodes=15, runs=10, seed=2
    )
    sweep = Sweep("e", config, parse_grid({"planning_steps": [0, 5]}, "--grid"), default_metrics(config))
    result = run_sweep(sweep, inline=True, use_cache=False, show_progress=False)
    summaries = result.summaries(resamples=300, seed=9)
    for pr, summary in zip(result.points, summaries):
        sim = simulate(pr.point.main, workers=1)
        lens = np.full((sim.runs, 15), np.nan)
        for r in range(sim.runs):  # oracle: count steps per episode with a loop
            for e in range(int(sim.n_episodes[r])):
                lens[r, e] = int((sim.episodes[r, : sim.lengths[r]] == e).sum())
        np.testing.assert_array_equal(pr.data["episodes_to_plateau"], lens)
        optimum = world_for(config).shortest_path_length(0)
        first = [next((e + 1.0 for e in range(15) if lens[r, e] == optimum), np.nan) for r in range(sim.runs)]
        np.testing.assert_array_equal(pr.data["first_optimal_episode"], first)
        # the intervals are the pipeline's (pipeline.estimates.Estimates with the sweep's name as the
        # experiment and the point's label as the curve)
        est = Estimates(300, 9, sweep.name)
        assert summary["metrics"]["episodes_to_plateau"] == est.interval(
            lens, pr.point.label, "episodes_to_plateau", statistic=PLATEAU
        )
        assert summary["metrics"]["first_optimal_episode"] == pytest.approx(
            est.interval(np.array(first), pr.point.label, "first_optimal_episode"), nan_ok=True
        )
        assert summary["metrics"]["episodes_to_plateau"]["mean"] == measures.episodes_to_plateau(np.nanmean(lens, 0))


def test_latent_index_equals_group_errors_counted_by_a_loop():
    config = RunConfig(
        maze="tmaze",
        agent="dyna-q",
        params=AgentParams(alpha=0.5, gamma=0.9, planning_steps=10),
        episodes=6,
        max_episode_steps=2000,
        max_steps=12000,
        runs=12,
        seed=4,
    )
    sweep = Sweep(
        "l",
        config,
        parse_grid({"planning_steps": [0, 10]}, "--grid"),
        ("latent_index_vs_hr", "latent_index_vs_hnr"),
        onset_trial=3,
    )
    result = run_sweep(sweep, inline=True, use_cache=False, show_progress=False)
    blind = blind_cells(world_for(config))
    for pr, summary in zip(result.points, result.summaries(resamples=200)):
        groups = {}
        for name, reward_from in (("HR", 1), ("HNR", None), ("HNR-R", 3)):
            sim = simulate(replace(pr.point.main, reward_from_episode=reward_from))
            errs = np.zeros((sim.runs, 6))
            for r in range(sim.runs):
                for t in range(int(sim.lengths[r])):
                    s, s2, e = sim.states[r, t], sim.next_states[r, t], sim.episodes[r, t]
                    errs[r, e] += (not blind[s]) and blind[s2]
            groups[name] = errs
        vs_hr = groups["HR"][:, 1].mean() - groups["HNR-R"][:, 3].mean()
        vs_hnr = groups["HNR"][:, 3].mean() - groups["HNR-R"][:, 3].mean()
        assert summary["metrics"]["latent_index_vs_hr"]["mean"] == pytest.approx(vs_hr, abs=1e-12)
        assert summary["metrics"]["latent_index_vs_hnr"]["mean"] == pytest.approx(vs_hnr, abs=1e-12)
        lo, hi = summary["metrics"]["latent_index_vs_hr"]["low"], summary["metrics"]["latent_index_vs_hr"]["high"]
        assert lo <= vs_hr <= hi


# ------------------------------------------------------------------------------------------- cache


def test_points_in_the_cache_are_not_recomputed_and_corrupt_entries_are(tmp_path, monkeypatch):
    sweep = Sweep("c", BLOCKING, parse_grid({"planning_steps": [0, 5, 10]}, "--grid"), default_metrics(BLOCKING))
    first = run_sweep(sweep, inline=True, root=tmp_path, show_progress=False)
    assert first.stats["computed"] == 3 and not any(p.cached for p in first.points)
    calls = []
    import latent.sweeps.execute as sweep_module

    real = sweep_module.compute_point
    monkeypatch.setattr(sweep_module, "compute_point", lambda task: calls.append(task) or real(task))
    again = run_sweep(sweep, inline=True, root=tmp_path, show_progress=False)
    assert calls == [] and all(p.cached for p in again.points)
    assert again.summaries() == [{**s, "cached": True} for s in first.summaries()]
    # a torn entry is a miss, deleted and recomputed (never data)
    key = point_key(PointTask(sweep.points()[1], sweep.metrics))
    path = next(tmp_path.rglob(f"{key}.npz"))
    path.write_bytes(path.read_bytes()[:-20])
    assert load_point(key, tmp_path) is None and not path.exists()
    third = run_sweep(sweep, inline=True, root=tmp_path, show_progress=False)
    assert [p.cached for p in third.points] == [True, False, True] and len(calls) == 1
    assert [s["metrics"] for s in third.summaries()] == [s["metrics"] for s in first.summaries()]


# ----------------------------------------------------------------------------------------- params


def test_named_sweeps_resolve_a_base_experiment_and_override_runs():
    params = {
        "experiments": {
            "sb-blocking": {
                "maze": "blocking",
                "steps": 3000,
                "switch_step": 1000,
                "runs": 100,
                "seed": 4,
                "agents": {
                    "Dyna-Q": {"agent": "dyna-q", "alpha": 1.0, "planning_steps": 10, "planning_sample": "states"}
                },
            }
        },
        "sweeps": {
            "sweep-blocking": {
                "experiment": "sb-blocking",
                "agent": "Dyna-Q",
                "runs": 30,
                "grid": {"planning_steps": [0, 5], "epsilon": "linspace(0.1, 0.2, 2)"},
                "metrics": ["adapted_fraction", "reward_after_switch"],
            },
            "bad": {"experiment": "sb-blocking", "agent": "Dyna-Q", "grid": {"kappa": [1]}},
        },
    }
    sweep = sweep_from_params(params, "sweep-blocking")
    assert sweep.base.runs == 30 and sweep.base.seed == 4 and sweep.base.params.planning_sample == "states"
    assert sweep.grid == (("planning_steps", (0, 5)), ("epsilon", (0.1, 0.2)))
    assert sweep_from_params(params, "sweep-blocking", runs=7).base.runs == 7
    with pytest.raises(ConfigError, match="sweeps.bad.grid.kappa: not a parameter of dyna-q"):
        sweep_from_params(params, "bad").check(where="sweeps.bad.grid")
    with pytest.raises(ConfigError, match="sweeps: no sweep 'nope'"):
        sweep_from_params(params, "nope")


def test_an_experiment_with_a_grid_is_a_sweep_whatever_its_kind():
    """The library names no experiment kind: a params.yaml experiment is a sweep by its grid."""
    from pipeline.experiments import load_params

    params = load_params(Path(__file__).resolve().parents[1] / "params.yaml")
    sweep = sweep_from_params(params, "sweep-blocking")
    assert sweep.base.maze == "blocking" and dict(sweep.grid)["planning_steps"][0] == 0
    renamed = {"experiments": {"x": {**params["experiments"]["sweep-blocking"], "kind": "anything"}}}
    assert sweep_from_params(renamed, "x").grid == sweep.grid
    with pytest.raises(ConfigError, match=r"no sweep 'sb-blocking' \(expected one of sweep-blocking, sweep-shortcut"):
        sweep_from_params(params, "sb-blocking")  # curves, no grid: not a sweep


# -------------------------------------------------------------------------------------------- CLI

UNREACHABLE = "tcp://127.0.0.1:9"  # discard port: nothing listens; reaching it would be a different error


@pytest.mark.parametrize(
    "args, message",
    [
        (["--grid", "nope=1,2"], "--grid nope: unknown grid key"),
        (["--grid", "epsilon=0.1,1.5"], "--grid epsilon: 1.5 must be in [0, 1]"),
        (["--grid", "alpha=0"], "--grid alpha: 0.0 must be in (0, 1]"),
        (["--grid", "epsilon="], "--grid epsilon: no values"),
        (["--grid", "epsilon"], "--grid epsilon: expected KEY=V1,V2"),
        (["--grid", "planning_steps=range(0,201)"], "--grid planning-steps: 201 points is above the cap of 200"),
        (["--grid", "epsilon=0.1", "--metric", "latent_index_vs_hr"], "needs an episodes protocol"),
        (
            ["--grid", "epsilon=0.1", "--agent", "examples.agents.dyna_q:DynaQ"],
            "--agent: 'examples.agents.dyna_q:DynaQ': sweeps run the built-in agents",
        ),
    ],
)
def test_bad_sweep_input_is_one_line_exit_2_and_nothing_submitted(args, message, tmp_path):
    start = time.perf_counter()
    proc = run_cli(
        "sweep",
        "blocking",
        "--agent",
        "dyna-q",
        *args,
        "--scheduler",
        UNREACHABLE,
        "--connect-timeout",
        "30",
        env={"LATENT_CACHE_DIR": str(tmp_path)},
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines() == [f"latent: error: {proc.stderr.strip()[len('latent: error: ') :]}"]
    assert message in proc.stderr, proc.stderr
    # rejected before connecting (an attempt would wait the 30 s timeout) and nothing written
    assert time.perf_counter() - start < 25 and not any(tmp_path.iterdir())


def test_named_sweep_rejects_run_options_and_unknown_names(tmp_path):
    (tmp_path / "params.yaml").write_text("sweeps: {}\n")
    proc = run_cli("sweep", "nope", "--params", str(tmp_path / "params.yaml"))
    assert (
        proc.returncode == 2
        and proc.stderr.strip() == "latent: error: sweeps: no sweep 'nope' (expected one of none defined)"
    )
    proc = run_cli("sweep", "nope", "--alpha", "0.5", "--params", str(tmp_path / "params.yaml"))
    assert proc.returncode == 2 and proc.stderr.startswith("latent: error: --alpha: a named sweep")


def test_a_scheduler_that_does_not_answer_is_one_line_and_exit_2_within_the_timeout(tmp_path):
    # the same command rejected before it connects: its time is the interpreter's start-up and
    # imports on this machine at this load, which the bound below must not count
    start = time.perf_counter()
    rejected = run_cli(
        "sweep", "blocking", "--agent", "dyna-q", "--grid", "epsilon=0.1", "--metric", "latent_index_vs_hr",
        "--scheduler", UNREACHABLE, env={"LATENT_CACHE_DIR": str(tmp_path)},
    )  # fmt: skip
    start_up = time.perf_counter() - start
    assert rejected.returncode == 2
    start = time.perf_counter()
    proc = run_cli(
        "sweep",
        "blocking",
        "--agent",
        "dyna-q",
        "--grid",
        "epsilon=0.1",
        "--steps",
        "200",
        "--scheduler",
        UNREACHABLE,
        "--connect-timeout",
        "2",
        env={"LATENT_CACHE_DIR": str(tmp_path)},
    )
    elapsed = time.perf_counter() - start
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert re.fullmatch(
        rf"latent: error: --scheduler {re.escape(UNREACHABLE)}: no Dask scheduler answered within 2 s "
        r"\((OSError|TimeoutError)\)",  # refused at once, or retried until the timeout on a slow machine
        proc.stderr.strip(),
    ), proc.stderr
    assert elapsed - start_up < 2 + 5, (elapsed, start_up)  # the timeout, not the default 10 s
    proc = run_cli(
        "sweep",
        "blocking",
        "--agent",
        "dyna-q",
        "--grid",
        "epsilon=0.1",
        "--connect-timeout",
        "1",
        env={"LATENT_CACHE_DIR": str(tmp_path), "LATENT_DASK_SCHEDULER": UNREACHABLE},
    )
    assert proc.returncode == 2
    assert re.fullmatch(
        rf"latent: error: \$LATENT_DASK_SCHEDULER {re.escape(UNREACHABLE)}: no Dask scheduler answered "
        r"within 1 s \((OSError|TimeoutError)\)",
        proc.stderr.strip(),
    ), proc.stderr
    proc = run_cli("sweep", "blocking", "--agent", "dyna-q", "--grid", "epsilon=0.1", "--scheduler", "nohost")
    assert (
        proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1 and "not a scheduler address" in proc.stderr
    )


def test_ad_hoc_sweep_json_has_one_entry_per_point(tmp_path):
    proc = run_cli(
        "sweep",
        "blocking",
        "--agent",
        "dyna-q",
        "--grid",
        "planning_steps=0,5",
        "--grid",
        "epsilon=0.05,0.1",
        "--steps",
        "600",
        "--switch-step",
        "300",
        "--runs",
        "3",
        "--workers",
        "1",
        "--json",
        env={"LATENT_CACHE_DIR": str(tmp_path)},
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert [p["params"] for p in out["points"]] == [
        {"planning_steps": k, "epsilon": e} for k in (0, 5) for e in (0.05, 0.1)
    ]
    assert out["metrics"] == ["final_cumulative_reward", "reward_after_switch", "adapted_fraction", "switched_fraction"]
    for p in out["points"]:
        for m in out["metrics"]:
            est = p["metrics"][m]
            assert est["low"] <= est["mean"] <= est["high"] and est["n"] == 3
    assert "dashboard" in proc.stderr or "no dashboard" in proc.stderr
