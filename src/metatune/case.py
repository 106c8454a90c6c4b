"""The models at metatune's boundaries: case studies, targets, metrics, gains, GA configs.

Everything that crosses a boundary (a TOML file, the CLI, an LLM answer, a plugin) is
validated here, so that errors name the field that is wrong. The hot loops never see
these models: they take plain float64 arrays.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from metatune import config

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
METRIC_NAMES: tuple[str, ...] = ("mse", "settling", "overshoot", "effort")
GAIN_NAMES: tuple[str, ...] = ("kp", "ki", "kd")
#: How tables, prompts and messages write each gain (report.py has a LaTeX variant).
GAIN_LABELS: dict[str, str] = {"kp": "Kp", "ki": "Ki", "kd": "Kd"}


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def format_validation_error(exc: ValidationError) -> str:
    """A pydantic error as a user reads it: one part per problem, 'field.path: message (got
    value)', joined by '; ' so that a CLI error stays on one line. A model-level problem
    (one that names its fields itself, like "x0 has 3 values but ...") has no path."""
    parts = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err["loc"])
        msg = err["msg"].removeprefix("Value error, ")
        got = err.get("input")
        shown = "" if isinstance(got, (dict, list)) or got is None else f" (got {got!r})"
        parts.append(f"{loc}: {msg}{shown}" if loc else f"{msg}{shown}")
    return "; ".join(parts)


class Targets(_Model):
    """The four fixed targets of a case study; a metric passes when achieved <= target."""

    mse: Positive
    settling: Positive = Field(description="seconds")
    overshoot: Positive = Field(description="percent")
    effort: Positive = Field(description="normalised, 0..1")

    def as_tuple(self) -> tuple[float, float, float, float]:
        return (self.mse, self.settling, self.overshoot, self.effort)


class Metrics(_Model):
    """One candidate's closed-loop metrics. A diverged candidate has no metric values."""

    mse: float | None
    settling: float | None
    overshoot: float | None
    effort: float | None
    rise_time: float | None = None
    steady_state_error: float | None = None
    diverged: bool = False

    def targeted(self) -> tuple[float, float, float, float]:
        """The four targeted metrics, +inf where diverged (so comparisons still work)."""
        if self.diverged:
            return (math.inf,) * 4
        return (self.mse, self.settling, self.overshoot, self.effort)  # type: ignore[return-value]

    def passes(self, targets: Targets) -> dict[str, bool]:
        achieved = zip(METRIC_NAMES, self.targeted(), targets.as_tuple(), strict=True)
        return {name: value <= target for name, value, target in achieved}


class Gains(_Model):
    """A PID gain vector."""

    kp: Finite
    ki: Finite
    kd: Finite

    def as_tuple(self) -> tuple[float, float, float]:
        return (self.kp, self.ki, self.kd)


class Bounds(_Model):
    """Search interval of one gain."""

    low: Annotated[float, Field(ge=-config.MAX_GAIN, le=config.MAX_GAIN, allow_inf_nan=False)]
    high: Annotated[float, Field(ge=-config.MAX_GAIN, le=config.MAX_GAIN, allow_inf_nan=False)]

    @model_validator(mode="after")
    def _ordered(self) -> Bounds:
        if not self.low < self.high:
            raise ValueError(f"low ({self.low}) must be below high ({self.high})")
        return self

    @property
    def width(self) -> float:
        return self.high - self.low


