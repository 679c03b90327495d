"""Experiments are pure data: ``params.yaml`` -> validated :class:`Experiment` objects.

Every experiment names its ``kind`` (a module of :mod:`pipeline.kinds`), which validates the rest
of its keys and expands it into curves: each curve is one :class:`~latent.run.simulate.RunConfig` run
by the one generic runner. The common schema of the curve kinds (:func:`parse_agent_curves`):
a maze, a protocol (``steps`` with an optional ``switch_step``, or ``episodes`` with an optional
``max_episode_steps`` cap), the agents (a label -> agent name and parameters), ``runs`` and a root
``seed``.

Any bad key stops everything before a simulation starts, with one line naming the key.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from latent.common.errors import ConfigError, LatentError
from latent.run.config import RunConfig
from latent.run.settings import PROTOCOL_SETTINGS
from latent.world.transitions import world_of
from pipeline import kinds
from pipeline.common import read_yaml

PARAMS_FILE = "params.yaml"
REQUIRED = ("kind", "maze", "agents", "runs", "seed")
# The protocol keys an experiment may give: the run schema's (latent.run.settings), but those a kind
# sets itself (it names them in ``controlled``) and runs / seed, which are required.
PROTOCOL_KEYS = tuple(s.name for s in PROTOCOL_SETTINGS if s.cli and s.name not in ("runs", "seed"))
OPTIONAL = ("title", *PROTOCOL_KEYS)


@dataclass(frozen=True)
class Curve:
    label: str  # agent label, with the group after a slash for latent-learning experiments
    agent_label: str
    group: str | None
    config: RunConfig


@dataclass(frozen=True)
class Experiment:
    name: str
    title: str
    kind: str
    curves: tuple[Curve, ...]
    maze: str | None = None
    switch_step: int | None = None
    episodes: int | None = None
    groups: dict[str, int | None] | None = None
    settings: dict = field(default_factory=dict)  # kind-specific validated values

    @property
    def agent_labels(self) -> list[str]:
        return list(dict.fromkeys(c.agent_label for c in self.curves))


def load_params(path: str | Path = PARAMS_FILE) -> dict:
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level")
    return data


def check_keys(raw: dict, where: str, required: tuple[str, ...], optional: tuple[str, ...]) -> None:
    for key in raw:
        if key not in required + optional:
            raise ConfigError(f"{where}.{key}: unknown key (expected {', '.join(required + optional)})")
    for key in required:
        if key not in raw:
            raise ConfigError(f"{where}.{key}: missing")


def agent_specs(raw: dict, where: str, reserved: tuple[str, ...] = ()) -> Iterator[tuple[str, str, dict, dict]]:
    """The entries of an experiment's ``agents`` mapping (label -> ``{agent: ..., parameters}``), in
    order, as (label, its ``where``, the entry, its parameter values: every key but ``agent`` and
    the kind's own ``reserved`` keys). Each entry is checked as it is reached, so a kind that
    builds configs in the loop reports the first bad entry in file order."""
    agents = raw["agents"]
    if not isinstance(agents, dict) or not agents:
        raise ConfigError(f"{where}.agents: expected a mapping of label -> {{agent: ..., parameters}}")
    for label, spec in agents.items():
        at = f"{where}.agents.{label}"
        if not isinstance(spec, dict) or "agent" not in spec:
            raise ConfigError(f"{at}.agent: missing")
        yield label, at, spec, {k: v for k, v in spec.items() if k != "agent" and k not in reserved}


def parse_agent_curves(
    name: str,
    raw: dict,
    where: str,
    *,
    extra: tuple[str, ...] = (),
    groups: dict[str, int | None] | None = None,
    controlled: tuple[str, ...] = (),
) -> Experiment:
    """The common schema: one curve per agent (per agent and group when ``groups`` maps a group
    to the 1-based episode from which reaching the goal is rewarded, ``None`` = never). A kind
    names in ``controlled`` the protocol keys it sets itself (they are refused here, never
    silently overridden); with ``groups``, ``reward_from_episode`` is one of them."""
    controlled = (*controlled, "reward_from_episode") if groups else controlled
    check_keys(raw, where, REQUIRED, tuple(k for k in OPTIONAL if k not in controlled) + extra)
    try:
        world_of(raw["maze"])  # loaded once per process: the stages after parsing reuse it
    except LatentError as exc:
        raise ConfigError(f"{where}.maze: {exc}") from None
    curves = []
    for label, at, spec, values in agent_specs(raw, where):
        protocol = {k: raw[k] for k in (*PROTOCOL_KEYS, "runs", "seed") if k in raw}
        base = RunConfig.build(raw["maze"], spec["agent"], values, protocol, where=f"{where}.", where_params=f"{at}.")
        for group, onset in (groups or {None: base.reward_from_episode}).items():
            at_group = f"{where}." if group is None else f"{where}.groups.{group}:"
            config = base if group is None else base.with_values({"reward_from_episode": onset}, where=at_group)
            curves.append(Curve(label if group is None else f"{label}/{group}", str(label), group, config))
    return Experiment(
        name=name,
        title=str(raw.get("title", name)),
        kind=str(raw["kind"]),
        curves=tuple(curves),
        maze=raw["maze"],
        switch_step=raw.get("switch_step"),
        episodes=raw.get("episodes"),
        groups=groups,
    )


def parse_experiment(name: str, raw, prefix: str) -> Experiment:
    where = f"{prefix}{name}"
    if not isinstance(raw, dict):
        raise ConfigError(f"{where}: expected a mapping")
    if "kind" not in raw:
        raise ConfigError(f"{where}.kind: missing (one of {', '.join(kinds.available())})")
    return kinds.get(raw["kind"], where=f"{where}.kind").parse(name, raw, where)


def _raw_experiments(params: dict, path: str) -> dict:
    experiments = params.get("experiments")
    if not isinstance(experiments, dict) or not experiments:
        raise ConfigError(f"{path}: experiments: missing or empty")
    return experiments


def load_experiments(params: dict, path: str = PARAMS_FILE) -> dict[str, Experiment]:
    """Every experiment of the params file, all validated (the ``validate`` stage, which every other
    stage waits for, so one bad key stops the pipeline before anything runs or is deleted)."""
    return {
        name: parse_experiment(name, raw, f"{path}: experiments.")
        for name, raw in _raw_experiments(params, path).items()
    }


def experiment_from_argv(argv: list[str], stage: str, params: dict | None = None) -> Experiment:
    """The one experiment a per-experiment stage is run for. Only that experiment is parsed, so a
    stage imports only its own kind (and ``dvc.yaml`` lists only that kind's code as its deps)."""
    if len(argv) != 1:
        raise ConfigError(f"usage: python -m pipeline.{stage} EXPERIMENT")
    experiments = _raw_experiments(load_params() if params is None else params, PARAMS_FILE)
    if argv[0] not in experiments:
        raise ConfigError(f"{PARAMS_FILE}: experiments.{argv[0]}: no such experiment (have {', '.join(experiments)})")
    return parse_experiment(argv[0], experiments[argv[0]], f"{PARAMS_FILE}: experiments.")


def bootstrap_settings(params: dict, path: str = PARAMS_FILE) -> tuple[int, int]:
    boot = params.get("bootstrap", {})
    resamples, seed = boot.get("resamples", 2000), boot.get("seed", 0)
    if not isinstance(resamples, int) or isinstance(resamples, bool) or not 100 <= resamples <= 100_000:
        raise ConfigError(f"{path}: bootstrap.resamples: {resamples!r} must be an integer in [100, 100000]")
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ConfigError(f"{path}: bootstrap.seed: {seed!r} must be an integer >= 0")
    return resamples, seed
