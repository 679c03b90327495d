"""Successor-representation (SR) agents, compiled: ``sr-td``, ``sr-dyna`` and ``sr-mb`` (Russek, Momennejad,
Botvinick, Gershman & Daw 2017, "Predictive representations can link model-based reinforcement
learning to model-free mechanisms", PLoS Comput Biol 13(9): e1005768; the SR: Dayan 1993).

**What the agent holds.** ``M`` (4S x S): ``M[(s, a), x]`` estimates the expected discounted number
of entries into cell x after taking a in s, counted from the next cell on (in these mazes the
reward is paid on entering a cell), ``sum_{t >= 1} gamma^(t-1) 1[s_t = x]``; ``w`` (S): the reward
for entering each cell. The action values are ``Q(s, a) = sum_x M[(s, a), x] w[x]``. Both start at
0 (nothing is known). Russek et al.'s SR-Dyna keeps its SR over state-action pairs (their Methods,
"SR-Dyna"; the authors' code, evanrussek/Predictive-Representations-PLOS-CB-2017,
``agents/model_SRDYNA.m``, a matrix ``H`` over pairs); so does our ``sr-td``, so that SR-Dyna with
no replay *is* SR-TD (the paper's SR-TD is over states and chooses actions by a one-step look-ahead
through the world's known transitions, ``agents/model_SRTD.m`` ``modeleval``; ours is handed no
transition table).

**The real step** ``(s, a) -> s'`` (SR-TD's update, Russek et al. Methods; ``sarsa_update`` in
``model_SRDYNA.m``), in this order:

1. ``M[(s, a), x] += alpha (1[x = s'] + gamma sum_b pi(b | s') M[(s', b), x] - M[(s, a), x])`` for
   every x, with no ``gamma`` term when s' is terminal. ``pi`` is the agent's own epsilon-greedy
   policy in s' under the current Q: ``epsilon / 4`` for each action plus ``(1 - epsilon) / g`` for
   each of the g maximal ones (ties share the greedy mass, as acting breaks them uniformly). This is
   the expected form of the authors' SARSA update, which uses the action actually taken next: the
   loop's contract learns before the next action is drawn, and the expectation draws nothing.
   Computed as ``acc = c0 M[(s',0),x] + c1 M[(s',1),x] + c2 M[(s',2),x] + c3 M[(s',3),x]`` (left to
   right, ``c_b = gamma pi(b | s')``), ``target = acc + 1[x = s']``; column x reads only column x,
   so a self-loop (s' = s) reads the row's old value.
2. ``Q(s, a)`` recomputed as the dot product ``sum_x M[(s, a), x] w[x]`` (x = 0, 1, ... in order).
3. ``w[s'] += alpha_w (r - w[s'])``: the reward weights learn the reward of entering s' from the
   reward prediction error, as the authors' direct-reward variant (``agents/model_Qsr_r.m``
   ``w_update``, over pairs there; the READ ME's "SR-TD with direct learning of the reward function
   for weights"); their main SR-TD instead moves w by a value TD error along the normalised SR row
   (``model_SRTD.m`` ``w_update``). When ``w[s']`` changed, every Q with ``M[(s, a), s'] != 0`` is
   recomputed as in step 2 (for the others the product is unchanged, bit for bit).

So ``q`` always holds ``M w`` exactly as step 2 computes it, and ``values`` has nothing to do.

**Replay** (``sr-dyna``, k = ``planning_steps``): the real transition enters a memory of the last
outcome of each pair (:mod:`latent.agents.models`, the ``last`` model: Russek's code samples the
pair uniformly among the experienced ones and then, with probability about 0.993, its most recent
sample, ``dyna_update``); then k times: a pair is drawn uniformly among the observed ones,
``p = observed[floor(u * n)]`` with ``u`` from the planning stream (first-seen order, as Dyna-Q's
``pairs``), and its row gets step 1 with the greedy policy (epsilon = 0: the mean of the rows of the
maximal actions of s'), the authors' ``qlearn_update`` (which takes the unique greedy action, or
the recorded next action on a tie; we average the tied rows and draw nothing), then step 2. Replay
updates M only; w learns from real steps only. With k = 0 the agent is ``sr-td`` bit for bit (the
same draws and arithmetic: ``tests/test_successor.py``).

**SR-MB** (``sr-mb``; Russek et al.'s SR-MB, ``agents/model_SRMB.m``: a learned one-step model and
policy, ``M = inv(I - gamma T)`` rebuilt from them, ``buildT`` / ``buildM``). Each real step:

1. the transition enters the ``last`` model (the next cell and terminal flag of each tried pair);
2. step 3 above (w);
3. M is recomputed when the model changed (a new pair, or a pair with a new outcome) or the policy
   did: the agent's epsilon-greedy policy of the current Q, represented by each cell's set of maximal
   actions (a 4-bit mask), compared with the masks the last recomputation used. The recomputation:
   ``P_pi[x, y] = sum_b pi(b | x) 1[(x, b) tried and leads to y]`` (an untried pair contributes
   nothing: its mass ends the walk, so its row of M is 0 and its Q 0, as before anything is learnt;
   the terminal cells have no tried pairs, the agent never acts there), ``A = I - gamma P_pi``,
   ``N = inv(A)`` by Gauss-Jordan elimination without pivoting (row k divided by its pivot, then
   ``f = A[i, k]`` times row k subtracted from every other row with ``f != 0``, columns in order; A is
   strictly diagonally dominant by rows, ``|A_xx| - sum_{y != x} |A_xy| >= 1 - gamma``, and so is
   every Schur complement, so no pivot is zero), then ``M[(s, a)] = N[next(s, a)]`` for every tried
   pair and Q = M w recomputed for them (step 2's dot product).

The authors' SR-MB knows the grid's geometry and learns only which moves are blocked, learns the
policy as a running average of the actions taken (``p_alpha``), and evaluates actions by a one-step
look-ahead on V = M w; ours learns the whole one-step model from experience, uses the policy it acts
with, and keeps M over pairs like the other SR agents. M here is the SR of the policy of the Q
before the recomputation: one step of policy iteration per real step, repeated while the greedy
sets keep changing.

**Counts.** ``updates`` counts SR row updates: 1 per real step plus k replayed ones for sr-td and
sr-dyna (the w update and the Q recomputations are not counted); for sr-mb the rows written by each
recomputation (one per tried pair), 0 on a step without one.

**Memory and time.** M takes ``32 S^2`` bytes; mazes of more than :data:`MAX_SR_STATES` cells are
refused, and for sr-mb (an O(S^3) inversion per change) more than :data:`MAX_SR_MB_STATES`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from latent.agents.compiled import acts_on_q, max4
from latent.agents.models import N_OBSERVED, Model, allocate_model, model_view, observe
from latent.common.constants import MODEL_LAST as LAST
from latent.common.errors import ConfigError
from latent.common.jit import njit
from latent.run.loop import implements, learn

MAX_SR_STATES = 4096  # M is 4S x S float64: 537 MB at this size
MAX_SR_MB_STATES = 400  # sr-mb inverts an S x S matrix, O(S^3), whenever its model or policy changes


class Params(NamedTuple):
    alpha: float  # the rate of the SR rows
    alpha_w: float  # the rate of the reward weights
    gamma: float
    epsilon: float
    planning_steps: int  # replayed transitions per real step (0 for sr-td)
    replay: bool  # sr-dyna: keep the memory of transitions
    model_based: bool  # sr-mb: M recomputed from the learned model


class State(NamedTuple):
    m: np.ndarray  # (S * 4, S) float64: the SR over pairs
    w: np.ndarray  # (S,) float64: the reward of entering each cell
    coef: np.ndarray  # (4,) float64 scratch: gamma pi(b | s')
    model: Model  # the replay memory (sr-dyna) or the one-step model (sr-mb); a 1-state stub otherwise
    a_mat: np.ndarray  # (S, S) float64 scratch: I - gamma P_pi, eliminated in place (sr-mb; (1, 1) otherwise)
    n_mat: np.ndarray  # (S, S) float64: its inverse (sr-mb)
    masks: np.ndarray  # (S,) int8: each cell's maximal actions when M was last recomputed (sr-mb)


def compiled_params(agent: str, p) -> Params:
    return Params(
        alpha=float(p.alpha),
        alpha_w=float(p.alpha_w),
        gamma=float(p.gamma),
        epsilon=float(p.epsilon),
        planning_steps=int(p.planning_steps) if agent == "sr-dyna" else 0,
        replay=agent == "sr-dyna",
        model_based=agent == "sr-mb",
    )


def check_size(n_states: int, model_based: bool) -> None:
    """Refuse a maze too large for M (or, for sr-mb, for an exact inversion at every change)."""
    if n_states > MAX_SR_STATES:
        raise ConfigError(
            f"maze: {n_states} cells is more than an SR agent can hold (its M is 4S x S floats: at most "
            f"{MAX_SR_STATES} cells)"
        )
    if model_based and n_states > MAX_SR_MB_STATES:
        raise ConfigError(
            f"maze: {n_states} cells is more than sr-mb can invert at every change of its model or policy "
            f"(O(S^3): at most {MAX_SR_MB_STATES} cells)"
        )


def allocate(n_states: int, params: Params) -> State:
    check_size(n_states, params.model_based)
    return State(
        m=np.zeros((n_states * 4, n_states), dtype=np.float64),
        w=np.zeros(n_states, dtype=np.float64),
        coef=np.zeros(4, dtype=np.float64),
        model=allocate_model(n_states if params.replay or params.model_based else 1, LAST),
        a_mat=np.zeros((n_states, n_states) if params.model_based else (1, 1), dtype=np.float64),
        n_mat=np.zeros((n_states, n_states) if params.model_based else (1, 1), dtype=np.float64),
        masks=np.full(n_states if params.model_based else 1, -1, dtype=np.int8),
    )


def model_arrays(state: State, params: Params, n_states: int):
    """What a recording shows of the model: sr-dyna's replay memory and sr-mb's model (the ``last``
    model), none for sr-td."""
    if not (params.replay or params.model_based):
        return np.full(n_states * 4, -1, dtype=np.int64), np.zeros(n_states * 4, dtype=np.int64), None, None
    return model_view(state.model, False)


def snapshot_extra(state: State, cell: int) -> dict[str, np.ndarray]:
    """What a recording shows beside each Q snapshot (:func:`latent.run.compiled.run_with_state`):
    ``sr_field``, the SR row of the agent's cell (the mean of its four pair rows
    ``M[(cell, a), :]``: the discounted future entries into each cell, a place field), and ``sr_w``."""
    return {"sr_field": state.m[cell * 4 : cell * 4 + 4].mean(axis=0), "sr_w": state.w.copy()}


@njit(nogil=True, cache=True, inline="always")
def row_value(m, w, p):
    """``sum_x M[p, x] w[x]``, x = 0, 1, ... in order."""
    acc = 0.0
    for x in range(m.shape[1]):
        acc += m[p, x] * w[x]
    return acc


@njit(nogil=True, cache=True, inline="always")
def policy_coefficients(q, s2, epsilon, gamma, coef):
    """``coef[b] = gamma pi(b | s2)``, pi epsilon-greedy in ``q`` (the g maximal actions share 1 - epsilon)."""
    best = max4(q, s2)
    ties = 0
    for b in range(4):
        if q[s2, b] == best:
            ties += 1
    base = epsilon * 0.25
    share = (1.0 - epsilon) / ties
    for b in range(4):
        coef[b] = gamma * (base + share if q[s2, b] == best else base)


@njit(nogil=True, cache=True, inline="always")
def sr_update(state, q, s, a, s2, terminal, epsilon, gamma, alpha):
    """Steps 1 and 2 of the module docstring for the pair (s, a) and its outcome s2."""
    m = state.m
    p = s * 4 + a
    n = m.shape[1]
    if terminal:
        for x in range(n):
            target = 1.0 if x == s2 else 0.0
            m[p, x] += alpha * (target - m[p, x])
    else:
        coef = state.coef
        policy_coefficients(q, s2, epsilon, gamma, coef)
        c0, c1, c2, c3 = coef[0], coef[1], coef[2], coef[3]
        b0 = s2 * 4
        for x in range(n):
            acc = c0 * m[b0, x] + c1 * m[b0 + 1, x] + c2 * m[b0 + 2, x] + c3 * m[b0 + 3, x]
            target = acc + (1.0 if x == s2 else 0.0)
            m[p, x] += alpha * (target - m[p, x])
    q[s, a] = row_value(m, state.w, p)


@njit(nogil=True, cache=True, inline="always")
def reward_update(state, q, r, s2, alpha_w):
    """Step 3: ``w[s2]`` learns the reward of entering s2; the Q that depend on it are recomputed."""
    w = state.w
    m = state.m
    old = w[s2]
    new = old + alpha_w * (r - old)
    if new != old:
        w[s2] = new
        for p in range(m.shape[0]):
            if m[p, s2] != 0.0:
                q[p >> 2, p & 3] = row_value(m, w, p)


@njit(nogil=True, cache=True, inline="always")
def greedy_mask(q, x):
    """The set of maximal actions of cell x as bits (bit b: action b)."""
    best = max4(q, x)
    mask = 0
    for b in range(4):
        if q[x, b] == best:
            mask |= 1 << b
    return mask


@njit(nogil=True, cache=True)
def recompute(state, q, epsilon, gamma, n_observed):
    """SR-MB's step 3 (module docstring): M of the model under the policy of q, and Q = M w."""
    a_mat, n_mat, m, w, mem, coef = state.a_mat, state.n_mat, state.m, state.w, state.model, state.coef
    n = a_mat.shape[0]
    for x in range(n):
        for y in range(n):
            a_mat[x, y] = 0.0
            n_mat[x, y] = 0.0
        a_mat[x, x] = 1.0
        n_mat[x, x] = 1.0
    for x in range(n):
        state.masks[x] = greedy_mask(q, x)
        if not mem.visited[x]:
            continue
        policy_coefficients(q, x, epsilon, gamma, coef)
        for b in range(4):
            p = x * 4 + b
            if mem.seen[p]:
                a_mat[x, mem.model_next[p]] -= coef[b]
    for k in range(n):
        pivot = a_mat[k, k]
        for j in range(n):
            a_mat[k, j] /= pivot
            n_mat[k, j] /= pivot
        for i in range(n):
            if i == k:
                continue
            f = a_mat[i, k]
            if f != 0.0:
                for j in range(n):
                    a_mat[i, j] -= f * a_mat[k, j]
                    n_mat[i, j] -= f * n_mat[k, j]
    for i in range(n_observed):
        p = mem.observed[i]
        y = mem.model_next[p]
        for x in range(n):
            m[p, x] = n_mat[y, x]
        q[p >> 2, p & 3] = row_value(m, w, p)


