"""Figures of runs and responses (matplotlib, headless).

Users of this field look at step responses and convergence plots before they trust
numbers. `plot_run` writes, for one run directory:

    response.png           the best gains' closed-loop response, with the targets drawn
    attempts_response.png  each attempt's best response, overlaid
    overview.png           per attempt: GA size, weights, budget left, score, search ranges
    cost.png               baseline cost L over cumulative NFE, attempt boundaries marked
    gains.png              each attempt's best gains over cumulative NFE, bounds shaded

Figures are built on `matplotlib.figure.Figure` directly (the Agg canvas), never through
pyplot, so they work without a display and leave a notebook's backend alone; matplotlib
is imported only when a figure is made.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from metatune import config, plugins
from metatune.attempt import Attempt
from metatune.case import GAIN_NAMES, Case, Gains, Metrics
from metatune.sim import simulate
from metatune.sim.metrics import settling_band

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from metatune.inspection import RunRecord

#: The files `plot_run` writes, in order.
RUN_FIGURES: tuple[str, ...] = (
    "response.png", "attempts_response.png", "overview.png", "cost.png", "gains.png",
)
_GAIN_LABELS = {"kp": "$K_p$", "ki": "$K_i$", "kd": "$K_d$"}
_METRIC_LABELS = {"mse": "MSE", "settling": "settling", "overshoot": "overshoot",
                  "effort": "effort"}
#: How the response figure's title shows each targeted metric: (label, unit).
_TITLE_METRICS = {"mse": ("MSE", ""), "settling": ("$t_s$", " s"), "overshoot": ("$M_p$", " %"),
                  "effort": ("effort", "")}
_TARGET = {"color": "tab:red", "linestyle": "--", "linewidth": 1.0}


def _figure(width: float, height: float) -> Figure:
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), dpi=config.FIGURE_DPI, layout="constrained")


def save(fig: Figure, path: str | Path) -> Path:
    """Write `fig` as a PNG (creating the directory) and return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png")
    return path


def _names(case: Case) -> tuple[str, str]:
    """The output's and the input's names, from the plant when it is registered."""
    try:
        plant = plugins.get_plant(case.plant)
    except plugins.UnknownNameError:
        return (f"x[{case.output}]", f"u[{case.input}]")
    return plant.states[case.output], plant.inputs[case.input]


def _fmt(value: float | None) -> str:
    return "-" if value is None else f"{value:.3g}"


# --------------------------------------------------------------------------- responses


def response_figure(case: Case, gains: Gains | Sequence[float], *,
                    title: str | None = None) -> Figure:
    """The closed-loop response of one gain vector: output against the reference with the
    settling band and the settling-time and overshoot targets; the input with its limits."""
    gains = gains if isinstance(gains, Gains) else Gains(kp=gains[0], ki=gains[1], kd=gains[2])
    traj = simulate(case, gains.as_tuple())
    out_name, in_name = _names(case)
    fig = _figure(8.0, 6.0)
    ax_y, ax_u = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    _draw_targets(ax_y, case)
    ax_y.plot(traj.t, traj.y, color="tab:blue", linewidth=1.6, label=f"{out_name} (output)")
    m = traj.metrics
    if not m.diverged and m.settling:
        ax_y.axvline(m.settling, color="tab:blue", linestyle=":", linewidth=1.0,
                     label=f"settled at {m.settling:.3g} s")
    ax_y.set_ylabel(f"{out_name} (output)")
    ax_y.legend(loc="best", fontsize="small")
    ax_y.grid(alpha=0.3)

    _draw_limits(ax_u, case)
    ax_u.plot(traj.t, traj.u, color="tab:green", linewidth=1.2, label=f"{in_name} (input)")
    ax_u.set_ylabel(f"{in_name} (input)")
    _time_axis(ax_u, case, [m])
    ax_u.legend(loc="best", fontsize="small")
    ax_u.grid(alpha=0.3)

    passes = m.passes(case.targets)
    parts = [
        f"{label} {_fmt(getattr(m, name))}{unit} {'≤' if passes[name] else '>'} "
        f"{getattr(case.targets, name):g}"
        for name, (label, unit) in _TITLE_METRICS.items()
    ]
    met = sum(passes.values())
    status = f"{met}/4 targets met"
    if m.diverged:
        status = (f"DIVERGED after {traj.t[-1] if traj.t.size else 0.0:.3g} s: a state "
                  f"passed ±{config.STATE_LIMIT:g} or went NaN")
    heading = title or case.name
    fig.suptitle(
        f"{heading}: $K_p$={gains.kp:.4g}, $K_i$={gains.ki:.4g}, $K_d$={gains.kd:.4g}\n"
        + ("   ".join(parts) + f"   ({status})" if not m.diverged else status),
        fontsize="medium",
    )
    return fig


