"""What the LLM must answer: a GA config plus its reasoning, found in free text and validated.

LLM output is data. It is parsed as JSON (bare, in a ```json fence, or embedded in prose),
validated by a pydantic model (`Answer`, a `GAConfig` with reasoning; the warm-up's
targets use the same path) and never executed. A validation failure becomes a message the
client appends to a re-query, naming each field that is wrong.
"""

from __future__ import annotations

import json
import re
from typing import Any, TypeVar

from pydantic import BaseModel, Field, ValidationError

from metatune import config
from metatune.case import GAIN_NAMES, METRIC_NAMES, GAConfig, format_validation_error

#: GAConfig's lower limits on the GA size (its upper ones are config.MAX_*).
POPULATION_MIN = 2
GENERATIONS_MIN = 1
_FENCE = re.compile(r"```(?:json|JSON)?\s*\n?(.*?)```", re.DOTALL)

M = TypeVar("M", bound=BaseModel)


class Answer(GAConfig):
    """A GA config and the reasoning behind it, the JSON object the LLM returns."""

    reasoning: str = Field("", max_length=20_000, description="why this configuration")

    def config(self) -> GAConfig:
        return GAConfig.model_validate(self.model_dump(exclude={"reasoning"}))


class AnswerError(ValueError):
    """The reply holds no valid answer; the message says what to fix (it goes back to the
    LLM in the re-query)."""


def _json_values(text: str) -> list[Any]:
    """JSON values found in `text`: fenced blocks first, then the whole text, then any {...}."""
    found: list[Any] = []
    for block in _FENCE.findall(text):
        try:
            found.append(json.loads(block))
        except json.JSONDecodeError:
            continue
    if found:
        return found
    try:
        return [json.loads(text)]
    except json.JSONDecodeError:
        pass
    decoder = json.JSONDecoder()
    i = text.find("{")
    while i != -1:
        try:
            value, end = decoder.raw_decode(text, i)
        except json.JSONDecodeError:
            i = text.find("{", i + 1)
            continue
        found.append(value)
        i = text.find("{", end)
    return found


def parse_reply(text: str, model: type[M], what: str,
                context: dict[str, Any] | None = None) -> M:
    """The `model` in an LLM reply, or AnswerError naming what is missing or invalid.

    `what` names the model in the error ("configuration"); `context` goes to pydantic's
    validators (the warm-up's horizon, say).
    """
    if not text.strip():
        raise AnswerError("the reply was empty; answer with the JSON object only")
    objects = [o for o in _json_values(text) if isinstance(o, dict)]
    if not objects:
        raise AnswerError("no JSON object found in the reply; answer with the JSON object only")
    # The last object is the answer when a model echoes the schema or thinks aloud first.
    errors = []
    for obj in reversed(objects):
        try:
            return model.model_validate(obj, context=context)
        except ValidationError as exc:
            errors.append(format_validation_error(exc))
    raise AnswerError(f"the JSON object is not a valid {what}: {errors[0]}")


def parse_answer(text: str) -> Answer:
    """The Answer (GA config and reasoning) in an LLM reply, or AnswerError."""
    return parse_reply(text, Answer, "configuration")


def schema_example() -> str:
    """The JSON shape the LLM must answer with, as shown in the system prompt."""
    weights = ", ".join(f'"{m}": <float >= 0>' for m in METRIC_NAMES)
    bounds = ",\n".join(f'    "{g}": {{"low": <float>, "high": <float above low>}}'
                        for g in GAIN_NAMES)
    return (
        "{\n"
        f'  "weights": {{{weights}}},\n'
        f'  "population": <integer {POPULATION_MIN}..{config.MAX_POPULATION}>,\n'
        f'  "generations": <integer {GENERATIONS_MIN}..{config.MAX_GENERATIONS}>,\n'
        f'  "bounds": {{\n{bounds}\n  }},\n'
        '  "reasoning": "<why you chose this configuration>"\n'
        "}"
    )
