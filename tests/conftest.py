"""Shared test helpers: a hypothesis strategy of random solvable mazes (with switch cells)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from latent.common.errors import MazeError
from latent.world.mazes import parse_maze

settings.register_profile("default", deadline=None, max_examples=40, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

# The compiled kernel of each agent family, in two processes at once, before pytest-xdist starts its
# workers (``make test`` runs ``pytest -n 2``): on a fresh clone's cold numba cache each family takes
# 5-19 s of CPU to compile (about 55 s in all), and without this both workers compiled the same
# families at the same time, and each CLI or pipeline subprocess that came first compiled its own.
# A warm cache loads in well under a second. Only the controller of an xdist run does this.
WARM = """
import sys
from latent.run.simulate import RunConfig, warm_up
for agent in sys.argv[1:]:
    warm_up(RunConfig(maze="blocking", agent=agent, steps=1))
"""


def pytest_configure(config):
    if not getattr(config.option, "numprocesses", None) or hasattr(config, "workerinput"):
        return
    import subprocess
    import sys

    from latent.agents.registry import FAMILY  # imports no compiled code

    first: dict[str, str] = {}  # family -> its first agent
    for agent, family in FAMILY.items():
        first.setdefault(family, agent)
    first = list(first.values())
    procs = [subprocess.Popen([sys.executable, "-c", WARM, *agents]) for agents in (first[0::2], first[1::2])]
    for proc in procs:
        proc.wait()


@st.composite
def maze_texts(draw, max_side: int = 7, changing: bool = True) -> str:
    """Map text of a random maze whose goal is reachable before and after the switch."""
    rows = draw(st.integers(2, max_side))
    cols = draw(st.integers(2, max_side))
    n = rows * cols
    start, goal = draw(st.lists(st.integers(0, n - 1), min_size=2, max_size=2, unique=True))
    kinds = ".#XO^v<>" if changing else ".#^v<>"
    weights = draw(
        st.sampled_from(
            [".", "..#", "...#XO", "..#X", "..#O", "....#>^", "....<v#"]
            if changing
            else [".", "..#", "...#", "....#>^"]
        )
    )
    cells = [draw(st.sampled_from(weights)) for _ in range(n)]
    assert set("".join(cells)) <= set(kinds)
    cells[start], cells[goal] = "S", "G"
    text = "\n".join("".join(cells[r * cols : (r + 1) * cols]) for r in range(rows))
    try:
        parse_maze(text)
    except MazeError:
        from hypothesis import assume

        assume(False)
    return text


@pytest.fixture
def map_file(tmp_path: Path):
    """Write map text to a file and return its path."""

    def write(text: str, name: str = "m.txt") -> str:
        path = tmp_path / name
        path.write_text(text)
        return str(path)

    return write


def run_cli(*args: str, env: dict | None = None):
    import subprocess
    import sys

    full_env = {**os.environ, **(env or {})}
    return subprocess.run([sys.executable, "-m", "latent.cli", *args], capture_output=True, text=True, env=full_env)


@pytest.fixture(autouse=True)
def _isolated_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("LATENT_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))


def rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


# Under ``pytest -n 2 --dist loadfile`` a file runs on one worker, in collection order: the files that take
# longest (most of it waiting on a browser, a Jupyter kernel, DVC or subprocesses) go first, so that none is
# left running alone at the end while the other worker idles. Order within a file is unchanged.
SLOW_FIRST = ("test_viewer_browser.py", "test_tour.py", "test_dag.py", "test_limits.py", "test_sweep_faults.py")


def pytest_collection_modifyitems(config, items):
    if not hasattr(config, "workerinput"):  # an xdist worker only
        return
    rank = {name: i for i, name in enumerate(SLOW_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(SLOW_FIRST)))
