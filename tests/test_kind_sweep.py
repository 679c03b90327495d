"""Kind ``sweep`` (pipeline/kinds/sweep.py): schema errors, a claim of claims.yaml on a sweep (its
names checked against the sweep, its verdicts per point against hand-worked intervals), regions,
and a tiny experiment through aggregate, plot and report."""

from __future__ import annotations

import pytest

from latent.common.errors import ConfigError
from pipeline.claims import check_targets, judge_points, parse_claims
from pipeline.estimates import Estimates
from pipeline.kinds import sweep as kind

RAW = {
    "kind": "sweep",
    "title": "tiny",
    "maze": "blocking",
    "agent": {"agent": "dyna-q", "alpha": 1.0, "planning_steps": 5},
    "steps": 800,
    "switch_step": 400,
    "runs": 4,
    "seed": 3,
    "grid": {"planning_steps": [0, 5], "epsilon": [0.1, 0.3]},
    "metrics": ["adapted_fraction", "reward_after_switch"],
}
CLAIM = {  # its entry in claims.yaml
    "source": "test",
    "claim": "c",
    "checks": [
        {"text": "most adapt", "metric": "adapted_fraction", "op": "at_least", "value": 0.5},
        {"text": "planning pays", "metric": "reward_after_switch", "op": "gt", "than": {"planning_steps": 0}},
    ],
}


def _with(**changes):
    raw = {**RAW, **changes}
    return {k: v for k, v in raw.items() if v is not None}


def _claim(raw=CLAIM, name="x"):
    return parse_claims({name: raw}, "claims.yaml")[name]


@pytest.mark.parametrize(
    "raw, message",
    [
        (_with(grid={"planning_steps": [0], "epsilon": [0.1], "alpha": [1.0]}), "x.grid: 3 keys"),
        (_with(grid={"epsilon": [0.1, 2.0]}), "x.grid.epsilon: 2.0 must be in [0, 1]"),
        (_with(grid={"kappa": [0.1]}), "x.grid.kappa: not a parameter of dyna-q"),
        (_with(metrics=["nope"]), "x.metrics nope: unknown metric"),
        (_with(bogus=1), "x.bogus: unknown key"),
        (_with(claim=CLAIM), "x.claim: a sweep's claim lives in claims.yaml, under x"),
    ],
)
def test_bad_sweep_experiments_are_one_line_naming_the_key(raw, message):
    with pytest.raises(ConfigError) as err:
        kind.parse("x", raw, "x")
    assert message in str(err.value) and "\n" not in str(err.value)


def _check(**fields):
    return {"source": "s", "claim": "c", "checks": [{"text": "t", **fields}]}


@pytest.mark.parametrize(
    "raw, message",
    [
        (
            _check(metric="switched_fraction", op="at_least", value=1),
            "claims.yaml: x.checks[0].metric: 'switched_fraction' is not one of the sweep's metrics",
        ),
        (
            _check(metric="adapted_fraction", op="gt", than={"planning_steps": 7}),
            "claims.yaml: x.checks[0].than.planning_steps: 7 is not one of the grid's values",
        ),
        (
            _check(metric="adapted_fraction", op="gt", than={"alpha": 1.0}),
            "claims.yaml: x.checks[0].than.alpha: not a grid key (planning_steps, epsilon)",
        ),
        (
            _check(metric="adapted_fraction", op="at_least", value=0.5, a="Dyna-Q"),
            "claims.yaml: x.checks[0].a: a sweep's check is asked at every point",
        ),
    ],
)
def test_a_claim_on_a_sweep_names_only_what_the_sweep_has(raw, message):
    targets = kind.claim_targets(kind.parse("x", RAW, "x"))
    with pytest.raises(ConfigError) as err:
        check_targets("x", _claim(raw), targets)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_a_bad_check_form_is_one_line():
    with pytest.raises(ConfigError, match=r"claims.yaml: x.checks\[0\].value: a number is needed for op at_least"):
        _claim(_check(metric="adapted_fraction", op="at_least"))
    with pytest.raises(ConfigError, match=r"x.checks\[0\].than: the grid values of the point to compare with"):
        _claim(_check(metric="adapted_fraction", op="gt", than={}))
    check_targets("x", _claim(), kind.claim_targets(kind.parse("x", RAW, "x")))  # the good one passes


def _point(k, eps, adapted, reward):
    return {
        "params": {"planning_steps": k, "epsilon": eps},
        "metrics": {
            "adapted_fraction": dict(zip(("mean", "low", "high"), adapted)),
            "reward_after_switch": dict(zip(("mean", "low", "high"), reward)),
        },
    }


