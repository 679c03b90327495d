"""Stage ``plot``: ``curves.csv`` -> ``figures/<experiment>.png`` and ``.svg`` (matplotlib).

Axes and legends follow the paper and the book: cumulative reward against time steps with a
dashed line at the switch (paper Figs 5-6, book Figs 8.4-8.5); steps per episode against episodes
(book Fig 8.2). Bands are 95% bootstrap intervals over runs.

    python -m pipeline.plot EXPERIMENT
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from pipeline.common import FIGURES, RESULTS, stage_main
from pipeline.experiments import experiment_from_argv
from pipeline.figures import AGENT_COLOURS, figure, save


def plot_experiment(curves: pd.DataFrame, metrics: dict, out_png: Path, out_svg: Path) -> None:
    with figure((6.4, 4.2)) as fig:
        _draw(fig.subplots(), curves, metrics)
        fig.tight_layout()
        save(fig, out_png, out_svg)


def _draw(ax, curves: pd.DataFrame, metrics: dict) -> None:
    x = "step" if "step" in curves.columns else "episode"
    for label, df in curves.groupby("curve", sort=False):
        (line,) = ax.plot(df[x], df["mean"], label=label, lw=1.6, color=AGENT_COLOURS.get(label))
        ax.fill_between(df[x], df["low"], df["high"], color=line.get_color(), alpha=0.2, lw=0)
    if x == "step":
        ax.set_xlabel("Time steps")
        ax.set_ylabel("Cumulative reward")
        if metrics.get("switch_step"):
            ax.axvline(metrics["switch_step"], color="0.4", ls="--", lw=1)
            ax.annotate("maze changes", (metrics["switch_step"], ax.get_ylim()[1] * 0.95), xytext=(4, 0),
                        textcoords="offset points", fontsize=8, color="0.3")
        ax.set_xlim(0, curves[x].max())
        ax.set_ylim(bottom=0)
        ax.legend(loc="upper left", frameon=False)
    else:
        ax.set_xlabel("Episodes")
        ax.set_ylabel("Steps per episode")
        optimum = metrics["shortest_path"]["before"]
        ax.axhline(optimum, color="0.5", ls=":", lw=1)
        ax.annotate(f"shortest path ({optimum})", (curves[x].max(), optimum), xytext=(-4, 4), textcoords="offset points",
                    ha="right", fontsize=8, color="0.3")
        ax.set_xlim(2, curves[x].max())  # as in the book: episode 1 is the same random walk for all
        ax.set_ylim(optimum - 4, min(800, curves.loc[curves[x] >= 2, "high"].max() * 1.05))
        ax.legend(loc="upper right", frameon=False)
    ax.set_title(f"{metrics['title']} ({metrics['runs']} runs, 95% CI)", fontsize=9)


def main(argv: list[str]) -> None:
    name = experiment_from_argv(argv, "plot").name
    folder = RESULTS / name
    curves = pd.read_csv(folder / "curves.csv")
    metrics = json.loads((folder / "metrics.json").read_text())
    if metrics["kind"] == "latent":
        from pipeline.latent_stage import plot_latent

        plot_latent(curves, metrics, metrics["title"], FIGURES / f"{name}.png", FIGURES / f"{name}.svg")
    else:
        plot_experiment(curves, metrics, FIGURES / f"{name}.png", FIGURES / f"{name}.svg")
    print(f"{name}: figures/{name}.png, .svg")


if __name__ == "__main__":
    stage_main(main)
