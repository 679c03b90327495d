"""What the curve kinds (``steps``, ``episodes``, ``latent``) share: the metrics header, the
cumulative-reward band that recordings draw, and the curve figure of the paper and the book."""

from __future__ import annotations

import numpy as np
import pandas as pd

from latent.analysis.measures import DEFINITIONS, cumulative
from latent.plots.curves import CURVE_POINTS, draw_curves, step_grid
from pipeline.estimates import Estimates
from pipeline.experiments import Experiment
from pipeline.figures import figure, save

__all__ = ["CURVE_POINTS", "cumulative_band", "cumulative_table", "header", "plot_curves", "step_grid"]


def header(exp: Experiment, est: Estimates) -> dict:
    return {
        "experiment": exp.name,
        "title": exp.title,
        "kind": exp.kind,
        "maze": exp.maze,
        "runs": exp.curves[0].config.runs,
        "switch_step": exp.switch_step,
        "bootstrap": {"resamples": est.resamples, "level": 0.95},
        "definitions": DEFINITIONS,
    }


def cumulative_band(label: str, cum: np.ndarray, est: Estimates) -> pd.DataFrame:
    """One curve's mean cumulative reward over runs with its 95% band, on its :func:`step_grid`."""
    steps = step_grid(cum.shape[1])
    band = est.band(cum[:, steps - 1], label, "cumulative")
    return pd.DataFrame({"curve": label, "step": steps, **{k: band[k] for k in ("mean", "low", "high")}})


def cumulative_table(runs, est: Estimates) -> pd.DataFrame:
    return pd.concat([cumulative_band(label, cumulative(runs[label]), est) for label in runs], ignore_index=True)


def plot_curves(curves: pd.DataFrame, metrics: dict, out_png, out_svg) -> None:
    """Cumulative reward against time steps with a dashed line at the switch (paper Figs 5-6,
    book Figs 8.4-8.5), or steps per episode against episodes (book Fig 8.2); bands are 95%
    bootstrap intervals over runs."""
    with figure((6.4, 4.2)) as fig:
        draw_curves(
            fig.subplots(),
            curves,
            title=f"{metrics['title']}\n{metrics['runs']} runs; bands: 95% bootstrap intervals over runs",
            switch_step=metrics.get("switch_step"),
            shortest_path=metrics["shortest_path"]["before"] if "episode" in curves.columns else None,
        )
        fig.tight_layout()
        save(fig, out_png, out_svg)
