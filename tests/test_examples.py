"""Every example runs (in a subprocess, in a temp dir, with a small budget), and so does
every ```python block of the docs and the README (blocks fenced ```python no-run are
fragments, shown but not run)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from metatune import cli
from metatune.casefile import load_case
from metatune.report import RUN_FIGURES

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
DOCS = [*sorted((ROOT / "docs").glob("*.md")), ROOT / "README.md"]
_BLOCK = re.compile(r"^```python[ \t]*\n(.*?)^```", re.DOTALL | re.MULTILINE)


def run_example(name: str, *args: str, cwd: Path) -> str:
    done = subprocess.run([sys.executable, str(EXAMPLES / name), *args], cwd=cwd,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_tune_from_python(tmp_path):
    out = tmp_path / "run"
    stdout = run_example("tune_from_python.py", "--attempts", "2", "--out", str(out),
                         cwd=tmp_path)
    assert "tuned gains:" in stdout and "attempt 1:" in stdout
    for name in RUN_FIGURES:
        assert (out / "figures" / name).stat().st_size > 0
    assert (out / "double_step.png").exists()
    assert "class PID" in (out / "pid.py").read_text()


def test_custom_plant(tmp_path):
    stdout = run_example("custom_plant.py", "--attempts", "2", cwd=tmp_path)
    assert "score" in stdout and "gains kp=" in stdout


def test_my_case_toml_loads_and_tunes(tmp_path, capsys):
    case = load_case(EXAMPLES / "my_case.toml")
    assert (case.name, case.params) == ("dc_motor_heavy", {"J": 0.02})
    out = tmp_path / "run"
    assert cli.main(["tune", str(EXAMPLES / "my_case.toml"), "--max-attempts", "2",
                     "--out", str(out)]) == 0
    assert (out / "result.json").exists()


def python_blocks(path: Path) -> list[str]:
    return _BLOCK.findall(path.read_text(encoding="utf-8"))


def test_the_docs_have_runnable_snippets():
    assert sum(len(python_blocks(p)) for p in DOCS) >= 5


@pytest.mark.parametrize("doc", [p for p in DOCS if python_blocks(p)], ids=lambda p: p.name)
def test_doc_snippets_run(doc, tmp_path):
    """A page's blocks run in order as one script, as a reader would paste them (a script,
    so that its plants' numba kernels are cached by source like any user module's)."""
    script = tmp_path / f"{doc.stem.replace('-', '_')}_snippets.py"
    script.write_text("\n\n".join(python_blocks(doc)), encoding="utf-8")
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, f"{doc.name}: {done.stderr}"
