"""Shared fixtures."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest


@pytest.fixture
def fake_llm() -> Iterator[Any]:
    """Start fake OpenAI-compatible servers on 127.0.0.1: `fake_llm(script)` or
    `fake_llm(policy=callable)` returns a running `FakeLLM`; all stop at teardown."""
    from metatune.testing.fake_llm import FakeLLM

    servers: list[FakeLLM] = []

    def start(script: Any = (), **kwargs: Any) -> FakeLLM:
        server = FakeLLM(script, **kwargs).start()
        servers.append(server)
        return server

    yield start
    for server in servers:
        server.stop()


@pytest.fixture
def clean_registry() -> Iterator[Any]:
    """A registry rebuilt from scratch for one test, and afterwards as it was.

    Yields `metatune.plugins.register`, to add test plugins that vanish after the test.
    """
    from metatune import plugins

    saved = list(plugins._EXTRA)
    plugins.reset()
    yield plugins.register
    plugins.reset()
    plugins._EXTRA.extend(saved)
