"""The bench: method specs, the grid plan, the summary's statistics, the database, resume
after a kill, Dask against the local pool, and the command's outputs."""

from __future__ import annotations

import io
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from metatune import config, plugins
from metatune.bench import (
    BenchBudget,
    DaskExecutor,
    Executor,
    LocalExecutor,
    MethodSpec,
    Summary,
    expand_sweeps,
    parse_method,
    parse_methods,
    parse_seeds,
    parse_sweep,
    plan,
    run_bench,
)
from metatune.cli import main
from metatune.engine import tune

CASES = ["auv", "helicopter_yaw"]
METHODS = "regular,rules"
SEEDS = [0, 1]
CLI_GRID = ["--cases", ",".join(CASES), "--methods", METHODS, "--seeds", "0-1"]


# -- method specs, seeds, sweeps ---------------------------------------------------------


def test_method_spec_with_options():
    m = parse_method("llm[model=deepseek/deepseek-chat,buffer=2,prompt=xml,context=aware,"
                     "init=llm]")
    assert m.meta == "llm" and m.label.startswith("llm[model=deepseek/deepseek-chat,")
    assert m.options == {"model": "deepseek/deepseek-chat", "buffer": 2,
                         "prompt_format": "xml", "context": "aware", "init": "llm"}
    assert m.paper_key() == "ga_agent_plus_llm_init"


def test_aliases_and_run_options():
    regular = parse_method("regular")
    assert (regular.meta, regular.options, regular.label) == ("fixed", {"preset": "regular"},
                                                              "regular")
    assert regular.paper_key() == "regular_ga"
    assert parse_method("fixed[preset=regular]").paper_key() == "regular_ga"
    de = parse_method("de")
    assert de.inner == "de" and "inner" not in de.options and de.paper_key() is None
    capped = parse_method("cascade[max_attempts=12]")
    assert capped.options == {} and capped.max_attempts == 12 and capped.paper_key() is None
    assert parse_method("cascade").paper_key() == "cascade_ga"
    assert parse_method("rules[buffer=5]").paper_key() is None


def test_method_list_splits_outside_brackets_and_rejects_bad_specs():
    labels = [m.label for m in parse_methods("regular, rules[buffer=5],llm[model=a/b,buffer=2]")]
    assert labels == ["regular", "rules[buffer=5]", "llm[model=a/b,buffer=2]"]
    for bad, message in (("rules[buffer]", "not key=value"), ("rules[buffer=1", "unbalanced"),
                         ("rules,rules", "given twice"), ("9x", "NAME")):
        with pytest.raises(ValueError, match=message):
            parse_methods(bad)


def test_sweeps_expand_every_method_into_the_product():
    specs = expand_sweeps(parse_methods("rules,llm[model=m]"),
                          [parse_sweep("buffer=1,2,3"), parse_sweep("prompt=xml,prose")])
    labels = [s.label for s in specs]
    assert len(labels) == 12 and len(set(labels)) == 12
    assert "rules[buffer=2,prompt=xml]" in labels
    assert "llm[model=m,buffer=3,prompt=prose]" in labels
    with pytest.raises(ValueError, match="key=value1"):
        parse_sweep("buffer")


def test_seeds():
    assert parse_seeds("0-4") == [0, 1, 2, 3, 4]
    assert parse_seeds("0,1,2") == [0, 1, 2]
    assert parse_seeds("3,0-1,3") == [0, 1, 3]
    for bad in ("4-2", "a", "", "-1"):
        with pytest.raises(ValueError, match="seeds"):
            parse_seeds(bad)


def test_plan_caps_attempts_per_method(tmp_path):
    methods = parse_methods("regular,cascade,cascade[max_attempts=12]")
    cells = plan(["auv"], methods, [0], BenchBudget(), tmp_path)
    caps = {c.label: c.budget.max_attempts for c in cells}
    assert caps == {"regular": config.MAX_ATTEMPTS, "cascade": config.CASCADE_MAX_EVALUATIONS,
                    "cascade[max_attempts=12]": 12}
    uniform = plan(["auv"], methods[:2], [0], BenchBudget(max_attempts=3), tmp_path)
    assert {c.budget.max_attempts for c in uniform} == {3}
    assert len({c.run_dir for c in cells}) == 3


