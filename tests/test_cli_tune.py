"""`metatune tune`, `show` and `resume`: determinism across processes, SIGKILL and resume,
the tables, the JSON and the usage errors."""

from __future__ import annotations

import json
import logging
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from tiny_run import strip_durations

from metatune import cli
from metatune.engine import tune
from metatune.store import JOURNAL_FILE, RESULT_FILE


def result_of(run_dir: Path) -> Any:
    return strip_durations(json.loads((run_dir / RESULT_FILE).read_text()))


def metatune(*argv: str, **kwargs: Any) -> Any:
    return subprocess.Popen([sys.executable, "-m", "metatune", *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kwargs)


def finish(proc: subprocess.Popen) -> tuple[str, str]:
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    return out, err


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def unreachable(tmp_path) -> Path:
    """The AUV with targets no controller meets: every attempt runs its full budget."""
    path = tmp_path / "auv_unreachable.toml"
    path.write_text('base = "auv"\nname = "auv_unreachable"\n[targets]\n'
                    "mse = 1e-9\nsettling = 1e-9\novershoot = 1e-9\neffort = 1e-9\n")
    return path


def test_same_seed_same_result_json_across_two_processes(tmp_path):
    argv = ["tune", "auv", "--meta", "fixed", "--preset", "manual", "--option", "attempts=3",
            "--seed", "3"]
    procs = [metatune(*argv, "--out", str(tmp_path / name)) for name in ("a", "b")]
    for proc in procs:
        finish(proc)
    first, second = result_of(tmp_path / "a"), result_of(tmp_path / "b")
    assert first == second
    assert len(first["attempts"]) == 3 and first["seed"] == 3
    assert (tmp_path / "a" / JOURNAL_FILE).read_text() != (tmp_path / "b" / JOURNAL_FILE
                                                           ).read_text()  # durations differ


def test_sigkill_after_the_second_attempt_then_resume_equals_the_uninterrupted_run(
    tmp_path, unreachable
):
    argv = ["tune", str(unreachable), "--preset", "regular", "--option", "attempts=4",
            "--seed", "11"]
    killed = tmp_path / "killed"
    proc = metatune(*argv, "--out", str(killed))
    journal = killed / JOURNAL_FILE
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if journal.exists() and journal.read_text().count("\n") >= 2:
            break
        time.sleep(0.005)
    proc.send_signal(signal.SIGKILL)
    proc.communicate()
    assert proc.returncode == -signal.SIGKILL
    lines = journal.read_text().count("\n")
    assert 2 <= lines < 4 and not (killed / RESULT_FILE).exists()

    out, _err = finish(metatune("resume", str(killed)))
    assert "tuned gains" in out

    reference = tune(unreachable, "fixed", meta_options={"preset": "regular", "attempts": 4},
                     seed=11, out=tmp_path / "reference")
    assert result_of(killed) == result_of(tmp_path / "reference")
    assert reference.stop_reason == "meta_done" and len(reference.attempts) == 4


def test_tune_prints_the_table_and_the_gains_and_show_prints_it_again(capsys, tmp_path):
    out_dir = tmp_path / "run"
    code, out, err = run(capsys, "tune", "auv", "--meta", "fixed", "--preset", "manual",
                         "--option", "attempts=2", "--seed", "1", "--out", str(out_dir))
    assert code == 0, err
    assert f"run directory {out_dir}" in err
    result = json.loads((out_dir / RESULT_FILE).read_text())
    best = result["best"]["gains"]
    for text in ("auv: 2 attempt(s)", "10 x 10", "Kp [0, 200]", "the paper's manual "
                 "initialisation", "tuned gains", f"Kp = {best['kp']:.6g}",
                 f"Ki = {best['ki']:.6g}", f"Kd = {best['kd']:.6g}"):
        assert text in out, text
    code, shown, _ = run(capsys, "show", str(out_dir))
    assert code == 0 and shown == out
    code, js, _ = run(capsys, "show", str(out_dir), "--json")
    assert code == 0 and json.loads(js) == result
    code, resumed, _ = run(capsys, "resume", str(out_dir))
    assert code == 0 and resumed == out  # a finished run just reports its result


def test_tune_json_and_the_default_run_directory(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "tune", "auv", "--meta", "fixed", "--preset", "manual",
                         "--seed", "2", "--max-attempts", "1", "--json")
    assert code == 0, err
    (run_dir,) = (tmp_path / "runs").iterdir()
    assert run_dir.name.startswith("auv-fixed-s2-")
    assert json.loads(out) == json.loads((run_dir / RESULT_FILE).read_text())
    assert json.loads(out)["run_dir"] == str(Path("runs") / run_dir.name)


def test_show_of_an_unfinished_run(capsys, tmp_path):
    out_dir = tmp_path / "run"
    tune("auv", "fixed", meta_options={"preset": "manual", "attempts": 2}, out=out_dir)
    (out_dir / RESULT_FILE).unlink()
    code, out, _ = run(capsys, "show", str(out_dir))
    assert code == 0
    assert "auv: 2 attempt(s)" in out and f"metatune resume {out_dir}" in out
    code, js, _ = run(capsys, "show", str(out_dir), "--json")
    data = json.loads(js)
    assert data["finished"] is False and [a["index"] for a in data["attempts"]] == [1, 2]


def test_tune_passes_options_and_flags_to_the_meta_optimiser(capsys, tmp_path):
    out_dir = tmp_path / "run"
    code, _, err = run(capsys, "tune", "auv", "--preset", "manual", "--option", "attempts=2",
                       "--time-budget", "none", "--cost-budget", "0", "--buffer", "1",
                       "--backend", "numba", "--out", str(out_dir))
    assert code == 0, err
    config = json.loads((out_dir / "run.json").read_text())
    assert config["method"] == "fixed"  # --preset implies --meta fixed
    assert config["meta_options"] == {"attempts": 2, "preset": "manual"}
    assert config["budget"] == {"max_attempts": 12, "max_seconds": None, "max_cost_usd": 0.0}
    assert (config["memory"], config["backend"]) == (1, "numba")


@pytest.mark.parametrize(("argv", "fragment"), [
    (["tune", "auv", "--option", "attempts"], "is not KEY=VALUE"),
    (["tune", "auv", "--max-attempts", "0"], "must be >= 1"),
    (["tune", "auv", "--time-budget", "soon"], "is not a number"),
    (["tune", "auv", "--meta", "nope"], "unknown meta optimizer 'nope'"),
    (["tune", "auv", "--meta", "fixed", "--option", "colour=red"], "rejected its options"),
    (["tune", "auv", "--meta", "fixed", "--preset", "irregular"], "preset"),
    (["tune", "no_such_case"], "no_such_case"),
    (["show", "."], "is not a run directory"),
    (["resume", "."], "is not a run directory"),
])
def test_usage_errors_exit_2_with_one_line(capsys, tmp_path, monkeypatch, argv, fragment):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, *argv)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], err
    assert not (tmp_path / "runs").exists() or not any((tmp_path / "runs").iterdir())


