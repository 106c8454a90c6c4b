"""Differential evolution: the NFE ledger, the stop rule, scale-aware fitness, the CLI."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

import metatune.inner.de as de_module
from metatune.case import GAConfig
from metatune.cli import main
from metatune.inner.de import DifferentialEvolution
from metatune.plugins import get_case, get_inner_optimizer
from metatune.sim import evaluate


@pytest.fixture
def counted(monkeypatch):
    """Count every candidate DE sends to the simulator."""
    calls: list[int] = []

    def counting(case, gains, **kw):
        calls.append(len(gains))
        return evaluate(case, gains, **kw)

    monkeypatch.setattr(de_module, "evaluate", counting)
    return calls


def _config(pop: int, gen: int) -> GAConfig:
    return GAConfig.manual_init(gen).model_copy(update={"population": pop})


def test_nfe_counts_every_simulated_candidate(counted):
    case = get_case("dc_motor")  # equal weights over wide bounds: does not meet all targets
    result = DifferentialEvolution().run(case, _config(12, 15), seed=0)
    assert result.stop_reason == "generations"
    assert result.nfe == sum(counted) == 12 * 16  # initial population + 15 generations
    assert len(counted) == 16  # one batch per generation
    assert result.generations == 15 and len(result.curve) == 16
    assert [g.nfe for g in result.curve] == list(np.cumsum(counted))


def test_stops_as_soon_as_a_candidate_meets_all_targets(counted):
    case = get_case("ball_beam")
    result = DifferentialEvolution().run(case, _config(10, 500), seed=0)
    assert result.stop_reason == "targets_met"
    assert result.best.score == 100.0
    assert result.generations < 500
    # the batch that met the targets is the last one simulated
    assert len(counted) == result.generations + 1
    assert result.nfe == sum(counted)
    assert result.curve[-1].best_cost <= result.best.cost


def test_deadline_stops_after_the_initial_population(counted):
    result = DifferentialEvolution().run(get_case("dc_motor"), _config(10, 50), seed=0,
                                         deadline=time.monotonic())
    assert result.stop_reason == "deadline"
    assert counted == [10] and result.nfe == 10 and result.generations == 0


def test_same_seed_same_result():
    case = get_case("auv")

    def run(seed):
        r = DifferentialEvolution().run(case, _config(10, 8), seed=seed)
        return r.model_dump(exclude={"seconds"})

    assert run(3) == run(3)
    assert run(3) != run(4)


def test_fitness_is_scale_aware_and_statistics_come_from_the_population():
    case = get_case("aircraft_pitch")
    config = _config(10, 5)
    r = DifferentialEvolution().run(case, config, seed=1)
    best = r.best_fitness
    achieved = np.array(best.metrics.targeted())
    targets = np.array(case.targets.as_tuple())
    w = np.array(config.weights.as_tuple())
    assert best.fitness == pytest.approx(float(np.sum(w * (achieved / targets) ** 2)))
    for name, stats in r.gain_stats.items():
        bounds = getattr(config.bounds, name)
        assert bounds.low <= stats.min <= stats.best <= stats.max <= bounds.high


def test_registered_as_inner_optimizer_de():
    assert isinstance(get_inner_optimizer("de")(), DifferentialEvolution)


def test_cli_tune_with_fixed_and_inner_de(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["tune", "helicopter_yaw", "--meta", "fixed", "--inner", "de",
                 "--out", str(out), "--json"])
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    assert json.loads((out / "run.json").read_text())["inner"] == "de"
    assert result["best"]["score"] == 100.0
    assert result["total_nfe"] == result["attempts"][0]["result"]["nfe"]
