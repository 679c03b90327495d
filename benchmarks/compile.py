"""numba's cost per agent family, printed: the compile from a cold cache (what a fresh clone pays once,
in ``make test``'s warm-up and in the first chain of each family of a cold ``make repro``), the load
from a warm cache (what every stage process and test subprocess that runs an agent pays), and the
overloads (signatures) compiled (issue 21).

Each figure is the CPU seconds (``time.process_time``) of one fresh process of this python with this
tree first on ``sys.path``, with ``NUMBA_CACHE_DIR`` a new empty folder (cold), then the same folder
again in a second fresh process (load). A family's warm-up is what :func:`latent.run.simulate.warm_up`
does: a 1-step run of its first agent (registry order), compiling or loading the loop's ``advance``
and ``finish`` for the family's ``Params`` type. ``tasks`` is what a phased task compiles besides
(:mod:`latent.tasks`: the offline replays ``tabular.plan`` and ``successor_replay``, the greedy walk
``greedy_moves``). "of which LLVM" is the CPU inside llvmlite's calls (optimisation and machine code);
the rest is numba's own Python work (bytecode analysis, inlining, type inference, lowering).
Then, in one process on the warm cache, every built-in agent with every model variant: the overloads
of each compiled entry point (a family's model variants and agents are run-time flags of its one
``Params`` type, so one overload per family is what to expect).

    python benchmarks/compile.py [--rounds R] [--families tabular,prioritized,successor,mbv,tasks] [--table-only]

Before/after: ``--tree DIR`` measures another source tree (a ``git archive`` copy of main) with this
script; run the two one after the other in the same call.

:func:`warm_every_family` is the warm-up ``benchmarks/repro.py`` runs before its cold pipeline.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FAMILIES = ("tabular", "prioritized", "successor", "mbv", "tasks")

# One family's compile (or load) in this process, timed: prints one JSON line.
PROBE = r"""
import json, sys, time
t0 = time.process_time()
import llvmlite.binding.ffi as ffi
llvm = [0.0]
_call = ffi._lib_fn_wrapper.__call__
def _timed(self, *a, **k):
    t = time.process_time()
    try:
        return _call(self, *a, **k)
    finally:
        llvm[0] += time.process_time() - t
ffi._lib_fn_wrapper.__call__ = _timed
import numpy as np
from latent.agents.registry import FAMILY
from latent.run import loop
from latent.run.simulate import RunConfig, warm_up
t1 = time.process_time()
family = sys.argv[1]
entries = [loop.advance, loop.finish]
if family == "tasks":
    from latent.agents import successor, tabular
    from latent.agents.params import AgentParams
    from latent.tasks.replay import successor_replay
    from latent.tasks.walk import greedy_moves
    rng = np.random.default_rng(0)
    q = np.zeros((4, 4))
    for module, agent, routine in ((tabular, "dyna-q", tabular.plan), (successor, "sr-dyna", successor_replay)):
        params = module.compiled_params(agent, AgentParams())
        routine(params, module.allocate(4, params), q, 0, rng, 0)
    greedy_moves(q, np.zeros((4, 4), dtype=np.int32), 0, 1)
    entries = [tabular.plan, successor_replay, greedy_moves]
else:
    warm_up(RunConfig(maze="blocking", agent=next(a for a, f in FAMILY.items() if f == family), steps=1))
t2 = time.process_time()
print(json.dumps({"import": t1 - t0, "warm": t2 - t1, "llvm": llvm[0],
                  "overloads": {e.py_func.__name__: len(e.overloads) for e in entries}}))
"""

# Every built-in agent, each model variant it takes, on a warm cache: the overloads of each entry point.
SIGNATURES = r"""
import json
from latent.agents.params import AgentParams
from latent.agents.registry import FAMILY
from latent.run import loop
from latent.run.simulate import RunConfig, simulate
runs = 0
for agent in FAMILY:
    variants = [{}]
    if agent in ("dyna-q", "dyna-q+", "prioritized-sweeping"):
        variants += [{"model": "sample"}, {"model": "expected"}]
    if agent in ("dyna-q", "dyna-q+"):
        variants.append({"planning_sample": "states"})
    for v in variants:
        simulate(RunConfig(maze="blocking", agent=agent, params=AgentParams(**v), steps=200, switch_step=100,
                           slip=0.1 if v else 0.0, runs=1))
        runs += 1
