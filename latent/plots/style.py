"""What every figure shares: style, colours, and byte-stable PNG/SVG output.

matplotlib is imported only when a figure is made (modules that never draw stay quick to import),
and never through pyplot: a ``Figure`` renders on its own with the Agg canvas.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

STYLE = {"svg.hashsalt": "latent", "font.size": 10, "axes.spines.top": False, "axes.spines.right": False}
SVG_META = {"Date": None}  # no timestamps: the same data give the same bytes
PNG_META = {"Software": None}
# One colour per agent across every figure, so Dyna-Q is the same line in the paper's and the book's.
AGENT_COLOURS = {
    "Q-learning": "tab:blue",
    "Dyna-Q": "tab:orange",
    "Dyna-Q+": "tab:green",
    "Prioritized sweeping": "tab:red",
    "Prioritized sweeping (theta 1e-8)": "tab:purple",
    "Prioritized sweeping (ties random)": "tab:red",
    "Prioritized sweeping (ties fifo)": "tab:brown",
    "Prioritized sweeping (ties index)": "tab:pink",
}
# A variant of an agent is drawn dashed, so it stays visible where it coincides with the agent's line.
LINE_STYLES = {
    "Prioritized sweeping (theta 1e-8)": "--",
    "Prioritized sweeping (ties fifo)": "--",
    "Prioritized sweeping (ties index)": "-.",
}
# Tolman & Honzik's figure: three lines, the delayed-reward group dashed.
GROUP_STYLE = {
    "HR": {"color": "black", "ls": "-", "marker": "o"},
    "HNR": {"color": "0.55", "ls": "-", "marker": "s"},
    "HNR-R": {"color": "tab:red", "ls": "--", "marker": "^"},
}
FORMATS = {".png": PNG_META, ".svg": SVG_META}


@contextmanager
def figure(figsize: tuple[float, float] = (6.4, 4.2), dpi: int = 120) -> Iterator:
    """A new matplotlib ``Figure`` of ``figsize`` inches at ``dpi`` drawn under the project's style
    (:data:`latent.plots.style.STYLE`, the style of every figure in figures/: no top and right
    spines, 10 pt), as a context manager: ``with latent.figure() as fig: ax = fig.subplots()``. No
    pyplot and no global state: the style holds while the block draws."""
    import matplotlib
    from matplotlib.figure import Figure

    with matplotlib.rc_context(STYLE):
        yield Figure(figsize=figsize, dpi=dpi)


def write_figure(fig, path: str | Path, atomic_write=None) -> Path:
    """Write ``fig`` to ``path`` as PNG or SVG (by its suffix) with no timestamp or software name,
    so the same figure gives the same bytes; written beside ``path`` and renamed onto it
    (``atomic_write(path, write)``, default :func:`latent.storage.atomic.atomic_write`)."""
    if atomic_write is None:
        from latent.storage.atomic import atomic_write
    path = Path(path)
    fmt = path.suffix.lower()[1:]
    meta = FORMATS[path.suffix.lower()]
    if fmt != "svg":
        with laid_out(fig, fmt):
            atomic_write(path, lambda tmp: fig.savefig(tmp, format=fmt, metadata=meta))
        return path

    def write_svg(tmp) -> None:
        fig.savefig(tmp, format="svg", metadata=meta)
        Path(tmp).write_text(stable_clip_ids(Path(tmp).read_text()))

    with laid_out(fig, fmt):
        atomic_write(path, write_svg)
    return path


def stable_clip_ids(svg: str) -> str:
    """``svg`` with each clip path's id renamed ``clip<n>`` in the order of first appearance.

    matplotlib names a clip rectangle by a hash of its corners at full float precision, and a
    layout can differ there in the last bits from one process to the next (seen: the same figure
    of russek-detour gave two sets of ids, every printed coordinate equal), so the same data gave
    different bytes. The ids carry nothing else: references and definitions are renamed alike."""
    import re

    ids = re.findall(r'<clipPath id="([^"]+)"', svg)
    if not ids:
        return svg
    pattern = re.compile("|".join(re.escape(i) for i in ids))
    order: dict[str, str] = {}
    for match in pattern.finditer(svg):
        order.setdefault(match.group(0), f"clip{len(order)}")
    return pattern.sub(lambda m: order[m.group(0)], svg)


@contextmanager
def laid_out(fig, fmt: str) -> Iterator:
    """``fig`` with its placeholder layout engine off while the block saves it as ``fmt``, and
    back on after (issue 21).

    ``fig.tight_layout()`` lays the figure out once and leaves a placeholder engine that lays out
    nothing, yet any engine makes ``savefig`` draw the whole figure once with drawing disabled
    before the real draw (``FigureCanvasBase.print_figure``, matplotlib 3.11), for nothing here.
    Without the engine the file is the same bytes (tests/test_plot_bytes.py; every PNG and SVG of
    figures/ unchanged), drawn once per format instead of twice.

    A constrained layout is left to ``savefig``. Run outside its disabled draw (the same engine, on
    the same canvas's renderer at the same dpi), it came out different in the last bits and moved
    two pixels of menezes-tolman-honzik's PNG; measured, not explained: the constrained layout's
    result already differs from one process to the next on main for that figure's SVG (masked by
    :func:`stable_clip_ids`), so it depends on something besides the figure (a guess, not checked:
    kiwisolver's order over its variables' addresses). Nor under settings that change what
    ``savefig`` lays out (``figure.autolayout`` or ``figure.constrained_layout.use`` on)."""
    import matplotlib
    from matplotlib.layout_engine import PlaceHolderLayoutEngine

    engine = fig.get_layout_engine()
    rc = matplotlib.rcParams
    if (
        not isinstance(engine, PlaceHolderLayoutEngine)
        or rc["figure.autolayout"]
        or rc["figure.constrained_layout.use"]
    ):
        yield
        return
    fig.set_layout_engine(None)
    try:
        yield
    finally:
        fig.set_layout_engine(engine)
