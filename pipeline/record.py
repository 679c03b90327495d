"""Stage ``record``: the runs that tell an experiment's story -> ``recordings/<experiment>.rrd``:
run 0 of every curve, or the runs the kind's optional ``story_runs`` chose by their outcome
(:mod:`pipeline.kinds`; chosen once, by the aggregate stage, and read here from ``metrics.json``'s
``recorded_runs``), each under its own entity path (see :mod:`latent.recording`) and labelled with
its run index and outcome.

Built from the raw arrays of the runner (run 0 re-simulated alone with Q snapshots: same streams,
same steps), logged in bulk; the mean over all runs with its band is the aggregate stage's
``cumulative.csv``. Only kinds with ``RECORDED = True`` have recordings.

    python -m pipeline.record EXPERIMENT   # one recording
    python -m pipeline.record --stale      # the DVC stage: every recording that is missing or stale

Beside each recording, ``recordings/<experiment>.rrd.inputs`` holds the SHA-256 of what it was
built from (the record code's fingerprint, the experiment's params, its ``cumulative.csv`` and
its chosen runs);
``--stale`` rebuilds a recording whose file is missing or whose inputs differ, so DVC can run it
on every reproduction without keeping a hash of the recording (its bytes differ on every run:
Rerun's ids are time-based) in the committed dvc.lock.
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path
from typing import TYPE_CHECKING

from latent.common.errors import ConfigError
from pipeline.common import RECORDINGS, RESULTS, atomic_write, params_copy, read_yaml, stage_main, write_text

if TYPE_CHECKING:
    import pandas as pd

    from pipeline.experiments import Experiment

CODE_FINGERPRINT = RESULTS / "code" / "record.txt"


def record_experiment(exp: Experiment, path, cumulative: pd.DataFrame, chosen: dict[str, list[dict]]) -> None:
    """``cumulative`` is the aggregate stage's band table (curve, step, mean, low, high); ``chosen``
    its ``recorded_runs`` (``{curve: [{"run", "outcome"}]}``; a curve left out shows run 0). A kind
    with ``recorded_curves(exp)`` records those curves only (``momennejad``: not the learning
    curve, the first phase of every condition's run). A graph world is drawn as a graph
    (:mod:`latent.recording.graph_writer`), each run on its own curve's graph."""
    import numpy as np

    from latent.recording.from_config import record, trace_for
    from latent.recording.trace import run_label
    from pipeline import kinds

    only = getattr(kinds.get(exp.kind), "recorded_curves", None)
    shown = set(only(exp)) if only is not None else None
    traces = []
    for c in exp.curves:
        if shown is not None and c.label not in shown:
            continue
        rows = cumulative[cumulative["curve"] == c.label].sort_values("step")
        # The band is estimated on a step grid; the viewer draws it per step, straight between.
        every_step = np.arange(1, int(rows["step"].max()) + 1)
        band = {k: np.interp(every_step, rows["step"], rows[k]) for k in ("mean", "low", "high")}
        picks = [(p["run"], p["outcome"]) for p in chosen.get(c.label) or []] or [(0, None)]
        for i, (r, text) in enumerate(picks):
            traces.append(
                trace_for(
                    c.config,
                    c.label if r == 0 else run_label(c.label, r),
                    r,
                    band=band if i == 0 else None,
                    outcome=text,
                    with_band=False,
                )
            )
    record(path, exp.maze, exp.switch_step, traces)


def chosen_runs(name: str) -> dict[str, list[dict]]:
    """The runs the aggregate stage chose for the recording (``metrics.json``'s ``recorded_runs``)."""
    return json.loads((RESULTS / name / "metrics.json").read_text()).get("recorded_runs") or {}


def inputs_digest(name: str, raw: dict) -> str:
    """SHA-256 of what the recording of experiment ``name`` is built from."""
    h = hashlib.sha256(json.dumps(raw, sort_keys=True, default=str).encode())
    for path in (CODE_FINGERPRINT, RESULTS / name / "cumulative.csv"):
        h.update(path.read_bytes() if path.exists() else b"missing " + str(path).encode())
    metrics = RESULTS / name / "metrics.json"
    h.update(json.dumps(chosen_runs(name), sort_keys=True).encode() if metrics.exists() else b"no metrics.json")
    return h.hexdigest()


def sidecar(name: str) -> Path:
    return RECORDINGS / f"{name}.rrd.inputs"


def is_current(name: str, raw: dict) -> bool:
    """The recording of ``name`` exists and was built from what it would be built from now."""
    out, side = RECORDINGS / f"{name}.rrd", sidecar(name)
    return out.exists() and side.exists() and side.read_text().strip() == inputs_digest(name, raw)


def record_one(exp: Experiment, raw: dict) -> None:
    import pandas as pd

    out = RECORDINGS / f"{exp.name}.rrd"
    t0 = time.perf_counter()
    cumulative = pd.read_csv(RESULTS / exp.name / "cumulative.csv")
    chosen = chosen_runs(exp.name)
    atomic_write(out, lambda tmp: record_experiment(exp, tmp, cumulative, chosen))
    write_text(sidecar(exp.name), inputs_digest(exp.name, raw) + "\n")
    print(f"{exp.name}: {out} ({out.stat().st_size / 1e6:.1f} MB, {time.perf_counter() - t0:.2f} s)")


def record_stale(params: dict, names: list[str] | None = None) -> list[str]:
    """Rebuild every recording that is missing or whose inputs changed (of ``names``, or of every
    experiment whose kind is RECORDED); returns their names."""
    experiments = params["experiments"]
    if names is None:
        from pipeline import kinds

        names = [n for n, raw in experiments.items() if kinds.get(raw["kind"]).RECORDED]
    built = []
    for name in names:
        if name not in experiments:
            raise ConfigError(f"params.yaml: experiments.{name}: no such experiment (run `python -m pipeline.dag`)")
        raw = experiments[name]
        if is_current(name, raw):
            continue
        from pipeline.experiments import parse_experiment

        record_one(parse_experiment(name, raw, "params.yaml: experiments."), raw)
        built.append(name)
    return built


def main(argv: list[str]) -> None:
    if argv[:1] == ["--stale"]:
        if argv[1:]:  # as dvc.yaml runs it: each experiment's validated params (pipeline.validate)
            copies = [read_yaml(params_copy(name)) for name in argv[1:]]
            params = {"experiments": {k: v for c in copies for k, v in c["experiments"].items()}}
        else:
            params = read_yaml("params.yaml")
        built = record_stale(params, argv[1:] or None)
        print(f"recordings: {len(built)} rebuilt" + (f" ({', '.join(built)})" if built else ", all up to date"))
        return
    from pipeline import kinds
    from pipeline.experiments import experiment_from_argv, load_params

    exp = experiment_from_argv(argv, "record")
    if not kinds.get(exp.kind).RECORDED:
        raise ConfigError(f"experiments.{exp.name}: kind {exp.kind!r} has no recording")
    record_one(exp, load_params()["experiments"][exp.name])


if __name__ == "__main__":
    stage_main(main)
