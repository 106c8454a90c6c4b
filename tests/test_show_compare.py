"""`metatune show --attempt K` and `metatune compare`: the detail they promise is there and
matches the journal, and bad requests are one-line usage errors."""

from __future__ import annotations

import json

import pytest
from tiny_run import make_run

from metatune import cli
from metatune.inspection import load_run


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("runs")
    a, b = base / "seed0", base / "seed1"
    make_run(a, seed=0, attempts=2)
    make_run(b, seed=1, attempts=2)
    return a, b


def test_show_attempt_prints_theta_reasoning_statistics_and_verdicts(runs, capsys):
    run = load_run(runs[0])
    attempt = run.attempts[0]
    assert cli.main(["show", str(runs[0]), "--attempt", "1"]) == 0
    out = capsys.readouterr().out
    assert f"attempt 1 of {len(run.attempts)}" in out
    assert " ".join(attempt.proposal.reasoning.split()) in " ".join(out.split())
    assert f"inner seed {attempt.seed}" in out
    assert f"{attempt.result.nfe} NFE" in out
    for label in ("Kp", "Ki", "Kd", "population", "generations", "weight"):
        assert label in out
    stats = attempt.result.gain_stats
    flags = sum(s.at_lower or s.at_upper for s in stats.values())
    assert out.count("at lower") + out.count("at upper") == flags
    passes = attempt.best.metrics.passes(run.case.targets)
    labels = {"mse": "MSE ", "settling": "settling time", "overshoot": "overshoot (%)",
              "effort": "control effort"}
    verdicts = [line for line in out.splitlines() if {"pass", "fail"} & set(line.split())]
    assert len(verdicts) == 4
    for name, ok in passes.items():
        (row,) = [line for line in verdicts if line.strip().startswith(labels[name])]
        assert ("pass" if ok else "fail") in row.split()


def test_show_attempt_prints_the_reasoning_verbatim(runs, capsys):
    """Reasoning is text, not rich markup: the rules agent's "[raise]" tags survive."""
    reasoning = load_run(runs[0]).attempts[1].proposal.reasoning
    assert "[" in reasoning
    assert cli.main(["show", str(runs[0]), "--attempt", "2"]) == 0
    assert " ".join(reasoning.split()) in " ".join(capsys.readouterr().out.split())


def test_show_attempt_json_is_the_journal_record(runs, capsys):
    assert cli.main(["show", str(runs[0]), "--attempt", "2", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["index"] == 2
    assert record == json.loads(load_run(runs[0]).attempts[1].model_dump_json())


def test_show_a_missing_attempt_is_a_usage_error(runs, capsys):
    assert cli.main(["show", str(runs[0]), "--attempt", "9"]) == 2
    err = capsys.readouterr().err
    assert "no attempt 9" in err and "attempts 1..2" in err


def test_compare_puts_two_runs_side_by_side(runs, capsys):
    a, b = (load_run(r) for r in runs)
    assert cli.main(["compare", *map(str, runs)]) == 0
    out = capsys.readouterr().out
    for label in ("method", "seed", "attempts", "NFE", "best L", "success score", "Kp", "MSE"):
        assert label in out
    assert str(a.total_nfe) in out and str(b.total_nfe) in out


def test_compare_json(runs, capsys):
    assert cli.main(["compare", *map(str, runs), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["seed"] for r in rows] == [0, 1]
    for row, path in zip(rows, runs, strict=True):
        run = load_run(path)
        assert row["total_nfe"] == run.total_nfe
        assert row["best"]["gains"] == run.best.gains.model_dump()


def test_compare_needs_two_runs(runs, capsys):
    assert cli.main(["compare", str(runs[0])]) == 2
    assert "at least two" in capsys.readouterr().err


def test_compare_of_a_directory_that_is_not_a_run(runs, tmp_path, capsys):
    assert cli.main(["compare", str(runs[0]), str(tmp_path)]) == 2
    assert "not a run directory" in capsys.readouterr().err
