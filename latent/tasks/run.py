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

Speed: ``advance`` and ``finish`` are called through :class:`_Direct` (numba's argument typing once
per phase and start, not once per trial: every run's state comes from the same ``allocate``, of
the same types); the numbers are the same machine code's. The runs go over ``workers`` threads
(default: every core this process may use): the compiled calls release the GIL, each run has its
own state, values, trace, counters and streams and writes only its row of the arrays over runs,
so the numbers do not depend on ``workers`` or on the order in which runs finish. What is left
in Python, measured (note-phasedloop): ~19 us a call of ``advance``, 16 of them numba unboxing the
three Generators (5.6 us each), about 5% of the four phased experiments' CPU; the rest is the
agents' own compiled work.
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


class _Direct:
    """Calls of one compiled function (a numba dispatcher) that skip numba's typing of the arguments
    on every call: the arguments' types are taken once per ``key`` (the caller's promise that calls
    under one key pass arguments of the same types) and the machine code compiled for them is then
    called directly (the overload's ``entry_point``, what the dispatcher itself would call).
    The same machine code as a dispatcher call, so the same numbers; typing a NamedTuple of arrays
    costs tens of microseconds a call, over ~77,000 calls a run of menezes-tolman-honzik (note-pipecold)."""

    def __init__(self, dispatcher):
        self.dispatcher = dispatcher
        self.entries: dict = {}

    def __call__(self, key, *args):
        entry = self.entries.get(key)
        if entry is not None:
            return entry(*args)
        out = self.dispatcher(*args)  # compiles or loads the overload, and runs this call
        sig = tuple(self.dispatcher.typeof_pyval(a) for a in args)
        cres = self.dispatcher.overloads.get(sig)
        self.entries[key] = self.dispatcher if cres is None else cres.entry_point
        return out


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


def run_task(
    task: Task, agent: str, params, runs: int, seed: int, replay: int = 0, workers: int | None = None
) -> TaskRuns:
    """``runs`` runs of ``agent`` (a built-in name; ``params`` its validated
    :class:`~latent.agents.params.AgentParams`) through ``task``, with ``replay`` offline samples
    after each phase marked ``replay``, over ``workers`` threads (default: every core; the same
    numbers whatever ``workers``)."""
    from latent.run.simulate import default_workers

    if agent not in FAMILY:
        raise ConfigError(f"agent {agent!r}: phased tasks run built-in agents only ({', '.join(FAMILY)})")
    family_name = FAMILY[agent]
    family = FAMILIES[family_name]
    routine = _replay_routines().get(family_name)
    cparams = family.compiled_params(agent, params)
    if replay > 0 and (routine is None or agent not in REPLAYING):
        raise ConfigError(f"replay: {agent} has no memory to replay from (set replay: 0)")
    n = n_states(task)
    mags = magnitudes(task)
    capacity = task.max_steps() + 1
    tests = {i: p for i, p in enumerate(task.phases) if p.test is not None}
    out = TaskRuns(agent=agent, runs=runs, updates=np.zeros(runs, dtype=np.int64))
    for p in tests.values():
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
    segments = {
        (i, s): segment(task, p, mags[i], s) for i, p in enumerate(task.phases) for s in dict.fromkeys(p.starts)
    }
    tables = {i: test_table(task, p) for i, p in tests.items()}
    cells = n - len(task.locations)
    advance_, finish_ = _Direct(advance), _Direct(finish)

    def one(r: int) -> None:
        """Run ``r``, written at row ``r`` of ``out``'s arrays."""
        state = family.allocate(n, cparams)
        q = np.zeros((n, 4), dtype=np.float64)
        act_rng, plan_rng, slip_rng = run_streams(seed, r)
        counters = np.zeros(N_COUNTERS, dtype=np.int64)
        trace = _trace(capacity, 0, n)

        rngs = (act_rng, plan_rng, slip_rng)

        def go(i, start, protocol):
            """Advance the run from ``start`` through phase ``i``'s segment until ``protocol`` ends."""
            advance_((i, start), segments[i, start], protocol, cparams, state, q, trace, *rngs, counters)

        k = 0
        for i, p in enumerate(task.phases):
            test = out.tests[k] if i in tests else None
            if test is not None:
                target = task.locations[task.index(p.test)][1]
                finish_(None, cparams, state, q)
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
                        finish_(None, cparams, state, q)
                        test.greedy_length[r, done + 1] = greedy_walk(q, tables[i], p.starts[0], target)
                    done += 1
            if p.replay and replay > 0:
                routine(cparams, state, q, int(counters[T]), plan_rng, int(replay))
            if test is not None:
                test.greedy[r] = test.greedy_length[r] >= 0
                k += 1
        out.updates[r] = int(counters[UPDATES])

    workers = min(workers or default_workers(), runs)
    if workers <= 1:
        for r in range(runs):
            one(r)
    else:
        one(0)  # compiles (or loads) the family's kernels before the threads start
        with ThreadPoolExecutor(max_workers=workers) as pool:
            list(pool.map(one, range(1, runs)))  # list: a run's exception is raised here
    return out