def _time_axis(ax: Axes, case: Case, metrics: Sequence[Metrics]) -> None:
    """Show the part of the horizon where the responses move: a few settling times (the
    longest of the target and the achieved ones), or the whole horizon if that is shorter."""
    settled = [m.settling for m in metrics if not m.diverged and m.settling is not None]
    if len(settled) < len(metrics):
        span = case.horizon
    else:
        span = config.FIGURE_ZOOM * max([case.targets.settling, *settled])
    if span < case.horizon:
        digits = 10.0 ** (np.floor(np.log10(span)) - 1)
        span = float(np.ceil(span / digits) * digits)
        ax.set_xlabel(f"time t (s): the first {span:g} s of the {case.horizon:g} s horizon "
                      "(metrics cover all of it)")
    else:
        span = case.horizon
        ax.set_xlabel("time t (s)")
    ax.set_xlim(0.0, span)


def _draw_targets(ax: Axes, case: Case) -> None:
    """Reference, settling band, settling-time target and the overshoot limit."""
    r, band = case.reference, settling_band(case.reference)
    ax.axhline(r, color="black", linewidth=1.0, label=f"reference r = {r:g}")
    ax.axhspan(r - band, r + band, color="tab:gray", alpha=0.2,
               label=f"settling band ±{band:.3g}")
    ax.axvline(case.targets.settling, label=f"settling target {case.targets.settling:g} s",
               **_TARGET)
    y0 = case.x0[case.output]
    if abs(y0 - r) > config.OVERSHOOT_MIN_E0:
        # Overshoot counts excursions past r, on the far side from y0, relative to |y0 - r|.
        limit = r + np.sign(r - y0) * case.targets.overshoot / 100.0 * abs(y0 - r)
        ax.axhline(limit, color="tab:red", linestyle=":", linewidth=1.0,
                   label=f"overshoot limit {case.targets.overshoot:g} %")


def _draw_limits(ax: Axes, case: Case) -> None:
    """The actuator limits, and the trim when there is one."""
    lo, hi = case.limits
    ax.axhline(lo, color="tab:red", linestyle="--", linewidth=1.0, label=f"limits [{lo:g}, {hi:g}]")
    ax.axhline(hi, color="tab:red", linestyle="--", linewidth=1.0)
    trim = case.trim[case.input]
    if trim != 0.0:
        ax.axhline(trim, color="tab:gray", linestyle=":", linewidth=1.0, label=f"trim {trim:.3g}")


