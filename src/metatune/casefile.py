"""Case files: a case study written as TOML, and back.

A case file names a registered plant and sets the control task::

    name = "auv_deep"
    plant = "auv"
    description = "AUV, a 5 m depth step"
    input = "delta_s"          # an index (0) or the plant's name for the channel
    output = "z"               # an index (2) or the plant's name for the state
    reference = 5.0
    x0 = [0.0, 0.0, 0.0]
    trim = [0.0]
    limits = [-0.5, 0.5]
    dt = 0.01
    horizon = 20.0

    [params]                   # overrides of the plant's default parameters
    mu1 = 18.0

    [targets]
    mse = 0.5
    settling = 3.0
    overshoot = 5.0
    effort = 0.1

With ``base = "auv"`` the file starts from a registered case study and only the keys it
sets change (``[params]`` and ``[targets]`` are merged key by key). Without ``name`` the
case is named after the file. Every problem is reported as a `CaseFileError` whose
message names the file, the line, the key and the value that are wrong.

`dump_case` writes the TOML that `load_case` reads back to an equal `Case`.
"""

from __future__ import annotations

import difflib
import json
import math
import re
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from metatune import plugins
from metatune.case import METRIC_NAMES, Case
from metatune.plant import Plant

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = ["CASE_KEYS", "CaseFileError", "dump_case", "load_case", "parse_case"]

#: Keys a case file may set at the top level ("base" is the file's own, not the Case's).
CASE_KEYS: tuple[str, ...] = (*Case.model_fields, "base")
_TABLES = ("params", "targets")


class CaseFileError(ValueError):
    """A case file that cannot be read or does not describe a valid case study.

    `source` is the file (or "<string>"), `problems` the individual messages, each
    already prefixed with the line and key it is about.
    """

    def __init__(self, source: str, problems: list[str]) -> None:
        self.source = source
        self.problems = problems
        super().__init__(f"{source}: " + "; ".join(problems))


def load_case(path_or_name: str | Path) -> Case:
    """A case study from a registered name or a TOML case file.

    A `Path`, a string ending in ``.toml`` or holding a path separator is read as a file;
    any other string is a registered name, or else an existing file of that name
    (`plugins.UnknownNameError` when it is neither).
    """
    name = str(path_or_name)
    if isinstance(path_or_name, Path) or _looks_like_path(name) or (
        name not in plugins.registry().cases and Path(name).is_file()
    ):
        path = Path(path_or_name)
        if not path.is_file():
            raise CaseFileError(str(path), ["no such file"])
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise CaseFileError(str(path), [f"cannot be read: {exc}"]) from exc
        return parse_case(text, source=str(path), default_name=_name_from_stem(path.stem))
    try:
        return plugins.get_case(name)
    except plugins.UnknownNameError as exc:
        raise plugins.UnknownNameError(f"{exc} (nor is there a case file {name!r})") from None


def _looks_like_path(text: str) -> bool:
    return text.endswith(".toml") or "/" in text or "\\" in text


def _name_from_stem(stem: str) -> str:
    name = re.sub(r"[^A-Za-z0-9_.\-]+", "_", stem).strip("_")
    return name or "case"


