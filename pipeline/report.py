"""Stage ``report``: every experiment's ``metrics.json`` -> ``REPORT.md``.

For each experiment: the figure, a table of the measured numbers with 95% intervals, the paper's
or the book's claim beside it, and a sentence on whether we reproduce it. Claims are data
(:data:`CLAIMS`); each verdict is computed from the intervals by :func:`judge`, never written by
hand, so a changed parameter that overturns a result changes the sentence too.

    python -m pipeline.report
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from latent.errors import ConfigError
from pipeline.common import RESULTS, stage_main, write_text
from pipeline.experiments import load_experiments, load_params

REPORT = Path("REPORT.md")


@dataclass(frozen=True)
class Check:
    """``metric`` of curve ``a`` compared with curve ``b`` (``op`` "gt"/"lt") or a number (``op``
    "at_least"/"at_most", the threshold in ``value``); "lt_eq" holds when a's interval lies at or
    below b's."""

    text: str
    metric: str  # every metric is an interval {mean, low, high}: verdicts compare intervals
    a: str
    op: str
    b: str | None = None
    value: float | None = None
    why: str = ""  # the mechanism, printed only when the check does not hold


@dataclass(frozen=True)
class Claim:
    source: str
    claim: str
    checks: tuple[Check, ...]
    note: str = ""


CLAIMS: dict[str, Claim] = {
    "paper-blocking": Claim(
        "Sharma, Latent Learning in Agents, Fig. 5",
        "After the short path is blocked, Dyna adapts and collects more reward than Q-learning.",
        (Check("Dyna-Q gains more reward after the switch than Q-learning", "reward_after_switch", "Dyna-Q", "gt", "Q-learning"),
         Check("Dyna-Q ends with more cumulative reward than Q-learning", "final_cumulative_reward", "Dyna-Q", "gt", "Q-learning"),
         Check("Dyna-Q+ (our third curve) gains more after the switch than Dyna-Q", "reward_after_switch", "Dyna-Q+", "gt", "Dyna-Q")),
        "The paper states gamma 0.9 and learning rate 0.5 only; epsilon 0.1, 3000 steps and the switch at 1000 are "
        "Sutton & Barto's, k = 10 the common reference value for this maze, kappa 1e-4 as in sb-blocking. "
        "Planning pairs are drawn uniformly over the observed (s, a) pairs (the project's default; sb-blocking "
        "uses the book's state-then-action draw).",
    ),
    "paper-shortcut": Claim(
        "Sharma, Latent Learning in Agents, Fig. 6",
        "When a shorter path opens, Dyna finds and uses it and outperforms Q-learning.",
        (Check("Dyna-Q collects more reward after the switch than Q-learning", "reward_after_switch", "Dyna-Q", "gt", "Q-learning"),
         Check("most Dyna-Q runs switch to the shortcut", "switched_fraction", "Dyna-Q", "at_least", value=0.5,
               why="nothing in Dyna-Q's model says the wall cell has opened: only an exploratory step into it "
                   "can reveal the shortcut, and a greedy Dyna-Q agent on a well-learned long route rarely takes "
                   "one there. Sutton & Barto (p. 168) report the same: Dyna-Q never switches to the shortcut. "
                   "It is Dyna-Q+'s exploration bonus that finds it, so the paper's claim holds for Dyna-Q+, "
                   "not for plain Dyna-Q"),
         Check("most Dyna-Q+ runs switch to the shortcut", "switched_fraction", "Dyna-Q+", "at_least", value=0.5)),
        "Settings as in paper-blocking, with 6000 steps and the switch at 3000 (Sutton & Barto), kappa 1e-3.",
    ),
    "sb-dyna-maze": Claim(
        "Sutton & Barto (2018), Example 8.1, Figure 8.2, p. 165",
        "The nonplanning agent takes about 25 episodes to reach (epsilon-)optimal performance, "
        "n = 5 about five and n = 50 about three.",
        (Check("50 planning steps plateau no later than 5", "episodes_to_plateau", "50 planning steps", "lt_eq", "5 planning steps"),
         Check("5 planning steps plateau earlier than none", "episodes_to_plateau", "5 planning steps", "lt", "0 planning steps (direct RL only)"),
         Check("episode 2 is shorter with 50 planning steps than with 5", "episode_2_steps", "50 planning steps", "lt", "5 planning steps")),
        "The book gives the episodes to plateau by eye; ours is the first episode from which the mean curve stays "
        "within 10% of its final level (definition in metrics.json).",
    ),
    "sb-blocking": Claim(
        "Sutton & Barto (2018), Example 8.2, Figure 8.4, p. 167",
        "Both Dyna agents find the new path after the block; Dyna-Q+ finds it faster and ends ahead.",
        (Check("Dyna-Q+ gains more reward after the switch than Dyna-Q", "reward_after_switch", "Dyna-Q+", "gt", "Dyna-Q"),
         Check("nearly all Dyna-Q+ runs reach the goal through the new gap", "adapted_fraction", "Dyna-Q+", "at_least", value=0.9),
         Check("nearly all Dyna-Q runs reach the goal through the new gap", "adapted_fraction", "Dyna-Q", "at_least", value=0.9,
               why="after the block the values below the wall stay positive for a long time (planning lowers "
                   "them only by a factor gamma per backup around the loops the model now holds), while the cells "
                   "beyond the new gap were never visited and are worth 0; a greedy agent that steps into the gap "
                   "finds nothing better than what it left and turns back, so reaching the goal that way takes a "
                   "run of exploratory steps through unvisited cells, and within the 2000 steps left many runs "
                   "never complete it. The book's curve is an average over runs and its text does not say that "
                   "every run recovers")),
        "The book does not state alpha, k or kappa; alpha 1.0, k 10, kappa 1e-4 are the common reference "
        "implementation's values. Planning draws as the book's box does (a random observed state, then a random "
        "action tried there). Q-learning is our addition.",
    ),
    "sb-shortcut": Claim(
        "Sutton & Barto (2018), Example 8.3, Figure 8.5, p. 168",
        "Dyna-Q+ switches to the shortcut; Dyna-Q never does within the 6000 steps.",
        (Check("most Dyna-Q+ runs switch to the shortcut", "switched_fraction", "Dyna-Q+", "at_least", value=0.5),
         Check("Dyna-Q (almost) never switches to the shortcut", "switched_fraction", "Dyna-Q", "at_most", value=0.1),
         Check("Dyna-Q+ gains more reward after the switch than Dyna-Q", "reward_after_switch", "Dyna-Q+", "gt", "Dyna-Q")),
        "alpha 1.0, k 50, kappa 1e-3: reference values, not stated in the book. Planning as the book's box.",
    ),
}

