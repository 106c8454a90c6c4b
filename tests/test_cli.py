"""The `metatune` command: in-process through main(argv) for speed, and as a subprocess
where exit status, stderr and the absence of a traceback are the point."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from tiny_run import one_case_plugin

from metatune import __version__, cli, plugins
from metatune.casefile import dump_case
from metatune.plant import Plant

ROOT = Path(__file__).resolve().parents[1]
BROKEN = Path(__file__).parent / "plugins_broken"
AUV_GAINS = ["9.6", "0.02", "2.8"]


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def run_process(*argv: str, pythonpath: Path | None = None) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    if pythonpath is not None:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(pythonpath),
                                                          env.get("PYTHONPATH")]))
    env.pop("METATUNE_DISABLE_PLUGINS", None)
    return subprocess.run([sys.executable, "-m", "metatune", *argv], capture_output=True,
                          text=True, env=env, timeout=300)


def assert_usage_error(proc: subprocess.CompletedProcess, *fragments: str) -> str:
    """Exit 2, one line on stderr containing every fragment, no traceback."""
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


# --------------------------------------------------------------------------- simulate


def test_simulate_auv_json_reproduces_the_paper(capsys):
    code, out, err = run(capsys, "simulate", "auv", "--gains", *AUV_GAINS, "--json")
    assert code == 0, err
    result = json.loads(out)
    m = result["metrics"]
    assert round(m["mse"], 4) == 0.0384
    assert m["settling"] == pytest.approx(1.61)
    assert round(m["effort"], 4) == 0.0926
    assert m["rise_time"] is not None and m["steady_state_error"] is not None
    assert result["gains"] == {"kp": 9.6, "ki": 0.02, "kd": 2.8}
    assert result["passes"] == {"mse": True, "settling": True, "overshoot": True, "effort": True}
    assert result["success_score"] == 100
    expected_cost = sum((m[k] - t) / t for k, t in result["targets"].items())
    assert result["baseline_cost"] == pytest.approx(expected_cost)
    assert result["diverged"] is False


def test_simulate_backends_agree(capsys):
    results = {}
    for backend in ("numpy", "numba"):
        code, out, _ = run(capsys, "simulate", "auv", "--gains", *AUV_GAINS, "--json",
                           "--backend", backend)
        assert code == 0
        results[backend] = json.loads(out)
        assert results[backend]["backend"] == backend
    assert results["numpy"]["metrics"] == results["numba"]["metrics"]


def test_simulate_table(capsys):
    code, out, _ = run(capsys, "simulate", "auv", "--gains", *AUV_GAINS)
    assert code == 0
    for text in ("MSE", "0.03838", "settling time", "1.61", "control effort", "rise time",
                 "steady-state error", "pass", "success score 100/100", "baseline cost L"):
        assert text in out, text
    assert "fail" not in out


def test_simulate_reports_failing_targets(capsys):
    code, out, _ = run(capsys, "simulate", "auv", "--gains", "1", "0", "0", "--json")
    result = json.loads(out)
    assert code == 0
    assert result["success_score"] < 100
    assert not all(result["passes"].values())


def test_simulate_case_file(capsys, tmp_path):
    path = tmp_path / "deep.toml"
    path.write_text('base = "auv"\nreference = 2.0\n')
    code, out, err = run(capsys, "simulate", str(path), "--gains", *AUV_GAINS, "--json")
    assert code == 0, err
    result = json.loads(out)
    assert result["case"] == "deep"
    assert result["metrics"]["mse"] > 0.0384  # a bigger step, a bigger error


def test_simulate_dumped_case_gives_same_numbers(capsys, tmp_path):
    path = tmp_path / "auv_copy.toml"
    path.write_text(dump_case(plugins.get_case("auv")))
    _, from_file, _ = run(capsys, "simulate", str(path), "--gains", *AUV_GAINS, "--json")
    _, by_name, _ = run(capsys, "simulate", "auv", "--gains", *AUV_GAINS, "--json")
    assert json.loads(from_file)["metrics"] == json.loads(by_name)["metrics"]


def _unstable(t, x, u, p):
    return (p.a * x[0] + u[0],)


def test_simulate_diverged(capsys, clean_registry):
    plant = Plant(name="unstable", dynamics=_unstable, states=("x",), inputs=("u",),
                  params={"a": 1.0})

    clean_registry(one_case_plugin(plant, reference=0.0, x0=[1.0], limits=[-1.0, 1.0],
                                   horizon=20.0), name="test_unstable")
    code, out, _ = run(capsys, "simulate", "unstable", "--gains", "-5", "0", "0", "--json")
    assert code == 0
    result = json.loads(out)
    assert result["diverged"] is True
    assert result["metrics"]["mse"] is None
    assert result["success_score"] == 0
    assert result["baseline_cost"] == 1e6
    code, out, _ = run(capsys, "simulate", "unstable", "--gains", "-5", "0", "0")
    assert "diverged" in out and "success score 0/100" in out


def _python_only(v):
    return v


def _uncompilable(t, x, u, p):
    return (_python_only(u[0]) - x[0],)  # a plain Python call: numba cannot type it


def test_simulate_numba_backend_on_uncompilable_plant(capsys, clean_registry):
    plant = Plant(name="pyonly", dynamics=_uncompilable, states=("x",), inputs=("u",))

    clean_registry(one_case_plugin(plant, reference=1.0, x0=[0.0], limits=[-2.0, 2.0],
                                   horizon=1.0), name="test_pyonly")
    code, out, err = run(capsys, "simulate", "pyonly", "--gains", "1", "0", "0", "--json",
                         "--backend", "numba")
    assert code == 2
    assert "numba cannot compile plant 'pyonly'" in err
    assert len(err.strip().splitlines()) == 1
    code, out, _ = run(capsys, "simulate", "pyonly", "--gains", "1", "0", "0", "--json")
    assert code == 0
    assert json.loads(out)["backend"] == "numpy"  # auto fell back


# --------------------------------------------------------------------------- cases, plugins


def test_cases_table_lists_every_case(capsys):
    code, out, _ = run(capsys, "cases")
    assert code == 0
    for name, (case, _src) in plugins.registry().cases.items():
        assert name in out
        assert case.plant in out
    assert "delta_s -> z" in out


def test_cases_json(capsys):
    code, out, _ = run(capsys, "cases", "--json")
    assert code == 0
    data = {c["name"]: c for c in json.loads(out)}
    assert set(data) == set(plugins.registry().cases)
    assert data["auv"]["targets"] == {"mse": 0.1, "settling": 2.0, "overshoot": 5.0,
                                      "effort": 0.1}
    assert "metatune" in data["auv"]["source"]


def test_plugins_lists_sources(capsys):
    code, out, _ = run(capsys, "plugins")
    assert code == 0
    assert "builtin_plants" in out and "auv" in out
    assert "example_plant" in out and "metatune-example-plant" in out, (
        "is the example plugin installed? pip install -e plugins/metatune-example-plant"
    )
    for heading in ("plants", "case studies", "inner optimisers", "meta-optimisers",
                    "executors"):
        assert heading in out


def test_plugins_json(capsys):
    code, out, _ = run(capsys, "plugins", "--json")
    assert code == 0
    data = json.loads(out)
    dists = {p["plugin"]: p["distribution"] for p in data["plugins"]}
    assert dists["builtin_plants"] == "metatune"
    assert dists.get("example_plant") == "metatune-example-plant"
    auv = next(r for r in data["registered"] if r["kind"] == "plant" and r["name"] == "auv")
    assert auv["distribution"] == "metatune" and auv["version"] == __version__


# --------------------------------------------------------------------------- help, version


def test_version(capsys):
    code, out, _ = run(capsys, "--version")
    assert code == 0 and out.strip() == f"metatune {__version__}"


@pytest.mark.parametrize("command", [None, *sorted(cli._COMMANDS)])
def test_help(capsys, command):
    argv = ["--help"] if command is None else [command, "--help"]
    code, out, _ = run(capsys, *argv)
    assert code == 0
    assert out.startswith("usage: metatune")


def test_no_command_prints_help_and_fails(capsys):
    code, _, err = run(capsys)
    assert code == 2 and "usage: metatune" in err


def test_adding_a_command(capsys):
    """The pattern later commands follow: an arguments function and a run function."""

    def arguments(p):
        p.add_argument("word")

    @cli.command("echo-test", "Say a word.", arguments)
    def _cmd_echo(args):
        if args.word == "bad":
            raise cli.UsageError("bad word")
        print(args.word)
        return 0

    try:
        assert run(capsys, "echo-test", "hi")[:2] == (0, "hi\n")
        code, _, err = run(capsys, "echo-test", "bad")
        assert code == 2 and err == "metatune echo-test: error: bad word\n"
        with pytest.raises(RuntimeError, match="defined twice"):
            cli.command("echo-test", "again")(_cmd_echo)
    finally:
        cli._COMMANDS.pop("echo-test")


# --------------------------------------------------------------------------- usage errors


def test_unknown_case_exits_2():
    line = assert_usage_error(run_process("simulate", "nope", "--gains", "1", "2", "3"),
                              "unknown case 'nope'", "auv")
    assert line.startswith("metatune simulate: error:")


@pytest.mark.parametrize("gains", [["1", "2"], ["a", "2", "3"]])
def test_bad_gains_exit_2(gains):
    assert_usage_error(run_process("simulate", "auv", "--gains", *gains), "--gains",
                       "metatune simulate --help")


def test_non_finite_gains_exit_2(capsys):
    code, _, err = run(capsys, "simulate", "auv", "--gains", "nan", "0", "0")
    assert code == 2 and "kp" in err and "finite" in err


def test_unknown_command_and_option_exit_2():
    assert_usage_error(run_process("bogus"), "invalid choice: 'bogus'")
    assert_usage_error(run_process("cases", "--bogus"), "unrecognized arguments: --bogus")
    assert_usage_error(run_process("simulate", "auv", "--gains", "1", "2", "3", "--backend",
                                   "gpu"), "invalid choice: 'gpu'")


def test_bad_case_file_exits_2(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('base = "auv"\n\ndt = -1\n')
    assert_usage_error(run_process("simulate", str(path), "--gains", "1", "2", "3"),
                       str(path), "line 3: dt:", "(got -1)")


def test_toml_syntax_error_exits_2(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text('base = "auv"\nx0 = [0,\n')
    assert_usage_error(run_process("simulate", str(path), "--gains", "1", "2", "3"),
                       "invalid TOML")


def test_missing_case_file_exits_2(tmp_path):
    assert_usage_error(run_process("simulate", str(tmp_path / "none.toml"), "--gains", "1",
                                   "2", "3"), "no such file")


@pytest.mark.parametrize("fixture, plugin, dist", [
    ("import_error", "broken_import", "metatune-broken-import"),
    ("duplicate", "a_duplicate", "metatune-broken-duplicate"),
    ("malformed", "broken_malformed", "metatune-broken-malformed"),
    ("bad_case", "broken_case", "metatune-broken-case"),
])
@pytest.mark.parametrize("argv", [["plugins"], ["simulate", "auv", "--gains", "1", "2", "3"]])
def test_broken_plugin_exits_2_naming_it(fixture, plugin, dist, argv):
    proc = run_process(*argv, pythonpath=BROKEN / fixture)
    assert_usage_error(proc, f"plugin {plugin!r}", f"({dist} 0.1)")


def test_debug_shows_the_traceback():
    proc = run_process("simulate", "nope", "--gains", "1", "2", "3", "--debug")
    assert proc.returncode != 0
    assert "Traceback" in proc.stderr and "UnknownNameError" in proc.stderr


def test_import_metatune_and_help_stay_light():
    """`import metatune` and building the parser load none of the heavy libraries: the
    public names are imported on first use, the commands import what they need when they
    run."""
    heavy = ("numba", "matplotlib", "rich", "numpy", "pydantic", "pluggy")
    code = ("import sys, metatune; from metatune import cli; cli.build_parser(); "
            f"print(sorted(m for m in {heavy!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"


def test_every_public_name_resolves():
    import metatune

    for name in metatune.__all__:
        assert getattr(metatune, name) is not None, name
    assert metatune.plugins.get_case is metatune.get_case  # submodules, too


# --------------------------------------------------------------------------- README and CI


def _readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    return re.findall(r"```(?:bash|sh)\n(.*?)\n```", text, flags=re.S)


def test_readme_opens_with_the_two_commands():
    commands = _readme_commands()
    first, second = commands[0].strip(), commands[1].strip()
    assert "\n" not in first and "\n" not in second
    # install, then the main job (only the part after the last && changes over time)
    assert first.startswith("python3 -m venv .venv && .venv/bin/pip install -e . && "
                            ".venv/bin/metatune ")
    assert cli.build_parser().parse_args(first.split(".venv/bin/metatune ", 1)[1].split())
    assert "plugins/metatune-example-plant" in second and "pytest" in second


def test_ci_runs_the_readme_test_command():
    test_command = _readme_commands()[1].strip()
    script = (ROOT / "scripts" / "test.sh").read_text()
    assert test_command in script
    ci = (ROOT / ".ci" / "run").read_text()
    assert "scripts/test.sh" in ci and "set -euo pipefail" in ci
