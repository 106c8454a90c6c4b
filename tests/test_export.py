"""Export: the JSON carries gains, case, metrics and provenance; the Python snippet is the
simulator's controller, so fed the simulated outputs it gives the simulated inputs exactly."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from tiny_run import make_run

import metatune
from metatune import cli
from metatune.case import Case, Gains
from metatune.export import export, pid_snippet
from metatune.inspection import load_run
from metatune.sim import simulate


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "auv"
    make_run(out, attempts=2)
    return out


def controls_of_snippet(source: str, case: Case, outputs: np.ndarray) -> np.ndarray:
    """The snippet's PID stepped on the outputs the simulated controller saw."""
    namespace: dict = {}
    exec(compile(source, "<snippet>", "exec"), namespace)
    pid = namespace["PID"]()
    seen = np.concatenate([[case.x0[case.output]], outputs[:-1]])  # y before each step
    return np.array([pid.step(float(y)) for y in seen])


def test_json_export_has_gains_case_metrics_and_provenance(run_dir, capsys):
    run = load_run(run_dir)
    assert cli.main(["export", str(run_dir)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["gains"] == run.best.gains.model_dump()
    assert data["metrics"] == run.best.metrics.model_dump()
    assert data["score"] == run.best.score
    assert Case.model_validate(data["case"]) == run.case
    prov = data["provenance"]
    assert prov["metatune_version"] == metatune.__version__
    assert (prov["seed"], prov["method"], prov["run_dir"]) == (0, "rules", str(run_dir))
    assert prov["best_attempt"] == run.best_attempt
    assert prov["total_nfe"] == run.total_nfe
    assert prov["stop_reason"] == run.result.stop_reason


def test_python_export_reproduces_the_simulated_control_sequence(run_dir, tmp_path):
    run = load_run(run_dir)
    out = tmp_path / "pid.py"
    assert cli.main(["export", str(run_dir), "--format", "python", "--out", str(out)]) == 0
    source = out.read_text()
    traj = simulate(run.case, run.best.gains.as_tuple())
    assert np.array_equal(controls_of_snippet(source, run.case, traj.y), traj.u)
    # standalone: it imports nothing and runs in a bare interpreter
    check = ("import runpy; c = runpy.run_path('pid.py')['PID'](); "
             "print(c.step(0.0), c.step(0.5))")
    done = subprocess.run([sys.executable, "-I", "-c", check], cwd=tmp_path,
                          capture_output=True, text=True, check=True)
    assert len(done.stdout.split()) == 2


def test_snippet_adds_trim_before_the_clip():
    """A case with a trim and a one-sided limit, driven into saturation at both ends."""
    case = metatune.get_case("two_tank_level")
    gains = Gains(kp=40.0, ki=0.5, kd=60.0)
    traj = simulate(case, gains.as_tuple())
    lo, hi = case.limits
    assert (traj.u == lo).any() and (traj.u == hi).any() and case.trim[case.input] != 0
    assert np.array_equal(controls_of_snippet(pid_snippet(case, gains), case, traj.y), traj.u)


def test_export_rejects_an_unknown_format(run_dir):
    with pytest.raises(ValueError, match="json, python"):
        export(load_run(run_dir), "yaml")  # type: ignore[arg-type]
