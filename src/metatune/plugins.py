"""Plugins: pluggy hook specifications, the plugin manager and the registry it fills.

Project name and entry-point group are both ``metatune``. The built-in plants, cases and
optimisers register through metatune's own entry points, exactly as a third party would.
A plugin is validated when it registers: an import error, a duplicate name or a malformed
plant raises `PluginError` naming the plugin and the distribution it came from.

Registration hooks return lists (plants, cases) or name -> factory mappings (optimisers,
executors); observer hooks are called with keyword arguments after each attempt and run.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any

import pluggy
from pydantic import ValidationError

from metatune.case import Case, format_validation_error
from metatune.plant import Plant

PROJECT = "metatune"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


#: The distribution shown for plugins registered with `register` rather than installed.
RUN_TIME = "(registered at run time)"


class PluginError(RuntimeError):
    """A plugin failed to load or registered something malformed."""


class UnknownNameError(LookupError):
    """A plant, case or optimiser name that nothing registered."""


class HookSpecs:
    """What a plugin may implement (every hook is optional)."""

    @hookspec
    def metatune_plants(self) -> list[Plant]:
        """Plants this plugin provides."""

    @hookspec
    def metatune_cases(self) -> list[Case | Mapping[str, Any]]:
        """Case studies (models or dicts), validated against their plants."""

    @hookspec
    def metatune_inner_optimizers(self) -> Mapping[str, Callable[..., Any]]:
        """Inner optimisers by name: factories `f(**options) -> InnerOptimizer`."""

    @hookspec
    def metatune_meta_optimizers(self) -> Mapping[str, Callable[..., Any]]:
        """Meta-optimisers by name: factories `f(case, **options) -> MetaOptimizer`."""

    @hookspec
    def metatune_executors(self) -> Mapping[str, Callable[..., Any]]:
        """Bench executors by name: factories `f(**options) -> Executor`."""

    @hookspec
    def metatune_attempt_finished(self, run: Any, attempt: Any) -> None:
        """Called after every finished attempt (loggers, dashboards)."""

    @hookspec
    def metatune_run_finished(self, run: Any, result: Any) -> None:
        """Called once a run has its result."""


@dataclass(frozen=True)
class Source:
    """Where a registered thing came from."""

    plugin: str
    distribution: str
    version: str

    def __str__(self) -> str:
        return f"plugin {self.plugin!r} ({self.distribution} {self.version})"


@dataclass
class Registry:
    """Everything the plugins registered, by kind and name, with its source."""

    manager: pluggy.PluginManager
    plants: dict[str, tuple[Plant, Source]] = field(default_factory=dict)
    cases: dict[str, tuple[Case, Source]] = field(default_factory=dict)
    inner_optimizers: dict[str, tuple[Callable[..., Any], Source]] = field(default_factory=dict)
    meta_optimizers: dict[str, tuple[Callable[..., Any], Source]] = field(default_factory=dict)
    executors: dict[str, tuple[Callable[..., Any], Source]] = field(default_factory=dict)
    sources: dict[str, Source] = field(default_factory=dict)

    @property
    def hook(self) -> Any:
        return self.manager.hook


#: The registration hooks' kinds (hook `metatune_<kind>`, `Registry.<kind>`), in the
#: order they are collected: cases last, as they are checked against the registered plants.
KINDS: tuple[str, ...] = ("plants", "inner_optimizers", "meta_optimizers", "executors", "cases")


_HOOK_NAMES = [name for name in vars(HookSpecs) if name.startswith("metatune_")]


def _label(kind: str) -> str:
    """'meta_optimizers' -> 'meta optimizer', for messages."""
    return kind[:-1].replace("_", " ")


def _register(pm: pluggy.PluginManager, plugin: object, src: Source,
              sources: dict[str, Source]) -> None:
    """Register `plugin` under `src.plugin`; what pluggy rejects is a `PluginError` naming it."""
    if src.plugin in sources:
        raise PluginError(f"{src}: {sources[src.plugin]} already has that name; rename one of "
                          "them")
    try:
        pm.register(plugin, name=src.plugin)
    except Exception as exc:
        raise PluginError(f"{src} has a malformed hook: {exc}") from exc
    sources[src.plugin] = src


def _load_entry_points(pm: pluggy.PluginManager, sources: dict[str, Source]) -> None:
    disabled = {s.strip() for s in os.environ.get("METATUNE_DISABLE_PLUGINS", "").split(",")}

    # metatune's own entry points first, so that a third-party plugin reusing a built-in
    # name is the one reported as the duplicate.
    def order(ep: metadata.EntryPoint) -> tuple[bool, str]:
        return (ep.dist is None or ep.dist.name != PROJECT, ep.name)

    for ep in sorted(metadata.entry_points(group=PROJECT), key=order):
        if ep.name in disabled:
            continue
        dist = ep.dist
        src = Source(ep.name, dist.name if dist else "?", dist.version if dist else "?")
        try:
            plugin = ep.load()
        except Exception as exc:
            raise PluginError(
                f"{src} failed to load ({ep.value}): {type(exc).__name__}: {exc}. "
                f"Fix or uninstall {src.distribution}, or set "
                f"METATUNE_DISABLE_PLUGINS={ep.name} to skip it."
            ) from exc
        if not pm.is_registered(plugin):  # two entry points naming one module
            _register(pm, plugin, src, sources)


def _collect(reg: Registry) -> None:
    """Call each registration hook plugin by plugin, validating what comes back."""
    for kind in KINDS:
        hook = f"metatune_{kind}"
        for impl in getattr(reg.hook, hook).get_hookimpls():
            src = reg.sources[impl.plugin_name]
            try:
                returned = impl.function()
            except Exception as exc:
                raise PluginError(f"{src}: {hook}() raised {type(exc).__name__}: {exc}"
                                  f"{_skip_hint(src)}") from exc
            try:
                _add(reg, kind, returned, src)
            except PluginError as exc:
                raise PluginError(f"{exc}{_skip_hint(src)}") from exc.__cause__


def _skip_hint(src: Source) -> str:
    """How to get the other plugins working while this installed one is broken."""
    if src.distribution in (PROJECT, RUN_TIME):
        return ""
    return (f". Until {src.distribution} is fixed, set METATUNE_DISABLE_PLUGINS={src.plugin} "
            f"to skip it")


def _add(reg: Registry, kind: str, returned: Any, src: Source) -> None:
    table: dict[str, tuple[Any, Source]] = getattr(reg, kind)
    if kind in ("plants", "cases"):
        if not isinstance(returned, (list, tuple)):
            raise PluginError(f"{src}: metatune_{kind}() must return a list, "
                              f"got {type(returned).__name__}")
        items = [(_as_plant(x, src) if kind == "plants" else _as_case(reg, x, src))
                 for x in returned]
        named = [(x.name, x) for x in items]
    else:
        if not isinstance(returned, Mapping):
            raise PluginError(f"{src}: metatune_{kind}() must return a name -> factory mapping, "
                              f"got {type(returned).__name__}")
        named = list(returned.items())
        for name, factory in named:
            if not callable(factory):
                raise PluginError(f"{src}: {_label(kind)} {name!r} is not callable")
    for name, item in named:
        if name in table:
            raise PluginError(
                f"{src} registers {_label(kind)} {name!r}, "
                f"which {table[name][1]} already registered; rename one of them"
            )
        table[name] = (item, src)


def _as_plant(obj: Any, src: Source) -> Plant:
    if not isinstance(obj, Plant):
        raise PluginError(f"{src}: metatune_plants() returned {obj!r}, not a metatune.Plant")
    return obj


def _as_case(reg: Registry, obj: Any, src: Source) -> Case:
    """A case from a plugin (a `Case` or a dict), validated against its registered plant."""
    data = obj.model_dump() if isinstance(obj, Case) else obj
    if not isinstance(data, Mapping):
        raise PluginError(f"{src}: metatune_cases() returned {obj!r}, not a Case or a dict")
    name, plant_name = data.get("name", "?"), data.get("plant")
    if plant_name not in reg.plants:
        raise PluginError(f"{src}: case {name!r} names plant {plant_name!r}, which no plugin "
                          f"registers (known: {', '.join(sorted(reg.plants))})")
    try:
        return Case.model_validate(data, context={"plant": reg.plants[plant_name][0]})
    except ValidationError as exc:
        raise PluginError(
            f"{src}: case {name!r} is invalid: {format_validation_error(exc)}"
        ) from exc


_REGISTRY: Registry | None = None
_EXTRA: list[tuple[object, str]] = []


def registry() -> Registry:
    """The process's registry, built from the entry points on first use."""
    global _REGISTRY
    if _REGISTRY is None:
        pm = pluggy.PluginManager(PROJECT)
        pm.add_hookspecs(HookSpecs)
        sources: dict[str, Source] = {}
        _load_entry_points(pm, sources)
        for plugin, name in _EXTRA:
            _register(pm, plugin, Source(name, RUN_TIME, "-"), sources)
        try:  # a hook implementation whose name matches no hook (a typo) would never run
            pm.check_pending()
        except pluggy.PluginValidationError as exc:
            src = sources[pm.get_name(exc.plugin)]
            raise PluginError(f"{src}: {exc}; the hooks are: "
                              f"{', '.join(sorted(_HOOK_NAMES))}") from exc
        reg = Registry(manager=pm, sources=sources)
        _collect(reg)
        _REGISTRY = reg
    return _REGISTRY


