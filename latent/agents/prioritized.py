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
which they are counted as queued). The queue is :mod:`latent.agents.sweep_queue` (a tournament
tree over the pairs; it pops what the binary heap of earlier versions popped, rule for rule).

With ``sample`` or ``expected`` models it is Moore & Atkeson's (1993, "Prioritized sweeping:
reinforcement learning with less data and less time", Machine Learning 13) stochastic version:
every priority, the real pair's and its predecessors', is ``|expected target - Q|`` over the
model's distribution; the predecessors of a cell are the pairs with a counted outcome into it; the
update off the queue is a sample update (``sample``: a new ``plan_rng.random()``, drawn only for a
pair with more than one outcome) or an expected update (``expected``).

The predecessors of a state are the pairs of its neighbours (``Segment.neighbours``, the same in
every segment of a run) whose model leads into it. Rather than scanning those 20 pairs after every
update, each state keeps the list of its predecessors in ascending pair index (``State.preds``),
changed when the real step changes the model: with ``last`` a pair leaves the list of the state
it led to and joins the list of the one it now leads to; a count model's outcomes only accumulate,
so a pair joins a state's list at its first outcome into it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from latent.agents.compiled import acts_on_q, max4
from latent.agents.models import (
    Model,
    allocate_model,
    expected_target,
    model_view,
    observe,
    outcome_target,
    slot_of,
)
from latent.agents.sweep_queue import TIES_FIFO, TIES_INDEX, TIES_RANDOM, Queue, allocate_queue, is_empty, pop, push
from latent.common.constants import MODEL_CODES
from latent.common.constants import MODEL_LAST as LAST
from latent.common.constants import MODEL_SAMPLE as SAMPLE
from latent.common.jit import njit
from latent.run.loop import implements, learn

TIE_CODES = {"index": TIES_INDEX, "fifo": TIES_FIFO, "random": TIES_RANDOM}
MAX_PREDS = 20  # 4 actions of each of the 5 neighbour slots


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
    queue: Queue  # over the pairs s * 4 + a (latent.agents.sweep_queue)
    preds: np.ndarray  # (S, MAX_PREDS) int32: each state's model predecessors, ascending pair index
    n_preds: np.ndarray  # (S,) int64: how many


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
    return State(
        model=allocate_model(n_states, params.model_kind),
        queue=allocate_queue(n_states * 4),
        preds=np.empty((n_states, MAX_PREDS), dtype=np.int32),
        n_preds=np.zeros(n_states, dtype=np.int64),
    )


def model_arrays(state: State, params: Params, n_states: int):
    return model_view(state.model, params.model_kind != LAST)


@njit(nogil=True, cache=True, inline="always")
def _link(state, segment, cell, pair):
    """List ``pair`` among ``cell``'s predecessors (kept in ascending pair index), if its state is
    one of the cell's neighbours (where the predecessors are looked for)."""
    y = pair >> 2
    for j in range(segment.neighbours.shape[1]):
        if segment.neighbours[cell, j] == y:
            preds = state.preds
            n = state.n_preds[cell]
            if n == MAX_PREDS:
                raise ValueError("a state has more than 20 model predecessors")
            i = n
            while i > 0 and preds[cell, i - 1] > pair:
                preds[cell, i] = preds[cell, i - 1]
                i -= 1
            preds[cell, i] = pair
            state.n_preds[cell] = n + 1
            return


@njit(nogil=True, cache=True, inline="always")
def _unlink(state, cell, pair):
    """Drop ``pair`` from ``cell``'s predecessors, if listed."""
    preds = state.preds
    n = state.n_preds[cell]
    found = False
    for i in range(n):
        if found:
            preds[cell, i - 1] = preds[cell, i]
        elif preds[cell, i] == pair:
            found = True
    if found:
        state.n_preds[cell] = n - 1


acts_on_q(Params)


@implements(learn, Params)
def _learn(params, state, q, s, a, r, s2, terminal, t, rng, segment):
    m = state.model
    gamma = params.gamma
    theta = params.theta
    model_kind = params.model_kind
    pair = s * 4 + a
    was_seen = m.seen[pair]
    old_next = m.model_next[pair]
    old_outcomes = m.n_out[pair] if model_kind != LAST else 0
    observe(m, s, a, r, s2, terminal, t, False, model_kind, params.model_decay)
    if model_kind == LAST:  # the predecessor lists follow the model: pair now leads to s2 only
        if not was_seen or old_next != s2:
            if was_seen:
                _unlink(state, old_next, pair)
            _link(state, segment, s2, pair)
    elif m.n_out[pair] > old_outcomes:  # a count model's outcomes only accumulate: a first one into s2
        _link(state, segment, s2, pair)
    if model_kind == LAST:
        target = r if terminal else r + gamma * max4(q, s2)
    else:  # Moore & Atkeson: the priority of the expected update over the model
        target = expected_target(m, q, pair, gamma, 0.0)
    queue = state.queue
    ties = params.queue_ties
    priority = abs(target - q[s, a])
    if priority > theta:
        push(queue, pair, priority, ties)
    n = 0
    while n < params.planning_steps and not is_empty(queue):
        p = pop(queue, ties, rng)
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
        preds = state.preds
        for x in range(state.n_preds[ps]):
            pred = preds[ps, x]
            y = pred >> 2
            b = pred & 3
            if model_kind == LAST:
                pt = m.model_reward[pred] if m.model_terminal[pred] else m.model_reward[pred] + gamma * value
            else:
                pt = expected_target(m, q, pred, gamma, 0.0)
            pp = abs(pt - q[y, b])
            if pp > theta:
                push(queue, pred, pp, ties)
    return n
