"""Q-updates per second for each agent on the blocking maze, k = 0, 10, 50, on 1 core and all cores;
a size sweep: Dyna-Q (k = 10) on the Dyna maze at resolution f (``dyna-maze@f``) on 1 core; then
Python agents (latent.agents.python) through latent.world.env.MazeEnv, on one core.

One real update and each planning update count one. Compilation is excluded (a warm-up run first).
Targets: at least 30 million updates/s per core for the kernel's Dyna-Q with k = 10 (issue "latent
core"); the rate at f = 40 within 30% of f = 1 (issue 10; ``benchmarks/scaling.py`` has every agent
and the memory at every size); at least 40 thousand updates/s for the plain-Python Dyna-Q of
examples/agents at k = 10 (issue 11: the best-known pure-Python reproduction's rate).

The model rows (issue 9) run Dyna-Q and prioritized sweeping with each model in the slippery
blocking maze (slip 0.2, so pairs have several outcomes), per CPU second of the thread: ``sample``
must reach at least 60% of ``last``'s updates/s at k = 10; ``expected`` counts one update per
planning step, and its cost per update (ns) is printed against ``last``'s.

    python benchmarks/throughput.py [--runs R] [--steps N] [--sizes 1,4,16,40] [--python-steps N] [--python-only]
                                    [--models-only] [--sr-only] [--queue-only]

The queue rows (issue 21) give prioritized sweeping's CPU nanoseconds per Q-update, with each tie
rule, against Dyna-Q's with the same model, at paper-blocking's settings where its queue is busy.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from latent.agents.params import AgentParams, parse_agent
from latent.run.simulate import RunConfig, default_workers, simulate

ROOT = Path(__file__).resolve().parents[1]  # examples/ lives here


def _params(agent: str, **values) -> AgentParams:
    """The agent's parameters from ``values``, keeping only those ``agent`` reads (kappa for Dyna-Q+,
    theta and queue_ties for prioritized sweeping, planning_steps for the model-based agents)."""
    reads = {
        "planning_steps": agent != "q-learning",
        "kappa": agent == "dyna-q+",
        "theta": agent == "prioritized-sweeping",
        "queue_ties": agent == "prioritized-sweeping",
        "model": agent != "q-learning",
    }
    return AgentParams.from_mapping(agent, {k: v for k, v in values.items() if reads.get(k, True)})


def measure(agent: str, k: int, workers: int, runs: int, steps: int, maze: str = "blocking") -> tuple[float, float]:
    """(Q-updates per second, real steps per second) over all runs, wall clock."""
    params = _params(agent, alpha=1.0, gamma=0.95, epsilon=0.1, planning_steps=k, kappa=1e-4, theta=1e-4)
    config = RunConfig(
        maze=maze,
        agent=agent,
        params=params,
        steps=steps,
        switch_step=steps // 3 if maze == "blocking" else None,
        runs=runs,
        seed=0,
    )
    simulate(
        RunConfig(**{**config.__dict__, "runs": 1, "steps": 100, "switch_step": 50 if config.switch_step else None}),
        workers=1,
    )  # warm
    t0 = time.perf_counter()
    result = simulate(config, workers=workers)
    wall = time.perf_counter() - t0
    return int(result.updates.sum()) / wall, runs * steps / wall


def measure_python(agent: str, values: dict, runs: int, steps: int) -> tuple[float, float]:
    """(updates per second, steps per second) of a Python agent on the blocking maze, wall clock."""
    name, params = parse_agent(agent, values)
    config = RunConfig(
        maze="blocking", agent=name, params=params, steps=steps, switch_step=steps // 3, runs=runs, seed=0
    )
    t0 = time.perf_counter()
    result = simulate(config)
    wall = time.perf_counter() - t0
    return int(result.updates.sum()) / wall, runs * steps / wall


def env_only(steps: int) -> float:
    """Steps per second of MazeEnv alone, actions from a precomputed random array."""
    import numpy as np

    from latent.world.env import MazeEnv

    env = MazeEnv("blocking", switch_step=steps // 3)
    env.reset(seed=0)
    actions = np.random.default_rng(0).integers(0, 4, steps).tolist()
    step, reset = env.step, env.reset
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = step(a)
        if terminated or truncated:
            reset()
    return steps / (time.perf_counter() - t0)


def python_section(runs: int, steps: int) -> None:
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    print()
    print(f"Python agents through latent.world.env.MazeEnv, blocking maze, {runs} runs x {steps} steps, one core")
    print(f"{'agent':36s} {'k':>3s} {'updates/s':>10s} {'steps/s':>10s}")
    print(f"{'MazeEnv alone (random actions)':36s} {'':3s} {'':10s} {env_only(steps * runs):10,.0f}")
    base = {"alpha": 1.0, "gamma": 0.95, "epsilon": 0.1}
    for label, agent, values, k in (
        ("examples.agents.dyna_q:DynaQ", "examples.agents.dyna_q:DynaQ", {**base, "planning_steps": 0}, 0),
        ("examples.agents.dyna_q:DynaQ", "examples.agents.dyna_q:DynaQ", {**base, "planning_steps": 10}, 10),
        ("examples.agents.dyna_q:DynaQ", "examples.agents.dyna_q:DynaQ", {**base, "planning_steps": 50}, 50),
        ("examples.agents.sr:SRAgent", "examples.agents.sr:SRAgent", {}, 0),
    ):
        updates, steps_s = measure_python(agent, values, runs, steps)
        print(f"{label:36s} {k:3d} {updates:10,.0f} {steps_s:10,.0f}")
    print("target: examples.agents.dyna_q:DynaQ at k = 10 >= 40,000 updates/s (SR: one TD update of M and w a step)")


def cpu_rate(maze: str, runs: int, steps: int) -> float:
    """Dyna-Q (k = 10) Q-updates per CPU second of this thread (workers=1 runs in it)."""
    params = AgentParams(alpha=1.0, gamma=0.95, epsilon=0.1, planning_steps=10)
    config = RunConfig(maze=maze, agent="dyna-q", params=params, steps=steps, runs=runs, seed=0)
    simulate(RunConfig(**{**config.__dict__, "runs": 1, "steps": 100}), workers=1)  # warm
    t0 = time.thread_time()
    result = simulate(config, workers=1)
    return int(result.updates.sum()) / (time.thread_time() - t0)


def model_rate(agent: str, k: int, model: str, runs: int, steps: int, slip: float) -> float:
    """Q-updates per CPU second of this thread for ``agent`` with ``model`` on the slippery blocking maze."""
    params = _params(agent, alpha=1.0, gamma=0.95, epsilon=0.1, planning_steps=k, theta=1e-4, model=model)
    config = RunConfig(
        maze="blocking", agent=agent, params=params, steps=steps, switch_step=steps // 3, slip=slip, runs=runs, seed=0
    )
    simulate(RunConfig(**{**config.__dict__, "runs": 1, "steps": 100, "switch_step": 50}), workers=1)  # warm
    t0 = time.thread_time()
    result = simulate(config, workers=1)
    return int(result.updates.sum()) / (time.thread_time() - t0)


def busy_rate(agent: str, model: str, slip: float, ties: str | None, runs: int, steps: int) -> tuple[float, float]:
    """(ns per Q-update, Q-updates per real step) per CPU second of this thread, at paper-blocking's
    settings (alpha 0.5, gamma 0.9, k = n = 10, switch at a third), the best of three calls."""
    values = {"alpha": 0.5, "gamma": 0.9, "epsilon": 0.1, "planning_steps": 10, "theta": 1e-4, "model": model}
    if ties:
        values["queue_ties"] = ties
    config = RunConfig(
        maze="blocking",
        agent=agent,
        params=_params(agent, **values),
        steps=steps,
        switch_step=steps // 3,
        slip=slip,
        runs=runs,
        seed=0,
    )
    simulate(RunConfig(**{**config.__dict__, "runs": 1, "steps": 100, "switch_step": 50}), workers=1)  # warm
    best = float("inf")
    for _ in range(3):
        t0 = time.thread_time()
        result = simulate(config, workers=1)
        best = min(best, time.thread_time() - t0)
    updates = int(result.updates.sum())
    return 1e9 * best / updates, updates / (runs * steps)


def queue(runs: int, steps: int) -> None:
    """Prioritized sweeping's cost per update against Dyna-Q's with the same model (issue 21), where
    its queue is busy: paper-blocking's settings (alpha 0.5), 1 core. At alpha 1 over long runs (the
    rows above) a deterministic model converges and the queue is empty on most steps (a few hundredths
    of an update per real step), so updates/s there measures the real steps, not the queue."""
    print(f"\nqueue (issue 21): blocking maze, alpha 0.5, gamma 0.9, k = n = 10, {runs} runs x {steps} steps, 1 core,")
    print("per CPU second, best of 3; slip 0.2 for the count models")
    print("command: python benchmarks/throughput.py --queue-only")
    print(f"{'agent':22s} {'model':9s} {'ties':7s} {'ns/update':>10s} {'updates/step':>13s} {'vs dyna-q':>10s}")
    ratios = {}
    for model, slip in (("last", 0.0), ("sample", 0.2), ("expected", 0.2)):
        base, per_step = busy_rate("dyna-q", model, slip, None, runs, steps)
        print(f"{'dyna-q':22s} {model:9s} {'':7s} {base:10.1f} {per_step:13.2f} {1.0:10.2f}")
        for ties in ("random", "fifo", "index"):
            ns, per_step = busy_rate("prioritized-sweeping", model, slip, ties, runs, steps)
            ratios[model, ties] = ns / base
            print(f"{'prioritized-sweeping':22s} {model:9s} {ties:7s} {ns:10.1f} {per_step:13.2f} {ns / base:10.2f}")
    print("prioritized sweeping's ns/update over dyna-q's with the same model (target, issue 21: at most 3):")
    for model in ("last", "sample", "expected"):
        print(
            f"  {model:9s} " + "  ".join(f"{ties} {ratios[model, ties]:.2f}x" for ties in ("random", "fifo", "index"))
        )


def models(runs: int, steps: int, slip: float = 0.2) -> None:
    """The models at slip 0.2, 1 core: updates/s, the ratio to last, ns per update."""
    print(f"\nmodels (issue 9), blocking maze at slip {slip}, {runs} runs x {steps} steps, 1 core, per CPU second")
    print(f"{'agent':22s} {'model':9s} {'k':>3s} {'M upd/s':>8s} {'vs last':>8s} {'ns/update':>10s}")
    for agent in ("dyna-q", "prioritized-sweeping"):
        for k in (10, 50):
            base = None
            for model in ("last", "sample", "expected"):
                rate = model_rate(agent, k, model, runs, steps, slip)
                base = base or rate
                print(f"{agent:22s} {model:9s} {k:3d} {rate / 1e6:8.1f} {rate / base:8.0%} {1e9 / rate:10.1f}")
    print("target: dyna-q sample at k = 10 >= 60% of last")


SR_AGENTS_BENCH = (  # issue 23's agents and settings
    ("sr-td", {"alpha": 0.5}),
    ("sr-dyna", {"alpha": 0.5, "planning_steps": 10}),
    ("sr-mb", {}),
    ("mbv", {}),
)


def sr_rate(agent: str, values: dict, runs: int, steps: int) -> tuple[float, float]:
    """(updates per second, real steps per second) of a compiled SR/MBV agent on the blocking maze,
    one core, per CPU second of this thread (compilation excluded: a warm-up run first)."""
    name, params = parse_agent(agent, {"gamma": 0.95, "epsilon": 0.1, **values})
    config = RunConfig(
        maze="blocking", agent=name, params=params, steps=steps, switch_step=steps // 3, runs=runs, seed=0
    )
    simulate(RunConfig(**{**config.__dict__, "runs": 1, "steps": 100, "switch_step": 50}), workers=1)  # warm
    t0 = time.thread_time()
    result = simulate(config, workers=1)
    cpu = time.thread_time() - t0
    return int(result.updates.sum()) / cpu, runs * steps / cpu


def sr_section(runs: int, steps: int, python_steps: int) -> None:
    """Issue 23: SR-TD at least 100x and SR-Dyna (k = 10) at least 10x the Python SR agent's steps/s,
    measured in this one call (the Python agent per CPU second of this thread too)."""
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    name, params = parse_agent("examples.agents.sr:SRAgent", {})
    config = RunConfig(
        maze="blocking", agent=name, params=params, steps=python_steps, switch_step=python_steps // 3, runs=2, seed=0
    )
    t0 = time.thread_time()
    simulate(config, workers=1)
    python_steps_s = 2 * python_steps / (time.thread_time() - t0)
    print(f"\nSR agents (issue 23), blocking maze, {runs} runs x {steps} steps, 1 core, per CPU second of the thread")
    print("updates: SR row updates (real + replayed) for the SR agents, backups for mbv")
    print(f"{'agent':28s} {'updates/s':>12s} {'steps/s':>12s} {'x Python SR':>12s}")
    print(f"{'examples.agents.sr:SRAgent':28s} {'':12s} {python_steps_s:12,.0f} {1.0:12.1f}")
    for agent, values in SR_AGENTS_BENCH:
        updates, steps_s = sr_rate(agent, values, runs, steps)
        label = agent + "".join(f" {k}={v}" for k, v in values.items() if k != "alpha")
        print(f"{label:28s} {updates:12,.0f} {steps_s:12,.0f} {steps_s / python_steps_s:12.1f}")
    print("targets: sr-td >= 100x and sr-dyna planning_steps=10 >= 10x the Python SR agent's steps/s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=8)
    parser.add_argument("--steps", type=int, default=200_000)
    parser.add_argument("--python-steps", type=int, default=20_000, help="steps per run for the Python agents (2 runs)")
    parser.add_argument("--python-only", action="store_true", help="only the Python agents")
    parser.add_argument("--sizes", default="1,4,16,40", help="resolution factors of the size sweep ('' for none)")
    parser.add_argument("--models-only", action="store_true", help="only the model rows (issue 9)")
    parser.add_argument("--sr-only", action="store_true", help="only the SR and MBV agents (issue 23)")
    parser.add_argument("--queue-only", action="store_true", help="only prioritized sweeping's queue rows (issue 21)")
    args = parser.parse_args()
    if args.sr_only:
        sr_section(args.runs, args.steps, args.python_steps)
        return
    if args.queue_only:
        queue(100, 3000)
        return
    if args.python_only:
        python_section(2, args.python_steps)
        return
    if args.models_only:
        models(args.runs, args.steps)
        return
    cores = default_workers()
    print(f"blocking maze, {args.runs} runs x {args.steps} steps, switch at {args.steps // 3}; {cores} cores")
    print("Q-updates per second (millions); prioritized sweeping updates only what its queue holds, so its")
    print("real steps per second are shown too")
    print(f"{'agent':22s} {'k':>3s} {'1 core':>8s} {f'{cores} cores':>8s} {'per core':>9s} {'steps/s 1 core':>15s}")
    for agent in ("q-learning", "dyna-q", "dyna-q+", "prioritized-sweeping"):
        for k in (0,) if agent == "q-learning" else (0, 10, 50):
            if agent == "prioritized-sweeping" and k == 0:
                continue
            one, steps_one = measure(agent, k, 1, args.runs, args.steps)
            many, _ = measure(agent, k, cores, args.runs, args.steps)
            print(
                f"{agent:22s} {k:3d} {one / 1e6:8.1f} {many / 1e6:8.1f} {many / cores / 1e6:9.1f} {steps_one / 1e6:13.1f} M"
            )
    if args.sizes:
        from latent.run.simulate import world_of

        print(
            f"\nsize sweep: dyna-q k = 10 on dyna-maze@f, {args.runs} runs x {args.steps} steps, 1 core, per CPU "
            "second of the thread (other load on the machine does not count)"
        )
        print(f"{'f':>3s} {'cells':>8s} {'M updates/s':>12s} {'vs f=1':>7s}")
        base = None
        for factor in (int(f) for f in args.sizes.split(",")):
            maze = f"dyna-maze@{factor}"
            rate = cpu_rate(maze, args.runs, args.steps)
            base = base or rate
            print(f"{factor:3d} {world_of(maze).maze.n_states:8,d} {rate / 1e6:12.1f} {rate / base:7.2f}")
    models(args.runs, args.steps)
    sr_section(args.runs, args.steps, args.python_steps)
    queue(100, 3000)
    python_section(2, args.python_steps)


if __name__ == "__main__":
    main()
