"""The Tolman & Honzik (1930) latent-learning experiment: aggregation, figures, sensitivity, report.

Protocol (params.yaml experiments with ``groups:``, kind ``"latent"``). Each trial is an episode
from the start to the goal; the goal ends every trial, rewarded or not. Three groups per agent:
HR (rewarded on every trial, ``reward_from_episode: 1``), HNR (never, ``null``) and HNR-R
(unrewarded until trial T, rewarded from T on; T = 11 as in the original). Q starts at 0. The
measures are those of :mod:`latent.latent_learning`: steps and errors (entries into blind alleys)
per trial, and the latent-learning index per agent.

Choice of settings (the proposed ``latent-tmaze`` / ``latent-tolman-honzik`` experiments):

- Agent parameters are those of the project's paper experiments (Sharma's gamma 0.9 and learning
  rate 0.5; epsilon 0.1; k = 10 planning steps, the value of ``paper-blocking``; Dyna-Q+'s kappa
  1e-4 as there). They are not tuned for this experiment; :func:`sensitivity` shows how the index
  moves with k.
- ``max_episode_steps`` is a *safety net*, never part of the protocol, so it must lie far above the
  time a Q = 0 agent (a uniform random walk until the first reward) needs to hit the goal. Measured
  over 2000 random-walk trials: tmaze mean 121 steps, maximum 856, so the cap is 2,000;
  tolman-honzik (with its one-way doors) mean 452, maximum 1055, so the cap is 10,000. A cap that
  binds turns the protocol into something else (measured on an earlier, door-less version of the
  14-unit maze whose random walk took about 14,000 steps: with a 2,000-step cap most trials ended at
  the cap, HR was rarely rewarded and the three groups' curves nearly coincided). Trials that end at
  the cap are counted in ``metrics["agents"][a]["groups"][g]["capped_trials"]`` and named in the
  report. ``max_steps`` is set to ``episodes * cap`` so that it can never cut a run short.
- Why the doors: on the door-less 14-unit maze the experiment held about 132 million steps and
  needed 16-18 GB and minutes per stage; with one-way doors between units, as Tolman & Honzik's maze
  had, it holds about 6 million and every stage takes seconds. :class:`CachedCurveRuns` (curve by
  curve from the cache) remains for much larger protocols.

Known consequence (reported, not tuned away): with Q = 0 the HR group's first trial is a random
walk that visits most cells (83-90% on average), so Dyna's model is nearly complete after trial 1
and ``index_vs_hr`` (HR trial 2 vs HNR-R trial T+1) cannot be large for a Dyna agent;
``index_vs_hnr`` (same trial, never rewarded vs rewarded once) separates the agents.

Seeding: every bootstrap takes ``seeded(bootstrap.seed, experiment, label, measure)``. The groups
of one agent share the root seed (common random numbers), so HNR and HNR-R are step-for-step equal
until the first reward, and every difference between groups is bootstrapped paired by run
(``paired=True`` in :func:`latent.latent_learning.latent_learning_index`).

Stage (sensitivity of the index)::

    python -m pipeline.latent_stage sensitivity

reads ``params.yaml`` key ``latent_sensitivity`` (schema in :func:`parse_sensitivity`) and writes
``results/latent-sensitivity/sensitivity.csv``, ``results/latent-sensitivity/metrics.json`` and
``figures/latent-sensitivity.png`` / ``.svg``.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from latent.agents import AgentParams
from latent.cache import cached_simulate
from latent.errors import ConfigError, LatentError
from latent.latent_learning import (
    DEFAULT_ONSET_TRIAL,
    GROUPS,
    blind_cells,
    choice_points,
    latent_learning_index,
    trial_measures,
)
from latent.grid import bfs_distances
from latent.mazes import load_maze
from latent.simulate import RunConfig
from latent.stats import DEFAULT_RESAMPLES, bootstrap_diff_ci, bootstrap_mean_ci
from latent.world import build_world
from pipeline.aggregate import CurveRuns, finite, interval, seeded
from pipeline.common import FIGURES, RESULTS, stage_main, write_text
from pipeline.figures import figure, save
from pipeline.experiments import PARAMS_FILE, Experiment, bootstrap_settings, load_params

MEASURES = ("errors", "steps")
SENSITIVITY_NAME = "latent-sensitivity"
GROUP_STYLE = {  # Tolman & Honzik's figure: three lines, the delayed-reward group dashed
    "HR": {"color": "black", "ls": "-", "marker": "o"},
    "HNR": {"color": "0.55", "ls": "-", "marker": "s"},
    "HNR-R": {"color": "tab:red", "ls": "--", "marker": "^"},
}

LATENT_DEFINITIONS = {
    "errors": "entries into blind alleys in a trial (move from a non-blind cell to a blind cell); "
              "blind cell = reachable free cell on no shortest start-goal path",
    "steps": "steps taken in a trial (start to goal, or to the max_episode_steps cap)",
    "curves": "per trial, group and agent: mean over runs with a 95% percentile bootstrap interval over runs",
    "index_vs_hr": "HR errors on trial 2 minus HNR-R errors on trial onset+1 (one rewarded trial each); "
                   "positive = the unrewarded trials helped",
    "index_vs_hnr": "HNR minus HNR-R errors on trial onset+1 (same experience, one reward); "
                    "positive = the one reward helped at once",
    "hnr_r_minus_hr": "HNR-R minus HR errors on the same trial (onset+1 and onset+2): <= 0 = HNR-R caught up with HR",
    "capped_trials": "trials (over all runs) that ended at max_episode_steps instead of the goal",
}


# ----------------------------------------------------------------------------------- aggregate


def _onsets(exp: Experiment) -> tuple[dict[str, int | None], int]:
    """The experiment's groups, checked against the protocol, and the HNR-R onset trial."""
    where = f"{PARAMS_FILE}: experiments.{exp.name}.groups"
    groups = dict(exp.groups or {})
    unknown = [g for g in groups if g not in GROUPS]
    if unknown:
        raise ConfigError(f"{where}.{unknown[0]}: unknown group (expected {', '.join(GROUPS)})")
    for g in ("HR", "HNR-R"):
        if g not in groups:
            raise ConfigError(f"{where}.{g}: missing (the latent-learning index needs HR and HNR-R)")
    if groups["HR"] != 1:
        raise ConfigError(f"{where}.HR: {groups['HR']!r} must be 1 (rewarded from the first trial)")
    if "HNR" in groups and groups["HNR"] is not None:
        raise ConfigError(f"{where}.HNR: {groups['HNR']!r} must be null (never rewarded)")
    onset = groups["HNR-R"]
    if onset is None or isinstance(onset, bool) or not isinstance(onset, int) or onset < 2:
        raise ConfigError(f"{where}.HNR-R: {onset!r} must be an integer >= 2 (first rewarded trial)")
    if exp.episodes is None or exp.episodes < onset + 1:
        raise ConfigError(f"{PARAMS_FILE}: experiments.{exp.name}.episodes: {exp.episodes!r} must be >= "
                          f"{onset + 1} (the index reads trial onset + 1 = {onset + 1})")
    return groups, onset


