"""The bench's results: one SQLite row per finished cell, in `bench.sqlite` of the bench dir.

SQLite because it is embedded (no server), atomic per commit (a bench killed mid-write
loses at most the cell being written, which is then resumed from its run journal) and
readable by every tool a user already has. Only the bench's main process writes it;
workers return their rows.
"""

from __future__ import annotations

import json
import sqlite3
from datetime import datetime, timezone
from pathlib import Path

from metatune.bench.cells import CellOutcome, CellSpec

DB_FILE = "bench.sqlite"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS cells (
    case_name   TEXT    NOT NULL,
    method      TEXT    NOT NULL,
    seed        INTEGER NOT NULL,
    success     REAL    NOT NULL,
    cost        REAL    NOT NULL,
    nfe         INTEGER NOT NULL,
    attempts    INTEGER NOT NULL,
    seconds     REAL    NOT NULL,
    usd         REAL    NOT NULL,
    kp          REAL    NOT NULL,
    ki          REAL    NOT NULL,
    kd          REAL    NOT NULL,
    stop_reason TEXT    NOT NULL,
    run_dir     TEXT    NOT NULL,
    spec        TEXT    NOT NULL,
    finished_at TEXT    NOT NULL,
    PRIMARY KEY (case_name, method, seed)
)
"""
_COLUMNS = ("case_name", "method", "seed", "success", "cost", "nfe", "attempts", "seconds",
            "usd", "kp", "ki", "kd", "stop_reason", "run_dir", "spec", "finished_at")


class BenchDatabase:
    """The cells table of one bench directory."""

    def __init__(self, bench_dir: Path):
        bench_dir.mkdir(parents=True, exist_ok=True)
        self.path = bench_dir / DB_FILE
        try:
            self.conn = sqlite3.connect(self.path)
            self.conn.execute(_SCHEMA)
            self.conn.commit()
        except sqlite3.DatabaseError as exc:
            raise ValueError(f"{self.path} is not a bench database ({exc}); "
                             f"bench into another --out") from exc

    def close(self) -> None:
        self.conn.close()

    def finished(self, spec: CellSpec) -> dict | None:
        """The row of `spec`'s cell if it finished with this very configuration."""
        row = self.conn.execute(
            f"SELECT {', '.join(_COLUMNS)} FROM cells "
            "WHERE case_name = ? AND method = ? AND seed = ?",
            (spec.case, spec.label, spec.seed),
        ).fetchone()
        if row is None:
            return None
        found = dict(zip(_COLUMNS, row, strict=True))
        if found["spec"] != spec.identity():
            raise ValueError(
                f"{self.path} holds cell ({spec.case}, {spec.label}, seed {spec.seed}) run "
                f"with another configuration (budget or options differ: "
                f"{_diff(found['spec'], spec.identity())}); bench into another --out"
            )
        return found

    def add(self, spec: CellSpec, out: CellOutcome) -> None:
        assert out.error is None and out.gains is not None
        values = (spec.case, spec.label, spec.seed, out.success, out.cost, out.nfe,
                  out.attempts, out.seconds, out.usd, *out.gains, out.stop_reason,
                  out.run_dir, spec.identity(), datetime.now(timezone.utc).isoformat())
        with self.conn:
            self.conn.execute(
                f"INSERT OR REPLACE INTO cells ({', '.join(_COLUMNS)}) "
                f"VALUES ({', '.join('?' * len(_COLUMNS))})", values)


def _diff(old: str, new: str) -> str:
    a, b = json.loads(old), json.loads(new)
    keys = sorted(k for k in a.keys() | b.keys() if a.get(k) != b.get(k))
    return ", ".join(f"{k}: {a.get(k)!r} then, {b.get(k)!r} now" for k in keys) or "?"
