"""Kind ``updates-until-optimal``: Sutton & Barto's Example 8.4 (2018, p. 170-171). Each agent runs on
a maze at increasing resolution (``MAZE@f``, :func:`latent.world.mazes.scale_maze`) until the greedy
policy from the start reaches the goal within ``(1 + until_optimal)`` times the BFS shortest path
(checked at every episode end, :class:`latent.run.simulate.RunConfig`); the measure is the Q-updates
done until then (real and planning) and the real steps. A run that is not there after ``cap_steps``
steps is counted as not reached, never dropped: the means are over the runs that reached, with
``reached`` / ``runs`` beside them.

Schema: ``maze``, ``factors`` (increasing integers >= 1), ``agents`` (label -> agent and
parameters, as every curve kind), ``runs`` (an integer, or factor -> integer), ``until_optimal``,
``cap_steps``, ``seed``, optional ``title`` and ``ratio`` ([numerator label, denominator label];
default the first two agents). One curve per agent and factor, labelled ``"<agent> f=<f>"``.

Estimates (95% percentile bootstrap over runs, :mod:`pipeline.estimates`):

- per agent and size: mean updates and steps until optimal over the runs that reached;
- per size: the ratio of the two agents' mean updates, runs resampled jointly (run r of both
  agents shares its root seed and run index); beside it, under the common reproduction's counting
  (ShangtongZhang/reinforcement-learning-an-introduction, chapter08/maze.py, which also counts each
  real step of prioritized sweeping as an update), the numerator's updates over the denominator's
  updates plus its real steps (``ratio_with_real_steps``); and the two factors the ratio is the
  product of: the steps ratio (``steps_ratio``, numerator's mean steps over the denominator's)
  and the denominator's updates per real step (``den_updates_per_step``), so the explanation of a
  ratio below the book's is judged from intervals (claims.yaml); and the fraction of the
  denominator's runs that reached (``den_reached_fraction``);
- per agent: the growth exponent b of ``updates ~ states^b`` (least squares on log-log over the
  sizes where at least :data:`FIT_REACHED` of the runs reached), each bootstrap resample refitting
  the slope from resampled means at every size.
"""

from __future__ import annotations

import math

import numpy as np

from latent.analysis.stats import Statistic, resample_counts
from latent.common.errors import ConfigError, LatentError
from latent.run.config import RunConfig
from latent.world.transitions import world_of
from pipeline.claims import Targets, claim_lines, fmt
from pipeline.experiments import Curve, Experiment, agent_specs

TABLES = ("curves", "ratios")
RECORDED = False
KEYS = ("maze", "factors", "agents", "runs", "until_optimal", "cap_steps", "seed")
FIT_REACHED = 0.9  # a size enters the exponent fit when at least this fraction of its runs reached

DEFINITIONS = {
    "updates_until_optimal": "Q-updates (real and planning; prioritized sweeping's all come off its queue) until the "
    "end of the first episode after which the greedy policy from the start (first maximal "
    "action: up, down, left, right) reaches the goal within (1 + until_optimal) x the BFS "
    "shortest path; mean over the runs that reached within cap_steps",
    "steps_until_optimal": "real steps until then, same runs",
    "reached": "runs that reached within cap_steps (the others are counted here and left out of the means)",
    "ratio": "mean updates until optimal of the ratio's numerator agent over its denominator's, runs resampled jointly",
    "ratio_with_real_steps": "the numerator's mean updates over the denominator's mean updates plus real steps (the "
    "common reproduction's count for prioritized sweeping, whose queue updates leave out the real step), jointly",
    "steps_ratio": "the numerator's mean real steps until optimal over the denominator's, runs resampled jointly",
    "den_updates_per_step": "the denominator's mean updates over its mean real steps until optimal",
    "den_reached_fraction": "the fraction of the denominator's runs that reached within cap_steps",
    "growth_exponent": "b in updates ~ states^b, least squares on log-log over the sizes where at least 90% of the "
    "runs reached; states = free cells",
}


def _int(value, where: str, low: int, high: int = 2**63 - 1) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ConfigError(f"{where}: {value!r} must be an integer in [{low}, {high}]")
    return value


