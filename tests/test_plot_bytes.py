"""latent.plots.style.write_figure saves a figure laid out by ``fig.tight_layout()`` without its
placeholder engine, so ``savefig`` skips its extra disabled draw (issue 21): the files must be the
bytes ``savefig`` writes, for that placeholder, for a constrained layout (left to ``savefig``) and
for no engine, and the figure's engine is left as it was."""

from __future__ import annotations

import pytest

from latent.plots.style import FORMATS, figure, stable_clip_ids, write_figure


def _draw(fig, layout: str) -> None:
    if layout == "constrained":
        fig.set_layout_engine("constrained")
    axes = fig.subplots(1, 2)
    for i, ax in enumerate(axes.flat):
        ax.plot(range(7), [(i * j) % 5 for j in range(7)], marker="o", label=f"curve {i}")
        ax.fill_between(range(7), 0, [j * 0.3 + i for j in range(7)], alpha=0.3)
        ax.set_title(f"A long title, number {i * 1000}")
        ax.set_ylabel("cumulative reward" if i == 0 else "")
    axes.flat[0].legend()
    fig.suptitle("Suptitle of the figure")
    if layout == "tight":
        fig.tight_layout(rect=(0, 0.04, 1, 1))


def _savefig_bytes(layout: str, tmp_path) -> tuple[bytes, bytes]:
    """What write_figure wrote before: plain savefig, PNG then SVG from one figure (a constrained
    layout starts from the previous one, so the order matters), the SVG's clip ids renamed."""
    png, svg = tmp_path / "plain.png", tmp_path / "plain.svg"
    with figure((5.0, 2.5)) as fig:
        _draw(fig, layout)
        fig.savefig(png, format="png", metadata=FORMATS[".png"])
        fig.savefig(svg, format="svg", metadata=FORMATS[".svg"])
    return png.read_bytes(), stable_clip_ids(svg.read_text()).encode()


@pytest.mark.parametrize("layout", ["constrained", "tight", "none"])
def test_write_figure_gives_savefigs_bytes(layout, tmp_path):
    with figure((5.0, 2.5)) as fig:
        _draw(fig, layout)
        engine = fig.get_layout_engine()
        png, svg = write_figure(fig, tmp_path / "f.png"), write_figure(fig, tmp_path / "f.svg")
        assert fig.get_layout_engine() is engine  # left as it was given
    assert (png.read_bytes(), svg.read_bytes()) == _savefig_bytes(layout, tmp_path)
