"""Kind ``phased``: one task in phases (learn, change, test) for several agents, the phase protocol of
:mod:`latent.tasks.phases` as data; Russek et al. (2017)'s latent-learning (reward revaluation),
detour (transition revaluation) and policy-revaluation tasks (params.yaml ``russek-...``).

Keys: ``maze`` (a map: walls, ``S``, ``X``/``O`` cells for a change), ``locations`` (name ->
``G`` for the map's goal or ``[row, col]``), ``phases`` (a list; see :mod:`latent.tasks.phases`:
``name``, ``world`` (``before``/``after`` the map's switch), ``rewards``, ``steps`` or ``trials``
with ``trial_steps``, ``start`` or ``starts``, ``counted_at``, ``replay`` (true/false), ``test``),
``agents`` (label -> built-in agent and settings, plus ``replay``: the samples replayed offline after
each phase marked ``replay``, default 0), ``runs``, ``seed``.

The runs are simulated here, in the aggregate stage (the simulate stage has no curves to run:
a phased run is not one :class:`~latent.run.config.RunConfig`), each curve's runs over the cores
and through the results cache (``latent.tasks.run.cached_run_task``: keyed by the task, its worlds,
the agent's parameters, runs, seed, replay and the code), so an aggregate step rerun for its own
code or the claims does not simulate again. Metrics per agent and test phase
(:mod:`latent.analysis.revaluation`): ``at_once``, ``first_trial_steps``, ``first_trial_reached``,
``trials_to_recover``, ``recovered``, ``kept`` (95% bootstrap intervals over runs), and beside them the
paper's criterion (``paper``: the greedy walk on the median values, one yes/no). Curves that
differ only in their replay count act identically until the first replay (the same streams):
``paired`` holds their per-run differences in ``at_once``, with intervals.
"""

from __future__ import annotations

from latent.agents.registry import FAMILY
from latent.common.errors import ConfigError, LatentError
from latent.run.config import RunConfig
from latent.tasks.phases import REPLAYING, Phase, Task, check_task, rewarded_before
from latent.world.transitions import world_of
from pipeline.claims import Targets, claim_lines, fmt
from pipeline.experiments import Experiment, agent_specs, check_keys

TABLES = ("curves",)
RECORDED = False
REQUIRED = ("kind", "maze", "locations", "phases", "agents", "runs", "seed")
OPTIONAL = ("title", "source", "groups", "reward_on")
PHASE_KEYS = ("name", "world", "rewards", "terminals", "steps", "trials", "trial_steps", "start", "starts")
PHASE_KEYS += ("counted_at",)
PHASE_KEYS += ("replay", "test")
MEASURES = ("at_once", "first_trial_steps", "first_trial_reached", "mean_trial_steps", "trials_to_recover", "recovered")
MEASURES += ("kept",)
LABELS = {
    "at_once": "greedy path reaches at once (fraction of runs)",
    "first_trial_steps": "steps in the first test trial",
    "first_trial_reached": "first trial ends there (fraction)",
    "mean_trial_steps": "steps per test trial (mean)",
    "trials_to_recover": "trials to recover",
    "recovered": "recovered (fraction)",
    "kept": "greedy path reaches after the last trial (fraction)",
}


def _int(value, at: str, low: int, high: int) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or not low <= value <= high:
        raise ConfigError(f"{at}: {value!r} must be an integer in [{low}, {high}]")
    return value


def _cell(value, at: str, maze, locations: dict | None = None) -> int:
    if isinstance(value, str):
        if value == "S":
            return int(maze.start)
        if value == "G":
            return int(maze.goal)
        if locations is not None and value in locations:
            return locations[value]
        raise ConfigError(f"{at}: unknown position {value!r} (S, G, a location or [row, col])")
    if not (isinstance(value, list) and len(value) == 2 and all(isinstance(v, int) for v in value)):
        raise ConfigError(f"{at}: {value!r} is not a position (S, G, a location or [row, col])")
    r, c = value
    if not (0 <= r < maze.rows and 0 <= c < maze.cols):
        raise ConfigError(f"{at}: {value!r} is outside the {maze.rows} x {maze.cols} maze")
    return r * maze.cols + c


