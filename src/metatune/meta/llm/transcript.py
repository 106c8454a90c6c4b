"""The LLM transcript (`llm.jsonl`) and replay from it.

Every request and its outcome (an answer, an error, an invalid answer) is one JSON line,
appended and flushed as it happens. API keys and headers are never written: requests are
recorded as their messages and decoding parameters only (the server as `safe_url` shows
it), and error messages pass through `redact`, which scrubs the secrets the client knows
(the key it sent or litellm read, credentials in the server URL) and, for the ones it
does not, anything shaped like a provider key, a bearer token or a URL credential.

Replay answers a request from a recording by the request's key: a hash of its messages
with the wall-clock values masked (see prompts.py) and its decoding parameters, but not
the model, so a recorded study re-runs without the API, the network or even the model
name. Outcomes of one key are consumed in order, so retries and failures replay too.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections import deque
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, Literal
from urllib.parse import parse_qsl, urlsplit, urlunsplit

from pydantic import BaseModel, ConfigDict, ValidationError

FILENAME = "llm.jsonl"
REDACTED = "[redacted]"
#: Shapes of secrets, each with what is kept of it: provider keys (OpenAI, Anthropic and
#: DeepSeek sk-, Groq gsk_, xAI xai-, Google AIza), bearer tokens, the password of a URL's
#: user:password@ and the values of key-like query parameters (?key=..., &api-key=...).
_SECRET_SHAPES = (
    (re.compile(r"\b(?:sk-|pk-|gsk_|xai-|AIza)[A-Za-z0-9_\-]{16,}"), REDACTED),
    (re.compile(r"(?i)\b(bearer\s+)[^\s'\",;]+"), rf"\1{REDACTED}"),
    (re.compile(r"(://[^/\s:@]*:)[^/\s@]+@"), rf"\1{REDACTED}@"),
    (re.compile(r"(?i)([?&][\w.\-]*(?:key|token|secret|password|signature|sig)=)[^&#\s'\"]+"),
     rf"\1{REDACTED}"),
)


def request_key(messages: Sequence[Mapping[str, str]], params: Mapping[str, Any]) -> str:
    """The replay key of a request: its (masked) messages and decoding parameters."""
    blob = json.dumps({"messages": list(messages), "params": dict(params)}, sort_keys=True,
                      ensure_ascii=False, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()


def redact(text: str, secrets: Iterable[str | None] = ()) -> str:
    """`text` with the given secrets, and anything shaped like one, replaced.

    The shapes catch what the caller could not name (a key in a provider's own error text,
    a token echoed from a header), so a secret stays out of the transcript and the logs
    even when it never passed through metatune.
    """
    for secret in secrets:
        if secret:
            text = text.replace(secret, REDACTED)
    for shape, keep in _SECRET_SHAPES:
        text = shape.sub(keep, text)
    return text


def url_secrets(url: str | None) -> list[str]:
    """The credentials a URL may carry, for `redact`: its password and its query values
    (those of 8 characters or more: `?api-version=1` is not worth blanking everywhere)."""
    if not url:
        return []
    parts = urlsplit(url)
    values = [v for _, v in parse_qsl(parts.query) if len(v) >= 8]
    return [parts.password, *values] if parts.password else values


def safe_url(url: str | None) -> str | None:
    """A URL without credentials, query or fragment (what a transcript may show)."""
    if not url:
        return url
    parts = urlsplit(url)
    host = parts.hostname or ""
    netloc = f"{host}:{parts.port}" if parts.port else host
    return urlunsplit((parts.scheme, netloc, parts.path, "", ""))


class Outcome(BaseModel):
    """A recorded outcome of one try: an answer or an error."""

    model_config = ConfigDict(extra="ignore", frozen=True)

    event: Literal["response", "error"]
    key: str
    text: str = ""
    input_tokens: int = 0
    output_tokens: int = 0
    usd: float = 0.0
    unpriced: bool = False
    seconds: float = 0.0
    backoff: float = 0.0
    kind: str = ""
    retryable: bool = False
    message: str = ""


class Transcript:
    """Appends records to `path` (nothing is written when `path` is None)."""

    def __init__(self, path: Path | None):
        self.path = path
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)

    def write(self, record: Mapping[str, Any]) -> None:
        if self.path is None:
            return
        line = json.dumps(record, ensure_ascii=False, allow_nan=False, default=str)
        with self.path.open("a", encoding="utf-8") as f:
            f.write(line + "\n")
            f.flush()
            os.fsync(f.fileno())


def transcript_path(where: str | Path) -> Path:
    """The llm.jsonl of a run directory, or the file itself."""
    path = Path(where)
    return path / FILENAME if path.is_dir() else path


class Recording:
    """Outcomes of a transcript by request key, each key's consumed in recorded order."""

    def __init__(self, path: Path, outcomes: dict[str, deque[Outcome]],
                 model: str | None = None):
        self.path = path
        self.model = model
        self._outcomes = outcomes

    @classmethod
    def load(cls, where: str | Path, *, missing_ok: bool = False) -> Recording:
        """Read `where` (a run directory or an llm.jsonl). A truncated last line is skipped
        (a run killed mid-write); any other bad line is an error naming the line."""
        path = transcript_path(where)
        outcomes: dict[str, deque[Outcome]] = {}
        model = None
        if not path.exists():
            if missing_ok:
                return cls(path, outcomes)
            raise FileNotFoundError(f"no LLM transcript at {path}: replay needs the run "
                                    f"directory of a run made with --meta llm (it holds "
                                    f"{FILENAME})")
        lines = path.read_text(encoding="utf-8").splitlines()
        for n, line in enumerate(lines, 1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
                if record.get("event") == "request" and model is None:
                    model = record.get("model")
                if record.get("event") in ("response", "error"):
                    outcome = Outcome.model_validate(record)
                    outcomes.setdefault(outcome.key, deque()).append(outcome)
            except (json.JSONDecodeError, ValidationError) as exc:
                if n == len(lines):
                    break
                raise ValueError(f"{path}, line {n}: not a transcript record ({exc})") from exc
        return cls(path, outcomes, model)

    def take(self, key: str) -> Outcome | None:
        """The next recorded outcome of `key`, or None when there is none left."""
        queue = self._outcomes.get(key)
        return queue.popleft() if queue else None

    def __len__(self) -> int:
        return sum(len(q) for q in self._outcomes.values())
