"""One experiment's chain, cold, in two trees, interleaved (issue 21): ``python -m pipeline.chain
EXPERIMENT --force`` with a new, empty results cache each time, in tree A then B then B then A,
printing wall and CPU seconds (user + sys of the chain's process, its threads and the processes it
waited for, ``getrusage(RUSAGE_CHILDREN)``), the load, the chain's own per-step line, and a SHA-256
of the experiment's outputs (``results/<exp>/curves.csv``, ``metrics.json``, ``figures/<exp>.png``,
``.svg``): equal digests mean the change left the results byte-identical.

Each tree is a clone whose ``results/params/<exp>.yaml`` exists (run ``dvc repro`` or the validate
stage there once) and whose numba cache is warm (the first call in a tree with a cold one compiles:
compare the later rounds).

    python benchmarks/chain_cpu.py --a /tmp/before --b /tmp/after sweep-blocking sweep-latent
"""

from __future__ import annotations

import argparse
import hashlib
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run(tree: Path, exp: str) -> tuple[float, float, str, str]:
    cache = tempfile.mkdtemp(prefix="latent-chain-cache-")
    bin_dir = str(Path(sys.executable).parent)
    env = {
        **os.environ,
        "PYTHONPATH": str(tree),
        "LATENT_CACHE_DIR": cache,
        "PATH": bin_dir + os.pathsep + os.environ["PATH"],
    }
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline.chain", exp, "--force"], cwd=tree, env=env, capture_output=True, text=True
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        sys.exit(f"{tree}: pipeline.chain {exp} failed:\n{proc.stderr[-2000:]}")
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    files = (f"results/{exp}/curves.csv", f"results/{exp}/metrics.json", f"figures/{exp}.png", f"figures/{exp}.svg")
    digest = hashlib.sha256(b"".join((tree / f).read_bytes() for f in files if (tree / f).exists())).hexdigest()[:12]
    steps = [line for line in proc.stdout.splitlines() if " ran (" in line]
    return wall, cpu, digest, steps[-1].split(": ", 1)[1] if steps else ""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--a", type=Path, required=True, help="the tree before the change")
    parser.add_argument("--b", type=Path, required=True, help="the tree after it")
    parser.add_argument("experiments", nargs="+")
    args = parser.parse_args()
    for exp in args.experiments:
        for label, tree in (("A", args.a), ("B", args.b), ("B", args.b), ("A", args.a)):
            wall, cpu, digest, steps = run(tree, exp)
            print(
                f"{exp} {label}: {wall:6.1f} s wall {cpu:6.1f} s CPU, outputs {digest}, "
                f"load {os.getloadavg()[0]:.1f} | {steps}",
                flush=True,
            )


if __name__ == "__main__":
    main()