print(json.dumps({"runs": runs, "advance": [s[2].instance_class.__module__.split(".")[-1]
                  for s in loop.advance.signatures], "finish": len(loop.finish.signatures)}))
"""


def probe(family: str, cache: Path, tree: Path = ROOT) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(tree)}
    out = subprocess.run(
        [sys.executable, "-c", PROBE, family], cwd=tree, env=env, capture_output=True, text=True, check=True
    ).stdout
    return json.loads(out.splitlines()[-1])


def warm_every_family(env: dict, cwd: Path, processes: int = 2) -> list[float]:
    """Compile (or load) every family's kernel and the phased tasks' routines into the numba cache
    that ``env`` and ``cwd`` select, in ``processes`` processes at once (families dealt round-robin);
    returns each process's CPU seconds (``RUSAGE_CHILDREN`` is not per process: each times itself)."""
    groups = [FAMILIES[i::processes] for i in range(processes)]
    runner = (
        "import resource, subprocess, sys\n"
        "cpu = 0.0\n"
        "for f in sys.argv[2:]:\n"
        "    before = resource.getrusage(resource.RUSAGE_CHILDREN)\n"
        "    subprocess.run([sys.executable, '-c', sys.argv[1], f], check=True, stdout=subprocess.DEVNULL)\n"
        "    after = resource.getrusage(resource.RUSAGE_CHILDREN)\n"
        "    cpu += after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime\n"
        "print(cpu)\n"
    )
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", runner, PROBE, *group], cwd=cwd, env=env, stdout=subprocess.PIPE, text=True
        )
        for group in groups
        if group
    ]
    cpus = []
    for proc in procs:
        out, _ = proc.communicate()
        if proc.returncode != 0:
            sys.exit("warming numba's cache failed")
        cpus.append(float(out.strip().splitlines()[-1]))
    return cpus


def load() -> str:
    return "load average " + " ".join(f"{x:.1f}" for x in os.getloadavg())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=1)
    parser.add_argument("--tree", type=Path, default=ROOT, help="the source tree to measure (default: this one)")
    parser.add_argument("--families", default=",".join(FAMILIES))
    parser.add_argument("--table-only", action="store_true", help="only the per-family table")
    args = parser.parse_args()
    families = [f for f in args.families.split(",") if f]
    print(f"numba per family in {args.tree}, CPU seconds of a fresh process, {args.rounds} round(s) ({load()})")
    print(f"{'family':12s} {'compile':>8s} {'of which LLVM':>14s} {'load':>6s} {'import':>7s}  overloads")
    totals = [0.0, 0.0]
    for r in range(args.rounds):
        for family in families:
            with tempfile.TemporaryDirectory() as tmp:
                cache = Path(tmp) / "numba"
                cold = probe(family, cache, args.tree)
                warm = probe(family, cache, args.tree)
            totals[0] += cold["warm"] / args.rounds
            totals[1] += warm["warm"] / args.rounds
            over = ", ".join(f"{k} {v}" for k, v in cold["overloads"].items())
            print(
                f"{family:12s} {cold['warm']:8.2f} {cold['llvm']:14.2f} {warm['warm']:6.2f} {warm['import']:7.2f}  {over}"
                + (f"  (round {r + 1})" if args.rounds > 1 else "")
            )
    print(f"{'sum':12s} {totals[0]:8.2f} {'':14s} {totals[1]:6.2f}  (compile: once per fresh clone; load: per process)")
    if args.table_only:
        return
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(tmp) / "numba"), "PYTHONPATH": str(args.tree)}
        t0 = time.perf_counter()
        cpus = warm_every_family(env, args.tree)
        wall = time.perf_counter() - t0
        print(
            f"every family warmed in {len(cpus)} processes at once: {wall:.1f} s wall, "
            f"{' + '.join(f'{c:.1f}' for c in cpus)} s CPU ({load()})"
        )
        out = subprocess.run(
            [sys.executable, "-c", SIGNATURES], cwd=args.tree, env=env, capture_output=True, text=True, check=True
        ).stdout
        sigs = json.loads(out.splitlines()[-1])
        print(
            f"every built-in agent and model variant ({sigs['runs']} configurations) in one process: "
            f"advance has {len(sigs['advance'])} overloads ({', '.join(sigs['advance'])}), finish {sigs['finish']}"
        )


if __name__ == "__main__":
    main()
