"""SHA-256 fingerprints of prioritized sweeping's runs, to show that a change of its queue changes no
result (issue 21): per config and tie rule, the hash of every run's states, actions, next states,
rewards, final Q table and update counts; then one hash over all of them.

Run it on two trees and compare the output (the ``latent`` imported is the first on the path):

    python benchmarks/ps_fingerprint.py [--runs 20]
    PYTHONPATH=/path/to/main/copy python benchmarks/ps_fingerprint.py [--runs 20]

The configs cover alpha 1 (exact ties everywhere) and 0.5, a small theta, each model (with slip so
that the count models hold several outcomes per pair, and without), model decay, a long queue
(n = 50) in the shortcut maze, the Dyna maze at f = 4 until optimal, and each tie rule for each.
"""

from __future__ import annotations

import argparse
import hashlib
from pathlib import Path

import numpy as np

from latent.run.simulate import RunConfig, simulate

BASE = {"alpha": 1.0, "gamma": 0.95, "epsilon": 0.1, "planning_steps": 5, "theta": 1e-4}

# (label, maze, agent settings, protocol settings)
CONFIGS = (
    ("blocking last alpha 1", "blocking", {}, {"steps": 3000, "switch_step": 1000}),
    (
        "blocking last alpha 0.5 theta 1e-8 n 10",
        "blocking",
        {"alpha": 0.5, "gamma": 0.9, "planning_steps": 10, "theta": 1e-8},
        {"steps": 3000, "switch_step": 1000},
    ),
    (
        "shortcut last n 50",
        "shortcut",
        {"planning_steps": 50},
        {"steps": 6000, "switch_step": 3000},
    ),
    (
        "blocking sample slip 0.2 alpha 0.5",
        "blocking",
        {"alpha": 0.5, "gamma": 0.9, "planning_steps": 10, "model": "sample"},
        {"steps": 3000, "switch_step": 1000, "slip": 0.2},
    ),
    (
        "blocking sample alpha 1 slip 0.1 n 20",
        "blocking",
        {"planning_steps": 20, "model": "sample"},
        {"steps": 2000, "switch_step": 700, "slip": 0.1},
    ),
    (
        "blocking expected slip 0.2 decay 0.9",
        "blocking",
        {"alpha": 0.5, "planning_steps": 10, "model": "expected", "model_decay": 0.9},
        {"steps": 3000, "switch_step": 1000, "slip": 0.2},
    ),
    (
        "blocking expected alpha 1 no slip",
        "blocking",
        {"model": "expected"},
        {"steps": 3000, "switch_step": 1000},
    ),
    (
        "dyna-maze@4 until optimal",
        "dyna-maze@4",
        {"alpha": 0.5, "planning_steps": 5, "theta": 1e-4},
        {"episodes": 300, "max_steps": 200_000, "until_optimal": 0.2},
    ),
)
TIES = ("random", "fifo", "index")


def fingerprint(result) -> str:
    h = hashlib.sha256()
    for name in ("states", "actions", "next_states", "rewards", "lengths", "updates", "q_final"):
        array = np.ascontiguousarray(getattr(result, name))
        h.update(name.encode())
        h.update(str(array.dtype).encode() + str(array.shape).encode())
        h.update(array.tobytes())
    return h.hexdigest()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20)
    args = parser.parse_args()
    import latent

    print(f"latent from {Path(latent.__file__).parent}")
    total = hashlib.sha256()
    for label, maze, params, protocol in CONFIGS:
        for ties in TIES:
            config = RunConfig.build(
                maze,
                "prioritized-sweeping",
                {**BASE, **params, "queue_ties": ties},
                {**protocol, "runs": args.runs, "seed": 11},
            )
            result = simulate(config, workers=1)
            digest = fingerprint(result)
            total.update(digest.encode())
            print(f"{label:42s} {ties:7s} updates {int(result.updates.sum()):>9d} {digest[:16]}")
    print(f"all: {total.hexdigest()}")


if __name__ == "__main__":
    main()