def test_verdicts_and_regions_follow_the_intervals():
    grid = [("planning_steps", [0, 5]), ("epsilon", [0.1, 0.3])]
    points = [
        _point(0, 0.1, (0.2, 0.1, 0.3), (2, 1, 3)),
        _point(0, 0.3, (0.5, 0.4, 0.6), (2, 1, 3)),
        _point(5, 0.1, (0.8, 0.6, 0.9), (9, 5, 12)),
        _point(5, 0.3, (0.3, 0.2, 0.45), (3, 2.5, 4)),
    ]
    claim = _claim()
    found = [judge_points(check, grid, points) for check in claim.checks]
    assert found[0] == ["no", "unclear", "yes", "no"]  # at_least 0.5 against each interval
    assert found[1] == ["na", "na", "yes", "unclear"]  # vs the k = 0 point at the same epsilon
    assert kind.region_lines(grid, points, found[0]) == [
        "  - planning_steps = 0: not reproduced at epsilon = 0.1; not resolved at epsilon = 0.3",
        "  - planning_steps = 5: reproduced at epsilon = 0.1; not reproduced at epsilon = 0.3",
    ]
    assert kind.region_lines(grid, points, found[1]) == [
        "  - planning_steps = 5: reproduced at epsilon = 0.1; not resolved at epsilon = 0.3"
    ]
    flat = [_point(k, e, (0.5, 0.4, 0.6), (k, k - 1, k + 1)) for k in (0, 5) for e in (0.1, 0.3)]
    assert kind.invariant_keys(grid, flat, "reward_after_switch") == ["epsilon"]
    assert kind.invariant_keys(grid, flat, "adapted_fraction") == ["planning_steps", "epsilon"]
    assert kind.invariant_keys(grid, points, "adapted_fraction") == []


def test_a_tiny_sweep_experiment_through_aggregate_plot_and_report(tmp_path, monkeypatch):
    import latent.sweeps.execute as sweep_module

    monkeypatch.setenv("LATENT_CACHE_DIR", str(tmp_path / "cache"))
    real = sweep_module.run_sweep
    monkeypatch.setattr(kind, "run_sweep", lambda s, **kw: real(s, inline=True, show_progress=False, **kw))
    exp = kind.parse("tiny", RAW, "tiny")
    assert exp.curves == ()  # nothing for the simulate stage: the points run in aggregate
    est = Estimates(200, 5, "tiny")
    tables, metrics = kind.aggregate(exp, {}, est)
    assert list(tables["curves"].columns[:2]) == ["planning_steps", "epsilon"] and len(tables["curves"]) == 4
    result = real(exp.settings["sweep"], inline=True, show_progress=False)
    for pr, p in zip(result.points, metrics["points"]):  # every interval is est.interval(data, point, metric)
        for m in ("adapted_fraction", "reward_after_switch"):
            assert p["metrics"][m] == est.interval(pr.data[m], pr.point.label, m)
    assert "claim" not in metrics  # numbers only: the claim is claims.yaml's, judged where it is shown
    from pipeline.claims import metric_paths

    assert set(kind.claim_targets(exp).metrics) == set(metric_paths(metrics["points"][0]["metrics"]))
    claim = _claim(name="tiny")
    kind.plot(exp, tables["curves"], metrics, tmp_path / "f.png", tmp_path / "f.svg", claim=claim)
    assert (tmp_path / "f.png").stat().st_size > 10_000 and (tmp_path / "f.svg").exists()
    context = type("Context", (), {"claims": {"tiny": claim}})()
    text = kind.report({"tiny": metrics}, context)["tiny"]
    assert text.startswith("## tiny: tiny") and "![tiny](figures/tiny.png)" in text
    assert "most adapt: reproduced at" in text and "- planning_steps = 0:" in text
    bare = kind.report({"tiny": metrics}, type("Context", (), {"claims": {}})())["tiny"]
    assert "**Claim**" not in bare and "most adapt" not in bare


def test_every_stage_of_a_sweep_experiment_end_to_end(tmp_path):
    """validate, simulate (nothing to do), aggregate (the points in the stage's process), plot,
    report, as DVC runs them, in a temporary folder."""
    import json
    import os
    import re
    import subprocess
    import sys
    from pathlib import Path

    import yaml

    root = Path(__file__).resolve().parents[1]
    (tmp_path / "params.yaml").write_text(
        yaml.safe_dump({"bootstrap": {"resamples": 200, "seed": 1}, "experiments": {"tiny-sweep": RAW}})
    )
    (tmp_path / "claims.yaml").write_text(yaml.safe_dump({"tiny-sweep": CLAIM}))
    env = {**os.environ, "PYTHONPATH": str(root), "LATENT_CACHE_DIR": str(tmp_path / "cache"), "CI": "1"}
    for module, args in (
        ("validate", []),
        ("simulate", ["tiny-sweep"]),
        ("aggregate", ["tiny-sweep"]),
        ("plot", ["tiny-sweep"]),
        ("report", []),
    ):
        proc = subprocess.run(
            [sys.executable, "-m", f"pipeline.{module}", *args],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            env=env,
            timeout=300,
        )
        assert proc.returncode == 0, f"{module}: {proc.stderr}"
        if module == "aggregate":
            # in the stage's process (no $LATENT_DASK_SCHEDULER; tests/test_sweep.py runs points on real Dask
            # schedulers and workers)
            match = re.search(r"(\d+) computed\) in this process", proc.stderr)
            assert match and int(match.group(1)) == 4, proc.stderr
    metrics = json.loads((tmp_path / "results/tiny-sweep/metrics.json").read_text())
    assert metrics["sweep"] == {"points": 4}  # nothing that depends on the cache's state
    assert (tmp_path / "figures/tiny-sweep.png").stat().st_size > 10_000
    report = (tmp_path / "REPORT.md").read_text()
    assert "## tiny-sweep: tiny" in report and "- most adapt: reproduced at" in report
