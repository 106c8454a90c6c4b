"""Bench columns: method specs like `rules[buffer=5]`, aliases, sweeps, the paper's keys.

A method spec is a registered meta-optimiser name with options in brackets:
`llm[model=deepseek/deepseek-chat,buffer=2,prompt=xml]`. Options go to the
meta-optimiser's factory (`prompt` is llm's `prompt_format`), except two that shape the
run around it:

- `inner=NAME`: the inner optimiser (default `ga`);
- `max_attempts=N`: this column's attempt cap, overriding `--max-attempts`.

Aliases name the baselines: `regular` is `fixed[preset=regular]`, the paper's Regular GA;
`de` is one run of scipy's differential evolution on the gains (inner `de`, no meta
level) with scipy's default population of 45, equal weights, the Regular GA's bounds and
its simulation budget (88 generations: 4005 simulations against the GA's 4010). A sweep
(`buffer=1,2,3`) expands every method into one column per value.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from metatune import config
from metatune.case import GAConfig

_DE_BASELINE = GAConfig.manual_init(config.DE_BASELINE_GENERATIONS).model_copy(
    update={"population": config.DE_BASELINE_POPULATION})
#: Alias -> (meta-optimiser, options) for the paper's baselines and the direct DE baseline.
ALIASES: dict[str, tuple[str, dict[str, Any]]] = {
    "regular": ("fixed", {"preset": "regular"}),
    "de": ("fixed", {"config": _DE_BASELINE.model_dump(), "inner": "de"}),
}
#: The paper's three methods, the bench's default columns.
DEFAULT_METHODS: tuple[str, ...] = ("regular", "cascade", "rules")
#: Short option names of the method specs -> the factory's keyword (the paper's names).
OPTION_NAMES: dict[str, dict[str, str]] = {"llm": {"prompt": "prompt_format"}}
#: A method's attempt cap when neither its spec nor --max-attempts sets one: K_max for
#: all, except the cascade, which the paper ran under its own cap of pop x gen outer
#: evaluations (see config.CASCADE_MAX_EVALUATIONS).
DEFAULT_MAX_ATTEMPTS: dict[str, int] = {"cascade": config.CASCADE_MAX_EVALUATIONS}

_SPEC = re.compile(r"^\s*([A-Za-z_][\w.\-]*)\s*(?:\[(.*)\])?\s*$", re.DOTALL)


class MethodSpec(BaseModel):
    """One bench column: a meta-optimiser, its options, and how the run is shaped."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    label: str
    name: str = Field(description="as written: a meta-optimiser or an alias")
    given: dict[str, Any] = Field(default_factory=dict, description="options as written")
    meta: str
    options: dict[str, Any] = {}
    inner: str = "ga"
    max_attempts: int | None = None

    def attempt_cap(self, default: int | None) -> int:
        """The attempt cap of this column's runs, given the bench's --max-attempts."""
        if self.max_attempts is not None:
            return self.max_attempts
        if default is not None:
            return default
        return DEFAULT_MAX_ATTEMPTS.get(self.meta, config.MAX_ATTEMPTS)

    def paper_key(self) -> str | None:
        """The key of this column in the paper's results, if the paper ran it."""
        if self.inner != "ga" or self.max_attempts is not None:
            return None
        opts = self.options
        if self.meta == "fixed" and opts in ({}, {"preset": "regular"}):
            return "regular_ga"
        if self.meta == "cascade" and not opts:
            return "cascade_ga"
        if self.meta == "llm":  # model, prompt and buffer variants: the paper's sensitivity study
            if opts.get("context") == "aware":
                return "ga_agent_plus_llm_init" if opts.get("init") == "llm" \
                    else "ga_agent_plus_manual"
            return "ga_agent"
        return None


def parse_value(text: str) -> Any:
    """An option value: int, float, true/false, none, else the string itself."""
    t = text.strip()
    low = t.lower()
    if low in ("true", "false"):
        return low == "true"
    if low in ("none", "null"):
        return None
    for kind in (int, float):
        try:
            return kind(t)
        except ValueError:
            pass
    return t


def _split(text: str) -> list[str]:
    """Split on commas outside brackets."""
    parts, depth, current = [], 0, ""
    for ch in text:
        if ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
            if depth < 0:
                raise ValueError(f"unbalanced ']' in {text!r}")
        if ch == "," and depth == 0:
            parts.append(current)
            current = ""
        else:
            current += ch
    if depth:
        raise ValueError(f"unbalanced '[' in {text!r}")
    parts.append(current)
    return [p.strip() for p in parts if p.strip()]