def _phase(raw, at: str, maze, locations: dict) -> Phase:
    if not isinstance(raw, dict):
        raise ConfigError(f"{at}: expected a mapping")
    check_keys(raw, at, ("name",), PHASE_KEYS[1:])
    world = raw.get("world", "before")
    if world not in ("before", "after"):
        raise ConfigError(f"{at}.world: {world!r} must be before or after (the map's switch)")
    rewards = raw.get("rewards", {}) or {}
    if not isinstance(rewards, dict):
        raise ConfigError(f"{at}.rewards: expected a mapping of location -> magnitude")
    for name, value in rewards.items():
        if name not in locations:
            raise ConfigError(f"{at}.rewards.{name}: unknown location (have {', '.join(locations)})")
        if not isinstance(value, int | float) or isinstance(value, bool) or not 0 <= value <= 100:
            raise ConfigError(f"{at}.rewards.{name}: {value!r} must be a number in [0, 100]")
    terminals = raw.get("terminals")
    if terminals is not None:
        if not isinstance(terminals, list) or any(t not in locations for t in terminals):
            raise ConfigError(f"{at}.terminals: {terminals!r} must be a list of locations ({', '.join(locations)})")
        terminals = tuple(str(t) for t in terminals)
    test = raw.get("test")
    if test is not None and test not in locations:
        raise ConfigError(f"{at}.test: unknown location {test!r} (have {', '.join(locations)})")
    steps, trials = raw.get("steps"), raw.get("trials")
    if (steps is None) == (trials is None):
        raise ConfigError(f"{at}: give exactly one of steps or trials")
    if steps is not None:
        steps = _int(steps, f"{at}.steps", 1, 10_000_000)
        if test is not None:
            raise ConfigError(f"{at}.test: a test phase has trials (0 or more), not steps")
    else:
        trials = _int(trials, f"{at}.trials", 0 if test is not None else 1, 100_000)
    trial_steps = _int(raw.get("trial_steps", 1000), f"{at}.trial_steps", 1, 1_000_000)
    if "start" in raw and "starts" in raw:
        raise ConfigError(f"{at}.starts: give start or starts, not both")
    starts = raw["starts"] if "starts" in raw else [raw.get("start", "S")]
    if not isinstance(starts, list) or not starts:
        raise ConfigError(f"{at}.starts: expected a non-empty list of positions")
    cells = tuple(_cell(s, f"{at}.starts[{j}]", maze, locations) for j, s in enumerate(starts))
    counted = raw.get("counted_at")
    if counted is not None and (counted not in locations or steps is not None):
        raise ConfigError(f"{at}.counted_at: {counted!r} must be a location of a trials phase")
    replay = raw.get("replay", False)
    if not isinstance(replay, bool):
        raise ConfigError(f"{at}.replay: {replay!r} must be true or false")
    return Phase(
        name=str(raw["name"]),
        world=0 if world == "before" else 1,
        rewards=tuple((str(k), float(v)) for k, v in rewards.items()),
        terminals=terminals,
        steps=steps,
        trials=trials,
        trial_steps=trial_steps,
        starts=cells,
        counted_at=counted,
        replay=replay,
        test=test,
    )


def _group_phases(base: list, overrides, at: str) -> list:
    """The base phase list with a group's overrides (phase name -> replaced keys, or ``skip``)."""
    if not isinstance(overrides, dict):
        raise ConfigError(f"{at}: expected a mapping of phase name -> its changed keys, or skip")
    names = [p.get("name") if isinstance(p, dict) else None for p in base]
    for key in overrides:
        if key not in names:
            raise ConfigError(f"{at}.{key}: no phase of that name (have {', '.join(map(str, names))})")
    out = []
    for phase, name in zip(base, names, strict=True):
        change = overrides.get(name, {})
        if change == "skip":
            continue
        if not isinstance(change, dict):
            raise ConfigError(f"{at}.{name}: expected a mapping of changed keys, or skip")
        out.append({**phase, **change})
    return out


