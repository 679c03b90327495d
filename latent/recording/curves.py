"""The per-trace curves every recording logs, grid or graph (entity paths: :mod:`latent.recording.writer`).

``curves/cumulative_reward`` (this run), ``curves/mean_cumulative`` and ``curves/ci`` (the mean of
all runs and its 95% band, when the trace carries them) and ``curves/episode_length`` (the length
of each finished episode, at the step that ended it), logged in bulk with ``send_columns``.
"""

from __future__ import annotations

import numpy as np

# the traces' colours, in order (matplotlib's tab10)
PALETTE = (
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
)


def rgba(rgb: tuple[int, int, int], alpha: int = 255) -> list[int]:
    return [int(rgb[0]), int(rgb[1]), int(rgb[2]), int(alpha)]


def tint(rgb: tuple[int, int, int], towards_white: float) -> tuple[int, int, int]:
    return tuple(int(v + (255 - v) * towards_white) for v in rgb)  # type: ignore[return-value]


def log_curves(rec, prefix: str, trace, rewards: np.ndarray, ends: np.ndarray, colour, idx) -> None:  # noqa: ANN001
    """Log the curves of one trace under ``<prefix>/curves``: ``rewards`` (T,) per step, ``ends`` the
    0-based indices of the steps that finished an episode, ``idx(steps)`` the time columns."""
    import rerun as rr

    T = len(rewards)
    if not T:
        return
    name = trace.label
    steps1 = np.arange(1, T + 1, dtype=np.int64)
    curves = f"{prefix}/curves"

    def send(path: str, style, scalars: np.ndarray, steps: np.ndarray) -> None:
        rec.log(path, style, static=True, strict=True)
        rec.send_columns(path, indexes=idx(steps), columns=rr.Scalars.columns(scalars=scalars), strict=True)

    run_style = rr.SeriesLines(colors=[rgba(colour)], widths=[2.0], names=[f"{name}: this run"])
    send(f"{curves}/cumulative_reward", run_style, np.cumsum(rewards), steps1)
    if trace.mean_cumulative is not None:
        mean = np.asarray(trace.mean_cumulative, dtype=np.float64)[:T]
        style = rr.SeriesLines(colors=[rgba(tint(colour, 0.35))], widths=[1.5], names=[f"{name}: mean of runs"])
        send(f"{curves}/mean_cumulative", style, mean, steps1)
    if trace.ci_low is not None and trace.ci_high is not None:
        band = np.stack(
            [np.asarray(trace.ci_low, dtype=np.float64)[:T], np.asarray(trace.ci_high, dtype=np.float64)[:T]], 1
        )
        light = rgba(tint(colour, 0.6))
        style = rr.SeriesLines(
            colors=[light, light], widths=[0.75, 0.75], names=[f"{name}: 95% band", f"{name}: 95% band"]
        )
        send(f"{curves}/ci", style, band, steps1)
    if len(ends):
        lengths = np.diff(np.concatenate([[-1], ends])).astype(np.float64)
        style = rr.SeriesLines(colors=[rgba(colour)], widths=[1.5], names=[f"{name}: steps per episode"])
        send(f"{curves}/episode_length", style, lengths, ends + 1)