def attempts_response_figure(run: RunRecord) -> Figure:
    """Every attempt's best response overlaid, the run's best in black."""
    case = run.case
    out_name, in_name = _names(case)
    fig = _figure(8.0, 6.0)
    ax_y, ax_u = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    _draw_targets(ax_y, case)
    _draw_limits(ax_u, case)
    colors = _attempt_colors(len(run.attempts))
    outputs = {}
    for a, color in zip(run.attempts, colors, strict=True):
        traj = simulate(case, a.best.gains.as_tuple())
        outputs[a.index] = traj.y
        best = a.index == run.best_attempt
        style = ({"color": "black", "linewidth": 2.0, "zorder": 5} if best
                 else {"color": color, "linewidth": 0.9, "alpha": 0.6})
        label = f"A{a.index}: score {a.best.score:.0f}, L {a.best.cost:.3g}" + (
            " (best)" if best else "")
        ax_y.plot(traj.t, traj.y, label=label, **style)
        ax_u.plot(traj.t, traj.u, **style)
    # Frame the output on the best response and the targets: a chattering or diverging
    # attempt would otherwise squash the curve the reader came for.
    r, y0 = case.reference, case.x0[case.output]
    best_y = outputs[run.best_attempt]
    lo = min(float(np.min(best_y)), r, y0) if best_y.size else min(r, y0)
    hi = max(float(np.max(best_y)), r, y0) if best_y.size else max(r, y0)
    pad = 0.25 * max(hi - lo, settling_band(r))
    ax_y.set_ylim(lo - pad, hi + pad)
    outside = [k for k, y in outputs.items()
               if y.size and (np.min(y) < lo - pad or np.max(y) > hi + pad)]
    if outside:
        ax_y.set_title("A" + ", A".join(map(str, outside)) + " leave the frame, which is "
                       "set by the best response", fontsize="x-small", loc="left")
    ax_y.set_ylabel(f"{out_name} (output)")
    ax_u.set_ylabel(f"{in_name} (input)")
    _time_axis(ax_u, case, [run.best.metrics])
    for ax in (ax_y, ax_u):
        ax.grid(alpha=0.3)
    handles, labels = ax_y.get_legend_handles_labels()
    limits = ax_u.get_legend_handles_labels()
    fig.legend(handles + limits[0], labels + limits[1], loc="outside lower center", ncol=3,
               fontsize="x-small")
    fig.suptitle(f"{case.name}: best response of each attempt ({run.method}, seed {run.seed})",
                 fontsize="medium")
    return fig


def _attempt_colors(n: int) -> list[Any]:
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    return [cmap(x) for x in np.linspace(0.0, 0.85, max(n, 1))][:n]


# --------------------------------------------------------------------------- per attempt


def overview_figure(run: RunRecord) -> Figure:
    """The paper's per-attempt overview: GA size, weights, budget left and success score;
    each gain's search range with the best gain found, per attempt."""
    attempts = run.attempts
    k = np.array([a.index for a in attempts])
    cfg = [a.proposal.config for a in attempts]
    fig = _figure(14.0, 6.5)
    axes = fig.subplots(2, 4)
    (ax_size, ax_w1, ax_w2, ax_budget), (ax_score, *ax_gains) = axes

    for offset, values, label, color in ((-0.2, [c.population for c in cfg], "population",
                                          "tab:green"),
                                         (0.2, [c.generations for c in cfg], "generations",
                                          "tab:orange")):
        bars = ax_size.bar(k + offset, values, width=0.4, color=color, label=label)
        ax_size.bar_label(bars, fontsize="x-small")
    from matplotlib.ticker import MaxNLocator

    ax_size.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax_size.set_title("GA size")
    ax_size.set_ylabel("count")
    ax_size.margins(y=0.3)  # headroom for the legend, above the bars whatever their number
    ax_size.legend(fontsize="small", loc="upper center", ncol=2)

    for ax, pair in ((ax_w1, ("mse", "settling")), (ax_w2, ("overshoot", "effort"))):
        for name, marker in zip(pair, ("o-", "s-"), strict=True):
            ax.plot(k, [getattr(c.weights, name) for c in cfg], marker,
                    label=f"$w$ {_METRIC_LABELS[name]}")
        values = [getattr(c.weights, n) for c in cfg for n in pair]
        positive = [v for v in values if v > 0]
        if positive and max(positive) / min(positive) > 50:
            ax.set_yscale("symlog", linthresh=min(positive))
        ax.set_title(f"fitness weights: {_METRIC_LABELS[pair[0]]}, {_METRIC_LABELS[pair[1]]}")
        ax.set_ylabel("weight")
        ax.legend(fontsize="small")

    _budget_panel(ax_budget, run)

    scores = [a.best.score for a in attempts]
    bars = ax_score.bar(k, scores, color=["tab:green" if s >= 100 else "tab:blue" for s in scores])
    ax_score.bar_label(bars, fmt="%.0f", fontsize="small")
    ax_score.set_ylim(0, 112)
    ax_score.set_yticks([0, 25, 50, 75, 100])
    ax_score.set_title("success score of the attempt's best")
    ax_score.set_ylabel("score (/100)")

    for ax, g in zip(ax_gains, GAIN_NAMES, strict=True):
        lows = [getattr(c.bounds, g).low for c in cfg]
        highs = [getattr(c.bounds, g).high for c in cfg]
        ax.bar(k, np.subtract(highs, lows), bottom=lows, width=0.6, color="tab:blue", alpha=0.25,
               edgecolor="tab:blue", label="search range")
        best = [getattr(a.best.gains, g) for a in attempts]
        ax.plot(k, best, "o", color="black", label="best gain")
        for x, value in zip(k, best, strict=True):
            ax.annotate(f"{value:.3g}", (x, value), xytext=(6, 2), textcoords="offset points",
                        fontsize="x-small")
        ax.set_title(f"search range of {_GAIN_LABELS[g]}")
        ax.set_ylabel(_GAIN_LABELS[g])
        ax.legend(fontsize="small")

    for ax in axes.ravel():
        ax.set_xticks(k)
        ax.set_xlim(k[0] - 0.7, k[-1] + 0.7)  # one attempt's bars would fill the panel
        ax.set_xlabel("attempt")
        ax.grid(alpha=0.3)
    fig.suptitle(f"{run.case.name}: per-attempt overview ({run.method}, seed {run.seed})",
                 fontsize="medium")
    return fig


