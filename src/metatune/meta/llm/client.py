"""The LLM client: one litellm chat call with bounded retries, and the answer it must give.

litellm is imported on first use (it costs seconds), with the environment set so that the
import stays offline (the local price map) and does not load a `.env` file. Every call
passes an explicit timeout and litellm's own retries are off: the retry loop is ours, so
each try is in the transcript and the backoff is testable. Rate limits, server errors,
timeouts and an unreachable server are retried with exponential backoff; the rest (a bad
key, an unknown model, a prompt too long) fail at once with a message saying what to fix.

An answer that does not validate (a GA config for the agent, targets for the warm-up) is
re-queried with the validation error appended, up to `max_requeries` times. Requests are
answered from recordings first (the run's own transcript on resume, then a `replay`
transcript, which must hold every request).
"""

from __future__ import annotations

import os
import re
import time
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType
from typing import Any, TypeVar

from metatune import config
from metatune.meta.llm.answer import Answer, AnswerError, parse_answer
from metatune.meta.llm.ledger import Ledger, Price
from metatune.meta.llm.prompts import Prompt
from metatune.meta.llm.transcript import (
    Outcome,
    Recording,
    Transcript,
    redact,
    request_key,
    safe_url,
    url_secrets,
)

T = TypeVar("T")

#: API key variables of common providers (litellm knows the rest).
PROVIDER_KEYS: dict[str, str | None] = {
    "openai": "OPENAI_API_KEY", "deepseek": "DEEPSEEK_API_KEY",
    "anthropic": "ANTHROPIC_API_KEY", "gemini": "GEMINI_API_KEY", "xai": "XAI_API_KEY",
    "groq": "GROQ_API_KEY", "mistral": "MISTRAL_API_KEY", "openrouter": "OPENROUTER_API_KEY",
    "together_ai": "TOGETHERAI_API_KEY",
    "ollama": None, "ollama_chat": None, "lm_studio": None, "hosted_vllm": None,
}
#: litellm's exception-name prefixes ("litellm.RateLimitError: RateLimitError: OpenAIException - ").
_PREFIXES = re.compile(r"^(?:(?:litellm\.)?\w*(?:Error|Exception|Timeout)(?::| -) *)+")
#: Placeholder key for a local server that wants none (the OpenAI SDK insists on one).
NO_KEY = "sk-none"


class LLMError(RuntimeError):
    """An LLM call that failed; `kind` classifies it, `retryable` says whether to try again."""

    def __init__(self, kind: str, message: str, *, retryable: bool = False):
        super().__init__(message)
        self.kind = kind
        self.retryable = retryable


class LLMConfigError(ValueError):
    """No usable LLM is configured (no key, no server); the message says what to set."""


class ReplayMissError(LookupError, ValueError):
    """A replayed run asked something its recording does not hold (never a live call)."""


def load_litellm() -> ModuleType:
    """litellm, imported offline and quietly."""
    os.environ["LITELLM_LOCAL_MODEL_COST_MAP"] = "True"  # no price-map download
    os.environ["LITELLM_MODE"] = "PRODUCTION"  # no .env loaded into the environment
    import litellm

    litellm.suppress_debug_info = True
    litellm.telemetry = False
    return litellm


@dataclass(frozen=True)
class Settings:
    """How to reach the model and how patient to be."""

    model: str = config.LLM_MODEL
    api_base: str | None = None
    api_key_env: str | None = None
    temperature: float = config.LLM_TEMPERATURE
    timeout: float = config.LLM_TIMEOUT
    max_retries: int = config.LLM_MAX_RETRIES
    backoff: float = config.LLM_BACKOFF
    backoff_max: float = config.LLM_BACKOFF_MAX
    max_requeries: int = config.LLM_MAX_REQUERIES

    def __post_init__(self) -> None:
        if not self.model or not isinstance(self.model, str):
            raise ValueError("model must be a litellm model string such as "
                             "'deepseek/deepseek-chat' or 'openai/gpt-4.1-mini'")
        if not self.timeout > 0:
            raise ValueError(f"timeout must be positive seconds, got {self.timeout!r}")
        if self.max_retries < 0 or self.max_requeries < 0:
            raise ValueError("max_retries and max_requeries must be >= 0")
        if not 0.0 <= self.temperature <= 2.0:
            raise ValueError(f"temperature must be in [0, 2], got {self.temperature!r}")

    @property
    def provider(self) -> str:
        return self.model.split("/", 1)[0] if "/" in self.model else "openai"

    @property
    def where(self) -> str:
        return f"the server at {safe_url(self.api_base)}" if self.api_base else (
            f"provider {self.provider!r}")

    def key_variable(self) -> str | None:
        """The environment variable holding the API key, if the provider needs one."""
        if self.api_key_env:
            return self.api_key_env
        if self.provider in PROVIDER_KEYS:
            return PROVIDER_KEYS[self.provider]
        missing = load_litellm().validate_environment(model=self.model)["missing_keys"]
        return missing[0] if missing else None

    def secrets(self) -> list[str]:
        """What must never be written: the key sent, the key litellm reads from the provider's
        variable by itself (so it never passes through `api_key`), and the credentials in
        `api_base`."""
        var = self.key_variable()
        found = [self.api_key(), os.environ.get(var) if var else None,
                 *url_secrets(self.api_base)]
        return [s for s in found if s and s != NO_KEY]

    def api_key(self) -> str | None:
        """The key to send: the named variable's, else litellm's default lookup (None), or a
        placeholder for a keyless local server."""
        if self.api_key_env:
            return os.environ.get(self.api_key_env)
        if self.api_base:
            var = self.key_variable()
            return os.environ.get(var) if var and os.environ.get(var) else NO_KEY
        return None

    def problem(self) -> str | None:
        """Why no call could succeed as configured (no key, no server), or None."""
        if self.api_key_env and not os.environ.get(self.api_key_env):
            return (f"the environment variable {self.api_key_env} (named by api_key_env) is "
                    "not set: export it with the API key")
        if self.api_base:
            return None
        var = self.key_variable()
        if var and not os.environ.get(var):
            return (f"no API key for model {self.model!r}: set {var} in the environment, or "
                    "pass --api-base URL for a local OpenAI-compatible server (Ollama, vLLM, "
                    "llama.cpp)")
        return None


