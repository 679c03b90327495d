"""Where a graph world's states are drawn, and what its edges are: pure numpy, no logging.

Layout rule (deterministic, no randomness, no force-directed iteration):

- a state's *column* is its breadth-first depth from the phase-0 start states (all at depth 0),
  over the edges of both phases (every outcome of positive probability), so a state keeps its place
  when the switch changes an edge; states no start reaches get one more column after the deepest;
- within a column the states are in ascending state index (the order of the ``state`` lines),
  spaced :data:`SPACING` apart and centred on the tallest column;
- state ``s`` is drawn at ``(SPACING * column + MARGIN, y)`` in 2D scene units (x to the right, y
  down, as the viewer's 2D views draw).

So the Momennejad graphs (1 -> 3 -> 5, 2 -> 4 -> 6, starts 1 and 2) are two rows of three:
1, 3, 5 above and 2, 4, 6 below.
"""

from __future__ import annotations

import numpy as np

from latent.world.graphs import Graph, successors

SPACING = 2.0  # scene units between the centres of neighbouring columns / states of a column
MARGIN = 1.0  # scene units from the border to the first centre
NODE_RADIUS = 0.55

# matplotlib's viridis at 0, 1/4, 1/2, 3/4, 1 (the same five colours as the grid's "known" classes);
# values between are interpolated linearly in RGB, which is close to, not equal to, viridis.
_VIRIDIS = np.array([[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]], dtype=np.float64)


def depths(graph: Graph) -> np.ndarray:
    """(S,) int64 breadth-first depth of every state from the phase-0 starts (rule: module docstring)."""
    succ = [sorted(a | b) for a, b in zip(successors(graph, 0), successors(graph, 1), strict=True)]
    depth = np.full(graph.n_states, -1, dtype=np.int64)
    frontier = sorted({int(s) for s in graph.starts[0]})
    depth[frontier] = 0
    d = 0
    while frontier:
        d += 1
        nxt = sorted({t for s in frontier for t in succ[s] if depth[t] < 0})
        depth[nxt] = d
        frontier = nxt
    unreached = depth < 0
    depth[unreached] = (depth.max() + 1) if (~unreached).any() else 0
    return depth


def positions(graph: Graph) -> np.ndarray:
    """(S, 2) float32 scene coordinates of every state (rule: module docstring)."""
    depth = depths(graph)
    counts = np.bincount(depth)
    tallest = int(counts.max())
    out = np.zeros((graph.n_states, 2), dtype=np.float32)
    rank = np.zeros(graph.n_states, dtype=np.int64)
    seen = np.zeros(len(counts), dtype=np.int64)
    for s in range(graph.n_states):  # ascending state index within a column
        rank[s] = seen[depth[s]]
        seen[depth[s]] += 1
    out[:, 0] = MARGIN + SPACING * depth
    out[:, 1] = MARGIN + SPACING * (rank + (tallest - counts[depth]) / 2.0)
    return out


def bounds(pos: np.ndarray) -> tuple[list[float], list[float]]:
    """x and y ranges of a 2D view that shows every state with a margin (more below: the labels)."""
    return [0.0, float(pos[:, 0].max() + MARGIN)], [0.0, float(pos[:, 1].max() + MARGIN + 0.5)]


def edges(graph: Graph, phase: int) -> list[tuple[int, int, str]]:
    """``(from, to, label)`` of every distinct edge of a phase: each action of each state, each
    outcome of positive probability (``label (p)`` for one of several outcomes), in state and slot
    order. The four kernel slots of a state with fewer actions repeat them (``latent.world.graphs``);
    a repeat is not a new edge. A state's own edge to itself (a stay-put) is listed too."""
    out = []
    for s in range(graph.n_states):
        for slot, label in enumerate(graph.labels[s]):
            outs = graph.outcomes[phase][s][slot]
            for t, p in outs:
                out.append((s, int(t), label if len(outs) == 1 else f"{label} ({p:g})"))
    return out


def arrows(pos: np.ndarray, edge_list: list[tuple[int, int, str]]) -> tuple[np.ndarray, np.ndarray]:
    """``(origins, vectors)`` (n, 2) float32 of the edges, from the rim of one node to the rim of
    the other (a self-edge: a short upward stub)."""
    origins = np.zeros((len(edge_list), 2), dtype=np.float32)
    vectors = np.zeros((len(edge_list), 2), dtype=np.float32)
    for i, (s, t, _) in enumerate(edge_list):
        a, b = pos[s].astype(np.float64), pos[t].astype(np.float64)
        d = b - a
        n = float(np.hypot(*d))
        if n == 0.0:
            origins[i], vectors[i] = a + [0.0, -NODE_RADIUS], [0.0, -0.4]
            continue
        u = d / n
        origins[i] = a + u * NODE_RADIUS
        vectors[i] = d - 2 * u * NODE_RADIUS
    return origins, vectors


def colours(values: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """(..., 4) uint8 RGBA: ``values`` mapped onto the five-colour viridis ramp over ``[lo, hi]``
    (NaN: grey)."""
    v = np.asarray(values, dtype=np.float64)
    x = np.clip((v - lo) / (hi - lo if hi > lo else 1.0), 0.0, 1.0) * (len(_VIRIDIS) - 1)
    x = np.where(np.isfinite(x), x, 0.0)
    i = np.minimum(np.floor(x).astype(np.int64), len(_VIRIDIS) - 2)
    f = (x - i)[..., None]
    rgb = _VIRIDIS[i] * (1 - f) + _VIRIDIS[i + 1] * f
    out = np.empty((*v.shape, 4), dtype=np.uint8)
    out[..., :3] = np.rint(rgb).astype(np.uint8)
    out[..., 3] = 255
    out[~np.isfinite(v)] = (128, 128, 128, 255)
    return out