def _task(raw, phases, where: str, maze, locations: dict) -> Task:
    if not isinstance(phases, list) or not phases:
        raise ConfigError(f"{where}: expected a non-empty list of phases")
    parsed = tuple(_phase(p, f"{where}[{i}]", maze, locations) for i, p in enumerate(phases))
    if not any(p.test for p in parsed):
        raise ConfigError(f"{where}: no phase has a test")
    for i, p in enumerate(parsed):
        if p.test and p.terminals is not None and p.test not in p.terminals:
            raise ConfigError(f"{where}[{i}] ({p.name}).terminals: the tested location {p.test} must end a trial")
    reward_on = raw.get("reward_on", "exit")
    if reward_on not in ("exit", "entry"):
        raise ConfigError(f"{where.removesuffix('.phases')}.reward_on: {reward_on!r} must be exit or entry")
    task = Task(maze=raw["maze"], locations=tuple(locations.items()), phases=parsed, reward_on=reward_on)
    check_task(task, where.removesuffix(".phases"))
    return task


def parse(name: str, raw: dict, where: str) -> Experiment:
    check_keys(raw, where, REQUIRED, OPTIONAL)
    try:
        maze = world_of(raw["maze"]).maze
    except LatentError as exc:
        raise ConfigError(f"{where}.maze: {exc}") from None
    locs = raw["locations"]
    if not isinstance(locs, dict) or not locs:
        raise ConfigError(f"{where}.locations: expected a mapping of name -> G or [row, col]")
    locations = {}
    for loc, value in locs.items():
        cell = _cell(value, f"{where}.locations.{loc}", maze)
        if maze.walls[0][cell] or maze.walls[1][cell]:
            raise ConfigError(f"{where}.locations.{loc}: {value!r} is a wall")
        locations[str(loc)] = cell
    groups = raw.get("groups")
    if groups is None:
        tasks = {None: _task(raw, raw["phases"], f"{where}.phases", maze, locations)}
    else:
        if not isinstance(groups, dict) or not groups:
            raise ConfigError(f"{where}.groups: expected a mapping of group -> phase overrides")
        if not isinstance(raw["phases"], list):
            raise ConfigError(f"{where}.phases: expected a non-empty list of phases")
        tasks = {
            str(g): _task(
                raw,
                _group_phases(raw["phases"], o or {}, f"{where}.groups.{g}"),
                f"{where}.groups.{g}.phases",
                maze,
                locations,
            )
            for g, o in groups.items()
        }
        first = [p.name for p in next(iter(tasks.values())).phases if p.test]
        for g, t in tasks.items():
            if [p.name for p in t.phases if p.test] != first:
                raise ConfigError(
                    f"{where}.groups.{g}: every group must keep the same test phases ({', '.join(first)})"
                )
    runs = _int(raw["runs"], f"{where}.runs", 1, 100_000)
    seed = _int(raw["seed"], f"{where}.seed", 0, 2**63 - 1)
    curves = {}
    for label, at, spec, values in agent_specs(raw, where, reserved=("replay",)):
        replay = _int(spec.get("replay", 0), f"{at}.replay", 0, 10_000_000)
        config = RunConfig.build(
            raw["maze"], spec["agent"], values, {"steps": 1}, where=f"{where}.", where_params=f"{at}."
        )
        if config.agent not in FAMILY:
            raise ConfigError(f"{at}.agent: {config.agent} is not a built-in agent (phased tasks run those only)")
        if replay and config.agent not in REPLAYING:
            raise ConfigError(f"{at}.replay: {config.agent} has no memory to replay from (set replay: 0)")
        for group in tasks:
            curves[str(label) if group is None else f"{label}/{group}"] = {
                "agent": config.agent,
                "params": config.params,
                "replay": replay,
                "group": group,
                "agent_label": str(label),
            }
    return Experiment(
        name=name,
        title=str(raw.get("title", name)),
        kind=str(raw["kind"]),
        curves=(),
        maze=raw["maze"],
        settings={"tasks": tasks, "agents": curves, "runs": runs, "seed": seed, "source": str(raw.get("source", ""))},
    )


def _tests(exp) -> list[Phase]:
    """The test phases (the same names in every group; the first group's phases)."""
    return [p for p in next(iter(exp.settings["tasks"].values())).phases if p.test is not None]


def claim_targets(exp) -> Targets:
    metrics = tuple(f"{p.name}.{m}" for p in _tests(exp) for m in (MEASURES if p.trials else MEASURES[:1]))
    return Targets(metrics, tuple(exp.settings["agents"]))


