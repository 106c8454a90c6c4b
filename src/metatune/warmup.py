"""Warm-up for a new plant: from "I have equations" to a case file that `metatune tune` solves.

The paper's WarmUp-Agent asks an LLM for the simulation settings; this one measures them.
It linearises the plant at (x0, trim) numerically, checks the time step against
forward-Euler stability (|lambda| dt <= 2 for every eigenvalue lambda of the Jacobian),
runs an open-loop step of the controlled input, and reads the response's time scale,
direction and static gain from it. From those it suggests dt, the horizon and the four
targets, and says why for each: in the printed summary and as comments in the case file.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator

from metatune import config
from metatune.case import METRIC_NAMES, Case, Targets
from metatune.plant import Plant
from metatune.sim import simulate
from metatune.sim.metrics import settling_band

if TYPE_CHECKING:  # the LLM client only matters (and is imported) with --model
    from metatune.meta.llm.client import LLMClient, Settings


@dataclass(frozen=True)
class Note:
    """One suggested (or checked) setting and the reason for it."""

    key: str
    value: str
    reason: str


@dataclass
class WarmUp:
    """The case study the warm-up wrote, with its notes, warnings and measurements."""

    case: Case
    notes: list[Note] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    eigenvalues: np.ndarray = field(default_factory=lambda: np.zeros(0))
    time_scale: float | None = None

    def summary(self) -> str:
        """The notes and warnings as text, one per line (what `metatune init` prints)."""
        lines = [f"{n.key} = {n.value}: {n.reason}" for n in self.notes]
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)

    def to_toml(self) -> str:
        """The case file, headed by the warm-up's notes and warnings as comments."""
        from metatune.casefile import dump_case

        head = [f"# Written by `metatune init` for plant {self.case.plant!r}.", "#"]
        for note in self.notes:
            head += _wrap_comment(f"{note.key} = {note.value}: {note.reason}")
        for warning in self.warnings:
            head += _wrap_comment(f"WARNING: {warning}")
        return "\n".join(head) + "\n\n" + dump_case(self.case)


def _wrap_comment(text: str, width: int = 96) -> list[str]:
    return ["# " + line for line in textwrap.wrap(text, width - 2, subsequent_indent="  ")]


# --------------------------------------------------------------------------- linearisation


def jacobian(plant: Plant, x: Sequence[float], u: Sequence[float], params: dict | None = None,
             t: float = 0.0) -> np.ndarray:
    """df/dx at (x, u) by central differences (step scaled to each state's magnitude)."""
    p = plant.parameters(params)
    x = np.asarray(x, dtype=np.float64)
    uv = np.asarray(u, dtype=np.float64)[:, None]
    n = x.shape[0]
    jac = np.empty((n, n))
    with np.errstate(all="ignore"):
        for j in range(n):
            h = config.WARMUP_JACOBIAN_STEP * max(1.0, abs(x[j]))
            hi, lo = x.copy(), x.copy()
            hi[j] += h
            lo[j] -= h
            f_hi = np.asarray(plant.dynamics(t, hi[:, None], uv, p), dtype=np.float64).reshape(n)
            f_lo = np.asarray(plant.dynamics(t, lo[:, None], uv, p), dtype=np.float64).reshape(n)
            jac[:, j] = (f_hi - f_lo) / (2.0 * h)
    return jac


def euler_factor(eigenvalues: np.ndarray, dt: float) -> float:
    """max |lambda| dt; forward Euler is unstable for that mode when it exceeds 2."""
    return float(np.max(np.abs(eigenvalues)) * dt) if eigenvalues.size else 0.0


def nice_floor(value: float) -> float:
    """The largest 1-2-5 number (..., 0.01, 0.02, 0.05, 0.1, ...) not above `value`."""
    exp = math.floor(math.log10(value))
    for mantissa in (5.0, 2.0, 1.0):
        candidate = mantissa * 10.0**exp
        if candidate <= value * (1 + 1e-9):
            return float(f"{candidate:.12g}")
    return float(f"{10.0 ** (exp - 1) * 5:.12g}")