@dataclass(frozen=True)
class Reply:
    """An answer's text and where it came from: None (live), "resume" or "replay"."""

    text: str
    source: str | None


def classify(exc: Exception, settings: Settings) -> LLMError:
    """A litellm exception as an LLMError with a message saying what to do."""
    litellm = load_litellm()
    s, where = settings, settings.where
    first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    detail = redact(_PREFIXES.sub("", first), settings.secrets())
    var = s.key_variable() or "the provider's API key variable"
    if isinstance(exc, litellm.Timeout):
        return LLMError("timeout", f"no answer from {where} within {s.timeout:g} s; raise the "
                        "timeout or check the server", retryable=True)
    if isinstance(exc, (litellm.AuthenticationError, litellm.PermissionDeniedError)):
        return LLMError("auth", f"{where} rejected the API key for model {s.model!r}: check "
                        f"{var} ({detail})")
    if isinstance(exc, litellm.NotFoundError):
        return LLMError("model", f"{where} does not know model {s.model!r}: check the model "
                        "name (a litellm model string such as deepseek/deepseek-chat, "
                        f"openai/gpt-4.1-mini or ollama/llama3.1) ({detail})")
    if isinstance(exc, litellm.ContextWindowExceededError):
        return LLMError("context", f"the prompt is too long for model {s.model!r}: use a "
                        "smaller buffer (fewer attempts in the prompt) or a model with a "
                        f"longer context ({detail})")
    if isinstance(exc, litellm.RateLimitError):
        return LLMError("rate_limit", f"{where} is rate limiting ({detail})", retryable=True)
    connection = isinstance(exc, litellm.APIConnectionError) or "Connection error" in detail
    if connection:
        return LLMError("unreachable", f"cannot reach {where}: is the server running and "
                        f"the address right? ({detail})", retryable=True)
    if isinstance(exc, (litellm.InternalServerError, litellm.ServiceUnavailableError,
                        litellm.BadGatewayError, litellm.APIError)):
        return LLMError("server", f"{where} failed ({detail})", retryable=True)
    if isinstance(exc, litellm.BadRequestError):
        if "LLM Provider NOT provided" in str(exc):
            return LLMError("model", f"litellm cannot tell the provider of model {s.model!r}: "
                            "prefix it with one, e.g. openai/NAME for an OpenAI-compatible "
                            "server")
        return LLMError("bad_request", f"{where} refused the request ({detail})")
    return LLMError("error", f"the LLM call failed: {type(exc).__name__}: {detail}")