def _pairs(specs: dict) -> list[tuple[str, str]]:
    """Curves that differ only in their replay count: the most replayed of each such family against
    each of the others."""
    families: dict = {}
    for label, c in specs.items():
        families.setdefault((c["agent"], c["params"], c["group"]), []).append(label)
    out = []
    for labels in families.values():
        top = max(labels, key=lambda x: specs[x]["replay"])
        out += [(top, b) for b in labels if specs[b]["replay"] != specs[top]["replay"]]
    return out


def simulate(exp, workers: int | None = None, use_cache: bool = True) -> dict:
    """``label -> TaskRuns`` (compiled; imported here so the validate stage loads no numba); each
    curve's runs over ``workers`` threads (default: every core; the same numbers whatever it is),
    through the results cache (:func:`latent.tasks.run.cached_run_task`) unless ``use_cache`` is false."""
    from latent.tasks.run import cached_run_task

    s = exp.settings
    out = {}
    for label, c in s["agents"].items():
        task = s["tasks"][c["group"]]
        out[label], _ = cached_run_task(
            task, c["agent"], c["params"], s["runs"], s["seed"], c["replay"], workers, use_cache=use_cache
        )
    return out


def _band_rows(est, values, label: str, test: str, measure: str) -> list[dict]:
    band = est.band(values.astype(float), label, test, measure)
    return [
        {
            "test": test,
            "measure": measure,
            "curve": label,
            "trial": j + (0 if measure == "greedy" else 1),
            "mean": float(band["mean"][j]),
            "low": float(band["low"][j]),
            "high": float(band["high"][j]),
        }
        for j in range(values.shape[1])
    ]


def aggregate(exp, runs, est):  # noqa: ARG001 -- runs: the simulate stage ran no curves for this kind
    import pandas as pd

    from latent.analysis.revaluation import median_criterion, test_measures
    from latent.tasks.phases import test_table

    results = simulate(exp)
    tests = _tests(exp)
    agents, paper, rows, per_run = {}, {}, [], {}
    for label, res in results.items():
        task = exp.settings["tasks"][exp.settings["agents"][label]["group"]]
        agents[label], paper[label] = {}, {}
        for p, t in zip(tests, res.tests, strict=True):
            target_index = task.index(p.test)
            target = task.locations[target_index][1]
            measures = test_measures(t.q_before, t.lengths, t.ends, t.greedy, target_index)
            per_run[label, p.name] = measures
            agents[label][p.name] = {m: est.interval(v, label, p.name, m) for m, v in measures.items()}
            phase = next(q for q in task.phases if q.name == p.name)
            paper[label][p.name] = median_criterion(t.q_before, test_table(task, phase), phase.starts[0], target)
            rows += _band_rows(est, t.greedy, label, p.name, "greedy")
            if t.lengths.shape[1]:
                rows += _band_rows(est, t.lengths, label, p.name, "steps")
    paired = {}
    for more, less in _pairs(exp.settings["agents"]):
        for p in tests:
            diff = per_run[more, p.name]["at_once"] - per_run[less, p.name]["at_once"]
            paired.setdefault(f"{more} - {less}", {})[p.name] = est.interval(diff, more, less, p.name, "paired")
    maze = world_of(exp.maze).maze
    tasks = exp.settings["tasks"]
    first = next(iter(tasks.values()))
    metrics = {
        "experiment": exp.name,
        "title": exp.title,
        "kind": exp.kind,
        "maze": exp.maze,
        "source": exp.settings["source"],
        "runs": exp.settings["runs"],
        "bootstrap": {"resamples": est.resamples, "level": 0.95},
        "locations": {n: list(divmod(c, maze.cols)) for n, c in first.locations},
        "phases": {str(g): [_describe(p, maze) for p in t.phases] for g, t in tasks.items()},
        # tests before which no phase of any group pays: every value is 0 when they start
        "unrewarded": [p.name for p in tests if not any(rewarded_before(t, p.name) for t in tasks.values())],
        "replay": {label: spec["replay"] for label, spec in exp.settings["agents"].items()},
        "agents": agents,
        "paper": paper,
        "paired": paired,
        "definitions": dict(LABELS, paper="the greedy walk on the median of the action values over runs reaches it"),
    }
    return {"curves": pd.DataFrame(rows)}, metrics