def label(agent: str, factor: int) -> str:
    return f"{agent} f={factor}"


def parse(name: str, raw: dict, where: str) -> Experiment:
    for key in raw:
        if key not in ("kind", "title", "ratio", *KEYS):
            raise ConfigError(f"{where}.{key}: unknown key (expected kind, title, ratio, {', '.join(KEYS)})")
    for key in KEYS:
        if key not in raw:
            raise ConfigError(f"{where}.{key}: missing")
    factors = raw["factors"]
    if not isinstance(factors, list) or not factors:
        raise ConfigError(f"{where}.factors: expected a non-empty list of increasing integers >= 1")
    factors = [_int(f, f"{where}.factors[{i}]", 1, 1000) for i, f in enumerate(factors)]
    if sorted(set(factors)) != factors:
        raise ConfigError(f"{where}.factors: {factors} must be increasing, without repeats")
    for i, f in enumerate(factors):
        try:
            world_of(f"{raw['maze']}@{f}")
        except LatentError as exc:
            raise ConfigError(f"{where}.factors[{i}]: {exc}") from None
    runs = raw["runs"]
    if isinstance(runs, dict):
        extra = [k for k in runs if k not in factors]
        if extra:
            raise ConfigError(f"{where}.runs.{extra[0]}: not one of factors")
        missing = [f for f in factors if f not in runs]
        if missing:
            raise ConfigError(f"{where}.runs.{missing[0]}: missing (give runs for every factor, or one integer)")
        runs = {f: _int(runs[f], f"{where}.runs.{f}", 2, 100_000) for f in factors}
    else:
        runs = {f: _int(runs, f"{where}.runs", 2, 100_000) for f in factors}
    agents = raw["agents"]
    if not isinstance(agents, dict) or len(agents) < 2:
        raise ConfigError(f"{where}.agents: expected a mapping of at least two label -> {{agent: ..., parameters}}")
    ratio = raw.get("ratio", list(agents)[:2])
    if not isinstance(ratio, list) or len(ratio) != 2 or any(r not in agents for r in ratio):
        raise ConfigError(f"{where}.ratio: {ratio!r} must be two agent labels [numerator, denominator]")
    cap = _int(raw["cap_steps"], f"{where}.cap_steps", 1, 100_000_000)
    seed = _int(raw["seed"], f"{where}.seed", 0)
    curves = []
    for agent_label, at, spec, values in agent_specs(raw, where):
        for f in factors:
            protocol = {"steps": cap, "until_optimal": raw["until_optimal"], "totals_only": True, "runs": runs[f]}
            config = RunConfig.build(
                f"{raw['maze']}@{f}",
                spec["agent"],
                values,
                protocol | {"seed": seed},
                where=f"{where}.",
                where_params=f"{at}.",
            )
            curves.append(Curve(label(str(agent_label), f), str(agent_label), str(f), config))
    settings = {
        "factors": factors,
        "runs": runs,
        "cap_steps": cap,
        "until_optimal": float(raw["until_optimal"]),
        "ratio": [str(r) for r in ratio],
    }
    return Experiment(
        name=name,
        title=str(raw.get("title", name)),
        kind=str(raw["kind"]),
        curves=tuple(curves),
        maze=raw["maze"],
        settings=settings,
    )


def _ratio_of_means() -> Statistic:
    """mean(column 0) / mean(column 1) of a (runs, 2) sample, NaN entries (not reached) left out."""

    def means(w, x):
        valid = ~np.isnan(x)
        with np.errstate(invalid="ignore", divide="ignore"):
            return (w @ np.where(valid, x, 0.0)) / (w @ valid.astype(np.float64))

    def point(x):
        m = means(np.ones((1, x.shape[0])), x)[0]
        return np.array(m[0] / m[1])

    def resampled(w, x):
        m = means(w, x)
        return m[:, 0] / m[:, 1]

    return Statistic(point=point, resampled=resampled, count=lambda x: np.array((~np.isnan(x)).all(axis=1).sum()))


RATIO = _ratio_of_means()


