"""Stage ``aggregate``: raw runs -> ``curves.csv`` (the figure's table), ``cumulative.csv`` (the
cumulative-reward band of every curve, which recordings draw) and ``metrics.json``; pure functions
over ``runs x steps`` arrays.

Definitions (written into ``metrics.json`` beside the numbers):

- *cumulative reward* at step t: goals reached in steps 1..t, per run; the curve is the mean over
  runs with a 95% percentile-bootstrap interval over runs, at every step of runs up to 1000 steps
  and at about 1000 evenly spaced steps of longer ones (:func:`step_grid`).
- *reward after the switch*: cumulative reward at the last step minus that at the switch step.
- *adapted* (changing mazes): a run adapted if, after the switch, it completed an episode that
  entered a cell opened at the switch: in the blocking maze that is reaching the goal through the
  new gap, in the shortcut maze taking the shortcut. Reported as the fraction of runs.
- *switched* (changing mazes): a run switched to the new route if at least half of its last 10
  episodes completed after the switch entered a cell opened at the switch (the book's "switched to
  the shortcut": a policy change, not a lucky exploratory pass).
- *steps per episode* (episode protocols): mean over the runs that completed the episode.
- *first optimal episode*: per run, the first episode whose length equals the BFS shortest path.

Every bootstrap takes its own Generator, seeded from ``bootstrap.seed``, the experiment, the
curve and the measure's name, so adding a curve never changes another's interval.

    python -m pipeline.aggregate EXPERIMENT
"""

from __future__ import annotations

import json
import zlib
from dataclasses import dataclass

import numpy as np
import pandas as pd

from latent.mazes import load_maze
from latent.stats import bootstrap_mean_ci, resample_counts
from latent.world import build_world
from pipeline.common import RESULTS, stage_main, write_text
from pipeline.experiments import Experiment, bootstrap_settings, experiment_from_argv, load_params

DEFINITIONS = {
    "cumulative_reward": "goals reached in steps 1..t, mean over runs, 95% percentile bootstrap over runs",
    "reward_after_switch": "cumulative reward at the last step minus cumulative reward at the switch step",
    "adapted_fraction": "fraction of runs that, after the switch, completed an episode entering a cell opened at the switch",
    "switched_fraction": "fraction of runs in which at least half of the last 10 episodes completed after the switch entered a cell opened at the switch",
    "episodes_to_plateau": "first episode from which the mean steps per episode stays within 10% (either side) of its mean over the last 10 episodes; the interval bootstraps runs and recomputes it",
    "steps_per_episode": "steps of episode i, mean over the runs that completed it",
    "first_optimal_episode": "per run, the first episode (1-based) whose length equals the BFS shortest path; runs that never do are left out (see n)",
    "last10_steps_per_episode": "per run, mean steps over its last 10 completed episodes",
}


@dataclass(frozen=True)
class CurveRuns:
    """One curve's raw runs as padded ``runs x T`` matrices (-1 padding) plus real lengths."""

    label: str
    rewards: np.ndarray
    states: np.ndarray
    next_states: np.ndarray
    episodes: np.ndarray
    lengths: np.ndarray


def curve_runs(frame: pd.DataFrame) -> dict[str, CurveRuns]:
    out = {}
    for label, df in frame.groupby("curve", observed=True, sort=False):
        runs = df["run"].to_numpy()
        steps = df["step"].to_numpy() - 1
        n_runs, width = int(runs.max()) + 1, int(steps.max()) + 1
        lengths = np.bincount(runs, minlength=n_runs)

        def matrix(col: str) -> np.ndarray:
            m = np.full((n_runs, width), -1, dtype=np.int32)
            m[runs, steps] = df[col].to_numpy()
            return m

        out[str(label)] = CurveRuns(str(label), matrix("reward"), matrix("state"), matrix("next_state"),
                                    matrix("episode"), lengths)
    return out


def seeded(seed: int, *names: str) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, *(zlib.crc32(n.encode()) for n in names)])))


def interval(samples: np.ndarray, rng: np.random.Generator, resamples: int) -> dict:
    est = bootstrap_mean_ci(samples, rng, resamples=resamples)
    return {k: (float(v) if k != "n" else int(v)) for k, v in est.items()}


def cumulative(c: CurveRuns) -> np.ndarray:
    """(runs, T) cumulative reward; a run that ended early carries its total on flat."""
    return np.cumsum(np.maximum(c.rewards, 0), axis=1).astype(np.float64)


