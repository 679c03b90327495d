"""Prioritized sweeping's tie rule (``queue_ties``, issue 24): each rule bit for bit against the
plain-Python transcription on the book's blocking maze, where alpha 1 makes exact ties common (the
queue itself against a sorted-list oracle: tests/test_sweep_queue.py)."""

from __future__ import annotations

import pytest
from against_reference import kernel_equals_reference

from latent.agents.params import AgentParams
from latent.common.errors import ConfigError
from latent.run.simulate import RunConfig, simulate_one
from latent.world.transitions import world_of

STEPS, SWITCH = 400, 200


def _config(ties: str, seed: int) -> RunConfig:
    params = AgentParams.from_mapping(
        "prioritized-sweeping",
        {"alpha": 1.0, "gamma": 0.95, "epsilon": 0.1, "planning_steps": 5, "theta": 1e-4, "queue_ties": ties},
    )
    return RunConfig(
        maze="blocking", agent="prioritized-sweeping", params=params, steps=STEPS, switch_step=SWITCH, seed=seed
    )


@pytest.fixture(scope="module")
def kernel_runs():
    return {ties: simulate_one(_config(ties, 7)) for ties in ("random", "fifo", "index")}


@pytest.mark.parametrize("ties", ["random", "fifo", "index"])
def test_each_tie_rule_equals_the_transcription_on_the_blocking_maze(kernel_runs, ties):
    kernel_equals_reference(
        _config(ties, 7),
        world_of("blocking").maze,
        fast=kernel_runs[ties],
        alpha=1.0,
        gamma=0.95,
        epsilon=0.1,
        k=5,
        theta=1e-4,
        queue_ties=ties,
    )


def test_the_tie_rule_decides_the_run(kernel_runs):
    """With alpha 1 exact ties occur, so the three rules give three different runs."""
    q = {ties: run.q_final.tobytes() for ties, run in kernel_runs.items()}
    assert len(set(q.values())) == 3


def test_default_is_random_and_a_bad_rule_is_one_line():
    assert AgentParams().queue_ties == "random"
    with pytest.raises(ConfigError, match=r"^queue_ties: 'lifo' must be one of random, fifo, index$"):
        AgentParams.from_mapping("prioritized-sweeping", {"queue_ties": "lifo"})
    with pytest.raises(ConfigError, match=r"queue_ties: not a parameter of dyna-q"):
        AgentParams.from_mapping("dyna-q", {"queue_ties": "fifo"})
