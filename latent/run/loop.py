"""The compiled run loop, written once for every agent, and the contract an agent family fills in.

One step (Sutton & Barto 2018's boxed algorithms share it: Q-learning p. 131, Tabular Dyna-Q
p. 164, Dyna-Q+ p. 168, Prioritized sweeping p. 170): the agent acts from its state, the move may
slip, the world's table gives the next state, entering a state pays its reward, the agent learns
from the transition, and an episode ends at a terminal state or after ``max_episode_steps``.

**The contract.** An agent family (a module of :mod:`latent.agents`) has a ``Params`` named tuple
of compiled scalars and a ``State`` named tuple of arrays, and implements three functions for its
``Params`` class with :func:`implements`:

``act(params, state, q, s, rng) -> int``
    The action in state ``s`` (draws from the acting stream ``rng`` only).
``learn(params, state, q, s, a, r, s2, terminal, t, rng, segment) -> int``
    Learn from the transition of step ``t`` (1-based); returns the updates it made (the count
    ``RunResult.updates`` reports). ``rng`` is the planning stream.
``values(params, state, q) -> None``
    Make ``q`` (S x 4) hold the agent's action values: a no-op for agents whose values are ``q``,
    ``Q = M w`` for the successor representation. Called before a snapshot, the greedy check of
    ``until_optimal`` and the end of a run.

The overloads are inlined into :func:`advance`, compiled once per family (numba specialises on
the ``Params`` type) and cached on disk (:mod:`latent.common.jit`). :func:`advance` is compiled
without numba's reference counting (``_nrt=False``): with it, every inlined call that is handed
the family's ``State`` increfs and decrefs each array in it, every step (measured: Q-learning at
6.0 against 20.1 million steps a second, prioritized sweeping 5x slower). So **nothing compiled
into the loop may allocate an array**: a family keeps its scratch space in its ``State``,
allocated by ``allocate`` in Python.

**The world of a stretch of steps** (:class:`Segment`): the transition table in force, the reward
paid on entering each state, the terminal states, the start, and for ``until_optimal`` the goal
and the greedy path's allowed length. The runner (:mod:`latent.run.compiled`) calls
:func:`advance` once per segment and whenever the trace buffers are full; the loop's scalars
(step, episode, position, ...) travel between calls in ``counters``, so a change of world at a
step (the blocking maze's switch) is a new segment and nothing else.

Random draws come only from the three ``numpy.random.Generator`` objects passed in (acting,
planning, slip). Uniform integers are drawn as ``floor(u * n)`` from ``u = rng.random()``: numba's
``Generator.integers`` costs about 40 ns a draw against 2.5 ns, and the bias of the floor is
below ``n / 2**53``.
"""

from __future__ import annotations

import inspect
from typing import NamedTuple

import numpy as np
from numba.extending import overload

from latent.common.jit import njit

# Indices into the int64 ``counters`` array that carries the loop's scalars between calls.
T, EPISODE, IN_EPISODE, POSITION, UPDATES, N_SNAPS, REACHED = range(7)
N_COUNTERS = 7


class Segment(NamedTuple):
    """The world in force for a stretch of steps (arrays over the S states)."""

    next_state: np.ndarray  # (S, 4) int32
    reward: np.ndarray  # (S,) float64: paid on entering the state
    terminal: np.ndarray  # (S,) bool: an episode ends on entering it
    neighbours: np.ndarray  # (S, 5) int32: the state itself and its grid neighbours (-1 none)
    start: int
    goal: int  # the until_optimal check's target
    optimal_limit: int  # greedy moves allowed by until_optimal (0: off)
    starts: np.ndarray  # (n,) int32: episode e starts at starts[e % n] (a maze: [start]; a graph may cycle)


class Protocol(NamedTuple):
    """When a call of :func:`advance` stops, and what each step does besides the agent's part."""

    limit: int  # the last step of this call (1-based)
    max_episodes: int  # stop once this many episodes are complete (0: no limit)
    max_episode_steps: int  # an episode is cut after this many steps (0: no cap)
    reward_from_episode: int  # 0-based episode from which entering a state pays its reward
    slip: float
    snapshot_every: int  # copy q after every this many steps (0: never)


class Trace(NamedTuple):
    """The per-step buffers the loop writes (index t - 1 for step t), and the Q snapshots."""

    states: np.ndarray  # int32
    actions: np.ndarray  # int8
    rewards: np.ndarray  # int8
    next_states: np.ndarray  # int32
    episodes: np.ndarray  # int32
    snapshots: np.ndarray  # (n, S, 4) float64
    snapshot_steps: np.ndarray  # (n,) int64