def _format(value: Any) -> str:
    return str(value).lower() if isinstance(value, bool) else str(value)


def _label(name: str, options: Mapping[str, Any]) -> str:
    if not options:
        return name
    return f"{name}[{','.join(f'{k}={_format(v)}' for k, v in options.items())}]"


def parse_method(text: str) -> MethodSpec:
    """`name[key=value,...]` -> MethodSpec (aliases resolved, the label as written)."""
    match = _SPEC.match(text)
    if not match:
        raise ValueError(f"method {text!r} is not NAME or NAME[key=value,...]")
    name, body = match.group(1), match.group(2)
    given: dict[str, Any] = {}
    for item in _split(body or ""):
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"method {text!r}: option {item!r} is not key=value")
        if key.strip() in given:
            raise ValueError(f"method {text!r}: option {key.strip()!r} is given twice")
        given[key.strip()] = parse_value(value)
    return _spec(name, given)


def _spec(name: str, given: Mapping[str, Any]) -> MethodSpec:
    """Resolve an alias, rename short options and split off the run options."""
    label = _label(name, given)
    meta, options = name, {}
    if name in ALIASES:
        meta, alias_options = ALIASES[name]
        options.update(alias_options)
    renames = OPTION_NAMES.get(meta, {})
    options.update({renames.get(k, k): v for k, v in given.items()})
    inner = options.pop("inner", "ga")
    max_attempts = options.pop("max_attempts", None)
    if not isinstance(inner, str):
        raise ValueError(f"method {label!r}: inner must be an inner optimiser's name")
    if max_attempts is not None and (type(max_attempts) is not int or max_attempts < 1):
        raise ValueError(f"method {label!r}: max_attempts must be a positive integer "
                         f"(got {max_attempts!r})")
    return MethodSpec(label=label, name=name, given=dict(given), meta=meta,
                      options=options, inner=inner, max_attempts=max_attempts)


def parse_methods(text: str | Sequence[str]) -> list[MethodSpec]:
    """A comma-separated list of method specs (or a list of them)."""
    items = _split(text) if isinstance(text, str) else [s for t in text for s in _split(t)]
    specs = [parse_method(item) for item in items]
    labels = [s.label for s in specs]
    duplicates = sorted({x for x in labels if labels.count(x) > 1})
    if duplicates:
        raise ValueError(f"method {duplicates[0]!r} is given twice")
    return specs


def parse_sweep(text: str) -> tuple[str, list[Any]]:
    """`key=v1,v2,...` -> (key, values)."""
    key, sep, values = text.partition("=")
    items = [v for v in (x.strip() for x in values.split(",")) if v]
    if not sep or not key.strip() or not items:
        raise ValueError(f"sweep {text!r} is not key=value1,value2,...")
    return key.strip(), [parse_value(v) for v in items]


def expand_sweeps(specs: Iterable[MethodSpec],
                  sweeps: Sequence[tuple[str, list[Any]]]) -> list[MethodSpec]:
    """Every method once per combination of the swept values (a value set in a method's
    own spec is overridden by the sweep)."""
    specs = list(specs)
    if not sweeps:
        return specs
    out = []
    for spec in specs:
        for combo in itertools.product(*(values for _key, values in sweeps)):
            merged = {**spec.given, **dict(zip((key for key, _v in sweeps), combo, strict=True))}
            out.append(_spec(spec.name, merged))
    return out


def parse_seeds(text: str) -> list[int]:
    """`0-4`, `0,1,2` or a mix (`0-2,7`) -> sorted distinct seeds."""
    seeds: set[int] = set()
    for item in (x.strip() for x in text.split(",")):
        if not item:
            continue
        lo, sep, hi = item.partition("-")
        try:
            if sep:
                a, b = int(lo), int(hi)
                if b < a:
                    raise ValueError
                seeds.update(range(a, b + 1))
            else:
                seeds.add(int(item))
        except ValueError:
            raise ValueError(f"seeds {text!r}: {item!r} is not N or N-M with N <= M "
                             f"(non-negative integers)") from None
    if not seeds or min(seeds) < 0:
        raise ValueError(f"seeds {text!r}: give non-negative integers, e.g. 0-4 or 0,1,2")
    return sorted(seeds)
