"""One run of a built-in agent through the compiled loop (:mod:`latent.run.loop`).

The run is cut into *segments*, stretches of steps with one world in force: with ``switch_step =
N`` steps 1..N use phase 0's table and steps N+1.. phase 1's, wherever the agent stands at the
switch. Within a segment :func:`~latent.run.loop.advance` is called again whenever the per-step
buffers are full (episode protocols, whose length is not known in advance: the buffers start at
65,536 steps and double).
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

from latent.agents import mbv, prioritized, successor, tabular
from latent.agents.registry import FAMILY
from latent.common.memory import zeros
from latent.run.config import DEFAULT_MAX_STEPS, RunConfig
from latent.run.loop import (
    EPISODE,
    IN_EPISODE,
    N_COUNTERS,
    N_SNAPS,
    POSITION,
    REACHED,
    UPDATES,
    Protocol,
    Segment,
    T,
    Trace,
    advance,
    finish,
)
from latent.run.results import RunOutput
from latent.run.streams import run_streams
from latent.world.transitions import World

FIRST_CAPACITY = 65_536  # steps of an episode protocol's first buffers
FAMILIES: dict[str, ModuleType] = {  # registry.FAMILY's modules
    "tabular": tabular,
    "prioritized": prioritized,
    "successor": successor,
    "mbv": mbv,
}


def segments(config: RunConfig, world: World) -> list[tuple[Segment, int]]:
    """The run's segments with the last step of each."""
    max_steps = config.steps if config.steps is not None else (config.max_steps or DEFAULT_MAX_STEPS)
    limits = config.optimal_limits(world)

    def segment(phase: int) -> Segment:
        return Segment(
            next_state=world.next_state[phase],
            reward=world.reward[phase],
            terminal=world.terminal[phase],
            neighbours=world.neighbours,
            start=world.start,
            goal=int(world.maze.goal),
            optimal_limit=int(limits[phase]),
            starts=world.start_states(phase),
        )

    switch = config.switch_step or 0
    if 0 < switch < max_steps:
        return [(segment(0), switch), (segment(1), max_steps)]
    return [(segment(0), max_steps)]


def _trace(capacity: int, snapshot_every: int, n_states: int) -> Trace:
    n_snaps = capacity // snapshot_every + 1 if snapshot_every > 0 else 1
    return Trace(
        states=np.empty(capacity, dtype=np.int32),
        actions=np.empty(capacity, dtype=np.int8),
        rewards=np.empty(capacity, dtype=np.int8),
        next_states=np.empty(capacity, dtype=np.int32),
        episodes=np.empty(capacity, dtype=np.int32),
        snapshots=np.empty((n_snaps, n_states, 4), dtype=np.float64),
        snapshot_steps=np.empty(n_snaps, dtype=np.int64),
    )


def _grown(trace: Trace, need: int, snapshot_every: int) -> Trace:
    """The buffers doubled (at least ``need`` steps), their contents kept."""
    capacity = max(2 * trace.states.shape[0], need)
    bigger = _trace(capacity, snapshot_every, trace.snapshots.shape[1])
    for old, new in zip(trace, bigger, strict=True):
        new[: len(old)] = old
    return bigger


def run_compiled(
    config: RunConfig, world: World, run_index: int, snapshot_every: int = 0, keep_steps: bool = True
) -> RunOutput:
    """Run ``run_index`` of ``config`` (a built-in agent) and return its arrays.

    ``keep_steps=False`` (``simulate``'s totals-only runs, never with snapshots) keeps no per-step
    arrays: the loop writes none (their five arrays are then empty), the same steps are taken."""
    return run_with_state(config, world, run_index, snapshot_every, keep_steps)[0]


