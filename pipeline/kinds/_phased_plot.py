"""The figure of kind ``phased`` (:mod:`pipeline.kinds.phased`): per test, a summary of every curve
(horizontal bars, so no label overlaps the next), the recovery over the test trials and the maze with
the paper's median-values greedy paths.

An experiment with ``groups`` (Menezes et al.'s pre-exposure designs, Russek's exploration lengths)
has agents x groups curves, too many to tell apart in one panel: its trial curves are faceted by
agent (one small panel each, the same axes), the groups told apart by colour. Without groups every
agent shares one panel, one colour each, the legend outside the axes.

A test whose greedy walk cannot reach at once by construction (no phase before it gives any reward,
so every value is 0 and the walk's first maximal action is up, :mod:`latent.analysis.revaluation`)
gets no empty "reaches at once" panel: when the data agree (every run's ``at_once`` is 0), its
summary shows the mean steps per test trial instead (the measure Menezes et al. compare); if the
data disagreed the panel would be drawn, since that would be a finding, not a construction.
"""

from __future__ import annotations

import math

import numpy as np

from latent.tasks.phases import rewarded_before
from latent.world.transitions import world_of

GROUP_COLOURS = ("tab:red", "tab:blue", "tab:olive", "0.35", "tab:purple", "tab:cyan", "tab:brown", "tab:pink")
WIDTH = 12.0  # inches
GROUP_LINES = ("-", "--", "-.", ":")  # so a group's curve stays visible where it lies on another's


def _colours(labels: list[str]) -> dict:
    from latent.plots.curves import curve_colours

    if len(labels) <= 10:
        return curve_colours(labels)
    import matplotlib

    return {label: matplotlib.colormaps["tab20"](i % 20) for i, label in enumerate(labels)}


def summary_measure(exp, metrics: dict, test) -> str:
    """``at_once``, or ``mean_trial_steps`` for a trials test that cannot reach at once by construction
    and whose data agree (module docstring)."""
    tasks = exp.settings["tasks"].values()
    zero = all(a[test.name]["at_once"]["high"] == 0 for a in metrics["agents"].values())
    if test.trials and zero and not any(rewarded_before(t, test.name) for t in tasks):
        return "mean_trial_steps"
    return "at_once"


def _layout(exp, metrics: dict):
    specs = exp.settings["agents"]
    labels = list(metrics["agents"])
    grouped = any(specs[label]["group"] is not None for label in labels)
    agents = list(dict.fromkeys(specs[label]["agent_label"] for label in labels))
    groups = list(dict.fromkeys(specs[label]["group"] for label in labels))
    return specs, labels, grouped, agents, groups


def _bars(ax, exp, metrics, test, measure, colour_of, legend: bool) -> None:
    specs, labels, grouped, agents, groups = _layout(exp, metrics)
    height = 0.8 / len(groups)
    for label in labels:
        spec = specs[label]
        i, g = agents.index(spec["agent_label"]), groups.index(spec["group"])
        y = i - 0.4 + height * (g + 0.5)
        est = metrics["agents"][label][test.name][measure]
        err = [[est["mean"] - est["low"]], [est["high"] - est["mean"]]]
        name = spec["group"] if grouped else label
        ax.barh(y, est["mean"], height=height * 0.9, color=colour_of(label), xerr=err, capsize=1.5, label=name)
        if measure == "at_once":
            mark = "yes" if metrics["paper"][label][test.name]["reaches"] else "no"
            ax.text(1.03, y, mark, va="center", fontsize=6, transform=ax.get_yaxis_transform())
    ax.set_yticks(range(len(agents)), agents, fontsize=7)
    ax.set_ylim(len(agents) - 0.5, -0.5)
    ax.tick_params(axis="x", labelsize=7)
    if measure == "at_once":
        ax.set_xlim(0, 1)
        ax.set_xlabel("fraction of runs whose greedy path reaches it before any trial", fontsize=7)
        ax.set_title(
            f"{test.name}: reaches {test.test} at once\n(right: the paper's criterion, median values, yes/no)",
            fontsize=8,
        )
    else:
        ax.set_xlim(0, None)
        ax.set_xlabel(f"steps per test trial (mean over the {test.trials} trials)", fontsize=7)
        ax.set_title(
            f"{test.name}: steps per trial to {test.test} (fewer = faster learning)\n"
            "(no reward before it: every value is 0, no greedy path reaches at once)",
            fontsize=8,
        )
    if legend and grouped:  # outside the axes: inside, it would hide the last agent's bars
        handles, names = ax.get_legend_handles_labels()
        seen = dict(zip(names, handles, strict=False))
        ax.figure.legend(
            seen.values(),
            seen.keys(),
            title="group",
            fontsize=6,
            title_fontsize=6,
            loc="outside right center",
            frameon=False,
        )


