"""Kind ``sweep``: one agent's metrics over a grid of parameter values, each point a Dask task
(:mod:`latent.sweeps`, README "Sweeps"), drawn as heat maps and judged point by point against a claim.

Schema (the sweep keys are :func:`latent.sweeps.parse_sweep`'s)::

    sweep-blocking:
      kind: sweep
      title: "..."
      maze: blocking
      agent: {agent: dyna-q, alpha: 1.0, gamma: 0.95, epsilon: 0.1, planning_steps: 10}
      steps: 3000                      # or episodes (+ max_episode_steps, max_steps)
      switch_step: 1000
      grid: {planning_steps: [0, 1, 2, 5], epsilon: [0.05, 0.1]}   # 1 or 2 keys (the heat map's axes)
      metrics: [adapted_fraction, reward_after_switch]
      runs: 100
      seed: 4

Its claim, if any, is in claims.yaml under the experiment's name, in the one form of
:mod:`pipeline.claims`, with no ``a``: every check is asked at every point::

    sweep-blocking:
      source: "Sutton & Barto (2018), Example 8.2"
      claim: "Dyna-Q finds the new path after the block."
      checks:
      - {text: "...", metric: adapted_fraction, op: at_least, value: 0.9}
      - {text: "...", metric: reward_after_switch, op: gt, than: {planning_steps: 0}}

A check compares each point's 95% interval with a number (``op`` at_least / at_most, ``value``)
or with the interval of another point (``op`` gt / lt, ``than``: the grid values that differ, e.g.
the point with no planning at the same epsilon), in the one verdict vocabulary of
:mod:`pipeline.claims` (:func:`~pipeline.claims.judge_points`): reproduced (the interval lies on
the claim's side), not reproduced (on the other side), not resolved (it crosses the threshold, or
the two intervals overlap): those cells are hatched in the figure, so the plot stage reads the
claim too (``PLOT_CLAIM``; claims.yaml is among its deps).

The points run in the aggregate stage (``run_sweep``: in this process, one point after another, its
runs over the kernel's threads; or as Dask tasks on the cluster at ``$LATENT_DASK_SCHEDULER``); the experiment has no curves for the simulate stage, so the
per-step arrays of the points are never stored, only each point's per-run measures (in the results
cache, ``sweep-points``). Tables: ``curves`` (one row per point: the grid values, then each metric's
mean, low, high and n). Figure: one heat map per metric, side by side.
"""

from __future__ import annotations

import os
import sys

import numpy as np

from latent.analysis.oracles import is_tree
from latent.common.errors import ConfigError
from latent.sweeps.execute import SCHEDULER_ENV, run_sweep
from latent.sweeps.metrics import METRICS
from latent.sweeps.spec import parse_sweep
from latent.world.transitions import world_of
from pipeline.claims import VERDICT_WORDS, Claim, Targets, fmt, judge_points, verdict_words, why_text
from pipeline.experiments import Experiment
from pipeline.figures import figure, save

TABLES = ("curves",)
RECORDED = False
PLOT_CLAIM = True  # the figure marks the cells where the claim's checks hold or are not resolved


def parse(name: str, raw: dict, where: str) -> Experiment:
    if "claim" in raw:
        raise ConfigError(f"{where}.claim: a sweep's claim lives in claims.yaml, under {name}")
    body = {k: v for k, v in raw.items() if k != "kind"}
    sweep = parse_sweep(name, body, where)
    if len(sweep.grid) > 2:
        raise ConfigError(
            f"{where}.grid: {len(sweep.grid)} keys; a sweep experiment draws heat maps over 1 or 2 "
            f"(run larger grids with `latent sweep`)"
        )
    sweep.check(yes=True, where=f"{where}.grid")  # every point valid before anything runs
    return Experiment(
        name=name,
        title=str(raw.get("title", name)),
        kind=str(raw["kind"]),
        curves=(),
        maze=sweep.base.maze,
        switch_step=sweep.base.switch_step,
        episodes=sweep.base.episodes,
        settings={"sweep": sweep},
    )


def claim_targets(exp) -> Targets:
    """A claim on a sweep names its metrics and compares points by their grid values."""
    sweep = exp.settings["sweep"]
    return Targets(metrics=tuple(sweep.metrics), grid={k: list(v) for k, v in sweep.grid})


