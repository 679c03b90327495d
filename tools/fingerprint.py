"""A SHA-256 fingerprint of what the agents and environments do, to compare two trees bit for bit.

For a refactor that must not change any result: run it on both trees and compare the lines.

    python tools/fingerprint.py [--verbose]

It prints one line per group and a final ``all`` line. The groups:

- ``kernel``: every built-in agent (:data:`latent.agents.registry.AGENTS`; the model-based ones with
  each model, Dyna-Q with both planning draws, prioritized sweeping with each tie rule) on the
  blocking maze (switch at 1000, slip 0 and 0.2) and on Momennejad et al.'s reward-revaluation graph
  (switch at 80), three seeds each: the trajectory (states, actions, rewards, next states, episode
  indices), ``q_final``, ``updates`` and the model's arrays of :func:`latent.run.simulate.simulate_one`;
- ``python``: examples/agents' plain-Python Dyna-Q and SR agent through the Python runner (and so
  through :class:`latent.world.env.MazeEnv` / :class:`latent.world.graph_env.GraphEnv`);
- ``env``: every registered Gymnasium id under every observation option it takes, 600 steps of
  seeded random actions with resets: observations, rewards, flags, ``info`` and ``render()``; and a
  stochastic graph's GraphEnv (several outcomes per action).

``--verbose`` prints one line per run as well (to find which run differs).
"""

from __future__ import annotations

import argparse
import hashlib
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

SEEDS = (0, 1, 2)
KERNEL_BASE = {"alpha": 0.5, "gamma": 0.95, "epsilon": 0.1}


def _kernel_agents():
    """(label, agent, parameter values) of every built-in agent in the variants its options give."""
    k = {"planning_steps": 10}
    yield "q-learning", "q-learning", dict(KERNEL_BASE)
    for model in ("last", "sample", "expected"):
        for sample in ("pairs", "states"):
            yield f"dyna-q/{model}/{sample}", "dyna-q", {**KERNEL_BASE, **k, "model": model, "planning_sample": sample}
        yield f"dyna-q+/{model}", "dyna-q+", {**KERNEL_BASE, **k, "model": model, "kappa": 1e-3}
        for ties in ("random", "fifo", "index"):
            values = {**KERNEL_BASE, **k, "model": model, "theta": 1e-4, "queue_ties": ties}
            yield f"prioritized-sweeping/{model}/{ties}", "prioritized-sweeping", values
    sr = {"alpha": 0.5, "alpha_w": 0.5, "gamma": 0.9, "epsilon": 0.1}
    yield "sr-td", "sr-td", dict(sr)
    yield "sr-dyna", "sr-dyna", {**sr, **k}
    yield "sr-mb", "sr-mb", {"alpha_w": 0.5, "gamma": 0.9, "epsilon": 0.1}
    yield "mbv", "mbv", {"gamma": 0.95, "epsilon": 0.1}
    yield "mbv/tolerance", "mbv", {"gamma": 0.95, "epsilon": 0.1, "sweep_tolerance": 1e-6, "max_sweeps": 5}


WORLDS = (  # (label, maze, protocol)
    ("blocking", "blocking", {"steps": 3000, "switch_step": 1000}),
    ("blocking-slip", "blocking", {"steps": 3000, "switch_step": 1000, "slip": 0.2}),
    ("momennejad-reward", "momennejad-reward", {"steps": 400, "switch_step": 80}),
)


def _digest(h, *arrays) -> None:
    for a in arrays:
        if a is None:
            h.update(b"none")
        else:
            a = np.ascontiguousarray(a)
            h.update(str(a.dtype).encode() + str(a.shape).encode() + a.tobytes())


def _run_digest(result) -> str:
    h = hashlib.sha256()
    _digest(h, result.states, result.actions, result.rewards, result.next_states, result.episodes, result.q_final)
    _digest(h, result.model_next, result.last_tried, result.model_outcomes, result.model_counts)
    h.update(f"{result.updates} {result.n_episodes} {result.reached_optimal}".encode())
    return h.hexdigest()


def kernel(verbose: bool):
    from latent.run.config import RunConfig
    from latent.run.simulate import simulate_one

    for world, maze, protocol in WORLDS:
        for label, agent, values in _kernel_agents():
            if maze.startswith("momennejad") and values.get("model", "last") != "last":
                continue  # one graph run of each agent family's last model is enough there
            for seed in SEEDS:
                config = RunConfig.build(maze, agent, values, {**protocol, "seed": seed})
                yield f"kernel {world} {label} seed {seed}", _run_digest(simulate_one(config))


