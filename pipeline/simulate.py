"""Stage ``simulate``: every curve of one experiment -> ``results/<experiment>/runs.parquet``.

Tidy, raw, per run and per step: ``curve, agent, group, run, step, state, action, reward,
next_state, episode`` (``step`` 1-based; runs of an episode protocol have their own lengths).
Nothing is averaged here. Results come from the library's cache when present (``latent run`` and
the pipeline share it), so DVC deleting this stage's outputs costs no recomputation.

    python -m pipeline.simulate EXPERIMENT
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from latent.cache import cached_simulate
from latent.progress import run_progress
from latent.simulate import RunResult
from pipeline.common import RESULTS, atomic_write, stage_main
from pipeline.experiments import Experiment, experiment_from_argv


COLUMNS = ("state", "action", "reward", "next_state", "episode")


def tidy(labels: list[tuple[str, str, str | None]], results: list[RunResult]) -> pd.DataFrame:
    """One row per (curve, run, step), padding dropped; ``labels[i]`` = (curve, agent, group) of
    ``results[i]``. The label columns are categorical, built from codes (no string work per row)."""
    parts: dict[str, list[np.ndarray]] = {name: [] for name in ("code", "run", "step", *COLUMNS)}
    for code, result in enumerate(results):
        mask = result.states >= 0
        runs, steps = np.nonzero(mask)
        parts["code"].append(np.full(len(runs), code, dtype=np.int16))
        parts["run"].append(runs.astype(np.int32))
        parts["step"].append((steps + 1).astype(np.int32))
        for name, array in zip(COLUMNS, (result.states, result.actions, result.rewards, result.next_states,
                                         result.episodes)):
            parts[name].append(array[mask])
    code = np.concatenate(parts["code"])

    def category(i: int) -> pd.Categorical:
        names = [label[i] or "" for label in labels]
        uniques = list(dict.fromkeys(names))
        return pd.Categorical.from_codes(np.array([uniques.index(n) for n in names], dtype=np.int16)[code], uniques)

    return pd.DataFrame({"curve": category(0), "agent": category(1), "group": category(2),
                         **{name: np.concatenate(parts[name]) for name in ("run", "step", *COLUMNS)}})


def simulate_experiment(experiment: Experiment, progress=None) -> tuple[pd.DataFrame, dict]:
    """All curves of ``experiment`` as one tidy frame, plus how many came from the cache."""
    results, hits = [], 0
    for curve in experiment.curves:
        result, hit = cached_simulate(curve.config, progress=progress)
        hits += hit
        results.append(result)
    labels = [(c.label, c.agent_label, c.group) for c in experiment.curves]
    return tidy(labels, results), {"curves": len(experiment.curves), "cache_hits": hits}


def write_results(frame: pd.DataFrame, folder: Path) -> Path:
    path = folder / "runs.parquet"
    atomic_write(path, lambda tmp: frame.to_parquet(tmp, index=False))
    return path


def main(argv: list[str]) -> None:
    experiment = experiment_from_argv(argv, "simulate")
    total = sum(c.config.runs for c in experiment.curves)
    with run_progress(total, experiment.name) as progress:
        frame, info = simulate_experiment(experiment, progress)
    path = write_results(frame, RESULTS / experiment.name)
    print(f"{experiment.name}: {info['curves']} curves ({info['cache_hits']} from cache), {len(frame)} rows -> {path}")


if __name__ == "__main__":
    stage_main(main)