def _ceil2(value: float) -> float:
    """`value` rounded up to two significant digits."""
    exp = math.floor(math.log10(value)) - 1
    return float(f"{math.ceil(value / 10.0**exp - 1e-9) * 10.0**exp:.12g}")


def _round2(value: float) -> float:
    """Two significant digits: a target should look chosen, not computed."""
    return float(f"{value:.2g}")


# --------------------------------------------------------------------------- the warm-up


def _channel(value: int | str, names: tuple[str, ...], kind: str, plant: str) -> int:
    """A channel given by name or index, as its index."""
    what = "input" if kind == "input" else "state"
    if isinstance(value, str) and not value.lstrip("-").isdigit():
        if value not in names:
            raise ValueError(f"{kind} {value!r}: plant {plant!r} has no {what} of that name "
                             f"(its {what}s: {', '.join(names)})")
        return names.index(value)
    index = int(value)
    if not 0 <= index < len(names):
        raise ValueError(f"{kind} {index} is out of range: plant {plant!r} has {what}s "
                         f"0..{len(names) - 1} ({', '.join(names)})")
    return index


def _vector(values: Sequence[float] | None, n: int, what: str,
            names: tuple[str, ...]) -> tuple[float, ...]:
    if values is None:
        return (0.0,) * n
    if len(values) != n:
        raise ValueError(f"{what} needs {n} values ({', '.join(names)}), got {len(values)}")
    return tuple(float(v) for v in values)