def growth_exponent(states: np.ndarray, samples: list[np.ndarray], rng: np.random.Generator, resamples: int) -> dict:
    """Slope of log(mean) on log(states) with a percentile-bootstrap interval: each resample draws
    the runs of every size anew (sizes are independent experiments) and refits."""
    logx = np.log(states)

    def slope(means: np.ndarray) -> np.ndarray:  # (B, sizes) -> (B,)
        y = np.log(means)
        xc = logx - logx.mean()
        return ((y - y.mean(axis=-1, keepdims=True)) * xc).sum(axis=-1) / (xc**2).sum()

    point = float(slope(np.array([np.nanmean(s) for s in samples])))
    boot = np.empty((resamples, len(samples)))
    for j, s in enumerate(samples):
        valid = ~np.isnan(s)
        w = resample_counts(rng, len(s), resamples)
        with np.errstate(invalid="ignore", divide="ignore"):
            boot[:, j] = (w @ np.where(valid, s, 0.0)) / (w @ valid.astype(np.float64))
    b = slope(boot)
    low, high = np.nanquantile(b, [0.025, 0.975])
    return {"mean": point, "low": float(low), "high": float(high), "n": len(samples)}


RATIO_METRICS = ("ratio", "ratio_with_real_steps", "steps_ratio", "den_updates_per_step", "den_reached_fraction")


def claim_targets(exp) -> Targets:
    """A claim names a size (``f = 4``) and its ``ratio`` (the first agent's updates over the
    second's), or another of :data:`RATIO_METRICS` (see the module docstring)."""
    return Targets(RATIO_METRICS, tuple(f"f = {f}" for f in exp.settings["factors"]))


def claim_table(metrics: dict) -> dict:
    """The table a claim is judged against: per size (``"f = 4"``) its ``ratio`` interval and the others."""
    return metrics["ratio"]


