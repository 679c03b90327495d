"""Stage ``aggregate``: an experiment's raw runs -> ``results/<experiment>/<table>.csv`` (the
kind's tables: ``curves`` is the figure's) and ``metrics.json``, by the experiment's kind.

Every interval is a percentile bootstrap over runs whose Generator is seeded from
``bootstrap.seed``, the experiment, the curve and the measure's name (:mod:`pipeline.estimates`).
A kind with ``story_runs`` (:mod:`pipeline.kinds`) has its chosen runs written into the metrics as
``recorded_runs`` (``{curve: [{"run", "outcome"}]}``), computed here once from the runs this stage
has loaded: the record stage reads them from ``metrics.json``.

    python -m pipeline.aggregate EXPERIMENT
"""

from __future__ import annotations

import json
from pathlib import Path

from pipeline import kinds
from pipeline.common import RESULTS, finite, reuse_freed_memory, stage_main, write_text
from pipeline.estimates import Estimates
from pipeline.experiments import bootstrap_settings, experiment_from_argv, load_params
from pipeline.runs import MANIFEST, CurveRunsMap


def recorded_runs(kind, exp, runs) -> dict[str, list[dict]]:
    """The kind's ``story_runs`` as JSON (``{}`` for a kind without one, or when it chooses none)."""
    story = getattr(kind, "story_runs", None)
    chosen = story(exp, runs) if story is not None else {}
    return {label: [{"run": int(r), "outcome": text} for r, text in picks] for label, picks in chosen.items()}


def run(exp, params: dict) -> list[Path]:
    """The step: the kind's tables and ``metrics.json`` of ``exp``; returns the files written."""
    reuse_freed_memory()
    resamples, seed = bootstrap_settings(params)
    folder = RESULTS / exp.name
    runs = CurveRunsMap(exp, folder / MANIFEST)
    kind = kinds.get(exp.kind)
    tables, metrics = kind.aggregate(exp, runs, Estimates(resamples, seed, exp.name))
    chosen = recorded_runs(kind, exp, runs)
    if chosen:
        metrics["recorded_runs"] = chosen
    written = []
    for name, table in tables.items():
        written.append(folder / f"{name}.csv")
        write_text(written[-1], table.to_csv(index=False, float_format="%.6g"))
    written.append(folder / "metrics.json")
    write_text(written[-1], json.dumps(finite(metrics), indent=2, allow_nan=False) + "\n")
    print(f"{exp.name}: {len(tables['curves'])} curve points, tables {', '.join(tables)}")
    return written


def main(argv: list[str]) -> None:
    params = load_params()
    run(experiment_from_argv(argv, "aggregate", params), params)


if __name__ == "__main__":
    stage_main(main)