def parse_case(text: str, *, source: str = "<string>", default_name: str | None = None) -> Case:
    """A case study from the text of a case file; `source` names it in error messages."""
    lines = _KeyLines(text)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseFileError(source, [f"invalid TOML: {exc}"]) from None

    problems = _unknown_keys(data, lines)
    if problems:
        raise CaseFileError(source, problems)

    base_name = data.pop("base", None)
    merged: dict[str, Any] = {}
    if base_name is not None:
        if not isinstance(base_name, str):
            raise CaseFileError(source, [f"{lines.at('base')}base: must be the name of a "
                                         f"registered case study (got {base_name!r})"])
        try:
            base = plugins.get_case(base_name)
        except plugins.UnknownNameError as exc:
            raise CaseFileError(source, [f"{lines.at('base')}base: {exc}"]) from None
        merged = base.model_dump()
        for table in _TABLES:
            if isinstance(data.get(table), Mapping):
                data[table] = {**merged[table], **data[table]}
    merged.update(data)
    if "name" not in data and default_name is not None:
        merged["name"] = default_name  # a variant of a base case is not that case

    plant_name = merged.get("plant")
    if plant_name is None:
        raise CaseFileError(source, ["plant: missing; name a registered plant "
                                     f"(known: {_known('plants')}), or set base"])
    if not isinstance(plant_name, str):
        raise CaseFileError(source, [f"{lines.at('plant')}plant: must be a plant name "
                                     f"(got {plant_name!r})"])
    try:
        plant = plugins.get_plant(plant_name)
    except plugins.UnknownNameError:
        raise CaseFileError(source, [f"{lines.at('plant')}plant: unknown plant {plant_name!r}; "
                                     f"known: {_known('plants')}"]) from None

    problems = _check_against_plant(merged, plant, lines)
    if problems:
        raise CaseFileError(source, problems)
    try:
        return Case.model_validate(merged, context={"plant": plant})
    except ValidationError as exc:
        raise CaseFileError(source, _validation_problems(exc, merged, lines)) from None


def _known(kind: str) -> str:
    return ", ".join(sorted(getattr(plugins.registry(), kind))) or "none"


def _unknown_keys(data: Mapping[str, Any], lines: _KeyLines) -> list[str]:
    problems = []
    for key in data:
        if key not in CASE_KEYS:
            problems.append(f"{lines.at(key)}{key}: unknown key{_did_you_mean(key, CASE_KEYS)}; "
                            f"allowed: {', '.join(CASE_KEYS)}")
    targets = data.get("targets")
    if isinstance(targets, Mapping):
        for key in targets:
            if key not in METRIC_NAMES:
                problems.append(
                    f"{lines.at(key, 'targets')}targets.{key}: unknown target"
                    f"{_did_you_mean(key, METRIC_NAMES)}; allowed: {', '.join(METRIC_NAMES)}"
                )
    return problems