def aggregate(exp, runs, est):
    import pandas as pd

    s = exp.settings
    rows, agents, samples, step_samples = [], {}, {}, {}
    sizes = {}
    for f in s["factors"]:
        world = world_of(f"{exp.maze}@{f}")
        maze = world.maze
        sizes[f] = {
            "cells": maze.n_states,
            "states": int((~maze.walls[0]).sum()),
            "shortest_path": world.shortest_path_length(0),
        }
    for agent_label in exp.agent_labels:
        per_size = {}
        for f in s["factors"]:
            lab = label(agent_label, f)
            c = runs[lab]
            reached = np.asarray(c.reached_optimal, dtype=bool)
            upd = np.where(reached, c.updates, np.nan).astype(np.float64)
            steps = np.where(reached, c.lengths, np.nan).astype(np.float64)
            samples[(agent_label, f)] = upd
            step_samples[(agent_label, f)] = steps
            m = {
                "reached": int(reached.sum()),
                "runs": int(len(reached)),
                # what the runs that never got there had spent at the cap: a lower bound, not an estimate
                "updates_at_cap_unreached": float(np.mean(c.updates[~reached])) if (~reached).any() else None,
                "updates_until_optimal": est.interval(upd, lab, "updates") if reached.any() else None,
                "steps_until_optimal": est.interval(steps, lab, "steps") if reached.any() else None,
            }
            per_size[f"f={f}"] = m
            u, st = m["updates_until_optimal"] or {}, m["steps_until_optimal"] or {}
            rows.append(
                {
                    "agent": agent_label,
                    "factor": f,
                    **sizes[f],
                    "runs": m["runs"],
                    "reached": m["reached"],
                    "updates_mean": u.get("mean"),
                    "updates_low": u.get("low"),
                    "updates_high": u.get("high"),
                    "steps_mean": st.get("mean"),
                    "steps_low": st.get("low"),
                    "steps_high": st.get("high"),
                    "updates_at_cap_unreached": m["updates_at_cap_unreached"],
                }
            )
        fit = [f for f in s["factors"] if per_size[f"f={f}"]["reached"] >= FIT_REACHED * per_size[f"f={f}"]["runs"]]
        exponent = None
        if len(fit) >= 3:
            exponent = growth_exponent(
                np.array([sizes[f]["states"] for f in fit], dtype=np.float64),
                [samples[(agent_label, f)] for f in fit],
                est.rng(agent_label, "exponent"),
                est.resamples,
            )
            exponent["factors"] = fit
        agents[agent_label] = {"sizes": per_size, "growth_exponent": exponent}
    num, den = s["ratio"]
    ratios, ratio_rows = {}, []
    for f in s["factors"]:
        x = np.stack([samples[(num, f)], samples[(den, f)]], axis=1)
        both = (~np.isnan(x)).any(axis=0).all()
        r = est.interval(x, f"f={f}", "ratio", statistic=RATIO) if both else None
        ratios[f"f = {f}"] = {"ratio": r}
        den_upd, den_steps, num_steps = samples[(den, f)], step_samples[(den, f)], step_samples[(num, f)]
        for metric, pair in (
            ("ratio_with_real_steps", (samples[(num, f)], den_upd + den_steps)),
            ("steps_ratio", (num_steps, den_steps)),
            ("den_updates_per_step", (den_upd, den_steps)),
        ):
            y = np.stack(pair, axis=1)
            ok = (~np.isnan(y)).any(axis=0).all()
            ratios[f"f = {f}"][metric] = est.interval(y, f"f={f}", metric, statistic=RATIO) if ok else None
        ratios[f"f = {f}"]["den_reached_fraction"] = est.interval(
            (~np.isnan(den_upd)).astype(np.float64), f"f={f}", "reached"
        )
        ratio_rows.append(
            {"factor": f, "states": sizes[f]["states"], **{k: (r or {}).get(k) for k in ("mean", "low", "high")}}
        )
    theta = {c.agent_label: c.config.params.theta for c in exp.curves if c.config.agent == "prioritized-sweeping"}
    gamma = {c.agent_label: c.config.params.gamma for c in exp.curves}
    horizon = {a: math.log(t) / math.log(gamma[a]) for a, t in theta.items() if 0 < t < 1 and 0 < gamma[a] < 1}
    metrics = {
        "experiment": exp.name,
        "title": exp.title,
        "kind": exp.kind,
        "maze": exp.maze,
        "factors": s["factors"],
        "runs": {str(f): n for f, n in s["runs"].items()},
        "cap_steps": s["cap_steps"],
        "until_optimal": s["until_optimal"],
        "sizes": {str(f): v for f, v in sizes.items()},
        "ratio_of": [num, den],
        "bootstrap": {"resamples": est.resamples, "level": 0.95},
        "definitions": DEFINITIONS,
        "agents": agents,
        "ratio": ratios,
        # Prioritized sweeping queues a pair only when its priority |r + gamma max Q(s') - Q(s, a)| exceeds
        # theta; Q of a pair d moves from the goal is at most gamma^(d-1), so beyond this many moves no pair
        # is ever queued and the values there stay 0 (the stall).
        "theta_horizon": horizon,
        "theta": theta,
        "gamma": {a: gamma[a] for a in theta},
    }
    return {"curves": pd.DataFrame(rows), "ratios": pd.DataFrame(ratio_rows)}, metrics


