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
from latent.errors import ConfigError
from latent.progress import run_progress
from latent.simulate import RunResult
from pipeline.common import RESULTS, atomic_write, stage_main
from pipeline.experiments import Experiment, load_experiments, load_params


def tidy(curve_label: str, agent_label: str, group: str | None, result: RunResult) -> pd.DataFrame:
    """One row per (run, step) of one curve, padding dropped."""
    mask = result.states >= 0
    runs, steps = np.nonzero(mask)
    return pd.DataFrame({
        "curve": curve_label,
        "agent": agent_label,
        "group": group or "",
        "run": runs.astype(np.int32),
        "step": (steps + 1).astype(np.int32),
        "state": result.states[mask],
        "action": result.actions[mask],
        "reward": result.rewards[mask],
        "next_state": result.next_states[mask],
        "episode": result.episodes[mask],
    })


def simulate_experiment(experiment: Experiment, progress=None) -> tuple[pd.DataFrame, dict]:
    """All curves of ``experiment`` as one tidy frame, plus how many came from the cache."""
    frames, hits = [], 0
    for curve in experiment.curves:
        result, hit = cached_simulate(curve.config, progress=progress)
        hits += hit
        frames.append(tidy(curve.label, curve.agent_label, curve.group, result))
    frame = pd.concat(frames, ignore_index=True)
    for name in ("curve", "agent", "group"):
        frame[name] = frame[name].astype("category")
    return frame, {"curves": len(experiment.curves), "cache_hits": hits}


def write_results(frame: pd.DataFrame, folder: Path) -> Path:
    path = folder / "runs.parquet"
    atomic_write(path, lambda tmp: frame.to_parquet(tmp, index=False))
    return path


def main(argv: list[str]) -> None:
    if len(argv) != 1:
        raise ConfigError("usage: python -m pipeline.simulate EXPERIMENT")
    experiments = load_experiments(load_params())
    if argv[0] not in experiments:
        raise ConfigError(f"params.yaml: experiments.{argv[0]}: no such experiment")
    experiment = experiments[argv[0]]
    total = sum(c.config.runs for c in experiment.curves)
    with run_progress(total, experiment.name) as progress:
        frame, info = simulate_experiment(experiment, progress)
    path = write_results(frame, RESULTS / experiment.name)
    print(f"{experiment.name}: {info['curves']} curves ({info['cache_hits']} from cache), {len(frame)} rows -> {path}")


if __name__ == "__main__":
    stage_main(main)