def trial_outcomes(c: CurveRuns, goal: int, cap: int | None, n_trials: int) -> tuple[np.ndarray, np.ndarray]:
    """``(n_episodes, capped)`` of one curve's runs.

    ``n_episodes`` ``(runs,)``: completed trials per run (the last one counts when it ended at the
    goal or at the cap; a run cut off by ``max_steps`` leaves it unfinished). ``capped``
    ``(runs, n_trials)`` bool: the trial was completed by reaching the cap, not the goal.
    """
    runs, horizon = c.states.shape
    lengths = np.asarray(c.lengths, dtype=np.int64)
    idx = np.arange(runs)
    last = np.maximum(lengths - 1, 0)
    last_ep = c.episodes[idx, last]
    valid = np.arange(horizon)[None, :] < lengths[:, None]
    in_last = (valid & (c.episodes == last_ep[:, None])).sum(axis=1)
    finished = c.next_states[idx, last] == goal
    if cap:
        finished |= in_last >= cap
    n_episodes = np.where(lengths > 0, last_ep + finished.astype(np.int64), 0)

    ok = valid & (c.episodes >= 0) & (c.episodes < n_trials)
    slot = (idx[:, None] * n_trials + np.where(ok, c.episodes, 0))[ok]
    at_goal = np.bincount(slot, weights=(c.next_states[ok] == goal).astype(np.float64),
                          minlength=runs * n_trials).reshape(runs, n_trials) > 0
    done = np.arange(n_trials)[None, :] < n_episodes[:, None]
    return n_episodes, done & ~at_goal


def trial_one_coverage(c: CurveRuns, reachable: np.ndarray) -> np.ndarray:
    """``(runs,)`` fraction of the cells reachable from the start that a run stood on or entered
    during trial 1 (a proxy for how complete a Dyna agent's model is after it)."""
    runs, horizon = c.states.shape
    first = (np.arange(horizon)[None, :] < np.asarray(c.lengths)[:, None]) & (c.episodes == 0)
    seen = np.zeros((runs, reachable.shape[0]), dtype=bool)
    r = np.nonzero(first)[0]
    seen[r, c.states[first]] = True
    seen[r, c.next_states[first]] = True
    return (seen & reachable).sum(axis=1) / max(int(reachable.sum()), 1)


def aggregate_latent(exp: Experiment, runs: dict[str, CurveRuns], resamples: int, seed: int) -> tuple[pd.DataFrame, dict]:
    """Curves and metrics of a latent-learning experiment (kind ``"latent"``).

    ``curves``: one row per curve, trial (1-based) and measure (``"errors"`` | ``"steps"``) with
    columns ``curve, agent, group, trial, measure, mean, low, high`` (mean over the runs that
    completed the trial, 95% percentile bootstrap over runs).

    ``metrics``::

        {"blind_cells": int, "choice_points": int, "shortest_path": {"before": int},
         "onset_trial": T, "episodes": n, "max_episode_steps": cap | None,
         "agents": {agent_label: {
             "index": latent_learning_index(...) output (index_vs_hr, index_vs_hnr, ...),
             "hnr_r_minus_hr": {"trial_onset_plus_1": diff CI, "trial_onset_plus_2": diff CI | None},
             "groups": {group: {"errors_trial_onset_plus_1": CI, "steps_last_trial": CI,
                                "errors_first_trial": CI, "steps_first_trial": CI,
                                "cells_visited_trial_1": CI,
                                "capped_trials": int, "trials_run": int}},
             "agent": agent name (q-learning, dyna-q, ...)}},
         "latent_definitions": {...}}

    Plain Python numbers only (NaN where no run completed a trial; the stage turns it into null).
    """
    groups, onset = _onsets(exp)
    maze = load_maze(exp.maze)
    world = build_world(maze)
    blind = blind_cells(world)
    reachable = bfs_distances(world.next_state[0], maze.start) >= 0
    n_trials = int(exp.episodes)
    cap = exp.curves[0].config.max_episode_steps

    rows, by_agent = [], {}
    for curve in exp.curves:
        if curve.label not in runs:
            raise ConfigError(f"experiments.{exp.name}: no runs for curve {curve.label!r} (re-run the simulate stage)")
        c = runs[curve.label]
        n_episodes, capped = trial_outcomes(c, maze.goal, cap, n_trials)
        m = trial_measures(c.states, c.next_states, c.episodes, c.lengths, blind, n_trials, n_episodes=n_episodes)
        for measure in MEASURES:
            band = bootstrap_mean_ci(m[measure], seeded(seed, exp.name, curve.label, measure), resamples=resamples)
            rows.append(pd.DataFrame({
                "curve": curve.label, "agent": curve.agent_label, "group": curve.group,
                "trial": np.arange(1, n_trials + 1), "measure": measure,
                "mean": band["mean"], "low": band["low"], "high": band["high"],
            }))
        m["coverage"] = trial_one_coverage(c, reachable)
        by_agent.setdefault(curve.agent_label, {})[curve.group] = (curve.label, m, int(capped.sum()))

    agents = {}
    for agent, per_group in by_agent.items():
        errors = {g: m["errors"] for g, (_, m, _) in per_group.items()}
        # The groups of an agent share the experiment's seed, so run r of each group has the same
        # random streams: the differences are paired by run.
        index = latent_learning_index(errors, onset, seeded(seed, exp.name, agent, "index"), resamples=resamples,
                                      paired=True)
        catch_up = {}
        for name, k in (("trial_onset_plus_1", onset + 1), ("trial_onset_plus_2", onset + 2)):
            if k > n_trials:
                catch_up[name] = None
                continue
            d = bootstrap_diff_ci(errors["HNR-R"][:, k - 1], errors["HR"][:, k - 1],
                                  seeded(seed, exp.name, agent, f"hnr_r_minus_hr_{k}"), resamples=resamples,
                                  paired=True)
            catch_up[name] = {"trial": k, **{key: (int(v) if key.startswith("n") else float(v)) for key, v in d.items()}}
        group_metrics = {}
        for g in GROUPS:
            if g not in per_group:
                continue
            label, m, n_capped = per_group[g]
            group_metrics[g] = {
                "errors_trial_onset_plus_1": interval(m["errors"][:, onset], seeded(seed, exp.name, label, "errors_onset_plus_1"), resamples),
                "steps_last_trial": interval(m["steps"][:, -1], seeded(seed, exp.name, label, "steps_last"), resamples),
                "errors_first_trial": interval(m["errors"][:, 0], seeded(seed, exp.name, label, "errors_first"), resamples),
                "steps_first_trial": interval(m["steps"][:, 0], seeded(seed, exp.name, label, "steps_first"), resamples),
                "cells_visited_trial_1": interval(m["coverage"], seeded(seed, exp.name, label, "coverage"), resamples),
                "capped_trials": n_capped,
                "trials_run": int(np.isfinite(m["steps"]).sum()),
            }
        agents[agent] = {"index": index, "hnr_r_minus_hr": catch_up, "groups": group_metrics,
                         "agent": exp.curves[[c.agent_label for c in exp.curves].index(agent)].config.agent}
    metrics = {
        "blind_cells": int(blind.sum()),
        "choice_points": int(choice_points(world).size),
        "shortest_path": {"before": world.shortest_path_length(0)},
        "onset_trial": onset,
        "episodes": n_trials,
        "max_episode_steps": cap,
        "groups": {g: groups[g] for g in GROUPS if g in groups},
        "agents": agents,
        "latent_definitions": LATENT_DEFINITIONS,
    }
    return pd.concat(rows, ignore_index=True), metrics