def _describe(p: Phase, maze) -> str:
    if p.steps is not None:
        what = f"{p.steps} steps"
    elif p.trials == 0:
        what = "no trials (the values as they stand)"
    elif p.trial_steps == 1:
        what = f"{p.trials} trials of one step"
    else:
        what = f"{p.trials} trials of at most {p.trial_steps} steps"
    starts = ", ".join(str(tuple(divmod(s, maze.cols))) for s in p.starts)
    parts = [f"{p.name}: {what} from {starts}", "world " + ("after" if p.world else "before") + " the change"]
    if p.rewards:
        parts.append("rewards " + ", ".join(f"{k} = {v:g}" for k, v in p.rewards))
    if p.terminals is not None:
        parts.append("trials end at " + (", ".join(p.terminals) or "no location (only the cap)"))
    if p.counted_at:
        parts.append(f"a trial counts only if it ends at {p.counted_at} or its cap")
    if p.replay:
        parts.append("then offline replay")
    if p.test:
        parts.append(f"tests {p.test}")
    return "; ".join(parts)


def plot(exp, curves, metrics, out_png, out_svg) -> None:
    """Per test: the fraction of runs whose greedy path reaches the location at once, with the
    paper's criterion (median values) beside each bar; the fraction after each test trial (recovery)
    and the steps per trial, faceted by agent when the experiment has groups; the maze of the test's
    world with the median-values greedy paths (:mod:`pipeline.kinds._phased_plot`)."""
    from pipeline.kinds._phased_plot import plot as draw

    draw(exp, curves, metrics, out_png, out_svg)


def _agrees(ours: dict, paper: bool) -> str:
    if ours["low"] > 0.5:
        return "agree" if paper else "**disagree**"
    if ours["high"] < 0.5:
        return "**disagree**" if paper else "agree"
    return "(ours not resolved)"


def section(name: str, m: dict, claim) -> str:
    lines = [f"## {name}: {m['title']}", "", f"![{name}](figures/{name}.png)", ""]
    lines.append(
        f"Maze `{m['maze']}`, locations "
        + ", ".join(f"{k} {tuple(v)}" for k, v in m["locations"].items())
        + f"; {m['runs']} runs per agent, the same seeds for every agent. {m['source']}"
    )
    for group, phases in m["phases"].items():
        head = "Phases:" if group == "None" else f"Phases of group `{group}`:"
        lines += ["", head, ""] + [f"{i + 1}. {d}" for i, d in enumerate(phases)]
    lines.append("")
    lines.append("Offline replay per agent: " + ", ".join(f"{k} {v}" for k, v in m["replay"].items()) + ".")
    lines.append("")
    for test in next(iter(m["agents"].values())):
        keys = [k for k in MEASURES if any(k in a[test] for a in m["agents"].values())]
        lines.append(f"Test `{test}` (means with 95% bootstrap intervals over runs):")
        lines.append("")
        if test in m.get("unrewarded", ()):
            lines.append(
                "No phase before this test pays a reward, so every value is 0 when it starts: no greedy path "
                "reaches at once (the paper's criterion and ours alike), and those two columns and `criteria` "
                "agree by construction. The groups differ in the trials: steps per trial, trials to recover, "
                "and whether the route is kept after the last trial."
            )
            lines.append("")
        lines.append(
            "| curve | paper's criterion (median values) | " + " | ".join(LABELS[k] for k in keys) + " | criteria |"
        )
        lines.append("|---" * (len(keys) + 3) + "|")
        for label, a in m["agents"].items():
            p = m["paper"][label][test]
            cells = " | ".join(fmt(a[test].get(k)) for k in keys)
            agree = _agrees(a[test]["at_once"], p["reaches"])
            lines.append(f"| {label} | {'reaches' if p['reaches'] else 'does not reach'} | {cells} | {agree} |")
        lines.append("")
    if m["paired"]:
        lines.append("Paired differences in `at_once` (same runs up to the first replay; mean, 95% interval):")
        lines.append("")
        for pair, by_test in m["paired"].items():
            lines.append(f"- {pair}: " + "; ".join(f"{t} {fmt(v)}" for t, v in by_test.items()))
        lines.append("")
    if claim:
        lines += claim_lines(claim, m["agents"])
    return "\n".join(lines)


def report(metrics: dict, context) -> dict[str, str]:
    return {name: section(name, m, context.claims.get(name)) for name, m in metrics.items()}
