"""A new kind is one new module plus params.yaml entries, and nothing else: a copy of the pipeline
gains ``pipeline/kinds/final_reward.py`` here, and every generic stage, the generated dvc.yaml and
the report take it up without a change anywhere else."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from latent.common.errors import ConfigError
from pipeline import kinds

ROOT = Path(__file__).resolve().parents[1]

FINAL_REWARD = '''
"""Kind ``final-reward``: the cumulative reward at the last step, one bar per curve."""

import pandas as pd

from latent.analysis.measures import cumulative
from pipeline.experiments import parse_agent_curves
from pipeline.figures import figure, save

TABLES = ("curves",)
RECORDED = False


def parse(name, raw, where):
    return parse_agent_curves(name, raw, where)


def aggregate(exp, runs, est):
    agents = {label: {"final_cumulative_reward": est.interval(cumulative(runs[label])[:, -1], label, "final")}
              for label in runs}
    table = pd.DataFrame([{"curve": k, **v["final_cumulative_reward"]} for k, v in agents.items()])
    return {"curves": table}, {"title": exp.title, "kind": exp.kind, "agents": agents}


def plot(exp, curves, metrics, out_png, out_svg):
    with figure((4, 3)) as fig:
        fig.subplots().bar(curves["curve"], curves["mean"])
        save(fig, out_png, out_svg)


def report(metrics, context):
    return {name: f"## {name}\\n\\n" + "".join(f"- {k}: {v['final_cumulative_reward']['mean']:.2f}\\n"
                                              for k, v in m["agents"].items()) for name, m in metrics.items()}
'''

PARAMS = {
    "bootstrap": {"resamples": 100, "seed": 1},
    "experiments": {
        "tiny-final": {
            "kind": "final-reward",
            "maze": "blocking",
            "steps": 150,
            "runs": 3,
            "seed": 1,
            "agents": {"Q": {"agent": "q-learning"}, "Dyna": {"agent": "dyna-q", "planning_steps": 3}},
        },
    },
}


def test_a_new_kind_is_one_module_and_params(tmp_path: Path):
    project = tmp_path / "project"
    shutil.copytree(ROOT / "pipeline", project / "pipeline", ignore=shutil.ignore_patterns("__pycache__"))
    (project / "pipeline/kinds/final_reward.py").write_text(FINAL_REWARD)
    (project / "params.yaml").write_text(yaml.safe_dump(PARAMS))
    (project / "claims.yaml").write_text("{}\n")
    env = {**os.environ, "PYTHONPATH": str(project), "CI": "1"}

    def run(*args: str) -> subprocess.CompletedProcess:
        proc = subprocess.run([sys.executable, *args], cwd=project, capture_output=True, text=True, env=env)
        assert proc.returncode == 0, proc.stderr
        return proc

    run("-m", "pipeline.dag")
    stages = yaml.safe_load((project / "chains/final-reward/dvc.yaml").read_text())["stages"]
    assert "chain-final-reward" in stages  # one stage per experiment: its steps in one process
    deps = stages["chain-final-reward"]["do"]["deps"]
    assert "results/code/plot-final-reward.txt" in deps
    assert "results/code/record.txt" not in deps and not (project / "record/dvc.yaml").exists()  # RECORDED = False
    run("-m", "pipeline.dag", "--fingerprints")  # the code stage: the kind's module is in its stages' fingerprints
    assert "pipeline/kinds/final_reward.py" in (project / "results/code/plot-final-reward.txt").read_text()
    for module in ("validate",):
        run("-m", f"pipeline.{module}")
    run("-m", "pipeline.chain", "tiny-final")
    run("-m", "pipeline.report")
    metrics = json.loads((project / "results/tiny-final/metrics.json").read_text())
    assert set(metrics["agents"]) == {"Q", "Dyna"}
    assert (project / "figures/tiny-final.png").stat().st_size > 0
    report = (project / "REPORT.md").read_text()
    assert "## tiny-final" in report and "- Dyna:" in report


def test_unknown_or_broken_kind_is_one_line():
    with pytest.raises(ConfigError, match=r"x\.kind: unknown kind 'no-such' \(expected one of .*steps"):
        kinds.get("no-such", where="x.kind")
    with pytest.raises(ConfigError, match="unknown kind"):
        kinds.get("../common", where="x.kind")
    assert {"steps", "episodes", "latent", "latent-sensitivity"} <= set(kinds.available())
