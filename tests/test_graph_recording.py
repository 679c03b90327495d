"""Recordings of graph worlds (latent.recording.graph_writer): read the .rrd back (no viewer) and
compare it with the run it was made from, and with a layout worked out by hand."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import run_cli
from test_record import Recording

from latent.recording.blueprint import build_layout, shown_traces
from latent.recording.from_config import record_single, trace_for
from latent.recording.graph_layout import MARGIN, SPACING, colours, depths, edges, positions
from latent.recording.graph_writer import graph_blueprint, graph_pages
from latent.recording.trace import check_trace, entity_prefix, run_label
from latent.run.simulate import RunConfig
from latent.world.graphs import load_graph, parse_graph

STEPS, SWITCH = 60, 40  # 20 learning trials of 2 steps, then 20 relearning trials of 1 step


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    config = RunConfig.build(
        "momennejad-transition", "q-learning", {"alpha": 0.5, "gamma": 0.9}, {"steps": STEPS, "switch_step": SWITCH}
    )
    path = record_single(config, tmp_path_factory.mktemp("graph") / "g.rrd", snapshot_every=1)
    return config, trace_for(config, config.agent, 0, 1), Recording(path)


def test_layout_is_bfs_depth_from_the_starts_by_hand():
    g = load_graph("momennejad-reward")
    assert depths(g).tolist() == [0, 0, 1, 1, 2, 2]  # 1, 2 | 3, 4 | 5, 6
    x = MARGIN + SPACING * np.array([0, 0, 1, 1, 2, 2])
    y = MARGIN + SPACING * np.array([0, 1, 0, 1, 0, 1])
    np.testing.assert_array_equal(positions(g), np.stack([x, y], 1).astype(np.float32))
    # a state no start reaches goes one column past the deepest; a short column is centred
    g = parse_graph("state a\nstate b\nstate c terminal\nstate d\nedge a go c\nedge b go c\nedge d go c\nstart a b")
    assert depths(g).tolist() == [0, 0, 1, 2]
    assert positions(g)[2].tolist() == [MARGIN + SPACING, MARGIN + SPACING / 2]
    assert len(edges(g, 0)) == 3  # four kernel slots repeat each state's one action: one edge each


def test_entities_positions_and_values_equal_the_run(written):
    config, trace, rec = written
    p = "/" + entity_prefix("q-learning")
    base = "/graphs/momennejad-transition"
    for e in ("nodes", "edges"):
        assert f"{base}/{e}" in rec.entities()
    for e in ("values", "position", "move", "curves/cumulative_reward", "events"):
        assert f"{p}/{e}" in rec.entities(), e
    assert f"{p}/curves/mean_cumulative" not in rec.entities()  # one run: no mean of runs
    pos = positions(load_graph("momennejad-transition"))
    steps, where = rec.rows(f"{p}/position", "Points2D:positions")
    assert steps.tolist() == list(range(STEPS + 1))
    path = np.concatenate([trace.states[:1], trace.next_states])
    np.testing.assert_array_equal(np.array([w[0] for w in where], dtype=np.float32), pos[path])
    # the trajectory itself is the graph's: learning from 1 and 2 in turn, relearning from 3 and 4
    g = load_graph("momennejad-transition")
    names = [g.states[s] for s in trace.states]
    assert names[:4] == ["1", "3", "2", "4"] and names[SWITCH : SWITCH + 2] == ["3", "4"]
    assert [g.states[s] for s in trace.next_states[SWITCH : SWITCH + 2]] == ["6", "5"]  # the swap
    v = trace.q_values.max(axis=2)
    lo, hi = float(v.min()), float(v.max())
    for t in (0, SWITCH, STEPS):
        np.testing.assert_array_equal(
            np.array(rec.latest_at(f"{p}/values", "Points2D:colors", t), dtype=np.uint32),
            colours(v[t], lo, hi).view(">u4").reshape(-1),  # Rerun's colour is 0xRRGGBBAA
        )
        labels = rec.latest_at(f"{p}/values", "Points2D:labels", t)
        assert labels[0] == f"1: {v[t, 0]:.2f}"
    cum = rec.rows(f"{p}/curves/cumulative_reward", "Scalars:scalars")[1]
    np.testing.assert_array_equal(np.ravel(cum), np.cumsum(trace.rewards))


def test_the_switch_changes_the_edges_and_is_an_event(written):
    _, _, rec = written
    base = "/graphs/momennejad-transition"
    steps, _ = rec.rows(f"{base}/edges", "Arrows2D:labels")
    assert steps.tolist() == [0, SWITCH]
    before = rec.latest_at(f"{base}/edges", "Arrows2D:vectors", 0)
    after = rec.latest_at(f"{base}/edges", "Arrows2D:vectors", SWITCH)
    assert before != after
    (text,) = rec.rows("/events", "TextLog:text")[1]
    assert f"after step {SWITCH}" in str(text) and "edges of 3, 4" in str(text)


def test_single_run_blueprints_have_no_empty_mean_panel(written):
    config, trace, _ = written
    checked = check_trace(trace, 6)
    assert not shown_traces([checked])[0].band
    layout = build_layout(shown_traces([checked]), 4, 7)
    names = [p.name for p in _panes(layout.root.parts[1])]
    assert "mean cumulative reward" not in names and "cumulative reward, this run" in names


def test_pages_are_one_tab_per_condition_and_keep_every_chosen_run(written):
    _, trace, _ = written
    labelled = [dataclasses.replace(trace, label=label) for label in ("A/reward", "B/reward", "A/control")]
    pages = graph_pages([check_trace(t, 6) for t in labelled])
    assert {k: [s.label for s in v] for k, v in pages.items()} == {
        "reward": ["A/reward", "B/reward"],
        "control": ["A/control"],
    }
    runs = [dataclasses.replace(trace, label=run_label("q", r)) for r in (1, 2)]
    assert [s.label for s in graph_pages([check_trace(t, 6) for t in runs])[""]] == ["q/runs/1", "q/runs/2"]
    assert graph_blueprint(
        [check_trace(t, 6) for t in runs], {"momennejad-transition": load_graph("momennejad-transition")}, SWITCH
    )


def _panes(node):
    return [node] if not hasattr(node, "parts") else [p for part in node.parts for p in _panes(part)]


COIN = "state a\nstate b terminal\nstate c terminal\nedge a flip b 0.5\nedge a flip c 0.5\nstart a\n"


@pytest.mark.parametrize(
    "graph, extra, message",
    [
        ("coin.graph", (), "stochastic"),  # the kernel refuses an action of several outcomes
        ("momennejad-reward", ("--runs", "2", "--all-runs"), "--all-runs: momennejad-reward is a graph world"),
    ],
)
def test_bad_graph_recordings_are_one_line_and_exit_2(tmp_path, graph, extra, message):
    (tmp_path / "coin.graph").write_text(COIN)
    target = str(tmp_path / graph) if graph.endswith(".graph") else graph
    out = tmp_path / "x.rrd"
    proc = run_cli("record", target, "--agent", "q-learning", "--steps", "10", *extra, "-o", str(out))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and message in proc.stderr, proc.stderr
    assert not out.exists()
