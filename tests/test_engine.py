"""The tuning engine: memory, router stop reasons, seeds, observers and hooks, resume.

Attempts use tiny GA configs (a few generations of a small population) on the AUV, so
each one is a few milliseconds of numba; the test meta-optimisers are defined here.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pytest
from tiny_run import strip_durations

import metatune
from metatune import plugins
from metatune.attempt import Attempt, Cost, Generation, Proposal
from metatune.case import GAConfig
from metatune.engine import (
    Budget,
    Memory,
    Observer,
    ResumeError,
    Router,
    TuneResult,
    attempt_seed,
    resume,
    tune,
)
from metatune.meta import BudgetStatus, Context, MetaOptimizer
from metatune.meta.fixed import FixedOptimizer
from metatune.store import JOURNAL_FILE, RESULT_FILE, RunStore

SMALL = GAConfig.manual_init(generations=2).model_copy(update={"population": 6})
UNLIMITED = Budget(max_attempts=None, max_seconds=None, max_cost_usd=None)


@pytest.fixture(scope="module")
def auv():
    return metatune.get_case("auv")


@pytest.fixture(scope="module")
def unreachable(auv):
    """The AUV with targets no controller meets, so runs never stop on targets_met."""
    return auv.with_changes(targets={"mse": 1e-9, "settling": 1e-9, "overshoot": 1e-9,
                                     "effort": 1e-9})


class Recorder(MetaOptimizer):
    """Proposes SMALL (population growing by one per attempt) `n` times, keeping every
    context it was asked with and every attempt it was told."""

    name = "recorder"

    def __init__(self, n: int = 3, usd: float = 0.0, seed: int | None = None) -> None:
        self.n, self.usd, self.seed = n, usd, seed
        self.contexts: list[Context] = []
        self.told: list[Attempt] = []

    def ask(self, context: Context) -> Proposal | None:
        self.contexts.append(context)
        if context.attempt > self.n:
            return None
        config = SMALL.model_copy(update={"population": SMALL.population + context.attempt})
        return Proposal(config=config, reasoning=f"attempt {context.attempt}",
                        cost=Cost(usd=self.usd, calls=1 if self.usd else 0), seed=self.seed)

    def tell(self, attempt: Attempt) -> None:
        self.told.append(attempt)


# --------------------------------------------------------------------------- policies


def test_memory_keeps_the_last_b_attempts(auv):
    result = tune(auv, Recorder(4), budget=UNLIMITED)
    memory = Memory(2)
    for attempt in result.attempts:
        memory.add(attempt)
    assert [a.index for a in memory.attempts] == [3, 4]
    assert len(Memory(0)) == 0
    with pytest.raises(ValueError, match="memory size"):
        Memory(-1)


def test_meta_optimiser_sees_memory_history_and_budget(auv):
    meta = Recorder(4)
    tune(auv, meta, memory=2, budget=Budget(max_attempts=10))
    fourth = meta.contexts[3]
    assert fourth.attempt == 4
    assert [a.index for a in fourth.memory] == [2, 3]
    assert [a.index for a in fourth.history] == [1, 2, 3]
    assert fourth.budget.attempts_used == 3 and fourth.budget.max_attempts == 10
    assert fourth.budget.seconds_used == pytest.approx(sum(a.seconds for a in meta.told[:3]))
    assert [a.index for a in meta.told] == [1, 2, 3, 4]


def _status(**changes: Any) -> BudgetStatus:
    base = dict(attempts_used=1, max_attempts=5, seconds_used=1.0, max_seconds=10.0,
                usd_used=0.01, max_usd=0.05)
    return BudgetStatus(**{**base, **changes})


def test_router_puts_met_targets_first_then_the_budgets_in_order(auv):
    router = Router()
    done = tune(auv.with_changes(targets={"mse": 1e3, "settling": 1e3, "overshoot": 1e3,
                                          "effort": 1e3}), Recorder(1)).best
    assert done.score == 100
    assert router.stop_reason(_status(), None) is None
    assert router.stop_reason(_status(), None, meta_done=True) == "meta_done"
    assert router.stop_reason(_status(), done, meta_done=True) == "targets_met"
    assert router.stop_reason(_status(usd_used=0.05), None) == "cost_budget"
    assert router.stop_reason(_status(usd_used=0.05, seconds_used=10.0), None) == "time_budget"
    everything = _status(usd_used=0.05, seconds_used=10.0, attempts_used=5)
    assert router.stop_reason(everything, None, meta_done=True) == "max_attempts"
    assert router.stop_reason(everything, done) == "targets_met"  # success wins
    unlimited = _status(max_attempts=None, max_seconds=None, max_usd=None, attempts_used=99,
                        seconds_used=1e9, usd_used=1e9)
    assert router.stop_reason(unlimited, None) is None
    # a zero cost budget still allows free proposals
    assert router.stop_reason(_status(usd_used=0.0, max_usd=0.0), None) is None


# --------------------------------------------------------------------------- stop reasons


def test_stops_when_attempts_are_exhausted(auv):
    result = tune(auv, Recorder(5), budget=Budget(max_attempts=2))
    assert (result.stop_reason, len(result.attempts)) == ("max_attempts", 2)


def test_stops_when_the_time_budget_is_spent(auv):
    result = tune(auv, Recorder(5), budget=Budget(max_seconds=1e-6))
    assert (result.stop_reason, len(result.attempts)) == ("time_budget", 1)
    # the inner run got the run's remaining time as its deadline: it stopped after the
    # initial population
    assert result.attempts[0].result.stop_reason == "deadline"
    assert result.attempts[0].result.generations == 0


def test_stops_when_the_cost_budget_is_spent(auv):
    result = tune(auv, Recorder(5, usd=0.03), budget=Budget(max_cost_usd=0.05))
    assert (result.stop_reason, len(result.attempts)) == ("cost_budget", 2)
    assert result.cost.usd == pytest.approx(0.06) and result.cost.calls == 2


def test_stops_when_all_targets_are_met(auv):
    easy = auv.with_changes(targets={"mse": 1e3, "settling": 1e3, "overshoot": 1e3,
                                     "effort": 1e3})
    result = tune(easy, Recorder(5))
    assert (result.stop_reason, len(result.attempts)) == ("targets_met", 1)
    assert result.best.score == 100


def test_stops_when_the_meta_optimiser_has_nothing_more(auv):
    result = tune(auv, Recorder(3), budget=UNLIMITED)
    assert (result.stop_reason, len(result.attempts)) == ("meta_done", 3)


def test_a_meta_optimiser_that_proposes_nothing_is_an_error(auv):
    with pytest.raises(RuntimeError, match="proposed nothing"):
        tune(auv, Recorder(0))


# --------------------------------------------------------------------------- results, seeds


def test_result_is_the_best_ranked_attempt_and_totals_add_up(unreachable):
    result = tune(unreachable, Recorder(4), seed=5, budget=UNLIMITED)
    keys = [a.best.rank_key() for a in result.attempts]
    assert result.best_attempt == keys.index(min(keys)) + 1
    assert result.best == result.attempts[result.best_attempt - 1].best
    assert result.gains == result.best.gains
    assert result.total_nfe == sum(a.result.nfe for a in result.attempts)
    assert result.total_seconds == pytest.approx(sum(a.seconds for a in result.attempts))
    assert [a.seed for a in result.attempts] == [attempt_seed(5, k) for k in range(1, 5)]
    assert len(set(a.seed for a in result.attempts)) == 4
    assert result.run_dir is None


def test_a_proposal_may_set_the_inner_seed(auv):
    result = tune(auv, Recorder(2, seed=1234), budget=UNLIMITED)
    assert [a.seed for a in result.attempts] == [1234, 1234]


def test_same_seed_same_result_in_process(unreachable):
    runs = [tune(unreachable, "fixed", meta_options={"config": SMALL, "attempts": 3}, seed=7)
            for _ in range(2)]
    a, b = (strip_durations(r.model_dump(mode="json")) for r in runs)
    assert a == b
    other = tune(unreachable, "fixed", meta_options={"config": SMALL, "attempts": 3}, seed=8)
    assert strip_durations(other.model_dump(mode="json")) != a


def test_tune_accepts_a_case_name_and_top_level_import(tmp_path):
    result = metatune.tune("auv", "fixed", meta_options={"config": SMALL}, seed=1,
                           out=tmp_path / "run")
    assert result.case.name == "auv" and result.method == "fixed"
    assert result.run_dir == tmp_path / "run"
    assert (tmp_path / "run" / RESULT_FILE).is_file()


def test_bad_meta_options_are_a_clear_error_and_leave_no_run_directory(auv, tmp_path):
    with pytest.raises(ValueError, match="rejected its options"):
        tune(auv, "fixed", meta_options={"colour": "red"}, out=tmp_path / "run")
    assert not (tmp_path / "run").exists()
    with pytest.raises(plugins.UnknownNameError, match="unknown meta optimizer"):
        tune(auv, "no-such-meta")


class _FailsAt(Recorder):
    """Proposes like Recorder, then raises when asked for attempt `k`."""

    def __init__(self, k: int) -> None:
        super().__init__(n=5)
        self.k = k

    def ask(self, context: Context) -> Proposal | None:
        if context.attempt == self.k:
            raise RuntimeError("meta-optimiser bug")
        return super().ask(context)


def test_a_run_failing_before_its_first_attempt_leaves_no_directory(auv, tmp_path):
    with pytest.raises(RuntimeError, match="meta-optimiser bug"):
        tune(auv, _FailsAt(1), out=tmp_path / "run")
    assert not (tmp_path / "run").exists()  # so the same out works again
    tune(auv, Recorder(1), out=tmp_path / "run")


def test_a_run_failing_later_keeps_its_journal_to_resume(auv, tmp_path):
    with pytest.raises(RuntimeError, match="meta-optimiser bug"):
        tune(auv, _FailsAt(3), out=tmp_path / "run")
    assert len(RunStore.open(tmp_path / "run").attempts()) == 2


# --------------------------------------------------------------------------- fixed


def test_fixed_presets_and_attempts(auv):
    ctx = Context(case=auv, attempt=1, memory=(), history=(),
                  budget=_status(attempts_used=0), seed=0)
    regular = FixedOptimizer(auv, seed=0, run_dir=None).ask(ctx)
    assert regular.config == GAConfig.manual_init(generations=500)
    assert "Regular GA" in regular.reasoning and "pop 10 x gen 500" in regular.reasoning
    manual = FixedOptimizer(auv, seed=0, run_dir=None, preset="manual").ask(ctx)
    assert manual.config == GAConfig.manual_init()
    given = FixedOptimizer(auv, seed=0, run_dir=None, config=SMALL.model_dump(), attempts=2)
    assert given.ask(ctx).config == SMALL
    assert given.ask(dataclasses.replace(ctx, attempt=2)).config == SMALL
    assert given.ask(dataclasses.replace(ctx, attempt=3)) is None
    with pytest.raises(ValueError, match="not both"):
        FixedOptimizer(auv, seed=0, run_dir=None, preset="manual", config=SMALL)
    with pytest.raises(ValueError, match="preset"):
        FixedOptimizer(auv, seed=0, run_dir=None, preset="irregular")


# --------------------------------------------------------------------------- observers


class Events(Observer):
    def __init__(self) -> None:
        self.events: list[tuple[str, Any]] = []

    def attempt_started(self, index: int, proposal: Proposal) -> None:
        self.events.append(("started", index))

    def generation_done(self, index: int, generation: Generation) -> None:
        self.events.append(("generation", (index, generation.generation)))

    def attempt_finished(self, attempt: Attempt) -> None:
        self.events.append(("finished", attempt.index))

    def run_finished(self, result: TuneResult) -> None:
        self.events.append(("run", len(result.attempts)))


class HookPlugin:
    def __init__(self) -> None:
        self.calls: list[tuple[str, Any, Any]] = []

    @plugins.hookimpl
    def metatune_attempt_finished(self, run: Any, attempt: Any) -> None:
        self.calls.append(("attempt", run, attempt))

    @plugins.hookimpl
    def metatune_run_finished(self, run: Any, result: Any) -> None:
        self.calls.append(("run", run, result))


@pytest.fixture
def hook_plugin(clean_registry):
    plugin = HookPlugin()
    clean_registry(plugin, name="test-observer")
    return plugin


def test_observer_and_plugin_hooks_fire_in_order(auv, tmp_path, hook_plugin):
    events = Events()
    result = tune(auv, Recorder(2), budget=UNLIMITED, observer=events, out=tmp_path / "run")
    generations = [(k, g) for k in (1, 2) for g in range(SMALL.generations + 1)]
    assert events.events == [
        ("started", 1), *[("generation", x) for x in generations if x[0] == 1], ("finished", 1),
        ("started", 2), *[("generation", x) for x in generations if x[0] == 2], ("finished", 2),
        ("run", 2),
    ]
    kinds = [c[0] for c in hook_plugin.calls]
    assert kinds == ["attempt", "attempt", "run"]
    _, run, attempt = hook_plugin.calls[0]
    assert attempt == result.attempts[0]
    assert run.dir == tmp_path / "run" and run.config.method == "recorder"
    assert [a.index for a in run.attempts] == [1]
    assert hook_plugin.calls[2][2] == result


def test_a_failing_hook_names_the_plugins(auv, clean_registry):
    class Broken:
        @plugins.hookimpl
        def metatune_run_finished(self, run: Any, result: Any) -> None:
            raise OSError("disk full")

    clean_registry(Broken(), name="broken-logger")
    with pytest.raises(plugins.PluginError, match=r"disk full.*broken-logger"):
        tune(auv, Recorder(1))


# --------------------------------------------------------------------------- resume


def _cut_journal(run_dir: Path, keep: int) -> list[str]:
    """Make `run_dir` look killed after `keep` attempts; return the dropped lines."""
    journal = run_dir / JOURNAL_FILE
    lines = journal.read_text().splitlines(keepends=True)
    journal.write_text("".join(lines[:keep]))
    (run_dir / RESULT_FILE).unlink()
    return lines[keep:]


def test_resume_restores_memory_and_budget_and_ends_with_the_same_result(unreachable, tmp_path):
    original = Recorder(4)
    full = tune(unreachable, original, seed=2, memory=2, out=tmp_path / "run",
                budget=Budget(max_attempts=10))
    _cut_journal(tmp_path / "run", keep=2)

    again = Recorder(4)
    resumed = resume(tmp_path / "run", meta=again)
    assert strip_durations(resumed.model_dump(mode="json")) == strip_durations(
        full.model_dump(mode="json"))
    # replayed asks saw exactly what the original asks saw, seconds included
    for before, after in zip(original.contexts[:3], again.contexts[:3], strict=True):
        assert after.budget == before.budget
        assert after.memory == before.memory and after.history == before.history
    third = again.contexts[2].budget
    assert third.seconds_used == sum(a.seconds for a in full.attempts[:2])
    assert third.attempts_used == 2
    assert [a.index for a in again.told] == [1, 2, 3, 4]
    # the run's clock counts the journaled seconds plus the new attempts'
    assert resumed.total_seconds == sum(a.seconds for a in resumed.attempts)
    assert resumed.attempts[:2] == full.attempts[:2]


def test_resume_of_a_registered_meta_rebuilds_it_from_run_json(unreachable, tmp_path):
    options = {"config": SMALL, "attempts": 3}
    full = tune(unreachable, "fixed", meta_options=options, seed=4, out=tmp_path / "run")
    _cut_journal(tmp_path / "run", keep=1)
    resumed = resume(tmp_path / "run")
    assert strip_durations(resumed.model_dump(mode="json")) == strip_durations(
        full.model_dump(mode="json"))
    assert TuneResult.model_validate_json((tmp_path / "run" / RESULT_FILE).read_text()) == resumed


def test_resume_of_a_finished_run_just_reports_it(auv, tmp_path):
    full = tune(auv, Recorder(2), out=tmp_path / "run")

    class MustNotAsk(MetaOptimizer):
        def ask(self, context: Context) -> Proposal | None:
            raise AssertionError("a finished run asked its meta-optimiser")

    assert resume(tmp_path / "run", meta=MustNotAsk()) == full


def test_resume_stops_when_the_replay_differs_from_the_journal(auv, tmp_path):
    tune(auv, Recorder(3), out=tmp_path / "run")
    _cut_journal(tmp_path / "run", keep=2)

    class Different(Recorder):
        def ask(self, context: Context) -> Proposal | None:
            proposal = super().ask(context)
            if proposal and context.attempt == 2:
                config = proposal.config.model_copy(update={"generations": 3})
                return proposal.model_copy(update={"config": config})
            return proposal

    with pytest.raises(ResumeError, match=r"attempt 2 .*generations: journal 2, now 3"):
        resume(tmp_path / "run", meta=Different(3))
    with pytest.raises(ResumeError, match="seed"):
        resume(tmp_path / "run", meta=Recorder(3, seed=99))


def test_resume_after_the_last_attempt_only_writes_the_result(auv, tmp_path):
    full = tune(auv, Recorder(2), budget=Budget(max_attempts=2), out=tmp_path / "run")
    (tmp_path / "run" / RESULT_FILE).unlink()
    resumed = resume(tmp_path / "run", meta=Recorder(2))
    assert resumed == full


def test_remaining_fraction_is_the_scarcest_budget_left():
    status = _status(attempts_used=1, max_attempts=4, seconds_used=5.0, max_seconds=10.0,
                     usd_used=0.04, max_usd=0.05)
    assert status.remaining_fraction() == pytest.approx(0.2)  # dollars are scarcest
    assert _status(max_attempts=None, max_seconds=None, max_usd=None).remaining_fraction() == 1
    assert _status(attempts_used=9, max_attempts=5).remaining_fraction() == 0.0
