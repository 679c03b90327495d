"""SHA-256 fingerprints of the Q-learning / Dyna-Q / Dyna-Q+ family's runs (and a few of every other
compiled family's), to show that a change of the compiled code leaves every result bit for bit as it was.

Each configuration's fingerprint hashes, over all its runs, the per-step states, actions, rewards,
next states and episodes, the final Q tables (float64 bytes) and the update counts. The
configurations cover every model (``last``, ``sample``, ``expected``), both planning draws
(``pairs``, ``states``), Dyna-Q+'s bonus, a model decay, the blocking maze with its switch, the
Dyna maze at f = 4 and 16, a slippery world (so count models hold several outcomes) and the
offline replay of a phased task (russek-detour, which calls the planning loop with a large n).
Run it in two source trees and compare the output (one line per configuration, then the hash of
all of them):

    PYTHONPATH=/path/to/other/tree python tools/fingerprint_runs.py > other.txt
    python tools/fingerprint_runs.py > this.txt && diff other.txt this.txt
"""

from __future__ import annotations

import copy
import hashlib
import sys
from pathlib import Path

import numpy as np

SEEDS = (0, 7, 2024)


def configs() -> list[tuple[str, str, dict, dict]]:
    """(maze, agent, agent settings, protocol) of every fingerprinted configuration."""
    out = []
    base = {"alpha": 0.5, "gamma": 0.95, "epsilon": 0.1}
    for maze, protocol in (
        ("blocking", {"steps": 3000, "switch_step": 1000}),
        ("dyna-maze@4", {"steps": 20000}),
        ("dyna-maze@16", {"steps": 60000}),
        ("dyna-maze", {"steps": 4000, "slip": 0.2}),
    ):
        out.append((maze, "q-learning", dict(base), protocol))
        for agent in ("dyna-q", "dyna-q+"):
            for model in ("last", "sample", "expected"):
                for sample in ("pairs", "states"):
                    values = {**base, "planning_steps": 5 if "@16" in maze else 10, "model": model}
                    values["planning_sample"] = sample
                    if agent == "dyna-q+":
                        values["kappa"] = 1e-3
                    out.append((maze, agent, values, protocol))
            if "slip" in protocol or "switch_step" in protocol:
                out.append(
                    (maze, agent, {**base, "planning_steps": 7, "model": "sample", "model_decay": 0.9}, protocol)
                )
    out.append(("dyna-maze", "dyna-q", {**base, "planning_steps": 50}, {"episodes": 30, "until_optimal": 0.2}))
    # The other families: their Q and model arrays are allocated by the same code (latent.common.memory).
    blocking = {"steps": 3000, "switch_step": 1000}
    out.append(("blocking", "prioritized-sweeping", {**base, "planning_steps": 10, "theta": 1e-4}, blocking))
    out.append(
        ("dyna-maze@4", "prioritized-sweeping", {**base, "planning_steps": 5, "model": "sample"}, {"steps": 20000})
    )
    out.append(("blocking", "sr-td", {**base, "alpha_w": 0.3}, blocking))
    out.append(("blocking", "sr-dyna", {**base, "alpha_w": 0.3, "planning_steps": 10}, blocking))
    out.append(("blocking", "sr-mb", {"gamma": 0.9, "epsilon": 0.1, "alpha_w": 0.2}, blocking))
    out.append(("blocking", "mbv", {"gamma": 0.9, "epsilon": 0.1}, blocking))
    return out


def digest(arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str((a.dtype.str, a.shape)).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def run_fingerprints() -> list[str]:
    from latent.run.config import RunConfig
    from latent.run.simulate import simulate

    lines = []
    for maze, agent, values, protocol in configs():
        for seed in SEEDS:
            config = RunConfig.build(maze, agent, values, {**protocol, "runs": 3, "seed": seed})
            r = simulate(config, workers=1)
            arrays = (r.states, r.actions, r.rewards, r.next_states, r.episodes, r.q_final, r.updates, r.lengths)
            lines.append(
                f"{maze} {agent} {sorted(values.items())} {sorted(protocol.items())} seed {seed}: {digest(arrays)}"
            )
    return lines


def replay_fingerprints() -> list[str]:
    """The offline replay of russek-detour's Dyna-Q curves (the planning loop called with n = replay)."""
    import latent
    from latent.tasks.run import run_task

    root = Path(latent.__file__).resolve().parents[1]  # the tree whose latent runs (PYTHONPATH)
    sys.path.insert(0, str(root))
    from pipeline.experiments import load_params
    from pipeline.kinds import phased

    raw = copy.deepcopy(load_params(root / "params.yaml")["experiments"]["russek-detour"])
    exp = phased.parse("russek-detour", raw, "experiments.russek-detour")
    task = exp.settings["tasks"][None]
    lines = []
    for label, spec in exp.settings["agents"].items():
        if spec["agent"] not in ("dyna-q", "dyna-q+"):
            continue
        replay = int(raw["agents"][label].get("replay", 0))
        res = run_task(task, spec["agent"], spec["params"], 2, 5, replay=replay)
        arrays = [res.updates]
        for t in res.tests:
            arrays += [t.q_before, t.lengths, t.ends, t.greedy, t.greedy_length]
        lines.append(f"russek-detour {label}: {digest(arrays)}")
    return lines


def main() -> None:
    lines = run_fingerprints() + replay_fingerprints()
    for line in lines:
        print(line)
    print(f"all {len(lines)}: {hashlib.sha256(chr(10).join(lines).encode()).hexdigest()}")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
