"""GA-Agent's parts that need no LLM: answer parsing, the ledger, the transcript."""

from __future__ import annotations

import json
import logging

import pytest

from metatune.case import GAConfig
from metatune.meta.llm.answer import AnswerError, parse_answer
from metatune.meta.llm.ledger import Ledger, Price
from metatune.meta.llm.transcript import (
    Recording,
    Transcript,
    redact,
    request_key,
    safe_url,
    url_secrets,
)

GOOD = {**GAConfig.manual_init().model_dump(), "reasoning": "why {not}"}


def _text(obj: object) -> str:
    return json.dumps(obj, indent=2)


@pytest.mark.parametrize("wrap", [
    lambda j: j,
    lambda j: f"```json\n{j}\n```",
    lambda j: f"Here you go:\n```\n{j}\n```\nGood luck.",
    lambda j: f"I propose {j} because it explores more.",
    lambda j: f'Schema echo {{"a": 1}} then the answer: {j}',
])
def test_the_answer_is_found_bare_fenced_or_in_prose(wrap) -> None:  # type: ignore[no-untyped-def]
    answer = parse_answer(wrap(_text(GOOD)))
    assert answer.config() == GAConfig.manual_init()
    assert answer.reasoning == "why {not}"


@pytest.mark.parametrize(("text", "match"), [
    ("", "empty"),
    ("I would raise the weights.", "no JSON object"),
    ('{"weights": {"mse": 1', "no JSON object"),
    (_text({**GOOD, "population": 0}), "population"),
    (_text({**GOOD, "generations": 10**6}), "generations"),
    (_text({**GOOD, "weights": {"mse": 0, "settling": 0, "overshoot": 0, "effort": 0}}),
     "at least one weight"),
    (_text({**GOOD, "weights": {**GOOD["weights"], "mse": -1}}), "weights.mse"),
    (_text({**GOOD, "bounds": {**GOOD["bounds"], "kp": {"low": 5, "high": 1}}}), "below high"),
    ('{"weights": {"mse": NaN, "settling": 1, "overshoot": 1, "effort": 1}}', "weights.mse"),
    (_text({**GOOD, "notes": "x"}), "notes"),
])
def test_an_invalid_answer_names_what_is_wrong(text: str, match: str) -> None:
    with pytest.raises(AnswerError, match=match):
        parse_answer(text)


def test_ledger_sums_per_attempt_and_per_run() -> None:
    ledger = Ledger("openai/gpt-4.1-mini")
    ledger.begin()
    ledger.charge(1000, 200, ledger.price(1000, 200, 0.0007), 1.5)
    ledger.wait(0.25)
    first = ledger.attempt
    ledger.begin()
    ledger.charge(500, 100, ledger.price(500, 100, 0.0003), 0.5)
    assert (first.calls, first.input_tokens, first.output_tokens) == (1, 1000, 200)
    assert first.usd == pytest.approx(0.0007) and first.seconds == pytest.approx(1.75)
    assert ledger.attempt.usd == pytest.approx(0.0003)
    assert ledger.run.calls == 2 and ledger.run.input_tokens == 1500
    assert ledger.run.usd == pytest.approx(0.001) and ledger.max_call_usd == pytest.approx(0.0007)


def test_user_prices_win_over_litellm_and_are_per_million_tokens() -> None:
    ledger = Ledger("local/model", input_price=2.0, output_price=8.0)
    assert ledger.price(1_000_000, 500_000, 123.0) == Price(2.0 + 4.0, False)


def test_an_unpriced_model_costs_zero_with_one_warning(caplog) -> None:  # type: ignore[no-untyped-def]
    ledger = Ledger("openai/anything")
    with caplog.at_level(logging.WARNING, logger="metatune"):
        for _ in range(3):
            ledger.charge(10, 10, ledger.price(10, 10, None), 0.1)
    assert ledger.run.unpriced and ledger.run.usd == 0.0
    assert sum("no known price" in r.message for r in caplog.records) == 1


def test_prices_must_come_in_pairs_and_be_non_negative() -> None:
    with pytest.raises(ValueError, match="both"):
        Ledger("m", input_price=1.0)
    with pytest.raises(ValueError, match="non-negative"):
        Ledger("m", input_price=-1.0, output_price=1.0)