class CachedCurveRuns(Mapping):
    """A lazy ``label -> CurveRuns`` of an experiment, read curve by curve from the results cache.

    :func:`aggregate_latent` touches each curve once, so with this mapping only one curve's
    arrays are in memory at a time, where the tidy-frame route of ``pipeline.aggregate`` holds every
    curve at once (it needed about 18 GB on the earlier door-less 14-unit maze; a few hundred MB on
    the current one, so the stage uses the frame). A cache miss simulates (``cached_simulate``), so
    the numbers are those of the simulate stage; the tests use it to aggregate without a frame.
    """

    def __init__(self, exp: Experiment):
        self._curves = {c.label: c for c in exp.curves}

    def __getitem__(self, label: str) -> CurveRuns:
        result, _ = cached_simulate(self._curves[label].config)
        return CurveRuns(label, result.rewards, result.states, result.next_states, result.episodes, result.lengths)

    def __iter__(self):
        return iter(self._curves)

    def __len__(self) -> int:
        return len(self._curves)


# --------------------------------------------------------------------------------------- plots


def plot_latent(curves: pd.DataFrame, metrics: dict, title: str, out_png: Path, out_svg: Path) -> None:
    """Tolman & Honzik's figure, one column per agent: errors per trial (top row, shared y) and
    steps per trial (bottom row, log scale, shared y) of HR, HNR and HNR-R with 95% bands, and an
    arrow at the trial from which HNR-R is rewarded."""
    agents = list(dict.fromkeys(curves["agent"].astype(str)))
    onset = metrics.get("onset_trial", DEFAULT_ONSET_TRIAL)
    optimum = metrics.get("shortest_path", {}).get("before")
    with figure((3.6 * len(agents) + 0.6, 6.6)) as fig:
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
                    (line,) = ax.plot(d["trial"], d["mean"], color=st["color"], ls=st["ls"], marker=st["marker"],
                                      ms=3.5, lw=1.5, label=group)
                    handles.setdefault(group, line)
                    ax.fill_between(d["trial"], d["low"], d["high"], color=st["color"], alpha=0.15, lw=0)
                if measure == "steps":
                    ax.set_yscale("log")
                    if optimum:
                        handles.setdefault("shortest path", ax.axhline(optimum, color="0.5", ls=":", lw=1,
                                                                       label=f"shortest path ({optimum} steps)"))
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
            ax.annotate("", xy=(onset, 0.86), xytext=(onset, 0.99), xycoords=("data", "axes fraction"),
                        arrowprops={"arrowstyle": "-|>", "color": "tab:red", "lw": 1.3})
        for ax in axes[0]:
            ax.annotate(f"HNR-R rewarded from trial {onset}", xy=(onset, 0.99), xycoords=("data", "axes fraction"),
                        xytext=(4, 0), textcoords="offset points", ha="left", va="top", fontsize=7, color="tab:red")
        runs = metrics.get("runs")
        fig.suptitle(f"{title}" + (f" ({runs} runs per group, 95% CI)" if runs else ""), fontsize=10)
        fig.legend(list(handles.values()), [h.get_label() for h in handles.values()],
                   loc="lower center", ncol=len(handles), frameon=False, fontsize=8)
        fig.tight_layout(rect=(0, 0.04, 1, 1))
        save(fig, out_png, out_svg)


