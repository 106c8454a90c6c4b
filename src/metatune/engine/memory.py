"""Memory(B): the last B attempts, what a meta-optimiser sees in detail (the paper's B)."""

from __future__ import annotations

from collections import deque

from metatune import config
from metatune.attempt import Attempt


class Memory:
    """A bounded buffer of the most recent attempts, oldest first.

    The full history is always available to a meta-optimiser; the memory is the part
    an LLM prompt spells out attempt by attempt, so its size is the prompt's length.
    """

    def __init__(self, size: int = config.MEMORY_SIZE) -> None:
        if isinstance(size, bool) or not isinstance(size, int) or size < 0:
            raise ValueError(f"memory size must be a whole number >= 0, got {size!r}")
        self.size = size
        self._attempts: deque[Attempt] = deque(maxlen=size)

    def add(self, attempt: Attempt) -> None:
        self._attempts.append(attempt)

    @property
    def attempts(self) -> tuple[Attempt, ...]:
        return tuple(self._attempts)

    def __len__(self) -> int:
        return len(self._attempts)