def completed_episode_lengths(c: CurveRuns, goal: int, max_episode_steps: int | None) -> np.ndarray:
    """(runs, E) steps of each completed episode; NaN where a run did not complete it.

    A run's last episode is completed only if it ended at the goal or at its cap (a run cut off
    by the step budget leaves its last episode unfinished).
    """
    n_runs = len(c.lengths)
    width = int(c.episodes.max()) + 1
    out = np.full((n_runs, width), np.nan)
    for r in range(n_runs):
        n = c.lengths[r]
        counts = np.bincount(c.episodes[r, :n], minlength=width).astype(np.float64)
        last = c.episodes[r, n - 1]
        finished = c.next_states[r, n - 1] == goal or (max_episode_steps is not None and counts[last] >= max_episode_steps)
        done = last + 1 if finished else last
        out[r, :done] = counts[:done]
    return out


def episodes_through_opened(c: CurveRuns, switch_step: int, opened: np.ndarray, goal: int) -> list[np.ndarray]:
    """Per run, for each episode completed at the goal after the switch (in order): did it enter an
    opened cell after the switch?"""
    out = []
    step = np.arange(1, c.rewards.shape[1] + 1)
    opened_cells = np.flatnonzero(opened)
    for r in range(len(c.lengths)):
        after = (step > switch_step) & (step <= c.lengths[r])
        ep = c.episodes[r]
        entered = after & np.isin(c.next_states[r], opened_cells) & (c.next_states[r] != c.states[r])
        finished = ep[after & (c.next_states[r] == goal)]
        out.append(np.isin(finished, ep[entered]))
    return out


def adapted(c: CurveRuns, switch_step: int, opened: np.ndarray, goal: int) -> np.ndarray:
    """(runs,) 1.0 where, after the switch, an episode that entered an opened cell ended at the goal."""
    return np.array([float(x.any()) for x in episodes_through_opened(c, switch_step, opened, goal)])


def switched(c: CurveRuns, switch_step: int, opened: np.ndarray, goal: int, last: int = 10) -> np.ndarray:
    """(runs,) 1.0 where at least half of the last ``last`` post-switch episodes used an opened cell."""
    return np.array([float(x.size > 0 and x[-last:].mean() >= 0.5)
                     for x in episodes_through_opened(c, switch_step, opened, goal)])


def episodes_to_plateau(mean_steps: np.ndarray, tolerance: float = 0.1, last: int = 10) -> int:
    """First episode (1-based) from which ``mean_steps`` stays within ``tolerance`` of its final
    level (the mean of its last ``last`` episodes), on either side."""
    level = np.nanmean(mean_steps[-last:])
    outside = np.flatnonzero(np.abs(mean_steps - level) > tolerance * level)
    return int(outside[-1] + 2) if outside.size else 1


def plateau_interval(lengths: np.ndarray, rng: np.random.Generator, resamples: int) -> dict:
    """:func:`episodes_to_plateau` of the mean curve, with a percentile-bootstrap interval: runs
    are resampled, each resample's mean curve gives its own plateau episode."""
    valid = ~np.isnan(lengths)
    values = np.where(valid, lengths, 0.0)
    weights = resample_counts(rng, lengths.shape[0], resamples)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = values.sum(axis=0) / valid.sum(axis=0)
        curves = (weights @ values) / (weights @ valid.astype(np.float64))
    boot = np.array([episodes_to_plateau(c) for c in curves], dtype=np.float64)
    low, high = np.quantile(boot, [0.025, 0.975])
    return {"mean": float(episodes_to_plateau(mean)), "low": float(low), "high": float(high), "n": int(lengths.shape[0])}


CURVE_POINTS = 1000  # a cumulative-reward curve is estimated at no more than about this many steps