def _trial_curves(axes, part, measure: str, members, colour_of, name_of) -> None:
    for ax, members_of_panel in zip(axes, members, strict=True):
        for k, label in enumerate(members_of_panel):
            c = part[(part["curve"] == label) & (part["measure"] == measure)]
            ls = GROUP_LINES[k % len(GROUP_LINES)] if len(axes) > 1 else "-"
            ax.plot(c["trial"], c["mean"], color=colour_of(label), lw=1.2, ls=ls, label=name_of(label))
            ax.fill_between(c["trial"], c["low"], c["high"], color=colour_of(label), alpha=0.2, lw=0)


def _curves_section(sub, exp, curves, metrics, test, colour_of) -> None:
    """The greedy-path fraction after each test trial and the steps of each trial."""
    specs, labels, grouped, agents, groups = _layout(exp, metrics)
    part = curves[curves["test"] == test.name]
    if grouped:
        panels = agents
        members = [[lb for lb in labels if specs[lb]["agent_label"] == a] for a in agents]

        def name_of(lb):
            return specs[lb]["group"]
    else:
        panels, members = ["every agent"], [labels]

        def name_of(lb):
            return lb

    n_rows = math.ceil(len(panels) / 5)
    n_cols = math.ceil(len(panels) / n_rows)
    rows = {"greedy": [], "steps": []}
    figs = sub.subfigures(2, 1)
    for measure, part_fig in zip(("greedy", "steps"), figs, strict=True):
        axes = part_fig.subplots(n_rows, n_cols, squeeze=False, sharex=True, sharey=True).ravel()
        for ax in axes[len(panels) :]:
            ax.axis("off")
        axes = list(axes[: len(panels)])
        rows[measure] = axes
        _trial_curves(axes, part, measure, members, colour_of, name_of)
        for k, (ax, panel) in enumerate(zip(axes, panels, strict=True)):
            if grouped:
                ax.set_title(panel, fontsize=8)
            ax.tick_params(labelsize=7)
            if k >= len(panels) - n_cols:  # the lowest panel of its column: its own tick labels
                ax.xaxis.set_tick_params(labelbottom=True)
                ax.set_xlabel("test trials completed" if measure == "greedy" else "test trial", fontsize=7)
            if k % n_cols == 0:
                ax.set_ylabel(
                    "greedy path reaches\n(fraction of runs)" if measure == "greedy" else "steps in the trial",
                    fontsize=7,
                )
        if measure == "greedy":
            axes[0].set_ylim(-0.02, 1.02)
            what = f"after each {test.name} trial: does the greedy path reach {test.test}?"
        else:
            axes[0].set_ylim(bottom=0)
            what = f"steps in each {test.name} trial (at most {test.trial_steps})"
        part_fig.suptitle(what, fontsize=8)
    handles, names = rows["greedy"][0].get_legend_handles_labels()
    if grouped:
        title = "group (colour)"
        handles, names = handles[: len(groups)], names[: len(groups)]
    else:
        title = None
    sub.legend(handles, names, loc="outside right center", fontsize=6, title=title, title_fontsize=6, frameon=False)


def _maze(ax, exp, metrics, test, group, colour_of) -> None:
    from latent.plots.maze import draw_maze

    specs, labels, grouped, agents, _ = _layout(exp, metrics)
    world = world_of(exp.maze)
    cols = world.maze.cols
    members = [lb for lb in labels if specs[lb]["group"] == group]
    paths = {lb: metrics["paper"][lb][test.name]["path"] for lb in members}
    moved = any(len(p) > 1 for p in paths.values())
    where = f" ({group})" if grouped else ""
    title = f"{test.name}{where}: median-values greedy paths"
    if not moved:
        title = f"{test.name}{where}: no median-values greedy path leaves its start"
    draw_maze(ax, world, test.world, path=False, title=title)
    ax.title.set_fontsize(8)
    marked = {(world.maze.start, "S"), (world.maze.goal, "G")}  # draw_maze writes these already
    for name, (r, c) in metrics["locations"].items():
        if (r * cols + c, name) not in marked:
            ax.text(c, r + 0.35, name, ha="center", fontsize=6, color="tab:red")
    for i, label in enumerate(members):
        rc = np.array([divmod(x, cols) for x in paths[label] if x < world.maze.n_states], dtype=float)
        if len(rc) > 1:
            off = (i - (len(members) - 1) / 2) * 0.06
            colour = colour_of(label) if not grouped else _colours(agents)[specs[label]["agent_label"]]
            ax.plot(rc[:, 1] + off, rc[:, 0] + off, color=colour, lw=1.1)