def _budget_panel(ax: Axes, run: RunRecord) -> None:
    """Share of the time and dollar budgets left after each attempt."""
    budget = run.budget
    k = [a.index for a in run.attempts]
    seconds = np.cumsum([a.seconds for a in run.attempts])
    usd = np.cumsum([a.proposal.cost.usd for a in run.attempts])
    shown = []
    for cap, used, label, style in ((budget.get("max_seconds"), seconds, "time",
                                     {"marker": "o", "linestyle": "-"}),
                                    (budget.get("max_cost_usd"), usd, "cost",
                                     {"marker": "s", "linestyle": "--", "fillstyle": "none"})):
        if cap:
            left = 100.0 * np.maximum(0.0, 1.0 - used / cap)
            unit = "s" if label == "time" else "$"
            ax.plot(k, left, label=f"{label} ({left[-1]:.1f} % of {cap:g} {unit} left)",
                    markersize=7, **style)
            shown.append(label)
    if not shown:
        ax.text(0.5, 0.5, "no time or cost cap", transform=ax.transAxes, ha="center")
    ax.set_ylim(0, 105)
    ax.set_title("budget left after the attempt")
    ax.set_ylabel("remaining (%)")
    if shown:
        ax.legend(fontsize="small")


# --------------------------------------------------------------------------- convergence


def _spans(attempts: Sequence[Attempt]) -> list[tuple[int, int]]:
    """(first NFE, last NFE) of each attempt on the run's cumulative NFE axis."""
    spans, total = [], 0
    for a in attempts:
        spans.append((total, total + a.result.nfe))
        total += a.result.nfe
    return spans


def cost_figure(run: RunRecord) -> Figure:
    """Baseline cost L over cumulative NFE: each generation's best, the run's best so far,
    attempt boundaries marked A2, A3, ..."""
    fig = _figure(8.0, 5.0)
    ax = fig.subplots()
    spans = _spans(run.attempts)
    xs, ys = [], []
    for a, (start, _end) in zip(run.attempts, spans, strict=True):
        x = np.array([start + gen.nfe for gen in a.result.curve], dtype=float)
        y = np.array([gen.best_cost for gen in a.result.curve], dtype=float)
        y[y >= config.COST_PENALTY] = np.nan  # a population that all diverged
        ax.plot(x, y, ".-", color="tab:blue", linewidth=1.0, markersize=3,
                label="best L in the population, per generation" if a.index == 1 else None)
        xs.append(x)
        ys.append(y)
    x, y = np.concatenate(xs), np.concatenate(ys)
    ax.plot(x, np.fmin.accumulate(y), color="black", linewidth=1.6, drawstyle="steps-post",
            label="lowest L so far")
    best = run.best
    ax.plot(spans[run.best_attempt - 1][1], best.cost, "*", color="tab:red", markersize=13,
            zorder=5, label=f"tuned (attempt {run.best_attempt}: score {best.score:.0f}, "
                            f"L {best.cost:.3g})")
    if np.isnan(y).any():
        ax.plot(x[np.isnan(y)], np.zeros(np.isnan(y).sum()), "x", color="tab:red",
                label="whole population diverged")
    for a, (start, _end) in zip(run.attempts, spans, strict=True):
        if a.index > 1:
            ax.axvline(start, color="tab:gray", linestyle="--", linewidth=0.8)
        ax.text(start, 1.0, f" A{a.index}", transform=ax.get_xaxis_transform(), va="top",
                fontsize="small", color="tab:gray")
    ax.axhline(0.0, color="tab:red", linestyle=":", linewidth=1.0,
               label="L = 0 (every metric exactly on target)")
    finite = y[np.isfinite(y)]
    if finite.size and finite.max() - finite.min() > 100:
        ax.set_yscale("symlog", linthresh=1.0)
    # From 0, where attempt 1 starts: autoscaling would frame a run that met its targets
    # in generation 0 (one point) as a sliver around it, leaving the A1 label far outside
    # the axes, which collapses the constrained layout.
    ax.set_xlim(0.0, 1.04 * max(spans[-1][1], 1))
    ax.set_xlabel("cumulative NFE (closed-loop simulations)")
    ax.set_ylabel("baseline cost L")
    ax.grid(alpha=0.3)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=2,
               fontsize="small")
    ax.set_title(f"{run.case.name}: baseline cost over NFE ({run.method}, seed {run.seed})",
                 fontsize="medium")
    return fig


