"""The plugin registry: the real example plugin, run-time registration, broken plugins.

The example plugin (plugins/metatune-example-plant) must be installed: the README's test
command and .ci/run install it. The broken plugins are fixture distributions in
tests/plugins_broken/, each a module plus its *.dist-info, found by importlib.metadata
once their folder is on sys.path.
"""

from __future__ import annotations

import re
import sys
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

from metatune import plugins, sim
from metatune.plant import Plant

BROKEN = Path(__file__).parent / "plugins_broken"
EXAMPLE_DIST = "metatune-example-plant"
#: Gains that pass every target of two_tank_level (found by random search; see the
#: plugin's README), with their metrics.
EXAMPLE_GAINS = (30.0, 0.02, 75.0)
EXAMPLE_METRICS = {"mse": 1.0497, "settling": 9.60, "overshoot": 0.0, "effort": 0.4371}


def example_installed() -> None:
    try:
        metadata.distribution(EXAMPLE_DIST)
    except metadata.PackageNotFoundError:
        pytest.fail(
            f"the example plugin {EXAMPLE_DIST} is not installed; run "
            "`pip install -e plugins/metatune-example-plant` (the README's test command does)",
            pytrace=False,
        )


@pytest.fixture
def installed(monkeypatch, clean_registry):
    """`installed("duplicate")` puts tests/plugins_broken/duplicate on sys.path."""

    def install(name: str) -> None:
        monkeypatch.syspath_prepend(str(BROKEN / name))  # also invalidates import caches
        plugins.reset()

    yield install
    for module in [m for m in sys.modules if m.startswith("mtbroken_")]:
        del sys.modules[module]


# --------------------------------------------------------------------------- built-ins


def test_builtins_come_from_metatunes_own_entry_points():
    reg = plugins.registry()
    plant, source = reg.plants["auv"]
    assert isinstance(plant, Plant)
    assert (source.plugin, source.distribution) == ("builtin_plants", "metatune")
    assert reg.cases["auv"][1].distribution == "metatune"


def test_unknown_names_list_what_is_known():
    with pytest.raises(plugins.UnknownNameError, match=r"unknown plant 'nope'; known: .*auv"):
        plugins.get_plant("nope")
    with pytest.raises(plugins.UnknownNameError, match=r"unknown meta optimizer 'nope'"):
        plugins.get_meta_optimizer("nope")


# --------------------------------------------------------------------------- example plugin


def test_example_plugin_is_registered_from_its_distribution():
    example_installed()
    reg = plugins.registry()
    assert "two_tank" in reg.plants and "two_tank_level" in reg.cases
    source = reg.plants["two_tank"][1]
    assert source.plugin == "example_plant"
    assert source.distribution == EXAMPLE_DIST
    assert source.version == metadata.version(EXAMPLE_DIST)
    assert reg.cases["two_tank_level"][1] == source


def test_example_case_is_reachable_on_both_backends():
    example_installed()
    case = plugins.get_case("two_tank_level")
    results = {b: sim.evaluate(case, EXAMPLE_GAINS, backend=b).row(0) for b in ("numpy", "numba")}
    assert results["numba"] == results["numpy"]
    metrics = results["numba"]
    assert all(metrics.passes(case.targets).values()), metrics
    for name, value in EXAMPLE_METRICS.items():
        assert getattr(metrics, name) == pytest.approx(value, abs=5e-4), name


def test_example_case_is_not_trivial():
    """Zero gains hold the start level; wound-up high gains overshoot. Neither passes."""
    example_installed()
    case = plugins.get_case("two_tank_level")
    values = sim.evaluate(case, np.array([[0.0, 0.0, 0.0], [100.0, 10.0, 10.0]])).values
    assert not (values[:, :4] <= np.array(case.targets.as_tuple())).all(axis=1).any()


def test_example_population_agrees_across_backends():
    example_installed()
    case = plugins.get_case("two_tank_level")
    rng = np.random.default_rng(7)
    gains = rng.uniform([0, 0, 0], [200, 50, 50], size=(32, 3))
    np.testing.assert_array_equal(
        sim.evaluate(case, gains, backend="numba").values,
        sim.evaluate(case, gains, backend="numpy").values,
    )


