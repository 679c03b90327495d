"""The install, printed: ``make .venv/.installed`` cold (empty pip and uv caches) in a ``git archive`` of
each revision, rounds interleaved, wall and CPU seconds, the load, and whether ``pip freeze`` came out
the same as the first revision's (issue 21: a fresh clone's ``make repro`` under 5 minutes, install
included).

    python benchmarks/install.py [--revs main HEAD] [--rounds 2] [--make-arg UV=uv==0.0.0]
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def install(rev: str, make_args: list[str], tmp: Path) -> tuple[float, float, list[str]]:
    """Wall and CPU seconds of one cold ``make .venv/.installed`` of ``rev``, and its venv's ``pip freeze``."""
    tree = Path(tempfile.mkdtemp(dir=tmp))
    archive = subprocess.run(["git", "archive", rev], cwd=ROOT, capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
    cache = Path(tempfile.mkdtemp(dir=tmp))
    env = {**os.environ, "PIP_NO_CACHE_DIR": "1", "UV_CACHE_DIR": str(cache), "XDG_CACHE_HOME": str(cache)}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(["make", "-C", str(tree), ".venv/.installed", *make_args], env=env, capture_output=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        sys.exit(f"{rev}: make .venv/.installed failed:\n{proc.stderr.decode()[-3000:]}")
    freeze = subprocess.run(
        [str(tree / ".venv/bin/python"), "-m", "pip", "freeze", "--exclude-editable"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.splitlines()
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    subprocess.run(["rm", "-rf", str(tree), str(cache)], check=True)
    return wall, cpu, [line for line in freeze if not line.startswith("uv==")]  # uv's own line aside


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--revs", nargs="+", default=["main", "HEAD"])
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--make-arg", action="append", default=[], help="passed to make, e.g. UV=uv==0.0.0")
    args = parser.parse_args()
    first: list[str] | None = None
    with tempfile.TemporaryDirectory(prefix="latent-install-") as tmp:
        for r in range(1, args.rounds + 1):
            for rev in args.revs:
                load = os.getloadavg()[0]
                wall, cpu, freeze = install(rev, args.make_arg, Path(tmp))
                first = freeze if first is None else first
                same = "same as the first" if freeze == first else "DIFFERS from the first"
                print(
                    f"round {r} {rev}: {wall:.1f} s wall, {cpu:.1f} s CPU, load {load:.2f}; "
                    f"pip freeze {len(freeze)} lines, {same}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
