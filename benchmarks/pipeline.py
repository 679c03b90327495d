"""The pipeline's own speed, printed (issue 21), each figure with the revision and command it
comes from, in one call on one machine:

1. **The first seven experiments cold** (paper-blocking, paper-shortcut, sb-dyna-maze, sb-blocking,
   sb-shortcut, latent-tmaze, latent-tolman-honzik: every experiment d620b87 had but its separate
   latent-sensitivity stage): ``dvc repro --force`` of the stages that give their runs, tables,
   figures and recordings, in a fresh clone with an empty results cache, for this tree and for a
   baseline revision (default d620b87, run with its own venv, ``--baseline-python``), interleaved
   round by round (the machine is shared: compare a round's two numbers, not rounds). Round 0
   compiles numba's cache in each clone and is printed but not counted. Wall and CPU seconds
   (user + sys of every process the repro ran), and the ratio this / baseline per round.
2. **The whole pipeline cold** (``dvc repro --force --all-pipelines``, as ``make repro``; empty results cache, numba warm) for this
   tree and, with ``--before REV``, for an earlier revision run with this venv (main before the
   change); then ``git status --porcelain`` (must be empty: a fresh reproduction leaves the tree
   clean); then **a no-op** ``dvc repro --all-pipelines`` (median of three), and **one parameter changed**
   (``experiments.sb-blocking.runs`` - 1: the stages that re-ran).
3. With ``--before REV``: **that revision's no-op** (run with this venv), after a ``dvc repro`` that
   takes its runs from the results cache this tree's cold run filled (the runner's code must be the
   same, so the cache keys are; numba compiles its recorded agents).

    python benchmarks/pipeline.py --before f428aa8            # everything (about 15 min on 2 loaded cores)
    python benchmarks/pipeline.py --rounds 1 --skip-whole     # only the seven experiments

Targets (issue 21): seven experiments at most 0.7x d620b87's time; whole pipeline cold under 120 s;
no-op under 3 s. The fresh clone's ``make repro`` including the install is timed by
``benchmarks/fresh_clone.py``.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
SEVEN = (
    "paper-blocking",
    "paper-shortcut",
    "sb-dyna-maze",
    "sb-blocking",
    "sb-shortcut",
    "latent-tmaze",
    "latent-tolman-honzik",
)


class Clone:
    def __init__(self, label: str, rev: str, python: Path, tmp: Path):
        self.label, self.rev, self.python = label, rev, python
        self.path = tmp / label
        subprocess.run(["git", "clone", "-q", str(ROOT), str(self.path)], check=True)
        subprocess.run(["git", "checkout", "-q", rev], cwd=self.path, check=True)
        self.commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=self.path, capture_output=True, text=True, check=True
        ).stdout.strip()
        self.tmp = tmp
        self.caches = 0

    def env(self, cache: Path | None = None) -> dict:
        """The stages' environment, with a new, empty results cache (or ``cache``)."""
        bin_dir = str(self.python.parent)
        self.caches += 1
        self.cache = cache or self.tmp / f"cache-{self.label}-{self.caches}"
        return {
            **os.environ,
            "PATH": bin_dir + os.pathsep + os.environ["PATH"],
            "PYTHONPATH": str(self.path),
            "LATENT_CACHE_DIR": str(self.cache),
            "DVC_NO_ANALYTICS": "1",
            "CI": "1",  # no progress bars
        }

    def reset(self) -> None:
        """Back to the commit's files: no results, recordings or stamps (numba's cache is kept)."""
        for folder in ("results", "recordings"):
            shutil.rmtree(self.path / folder, ignore_errors=True)
        subprocess.run(["git", "checkout", "-q", "--", "."], cwd=self.path, check=True)

    def dvc(self, *args: str, env: dict | None = None) -> tuple[float, float, str]:
        """(wall s, CPU s of every process it ran, output) of ``dvc ARGS``."""
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        proc = subprocess.run(
            [str(self.python.parent / "dvc"), *args],
            cwd=self.path,
            env=env or self.env(),
            capture_output=True,
            text=True,
        )
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        if proc.returncode != 0:
            sys.exit(f"{self.label}: dvc {' '.join(args)} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
        return wall, cpu, proc.stdout + proc.stderr

    def seven_targets(self) -> list[str]:
        """The stages that give the seven experiments' runs, tables, figures and recordings."""
        if (self.path / "chains").is_dir():  # this design: each kind's chain stage in chains/<kind>/dvc.yaml
            return [
                f"{f.parent.relative_to(self.path).as_posix()}/dvc.yaml:{name}@{e}"
                for f in sorted((self.path / "chains").glob("*/dvc.yaml"))
                for name, s in yaml.safe_load(f.read_text())["stages"].items()
                for e in s["foreach"]
                if e in SEVEN
            ]
        stages = yaml.safe_load((self.path / "dvc.yaml").read_text())["stages"]
        if "chain-steps" in stages:  # this design: one stage per experiment, recordings included
            return [f"{name}@{e}" for name, s in stages.items() if "foreach" in s for e in s["foreach"] if e in SEVEN]
        if "plot" in stages and "record" in stages and "foreach" in stages["plot"]:  # d620b87: per step
            return [f"{s}@{e}" for e in SEVEN for s in ("plot", "record")]
        sys.exit(f"{self.label}: do not know how to name the seven experiments' stages in this dvc.yaml")


def ran(output: str) -> list[str]:
    return re.findall(r"Running stage '([^']+)'", output)


def load() -> str:
    return f"load {os.getloadavg()[0]:.1f}"


def seven(clones: list[Clone], rounds: int) -> None:
    print(f"== 1. the first seven experiments cold: dvc repro --force <their stages>, {rounds} rounds + round 0")
    for c in clones:
        print(f"   {c.label} = {c.commit}: dvc repro --force {' '.join(c.seven_targets())}")
    results: dict[str, list[tuple[float, float]]] = {c.label: [] for c in clones}
    for r in range(rounds + 1):
        order = clones if r % 2 == 0 else clones[::-1]
        line = []
        for c in order:
            c.reset()
            wall, cpu, out = c.dvc("repro", "--force", *c.seven_targets())
            line.append(f"{c.label} {wall:6.1f} s wall {cpu:6.1f} s CPU ({len(ran(out))} stages, {load()})")
            if r > 0:
                results[c.label].append((wall, cpu))
        print(f"   round {r}{' (compiles numba, not counted)' if r == 0 else ''}: " + "; ".join(line))
    base, this = clones[0].label, clones[1].label
    for r, ((bw, bc), (tw, tc)) in enumerate(zip(results[base], results[this]), start=1):
        print(f"   round {r}: {this}/{base} wall {tw / bw:.2f}, CPU {tc / bc:.2f}")
    bw, tw = (statistics.median(w for w, _ in results[k]) for k in (base, this))
    bc, tc = (statistics.median(c for _, c in results[k]) for k in (base, this))
    print(f"   median: {base} {bw:.1f} s wall {bc:.1f} s CPU; {this} {tw:.1f} s wall {tc:.1f} s CPU")
    print(f"   ratio {this}/{base}: wall {tw / bw:.2f}, CPU {tc / bc:.2f} (target <= 0.7)")


WARM = (
    "from latent.agents.registry import FAMILY; from latent.run.simulate import RunConfig, warm_up\n"
    "for agent in FAMILY: warm_up(RunConfig('blocking', agent, steps=1))"
)


def lock_sizes(c: Clone) -> str:
    locks = sorted(c.path.glob("**/dvc.lock"))
    return ", ".join(f"{p.relative_to(c.path)} {p.stat().st_size / 1000:.0f} KB" for p in locks)


def noop(c: Clone, env: dict) -> None:
    files = [c.path / "dvc.yaml", *sorted(c.path.glob("chains/*/dvc.yaml"))]  # record/dvc.yaml not counted
    stages = sum(len(s.get("foreach", [0])) for f in files for s in yaml.safe_load(f.read_text())["stages"].values())
    noops = [c.dvc("repro", "--all-pipelines", env=env) for _ in range(3)]
    walls = sorted(w for w, _, _ in noops)
    print(
        f"   no-op dvc repro --all-pipelines: median {statistics.median(walls):.2f} s wall "
        f"(runs {', '.join(f'{w:.2f}' for w in walls)}), {statistics.median(c for _, c, _ in noops):.2f} s CPU, "
        f"stages run: {', '.join(ran(noops[-1][2])) or 'none'} ({load()}; target < 3 s); "
        f"dvc.yaml and chains/: {stages} stages; {lock_sizes(c)}"
    )


def before(c: Clone, cache: Path) -> None:
    """The no-op of an earlier revision: its outputs built first from ``cache`` (this tree's cold run
    filled it; the runner's code, hence the cache keys, must be the same), then timed."""
    print(f"== 3. {c.label} = {c.commit}: a no-op, after a repro from this tree's results cache")
    env = c.env(cache)
    wall, cpu, out = c.dvc("repro", env=env)
    print(f"   dvc repro from the filled cache (numba compiles for the recordings): {wall:.1f} s wall, {cpu:.1f} s CPU")
    noop(c, env)


def whole(c: Clone) -> Path:
    print(f"== 2. {c.label} = {c.commit}: the whole pipeline")
    c.reset()
    env = c.env()
    t0 = time.perf_counter()
    subprocess.run([str(c.python), "-c", WARM], cwd=c.path, env=env, check=True)
    print(f"   numba's cache warmed for every built-in agent (not counted): {time.perf_counter() - t0:.1f} s")
    wall, cpu, out = c.dvc("repro", "--force", "--all-pipelines", env=env)
    print(
        f"   cold: dvc repro --force --all-pipelines: {wall:.1f} s wall, {cpu:.1f} s CPU, {len(ran(out))} stages "
        f"({load()}; target < 120 s)"
    )
    status = subprocess.run(["git", "status", "--porcelain"], cwd=c.path, capture_output=True, text=True).stdout
    print("   git status --porcelain after it: " + ("clean" if not status.strip() else "DIRTY:\n" + status))
    noop(c, env)
    params_path = c.path / "params.yaml"
    params = yaml.safe_load(params_path.read_text())
    params["experiments"]["sb-blocking"]["runs"] -= 1
    params_path.write_text(yaml.safe_dump(params, sort_keys=False))
    wall, cpu, out = c.dvc("repro", "--all-pipelines", env=env)
    steps = re.findall(r"^sb-blocking: (simulate .*)$", out, re.M)
    print(
        f"   experiments.sb-blocking.runs - 1: {wall:.1f} s wall, {cpu:.1f} s CPU, re-ran {', '.join(ran(out))}"
        + (f" (steps: {steps[0]})" if steps else "")
    )
    subprocess.run(["git", "checkout", "-q", "--", "params.yaml"], cwd=c.path, check=True)
    return c.cache


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="d620b87", help="the revision the seven experiments are compared with")
    parser.add_argument(
        "--baseline-python",
        type=Path,
        default=Path("/work/wt-d620/.venv/bin/python"),
        help="a python whose venv has the baseline's dependencies (git worktree add ... d620b87; make .venv/.installed)",
    )
    parser.add_argument("--before", help="also time a no-op at this revision (this venv), e.g. main before the change")
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--skip-seven", action="store_true")
    parser.add_argument("--skip-whole", action="store_true")
    args = parser.parse_args()
    python = Path(sys.executable)
    with tempfile.TemporaryDirectory(prefix="latent-bench-") as tmp:
        this = Clone("this", "HEAD", python, Path(tmp))
        print(f"this tree: {this.commit}; {os.cpu_count()} CPUs; {load()}")
        if not args.skip_seven:
            seven([Clone("baseline", args.baseline, args.baseline_python, Path(tmp)), this], args.rounds)
        if not args.skip_whole:
            cache = whole(this)  # the seven's clone: numba's cache is warm for their agents
            if args.before:
                before(Clone("before", args.before, python, Path(tmp)), cache)


if __name__ == "__main__":
    main()
