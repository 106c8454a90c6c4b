"""The bench tables in the paper's layout, rendered with rich.

One table per metric, a row per case study plus the averages row, a column per method;
each cell reads `mean ± std (mean NFE)` (std `–` where undefined: one seed) with the
paper's number below it where the paper has one, and the best of each row in bold green
with a `*`. Labels and case names are user text with brackets (`rules[buffer=5]`), so
everything but the styling is escaped before rich reads it as markup.
"""

from __future__ import annotations

from rich import box
from rich.markup import escape
from rich.table import Table

from metatune.bench.summary import METRICS, Paper, Summary

#: Shown for a standard deviation that is undefined (one seed, or an average of one case).
NO_STD = "–"


def _pm(metric: str, mean: float, std: float | None) -> str:
    """`mean ± std` in the metric's precision."""
    if metric == "success":
        return f"{mean:.1f} ± {NO_STD if std is None else f'{std:.1f}'}"
    return f"{mean:.3g} ± {NO_STD if std is None else f'{std:.2g}'}"


def _ours(metric: str, mean: float, std: float | None, nfe: float) -> str:
    text = _pm(metric, mean, std)
    return f"{text} ({nfe:.0f})" if metric == "success" else text


def _paper(metric: str, p: Paper | None) -> str:
    if p is None:
        return ""
    nfe = f" ({p.nfe:.0f})" if metric == "success" and p.nfe is not None else ""
    return f"paper {_pm(metric, p.mean, p.std)}{nfe}"


def _mark(text: str, best: bool) -> str:
    """`text` as rich markup (escaped: labels carry brackets), bold green with `*` if best."""
    text = escape(text)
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
            table.add_column(escape(m.label), justify="right")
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
                             + (f"\n[dim]{escape(paper)}[/dim]" if paper else ""))
            table.add_row(escape(case), *cells)
        best = summary.best(metric, None)
        averages = []
        for m in summary.methods:
            avg = summary.average(metric, m)
            text = _mark(_ours(metric, *avg), m.label in best) if avg else "-"
            paper = _paper(metric, summary.paper_average(m)) if metric == "success" else ""
            averages.append(text + (f"\n[dim]{escape(paper)}[/dim]" if paper else ""))
        table.add_row("[bold]average[/bold]", *averages, end_section=True)
        out.append(table)
    return out


def _caption(summary: Summary) -> str:
    seeds = summary.seeds
    if len(seeds) > 1 and seeds == list(range(seeds[0], seeds[-1] + 1)):
        span = f"{seeds[0]}-{seeds[-1]}"
    else:
        span = ",".join(map(str, seeds))
    undefined = len(summary.cases) < 2 or any(c.n < 2 for c in summary.cells.values())
    no_std = f"; {NO_STD} = std undefined (one value)" if undefined else ""
    note = "" if summary.complete else "; incomplete: some cells have not finished"
    return escape(f"seeds {span}; * best of the row{no_std}; "
                  f"paper = the GA-Agent paper's table{note}")
