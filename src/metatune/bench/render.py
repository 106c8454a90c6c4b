"""The bench tables in the paper's layout, rendered with rich.

One table per metric, a row per case study plus the averages row, a column per method;
each cell reads `mean ± std (mean NFE)` with the paper's number below it where the paper
has one, and the best of each row in bold green with a `*`.
"""

from __future__ import annotations

from rich import box
from rich.table import Table

from metatune.bench.summary import METRICS, Paper, Summary


def _ours(metric: str, mean: float, std: float, nfe: float) -> str:
    if metric == "success":
        return f"{mean:.1f} ± {std:.1f} ({nfe:.0f})"
    return f"{mean:.3g} ± {std:.2g}"


def _paper(metric: str, p: Paper | None) -> str:
    if p is None:
        return ""
    if metric == "success":
        nfe = f" ({p.nfe:.0f})" if p.nfe is not None else ""
        return f"paper {p.mean:.1f} ± {p.std:.1f}{nfe}"
    return f"paper {p.mean:.3g} ± {p.std:.2g}"


def _mark(text: str, best: bool) -> str:
    return f"[bold green]{text} *[/bold green]" if best else text


def tables(summary: Summary) -> list[Table]:
    """The rich tables of a bench summary, one per metric."""
    out = []
    for metric, title in METRICS:
        table = Table(title=title, box=box.SIMPLE_HEAD, title_justify="left",
                      caption=_caption(summary), caption_justify="left",
                      min_width=len(title) + 2)
        table.add_column("case", no_wrap=True)
        for m in summary.methods:
            table.add_column(m.label, justify="right")
        for case in summary.cases:
            best = summary.best(metric, case)
            cells = []
            for m in summary.methods:
                cell = summary.cells.get((case, m.label))
                if cell is None:
                    cells.append("-")
                    continue
                text = _ours(metric, getattr(cell, f"{metric}_mean"),
                             getattr(cell, f"{metric}_std"), cell.nfe_mean)
                if cell.n < len(summary.seeds):
                    text += f" [{cell.n}/{len(summary.seeds)} seeds]"
                paper = _paper(metric, summary.paper(metric, case, m))
                cells.append(_mark(text, m.label in best)
                             + (f"\n[dim]{paper}[/dim]" if paper else ""))
            table.add_row(case, *cells)
        best = summary.best(metric, None)
        averages = []
        for m in summary.methods:
            avg = summary.average(metric, m)
            text = _mark(_ours(metric, *avg), m.label in best) if avg else "-"
            paper = _paper(metric, summary.paper_average(m)) if metric == "success" else ""
            averages.append(text + (f"\n[dim]{paper}[/dim]" if paper else ""))
        table.add_row("[bold]average[/bold]", *averages, end_section=True)
        out.append(table)
    return out


def _caption(summary: Summary) -> str:
    seeds = summary.seeds
    if len(seeds) > 1 and seeds == list(range(seeds[0], seeds[-1] + 1)):
        span = f"{seeds[0]}-{seeds[-1]}"
    else:
        span = ",".join(map(str, seeds))
    note = "" if summary.complete else "; incomplete: some cells have not finished"
    return f"seeds {span}; * best of the row; paper = the GA-Agent paper's table{note}"
