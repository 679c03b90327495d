"""The compiled kernel against a plain-Python transcription of the book's algorithms, bit for bit."""

from __future__ import annotations

from against_reference import kernel_equals_reference
from conftest import maze_texts
from hypothesis import given, settings
from hypothesis import strategies as st

from latent.agents.params import AgentParams
from latent.run.simulate import RunConfig
from latent.world.mazes import parse_maze

STEPS = 150  # a run's length (sr-mb's test runs 100)
KAPPA, THETA = 0.01, 1e-4  # Dyna-Q+'s bonus, prioritized sweeping's threshold


def _config(tmp_path_factory, text, agent, values, seed, switch, slip, tolerance=None, steps=STEPS) -> RunConfig:
    """The config of ``agent`` with ``values`` on the maze ``text`` (written to a fresh file)."""
    path = tmp_path_factory.mktemp("m") / "m.txt"
    path.write_text(text)
    params = AgentParams.from_mapping(agent, values)
    return RunConfig(
        maze=str(path),
        agent=agent,
        params=params,
        steps=steps,
        switch_step=switch,
        slip=slip,
        seed=seed,
        until_optimal=tolerance,
    )


def _book_values(agent: str, values: dict, k: int, sample: str, ties: str) -> dict:
    """``values`` and what the book's agent reads besides: k, the planning draw, the bonus, the queue."""
    values = dict(values)
    if agent != "q-learning":
        values["planning_steps"] = k
    if agent in ("dyna-q", "dyna-q+"):
        values["planning_sample"] = sample
    if agent == "dyna-q+":
        values["kappa"] = KAPPA
    if agent == "prioritized-sweeping":
        values["theta"] = THETA
        values["queue_ties"] = ties
    return values


@given(
    text=maze_texts(max_side=6),
    seed=st.integers(0, 2**32 - 1),
    agent=st.sampled_from(["q-learning", "dyna-q", "dyna-q+", "prioritized-sweeping"]),
    alpha=st.floats(0.1, 1.0),
    gamma=st.floats(0.5, 1.0),
    epsilon=st.floats(0.0, 0.5),
    k=st.integers(1, 8),
    slip=st.sampled_from([0.0, 0.2]),
    switch=st.one_of(st.none(), st.integers(1, 149)),
    sample=st.sampled_from(["pairs", "states"]),
    tolerance=st.sampled_from([None, None, 0.0, 0.2, 1.0]),
    ties=st.sampled_from(["random", "fifo", "index"]),
)
def test_kernel_equals_the_book_transcription(
    tmp_path_factory, text, seed, agent, alpha, gamma, epsilon, k, slip, switch, sample, tolerance, ties
):
    values = _book_values(agent, {"alpha": alpha, "gamma": gamma, "epsilon": epsilon}, k, sample, ties)
    config = _config(tmp_path_factory, text, agent, values, seed, switch, slip, tolerance)
    kernel_equals_reference(
        config,
        parse_maze(text),
        alpha=alpha,
        gamma=gamma,
        epsilon=epsilon,
        k=k,
        kappa=KAPPA,
        theta=THETA,
        planning_sample=sample,
        queue_ties=ties,
    )


@given(
    text=maze_texts(max_side=5),
    seed=st.integers(0, 2**32 - 1),
    agent=st.sampled_from(["dyna-q", "dyna-q+", "prioritized-sweeping"]),
    model=st.sampled_from(["sample", "expected"]),
    decay=st.sampled_from([1.0, 0.7]),
    alpha=st.floats(0.1, 1.0),
    gamma=st.floats(0.5, 1.0),
    epsilon=st.floats(0.0, 0.5),
    k=st.integers(1, 8),
    slip=st.sampled_from([0.0, 0.2, 0.4]),
    switch=st.one_of(st.none(), st.integers(1, 149)),
    sample=st.sampled_from(["pairs", "states"]),
    ties=st.sampled_from(["random", "fifo", "index"]),
)
def test_kernel_count_models_equal_the_transcription(
    tmp_path_factory, text, seed, agent, model, decay, alpha, gamma, epsilon, k, slip, switch, sample, ties
):
    """The count models (S&B section 8.5; Moore & Atkeson 1993 for prioritized sweeping), bit for bit,
    down to the model's outcome cells and decayed counts."""
    values = {"alpha": alpha, "gamma": gamma, "epsilon": epsilon, "model": model, "model_decay": decay}
    config = _config(tmp_path_factory, text, agent, _book_values(agent, values, k, sample, ties), seed, switch, slip)
    counts: dict = {}
    fast = kernel_equals_reference(
        config,
        parse_maze(text),
        alpha=alpha,
        gamma=gamma,
        epsilon=epsilon,
        k=k,
        kappa=KAPPA,
        theta=THETA,
        planning_sample=sample,
        queue_ties=ties,
        model_kind=model,
        model_decay=decay,
        counts_out=counts,
    )
    kernel_model = {}
    for pair in range(fast.model_outcomes.shape[0]):
        used = fast.model_outcomes[pair] >= 0
        if used.any():
            kernel_model[divmod(pair, 4)] = list(
                zip(fast.model_outcomes[pair][used].tolist(), fast.model_counts[pair][used].tolist())
            )
    assert kernel_model == {pair: [(o[0], o[3]) for o in outs] for pair, outs in counts.items()}


