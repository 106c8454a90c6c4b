"""The LLM client through litellm against the fake server: real HTTP, retries, re-queries,
error messages, the transcript and the ledger."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import urllib.request
from pathlib import Path

import pytest

from metatune.case import GAConfig
from metatune.meta.llm.client import (
    LLMClient,
    LLMError,
    ReplayMissError,
    Settings,
    classify,
    load_litellm,
)
from metatune.meta.llm.ledger import Ledger
from metatune.meta.llm.prompts import Prompt
from metatune.meta.llm.transcript import Recording, Transcript

GOOD = {**GAConfig.manual_init().model_dump(), "reasoning": "scripted"}
PROMPT = Prompt(system="You are a GA expert.", user="This is attempt 2 of 12.",
                user_masked="This is attempt 2 of 12.")
SECRET = "sk-test-0123456789abcdefSECRET"


def _client(url: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, **settings):  # type: ignore[no-untyped-def]
    monkeypatch.setenv("METATUNE_TEST_KEY", SECRET)
    waits: list[float] = []
    s = Settings(model="openai/anything", api_base=url, api_key_env="METATUNE_TEST_KEY",
                 timeout=settings.pop("timeout", 5.0), backoff=0.01, **settings)
    client = LLMClient(s, ledger=Ledger(s.model), transcript=Transcript(tmp_path / "llm.jsonl"),
                       sleep=waits.append)
    return client, waits


def _records(tmp_path: Path) -> list[dict]:
    return [json.loads(line) for line in (tmp_path / "llm.jsonl").read_text().splitlines()]


def test_a_rate_limit_is_retried_with_backoff_and_every_try_is_recorded(
        fake_llm, tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    fake = fake_llm([{"kind": "status", "status": 429}, {"kind": "status", "status": 429},
                     {"kind": "json", "answer": GOOD}])
    client, waits = _client(fake.url, tmp_path, monkeypatch)
    answer = client.propose(PROMPT, attempt=2)
    assert answer.config() == GAConfig.manual_init()
    assert waits == [0.01, 0.02]  # exponential backoff
    events = [(r["event"], r.get("try"), r.get("kind")) for r in _records(tmp_path)]
    assert events == [("request", 1, None), ("error", 1, "rate_limit"),
                      ("request", 2, None), ("error", 2, "rate_limit"),
                      ("request", 3, None), ("response", 3, None)]
    cost = client.ledger.attempt
    assert cost.calls == 1 and cost.input_tokens > 0 and cost.output_tokens > 0
    assert cost.unpriced and cost.usd == 0.0
    # the key went on the wire (as a header) but never into the transcript
    assert all("authorization" in h for h in fake.headers)
    assert SECRET not in (tmp_path / "llm.jsonl").read_text()


def test_invalid_answers_are_requeried_with_the_error_appended(
        fake_llm, tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    fake = fake_llm([{"kind": "text", "content": "{'weights': oops"},
                     {"kind": "json", "answer": {**GOOD, "population": 0}},
                     {"kind": "prose", "answer": GOOD}])
    client, _ = _client(fake.url, tmp_path, monkeypatch)
    assert client.propose(PROMPT, attempt=2).reasoning == "scripted"
    assert len(fake.requests) == 3
    last = fake.requests[2]["messages"]
    assert [m["role"] for m in last] == ["system", "user", "assistant", "user", "assistant",
                                         "user"]
    assert "no JSON object" in last[3]["content"] and "population" in last[5]["content"]
    invalid = [r for r in _records(tmp_path) if r["event"] == "invalid"]
    assert [r["call"] for r in invalid] == [1, 2]
    assert client.ledger.attempt.calls == 3  # every answer is paid for


def test_three_requeries_then_the_client_gives_up(fake_llm, tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    fake = fake_llm([{"kind": "text", "content": "no idea"}] * 4)
    client, _ = _client(fake.url, tmp_path, monkeypatch)
    with pytest.raises(LLMError, match="no valid configuration in 4 answers") as err:
        client.propose(PROMPT, attempt=2)
    assert err.value.kind == "invalid_answer" and len(fake.requests) == 4


@pytest.mark.parametrize(("step", "kind", "tries", "match"), [
    ({"kind": "status", "status": 500}, "server", 3, "failed"),
    ({"kind": "empty"}, "server", 3, "failed"),
    ({"kind": "status", "status": 401}, "auth", 1, "METATUNE_TEST_KEY"),
    ({"kind": "status", "status": 404}, "model", 1, "does not know model 'openai/anything'"),
    ({"kind": "status", "status": 400,
      "content": "This model's maximum context length is 4096 tokens"}, "context", 1, "buffer"),
])
def test_errors_are_classified_and_only_transient_ones_retried(
        fake_llm, tmp_path, monkeypatch, step, kind, tries, match) -> None:  # type: ignore[no-untyped-def]
    fake = fake_llm([step] * 3)
    client, _ = _client(fake.url, tmp_path, monkeypatch, max_retries=2)
    with pytest.raises(LLMError, match=match) as err:
        client.propose(PROMPT, attempt=2)
    assert err.value.kind == kind and len(fake.requests) == tries
    assert SECRET not in str(err.value)


def test_keys_the_client_never_sent_itself_are_scrubbed_too(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """litellm reads a provider's key variable by itself, and a key may sit in api_base:
    neither passes through `api_key`, and neither may reach a message (so the transcript)."""
    litellm = load_litellm()
    hidden = "plain-looking-provider-key-42"
    monkeypatch.setenv("DEEPSEEK_API_KEY", hidden)
    err = litellm.AuthenticationError(message=f"invalid key {hidden}", llm_provider="deepseek",
                                      model="deepseek-chat")
    message = str(classify(err, Settings(model="deepseek/deepseek-chat")))
    assert hidden not in message and "DEEPSEEK_API_KEY" in message
    query = "opaque0123456789"
    settings = Settings(model="openai/x", api_base=f"http://127.0.0.1:9/v1?k={query}")
    err = litellm.APIConnectionError(message=f"cannot POST /v1/chat?k={query}",
                                     llm_provider="openai", model="x")
    message = str(classify(err, settings))
    assert query not in message and "cannot reach the server at http://127.0.0.1:9/v1" in message


def test_a_hang_past_the_timeout_is_a_timeout(fake_llm, tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    fake = fake_llm([{"kind": "hang", "seconds": 3}])
    client, _ = _client(fake.url, tmp_path, monkeypatch, timeout=1.0, max_retries=0)
    with pytest.raises(LLMError, match="within 1 s") as err:
        client.propose(PROMPT, attempt=2)
    assert err.value.kind == "timeout" and err.value.retryable


def test_an_unreachable_server_says_so(tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    client, _ = _client("http://127.0.0.1:9/v1", tmp_path, monkeypatch, max_retries=1)
    where = re.escape("cannot reach the server at http://127.0.0.1:9/v1")
    with pytest.raises(LLMError, match=where) as e:
        client.propose(PROMPT, attempt=2)
    assert e.value.kind == "unreachable"


def test_replay_answers_without_a_server_and_refuses_unknown_requests(
        fake_llm, tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    fake = fake_llm([{"kind": "status", "status": 429}, {"kind": "fenced", "answer": GOOD}])
    live, _ = _client(fake.url, tmp_path / "live", monkeypatch)
    live.propose(PROMPT, attempt=2)
    fake.stop()
    s = Settings(model="whatever/model", timeout=1.0, backoff=5.0)
    replayed: list[float] = []
    client = LLMClient(s, ledger=Ledger(s.model), transcript=Transcript(tmp_path / "re.jsonl"),
                       replay=Recording.load(tmp_path / "live"), sleep=replayed.append)
    assert client.propose(PROMPT, attempt=2).reasoning == "scripted"
    assert replayed == []  # no backoff sleeps in replay
    assert client.ledger.attempt == live.ledger.attempt  # tokens, dollars, seconds as recorded
    other = Prompt(system="x", user="something else", user_masked="something else")
    with pytest.raises(ReplayMissError, match=r"not in .*llm\.jsonl"):
        client.propose(other, attempt=3)


def test_the_fake_server_runs_from_the_command_line(tmp_path) -> None:  # type: ignore[no-untyped-def]
    script = tmp_path / "steps.json"
    script.write_text(json.dumps([{"kind": "json", "answer": {"x": 1}}]))
    proc = subprocess.Popen([sys.executable, "-m", "metatune.testing.fake_llm", "--port", "0",
                             "--script", str(script)], stdout=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()  # type: ignore[union-attr]
        url = line.rsplit(" ", 1)[-1].strip()
        body = json.dumps({"model": "m", "messages": [{"role": "user", "content": "hi"}]})
        req = urllib.request.Request(f"{url}/chat/completions", data=body.encode(),
                                     headers={"Content-Type": "application/json"})
        with urllib.request.urlopen(req, timeout=5) as resp:
            reply = json.loads(resp.read())
        assert json.loads(reply["choices"][0]["message"]["content"]) == {"x": 1}
        assert reply["usage"]["prompt_tokens"] == 1
    finally:
        proc.terminate()
        proc.wait(timeout=5)
