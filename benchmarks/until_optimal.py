"""Where the CPU of an updates-until-optimal experiment goes (issue 21; S&B Example 8.4's protocol,
``pipeline/kinds/updates_until_optimal.py``), per curve, on one thread:

- ``cpu``: CPU seconds of ``simulate(config, workers=1)`` (compiled kernel already loaded);
- ``steps``, ``checks``: real steps and greedy checks of all its runs (the check runs once per
  episode end, :func:`latent.run.loop.greedy_reaches`: a walk of at most ``limit`` moves);
- ``check``: the checks' CPU, estimated as ``checks`` x the time of one walk of the full ``limit``
  (on an all-zero Q, which never reaches the goal: the longest a check can take), and its share;
- ``bfs``: the BFS that sets ``limit``, both phases (best of 5): what every run paid when the world
  did not keep it (``World.shortest_path_length`` now computes it once per world and phase);
- ``steps kept``: one run (run 0) timed with the per-step arrays kept and without (what
  ``totals_only`` now does, ``run_compiled(keep_steps=False)``), the better of ``--rounds``
  interleaved timings each; the difference is what writing and copying them cost.

    python benchmarks/until_optimal.py [EXPERIMENT ...] [--rounds 3]

Default: every experiment of that kind in params.yaml. Prints the load average before and after.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path[:] = [str(HERE.parent)] + [
    p for p in sys.path if Path(p or ".").resolve() != HERE
]  # benchmarks/pipeline.py is not the package


def cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def main() -> None:
    from latent.common.jit import njit
    from latent.run.compiled import run_compiled
    from latent.run.loop import greedy_reaches
    from latent.run.simulate import simulate, warm_up, world_for
    from latent.world.grid import bfs_distances
    from pipeline.experiments import load_experiments, load_params

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("experiments", nargs="*")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    exps = load_experiments(load_params())
    names = args.experiments or [n for n, e in exps.items() if e.kind == "updates-until-optimal"]

    @njit(nogil=True)
    def walks(q, table, start, goal, limit, n):
        hits = 0
        for _ in range(n):
            hits += greedy_reaches(q, table, start, goal, limit)
        return hits

    print(f"load {os.getloadavg()[0]:.1f}", flush=True)
    totals = {"cpu": 0.0, "check": 0.0, "bfs": 0.0, "kept": 0.0}
    for name in names:
        for curve in exps[name].curves:
            cfg = curve.config
            world = world_for(cfg)
            warm_up(cfg)
            c0 = cpu()
            res = simulate(cfg, workers=1)
            seconds = cpu() - c0
            limit = int(cfg.optimal_limits(world)[0])
            table, goal = world.next_state[0], int(world.maze.goal)
            zero = np.zeros((world.maze.n_states, 4))
            walks(zero, table, world.start, goal, limit, 1)
            n = 20000
            t0 = time.process_time()  # CPU, not wall: on a loaded machine wall counts the waits
            walks(zero, table, world.start, goal, limit, n)
            per_check = (time.process_time() - t0) / n
            times = []
            for _ in range(5):  # the best of 5: the machine is shared
                t0 = time.process_time()
                for phase in (0, 1):
                    bfs_distances(world.next_state[phase], world.start)
                times.append(time.process_time() - t0)
            bfs = min(times)
            checks = int(res.n_episodes.sum())
            kept, bare = [], []
            for _ in range(args.rounds):
                for keep, into in ((True, kept), (False, bare)):
                    c0 = cpu()
                    run_compiled(cfg, world, 0, keep_steps=keep)
                    into.append(cpu() - c0)
            extra_kept = (min(kept) - min(bare)) / min(bare)  # relative to the run as simulate now does it
            totals["cpu"] += seconds
            totals["check"] += checks * per_check
            totals["bfs"] += cfg.runs * bfs
            totals["kept"] += extra_kept * seconds
            print(
                f"{name} | {curve.label:42s} runs {cfg.runs:3d} cpu {seconds:6.2f} s, steps {int(res.lengths.sum()):>10,} "
                f"({seconds / res.lengths.sum() * 1e9:5.1f} ns each), checks {checks:>6,} x {per_check * 1e6:5.1f} us "
                f"= {checks * per_check / seconds:6.2%}, bfs {bfs * 1e3:5.2f} ms a run "
                f"(x runs = +{cfg.runs * bfs / seconds:6.2%}), run 0 with steps kept {min(kept):.3f} s, "
                f"without {min(bare):.3f} s (kept: {extra_kept:+.1%})",
                flush=True,
            )
    t = totals["cpu"]
    print(
        f"all: cpu {t:.2f} s; checks {totals['check']:.3f} s ({totals['check'] / t:.2%}); bfs once per run "
        f"{totals['bfs']:.2f} s (+{totals['bfs'] / t:.1%}); steps kept ~{totals['kept']:.2f} s (+{totals['kept'] / t:.1%}); "
        f"load {os.getloadavg()[0]:.1f}"
    )


if __name__ == "__main__":
    main()
