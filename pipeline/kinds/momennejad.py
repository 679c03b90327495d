"""Kind ``momennejad``: the revaluation tasks of Momennejad et al. (2017), Experiment 1.

Source: Momennejad, Russek, Cheong, Botvinick, Daw & Gershman, "The successor representation in
human reinforcement learning", Nature Human Behaviour 1: 680-692 (2017). The design (the built-in
graphs ``momennejad-control``, ``-reward``, ``-transition``; their headers say which numbers are
verified): two forced three-state sequences, 1 -> 3 -> 5 and 2 -> 4 -> 6, with rewards on entering
the end states. Three phases:

1. **learning**: ``learning_trials`` trials, starting at 1 and 2 in turn (2 steps each);
2. **relearning**: ``relearning_trials`` trials starting at 3 and 4 in turn (1 step each), in one
   of three conditions: the end states' rewards change (``reward``), the middle states lead to the
   other end state (``transition``), or nothing changes (``control``);
3. **test**: the choice between the start states 1 and 2, read from the agent's values at the end
   of relearning (no test trial is run: an agent's test choice is its greedy choice then).

So a run is ``2 * learning_trials + relearning_trials`` steps with the switch after
``2 * learning_trials`` (the trial lengths are exact: every state's actions are forced moves; the
kind checks that the graphs make them so). The values at the end of learning come from a second
config of the same seed that stops at the switch: the kernel consumes its streams step by step, so
its run r is step for step the first phase of run r of every condition
(``tests/test_graphs.py`` checks it against the Q snapshots).

**Preference and revaluation score (our definitions).** The preference for state 1 is
``pref = V(1) - V(2)``, ``V(s) = max_a Q(s, a)`` (the values an agent's greedy test choice between
the start states compares). Per run, the revaluation score is ``pref(end of learning) -
pref(test)``: how far relearning moved the preference away from the state that was better in
learning, towards the state that is better after the change. It is the quantity the issue asks for
("the change in the preference at the start state between the end of learning and the test") and
the agents' analogue of the paper's human measure, the change in the proportion of choices of the
previously worse start state, taken against the control condition. The paper's exact formula could
not be read here (not verified). ``test_choice_2`` is the fraction of runs whose greedy test choice
is state 2 (a tie counts one half).

Differences between conditions (``reward_minus_control``, ``transition_minus_control``,
``reward_minus_transition``) are per run and bootstrapped over runs: the conditions of one agent
share the root seed, so run r of every condition has the same learning phase (paired by run).
"""

from __future__ import annotations

import numpy as np

from latent.analysis.measures import cumulative
from latent.common.errors import ConfigError, LatentError
from latent.run.config import RunConfig
from latent.world.transitions import world_of
from pipeline.claims import Targets, claim_lines, fmt
from pipeline.experiments import Curve, Experiment, agent_specs, check_keys
from pipeline.figures import figure, save
from pipeline.kinds._curves import cumulative_band

TABLES = ("curves", "cumulative")
RECORDED = True  # run 0 of every agent in each condition (recorded_curves), drawn as a graph

CONDITIONS = ("reward", "transition", "control")
LEARNING = "learning"
GRAPHS = {c: f"momennejad-{c}" for c in CONDITIONS}
FIRST, SECOND = "1", "2"  # the start states the test chooses between (the paper's numbering)
KEYS = ("kind", "agents", "runs", "seed", "learning_trials", "relearning_trials")
DIFFERENCES = {
    "reward_minus_control": ("reward", "control"),
    "transition_minus_control": ("transition", "control"),
    "reward_minus_transition": ("reward", "transition"),
}
DEFINITIONS = {
    "pref": "V(1) - V(2), V(s) = max_a Q(s, a): the preference for start state 1",
    "revaluation": "per run: pref at the end of learning minus pref at test (end of relearning)",
    "test_choice_2": "fraction of runs whose greedy test choice is state 2 (a tie counts 1/2)",
    "differences": "per run, between conditions of one agent (paired by run: same seed, same learning phase)",
}


def _trial_length(world, phase: int, start: int) -> int:
    """Steps of a trial from ``start``, when every action of every state on the way is forced."""
    s, n = start, 0
    while not world.terminal[phase, s]:
        row = world.next_state[phase, s]
        if (row != row[0]).any():
            raise ConfigError(
                f"{world.maze.name}: state {world.maze.states[s]} has a choice (kind momennejad needs forced moves)"
            )
        s, n = int(row[0]), n + 1
        if n > world.maze.n_states:
            raise ConfigError(f"{world.maze.name}: a trial from {world.maze.states[start]} never ends")
    return n