def test_secrets_are_scrubbed() -> None:
    key = "sk-proj-abcdefghijklmnop1234"
    assert key not in redact(f"Incorrect API key provided: {key}.")
    assert "hunter2" not in redact("token hunter2 rejected", ["hunter2"])
    assert safe_url("https://user:pw@api.example.com:8443/v1?key=abc") == (
        "https://api.example.com:8443/v1")


@pytest.mark.parametrize(("text", "secret"), [
    ("API key not valid: AIzaSyA-0123456789abcdefghijklmnopqrstu", "AIzaSyA-0123456789"),
    ("sent Authorization: Bearer eyJhbGciOi.JIUzI1NiJ9-x was refused", "eyJhbGciOi"),
    ("POST https://bob:s3cretpass@llm.example.com/v1 failed", "s3cretpass"),
    ("404 for url 'https://host/v1/chat?api-version=1&api_key=q7Secret'", "q7Secret"),
    ("404 for url https://host/v1?key=q7Secret&x=1", "q7Secret"),
])
def test_secret_shapes_are_scrubbed_unnamed(text: str, secret: str) -> None:
    scrubbed = redact(text)
    assert secret not in scrubbed and "[redacted]" in scrubbed


def test_url_secrets_are_the_password_and_long_query_values() -> None:
    assert url_secrets("https://bob:pw@h/v1?key=q7Secret01&api-version=1") == ["pw", "q7Secret01"]
    assert url_secrets("http://127.0.0.1:8000/v1") == [] == url_secrets(None)


def test_request_key_is_the_content_of_the_messages_and_params() -> None:
    messages = [{"role": "user", "content": "hi"}]
    reordered = [{"content": "hi", "role": "user"}]  # the same request, built another way
    assert request_key(messages, {"temperature": 0.0}) == request_key(
        reordered, {"temperature": 0.0})
    assert request_key(messages, {"temperature": 0.0}) != request_key(
        messages, {"temperature": 0.5})
    assert request_key(messages, {"temperature": 0.0}) != request_key(
        [{"role": "user", "content": "hi!"}], {"temperature": 0.0})


def test_recording_replays_each_keys_outcomes_in_order(tmp_path) -> None:  # type: ignore[no-untyped-def]
    t = Transcript(tmp_path / "llm.jsonl")
    t.write({"event": "request", "key": "k", "model": "deepseek/deepseek-chat"})
    t.write({"event": "error", "key": "k", "kind": "rate_limit", "retryable": True})
    t.write({"event": "response", "key": "k", "text": "second"})
    t.write({"event": "invalid", "attempt": 2, "call": 1, "error": "x"})
    with (tmp_path / "llm.jsonl").open("a") as f:
        f.write('{"event": "response", "key": "k", "te')  # a run killed mid-write
    rec = Recording.load(tmp_path)
    assert rec.model == "deepseek/deepseek-chat" and len(rec) == 2
    first, second = rec.take("k"), rec.take("k")
    assert first is not None and first.kind == "rate_limit"
    assert second is not None and second.text == "second"
    assert rec.take("k") is None and rec.take("other") is None


def test_a_missing_or_corrupt_recording_is_a_clear_error(tmp_path) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(FileNotFoundError, match="no LLM transcript"):
        Recording.load(tmp_path)
    (tmp_path / "llm.jsonl").write_text('garbage\n{"event": "invalid"}\n')
    with pytest.raises(ValueError, match="line 1"):
        Recording.load(tmp_path)


def test_the_inner_ga_reports_the_gain_ranges_of_its_top_tenth() -> None:
    import metatune
    from metatune.inner.ga import GeneticAlgorithm

    config = GAConfig.manual_init(generations=3).model_copy(update={"population": 30})
    result = GeneticAlgorithm().run(metatune.get_case("auv"), config, seed=5)
    assert result.top_ranges is not None
    for gain, (low, high) in result.top_ranges.items():
        stats = result.gain_stats[gain]
        assert stats.min <= low <= stats.best <= high <= stats.max  # the J-best is in the top
        assert low < high  # 3 of 30 candidates, not one point
