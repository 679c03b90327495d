"""Kind ``stochastic``: the paper's future-work question (section 6) measured. "We worked with a
deterministic grid environment ... it would be interesting to see the performance of these
approaches in a non-deterministic world. Also, the use of a probabilistic approach in determining
hypothetical experiences in Dyna would probably yield more efficient results."

The common schema (:func:`pipeline.experiments.parse_agent_curves`) with ``slips`` (a list of slip
probabilities, :mod:`latent.world.transitions`) in place of ``slip``: every agent runs at every slip, the curve
labelled ``"<agent> @ slip <p>"``. The agents choose their model (``model``: last, sample,
expected; ``model_decay``) as in :mod:`latent.agents.params`. Either protocol: ``steps`` (cumulative
reward, optionally with a ``switch_step``) or ``episodes`` (steps per episode).

Metrics per curve (95% bootstrap intervals over runs; definitions in :mod:`latent.analysis.stochastic`):
``late_reward_rate`` (reward per step over the last ``LATE`` steps of a steps run, 1 / the mean of
the last 10 episodes of an episodes run), ``fraction_of_limit`` (that rate over the limit),
``value_error_max`` / ``value_error_mean`` (at the end of the run, from its final Q table),
``updates`` (Q-updates per run), with a switch the reward after it and, where cells open, the
adapted and switched fractions (:mod:`latent.analysis.measures`), and ``reward_per_million_updates`` (total reward / updates: the
efficiency per update, S&B Fig 8.7's question, where an expected update counts one however many
outcomes it sums). ``limits`` holds the limit of each slip (phase of the run's end), computed by
value iteration, never typed in. ``value_error_mean_at_<n>`` / ``value_error_max_at_<n>``: the
value error after n steps (``value_error_steps``), from the final Q of the same runs cut at step n
(extra curves ``"<curve> @ step <n>"``, identical to the run's first n steps: same streams), V*
of the phase step n is in. Figure: one column per slip, the protocol's curve with the limit
(top), cumulative reward against Q-updates (middle; x = step times the curve's updates per step,
exact for Q-learning and Dyna, which make 1 + k updates a step) and the mean value error against
Q-updates at the fixed steps (bottom). The ``curves`` table holds all three: ``panel`` is
``step`` or ``episode``, ``updates`` or ``value_error``, ``x`` the abscissa.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from latent.analysis.measures import adapted, completed_episode_lengths, cumulative, switched
from latent.analysis.stochastic import limit_reward_rate, optimal_values, value_errors
from latent.common.errors import ConfigError
from latent.world.transitions import world_of
from pipeline.claims import Targets, claim_lines, fmt
from pipeline.experiments import Curve, Experiment, parse_agent_curves
from pipeline.kinds._curves import header, step_grid

TABLES = ("curves",)
RECORDED = False
LATE = 1000  # steps protocol: the late reward rate is measured over the last LATE steps
LABELS = {
    "final_cumulative_reward": "final cumulative reward",
    "reward_after_switch": "reward after switch",
    "adapted_fraction": "adapted (fraction)",
    "switched_fraction": "switched (fraction)",
    "last10_steps_per_episode": "steps/episode, last 10",
    "late_reward_rate": "late reward/step",
    "fraction_of_limit": "fraction of limit",
    "value_error_max": "max abs(V - V*)",
    "value_error_mean": "mean abs(V - V*)",
    "updates": "Q-updates per run",
    "reward_per_million_updates": "reward per 10^6 updates",
}


def _label(agent_label: str, slip: float) -> str:
    return f"{agent_label} @ slip {slip:g}"


def parse(name: str, raw: dict, where: str) -> Experiment:
    if "slip" in raw:
        raise ConfigError(f"{where}.slip: kind stochastic takes a list `slips`, not `slip`")
    slips = raw.get("slips")
    if not isinstance(slips, list) or not slips or len(set(map(str, slips))) != len(slips):
        raise ConfigError(f"{where}.slips: expected a list of distinct slip probabilities in [0, 1)")
    for i, p in enumerate(slips):
        if isinstance(p, bool) or not isinstance(p, (int, float)) or not 0.0 <= p < 1.0:
            raise ConfigError(f"{where}.slips[{i}]: {p!r} must be in [0, 1)")
    probes = _probe_steps(raw, where)
    curves: list[Curve] = []
    probe_of: dict[str, list] = {}
    first = None
    for p in slips:
        rest = {k: v for k, v in raw.items() if k not in ("slips", "value_error_steps")}
        one = parse_agent_curves(name, {**rest, "slip": float(p)}, where)
        first = first or one
        for c in one.curves:
            label = _label(c.agent_label, float(p))
            curves.append(Curve(label, c.agent_label, None, c.config))
            for n in probes:  # the same run cut at step n: its final Q is the run's Q at step n
                sw = c.config.switch_step if c.config.switch_step and c.config.switch_step < n else None
                probe = replace(c.config, steps=n, episodes=None, max_steps=None, switch_step=sw)
                curves.append(Curve(f"{label} @ step {n}", c.agent_label, None, probe))
                probe_of[f"{label} @ step {n}"] = [label, n]
    return Experiment(
        name=name,
        title=first.title,
        kind=first.kind,
        curves=tuple(curves),
        maze=first.maze,
        switch_step=first.switch_step,
        episodes=first.episodes,
        settings={"slips": [float(p) for p in slips], "probes": probes, "probe_of": probe_of},
    )


def _probe_steps(raw: dict, where: str) -> list[int]:
    """``value_error_steps``: the steps at which the value error is also measured (the end of a
    steps run always is). Default for a steps run: the switch step and half-way after it (a
    quarter and half of the run without a switch); an episodes run must list them."""
    steps, switch = raw.get("steps"), raw.get("switch_step")
    given = raw.get("value_error_steps")
    if given is None:
        if steps is None:
            raise ConfigError(f"{where}.value_error_steps: missing (an episodes run has no fixed end step)")
        if not isinstance(steps, int) or isinstance(steps, bool):
            return []  # parse_agent_curves names the bad steps
        return (
            [switch, (switch + steps) // 2]
            if isinstance(switch, int) and 0 < switch < steps
            else [steps // 4, steps // 2]
        )
    if not isinstance(given, list) or not given:
        raise ConfigError(f"{where}.value_error_steps: expected a list of step counts")
    for i, n in enumerate(given):
        if isinstance(n, bool) or not isinstance(n, int) or n < 1 or (isinstance(steps, int) and n >= steps):
            raise ConfigError(f"{where}.value_error_steps[{i}]: {n!r} must be an integer in [1, steps)")
    if sorted(set(given)) != given:
        raise ConfigError(f"{where}.value_error_steps: must be increasing")
    return list(given)


def claim_targets(exp: Experiment) -> Targets:
    """The curves (``<agent> @ slip <p>``; not the value-error probes) and the metrics
    :func:`aggregate` gives each of them."""
    probe_of = exp.settings.get("probe_of", {})
    if exp.episodes:
        metrics = ["last10_steps_per_episode"]
    else:
        metrics = ["final_cumulative_reward"]
        if exp.switch_step:
            metrics.append("reward_after_switch")
            maze = world_of(exp.maze).maze
            if (maze.walls[0] & ~maze.walls[1]).any():
                metrics += ["adapted_fraction", "switched_fraction"]
    metrics += ["late_reward_rate", "fraction_of_limit", "value_error_max", "value_error_mean"]
    metrics += [f"value_error_{m}_at_{n}" for n in exp.settings["probes"] for m in ("mean", "max")]
    metrics += ["updates", "reward_per_million_updates"]
    return Targets(tuple(metrics), tuple(c.label for c in exp.curves if c.label not in probe_of))


def aggregate(exp: Experiment, runs, est):
    import pandas as pd

    world = world_of(exp.maze)
    phase = 1 if exp.switch_step else 0
    cap = exp.curves[0].config.max_episode_steps
    rows, agents, limits = [], {}, {}
    probe_of = exp.settings.get("probe_of", {})
    v_stars: dict[tuple, np.ndarray] = {}  # V* by (gamma, slip, phase): 12 agents share each (issue 21)

    def errors_of(q_final, gamma, slip, at_phase):
        key = (float(gamma), float(slip), at_phase)
        if key not in v_stars:
            v_stars[key] = optimal_values(world, gamma, slip, at_phase)
        return value_errors(q_final, world, gamma, slip, at_phase, v_star=v_stars[key])

    for curve in exp.curves:
        label, cfg = curve.label, curve.config
        if label in probe_of:
            continue
        c = runs[label]
        p = cfg.params
        key = f"{cfg.slip:g}"
        if key not in limits:
            limits[key] = {
                "before": limit_reward_rate(world, p.gamma, p.epsilon, cfg.slip, 0),
                "after": limit_reward_rate(world, p.gamma, p.epsilon, cfg.slip, phase),
            }
        limit = limits[key]["after"]
        cum = cumulative(c)
        lengths = c.lengths
        m: dict = {}
        if exp.episodes:
            lens = completed_episode_lengths(c, world.maze.goal, cap)[:, : exp.episodes]
            band = est.band(lens, label, "curve")
            rows.append(
                pd.DataFrame(
                    {
                        "curve": label,
                        "panel": "episode",
                        "x": np.arange(1, lens.shape[1] + 1),
                        **{k: band[k] for k in ("mean", "low", "high")},
                    }
                )
            )
            last10 = np.array([np.nanmean(row[~np.isnan(row)][-10:]) for row in lens])
            rate = 1.0 / last10
            m["last10_steps_per_episode"] = est.interval(last10, label, "last10")
            total_reward = cum[np.arange(cum.shape[0]), lengths - 1]
        else:
            steps = step_grid(cum.shape[1])
            band = est.band(cum[:, steps - 1], label, "cumulative")
            rows.append(
                pd.DataFrame(
                    {"curve": label, "panel": "step", "x": steps, **{k: band[k] for k in ("mean", "low", "high")}}
                )
            )
            window = min(LATE, cum.shape[1] - (exp.switch_step or 0))
            rate = (cum[:, -1] - cum[:, -1 - window]) / window
            total_reward = cum[:, -1]
            m["final_cumulative_reward"] = est.interval(cum[:, -1], label, "final")
            if exp.switch_step:
                m["reward_after_switch"] = est.interval(cum[:, -1] - cum[:, exp.switch_step - 1], label, "after")
                opened = world.maze.walls[0] & ~world.maze.walls[1]
                if opened.any():
                    m["adapted_fraction"] = est.interval(
                        adapted(c, exp.switch_step, opened, world.maze.goal), label, "adapted"
                    )
                    m["switched_fraction"] = est.interval(
                        switched(c, exp.switch_step, opened, world.maze.goal), label, "switched"
                    )
        m["late_reward_rate"] = est.interval(rate, label, "rate")
        m["fraction_of_limit"] = est.interval(rate / limit, label, "fraction")
        vmax, vmean = errors_of(c.q_final, p.gamma, cfg.slip, phase)
        m["value_error_max"] = est.interval(vmax, label, "vmax")
        m["value_error_mean"] = est.interval(vmean, label, "vmean")
        per_step = float((c.updates / lengths).mean())
        errors = []
        for probe_label, (main_label, n) in probe_of.items():
            if main_label != label:
                continue
            probe = runs[probe_label]
            at_phase = 1 if exp.switch_step and n > exp.switch_step else 0
            pmax, pmean = errors_of(probe.q_final, p.gamma, cfg.slip, at_phase)
            m[f"value_error_mean_at_{n}"] = est.interval(pmean, label, f"vmean{n}")
            m[f"value_error_max_at_{n}"] = est.interval(pmax, label, f"vmax{n}")
            errors.append((n, float(probe.updates.mean()), m[f"value_error_mean_at_{n}"]))
        if not exp.episodes:  # a steps run ends at a fixed step too
            errors.append((int(cum.shape[1]), float(c.updates.mean()), m["value_error_mean"]))
        for _, upd, e in errors:
            rows.append(
                pd.DataFrame(
                    {
                        "curve": [label],
                        "panel": ["value_error"],
                        "x": [upd],
                        **{k: [e[k]] for k in ("mean", "low", "high")},
                    }
                )
            )
        m["updates"] = est.interval(c.updates.astype(np.float64), label, "updates")
        m["reward_per_million_updates"] = est.interval(total_reward / c.updates * 1e6, label, "efficiency")
        agents[label] = m
        steps = step_grid(cum.shape[1])
        eff = est.band(cum[:, steps - 1], label, "efficiency-curve")
        rows.append(
            pd.DataFrame(
                {
                    "curve": label,
                    "panel": "updates",
                    "x": steps * per_step,
                    **{k: eff[k] for k in ("mean", "low", "high")},
                }
            )
        )
    metrics = {
        **header(exp, est),
        "slips": exp.settings["slips"],
        "shortest_path": {"before": world.shortest_path_length(0), "after": world.shortest_path_length(phase)},
        "limits": limits,
        "late_window": LATE,
        "agents": agents,
        "value_error_steps": exp.settings["probes"],
        "labels": {
            c.label: {"agent": c.agent_label, "slip": c.config.slip} for c in exp.curves if c.label not in probe_of
        },
    }
    return {"curves": pd.concat(rows, ignore_index=True)}, metrics


def plot(exp, curves, metrics, out_png, out_svg) -> None:
    from pipeline.figures import figure, save

    slips = metrics["slips"]
    labels = metrics["labels"]
    agent_names = list(dict.fromkeys(v["agent"] for v in labels.values()))
    colours = {a: f"C{i % 10}" for i, a in enumerate(agent_names)}
    main = curves[curves["panel"].isin(["step", "episode"])]
    efficiency = curves[curves["panel"] == "updates"]
    errors = curves[curves["panel"] == "value_error"]
    by_steps = (main["panel"] == "step").all()
    from matplotlib.ticker import LogFormatterSciNotation, LogLocator, NullFormatter

    with figure((max(6.8, 3.4 * len(slips)), 10.0)) as fig:
        fig.set_layout_engine("constrained")
        axes = fig.subplots(3, len(slips), squeeze=False)
        for j, slip in enumerate(slips):
            top, bottom, third = axes[0, j], axes[1, j], axes[2, j]
            limit = metrics["limits"][f"{slip:g}"]
            for label in labels:
                if labels[label]["slip"] != slip:
                    continue
                colour = colours[labels[label]["agent"]]
                for ax, table in ((top, main), (bottom, efficiency)):
                    df = table[table["curve"] == label]
                    ax.plot(df["x"], df["mean"], lw=1.2, color=colour, label=labels[label]["agent"])
                    ax.fill_between(df["x"], df["low"], df["high"], color=colour, alpha=0.2, lw=0)
                df = errors[errors["curve"] == label]
                third.errorbar(
                    df["x"],
                    df["mean"],
                    yerr=[df["mean"] - df["low"], df["high"] - df["mean"]],
                    color=colour,
                    marker="o",
                    ms=3,
                    lw=1,
                    capsize=2,
                )
            if by_steps:
                t = np.arange(0, main["x"].max() + 1)
                n = metrics.get("switch_step") or 0
                line = limit["before"] * np.minimum(t, n) + limit["after"] * np.maximum(t - n, 0)
                top.plot(t, line, color="0.3", ls=":", lw=1, label="limit: optimal policy, same epsilon")
                if n:
                    top.axvline(n, color="0.4", ls="--", lw=1)
                top.set_ylabel("Cumulative reward")
                top.set_xlabel("Time steps")
                top.set_ylim(0, None)
            else:
                top.axhline(
                    1.0 / limit["after"], color="0.3", ls=":", lw=1, label="limit: optimal policy, same epsilon"
                )
                # A log axis: the late episodes' tens of steps (the claims compare them) stay readable beside
                # the first episodes' hundreds.
                later = main.loc[main["x"] >= 2]
                top.set_yscale("log")
                top.set_ylim(max(1.0, later["low"].min() * 0.8), min(800, later["high"].max() * 1.2))
                ticks = [t for t in (10, 15, 20, 30, 40, 50, 70, 100, 200, 400, 800) if top.get_ylim()[0] <= t]
                top.set_yticks(ticks, [f"{t:g}" for t in ticks])
                top.minorticks_off()
                top.grid(axis="y", color="0.9", lw=0.6)
                top.set_xlim(2, main["x"].max())
                top.set_ylabel("Steps per episode (log scale)")
                top.set_xlabel("Episodes")
            top.set_title(f"slip {slip:g}", fontsize=9)
            for ax in (bottom, third):
                ax.set_xscale("log")
                ax.set_xlabel("Q-updates (log scale)")
                # Labels on the decades only: a short log range labels its minor ticks too (2 x 10^4,
                # 3 x 10^4, ...), and they ran into each other.
                ax.xaxis.set_minor_formatter(NullFormatter())
                low, high = ax.get_xlim()
                if np.log10(high / low) < 2:  # under two decades one label would be alone: 1 and 3 each
                    ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 3.0)))
                    ax.xaxis.set_major_formatter(LogFormatterSciNotation(labelOnlyBase=False))
            bottom.set_ylabel("Cumulative reward")
            third.set_ylabel("value error: mean |V - V*|\nover reachable cells")
            third.set_ylim(bottom=0)
        # One legend for every panel, below them: inside the first panel it covered its curves.
        handles, names = axes[0, 0].get_legend_handles_labels()
        fig.legend(handles, names, loc="outside lower center", ncol=min(4, len(names)), frameon=False, fontsize=7)
        level = round(100 * metrics["bootstrap"]["level"])
        fig.suptitle(
            f"{metrics['title']}\n{metrics['runs']} runs per curve; bands and error bars: "
            f"{level}% bootstrap intervals over runs",
            fontsize=9,
        )
        save(fig, out_png, out_svg)


def report(metrics: dict, context) -> dict[str, str]:
    out = {}
    first = True
    for name, m in metrics.items():
        lines = []
        if first:
            lines += [
                "## Non-deterministic worlds",
                "",
                "The paper's future work (section 6), measured: every move slips with probability p to one "
                "of the other three directions; Dyna plans from its last-seen model (`last`, the book's), "
                "from outcome counts with sample updates (`sample`) or with expected updates (`expected`) "
                "(`latent/agents/params.py`). The *limit* is the reward per step of the slippery maze's optimal "
                "policy (value iteration) followed with the agents' epsilon; the value error compares each "
                "run's final max_a Q with V* of the slippery maze over the reachable cells.",
                "",
            ]
            first = False
        lines += [f"### {name}: {m['title']}", "", f"![{name}](figures/{name}.png)", ""]
        limits = ", ".join(f"slip {k}: {v['after']:.4f}" for k, v in m["limits"].items())
        lines += [
            f"Maze `{m['maze']}`, {m['runs']} runs per curve"
            + (f", switch after step {m['switch_step']}" if m.get("switch_step") else "")
            + f". Limit (reward per step{' after the switch' if m.get('switch_step') else ''}): {limits}. "
            f"Means with 95% bootstrap intervals over runs; late reward/step over the last {m['late_window']} "
            "steps (steps runs) or 1 / the mean of the last 10 episodes.",
            "",
        ]
        keys = [k for k in LABELS if any(k in a for a in m["agents"].values())]
        lines.append("| curve | " + " | ".join(LABELS[k] for k in keys) + " |")
        lines.append("|---" * (len(keys) + 1) + "|")
        for label, a in m["agents"].items():
            lines.append(f"| {label} | " + " | ".join(fmt(a.get(k)) for k in keys) + " |")
        lines.append("")
        probes = m.get("value_error_steps", [])
        if probes:
            lines += [
                "Value error over the run (mean and max of abs(V - V*) over the reachable cells, after a fixed "
                "number of steps; V* of the maze as it is at that step):",
                "",
            ]
            heads = [f"{kind} at step {n}" for n in probes for kind in ("mean", "max")]
            lines.append("| curve | " + " | ".join(heads) + " |")
            lines.append("|---" * (len(heads) + 1) + "|")
            for label, a in m["agents"].items():
                cells = [fmt(a.get(f"value_error_{kind}_at_{n}")) for n in probes for kind in ("mean", "max")]
                lines.append(f"| {label} | " + " | ".join(cells) + " |")
            lines.append("")
        claim = context.claims.get(name)
        if claim:
            lines += claim_lines(claim, m["agents"])
        out[name] = "\n".join(lines)
    return out