def run_with_state(config: RunConfig, world: World, run_index: int, snapshot_every: int = 0, keep_steps: bool = True):
    """:func:`run_compiled`'s arrays and the family's ``State`` at the end of the run (what the
    agent holds beyond Q: the SR agents' M and w, a model; for oracle tests and figures)."""
    if not keep_steps and snapshot_every > 0:
        raise ValueError("keep_steps=False takes no snapshots (snapshot_every must be 0)")
    family = FAMILIES[FAMILY[config.agent]]
    params = family.compiled_params(config.agent, config.params)
    n_states = world.maze.n_states
    state = family.allocate(n_states, params)
    q = zeros((n_states, 4), np.float64)  # on huge pages where it is large (latent.common.memory)
    q_init = float(getattr(config.params, "q_init", 0.0))
    if q_init != 0.0:
        q.fill(q_init)
    act_rng, plan_rng, slip_rng = run_streams(config.seed, run_index)
    max_steps = config.steps if config.steps is not None else (config.max_steps or DEFAULT_MAX_STEPS)
    max_episodes = config.episodes or 0
    capacity = max_steps if max_episodes <= 0 else min(max_steps, FIRST_CAPACITY)
    if not keep_steps:
        capacity = 0  # empty buffers: the loop writes nothing per step (latent.run.loop.advance)
    trace = _trace(capacity, snapshot_every, n_states)
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    counters[POSITION] = world.maze.start
    if snapshot_every > 0:
        trace.snapshots[0] = q
        trace.snapshot_steps[0] = 0
        counters[N_SNAPS] = 1
    # A family's snapshot_extra(state, cell) (the SR agents': the SR row of the agent's cell and w)
    # is taken beside each Q snapshot: the calls of advance then stop at every snapshot step.
    extra = getattr(family, "snapshot_extra", None) if snapshot_every > 0 else None
    extras: list[dict] = [] if extra is None else [extra(state, int(counters[POSITION]))]
    never = np.iinfo(np.int64).max
    reward_from = never if config.reward_from_episode is None else config.reward_from_episode - 1

    def done() -> bool:
        return bool((max_episodes > 0 and counters[EPISODE] >= max_episodes) or counters[REACHED])

    for segment, last_step in segments(config, world):
        if counters[IN_EPISODE] == 0:  # between episodes: the next one starts where this phase says
            counters[POSITION] = segment.starts[counters[EPISODE] % segment.starts.shape[0]]
        while counters[T] < last_step and not done():
            limit = min(last_step, trace.states.shape[0]) if keep_steps else last_step
            if extra is not None:
                limit = min(limit, (int(counters[T]) // snapshot_every + 1) * snapshot_every)
            protocol = Protocol(
                limit=limit,
                max_episodes=max_episodes,
                max_episode_steps=config.max_episode_steps or 0,
                reward_from_episode=reward_from,
                slip=float(config.slip),
                snapshot_every=snapshot_every,
            )
            advance(segment, protocol, params, state, q, trace, act_rng, plan_rng, slip_rng, counters)
            if extra is not None and counters[N_SNAPS] > len(extras):
                extras.append(extra(state, int(counters[POSITION])))
            if keep_steps and counters[T] >= trace.states.shape[0] and counters[T] < max_steps and not done():
                trace = _grown(trace, int(counters[T]) + 1, snapshot_every)
    finish(params, state, q)
    t, n_snaps = int(counters[T]), int(counters[N_SNAPS])
    model_next, last_tried, outcomes, counts = family.model_arrays(state, params, n_states)
    output = RunOutput(
        states=trace.states[:t].copy(),
        actions=trace.actions[:t].copy(),
        rewards=trace.rewards[:t].copy(),
        next_states=trace.next_states[:t].copy(),
        episodes=trace.episodes[:t].copy(),
        n_steps=t,
        n_episodes=int(counters[EPISODE]),
        updates=int(counters[UPDATES]),
        q_final=q,
        snapshots=trace.snapshots[:n_snaps].copy(),
        snapshot_steps=trace.snapshot_steps[:n_snaps].copy(),
        reached_optimal=bool(counters[REACHED]),
        model_next=model_next,
        last_tried=last_tried,
        model_outcomes=outcomes,
        model_counts=counts,
        extras=None if extra is None else {k: np.stack([e[k] for e in extras]) for k in extras[0]},
    )
    return output, state
