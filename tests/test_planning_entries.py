"""Dyna-Q's packed planning entries (latent.agents.tabular.plan_records) and the huge-page arrays
(latent.common.memory): the entries equal the model after runs whose outcomes change, and
``memory.zeros`` is ``np.zeros`` at another address. (That the runs are bit for bit those of the
plain loop is tests/test_reference.py's transcription check and tools/fingerprint_runs.py's hashes.)"""

from __future__ import annotations

import numpy as np
import pytest

from latent.agents.models import N_OBSERVED
from latent.common import memory
from latent.run.compiled import run_with_state
from latent.run.config import RunConfig
from latent.world.transitions import world_of


@pytest.mark.parametrize(
    ("agent", "values", "protocol"),
    [
        ("dyna-q", {"planning_steps": 5}, {"steps": 3000, "switch_step": 1000}),  # the block moves: outcomes change
        ("dyna-q+", {"planning_steps": 20, "kappa": 1e-3}, {"steps": 2000, "slip": 0.3}),  # modelled untried pairs
    ],
)
def test_entries_equal_the_model(agent, values, protocol):
    config = RunConfig.build("blocking", agent, values, {**protocol, "seed": 3})
    _, state = run_with_state(config, world_of("blocking"), 0)
    m = state.model
    n = int(m.counts[N_OBSERVED])
    pairs = m.observed[:n]
    entries = state.record[:n]
    assert n > 50
    assert (entries["pair"] == pairs).all()
    assert (state.record_of[pairs] == np.arange(n)).all()
    assert (entries["next"] == np.where(m.model_terminal[pairs], -1, m.model_next[pairs])).all()
    assert (entries["reward"] == m.model_reward[pairs]).all()
    assert (entries["next"] == -1).any() and (entries["reward"] == 1.0).any()


def test_entries_unused_without_the_last_model_or_with_states():
    for values in ({"planning_steps": 5, "model": "sample"}, {"planning_steps": 5, "planning_sample": "states"}):
        config = RunConfig.build("blocking", "dyna-q", values, {"steps": 200})
        _, state = run_with_state(config, world_of("blocking"), 0)
        assert state.record.shape == (1,)


def test_zeros_is_np_zeros_on_a_huge_page_boundary():
    small = memory.zeros((10, 4), np.float64)
    assert small.shape == (10, 4) and small.dtype == np.float64 and not small.any()
    large = memory.zeros((100_000, 4), np.float64)  # 3.2 MB
    assert large.shape == (100_000, 4) and large.dtype == np.float64 and large.flags.c_contiguous
    assert large.ctypes.data % memory.HUGE_PAGE == 0
    assert not large.any()
    large[-1, -1] = 1.0  # writable to its last element
    record = memory.zeros(300_000, np.dtype([("a", np.int32), ("b", np.float64)], align=True))
    assert record.shape == (300_000,) and record.ctypes.data % memory.HUGE_PAGE == 0
