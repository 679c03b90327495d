"""CPU seconds of the phased tasks' simulation (``pipeline.kinds.phased.simulate``: every run of every
curve) in two trees, interleaved A, B, B, A, and a digest of every per-run array the runs return
(q_before, lengths, ends, greedy, greedy_length, updates), which must agree between the trees.

    .venv/bin/python benchmarks/phased.py BEFORE_TREE AFTER_TREE [--runs 10] [--rounds 1]
        [--experiments menezes-tolman-honzik,russek-latent,russek-detour,russek-policy]

Each measurement is a fresh process of this python with that tree first on sys.path (checked) (numba's cache warmed by a first
untimed call in the same process); its CPU time (user + sys of the process) around ``simulate``
is printed with the load average.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

CHILD = r"""
import hashlib, json, os, sys, time
sys.path.insert(0, os.getcwd())
from pipeline.experiments import load_experiments, load_params
from pipeline.kinds import phased
name, runs = sys.argv[1], int(sys.argv[2])
exp = load_experiments(load_params())[name]
exp.settings["runs"] = 1
phased.simulate(exp)  # warm: numba's cache loaded (or compiled) outside the timing
exp.settings["runs"] = runs
c0 = time.process_time()
out = phased.simulate(exp)
cpu = time.process_time() - c0
h = hashlib.sha256()
for label in sorted(out):
    r = out[label]
    h.update(label.encode() + r.updates.tobytes())
    for t in r.tests:
        for a in (t.q_before, t.lengths, t.ends, t.greedy, t.greedy_length):
            h.update(a.tobytes())
import latent
assert latent.__file__.startswith(os.getcwd()), latent.__file__
print(json.dumps({"cpu": cpu, "digest": h.hexdigest()[:16]}))
"""


def measure(tree: Path, name: str, runs: int) -> dict:
    env = dict(os.environ, DVC_NO_ANALYTICS="1")
    res = subprocess.run(
        [sys.executable, "-c", CHILD, name, str(runs)], cwd=tree, env=env, capture_output=True, text=True, check=True
    )
    return json.loads(res.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--experiments", default="menezes-tolman-honzik,russek-latent,russek-detour,russek-policy")
    a = ap.parse_args()
    same = True
    for name in a.experiments.split(","):
        cpu = {"A": [], "B": []}
        digests = set()
        for _ in range(a.rounds):
            for which in ("A", "B", "B", "A"):
                m = measure(a.before if which == "A" else a.after, name, a.runs)
                cpu[which].append(m["cpu"])
                digests.add((which, m["digest"]))
        ds = {d for _, d in digests}
        same &= len(ds) == 1
        print(
            f"{name} runs={a.runs}: before {', '.join(f'{x:.2f}' for x in cpu['A'])} s CPU; "
            f"after {', '.join(f'{x:.2f}' for x in cpu['B'])} s CPU; "
            f"digests {'identical ' + ds.pop() if len(ds) == 1 else sorted(digests)}; load {os.getloadavg()[0]:.1f}",
            flush=True,
        )
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