def register(plugin: object, name: str | None = None) -> None:
    """Register a plugin object (module or instance with hook implementations) at run time.

    This is how a notebook or script adds its own plant without packaging it.
    """
    name = name or getattr(plugin, "__name__", None) or type(plugin).__name__
    global _REGISTRY
    _EXTRA.append((plugin, name))
    _REGISTRY = None
    try:
        registry()
    except PluginError:
        _EXTRA.pop()
        _REGISTRY = None
        raise


def reset() -> None:
    """Forget the registry and the run-time registrations; the next lookup rebuilds it.

    For tests that change what is installed (sys.path, entry points) in-process.
    """
    global _REGISTRY
    _REGISTRY = None
    _EXTRA.clear()


def _lookup(kind: str, name: str) -> Any:
    table = getattr(registry(), kind)
    if name not in table:
        known = ", ".join(sorted(table)) or "none"
        raise UnknownNameError(f"unknown {_label(kind)} {name!r}; known: {known}")
    return table[name][0]


def get_plant(name: str) -> Plant:
    """The registered plant `name` (`UnknownNameError` listing the known ones if none)."""
    return _lookup("plants", name)


def get_case(name: str) -> Case:
    """The registered case study `name`."""
    return _lookup("cases", name)


def get_meta_optimizer(name: str) -> Callable[..., Any]:
    """The factory of the registered meta-optimiser `name`."""
    return _lookup("meta_optimizers", name)


def get_inner_optimizer(name: str) -> Callable[..., Any]:
    """The factory of the registered inner optimiser `name`."""
    return _lookup("inner_optimizers", name)


def get_executor(name: str) -> Callable[..., Any]:
    """The factory of the registered bench executor `name`."""
    return _lookup("executors", name)