def gains_figure(run: RunRecord) -> Figure:
    """Each gain over cumulative NFE: the attempt's search bounds shaded, its final
    population's range darker, its best gain as a marker; the run's best starred."""
    fig = _figure(8.0, 7.0)
    axes = fig.subplots(3, 1, sharex=True)
    spans = _spans(run.attempts)
    for ax, g in zip(axes, GAIN_NAMES, strict=True):
        for i, (a, (start, end)) in enumerate(zip(run.attempts, spans, strict=True)):
            b = getattr(a.proposal.config.bounds, g)
            s = a.result.gain_stats[g]
            first = i == 0
            ax.fill_between([start, end], b.low, b.high, color="tab:blue", alpha=0.15,
                            linewidth=0, label="search bounds" if first else None)
            ax.fill_between([start, end], s.min, s.max, color="tab:blue", alpha=0.35,
                            linewidth=0, label="final population" if first else None)
            if i:
                ax.axvline(start, color="tab:gray", linestyle="--", linewidth=0.8)
        ends = [end for _start, end in spans]
        best = [getattr(a.best.gains, g) for a in run.attempts]
        ax.plot(ends, best, "o:", color="black", markersize=4, linewidth=0.8,
                label="attempt's best (at its end)")
        for i, (x, value) in enumerate(zip(ends, best, strict=True)):
            if i + 1 != run.best_attempt:  # the tuned value is in the panel's title
                ax.annotate(f"{value:.3g}", (x, value), xytext=(-4, 4 if i % 2 else -10),
                            textcoords="offset points", ha="right", fontsize="x-small")
        best_end = spans[run.best_attempt - 1][1]
        tuned = getattr(run.best.gains, g)
        ax.plot(best_end, tuned, "*", color="tab:red", markersize=12, zorder=5,
                label=f"tuned (attempt {run.best_attempt})")
        ax.set_ylabel(_GAIN_LABELS[g])
        ax.set_title(f"{_GAIN_LABELS[g]}: tuned {tuned:.4g}", fontsize="small", loc="left")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("cumulative NFE (closed-loop simulations)")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=4,
               fontsize="small")
    fig.suptitle(f"{run.case.name}: gains and search bounds over NFE ({run.method}, "
                 f"seed {run.seed})", fontsize="medium")
    return fig


# --------------------------------------------------------------------------- a run


def plot_run(run_dir: str | Path, out: str | Path | None = None) -> list[Path]:
    """Write the run's figures (`RUN_FIGURES`) to `out` (default: RUN_DIR/figures)."""
    from metatune.inspection import load_run

    run = load_run(run_dir)
    out = Path(out) if out is not None else run.path / "figures"
    best = run.best
    makers = (
        lambda: response_figure(run.case, best.gains,
                                title=f"{run.case.name}, best of attempt {run.best_attempt}"),
        lambda: attempts_response_figure(run),
        lambda: overview_figure(run),
        lambda: cost_figure(run),
        lambda: gains_figure(run),
    )
    return [save(make(), out / name) for name, make in zip(RUN_FIGURES, makers, strict=True)]
