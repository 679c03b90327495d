"""Offline replay for a phased task (:mod:`latent.tasks.run`): ``n`` replayed updates with no real
step, each agent family's own per-step replay run on its own, drawing from the planning stream.

- Dyna-Q / Dyna-Q+ (family ``tabular``): :func:`latent.agents.tabular.plan`, the planning loop its
  ``learn`` runs after every real step.
- SR-Dyna (family ``successor``): :func:`successor_replay`, the replay loop of
  :func:`latent.agents.successor._learn` (Russek et al. 2017, SR-Dyna; a pair drawn uniformly
  among the observed ones, ``p = observed[floor(u * n)]``, its M row updated towards its last
  outcome with the greedy policy, epsilon = 0), written out here with the family's own
  ``sr_update`` so the family module stays as its author keeps it. ``t`` is unused (no time bonus).
"""

from __future__ import annotations

from latent.agents.models import N_OBSERVED
from latent.agents.successor import sr_update
from latent.common.jit import njit


@njit(nogil=True, cache=True)
def successor_replay(params, state, q, t, rng, n):  # noqa: ARG001 -- t: the routines' common signature
    mem = state.model
    n_observed = mem.counts[N_OBSERVED]
    for _ in range(n):
        p = mem.observed[int(rng.random() * n_observed)]
        sr_update(state, q, p >> 2, p & 3, mem.model_next[p], mem.model_terminal[p], 0.0, params.gamma, params.alpha)
