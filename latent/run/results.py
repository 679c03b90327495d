"""What a set of runs gives back: raw per-run, per-step arrays (:class:`RunResult`) and one run with
its Q snapshots and model (:class:`SingleRun`). Nothing is averaged here."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from latent.run.config import RunConfig

_NOTHING = np.empty(0, dtype=np.int8)


def padded_cumsum(rewards: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """(runs, T) float64 running sum over steps 1..t of ``rewards`` padded as :meth:`RunResult.stack`
    pads them (-1 past a run's ``lengths``): the padding is masked by step, not by sign, so a
    graph's negative reward counts and a run that ended early carries its total on flat."""
    inside = np.arange(rewards.shape[1]) < np.asarray(lengths)[:, None]
    return np.cumsum(np.where(inside, rewards, 0), axis=1, dtype=np.float64)


@dataclass(slots=True)
class RunOutput:
    """One run's arrays and totals, by name (the runner lets go of each array as it stacks them)."""

    states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_states: np.ndarray
    episodes: np.ndarray
    n_steps: int
    n_episodes: int
    updates: int
    q_final: np.ndarray
    snapshots: np.ndarray
    snapshot_steps: np.ndarray
    reached_optimal: bool = False
    model_next: np.ndarray | None = None  # (S * 4,) the model's next cell of each pair, -1 unknown
    last_tried: np.ndarray | None = None  # (S * 4,) the step each pair was last tried (0: never)
    model_outcomes: np.ndarray | None = None  # count models: (S * 4, 5) outcome cells, -1 unused
    model_counts: np.ndarray | None = None  # and their (decayed) counts
    # Beside each Q snapshot, what the family's snapshot_extra gives (the SR agents: "sr_field",
    # (n, S) the mean SR row of the agent's cell; "sr_w", (n, S) the reward weights); None otherwise.
    extras: dict[str, np.ndarray] | None = None


@dataclass(frozen=True, eq=False)
class RunResult:
    """Raw per-run, per-step arrays (``runs x T``; episode protocols padded with -1, see ``lengths``).

    ``rewards`` are the rewards received at each step (0 or 1); ``next_states`` the cell reached;
    ``episodes`` the 0-based episode index of each step. ``n_episodes`` counts completed episodes.
    ``updates`` counts Q-updates (a real update and each planning update count one).
    ``reached_optimal`` says, per run, whether the ``until_optimal`` check stopped it (all False when
    the protocol is off); ``lengths`` is then the real steps until optimal.
    """

    config: RunConfig
    states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_states: np.ndarray
    episodes: np.ndarray
    lengths: np.ndarray
    n_episodes: np.ndarray
    updates: np.ndarray
    q_final: np.ndarray
    reached_optimal: np.ndarray
    seconds: float = 0.0
    # With ``simulate(..., snapshot_every=k)``: (runs, n, S, 4) Q after steps 0, k, 2k, ... of each
    # run (NaN past a run's end) and the (n,) steps they were taken at. Never cached.
    q_snapshots: np.ndarray | None = None
    snapshot_steps: np.ndarray | None = None
    # True when read back from the results cache (how it was obtained, not part of the result).
    cached: bool = False

    @property
    def runs(self) -> int:
        return int(self.lengths.shape[0])

    def cumulative_reward(self) -> np.ndarray:
        """(runs, T) reward summed over steps 1..t (a finished run's total carries on flat: its
        padding, -1 past ``lengths``, is masked by step, not by sign, so a graph's negative reward
        counts)."""
        return padded_cumsum(self.rewards, self.lengths)

    def episode_lengths(self) -> np.ndarray:
        """(runs, max episodes) steps of each completed episode; NaN where a run did not finish it."""
        n = int(self.n_episodes.max()) if self.runs else 0
        out = np.full((self.runs, n), np.nan)
        for r in range(self.runs):
            ep = self.episodes[r, : self.lengths[r]]
            counts = np.bincount(ep, minlength=n)[:n]
            done = int(self.n_episodes[r])
            out[r, :done] = counts[:done]
        return out

    @classmethod
    def stack(
        cls, config: RunConfig, outs: Sequence[RunOutput], seconds: float, snapshot_every: int, n_states: int
    ) -> RunResult:
        """The runs' outputs as ``runs x T`` arrays, padded with -1. Each run's own array is let go
        as soon as it is copied, so the runs' arrays and the stacked ones are never both held whole."""
        lengths = np.array([o.n_steps for o in outs], dtype=np.int64)
        width = 0 if config.totals_only else int(lengths.max())

        def stacked(name: str, dtype) -> np.ndarray:
            first = getattr(outs[0], name)
            if len(outs) == 1 and len(first) == width and first.dtype == dtype:
                arr = first.reshape(1, width)  # one run: its array itself, no copy
            else:
                arr = np.full((len(outs), width), -1, dtype=dtype)
                for r, o in enumerate(outs):
                    arr[r, : len(getattr(o, name))] = getattr(o, name)
                    setattr(o, name, _NOTHING)  # not a view of it, which would keep it alive
            setattr(outs[0], name, _NOTHING)
            return arr

        q_snapshots = snapshot_steps = None
        if snapshot_every:
            n = max(len(o.snapshots) for o in outs)
            snapshot_steps = np.arange(n, dtype=np.int64) * snapshot_every
            q_snapshots = np.full((len(outs), n, n_states, 4), np.nan)
            for r, o in enumerate(outs):
                q_snapshots[r, : len(o.snapshots)] = o.snapshots
        return cls(
            config=config,
            states=stacked("states", np.int32),
            actions=stacked("actions", np.int8),
            rewards=stacked("rewards", np.int8),
            next_states=stacked("next_states", np.int32),
            episodes=stacked("episodes", np.int32),
            lengths=lengths,
            n_episodes=np.array([o.n_episodes for o in outs], dtype=np.int64),
            updates=np.array([o.updates for o in outs], dtype=np.int64),
            q_final=np.stack([o.q_final for o in outs]),
            reached_optimal=np.array([bool(o.reached_optimal) for o in outs], dtype=bool),
            seconds=seconds,
            q_snapshots=q_snapshots,
            snapshot_steps=snapshot_steps,
        )


@dataclass(frozen=True)
class SingleRun:
    """One run with its Q snapshots (for recordings)."""

    states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_states: np.ndarray
    episodes: np.ndarray
    n_episodes: int
    updates: int
    q_final: np.ndarray
    snapshots: np.ndarray
    snapshot_steps: np.ndarray
    model_next: np.ndarray  # (S * 4,) the model's next cell of pair s * 4 + a; -1 where unknown
    last_tried: np.ndarray  # (S * 4,) step at which the pair was last tried (0 = never)
    reached_optimal: bool = False  # the until_optimal check stopped the run
    # Count models only (None for ``last``): (S * 4, 5) the outcome cells of pair s * 4 + a in
    # first-seen order (-1 in unused slots) and their (decayed) counts (0 there).
    model_outcomes: np.ndarray | None = None
    model_counts: np.ndarray | None = None
    extras: dict[str, np.ndarray] | None = None  # RunOutput.extras, one row per snapshot

    @classmethod
    def of(cls, o: RunOutput) -> SingleRun:
        n_pairs = o.q_final.shape[0] * 4
        return cls(
            states=o.states,
            actions=o.actions,
            rewards=o.rewards,
            next_states=o.next_states,
            episodes=o.episodes,
            n_episodes=int(o.n_episodes),
            updates=int(o.updates),
            q_final=o.q_final,
            snapshots=o.snapshots,
            snapshot_steps=o.snapshot_steps,
            model_next=o.model_next if o.model_next is not None else np.full(n_pairs, -1, dtype=np.int32),
            last_tried=o.last_tried if o.last_tried is not None else np.zeros(n_pairs, dtype=np.int64),
            reached_optimal=bool(o.reached_optimal),
            model_outcomes=o.model_outcomes,
            model_counts=o.model_counts,
            extras=o.extras,
        )
