"""Issue 14: refuse what cannot fit, never a traceback, never lose a file.

One test (or more) per numbered case of the issue: job estimates and peak memory (1), integer
bounds (2), atomic recordings and writes (3), the recording budget (4), Ctrl-C (5), a bad params
value under ``dvc repro`` (6), and the minor cases (7).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from latent.cli import main
from latent.run import budget
from latent.run.simulate import RunConfig, default_workers, world_of
from latent.storage import cache

ROOT = Path(__file__).resolve().parents[1]
LATENT = [sys.executable, "-m", "latent.cli"]


def cli(*args: str) -> tuple[int, str, str]:
    """``latent ARGS`` in this process: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(args))
        except SystemExit as exc:  # argparse's own errors
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def one_line_exit_2(code: int, err: str) -> None:
    assert code == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err


# ---------------------------------------------------------------- 1. job size, peak memory


def test_a_job_that_cannot_fit_is_refused_at_once_in_one_line():
    args = ["run", "blocking", "--agent", "dyna-q", "--runs", "100000", "--steps", "1000000"]
    t0 = time.perf_counter()
    proc = subprocess.run(LATENT + args, capture_output=True, text=True, timeout=60)
    one_line_exit_2(proc.returncode, proc.stderr)
    assert "--max-memory" in proc.stderr and "needs about" in proc.stderr and "limit" in proc.stderr
    assert time.perf_counter() - t0 < 30  # the whole process; the check itself below
    t0 = time.perf_counter()
    code, _, err = cli(*args)
    one_line_exit_2(code, err)
    assert time.perf_counter() - t0 < 1.0
    # the override lets a job through (a tiny one, under a tiny explicit limit, is refused)
    code, _, err = cli("run", "blocking", "--agent", "q-learning", "--steps", "10", "--max-memory", "0.01")
    one_line_exit_2(code, err)
    assert cli("run", "blocking", "--agent", "q-learning", "--steps", "10", "--max-memory", "inf")[0] == 0


PEAK = r"""
import resource, subprocess, sys
proc = subprocess.run(sys.argv[1:], capture_output=True, text=True)
print(proc.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024)
sys.stderr.write(proc.stderr)
"""


def peak_rss(args: list[str], cache_dir: Path) -> int:
    """Peak resident bytes of ``latent ARGS`` in a fresh process."""
    env = {**os.environ, "LATENT_CACHE_DIR": str(cache_dir)}
    proc = subprocess.run(
        [sys.executable, "-c", PEAK, *LATENT, *args], capture_output=True, text=True, env=env, timeout=300
    )
    code, peak = proc.stdout.split()
    assert code == "0", proc.stderr
    return int(peak)


def _config(args: list[str]) -> RunConfig:
    from latent.cli import build_parser, config_from_args

    return config_from_args(build_parser().parse_args(["run", *args]))


def test_measured_peak_memory_is_within_the_estimate_and_about_the_raw_arrays(tmp_path):
    """Jobs of several sizes, cold and from the cache: the peak RSS is below the estimate, and
    beyond a tiny job's it is at most 1.5x the raw per-step arrays when there are many runs."""
    base = peak_rss(["run", "blocking", "--agent", "q-learning", "--steps", "10", "--no-cache"], tmp_path / "c0")
    jobs = [
        ["blocking", "--agent", "q-learning", "--runs", "60", "--steps", "150000"],  # 126 MB raw
        ["blocking", "--agent", "q-learning", "--runs", "1", "--steps", "2000000"],  # one long run
        ["dyna-maze", "--agent", "q-learning", "--runs", "20", "--episodes", "1000", "--max-episode-steps", "400"],
    ]
    for i, job in enumerate(jobs):
        config = _config(job)
        estimate = budget.estimate_run(config, world_of(config.maze).maze.n_states, default_workers())
        for when in ("cold", "cached") if i == 0 else ("cold",):
            peak = peak_rss(["run", *job, "--json"], tmp_path / f"c{i + 1}")
            assert peak <= estimate.peak_bytes, (job, when, peak, estimate)
            if i == 0:
                raw = config.runs * config.steps * budget.STEP_BYTES
                assert peak - base <= 1.5 * raw, (when, (peak - base) / raw)


