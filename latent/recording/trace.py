"""The input of a recording: one run of one agent as per-step arrays, and its validation.

An `AgentTrace` holds the raw arrays of one run (DEVELOPERS.md's conventions: index ``t`` is
global step ``t + 1``; runs of episode protocols are padded with -1) plus the Q snapshots and,
optionally, the mean over all runs with its band. `check_trace` validates one against a maze's
cell count and returns the arrays trimmed and typed (`CheckedTrace`); every inconsistency is a
`RecordError` naming the trace and the array.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from latent.agents.registry import AGENTS
from latent.common.errors import LatentError


class RecordError(LatentError, ValueError):
    """Inconsistent input to `write_recording` (a `LatentError`, and a `ValueError`)."""


class RecordingNotWritten(RecordError):
    """Rerun could not write the recording (its file writer failed: disk full, a size limit)."""


FLUSH_SECONDS = 600.0  # a flush that takes longer (a sink that never drains) is a failure, not a hang


def flush(rec) -> None:
    """``rec.flush()`` within :data:`FLUSH_SECONDS`; Rerun's failure (its file writer stopped: disk
    full, a file size limit) as :class:`RecordingNotWritten`, one line."""
    try:
        rec.flush(timeout_sec=FLUSH_SECONDS)
    except RuntimeError as exc:
        raise RecordingNotWritten(
            f"the recording could not be written ({' '.join(str(exc).split())}; is the disk full?)"
        ) from None


# eq=False: the fields are numpy arrays, for which a generated __eq__ would be ambiguous.
@dataclass(frozen=True, eq=False)
class AgentTrace:
    """One run of one agent, as per-step arrays (see DEVELOPERS.md for the conventions)."""

    label: str  # entity-path-safe, e.g. "dyna-q" or "dyna-q/HNR-R"
    agent: str  # "q-learning" | "dyna-q" | "dyna-q+" | "prioritized-sweeping" | a Python agent "module:Class"
    states: np.ndarray  # (T,) int, cell before acting at global step t+1
    actions: np.ndarray  # (T,) int 0..3
    rewards: np.ndarray  # (T,) float/int, reward received at that step
    next_states: np.ndarray  # (T,) int, cell reached (the goal if the episode ended there)
    episodes: np.ndarray  # (T,) int, 0-based episode index of each step
    q_steps: np.ndarray  # (n,) int, global step after which each snapshot was taken (0 = initial Q)
    q_values: np.ndarray  # (n, S, 4) float, Q snapshots
    mean_cumulative: np.ndarray | None = None  # (T,) mean over all runs of cumulative reward
    ci_low: np.ndarray | None = None  # (T,) 95% interval of that mean
    ci_high: np.ndarray | None = None
    reward_onset_episode: int | None = None  # latent-learning experiments: first rewarded episode
    # Slippery worlds (model-based agents): the cell each step's action leads to without a slip, and
    # the agent's model ("last" | "sample" | "expected") and model_decay; with ``intended_next`` the
    # recording shows the model's probability of the intended move per cell.
    intended_next: np.ndarray | None = None
    model: str = "last"
    model_decay: float = 1.0
    # Which run of the batch this is and what came of it, e.g. "run 17: did not adapt"; shown as the
    # position point's label, in the series names and as an event at step 0.
    outcome: str | None = None
    # False: only position and this run's cumulative reward are logged (the cheap part of an
    # --all-runs recording); q_steps / q_values may then be empty.
    detail: bool = True
    # This trace's share of the per-file model budget (TAU_CELL_BUDGET // share): the number of
    # detailed traces of a file of chosen runs.
    share: int = 1
    # SR agents (latent.recording.sr_views): per Q snapshot, the SR row of the agent's cell and w, (n, S).
    sr_fields: np.ndarray | None = None
    sr_weights: np.ndarray | None = None
    # Graph worlds (latent.recording.graph_writer): the graph this run ran on (a built-in name or a
    # .graph file); None: the recording's own world. A file may hold runs on several graphs.
    world: str | None = None


def entity_prefix(label: str) -> str:
    """Entity path (without leading slash) under which a trace is logged: ``agents/<label>``.

    Each ``/``-separated part of the label is escaped with ``rr.escape_entity_path_part``.
    """
    import rerun as rr

    parts = str(label).split("/")
    if not label or any(p == "" for p in parts):
        raise RecordError(f"trace label {label!r} must be non-empty parts separated by single '/'")
    return "agents/" + "/".join(rr.escape_entity_path_part(p) for p in parts)


RUNS_PART = "runs"


def run_label(curve: str, run: int) -> str:
    """Label of run ``run`` of a curve when it is recorded beside (or instead of) run 0:
    ``<curve>/runs/<run>``, logged under ``agents/<curve>/runs/<run>``."""
    return f"{curve}/{RUNS_PART}/{int(run)}"


def split_run_label(label: str) -> tuple[str, int | None]:
    """``(curve, run)`` of a label made by :func:`run_label`, else ``(label, None)``."""
    head, sep, tail = str(label).rpartition(f"/{RUNS_PART}/")
    if sep and head and tail.isdigit():
        return head, int(tail)
    return str(label), None


def _as_int(name: str, a: np.ndarray | None, T: int | None = None) -> np.ndarray:
    if a is None:
        raise RecordError(f"{name} is required")
    a = np.asarray(a)
    if a.ndim != 1:
        raise RecordError(f"{name} must be 1-D, got shape {a.shape}")
    if T is not None and len(a) != T:
        raise RecordError(f"{name} has length {len(a)}, expected {T}")
    if a.size and not np.issubdtype(a.dtype, np.integer):
        if not np.all(np.equal(np.mod(a, 1), 0)):
            raise RecordError(f"{name} must hold integers")
    return a.astype(np.int64)


@dataclass(frozen=True, eq=False)
class CheckedTrace:
    """A validated trace: the per-step arrays cut to the real length T, as int64 / float64."""

    trace: AgentTrace
    prefix: str
    states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_states: np.ndarray
    episodes: np.ndarray
    q_steps: np.ndarray
    q_values: np.ndarray


def check_trace(tr: AgentTrace, n_cells: int) -> CheckedTrace:
    """Validate ``tr`` for a maze of ``n_cells`` cells (raises `RecordError` naming the problem)."""
    if tr.agent not in AGENTS and ":" not in tr.agent:  # a Python agent (module:Class) records as model-free
        raise RecordError(
            f"trace {tr.label!r}: unknown agent {tr.agent!r}; expected one of {', '.join(AGENTS)} "
            "or a Python agent module.path:ClassName"
        )
    prefix = entity_prefix(tr.label)
    states = _as_int(f"{tr.label}: states", tr.states)
    # Runs padded with -1 (episode protocols): keep the real part.
    if np.any(states < 0):
        T = int(np.argmax(states < 0))
        if np.any(states[T:] >= 0):
            raise RecordError(f"trace {tr.label!r}: states has -1 entries before the end")
    else:
        T = len(states)
    states = states[:T]
    actions = _as_int(f"{tr.label}: actions", np.asarray(tr.actions)[:T], T)
    next_states = _as_int(f"{tr.label}: next_states", np.asarray(tr.next_states)[:T], T)
    episodes = _as_int(f"{tr.label}: episodes", np.asarray(tr.episodes)[:T], T)
    rewards = np.asarray(tr.rewards, dtype=np.float64)[:T]
    if len(rewards) != T or len(np.asarray(tr.actions)) < T:
        raise RecordError(f"trace {tr.label!r}: per-step arrays have different lengths")
    for name, a in (("states", states), ("next_states", next_states)):
        if a.size and (a.min() < 0 or a.max() >= n_cells):
            raise RecordError(f"trace {tr.label!r}: {name} outside 0..{n_cells - 1}")
    if actions.size and (actions.min() < 0 or actions.max() > 3):
        raise RecordError(f"trace {tr.label!r}: actions outside 0..3")
    if episodes.size and np.any(np.diff(episodes) < 0):
        raise RecordError(f"trace {tr.label!r}: episodes must be non-decreasing")
    q_steps = _as_int(f"{tr.label}: q_steps", tr.q_steps)
    q_values = np.asarray(tr.q_values)  # float32 snapshots stay float32: no copy, same maxima and ties
    if not np.issubdtype(q_values.dtype, np.floating):
        q_values = q_values.astype(np.float64)
    if q_values.shape != (len(q_steps), n_cells, 4):
        raise RecordError(
            f"trace {tr.label!r}: q_values has shape {q_values.shape}, expected {(len(q_steps), n_cells, 4)}"
        )
    if q_steps.size and (q_steps.min() < 0 or q_steps.max() > T or np.any(np.diff(q_steps) < 0)):
        raise RecordError(f"trace {tr.label!r}: q_steps must be non-decreasing and within 0..{T}")
    for name in ("mean_cumulative", "ci_low", "ci_high"):
        a = getattr(tr, name)
        if a is not None and np.asarray(a).shape[0] < T:
            raise RecordError(f"trace {tr.label!r}: {name} has length {np.asarray(a).shape[0]}, expected {T}")
    if (tr.ci_low is None) != (tr.ci_high is None):
        raise RecordError(f"trace {tr.label!r}: give both ci_low and ci_high, or neither")
    return CheckedTrace(tr, prefix, states, actions, rewards, next_states, episodes, q_steps, q_values)