def _did_you_mean(key: str, allowed: tuple[str, ...]) -> str:
    close = difflib.get_close_matches(key, allowed, n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _check_against_plant(data: dict[str, Any], plant: Plant, lines: _KeyLines) -> list[str]:
    """Resolve `input`/`output` given by name ("delta_s", "z") to the plant's channel
    indices, in place, and check the `[params]` keys against the plant's parameters."""
    problems = []
    for key, names, kind in (("input", plant.inputs, "inputs"), ("output", plant.states, "states")):
        value = data.get(key)
        if isinstance(value, str):
            if value in names:
                data[key] = names.index(value)
            else:
                problems.append(
                    f"{lines.at(key)}{key}: {value!r} is not one of plant {plant.name!r}'s "
                    f"{kind} ({', '.join(names)})"
                )
    params = data.get("params")
    if isinstance(params, Mapping):
        for key in params:
            if key not in plant.params:
                problems.append(
                    f"{lines.at(key, 'params')}params.{key}: not a parameter of plant "
                    f"{plant.name!r}{_did_you_mean(key, tuple(plant.params))}; it has: "
                    f"{', '.join(plant.params) or 'none'}"
                )
    return problems


def _validation_problems(
    exc: ValidationError, data: Mapping[str, Any], lines: _KeyLines
) -> list[str]:
    """'line N: key: message (got value)' for each pydantic error."""
    problems = []
    for err in exc.errors():
        loc = [str(p) for p in err["loc"]]
        msg = err["msg"].removeprefix("Value error, ")
        if not loc:  # a model-level check; its message starts with the key it is about
            first = re.match(r"[A-Za-z_0-9]+", msg)
            key = first.group(0) if first and first.group(0) in data else None
            problems.append(f"{lines.at(key) if key else ''}{msg}")
            continue
        table = loc[0] if loc[0] in _TABLES and len(loc) > 1 else None
        where = (lines.at(loc[1], table) or lines.table(table)) if table else lines.at(loc[0])
        got = err.get("input")
        shown = "" if err["type"] == "missing" else f" (got {_short(got)})"
        problems.append(f"{where}{'.'.join(loc)}: {msg}{shown}")
    return problems


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


class _KeyLines:
    """Line numbers of `key = ...` assignments, per table, for error messages."""

    _HEADER = re.compile(r"^\s*\[\s*([A-Za-z0-9_.\-\"' ]+?)\s*\]\s*(#.*)?$")
    _ASSIGN = re.compile(r"^\s*(\"[^\"]*\"|'[^']*'|[A-Za-z0-9_\-]+)\s*=")

    def __init__(self, text: str) -> None:
        self._lines: dict[tuple[str | None, str], int] = {}
        self._headers: dict[str, int] = {}
        table: str | None = None
        for number, line in enumerate(text.splitlines(), start=1):
            header = self._HEADER.match(line)
            if header:
                table = header.group(1).strip("\"'")
                self._headers.setdefault(table, number)
                continue
            assign = self._ASSIGN.match(line)
            if assign:
                self._lines.setdefault((table, assign.group(1).strip("\"'")), number)

    def at(self, key: str, table: str | None = None) -> str:
        """'line N: ' for `key` in `table` (None: top level), or '' when not in the file."""
        number = self._lines.get((table, key))
        return f"line {number}: " if number else ""

    def table(self, table: str) -> str:
        """'line N: ' for the header of `table`, or ''."""
        number = self._headers.get(table)
        return f"line {number}: " if number else ""


# --------------------------------------------------------------------------- writing


def dump_case(case: Case, *, plant: Plant | None = None) -> str:
    """The case study as a case file that `load_case` reads back to an equal `Case`.

    Channel indices are annotated with the plant's channel names when the plant is
    registered (or given).
    """
    if plant is None:
        try:
            plant = plugins.get_plant(case.plant)
        except (plugins.UnknownNameError, plugins.PluginError):
            plant = None

    def channel(index: int, names: tuple[str, ...] | None) -> str:
        if names is not None and index < len(names):
            return f"{index}  # {names[index]}"
        return str(index)

    out = [
        f"# metatune case study {case.name!r}; try `metatune simulate FILE --gains KP KI KD`",
        f"name = {_toml_str(case.name)}",
        f"plant = {_toml_str(case.plant)}",
    ]
    if case.description:
        out.append(f"description = {_toml_str(case.description)}")
    if case.objective:
        out.append(f"objective = {_toml_str(case.objective)}")
    out += [
        f"input = {channel(case.input, plant.inputs if plant else None)}",
        f"output = {channel(case.output, plant.states if plant else None)}",
        f"reference = {_toml_float(case.reference)}",
        f"x0 = {_toml_array(case.x0)}"
        + (f"  # {', '.join(plant.states)}" if plant else ""),
        f"trim = {_toml_array(case.trim)}"
        + (f"  # {', '.join(plant.inputs)}" if plant else ""),
        f"limits = {_toml_array(case.limits)}",
        f"dt = {_toml_float(case.dt)}",
        f"horizon = {_toml_float(case.horizon)}",
    ]
    if case.params:
        out += ["", "[params]"]
        out += [f"{_toml_key(k)} = {_toml_float(v)}" for k, v in case.params.items()]
    out += ["", "[targets]"]
    out += [f"{k} = {_toml_float(getattr(case.targets, k))}" for k in METRIC_NAMES]
    return "\n".join(out) + "\n"


def _toml_str(text: str) -> str:
    # JSON's string escapes are a subset of TOML basic strings'.
    return json.dumps(text, ensure_ascii=False)


def _toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_\-]+", key) else _toml_str(key)


def _toml_float(value: float) -> str:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"cannot write the non-finite number {value} to a case file")
    return repr(value)  # shortest text that reads back to the same float


def _toml_array(values: tuple[float, ...]) -> str:
    return "[" + ", ".join(_toml_float(v) for v in values) + "]"