def aggregate(exp, runs, est):
    import pandas as pd

    sweep = exp.settings["sweep"]
    # In this process over the kernel's threads, unless a cluster is named: a LocalCluster's scheduler
    # and worker processes (each importing latent and loading numba's compiled agents) cost more CPU
    # than the sweeps' points themselves (issue 21); the points' numbers are the same either way.
    result = run_sweep(sweep, yes=True, in_process=not os.environ.get(SCHEDULER_ENV))
    summaries = result.summaries(resamples=est.resamples, seed=est.seed)  # = est.interval(data, point, metric)
    rows = []
    for s in summaries:
        row = dict(s["params"])
        for m in sweep.metrics:
            for q in ("mean", "low", "high", "n"):
                row[m if q == "mean" else f"{m}_{q}"] = s["metrics"][m][q]
        rows.append(row)
    grid = [(k, list(v)) for k, v in sweep.grid]
    points = [{"params": s["params"], "metrics": s["metrics"]} for s in summaries]
    base = sweep.base
    metrics = {
        "experiment": exp.name,
        "title": exp.title,
        "kind": exp.kind,
        "maze": base.maze,
        "agent": base.agent,
        "params": base.params.relevant(base.agent),
        "runs": base.runs,
        "seed": base.seed,
        "protocol": {
            k: getattr(base, k)
            for k in ("steps", "episodes", "switch_step", "max_episode_steps")
            if getattr(base, k) is not None
        },
        "onset_trial": sweep.onset_trial if any(METRICS[m].needs == "groups" for m in sweep.metrics) else None,
        "grid": grid,
        "metrics": list(sweep.metrics),
        "bootstrap": {"resamples": est.resamples, "level": 0.95},
        "definitions": {m: METRICS[m].definition for m in sweep.metrics},
        "points": points,
        # How the points were obtained (from the sweep cache or computed, on how many workers) is printed,
        # not stored: metrics.json must not depend on the cache's state, or dvc.lock would.
        "sweep": {"points": result.stats["points"]},
        # a tree (one path between any two cells): why a step size may change no choice (section text)
        "maze_is_tree": bool(is_tree(world_of(base.maze).next_state[0], world_of(base.maze).start)),
    }
    print(
        f"{exp.name}: {result.stats['points']} points ({result.stats['cached']} from the sweep cache, "
        f"{result.stats['computed']} computed) "
        + (f"on {result.stats['workers']} Dask worker(s)" if result.stats["workers"] else "in this process"),
        file=sys.stderr,
    )
    return {"curves": pd.DataFrame(rows)}, metrics


SYMBOLS = {"gt": ">", "lt": "<", "lt_eq": "<=", "at_least": ">=", "at_most": "<=", "eq": "="}