def python_agents(verbose: bool):
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    from latent.run.config import RunConfig
    from latent.run.simulate import simulate_one

    agents = (
        ("examples.agents.dyna_q:DynaQ", {"alpha": 0.5, "gamma": 0.95, "epsilon": 0.1, "planning_steps": 5}),
        ("examples.agents.sr:SRAgent", {}),
    )
    for world, maze, protocol in WORLDS:
        for agent, values in agents:
            for seed in SEEDS[:2]:
                short = {
                    **protocol,
                    "steps": min(protocol["steps"], 800),
                    "switch_step": min(protocol["switch_step"], 400),
                }
                config = RunConfig.build(maze, agent, values, {**short, "seed": seed})
                yield f"python {world} {agent} seed {seed}", _run_digest(simulate_one(config))


def envs(verbose: bool):
    import gymnasium

    import latent  # noqa: F401  (registers the ids)
    from latent.world.env_ids import GRAPH_REGISTERED, REGISTERED

    options = [(i, o) for i in REGISTERED for o in ("index", "onehot", "coords", "window")]
    options += [(i, o) for i in GRAPH_REGISTERED for o in ("index", "onehot")]
    for env_id, obs in options:
        for seed, extra in (
            (0, {}),
            (1, {"max_episode_steps": 25}),
            (2, {"slip": 0.3} if env_id in REGISTERED else {}),
        ):
            env = gymnasium.make(env_id, obs=obs, render_mode="ansi", disable_env_checker=True, **extra).unwrapped
            h = hashlib.sha256()
            actions = np.random.default_rng(seed).integers(0, 4, 600)
            o, info = env.reset(seed=seed)
            h.update(repr((np.asarray(o).tolist(), sorted(info.items()), env.render())).encode())
            for t, a in enumerate(actions.tolist()):
                o, r, term, trunc, info = env.step(a)
                h.update(repr((np.asarray(o).tolist(), r, term, trunc, sorted(info.items()))).encode())
                if t % 50 == 0:
                    h.update(env.render().encode())
                if term or trunc:
                    o, info = env.reset(options={"restart": True} if t % 7 == 0 else None)
                    h.update(repr((np.asarray(o).tolist(), sorted(info.items()))).encode())
            if env_id in REGISTERED:
                rgb = gymnasium.make(env_id, obs=obs, render_mode="rgb_array", disable_env_checker=True).unwrapped
                rgb.reset(seed=seed)
                h.update(rgb.render().tobytes())
            yield f"env {env_id} obs {obs} seed {seed}", h.hexdigest()
    yield from _stochastic_graph()


STOCHASTIC_GRAPH = """state a
state b
state h reward 1 terminal
state t reward 3 terminal
edge a flip h 0.25
edge a flip t 0.5
edge a flip b 0.25
edge a walk b
edge b flip h 0.5
edge b flip a 0.5
start a
switch
reward t 2
start b a
"""


def _stochastic_graph():
    """GraphEnv's draws among several outcomes (no built-in graph has any)."""
    import tempfile

    from latent.world.graph_env import GraphEnv

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "coin.graph"
        path.write_text(STOCHASTIC_GRAPH)
        for seed in SEEDS:
            env = GraphEnv(str(path), switch_step=300, render_mode="ansi", reward_from_episode=3)
            h = hashlib.sha256()
            o, info = env.reset(seed=seed)
            for a in np.random.default_rng(seed).integers(0, 4, 600).tolist():
                o, r, term, trunc, info = env.step(a)
                h.update(repr((o, r, term, trunc, sorted(info.items()), env.render())).encode())
                if term or trunc:
                    o, info = env.reset()
            yield f"env stochastic graph seed {seed}", h.hexdigest()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--verbose", action="store_true", help="one line per run as well")
    args = parser.parse_args(argv)
    total = hashlib.sha256()
    for group in (kernel, python_agents, envs):
        h = hashlib.sha256()
        n = 0
        for name, digest in group(args.verbose):
            if args.verbose:
                print(f"{digest[:16]} {name}")
            h.update(name.encode() + b"\0" + digest.encode())
            n += 1
        print(f"{group.__name__:14s} {n:4d} runs  {h.hexdigest()}")
        total.update(h.digest())
    print(f"{'all':14s}            {total.hexdigest()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