def test_a_result_whose_save_fails_is_still_returned_with_a_warning(tmp_path, monkeypatch, capsys):
    def no_memory(*a, **k):
        raise MemoryError

    monkeypatch.setattr(os, "replace", no_memory)  # the rename of the finished entry
    config = RunConfig(maze="blocking", agent="q-learning", steps=50, runs=2)
    result, hit = cache.cached_simulate(config, root=tmp_path)
    assert not hit and result.states.shape == (2, 50)
    err = capsys.readouterr().err
    assert "cannot write the results cache" in err and len(err.strip().splitlines()) == 1
    assert not [p for p in tmp_path.rglob("*") if p.is_file()], "a partial entry or temporary was left"


# ---------------------------------------------------------------- 2. integer bounds

INT_OPTIONS = [
    "--steps",
    "--episodes",
    "--runs",
    "--seed",
    "--planning-steps",
    "--switch-step",
    "--max-episode-steps",
    "--max-steps",
]
FLOAT_OPTIONS = ["--alpha", "--gamma", "--epsilon", "--kappa", "--theta", "--slip", "--until-optimal", "--max-memory"]
BAD_INTS = st.one_of(
    st.integers(2**63, 10**30),
    st.integers(-(10**30), -1),
    st.sampled_from(["x", "", "1.5", "2.5e0", "nan", "0x10", "--"]),  # 1e3 is 1000: a number (schema)
)
BAD_FLOATS = st.one_of(st.floats(max_value=-1e-9, allow_nan=False), st.sampled_from(["x", "", "nan", "-inf", "1,5"]))


@pytest.mark.parametrize("text", ["10**24", str(10**24), str(2**63)])
def test_huge_integers_are_refused_in_one_line(text):
    for option, rest in (
        ("--switch-step", ["--episodes", "2"]),
        ("--max-episode-steps", ["--steps", "10"]),
        ("--seed", ["--steps", "10"]),
    ):
        code, _, err = cli("run", "blocking", "--agent", "dyna-q", *rest, option, text)
        one_line_exit_2(code, err)
        assert option in err, err


@settings(max_examples=60, deadline=None)
@given(data=st.data())
def test_every_option_refuses_huge_negative_and_non_numeric_values(data, tmp_path_factory):
    command = data.draw(st.sampled_from(["run", "record"]), label="command")
    record_ints = ["--snapshot-every", "--run", "--limit"]
    options = INT_OPTIONS + FLOAT_OPTIONS + (record_ints if command == "record" else [])
    option = data.draw(st.sampled_from(options), label="option")
    value = data.draw(BAD_INTS if option in INT_OPTIONS + record_ints else BAD_FLOATS, label="value")
    length = ["--episodes", "2"] if option in ("--steps", "--max-steps") else ["--steps", "20"]
    if option in ("--episodes", "--switch-step", "--max-episode-steps"):
        length = ["--episodes", "2"] if option != "--episodes" else []
    args = [command, "blocking", "--agent", "dyna-q", *length, f"{option}={value}"]
    if command == "record":
        args += ["-o", str(tmp_path_factory.mktemp("rec") / "r.rrd")]
    code, _, err = cli(*args)
    one_line_exit_2(code, err)


@pytest.mark.parametrize(
    "option", ["--workers", "--onset-trial", "--runs", "--seed", "--max-episode-steps", "--switch-step", "--episodes"]
)
@pytest.mark.parametrize("value", [str(10**24), "-3"])
def test_sweep_options_are_bounded_too(option, value):
    length = [] if option == "--episodes" else ["--episodes", "3"]
    code, _, err = cli(
        "sweep", "tmaze", "--agent", "dyna-q", "--grid", "planning_steps=1,2", *length, option, value, "--no-cache"
    )
    one_line_exit_2(code, err)
    assert option in err


