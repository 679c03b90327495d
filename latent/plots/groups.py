"""Tolman & Honzik's (1930) figure for agents: errors and steps per trial of the HR, HNR and HNR-R
groups with 95% bands, one column per agent, an arrow at the trial from which HNR-R is rewarded.

:func:`draw_groups` draws a table with one row per agent, group, trial and measure (``agent``,
``group``, ``trial``, ``measure`` = ``errors`` | ``steps``, ``mean``, ``low``, ``high``): the
``curves.csv`` of the pipeline's latent experiments.
"""

from __future__ import annotations

import numpy as np

from latent.plots.style import GROUP_STYLE

GROUPS = ("HR", "HNR", "HNR-R")
MEASURES = ("errors", "steps")


def group_figsize(n_agents: int) -> tuple[float, float]:
    return (3.6 * n_agents + 0.6, 6.6)


def draw_groups(fig, curves, *, title: str, onset: int, shortest_path: int | None = None, runs: int | None = None):
    """Errors per trial (top row, shared y) and steps per trial (bottom row, log scale, shared y) of
    each agent's groups on ``fig`` (a Figure of :func:`group_figsize`), the ``shortest_path`` dotted
    among the steps, an arrow at trial ``onset`` (HNR-R's first rewarded trial), ``title`` with the
    ``runs`` per group above."""
    agents = list(dict.fromkeys(curves["agent"].astype(str)))
    axes = fig.subplots(2, len(agents), sharex=True, sharey="row", squeeze=False)
    handles = {}
    for j, agent in enumerate(agents):
        for i, measure in enumerate(MEASURES):
            ax = axes[i, j]
            df = curves[(curves["agent"].astype(str) == agent) & (curves["measure"] == measure)]
            for group in GROUPS:
                d = df[df["group"].astype(str) == group].sort_values("trial")
                if d.empty:
                    continue
                st = GROUP_STYLE[group]
                (line,) = ax.plot(
                    d["trial"],
                    d["mean"],
                    color=st["color"],
                    ls=st["ls"],
                    marker=st["marker"],
                    ms=3.5,
                    lw=1.5,
                    label=group,
                )
                handles.setdefault(group, line)
                ax.fill_between(d["trial"], d["low"], d["high"], color=st["color"], alpha=0.15, lw=0)
            if measure == "steps":
                ax.set_yscale("log")
                if shortest_path:
                    handles.setdefault(
                        "shortest path",
                        ax.axhline(
                            shortest_path, color="0.5", ls=":", lw=1, label=f"shortest path ({shortest_path} steps)"
                        ),
                    )
                ax.set_xlabel("Trial (day)")
            else:
                ax.set_title(agent, fontsize=10)
            if j == 0:
                ax.set_ylabel("Errors per trial (blind-alley entries)" if measure == "errors" else "Steps per trial")
    # Limits once every panel of a row is drawn (shared y), with head room for the arrow.
    err = curves[curves["measure"] == "errors"]["high"]
    top = float(np.nanmax(err)) if err.notna().any() else 1.0
    axes[0, 0].set_ylim(0, max(top, 1e-9) * 1.25)
    lo, hi = axes[1, 0].get_ylim()
    axes[1, 0].set_ylim(lo, hi * (hi / lo) ** 0.15)
    for ax in axes.ravel():
        ax.annotate(
            "",
            xy=(onset, 0.86),
            xytext=(onset, 0.99),
            xycoords=("data", "axes fraction"),
            arrowprops={"arrowstyle": "-|>", "color": "tab:red", "lw": 1.3},
        )
    for ax in axes[0]:
        ax.annotate(
            f"HNR-R rewarded from trial {onset}",
            xy=(onset, 0.99),
            xycoords=("data", "axes fraction"),
            xytext=(4, 0),
            textcoords="offset points",
            ha="left",
            va="top",
            fontsize=7,
            color="tab:red",
        )
    band = "bands: 95% bootstrap intervals over runs"
    fig.suptitle(f"{title}\n" + (f"{runs} runs per group; {band}" if runs else band), fontsize=10)
    fig.legend(
        list(handles.values()),
        [h.get_label() for h in handles.values()],
        loc="lower center",
        ncol=len(handles),
        frameon=False,
        fontsize=8,
    )
    fig.tight_layout(rect=(0, 0.04, 1, 1))
