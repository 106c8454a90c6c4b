"""Test harnesses shipped with metatune (a fake LLM server), usable from any test suite."""