def plot_sensitivity(df: pd.DataFrame, out_png: Path, out_svg: Path) -> None:
    """One figure: the index against k (left) and against the length of the unrewarded phase
    (right), one row per maze (the mazes' error scales differ by two orders of magnitude), the
    index vs HNR solid and vs HR dashed, with 95% intervals."""
    mazes = list(dict.fromkeys(df["maze"]))
    runs_of = {maze: int(df.loc[df["maze"] == maze, "runs"].iloc[0]) for maze in mazes}
    agent = ", ".join(dict.fromkeys(df["agent"])) if "agent" in df else "Dyna-Q"
    with figure((9.0, 3.2 * len(mazes) + 0.4)) as fig:
        axes = fig.subplots(len(mazes), 2, squeeze=False, sharey="row")
        for i, maze in enumerate(mazes):
            for j, (sweep, x, xlabel) in enumerate((("k", "k", "Planning steps k"),
                                                    ("onset", "unrewarded_trials", "Unrewarded trials before reward"))):
                ax = axes[i, j]
                d = df[(df["maze"] == maze) & (df["sweep"] == sweep)].sort_values(x)
                for name, ls, marker, color in (("index_vs_hnr", "-", "o", "tab:blue"),
                                                ("index_vs_hr", "--", "s", "tab:orange")):
                    yerr = np.vstack([d[name] - d[f"{name}_low"], d[f"{name}_high"] - d[name]])
                    ax.errorbar(d[x], d[name], yerr=yerr, ls=ls, marker=marker, ms=4, lw=1.4, capsize=3,
                                color=color, label=name.replace("index_vs_hnr", "index vs HNR").replace("index_vs_hr", "index vs HR"))
                ax.axhline(0, color="0.5", lw=0.8)
                if sweep == "k":
                    ax.set_xscale("symlog", linthresh=1)
                    ax.set_xticks(sorted(d["k"].unique()))
                    ax.set_xticklabels([str(int(v)) for v in sorted(d["k"].unique())])
                    fixed = d["onset_trial"].iloc[0] if len(d) else None
                    ax.set_title(f"{maze} ({runs_of[maze]} runs): HNR-R rewarded from trial {fixed}", fontsize=9)
                    ax.set_xlim(-0.4, max(1.0, float(d["k"].max())) * 1.4)
                else:
                    ax.set_xticks(sorted(d["unrewarded_trials"].unique()))
                    fixed = d["k"].iloc[0] if len(d) else None
                    ax.set_title(f"{maze} ({runs_of[maze]} runs): k = {fixed}", fontsize=9)
                ax.set_xlabel(xlabel)
                if j == 0:
                    ax.set_ylabel("Latent-learning index (errors)")
        axes[0, 0].legend(frameon=False, fontsize=8)
        fig.suptitle(f"Latent-learning index ({agent}) against k and the length of the unrewarded phase "
                     "(95% CI)", fontsize=10)
        fig.tight_layout()
        save(fig, out_png, out_svg)


# --------------------------------------------------------------------------------- sensitivity


def _index_errors(result, blind: np.ndarray, trials: int) -> np.ndarray:
    return trial_measures(result.states, result.next_states, result.episodes, result.lengths, blind, trials,
                          n_episodes=result.n_episodes)["errors"]


def sensitivity(
    maze: str,
    base_agent_params: dict,
    ks=(0, 1, 5, 10, 50),
    onsets=(3, 6, 11, 16),
    trials: int = 20,
    runs: int = 50,
    seed: int = 7,
    max_episode_steps: int | None = None,
    *,
    onset: int = DEFAULT_ONSET_TRIAL,
    resamples: int = DEFAULT_RESAMPLES,
    bootstrap_seed: int = 0,
    stats: dict | None = None,
) -> pd.DataFrame:
    """The latent-learning index of one Dyna agent against k and against the unrewarded phase.

    ``base_agent_params`` is a params.yaml agent mapping (``{"agent": "dyna-q", "alpha": ...}``);
    its ``planning_steps`` (default 10) is the k of the onset sweep. The k sweep uses HNR-R onset
    ``onset``; the onset sweep the agent's own k. Each (k, onset) runs HR, HNR and HNR-R through
    :func:`latent.cache.cached_simulate` (the one generic runner; shared configs are simulated
    once) with ``trials`` trials, ``runs`` runs, root ``seed`` and the cap ``max_episode_steps``
    (``max_steps = trials * cap`` so no run is cut short).

    Returns one row per (sweep, k, onset): ``maze, agent, sweep ("k" | "onset"), k, onset_trial,
    unrewarded_trials, runs, index_vs_hnr(_low, _high), index_vs_hr(_low, _high), hnr_r_errors,
    hr_matched_errors, hnr_same_trial_errors``. ``stats`` (if given) receives ``simulate_seconds``
    (simulation wall time of cache misses) and ``cache_hits`` / ``simulated`` counts.
    """
    spec = dict(base_agent_params)
    if "agent" not in spec:
        raise ConfigError("latent_sensitivity.agent.agent: missing")
    agent = spec.pop("agent")
    if agent not in ("dyna-q", "dyna-q+"):
        raise ConfigError(f"latent_sensitivity.agent.agent: {agent!r} must be dyna-q or dyna-q+ (k varies)")
    base = AgentParams.from_mapping(agent, spec, prefix="latent_sensitivity.agent.")
    base_k = base.planning_steps if "planning_steps" in spec else 10
    need = max([onset, *onsets]) + 1
    if trials < need:
        raise ConfigError(f"latent_sensitivity.trials: {trials} must be >= {need} (the index reads trial onset + 1)")
    world = build_world(load_maze(maze))
    blind = blind_cells(world)
    stats = stats if stats is not None else {}
    stats.setdefault("simulate_seconds", 0.0)
    stats.setdefault("cache_hits", 0)
    stats.setdefault("simulated", 0)
    memo: dict[tuple, np.ndarray] = {}

    def errors(k: int, reward_from: int | None) -> np.ndarray:
        key = (k, reward_from)
        if key not in memo:
            params = AgentParams(**{**base.__dict__, "planning_steps": int(k)})
            config = RunConfig(maze=maze, agent=agent, params=params, episodes=trials,
                               max_episode_steps=max_episode_steps,
                               max_steps=trials * max_episode_steps if max_episode_steps else None,
                               reward_from_episode=reward_from, runs=runs, seed=seed)
            config.validate(prefix="latent_sensitivity.")
            result, hit = cached_simulate(config)
            stats["cache_hits" if hit else "simulated"] += 1
            if not hit:
                stats["simulate_seconds"] += float(result.seconds)
            memo[key] = _index_errors(result, blind, trials)
        return memo[key]

    rows = []
    cases = [("k", int(k), int(onset)) for k in ks] + [("onset", int(base_k), int(t)) for t in onsets]
    for sweep, k, t in cases:
        groups = {"HR": errors(k, 1), "HNR": errors(k, None), "HNR-R": errors(k, t)}
        ix = latent_learning_index(groups, t, seeded(bootstrap_seed, SENSITIVITY_NAME, maze, f"k={k}", f"onset={t}"),
                                   resamples=resamples, paired=True)  # one seed for all groups: paired runs
        row = {"maze": maze, "agent": agent, "sweep": sweep, "k": k, "onset_trial": t, "unrewarded_trials": t - 1, "runs": runs}
        for name in ("index_vs_hnr", "index_vs_hr"):
            row[name], row[f"{name}_low"], row[f"{name}_high"] = (ix[name][q] for q in ("mean", "low", "high"))
        for name in ("hnr_r_errors", "hr_matched_errors", "hnr_same_trial_errors"):
            row[name] = ix[name]["mean"]
        rows.append(row)
    return pd.DataFrame(rows)


