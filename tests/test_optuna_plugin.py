"""The metatune-optuna plugin: installed as a separate distribution, registered through
the entry points, seeded, TPE after its startup trials, and resumable exactly."""

from __future__ import annotations

import subprocess
import sys
from importlib import metadata

import pytest

from metatune import plugins
from metatune.engine import Budget, resume, tune

pytest.importorskip("metatune_optuna", reason="pip install -e plugins/metatune-optuna")

BUDGET = Budget(max_attempts=7, max_seconds=None)


def test_installed_as_its_own_distribution_and_registered():
    dist = metadata.distribution("metatune-optuna")
    assert any(ep.group == "metatune" and ep.name == "optuna" for ep in dist.entry_points)
    _factory, source = plugins.registry().meta_optimizers["optuna"]
    assert source.distribution == "metatune-optuna"


def test_loading_the_plugin_does_not_import_optuna():
    code = ("import sys; from metatune import plugins; plugins.registry(); "
            "print('optuna' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "False"


def test_seeded_and_tpe_after_the_startup_trials():
    a = tune("ball_beam", "optuna", seed=3, budget=BUDGET,
             meta_options={"n_startup_trials": 2})
    b = tune("ball_beam", "optuna", seed=3, budget=BUDGET,
             meta_options={"n_startup_trials": 2})
    assert [x.proposal for x in a.attempts] == [x.proposal for x in b.attempts]
    kinds = ["(TPE)" in x.proposal.reasoning for x in a.attempts]
    assert kinds[:2] == [False, False] and all(kinds[2:])
    c = tune("ball_beam", "optuna", seed=4, budget=BUDGET,
             meta_options={"n_startup_trials": 2})
    assert a.attempts[0].proposal.config != c.attempts[0].proposal.config


def test_bad_option_is_a_clear_error():
    with pytest.raises(ValueError, match="n_startup_trials"):
        tune("auv", "optuna", meta_options={"n_startup_trials": -1}, budget=BUDGET)


def test_resumes_exactly_from_a_cut_journal(tmp_path):
    full = tune("aircraft_pitch", "optuna", seed=1, budget=BUDGET, out=tmp_path / "full",
                meta_options={"n_startup_trials": 2})
    assert len(full.attempts) > 4, "the run should outlast the cut"
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / "run.json").write_text((tmp_path / "full" / "run.json").read_text())
    lines = (tmp_path / "full" / "attempts.jsonl").read_text().splitlines(keepends=True)
    (cut / "attempts.jsonl").write_text("".join(lines[:4]))  # killed after attempt 4
    resumed = resume(cut)
    assert [a.proposal.config for a in resumed.attempts] == \
        [a.proposal.config for a in full.attempts]
    assert [a.result.best for a in resumed.attempts] == [a.result.best for a in full.attempts]
    assert resumed.stop_reason == full.stop_reason
