"""srprobe: SR-Dyna on menezes-tolman-honzik, the compiled kernel (latent.tasks.run.run_task) against
the plain-Python transcription (tests/reference_agents.py SuccessorReference) driven through the same
phases with the same streams, and the agent's SR against the closed form (I - gamma P_pi)^-1 of its
replay memory. Measurement script: python tools/srprobe_reference.py [GROUP] [RUN]."""

from __future__ import annotations

import sys

import numpy as np

sys.path.insert(0, "tests")
from reference_agents import SuccessorReference  # noqa: E402

from latent.run.streams import run_streams  # noqa: E402
from latent.tasks import run as taskrun  # noqa: E402
from latent.tasks.phases import magnitudes, n_states, segment  # noqa: E402
from pipeline.experiments import load_experiments, load_params  # noqa: E402


def reference_run(task, p, seed, r):
    """The reference agent through the task's phases; the Q after each learning trial (and before)."""
    n = n_states(task)
    mags = magnitudes(task)
    act, plan, _ = run_streams(seed, r)
    ref = SuccessorReference()
    ref.reset_run(
        n,
        4,
        {
            "agent": "sr-dyna",
            "alpha": p.alpha,
            "alpha_w": p.alpha_w,
            "gamma": p.gamma,
            "epsilon": p.epsilon,
            "planning_steps": p.planning_steps,
        },
        (act, plan),
    )
    out, closed = [], []
    for i, ph in enumerate(task.phases):
        seg = segment(task, ph, mags[i], ph.starts[0])
        if ph.test is not None:
            out.append(ref.q_values())
        for _ in range(ph.trials):
            s = ph.starts[0]
            for _ in range(ph.trial_steps):
                a = ref.act(s)
                s2 = int(seg.next_state[s, a])
                term = bool(seg.terminal[s2])
                ref.learn(s, a, float(seg.reward[s2]), s2, term)
                s = s2
                if term:
                    break
            if ph.test is not None:
                out.append(ref.q_values())
                closed.append(closed_form_q(ref, p.gamma))
    return ref, out, closed


def closed_form_q(ref, gamma):
    """Q of the SR of the agent's replay memory (each pair's last outcome) under the agent's greedy
    policy (ties share), M[(s,a)] = e_{s'} + gamma P_pi N[s'] with N = (I - gamma P_pi)^-1: the fixed
    point SR-Dyna's greedy replay moves towards while its greedy sets hold."""
    n = ref.n
    P = np.zeros((n, n))
    for x in range(n):
        tried = [b for b in range(4) if (x, b) in ref.memory]
        if not tried:
            continue
        vals = ref.q[x]
        best = max(vals[b] for b in tried)
        greedy = [b for b in tried if vals[b] == best]
        for b in greedy:
            nxt, term = ref.memory[(x, b)]
            P[x, nxt] += 1.0 / len(greedy)
    terminal_next = {pair: term for pair, (nxt, term) in ref.memory.items()}
    N = np.linalg.inv(np.eye(n) - gamma * P)
    q = np.zeros((n, 4))
    w = np.array(ref.w)
    for (x, b), (nxt, _term) in ref.memory.items():
        row = np.eye(n)[nxt] if terminal_next[(x, b)] else N[nxt]
        q[x, b] = row @ w
    return q


def main() -> None:
    group = sys.argv[1] if len(sys.argv) > 1 else "continuous"
    r = int(sys.argv[2]) if len(sys.argv) > 2 else 0
    exp = load_experiments(load_params())["menezes-tolman-honzik"]
    s = exp.settings
    spec = s["agents"][f"SR-Dyna/{group}"]
    task = s["tasks"][group]
    captured = []
    orig = taskrun.greedy_walk

    def gw(q, table, start, target):
        captured.append(q.copy())
        return orig(q, table, start, target)

    taskrun.greedy_walk = gw
    try:
        t = taskrun.run_task(task, spec["agent"], spec["params"], r + 1, s["seed"]).tests[0]
    finally:
        taskrun.greedy_walk = orig
    kernel = captured[-(t.greedy.shape[1]) :]
    ref, qs, closed = reference_run(task, spec["params"], s["seed"], r)
    same = [bool(np.array_equal(a, b)) for a, b in zip(kernel, qs, strict=True)]
    print(
        f"{group} run {r}: kernel Q == reference Q bit for bit before/after each learning trial: {all(same)}"
        f" ({sum(same)}/{len(same)})"
    )
    print("greedy reaches:", t.greedy[-1].astype(int))
    g_cell = task.locations[0][1]
    table = taskrun.test_table(task, task.phases[-1])
    from latent.analysis.revaluation import greedy_path

    for j, (qa, qc) in enumerate(zip(qs[1:], closed, strict=True)):
        path, ok = greedy_path(qa, table, task.phases[-1].starts[0], g_cell)
        last = path[-1]
        print(
            f"after trial {j + 1:2d}: max Q agent {qa.max():.3f}, closed form of its memory {qc.max():.3f};"
            f" greedy reaches {ok}"
            + (
                ""
                if ok
                else f", stuck at {divmod(last, 30)}: agent Q {np.round(qa[last], 3)}"
                f" closed form {np.round(qc[last], 3)}"
            )
        )
    stale = sorted((divmod(x, 30), b, nxt, term) for (x, b), (nxt, term) in ref.memory.items() if x == g_cell)
    print("memory of G's pairs at the end (cell, action, next, terminal):", stale)


if __name__ == "__main__":
    main()
