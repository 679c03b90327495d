"""``mbv``: model-based values, value iteration on the learned model after every real step, compiled.

Russek et al. 2017 (PLoS Comput Biol 13(9): e1005768) set the SR agents against a fully
model-based learner, which plans by dynamic programming on a learned model and so passes reward,
transition and policy revaluation alike. This is that learner in its plainest tabular form:

- the model is the ``last`` model of :mod:`latent.agents.models` (the last outcome, reward and
  terminal flag of each tried pair; exact in a deterministic maze);
- after each real step, sweeps of Bellman optimality backups over the tried pairs, in first-tried
  order and in place (Gauss-Seidel), ``Q(s, a) = r + gamma max_b Q(s', b)`` (no bootstrap from a
  terminal outcome; :func:`latent.agents.models.last_target`), starting from the Q left by the
  previous step;
- **stopping rule**: after the first sweep whose largest change ``|new - old|`` is at most
  ``sweep_tolerance``, or after ``max_sweeps`` sweeps, whichever comes first. With gamma < 1 the
  backups are a gamma-contraction in the max norm, so when the rule stops on the tolerance, Q is
  within ``sweep_tolerance * gamma / (1 - gamma)`` of the model's optimal values. The default, 0,
  sweeps until no Q changes at all (the floating-point fixed point), because a positive tolerance
  leaves residual values that steer the agent: when a change (the blocking maze's switch) leaves the
  model no path to the goal, the values should fall to 0, but each step stops once they shrink by
  less than the tolerance a sweep, and the tiny values left still point the greedy policy at the
  old, blocked route. Measured (blocking maze, switch at 1000, 20 runs, seed 1, gamma 0.95, epsilon
  0.1): goals in steps 1001-1500 / 2501-3000, 0.3 / 2.7 with tolerance 1e-8 against 4.8 / 16.2 with
  0, at 104 against 528 backups a step;
- untried pairs keep Q = 0 (nothing is known of them; the rewards of these mazes are >= 0);
- acting is epsilon-greedy on Q with ties broken uniformly at random (:func:`latent.agents.compiled.epsilon_greedy`).

Once the model holds every reachable pair, Q is value iteration on the true world
(``tests/test_mbv.py`` checks it against :func:`latent.analysis.oracles.value_iteration`).
``updates`` counts backups: the tried pairs times the sweeps, every real step.
"""

from __future__ import annotations

from typing import NamedTuple

from latent.agents.compiled import acts_on_q
from latent.agents.models import N_OBSERVED, Model, allocate_model, last_target, model_view, observe
from latent.common.constants import MODEL_LAST as LAST
from latent.run.loop import implements, learn


class Params(NamedTuple):
    gamma: float
    epsilon: float
    sweep_tolerance: float
    max_sweeps: int


class State(NamedTuple):
    model: Model


def compiled_params(agent: str, p) -> Params:
    return Params(
        gamma=float(p.gamma),
        epsilon=float(p.epsilon),
        sweep_tolerance=float(p.sweep_tolerance),
        max_sweeps=int(p.max_sweeps),
    )


def allocate(n_states: int, params: Params) -> State:
    return State(model=allocate_model(n_states, LAST))


def model_arrays(state: State, params: Params, n_states: int):
    return model_view(state.model, False)


acts_on_q(Params)


@implements(learn, Params)
def _learn(params, state, q, s, a, r, s2, terminal, t, rng, segment):
    m = state.model
    observe(m, s, a, r, s2, terminal, t, False, LAST, 1.0)
    n_observed = m.counts[N_OBSERVED]
    gamma = params.gamma
    backups = 0
    for _ in range(params.max_sweeps):
        largest = 0.0
        for i in range(n_observed):
            p = m.observed[i]
            target = last_target(m, q, p, gamma, 0.0)
            change = abs(target - q[p >> 2, p & 3])
            if change > largest:
                largest = change
            q[p >> 2, p & 3] = target
        backups += n_observed
        if largest <= params.sweep_tolerance:
            break
    return backups
