"""The inner optimiser interface: (case, GAConfig, seed, deadline) -> InnerResult."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable

from metatune.attempt import Generation, InnerResult
from metatune.case import Case, GAConfig
from metatune.sim import Backend

GenerationCallback = Callable[[Generation], None]


class InnerOptimizer(ABC):
    """Searches PID gains for one GA config.

    `run` is called once per attempt by the engine. It must be a pure function of its
    arguments (same seed, same result, bit for bit) apart from stopping at `deadline`
    (a `time.monotonic()` value), and must count every closed-loop simulation in NFE.
    """

    name: str = ""

    @abstractmethod
    def run(
        self,
        case: Case,
        config: GAConfig,
        *,
        seed: int,
        deadline: float | None = None,
        backend: Backend = "auto",
        on_generation: GenerationCallback | None = None,
    ) -> InnerResult:
        """Run to the generation budget, all targets met, or the deadline."""
