"""Pipeline speed, printed: a cold ``dvc repro`` (fresh clone, empty results cache, numba's
compilation cache warmed first for every agent family and the phased tasks' routines, its time printed
apart) with a per-stage breakdown (start-up and imports, compute, writes;
what is left of the wall time is DVC's own), a no-op repro, and a one-parameter change (which
stages re-run).

Targets (issue 21): cold repro under 120 s on the 2-core machine; no-op under 3 s; changing one
experiment's parameter re-runs only that experiment's chain and the report. Each stage's rows are
its process (a chain's: all its steps); ``benchmarks/pipeline.py`` compares revisions.

    python benchmarks/repro.py [--experiment sb-blocking]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml
from compile import warm_every_family  # benchmarks/compile.py, beside this script

ROOT = Path(__file__).resolve().parents[1]


def run(cmd: list[str], cwd: Path, env: dict) -> tuple[float, str]:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{proc.stdout}\n{proc.stderr}")
    return seconds, proc.stdout + proc.stderr


def stages_run(output: str) -> list[str]:
    return re.findall(r"Running stage '([^']+)'", output)


def breakdown(path: Path, wall: float) -> None:
    """Per stage: start-up + imports, compute, writes (seconds, wall clock); totals by stage type."""
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    print(f"  {'stage':42s} {'import':>7s} {'compute':>8s} {'write':>6s}")
    by_type: dict[str, list[float]] = {}
    for r in rows:
        imp = r["import"] or 0.0
        print(f"  {r['stage']:42s} {imp:7.2f} {r['compute']:8.2f} {r['write']:6.2f}")
        t = by_type.setdefault(r["stage"].split()[0], [0.0, 0.0, 0.0, 0])
        t[0] += imp
        t[1] += r["compute"]
        t[2] += r["write"]
        t[3] += 1
    print(f"  {'by stage type (n)':42s}")
    for name, (imp, comp, wr, n) in by_type.items():
        print(f"  {name + f' ({n})':42s} {imp:7.2f} {comp:8.2f} {wr:6.2f}")
    inside = sum(t[0] + t[1] + t[2] for t in by_type.values())
    print(f"  in stage processes {inside:.1f} s; DVC's own work (hashing, locks, scheduling) {wall - inside:.1f} s")
    if all("cpu" in r for r in rows):  # CPU seconds of each stage process and of a chain's steps, largest first
        print(f"  CPU seconds per stage process (sum {sum(r['cpu'] for r in rows):.1f} s), largest first:")
        for r in sorted(rows, key=lambda r: -r["cpu"]):
            steps = ", ".join(f"{k} {v['cpu']:.1f}" for k, v in r.get("steps", {}).items())
            print(f"  {r['stage']:42s} {r['cpu']:7.1f}" + (f"  ({steps})" if steps else ""))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiment", default="sb-blocking", help="the experiment whose runs are changed")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        clone = Path(tmp) / "clone"
        subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
        bin_dir = str(Path(sys.executable).parent)
        env = {
            **os.environ,
            "PATH": bin_dir + os.pathsep + os.environ["PATH"],
            "LATENT_CACHE_DIR": str(Path(tmp) / "cache"),
            "DVC_NO_ANALYTICS": "1",
            "PYTHONPATH": str(clone),
        }
        # numba's cache for every family and the phased tasks' routines (benchmarks/compile.py), in
        # two processes at once, so that the cold figure below is compute, not compilation.
        t0 = time.perf_counter()
        cpus = warm_every_family(env, clone)
        print(
            f"numba compile (warming its cache for every family, not counted): {time.perf_counter() - t0:.1f} s wall, "
            f"{' + '.join(f'{c:.1f}' for c in cpus)} s CPU in {len(cpus)} processes"
        )
        times = Path(tmp) / "times.jsonl"
        cold, out = run(["dvc", "repro", "--force", "-P"], clone, {**env, "LATENT_STAGE_TIMES": str(times)})
        print(f"cold dvc repro --force -P: {cold:.1f} s, {len(stages_run(out))} stages run (target < 120 s)")
        breakdown(times, cold)
        noop, out = run(["dvc", "repro", "-P"], clone, env)
        print(f"no-op dvc repro -P: {noop:.2f} s, {len(stages_run(out))} stages run (target < 3 s, 0 stages)")
        params_path = clone / "params.yaml"
        params = yaml.safe_load(params_path.read_text())
        params["experiments"][args.experiment]["runs"] -= 1
        params_path.write_text(yaml.safe_dump(params, sort_keys=False))
        changed, out = run(["dvc", "repro", "-P"], clone, env)
        ran = stages_run(out)
        print(f"after changing experiments.{args.experiment}.runs: {changed:.1f} s, re-ran: {', '.join(ran)}")
        others = [s for s in ran if "@" in s and not s.endswith("@" + args.experiment)]
        print("only that experiment's chain re-ran" if not others else f"UNEXPECTED: also re-ran {others}")


if __name__ == "__main__":
    main()