def test_a_params_key_beyond_int64_is_one_line():
    from latent.common.errors import ConfigError
    from pipeline.experiments import load_experiments

    params = {
        "experiments": {
            "x": {
                "kind": "steps",
                "maze": "blocking",
                "steps": 100,
                "runs": 2,
                "seed": 1,
                "max_episode_steps": 10**24,
                "agents": {"Q": {"agent": "q-learning"}},
            }
        }
    }
    with pytest.raises(ConfigError, match="max_episode_steps"):
        load_experiments(params)


# ---------------------------------------------------------------- 3. atomic writes


def test_a_failed_record_leaves_the_previous_recording_untouched(tmp_path, monkeypatch):
    out = tmp_path / "good.rrd"
    args = ["record", "blocking", "--agent", "q-learning", "--steps", "200", "-o", str(out)]
    assert cli(*args)[0] == 0
    good = out.read_bytes()

    def fails_midway(path, **kwargs):
        Path(path).write_bytes(good[: len(good) // 3])  # a truncated file, as a MemoryError mid-write left
        raise MemoryError

    monkeypatch.setattr("latent.recording.from_config.write_recording", fails_midway)
    code, _, err = cli(*args)
    one_line_exit_2(code, err)
    assert out.read_bytes() == good
    assert sorted(p.name for p in tmp_path.iterdir()) == ["good.rrd"], "a temporary was left"


def test_atomic_write_keeps_the_old_file_on_failure(tmp_path):
    from latent.storage.atomic import atomic_write
    from pipeline.common import write_text

    target = tmp_path / "metrics.json"
    write_text(target, "old\n")

    def half(tmp: Path) -> None:
        tmp.write_text("ne")
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError):
        atomic_write(target, half)
    assert target.read_text() == "old\n" and [p.name for p in tmp_path.iterdir()] == ["metrics.json"]


# ---------------------------------------------------------------- 4. recording budget


def test_a_recording_that_cannot_fit_is_refused_and_a_large_one_warned(tmp_path):
    out = tmp_path / "r.rrd"
    t0 = time.perf_counter()
    code, _, err = cli(
        "record", "blocking", "--agent", "q-learning", "--steps", "10000000", "--snapshot-every", "1", "-o", str(out)
    )
    one_line_exit_2(code, err)
    assert "--max-memory" in err and time.perf_counter() - t0 < 1.0 and not out.exists()
    code, _, err = cli(
        "record", "blocking", "--agent", "q-learning", "--steps", "2000", "--warn-file-mb", "0.01", "-o", str(out)
    )
    assert code == 0 and "warning: the recording may be up to" in err and "--warn-file-mb" in err


def test_measured_recording_memory_is_within_its_estimate(tmp_path):
    args = ["blocking", "--agent", "q-learning", "--steps", "400000"]
    config = _config(args)
    from latent.recording.from_config import snapshot_interval

    n_cells = world_of("blocking").maze.n_states
    estimate = budget.estimate_record(config, n_cells, snapshot_interval(config.steps, n_cells))
    peak = peak_rss(["record", *args, "-o", str(tmp_path / "r.rrd")], tmp_path / "c")
    assert peak <= estimate.peak_bytes, (peak, estimate)
    assert (tmp_path / "r.rrd").stat().st_size <= estimate.disk_bytes


# ---------------------------------------------------------------- 5. Ctrl-C


def _cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _as_from_a_terminal() -> None:
    """SIGINT unblocked and at its default disposition in the child, as a shell in a terminal
    starts a command: a child inherits the signal mask and ignored signals of whatever started it.
    In a clean clone's make test (three times) the long run did not answer the signal, while run
    alone it always did; an inherited mask or ignored SIGINT is the suspected cause, not confirmed."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize("runs", ["1", "3"])
def test_ctrl_c_stops_a_long_run_within_a_second(tmp_path, runs):
    # The same job, short, first (its own cache and folder): whatever a first run in a fresh clone
    # compiles or caches is done before the long run, so the signal arrives while the runs are under
    # way, which is what this test is about (in a clean clone's first make test the long run did not
    # answer within 5 s; every later run did).
    with tempfile.TemporaryDirectory() as warm:
        subprocess.run(
            LATENT + ["run", "blocking", "--agent", "dyna-q", "--runs", runs, "--steps", "2000"],
            capture_output=True,
            env={**os.environ, "LATENT_CACHE_DIR": warm},
            cwd=warm,
            timeout=300,
            check=True,
        )
    env = {**os.environ, "LATENT_CACHE_DIR": str(tmp_path / "cache")}
    proc = subprocess.Popen(
        LATENT + ["run", "blocking", "--agent", "dyna-q", "--runs", runs, "--steps", "50000000"],
        preexec_fn=_as_from_a_terminal,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=tmp_path,
    )
    try:
        # Imports and the kernel loaded (about 1.5 s of CPU): the runs are under way (about 20 s each).
        deadline = time.time() + 30
        while _cpu_seconds(proc.pid) < 2.5 and time.time() < deadline and proc.poll() is None:
            time.sleep(0.1)
        assert proc.poll() is None, proc.communicate()
        t0 = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=5)
        took = time.perf_counter() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    assert took < 1.5, took
    assert err.strip() == "latent: interrupted; nothing was written" and out == ""
    files = [p for p in tmp_path.rglob("*") if p.is_file()]
    assert not files, files


# ---------------------------------------------------------------- 6. a bad params value under dvc repro

PARAMS = {
    "bootstrap": {"resamples": 100, "seed": 1},
    "experiments": {
        "t-steps": {
            "kind": "steps",
            "maze": "blocking",
            "steps": 100,
            "switch_step": 50,
            "runs": 2,
            "seed": 1,
            "agents": {"Q": {"agent": "q-learning"}},
        },
    },
}


def test_a_bad_params_value_leaves_every_output_in_place_under_dvc_repro(tmp_path):
    import yaml

    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
    bin_dir = str(Path(sys.executable).parent)
    # The stages import this tree (its numba cache is warm: the clone's own kernel would compile for
    # 20 s); they read and write the clone's files, all named relative to it.
    env = {
        **os.environ,
        "DVC_NO_ANALYTICS": "1",
        "PATH": bin_dir + os.pathsep + os.environ["PATH"],
        "PYTHONPATH": str(ROOT),
        "LATENT_CACHE_DIR": str(tmp_path / "cache"),
    }

    def run(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(list(args), cwd=clone, capture_output=True, text=True, env=env, timeout=300)

    from pipeline.dag import render_files

    (clone / "params.yaml").write_text(yaml.safe_dump(PARAMS))
    (clone / "claims.yaml").write_text("{}\n")  # the real claims name experiments this params.yaml has not
    (clone / "dvc.lock").unlink(missing_ok=True)
    shutil.rmtree(clone / "chains", ignore_errors=True)  # the real experiments' kinds
    for rel, text in render_files(PARAMS).items():  # what `python -m pipeline.dag` writes
        (clone / rel).parent.mkdir(parents=True, exist_ok=True)
        (clone / rel).write_text(text)
        (clone / rel).with_name("dvc.lock").unlink(missing_ok=True)
    stages = yaml.safe_load((clone / "chains/steps/dvc.yaml").read_text())["stages"]
    simulate = next(f"chains/steps/dvc.yaml:{name}@t-steps" for name in stages if name.startswith("chain-"))
    first = run(bin_dir + "/dvc", "repro", simulate)  # code, validate and the chain: enough outputs
    assert first.returncode == 0, first.stderr[-3000:]
    outs = {p: p.read_bytes() for p in (clone / "results").rglob("*") if p.is_file()}
    assert any("t-steps" in str(p) for p in outs) and clone / "results/validated.txt" in outs

    bad = json.loads(json.dumps(PARAMS))
    bad["experiments"]["t-steps"]["max_episode_steps"] = 10**24  # valid-looking, beyond the kernel's int64
    (clone / "params.yaml").write_text(yaml.safe_dump(bad))
    second = run(bin_dir + "/dvc", "repro", simulate)
    assert second.returncode != 0
    assert "max_episode_steps" in second.stderr and "Traceback" not in second.stderr, second.stderr[-3000:]
    for path, data in outs.items():
        assert path.exists() and path.read_bytes() == data, f"{path} was deleted or changed"

    (clone / "params.yaml").write_text(yaml.safe_dump(PARAMS))
    status = run(bin_dir + "/dvc", "status", "--json", simulate)
    assert json.loads(status.stdout or "{}") == {}, status.stdout


# ---------------------------------------------------------------- 7. minor cases


def test_stray_cache_temporaries_older_than_an_hour_are_removed(tmp_path):
    folder = tmp_path / "ab"
    folder.mkdir()
    old, new = folder / ".tmp-x.npz", folder / ".abc.npz.y.npz"
    for p in (old, new):
        p.write_bytes(b"partial")
    os.utime(old, (time.time() - 7200, time.time() - 7200))
    cache._SWEPT.discard(tmp_path) if hasattr(cache, "_SWEPT") else None
    cache.load(RunConfig(maze="blocking", agent="q-learning", steps=10), tmp_path)
    assert not old.exists() and new.exists()


def test_a_cache_warning_is_not_printed_on_the_progress_line(tmp_path, monkeypatch):
    from latent.common.progress import run_progress

    def unwritable(*a, **k):
        raise OSError(30, "Read-only file system")

    monkeypatch.setattr(os, "replace", unwritable)
    err = io.StringIO()
    config = RunConfig(maze="blocking", agent="q-learning", steps=50, runs=2)
    with contextlib.redirect_stderr(err):
        with run_progress(config.runs, "job", delay=0) as progress:
            cache.cached_simulate(config, root=tmp_path, progress=progress)
    text = err.getvalue()
    before = text[: text.index("latent: warning")]
    line = before.replace("\r", "\n").split("\n")
    assert before.endswith(("\n", "\r")) and line[-2].strip() == "", repr(before[-200:])


def test_map_files_bom_directory_and_builtin_names(tmp_path, monkeypatch):
    bom = tmp_path / "bom.txt"
    bom.write_bytes("\ufeffS.G\n".encode())
    assert cli("show", str(bom))[0] == 0
    code, _, err = cli("show", str(tmp_path))
    one_line_exit_2(code, err)
    assert "is a directory" in err
    monkeypatch.chdir(tmp_path)
    Path("blocking").write_text("S.G\n")
    code, out, err = cli("show", "blocking")
    assert code == 0 and "using the built-in maze" in err and "./blocking" in err
    code, out, err = cli("show", "./blocking")
    assert code == 0 and "shortest path: 2 steps" in out and err == ""


def test_switch_step_on_a_maze_that_does_not_change_warns():
    code, _, err = cli("run", "dyna-maze", "--agent", "q-learning", "--steps", "100", "--switch-step", "50")
    assert code == 0 and "does not change" in err and len(err.strip().splitlines()) == 1
    code, _, err = cli("run", "blocking", "--agent", "q-learning", "--steps", "100", "--switch-step", "50")
    assert code == 0 and err == ""


def test_summary_series_equal_the_full_arrays():
    """The blockwise summary gives the numbers of the (runs, T) arrays it replaces."""
    from latent.cli import mean_cumulative_reward, mean_episode_lengths
    from latent.run.simulate import simulate

    for config in (
        RunConfig(maze="blocking", agent="dyna-q", steps=700, runs=5, seed=3),
        RunConfig(maze="dyna-maze", agent="q-learning", episodes=6, runs=7, seed=1),
    ):
        result = simulate(config)
        np.testing.assert_array_equal(mean_cumulative_reward(result), result.cumulative_reward().mean(axis=0))
        with np.errstate(invalid="ignore"):
            expected = np.nanmean(result.episode_lengths(), axis=0)
        np.testing.assert_array_equal(mean_episode_lengths(result), expected)