class GainBounds(_Model):
    kp: Bounds
    ki: Bounds
    kd: Bounds

    def as_arrays(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(lows, highs) in gain order."""
        b = (self.kp, self.ki, self.kd)
        return (tuple(x.low for x in b), tuple(x.high for x in b))  # type: ignore[return-value]


class Weights(_Model):
    """Fitness weights w_i of J = sum w_i * achieved_i^2."""

    mse: Annotated[float, Field(ge=0, allow_inf_nan=False)]
    settling: Annotated[float, Field(ge=0, allow_inf_nan=False)]
    overshoot: Annotated[float, Field(ge=0, allow_inf_nan=False)]
    effort: Annotated[float, Field(ge=0, allow_inf_nan=False)]

    @model_validator(mode="after")
    def _not_all_zero(self) -> Weights:
        if not any(self.as_tuple()):
            raise ValueError("at least one weight must be positive")
        return self

    def as_tuple(self) -> tuple[float, float, float, float]:
        return (self.mse, self.settling, self.overshoot, self.effort)


class GAConfig(_Model):
    """theta: what a meta-optimiser proposes for one inner GA run."""

    weights: Weights
    population: Annotated[int, Field(ge=2, le=config.MAX_POPULATION)]
    generations: Annotated[int, Field(ge=1, le=config.MAX_GENERATIONS)]
    bounds: GainBounds

    @classmethod
    def manual_init(cls, generations: int = config.MANUAL_INIT_GENERATIONS) -> GAConfig:
        """The paper's manual initialisation: pop 10, equal weights, wide bounds."""
        return cls(
            weights=Weights(mse=1.0, settling=1.0, overshoot=1.0, effort=1.0),
            population=config.MANUAL_INIT_POPULATION,
            generations=generations,
            bounds=GainBounds(
                **{
                    g: Bounds(low=lo, high=hi)
                    for g, (lo, hi) in config.MANUAL_INIT_BOUNDS.items()
                }
            ),
        )


class Case(_Model):
    """A plant with one control task.

    Validated against its plant when the plant is known: pass it in the validation
    context (`Case.model_validate(data, context={"plant": plant})`), which is what the
    registry and the TOML loader do.
    """

    name: Annotated[str, Field(min_length=1, pattern=r"^[A-Za-z0-9_.\-]+$")]
    plant: Annotated[str, Field(min_length=1)]
    params: dict[str, Finite] = Field(default_factory=dict)
    input: Annotated[int, Field(ge=0)]
    output: Annotated[int, Field(ge=0)]
    reference: Finite
    x0: tuple[Finite, ...]
    trim: tuple[Finite, ...]
    limits: tuple[Finite, Finite]
    dt: Positive
    horizon: Positive
    targets: Targets
    description: str = ""
    objective: str = ""

    @field_validator("limits")
    @classmethod
    def _limits_ordered(cls, v: tuple[float, float]) -> tuple[float, float]:
        if not v[0] < v[1]:
            raise ValueError(f"lower limit {v[0]} must be below upper limit {v[1]}")
        return v

    @model_validator(mode="after")
    def _consistent(self, info: ValidationInfo) -> Case:
        if not self.horizon > self.dt:
            raise ValueError(f"horizon ({self.horizon}) must exceed dt ({self.dt})")
        plant = (info.context or {}).get("plant") if info else None
        if plant is not None:
            check_against_plant(self, plant)
        return self

    @property
    def n_steps(self) -> int:
        """N = len(arange(0, T, dt)), the convention of case-studies.md section A."""
        return math.ceil(round(self.horizon / self.dt, 9))

    def with_changes(self, **changes: Any) -> Case:
        """A validated copy with some fields replaced."""
        return Case.model_validate({**self.model_dump(), **changes})


def check_against_plant(case: Case, plant: Any) -> None:
    """Raise ValueError naming the field when `case` does not fit `plant`."""
    ns, ni = len(plant.states), len(plant.inputs)
    if len(case.x0) != ns:
        raise ValueError(
            f"x0 has {len(case.x0)} values but plant {plant.name!r} has {ns} states "
            f"({', '.join(plant.states)})"
        )
    if len(case.trim) != ni:
        raise ValueError(
            f"trim has {len(case.trim)} values but plant {plant.name!r} has {ni} inputs "
            f"({', '.join(plant.inputs)})"
        )
    if case.input >= ni:
        raise ValueError(f"input = {case.input} is out of range: plant {plant.name!r} has inputs "
                         f"0..{ni - 1} ({', '.join(plant.inputs)})")
    if case.output >= ns:
        raise ValueError(f"output = {case.output} is out of range: plant {plant.name!r} has "
                         f"states 0..{ns - 1} ({', '.join(plant.states)})")
    unknown = sorted(set(case.params) - set(plant.params))
    if unknown:
        raise ValueError(
            f"params {unknown} are not parameters of plant {plant.name!r} "
            f"(it has: {', '.join(plant.params)})"
        )
