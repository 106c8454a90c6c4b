"""What the light commands show: the case studies, the plugin registry, and one gain
vector scored against its case study's targets (`metatune cases`, `plugins`, `simulate`).

Each view is built here from library objects and returned as a rich renderable or a
JSON-ready dict, so the CLI only chooses between them and prints. `console` and `table`
are metatune's house style for any table on the terminal; numbers are formatted by
`metatune.inspection.number`, as in the run tables.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from typing import Any

import numpy as np
from rich import box
from rich.console import Console, Group, RenderableType
from rich.table import Table

from metatune import config
from metatune.case import METRIC_NAMES, Case, Gains, Metrics
from metatune.inspection import number
from metatune.objective import baseline_cost, success_score
from metatune.plugins import Registry

#: What `metatune plugins` lists: (registry attribute, singular, plural).
KINDS: tuple[tuple[str, str, str], ...] = (
    ("plants", "plant", "plants"),
    ("cases", "case study", "case studies"),
    ("inner_optimizers", "inner optimiser", "inner optimisers"),
    ("meta_optimizers", "meta-optimiser", "meta-optimisers"),
    ("executors", "executor", "executors"),
)

_METRIC_LABELS = {"mse": "MSE", "settling": "settling time (s)", "overshoot": "overshoot (%)",
                  "effort": "control effort", "rise_time": "rise time 10-90% (s)",
                  "steady_state_error": "steady-state error"}


def console(stderr: bool = False) -> Console:
    """A rich console; when piped (and COLUMNS is unset) tables get 120 columns, not 80."""
    stream = sys.stderr if stderr else sys.stdout
    width = 120 if not stream.isatty() and "COLUMNS" not in os.environ else None
    return Console(file=stream, highlight=False, width=width, soft_wrap=True)  # paths stay whole


def table(title: str, **options: Any) -> Table:
    """The house style of metatune's tables."""
    return Table(title=title, box=box.SIMPLE_HEAD, title_justify="left", **options)


# --------------------------------------------------------------------------- cases


def cases_json(reg: Registry) -> list[dict[str, Any]]:
    """Every registered case study, by name, with the plugin it came from."""
    return [{**case.model_dump(mode="json"), "source": str(src)}
            for _name, (case, src) in sorted(reg.cases.items())]


def cases_table(reg: Registry) -> Table:
    """The registered case studies: plant and channels, reference, time grid, targets."""
    rows = []
    for _name, (case, _src) in sorted(reg.cases.items()):
        plant = reg.plants[case.plant][0]
        t = case.targets
        rows.append((
            case.name,
            f"{case.plant}\n[dim]{plant.inputs[case.input]} -> {plant.states[case.output]}[/dim]",
            number(case.reference), number(case.dt), number(case.horizon),
            number(t.mse), number(t.settling), number(t.overshoot), number(t.effort),
        ))
    out = table("Case studies", caption="r reference, dt step and T horizon (s); targets: "
                "MSE, settling time t_s (s), overshoot M_p (%), control effort u (0..1)",
                caption_justify="left", pad_edge=False, collapse_padding=True)
    headers = ("name", "plant\n[dim]input -> output[/dim]", "r", "dt", "T", "MSE", "t_s",
               "M_p", "u")
    for i, header in enumerate(headers):
        if i == 1:
            out.add_column(header, overflow="fold")
        else:  # names and numbers are never cut
            width = max([len(header), *(len(r[i]) for r in rows)])
            out.add_column(header, justify="left" if i == 0 else "right", min_width=width,
                           no_wrap=True)
    for row in rows:
        out.add_row(*row)
    return out


# --------------------------------------------------------------------------- plugins


def plugins_json(reg: Registry) -> dict[str, Any]:
    """The loaded plugins and every registered name with its plugin, distribution, version."""
    return {
        "plugins": [
            {"plugin": s.plugin, "distribution": s.distribution, "version": s.version}
            for s in reg.sources.values()
        ],
        "registered": [
            {"kind": label, "name": name, "plugin": src.plugin,
             "distribution": src.distribution, "version": src.version}
            for kind, label, _plural in KINDS
            for name, (_obj, src) in sorted(getattr(reg, kind).items())
        ],
    }


