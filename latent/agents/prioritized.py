"""Prioritized sweeping (Sutton & Barto 2018, section 8.4, page 170), compiled.

The book's boxed algorithm for a deterministic environment: the real transition enters a priority
queue when its priority ``|R + gamma max Q(S') - Q(S, A)|`` exceeds ``theta``; then up to
``planning_steps`` (n) pairs are popped and updated, each queueing its model predecessors whose
priority exceeds ``theta``. A pair already queued keeps the higher of its two priorities. As in
the book, there is no separate direct update: every Q-update comes off the queue, so a transition
whose priority never exceeds ``theta`` teaches nothing.

The book does not say which of equally high priorities pops first, and with alpha 1 and a
deterministic model exact ties are everywhere (every priority is a power of gamma times the
reward's change), so the rule decides results (issue 24). ``queue_ties``:

- ``random`` (default, as every other tie in the project): uniform among the pairs whose priority
  equals the highest queued, the ``int(u * n)``-th of the n in ascending pair index ``s * 4 + a``,
  ``u = plan_rng.random()`` drawn at the pop and only when n > 1;
- ``fifo``: the pair queued first at its present priority (a push that raises a queued pair's
  priority counts as queueing it anew), the order of a heap keyed by (priority, insertion counter)
  such as the common reproduction's (ShangtongZhang/reinforcement-learning-an-introduction,
  ``PriorityQueue``);
- ``index``: the lowest pair index first (the rule of every run before issue 24).

The predecessors of an updated pair are queued in ascending pair index (for ``fifo``, the order in
which they are counted as queued).

With ``sample`` or ``expected`` models it is Moore & Atkeson's (1993, "Prioritized sweeping:
reinforcement learning with less data and less time", Machine Learning 13) stochastic version:
every priority, the real pair's and its predecessors', is ``|expected target - Q|`` over the
model's distribution; the predecessors of a cell are the pairs with a counted outcome into it; the
update off the queue is a sample update (``sample``: a new ``plan_rng.random()``, drawn only for a
pair with more than one outcome) or an expected update (``expected``). The predecessors of a state
are looked for among its grid neighbours' pairs (``Segment.neighbours``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from latent.agents.compiled import acts_on_q, max4
from latent.agents.models import (
    Model,
    allocate_model,
    expected_target,
    leads_to,
    model_view,
    observe,
    outcome_target,
    slot_of,
)
from latent.common.constants import MODEL_CODES
from latent.common.constants import MODEL_LAST as LAST
from latent.common.constants import MODEL_SAMPLE as SAMPLE
from latent.common.jit import njit
from latent.run.loop import implements, learn

HEAP_SIZE, SEQ = 0, 1  # indices into State.counts
TIES_INDEX, TIES_FIFO, TIES_RANDOM = 0, 1, 2
TIE_CODES = {"index": TIES_INDEX, "fifo": TIES_FIFO, "random": TIES_RANDOM}
# The neighbour slots of Segment.neighbours (self, up, down, left, right) in ascending cell index.
ASCENDING_SLOTS = (1, 3, 0, 4, 2)


class Params(NamedTuple):
    alpha: float
    gamma: float
    epsilon: float
    planning_steps: int
    theta: float
    model_kind: int
    model_decay: float
    queue_ties: int


class State(NamedTuple):
    model: Model
    heap: np.ndarray  # (S * 4,) int32: an indexed max-heap over pairs
    heap_pos: np.ndarray  # (S * 4,) int64: a pair's place in the heap, -1 when not queued
    heap_pri: np.ndarray  # (S * 4,) float64: the priority at each heap place
    heap_key: (
        np.ndarray
    )  # (S * 4,) int64: the order among equal priorities at each place (the pair; fifo: its push count)
    tied: np.ndarray  # (S * 4,) int32: scratch, the pairs tied at the top (random)
    stack: np.ndarray  # (S * 4,) int64: scratch, heap places to visit (random)
    counts: np.ndarray  # (2,) int64: HEAP_SIZE, SEQ


def compiled_params(agent: str, p) -> Params:
    return Params(
        alpha=float(p.alpha),
        gamma=float(p.gamma),
        epsilon=float(p.epsilon),
        planning_steps=int(p.planning_steps),
        theta=float(p.theta),
        model_kind=MODEL_CODES[p.model],
        model_decay=float(p.model_decay),
        queue_ties=TIE_CODES[p.queue_ties],
    )


def allocate(n_states: int, params: Params) -> State:
    n_pairs = n_states * 4
    return State(
        model=allocate_model(n_states, params.model_kind),
        heap=np.empty(n_pairs, dtype=np.int32),
        heap_pos=np.full(n_pairs, -1, dtype=np.int64),
        heap_pri=np.zeros(n_pairs, dtype=np.float64),
        heap_key=np.zeros(n_pairs, dtype=np.int64),
        tied=np.empty(n_pairs, dtype=np.int32),
        stack=np.empty(n_pairs, dtype=np.int64),
        counts=np.zeros(2, dtype=np.int64),
    )


def model_arrays(state: State, params: Params, n_states: int):
    return model_view(state.model, params.model_kind != LAST)


@njit(nogil=True, cache=True, inline="always")
def _sift_up(heap, pos, pri, key, i, pair, priority, k):
    """Place (pair, priority, k) at heap place ``i`` or above it. Heap order: higher priority first;
    among equal priorities the lower key. ``pri`` and ``key`` are kept by heap place, beside
    ``heap``, so a comparison reads no pair-indexed array."""
    while i > 0:
        parent = (i - 1) >> 1
        if not (priority > pri[parent] or (priority == pri[parent] and k < key[parent])):
            break
        heap[i] = heap[parent]
        pri[i] = pri[parent]
        key[i] = key[parent]
        pos[heap[i]] = i
        i = parent
    heap[i] = pair
    pri[i] = priority
    key[i] = k
    pos[pair] = i


@njit(nogil=True, cache=True, inline="always")
def _sift_down(heap, pos, pri, key, size, i, pair, priority, k):
    """Place (pair, priority, k) at heap place ``i`` or below it (see :func:`_sift_up`)."""
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        other = child + 1
        if other < size and (pri[other] > pri[child] or (pri[other] == pri[child] and key[other] < key[child])):
            child = other
        if not (pri[child] > priority or (pri[child] == priority and key[child] < k)):
            break
        heap[i] = heap[child]
        pri[i] = pri[child]
        key[i] = key[child]
        pos[heap[i]] = i
        i = child
    heap[i] = pair
    pri[i] = priority
    key[i] = k
    pos[pair] = i


@njit(nogil=True, cache=True)
def _heap_push(heap, pos, pri, key, counts, fifo, size, pair, priority):
    """Insert into an indexed max-heap, or raise the priority of a pair already queued (a queued
    pair keeps the higher of its priorities). The key among equal priorities is the pair index, or
    with ``fifo`` the count of this push."""
    i = pos[pair]
    if i >= 0:
        if priority <= pri[i]:
            return size
    else:
        i = size
        size += 1
    if fifo:
        k = counts[SEQ]
        counts[SEQ] += 1
    else:
        k = np.int64(pair)
    _sift_up(heap, pos, pri, key, i, pair, priority, k)
    return size


@njit(nogil=True, cache=True)
def _heap_pop(heap, pos, pri, key, size):
    """Remove and return the first pair in heap order."""
    top = heap[0]
    pos[top] = -1
    size -= 1
    if size > 0:
        _sift_down(heap, pos, pri, key, size, 0, heap[size], pri[size], key[size])
    return top, size


@njit(nogil=True, cache=True)
def _heap_remove(heap, pos, pri, key, size, pair):
    """Remove ``pair`` from wherever it sits in the heap; returns the new size."""
    i = pos[pair]
    pos[pair] = -1
    size -= 1
    if i == size:
        return size
    last, priority, k = heap[size], pri[size], key[size]
    parent = (i - 1) >> 1
    if i > 0 and (priority > pri[parent] or (priority == pri[parent] and k < key[parent])):
        _sift_up(heap, pos, pri, key, i, last, priority, k)
    else:
        _sift_down(heap, pos, pri, key, size, i, last, priority, k)
    return size


@njit(nogil=True, cache=True)
def _select(values, n, j):
    """The ``j``-th smallest (0-based) of the distinct ``values[:n]``, in place (Hoare's selection)."""
    lo = 0
    hi = n - 1
    while lo < hi:
        pivot = values[(lo + hi) >> 1]
        i = lo
        k = hi
        while i <= k:
            while values[i] < pivot:
                i += 1
            while values[k] > pivot:
                k -= 1
            if i <= k:
                v = values[i]
                values[i] = values[k]
                values[k] = v
                i += 1
                k -= 1
        if j <= k:
            hi = k
        elif j >= i:
            lo = i
        else:
            break
    return values[j]


@njit(nogil=True, cache=True)
def _heap_pop_random(heap, pos, pri, key, size, tied, stack, rng):
    """Remove and return a pair drawn uniformly among those tied at the highest priority: the
    ``int(u * n)``-th of the n in ascending pair index, ``u = rng.random()`` drawn only if n > 1.
    The tied pairs are the places of the heap below the root that hold the top priority (a place's
    priority never exceeds its parent's, so they form a subtree holding the root)."""
    top_pri = pri[0]
    n = 0
    stack[0] = 0
    depth = 1
    while depth > 0:
        depth -= 1
        i = stack[depth]
        tied[n] = heap[i]
        n += 1
        child = 2 * i + 1
        if child < size and pri[child] == top_pri:
            stack[depth] = child
            depth += 1
        if child + 1 < size and pri[child + 1] == top_pri:
            stack[depth] = child + 1
            depth += 1
    if n == 1:
        return _heap_pop(heap, pos, pri, key, size)
    pair = _select(tied, n, int(rng.random() * n))
    return pair, _heap_remove(heap, pos, pri, key, size, pair)


acts_on_q(Params)


@implements(learn, Params)
def _learn(params, state, q, s, a, r, s2, terminal, t, rng, segment):
    m = state.model
    gamma = params.gamma
    theta = params.theta
    model_kind = params.model_kind
    observe(m, s, a, r, s2, terminal, t, False, model_kind, params.model_decay)
    pair = s * 4 + a
    if model_kind == LAST:
        target = r if terminal else r + gamma * max4(q, s2)
    else:  # Moore & Atkeson: the priority of the expected update over the model
        target = expected_target(m, q, pair, gamma, 0.0)
    heap, heap_pos, heap_pri, heap_key, counts = (
        state.heap,
        state.heap_pos,
        state.heap_pri,
        state.heap_key,
        state.counts,
    )
    fifo = params.queue_ties == TIES_FIFO
    heap_size = counts[HEAP_SIZE]
    priority = abs(target - q[s, a])
    if priority > theta:
        heap_size = _heap_push(heap, heap_pos, heap_pri, heap_key, counts, fifo, heap_size, pair, priority)
    n = 0
    while n < params.planning_steps and heap_size > 0:
        if params.queue_ties == TIES_RANDOM:
            p, heap_size = _heap_pop_random(heap, heap_pos, heap_pri, heap_key, heap_size, state.tied, state.stack, rng)
        else:
            p, heap_size = _heap_pop(heap, heap_pos, heap_pri, heap_key, heap_size)
        ps = p >> 2
        pa = p & 3
        if model_kind == LAST:
            ptarget = m.model_reward[p] if m.model_terminal[p] else m.model_reward[p] + gamma * max4(q, m.model_next[p])
        elif model_kind == SAMPLE:
            o = 0 if m.n_out[p] == 1 else slot_of(m, p, rng.random() * m.out_cum[p, m.n_out[p] - 1])
            ptarget = outcome_target(m, q, p, o, gamma, 0.0)
        else:
            ptarget = expected_target(m, q, p, gamma, 0.0)
        q[ps, pa] += params.alpha * (ptarget - q[ps, pa])
        n += 1
        value = max4(q, ps)
        for j in ASCENDING_SLOTS:
            y = segment.neighbours[ps, j]
            if y < 0:
                continue
            for b in range(4):
                pred = y * 4 + b
                if model_kind != LAST:
                    if leads_to(m, pred, ps):
                        pp = abs(expected_target(m, q, pred, gamma, 0.0) - q[y, b])
                        if pp > theta:
                            heap_size = _heap_push(
                                heap, heap_pos, heap_pri, heap_key, counts, fifo, heap_size, pred, pp
                            )
                elif m.seen[pred] and m.model_next[pred] == ps:
                    pt = m.model_reward[pred] if m.model_terminal[pred] else m.model_reward[pred] + gamma * value
                    pp = abs(pt - q[y, b])
                    if pp > theta:
                        heap_size = _heap_push(heap, heap_pos, heap_pri, heap_key, counts, fifo, heap_size, pred, pp)
    counts[HEAP_SIZE] = heap_size
    return n
