"""Case files: TOML in, Case out, and back; errors that name the file, line, key and value."""

from __future__ import annotations

from pathlib import Path

import pytest

from metatune import plugins
from metatune.case import Case
from metatune.casefile import CaseFileError, dump_case, load_case, parse_case

FULL = """\
name = "auv_deep"
plant = "auv"
description = "AUV, a 5 m depth step"
input = "delta_s"
output = "z"
reference = 5.0
x0 = [0.0, 0.0, 0.0]
trim = [0.0]
limits = [-0.5, 0.5]
dt = 0.01
horizon = 20

[params]
mu1 = 18.0

[targets]
mse = 0.5
settling = 3.0
overshoot = 5.0
effort = 0.1
"""


def write(tmp_path: Path, text: str, name: str = "case.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def error_of(tmp_path: Path, text: str) -> str:
    path = write(tmp_path, text)
    with pytest.raises(CaseFileError) as info:
        load_case(path)
    message = str(info.value)
    assert message.startswith(f"{path}: "), message
    return message


def test_registered_name():
    assert load_case("auv") == plugins.get_case("auv")


def test_unknown_name_lists_known_cases():
    with pytest.raises(plugins.UnknownNameError, match=r"unknown case 'nope'.*auv"):
        load_case("nope")


def test_full_file(tmp_path):
    case = load_case(write(tmp_path, FULL))
    assert case.name == "auv_deep"
    assert (case.input, case.output) == (0, 2)  # channel names resolved
    assert case.params == {"mu1": 18.0}
    assert case.reference == 5.0
    assert case.targets.settling == 3.0


@pytest.mark.parametrize("name", sorted(plugins.registry().cases))
def test_round_trip_every_registered_case(tmp_path, name):
    case = plugins.get_case(name)
    text = dump_case(case)
    assert load_case(write(tmp_path, text)) == case
    assert parse_case(text) == case


def test_round_trip_awkward_values(tmp_path):
    case = load_case(write(tmp_path, FULL)).with_changes(
        description='quotes " and \\ backslash\nand a newline, ünïcode',
        reference=0.1 + 0.2,  # not a short decimal
        dt=1e-7,
        horizon=1e-3,
    )
    assert parse_case(dump_case(case)) == case


def test_dump_annotates_channels():
    text = dump_case(plugins.get_case("auv"))
    assert "input = 0  # delta_s" in text
    assert "output = 2  # z" in text


def test_base_overrides_and_merges_tables(tmp_path):
    path = write(tmp_path, 'base = "auv"\nreference = 2.0\n[targets]\nmse = 0.3\n', "deep.toml")
    case = load_case(path)
    auv = plugins.get_case("auv")
    assert case.name == "deep"  # named after the file
    assert case.plant == "auv"
    assert case.reference == 2.0
    assert case.targets.mse == 0.3
    assert case.targets.settling == auv.targets.settling  # merged, not replaced
    assert case.x0 == auv.x0


def test_name_in_file_wins(tmp_path):
    assert load_case(write(tmp_path, 'base = "auv"\nname = "mine"\n')).name == "mine"


def test_string_paths_are_files(tmp_path):
    path = write(tmp_path, 'base = "auv"\n')
    assert load_case(str(path)).name == "case"


def test_missing_file(tmp_path):
    with pytest.raises(CaseFileError, match="no such file"):
        load_case(tmp_path / "nope.toml")
    with pytest.raises(CaseFileError, match="no such file"):
        load_case("nope.toml")


def test_toml_syntax_error_has_line(tmp_path):
    message = error_of(tmp_path, 'plant = "auv"\nx0 = [0, 0\ndt = 0.1\n')
    assert "invalid TOML" in message
    assert "line 2" in message or "line 3" in message


def test_unknown_plant_lists_known(tmp_path):
    message = error_of(tmp_path, 'plant = "auvv"\n')
    assert "line 1: plant: unknown plant 'auvv'" in message
    assert "auv" in message.split("known:")[1]


def test_unknown_base(tmp_path):
    message = error_of(tmp_path, '\nbase = "nope"\n')
    assert "line 2: base:" in message and "'nope'" in message


def test_unknown_keys_suggest(tmp_path):
    message = error_of(tmp_path, 'base = "auv"\nhorizn = 10\n[targets]\nsetling = 3\n')
    assert "line 2: horizn: unknown key (did you mean 'horizon'?)" in message
    assert "line 4: targets.setling: unknown target (did you mean 'settling'?)" in message


def test_unknown_param(tmp_path):
    message = error_of(tmp_path, 'base = "auv"\n[params]\nmu = 3\n')
    assert "line 3: params.mu: not a parameter of plant 'auv' (did you mean 'mu1'?)" in message


#: One edit of FULL each, and the words its error must contain: the file's line, the key
#: and the value that is wrong.
EDITS = [
    pytest.param(
        "dt = 0.01", "dt = -0.01",
        ["line 10: dt: Input should be greater than 0 (got -0.01)"],
        id="bad_value_names_key_line_and_value",
    ),
    pytest.param(
        "reference = 5.0", 'reference = "high"',
        ["line 6: reference:", "'high'"],
        id="wrong_type_names_key",
    ),
    pytest.param(
        "mse = 0.5", "mse = 0",
        ["line 17: targets.mse: Input should be greater than 0 (got 0)"],
        id="nested_target_error",
    ),
    pytest.param(
        "effort = 0.1\n", "",
        ["line 16: targets.effort: Field required"],
        id="missing_target_points_at_table",
    ),
    pytest.param(
        "limits = [-0.5, 0.5]", "limits = [0.5, -0.5]",
        ["line 9: limits: lower limit 0.5 must be below upper limit -0.5"],
        id="limits_order",
    ),
    pytest.param(
        "x0 = [0.0, 0.0, 0.0]", "x0 = [0.0, 0.0]",
        ["line 7: x0 has 2 values but plant 'auv' has 3 states (q, theta, z)"],
        id="shape_against_plant",
    ),
    pytest.param(
        'output = "z"', 'output = "depth"',
        ["line 5: output: 'depth' is not one of plant 'auv''s states (q, theta, z)"],
        id="unknown_channel_name",
    ),
    pytest.param(
        'output = "z"', "output = 3",
        ["line 5: output = 3 is out of range"],
        id="channel_index_out_of_range",
    ),
]


@pytest.mark.parametrize(("old", "new", "expected"), EDITS)
def test_an_error_names_the_line_key_and_value(tmp_path, old, new, expected):
    message = error_of(tmp_path, FULL.replace(old, new))
    for words in expected:
        assert words in message


def test_missing_plant(tmp_path):
    message = error_of(tmp_path, 'reference = 1.0\n')
    assert "plant: missing" in message


def test_several_problems_reported_at_once(tmp_path):
    text = FULL.replace("dt = 0.01", "dt = 0").replace("horizon = 20", "horizon = -1")
    with pytest.raises(CaseFileError) as info:
        load_case(write(tmp_path, text))
    err = info.value
    assert len(err.problems) == 2
    assert isinstance(err, ValueError)  # callers may treat it as a validation error


def test_parse_case_is_a_case():
    assert isinstance(parse_case(FULL), Case)
