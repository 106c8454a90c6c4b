"""Run directories: run.json, the fsynced attempt journal and its damage, result.json."""

from __future__ import annotations

import json
import logging
import math

import pytest

import metatune
from metatune import plugins
from metatune.attempt import Attempt
from metatune.case import GAConfig
from metatune.engine import Budget, RunConfig, TuneResult, tune
from metatune.engine.run import load_config, load_result
from metatune.store import JOURNAL_FILE, RESULT_FILE, RUN_FILE, RunStore, RunStoreError

SMALL = GAConfig.manual_init(generations=1).model_copy(update={"population": 4})


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> TuneResult:
    """A real three-attempt run, for its attempts."""
    out = tmp_path_factory.mktemp("store") / "run"
    return tune("auv", "fixed", meta_options={"config": SMALL, "attempts": 3}, seed=1, out=out)


@pytest.fixture
def attempts(finished) -> list[Attempt]:
    return finished.attempts


def _config() -> RunConfig:
    return RunConfig(case=metatune.get_case("auv"), method="fixed", seed=0, budget=Budget(),
                     metatune_version=metatune.__version__)


def test_run_json_holds_the_resolved_configuration(finished):
    data = json.loads((finished.run_dir / RUN_FILE).read_text())
    assert data["case"] == finished.case.model_dump(mode="json")
    assert data["method"] == "fixed" and data["seed"] == 1
    assert data["meta_options"] == {"config": SMALL.model_dump(mode="json"), "attempts": 3}
    assert data["budget"] == {"max_attempts": 12, "max_seconds": 1000.0, "max_cost_usd": 0.05}
    assert (data["memory"], data["inner"], data["backend"]) == (3, "ga", "auto")
    assert data["metatune_version"] == metatune.__version__
    assert RunConfig.model_validate(data).case == finished.case


def test_journal_and_result_round_trip(finished, tmp_path):
    store = RunStore.open(finished.run_dir)
    assert store.attempts() == finished.attempts
    assert TuneResult.model_validate(store.read_result()) == finished
    lines = (finished.run_dir / JOURNAL_FILE).read_text().splitlines()
    assert [json.loads(line)["index"] for line in lines] == [1, 2, 3]
    assert not list(finished.run_dir.glob("*.tmp"))


def test_create_refuses_a_directory_holding_a_run(finished, tmp_path):
    with pytest.raises(RunStoreError, match=r"already holds a run.*metatune resume"):
        RunStore.create(finished.run_dir, _config())
    (tmp_path / "file").write_text("x")
    with pytest.raises(RunStoreError, match="not a directory"):
        RunStore.create(tmp_path / "file", _config())
    with pytest.raises(RunStoreError, match=r"no run\.json"):
        RunStore.open(tmp_path)


def test_a_partial_last_line_is_dropped_with_a_warning_and_repaired(attempts, tmp_path, caplog):
    store = RunStore.create(tmp_path / "run", _config())
    for attempt in attempts[:2]:
        store.append(attempt)
    with open(store.journal, "a") as f:  # killed while writing attempt 3
        f.write(attempts[2].model_dump_json()[:150])
    with caplog.at_level(logging.WARNING, logger="metatune.store"):
        assert store.attempts() == attempts[:2]
    assert "line 3" in caplog.text and "dropping" in caplog.text
    # reading alone leaves the file as it was; repair cuts the partial line
    assert store.journal.read_text().count("\n") == 2
    assert store.attempts(repair=True) == attempts[:2]
    store.append(attempts[2])
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="metatune.store"):
        assert RunStore.open(tmp_path / "run").attempts() == attempts
    assert not caplog.text


def test_a_complete_last_line_without_its_newline_is_kept(attempts, tmp_path):
    store = RunStore.create(tmp_path / "run", _config())
    store.journal.write_text(attempts[0].model_dump_json() + "\n" + attempts[1].model_dump_json())
    assert store.attempts(repair=True) == attempts[:2]
    store.append(attempts[2])
    assert store.attempts() == attempts


def test_a_corrupt_line_in_the_middle_is_an_error_naming_file_and_line(attempts, tmp_path):
    store = RunStore.create(tmp_path / "run", _config())
    lines = [a.model_dump_json() for a in attempts]
    lines[1] = lines[1][:40] + "garbage" + lines[1][40:]
    store.journal.write_text("\n".join(lines) + "\n")
    with pytest.raises(RunStoreError, match=rf"{JOURNAL_FILE}, line 2: not a valid attempt"):
        store.attempts()


def test_an_out_of_order_journal_is_an_error(attempts, tmp_path):
    store = RunStore.create(tmp_path / "run", _config())
    store.append(attempts[0])
    store.append(attempts[2])
    with pytest.raises(RunStoreError, match="line 2: attempt 3 where attempt 2 was expected"):
        store.attempts()


def test_a_nan_statistic_reads_back(attempts, tmp_path):
    """An all-diverged final population has NaN metric statistics."""
    first = attempts[0]
    stats = dict(first.result.metric_stats)
    stats["mse"] = stats["mse"].model_copy(update={"mean": math.nan, "std": math.nan})
    nan = first.model_copy(update={"result": first.result.model_copy(
        update={"metric_stats": stats})})
    store = RunStore.create(tmp_path / "run", _config())
    store.append(nan)
    (back,) = store.attempts()
    assert math.isnan(back.result.metric_stats["mse"].mean)


def test_an_unfinished_run_has_no_result_and_a_bad_result_is_named(tmp_path):
    store = RunStore.create(tmp_path / "run", _config())
    assert store.read_result() is None
    (tmp_path / "run" / RESULT_FILE).write_text("{")
    with pytest.raises(RunStoreError, match=r"result.json cannot be read.*metatune resume"):
        store.read_result()


def test_a_run_record_that_does_not_validate_names_its_file_and_the_fix(tmp_path):
    """run.json and result.json are read back through one loader (engine.run), which
    checks the case against its plant and names the file that is wrong."""
    store = RunStore.create(tmp_path / "run", _config())
    assert load_config(store) == _config() and load_result(store) is None
    (tmp_path / "run" / RESULT_FILE).write_text('{"case": 1}')
    with pytest.raises(RunStoreError, match=r"result\.json does not hold a valid run record "
                                             r"\(case: .*metatune resume"):
        load_result(store)
    broken = dict(store.config, case={**store.config["case"], "x0": [0.0]})  # too few states
    with pytest.raises(RunStoreError, match=r"run\.json does not hold a valid run record"):
        load_config(RunStore(store.path, broken))
    unknown = dict(store.config, case={**store.config["case"], "plant": "no_such_plant"})
    with pytest.raises(plugins.UnknownNameError, match=r"no_such_plant.*install"):
        load_config(RunStore(store.path, unknown))