def warm_up(
    plant: Plant,
    *,
    reference: float,
    input: int | str,
    output: int | str,
    limits: tuple[float, float] | None = None,
    x0: Sequence[float] | None = None,
    trim: Sequence[float] | None = None,
    dt: float | None = None,
    horizon: float | None = None,
    targets: Targets | None = None,
    name: str | None = None,
    params: dict[str, float] | None = None,
    description: str = "",
    objective: str = "",
) -> WarmUp:
    """Measure `plant` around (x0, trim) and suggest a case study for the given task.

    Settings passed in are kept (and checked); the others are suggested. Every
    suggestion and every problem found is recorded as a `Note` or a warning.
    """
    i_in = _channel(input, plant.inputs, "input", plant.name)
    i_out = _channel(output, plant.states, "output", plant.name)
    x0 = _vector(x0, len(plant.states), "x0", plant.states)
    trim = _vector(trim, len(plant.inputs), "trim", plant.inputs)
    notes: list[Note] = []
    warnings: list[str] = []

    if limits is None:
        half = config.WARMUP_DEFAULT_LIMIT * max(1.0, 2.0 * abs(trim[i_in]))
        limits = (-half, half)
        notes.append(Note("limits", f"[{-half:g}, {half:g}]", "no limits given, so a "
                          "symmetric range was assumed; set your actuator's real limits"))
    limits = (float(limits[0]), float(limits[1]))
    if not limits[0] < limits[1]:
        raise ValueError(f"limits: the lower limit {limits[0]} must be below the upper "
                         f"limit {limits[1]}")

    eig = np.linalg.eigvals(jacobian(plant, x0, trim, params))
    if not np.isfinite(eig).all():
        warnings.append("the Jacobian at x0 and trim is not finite (a square root or division "
                        "at zero?); dt could not be checked against Euler stability")
        eig = np.zeros(0)
    fastest = float(np.max(np.abs(eig))) if eig.size else 0.0
    eig_text = ", ".join(_complex(v) for v in eig)

    stable_dt = (nice_floor(config.WARMUP_EULER_TARGET / fastest)
                 if fastest > config.WARMUP_EIG_ZERO else None)
    given_dt = dt
    if given_dt is not None:
        factor = euler_factor(eig, given_dt)
        if factor > config.WARMUP_EULER_LIMIT:
            warnings.append(f"dt = {given_dt:g} is unstable for forward Euler: the fastest mode "
                            f"has |lambda| = {fastest:.3g} 1/s, so |lambda| dt = {factor:.3g} > 2 "
                            f"and the simulation will blow up; dt must be below "
                            f"{2.0 / fastest:.3g} (2 / |lambda|), and dt = {stable_dt:g} leaves "
                            f"room for the faster closed loop (the open-loop probe used it)")
        else:
            notes.append(Note("dt", f"{given_dt:g}", f"given; |lambda| dt = {factor:.2g} <= 2 "
                              "for every mode of the linearisation, so forward Euler is stable"))
    probe_dt = given_dt or stable_dt or config.WARMUP_DEFAULT_DT
    if stable_dt is not None and euler_factor(eig, probe_dt) > config.WARMUP_EULER_LIMIT:
        probe_dt = stable_dt  # measure the plant, not the blow-up
    probe = _Probe.run(plant, params, i_in, i_out, x0, trim, limits, reference, probe_dt, eig)
    warnings += probe.warnings
    tau = probe.time_scale
    if horizon is None:
        horizon = _ceil2(max(config.WARMUP_HORIZON_FACTOR * tau, 100 * probe_dt))
        notes.append(Note("horizon", f"{horizon:g}", f"{probe.explanation}; the horizon is "
                          f"about {config.WARMUP_HORIZON_FACTOR:g} times that time scale"))
    elif horizon <= probe_dt:
        raise ValueError(f"horizon ({horizon}) must exceed dt ({probe_dt})")
    dt = given_dt
    if dt is None:
        fine = nice_floor(horizon / config.WARMUP_MIN_STEPS)
        dt = min(stable_dt or fine, fine)
        if stable_dt is not None and stable_dt <= fine:
            why = (f"the fastest mode of the linearisation at x0 and trim has |lambda| = "
                   f"{fastest:.3g} 1/s (eigenvalues: {eig_text}); forward Euler needs "
                   f"|lambda| dt <= 2, and this dt gives {fastest * dt:.2g}, leaving room "
                   "for the faster closed loop")
        else:
            why = (f"at least {config.WARMUP_MIN_STEPS} steps over the horizon, to resolve "
                   f"the response (eigenvalues: {eig_text or 'none'}; |lambda| dt = "
                   f"{euler_factor(eig, dt):.2g} <= 2, so forward Euler is stable)")
        at = 1 if notes and notes[0].key == "limits" else 0
        notes.insert(at, Note("dt", f"{dt:g}", why))
    drift = probe.drift(horizon)
    if drift > settling_band(reference):
        warnings.append(f"x0 and trim are not an equilibrium: with the input held at trim the "
                        f"output drifts by {drift:.3g} within the horizon; the controller "
                        "will have to hold it there too")

    if targets is None:
        targets = _suggest_targets(notes, reference, x0[i_out], trim[i_in], limits, horizon,
                                   tau, probe.static_gain)
    else:
        notes.append(Note("targets", ", ".join(f"{getattr(targets, k):g}" for k in METRIC_NAMES),
                          "given (MSE, settling s, overshoot %, effort)"))

    case = Case.model_validate(
        {
            "name": name or f"{plant.name}_{plant.states[i_out]}",
            "plant": plant.name,
            "params": dict(params or {}),
            "input": i_in,
            "output": i_out,
            "reference": float(reference),
            "x0": x0,
            "trim": trim,
            "limits": limits,
            "dt": float(dt),
            "horizon": float(horizon),
            "targets": targets,
            "description": description or f"{plant.states[i_out]} to {reference:g} through "
                                          f"{plant.inputs[i_in]} (written by metatune init)",
            "objective": objective,
        },
        context={"plant": plant},
    )
    return WarmUp(case=case, notes=notes, warnings=warnings, eigenvalues=eig, time_scale=tau)


