"""Defaults kept in one place.

Every number a user might look up ("what is the divergence penalty?", "how many
attempts by default?") lives here, so that modules import it rather than repeat it.
The values are the paper's (GA-Agent, appendix "Baseline settings") unless a comment
says otherwise.
"""

from __future__ import annotations

#: A state component beyond this magnitude (or NaN/Inf) marks a candidate as diverged.
STATE_LIMIT: float = 1e6
#: GA fitness J given to a diverged candidate (the paper returns -10,000 from PyGAD's maximiser).
DIVERGENCE_PENALTY: float = 1e4
#: Baseline cost L given to a diverged candidate (the cascade GA's outer penalty).
COST_PENALTY: float = 1e6
#: Settling band half-width, as a fraction of |r|, or absolute when r == 0.
SETTLING_BAND: float = 0.02
#: Overshoot is only measured once the error has come within this fraction of e0.
OVERSHOOT_ENTRY: float = 0.1
#: Initial errors at or below this give zero overshoot.
OVERSHOOT_MIN_E0: float = 1e-6
#: Steady-state error is averaged over this final window (seconds).
STEADY_STATE_WINDOW: float = 0.2
#: A best gain within this fraction of its range from a bound "sits on" the bound.
BOUNDARY_FRACTION: float = 0.05

#: The paper's manual initialisation (attempt 1 of GA-Agent and of `rules`).
MANUAL_INIT_POPULATION: int = 10
MANUAL_INIT_GENERATIONS: int = 10
MANUAL_INIT_BOUNDS: dict[str, tuple[float, float]] = {
    "kp": (0.0, 200.0),
    "ki": (0.0, 50.0),
    "kd": (0.0, 50.0),
}
#: The paper's Regular GA runs the manual initialisation for this many generations, once.
REGULAR_GENERATIONS: int = 500

#: Elites carried to the next generation without re-evaluation.
ELITES: int = 2

#: Shared budgets per experiment (the paper's K_max, wall clock and LLM dollars).
MAX_ATTEMPTS: int = 12
MAX_SECONDS: float = 1000.0
MAX_COST_USD: float = 0.05
#: Attempts kept in the meta-optimiser's memory (the paper's B).
MEMORY_SIZE: int = 3

#: Sanity caps on what any meta-optimiser may propose (guards LLM output too).
MAX_POPULATION: int = 1000
MAX_GENERATIONS: int = 5000
MAX_GAIN: float = 1e6