LABELS = {
    "final_cumulative_reward": "final cumulative reward",
    "reward_before_switch": "reward before switch",
    "reward_after_switch": "reward after switch",
    "adapted_fraction": "adapted (fraction of runs)",
    "switched_fraction": "switched (fraction of runs)",
    "episodes_to_plateau": "episodes to plateau",
    "first_optimal_episode": "first optimal episode",
    "last10_steps_per_episode": "steps/episode, last 10",
    "episode_2_steps": "steps in episode 2",
}


def fmt(est) -> str:
    if est is None:
        return "n/a"
    if isinstance(est, (int, float)):
        return f"{est:g}"
    if est.get("mean") is None:
        return "n/a"
    return f"{est['mean']:.3g} [{est['low']:.3g}, {est['high']:.3g}]"


def judge(check: Check, agents: dict) -> tuple[str, str]:
    """(verdict, detail): "yes" when the intervals support the check, "no" when they contradict it,
    "unclear" when they overlap."""
    a = agents.get(check.a, {}).get(check.metric)
    if a is None or a.get("mean") is None:
        return "unclear", f"{check.a}: no {check.metric}"
    if check.op in ("at_least", "at_most"):
        lo, hi = a["low"], a["high"]
        if check.op == "at_least":
            verdict = "yes" if lo >= check.value else "no" if hi < check.value else "unclear"
        else:
            verdict = "yes" if hi <= check.value else "no" if lo > check.value else "unclear"
        return verdict, f"{check.a} {fmt(a)} vs {check.value:g}"
    b = agents.get(check.b, {}).get(check.metric)
    if b is None or b.get("mean") is None:
        return "unclear", f"{check.b}: no {check.metric}"
    if check.op == "lt_eq":
        verdict = "yes" if a["high"] <= b["low"] else "no" if a["low"] > b["high"] else "unclear"
    elif check.op == "gt":
        verdict = "yes" if a["low"] > b["high"] else "no" if a["high"] < b["low"] else "unclear"
    else:
        verdict = "yes" if a["high"] < b["low"] else "no" if a["low"] > b["high"] else "unclear"
    return verdict, f"{check.a} {fmt(a)} vs {check.b} {fmt(b)}"


