"""Run directories: the resolved configuration, the append-only attempt journal, the result.

    run.json        the run's configuration, written once at the start
    attempts.jsonl  one Attempt per line, flushed and fsynced as each attempt finishes
    llm.jsonl       the LLM transcript (written by the LLM agent)
    result.json     the run's result, written atomically at the end

The journal is the run's memory across a crash: a process killed mid-write leaves at
most a partial last line, which loading drops with a warning (and `repair` cuts off, so
that the next append starts on a clean line). Damage anywhere else is an error naming
the file and line, because resuming past it would silently lose attempts.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from metatune.attempt import Attempt

__all__ = ["JOURNAL_FILE", "RESULT_FILE", "RUN_FILE", "TRANSCRIPT_FILE", "RunStore",
           "RunStoreError"]

RUN_FILE = "run.json"
JOURNAL_FILE = "attempts.jsonl"
TRANSCRIPT_FILE = "llm.jsonl"
RESULT_FILE = "result.json"

log = logging.getLogger("metatune.store")


class RunStoreError(ValueError):
    """A run directory that cannot be created or read as asked."""


def write_atomic(path: Path, text: str) -> None:
    """Write `text` to `path` so that readers see the old file or the new, never half."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


class RunStore:
    """One run directory."""

    def __init__(self, path: Path, config: dict[str, Any]) -> None:
        self.path = path
        self.config = config

    @property
    def journal(self) -> Path:
        """The attempt journal, attempts.jsonl."""
        return self.path / JOURNAL_FILE

    @classmethod
    def create(cls, path: str | Path, config: BaseModel) -> RunStore:
        """A new run directory holding `config` as run.json (the directory may exist,
        but must not already hold a run)."""
        path = Path(path)
        if path.exists() and not path.is_dir():
            raise RunStoreError(f"{path} exists and is not a directory; choose another --out")
        if (path / RUN_FILE).exists():
            raise RunStoreError(
                f"{path} already holds a run; continue it with 'metatune resume {path}' "
                f"or choose another output directory"
            )
        path.mkdir(parents=True, exist_ok=True)
        text = config.model_dump_json(indent=2)
        write_atomic(path / RUN_FILE, text + "\n")
        return cls(path, json.loads(text))

    @classmethod
    def open(cls, path: str | Path) -> RunStore:
        """An existing run directory."""
        path = Path(path)
        run_file = path / RUN_FILE
        if not run_file.is_file():
            raise RunStoreError(f"{path} is not a run directory: it has no {RUN_FILE}")
        try:
            config = json.loads(run_file.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise RunStoreError(f"{run_file} cannot be read: {exc}") from exc
        if not isinstance(config, dict):
            raise RunStoreError(f"{run_file} does not hold a JSON object")
        return cls(path, config)

    def unstarted(self) -> bool:
        """No attempt has been journaled (not even a torn one)."""
        return not self.journal.exists() or self.journal.stat().st_size == 0

    def discard(self) -> None:
        """Undo `create` for a run that failed before its first attempt was journaled."""
        for name in (RUN_FILE, JOURNAL_FILE):
            (self.path / name).unlink(missing_ok=True)
        with contextlib.suppress(OSError):  # not empty: it held other files, leave them
            self.path.rmdir()

    def append(self, attempt: Attempt) -> None:
        """Journal a finished attempt; it is on disk when this returns."""
        self._append((attempt.model_dump_json() + "\n").encode("utf-8"))

    def _append(self, data: bytes) -> None:
        with open(self.journal, "ab") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())

    def attempts(self, *, repair: bool = False) -> list[Attempt]:
        """The journaled attempts, in order.

        A corrupt or partial last line is dropped with a warning; with `repair` it is
        also cut from the file (and a missing final newline added) so that appending
        can continue. A bad line before the last raises `RunStoreError`.
        """
        if not self.journal.exists():
            return []
        data = self.journal.read_bytes()
        lines = data.split(b"\n")
        last = max((i for i, raw in enumerate(lines) if raw.strip()), default=-1)
        attempts: list[Attempt] = []
        offset = good_end = 0  # where line i ends; where the last good line ends
        dropped = False
        for i, raw in enumerate(lines):
            offset += len(raw) + 1
            if not raw.strip():
                continue
            try:
                attempt = Attempt.model_validate_json(raw)
            except ValidationError as exc:
                if i == last:
                    log.warning(
                        "%s, line %d: dropping an incomplete or corrupt last attempt record "
                        "(the run was probably killed while writing it)", self.journal, i + 1,
                    )
                    dropped = True
                    break
                raise RunStoreError(
                    f"{self.journal}, line {i + 1}: not a valid attempt record "
                    f"({_first_error(exc)}); the journal is damaged before its end, so the "
                    f"run cannot be read safely: restore or delete that line"
                ) from exc
            if attempt.index != len(attempts) + 1:
                raise RunStoreError(
                    f"{self.journal}, line {i + 1}: attempt {attempt.index} where attempt "
                    f"{len(attempts) + 1} was expected; the journal is out of order"
                )
            attempts.append(attempt)
            good_end = offset
        if repair:
            if dropped:  # good_end is just past a newline (or 0): the file ends cleanly
                os.truncate(self.journal, good_end)
            elif attempts and not data.endswith(b"\n"):
                self._append(b"\n")
        return attempts

    def write_result(self, result: BaseModel) -> None:
        """Write result.json; written last, it marks the run finished."""
        write_atomic(self.path / RESULT_FILE, result.model_dump_json(indent=2) + "\n")

    def read_result(self) -> dict[str, Any] | None:
        """The result of a finished run, or None while it is unfinished."""
        path = self.path / RESULT_FILE
        if not path.exists():
            return None
        try:
            return json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise RunStoreError(
                f"{path} cannot be read ({exc}); delete it and 'metatune resume "
                f"{self.path}' to rebuild it from the journal"
            ) from exc


def _first_error(exc: ValidationError) -> str:
    err = exc.errors()[0]
    loc = ".".join(str(p) for p in err["loc"])
    return f"{loc}: {err['msg']}" if loc else err["msg"]