def test_executors_are_registered():
    assert isinstance(plugins.get_executor("local")(workers=1), LocalExecutor)
    assert plugins.get_executor("dask").target == "metatune.bench:DaskExecutor"


# -- the summary's statistics --------------------------------------------------------------


def _row(case, method, seed, success, cost, nfe):
    return {"case_name": case, "method": method, "seed": seed, "success": success,
            "cost": cost, "nfe": nfe, "seconds": 1.0, "usd": 0.0}


def test_summary_statistics_best_and_paper_numbers():
    methods = [parse_method("regular"), parse_method("rules")]
    rows = [
        _row("auv", "regular", 0, 50, 2.0, 100), _row("auv", "regular", 1, 100, 0.0, 300),
        _row("auv", "rules", 0, 100, -1.0, 50), _row("auv", "rules", 1, 100, -2.0, 70),
        _row("cstr", "regular", 0, 100, -3.0, 10), _row("cstr", "regular", 1, 100, -3.0, 10),
        _row("cstr", "rules", 0, 100, -1.0, 30), _row("cstr", "rules", 1, 100, -1.0, 30),
    ]
    s = Summary(["auv", "cstr"], methods, [0, 1], rows)
    cell = s.cells["auv", "regular"]
    assert cell.success_mean == 75 and cell.success_std == pytest.approx(35.3553, rel=1e-4)
    assert cell.nfe_mean == 200
    assert s.best("success", "auv") == {"rules"}
    assert s.best("success", "cstr") == {"regular"}  # equal success: the lower NFE wins
    assert s.best("cost", "cstr") == {"regular"}
    mean, std, nfe = s.average("success", methods[0])
    assert (mean, nfe) == (87.5, 105) and std == pytest.approx(17.6777, rel=1e-4)
    paper = s.paper("success", "auv", methods[0])
    assert (paper.mean, paper.std, paper.nfe) == (75.0, 0.0, 4518)
    assert s.paper("success", "auv", methods[1]) is None
    assert s.paper("cost", "auv", methods[0]).mean == 4.63  # the paper's text
    assert s.complete


def _rendered(summary: Summary) -> str:
    from rich.console import Console

    from metatune.bench import tables

    console = Console(width=200, record=True, file=io.StringIO())
    for table in tables(summary):
        console.print(table)
    return console.export_text()


def test_tables_show_method_options_in_headers_and_cells_verbatim():
    methods = [parse_method("rules[buffer=5]"), parse_method("rules")]
    rows = [_row("auv", m.label, 0, 100, -1.0, 50 + i) for i, m in enumerate(methods)]
    text = _rendered(Summary(["auv"], methods, [0, 1], rows))  # seed 1 not finished
    assert "rules[buffer=5]" in text  # not swallowed as rich markup
    assert "[1/2 seeds]" in text


def test_one_seed_has_no_std_in_tables_or_exports(tmp_path):
    methods = [parse_method("regular"), parse_method("rules")]
    rows = [_row(case, m.label, 0, 75, 1.0, 100) for case in ("auv", "cstr") for m in methods]
    s = Summary(["auv", "cstr"], methods, [0], rows)
    cell = s.cells["auv", "rules"]
    assert cell.success_std is None and cell.cost_std is None
    assert s.average("success", methods[1])[1] == 0.0  # two cases: the spread is defined
    text = _rendered(s)
    assert "75.0 ± – (100)" in text  # per cell: one seed
    assert "75.0 ± 0.0 (100)" in text  # the averages row: two cases
    assert "paper 75.0 ± 0.0 (4518)" in text  # the paper's own std is still shown
    s.to_csv(tmp_path / "s.csv")
    header, first = (tmp_path / "s.csv").read_text().splitlines()[:2]
    record = dict(zip(header.split(","), first.split(","), strict=True))
    assert record["success_std"] == "" and record["cost_std"] == ""
    s.to_json(tmp_path / "s.json")
    summary = json.loads((tmp_path / "s.json").read_text())["summary"]
    assert all(r["success_std"] is None and r["cost_std"] is None for r in summary)