VERDICT_WORDS = {"yes": "reproduced", "no": "not reproduced", "unclear": "not resolved (intervals overlap)"}


def experiment_section(name: str, metrics: dict) -> str:
    lines = [f"## {name}: {metrics['title']}", "", f"![{name}](figures/{name}.png)", ""]
    sp = metrics.get("shortest_path", {})
    lines.append(f"Maze `{metrics['maze']}`, {metrics['runs']} runs per curve" +
                 (f", switch after step {metrics['switch_step']}" if metrics.get("switch_step") else "") +
                 (f"; BFS shortest path {sp.get('before')}" + (f" -> {sp['after']} after the switch" if metrics.get('switch_step') else "")
                  if sp else "") + ". Means with 95% bootstrap intervals over runs.")
    lines.append("")
    agents = metrics["agents"]
    keys = [k for k in LABELS if any(k in m for m in agents.values())]
    lines.append("| curve | " + " | ".join(LABELS[k] for k in keys) + " |")
    lines.append("|---" * (len(keys) + 1) + "|")
    for label, m in agents.items():
        lines.append(f"| {label} | " + " | ".join(fmt(m.get(k)) for k in keys) + " |")
    lines.append("")
    claim = CLAIMS.get(name)
    if claim:
        lines += [f"**Claim** ({claim.source}): {claim.claim}", ""]
        verdicts = []
        for check in claim.checks:
            verdict, detail = judge(check, agents)
            verdicts.append(verdict)
            lines.append(f"- {check.text}: **{VERDICT_WORDS[verdict]}** ({detail})."
                         + (f" Why: {check.why}." if check.why and verdict != "yes" else ""))
        lines.append("")
        if all(v == "yes" for v in verdicts):
            summary = "We reproduce this claim: every check above holds with non-overlapping intervals."
        elif all(v == "no" for v in verdicts):
            summary = "We do not reproduce this claim: every check above fails."
        else:
            failed = [c.text for c, v in zip(claim.checks, verdicts) if v != "yes"]
            summary = "We reproduce this claim only in part; not supported by our numbers: " + "; ".join(failed) + "."
        lines += [summary, ""]
        if claim.note:
            lines += [f"*Settings:* {claim.note}", ""]
    return "\n".join(lines)


def build_report(metrics_by_name: dict[str, dict], extra_sections: list[str] = ()) -> str:
    head = [
        "# REPORT: latent learning, blocking and shortcut mazes, reproduced",
        "",
        "Generated by `dvc repro` (stage `report`) from `results/*/metrics.json`; do not edit by hand.",
        "Every number below comes from the simulation; every verdict is computed from the intervals",
        "(\"reproduced\" means the 95% intervals do not overlap in the claimed direction).",
        "",
    ]
    body = [experiment_section(n, m) for n, m in metrics_by_name.items() if m["kind"] != "latent"]
    return "\n".join(head + body + list(extra_sections)).rstrip() + "\n"


def main(argv: list[str]) -> None:
    if argv:
        raise ConfigError("usage: python -m pipeline.report")
    experiments = load_experiments(load_params())
    metrics = {name: json.loads((RESULTS / name / "metrics.json").read_text()) for name in experiments}
    extra = []
    latent = {m["maze"]: m for m in metrics.values() if m["kind"] == "latent"}
    if latent:
        from pipeline.latent_stage import report_section

        sens_path = RESULTS / "latent-sensitivity" / "metrics.json"
        sens = json.loads(sens_path.read_text()) if sens_path.exists() else None
        extra.append(report_section(latent, sens))
    write_text(REPORT, build_report(metrics, extra))
    print(f"REPORT.md: {len(metrics)} experiments")


if __name__ == "__main__":
    stage_main(main)
