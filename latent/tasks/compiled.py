"""One run of a phased task in one compiled call: :func:`run_phases` is the trial loop of
:func:`latent.tasks.run.run_stepwise` (the plain Python driver, its spec and its test oracle)
written out in numba, so Python touches a run twice (set it up, call this) instead of three times
per trial (``advance``, ``finish``, the greedy walk: ~77,000 calls over menezes-tolman-honzik's
runs, each unboxing the agent's state, the trace and three Generators, ~19 us a call).

The same calls in the same order with the same arguments: the compiled loop's
:func:`~latent.run.loop.advance` once per stretch or trial, :func:`~latent.run.loop.finish` and
:func:`~latent.tasks.walk.greedy_moves` before a test phase and after each of its counted trials,
a trial ending at a location other than ``counted_at`` run again from the same start (at most
``MAX_REPEATS`` times the phase's trials in all), the family's offline replay after a phase marked
``replay`` (:func:`latent.tasks.replay.offline_replay`). So the numbers are the Python driver's bit
for bit (tests/test_phased.py runs both over every family).

The task arrives as arrays (:class:`PhasePlan`, one entry per phase; :class:`Segments`, the worlds
of :func:`latent.tasks.phases.segment` stacked, one per (phase, start)); the run's measures are
written at run index ``r`` of arrays over runs, so runs may go in any order or at once on several
threads (``nogil``: each run has its own state, values, trace, counters and streams).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from latent.common.jit import njit
from latent.run.loop import EPISODE, IN_EPISODE, POSITION, Protocol, Segment, T, advance, finish
from latent.tasks.replay import offline_replay
from latent.tasks.walk import greedy_moves


class PhasePlan(NamedTuple):
    """Each phase's protocol as int64 arrays over the phases (``-1``: none)."""

    steps: np.ndarray  # (P,) a stretch's steps, -1 for a trials phase
    trials: np.ndarray  # (P,)
    trial_steps: np.ndarray  # (P,)
    n_starts: np.ndarray  # (P,)
    starts: np.ndarray  # (P, max starts) cells, trial j from starts[j % n_starts]
    segment: np.ndarray  # (P, max starts) the Segments index of (phase, start)
    counted: np.ndarray  # (P,) the counted_at location's index, -1 none
    replay: np.ndarray  # (P,) 1: offline replay after the phase
    test: np.ndarray  # (P,) the test's index among the test phases, -1 not a test
    target: np.ndarray  # (P,) the test location's cell
    cells: int  # the maze's cells (a location's exit is cells + its index)
    max_repeats: int  # :data:`latent.tasks.phases.MAX_REPEATS` (not imported: this module's closure is the cache key's)


class Segments(NamedTuple):
    """:class:`~latent.run.loop.Segment` fields stacked over the task's (phase, start) worlds."""

    next_state: np.ndarray  # (K, S, 4) int32
    reward: np.ndarray  # (K, S) float64
    terminal: np.ndarray  # (K, S) bool
    neighbours: np.ndarray  # (K, S, 5) int32
    start: np.ndarray  # (K,) int64
    goal: np.ndarray  # (K,) int64
    optimal_limit: np.ndarray  # (K,) int64
    starts: np.ndarray  # (K, 1) int32


@njit(nogil=True, cache=True, inline="always")
def _segment(segs, k):
    return Segment(
        segs.next_state[k],
        segs.reward[k],
        segs.terminal[k],
        segs.neighbours[k],
        segs.start[k],
        segs.goal[k],
        segs.optimal_limit[k],
        segs.starts[k],
    )


@njit(nogil=True, cache=True)
def run_phases(plan, segs, tables, params, state, q, trace, act_rng, plan_rng, slip_rng, counters, replay, r, out):
    """Run ``r`` through every phase (module docstring); ``out`` = (q_before, lengths, ends,
    greedy_length), arrays (runs, tests, ...) this run's row of which is written."""
    q_before, lengths, ends, greedy_length = out
    target = 0
    for i in range(plan.steps.shape[0]):
        k = plan.test[i]
        if k >= 0:
            target = plan.target[i]
            finish(params, state, q)
            for x in range(q.shape[0]):
                for b in range(4):
                    q_before[r, k, x, b] = q[x, b]
            greedy_length[r, k, 0] = greedy_moves(q, tables[i], plan.starts[i, 0], target)
        if plan.steps[i] >= 0:
            counters[POSITION] = plan.starts[i, 0]
            counters[IN_EPISODE] = 0
            protocol = Protocol(counters[T] + plan.steps[i], 0, 0, 0, 0.0, 0)
            segment = _segment(segs, plan.segment[i, 0])
            advance(segment, protocol, params, state, q, trace, act_rng, plan_rng, slip_rng, counters)
        else:
            trials = plan.trials[i]
            trial_steps = plan.trial_steps[i]
            counted = plan.counted[i]
            done = 0
            attempts = 0
            while done < trials and attempts < trials * plan.max_repeats:
                j = done % plan.n_starts[i]
                t0 = counters[T]
                counters[POSITION] = plan.starts[i, j]
                counters[IN_EPISODE] = 0
                protocol = Protocol(t0 + trial_steps, counters[EPISODE] + 1, trial_steps, 0, 0.0, 0)
                segment = _segment(segs, plan.segment[i, j])
                advance(segment, protocol, params, state, q, trace, act_rng, plan_rng, slip_rng, counters)
                attempts += 1
                last = trace.next_states[counters[T] - 1]
                end = last - plan.cells if last >= plan.cells else -1
                if counted >= 0 and end >= 0 and end != counted:
                    continue
                if k >= 0:
                    lengths[r, k, done] = counters[T] - t0
                    ends[r, k, done] = end
                    finish(params, state, q)
                    greedy_length[r, k, done + 1] = greedy_moves(q, tables[i], plan.starts[i, 0], target)
                done += 1
        if plan.replay[i] != 0 and replay > 0:
            offline_replay(params, state, q, counters[T], plan_rng, replay)