# -- running grids -------------------------------------------------------------------------


def _essence(summary: Summary) -> tuple[list, list]:
    """What must not depend on the executor: every statistic but wall time, every row."""
    records = [{k: v for k, v in r.items() if k != "seconds_mean"} for r in summary.records()]
    keep = ("case_name", "method", "seed", "success", "cost", "nfe", "attempts", "kp", "ki",
            "kd", "stop_reason")
    return records, [{k: r[k] for k in keep} for r in summary.rows]


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> tuple[Path, Summary]:
    """The small grid, uninterrupted, on the local pool."""
    out = tmp_path_factory.mktemp("reference")
    report = run_bench(CASES, METHODS, SEEDS, out=out, executor=LocalExecutor(workers=2),
                       progress=False)
    assert report.ran == report.cells == 8 and not report.errors
    return out, report.summary


def test_grid_rows_match_direct_runs(reference):
    _out, summary = reference
    row = next(r for r in summary.rows if r["case_name"] == "auv" and r["method"] == "rules"
               and r["seed"] == 1)
    direct = tune("auv", "rules", seed=1)
    assert (row["success"], row["cost"], row["nfe"]) == \
        (direct.best.score, direct.best.cost, direct.total_nfe)
    assert Path(row["run_dir"]).is_dir() and (Path(row["run_dir"]) / "result.json").is_file()


def test_dask_local_cluster_gives_the_same_table(reference, tmp_path):
    _out, expected = reference
    with DaskExecutor(workers=1, processes=False) as pool:
        report = run_bench(CASES, METHODS, SEEDS, out=tmp_path, executor=pool,
                           progress=False)
    assert report.ran == 8
    assert _essence(report.summary) == _essence(expected)


def _rows(db: Path) -> dict:
    if not db.exists():
        return {}
    with sqlite3.connect(db) as conn:
        try:
            rows = conn.execute("SELECT case_name, method, seed, finished_at FROM cells")
            return {r[:3]: r[3] for r in rows.fetchall()}
        except sqlite3.OperationalError:  # the table is not created yet
            return {}


