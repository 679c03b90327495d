"""The bootstrap's shortcuts give the same floats as the plain expressions (issue 21).

:func:`latent.analysis.stats._nan_mean_resampled` takes each resample's run count from a row sum of
the weights when no value is NaN, instead of ``weights @ valid``: exact because the weights are
integer counts. These tests compare it, bit for bit, with the general expression on
resample-count weights of :func:`latent.analysis.stats.resample_counts`.
"""

from __future__ import annotations

import warnings

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from latent.analysis.stats import _nan_mean_resampled, _quantiles, resample_counts


def _plain(weights: np.ndarray, x: np.ndarray) -> np.ndarray:
    valid = ~np.isnan(x)
    with np.errstate(invalid="ignore", divide="ignore"):
        return (weights @ np.where(valid, x, 0.0)) / (weights @ valid.astype(np.float64))


@settings(max_examples=25, deadline=None)
@given(
    runs=st.integers(1, 60),
    columns=st.integers(0, 40),
    resamples=st.integers(1, 300),
    seed=st.integers(0, 2**32 - 1),
    nan=st.booleans(),
)
def test_nan_mean_resampled_is_the_plain_expression(runs, columns, resamples, seed, nan):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(runs, columns)) * 10.0 ** rng.integers(-3, 6)
    if nan and x.size:
        x[rng.random(x.shape) < 0.2] = np.nan
    weights = resample_counts(rng, runs, resamples)
    fast, plain = _nan_mean_resampled(weights, x), _plain(weights, x)
    assert fast.shape == plain.shape
    assert fast.tobytes() == plain.tobytes()


def test_counts_are_exact_row_sums():
    """Hand-checked case: 3 runs, every resample holds 3 picks, the means are the weighted ones."""
    weights = np.array([[3.0, 0.0, 0.0], [1.0, 1.0, 1.0], [0.0, 2.0, 1.0]])
    x = np.array([[1.0], [2.0], [4.0]])
    assert _nan_mean_resampled(weights, x)[:, 0].tolist() == [1.0, 7.0 / 3.0, 8.0 / 3.0]


@settings(max_examples=20, deadline=None)
@given(rows=st.integers(1, 400), columns=st.integers(1, 3), seed=st.integers(0, 2**32 - 1), nan=st.booleans())
def test_quantiles_are_numpys(rows, columns, seed, nan):
    """:func:`latent.analysis.stats._quantiles` (one column: the 1-D path) is ``np.quantile`` over
    axis 0, bit for bit (``np.nanquantile`` with NaN)."""
    rng = np.random.default_rng(seed)
    boot = rng.normal(size=(rows, columns)).round(int(rng.integers(0, 4)))  # rounding makes ties
    if nan:
        boot[rng.random(boot.shape) < 0.1] = np.nan
    qs = (0.025, 0.975)
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # an all-NaN column
        expected = (np.nanquantile if nan else np.quantile)(boot, qs, axis=0)
        got = _quantiles(boot, qs, has_nan=nan)
    assert got.shape == expected.shape
    assert got.tobytes() == expected.tobytes()
