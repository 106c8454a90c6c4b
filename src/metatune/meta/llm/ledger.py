"""The LLM cost ledger: tokens, dollars and wall time of every call, per attempt and per run.

litellm's own budget (`max_budget`) does not stop a run, so metatune keeps its own books:
each call's price comes from the user's per-token prices when given (explicit wins), else
from litellm's price of the response, else the call is "unpriced" (counted at $0, with one
warning per run) so that a local or unknown model never stops the run on a made-up cost.
The attempt's total goes into `Proposal.cost`, which the engine's budget and router read.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

from metatune.attempt import Cost

log = logging.getLogger("metatune")

PER_MILLION = 1e6


@dataclass(frozen=True)
class Price:
    """A call's dollars, and whether anybody actually knew the price."""

    usd: float
    unpriced: bool


class Ledger:
    """Accumulates `Cost` per attempt (reset by `begin`) and per run."""

    def __init__(self, model: str, *, input_price: float | None = None,
                 output_price: float | None = None):
        if (input_price is None) != (output_price is None):
            raise ValueError("give both input_price and output_price (dollars per 1M tokens), "
                             "or neither")
        for name, value in (("input_price", input_price), ("output_price", output_price)):
            if value is not None and not value >= 0:
                raise ValueError(f"{name} must be a non-negative number of dollars per 1M "
                                 f"tokens, got {value!r}")
        self.model = model
        self.input_price = input_price
        self.output_price = output_price
        self.run = Cost()
        self.attempt = Cost()
        self.max_call_usd = 0.0
        self._warned = False

    def price(self, input_tokens: int, output_tokens: int, litellm_usd: float | None) -> Price:
        """The dollars of one call: user prices, else litellm's, else unpriced."""
        if self.input_price is not None and self.output_price is not None:
            usd = (input_tokens * self.input_price + output_tokens * self.output_price)
            return Price(usd / PER_MILLION, False)
        if litellm_usd is not None and litellm_usd > 0:
            return Price(float(litellm_usd), False)
        if litellm_usd == 0 and input_tokens + output_tokens == 0:
            return Price(0.0, False)
        return Price(0.0, True)

    def begin(self) -> None:
        """Start a new attempt's account."""
        self.attempt = Cost()

    def charge(self, input_tokens: int, output_tokens: int, price: Price, seconds: float) -> None:
        """Book one answered call."""
        if price.unpriced and not self._warned:
            self._warned = True
            log.warning("LLM model %r has no known price: its calls count as $0 ('unpriced'); "
                        "give input_price and output_price (dollars per 1M tokens) to budget "
                        "them", self.model)
        self._add(Cost(calls=1, input_tokens=input_tokens, output_tokens=output_tokens,
                       usd=price.usd, unpriced=price.unpriced, seconds=seconds))
        self.max_call_usd = max(self.max_call_usd, price.usd)

    def wait(self, seconds: float) -> None:
        """Book wall time that bought no answer (a failed try, a backoff)."""
        self._add(Cost(seconds=seconds))

    def _add(self, cost: Cost) -> None:
        self.attempt = self.attempt + cost
        self.run = self.run + cost
