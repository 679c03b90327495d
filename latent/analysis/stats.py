"""Point and interval estimates over runs (rliable style: raw ``runs x ...`` in, dicts out).

Every bootstrap takes its own seeded ``numpy.random.Generator``; nothing here touches global state.
:func:`bootstrap` is the one percentile bootstrap over runs, for any :class:`Statistic` (the mean
per column, or a statistic of the whole resampled curve such as the plateau episode);
:func:`seeded` derives a Generator from a root seed and names, so every estimate has its own stream.
"""

from __future__ import annotations

import warnings
import zlib
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

DEFAULT_RESAMPLES = 2000
_PARALLEL_COLUMNS = 2048  # above this many columns, quantiles are taken in two threads


def _quantiles(boot: np.ndarray, qs: tuple[float, float], has_nan: bool) -> np.ndarray:
    """Column-wise quantiles of ``(resamples, columns)``; the same numbers however it is split.

    NumPy's partition releases the GIL, so wide tables (a curve of thousands of steps) are split
    into column blocks taken on two threads.
    """
    quantile = np.nanquantile if has_nan else np.quantile

    def block(b: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore"):
            return quantile(b, qs, axis=0)

    if boot.shape[1] == 1:  # one column (a scalar's interval): NumPy's 1-D path, 6x faster, same numbers
        return block(boot[:, 0])[:, None]
    if boot.shape[1] < _PARALLEL_COLUMNS:
        return block(boot)
    with ThreadPoolExecutor(max_workers=2) as pool:
        parts = list(pool.map(block, np.array_split(boot, 2, axis=1)))
    return np.concatenate(parts, axis=1)


def resample_counts(rng: np.random.Generator, runs: int, resamples: int) -> np.ndarray:
    """``(resamples, runs)`` float: how often each run appears in each bootstrap resample.

    Each resample draws ``runs`` run indices uniformly with replacement; counting them is the
    multinomial(runs, 1/runs) draw, seven times faster than ``Generator.multinomial`` here.
    """
    picks = rng.integers(0, runs, size=(resamples, runs))
    flat = (np.arange(resamples)[:, None] * runs + picks).ravel()
    return np.bincount(flat, minlength=resamples * runs).reshape(resamples, runs).astype(np.float64)


def seeded(seed: int, *names: str) -> np.random.Generator:
    """A PCG64 Generator for the estimate named ``names`` under root ``seed`` (names are hashed with
    CRC-32 into the SeedSequence entropy, so adding an estimate never changes another's stream)."""
    return np.random.Generator(
        np.random.PCG64(np.random.SeedSequence([seed, *(zlib.crc32(n.encode()) for n in names)]))
    )


@dataclass(frozen=True)
class Statistic:
    """A statistic of a ``(runs, ...)`` sample, and the same statistic of bootstrap resamples.

    ``point(x)`` is the estimate; ``resampled(weights, x)`` the estimate of every resample at once,
    ``weights[b, r]`` being how often run ``r`` appears in resample ``b`` (``(B, ...)`` out);
    ``count(x)`` the number of runs the estimate rests on.
    """

    point: Callable[[np.ndarray], np.ndarray]
    resampled: Callable[[np.ndarray, np.ndarray], np.ndarray]
    count: Callable[[np.ndarray], np.ndarray]


def _nan_mean(x: np.ndarray) -> np.ndarray:
    valid = ~np.isnan(x)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(valid, x, 0.0).sum(axis=0) / valid.sum(axis=0)


def _nan_mean_resampled(weights: np.ndarray, x: np.ndarray) -> np.ndarray:
    valid = ~np.isnan(x)
    if valid.all():
        # No NaN: the denominator ``weights @ 1`` is each resample's count of runs. The weights are
        # counts (integers held as floats), whose sums are exact in any order, so the row sum is
        # the same float as the matrix product, for one pass over the weights instead of a second
        # product as wide as ``x`` (issue 21: half of a wide band's bootstrap).
        counts = weights.sum(axis=1)[:, None]
        with np.errstate(invalid="ignore", divide="ignore"):
            return (weights @ np.where(valid, x, 0.0)) / counts
    with np.errstate(invalid="ignore", divide="ignore"):
        return (weights @ np.where(valid, x, 0.0)) / (weights @ valid.astype(np.float64))


# The mean over runs, per column; NaN entries (an episode a run never reached) are left out.
MEAN = Statistic(point=_nan_mean, resampled=_nan_mean_resampled, count=lambda x: (~np.isnan(x)).sum(axis=0))


def bootstrap(
    samples: np.ndarray,
    rng: np.random.Generator,
    statistic: Statistic = MEAN,
    *,
    resamples: int = DEFAULT_RESAMPLES,
    level: float = 0.95,
) -> dict[str, np.ndarray]:
    """``statistic`` of ``samples`` (``(runs, ...)``) with a percentile-bootstrap interval.

    Runs are resampled with replacement ``resamples`` times (Efron & Tibshirani 1993, percentile
    interval); each resample is a row of :func:`resample_counts`. Returns
    ``{"mean", "low", "high", "n"}`` (``"mean"`` is the point estimate, whatever the statistic),
    shaped as the statistic. With one run the interval collapses onto the estimate.
    """
    x = np.asarray(samples, dtype=np.float64)
    if x.ndim == 0 or x.shape[0] == 0:
        raise ValueError("bootstrap needs at least one run")
    flat = x.reshape(x.shape[0], -1)
    point = np.asarray(statistic.point(flat), dtype=np.float64)
    boot = np.asarray(statistic.resampled(resample_counts(rng, flat.shape[0], resamples), flat), dtype=np.float64)
    boot = boot.reshape(resamples, -1)
    tail = (1.0 - level) / 2.0
    if flat.shape[0] > 1:
        has_nan = bool(np.isnan(flat).any() or np.isnan(boot).any())
        low, high = _quantiles(boot, (tail, 1.0 - tail), has_nan=has_nan)
    else:
        low, high = point, point
    shape = x.shape[1:] if point.size == int(np.prod(x.shape[1:])) else point.shape
    return {
        "mean": np.asarray(point).reshape(shape),
        "low": np.asarray(low).reshape(shape),
        "high": np.asarray(high).reshape(shape),
        "n": np.asarray(statistic.count(flat)).reshape(shape),
    }


def bootstrap_mean_ci(
    samples: np.ndarray,
    rng: np.random.Generator,
    *,
    resamples: int = DEFAULT_RESAMPLES,
    level: float = 0.95,
) -> dict[str, np.ndarray]:
    """Mean over axis 0 (runs) with a percentile-bootstrap interval: :func:`bootstrap` of
    :data:`MEAN`. NaN entries are left out of the mean and of each resample; ``"n"`` counts the
    runs with a value, per column."""
    return bootstrap(samples, rng, MEAN, resamples=resamples, level=level)


def bootstrap_diff_ci(
    a: np.ndarray,
    b: np.ndarray,
    rng: np.random.Generator,
    *,
    resamples: int = DEFAULT_RESAMPLES,
    level: float = 0.95,
    paired: bool = False,
) -> dict[str, np.ndarray]:
    """Difference of means ``mean(a) - mean(b)`` of two groups of runs, with a percentile-bootstrap
    interval.

    ``paired=True`` is for groups whose run r shares its random streams (common random numbers:
    the same root seed and run index): the run indices are resampled *jointly*, one draw for both
    groups, so the interval reflects the pairing instead of treating the groups as independent
    (which would be conservative). It needs equal run counts.

    ``a`` is ``(runs_a, ...)`` and ``b`` ``(runs_b, ...)`` with the same trailing shape; the run
    counts may differ. Each resample draws ``runs_a`` runs of ``a`` and, independently, ``runs_b``
    runs of ``b`` with replacement and takes the difference of the two resample means (Efron &
    Tibshirani 1993, two-sample bootstrap, percentile interval). NaN entries are left out as in
    :func:`bootstrap_mean_ci`. Returns ``{"mean", "low", "high", "n_a", "n_b"}`` with the trailing
    shape; when every run of each group is equal the interval collapses onto the mean.
    """
    x = np.asarray(a, dtype=np.float64)
    y = np.asarray(b, dtype=np.float64)
    if x.ndim == 0 or y.ndim == 0 or x.shape[0] == 0 or y.shape[0] == 0:
        raise ValueError("bootstrap_diff_ci needs at least one run in each group")
    if x.shape[1:] != y.shape[1:]:
        raise ValueError(f"bootstrap_diff_ci: trailing shapes differ ({x.shape[1:]} vs {y.shape[1:]})")
    shape = x.shape[1:]
    if paired and x.shape[0] != y.shape[0]:
        raise ValueError(f"bootstrap_diff_ci: paired groups need equal runs ({x.shape[0]} vs {y.shape[0]})")
    shared = resample_counts(rng, x.shape[0], resamples) if paired else None

    def mean_and_boot(z: np.ndarray):
        flat = z.reshape(z.shape[0], -1)
        valid = ~np.isnan(flat)
        values = np.where(valid, flat, 0.0)
        n = valid.sum(axis=0)
        runs = flat.shape[0]
        weights = shared if paired else resample_counts(rng, runs, resamples)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = values.sum(axis=0) / n
            boot = (weights @ values) / (weights @ valid.astype(np.float64))
        return mean, boot, n

    mean_a, boot_a, n_a = mean_and_boot(x)
    mean_b, boot_b, n_b = mean_and_boot(y)
    mean = mean_a - mean_b
    boot = boot_a - boot_b
    tail = (1.0 - level) / 2.0
    with warnings.catch_warnings():  # a column with no valid run in either group stays NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        low, high = np.nanquantile(boot, [tail, 1.0 - tail], axis=0)
    return {
        "mean": np.asarray(mean).reshape(shape),
        "low": np.asarray(low).reshape(shape),
        "high": np.asarray(high).reshape(shape),
        "n_a": n_a.reshape(shape),
        "n_b": n_b.reshape(shape),
    }