def _lengths(world) -> tuple[int, int]:
    per_phase = []
    for phase in (0, 1):
        lens = {_trial_length(world, phase, int(s)) for s in world.start_states(phase)}
        if len(lens) != 1:
            raise ConfigError(f"{world.maze.name}: trials of phase {phase} differ in length ({sorted(lens)})")
        per_phase.append(lens.pop())
    return per_phase[0], per_phase[1]


def _trials(raw: dict, key: str, where: str) -> int:
    value = raw[key]
    if isinstance(value, bool) or not isinstance(value, int) or not 2 <= value <= 100_000 or value % 2:
        raise ConfigError(
            f"{where}.{key}: {value!r} must be an even integer in [2, 100000] (both start states in turn)"
        )
    return value


def parse(name: str, raw: dict, where: str) -> Experiment:
    check_keys(raw, where, KEYS, ("title",))
    learn, relearn = _trials(raw, "learning_trials", where), _trials(raw, "relearning_trials", where)
    lengths = set()
    for graph in GRAPHS.values():
        try:
            lengths.add(_lengths(world_of(graph)))
        except LatentError as exc:
            raise ConfigError(f"{where}: {exc}") from None
    if len(lengths) != 1:
        raise ConfigError(f"{where}: the three graphs' trials differ in length ({sorted(lengths)})")
    (l0, l1) = lengths.pop()
    switch = learn * l0
    curves = []
    for label, at, spec, values in agent_specs(raw, where):
        common = {"runs": raw["runs"], "seed": raw["seed"]}
        first = RunConfig.build(
            GRAPHS["control"],
            spec["agent"],
            values,
            {**common, "steps": switch},
            where=f"{where}.",
            where_params=f"{at}.",
        )
        curves.append(Curve(f"{label}/{LEARNING}", str(label), LEARNING, first))
        for cond in CONDITIONS:
            config = RunConfig.build(
                GRAPHS[cond],
                spec["agent"],
                values,
                {**common, "steps": switch + relearn * l1, "switch_step": switch},
                where=f"{where}.",
                where_params=f"{at}.",
            )
            curves.append(Curve(f"{label}/{cond}", str(label), cond, config))
    return Experiment(
        name=name,
        title=str(raw.get("title", name)),
        kind=str(raw["kind"]),
        curves=tuple(curves),
        maze=GRAPHS["control"],
        switch_step=switch,
        settings={"learning_trials": learn, "relearning_trials": relearn, "trial_steps": [l0, l1]},
    )


METRICS = (
    *(f"revaluation.{c}" for c in CONDITIONS),
    *DIFFERENCES,
    "pref_learning",
    *(f"pref_test.{c}" for c in CONDITIONS),
    *(f"test_choice_2.{c}" for c in CONDITIONS),
)


def claim_targets(exp) -> Targets:
    return Targets(METRICS, tuple(exp.agent_labels))


def preference(q_final: np.ndarray, first: int, second: int) -> np.ndarray:
    """(runs,) ``V(first) - V(second)`` from (runs, S, 4) Q tables, ``V(s) = max_a Q(s, a)``."""
    return q_final[:, first].max(axis=1) - q_final[:, second].max(axis=1)


def recorded_curves(exp) -> tuple[str, ...]:
    """The curves the recording shows: each agent in each condition (the learning curve is the
    first phase of every condition's run, step for step, so it is not recorded again)."""
    return tuple(c.label for c in exp.curves if c.group != LEARNING)