acts_on_q(Params)


@implements(learn, Params)
def _learn(params, state, q, s, a, r, s2, terminal, t, rng, segment):
    gamma = params.gamma
    alpha = params.alpha
    if params.model_based:
        mem = state.model
        pair = s * 4 + a
        changed = not mem.seen[pair] or mem.model_next[pair] != s2 or mem.model_terminal[pair] != terminal
        observe(mem, s, a, r, s2, terminal, t, False, LAST, 1.0)
        reward_update(state, q, r, s2, params.alpha_w)
        if not changed:
            for x in range(q.shape[0]):
                if greedy_mask(q, x) != state.masks[x]:
                    changed = True
                    break
        if not changed:
            return 0
        n_observed = mem.counts[N_OBSERVED]
        recompute(state, q, params.epsilon, gamma, n_observed)
        return n_observed
    sr_update(state, q, s, a, s2, terminal, params.epsilon, gamma, alpha)
    reward_update(state, q, r, s2, params.alpha_w)
    if not params.replay:
        return 1
    mem = state.model
    observe(mem, s, a, r, s2, terminal, t, False, LAST, 1.0)
    n_observed = mem.counts[N_OBSERVED]
    for _ in range(params.planning_steps):
        p = mem.observed[int(rng.random() * n_observed)]
        sr_update(state, q, p >> 2, p & 3, mem.model_next[p], mem.model_terminal[p], 0.0, gamma, alpha)
    return 1 + params.planning_steps