def _colour_rule(specs, labels, grouped, groups):
    """Curve label -> colour: by group when the experiment has groups, else by agent."""
    if grouped:
        palette = {g: GROUP_COLOURS[i % len(GROUP_COLOURS)] for i, g in enumerate(groups)}
        return lambda label: palette[specs[label]["group"]]
    by_label = _colours(labels)
    return lambda label: by_label[label]


def _tests(exp) -> list:
    return [p for p in next(iter(exp.settings["tasks"].values())).phases if p.test is not None]


def heights(exp, metrics) -> list[float]:
    """The heights (inches) of the figure's sections: the bars, one per test with trials, the mazes."""
    _, labels, grouped, agents, groups = _layout(exp, metrics)
    tests = _tests(exp)
    facet_rows = math.ceil(len(agents) / 5) if grouped else 1
    world = world_of(exp.maze).maze
    maze_cols = len(tests) * (len(groups) if grouped else 1)
    maze_h = max(2.2, min(3.4, WIDTH / maze_cols * world.rows / world.cols + 0.6))
    curve_h = 2 * (1.9 * facet_rows + 0.5)
    return [max(2.4, 0.16 * len(labels) + 1.2)] + [curve_h] * sum(1 for p in tests if p.trials) + [maze_h]


def plot(exp, curves, metrics, out_png, out_svg) -> None:
    """Per test: the summary bars (at once, with the paper's criterion; or the mean steps per trial,
    module docstring); for a test with trials, the recovery and the steps per trial (faceted by agent
    when the experiment has groups); the mazes with the median-values greedy paths."""
    from pipeline.figures import figure, save

    with figure((WIDTH, sum(heights(exp, metrics)) + 0.8)) as fig:
        draw(fig, exp, curves, metrics)
        save(fig, out_png, out_svg)


def draw(fig, exp, curves, metrics) -> None:
    """Draw the figure of :func:`plot` on ``fig``."""
    specs, labels, grouped, agents, groups = _layout(exp, metrics)
    tests = _tests(exp)
    with_trials = [p for p in tests if p.trials]
    colour_of = _colour_rule(specs, labels, grouped, groups)
    fig.set_layout_engine("constrained")
    subs = fig.subfigures(len(with_trials) + 2, 1, height_ratios=heights(exp, metrics))
    bar_axes = subs[0].subplots(1, len(tests), squeeze=False)[0]
    for j, p in enumerate(tests):
        _bars(bar_axes[j], exp, metrics, p, summary_measure(exp, metrics, p), colour_of, legend=j == 0)
    for sub, p in zip(subs[1:-1], with_trials, strict=True):
        _curves_section(sub, exp, curves, metrics, p, colour_of)
    cells = [(p, g) for p in tests for g in groups]
    same = (
        all(all(len(metrics["paper"][lb][p.name]["path"]) <= 1 for lb in labels) for p in tests)
        and len({p.world for p in tests}) == 1
    )
    if same:  # every path is S alone: one maze, not one empty copy per group
        cells = cells[:1]
    maze_axes = subs[-1].subplots(1, len(cells), squeeze=False)[0]
    for ax, (p, g) in zip(maze_axes, cells, strict=True):
        _maze(ax, exp, metrics, p, g, colour_of)
        if same and grouped:
            ax.set_title(f"{p.name} (every group): no median-values greedy path leaves its start", fontsize=8)
    if grouped and not same:  # the paths are coloured by agent (the curves above by group)
        from matplotlib.lines import Line2D

        agent_colour = _colours(agents)
        handles = [Line2D([], [], color=agent_colour[a], lw=1.1) for a in agents]
        subs[-1].legend(
            handles,
            agents,
            loc="outside right center",
            fontsize=6,
            title="agent (paths)",
            title_fontsize=6,
            frameon=False,
        )
    level = round(100 * metrics["bootstrap"]["level"])
    fig.suptitle(
        f"{metrics['title']}\n{metrics['runs']} runs per curve; error bars and bands: "
        f"{level}% bootstrap intervals over runs",
        fontsize=10,
    )
