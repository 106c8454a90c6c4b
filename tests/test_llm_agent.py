"""GA-Agent end to end: `tune` runs through litellm against the fake server, the
policy-backed fake, fallbacks, the ledger, replay with the server stopped, resume from the
run's own transcript, fail-fast without a key, and the CLI."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from metatune import cli
from metatune.case import GAConfig
from metatune.engine import Budget, resume, tune
from metatune.meta.llm import LLMConfigError, ReplayMissError
from metatune.meta.llm import client as llm_client
from metatune.store import JOURNAL_FILE, RESULT_FILE
from metatune.testing.fake_llm import RulesPolicy

SMALL = GAConfig.manual_init(generations=3).model_copy(update={"population": 6})
ANSWER = {**SMALL.model_dump(), "reasoning": "a small run"}
THREE = Budget(max_attempts=3)


def live(url: str, **options: Any) -> dict[str, Any]:
    return {"model": "openai/anything", "api_base": url, "timeout": 5, "backoff": 0.01,
            **options}


def without_durations(data: Any) -> Any:
    if isinstance(data, dict):
        return {k: without_durations(v) for k, v in data.items()
                if k not in ("seconds", "total_seconds", "run_dir")}
    if isinstance(data, list):
        return [without_durations(v) for v in data]
    return data


def transcript(run_dir: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in (run_dir / "llm.jsonl").read_text().splitlines()]


@pytest.fixture
def offline(monkeypatch):  # type: ignore[no-untyped-def]
    """Any attempt to reach litellm (and so the network) fails the test."""
    def refuse() -> Any:
        raise AssertionError("litellm was called")
    monkeypatch.setattr(llm_client, "load_litellm", refuse)


@pytest.fixture(scope="module")
def rules_policy() -> RulesPolicy:
    return RulesPolicy("auv", seed=0)


def test_policy_backed_run_reaches_success_like_rules(fake_llm, rules_policy, tmp_path) -> None:  # type: ignore[no-untyped-def]
    fake = fake_llm(policy=rules_policy)
    result = tune("auv", "llm", meta_options=live(fake.url, init="llm"), seed=0,
                  out=tmp_path / "run")
    rules = tune("auv", "rules", seed=0)
    assert result.best.score == 100.0 == rules.best.score
    assert [a.proposal.config for a in result.attempts] == [
        a.proposal.config for a in rules.attempts]
    assert all(a.proposal.source == "llm" for a in result.attempts)
    assert len(fake.requests) == len(result.attempts) == result.cost.calls


def test_replay_reproduces_a_run_with_the_server_stopped(fake_llm, tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    fake = fake_llm([{"kind": "status", "status": 429}, {"kind": "fenced", "answer": ANSWER},
                     {"kind": "text", "content": "hmm"}, {"kind": "json", "answer": ANSWER}])
    first = tune("auv", "llm", meta_options=live(fake.url, prompt_format="xml"), seed=3,
                 budget=THREE, out=tmp_path / "live")
    fake.stop()
    monkeypatch.setattr(llm_client, "load_litellm", lambda: pytest.fail("litellm was called"))
    again = tune("auv", "llm", meta_options={"replay": str(tmp_path / "live")}, seed=3,
                 budget=THREE, out=tmp_path / "replay")
    assert without_durations(again.model_dump(mode="json")["attempts"]) == without_durations(
        first.model_dump(mode="json")["attempts"])
    assert again.cost == first.cost  # the recorded ledger, seconds included
    assert all(r.get("replayed") for r in transcript(tmp_path / "replay")
               if r["event"] in ("request", "response", "error"))
    with pytest.raises(ReplayMissError, match="not in"):
        tune("auv", "llm", meta_options={"replay": str(tmp_path / "live")}, seed=3,
             budget=Budget(max_attempts=3, max_cost_usd=1.0))  # a different prompt
    with pytest.raises(ValueError, match="pass --seed 3"):
        tune("auv", "llm", meta_options={"replay": str(tmp_path / "live")}, seed=4)


def test_resume_answers_from_the_runs_own_transcript(fake_llm, tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    fake = fake_llm([{"kind": "json", "answer": ANSWER}] * 3)
    run = tmp_path / "run"
    full = tune("auv", "llm", meta_options=live(fake.url, init="llm"), seed=1, budget=THREE,
                out=run)
    fake.stop()
    monkeypatch.setattr(llm_client, "load_litellm", lambda: pytest.fail("litellm was called"))
    before = (run / "llm.jsonl").read_bytes()
    lines = (run / JOURNAL_FILE).read_text().splitlines(keepends=True)
    (run / JOURNAL_FILE).write_text(lines[0])
    (run / RESULT_FILE).unlink()
    resumed = resume(run)
    assert without_durations(resumed.model_dump(mode="json")) == without_durations(
        full.model_dump(mode="json"))
    assert all(a.proposal.source == "llm" for a in resumed.attempts)
    assert (run / "llm.jsonl").read_bytes() == before  # nothing asked, nothing re-recorded


def test_a_failing_llm_hands_the_attempt_to_rules_and_the_ledger_sums(fake_llm, tmp_path) -> None:  # type: ignore[no-untyped-def]
    fake = fake_llm([{"kind": "json", "answer": ANSWER}] + [{"kind": "status", "status": 500}] * 4)
    result = tune("auv", "llm", meta_options=live(fake.url, input_price=1.0, output_price=2.0),
                  seed=0, budget=Budget(max_attempts=3, max_cost_usd=None), out=tmp_path / "r")
    a1, a2, a3 = result.attempts
    assert (a1.proposal.source, a2.proposal.source) == ("manual", "llm")
    assert a3.proposal.source == "rules (fallback)"
    assert "LLM failed (server)" in a3.proposal.note and "after 4 tries" in a3.proposal.note
    assert a3.proposal.cost.calls == 0 and a3.proposal.cost.seconds > 0
    answered = [r for r in transcript(tmp_path / "r") if r["event"] == "response"]
    assert result.cost.calls == len(answered) == 1
    assert result.cost.input_tokens == sum(r["input_tokens"] for r in answered)
    assert result.cost.usd == pytest.approx(
        sum(r["input_tokens"] * 1.0 + r["output_tokens"] * 2.0 for r in answered) / 1e6)
    assert result.cost.usd == pytest.approx(sum(a.proposal.cost.usd for a in result.attempts))
    assert not result.cost.unpriced


def test_the_next_call_must_fit_the_cost_budget(fake_llm, tmp_path) -> None:  # type: ignore[no-untyped-def]
    fake = fake_llm([{"kind": "json", "answer": ANSWER}] * 3)
    # ~2,000 prompt tokens at $10/1M: about $0.02 a call against a $0.03 budget
    result = tune("auv", "llm", meta_options=live(fake.url, input_price=10.0, output_price=10.0),
                  seed=0, budget=Budget(max_attempts=3, max_cost_usd=0.03))
    assert [a.proposal.source for a in result.attempts] == ["manual", "llm", "rules (fallback)"]
    assert "would exceed the cost budget" in result.attempts[2].proposal.note
    assert len(fake.requests) == 1


def test_a_rejected_key_stops_asking_the_llm(fake_llm) -> None:  # type: ignore[no-untyped-def]
    fake = fake_llm([{"kind": "status", "status": 401}] * 3)
    result = tune("auv", "llm", meta_options=live(fake.url), seed=0, budget=THREE)
    assert [a.proposal.source for a in result.attempts][1:] == ["rules (fallback)"] * 2
    assert "rejected the API key" in result.attempts[1].proposal.note
    assert len(fake.requests) == 1


def test_without_key_or_server_the_run_fails_fast_or_runs_on_rules(monkeypatch, offline) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.delenv("DEEPSEEK_API_KEY", raising=False)
    with pytest.raises(LLMConfigError, match=r"set DEEPSEEK_API_KEY.*--api-base.*--fallback rules"):
        tune("auv", "llm", seed=0, budget=THREE)
    result = tune("auv", "llm", meta_options={"fallback": "rules"}, seed=0, budget=THREE)
    assert [a.proposal.source for a in result.attempts][1:] == ["rules (fallback)"] * (
        len(result.attempts) - 1)
    assert all("no LLM configured" in a.proposal.note for a in result.attempts[1:])


def test_best_of_2_tries_both_starts_and_continues_from_the_better(fake_llm) -> None:  # type: ignore[no-untyped-def]
    worse = {**ANSWER, "population": 4, "generations": 1,
             "bounds": {g: {"low": 0.0, "high": 0.01} for g in ("kp", "ki", "kd")}}
    fake = fake_llm([{"kind": "json", "answer": worse}, {"kind": "json", "answer": ANSWER}])
    result = tune("auv", "llm", meta_options=live(fake.url, init="best-of-2"), seed=0,
                  budget=THREE)
    a1, a2, _ = result.attempts
    assert (a1.proposal.source, a2.proposal.source) == ("manual", "llm")
    first, second = (r["messages"][1]["content"] for r in fake.requests)
    assert "Design the first GA configuration" in first and "This is attempt 2" in first
    better = min((a1, a2), key=lambda a: a.best.rank_key())
    current = second.split("## Current GA configuration")[1].split("##")[0]
    assert f"**Population:** {better.proposal.config.population}\n" in current


def test_cli_tunes_against_the_fake_and_replays_with_it_stopped(fake_llm, tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    fake = fake_llm([{"kind": "json", "answer": ANSWER}] * 2)
    common = ["--max-attempts", "3", "--json"]
    assert cli.main(["tune", "auv", "--meta", "llm", "--model", "openai/anything", "--api-base",
                     fake.url, "--context", "aware", "--prompt-format", "enumerated",
                     "--out", str(tmp_path / "live"), *common]) == 0
    recorded = json.loads(capsys.readouterr().out)
    fake.stop()
    assert cli.main(["tune", "auv", "--meta", "llm", "--replay", str(tmp_path / "live"),
                     "--out", str(tmp_path / "again"), *common]) == 0
    replayed = json.loads(capsys.readouterr().out)
    assert without_durations(replayed["attempts"]) == without_durations(recorded["attempts"])
    assert [a["proposal"]["source"] for a in replayed["attempts"]] == ["manual", "llm", "llm"]
