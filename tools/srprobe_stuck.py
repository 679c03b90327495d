"""srprobe: where SR-Dyna's greedy walk fails in menezes-tolman-honzik (measurement script).
python tools/srprobe_stuck.py [GROUP] [RUNS]: per learning trial, among runs whose walk fails, the
fraction that fail on a self-loop action (the cell's first maximal action runs into a wall or a door's
back side); and the mean over runs of max Q (the reward is 1, so an exact SR gives at most 1)."""

from __future__ import annotations

import sys

import numpy as np

from latent.analysis.revaluation import greedy_path
from latent.tasks import run as taskrun
from pipeline.experiments import load_experiments, load_params


def main() -> None:
    group = sys.argv[1] if len(sys.argv) > 1 else "continuous"
    runs = int(sys.argv[2]) if len(sys.argv) > 2 else 40
    s = load_experiments(load_params())["menezes-tolman-honzik"].settings
    spec, task = s["agents"][f"SR-Dyna/{group}"], s["tasks"][group]
    cap = []
    orig = taskrun.greedy_walk

    def gw(q, table, start, target):
        cap.append((q.copy(), table, start, target))
        return orig(q, table, start, target)

    taskrun.greedy_walk = gw
    try:
        t = taskrun.run_task(task, spec["agent"], spec["params"], runs, s["seed"]).tests[0]
    finally:
        taskrun.greedy_walk = orig
    per = t.greedy.shape[1]
    for j in range(per):
        fails = selfloop = 0
        maxq = []
        for r in range(runs):
            q, table, start, target = cap[r * per + j]
            maxq.append(q.max())
            path, ok = greedy_path(q, table, start, target)
            if not ok:
                fails += 1
                last = path[-1]
                selfloop += int(table[last, int(np.argmax(q[last]))]) == last
        print(
            f"{group} trial {j:2d}: walk fails {fails}/{runs}, on a self-loop action {selfloop}; "
            f"mean max Q {np.mean(maxq):.3f}"
        )


if __name__ == "__main__":
    main()
