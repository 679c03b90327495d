"""Run a phased task (:mod:`latent.tasks.phases`) for a built-in agent: the phases are composed in
Python from calls of the compiled loop's :func:`~latent.run.loop.advance`, one per stretch or trial,
with the agent's state, values and streams carried across; nothing in the kernel knows a phase.

Seeding as everywhere (:mod:`latent.run.streams`): run r draws from the acting, planning and slip
streams of ``SeedSequence(seed)``'s child r, whatever the agent; the offline replay draws from the
planning stream. Every agent and replay count of an experiment sees the same streams in run r,
so two curves that differ only in the replay after a phase act identically until that replay
(a paired comparison).

**Offline replay** (a phase's ``replay``): ``replay`` planning updates with no real step, the
agent family's own planning routine (:mod:`latent.tasks.replay`: Dyna-Q's loop,
:func:`latent.agents.tabular.plan`, drawing pairs as its ``planning_sample`` says; SR-Dyna's replay
of M rows). Russek et al.'s ``dyna_update`` draws a uniformly
random experienced (s, a) and replays its most recent sample with high probability
(``exponential(1:100, 1/5)`` over the samples back in time); ours replays the model's last outcome
(``model: last``), the same in a deterministic world once a pair is unchanged. A family without a
memory to replay (Q-learning, SR-TD) refuses a replay count above 0 (:data:`latent.tasks.phases.REPLAYING`).

What a run returns (:class:`TaskRuns`, arrays over runs): per test phase the values before its first
trial, the length and end of each of its trials, and the values after each trial reduced to
whether the greedy walk reaches the test's location (:mod:`latent.analysis.revaluation`;
its compiled transcription :mod:`latent.tasks.walk`).

Speed: :func:`run_task` runs each run in one compiled call (:func:`latent.tasks.compiled.run_phases`,
the trial loop of :func:`run_stepwise` below written out in numba: the same calls in the same order,
so the same numbers), and the runs over ``workers`` threads (default: every core this process may
use; each run has its own state, values, trace and streams, and writes its row of the arrays over
runs, so the order in which runs finish changes nothing). :func:`run_stepwise` is the plain driver,
one Python call of ``advance`` per stretch or trial: the spec, and the oracle tests/test_phased.py
holds the compiled loop to.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from latent.agents.registry import FAMILY
from latent.common.errors import ConfigError
from latent.run.compiled import FAMILIES, _trace
from latent.run.loop import EPISODE, IN_EPISODE, N_COUNTERS, POSITION, UPDATES, Protocol, T, advance, finish
from latent.run.streams import run_streams
from latent.tasks.phases import MAX_REPEATS, REPLAYING, Task, magnitudes, n_states, segment, test_table
from latent.tasks.walk import greedy_moves as greedy_walk


def _replay_routines() -> dict:
    from latent.agents import tabular
    from latent.tasks.replay import successor_replay

    return {"tabular": tabular.plan, "successor": successor_replay}


@dataclass
class TestRuns:
    """One test phase over runs."""

    phase: str
    target: str
    q_before: np.ndarray  # (runs, S', 4): the values before the first trial
    lengths: np.ndarray  # (runs, trials) steps of each trial
    ends: np.ndarray  # (runs, trials) the location index a trial ended at, -1 at its cap
    greedy: np.ndarray  # (runs, trials + 1) bool: the greedy walk reaches the target before trial j / after the last
    greedy_length: np.ndarray  # (runs, trials + 1) its moves (-1 when it does not reach)


@dataclass
class TaskRuns:
    agent: str
    runs: int
    tests: list[TestRuns] = field(default_factory=list)
    updates: np.ndarray | None = None  # (runs,) the loop's update counts (replay not included)


def _checked(task: Task, agent: str, params, replay: int):
    """The agent's family and compiled parameters, or a one-line refusal."""
    if agent not in FAMILY:
        raise ConfigError(f"agent {agent!r}: phased tasks run built-in agents only ({', '.join(FAMILY)})")
    family_name = FAMILY[agent]
    family = FAMILIES[family_name]
    cparams = family.compiled_params(agent, params)
    if replay > 0 and (family_name not in _replay_routines() or agent not in REPLAYING):
        raise ConfigError(f"replay: {agent} has no memory to replay from (set replay: 0)")
    return family, family_name, cparams


