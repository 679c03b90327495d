"""The learned world model of the model-based agents (Dyna-Q, Dyna-Q+, prioritized sweeping), compiled.

Models (:data:`latent.common.constants.MODELS`): ``last`` keeps one outcome per pair
(``model_next``, ``model_reward``, ``model_terminal``); ``sample`` and ``expected`` keep up to 5
outcome slots per pair (``out_next``, ``out_reward``, ``out_terminal``, ``out_count``, ``n_out``:
S x 4 x 5, filled in first-seen order, allocated once per run). An outcome is drawn in proportion
to the counts as the first slot i with ``u < counts[0] + ... + counts[i]`` (running sums in slot
order, ``out_cum``; the last slot if rounding leaves none), ``u = f * total`` with ``total`` the
sum of all counts. A pair with one outcome computes its target with ``last``'s very expression, so
in a world with one outcome per pair the three models give the same run bit for bit.

Besides the outcomes the model lists what was observed, for the planning draws: the observed pairs
in first-seen order (``observed``), the visited states in first-visit order (``visit_order``), and
the actions tried in each state in first-tried order (``tried``, ``n_tried``); ``last_tried`` is
the step at which each pair was last tried (Dyna-Q+'s tau).

The model (``model``, for dyna-q, dyna-q+ and prioritized-sweeping; the paper's future-work
question, section 6: "the use of a probabilistic approach in determining hypothetical experiences
in Dyna would probably yield more efficient results"):

- ``"last"`` (default): the last observed outcome (next cell, reward, terminal) of each pair, the
  book's deterministic model (pages 164, 170).
- ``"sample"``: a count model, a *distribution model* in the book's sense (section 8.1, page 159).
  Each planning update draws one outcome from the pair's observed frequencies: a *sample update*
  (section 8.5, page 172).
- ``"expected"``: each planning update is the *expected update* over the observed distribution,
  ``Q(s,a) += alpha * (sum_o p(o|s,a) * (r_o + gamma * max_b Q(s'_o, b)) - Q(s,a))``, with no
  bootstrap from a terminal outcome (section 8.5, page 172, Fig 8.7's comparison). It counts as one
  Q-update however many outcomes it sums.

An outcome is keyed by the cell it leads to; its reward and terminal flag are the last seen on
entering that cell (in these worlds both are functions of the cell entered and the episode's
reward phase). A grid pair has at most 5 outcomes (its 4 neighbours and staying put). With one
observed outcome, ``sample`` and ``expected`` do exactly what ``last`` does (no random number is
drawn), so in a deterministic world without a switch all three give the same run bit for bit.
Dyna-Q+'s bonus is added on top of the drawn or expected target. Its modelled untried actions
(stay put, reward 0) are one outcome of count 1, discarded at the pair's first real visit.
Prioritized sweeping with ``sample`` or ``expected`` is Moore & Atkeson's (1993, "Prioritized
sweeping: reinforcement learning with less data and less time", Machine Learning 13) stochastic
version: every priority, the real pair's and its predecessors', is ``|expected target - Q|`` over
the model's distribution; the predecessors of a cell are the pairs with a counted outcome into it;
the update off the queue is a sample update (``sample``) or an expected update (``expected``).

``model_decay`` (d in (0, 1], default 1 = plain counts): on each real visit of a pair its counts
are multiplied by d before the new outcome counts 1, so an outcome last seen n visits of that pair
ago weighs d**n. In a world that changes at the switch (blocking, shortcut), a pair whose outcome
changed and that had been visited n times before it predicts the new outcome, after m visits since
the switch, with probability m / (n + m) when d = 1 (one half only once m = n: a long-used path
is forgotten as slowly as it was learnt) and 1 - d**m when d < 1 and n is large; pairs the agent no longer visits
keep their old distribution whatever d is (Dyna-Q+'s bonus is what sends the agent back to them).
It has no effect on ``last``, so giving it there is an error.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from latent.agents.compiled import max4
from latent.common.constants import MAX_OUTCOMES
from latent.common.constants import MODEL_LAST as LAST
from latent.common.jit import njit
from latent.common.memory import zeros

# Indices into the model's int64 ``counts``.
N_OBSERVED, N_VISITED = 0, 1


class Model(NamedTuple):
    seen: np.ndarray  # (S * 4,) bool
    model_next: np.ndarray  # (S * 4,) int32
    model_reward: np.ndarray  # (S * 4,) float64
    model_terminal: np.ndarray  # (S * 4,) bool
    last_tried: np.ndarray  # (S * 4,) int64
    observed: np.ndarray  # (S * 4,) int32
    visited: np.ndarray  # (S,) bool
    visit_order: np.ndarray  # (S,) int32
    tried: np.ndarray  # (S, 4) int8
    n_tried: np.ndarray  # (S,) int8
    out_next: np.ndarray  # (S * 4, 5) int32; (1, 5) for last
    out_reward: np.ndarray  # (S * 4, 5) float64
    out_terminal: np.ndarray  # (S * 4, 5) bool
    out_count: np.ndarray  # (S * 4, 5) float64
    out_cum: np.ndarray  # (S * 4, 5) float64, inf where unused
    n_out: np.ndarray  # (S * 4,) int8
    counts: np.ndarray  # (2,) int64: N_OBSERVED, N_VISITED


def allocate_model(n_states: int, model_kind: int) -> Model:
    """An empty model over ``n_states`` states; the count arrays are (1, 5) stubs for ``last``. The
    per-pair arrays are on huge pages where they are large (:func:`latent.common.memory.zeros`)."""
    n_pairs = n_states * 4
    n_slotted = n_pairs if model_kind != LAST else 1
    return Model(
        seen=zeros(n_pairs, np.bool_),
        model_next=zeros(n_pairs, np.int32),
        model_reward=zeros(n_pairs, np.float64),
        model_terminal=zeros(n_pairs, np.bool_),
        last_tried=zeros(n_pairs, np.int64),
        observed=zeros(n_pairs, np.int32),
        visited=np.zeros(n_states, dtype=np.bool_),
        visit_order=np.empty(n_states, dtype=np.int32),
        tried=np.empty((n_states, 4), dtype=np.int8),
        n_tried=np.zeros(n_states, dtype=np.int8),
        out_next=np.full((n_slotted, MAX_OUTCOMES), -1, dtype=np.int32),
        out_reward=np.zeros((n_slotted, MAX_OUTCOMES), dtype=np.float64),
        out_terminal=np.zeros((n_slotted, MAX_OUTCOMES), dtype=np.bool_),
        out_count=np.zeros((n_slotted, MAX_OUTCOMES), dtype=np.float64),
        out_cum=np.full((n_slotted, MAX_OUTCOMES), np.inf),
        n_out=np.zeros(n_slotted, dtype=np.int8),
        counts=np.zeros(2, dtype=np.int64),
    )


def model_view(model: Model, counted: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """(next cell of each pair, -1 where unknown; step last tried; outcome cells and counts or None)."""
    return (
        np.where(model.seen, model.model_next.astype(np.int64), -1),
        model.last_tried,
        model.out_next if counted else None,
        model.out_count if counted else None,
    )


@njit(nogil=True, cache=True, inline="always")
def observe(m, s, a, r, s2, terminal, t, plus, model_kind, model_decay):
    """Enter the real transition of step ``t`` into the model.

    With ``plus`` (Dyna-Q+, book footnote p. 168) the untried actions of a state visited for the
    first time enter the model as leading back to it with reward 0, last tried at time 0; the first
    real visit of such a pair drops that modelled stay-put outcome from a count model.
    """
    pair = s * 4 + a
    n_observed = m.counts[N_OBSERVED]
    if not m.visited[s]:
        m.visit_order[m.counts[N_VISITED]] = s
        m.counts[N_VISITED] += 1
        if plus:
            for b in range(4):
                other_pair = s * 4 + b
                if not m.seen[other_pair]:
                    m.seen[other_pair] = True
                    m.model_next[other_pair] = s
                    m.model_reward[other_pair] = 0.0
                    m.model_terminal[other_pair] = False
                    m.last_tried[other_pair] = 0
                    m.observed[n_observed] = other_pair
                    n_observed += 1
                    m.tried[s, m.n_tried[s]] = b
                    m.n_tried[s] += 1
                    if model_kind != LAST:
                        m.out_next[other_pair, 0] = s
                        m.out_reward[other_pair, 0] = 0.0
                        m.out_terminal[other_pair, 0] = False
                        m.out_count[other_pair, 0] = 1.0
                        m.out_cum[other_pair, 0] = 1.0
                        m.n_out[other_pair] = 1
    m.visited[s] = True
    if not m.seen[pair]:
        m.seen[pair] = True
        m.observed[n_observed] = pair
        n_observed += 1
        m.tried[s, m.n_tried[s]] = a
        m.n_tried[s] += 1
    m.counts[N_OBSERVED] = n_observed
    if model_kind != LAST:
        if m.last_tried[pair] == 0:  # the first real visit drops Dyna-Q+'s modelled stay-put
            m.n_out[pair] = 0
        n = m.n_out[pair]
        slot = n
        for i in range(n):
            if model_decay != 1.0:
                m.out_count[pair, i] *= model_decay
            if m.out_next[pair, i] == s2:
                slot = i
        if slot == n:
            if n == MAX_OUTCOMES:
                raise ValueError("a pair has more than 5 outcomes: the world left the grid's neighbourhood")
            m.out_next[pair, n] = s2
            m.out_count[pair, n] = 0.0
            n += 1
            m.n_out[pair] = n
        m.out_count[pair, slot] += 1.0
        m.out_reward[pair, slot] = r
        m.out_terminal[pair, slot] = terminal
        acc = 0.0
        for i in range(n):
            acc += m.out_count[pair, i]
            m.out_cum[pair, i] = acc
    m.model_next[pair] = s2
    m.model_reward[pair] = r
    m.model_terminal[pair] = terminal
    m.last_tried[pair] = t


@njit(nogil=True, cache=True, inline="always")
def last_target(m, q, p, gamma, bonus):
    """``r + bonus + gamma max Q(s')`` of pair ``p``'s last-seen outcome (no bootstrap at a terminal)."""
    pr = m.model_reward[p] + bonus
    return pr if m.model_terminal[p] else pr + gamma * max4(q, m.model_next[p])


@njit(nogil=True, cache=True, inline="always")
def slot_of(m, p, u):
    """The outcome slot of pair ``p`` at ``u`` in [0, total count): the first running sum above it."""
    o = int(m.out_cum[p, 0] <= u) + int(m.out_cum[p, 1] <= u) + int(m.out_cum[p, 2] <= u) + int(m.out_cum[p, 3] <= u)
    return min(o, m.n_out[p] - 1)


@njit(nogil=True, cache=True, inline="always")
def outcome_target(m, q, p, o, gamma, bonus):
    pr = m.out_reward[p, o] + bonus
    return pr if m.out_terminal[p, o] else pr + gamma * max4(q, m.out_next[p, o])


@njit(nogil=True, cache=True, inline="always")
def expected_target(m, q, p, gamma, bonus):
    """sum_o p(o) * (r_o + gamma * max Q(s'_o)) + bonus; one outcome: ``last``'s expression."""
    n = m.n_out[p]
    if n == 1:
        return outcome_target(m, q, p, 0, gamma, bonus)
    total = m.out_cum[p, n - 1]
    acc = 0.0
    for i in range(n):
        v = m.out_reward[p, i] if m.out_terminal[p, i] else m.out_reward[p, i] + gamma * max4(q, m.out_next[p, i])
        acc += (m.out_count[p, i] / total) * v
    return acc + bonus


@njit(nogil=True, cache=True, inline="always")
def leads_to(m, p, s):
    """True when a count model has an outcome of pair ``p`` into state ``s``."""
    for i in range(m.n_out[p]):
        if m.out_next[p, i] == s:
            return True
    return False
