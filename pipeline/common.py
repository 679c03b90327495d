"""What every stage shares: paths, the one-line error exit, atomic writes, JSON-safe numbers."""

from __future__ import annotations

import json
import math
import os
import resource
import sys
import time
from collections.abc import Callable
from pathlib import Path

from latent.common.errors import LatentError
from latent.common.yaml_io import read_yaml  # noqa: F401  (the one YAML reader, re-exported for the stages)
from latent.storage.atomic import atomic_write as _atomic_write

RESULTS = Path("results")
FIGURES = Path("figures")
RECORDINGS = Path("recordings")
HEADLINES = Path("metrics")  # metrics/<experiment>.json: the headline numbers, committed (pipeline.headline)
# The validate stage's copies of params.yaml, which the stages after it read (pipeline.validate)
PARAMS_COPIES = RESULTS / "params"
ALL_PARAMS = RESULTS / "params.yaml"


def params_copy(name: str) -> Path:
    """``results/params/<name>.yaml``: params.yaml's bootstrap and experiment ``name``, validated."""
    return PARAMS_COPIES / f"{name}.yaml"


TIMES_ENV = "LATENT_STAGE_TIMES"  # a file: each stage appends {stage, import, compute, write} seconds
_WRITE_SECONDS = [0.0]


def _seconds_since_process_start() -> float | None:
    """Wall time since this process started (Linux /proc), i.e. interpreter start-up and imports."""
    try:
        ticks = int(Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()[19])
        uptime = float(Path("/proc/uptime").read_text().split()[0])
        return uptime - ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


def stage_main(fn: Callable[[list[str]], None]) -> None:
    """Run a stage; a LatentError, or an input an earlier stage should have written, becomes one
    line on stderr and exit code 2; Ctrl-C one line and exit code 130. With ``$LATENT_STAGE_TIMES`` set, the stage's start-up and
    import, compute and write seconds are appended to that file (``benchmarks/repro.py``)."""
    stage = Path(sys.argv[0]).stem
    started, t0 = _seconds_since_process_start(), time.perf_counter()
    try:
        fn(sys.argv[1:])
        if os.environ.get(TIMES_ENV):
            total = time.perf_counter() - t0
            own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
            record = {
                "stage": " ".join([stage, *sys.argv[1:]]),
                "import": started,
                "compute": total - _WRITE_SECONDS[0],
                "write": _WRITE_SECONDS[0],
                # CPU seconds of the whole process (start-up included) and its children; per step for a chain
                "cpu": own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime,
                "steps": getattr(sys.modules.get("__main__"), "STEP_SECONDS", {}),
            }
            with open(os.environ[TIMES_ENV], "a") as f:
                f.write(json.dumps(record) + "\n")
    except LatentError as exc:
        print(f"{stage}: error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    except FileNotFoundError as exc:
        print(
            f"{stage}: error: {exc.filename}: missing input (run the stage that writes it first, or `dvc repro`)",
            file=sys.stderr,
        )
        raise SystemExit(2) from None
    except OSError as exc:
        print(f"{stage}: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        raise SystemExit(2) from None
    except KeyboardInterrupt:
        # every output is written through atomic_write, which removes its temporary on the way out
        print(f"{stage}: interrupted; no output was half-written", file=sys.stderr)
        raise SystemExit(130) from None


def atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    """``write(tmp)`` then fsync and rename onto ``path`` (:func:`latent.storage.atomic.atomic_write`, the one
    atomic writer of the project): a failed or killed stage leaves the previous file untouched."""
    t0 = time.perf_counter()
    try:
        _atomic_write(path, write)
    finally:
        _WRITE_SECONDS[0] += time.perf_counter() - t0


def write_text(path: Path, text: str) -> None:
    atomic_write(path, lambda tmp: tmp.write_text(text))


def finite(x):
    """JSON-safe copy: NaN (an interval with no runs) becomes null."""
    if isinstance(x, dict):
        return {k: finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [finite(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


AGGREGATE_MMAP_THRESHOLD = 32 << 20  # glibc's largest (its dynamic default's ceiling on 64-bit)
AGGREGATE_TRIM_THRESHOLD = 64 << 20  # free heap kept for the next temporaries, at most


def reuse_freed_memory() -> None:
    """Let glibc reuse freed blocks below 32 MiB for the next allocation (``mallopt``), for the
    aggregate step's many same-sized temporaries (the bootstrap's ``(resamples, runs)`` counts).

    The runner asks for every block of 64 KiB or more to be its own mmap, returned on free
    (:func:`latent.run.simulate._map_large_blocks`, once per process; made here first so a later
    simulation does not undo this), right for a long run's arrays, but then each temporary of an
    interval is fresh memory, faulted in page by page: measured (issue 21, 2 shared cores)
    stochastic-dyna-maze's aggregate after the runner's setting 5.96 s CPU and 875,000 page
    faults against 3.21-3.41 s and 11,000-14,000 with this one, the same bytes out. Blocks of
    32 MiB or more (a sweep point's stacked arrays) are still mmaps returned on free. Elsewhere
    (not glibc) a no-op."""
    from latent.run.simulate import _map_large_blocks

    _map_large_blocks()
    try:
        import ctypes

        libc = ctypes.CDLL(None)
        libc.mallopt(ctypes.c_int(-3), ctypes.c_int(AGGREGATE_MMAP_THRESHOLD))  # M_MMAP_THRESHOLD
        libc.mallopt(ctypes.c_int(-1), ctypes.c_int(AGGREGATE_TRIM_THRESHOLD))  # M_TRIM_THRESHOLD
    except (OSError, AttributeError):
        pass
