"""The greedy walk of :func:`latent.analysis.revaluation.greedy_walk`, compiled, for the phased
runs (:mod:`latent.tasks.run`), which take it after every trial.

The same rule, step for step: from ``start`` take ``table[s, argmax(q[s])]`` (the first of the tied
maxima, numpy's ``argmax``, which numba's ``np.argmax`` reproduces, NaN included: the first NaN);
stop with the move count when the cell is ``target``; stop with -1 on a cell already walked (a
loop) or an exit (a cell every action leaves in place), or after ``table.shape[0]`` moves.
tests/test_phased.py checks it equal to the Python walk over random values and tables.
"""

from __future__ import annotations

import numpy as np

from latent.common.jit import njit


@njit(nogil=True, cache=True)
def greedy_moves(q, table, start, target):
    """Moves of the greedy walk from ``start`` until it enters ``target``; -1 if it never does."""
    n = table.shape[0]
    seen = np.zeros(n, dtype=np.bool_)
    s = start
    seen[s] = True
    moves = 0
    for _ in range(n):
        s = table[s, np.argmax(q[s])]
        if s == target:
            return moves + 1
        if seen[s]:
            return -1
        stays = True
        for a in range(table.shape[1]):
            if table[s, a] != s:
                stays = False
                break
        if stays:
            return -1
        seen[s] = True
        moves += 1
    return -1