def act(params, state, q, s, rng):  # noqa: ARG001 -- the contract's stubs; families overload them
    raise NotImplementedError


def learn(params, state, q, s, a, r, s2, terminal, t, rng, segment):  # noqa: ARG001
    raise NotImplementedError


def values(params, state, q):  # noqa: ARG001
    raise NotImplementedError


def implements(stub, params_class: type):
    """Register the decorated Python function as ``stub``'s compiled body for ``params_class``."""

    def decorate(impl):
        def typed(*args):
            return impl if getattr(args[0], "instance_class", None) is params_class else None

        typed.__signature__ = inspect.signature(stub)  # numba checks the typing signature against impl's
        overload(stub, inline="always")(typed)
        return impl

    return decorate


@njit(nogil=True, cache=True, inline="always")
def greedy_reaches(q, table, start, goal, limit):
    """True when the greedy policy walked from ``start`` reaches ``goal`` within ``limit`` moves.

    Greedy takes the first maximal action in the order up, down, left, right (``np.argmax``): a
    deterministic walk that draws no random numbers, so checking it leaves every stream untouched.
    """
    s = start
    for _ in range(limit):
        best = 0
        for b in range(1, 4):
            if q[s, b] > q[s, best]:
                best = b
        s = table[s, best]
        if s == goal:
            return True
    return False


@njit(nogil=True, cache=True, _nrt=False)
def advance(segment, protocol, params, state, q, trace, act_rng, plan_rng, slip_rng, counters):
    """Run steps until ``protocol.limit``, ``protocol.max_episodes`` complete episodes or the
    ``until_optimal`` check; all state lives in the arrays passed in (``counters``: see ``T``...).
    Per-step buffers of length 0 (``Trace.states``) mean a run whose steps are not kept (``totals_only``):
    nothing is written to them, and ``protocol.limit`` is then not bounded by their length."""
    t = counters[T]
    episode = counters[EPISODE]
    in_episode = counters[IN_EPISODE]
    s = counters[POSITION]
    updates = counters[UPDATES]
    n_snaps = counters[N_SNAPS]
    reached = counters[REACHED]
    limit = protocol.limit
    max_episodes = protocol.max_episodes
    max_episode_steps = protocol.max_episode_steps
    reward_from_episode = protocol.reward_from_episode
    snapshot_every = protocol.snapshot_every
    slip = protocol.slip
    next_state = segment.next_state
    reward = segment.reward
    is_terminal = segment.terminal
    states = trace.states
    actions = trace.actions
    rewards = trace.rewards
    next_states = trace.next_states
    episodes = trace.episodes
    snapshots = trace.snapshots
    record = states.shape[0] > 0
    while t < limit and (max_episodes <= 0 or episode < max_episodes) and reached == 0:
        t += 1
        a = act(params, state, q, s, act_rng)
        move = a
        if slip > 0.0 and slip_rng.random() < slip:
            other = int(slip_rng.random() * 3.0)
            move = other if other < a else other + 1
        s2 = next_state[s, move]
        terminal = is_terminal[s2]
        r = reward[s2] if episode >= reward_from_episode else 0.0

        if record:  # a totals-only run passes empty buffers: nothing per step is kept
            i = t - 1
            states[i] = s
            actions[i] = a
            rewards[i] = np.int8(r)
            next_states[i] = s2
            episodes[i] = episode

        updates += learn(params, state, q, s, a, r, s2, terminal, t, plan_rng, segment)

        in_episode += 1
        if terminal or (max_episode_steps > 0 and in_episode >= max_episode_steps):
            episode += 1
            in_episode = 0
            s = segment.starts[episode % segment.starts.shape[0]]
            if segment.optimal_limit > 0:
                values(params, state, q)
                if greedy_reaches(q, segment.next_state, segment.start, segment.goal, segment.optimal_limit):
                    reached = 1
        else:
            s = s2

        if snapshot_every > 0 and t % snapshot_every == 0:
            values(params, state, q)
            for x in range(q.shape[0]):
                for b in range(4):
                    snapshots[n_snaps, x, b] = q[x, b]
            trace.snapshot_steps[n_snaps] = t
            n_snaps += 1

    counters[T] = t
    counters[EPISODE] = episode
    counters[IN_EPISODE] = in_episode
    counters[POSITION] = s
    counters[UPDATES] = updates
    counters[N_SNAPS] = n_snaps
    counters[REACHED] = reached


@njit(nogil=True, cache=True)
def finish(params, state, q):
    """``values`` once more, at the end of a run."""
    values(params, state, q)