def _int(value, key: str, low: int, high: int = 10**9) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ConfigError(f"{PARAMS_FILE}: latent_sensitivity.{key}: {value!r} must be an integer in [{low}, {high}]")
    return value


def _per_maze(value, key: str, mazes: list[str], low: int, allow_none: bool = False) -> dict[str, int | None]:
    """An int (or null) for every maze, or a mapping maze -> int."""
    if isinstance(value, dict):
        extra = [m for m in value if m not in mazes]
        if extra:
            raise ConfigError(f"{PARAMS_FILE}: latent_sensitivity.{key}.{extra[0]}: not one of mazes")
        missing = [m for m in mazes if m not in value]
        if missing:
            raise ConfigError(f"{PARAMS_FILE}: latent_sensitivity.{key}.{missing[0]}: missing")
        return {m: (None if value[m] is None and allow_none else _int(value[m], f"{key}.{m}", low)) for m in mazes}
    if value is None and allow_none:
        return {m: None for m in mazes}
    v = _int(value, key, low)
    return {m: v for m in mazes}


SENSITIVITY_KEYS = ("mazes", "agent", "ks", "onsets", "onset", "trials", "runs", "seed", "max_episode_steps")


def parse_sensitivity(raw) -> dict:
    """Validate params.yaml ``latent_sensitivity``. Schema (every key required except ``onset``)::

        latent_sensitivity:
          mazes: [tmaze, tolman-honzik]          # built-in maze names or map paths
          agent: {agent: dyna-q, alpha: 0.5, gamma: 0.9, epsilon: 0.1, planning_steps: 10}
                                                 # planning_steps = the k of the onset sweep
          ks: [0, 1, 5, 10, 50]                  # k sweep (at HNR-R onset `onset`)
          onsets: [3, 6, 11, 16]                 # onset sweep: first rewarded trial of HNR-R
          onset: 11                              # optional, default 11
          trials: 20                             # >= max(onsets, onset) + 1
          runs: {tmaze: 100, tolman-honzik: 20}  # an int or maze -> int
          seed: 7
          max_episode_steps: {tmaze: 2000, tolman-honzik: 200000}   # an int, null, or maze -> int

    Any bad key raises ConfigError with one line naming it.
    """
    where = f"{PARAMS_FILE}: latent_sensitivity"
    if not isinstance(raw, dict):
        raise ConfigError(f"{where}: missing or not a mapping")
    for key in raw:
        if key not in SENSITIVITY_KEYS:
            raise ConfigError(f"{where}.{key}: unknown key (expected {', '.join(SENSITIVITY_KEYS)})")
    for key in SENSITIVITY_KEYS:
        if key not in raw and key != "onset":
            raise ConfigError(f"{where}.{key}: missing")
    mazes = raw["mazes"]
    if not isinstance(mazes, list) or not mazes or not all(isinstance(m, str) for m in mazes) or len(set(mazes)) != len(mazes):
        raise ConfigError(f"{where}.mazes: expected a non-empty list of distinct maze names")
    for i, m in enumerate(mazes):
        try:
            load_maze(m)
        except LatentError as exc:
            raise ConfigError(f"{where}.mazes[{i}]: {exc}") from None
    agent = raw["agent"]
    if not isinstance(agent, dict) or "agent" not in agent:
        raise ConfigError(f"{where}.agent.agent: missing")
    if agent["agent"] not in ("dyna-q", "dyna-q+"):
        raise ConfigError(f"{where}.agent.agent: {agent['agent']!r} must be dyna-q or dyna-q+ (k varies)")
    AgentParams.from_mapping(agent["agent"], {k: v for k, v in agent.items() if k != "agent"}, prefix=f"{where}.agent.")
    out = {"mazes": mazes, "agent": dict(agent)}
    for key, low in (("ks", 0), ("onsets", 2)):
        values = raw[key]
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{where}.{key}: expected a non-empty list of integers")
        out[key] = [_int(v, f"{key}[{i}]", low, 100_000) for i, v in enumerate(values)]
    out["onset"] = _int(raw.get("onset", DEFAULT_ONSET_TRIAL), "onset", 2, 10_000)
    out["trials"] = _int(raw["trials"], "trials", 3, 10_000)
    need = max(out["onsets"] + [out["onset"]]) + 1
    if out["trials"] < need:
        raise ConfigError(f"{where}.trials: {out['trials']} must be >= {need} (the index reads trial onset + 1)")
    out["runs"] = _per_maze(raw["runs"], "runs", mazes, 2)
    out["seed"] = _int(raw["seed"], "seed", 0, 2**63 - 1)
    out["max_episode_steps"] = _per_maze(raw["max_episode_steps"], "max_episode_steps", mazes, 1, allow_none=True)
    return out


def run_sensitivity(settings: dict, resamples: int, bootstrap_seed: int) -> tuple[pd.DataFrame, dict, dict]:
    """All mazes of validated ``settings``: ``(table, metrics, stats)``."""
    frames, stats = [], {}
    for maze in settings["mazes"]:
        frames.append(sensitivity(
            maze, settings["agent"], settings["ks"], settings["onsets"], settings["trials"], settings["runs"][maze],
            settings["seed"], settings["max_episode_steps"][maze], onset=settings["onset"], resamples=resamples,
            bootstrap_seed=bootstrap_seed, stats=stats,
        ))
    df = pd.concat(frames, ignore_index=True)
    metrics = {
        "experiment": SENSITIVITY_NAME,
        "settings": settings,
        "bootstrap": {"resamples": resamples, "level": 0.95},
        "definitions": {k: LATENT_DEFINITIONS[k] for k in ("index_vs_hr", "index_vs_hnr")},
        "rows": df.to_dict(orient="records"),
    }
    return df, json.loads(json.dumps(finite(metrics), allow_nan=False, default=float)), stats