class LLMClient:
    """Sends prompts, retries, validates, records and books every call."""

    def __init__(self, settings: Settings, *, ledger: Ledger, transcript: Transcript,
                 resume: Recording | None = None, replay: Recording | None = None,
                 sleep: Callable[[float], None] = time.sleep):
        self.settings = settings
        self.ledger = ledger
        self.transcript = transcript
        self.resume = resume
        self.replay = replay
        self.sleep = sleep

    @property
    def params(self) -> dict[str, Any]:
        """The decoding parameters that shape the answer (part of the replay key)."""
        return {"temperature": self.settings.temperature}

    def propose(self, prompt: Prompt, *, attempt: int) -> Answer:
        """A valid Answer (GA config and reasoning) to `prompt`; LLMError if none comes."""
        return self.query(prompt.messages(), prompt.key_messages(), parse_answer,
                          attempt=attempt, what="configuration")

    def query(self, messages: list[dict[str, str]], keyed: list[dict[str, str]],
              parse: Callable[[str], T], *, attempt: int, what: str) -> T:
        """`parse` of the first reply it accepts. A reply it refuses (AnswerError) is sent
        back with the error, up to `max_requeries` times; then LLMError naming `what` was
        asked for. `keyed` is `messages` as the replay key sees them (volatile values
        masked)."""
        problem = ""
        for call in range(1, self.settings.max_requeries + 2):
            reply = self.complete(messages, keyed, attempt=attempt, call=call)
            try:
                return parse(reply.text)
            except AnswerError as exc:
                problem = str(exc)
            if reply.source != "resume":
                self.transcript.write({"event": "invalid", "attempt": attempt, "call": call,
                                       "error": problem})
            again = (f"Your answer could not be used: {problem}. Answer again with one JSON "
                     "object in the required shape and nothing else.")
            turn = [{"role": "assistant", "content": reply.text},
                    {"role": "user", "content": again}]
            messages, keyed = messages + turn, keyed + turn
        raise LLMError("invalid_answer", f"no valid {what} in "
                       f"{self.settings.max_requeries + 1} answers; the last: {problem}")

    def complete(self, messages: list[dict[str, str]], keyed: list[dict[str, str]], *,
                 attempt: int, call: int) -> Reply:
        """One request, retried on transient errors; the reply text or LLMError."""
        s = self.settings
        key = request_key(keyed, self.params)
        for try_ in range(1, s.max_retries + 2):
            outcome, source = self._recorded(key, attempt, call)
            if source != "resume":
                self.transcript.write({
                    "event": "request", "attempt": attempt, "call": call, "try": try_,
                    "key": key, "model": s.model, "api_base": safe_url(s.api_base),
                    "params": {**self.params, "timeout": s.timeout}, "messages": messages,
                    "replayed": source == "replay",
                })
            if outcome is None:
                outcome = self._live(messages, key)
                if outcome.event == "error" and outcome.retryable and try_ <= s.max_retries:
                    pause = min(s.backoff_max, s.backoff * 2 ** (try_ - 1))
                    outcome = outcome.model_copy(update={"backoff": pause})
            if source != "resume":
                self.transcript.write({**outcome.model_dump(exclude_defaults=True),
                                       "attempt": attempt, "call": call, "try": try_,
                                       "replayed": source == "replay"})
            if outcome.event == "response":
                price = Price(outcome.usd, outcome.unpriced)
                self.ledger.charge(outcome.input_tokens, outcome.output_tokens, price,
                                   outcome.seconds)
                return Reply(outcome.text, source)
            self.ledger.wait(outcome.seconds + outcome.backoff)
            if not outcome.retryable or try_ > s.max_retries:
                suffix = f" (after {try_} tries)" if outcome.retryable else ""
                raise LLMError(outcome.kind, outcome.message + suffix,
                               retryable=outcome.retryable)
            if source is None:
                self.sleep(outcome.backoff)
        raise AssertionError("unreachable")  # the loop returns or raises

    def _recorded(self, key: str, attempt: int, call: int) -> tuple[Outcome | None, str | None]:
        """A recorded outcome for `key` and where it came from, or (None, None) to go live."""
        if self.resume is not None:
            found = self.resume.take(key)
            if found is not None:
                return found, "resume"
        if self.replay is not None:
            found = self.replay.take(key)
            if found is None:
                raise ReplayMissError(
                    f"replay: the request of attempt {attempt} (call {call}) is not in "
                    f"{self.replay.path}: this run asks something the recorded run did not "
                    "(a different case, seed, budget, memory or options: the recorded ones are "
                    "in its run.json). Replay with those, or drop --replay to call the LLM.")
            return found, "replay"
        return None, None

    def _live(self, messages: list[dict[str, str]], key: str) -> Outcome:
        """One real litellm call, as an Outcome (errors included)."""
        litellm = load_litellm()
        s = self.settings
        kwargs: dict[str, Any] = {"model": s.model, "messages": messages,
                                  "temperature": s.temperature, "timeout": s.timeout,
                                  "max_retries": 0, "drop_params": True}
        if s.api_base:
            kwargs["api_base"] = s.api_base
        api_key = s.api_key()
        if api_key:
            kwargs["api_key"] = api_key
        start = time.perf_counter()
        try:
            response = litellm.completion(**kwargs)
        except Exception as exc:  # every failure becomes data; none ends the run here
            err = classify(exc, s)
            return Outcome(event="error", key=key, kind=err.kind, retryable=err.retryable,
                           message=str(err), seconds=time.perf_counter() - start)
        seconds = time.perf_counter() - start
        text = response.choices[0].message.content or ""
        usage = getattr(response, "usage", None)
        tokens_in = int(getattr(usage, "prompt_tokens", 0) or 0)
        tokens_out = int(getattr(usage, "completion_tokens", 0) or 0)
        price = self.ledger.price(tokens_in, tokens_out, _litellm_cost(litellm, response))
        return Outcome(event="response", key=key, text=text, input_tokens=tokens_in,
                       output_tokens=tokens_out, usd=price.usd, unpriced=price.unpriced,
                       seconds=seconds)


def _litellm_cost(litellm: ModuleType, response: Any) -> float | None:
    """litellm's price of a response, None when it does not know the model."""
    hidden = getattr(response, "_hidden_params", None) or {}
    cost = hidden.get("response_cost")
    if cost is not None:
        return float(cost)
    try:
        return float(litellm.completion_cost(completion_response=response))
    except Exception:  # litellm raises for models missing from its price map
        return None

