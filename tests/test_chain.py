"""The chain stage (pipeline/chain.py) runs a step only when its own inputs changed: every case
below changes one input and checks which steps ran, and that the files of the skipped steps are
the bytes a full run writes."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
import yaml

from pipeline.chain import STAMPS, run_chain

TINY = {
    "bootstrap": {"resamples": 100, "seed": 1},
    "experiments": {
        "t-steps": {
            "kind": "steps",
            "maze": "blocking",
            "steps": 1000,
            "switch_step": 500,
            "runs": 4,
            "seed": 1,
            "agents": {"Dyna-Q": {"agent": "dyna-q", "planning_steps": 2}},
        }
    },
}
CODE = ("chain", "simulate-steps", "aggregate-steps", "plot-steps", "record")
ALL_RAN = {"simulate": "ran", "aggregate": "ran", "plot": "ran", "record": "ran"}
CURRENT = {"simulate": "current", "aggregate": "current", "plot": "current", "record": "current"}


@pytest.fixture
def work(tmp_path: Path, monkeypatch) -> Path:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("LATENT_CACHE_DIR", str(tmp_path / "cache"))
    (tmp_path / "claims.yaml").write_text("{}\n")
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(TINY))
    for group in CODE:  # stand-ins for the code stage's fingerprints: the chain hashes their bytes
        path = tmp_path / "results/code" / f"{group}.txt"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(f"{group} v1\n")
    return tmp_path


def _outputs(work: Path) -> dict[str, bytes]:
    files = [*(work / "results/t-steps").glob("*.csv"), work / "results/t-steps/metrics.json"]
    files += [work / "results/t-steps/runs.json", work / "figures/t-steps.png", work / "figures/t-steps.svg"]
    return {p.name: p.read_bytes() for p in files}


def test_each_step_runs_only_when_its_inputs_changed(work: Path):
    assert run_chain("t-steps", TINY) == ALL_RAN
    first = _outputs(work)
    assert (work / "recordings/t-steps.rrd").stat().st_size > 0
    assert run_chain("t-steps", TINY) == CURRENT

    (work / "results/code/plot-steps.txt").write_text("plot-steps v2\n")  # the figure's code changed
    assert run_chain("t-steps", TINY) == {**CURRENT, "plot": "ran"}

    (work / "figures/t-steps.svg").unlink()  # an output deleted: its step runs again
    assert run_chain("t-steps", TINY) == {**CURRENT, "plot": "ran"}

    metrics = work / "results/t-steps/metrics.json"
    metrics.write_text(metrics.read_text().replace("Dyna-Q", "Dyna-Z"))  # an output edited by hand
    # the aggregate runs again and writes the same bytes, so the figure built from them is current
    assert run_chain("t-steps", TINY) == {**CURRENT, "aggregate": "ran"}
    assert _outputs(work) == first

    reseeded = copy.deepcopy(TINY)
    reseeded["bootstrap"]["seed"] = 2  # the intervals change, the runs do not
    assert run_chain("t-steps", reseeded) == {"simulate": "current", "aggregate": "ran", "plot": "ran", "record": "ran"}
    assert _outputs(work)["runs.json"] == first["runs.json"]
    assert _outputs(work)["cumulative.csv"] != first["cumulative.csv"]

    assert run_chain("t-steps", TINY, force=True) == ALL_RAN
    assert _outputs(work) == first  # the same bytes as the first run
    stamps = json.loads((work / "results/t-steps" / STAMPS).read_text())
    assert set(stamps) == {"simulate", "aggregate", "plot"}

    rerun = copy.deepcopy(TINY)
    rerun["experiments"]["t-steps"]["runs"] = 5  # the experiment's own parameter: everything
    assert run_chain("t-steps", rerun) == ALL_RAN


def test_interrupted_stage_says_one_line_and_keeps_the_old_file(tmp_path: Path, monkeypatch, capsys) -> None:
    """Ctrl-C in a stage: one line on stderr, exit 130, and the file being written keeps its old bytes
    (no traceback, no temporary left beside it)."""
    from pipeline.common import stage_main, write_text

    out = tmp_path / "out.txt"
    out.write_text("good\n")

    def stage(argv: list[str]) -> None:
        def half(tmp: Path) -> None:
            Path(tmp).write_text("half")
            raise KeyboardInterrupt

        from pipeline.common import atomic_write

        atomic_write(out, half)

    monkeypatch.setattr("sys.argv", ["chain.py", "x"])
    with pytest.raises(SystemExit) as exc:
        stage_main(stage)
    assert exc.value.code == 130
    err = capsys.readouterr().err
    assert err == "chain: interrupted; no output was half-written\n"
    assert out.read_text() == "good\n" and sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]
    write_text(out, "new\n")  # the writer still works afterwards
    assert out.read_text() == "new\n"