def plugins_view(reg: Registry) -> Group:
    """Two tables: the loaded plugins with what each registers, then every registered name."""
    loaded = table("Plugins")
    for header in ("plugin", "distribution", "version"):
        loaded.add_column(header, no_wrap=True)
    loaded.add_column("registers")
    for name, src in sorted(reg.sources.items()):
        counts = [
            f"{n} {label if n == 1 else plural}"
            for kind, label, plural in KINDS
            if (n := sum(1 for _o, s in getattr(reg, kind).values() if s.plugin == name))
        ]
        loaded.add_row(name, src.distribution, src.version, ", ".join(counts) or "-")

    registered = table("Registered")
    for header in ("kind", "name", "plugin", "distribution"):
        registered.add_column(header, no_wrap=True)
    for kind, _label, plural in KINDS:
        entries = sorted(getattr(reg, kind).items())
        if not entries:
            registered.add_row(plural, "[dim](none)[/dim]", "", "", end_section=True)
        for i, (name, (_obj, src)) in enumerate(entries):
            registered.add_row(plural if i == 0 else "", name, src.plugin,
                               f"{src.distribution} {src.version}",
                               end_section=i == len(entries) - 1)
    return Group(loaded, registered)


# --------------------------------------------------------------------------- simulate


@dataclass(frozen=True)
class Scorecard:
    """One gain vector's metrics judged against its case study's targets."""

    case: Case
    gains: Gains
    backend: str
    metrics: Metrics
    passes: dict[str, bool]
    score: float
    cost: float

    @classmethod
    def of(cls, case: Case, gains: Gains, metrics: Metrics, backend: str) -> Scorecard:
        """Score `metrics` as the inner GA does: success score and baseline cost L."""
        targeted, targets = np.asarray([metrics.targeted()]), case.targets.as_tuple()
        return cls(case, gains, backend, metrics, metrics.passes(case.targets),
                   float(success_score(targeted, targets)[0]),
                   float(baseline_cost(targeted, targets)[0]))

    def to_json(self) -> dict[str, Any]:
        return {
            "case": self.case.name,
            "plant": self.case.plant,
            "gains": self.gains.model_dump(),
            "backend": self.backend,
            "diverged": self.metrics.diverged,
            "metrics": self.metrics.model_dump(exclude={"diverged"}),
            "targets": self.case.targets.model_dump(),
            "passes": self.passes,
            "success_score": self.score,
            "baseline_cost": self.cost,
        }

    def view(self) -> Group:
        """Each metric against its target, the divergence if any, the score and L."""
        g, m, targets = self.gains, self.metrics, self.case.targets
        out = table(f"{self.case.name}: Kp={number(g.kp)} Ki={number(g.ki)} "
                    f"Kd={number(g.kd)} ({self.backend})")
        out.add_column("metric")
        out.add_column("achieved", justify="right")
        out.add_column("target", justify="right")
        out.add_column("", justify="center")
        for name in METRIC_NAMES:
            out.add_row(_METRIC_LABELS[name], number(getattr(m, name)),
                        number(getattr(targets, name)),
                        "[green]pass[/green]" if self.passes[name] else "[red]fail[/red]")
        for name in ("rise_time", "steady_state_error"):
            out.add_row(_METRIC_LABELS[name], number(getattr(m, name)), "", "")
        parts: list[RenderableType] = [out]
        if m.diverged:
            parts.append("[red]The closed loop diverged[/red] (a state went NaN, Inf or beyond "
                         f"{config.STATE_LIMIT:g}); it gets the divergence penalty.")
        parts.append(f"success score [bold]{self.score:.0f}[/bold]/100   "
                     f"baseline cost L = [bold]{self.cost:.4g}[/bold]")
        return Group(*parts)
