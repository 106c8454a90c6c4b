"""GA-Agent: the LLM meta-optimiser (`--meta llm`).

Each `ask` renders the prompt from the context (goal, memory, budget), asks the LLM for a
GA config through the client (retries, re-queries, ledger, transcript) and returns it as
the proposal. The run never dies because of the LLM: when the LLM fails, or its next call
would overrun the cost budget, that attempt takes the `rules` proposal instead, and the
proposal's source and note say why. `rules` is told every attempt, so it is ready.

Initialisation (attempt 1): `manual` is the paper's preset (no call); `llm` asks the LLM
from an empty memory; `best-of-2` runs both, the manual preset as attempt 1 and the
LLM's initial proposal as attempt 2, and continues from the better of the two (it is the
current configuration shown for attempt 3). Both are ordinary attempts to the engine,
so the hedge is just two asks.

On resume the engine replays the journal through `ask`: the agent then answers from its
own `llm.jsonl` (the calls it already made and paid for), never calling the API again.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any, Literal, get_args

from metatune import config
from metatune.attempt import Attempt, Cost, Proposal, best_attempt
from metatune.case import Case, GAConfig
from metatune.meta._base import Context, MetaOptimizer
from metatune.meta.llm.client import (
    LLMClient,
    LLMConfigError,
    LLMError,
    Settings,
)
from metatune.meta.llm.ledger import Ledger
from metatune.meta.llm.prompts import (
    CONTEXTS,
    FEEDBACKS,
    FORMATS,
    Feedback,
    PromptContext,
    PromptFormat,
    Situation,
    build_prompt,
    usd,
)
from metatune.meta.llm.transcript import FILENAME, Recording, Transcript

log = logging.getLogger("metatune")

Init = Literal["manual", "llm", "best-of-2"]
INITS: tuple[str, ...] = get_args(Init)
#: Options a replay takes from the recorded run unless given: they shape the prompts.
REPLAYED = ("prompt_format", "context", "init", "feedback", "buffer", "temperature",
            "max_retries", "max_requeries")
#: Errors that will not go away by themselves: the LLM is not asked again this run.
PERMANENT = ("auth", "model")


def _choice(name: str, value: Any, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(allowed)}; got {value!r}")


class LLMAgent(MetaOptimizer):
    """The LLM meta-optimiser (the paper's GA-Agent; GA-Agent+ with context='aware')."""

    name = "llm"

    def __init__(
        self,
        case: Case,
        *,
        seed: int = 0,
        run_dir: Path | None = None,
        model: str | None = None,
        api_base: str | None = None,
        api_key_env: str | None = None,
        prompt_format: PromptFormat | None = None,
        context: PromptContext | None = None,
        buffer: int | None = None,
        init: Init | None = None,
        temperature: float | None = None,
        timeout: float = config.LLM_TIMEOUT,
        feedback: Feedback | None = None,
        fallback: Literal["rules"] | None = None,
        replay: str | Path | None = None,
        input_price: float | None = None,
        output_price: float | None = None,
        max_retries: int | None = None,
        max_requeries: int | None = None,
        backoff: float = config.LLM_BACKOFF,
    ) -> None:
        """Options left at None take their defaults (markdown, blind, manual, temperature
        0, paper feedback, the engine's memory as buffer) or, with `replay`, the values the
        recorded run used, so that replaying a run needs nothing but its directory."""
        recorded = Recording.load(replay) if replay is not None else None
        past = recorded_run(replay, seed) if replay is not None else {}

        def pick(name: str, given: Any, default: Any) -> Any:
            return given if given is not None else past.get(name, default)

        self.prompt_format = pick("prompt_format", prompt_format, "markdown")
        self.context = pick("context", context, "blind")
        self.init = pick("init", init, "manual")
        self.feedback = pick("feedback", feedback, "paper")
        self.buffer = pick("buffer", buffer, None)
        _choice("prompt_format", self.prompt_format, FORMATS)
        _choice("context", self.context, CONTEXTS)
        _choice("init", self.init, INITS)
        _choice("feedback", self.feedback, FEEDBACKS)
        _choice("fallback", fallback, ("rules", None))  # type: ignore[arg-type]
        if self.buffer is not None and (isinstance(self.buffer, bool)
                                        or not isinstance(self.buffer, int) or self.buffer < 1):
            raise ValueError("buffer must be a whole number of attempts >= 1, got "
                             f"{self.buffer!r}")
        self.case = case
        self.settings = Settings(
            model=model or (recorded and recorded.model) or config.LLM_MODEL,
            api_base=api_base, api_key_env=api_key_env,
            temperature=float(pick("temperature", temperature, config.LLM_TEMPERATURE)),
            timeout=float(timeout), backoff=backoff,
            max_retries=pick("max_retries", max_retries, config.LLM_MAX_RETRIES),
            max_requeries=pick("max_requeries", max_requeries, config.LLM_MAX_REQUERIES),
        )
        self.ledger = Ledger(self.settings.model, input_price=input_price,
                             output_price=output_price)
        own = Path(run_dir) / FILENAME if run_dir is not None else None
        self.client = LLMClient(
            self.settings, ledger=self.ledger, transcript=Transcript(own),
            resume=Recording.load(own, missing_ok=True) if own is not None else None,
            replay=recorded,
        )
        from metatune.plugins import get_meta_optimizer

        self.rules: MetaOptimizer = get_meta_optimizer("rules")(case, seed=seed, run_dir=None)
        self.disabled: str | None = None
        problem = None if replay is not None else self.settings.problem()
        if problem is not None:
            if fallback != "rules":
                raise LLMConfigError(f"--meta llm: {problem}, or --replay RUN_DIR to re-run a "
                                     "recorded study; or add --fallback rules to run on the "
                                     "offline rules agent instead")
            self.disabled = f"no LLM configured ({problem})"
            log.warning("llm: %s: every attempt runs on the rules agent (--fallback rules)",
                        self.disabled)

    # -- ask / tell ---------------------------------------------------------------------

    def ask(self, context: Context) -> Proposal | None:
        k = context.attempt
        if k == 1 and self.init in ("manual", "best-of-2"):
            return self._manual()
        if self.disabled is not None:
            return self._fallback(context, self.disabled, Cost(), quiet=True)
        b = context.budget
        estimate = self.ledger.max_call_usd
        if b.max_usd is not None and estimate > 0 and b.usd_used + estimate > b.max_usd:
            return self._fallback(context, (
                f"the next LLM call (about {usd(estimate)}, the costliest so far) would "
                f"exceed the cost budget ({usd(b.usd_used)} of {usd(b.max_usd)} used)"), Cost())
        initial = k == 1 or (self.init == "best-of-2" and k == 2)
        prompt = build_prompt(self._situation(context, initial), self.prompt_format,
                              self.context, self.feedback)
        self.ledger.begin()
        try:
            answer = self.client.propose(prompt, attempt=k)
        except LLMError as exc:
            if exc.kind in PERMANENT:
                self.disabled = f"the LLM is not asked again this run: {exc}"
            return self._fallback(context, f"LLM failed ({exc.kind}): {exc}",
                                  self.ledger.attempt)
        return Proposal(config=answer.config(), reasoning=answer.reasoning,
                        cost=self.ledger.attempt, source="llm")

    def tell(self, attempt: Attempt) -> None:
        self.rules.tell(attempt)

    # -- helpers ------------------------------------------------------------------------

    def _manual(self) -> Proposal:
        start = GAConfig.manual_init()
        return Proposal(config=start, source="manual", reasoning=(
            f"Manual initialisation (the paper's preset): population {start.population}, "
            f"{start.generations} generations, equal weights, wide bounds."))

    def _situation(self, context: Context, initial: bool) -> Situation:
        memory = () if initial else (
            context.history[-self.buffer:] if self.buffer else context.memory)
        current = None
        if context.history:
            current = context.history[-1].proposal.config
            if self.init == "best-of-2" and context.attempt == 3:
                better = best_attempt(context.history[:2])
                current = better.proposal.config
        return Situation(case=context.case, attempt=context.attempt, budget=context.budget,
                         memory=tuple(memory), history=context.history, current=current)

    def _fallback(self, context: Context, why: str, cost: Cost, *,
                  quiet: bool = False) -> Proposal | None:
        """The rules agent's proposal, labelled as a fallback and carrying the LLM's cost."""
        proposal = self.rules.ask(context)
        if proposal is None:
            return None
        if not quiet:
            log.warning("llm: attempt %d runs on the rules agent: %s", context.attempt, why)
        return proposal.model_copy(update={"source": "rules (fallback)", "note": why,
                                           "cost": cost})


def recorded_run(replay: str | Path, seed: int) -> dict[str, Any]:
    """The meta options of the run being replayed (from its run.json, when there is one),
    after checking that this run uses the same seed."""
    path = Path(replay)
    run_json = (path if path.is_dir() else path.parent) / "run.json"
    if not run_json.exists():
        return {}
    try:
        run = json.loads(run_json.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ValueError(f"replay: {run_json} is not valid JSON ({exc})") from exc
    if run.get("seed") is not None and run["seed"] != seed:
        raise ValueError(f"replay: {path} was run with seed {run['seed']}, this run has seed "
                         f"{seed}; pass --seed {run['seed']} to replay it")
    options = run.get("meta_options") or {}
    return {k: v for k, v in options.items() if k in REPLAYED}