def _empty(task: Task, agent: str, runs: int) -> TaskRuns:
    """The result arrays, filled with what a trial never run leaves (length 0, end and moves -1)."""
    n = n_states(task)
    out = TaskRuns(agent=agent, runs=runs, updates=np.zeros(runs, dtype=np.int64))
    for p in task.phases:
        if p.test is None:
            continue
        trials = p.trials or 0
        out.tests.append(
            TestRuns(
                phase=p.name,
                target=p.test,
                q_before=np.zeros((runs, n, 4)),
                lengths=np.zeros((runs, trials), dtype=np.int64),
                ends=np.full((runs, trials), -1, dtype=np.int64),
                greedy=np.zeros((runs, trials + 1), dtype=bool),
                greedy_length=np.full((runs, trials + 1), -1, dtype=np.int64),
            )
        )
    return out


def run_stepwise(task: Task, agent: str, params, runs: int, seed: int, replay: int = 0) -> TaskRuns:
    """:func:`run_task`'s runs driven from Python, one call of ``advance`` per stretch or trial (the
    module docstring; what :func:`latent.tasks.compiled.run_phases` transcribes): the spec of a
    run, and the oracle the compiled loop is tested against. Slow (numba types every call's
    arguments): for tests and reading."""
    family, family_name, cparams = _checked(task, agent, params, replay)
    routine = _replay_routines().get(family_name)
    n = n_states(task)
    mags = magnitudes(task)
    trace = _trace(task.max_steps() + 1, 0, n)
    tests = {i: p for i, p in enumerate(task.phases) if p.test is not None}
    out = _empty(task, agent, runs)
    segments = {
        (i, s): segment(task, p, mags[i], s) for i, p in enumerate(task.phases) for s in dict.fromkeys(p.starts)
    }
    tables = {i: test_table(task, p) for i, p in tests.items()}
    cells = n - len(task.locations)
    for r in range(runs):
        state = family.allocate(n, cparams)
        q = np.zeros((n, 4), dtype=np.float64)
        act_rng, plan_rng, slip_rng = run_streams(seed, r)
        counters = np.zeros(N_COUNTERS, dtype=np.int64)

        def go(i, start, protocol, state=state, q=q, rngs=(act_rng, plan_rng, slip_rng), counters=counters):
            """Advance the run from ``start`` through phase ``i``'s segment until ``protocol`` ends."""
            advance(segments[i, start], protocol, cparams, state, q, trace, *rngs, counters)

        k = 0
        for i, p in enumerate(task.phases):
            test = out.tests[k] if i in tests else None
            if test is not None:
                target = task.locations[task.index(p.test)][1]
                finish(cparams, state, q)
                test.q_before[r] = q
                test.greedy_length[r, 0] = greedy_walk(q, tables[i], p.starts[0], target)
            if p.steps is not None:
                counters[POSITION] = p.starts[0]
                counters[IN_EPISODE] = 0
                protocol = Protocol(int(counters[T]) + p.steps, 0, 0, 0, 0.0, 0)
                go(i, p.starts[0], protocol)
            else:
                done = attempts = 0
                counted = None if p.counted_at is None else task.index(p.counted_at)
                while done < p.trials and attempts < p.trials * MAX_REPEATS:
                    start = p.starts[done % len(p.starts)]
                    t0 = int(counters[T])
                    counters[POSITION] = start
                    counters[IN_EPISODE] = 0
                    protocol = Protocol(t0 + p.trial_steps, int(counters[EPISODE]) + 1, p.trial_steps, 0, 0.0, 0)
                    go(i, start, protocol)
                    attempts += 1
                    last = int(trace.next_states[int(counters[T]) - 1])
                    end = last - cells if last >= cells else -1
                    if counted is not None and end >= 0 and end != counted:
                        continue
                    if test is not None:
                        test.lengths[r, done] = int(counters[T]) - t0
                        test.ends[r, done] = end
                        finish(cparams, state, q)
                        test.greedy_length[r, done + 1] = greedy_walk(q, tables[i], p.starts[0], target)
                    done += 1
            if p.replay and replay > 0:
                routine(cparams, state, q, int(counters[T]), plan_rng, int(replay))
            if test is not None:
                test.greedy[r] = test.greedy_length[r] >= 0
                k += 1
        out.updates[r] = int(counters[UPDATES])
    return out