def aggregate(exp, runs, est):
    import pandas as pd

    graph = world_of(exp.maze).maze
    i1, i2 = graph.index(FIRST), graph.index(SECOND)
    agents, rows = {}, []
    for label in exp.agent_labels:
        learned = preference(runs[f"{label}/{LEARNING}"].q_final, i1, i2)
        score, tests = {}, {}
        m = {"pref_learning": est.interval(learned, label, "pref_learning")}
        m["revaluation"], m["pref_test"], m["test_choice_2"] = {}, {}, {}
        for cond in CONDITIONS:
            test = preference(runs[f"{label}/{cond}"].q_final, i1, i2)
            tests[cond] = test
            score[cond] = learned - test
            m["revaluation"][cond] = est.interval(score[cond], label, "revaluation", cond)
            m["pref_test"][cond] = est.interval(test, label, "pref_test", cond)
            choice = np.where(test < 0, 1.0, np.where(test == 0, 0.5, 0.0))
            m["test_choice_2"][cond] = est.interval(choice, label, "test_choice_2", cond)
            rows.append(
                {
                    "agent": label,
                    "condition": cond,
                    "mean": m["revaluation"][cond]["mean"],
                    "low": m["revaluation"][cond]["low"],
                    "high": m["revaluation"][cond]["high"],
                    "pref_learning": m["pref_learning"]["mean"],
                    "pref_test": m["pref_test"][cond]["mean"],
                }
            )
        for key, (a, b) in DIFFERENCES.items():
            m[key] = est.interval(score[a] - score[b], label, key)
        agents[label] = m
    metrics = {
        "experiment": exp.name,
        "title": exp.title,
        "kind": exp.kind,
        "graphs": GRAPHS,
        "runs": exp.curves[0].config.runs,
        "switch_step": exp.switch_step,
        **exp.settings,
        "bootstrap": {"resamples": est.resamples, "level": 0.95},
        "definitions": DEFINITIONS,
        "agents": agents,
    }
    bands = [cumulative_band(label, cumulative(runs[label]), est) for label in recorded_curves(exp)]
    return {"curves": pd.DataFrame(rows), "cumulative": pd.concat(bands, ignore_index=True)}, metrics


def plot(exp, curves, metrics, out_png, out_svg) -> None:
    """Revaluation score per agent and condition: bars at the mean, 95% intervals as error bars."""
    agents = list(dict.fromkeys(curves["agent"]))
    width = 0.8 / len(CONDITIONS)
    colours = {"reward": "#c0504d", "transition": "#4f81bd", "control": "#999999"}
    x = np.arange(len(agents))
    with figure(figsize=(1.6 + 1.5 * len(agents), 3.6)) as fig:
        ax = fig.subplots()
        for j, cond in enumerate(CONDITIONS):
            rows = curves[curves["condition"] == cond].set_index("agent").loc[agents]
            mean = rows["mean"].to_numpy()
            err = np.vstack([mean - rows["low"].to_numpy(), rows["high"].to_numpy() - mean])
            ax.bar(x + (j - 1) * width, mean, width, yerr=err, capsize=2, label=cond, color=colours[cond])
        ax.axhline(0.0, color="black", linewidth=0.6)
        ax.set_xticks(x)
        ax.set_xticklabels(agents, fontsize=8)
        ax.set_ylabel("revaluation score\n(pref learning - pref test)")
        level = round(100 * metrics["bootstrap"]["level"])
        ax.set_title(
            f"{metrics['title']}\n{metrics['runs']} runs per agent and condition; "
            f"error bars: {level}% bootstrap intervals over runs",
            fontsize=9,
        )
        ax.legend(
            title="condition", fontsize=7, title_fontsize=7, frameon=False, loc="upper left", bbox_to_anchor=(1, 1)
        )
        fig.tight_layout()
        save(fig, out_png, out_svg)


def report(metrics: dict, context) -> dict[str, str]:
    out = {}
    for name, m in metrics.items():
        lines = [f"## {name}: {m['title']}", "", f"![{name}](figures/{name}.png)", ""]
        lines.append(
            f"Graphs `{m['graphs']['reward']}`, `{m['graphs']['transition']}`, `{m['graphs']['control']}` "
            f"(`latent show momennejad-reward`); {m['learning_trials']} learning trials from states 1 and 2 in "
            f"turn ({m['trial_steps'][0]} steps each, switch after step {m['switch_step']}), "
            f"{m['relearning_trials']} relearning trials from 3 and 4 ({m['trial_steps'][1]} step each); "
            f"{m['runs']} runs per agent and condition, paired by run across conditions. Revaluation score "
            "per run: preference V(1) - V(2) at the end of learning minus at test (pipeline/kinds/momennejad.py "
            "states the definition and what of it is ours). Means with 95% bootstrap intervals over runs."
        )
        lines += [
            "",
            "| agent | pref. end of learning | reward | transition | control | reward - control | "
            "transition - control | reward - transition | test choice of 2 (reward / transition / control) |",
        ]
        lines.append("|---" * 9 + "|")
        for label, a in m["agents"].items():
            cells = [fmt(a["pref_learning"]), *(fmt(a["revaluation"][c]) for c in CONDITIONS)]
            cells += [fmt(a[k]) for k in DIFFERENCES]
            cells.append(" / ".join(f"{a['test_choice_2'][c]['mean']:.2f}" for c in CONDITIONS))
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        lines.append("")
        claims = context.claims.get(name)
        if claims is not None:
            lines += claim_lines(claims, m["agents"])
        out[name] = "\n".join(lines) + "\n"
    return out