def plot(exp, curves, metrics, out_png, out_svg) -> None:
    from pipeline.figures import AGENT_COLOURS, figure, save

    with figure((10.0, 4.0)) as fig:
        left, right = fig.subplots(1, 2)
        for agent, df in curves.groupby("agent", sort=False):
            ok = df["updates_mean"].notna()
            colour = AGENT_COLOURS.get(agent)
            err = np.vstack(
                [
                    df.loc[ok, "updates_mean"] - df.loc[ok, "updates_low"],
                    df.loc[ok, "updates_high"] - df.loc[ok, "updates_mean"],
                ]
            )
            (line,) = left.plot(
                df.loc[ok, "states"], df.loc[ok, "updates_mean"], "o-", ms=4, lw=1.4, label=agent, color=colour
            )
            left.errorbar(
                df.loc[ok, "states"],
                df.loc[ok, "updates_mean"],
                yerr=err,
                fmt="none",
                ecolor=line.get_color(),
                capsize=3,
                lw=1,
            )
            none = df[df["reached"] == 0]
            if len(none):
                left.plot(
                    none["states"],
                    none["updates_at_cap_unreached"],
                    "^",
                    color=line.get_color(),
                    ms=7,
                    mfc="none",
                    label=f"{agent}: no run within {metrics['cap_steps']:,} steps\n(updates by then, a lower bound)",
                )
        left.set_xscale("log")
        left.set_yscale("log")
        left.set_xlabel("Gridworld size (#states)")
        left.set_ylabel("Updates until optimal solution")
        left.legend(frameon=False, fontsize=8, loc="upper left")
        ok = curves["states"].notna()
        ratios = metrics["ratio"]
        xs, ys, lo, hi = [], [], [], []
        for f in metrics["factors"]:
            r = ratios[f"f = {f}"]["ratio"]
            if r and r.get("mean") is not None and not math.isnan(r["mean"]):
                xs.append(metrics["sizes"][str(f)]["states"])
                ys.append(r["mean"])
                lo.append(r["mean"] - r["low"])
                hi.append(r["high"] - r["mean"])
        right.axhspan(5, 10, color="0.85", lw=0, label="the book: 5 to 10 times")
        right.errorbar(
            xs, ys, yerr=[lo, hi], fmt="o-", capsize=3, color="0.2", lw=1.2, ms=4, label=" / ".join(metrics["ratio_of"])
        )
        num, den = metrics["ratio_of"]
        pts = [
            (metrics["sizes"][str(f)]["states"], ratios[f"f = {f}"].get("ratio_with_real_steps"))
            for f in metrics["factors"]
        ]
        pts = [(x, r) for x, r in pts if r and r.get("mean") is not None and not math.isnan(r["mean"])]
        if pts:
            rr = [r for _, r in pts]
            right.errorbar([x for x, _ in pts], [r["mean"] for r in rr], yerr=[[r["mean"] - r["low"] for r in rr], [r["high"] - r["mean"] for r in rr]], fmt="s--", capsize=3, color="0.55", lw=1.0, ms=3, label=f"the same, {den}'s real steps counted too\n(the common reproduction's count)")  # fmt: skip
        right.axhline(1, color="0.5", ls=":", lw=1)
        right.set_xscale("log")
        right.set_xlabel("Gridworld size (#states)")
        right.set_ylabel("Ratio of updates until optimal")
        right.set_ylim(bottom=0)
        right.set_xlim(left.get_xlim())  # the same sizes under each other's x
        right.legend(frameon=False, fontsize=8)
        del ok
        runs = sorted(set(metrics["runs"].values()))
        fig.suptitle(
            f"{metrics['title']}\n{runs[0]}-{runs[-1]} runs per point; error bars: 95% bootstrap intervals over runs"
            if len(runs) > 1
            else f"{metrics['title']}\n{runs[0]} runs per point; error bars: 95% bootstrap intervals over runs",
            fontsize=9,
        )
        fig.tight_layout()
        save(fig, out_png, out_svg)


def per_step(size: dict) -> str:
    """Mean updates over mean steps until optimal (the runs that reached)."""
    u, st = size.get("updates_until_optimal"), size.get("steps_until_optimal")
    return "n/a" if not u or not st or not st.get("mean") else f"{u['mean'] / st['mean']:.2f}"