@settings(max_examples=20)
@given(
    text=maze_texts(max_side=6),
    seed=st.integers(0, 2**32 - 1),
    agent=st.sampled_from(["sr-td", "sr-dyna"]),
    alpha=st.floats(0.1, 1.0),
    alpha_w=st.floats(0.1, 1.0),
    gamma=st.floats(0.5, 0.99),
    epsilon=st.floats(0.0, 0.5),
    k=st.integers(0, 8),
    slip=st.sampled_from([0.0, 0.2]),
    switch=st.one_of(st.none(), st.integers(1, 149)),
    tolerance=st.sampled_from([None, None, 0.0, 1.0]),
)
def test_kernel_sr_agents_equal_the_transcription(
    tmp_path_factory, text, seed, agent, alpha, alpha_w, gamma, epsilon, k, slip, switch, tolerance
):
    """sr-td and sr-dyna (latent.agents.successor) against reference_agents.SuccessorReference, bit
    for bit: the steps, Q = M w, and the counts of SR row updates."""
    values = {"alpha": alpha, "alpha_w": alpha_w, "gamma": gamma, "epsilon": epsilon}
    if agent == "sr-dyna":
        values["planning_steps"] = k
    config = _config(tmp_path_factory, text, agent, values, seed, switch, slip, tolerance)
    fast = kernel_equals_reference(
        config, parse_maze(text), alpha=alpha, alpha_w=alpha_w, gamma=gamma, epsilon=epsilon, k=k
    )
    assert fast.updates == len(fast.states) * (1 + (k if agent == "sr-dyna" else 0))


@settings(max_examples=12)
@given(
    text=maze_texts(max_side=4),
    seed=st.integers(0, 2**32 - 1),
    alpha_w=st.floats(0.1, 1.0),
    gamma=st.floats(0.5, 0.99),
    epsilon=st.floats(0.0, 0.5),
    slip=st.sampled_from([0.0, 0.2]),
    switch=st.one_of(st.none(), st.integers(1, 99)),
)
def test_kernel_sr_mb_equals_the_transcription(tmp_path_factory, text, seed, alpha_w, gamma, epsilon, slip, switch):
    """sr-mb (M recomputed by Gauss-Jordan from the learned model) against the transcription, bit for bit."""
    values = {"alpha_w": alpha_w, "gamma": gamma, "epsilon": epsilon}
    config = _config(tmp_path_factory, text, "sr-mb", values, seed, switch, slip, steps=100)
    learner: list = []
    fast = kernel_equals_reference(
        config, parse_maze(text), alpha=None, alpha_w=alpha_w, gamma=gamma, epsilon=epsilon, learner_out=learner
    )
    assert fast.updates == learner[0].updates()


@settings(max_examples=15)
@given(
    text=maze_texts(max_side=6),
    seed=st.integers(0, 2**32 - 1),
    gamma=st.floats(0.5, 0.99),
    epsilon=st.floats(0.0, 0.5),
    tolerance=st.sampled_from([0.0, 1e-8, 0.05]),
    max_sweeps=st.sampled_from([1, 3, 1000]),
    slip=st.sampled_from([0.0, 0.2]),
    switch=st.one_of(st.none(), st.integers(1, 149)),
)
def test_kernel_mbv_equals_the_transcription(
    tmp_path_factory, text, seed, gamma, epsilon, tolerance, max_sweeps, slip, switch
):
    """mbv (value iteration on the learned model after every real step) against the transcription,
    bit for bit, with both ends of its stopping rule (the tolerance and the sweep cap)."""
    values = {"gamma": gamma, "epsilon": epsilon, "sweep_tolerance": tolerance, "max_sweeps": max_sweeps}
    config = _config(tmp_path_factory, text, "mbv", values, seed, switch, slip)
    learner: list = []
    fast = kernel_equals_reference(
        config,
        parse_maze(text),
        alpha=None,
        gamma=gamma,
        epsilon=epsilon,
        learner_out=learner,
        sweep_tolerance=tolerance,
        max_sweeps=max_sweeps,
    )
    assert fast.updates == learner[0].updates()