def main(argv: list[str]) -> None:
    if argv != ["sensitivity"]:
        raise ConfigError("usage: python -m pipeline.latent_stage sensitivity")
    params = load_params()
    resamples, boot_seed = bootstrap_settings(params)
    settings = parse_sensitivity(params.get("latent_sensitivity"))
    t0 = time.perf_counter()
    df, metrics, stats = run_sensitivity(settings, resamples, boot_seed)
    folder = RESULTS / SENSITIVITY_NAME
    write_text(folder / "sensitivity.csv", df.to_csv(index=False, float_format="%.6g"))
    write_text(folder / "metrics.json", json.dumps(metrics, indent=2, allow_nan=False) + "\n")
    plot_sensitivity(df, FIGURES / f"{SENSITIVITY_NAME}.png", FIGURES / f"{SENSITIVITY_NAME}.svg")
    print(f"{SENSITIVITY_NAME}: {len(df)} rows; {stats['simulated']} configs simulated in "
          f"{stats['simulate_seconds']:.1f} s, {stats['cache_hits']} from cache; {time.perf_counter() - t0:.1f} s in all")


# -------------------------------------------------------------------------------------- report


def _fmt(x) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return f"{x:.3g}" if abs(x) < 1000 else f"{x:,.0f}"


def _ci(d: dict | None) -> str:
    if not d:
        return "n/a"
    return f"{_fmt(d.get('mean'))} [{_fmt(d.get('low'))}, {_fmt(d.get('high'))}]"


def _sign(d: dict | None) -> str:
    """``"pos"`` (interval above 0), ``"neg"`` (below 0), ``"zero"`` (contains 0), ``"na"``."""
    if not d or d.get("low") is None or d.get("high") is None:
        return "na"
    if d["low"] > 0:
        return "pos"
    if d["high"] < 0:
        return "neg"
    return "zero"


def _overlap(a: dict | None, b: dict | None) -> bool | None:
    if not a or not b or None in (a.get("low"), a.get("high"), b.get("low"), b.get("high")):
        return None
    return not (a["low"] > b["high"] or b["low"] > a["high"])


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def _catch_up_words(cu: dict, onset: int) -> str:
    """HNR-R against HR on trials onset+1 and onset+2, in words read off the intervals."""
    d1, d2 = cu.get("trial_onset_plus_1"), cu.get("trial_onset_plus_2")
    s1, s2 = _sign(d1), _sign(d2)
    head = f"on trial {onset + 1}, the first after its first reward, HNR-R"
    if s1 == "neg":
        return f"{head} makes fewer errors than HR (HNR-R minus HR {_ci(d1)}): below HR's level at once"
    if s1 == "zero":
        return f"{head} is at HR's level (HNR-R minus HR {_ci(d1)}, interval contains 0)"
    if s1 == "pos":
        later = {"neg": "below HR", "zero": "level with HR, the interval containing 0", "pos": "still above HR",
                 "na": "not measured"}[s2]
        tail = f" ({_ci(d2)})" if s2 != "na" else ""
        return f"{head} still makes more errors than HR ({_ci(d1)}); one trial later it is {later}{tail}"
    return f"{head}: not measured"


def _index_words(ix: dict) -> list[str]:
    out = [{
        "pos": f"index vs HR {_ci(ix.get('index_vs_hr'))} is above 0: after one reward it does better than HR did "
               "after one reward, so the unrewarded trials taught it something it uses",
        "zero": f"index vs HR {_ci(ix.get('index_vs_hr'))} contains 0: after one reward it is indistinguishable from "
                "HR after one reward (no evidence here that the unrewarded trials helped)",
        "neg": f"index vs HR {_ci(ix.get('index_vs_hr'))} is below 0: after one reward it does worse than HR did "
               "after one reward",
        "na": "index vs HR not available",
    }[_sign(ix.get("index_vs_hr"))]]
    if "index_vs_hnr" in ix:
        out.append({
            "pos": f"index vs HNR {_ci(ix['index_vs_hnr'])} is above 0: the one reward cut its errors below the "
                   "never-rewarded group's on the very next trial",
            "zero": f"index vs HNR {_ci(ix['index_vs_hnr'])} contains 0: no detectable effect of the one reward on the "
                    "next trial",
            "neg": f"index vs HNR {_ci(ix['index_vs_hnr'])} is below 0: after the one reward it made more errors than "
                   "the never-rewarded group",
            "na": "index vs HNR not available",
        }[_sign(ix["index_vs_hnr"])])
    return out