def _text(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def plot(exp, curves, metrics, out_png, out_svg, claim: Claim | None = None) -> None:
    """One heat map per metric: rows the first grid key, columns the second; each cell annotated
    with its mean; cells where a check of the claim is not resolved (the 95% interval crosses the
    threshold, or overlaps the interval it is compared with) hatched, cells where it holds ticked."""
    from matplotlib.patches import Rectangle

    grid = metrics["grid"]
    (rkey, rvals), (ckey, cvals) = grid[0], (grid[1] if len(grid) > 1 else ("", [None]))
    checks = {c.metric: (c, judge_points(c, grid, metrics["points"])) for c in (claim.checks if claim else ())}
    names = metrics["metrics"]
    width = max(4.2, 0.55 * len(cvals) + 2.2)
    with figure((width * len(names), 0.42 * len(rvals) + 2.2)) as fig:
        axes = fig.subplots(1, len(names), squeeze=False)[0]
        for ax, name in zip(axes, names):
            m = np.full((len(rvals), len(cvals)), np.nan)
            verdict = np.full(m.shape, "", dtype=object)
            check, found = checks.get(name, (None, None))
            for k, p in enumerate(metrics["points"]):
                i = rvals.index(p["params"][rkey])
                j = cvals.index(p["params"][ckey]) if ckey else 0
                mean = p["metrics"][name]["mean"]
                m[i, j] = np.nan if mean is None else mean
                if check:
                    verdict[i, j] = found[k]
            fraction = name.endswith("_fraction")
            im = ax.imshow(
                m,
                origin="lower",
                aspect="auto",
                cmap="viridis",
                vmin=0.0 if fraction else None,
                vmax=1.0 if fraction else None,
            )
            lo, hi = (0.0, 1.0) if fraction else (np.nanmin(m), np.nanmax(m))
            for i in range(len(rvals)):
                for j in range(len(cvals)):
                    if np.isnan(m[i, j]):
                        continue
                    light = (m[i, j] - lo) / ((hi - lo) or 1.0) > 0.6
                    mark = " ✓" if verdict[i, j] == "yes" else ""
                    ax.text(
                        j,
                        i,
                        f"{m[i, j]:.2g}{mark}",
                        ha="center",
                        va="center",
                        fontsize=7,
                        color="black" if light else "white",
                    )
                    if verdict[i, j] == "unclear":
                        ax.add_patch(
                            Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="///", edgecolor="0.85", linewidth=0)
                        )
            ax.set_xticks(range(len(cvals)), [_text(c) for c in cvals] if ckey else [""])
            ax.set_yticks(range(len(rvals)), [_text(r) for r in rvals])
            ax.set_xlabel(ckey)
            ax.set_ylabel(rkey)
            fig.colorbar(im, ax=ax, shrink=0.85)
            title = name.replace("_", " ")
            if check:
                rule = (
                    f"{SYMBOLS[check.op]} {check.value:g}"
                    if check.value is not None
                    else f"{SYMBOLS[check.op]} the point at "
                    + ", ".join(f"{k} = {_text(v)}" for k, v in check.than.items())
                )
                title += f"\n✓ interval {rule}; hatched: crosses it"
            ax.set_title(title, fontsize=8)
        fig.suptitle(
            f"{metrics['title']} ({metrics['runs']} runs per cell; means, 95% bootstrap intervals)", fontsize=9
        )
        fig.tight_layout()
        save(fig, out_png, out_svg)


def _values(vals: list) -> str:
    return ", ".join(_text(v) for v in vals)


def region_lines(grid: list[tuple[str, list]], points: list[dict], found: list[str]) -> list[str]:
    """One line per value of the first grid key: where (in the second) the check is reproduced,
    not reproduced, not resolved. Stated from the verdicts only."""
    (rkey, rvals) = grid[0]
    ckey, cvals = grid[1] if len(grid) > 1 else ("", [None])
    by = {(p["params"][rkey], p["params"].get(ckey) if ckey else None): v for p, v in zip(points, found)}
    lines = []
    for r in rvals:
        parts = []
        for verdict in ("yes", "no", "unclear"):
            word = VERDICT_WORDS[verdict]
            at = [c for c in cvals if by[(r, c)] == verdict]
            if not at:
                continue
            if not ckey:
                parts.append(word)
            elif len(at) == len([c for c in cvals if by[(r, c)] != "na"]):
                parts.append(f"{word} at every {ckey}")
            else:
                parts.append(f"{word} at {ckey} = {_values(at)}")
        if parts:
            lines.append(f"  - {rkey} = {_text(r)}: " + "; ".join(parts))
    return lines


def invariant_keys(grid: list[tuple[str, list]], points: list[dict], metric: str) -> list[str]:
    """The grid keys along which ``metric``'s mean never changes: every point's equals the means of
    the points that differ from it in that key only."""
    out = []
    keys = [k for k, _ in grid]
    for key, values in grid:
        if len(values) < 2:
            continue
        groups: dict[tuple, set] = {}
        for p in points:
            rest = tuple(p["params"][k] for k in keys if k != key)
            est = p["metrics"][metric]
            groups.setdefault(rest, set()).add(est["mean"])
        if all(len(g) == 1 for g in groups.values()):
            out.append(key)
    return out


ALPHA_WHY = (
    " Why (measured by tests/test_explanations.py, which runs Dyna-Q and Q-learning at alpha 0.1, 0.25, 0.5 and 1 "
    "on the tree mazes tmaze and tolman-honzik and finds the trajectories identical step for step, and on "
    "dyna-maze, which has loops, different): `{maze}` is a tree (one path between any two cells), rewards are >= 0 "
    "and Q starts at 0, so wherever max Q > 0 the move towards the goal is the only best action, and elsewhere "
    "every action ties at 0; the set of best actions, and with it every draw of the acting stream, is the same "
    "for any alpha (planning draws do not read Q), so every trajectory and every error count is too."
)
OUTCOME_OF = {"adapted_fraction": "adapted", "switched_fraction": "switched"}


