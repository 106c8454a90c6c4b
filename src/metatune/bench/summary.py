"""The bench's numbers: per (case, method) mean +- std over seeds, beside the paper's.

Statistics follow the paper's tables: the sample standard deviation (ddof 1) over seeds
within a cell, and an averages row whose spread is the sample standard deviation of the
per-case means. A sample std of one value is undefined, so it is None (shown `–`, exported
empty / null) rather than a misleading 0. The best method per row is the highest mean
success score, ties broken by the lower mean NFE (the paper's highlighting rule); for L,
the lowest mean L, NFE not consulted. Methods still tied after that are all best.

The paper's numbers (`paper_results.json`, from the paper's tables) sit beside each cell
where the paper ran that method: regular -> Regular GA, cascade -> Cascade GA, llm ->
GA-Agent (GA-Agent+ with `context=aware`, LLM-initialised with `init=llm`).
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import asdict, dataclass
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from metatune import config
from metatune.bench.methods import MethodSpec

#: Metrics of the bench tables: (key, title).
METRICS: tuple[tuple[str, str], ...] = (
    ("success", "Success score (%): mean ± std over seeds (mean total NFE)"),
    ("cost", "Baseline cost L: mean ± std over seeds (lower is better)"),
)
#: The paper's L for the Regular GA is only given in its text, for two cases.
_PAPER_COST_KEYS = {"regular_ga": "regular_ga_text"}


@cache
def paper_results() -> dict[str, Any]:
    """The paper's published numbers (tables of the GA-Agent paper)."""
    text = resources.files("metatune.bench").joinpath("paper_results.json").read_text("utf-8")
    return json.loads(text)


@dataclass(frozen=True)
class Cell:
    """One (case, method) cell: statistics over its finished seeds."""

    n: int
    success_mean: float
    success_std: float | None
    nfe_mean: float
    cost_mean: float
    cost_std: float | None
    seconds_mean: float
    usd_mean: float


@dataclass(frozen=True)
class Paper:
    """The paper's number for a cell: mean, std (None for an average over one case) and
    (where given) mean NFE."""

    mean: float
    std: float | None
    nfe: float | None


def _std(values: np.ndarray) -> float | None:
    """The sample standard deviation; None for fewer than two values, where it is undefined."""
    return float(values.std(ddof=1)) if len(values) > 1 else None


