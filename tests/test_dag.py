"""dvc.yaml cannot lie: it is what pipeline/dag.py writes, and every stage, run for real under an
audit hook, imports and opens only repository files its deps declare; editing a figure constant
makes DVC report the chain stages changed."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import yaml

from pipeline.dag import code_files, groups
from pipeline.dag import stages as dag_stages

ROOT = Path(__file__).resolve().parents[1]

TRACER = r"""
import json, os, runpy, sys
opened = set()
def hook(event, args):
    if event == "open" and isinstance(args[0], (str, os.PathLike)):
        mode = args[1] if len(args) > 1 and isinstance(args[1], str) else "r"
        if not any(c in mode for c in "wax+"):
            opened.add(os.path.abspath(os.fspath(args[0])))
sys.addaudithook(hook)
def dump():
    modules = [m.__file__ for m in list(sys.modules.values()) if getattr(m, "__file__", None)]
    with open(os.environ["TRACE_OUT"], "w") as f:
        json.dump({"opened": sorted(opened), "modules": sorted(set(map(os.path.abspath, modules)))}, f)
import atexit
atexit.register(dump)
module, *rest = sys.argv[1:]
sys.argv = [module.rsplit(".", 1)[-1] + ".py", *rest]
runpy.run_module(module, run_name="__main__", alter_sys=True)
"""

TINY = {
    "bootstrap": {"resamples": 100, "seed": 1},
    "experiments": {
        "t-steps": {
            "kind": "steps",
            "maze": "blocking",
            "steps": 200,
            "switch_step": 100,
            "runs": 2,
            "seed": 1,
            "agents": {"Dyna-Q": {"agent": "dyna-q", "planning_steps": 2}},
        },
        "t-episodes": {
            "kind": "episodes",
            "maze": "dyna-maze",
            "episodes": 3,
            "runs": 2,
            "seed": 2,
            "agents": {"Dyna-Q": {"agent": "dyna-q", "planning_steps": 2}},
        },
        "t-latent": {
            "kind": "latent",
            "maze": "tmaze",
            "episodes": 4,
            "max_episode_steps": 500,
            "runs": 2,
            "seed": 3,
            "groups": {"HR": 1, "HNR": None, "HNR-R": 2},
            "agents": {"Q-learning": {"agent": "q-learning"}},
        },
        "t-sensitivity": {
            "kind": "latent-sensitivity",
            "mazes": ["tmaze"],
            "agent": {"agent": "dyna-q"},
            "ks": [0, 1],
            "onsets": [2],
            "onset": 2,
            "trials": 3,
            "runs": 2,
            "seed": 4,
            "max_episode_steps": 500,
        },
        "t-phased": {
            "kind": "phased",
            "maze": "russek-detour",
            "locations": {"G": "G"},
            "runs": 2,
            "seed": 6,
            "phases": [
                {"name": "explore", "steps": 200},
                {"name": "learn", "rewards": {"G": 1}, "trials": 1, "trial_steps": 100, "replay": True},
                {"name": "detour", "world": "after", "test": "G", "trials": 1, "trial_steps": 100},
            ],
            "agents": {"Dyna-Q": {"agent": "dyna-q", "planning_steps": 2, "replay": 5}},
        },
        "t-momennejad": {  # a recorded graph world (latent.recording.graph_writer)
            "kind": "momennejad",
            "learning_trials": 2,
            "relearning_trials": 2,
            "runs": 2,
            "seed": 7,
            "agents": {"Q-learning": {"agent": "q-learning"}},
        },
        "t-sweep": {
            "kind": "sweep",
            "maze": "blocking",
            "agent": {"agent": "dyna-q"},
            "steps": 200,
            "switch_step": 100,
            "grid": {"planning_steps": [0, 2]},
            "runs": 2,
            "seed": 5,
        },
    },
}


CLAIMS = {  # a claim on each kind that takes one, so the stages that read claims.yaml do
    "t-steps": {
        "source": "s",
        "claim": "c",
        "checks": [{"text": "t", "metric": "final_cumulative_reward", "a": "Dyna-Q", "op": "at_least", "value": 0}],
    },
    "t-latent": {
        "source": "s",
        "claim": "c",
        "checks": [{"text": "t", "metric": "index.index_vs_hr", "a": "Q-learning", "op": "eq", "value": 0}],
    },
    "t-sweep": {
        "source": "s",
        "claim": "c",
        "checks": [{"text": "t", "metric": "reward_after_switch", "op": "gt", "than": {"planning_steps": 0}}],
    },
}


def test_dvc_yaml_is_what_the_generator_writes():
    proc = subprocess.run([sys.executable, "-m", "pipeline.dag", "--check"], cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def _instances(stages: dict):
    """(stage name, cmd, deps, outs) of every stage instance, foreach expanded."""
    for name, stage in stages.items():
        if "foreach" not in stage:
            outs = [next(iter(o)) for o in stage.get("outs", [])]
            if name == "record":  # no outs in the lock (see pipeline/record.py): it owns recordings/
                outs += ["recordings"]
            yield name, stage["cmd"], stage["deps"], outs
            continue
        for item in stage["foreach"]:
            do = stage["do"]

            def sub(s: str, item: str = item) -> str:
                return s.replace("${item}", item)

            outs = [sub(next(iter(o))) for o in do["outs"] + do.get("metrics", [])]
            if "results/code/record.txt" in do["deps"]:  # a chain that records: it writes recordings/ too
                outs += ["recordings"]
            yield f"{name}@{item}", sub(do["cmd"]), [sub(d) for d in do["deps"]], outs


def _declared(path: str, deps: list[str]) -> bool:
    return any(path == d or path.startswith(d.rstrip("/") + "/") for d in deps)


def test_every_stage_imports_and_opens_only_declared_files(tmp_path: Path):
    work = tmp_path / "work"
    work.mkdir()
    (work / "params.yaml").write_text(yaml.safe_dump(TINY, sort_keys=False))
    (work / "claims.yaml").write_text(yaml.safe_dump(CLAIMS))
    (tmp_path / "tracer.py").write_text(TRACER)
    stages = dag_stages(TINY)  # dvc.yaml's and record/dvc.yaml's
    fingerprinted = {f"results/code/{group}.txt": code_files(*modules) for group, modules in groups(TINY).items()}
    env = {**os.environ, "PYTHONPATH": str(ROOT), "CI": "1"}
    tracked = set(
        subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    )
    tracked |= {p.relative_to(ROOT).as_posix() for d in ("latent", "pipeline") for p in (ROOT / d).rglob("*.py")}
    undeclared = {}
    ran = 0
    for name, cmd, deps, outs in _instances(stages):
        # the code a stage depends on through its results/code/<group>.txt
        deps = deps + [f for d in deps for f in fingerprinted.get(d, [])]
        argv = cmd.split()[2:]  # "python -m pipeline.x ARG"
        trace = tmp_path / f"{name}.json"
        proc = subprocess.run(
            [sys.executable, str(tmp_path / "tracer.py"), *argv],
            cwd=work,
            env={**env, "TRACE_OUT": str(trace)},
            capture_output=True,
            text=True,
        )
        assert proc.returncode == 0, f"{name}: {proc.stderr}"
        ran += 1
        seen = json.loads(trace.read_text())
        files = set()
        for path in seen["opened"] + seen["modules"]:
            p = Path(path)
            if "__pycache__" in p.parts or not p.is_file():
                continue
            if p.is_relative_to(work):
                files.add(p.relative_to(work).as_posix())
            elif p.is_relative_to(ROOT) and p.relative_to(ROOT).as_posix() in tracked:  # project files, not .venv
                files.add(p.relative_to(ROOT).as_posix())
        owned = [o for o in outs if o == "recordings"]
        stage = stages[name.split("@")[0]]
        # only a stage naming params.yaml keys may read it (the others read the validated copies)
        names_params = bool(stage.get("params") or stage.get("do", {}).get("params"))
        missing = sorted(
            f
            for f in files
            if f not in outs
            and not (f == "params.yaml" and names_params)
            and not _declared(f, deps)
            and not _declared(f, owned)
        )
        if missing:
            undeclared[name] = missing
        if name == "chain-steps@t-steps":  # the check can fail: without one of its deps the stage is flagged
            fewer = [d for d in deps if d not in ("pipeline/kinds/_curves.py", "latent/world/maps/blocking.txt")]
            assert {"pipeline/kinds/_curves.py", "latent/world/maps/blocking.txt"} <= {
                f for f in files if f not in outs and not _declared(f, fewer)
            }
    assert ran == 4 + 7  # code, validate, record, report; the chain of each of the seven kinds' experiment
    assert not undeclared, f"stages use files their deps do not list: {str(undeclared)[:2000]}"


def test_no_analysis_stage_runs_recording_code():
    """Only the record step's closure holds latent/recording/*: an edit to the recording code
    re-runs no simulate, aggregate or plot step (the chains of recorded experiments run their
    record step only), and no validate or report stage."""
    from pipeline.experiments import load_params

    found = {
        group: [f for f in code_files(*modules) if f.startswith("latent/recording/")]
        for group, modules in groups(load_params(ROOT / "params.yaml")).items()
    }
    assert found.pop("record"), "the record stage runs the recording code"
    assert not any(found.values()), {g: fs for g, fs in found.items() if fs}


def test_editing_a_figure_constant_marks_the_plot_stages_changed(tmp_path: Path):
    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
    bin_dir = str(Path(sys.executable).parent)
    env = {
        **os.environ,
        "DVC_NO_ANALYTICS": "1",
        "PATH": bin_dir + os.pathsep + os.environ["PATH"],
        "PYTHONPATH": str(clone),
    }

    def dvc(*args: str) -> subprocess.CompletedProcess:
        out = subprocess.run([str(Path(bin_dir) / "dvc"), *args], cwd=clone, capture_output=True, text=True, env=env)
        assert out.returncode == 0, out.stderr
        return out

    def changed_code_deps() -> dict[str, list[str]]:
        dvc("repro", "--single-item", "code")  # rewrites the fingerprints from the clone's sources
        status = json.loads(dvc("status", "--json").stdout or "{}")
        return {
            stage: [
                d
                for entry in entries
                if isinstance(entry, dict)
                for d in entry.get("changed deps", {})
                if d.startswith("results/code/")
            ]
            for stage, entries in status.items()
        }

    before = changed_code_deps()
    figures = clone / "latent/plots/style.py"  # the figures' style (pipeline/figures.py imports it)
    text = figures.read_text()
    assert '"Dyna-Q": "tab:orange"' in text
    figures.write_text(text.replace('"Dyna-Q": "tab:orange"', '"Dyna-Q": "tab:purple"'))
    after = changed_code_deps()
    # each kind's chain stage is in chains/<kind>/dvc.yaml, with its lock beside it (pipeline/dag.py)
    chains = [
        f"{lock.parent.relative_to(clone).as_posix()}/dvc.yaml:{s}"
        for lock in sorted((clone / "chains").glob("*/dvc.lock"))
        for s in yaml.safe_load(lock.read_text())["stages"]
    ]
    assert chains, "chains/*/dvc.lock hold no chain stages"
    assert not [s for s in yaml.safe_load((clone / "dvc.lock").read_text())["stages"] if s.startswith("chain-")]
    for stage in chains:  # every chain draws: its plot step's fingerprint changed (and it runs again)
        kind = stage.split(":")[1].split("@")[0].removeprefix("chain-")
        assert f"results/code/plot-{kind}.txt" in (after.get(stage) or []), (stage, after.get(stage))
        assert not before.get(stage), (stage, before.get(stage))
    # a stage whose code does not include the figures is not touched
    assert not after.get("validate") or "latent/plots/style.py" in (clone / "results/code/validate.txt").read_text()
