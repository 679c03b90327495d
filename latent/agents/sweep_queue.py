"""Prioritized sweeping's priority queue over pair indices, compiled: a tournament tree of fan-out
``FANOUT`` (issue 21: replaying a recorded run's queue operations, the binary heap it replaces took
104 to 141 ns per pop with its pushes, about half of the agent's cost per update; this tree 56 to 106).

**What it does (the spec; tests/test_sweep_queue.py checks it against a sorted list).** The queue
holds at most one entry per item ``0 <= i < n`` (a pair ``s * 4 + a``), each with a priority >= 0.

- :func:`push` ``(queue, i, p, ties)``: if ``i`` is not queued it enters with priority ``p``; if it
  is queued with a priority below ``p`` its priority becomes ``p``; otherwise nothing happens (a
  queued pair keeps the higher of its priorities). With ``ties = TIES_FIFO`` an entry or a raise
  counts as queueing ``i`` anew: it takes the next push stamp; a push that changes nothing does not.
- :func:`pop` ``(queue, ties, rng)``: removes and returns, among the items holding the highest
  queued priority, with ``TIES_INDEX`` the lowest item; with ``TIES_FIFO`` the one with the
  smallest stamp (queued first at its present priority); with ``TIES_RANDOM`` the ``int(u * n)``-th
  of the n tied items in ascending item order, ``u = rng.random()`` drawn only when n > 1.
  The queue must not be empty (:func:`is_empty`).

These are the rules of :mod:`latent.agents.prioritized` (``queue_ties``) and of the binary heap it
used before (the same pops in the same order, so the same runs bit for bit).

**How.** Level 0 holds one node per item (padded with empty nodes to a multiple of ``FANOUT``);
each level above holds one node per ``FANOUT`` nodes of the level below, up to a single root. A
node holds the highest priority among the items below it (``EMPTY`` if none), how many of them hold
it (``count``, for the random rule) and the smallest stamp among those (``stamp``, fifo). A push
walks up only while it raises or ties a node (most stop after a level or two); a pop walks down
from the root to the chosen item (at each level the first child holding the top priority, the
child whose count covers the j-th tied item, or the child holding the root's stamp), empties it
and recomputes its ancestors from their ``FANOUT`` children each: ``log_FANOUT(n)`` short scans
instead of a heap's ``log_2(n)`` data-dependent swaps.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from latent.common.jit import njit

TIES_INDEX, TIES_FIFO, TIES_RANDOM = 0, 1, 2
SHIFT = 3
FANOUT = 1 << SHIFT  # _max8 assumes 8
EMPTY = -1.0  # below every priority (priorities are absolute values)
SEQ = 0  # index into Queue.counts: the next push stamp
LAST_STAMP = np.iinfo(np.int64).max


class Queue(NamedTuple):
    pri: np.ndarray  # (nodes,) float64: the highest priority below each node, EMPTY if none
    count: np.ndarray  # (nodes,) int64: how many items below hold it (a queued item: 1)
    stamp: np.ndarray  # (nodes,) int64: the smallest push stamp among them (fifo only)
    offsets: np.ndarray  # (levels + 1,) int64: where each level starts in the node arrays; the root last
    counts: np.ndarray  # (1,) int64: SEQ


def level_sizes(n: int) -> list[int]:
    """The node count of each level for ``n`` items, leaves first, the root (1) last."""
    sizes = []
    while True:
        padded = -(-n // FANOUT) * FANOUT
        sizes.append(padded)
        n = padded // FANOUT
        if n == 1:
            return [*sizes, 1]


def allocate_queue(n: int) -> Queue:
    """An empty queue for items ``0 .. n - 1``."""
    if n < 1:
        raise ValueError(f"a queue needs at least one item, not {n}")
    sizes = level_sizes(n)
    offsets = np.concatenate(([0], np.cumsum(sizes))).astype(np.int64)
    nodes = int(offsets[-1])
    return Queue(
        pri=np.full(nodes, EMPTY),
        count=np.zeros(nodes, dtype=np.int64),
        stamp=np.zeros(nodes, dtype=np.int64),
        offsets=offsets,
        counts=np.zeros(1, dtype=np.int64),
    )


@njit(nogil=True, cache=True, inline="always")
def is_empty(queue) -> bool:
    return queue.pri[queue.offsets[-2]] == EMPTY


@njit(nogil=True, cache=True, inline="always")
def push(queue, item, priority, ties):
    """Queue ``item`` at ``priority`` or raise it there (see the module docstring)."""
    pri, count, stamp, offsets = queue.pri, queue.count, queue.stamp, queue.offsets
    if not priority > pri[item]:
        return
    k = queue.counts[SEQ]
    if ties == TIES_FIFO:
        queue.counts[SEQ] = k + 1
    pri[item] = priority
    count[item] = 1
    stamp[item] = k
    i = item
    for level in range(1, offsets.shape[0] - 1):
        i >>= SHIFT
        node = offsets[level] + i
        v = pri[node]
        if priority > v:
            pri[node] = priority
            count[node] = 1
            stamp[node] = k
        elif priority == v:  # item's earlier priority was below v, so it was not among the count
            count[node] += 1
        else:
            break


@njit(nogil=True, cache=True, inline="always")
def _max8(pri, first):
    """The highest of ``pri[first : first + 8]``, as a pairwise tree (depth 3, not a chain of 7):
    exact, as the priorities are never NaN nor -0.0 (absolute values, or EMPTY). Issue 21: prioritized
    sweeping (``last``, index rule, paper-blocking settings) 143 -> 126 CPU ns per update with it
    (benchmarks/throughput.py's queue rows, interleaved with main, 3 rounds, load 13)."""
    a = pri[first] if pri[first] > pri[first + 1] else pri[first + 1]
    b = pri[first + 2] if pri[first + 2] > pri[first + 3] else pri[first + 3]
    c = pri[first + 4] if pri[first + 4] > pri[first + 5] else pri[first + 5]
    d = pri[first + 6] if pri[first + 6] > pri[first + 7] else pri[first + 7]
    a = a if a > b else b
    c = c if c > d else d
    return a if a > c else c


@njit(nogil=True, cache=True, inline="always")
def pop(queue, ties, rng):
    """Remove and return the first item by the tie rule ``ties`` (see the module docstring)."""
    pri, count, stamp, offsets = queue.pri, queue.count, queue.stamp, queue.offsets
    levels = offsets.shape[0] - 1
    root = offsets[levels - 1]
    top = pri[root]
    want = stamp[root]
    j = 0
    if ties == TIES_RANDOM and count[root] > 1:
        j = int(rng.random() * count[root])
    i = 0
    for level in range(levels - 1, 0, -1):
        c = offsets[level - 1] + (i << SHIFT)
        if ties == TIES_INDEX:
            while pri[c] != top:
                c += 1
        elif ties == TIES_FIFO:
            while pri[c] != top or stamp[c] != want:
                c += 1
        else:
            while True:
                if pri[c] == top:
                    if j < count[c]:
                        break
                    j -= count[c]
                c += 1
        i = c - offsets[level - 1]
    item = i
    pri[item] = EMPTY
    count[item] = 0
    for level in range(1, levels):
        first = offsets[level - 1] + ((i >> SHIFT) << SHIFT)
        i >>= SHIFT
        best = _max8(pri, first)
        node = offsets[level] + i
        pri[node] = best
        if ties == TIES_RANDOM:
            n = 0
            for c in range(first, first + FANOUT):
                if pri[c] == best:
                    n += count[c]
            count[node] = n
        elif ties == TIES_FIFO:
            least = LAST_STAMP
            for c in range(first, first + FANOUT):
                if pri[c] == best:
                    least = min(least, stamp[c])
            stamp[node] = least
    return item