class Summary:
    """The bench table: cases x methods, from the finished cells' rows."""

    def __init__(self, cases: list[str], methods: list[MethodSpec], seeds: list[int],
                 rows: list[dict[str, Any]]) -> None:
        self.cases = cases
        self.methods = methods
        self.seeds = seeds
        labels = [m.label for m in methods]
        self.rows = sorted(rows, key=lambda r: (cases.index(r["case_name"]),
                                                labels.index(r["method"]), r["seed"]))
        self.cells: dict[tuple[str, str], Cell] = {}
        for case in cases:
            for m in methods:
                if mine := self.rows_of(case, m.label):
                    self.cells[case, m.label] = self._cell(mine)

    def rows_of(self, case: str, label: str) -> list[dict[str, Any]]:
        """The finished seeds' rows of one (case, method) cell, in seed order."""
        return [r for r in self.rows if r["case_name"] == case and r["method"] == label]

    @staticmethod
    def _cell(rows: list[dict[str, Any]]) -> Cell:
        col = {k: np.array([r[k] for r in rows], dtype=float)
               for k in ("success", "cost", "nfe", "seconds", "usd")}
        return Cell(
            n=len(rows), success_mean=float(col["success"].mean()),
            success_std=_std(col["success"]), nfe_mean=float(col["nfe"].mean()),
            cost_mean=float(col["cost"].mean()), cost_std=_std(col["cost"]),
            seconds_mean=float(col["seconds"].mean()), usd_mean=float(col["usd"].mean()),
        )

    @property
    def complete(self) -> bool:
        """Whether every (case, method, seed) of the grid has its row."""
        return len(self.rows) == len(self.cases) * len(self.methods) * len(self.seeds)

    def paper(self, metric: str, case: str, method: MethodSpec) -> Paper | None:
        """The paper's number for this cell, None where the paper did not publish one."""
        key = method.paper_key()
        if key is None:
            return None
        data = paper_results()
        if metric == "success":
            table = data["success_score"].get(key, {})
        else:
            table = data["baseline_cost"].get(_PAPER_COST_KEYS.get(key, key), {})
        value = table.get(case)
        if value is None:
            return None
        return Paper(mean=value[0], std=value[1], nfe=value[2] if len(value) > 2 else None)

    def average(self, metric: str,
                method: MethodSpec) -> tuple[float, float | None, float] | None:
        """Mean over cases of the per-case means, their sample std, the mean NFE; None
        unless every case of the method has a cell."""
        cells = [self.cells.get((c, method.label)) for c in self.cases]
        if not cells or any(c is None for c in cells):
            return None
        means = np.array([getattr(c, f"{metric}_mean") for c in cells])
        nfe = float(np.mean([c.nfe_mean for c in cells]))
        return float(means.mean()), _std(means), nfe

    def paper_average(self, method: MethodSpec) -> Paper | None:
        """The paper's averages row (success only; computed over the same cases)."""
        papers = [self.paper("success", c, method) for c in self.cases]
        if not papers or any(p is None for p in papers):
            return None
        key = method.paper_key()
        stored = paper_results()["success_score"][key].get("average")
        if stored is not None and set(self.cases) == set(config.PAPER_CASES):
            return Paper(*stored)
        means = np.array([p.mean for p in papers])  # type: ignore[union-attr]
        return Paper(float(means.mean()), _std(means),
                     float(np.mean([p.nfe for p in papers])))  # type: ignore[union-attr,misc]

    def best(self, metric: str, case: str | None) -> set[str]:
        """Labels of the best method of a row (case None: the averages row)."""
        scored: dict[str, tuple[float, float]] = {}
        for m in self.methods:
            if case is None:
                avg = self.average(metric, m)
                if avg is not None:
                    scored[m.label] = (avg[0], avg[2])
            elif (cell := self.cells.get((case, m.label))) is not None:
                scored[m.label] = (getattr(cell, f"{metric}_mean"), cell.nfe_mean)
        if not scored:
            return set()
        if metric == "success":
            key = {k: (-v[0], v[1]) for k, v in scored.items()}
        else:
            key = {k: (v[0],) for k, v in scored.items()}
        top = min(key.values())
        return {k for k, v in key.items() if v == top}

    # -- exports ---------------------------------------------------------------------

    def records(self) -> list[dict[str, Any]]:
        """One flat record per (case, method): our statistics and the paper's."""
        out = []
        for case in self.cases:
            for m in self.methods:
                cell = self.cells.get((case, m.label))
                rec: dict[str, Any] = {"case": case, "method": m.label}
                rec.update(asdict(cell) if cell else {"n": 0})
                for metric in ("success", "cost"):
                    p = self.paper(metric, case, m)
                    rec[f"paper_{metric}_mean"] = p.mean if p else None
                    rec[f"paper_{metric}_std"] = p.std if p else None
                    rec[f"paper_{metric}_nfe"] = p.nfe if p else None
                out.append(rec)
        return out

    def to_csv(self, path: Path) -> None:
        records = self.records()
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "w", newline="", encoding="utf-8") as f:
            writer = csv.DictWriter(f, fieldnames=list(_fieldnames(records)))
            writer.writeheader()
            for rec in records:
                writer.writerow({k: ("" if v is None else v) for k, v in rec.items()})

    def to_json(self, path: Path) -> None:
        data = {
            "cases": self.cases,
            "methods": [m.model_dump() for m in self.methods],
            "seeds": self.seeds,
            "summary": [_finite(r) for r in self.records()],
            "cells": [_finite({k: v for k, v in r.items() if k != "spec"}) for r in self.rows],
        }
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")


def _fieldnames(records: list[dict[str, Any]]) -> dict[str, None]:
    names: dict[str, None] = {}
    for rec in records:
        names.update(dict.fromkeys(rec))
    return names


def _finite(rec: dict[str, Any]) -> dict[str, Any]:
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in rec.items()}
