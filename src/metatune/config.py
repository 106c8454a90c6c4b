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

#: The paper's Cascade GA (appendix "Cascade GA"): outer GA over four weights and the three
#: gain upper bounds (lower bounds fixed at 0), inner GA of fixed size.
CASCADE_POPULATION: int = 5
CASCADE_GENERATIONS: int = 10
CASCADE_PARENTS: int = 2
CASCADE_ELITES: int = 1
#: Mutation: each of the 7 genes is redrawn with this probability. The paper's table
#: also says "25% of genes (~2)", but it ran PyGAD, which ignores mutation_percent_genes
#: once mutation_probability is set; CASCADE_MUTATION_GENES = 2 gives the literal reading
#: (2 genes, each with the probability), None PyGAD's rule (every gene).
CASCADE_MUTATION_PROBABILITY: float = 0.3
CASCADE_MUTATION_GENES: int | None = None
CASCADE_WEIGHT_RANGE: tuple[float, float] = (0.0, 10.0)
CASCADE_UPPER_BOUNDS: dict[str, tuple[float, float]] = {
    "kp": (20.0, 200.0),
    "ki": (0.5, 50.0),
    "kd": (0.5, 50.0),
}
CASCADE_INNER_POPULATION: int = 10
CASCADE_INNER_GENERATIONS: int = 10
#: Outer evaluations (attempts) at most: pop x gen. The paper ran its outer GA to the end
#: (5 + 10 x 4 = 45 evaluations at most), not under K_max = 12: its 4,655 NFE on
#: aircraft_pitch are ~46 inner runs of ~100 NFE. The bench caps cascade columns here.
CASCADE_MAX_EVALUATIONS: int = 50
#: Genes are memoised on their values rounded to this many decimals.
CASCADE_MEMO_DECIMALS: int = 6

#: Random search (and the optuna plugin) over theta: weights = factor / target^2 with the
#: factor log-uniform in this range; sizes and gain upper bounds log-uniform; lower bounds 0.
RANDOM_WEIGHT_FACTOR: tuple[float, float] = (0.1, 10.0)
RANDOM_POPULATION: tuple[int, int] = (5, 50)
RANDOM_GENERATIONS: tuple[int, int] = (5, 100)
RANDOM_UPPER_BOUNDS: dict[str, tuple[float, float]] = {
    "kp": (1.0, 1e4),
    "ki": (1e-2, 1e3),
    "kd": (1e-2, 1e3),
}

#: Differential evolution (inner optimiser `de`): scipy's defaults, and scipy's minimum
#: population for an explicit initial population.
DE_STRATEGY: str = "best1bin"
DE_MUTATION: tuple[float, float] = (0.5, 1.0)
DE_RECOMBINATION: float = 0.7
DE_MIN_POPULATION: int = 5
#: The bench's `de` baseline: scipy's default population (popsize 15 x 3 gains) and the
#: generations that give it the Regular GA's simulation budget (45 x 89 = 4005 vs 4010).
DE_BASELINE_POPULATION: int = 45
DE_BASELINE_GENERATIONS: int = 88

#: Warm-up (`metatune init`): forward Euler is unstable for a mode with |lambda| dt > this.
WARMUP_EULER_LIMIT: float = 2.0
#: A suggested dt keeps max |lambda| dt at or below this (room for the faster closed loop).
WARMUP_EULER_TARGET: float = 0.1
#: Eigenvalues below this magnitude (1/s) count as zero (integrators).
WARMUP_EIG_ZERO: float = 1e-6
#: dt when the linearisation has no non-zero eigenvalue to size it by.
WARMUP_DEFAULT_DT: float = 0.01
#: Relative central-difference step of the numerical Jacobian.
WARMUP_JACOBIAN_STEP: float = 1e-6
#: The open-loop step moves the controlled input by this share of its limit range.
WARMUP_STEP_FRACTION: float = 0.1
#: The open-loop probe runs this many slowest time constants, within these step counts.
WARMUP_PROBE_SPAN: float = 10.0
WARMUP_PROBE_MIN_STEPS: int = 2000
WARMUP_PROBE_MAX_STEPS: int = 50_000
#: Suggested horizon = this many open-loop time scales.
WARMUP_HORIZON_FACTOR: float = 10.0
#: A suggested dt gives at least this many steps over the horizon.
WARMUP_MIN_STEPS: int = 1000
#: Suggested settling target = this many open-loop time scales.
WARMUP_SETTLING_FACTOR: float = 1.5
#: Suggested overshoot target (percent).
WARMUP_OVERSHOOT: float = 5.0
#: Suggested effort target = 1.5 x the holding input's share of the limit, plus this.
WARMUP_EFFORT_MARGIN: float = 0.05
#: Without --limits the actuator range is assumed to be +-(this x max(1, 2 |trim|)).
WARMUP_DEFAULT_LIMIT: float = 1.0

