"""Kind ``latent-sensitivity``: how the latent-learning index of one Dyna agent moves with the
number of planning steps k and with the length of the unrewarded phase (the protocol of kind
``latent``, :mod:`pipeline.kinds.latent`).

Schema (every key required except ``onset`` and ``title``)::

    latent-sensitivity:
      kind: latent-sensitivity
      mazes: [tmaze, tolman-honzik]          # built-in maze names or map paths
      agent: {agent: dyna-q, alpha: 0.5, gamma: 0.9, epsilon: 0.1, planning_steps: 10}
                                             # planning_steps = the k of the onset sweep (default 10)
      ks: [0, 1, 5, 10, 50]                  # k sweep (at HNR-R onset `onset`)
      onsets: [3, 6, 11, 16]                 # onset sweep: first rewarded trial of HNR-R
      onset: 11                              # optional, default 11
      trials: 20                             # >= max(onsets, onset) + 1
      runs: {tmaze: 100, tolman-honzik: 20}  # an int or maze -> int
      seed: 7
      max_episode_steps: {tmaze: 2000, tolman-honzik: 10000}   # an int, null, or maze -> int

Each (k, onset) runs HR, HNR and HNR-R with ``trials`` trials, ``runs`` runs, root ``seed`` and the
cap ``max_episode_steps`` (``max_steps = trials * cap``, so no run is cut short); a config shared by
the two sweeps is one curve. The table has one row per (maze, sweep, k, onset): ``maze, agent,
sweep ("k" | "onset"), k, onset_trial, unrewarded_trials, runs, index_vs_hnr(_low, _high),
index_vs_hr(_low, _high), hnr_r_errors, hr_matched_errors, hnr_same_trial_errors``.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np

from latent.analysis.latent_learning import DEFAULT_ONSET_TRIAL, blind_cells, latent_learning_index, trial_measures
from latent.common.errors import ConfigError, LatentError
from latent.run.config import RunConfig
from latent.world.transitions import world_of
from pipeline.common import finite
from pipeline.experiments import Curve, Experiment
from pipeline.figures import figure, save
from pipeline.latent_report import sensitivity_section

TABLES = ("curves",)
RECORDED = False
KEYS = ("mazes", "agent", "ks", "onsets", "onset", "trials", "runs", "seed", "max_episode_steps")
DEFINITIONS = {
    "index_vs_hr": "HR errors on trial 2 minus HNR-R errors on trial onset+1 (one rewarded trial each); "
    "positive = the unrewarded trials helped",
    "index_vs_hnr": "HNR minus HNR-R errors on trial onset+1 (same experience, one reward); "
    "positive = the one reward helped at once",
}


def _int(value, where: str, low: int, high: int = 10**9) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ConfigError(f"{where}: {value!r} must be an integer in [{low}, {high}]")
    return value


def _per_maze(value, where: str, mazes: list[str], low: int, allow_none: bool = False) -> dict[str, int | None]:
    """An int (or null) for every maze, or a mapping maze -> int."""
    if isinstance(value, dict):
        extra = [m for m in value if m not in mazes]
        if extra:
            raise ConfigError(f"{where}.{extra[0]}: not one of mazes")
        missing = [m for m in mazes if m not in value]
        if missing:
            raise ConfigError(f"{where}.{missing[0]}: missing")
        return {m: (None if value[m] is None and allow_none else _int(value[m], f"{where}.{m}", low)) for m in mazes}
    if value is None and allow_none:
        return {m: None for m in mazes}
    v = _int(value, where, low)
    return {m: v for m in mazes}


def _reward_name(reward_from: int | None) -> str:
    return "HR" if reward_from == 1 else "HNR" if reward_from is None else f"HNR-R@{reward_from}"


def _label(maze: str, k: int, reward_from: int | None) -> str:
    return f"{maze}/k={k}/{_reward_name(reward_from)}"


def _cases(settings: dict) -> list[tuple[str, int, int]]:
    base_k = settings["base_k"]
    return [("k", int(k), settings["onset"]) for k in settings["ks"]] + [
        ("onset", base_k, int(t)) for t in settings["onsets"]
    ]


def parse(name: str, raw: dict, where: str) -> Experiment:
    for key in raw:
        if key not in ("kind", "title", *KEYS):
            raise ConfigError(f"{where}.{key}: unknown key (expected kind, title, {', '.join(KEYS)})")
    for key in KEYS:
        if key not in raw and key != "onset":
            raise ConfigError(f"{where}.{key}: missing")
    mazes = raw["mazes"]
    if (
        not isinstance(mazes, list)
        or not mazes
        or not all(isinstance(m, str) for m in mazes)
        or len(set(mazes)) != len(mazes)
    ):
        raise ConfigError(f"{where}.mazes: expected a non-empty list of distinct maze names")
    for i, m in enumerate(mazes):
        try:
            world_of(m)
        except LatentError as exc:
            raise ConfigError(f"{where}.mazes[{i}]: {exc}") from None
    agent = raw["agent"]
    if not isinstance(agent, dict) or "agent" not in agent:
        raise ConfigError(f"{where}.agent.agent: missing")
    if agent["agent"] not in ("dyna-q", "dyna-q+"):
        raise ConfigError(f"{where}.agent.agent: {agent['agent']!r} must be dyna-q or dyna-q+ (k varies)")
    values = {k: v for k, v in agent.items() if k != "agent"}
    settings: dict = {"mazes": mazes, "agent": dict(agent)}
    for key, low in (("ks", 0), ("onsets", 2)):
        values_ = raw[key]
        if not isinstance(values_, list) or not values_:
            raise ConfigError(f"{where}.{key}: expected a non-empty list of integers")
        settings[key] = [_int(v, f"{where}.{key}[{i}]", low, 100_000) for i, v in enumerate(values_)]
    settings["onset"] = _int(raw.get("onset", DEFAULT_ONSET_TRIAL), f"{where}.onset", 2, 10_000)
    settings["trials"] = _int(raw["trials"], f"{where}.trials", 3, 10_000)
    need = max(settings["onsets"] + [settings["onset"]]) + 1
    if settings["trials"] < need:
        raise ConfigError(f"{where}.trials: {settings['trials']} must be >= {need} (the index reads trial onset + 1)")
    settings["runs"] = _per_maze(raw["runs"], f"{where}.runs", mazes, 2)
    settings["seed"] = _int(raw["seed"], f"{where}.seed", 0, 2**63 - 1)
    settings["max_episode_steps"] = _per_maze(
        raw["max_episode_steps"], f"{where}.max_episode_steps", mazes, 1, allow_none=True
    )
    first = mazes[0]
    cap0 = settings["max_episode_steps"][first]
    protocol = {"episodes": settings["trials"], "max_episode_steps": cap0, "runs": settings["runs"][first]}
    protocol |= {"seed": settings["seed"], "max_steps": settings["trials"] * cap0 if cap0 else None}
    base = RunConfig.build(first, agent["agent"], values, protocol, where=f"{where}.", where_params=f"{where}.agent.")
    settings["base_k"] = base.params.planning_steps  # the schema's default where the agent gives none

    curves: dict[str, Curve] = {}
    for maze in mazes:
        cap = settings["max_episode_steps"][maze]
        for _, k, t in _cases(settings):
            for reward_from in (1, None, t):
                label = _label(maze, k, reward_from)
                if label in curves:
                    continue
                config = replace(
                    base,
                    maze=maze,
                    max_episode_steps=cap,
                    max_steps=settings["trials"] * cap if cap else None,
                    runs=settings["runs"][maze],
                ).with_values({"planning_steps": int(k), "reward_from_episode": reward_from}, where=f"{where}.")
                curves[label] = Curve(label, _reward_name(reward_from), None, config)
    return Experiment(
        name=name,
        title=str(raw.get("title", name)),
        kind=str(raw["kind"]),
        curves=tuple(curves.values()),
        settings=settings,
    )


def aggregate(exp, runs, est):
    import pandas as pd

    settings = exp.settings
    agent = settings["agent"]["agent"]
    rows = []
    for maze in settings["mazes"]:
        blind = blind_cells(world_of(maze))
        trials = settings["trials"]
        memo: dict[str, np.ndarray] = {}

        def errors(k: int, reward_from: int | None, maze=maze, blind=blind, memo=memo, trials=trials) -> np.ndarray:
            label = _label(maze, k, reward_from)
            if label not in memo:
                c = runs[label]
                memo[label] = trial_measures(
                    c.states, c.next_states, c.episodes, c.lengths, blind, trials, n_episodes=c.n_episodes
                )["errors"]
            return memo[label]

        for sweep, k, t in _cases(settings):
            groups = {"HR": errors(k, 1), "HNR": errors(k, None), "HNR-R": errors(k, t)}
            ix = latent_learning_index(
                groups, t, est.rng(maze, f"k={k}", f"onset={t}"), resamples=est.resamples, paired=True
            )  # one seed for all groups: paired runs
            row = {
                "maze": maze,
                "agent": agent,
                "sweep": sweep,
                "k": k,
                "onset_trial": t,
                "unrewarded_trials": t - 1,
                "runs": settings["runs"][maze],
            }
            for name in ("index_vs_hnr", "index_vs_hr"):
                row[name], row[f"{name}_low"], row[f"{name}_high"] = (ix[name][q] for q in ("mean", "low", "high"))
            for name in ("hnr_r_errors", "hr_matched_errors", "hnr_same_trial_errors"):
                row[name] = ix[name]["mean"]
            rows.append(row)
    df = pd.DataFrame(rows)
    shown = {k: v for k, v in settings.items() if k != "base_k"}
    metrics = {
        "experiment": exp.name,
        "title": exp.title,
        "kind": exp.kind,
        "settings": shown,
        "bootstrap": {"resamples": est.resamples, "level": 0.95},
        "definitions": DEFINITIONS,
        "rows": df.to_dict(orient="records"),
    }
    return {"curves": df}, json.loads(json.dumps(finite(metrics), allow_nan=False, default=float))


def plot(exp, curves, metrics, out_png, out_svg) -> None:
    """Drawn from the rows of ``metrics.json`` (full precision; the CSV keeps 6 digits)."""
    import pandas as pd

    plot_sensitivity(pd.DataFrame(metrics["rows"]), out_png, out_svg)


def report(metrics: dict, context) -> dict[str, str]:
    latent = {m["maze"]: m for m in context.metrics.values() if m.get("kind") == "latent"}
    return {name: sensitivity_section(m, latent) for name, m in metrics.items()}


def plot_sensitivity(df, out_png, out_svg) -> None:
    """One figure: the index against k (left) and against the length of the unrewarded phase
    (right), one row per maze (the mazes' error scales differ by two orders of magnitude), the
    index vs HNR solid and vs HR dashed, with 95% intervals."""
    mazes = list(dict.fromkeys(df["maze"]))
    runs_of = {maze: int(df.loc[df["maze"] == maze, "runs"].iloc[0]) for maze in mazes}
    agent = ", ".join(dict.fromkeys(df["agent"])) if "agent" in df else "Dyna-Q"
    with figure((9.0, 3.2 * len(mazes) + 0.4)) as fig:
        axes = fig.subplots(len(mazes), 2, squeeze=False, sharey="row")
        for i, maze in enumerate(mazes):
            for j, (sweep, x, xlabel) in enumerate(
                (("k", "k", "Planning steps k"), ("onset", "unrewarded_trials", "Unrewarded trials before reward"))
            ):
                ax = axes[i, j]
                d = df[(df["maze"] == maze) & (df["sweep"] == sweep)].sort_values(x)
                for name, ls, marker, color in (
                    ("index_vs_hnr", "-", "o", "tab:blue"),
                    ("index_vs_hr", "--", "s", "tab:orange"),
                ):
                    yerr = np.vstack([d[name] - d[f"{name}_low"], d[f"{name}_high"] - d[name]])
                    ax.errorbar(
                        d[x],
                        d[name],
                        yerr=yerr,
                        ls=ls,
                        marker=marker,
                        ms=4,
                        lw=1.4,
                        capsize=3,
                        color=color,
                        label=name.replace("index_vs_hnr", "index vs HNR").replace("index_vs_hr", "index vs HR"),
                    )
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
        fig.suptitle(
            f"Latent-learning index ({agent}) against k and the length of the unrewarded phase\n"
            "error bars: 95% bootstrap intervals over runs",
            fontsize=10,
        )
        fig.tight_layout()
        save(fig, out_png, out_svg)
