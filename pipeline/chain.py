"""Stage ``chain``: one experiment's whole chain in one process: simulate -> aggregate -> plot, then
record (a kind with ``RECORDED``), each step run only when its own inputs changed.

One DVC stage per experiment, not one per step (issue 21): each DVC stage costs DVC its hashing and
a rewrite of ``dvc.lock``, and each process its start-up and imports (pandas, matplotlib, numba's
compiled agents loaded from disk), which together cost more than most steps. The steps keep their
own granularity here: before a step runs, the SHA-256 of its inputs is compared with the one
``results/<experiment>/steps.json`` holds from the step's last run, and the step is skipped when
they are equal and every file it wrote is still there with the SHA-256 it had. A step's inputs are
exactly what the step stage read when it was a DVC stage of its own:

========== ==============================================================================
simulate   ``results/code/simulate-<kind>.txt``, ``experiments.<name>``
aggregate  ``results/code/aggregate-<kind>.txt``, ``experiments.<name>``, ``bootstrap``, ``runs.json``
plot       ``results/code/plot-<kind>.txt``, ``experiments.<name>``, ``curves.csv``, ``metrics.json``
           (and ``claims.yaml`` for a kind whose figure marks its claim, ``PLOT_CLAIM``)
record     :func:`pipeline.record.inputs_digest` (its ``.rrd.inputs`` sidecar, as ``record --stale``)
========== ==============================================================================

and every step's inputs also hold ``results/code/chain.txt`` (this module's closure). So a changed
bootstrap seed re-aggregates and redraws without touching the runs; a changed figure redraws
without re-aggregating when the aggregate's code did not change; a simulation whose ``runs.json``
comes out the same bytes leaves the aggregate alone. The DVC stage's deps are the union of its
steps' (``pipeline/dag.py``), so DVC runs it whenever any step might have to run, and
``tests/test_dag.py``'s audit checks the union. ``--force`` runs every step.

The step modules are imported by name (as the stages import kinds), so this module's own import
closure, and with it the fingerprint every step's inputs hold, is small; the record step's code is
imported only by the experiments that have a recording.

The params are the validate stage's copy, ``results/params/<experiment>.yaml`` (params.yaml's
``bootstrap`` and this experiment, :mod:`pipeline.validate`), the stage's DVC dep.

    python -m pipeline.chain EXPERIMENT [--force]
"""

from __future__ import annotations

import hashlib
import importlib
import json
import resource
import time
from pathlib import Path

from latent.common.errors import ConfigError
from pipeline import kinds
from pipeline.common import RESULTS, params_copy, stage_main, write_text
from pipeline.experiments import experiment_from_argv, load_params

STAMPS = "steps.json"
CODE = RESULTS / "code"
CLAIMS = Path("claims.yaml")


STEP_SECONDS: dict[str, dict[str, float]] = {}  # this process's steps that ran: wall and CPU seconds


def _cpu() -> float:
    """CPU seconds (user + sys) of this process's threads and of the children it waited for."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _digest(*parts) -> str:
    """SHA-256 of files (their bytes; a missing one by its name) and JSON-able values."""
    h = hashlib.sha256()
    for part in parts:
        if isinstance(part, Path):
            h.update(part.read_bytes() if part.exists() else b"missing " + str(part).encode())
        else:
            h.update(json.dumps(part, sort_keys=True, default=str).encode())
        h.update(b"\0")
    return h.hexdigest()


def step_inputs(step: str, name: str, kind, params: dict) -> str:
    """The SHA-256 of what ``step`` of experiment ``name`` reads (the table of the module docstring)."""
    raw, folder, kind_name = params["experiments"][name], RESULTS / name, params["experiments"][name]["kind"]
    common = (step, CODE / "chain.txt", CODE / f"{step}-{kind_name}.txt", raw)
    if step == "simulate":
        return _digest(*common)
    if step == "aggregate":
        return _digest(*common, params.get("bootstrap"), folder / "runs.json")
    if step == "plot":
        claims = (CLAIMS,) if getattr(kind, "PLOT_CLAIM", False) else ()
        return _digest(*common, folder / "curves.csv", folder / "metrics.json", *claims)
    raise ValueError(step)


class Stamps:
    """``results/<experiment>/steps.json``: per step, the SHA-256 of its inputs and of every file it
    wrote, at its last run (written after each step, atomically)."""

    def __init__(self, path: Path):
        self.path = path
        try:
            self.data = json.loads(path.read_text()) if path.exists() else {}
        except ValueError:  # a damaged stamp file: every step runs again
            self.data = {}

    def current(self, step: str, inputs: str) -> bool:
        entry = self.data.get(step)
        if not isinstance(entry, dict) or entry.get("inputs") != inputs or not entry.get("outputs"):
            return False
        return all(Path(p).is_file() and _sha(Path(p)) == sha for p, sha in entry["outputs"].items())

    def set(self, step: str, inputs: str, outputs: list[Path]) -> None:
        self.data[step] = {"inputs": inputs, "outputs": {p.as_posix(): _sha(p) for p in outputs}}
        write_text(self.path, json.dumps(self.data, indent=1, sort_keys=True) + "\n")


def run_chain(
    name: str, params: dict, force: bool = False, seconds: dict | None = None, cpu: dict | None = None
) -> dict[str, str]:
    """Run the steps of experiment ``name`` that are not current; returns ``{step: "ran" | "current"}``
    (and, into ``seconds`` and ``cpu``, the wall and CPU seconds of each step that ran: CPU is
    user + sys of this process's threads and of the processes it waited for)."""
    seconds = {} if seconds is None else seconds
    cpu = {} if cpu is None else cpu
    exp = experiment_from_argv([name], "chain", params)
    kind = kinds.get(exp.kind)
    stamps = Stamps(RESULTS / name / STAMPS)
    done: dict[str, str] = {}
    for step in ("simulate", "aggregate", "plot"):
        inputs = step_inputs(step, name, kind, params)
        if not force and stamps.current(step, inputs):
            done[step] = "current"
            continue
        t0, c0 = time.perf_counter(), _cpu()
        module = importlib.import_module(f"pipeline.{step}")
        outputs = module.run(exp, params) if step == "aggregate" else module.run(exp)
        stamps.set(step, inputs, outputs)
        done[step], seconds[step], cpu[step] = "ran", time.perf_counter() - t0, _cpu() - c0
    if kind.RECORDED:
        record = importlib.import_module("pipeline.record")
        raw = params["experiments"][name]
        if force or not record.is_current(name, raw):
            t0, c0 = time.perf_counter(), _cpu()
            record.record_one(exp, raw)
            done["record"], seconds["record"], cpu["record"] = "ran", time.perf_counter() - t0, _cpu() - c0
        else:
            done["record"] = "current"
    return done


def main(argv: list[str]) -> None:
    force = "--force" in argv
    names = [a for a in argv if a != "--force"]
    if len(names) != 1 or any(a.startswith("-") for a in names):
        raise ConfigError("usage: python -m pipeline.chain EXPERIMENT [--force]")
    seconds: dict[str, float] = {}
    cpu: dict[str, float] = {}
    done = run_chain(names[0], load_params(params_copy(names[0])), force, seconds, cpu)  # the validated copy
    print(
        f"{names[0]}: "
        + ", ".join(
            f"{step} {state}" + (f" ({seconds[step]:.1f} s, {cpu[step]:.1f} s CPU)" if step in seconds else "")
            for step, state in done.items()
        )
    )
    STEP_SECONDS.update({step: {"wall": seconds[step], "cpu": cpu[step]} for step in seconds})


if __name__ == "__main__":
    stage_main(main)
