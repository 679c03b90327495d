"""Dyna-Q's rate on a large maze against its rate on the small one, two source trees interleaved.

Q-updates per CPU second of one thread for Dyna-Q (and, with ``--agents``, any other compiled agent
and ``--models``) on ``dyna-maze@1`` and ``dyna-maze@F`` (default 40) with Example 8.4's parameters
(alpha 0.5, gamma 0.95, epsilon 0.1, n = 5; Dyna-Q+ kappa 1e-3), ``--runs`` runs of ``--steps``
steps each, the best run counted. Each (tree, round) is its own process, and the trees alternate
round by round, so two trees (``--tree``, default this checkout, and e.g. a ``git archive main``
copy) are compared on the same machine under the same load (issue 21: Dyna-Q at dyna-maze@40 at
least 0.6 x its rate at f = 1). Prints one line per (round, tree, agent, model) and the load average.

    python benchmarks/large_maze.py [--tree DIR ...] [--rounds R] [--factor F] [--steps N] [--runs R]
                                    [--agents dyna-q,dyna-q+] [--models last,sample,expected]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def measure(factors: list[int], agents: list[str], models: list[str], steps: int, runs: int) -> list[dict]:
    """Updates per CPU second of this thread (best of ``runs`` seeds) for each factor, agent and model."""
    from latent.agents.params import AgentParams
    from latent.run.simulate import RunConfig, simulate

    out = []
    for agent in agents:
        for model in models:
            values = {"alpha": 0.5, "gamma": 0.95, "epsilon": 0.1, "planning_steps": 5, "model": model}
            if agent == "dyna-q+":
                values["kappa"] = 1e-3
            params = AgentParams.from_mapping(agent, values)
            for factor in factors:
                config = RunConfig(maze=f"dyna-maze@{factor}", agent=agent, params=params, steps=steps, runs=1, seed=0)
                simulate(RunConfig(**{**config.__dict__, "steps": 1000}), workers=1)  # compile / load
                best = 0.0
                for seed in range(runs):
                    t0 = time.thread_time()
                    result = simulate(RunConfig(**{**config.__dict__, "seed": seed}), workers=1)
                    cpu = time.thread_time() - t0
                    best = max(best, int(result.updates.sum()) / cpu)
                out.append({"agent": agent, "model": model, "factor": factor, "updates_per_s": best})
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", default=None, help="source tree to measure (repeatable)")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--factor", type=int, default=40)
    parser.add_argument("--steps", type=int, default=400_000)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--agents", default="dyna-q")
    parser.add_argument("--models", default="last")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    agents, models = args.agents.split(","), args.models.split(",")
    if args.child:
        print(json.dumps(measure([1, args.factor], agents, models, args.steps, args.runs)))
        return
    trees = [str(Path(t).resolve()) for t in (args.tree or [str(HERE.parent)])]
    ratios: dict[tuple, list[float]] = {}
    for rnd in range(args.rounds):
        for tree in trees:
            env = {**os.environ, "PYTHONPATH": tree}
            proc = subprocess.run(
                [sys.executable, str(Path(__file__).resolve()), "--child", "--factor", str(args.factor),
                 "--steps", str(args.steps), "--runs", str(args.runs), "--agents", args.agents, "--models", args.models],
                capture_output=True, text=True, cwd=tree, env=env, check=True,
            )  # fmt: skip
            rows = json.loads(proc.stdout.strip().splitlines()[-1])
            by = {(r["agent"], r["model"], r["factor"]): r["updates_per_s"] for r in rows}
            for agent in agents:
                for model in models:
                    small, large = by[(agent, model, 1)], by[(agent, model, args.factor)]
                    ratios.setdefault((tree, agent, model), []).append(large / small)
                    print(
                        f"round {rnd + 1} {tree} {agent} {model}: f=1 {small / 1e6:6.1f} M/s, "
                        f"f={args.factor} {large / 1e6:6.1f} M/s, ratio {large / small:.3f}; "
                        f"load {os.getloadavg()[0]:.1f}",
                        flush=True,
                    )
    for (tree, agent, model), rs in ratios.items():
        print(
            f"{tree} {agent} {model}: ratio f={args.factor}/f=1 over {len(rs)} rounds: "
            + ", ".join(f"{r:.3f}" for r in rs)
        )


if __name__ == "__main__":
    main()