def _complex(v: complex) -> str:
    if abs(v.imag) < 1e-12:
        return f"{v.real:.3g}"
    return f"{v.real:.3g}{v.imag:+.3g}j"


def _suggest_targets(notes: list[Note], reference: float, y0: float, trim_in: float,
                     limits: tuple[float, float], horizon: float, tau: float,
                     static_gain: float | None) -> Targets:
    distance = abs(reference - y0)
    settling = _round2(min(config.WARMUP_SETTLING_FACTOR * tau, 0.5 * horizon))
    notes.append(Note("targets.settling", f"{settling:g}", f"{config.WARMUP_SETTLING_FACTOR:g} "
                      f"times the open-loop time scale of {tau:.3g} s (at most half the "
                      "horizon): the plant alone needs about 4 time scales to come within 2 %, "
                      "so this asks the loop to be a few times faster"))
    if distance > 0:
        mse = _round2(distance**2 * settling / (2.0 * horizon))
        why = (f"a first-order approach to r over the settling time gives about "
               f"|r - y0|^2 ts / (8 T) = {distance**2 * settling / (8 * horizon):.2g}; "
               "the target allows four times that")
    else:
        mse = _round2((settling_band(reference)) ** 2)
        why = "r equals the initial output, so only holding it is asked: the square of the band"
    notes.append(Note("targets.mse", f"{mse:g}", why))
    overshoot = config.WARMUP_OVERSHOOT
    notes.append(Note("targets.overshoot", f"{overshoot:g}", "the usual 5 % of a well-damped "
                      "loop; lower it if the plant must not pass the reference"))
    scale = max(abs(limits[0]), abs(limits[1]))
    if static_gain:
        u_ss = trim_in + (reference - y0) / static_gain
        source = (f"holding r needs about u = {u_ss:.3g} (open-loop static gain "
                  f"{static_gain:.3g} per unit input)")
    else:
        u_ss = trim_in
        source = (f"the open-loop response does not settle (an integrator, or lightly "
                  f"damped or unstable), so the trim u = {u_ss:.3g} is taken as the input "
                  "that holds r")
    effort = _round2(min(1.0, 1.5 * abs(u_ss) / scale + config.WARMUP_EFFORT_MARGIN))
    notes.append(Note("targets.effort", f"{effort:g}", f"{source}, which is "
                      f"{abs(u_ss) / scale:.2g} of the largest limit; the target leaves 50 % "
                      f"and {config.WARMUP_EFFORT_MARGIN:g} for the transient"))
    return Targets(mse=mse, settling=settling, overshoot=overshoot, effort=effort)