def step_grid(n_steps: int, points: int = CURVE_POINTS) -> np.ndarray:
    """1-based steps at which a curve is estimated: every step up to ``points`` steps, else step 1,
    every k-th step and the last (k the smallest stride that fits), so the cost of a bootstrap
    band does not grow with the run length. Figures and recordings draw straight lines between."""
    stride = max(1, -(-n_steps // points))
    return np.unique(np.r_[1, np.arange(stride, n_steps + 1, stride), n_steps])


def cumulative_curves(exp: Experiment, runs: dict[str, CurveRuns], resamples: int, seed: int) -> pd.DataFrame:
    """Per curve, on its :func:`step_grid`: mean cumulative reward over runs with its 95% band."""
    rows = []
    for label, c in runs.items():
        cum = cumulative(c)
        steps = step_grid(cum.shape[1])
        band = bootstrap_mean_ci(cum[:, steps - 1], seeded(seed, exp.name, label, "cumulative"), resamples=resamples)
        rows.append(pd.DataFrame({"curve": label, "step": steps, **{k: band[k] for k in ("mean", "low", "high")}}))
    return pd.concat(rows, ignore_index=True)


def aggregate_steps(exp: Experiment, runs: dict[str, CurveRuns], resamples: int, seed: int) -> dict:
    maze = load_maze(exp.maze)
    world = build_world(maze)
    opened = maze.walls[0] & ~maze.walls[1]
    agents = {}
    for label, c in runs.items():
        cum = cumulative(c)
        m = {"final_cumulative_reward": interval(cum[:, -1], seeded(seed, exp.name, label, "final"), resamples)}
        if exp.switch_step:
            gained = cum[:, -1] - cum[:, exp.switch_step - 1]
            m["reward_before_switch"] = interval(cum[:, exp.switch_step - 1], seeded(seed, exp.name, label, "before"), resamples)
            m["reward_after_switch"] = interval(gained, seeded(seed, exp.name, label, "after"), resamples)
            if opened.any():
                m["adapted_fraction"] = interval(adapted(c, exp.switch_step, opened, maze.goal),
                                                 seeded(seed, exp.name, label, "adapted"), resamples)
                m["switched_fraction"] = interval(switched(c, exp.switch_step, opened, maze.goal),
                                                  seeded(seed, exp.name, label, "switched"), resamples)
        agents[label] = m
    return {
        "shortest_path": {"before": world.shortest_path_length(0), "after": world.shortest_path_length(1)},
        "agents": agents,
    }


def aggregate_episodes(exp: Experiment, runs: dict[str, CurveRuns], resamples: int, seed: int) -> tuple[pd.DataFrame, dict]:
    maze = load_maze(exp.maze)
    optimum = build_world(maze).shortest_path_length(0)
    cap = exp.curves[0].config.max_episode_steps
    rows, agents = [], {}
    for label, c in runs.items():
        lens = completed_episode_lengths(c, maze.goal, cap)[:, : exp.episodes]
        band = bootstrap_mean_ci(lens, seeded(seed, exp.name, label, "curve"), resamples=resamples)
        rows.append(pd.DataFrame({"curve": label, "episode": np.arange(1, lens.shape[1] + 1), **{k: band[k] for k in ("mean", "low", "high")}}))
        hit = lens == optimum
        first = np.where(hit.any(axis=1), hit.argmax(axis=1) + 1.0, np.nan)
        last10 = np.array([np.nanmean(row[~np.isnan(row)][-10:]) for row in lens])
        agents[label] = {
            "episodes_to_plateau": plateau_interval(lens, seeded(seed, exp.name, label, "plateau"), resamples),
            "first_optimal_episode": interval(first, seeded(seed, exp.name, label, "first"), resamples),
            "last10_steps_per_episode": interval(last10, seeded(seed, exp.name, label, "last10"), resamples),
            "episode_2_steps": interval(lens[:, 1], seeded(seed, exp.name, label, "ep2"), resamples) if lens.shape[1] > 1 else None,
        }
    return pd.concat(rows, ignore_index=True), {"shortest_path": {"before": optimum}, "agents": agents}


def aggregate_experiment(exp: Experiment, frame: pd.DataFrame, resamples: int, seed: int) -> tuple[dict[str, pd.DataFrame], dict]:
    """``({"curves": the figure's table, "cumulative": cumulative-reward bands}, metrics)``.

    For step protocols the figure *is* the cumulative-reward band, so both names hold one table.
    """
    runs = curve_runs(frame)
    cumulative_band = cumulative_curves(exp, runs, resamples, seed)
    if exp.kind == "steps":
        curves, metrics = cumulative_band, aggregate_steps(exp, runs, resamples, seed)
    elif exp.kind == "episodes":
        curves, metrics = aggregate_episodes(exp, runs, resamples, seed)
    else:
        from pipeline.latent_stage import aggregate_latent

        curves, metrics = aggregate_latent(exp, runs, resamples, seed)
    header = {"experiment": exp.name, "title": exp.title, "kind": exp.kind, "maze": exp.maze,
              "runs": exp.curves[0].config.runs, "switch_step": exp.switch_step,
              "bootstrap": {"resamples": resamples, "level": 0.95}, "definitions": DEFINITIONS}
    return {"curves": curves, "cumulative": cumulative_band}, {**header, **metrics}


def main(argv: list[str]) -> None:
    params = load_params()
    exp = experiment_from_argv(argv, "aggregate", params)
    resamples, seed = bootstrap_settings(params)
    folder = RESULTS / exp.name
    frame = pd.read_parquet(folder / "runs.parquet")
    tables, metrics = aggregate_experiment(exp, frame, resamples, seed)
    for name, table in tables.items():
        write_text(folder / f"{name}.csv", table.to_csv(index=False, float_format="%.6g"))
    curves = tables["curves"]
    write_text(folder / "metrics.json", json.dumps(finite(metrics), indent=2, allow_nan=False) + "\n")
    print(f"{exp.name}: {len(curves)} curve points, metrics for {len(metrics['agents'])} curves")


def finite(x):
    """JSON-safe copy: NaN (an interval with no runs) becomes null."""
    if isinstance(x, dict):
        return {k: finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [finite(v) for v in x]
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


if __name__ == "__main__":
    stage_main(main)
