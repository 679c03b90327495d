"""DVC's own work per stage, printed: ``dvc repro --force -P`` in reproduced trees, every chain's steps
current (so each chain process finds its steps' inputs unchanged and exits after its imports), rounds
interleaved between the trees given. What is left of the wall and CPU time after the stage
processes' own (``$LATENT_STAGE_TIMES``) is DVC's: collecting the pipeline, hashing deps and outs,
rewriting lock files, scheduling (issue 21; the cold run pays the same per stage, see
``benchmarks/repro.py``).

Each tree must be reproduced first (``dvc repro -P`` reports nothing changed); its stages run with
``PYTHONPATH`` set to the tree and the Python of this interpreter's environment.

    python benchmarks/dvc_overhead.py TREE [TREE ...] [--rounds 2]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def forced(tree: Path) -> dict:
    """One ``dvc repro --force -P`` in ``tree``: wall and CPU of the whole, of the stage processes, of DVC."""
    bin_dir = Path(sys.executable).parent
    with tempfile.TemporaryDirectory() as tmp:
        times = Path(tmp) / "times.jsonl"
        env = {
            **os.environ,
            "PATH": str(bin_dir) + os.pathsep + os.environ["PATH"],
            "PYTHONPATH": str(tree),
            "DVC_NO_ANALYTICS": "1",
            "LATENT_STAGE_TIMES": str(times),
        }
        load = os.getloadavg()[0]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        proc = subprocess.run(
            [str(bin_dir / "dvc"), "repro", "--force", "-P"], cwd=tree, env=env, capture_output=True, text=True
        )
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if proc.returncode != 0:
            sys.exit(f"{tree}: dvc repro --force -P failed:\n{proc.stderr[-3000:]}")
        rows = [json.loads(line) for line in times.read_text().splitlines()]
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    stage_wall = sum((r["import"] or 0.0) + r["compute"] + r["write"] for r in rows)
    stage_cpu = sum(r["cpu"] for r in rows)
    n = len(re.findall(r"Running stage '", proc.stdout + proc.stderr))
    return {"wall": wall, "cpu": cpu, "stage_wall": stage_wall, "stage_cpu": stage_cpu, "stages": n, "load": load}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trees", nargs="+", type=Path)
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args()
    print(
        f"{'round':>5s} {'tree':40s} {'stages':>6s} {'wall':>6s} {'cpu':>6s} {'dvc wall':>8s} {'dvc cpu':>8s} {'load':>5s}"
    )
    for r in range(1, args.rounds + 1):
        for tree in args.trees:
            m = forced(tree.resolve())
            print(
                f"{r:5d} {str(tree):40s} {m['stages']:6d} {m['wall']:6.1f} {m['cpu']:6.1f} "
                f"{m['wall'] - m['stage_wall']:8.1f} {m['cpu'] - m['stage_cpu']:8.1f} {m['load']:5.2f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
