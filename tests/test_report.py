"""Figures: every file `metatune plot` promises is a real PNG of a sensible size, and the
figures draw the data they claim to (the simulated response, the attempt boundaries)."""

from __future__ import annotations

import shutil
import struct
import warnings

import numpy as np
import pytest
from tiny_run import make_run

from metatune import cli, get_case
from metatune.inspection import load_run
from metatune.report import (
    RUN_FIGURES,
    cost_figure,
    gains_figure,
    plot_run,
    response_figure,
)
from metatune.sim import simulate
from metatune.store import RESULT_FILE

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def png_size(path) -> tuple[int, int]:
    """(width, height) from the PNG header; fails on anything that is not a PNG."""
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC, f"{path} is not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def assert_sensible_png(path) -> None:
    width, height = png_size(path)
    assert 500 <= width <= 3000 and 300 <= height <= 2000, (width, height)
    assert path.stat().st_size > 10_000  # a blank canvas compresses far below this


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "auv"
    make_run(out, attempts=3)
    return out


def test_plot_run_writes_every_figure_as_a_png(run_dir, tmp_path):
    paths = plot_run(run_dir, tmp_path / "figs")
    assert [p.name for p in paths] == list(RUN_FIGURES)
    for path in paths:
        assert_sensible_png(path)


def test_plot_command_defaults_to_the_run_directory(run_dir, capsys):
    assert cli.main(["plot", str(run_dir)]) == 0
    printed = capsys.readouterr().out.split()
    assert printed == [str(run_dir / "figures" / name) for name in RUN_FIGURES]
    for name in RUN_FIGURES:
        assert_sensible_png(run_dir / "figures" / name)


def test_an_unfinished_run_is_plotted_from_its_journal(run_dir, tmp_path):
    copy = tmp_path / "unfinished"
    shutil.copytree(run_dir, copy)
    (copy / RESULT_FILE).unlink()
    run = load_run(copy)
    assert not run.finished
    assert len(plot_run(copy, tmp_path / "figs")) == len(RUN_FIGURES)


def test_the_response_figure_draws_the_simulated_response_and_the_targets():
    case = get_case("auv")
    gains = (9.6, 0.02, 2.8)
    fig = response_figure(case, gains)
    traj = simulate(case, gains)
    ax_y, ax_u = fig.axes
    assert any(np.array_equal(line.get_ydata(), traj.y) for line in ax_y.lines)
    assert any(np.array_equal(line.get_ydata(), traj.u) for line in ax_u.lines)
    labels = [line.get_label() for line in ax_y.lines]
    assert f"settling target {case.targets.settling:g} s" in labels
    assert any(label.startswith("overshoot limit") for label in labels)
    assert f"limits [{case.limits[0]:g}, {case.limits[1]:g}]" in [
        line.get_label() for line in ax_u.lines]
    # zoomed on the motion (settling ~1.6 s), but never beyond the horizon
    assert 0 < ax_u.get_xlim()[1] < case.horizon


def test_cost_and_gain_figures_mark_every_attempt(run_dir):
    run = load_run(run_dir)
    n = len(run.attempts)
    assert n >= 2
    ax = cost_figure(run).axes[0]
    labels = [t.get_text().strip() for t in ax.texts]
    assert labels == [f"A{k}" for k in range(1, n + 1)]
    total = sum(a.result.nfe for a in run.attempts)
    xs = np.concatenate([line.get_xdata() for line in ax.lines])
    assert xs.max() == total
    gains = gains_figure(run)
    assert len(gains.axes) == 3
    for ax in gains.axes:  # one bounds band and one population band per attempt
        assert len(ax.collections) == 2 * n


def test_a_run_done_in_generation_0_plots_without_warnings(tmp_path):
    """One point per attempt: autoscaling framed it as a sliver around that point, the
    constrained layout collapsed (a UserWarning) and the legend covered the x label."""
    for seed in range(10):  # helicopter_yaw often meets every target in generation 0
        run = load_run(make_run(tmp_path / f"seed{seed}", case="helicopter_yaw", seed=seed,
                                attempts=1).run_dir)
        if len(run.attempts[0].result.curve) == 1:
            break
    else:
        pytest.fail("no seed met the targets in generation 0")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        paths = plot_run(run.path, tmp_path / "figs")
    for path in paths:
        assert_sensible_png(path)
    lo, hi = cost_figure(run).axes[0].get_xlim()
    assert lo == 0 and hi >= run.attempts[0].result.nfe


def test_simulate_plot_writes_one_response(tmp_path, capsys):
    out = tmp_path / "deep" / "auv.png"
    assert cli.main(["simulate", "auv", "--gains", "9.6", "0.02", "2.8", "--plot", str(out)]) == 0
    assert_sensible_png(out)
    assert "success score" in capsys.readouterr().out


def test_a_diverged_response_is_drawn_up_to_where_it_diverged(clean_registry):
    from metatune import Case, Plant, Targets, plugins

    class Unstable:
        @plugins.hookimpl
        def metatune_plants(self):
            return [Plant(name="report_unstable", dynamics=lambda t, x, u, p: (x[0] + u[0],),
                          states=("y",), inputs=("u",))]

    plugins.register(Unstable(), name="report_unstable_plugin")
    case = Case(name="runaway", plant="report_unstable", input=0, output=0, reference=0.0,
                x0=(10.0,), trim=(0.0,), limits=(-1.0, 1.0), dt=0.01, horizon=20.0,
                targets=Targets(mse=1, settling=1, overshoot=1, effort=1))
    traj = simulate(case, (1.0, 0.0, 0.0))
    assert traj.metrics.diverged
    fig = response_figure(case, (1.0, 0.0, 0.0))
    assert "DIVERGED after" in fig.get_suptitle()
    assert fig.axes[1].get_xlim() == (0.0, case.horizon)
