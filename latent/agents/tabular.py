"""Q-learning, Dyna-Q and Dyna-Q+: one family, compiled.

- ``q-learning``: Watkins's one-step tabular Q-learning (Sutton & Barto 2018, section 6.5,
  page 131), epsilon-greedy with ties among maximal actions broken uniformly at random.
- ``dyna-q``: tabular Dyna-Q (section 8.2, page 164): the direct Q-update, a model update
  (:mod:`latent.agents.models`), then ``planning_steps`` (k) Q-updates. ``planning_sample`` says how
  each planning (s, a) is drawn: ``"pairs"`` (default, the project's spec) uniformly over the pairs
  observed so far; ``"states"`` as in the book's box, a random previously observed state, then a
  random action previously taken in it (states with fewer tried actions are planned relatively
  more). With k = 0 it is Q-learning by construction (the same draws, the same updates).
- ``dyna-q+``: Dyna-Q with the exploration bonus ``kappa * sqrt(tau)`` added to the modelled reward
  in planning only (section 8.3, page 168), never in real updates or action choice. ``tau`` counts
  real steps since the pair was last tried, on a global clock that never resets. As the book's
  footnote allows, the untried actions of a visited state enter the model as leading back to the
  same state with reward 0, last tried at time 0 (as in the common reference implementation,
  ShangtongZhang/reinforcement-learning-an-introduction ``TimeModel``); timing them from the first
  visit instead weakens Dyna-Q+ markedly, so we do not.

Planning with a count model: ``sample`` draws one outcome from the pair's counts, reusing the
fractional part f of ``x = plan_rng.random() * n``, the draw that chose the pair (or, with
``planning_sample: states``, its action) among n candidates: uniform on [0, 1) given the pair, to
within n / 2**53, so a sample update costs no extra random number (this keeps it above 60% of
``last``'s updates/s). ``expected`` is the expected update over the counts (one update however
many outcomes it sums). Dyna-Q+'s bonus is added on top of the drawn or expected target.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from latent.agents.compiled import acts_on_q, max4, prefetch
from latent.agents.models import (
    N_OBSERVED,
    N_VISITED,
    Model,
    allocate_model,
    expected_target,
    last_target,
    model_view,
    observe,
    outcome_target,
    slot_of,
)
from latent.common.constants import MODEL_CODES
from latent.common.constants import MODEL_LAST as LAST
from latent.common.constants import MODEL_SAMPLE as SAMPLE
from latent.common.jit import njit
from latent.common.memory import zeros
from latent.run.loop import implements, learn


class Params(NamedTuple):
    alpha: float
    gamma: float
    epsilon: float
    planning_steps: int
    kappa: float
    plus: bool  # Dyna-Q+'s bonus and modelled untried actions
    model_based: bool  # False for Q-learning: no model, no planning
    sample_states: bool  # planning_sample "states"
    model_kind: int
    model_decay: float


# One observed pair's planning entry, in first-seen order (see :func:`plan`): the pair, its
# last-seen next cell (-1 when that cell is terminal) and reward. 16 bytes: one cache line read.
RECORD = np.dtype([("pair", np.int32), ("next", np.int32), ("reward", np.float64)], align=True)
PLAN_BATCH = 16  # planning draws taken ahead at most


class State(NamedTuple):
    model: Model
    record: np.ndarray  # (S * 4,) RECORD, entry i for the model's observed[i]; (1,) when unused
    record_of: np.ndarray  # (S * 4,) int32: the entry of each observed pair; (1,) when unused
    ahead: np.ndarray  # (PLAN_BATCH,) int64: the entries drawn ahead, in draw order
    ahead_u: np.ndarray  # (PLAN_BATCH,) float64: planning draws taken before the real update


def compiled_params(agent: str, p) -> Params:
    """The compiled scalars of ``agent`` from its :class:`latent.agents.params.AgentParams`."""
    return Params(
        alpha=float(p.alpha),
        gamma=float(p.gamma),
        epsilon=float(p.epsilon),
        planning_steps=int(p.planning_steps),
        kappa=float(p.kappa),
        plus=agent == "dyna-q+",
        model_based=agent != "q-learning",
        sample_states=p.planning_sample == "states",
        model_kind=MODEL_CODES[p.model],
        model_decay=float(p.model_decay),
    )


def allocate(n_states: int, params: Params) -> State:
    n_records = n_states * 4 if uses_record(params) else 1
    return State(
        model=allocate_model(n_states if params.model_based else 1, params.model_kind),
        record=zeros(n_records, RECORD),
        record_of=zeros(n_records, np.int32),
        ahead=np.zeros(PLAN_BATCH, dtype=np.int64),
        ahead_u=np.zeros(PLAN_BATCH, dtype=np.float64),
    )


def uses_record(params: Params) -> bool:
    """The packed planning entries serve Dyna-Q and Dyna-Q+ with the ``last`` model drawing pairs."""
    return params.model_based and params.model_kind == LAST and not params.sample_states


def model_arrays(state: State, params: Params, n_states: int):
    """What a recording shows of the model: see :func:`latent.agents.models.model_view`."""
    if not params.model_based:
        return np.full(n_states * 4, -1, dtype=np.int64), np.zeros(n_states * 4, dtype=np.int64), None, None
    return model_view(state.model, params.model_kind != LAST)


acts_on_q(Params)


@implements(learn, Params)
def _learn(params, state, q, s, a, r, s2, terminal, t, rng, segment):
    gamma = params.gamma
    alpha = params.alpha
    m = state.model
    pair = s * 4 + a
    entries = params.model_based and params.model_kind == LAST and not params.sample_states
    early = min(PLAN_BATCH, params.planning_steps) if entries else 0
    if early > 0:
        # The first planning draws of this step, taken now (nothing else draws from the planning
        # stream in between, so the same values in the same order): their entries are fetched while
        # the real update and the model's run. The entry index needs the number of observed pairs
        # after observe; the prefetch guesses it (one more when the pair is new), the update uses it.
        guess = m.counts[N_OBSERVED] + (0 if m.seen[pair] else 1)
        for j in range(early):
            u = rng.random()
            state.ahead_u[j] = u
            prefetch(state.record, int(u * guess), 0)
    target = r if terminal else r + gamma * max4(q, s2)
    q[s, a] += alpha * (target - q[s, a])
    if not params.model_based:
        return 1
    n_before = m.counts[N_OBSERVED]
    # A known pair whose outcome changes (the model's arrays are in cache: observe writes them next).
    changed = m.seen[pair] and (
        m.model_next[pair] != s2 or m.model_terminal[pair] != terminal or m.model_reward[pair] != r
    )
    observe(m, s, a, r, s2, terminal, t, params.plus, params.model_kind, params.model_decay)
    if entries:
        # Keep the planning entries equal to the model: new pairs (Dyna-Q+: with its untried ones)
        # get the next entries; a changed pair's entry is rewritten (unchanged ones are not touched).
        record = state.record
        for i in range(n_before, m.counts[N_OBSERVED]):
            p = m.observed[i]
            state.record_of[p] = i
            record[i].pair = p
            record[i].next = -1 if m.model_terminal[p] else m.model_next[p]
            record[i].reward = m.model_reward[p]
        if changed:
            i = state.record_of[pair]
            record[i].next = -1 if terminal else s2
            record[i].reward = r
        plan_records(params, state, q, t, rng, params.planning_steps, m.counts[N_OBSERVED], early)
    else:
        plan(params, state, q, t, rng, params.planning_steps)
    return 1 + params.planning_steps


@njit(nogil=True, cache=True, inline="always")
def plan(params, state, q, t, rng, n):
    """``n`` planning updates from the model (the loop of Tabular Dyna-Q, p. 164, step (f)), at time
    ``t`` (Dyna-Q+'s tau); draws from the planning stream ``rng`` only. ``learn`` calls it with
    ``n = planning_steps`` after every real step; :mod:`latent.tasks.phases` calls it alone for the
    offline replay of a phased task (Russek et al. 2017's replay after a notification)."""
    gamma = params.gamma
    alpha = params.alpha
    m = state.model
    model_kind = params.model_kind
    n_observed = m.counts[N_OBSERVED]
    n_visited = m.counts[N_VISITED]
    if model_kind == LAST and not params.sample_states:
        plan_records(params, state, q, t, rng, n, n_observed, 0)
        return
    for _ in range(n):
        if params.sample_states:  # the book's box: a random observed state, then a random tried action
            ps = m.visit_order[int(rng.random() * n_visited)]
            x = rng.random() * m.n_tried[ps]
            pa = m.tried[ps, int(x)]
            p = ps * 4 + pa
        else:  # uniformly over the observed (s, a) pairs
            x = rng.random() * n_observed
            p = m.observed[int(x)]
            ps = p >> 2
            pa = p & 3
        bonus = params.kappa * np.sqrt(float(t - m.last_tried[p])) if params.plus else 0.0
        if model_kind == LAST:
            ptarget = last_target(m, q, p, gamma, bonus)
        elif model_kind == SAMPLE:
            # The outcome reuses the fraction of the draw that chose the pair (uniform on [0, 1)
            # given the pair): no extra random number.
            o = slot_of(m, p, (x - int(x)) * m.out_cum[p, m.n_out[p] - 1])
            ptarget = outcome_target(m, q, p, o, gamma, bonus)
        else:
            ptarget = expected_target(m, q, p, gamma, bonus)
        q[ps, pa] += alpha * (ptarget - q[ps, pa])


@njit(nogil=True, cache=True, inline="always")
def plan_records(params, state, q, t, rng, n, n_observed, drawn):
    """:func:`plan`'s loop for the ``last`` model drawing pairs, from the packed entries, with the
    same draws and arithmetic in the same order (so bit for bit the same values).

    A planning update reads a random observed pair's entry and two random Q rows; in a large maze
    (working set beyond the per-core L2) each is a cache miss, and one update's misses depend on
    each other (entry -> next cell -> its Q row). The draws of ``n`` updates depend only on the
    planning stream and on the observed pairs, which planning does not change, so up to
    :data:`PLAN_BATCH` entries are drawn first (one ``rng.random()`` each, in order, as the plain
    loop draws them), their entries and then their Q rows prefetched, and only then updated one
    after another: the misses of a batch overlap. An entry's next is -1 at a terminal cell, so its
    target is ``last_target``'s expression (reward plus bonus, plus gamma max Q(next) otherwise).
    The first ``drawn`` draws (at most one batch) were taken by ``learn`` before its real update and
    wait in ``state.ahead_u``.
    """
    gamma = params.gamma
    alpha = params.alpha
    m = state.model
    record = state.record
    ahead = state.ahead
    done = 0
    while done < n:
        batch = min(PLAN_BATCH, n - done)
        done += batch
        for j in range(batch):
            u = state.ahead_u[j] if j < drawn else rng.random()
            i = int(u * n_observed)
            ahead[j] = i
            prefetch(record, i, 0)
        drawn = 0
        for j in range(batch):
            e = record[ahead[j]]
            ps = e.pair >> 2
            prefetch(q, ps, 0)
            prefetch(q, ps, 3)  # a 32-byte row may straddle two lines
            if e.next >= 0:
                prefetch(q, e.next, 0)
                prefetch(q, e.next, 3)
            if params.plus:
                prefetch(m.last_tried, e.pair, 0)
        for j in range(batch):
            e = record[ahead[j]]
            p = e.pair
            ps = p >> 2
            pa = p & 3
            bonus = params.kappa * np.sqrt(float(t - m.last_tried[p])) if params.plus else 0.0
            pr = e.reward + bonus
            ptarget = pr if e.next < 0 else pr + gamma * max4(q, e.next)
            q[ps, pa] += alpha * (ptarget - q[ps, pa])