def _maze_section(maze: str, m: dict) -> list[str]:
    onset = m["onset_trial"]
    exp = m.get("experiment", f"latent-{maze}")
    agents = m["agents"]
    cap = m.get("max_episode_steps")
    lines = [
        f"### {maze}" + (f": {m['title']}" if m.get("title") else ""),
        "",
        f"![latent-learning curves on {maze}](figures/{exp}.png)",
        "",
        f"Maze `{maze}`: {_plural(m['choice_points'], 'choice point')}, {_plural(m['blind_cells'], 'blind cell')}, "
        f"shortest path {m['shortest_path']['before']} steps; {m.get('runs', '?')} runs per group, "
        f"{m.get('episodes', '?')} trials, HNR-R rewarded from trial {onset}; "
        + (f"trials capped at {cap:,} steps. " if cap else "trials not capped. ")
        + f"Errors per trial, means with 95% bootstrap intervals over runs (trial {onset + 1} is the first after "
        "HNR-R's first reward):",
        "",
        f"| agent | HR trial 2 | HR trial {onset + 1} | HNR trial {onset + 1} | HNR-R trial {onset + 1} "
        f"| index vs HR | index vs HNR | HNR-R minus HR, trial {onset + 1} | HNR-R minus HR, trial {onset + 2} |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for agent, a in agents.items():
        ix = a["index"]
        cu = a.get("hnr_r_minus_hr", {})
        lines.append(
            f"| {agent} | {_ci(ix.get('hr_matched_errors'))} | {_ci(ix.get('hr_same_trial_errors'))} "
            f"| {_ci(ix.get('hnr_same_trial_errors'))} | {_ci(ix.get('hnr_r_errors'))} | {_ci(ix.get('index_vs_hr'))} "
            f"| {_ci(ix.get('index_vs_hnr'))} | {_ci(cu.get('trial_onset_plus_1'))} | {_ci(cu.get('trial_onset_plus_2'))} |"
        )
    lines.append("")
    for agent, a in agents.items():
        said = [_catch_up_words(a.get("hnr_r_minus_hr", {}), onset)] + _index_words(a["index"])
        groups = a.get("groups", {})
        capped = {g: (v["capped_trials"], v.get("trials_run")) for g, v in groups.items() if v.get("capped_trials")}
        if capped:
            said.append("trials that ended at the cap instead of the goal: "
                        + ", ".join(f"{g} {n}" + (f" of {t}" if t else "") for g, (n, t) in capped.items()))
        hr = groups.get("HR", {})
        cov, st1 = hr.get("cells_visited_trial_1"), hr.get("steps_first_trial")
        if cov and cov.get("mean") is not None and st1:
            said.append(f"HR's first trial took {_ci(st1)} steps and visited {100 * cov['mean']:.0f}% of the "
                        "reachable cells on average")
        lines.append(f"- **{agent}**: " + "; ".join(said) + ".")
    lines.append("")
    names = list(agents)
    for i, x in enumerate(names):
        for y in names[i + 1:]:
            a, b = agents[x]["index"].get("index_vs_hnr"), agents[y]["index"].get("index_vs_hnr")
            ov = _overlap(a, b)
            if ov is None:
                continue
            if ov:
                lines.append(f"- Index vs HNR, {x} against {y}: the intervals overlap ({_ci(a)} vs {_ci(b)}); "
                             "these numbers do not separate the two.")
            else:
                hi = x if a["mean"] > b["mean"] else y
                lines.append(f"- Index vs HNR, {x} against {y}: {hi}'s is larger, with non-overlapping intervals "
                             f"({_ci(a)} vs {_ci(b)}).")
    bad = [agent for agent, a in agents.items() if _sign(a["index"].get("onset_check_vs_hnr")) in ("pos", "neg")]
    lines.append(f"- Wiring check: on trial {onset} itself (HNR-R not yet rewarded when it starts) HNR-R and HNR should "
                 "not differ; " + (f"they do for {', '.join(bad)}, which needs explaining." if bad else
                                   "the interval of the difference contains 0 for every agent."))
    lines.append("")
    return lines


def _by_algorithm(m: dict, name: str) -> tuple[str, dict] | None:
    """The first agent of an experiment that runs algorithm ``name`` (labels are free text)."""
    for label, a in m["agents"].items():
        if a.get("agent", label.lower()) == name:
            return label, a
    return None


def _expected_checks(metrics_by_maze: dict[str, dict]) -> list[str]:
    """The issue's expectations and Tolman & Honzik's observation, judged per maze from the intervals."""
    out = []
    for maze, m in metrics_by_maze.items():
        onset = m["onset_trial"]
        dyna, q = _by_algorithm(m, "dyna-q"), _by_algorithm(m, "q-learning")
        if dyna:
            label, a = dyna
            d1 = a.get("hnr_r_minus_hr", {}).get("trial_onset_plus_1")
            d2 = a.get("hnr_r_minus_hr", {}).get("trial_onset_plus_2")
            s1, s2 = _sign(d1), _sign(d2)
            verdict = {"neg": "**shown** (below HR)", "zero": "**consistent** (the interval contains 0)",
                       "pos": "**refuted**", "na": "not measured"}[s1]
            extra = ""
            if s1 == "pos":
                extra = {"neg": "; one trial later it is below HR's level", "zero": "; one trial later it is at HR's level",
                         "pos": "; one trial later it is still above", "na": ""}[s2]
                extra += f" ({_ci(d2)})" if s2 != "na" else ""
            out.append(f"- {maze}: {label}'s HNR-R falls to HR's level or below at once (trial {onset + 1}): "
                       f"{verdict} (HNR-R minus HR {_ci(d1)}){extra}.")
        if q:
            label, a = q
            ix = a["index"].get("index_vs_hr")
            verdict = {"zero": "**consistent** (index vs HR contains 0)", "pos": "**refuted** (index vs HR above 0)",
                       "neg": "**refuted** (index vs HR below 0: worse than naive)", "na": "not measured"}[_sign(ix)]
            out.append(f"- {maze}: {label}'s HNR-R learns like a naive agent once rewarded: {verdict} ({_ci(ix)}).")
        if dyna and q:
            a, b = dyna[1]["index"].get("index_vs_hnr"), q[1]["index"].get("index_vs_hnr")
            ov = _overlap(a, b)
            if ov is not None:
                ok = not ov and a["mean"] > b["mean"]
                out.append(f"- {maze}: index vs HNR separates {dyna[0]} from {q[0]}: "
                           + ("**shown**" if ok else "**not shown**")
                           + f" ({_ci(a)} vs {_ci(b)}" + (", non-overlapping)." if not ov else ", overlapping)."))
    return out


def _tolman_honzik(metrics_by_maze: dict[str, dict]) -> str:
    parts = []
    for maze, m in metrics_by_maze.items():
        for agent, a in m["agents"].items():
            cu = a.get("hnr_r_minus_hr", {})
            s1, s2 = _sign(cu.get("trial_onset_plus_1")), _sign(cu.get("trial_onset_plus_2"))
            if s1 in ("neg", "zero"):
                word = "matches HR at once"
            elif s2 in ("neg", "zero"):
                word = "matches HR one trial later"
            else:
                word = "does not match HR within a trial"
            parts.append(f"{agent} on {maze} {word}")
    return "; ".join(parts)


def _notes(metrics_by_maze: dict[str, dict]) -> str:
    cov = []
    for maze, m in metrics_by_maze.items():
        dyna = _by_algorithm(m, "dyna-q")
        if dyna:
            c = dyna[1].get("groups", {}).get("HR", {}).get("cells_visited_trial_1")
            if c and c.get("mean") is not None:
                cov.append(f"{100 * c['mean']:.0f}% ({maze})")
    coverage = (f" In that first trial {dyna[0] if cov else 'Dyna-Q'}'s HR group visits on average "
                + ", ".join(cov) + " of the cells reachable from the start, so its model is largely complete "
                "after one trial; where it is complete, index vs HR cannot be large for a Dyna agent whatever it "
                "learned without reward, and index vs HNR is the measure that separates the agents.") if cov else ""
    return (
        "Notes. Q-learning with reward 0 everywhere and Q = 0 keeps its Q table exactly 0 while unrewarded (a test "
        "checks this), so its unrewarded trials are random walks that leave nothing it can use later. Dyna-Q's values "
        "stay 0 as well, but its model of the maze grows with every step. Dyna-Q+'s exploration bonus "
        "kappa * sqrt(tau) enters planning before any reward, so its values are non-zero and it does not random-walk "
        "even when never rewarded (the goal, a terminal state with no bonus beyond it, becomes a place it avoids); its "
        "HNR group is therefore not a reward-free baseline in the same sense. With Q = 0 the first trial of every "
        "group is a random walk until the goal is hit." + coverage + " The groups of an agent share random streams "
        "(common random numbers: run r of HR, HNR and HNR-R starts from the same streams), so every difference "
        "between groups is bootstrapped paired by run. Where index vs HR is below 0 for a Dyna agent (HNR-R doing worse after its first reward than "
        "HR after its first), a likely cause is that the k planning updates of a step are spread over the whole "
        "model: ten unrewarded trials have filled it with more pairs, and given each cell more predecessors, than "
        "HR's one trial, so fewer of those updates carry the new reward back along the path."
    )


def _sensitivity_lines(sens: dict, metrics_by_maze: dict[str, dict] | None = None) -> list[str]:
    rows = pd.DataFrame(sens.get("rows", []))
    if rows.empty:
        return []
    st = sens.get("settings", {})
    agent = st.get("agent", {})
    main_runs = {maze: m.get("runs") for maze, m in (metrics_by_maze or {}).items()}
    fewer = [maze for maze, r in st.get("runs", {}).items() if main_runs.get(maze) and r < main_runs[maze]]
    lines = [
        "### Sensitivity of the index",
        "",
        "![latent-learning index against k and the unrewarded phase](figures/latent-sensitivity.png)",
        "",
        f"Agent {agent.get('agent', '?')} ({', '.join(f'{k} {v}' for k, v in agent.items() if k != 'agent')}); "
        f"runs per group: {', '.join(f'{k} {v}' for k, v in st.get('runs', {}).items())}"
        + (f" (fewer than the main experiments' on {', '.join(fewer)}, to keep the stage fast)" if fewer else "")
        + "; "
        f"trials capped at {', '.join(f'{k} {v}' for k, v in st.get('max_episode_steps', {}).items())} steps.",
        "",
        "| maze | sweep | k | unrewarded trials | index vs HNR | index vs HR |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows.itertuples():
        lines.append(f"| {r.maze} | {r.sweep} | {r.k} | {r.unrewarded_trials} "
                     f"| {_fmt(r.index_vs_hnr)} [{_fmt(r.index_vs_hnr_low)}, {_fmt(r.index_vs_hnr_high)}] "
                     f"| {_fmt(r.index_vs_hr)} [{_fmt(r.index_vs_hr_low)}, {_fmt(r.index_vs_hr_high)}] |")
    lines.append("")
    for maze, d in rows.groupby("maze", sort=False):
        ks = d[d["sweep"] == "k"].sort_values("k")
        if len(ks) >= 2:
            first, last = ks.iloc[0], ks.iloc[-1]
            sep = first["index_vs_hnr_high"] < last["index_vs_hnr_low"]
            pos = [int(k) for k, low in zip(ks["k"], ks["index_vs_hnr_low"]) if low > 0]
            lines.append(
                f"- {maze}: index vs HNR goes from {_fmt(first['index_vs_hnr'])} at k = {int(first['k'])} to "
                f"{_fmt(last['index_vs_hnr'])} at k = {int(last['k'])} "
                + ("(non-overlapping intervals)" if sep else "(the intervals overlap)")
                + "; its interval lies above 0 for k in " + (", ".join(map(str, pos)) if pos else "none of the values")
                + "; index vs HR has an interval above 0 for k in "
                + (", ".join(str(int(k)) for k, low in zip(ks["k"], ks["index_vs_hr_low"]) if low > 0) or "none of the values")
                + "."
            )
        on = d[d["sweep"] == "onset"].sort_values("unrewarded_trials")
        if len(on) >= 2:
            first, last = on.iloc[0], on.iloc[-1]
            sep = not (first["index_vs_hr_high"] >= last["index_vs_hr_low"] and last["index_vs_hr_high"] >= first["index_vs_hr_low"])
            lines.append(
                f"- {maze}: with {int(first['unrewarded_trials'])} unrewarded trials index vs HR is {_fmt(first['index_vs_hr'])}, "
                f"with {int(last['unrewarded_trials'])} it is {_fmt(last['index_vs_hr'])} "
                + ("(non-overlapping intervals)." if sep else "(the intervals overlap: no detectable effect of the phase's length).")
            )
    lines.append("")
    return lines


def report_section(metrics_by_maze: dict[str, dict], sensitivity_metrics: dict | None) -> str:
    """Markdown for REPORT.md: the latent-learning results per maze, checked against Tolman &
    Honzik's observation, and the sensitivity of the index. Every verdict is computed from the
    intervals in the metrics; nothing about the outcome is written in advance."""
    lines = [
        "## Latent learning (Tolman & Honzik 1930)",
        "",
        "**Observation** (Tolman & Honzik 1930): rats not rewarded until day 11 (HNR-R) made, from day 12 on, as few "
        "errors as rats rewarded every day (HR), or fewer, within about a day of the first reward; rats never rewarded "
        "(HNR) kept making errors. The learning done without reward was latent.",
        "",
        "Here a trial is an episode from start to goal, errors are entries into blind alleys and Q starts at 0. "
        "Reward arrives only on entering the goal, so the first trial that can show an effect is the one after "
        "HNR-R's first rewarded trial. *Index vs HR* = HR's errors on trial 2 minus HNR-R's on that trial (both "
        "have had one rewarded trial; positive = the unrewarded trials helped); *index vs HNR* = HNR's minus HNR-R's "
        "errors on that trial (same experience, one reward; positive = the reward was used at once). "
        "Verdicts below are read off the 95% intervals: \"at HR's level\" means the interval of the difference "
        "contains 0, \"below\"/\"above\" that it excludes 0.",
        "",
    ]
    for maze, m in metrics_by_maze.items():
        lines += _maze_section(maze, m)
    checks = _expected_checks(metrics_by_maze)
    if checks:
        lines += ["**Expected** (the issue), judged from the intervals:", ""] + checks + [""]
    th = _tolman_honzik(metrics_by_maze)
    if th:
        lines += [f"**Against Tolman & Honzik** (HNR-R matched HR within about a day of the reward): {th}.", ""]
    lines += [_notes(metrics_by_maze), ""]
    if sensitivity_metrics:
        lines += _sensitivity_lines(sensitivity_metrics, metrics_by_maze)
    return "\n".join(lines).rstrip() + "\n"


if __name__ == "__main__":
    stage_main(main)
