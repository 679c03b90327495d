"""Results cache: a content-addressed store of :class:`RunResult` arrays.

Key: SHA-256 of the canonical config (sorted keys, numbers normalised to float or int, only the
parameters the agent reads), the SHA-256 of the maze's map text, and the code version (a hash of
the source of every module a result depends on); for a Python agent also the SHA-256 of its
module's source file. It lives outside DVC's outputs, so ``latent run``
and the pipeline share entries, and DVC deleting a stage's outputs never empties it.

Location: ``$LATENT_CACHE_DIR``, else ``$XDG_CACHE_HOME/latent``, else ``~/.cache/latent``.

Two kinds of entry share the store, its folder, its code version (:func:`code_version`) and its
checksums: a run result (:func:`save`, :func:`load`) and a sweep point's per-run measures
(:func:`save_point`, :func:`load_point`, under ``sweep-points/``).

A result entry is one file: a magic line, the SHA-256 of the rest, a JSON header line, then the raw
arrays (:func:`save`), streamed in and out without a second copy. It is written to a temporary file
in the same folder and renamed into place (:mod:`latent.storage.atomic`), so a killed run leaves no entry,
only a stray temporary that is never read and is removed, once older than an hour, on the next
cache access (:func:`sweep`). On read the checksum is verified; an entry that fails (truncated,
corrupt, unreadable) is deleted and recomputed, never used as data.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import sys
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path

import numpy as np

import latent
from latent.common.closure import ROOT as CODE_ROOT
from latent.common.closure import import_closure
from latent.run.simulate import RunConfig, RunResult, is_python_agent, simulate, world_for
from latent.storage.atomic import STALE_SECONDS, atomic_write, remove_stale

MAGIC = b"latent-cache v3\n"
_OLD_MAGICS = (b"latent-cache v2\n",)
_STEP_ARRAYS = ("states", "actions", "rewards", "next_states", "episodes")  # runs x T, -1 padded
_RUN_ARRAYS = ("lengths", "n_episodes", "updates", "q_final", "reached_optimal")
# A result depends on the source of every module the runner imports (read off the imports by
# latent.common.closure, never a hand-kept list).
_CODE_ROOTS = ("latent.storage.cache", "latent.run.simulate")


def cache_dir() -> Path:
    if os.environ.get("LATENT_CACHE_DIR"):
        return Path(os.environ["LATENT_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "latent"


@lru_cache(maxsize=8)
def code_version(roots: tuple[str, ...] = _CODE_ROOTS) -> str:
    """Package version plus a hash of the source of every module an entry depends on: the import
    closure of ``roots`` (:func:`latent.common.closure.import_closure`); by default the runner's and
    the cache's, the code version of every run result. A sweep point's is that of the sweep's
    execution module, which imports the runner too (so it changes whenever a run result's does)."""
    h = hashlib.sha256(latent.__version__.encode())
    for path in import_closure(roots, packages=("latent",), roots={"latent": CODE_ROOT}):
        h.update(path.relative_to(CODE_ROOT).as_posix().encode() + b"\0" + path.read_bytes())
    return f"{latent.__version__}+{h.hexdigest()[:16]}"


def canonical_json(data) -> str:
    def norm(x):
        if isinstance(x, dict):
            return {str(k): norm(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [norm(v) for v in x]
        if isinstance(x, bool) or x is None or isinstance(x, str):
            return x
        if isinstance(x, (int, np.integer)):
            return int(x)
        if isinstance(x, (float, np.floating)):
            return int(x) if float(x).is_integer() else float(x)
        raise TypeError(f"cannot canonicalise {type(x).__name__}")

    return json.dumps(norm(data), sort_keys=True, separators=(",", ":"), allow_nan=False)


def config_key(config: RunConfig) -> str:
    world = world_for(config)
    maze = world.maze
    if world.is_graph:  # a graph world: everything its runs depend on, the outcome probabilities included
        maze_digest = hashlib.sha256(
            world.next_state.tobytes()
            + world.reward.tobytes()
            + world.terminal.tobytes()
            + b"".join(np.asarray(s, dtype=np.int64).tobytes() + b"|" for s in world.starts)
            + canonical_json(maze.outcomes).encode()
        ).hexdigest()
    else:
        maze_digest = hashlib.sha256(
            maze.walls.tobytes()
            + maze.doors.astype(np.int8).tobytes()
            + np.array([maze.rows, maze.cols, maze.start, maze.goal], dtype=np.int64).tobytes()
        ).hexdigest()
    payload = {"config": config.canonical(), "maze_sha256": maze_digest, "code": code_version()}
    if is_python_agent(config.agent):  # editing the agent's module invalidates its results, only its
        from latent.agents.python import agent_source_sha256

        payload["agent_source_sha256"] = agent_source_sha256(config.agent)
    return hashlib.sha256(canonical_json(payload).encode()).hexdigest()


def _path(key: str, root: Path) -> Path:
    return root / key[:2] / f"{key}.npz"  # the suffix of format v2; kept so entries stay where they were


_SWEPT: set[Path] = set()


def sweep(root: Path | None = None, older_than: float = STALE_SECONDS) -> int:
    """Remove temporaries under the cache older than ``older_than`` seconds (left by killed runs:
    hidden ``.*`` files, and v2's ``.tmp-*``). Done once per process, on its first cache access."""
    root = root or cache_dir()
    if root in _SWEPT:
        return 0
    _SWEPT.add(root)
    return remove_stale(root, ".*", older_than)


def _warn(message: str) -> None:
    from latent.common.progress import warn

    warn(f"latent: {message}")


def _bytes(arr: np.ndarray) -> memoryview:
    """The bytes of a C-contiguous array, without a copy (an empty array gives no bytes)."""
    if not arr.flags.c_contiguous:  # reshape would copy, and a read would fill the copy
        raise ValueError("not contiguous")
    return memoryview(arr.reshape(-1).view(np.uint8))


def _rows(result: RunResult, name: str):
    """The real (unpadded) parts of a per-step array, as contiguous buffers in row order."""
    arr = getattr(result, name)
    lengths = result.lengths
    if arr.shape[1] == 0:
        return
    if arr.flags.c_contiguous and bool((lengths == arr.shape[1]).all()):
        yield _bytes(arr)
        return
    for r in range(arr.shape[0]):
        yield _bytes(np.ascontiguousarray(arr[r, : lengths[r]]))


def save(result: RunResult, root: Path | None = None) -> Path:
    """Store ``result`` (streamed: the arrays are written from where they are, never copied whole).

    Layout: :data:`MAGIC`, the SHA-256 (hex) of everything after it, a JSON header line (seconds,
    runs, width, and each array's name, dtype and shape), then the run arrays and the per-step
    arrays without their padding, row after row.
    """
    root = root or cache_dir()
    sweep(root)
    key = config_key(result.config)
    path = _path(key, root)
    width = int(result.states.shape[1])
    header = {
        "seconds": float(result.seconds),
        "runs": result.runs,
        "width": width,
        "run": [[n, getattr(result, n).dtype.str, list(getattr(result, n).shape)] for n in _RUN_ARRAYS],
        "step": [[n, getattr(result, n).dtype.str] for n in _STEP_ARRAYS],
    }
    head = (json.dumps(header) + "\n").encode()

    def write(tmp: Path) -> None:
        h = hashlib.sha256(head)
        with open(tmp, "wb") as f:
            f.write(MAGIC + b"0" * 64 + b"\n" + head)
            for name in _RUN_ARRAYS:
                buf = _bytes(np.ascontiguousarray(getattr(result, name)))
                h.update(buf)
                f.write(buf)
            for name in _STEP_ARRAYS:
                for buf in _rows(result, name):
                    h.update(buf)
                    f.write(buf)
            f.seek(len(MAGIC))
            f.write(h.hexdigest().encode())

    # No fsync: the rename is atomic for a killed process, and a write torn by a crash of the
    # machine fails its checksum on read and is recomputed.
    atomic_write(path, write, fsync=False)
    return path


def _read_into(f, arr: np.ndarray, h) -> None:
    buf = _bytes(arr)
    if buf.nbytes and f.readinto(buf) != buf.nbytes:
        raise ValueError("truncated")
    h.update(buf)


def _read(config: RunConfig, f) -> RunResult:
    if f.read(len(MAGIC)) != MAGIC:
        raise ValueError("bad magic")
    digest = f.read(65)
    head = f.readline(1 << 20)
    h = hashlib.sha256(head)
    header = json.loads(head)
    arrays = {}
    for name, dtype, shape in header["run"]:
        arrays[name] = np.empty(shape, dtype=np.dtype(dtype))
        _read_into(f, arrays[name], h)
    lengths = arrays["lengths"]
    width = int(header["width"])
    if width and int(lengths.max()) != width:
        raise ValueError("lengths do not match the width")
    even = bool((lengths == width).all())
    for name, dtype in header["step"]:
        # Read straight into the padded array: no second copy of the entry is ever held.
        arr = (
            np.full((lengths.shape[0], width), -1, dtype=np.dtype(dtype))
            if not even
            else np.empty((lengths.shape[0], width), dtype=np.dtype(dtype))
        )
        if even:
            _read_into(f, arr, h)
        else:
            for r in range(arr.shape[0]):
                _read_into(f, arr[r, : lengths[r]], h)
        arrays[name] = arr
    if f.read(1):
        raise ValueError("trailing bytes")
    if h.hexdigest().encode() + b"\n" != digest:
        raise ValueError("checksum mismatch")
    if config.totals_only:
        for name in _STEP_ARRAYS:
            arrays[name] = arrays[name][:, :0]
    return RunResult(config=config, seconds=float(header["seconds"]), cached=True, **arrays)


def load(config: RunConfig, root: Path | None = None) -> RunResult | None:
    """The cached result of ``config``, or None on a miss or a corrupt entry (which is deleted).

    The entry is read straight into the result's arrays (peak memory: the result, not twice it);
    its checksum is verified before the result is returned.
    """
    root = root or cache_dir()
    sweep(root)
    path = _path(config_key(config), root)
    try:
        f = open(path, "rb")
    except FileNotFoundError:
        return None
    except OSError as exc:  # unreadable (a directory, permissions): a miss, never data
        _warn(f"cache entry {path} cannot be read ({exc.strerror}); recomputing")
        return None
    try:
        with f:
            if f.read(len(MAGIC)) in _OLD_MAGICS:  # an entry of an earlier format: a quiet miss
                raise _Outdated
            f.seek(0)
            return _read(config, f)
    except _Outdated:
        pass
    except MemoryError:
        raise
    except Exception as exc:  # any unreadable entry is a miss, never data
        _warn(f"cache entry {path} is corrupt ({exc}); recomputing")
    try:
        path.unlink(missing_ok=True)
    except OSError:
        pass
    return None


class _Outdated(Exception):
    pass


def cached_simulate(
    config: RunConfig,
    *,
    root: Path | None = None,
    progress: Callable[[int], None] | None = None,
    use_cache: bool = True,
) -> tuple[RunResult, bool]:
    """``(result, hit)``: the cached result, or a fresh simulation stored before it is returned."""
    if use_cache:
        hit = load(config, root)
        if hit is not None:
            return hit, True
    result = simulate(config, progress=progress)
    if use_cache:
        try:
            save(result, root)
        except (OSError, MemoryError) as exc:  # a cache that cannot be written costs speed, not results
            _warn(f"warning: cannot write the results cache ({exc or type(exc).__name__}); continuing without it")
    return result, False


# ------------------------------------------------------------------------------------- sweep points

POINT_MAGIC = b"latent-sweep-point v1\n"


def _point_path(key: str, root: Path | None) -> Path:
    return (root or cache_dir()) / "sweep-points" / key[:2] / f"{key}.npz"


def save_point(key: str, outcome: dict, root: Path | None = None) -> None:
    """Store a point's measures atomically (temporary file, then rename; checksummed like
    :mod:`latent.storage.cache`), so a client killed mid-write leaves no entry."""
    path = _point_path(key, root)
    path.parent.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    np.savez(
        buf,
        __seconds=np.float64(outcome["seconds"]),
        __updates=np.int64(outcome["updates"]),
        **{f"m_{k}": v for k, v in outcome["data"].items()},
    )
    payload = buf.getvalue()
    # No fsync, as in latent.storage.cache: a torn entry fails its checksum and is recomputed.
    atomic_write(
        path,
        lambda tmp: tmp.write_bytes(POINT_MAGIC + hashlib.sha256(payload).hexdigest().encode() + b"\n" + payload),
        fsync=False,
    )


def load_point(key: str, root: Path | None = None) -> dict | None:
    """A stored point's measures, or None (a corrupt entry is deleted and recomputed)."""
    path = _point_path(key, root)
    try:
        blob = path.read_bytes()
    except FileNotFoundError:
        return None
    except OSError:
        return None
    try:
        if not blob.startswith(POINT_MAGIC):
            raise ValueError("bad magic")
        digest, payload = blob[len(POINT_MAGIC) : len(POINT_MAGIC) + 64], blob[len(POINT_MAGIC) + 65 :]
        if hashlib.sha256(payload).hexdigest().encode() != digest:
            raise ValueError("checksum mismatch")
        with np.load(io.BytesIO(payload), allow_pickle=False) as z:
            data = {k[2:]: z[k] for k in z.files if k.startswith("m_")}
            return {"data": data, "seconds": float(z["__seconds"]), "updates": int(z["__updates"])}
    except Exception as exc:
        print(f"latent: sweep cache entry {path} is corrupt ({exc}); recomputing", file=sys.stderr)
        path.unlink(missing_ok=True)
        return None