#: `rules` (the offline agent): the paper's decision rules, made numeric.
#: A failing metric's weight factor is multiplied by achieved/target, clipped to this range.
RULES_RAISE_MIN: float = 1.5
RULES_RAISE_MAX: float = 10.0
#: The largest ratio between two weight factors (keeps every metric in J).
RULES_MAX_WEIGHT_RATIO: float = 1e4
#: L must drop by this fraction (of max(1, |L|)) to count as improved.
RULES_IMPROVEMENT_TOL: float = 0.02
#: Saturated and improving: the range is multiplied by this (the paper: +50..100%).
RULES_EXPAND_FACTOR: float = 2.0
#: Saturated and stagnating: the range is multiplied by this (the paper: -30..50%).
RULES_RESTRICT_FACTOR: float = 0.6
#: Ceiling chasing: after this many restrictions in a row that still hit the ceiling ...
RULES_CEILING_STREAK: int = 2
#: ... the range is multiplied by this instead.
RULES_CEILING_FACTOR: float = 2.0
#: A best pinned to its floor (0): the range shrinks to this share.
RULES_ZOOM_FACTOR: float = 0.25
#: A best well inside: the upper bound comes down to floor + this x (best - floor).
RULES_TIGHTEN_MARGIN: float = 2.0
#: A metric missed by this many attempts in a row, with L stagnating, is structural.
RULES_PERSISTENT: int = 2
#: GA size grows by these steps per attempt, up to these caps.
RULES_POPULATION_STEP: int = 5
RULES_GENERATION_STEP: int = 5
RULES_MIN_POPULATION: int = 4
RULES_MAX_POPULATION: int = 60
RULES_MAX_GENERATIONS: int = 100
#: The last attempt of a run gets at least this size (the paper: one larger final run).
RULES_FINAL_POPULATION: int = 40
RULES_FINAL_GENERATIONS: int = 100
#: No range is narrowed below this width (repeated zooms cannot collapse it).
RULES_MIN_WIDTH: float = 1e-6

#: Richer LLM feedback: the gain ranges of the final population's lowest-J share.
TOP_FRACTION: float = 0.1

#: GA-Agent (`llm`): the LLM call. The paper's backbone family; temperature 0 (greedy).
LLM_MODEL: str = "deepseek/deepseek-chat"
LLM_TEMPERATURE: float = 0.0
#: Seconds one LLM request may take before it counts as timed out.
LLM_TIMEOUT: float = 60.0
#: Tries of one request beyond the first on rate limits, server errors and timeouts ...
LLM_MAX_RETRIES: int = 3
#: ... waiting base * 2**(try - 1) seconds between them, at most LLM_BACKOFF_MAX.
LLM_BACKOFF: float = 1.0
LLM_BACKOFF_MAX: float = 30.0
#: Re-queries of an answer that is not a valid GA config (the paper: three).
LLM_MAX_REQUERIES: int = 3
#: L moving by more than this fraction of max(1, |L|) between attempts is a trend.
LLM_TREND_TOL: float = 0.02
#: Rich feedback: the best L has stagnated when the last this share of generations
#: improved it by less than LLM_TREND_TOL.
LLM_STAGNATION_SHARE: float = 0.5

#: The paper's eight case studies: the bench's default rows.
PAPER_CASES: tuple[str, ...] = (
    "auv", "aircraft_pitch", "ball_beam", "cstr", "dc_motor", "inverted_pendulum",
    "helicopter_yaw", "two_link_theta1",
)
#: Seeds per (case, method) in the paper.
PAPER_SEEDS: int = 5

#: Resolution of the figures `metatune plot` writes (dots per inch).
FIGURE_DPI: int = 110
#: Response figures show this many settling times (when shorter than the horizon).
FIGURE_ZOOM: float = 3.0