def test_killed_bench_resumes_skipping_finished_cells(reference, tmp_path):
    _out, expected = reference
    out = tmp_path / "bench"
    cmd = [sys.executable, "-m", "metatune", "bench", *CLI_GRID, "--out", str(out),
           "--workers", "1", "--no-progress", "--no-figures"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while not _rows(out / "bench.sqlite") and time.monotonic() < deadline:
            assert proc.poll() is None, "the bench ended before any cell was recorded"
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the bench and its worker
        proc.wait()
    before = _rows(out / "bench.sqlite")
    assert 0 < len(before) < 8, f"kill landed with {len(before)} of 8 cells done"

    report = run_bench(CASES, METHODS, SEEDS, out=out, executor=LocalExecutor(workers=2),
                       progress=False)
    assert report.skipped == len(before) and report.ran == 8 - len(before)
    after = _rows(out / "bench.sqlite")
    assert {k: after[k] for k in before} == before  # finished cells were not run again
    assert _essence(report.summary) == _essence(expected)


def test_half_finished_run_is_resumed_from_its_journal(reference, tmp_path):
    _out, expected = reference
    cells = plan(CASES, parse_methods(METHODS), SEEDS, BenchBudget(), tmp_path)
    cell = next(c for c in cells if c.case == "auv" and c.label == "rules" and c.seed == 0)
    full = tune(cell.case, cell.meta, meta_options=cell.options, seed=cell.seed,
                budget=cell.budget, out=cell.run_dir)
    assert len(full.attempts) > 1
    run_dir = Path(cell.run_dir)
    journal = run_dir / "attempts.jsonl"
    journal.write_text(journal.read_text().splitlines(keepends=True)[0])
    (run_dir / "result.json").unlink()
    report = run_bench(CASES, METHODS, SEEDS, out=tmp_path, executor=LocalExecutor(workers=2),
                       progress=False)
    assert report.resumed == 1
    assert _essence(report.summary) == _essence(expected)


def test_command_prints_tables_and_writes_exports(reference, tmp_path, capsys):
    out, _summary = reference
    csv_file, json_file, figures = tmp_path / "s.csv", tmp_path / "s.json", tmp_path / "fig"
    code = main(["bench", *CLI_GRID, "--out", str(out), "--csv", str(csv_file),
                 "--json", str(json_file), "--figures", str(figures), "--no-progress"])
    captured = capsys.readouterr()
    assert code == 0
    assert "Success score" in captured.out and "Baseline cost L" in captured.out
    assert "paper 75.0 ± 0.0 (4518)" in captured.out  # the paper's Regular GA on auv
    assert "8 already done" in captured.err
    lines = csv_file.read_text().splitlines()
    assert lines[0].startswith("case,method,n,success_mean") and len(lines) == 1 + 4
    data = json.loads(json_file.read_text())
    assert len(data["cells"]) == 8 and len(data["summary"]) == 4
    for name in ("cost_distribution.png", "success_vs_nfe.png"):
        assert (figures / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_command_refuses_a_changed_configuration(reference, capsys):
    out, _summary = reference
    code = main(["bench", *CLI_GRID, "--out", str(out), "--max-attempts", "3",
                 "--no-progress", "--no-figures"])
    assert code == 2
    assert "another configuration" in capsys.readouterr().err


def test_command_rejects_bad_method_options_before_running(tmp_path, capsys):
    code = main(["bench", "--cases", "auv", "--methods", "rules[colour=red]", "--seeds", "0",
                 "--out", str(tmp_path / "b"), "--no-progress"])
    assert code == 2
    err = capsys.readouterr().err
    assert "rules[colour=red]" in err and "unknown option" in err
    assert not (tmp_path / "b").exists()


def test_method_spec_round_trips_through_json():
    m = parse_method("rules[buffer=5]")
    assert MethodSpec.model_validate_json(m.model_dump_json()) == m


class Serial(Executor):
    """An executor plugin's whole shape: cells one after another, in this process."""

    name = "serial"

    def imap_unordered(self, fn, items):
        return map(fn, items)


def test_llm_column_on_the_fake_server_then_replayed_with_no_server(tmp_path):
    from metatune.testing.fake_llm import FakeLLM, RulesPolicy

    live, replayed = tmp_path / "live", tmp_path / "replay"
    llm = parse_method("llm")
    with FakeLLM(policy=RulesPolicy("auv", seed=0)) as server:
        # what `metatune bench --model M --api-base URL` does to the llm column
        wired = llm.model_copy(update={"options": {"model": "openai/fake",
                                                   "api_base": server.url}})
        first = run_bench(["auv"], [wired], [0], out=live, executor=Serial(), progress=False)
    assert not first.errors and server.requests, "the llm cell asked the fake server"
    assert first.summary.paper("success", "auv", llm).nfe == 1803  # the paper's GA-Agent
    again = run_bench(["auv"], [llm], [0], out=replayed, executor=Serial(), progress=False,
                      replay=live)  # the server is gone: every answer is the recording's
    assert not again.errors
    assert _essence(again.summary)[1] == _essence(first.summary)[1]


def test_lazy_exports_are_the_named_objects_even_after_their_modules_load():
    """A submodule named like an export would shadow it once imported (the package
    attribute becomes the module): every export must survive its module's import."""
    import importlib

    import metatune.bench as bench

    for name, module in bench._EXPORTS.items():
        loaded = importlib.import_module(f"metatune.bench.{module}")
        assert getattr(bench, name) is getattr(loaded, name)
