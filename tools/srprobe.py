# ruff: noqa: B023 -- the ablation hook is defined and used inside one loop iteration
"""Probe of SR-Dyna's loss of the route in menezes-tolman-honzik (helper srprobe; measurement script).

python tools/srprobe.py [--runs N] [--ablation NAME] [--agent LABEL] [--groups g1,g2]

Prints per group the fraction of runs whose greedy path reaches G before learning trial 1 and after
each learning trial, and the mean steps of trials 1-20. Ablations patch the task or agent settings:
  none            as params.yaml
  k0              planning_steps 0 (SR-Dyna without replay, = SR-TD)
  k50             planning_steps 50
  forget          the replay memory is emptied at the start of the learning phase
  alpha01         alpha 0.1
  grows           at the start of learning G's four SR rows are set to the row of a move into G's exit
                  (what they are after targeted pre-exposure, where G ends every trial)
  both            forget and grows
  mreset          at the start of learning the SR M (and Q) is set to 0, the replay memory kept
"""

from __future__ import annotations

import argparse
import dataclasses

from latent.tasks import run as taskrun
from pipeline.experiments import load_experiments, load_params


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--ablation", default="none")
    ap.add_argument("--agent", default="SR-Dyna")
    ap.add_argument("--groups", default="targeted,continuous,mistargeted,none")
    a = ap.parse_args()
    exp = load_experiments(load_params())["menezes-tolman-honzik"]
    s = exp.settings
    for g in a.groups.split(","):
        spec = s["agents"][f"{a.agent}/{g}"]
        params = spec["params"]
        if a.ablation.startswith("k"):
            params = dataclasses.replace(params, planning_steps=int(a.ablation[1:]))
        if a.ablation == "alpha01":
            params = dataclasses.replace(params, alpha=0.1)
        task = s["tasks"][g]
        orig = taskrun.advance
        if a.ablation in ("forget", "grows", "both", "mreset"):
            # empty the replay memory when the learning phase starts (after the pre-exposure trials)
            from latent.agents.models import N_OBSERVED, N_VISITED

            pre_calls = task.phases[0].trials if task.phases[0].name == "pre-exposure" else 0
            calls = {"state": None, "n": 0}

            def advance(seg, protocol, cparams, state, q, *rest):
                if calls["state"] is not state:
                    calls["state"], calls["n"] = state, 0
                if calls["n"] == pre_calls and a.ablation == "mreset" and pre_calls:
                    state.m[:] = 0.0  # the SR from pre-exposure dropped, its memory kept
                    q[:] = 0.0
                if calls["n"] == pre_calls and a.ablation in ("grows", "both") and pre_calls:
                    # G's four SR rows set to what a terminal G gives (every action into G's exit)
                    g_cell, exit_ = task.locations[0][1], q.shape[0] - len(task.locations)
                    for b in range(4):
                        state.m[g_cell * 4 + b, :] = 0.0
                        state.m[g_cell * 4 + b, exit_] = 1.0
                        q[g_cell, b] = state.m[g_cell * 4 + b] @ state.w
                if calls["n"] == pre_calls and a.ablation in ("forget", "both"):
                    mem = state.model
                    mem.seen[:] = False
                    mem.visited[:] = False
                    mem.n_tried[:] = 0
                    mem.counts[N_OBSERVED] = 0
                    mem.counts[N_VISITED] = 0
                calls["n"] += 1
                return orig(seg, protocol, cparams, state, q, *rest)

            taskrun.advance = advance
            try:
                t = taskrun.run_task(task, spec["agent"], params, a.runs, s["seed"]).tests[0]
            finally:
                taskrun.advance = orig
            greedy, lengths = t.greedy, t.lengths
        else:
            t = taskrun.run_task(task, spec["agent"], params, a.runs, s["seed"]).tests[0]
            greedy, lengths = t.greedy, t.lengths
        print(
            f"{a.agent}/{g} [{a.ablation}] reach before/after trials 0..20:",
            " ".join(f"{x:.2f}" for x in greedy.mean(axis=0)),
        )
        print("   steps trials 1..20:", " ".join(f"{x:.0f}" for x in lengths.mean(axis=0)))


if __name__ == "__main__":
    main()