def record_command(name: str, m: dict, point: dict, metric: str) -> str:
    """The ``latent record`` command that records the runs of one grid point as the sweep ran them
    (its base config with the point's values, the sweep's runs and root seed); for a fraction of
    runs, the first two runs with the outcome (``--where``)."""
    values = {**m["params"], **point, **m["protocol"]}
    if m.get("onset_trial"):
        values["reward_from_episode"] = m["onset_trial"]  # the HNR-R group
    opts = " ".join(f"--{k.replace('_', '-')} {_text(v)}" for k, v in values.items())
    where = f" --where {OUTCOME_OF[metric]}=true --limit 2" if metric in OUTCOME_OF else ""
    return f"latent record {m['maze']} --agent {m['agent']} {opts} --runs {m['runs']} --seed {m['seed']}{where} -o {name}.rrd"


def section(name: str, m: dict, claim: Claim | None = None) -> str:
    grid = m["grid"]
    keys = " x ".join(f"{k} ({_values(v)})" for k, v in grid)
    proto = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in m["protocol"].items())
    params = ", ".join(f"{k} {v}" for k, v in m["params"].items() if k not in dict(grid))
    lines = [
        f"## {name}: {m['title']}",
        "",
        f"![{name}](figures/{name}.png)",
        "",
        f"{m['agent']} on maze `{m['maze']}` ({proto}; {params}"
        + (f"; HNR-R rewarded from trial {m['onset_trial']}" if m.get("onset_trial") else "")
        + f"), {m['runs']} runs per point, root seed {m['seed']} at every point; grid {keys}: "
        f"{len(m['points'])} points, each one Dask task. Means with 95% bootstrap intervals over runs "
        f"(`results/{name}/curves.csv` has every number).",
        "",
    ]
    for metric in m["metrics"]:
        flat = invariant_keys(grid, m["points"], metric)
        if flat:
            lines += [
                f"{metric.replace('_', ' ').capitalize()} does not change with {' or '.join(flat)}: at every "
                f"other setting, every value of {' or '.join(flat)} gives the same mean to the last digit."
                + (ALPHA_WHY.format(maze=m["maze"]) if "alpha" in flat and m.get("maze_is_tree") else ""),
                "",
            ]
    if not claim:
        return "\n".join(lines)
    lines += [f"**Claim** ({claim.source}): {claim.claim}", ""]
    for check in claim.checks:
        found = judge_points(check, grid, m["points"])
        judged = [v for v in found if v != "na"]
        counts = {v: judged.count(v) for v in ("yes", "no", "unclear")}
        lines.append(
            f"- {check.text}: {VERDICT_WORDS['yes']} at {counts['yes']} of {len(judged)} points, "
            f"{VERDICT_WORDS['no']} at {counts['no']}, "
            f"{verdict_words('unclear', check) if counts['unclear'] else VERDICT_WORDS['unclear']} at {counts['unclear']}. "
            "Point by point:"
        )
        lines += region_lines(grid, m["points"], found)
        if check.why and counts["yes"] < len(judged):
            lines.append(f"  {why_text(check.why).strip()}")
        best = max(
            (p for p, v in zip(m["points"], found) if v != "na"),
            key=lambda p: p["metrics"][check.metric]["mean"] or -np.inf,
            default=None,
        )
        if best is not None:
            lines.append(
                f"  Highest {check.metric.replace('_', ' ')}: {fmt(best['metrics'][check.metric])} at "
                + ", ".join(f"{k} = {_text(v)}" for k, v in best["params"].items())
                + f". Its runs, recorded (run r is run r of this point): `{record_command(name, m, best['params'], check.metric)}`."
            )
    lines.append("")
    if claim.note:
        lines += [f"*Settings:* {claim.note}", ""]
    return "\n".join(lines)


def report(metrics: dict, context) -> dict[str, str]:
    return {name: section(name, m, context.claims.get(name)) for name, m in metrics.items()}