def test_tune_into_an_existing_run_is_refused(capsys, tmp_path):
    out_dir = tmp_path / "run"
    tune("auv", "fixed", meta_options={"preset": "manual"}, out=out_dir)
    code, _, err = run(capsys, "tune", "auv", "--meta", "fixed", "--out", str(out_dir))
    assert code == 2 and "already holds a run" in err


def test_resume_of_a_run_whose_replay_differs_is_a_one_line_error(capsys, tmp_path):
    out_dir = tmp_path / "run"
    tune("auv", "fixed", meta_options={"preset": "manual", "attempts": 2}, out=out_dir)
    (out_dir / RESULT_FILE).unlink()
    run_json = out_dir / "run.json"
    config = json.loads(run_json.read_text())
    config["meta_options"]["preset"] = "regular"  # the replay now proposes 500 generations
    run_json.write_text(json.dumps(config))
    code, _, err = run(capsys, "resume", str(out_dir))
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "generations: journal 10, now 500" in err


def test_resume_after_a_partial_last_line_warns(capsys, caplog, tmp_path):
    out_dir = tmp_path / "run"
    full = tune("auv", "fixed", meta_options={"preset": "manual", "attempts": 2}, out=out_dir)
    (out_dir / RESULT_FILE).unlink()
    journal = out_dir / JOURNAL_FILE
    lines = journal.read_text().splitlines(keepends=True)
    journal.write_text(lines[0] + lines[1][:100])
    with caplog.at_level(logging.WARNING, logger="metatune.store"):
        code, out, _ = run(capsys, "resume", str(out_dir), "--json")
    assert code == 0
    assert "line 2" in caplog.text and "dropping" in caplog.text
    assert strip_durations(json.loads(out)) == strip_durations(full.model_dump(mode="json"))
