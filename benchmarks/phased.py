"""CPU and wall seconds of the phased tasks' simulation (``pipeline.kinds.phased.simulate``: every run of
every curve) in two trees, interleaved A, B, B, A, and a SHA-256 of every per-run array the runs
return (q_before, lengths, ends, greedy, greedy_length, updates, every agent and replay count of the
experiment), which must agree between the trees (exit 1 otherwise).

    .venv/bin/python benchmarks/phased.py BEFORE_TREE AFTER_TREE [--runs 10] [--rounds 1]
        [--experiments menezes-tolman-honzik,russek-latent,russek-detour,russek-policy]
        [--workers-a N] [--workers-b N]

Each measurement is a fresh process of this python with that tree first on sys.path (checked) (numba's cache warmed by a first
untimed call in the same process; an empty results cache of its own, so nothing is loaded from
it); its CPU time (user + sys of the process, every thread) and wall
time around ``simulate`` are printed with the load average. ``--workers-a/-b N`` passes
``workers=N`` to ``simulate`` (the threads over runs; not passed to a tree whose ``simulate`` has no
``workers``, i.e. one that predates them); unset: every core.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

CHILD = r"""
import hashlib, inspect, json, os, sys, time
sys.path.insert(0, os.getcwd())
from pipeline.experiments import load_experiments, load_params
from pipeline.kinds import phased
name, runs, workers = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
kw = {"workers": workers} if workers and "workers" in inspect.signature(phased.simulate).parameters else {}
exp = load_experiments(load_params())[name]
exp.settings["runs"] = 1
phased.simulate(exp)  # warm: numba's cache loaded (or compiled) outside the timing
exp.settings["runs"] = runs
c0, w0 = time.process_time(), time.perf_counter()
out = phased.simulate(exp, **kw)
cpu, wall = time.process_time() - c0, time.perf_counter() - w0
h = hashlib.sha256()
for label in sorted(out):
    r = out[label]
    h.update(label.encode() + r.updates.tobytes())
    for t in r.tests:
        for a in (t.q_before, t.lengths, t.ends, t.greedy, t.greedy_length):
            h.update(a.tobytes())
import latent
assert latent.__file__.startswith(os.getcwd()), latent.__file__
print(json.dumps({"cpu": cpu, "wall": wall, "digest": h.hexdigest()}))
"""


def measure(tree: Path, name: str, runs: int, workers: int | None) -> dict:
    env = dict(os.environ, DVC_NO_ANALYTICS="1", LATENT_CACHE_DIR=tempfile.mkdtemp(prefix="latent-phased-bench-"))
    try:
        res = subprocess.run(
            [sys.executable, "-c", CHILD, name, str(runs), str(workers or 0)],
            cwd=tree,
            env=env,
            capture_output=True,
            text=True,
            check=True,
        )
    finally:
        shutil.rmtree(env["LATENT_CACHE_DIR"], ignore_errors=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--experiments", default="menezes-tolman-honzik,russek-latent,russek-detour,russek-policy")
    ap.add_argument("--workers-a", type=int, default=None)
    ap.add_argument("--workers-b", type=int, default=None)
    a = ap.parse_args()
    same = True
    for name in a.experiments.split(","):
        cpu, wall = {"A": [], "B": []}, {"A": [], "B": []}
        digests = set()
        for _ in range(a.rounds):
            for which in ("A", "B", "B", "A"):
                tree, workers = (a.before, a.workers_a) if which == "A" else (a.after, a.workers_b)
                m = measure(tree, name, a.runs, workers)
                cpu[which].append(m["cpu"])
                wall[which].append(m["wall"])
                digests.add((which, m["digest"]))
        ds = {d for _, d in digests}
        same &= len(ds) == 1
        print(
            f"{name} runs={a.runs}: before {', '.join(f'{x:.2f}' for x in cpu['A'])} s CPU "
            f"({', '.join(f'{x:.2f}' for x in wall['A'])} s wall); "
            f"after {', '.join(f'{x:.2f}' for x in cpu['B'])} s CPU "
            f"({', '.join(f'{x:.2f}' for x in wall['B'])} s wall); "
            f"digests {'identical ' + ds.pop() if len(ds) == 1 else sorted(digests)}; load {os.getloadavg()[0]:.1f}",
            flush=True,
        )
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