def _section(name: str, m: dict, claim) -> str:
    num, den = m["ratio_of"]
    lines = [
        f"## {name}: {m['title']}",
        "",
        f"![{name}](figures/{name}.png)",
        "",
        f"Maze `{m['maze']}@f` (every cell an f x f block, start and goal the top-left cells of theirs); a run stops "
        f"at the first episode end after which the greedy path from the start is within {1 + m['until_optimal']:g} x "
        f"the BFS shortest path, or after {m['cap_steps']:,} steps (not reached: counted, left out of the means). "
        "Means over the runs that reached, with 95% bootstrap intervals.",
        "",
        f"| f | states | shortest path | runs | {num}: updates (reached) | {den}: updates (reached) | ratio "
        f"| ratio, {den}'s real steps counted too | {num}: steps | {den}: steps | {num}: updates/step "
        f"| {den}: updates/step |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for f in m["factors"]:
        size = m["sizes"][str(f)]
        a, b = m["agents"][num]["sizes"][f"f={f}"], m["agents"][den]["sizes"][f"f={f}"]
        lines.append(
            f"| {f} | {size['states']:,} | {size['shortest_path']} | {a['runs']} | "
            f"{fmt(a['updates_until_optimal'])} ({a['reached']}) | {fmt(b['updates_until_optimal'])} "
            f"({b['reached']}) | {fmt(m['ratio'][f'f = {f}']['ratio'])} "
            f"| {fmt(m['ratio'][f'f = {f}'].get('ratio_with_real_steps'))} | {fmt(a['steps_until_optimal'])} "
            f"| {fmt(b['steps_until_optimal'])} | {per_step(a)} | {per_step(b)} |"
        )
    lines.append("")
    for agent, a in m["agents"].items():
        e = a["growth_exponent"]
        lines.append(
            f"- Growth exponent of {agent} (updates ~ states^b): "
            + (
                f"b = {fmt(e)} over f = {', '.join(map(str, e['factors']))}."
                if e
                else "not fitted (fewer than three sizes where at least 90% of the runs reached)."
            )
        )
    lines += [
        "",
        f"Two ways of counting: *ratio* counts every Q-update, and all of {den}'s come off its queue (the book's "
        "box does no separate real-step update); the common reproduction (ShangtongZhang/reinforcement-learning-"
        f"an-introduction, chapter08) also counts each real step of {den} as one, which gives the column beside it "
        f"({num}'s updates over {den}'s updates plus real steps), the like-for-like comparison with its figure.",
        "",
        f"Where the ratio comes from: it is ({num}'s updates per step / {den}'s) x ({num}'s steps / {den}'s). "
        "Dyna-Q does n + 1 Q-updates every real step (one real, n planned); prioritized sweeping at most n, and "
        "only as many as its queue holds (the updates/step columns), while it needs no fewer real steps (the "
        "steps columns); the claim's explanations below judge both factors from their intervals. How those steps "
        "split between finding the goal and learning the way back is not measured here.",
        "",
    ]
    for agent, d in m.get("theta_horizon", {}).items():
        first = next((f for f in m["factors"] if m["sizes"][str(f)]["shortest_path"] - 1 > d), None)
        lines.append(
            f"Why {agent} stops reaching the optimum (an analytic bound; where the claim's checks below name an "
            "ablation with a smaller theta, its Why says what it measured): it queues a pair only when its priority "
            f"|r + gamma max Q(s') - Q(s, a)| exceeds theta, and Q of a pair d moves from the goal is at most gamma^(d-1), "
            f"so no pair more than {d:.0f} moves from the goal is ever queued and its values stay 0 (the book's box "
            f"has no other update). "
            + (
                f"From f = {first} on the start is farther than that (shortest path "
                f"{m['sizes'][str(first)]['shortest_path']}): the greedy policy there has nothing to follow, whatever the "
                "number of steps. "
                if first
                else ""
            )
            + "".join(
                f"At f = {f} the bound at the start is gamma^{m['sizes'][str(f)]['shortest_path'] - 1} = "
                f"{gamma ** (m['sizes'][str(f)]['shortest_path'] - 1):.1e}, within a factor "
                f"{gamma ** (m['sizes'][str(f)]['shortest_path'] - 1) / theta:.1f} of theta, and a value moves back only "
                f"while each change exceeds theta: {m['agents'][agent]['sizes'][f'f={f}']['reached']} of "
                f"{m['agents'][agent]['sizes'][f'f={f}']['runs']} runs reached. "
                for f in m["factors"]
                if (first is None or f < first) and m["agents"][agent]["sizes"][f"f={f}"]["reached"] == 0
                for gamma, theta in [(m["gamma"][agent], m["theta"][agent])]
            )
            + "A smaller theta moves the horizon out (it grows as log theta) at the price of more queue work."
        )
        lines.append("")
    if claim:
        lines += claim_lines(claim, claim_table(m))
    return "\n".join(lines)


def report(metrics: dict, context) -> dict[str, str]:
    return {name: _section(name, m, context.claims.get(name)) for name, m in metrics.items()}
