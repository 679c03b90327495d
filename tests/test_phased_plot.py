"""The phased kind's figure (pipeline/kinds/_phased_plot.py): no panel is drawn empty when its data is
not, and a test that cannot reach at once by construction (no reward before it: every value 0)
shows the mean steps per trial instead of an all-zero panel."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

from pipeline.estimates import Estimates
from pipeline.experiments import load_params
from pipeline.kinds import _phased_plot, phased

PARAMS = load_params(Path(__file__).parents[1] / "params.yaml")["experiments"]


def _exp(name: str, runs: int, agents: tuple[str, ...] | None = None, groups: bool = True, trials: int = 3):
    """params.yaml's experiment, smaller: ``runs`` runs, some agents, at most ``trials`` per phase."""
    raw = copy.deepcopy(PARAMS[name])
    if not groups:
        raw.pop("groups", None)
    raw["runs"] = runs
    for phase in raw["phases"]:
        if "trials" in phase:
            phase["trials"] = min(phase["trials"], trials)
    if agents is not None:
        raw["agents"] = {k: v for k, v in raw["agents"].items() if k in agents}
    return phased.parse(name, raw, f"experiments.{name}")


def _all_axes(fig) -> list:
    """Every axes of ``fig`` and of its subfigures, once each."""
    out = list(fig.axes)
    for sub in getattr(fig, "subfigs", []):
        out += _all_axes(sub)
    return list(dict.fromkeys(out))


def _empty(ax) -> bool:
    """A visible panel that shows nothing: bars all of zero length, or no line, bar or image."""
    from matplotlib.patches import Rectangle

    if not ax.axison:
        return False
    bars = [p for p in ax.patches if isinstance(p, Rectangle)]
    if bars:
        return all(b.get_width() == 0 or b.get_height() == 0 for b in bars)
    return not (ax.images or any(len(line.get_xdata()) for line in ax.lines))


def _figure(exp, est):
    from matplotlib.figure import Figure

    tables, metrics = phased.aggregate(exp, {}, est)
    fig = Figure(figsize=(12, sum(_phased_plot.heights(exp, metrics))))
    _phased_plot.draw(fig, exp, tables["curves"], metrics)
    return fig, metrics


def test_no_reward_before_the_test_means_zero_values_and_no_empty_panel():
    """Menezes et al.'s learning test: pre-exposure gives no reward, so every agent's values before
    the first rewarded trial are exactly 0 (measured here for every agent of params.yaml), no greedy
    path reaches at once, and the summary panel shows the steps per trial instead."""
    exp = _exp("menezes-tolman-honzik", runs=2, groups=False)
    task = next(iter(exp.settings["tasks"].values()))
    test = next(p for p in task.phases if p.test)
    assert not _phased_plot.rewarded_before(task, test.name)
    for label, res in phased.simulate(exp).items():
        assert not res.tests[0].q_before.any(), label
    fig, metrics = _figure(exp, Estimates(100, 0, exp.name))
    assert _phased_plot.summary_measure(exp, metrics, test) == "mean_trial_steps"
    assert not [ax.get_title() for ax in _all_axes(fig) if _empty(ax)]


def test_a_rewarded_task_keeps_its_at_once_panel_and_draws_no_empty_panel():
    exp = _exp("russek-detour", runs=2, agents=("Q-learning", "Dyna-Q (replay 10000)"))
    fig, metrics = _figure(exp, Estimates(100, 0, exp.name))
    task = next(iter(exp.settings["tasks"].values()))
    for p in (p for p in task.phases if p.test):
        assert _phased_plot.rewarded_before(task, p.name)
        assert _phased_plot.summary_measure(exp, metrics, p) == "at_once"
    axes = _all_axes(fig)
    assert not [ax.get_title() for ax in axes if _empty(ax)]
    assert np.isfinite([ax.get_ylim() for ax in axes]).all()


def test_svg_clip_ids_do_not_depend_on_the_last_bits_of_a_layout():
    """Two SVGs of one figure whose clip rectangles differ only past the printed digits (matplotlib
    hashes the full floats, so they got other ids) come out identical; references and definitions
    are renamed alike, in order of first appearance."""
    from latent.plots.style import stable_clip_ids

    def svg(a: str, b: str) -> str:
        return (
            f'<path clip-path="url(#{a})"/><path clip-path="url(#{b})"/><path clip-path="url(#{a})"/>'
            f'<defs><clipPath id="{a}"><rect x="1"/></clipPath><clipPath id="{b}"><rect x="2"/></clipPath></defs>'
        )

    one, other = stable_clip_ids(svg("p219df457fb", "p6b988e14dc")), stable_clip_ids(svg("pb5d430d7f2", "p807b2918ec"))
    assert one == other
    assert one.count("url(#clip0)") == 2 and one.count("url(#clip1)") == 1
    assert '<clipPath id="clip0"><rect x="1"/>' in one and '<clipPath id="clip1"><rect x="2"/>' in one
