"""The tuning loop: the only place that knows the order of things.

    attempt k: proposal = meta.ask(context)
               -> inner.run(case, proposal.config, seed_k, deadline)
               -> attempt recorded (journal, memory, budget, observers and hooks)
               -> meta.tell(attempt)
               -> router: stop, or attempt k + 1
    result:    the attempt whose best ranks highest (attempt.best_attempt)

Resuming replays the journal through the same ask/tell calls (without running the inner
optimiser), then carries on; a deterministic meta-optimiser so ends exactly where the
uninterrupted run would have.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from pydantic_core import to_jsonable_python

from metatune import __version__, plugins
from metatune import config as defaults
from metatune.attempt import Attempt, Candidate, Cost, Generation, Proposal, best_attempt
from metatune.case import Case
from metatune.engine.budget import Budget, Spending
from metatune.engine.memory import Memory
from metatune.engine.router import Router, StopReason
from metatune.engine.run import Run, RunConfig, TuneResult, load_config, load_result
from metatune.inner import InnerOptimizer
from metatune.meta import Context, MetaOptimizer
from metatune.sim import Backend
from metatune.store import RunStore


class ResumeError(RuntimeError):
    """A journal that the meta-optimiser does not reproduce on replay."""


class Observer(Protocol):
    """Progress callbacks (the CLI's display); subclass it to get no-op defaults."""

    def attempt_started(self, index: int, proposal: Proposal) -> None:
        """Attempt `index` got its proposal and its inner run starts."""

    def generation_done(self, index: int, generation: Generation) -> None:
        """Attempt `index`'s inner run finished a generation (0 = the initial population)."""

    def attempt_finished(self, attempt: Attempt) -> None:
        """An attempt is journaled."""

    def run_finished(self, result: TuneResult) -> None:
        """The run has its result."""


class _Silent(Observer):
    pass


def attempt_seed(seed: int, index: int) -> int:
    """Attempt `index`'s inner-run seed: its own stream of the run seed."""
    return int(np.random.SeedSequence(seed, spawn_key=(index,)).generate_state(1)[0])


def tune(
    case: Case | str | Path,
    meta: str | MetaOptimizer = "rules",
    *,
    meta_options: Mapping[str, Any] | None = None,
    seed: int = 0,
    budget: Budget | None = None,
    memory: int = defaults.MEMORY_SIZE,
    inner: str = "ga",
    backend: Backend = "auto",
    out: str | Path | None = None,
    observer: Observer | None = None,
) -> TuneResult:
    """Tune `case`'s PID gains (a Case, a registered name or a TOML case file) with the
    meta-optimiser `meta` (a registered name or an instance) driving the inner optimiser
    `inner`, within `budget`.

    `out` is the run directory to journal to (None: nothing is written, and the run
    cannot be resumed). `meta_options` go to the meta-optimiser's factory.
    """
    if not isinstance(case, Case):
        from metatune.casefile import load_case

        case = load_case(case)
    options = dict(meta_options or {})
    if isinstance(meta, MetaOptimizer):
        if options:
            raise ValueError("meta_options only apply when meta is a registered name")
        method, factory, optimizer = meta.name or type(meta).__name__, None, meta
    else:
        method, factory, optimizer = meta, plugins.get_meta_optimizer(meta), None
    inner_optimizer = plugins.get_inner_optimizer(inner)()
    run_config = RunConfig(
        case=case, method=method, meta_options=to_jsonable_python(options), seed=seed,
        budget=budget or Budget(), memory=memory, inner=inner, backend=backend,
        metatune_version=__version__,
    )
    # the directory exists before the meta-optimiser is built: an LLM agent journals its
    # transcript there
    store = RunStore.create(out, run_config) if out is not None else None
    try:
        if optimizer is None:
            optimizer = _build(method, factory, case, seed, store.path if store else None,
                               options)
        return _Loop(run_config, optimizer, inner_optimizer, store, observer).run([])
    except BaseException:
        if store is not None and store.unstarted():
            store.discard()  # nothing finished, nothing to resume: the same --out works again
        raise


def resume(
    run_dir: str | Path,
    *,
    meta: MetaOptimizer | None = None,
    observer: Observer | None = None,
) -> TuneResult:
    """Continue the run journaled in `run_dir` from its last finished attempt.

    The meta-optimiser is rebuilt from run.json (or pass the instance a run was started
    with, when it is not a registered one). A finished run just returns its result.
    """
    store = RunStore.open(run_dir)
    finished = load_result(store)
    if finished is not None:
        return finished
    run_config = load_config(store)
    journal = store.attempts(repair=True)
    if meta is None:
        try:
            factory = plugins.get_meta_optimizer(run_config.method)
        except plugins.UnknownNameError as exc:
            raise plugins.UnknownNameError(
                f"{store.path} was run with meta-optimiser {run_config.method!r}, which is "
                f"not registered here ({exc}); install its plugin, or pass the instance "
                f"to resume(..., meta=...)"
            ) from None
        meta = _build(run_config.method, factory, run_config.case, run_config.seed,
                      store.path, run_config.meta_options)
    inner_optimizer = plugins.get_inner_optimizer(run_config.inner)()
    return _Loop(run_config, meta, inner_optimizer, store, observer).run(journal)


def _build(
    method: str, factory: Any, case: Case, seed: int, run_dir: Path | None,
    options: dict[str, Any],
) -> MetaOptimizer:
    """The meta-optimiser from its factory; options it does not take are the user's error."""
    try:
        return factory(case, seed=seed, run_dir=run_dir, **options)
    except TypeError as exc:
        given = ", ".join(sorted(options)) or "none"
        raise ValueError(f"meta-optimiser {method!r} rejected its options ({given}): {exc}") \
            from exc


class _Loop:
    """One run's state: history, memory, spending; `run` drives it to its result."""

    def __init__(
        self,
        config: RunConfig,
        meta: MetaOptimizer,
        inner: InnerOptimizer,
        store: RunStore | None,
        observer: Observer | None,
    ) -> None:
        self.config = config
        self.meta = meta
        self.inner = inner
        self.store = store
        self.observer = observer or _Silent()
        self.router = Router()
        self.memory = Memory(config.memory)
        self.spending = Spending(config.budget)
        self.history: list[Attempt] = []

    def run(self, journal: list[Attempt]) -> TuneResult:
        for recorded in journal:
            self._replay(recorded)
        clock = time.monotonic()  # each attempt's clock starts where the previous ended
        while True:
            status = self.spending.status()
            reason = self.router.stop_reason(status, self._best())
            if reason:
                break
            proposal = self.meta.ask(self._context())
            if proposal is None:
                reason = self.router.stop_reason(status, self._best(), meta_done=True)
                break
            clock = self._attempt(proposal, clock)
        return self._finish(reason or "meta_done")

    def _context(self) -> Context:
        return Context(
            case=self.config.case,
            attempt=len(self.history) + 1,
            memory=self.memory.attempts,
            history=tuple(self.history),
            budget=self.spending.status(),
            seed=self.config.seed,
        )

    def _seed(self, proposal: Proposal) -> int:
        if proposal.seed is not None:
            return proposal.seed
        return attempt_seed(self.config.seed, len(self.history) + 1)

    def _replay(self, recorded: Attempt) -> None:
        proposal = self.meta.ask(self._context())
        where = f"attempt {recorded.index} of the journal"
        if proposal is None:
            raise ResumeError(f"cannot resume: on replay the meta-optimiser proposed nothing "
                              f"for {where}. {_NOT_REPRODUCED}")
        if proposal.config != recorded.proposal.config:
            diff = _differences(recorded.proposal.config.model_dump(),
                                proposal.config.model_dump())
            raise ResumeError(f"cannot resume: on replay the meta-optimiser proposed a "
                              f"different config for {where} ({diff}). {_NOT_REPRODUCED}")
        seed = self._seed(proposal)
        if seed != recorded.seed:
            raise ResumeError(f"cannot resume: on replay {where} gets seed {seed}, the "
                              f"journal has {recorded.seed}. {_NOT_REPRODUCED}")
        self._record(recorded)
        self.meta.tell(recorded)

    def _attempt(self, proposal: Proposal, clock: float) -> float:
        """Run one attempt whose clock started at `clock`; return when it ended."""
        index = len(self.history) + 1
        seed = self._seed(proposal)
        self.observer.attempt_started(index, proposal)
        result = self.inner.run(
            self.config.case, proposal.config, seed=seed,
            deadline=self.spending.deadline(clock), backend=self.config.backend,
            on_generation=lambda generation: self.observer.generation_done(index, generation),
        )
        ended = time.monotonic()
        attempt = Attempt(index=index, seed=seed, proposal=proposal, result=result,
                          seconds=ended - clock)
        if self.store:
            self.store.append(attempt)
        self._record(attempt)
        self.observer.attempt_finished(attempt)
        _call_hook("metatune_attempt_finished", run=self._run(), attempt=attempt)
        self.meta.tell(attempt)
        return ended

    def _record(self, attempt: Attempt) -> None:
        self.history.append(attempt)
        self.memory.add(attempt)
        self.spending.record(attempt)

    def _best(self) -> Candidate | None:
        return best_attempt(self.history).best if self.history else None

    def _run(self) -> Run:
        return Run(self.config, self.store.path if self.store else None, tuple(self.history))

    def _finish(self, reason: StopReason) -> TuneResult:
        if not self.history:
            raise RuntimeError(f"meta-optimiser {self.config.method!r} proposed nothing, so "
                               f"the run has no attempt to report")
        best = best_attempt(self.history)
        result = TuneResult(
            case=self.config.case,
            method=self.config.method,
            seed=self.config.seed,
            attempts=self.history,
            best_attempt=best.index,
            best=best.best,
            stop_reason=reason,
            total_nfe=sum(a.result.nfe for a in self.history),
            total_seconds=self.spending.seconds,
            cost=sum((a.proposal.cost for a in self.history), Cost()),
            run_dir=self.store.path if self.store else None,
        )
        if self.store:
            self.store.write_result(result)
        self.observer.run_finished(result)
        _call_hook("metatune_run_finished", run=self._run(), result=result)
        return result


_NOT_REPRODUCED = (
    "The meta-optimiser does not reproduce its journaled proposals (it is not a "
    "deterministic function of its seed and of what it was told, or its code or options "
    "changed since the run), so the run cannot be continued exactly."
)


def _differences(old: dict[str, Any], new: dict[str, Any], prefix: str = "") -> str:
    """'population: 10 -> 20, bounds.kp.high: 200 -> 400' for two nested dumps."""
    parts = []
    for key in old.keys() | new.keys():
        a, b = old.get(key), new.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            sub = _differences(a, b, f"{prefix}{key}.")
            if sub:
                parts.append(sub)
        elif a != b:
            parts.append(f"{prefix}{key}: journal {a!r}, now {b!r}")
    return ", ".join(sorted(parts))


def _call_hook(name: str, **kwargs: Any) -> None:
    """Call an observer hook of every plugin; a failure names the plugins implementing it."""
    hook = getattr(plugins.registry().hook, name)
    try:
        hook(**kwargs)
    except Exception as exc:
        names = ", ".join(impl.plugin_name for impl in hook.get_hookimpls())
        raise plugins.PluginError(
            f"an observer plugin's {name} hook raised {type(exc).__name__}: {exc} "
            f"(plugins implementing it: {names})"
        ) from exc