def task_key(task: Task, agent: str, params, runs: int, seed: int, replay: int) -> str:
    """The results cache's key of :func:`run_task`'s arrays: SHA-256 of the task (its phases, as
    data), every world its runs see (the tables, rewards, terminals, neighbours and starts of each
    (phase, start): the maze's map included), the agent and the parameters it reads, ``runs``,
    ``seed``, ``replay``, and the code version of this module's import closure (the loop, every
    agent family, the replay routines, the greedy walk: :func:`latent.storage.cache.code_version`)."""
    import hashlib
    from dataclasses import asdict

    from latent.storage.cache import canonical_json, code_version

    worlds = hashlib.sha256()
    mags = magnitudes(task)
    for i, p in enumerate(task.phases):
        for start in dict.fromkeys(p.starts):
            seg = segment(task, p, mags[i], start)
            for a in (seg.next_state, seg.reward, seg.terminal, seg.neighbours, seg.starts):
                worlds.update(a.tobytes())
    payload = {
        "kind": "phased",
        "task": asdict(task),
        "agent": agent,
        "params": params.relevant(agent),
        "runs": runs,
        "seed": seed,
        "replay": replay,
        "worlds_sha256": worlds.hexdigest(),
        "code": code_version(("latent.tasks.run",)),
    }
    return hashlib.sha256(canonical_json(payload).encode()).hexdigest()


def cached_run_task(
    task: Task,
    agent: str,
    params,
    runs: int,
    seed: int,
    replay: int = 0,
    workers: int | None = None,
    use_cache: bool = True,
    root=None,
) -> tuple[TaskRuns, bool]:
    """:func:`run_task` through the results cache (:func:`task_key`): the arrays and whether they came
    from the cache. The entries are the sweep points' (:func:`latent.storage.cache.save_point`: one
    checksummed file, written atomically), in their folder: a key's payload names its kind
    (``"kind": "phased"``), so it never equals a point's. An entry that cannot be written is a
    warning, not an error."""
    import sys
    import time

    from latent.storage.cache import load_point, save_point

    key = task_key(task, agent, params, runs, seed, replay)
    hit = load_point(key, root) if use_cache else None
    if hit is not None:
        data = hit["data"]
        out = TaskRuns(agent=agent, runs=runs, updates=data["updates"])
        tests = [p for p in task.phases if p.test is not None]
        for k, p in enumerate(tests):
            f = {name: data[f"{k}_{name}"] for name in _TEST_ARRAYS}
            out.tests.append(TestRuns(phase=p.name, target=p.test, **f))
        return out, True
    t0 = time.perf_counter()
    out = run_task(task, agent, params, runs, seed, replay, workers)
    if use_cache:
        data = {"updates": out.updates}
        for k, t in enumerate(out.tests):
            data.update({f"{k}_{name}": getattr(t, name) for name in _TEST_ARRAYS})
        outcome = {"seconds": time.perf_counter() - t0, "updates": int(out.updates.sum()), "data": data}
        try:
            save_point(key, outcome, root)
        except OSError as exc:
            print(f"latent: warning: cannot write the results cache ({exc}); continuing without it", file=sys.stderr)
    return out, False


_TEST_ARRAYS = ("q_before", "lengths", "ends", "greedy", "greedy_length")