@dataclass
class _Probe:
    """The open-loop step of the controlled input, and what it says about the plant."""

    time_scale: float
    explanation: str
    static_gain: float | None
    warnings: list[str]
    base: np.ndarray
    y0: float
    dt: float

    def drift(self, horizon: float) -> float:
        """How far the output wanders within `horizon` with the input held at trim."""
        head = self.base[: max(1, round(horizon / self.dt))]
        return float(np.max(np.abs(head - self.y0))) if head.size else 0.0

    @classmethod
    def run(cls, plant: Plant, params: dict | None, i_in: int, i_out: int, x0: tuple,
            trim: tuple, limits: tuple[float, float], reference: float, dt: float,
            eig: np.ndarray) -> _Probe:
        slow = np.abs(eig[np.abs(eig) > config.WARMUP_EIG_ZERO]) if eig.size else eig
        window = (config.WARMUP_PROBE_SPAN / float(slow.min()) if slow.size
                  else config.WARMUP_PROBE_MIN_STEPS * dt)
        window = float(np.clip(window, config.WARMUP_PROBE_MIN_STEPS * dt,
                               config.WARMUP_PROBE_MAX_STEPS * dt))
        span = config.WARMUP_STEP_FRACTION * (limits[1] - limits[0])
        direction = 1.0 if reference >= x0[i_out] else -1.0
        base_u = float(np.clip(trim[i_in], *limits))
        step_u = float(np.clip(base_u + direction * span, *limits))
        if step_u == base_u:  # the trim sits on the limit in that direction
            step_u = float(np.clip(base_u - direction * span, *limits))
        du = step_u - base_u

        def held_case(u_hold: float) -> Case:
            held = list(trim)
            held[i_in] = u_hold
            return Case.model_validate({
                "name": "warmup_probe", "plant": plant.name, "params": dict(params or {}),
                "input": i_in, "output": i_out, "reference": float(reference), "x0": x0,
                "trim": tuple(held), "limits": limits, "dt": dt, "horizon": window,
                "targets": {"mse": 1.0, "settling": 1.0, "overshoot": 1.0, "effort": 1.0},
            })

        zero = (0.0, 0.0, 0.0)
        probe = held_case(step_u)
        base = simulate(held_case(base_u), zero, plant=plant).y
        stepped = simulate(probe, zero, plant=plant).y
        n = min(base.size, stepped.size)
        warnings: list[str] = []
        if n < probe.n_steps:
            warnings.append(f"the open-loop response diverged after {n * dt:.3g} s (the plant "
                            "is open-loop unstable here, or dt is too large)")
        s = stepped[:n] - base[:n]
        t = (np.arange(n) + 1) * dt
        need = abs(reference - x0[i_out])

        def done(tau: float, why: str, gain: float | None) -> _Probe:
            return cls(tau, why, gain, warnings, base, float(x0[i_out]), dt)

        if n == 0 or not np.any(np.abs(s) > 0):
            warnings.append(f"the output {plant.states[i_out]} does not respond to a step of "
                            f"{plant.inputs[i_in]} within {window:.3g} s: check input and output")
            return done(window / config.WARMUP_HORIZON_FACTOR, "no open-loop response was seen",
                        None)

        final = float(s[-1])
        tail = s[int(0.8 * n):]
        settled = n == probe.n_steps and final != 0 and (
            np.ptp(tail) <= config.SETTLING_BAND * abs(final))
        if settled:
            k = int(np.argmax(np.abs(s) >= 0.632 * abs(final)))
            gain: float | None = final / du
            why = (f"an open-loop step of {plant.inputs[i_in]} by {du:+.3g} settles with a "
                   f"time constant of about {t[k]:.3g} s (63 % of its final change)")
        else:
            gain = None
            mark = need if need > 0 else float(np.max(np.abs(s)))
            reached = np.flatnonzero(np.abs(s) >= mark)
            k = int(reached[0]) if reached.size else n - 1
            why = (f"an open-loop step of {plant.inputs[i_in]} by {du:+.3g} does not settle "
                   f"(integrating, oscillating or unstable); it moves the output by "
                   f"{mark:.3g} in about {t[k]:.3g} s")
        if s[k] * du < 0:
            warnings.append(f"raising {plant.inputs[i_in]} lowers {plant.states[i_out]}: the "
                            "loop has a negative sign, so positive PID gains push the wrong "
                            "way; flip the input's sign in the plant (as cstr's qc = -u does)")
        return done(float(t[k]), why, gain)


# --------------------------------------------------------------------------- objective -> targets


