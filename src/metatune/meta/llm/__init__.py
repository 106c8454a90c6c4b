"""GA-Agent: the LLM meta-optimiser (prompts, client, ledger, transcript and replay).

Nothing here imports litellm (seconds of import time) until it is needed: for a call,
or to ask which key variable a provider metatune does not list needs.
"""

from metatune.meta.llm.agent import LLMAgent
from metatune.meta.llm.answer import Answer, AnswerError, parse_answer
from metatune.meta.llm.client import LLMClient, LLMConfigError, LLMError, ReplayMissError, Settings
from metatune.meta.llm.ledger import Ledger
from metatune.meta.llm.prompts import FORMATS, Prompt, Situation, build_prompt
from metatune.meta.llm.transcript import Recording, Transcript, request_key

__all__ = [
    "FORMATS",
    "Answer",
    "AnswerError",
    "LLMAgent",
    "LLMClient",
    "LLMConfigError",
    "LLMError",
    "Ledger",
    "Prompt",
    "Recording",
    "ReplayMissError",
    "Settings",
    "Situation",
    "Transcript",
    "build_prompt",
    "parse_answer",
    "request_key",
]
