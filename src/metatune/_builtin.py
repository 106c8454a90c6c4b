"""metatune's own optimisers and executors, registered through its entry point."""

from __future__ import annotations