class ObjectiveAnswer(BaseModel):
    """What the LLM must answer when turning a control objective into targets.

    Validated with `context={"horizon": T}`: a settling target the horizon cannot show is
    refused like any other bad value, so the LLM is told and asked again.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    targets: Targets
    reasoning: str = Field("", max_length=5000)

    @field_validator("targets")
    @classmethod
    def _settles_within_the_horizon(cls, targets: Targets, info: ValidationInfo) -> Targets:
        horizon = (info.context or {}).get("horizon")
        if horizon is not None and not targets.settling < horizon:
            raise ValueError(f"settling ({targets.settling:g} s) must be below the horizon "
                             f"({horizon:g} s)")
        return targets


_OBJECTIVE_SYSTEM = """You set the performance targets of a PID tuning task.
The closed loop is simulated over a fixed horizon; four metrics are measured over it and
each passes when achieved <= target:
- mse: mean of (y - r)^2 over the horizon (units of the output squared);
- settling: the last time (s) the output is outside a band of 2 % of |r| (0.02 when r = 0);
- overshoot: percent of the initial error |y0 - r| by which y passes r on the far side;
- effort: mean |u| divided by the largest actuator limit magnitude (0..1).
Choose targets that express the user's objective and that the measured plant can meet.
Answer with one JSON object and nothing else:
{"targets": {"mse": <float > 0>, "settling": <float > 0, below the horizon>,
 "overshoot": <float > 0>, "effort": <float > 0>}, "reasoning": "<one or two sentences>"}"""


def _objective_prompt(warm: WarmUp, plant: Plant) -> str:
    c = warm.case
    measured = "\n".join(f"- {n.key} = {n.value}: {n.reason}" for n in warm.notes)
    return (
        f"Plant {plant.name!r}: {plant.description or 'no description'}\n"
        f"States: {', '.join(plant.states)}; inputs: {', '.join(plant.inputs)}.\n"
        f"Task: drive {plant.states[c.output]} from {c.x0[c.output]:g} to r = {c.reference:g} "
        f"with {plant.inputs[c.input]} in [{c.limits[0]:g}, {c.limits[1]:g}] "
        f"(trim {c.trim[c.input]:g}); horizon {c.horizon:g} s, dt {c.dt:g} s.\n"
        f"What the warm-up measured and suggested:\n{measured}\n"
        f"The user's objective: {c.objective}"
    )


def targets_from_objective(warm: WarmUp, settings: Settings, *,
                           client: LLMClient | None = None) -> WarmUp:
    """`warm` with its targets set by an LLM from the case's objective text.

    The answer is validated by pydantic like any LLM output; an invalid one is re-queried
    with the error, up to `max_requeries` times (then LLMError). `client` defaults to one
    for `settings` without a transcript; a client given brings its own settings.
    """
    from metatune.meta.llm.answer import parse_reply
    from metatune.meta.llm.client import LLMClient, LLMConfigError
    from metatune.meta.llm.ledger import Ledger
    from metatune.meta.llm.transcript import Transcript
    from metatune.plugins import get_plant

    if not warm.case.objective:
        raise ValueError("the case has no objective text to turn into targets")
    if client is None:
        problem = settings.problem()
        if problem:
            raise LLMConfigError(problem)
        client = LLMClient(settings, ledger=Ledger(settings.model), transcript=Transcript(None))
    plant = get_plant(warm.case.plant)
    messages = [{"role": "system", "content": _OBJECTIVE_SYSTEM},
                {"role": "user", "content": _objective_prompt(warm, plant)}]
    horizon = {"horizon": warm.case.horizon}
    answer = client.query(
        messages, messages, lambda text: parse_reply(text, ObjectiveAnswer, "set of targets",
                                                     horizon),
        attempt=0, what="targets")
    cost = client.ledger.run
    t = answer.targets
    note = Note("targets", f"{t.mse:g}, {t.settling:g}, {t.overshoot:g}, {t.effort:g}",
                f"from the objective by {client.settings.model} ({cost.calls} call(s), "
                f"${cost.usd:.4f}): {answer.reasoning or 'no reasoning given'}")
    kept = [n for n in warm.notes if not n.key.startswith("targets")]
    return WarmUp(case=warm.case.with_changes(targets=t), notes=[*kept, note],
                  warnings=list(warm.warnings), eigenvalues=warm.eigenvalues,
                  time_scale=warm.time_scale)
