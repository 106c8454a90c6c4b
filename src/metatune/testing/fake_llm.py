"""A fake OpenAI-compatible chat server on 127.0.0.1, so the LLM agent is tested offline.

It speaks just enough of `POST /v1/chat/completions` for litellm's OpenAI provider
(`--model openai/anything --api-base http://127.0.0.1:PORT/v1`) and answers each request
with the next step of a script:

    {"kind": "json",   "answer": {...}}          the answer as bare JSON
    {"kind": "prose",  "answer": {...}}          the JSON inside a sentence
    {"kind": "fenced", "answer": {...}}          the JSON in a ```json fence
    {"kind": "text",   "content": "..."}         any text (malformed JSON, say)
    {"kind": "status", "status": 429}            an HTTP error (429, 500, 401, 404, ...)
    {"kind": "hang",   "seconds": 3}             sleep (bounded), then answer `answer` if given
    {"kind": "empty"}                            HTTP 200 with an empty body

Out-of-range values are just "json" steps with bad numbers. When the script runs out the
server answers HTTP 500 "script exhausted", which a test sees as a failing LLM.

Policy mode answers with a meta-optimiser's proposals instead: `RulesPolicy` runs the
`rules` meta-optimiser through the engine on the same case and seed when it starts, and
answers the request of attempt k (read from the prompt's "This is attempt k" line) with
rules' proposal k. Because attempt seeds derive from (run seed, k), an LLM run with the
same seed, budget and memory and `init="llm"` then retraces the rules run attempt for
attempt (with the manual init its attempt 1 differs from rules', and the answers are
rules' moves from a slightly different start): a deterministic stand-in for a competent
LLM that needs no parsing of the feedback.

Usage tokens are estimated as ceil(characters / 4) (no tokenizer in a test server).

    python -m metatune.testing.fake_llm --port 8000 --script steps.json
    python -m metatune.testing.fake_llm --port 8000 --policy rules --case auv --seed 0
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import re
import sys
import threading
import time
from collections.abc import Callable, Iterable, Mapping
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

#: Longest a "hang" step sleeps, so a stuck test cannot hold a thread for long.
MAX_HANG_SECONDS = 10.0

Policy = Callable[[Mapping[str, Any]], str]


class Step(BaseModel):
    """One scripted answer."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    kind: Literal["json", "prose", "fenced", "text", "status", "hang", "empty"]
    answer: dict[str, Any] | None = None
    content: str = ""
    status: int = Field(500, ge=400, le=599)
    seconds: float = Field(3.0, ge=0.0, le=MAX_HANG_SECONDS)

    def text(self) -> str:
        """The assistant message content this step answers with."""
        body = json.dumps(self.answer, indent=2)
        if self.kind == "prose":
            return f"Looking at the results, I propose this configuration: {body} — it should help."
        if self.kind == "fenced":
            return f"Here is the configuration.\n\n```json\n{body}\n```\n"
        if self.kind == "text":
            return self.content
        return body


def _tokens(text: str) -> int:
    return math.ceil(len(text) / 4)


def completion_body(content: str, request: Mapping[str, Any], n: int) -> dict[str, Any]:
    """An OpenAI chat.completion object answering `request` with `content`."""
    prompt = sum(_tokens(str(m.get("content", ""))) for m in request.get("messages", []))
    out = _tokens(content)
    return {
        "id": f"chatcmpl-fake-{n}",
        "object": "chat.completion",
        "created": 0,
        "model": request.get("model", "fake"),
        "choices": [{"index": 0, "finish_reason": "stop",
                     "message": {"role": "assistant", "content": content}}],
        "usage": {"prompt_tokens": prompt, "completion_tokens": out,
                  "total_tokens": prompt + out},
    }