def _plan(task: Task):
    """The task as :func:`latent.tasks.compiled.run_phases` takes it: the phases' protocol
    (:class:`~latent.tasks.compiled.PhasePlan`), the stacked worlds of every (phase, start) and the
    test phases' tables (zeros for the other phases)."""
    from latent.tasks.compiled import PhasePlan, Segments

    n = n_states(task)
    mags = magnitudes(task)
    keys = [(i, s) for i, p in enumerate(task.phases) for s in dict.fromkeys(p.starts)]
    worlds = [segment(task, task.phases[i], mags[i], s) for i, s in keys]
    segs = Segments(
        next_state=np.stack([w.next_state for w in worlds]),
        reward=np.stack([w.reward for w in worlds]),
        terminal=np.stack([w.terminal for w in worlds]),
        neighbours=np.stack([w.neighbours for w in worlds]),
        start=np.array([w.start for w in worlds], dtype=np.int64),
        goal=np.array([w.goal for w in worlds], dtype=np.int64),
        optimal_limit=np.array([w.optimal_limit for w in worlds], dtype=np.int64),
        starts=np.stack([w.starts for w in worlds]),
    )
    n_phases = len(task.phases)
    width = max(len(p.starts) for p in task.phases)
    plan = PhasePlan(
        steps=np.full(n_phases, -1, dtype=np.int64),
        trials=np.zeros(n_phases, dtype=np.int64),
        trial_steps=np.zeros(n_phases, dtype=np.int64),
        n_starts=np.zeros(n_phases, dtype=np.int64),
        starts=np.zeros((n_phases, width), dtype=np.int64),
        segment=np.zeros((n_phases, width), dtype=np.int64),
        counted=np.full(n_phases, -1, dtype=np.int64),
        replay=np.zeros(n_phases, dtype=np.int64),
        test=np.full(n_phases, -1, dtype=np.int64),
        target=np.zeros(n_phases, dtype=np.int64),
        cells=n - len(task.locations),
        max_repeats=MAX_REPEATS,
    )
    tables = np.zeros((n_phases, n, 4), dtype=np.int32)
    k = 0
    for i, p in enumerate(task.phases):
        if p.steps is not None:
            plan.steps[i] = p.steps
        else:
            plan.trials[i] = p.trials
            plan.trial_steps[i] = p.trial_steps
        plan.n_starts[i] = len(p.starts)
        for j, s in enumerate(p.starts):
            plan.starts[i, j] = s
            plan.segment[i, j] = keys.index((i, s))
        if p.counted_at is not None:
            plan.counted[i] = task.index(p.counted_at)
        plan.replay[i] = int(p.replay)
        if p.test is not None:
            plan.test[i] = k
            plan.target[i] = task.locations[task.index(p.test)][1]
            tables[i] = test_table(task, p)
            k += 1
    return plan, segs, tables


def run_task(
    task: Task, agent: str, params, runs: int, seed: int, replay: int = 0, workers: int | None = None
) -> TaskRuns:
    """``runs`` runs of ``agent`` (a built-in name; ``params`` its validated
    :class:`~latent.agents.params.AgentParams`) through ``task``, with ``replay`` offline samples
    after each phase marked ``replay``; the runs over ``workers`` threads (default: every core),
    the same numbers whatever ``workers`` (per-run streams), and :func:`run_stepwise`'s."""
    from latent.run.simulate import default_workers
    from latent.tasks.compiled import run_phases

    family, _, cparams = _checked(task, agent, params, replay)
    n = n_states(task)
    plan, segs, tables = _plan(task)
    out = _empty(task, agent, runs)
    n_tests = len(out.tests)
    most = max([t.lengths.shape[1] for t in out.tests], default=0)
    rows = (
        np.zeros((runs, n_tests, n, 4)),  # q_before
        np.zeros((runs, n_tests, most), dtype=np.int64),  # lengths
        np.full((runs, n_tests, most), -1, dtype=np.int64),  # ends
        np.full((runs, n_tests, most + 1), -1, dtype=np.int64),  # greedy_length
    )
    capacity = task.max_steps() + 1

    def one(r: int) -> None:
        counters = np.zeros(N_COUNTERS, dtype=np.int64)
        state = family.allocate(n, cparams)
        q = np.zeros((n, 4), dtype=np.float64)
        rngs = run_streams(seed, r)
        trace = _trace(capacity, 0, n)
        run_phases(plan, segs, tables, cparams, state, q, trace, *rngs, counters, int(replay), r, rows)
        out.updates[r] = counters[UPDATES]

    workers = min(workers or default_workers(), runs)
    if workers <= 1 or runs <= 1:
        for r in range(runs):
            one(r)
    else:
        one(0)  # compiles (or loads) run_phases for this family before the threads start
        with ThreadPoolExecutor(max_workers=workers) as pool:
            list(pool.map(one, range(1, runs)))
    for k, t in enumerate(out.tests):
        trials = t.lengths.shape[1]
        t.q_before[:] = rows[0][:, k]
        t.lengths[:] = rows[1][:, k, :trials]
        t.ends[:] = rows[2][:, k, :trials]
        t.greedy_length[:] = rows[3][:, k, : trials + 1]
        t.greedy[:] = t.greedy_length >= 0
    return out
