"""Experiment kinds: one module per kind, chosen by the ``kind:`` key of an experiment in params.yaml.

A kind module ``pipeline/kinds/<kind>.py`` (``-`` in the kind's name is ``_`` in the file's) is a
plug-in with this contract, and nothing else in the pipeline knows a kind by name:

``parse(name, raw, where) -> Experiment``
    Validate the experiment's keys (one-line :class:`~latent.common.errors.ConfigError` naming the key;
    ``where`` is the key's path so far) and expand it into curves, one RunConfig each
    (:func:`pipeline.experiments.parse_agent_curves` is the common schema).
``aggregate(exp, runs, est) -> (tables, metrics)``
    ``runs`` maps each curve label to its raw :class:`latent.analysis.measures.CurveRuns` (loaded on demand);
    ``est`` is a :class:`pipeline.estimates.Estimates` (seeded bootstrap intervals). ``tables`` maps a
    name to a DataFrame written as ``results/<exp>/<name>.csv`` and must hold ``"curves"`` (the
    figure's table); ``metrics`` is written as ``results/<exp>/metrics.json``.
``plot(exp, curves, metrics, out_png, out_svg)``
    Draw ``figures/<exp>.png`` and ``.svg`` from the ``curves`` table and the metrics.
``report(metrics, context) -> {experiment: markdown}``
    The REPORT.md sections of this kind's experiments (``metrics`` maps each to its metrics.json),
    each placed where its key stands in params.yaml; ``context`` is a
    :class:`pipeline.report.Context` (claims from claims.yaml, every experiment's metrics); a
    claim is judged by :mod:`pipeline.claims`, in its one vocabulary.
``TABLES``
    The names of the tables ``aggregate`` writes (the aggregate stage's outputs in dvc.yaml).
``RECORDED``
    True when the ``record`` stage writes a recording of the experiment (it needs the
    ``cumulative`` table).

Optional:

``claim_targets(exp) -> pipeline.claims.Targets``
    What a claim of claims.yaml on this experiment may name: its curves (a check's ``a`` and
    ``b``), the metrics ``aggregate`` gives each of them (a dotted path for a nested one,
    ``index.index_vs_hr``), or, for a sweep, its grid (every point is asked; ``than`` names a
    point). The validate stage refuses a claim that names anything else with one line; a kind
    without the function takes no claims. The report judges the claim with
    :mod:`pipeline.claims` (``claim_lines``, ``check_line``, ``judge_points``), never by itself.
``claim_table(metrics) -> {curve: {metric: interval}}``
    The table of ``metrics.json`` a claim's curves and metrics are looked up in (default
    ``metrics["agents"]``): the report judges against it, and the report stage writes the intervals
    each check compares into ``metrics/<experiment>.json`` (:mod:`pipeline.headline`).
``PLOT_CLAIM``
    True when the figure marks the verdicts of the experiment's claim (the sweep's hatched cells):
    the plot stage then calls ``plot(..., claim=<the Claim or None>)`` and dvc.yaml lists
    claims.yaml among the kind's plot deps. Default False (the figure shows numbers only).
``recorded_curves(exp) -> tuple of curve labels``
    The curves the recording shows (default: every curve); each needs its band in the
    ``cumulative`` table.
``story_runs(exp, runs) -> {curve label: [(run, outcome text)]}``
    The runs of each curve the recording shows (``runs`` as for ``aggregate``), chosen by a per-run
    outcome (:mod:`latent.analysis.outcomes`); the text names the run and the outcome (``"run 17:
    did not adapt"``) and becomes its label in the viewer. The aggregate stage calls it once and
    writes the choice into ``metrics.json`` as ``recorded_runs`` (``{curve: [{"run", "outcome"}]}``);
    the record stage reads it from there. Run 0 is recorded under ``agents/<curve>``, any other run
    ``r`` under ``agents/<curve>/runs/<r>``; the first run of a curve carries the mean of all runs
    with its band. A curve left out (or a kind without the function) is recorded by its run 0. The
    kind should name the chosen runs in its report (``metrics["recorded_runs"]``), so a reader can
    open them.
"""

from __future__ import annotations

import importlib
import re
from pathlib import Path
from types import ModuleType

from latent.common.errors import ConfigError

CONTRACT = ("parse", "aggregate", "plot", "report", "TABLES", "RECORDED")
_NAME = re.compile(r"^[a-z][a-z0-9]*(-[a-z0-9]+)*$")


def module_name(kind: str) -> str:
    return f"pipeline.kinds.{kind.replace('-', '_')}"


def module_path(kind: str) -> Path:
    return Path(__file__).with_name(f"{kind.replace('-', '_')}.py")


def available() -> list[str]:
    """The kinds that exist (one module each)."""
    return sorted(p.stem.replace("_", "-") for p in Path(__file__).parent.glob("*.py") if not p.stem.startswith("_"))


def get(kind, where: str = "kind") -> ModuleType:
    """The module of ``kind``; an unknown kind or a module that breaks the contract is one line."""
    if not isinstance(kind, str) or not _NAME.match(kind) or not module_path(kind).is_file():
        raise ConfigError(f"{where}: unknown kind {kind!r} (expected one of {', '.join(available())})")
    module = importlib.import_module(module_name(kind))
    missing = [name for name in CONTRACT if not hasattr(module, name)]
    if missing:
        raise ConfigError(f"{where}: kind {kind!r} ({module_path(kind).name}) lacks {', '.join(missing)}")
    return module