class FakeLLM:
    """The server: start it, point litellm at `.url`, read `.requests` afterwards.

    `requests` holds each request body received and `headers` the header names (never
    their values) of each, so a test can check what reached the wire. Use as a context
    manager.
    """

    def __init__(self, script: Iterable[Step | Mapping[str, Any]] = (), *,
                 policy: Policy | None = None, port: int = 0):
        self.steps = [s if isinstance(s, Step) else Step.model_validate(s) for s in script]
        self.policy = policy
        self.requests: list[dict[str, Any]] = []
        self.headers: list[list[str]] = []
        self._lock = threading.Lock()
        self._counter = itertools.count()
        self._server = ThreadingHTTPServer(("127.0.0.1", port), self._handler())
        self._server.daemon_threads = True
        self._server.block_on_close = False
        self._thread: threading.Thread | None = None

    @property
    def port(self) -> int:
        return int(self._server.server_address[1])

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}/v1"

    def start(self) -> FakeLLM:
        self._thread = threading.Thread(target=self._server.serve_forever, daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._server.shutdown()
        self._server.server_close()

    def __enter__(self) -> FakeLLM:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _next(self, request: dict[str, Any], headers: list[str]) -> tuple[int, Step | str]:
        with self._lock:
            n = next(self._counter)
            self.requests.append(request)
            self.headers.append(headers)
            if self.policy is not None:
                return n, self.policy(request)
            if n < len(self.steps):
                return n, self.steps[n]
            return n, Step(kind="status", status=500, content="fake_llm: script exhausted")

    def _handler(self) -> type[BaseHTTPRequestHandler]:
        fake = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def log_message(self, format: str, *args: Any) -> None:  # quiet
                pass

            def do_POST(self) -> None:
                if not self.path.rstrip("/").endswith("/chat/completions"):
                    self._send(404, {"error": {"message": f"no route {self.path}"}})
                    return
                length = int(self.headers.get("Content-Length", 0))
                try:
                    request = json.loads(self.rfile.read(length) or b"{}")
                except json.JSONDecodeError:
                    self._send(400, {"error": {"message": "request body is not JSON"}})
                    return
                n, step = fake._next(request, sorted(k.lower() for k in self.headers))
                if isinstance(step, str):
                    self._send(200, completion_body(step, request, n))
                    return
                if step.kind == "hang":
                    time.sleep(step.seconds)
                    step = Step(kind="json", answer=step.answer) if step.answer else Step(
                        kind="status", status=504, content="fake_llm: hung")
                if step.kind == "status":
                    message = step.content or f"fake_llm: scripted HTTP {step.status}"
                    self._send(step.status, {"error": {"message": message, "type": "fake"}})
                elif step.kind == "empty":
                    self._send_raw(200, b"")
                else:
                    self._send(200, completion_body(step.text(), request, n))

            def _send(self, status: int, body: dict[str, Any]) -> None:
                self._send_raw(status, json.dumps(body).encode())

            def _send_raw(self, status: int, data: bytes) -> None:
                try:
                    self.send_response(status)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(len(data)))
                    self.end_headers()
                    self.wfile.write(data)
                except (BrokenPipeError, ConnectionResetError):  # the client gave up (timeout)
                    pass

        return Handler


_ATTEMPT = re.compile(r"This is attempt (\d+)")


def attempt_of(request: Mapping[str, Any]) -> int:
    """The attempt number an agent's request is for (from its first user message)."""
    for message in request.get("messages", []):
        if message.get("role") == "user":
            found = _ATTEMPT.search(str(message.get("content", "")))
            if found:
                return int(found.group(1))
    raise ValueError("fake_llm: no 'This is attempt N' line in the request's user message")


class RulesPolicy:
    """Answers attempt k with the `rules` meta-optimiser's proposal k on the same case and seed.

    The rules run is made once, up front, through `metatune.engine.tune` with the options
    given (budget, memory): the LLM run it stands in for must use the same ones.
    """

    def __init__(self, case: Any, *, seed: int = 0, **tune_options: Any):
        from metatune.engine import tune

        result = tune(case, "rules", seed=seed, **tune_options)
        self.proposals = [a.proposal for a in result.attempts]

    def __call__(self, request: Mapping[str, Any]) -> str:
        k = attempt_of(request)
        if not 1 <= k <= len(self.proposals):
            # Past the end of the rules run: repeat its last proposal.
            k = len(self.proposals)
        proposal = self.proposals[k - 1]
        answer = {**proposal.config.model_dump(mode="json"),
                  "reasoning": proposal.reasoning or "rules proposal"}
        return json.dumps(answer, indent=2)


def _parse(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="python -m metatune.testing.fake_llm",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--port", type=int, default=0, help="port to listen on (0: any free port)")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--script", type=Path, help="JSON file: a list of steps")
    src.add_argument("--policy", choices=["rules"], help="answer with rules' proposals")
    p.add_argument("--case", default="auv", help="case study of the policy run")
    p.add_argument("--seed", type=int, default=0, help="seed of the policy run")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = _parse(argv)
    if args.script:
        try:
            fake = FakeLLM(json.loads(args.script.read_text(encoding="utf-8")), port=args.port)
        except (OSError, ValueError) as exc:  # unreadable, not JSON, or not a list of steps
            print(f"fake_llm: --script {args.script}: {exc}", file=sys.stderr)
            return 2
    else:
        fake = FakeLLM(policy=RulesPolicy(args.case, seed=args.seed), port=args.port)
    with fake:
        print(f"fake_llm listening on {fake.url}", flush=True)
        try:
            while True:
                time.sleep(3600)
        except KeyboardInterrupt:
            pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
