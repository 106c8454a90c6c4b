#!/usr/bin/env bash
# The README's test command, verbatim (tests/test_cli.py checks that they agree); extra
# arguments go to pytest. .ci/run calls this script.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

python3 -m venv .venv && .venv/bin/pip install -e ".[dev]" -e plugins/metatune-example-plant -e plugins/metatune-optuna && .venv/bin/python -m pytest -n 2 "$@"