# --------------------------------------------------------------------------- run time


def test_register_at_run_time(clean_registry):
    class Extra:
        @plugins.hookimpl
        def metatune_plants(self):
            def f(t, x, u, p):
                return (u[0] - p.a * x[0],)

            return [Plant(name="lag", dynamics=f, states=("x",), inputs=("u",),
                          params={"a": 1.0})]

    plugins.register(Extra(), name="notebook")
    assert plugins.registry().plants["lag"][1].plugin == "notebook"
    plugins.reset()
    assert "lag" not in plugins.registry().plants  # reset forgets run-time plugins


def test_failed_run_time_registration_leaves_registry_usable(clean_registry):
    class Dup:
        @plugins.hookimpl
        def metatune_plants(self):
            from metatune.plants import auv

            return [auv.PLANT]

    plugins.registry()
    with pytest.raises(plugins.PluginError, match="'auv'"):
        plugins.register(Dup(), name="dup")
    assert "auv" in plugins.registry().plants


def test_a_misspelt_hook_is_an_error_not_silence(clean_registry):
    class Typo:
        @plugins.hookimpl
        def metatune_plant(self):  # the hook is metatune_plants
            return []

    with pytest.raises(plugins.PluginError, match=r"plugin 'typo' .*unknown hook "
                                                  r"'metatune_plant'.*metatune_plants"):
        plugins.register(Typo(), name="typo")
    assert "auv" in plugins.registry().plants  # and the registry still works


def test_a_plugin_name_clash_names_both(clean_registry):
    with pytest.raises(plugins.PluginError, match=r"plugin 'builtin_plants' \(metatune .*\) "
                                                  r"already has that name"):
        plugins.register(object(), name="builtin_plants")


# --------------------------------------------------------------------------- broken plugins

BROKEN_CASES = {
    "import_error": (
        "broken_import", "metatune-broken-import",
        r"failed to load \(mtbroken_import\): ImportError: No module named "
        r"'some_missing_dependency'.*METATUNE_DISABLE_PLUGINS=broken_import",
    ),
    "duplicate": (
        "a_duplicate", "metatune-broken-duplicate",
        r"registers plant 'auv', which plugin 'builtin_plants' \(metatune .*\) already",
    ),
    "malformed": (
        "broken_malformed", "metatune-broken-malformed",
        r"metatune_plants\(\) returned \{'name': 'broken_plant'.*not a metatune.Plant",
    ),
    "bad_case": (
        "broken_case", "metatune-broken-case",
        r"case 'broken_cart' is invalid: .*x0 has 1 values but plant 'broken_cart' has 2",
    ),
}


@pytest.mark.parametrize("fixture", sorted(BROKEN_CASES))
def test_broken_plugin_error_names_plugin_and_distribution(installed, fixture):
    plugin, dist, detail = BROKEN_CASES[fixture]
    installed(fixture)
    with pytest.raises(plugins.PluginError) as info:
        plugins.registry()
    message = str(info.value)
    assert message.startswith(f"plugin {plugin!r} ({dist} 0.1)"), message
    assert re.search(detail, message), message
    with pytest.raises(plugins.PluginError):  # every lookup reports it, not only the first
        plugins.get_case("auv")


def test_disabling_a_broken_plugin(installed, monkeypatch):
    installed("import_error")
    monkeypatch.setenv("METATUNE_DISABLE_PLUGINS", "something_else, broken_import")
    assert "auv" in plugins.registry().plants
    assert "broken_import" not in plugins.registry().sources


def test_registry_recovers_after_reset(installed, monkeypatch):
    installed("duplicate")
    with pytest.raises(plugins.PluginError):
        plugins.registry()
    monkeypatch.syspath_prepend(str(BROKEN))  # harmless: no dist-info directly in it
    sys.path.remove(str(BROKEN / "duplicate"))
    plugins.reset()
    assert plugins.registry().plants["auv"][1].distribution == "metatune"
