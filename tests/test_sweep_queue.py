"""Prioritized sweeping's queue (latent.agents.sweep_queue, issue 21) against a plain oracle: a dict
of queued priorities and push stamps, popped by sorting the tied items, for each tie rule, on
queues of one to four levels, with priorities drawn from a few values so that ties are common."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from latent.agents.sweep_queue import (
    FANOUT,
    TIES_FIFO,
    TIES_INDEX,
    TIES_RANDOM,
    allocate_queue,
    is_empty,
    level_sizes,
    pop,
    push,
)


class Oracle:
    """The spec of the module docstring, written plainly."""

    def __init__(self, ties: int, rng: np.random.Generator):
        self.ties, self.rng = ties, rng
        self.queued: dict[int, tuple[float, int]] = {}  # item -> (priority, stamp)
        self.pushes = 0

    def push(self, item: int, priority: float) -> None:
        if item not in self.queued or priority > self.queued[item][0]:
            self.queued[item] = (priority, self.pushes)
            self.pushes += 1

    def pop(self) -> int:
        top = max(p for p, _ in self.queued.values())
        tied = sorted(i for i, (p, _) in self.queued.items() if p == top)
        if self.ties == TIES_INDEX:
            item = tied[0]
        elif self.ties == TIES_FIFO:
            item = min(tied, key=lambda i: self.queued[i][1])
        else:
            item = tied[0] if len(tied) == 1 else tied[int(self.rng.random() * len(tied))]
        del self.queued[item]
        return item


PRIORITIES = [0.0, 0.25, 0.5, 0.9, 0.95**3, 1.0, 2.0]


@st.composite
def scripts(draw):
    n = draw(st.sampled_from([1, 3, FANOUT, FANOUT + 1, 200, FANOUT**2 + 1, FANOUT**3 + 7]))
    ops = draw(
        st.lists(
            st.one_of(
                st.tuples(st.integers(0, n - 1), st.sampled_from(PRIORITIES)),
                st.tuples(st.just(-1), st.just(0.0)),  # a pop (when not empty)
            ),
            max_size=120,
        )
    )
    return n, ops


@settings(max_examples=60, deadline=None)
@given(script=scripts(), ties=st.sampled_from([TIES_INDEX, TIES_FIFO, TIES_RANDOM]), seed=st.integers(0, 2**32))
def test_queue_pops_what_the_oracle_pops(script, ties, seed):
    n, ops = script
    queue = allocate_queue(n)
    rng = np.random.default_rng(seed)
    oracle = Oracle(ties, np.random.default_rng(seed))
    for item, priority in ops:
        if item >= 0:
            push(queue, item, priority, ties)
            oracle.push(item, priority)
        elif oracle.queued:
            assert pop(queue, ties, rng) == oracle.pop()
        assert is_empty(queue) == (not oracle.queued)
    while oracle.queued:  # drain: every queued item comes out in the oracle's order
        assert pop(queue, ties, rng) == oracle.pop()
    assert is_empty(queue)
    assert rng.random() == oracle.rng.random()  # the same number of draws


def test_levels_end_in_one_root():
    assert level_sizes(1) == [FANOUT, 1]
    assert level_sizes(FANOUT + 1) == [2 * FANOUT, FANOUT, 1]
    assert level_sizes(FANOUT**2) == [FANOUT**2, FANOUT, 1]
