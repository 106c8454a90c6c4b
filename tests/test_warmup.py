"""Warm-up (`metatune init`): the Euler check, the suggestions and their reasons, the case
file, and the done-when: the written case is solved by `metatune tune` for the example
plugin's plant, and an unstable dt is warned about."""

from __future__ import annotations

import numpy as np
import pytest

from metatune import Plant, cli, get_case, get_plant, plugins
from metatune.casefile import load_case
from metatune.engine import Budget, tune
from metatune.meta.llm.client import LLMClient, LLMError, Reply, Settings
from metatune.meta.llm.ledger import Ledger
from metatune.meta.llm.transcript import Transcript
from metatune.warmup import jacobian, nice_floor, targets_from_objective, warm_up

SCRIPTED = Settings(model="scripted")
TANK = ["--plant", "two_tank", "--reference", "15", "--input", "pump_voltage",
        "--output", "h2", "--limits", "0", "22"]


def tank_start() -> tuple[list[str], list[str]]:
    case = get_case("two_tank_level")
    return [str(v) for v in case.x0], [str(v) for v in case.trim]


def test_nice_floor_picks_the_1_2_5_step_below():
    assert [nice_floor(v) for v in (0.0123, 0.05, 0.099, 1.0, 7.0, 0.00101)] == [
        0.01, 0.05, 0.05, 1.0, 5.0, 0.001]


def test_jacobian_of_a_linear_plant_is_its_matrix():
    plant = get_plant("dc_motor")
    p = plant.params
    expected = np.array([[-p["b"] / p["J"], p["Kt"] / p["J"]],
                         [-p["Ke"] / p["L"], -p["R"] / p["L"]]])
    assert np.allclose(jacobian(plant, (0.3, 0.1), (1.0,)), expected, rtol=1e-6)


def test_an_unstable_dt_is_warned_about_with_a_stable_suggestion():
    warm = warm_up(get_plant("dc_motor"), reference=1.0, input="V", output="omega",
                   limits=(-24, 24), dt=0.05)
    (warning,) = [w for w in warm.warnings if "forward Euler" in w]
    assert "unstable" in warning and "> 2" in warning
    fastest = float(np.max(np.abs(warm.eigenvalues)))
    assert fastest * 0.05 > 2
    assert warm.case.dt == 0.05  # the user's choice is kept, and flagged
    suggested = float(warning.split("dt = ")[-1].split()[0])
    assert fastest * suggested <= 2


def test_a_stable_dt_is_accepted_and_a_suggested_dt_is_stable():
    given = warm_up(get_plant("dc_motor"), reference=1.0, input=0, output=0,
                    limits=(-24, 24), dt=0.01)
    assert not [w for w in given.warnings if "forward Euler" in w]
    suggested = warm_up(get_plant("dc_motor"), reference=1.0, input=0, output=0,
                        limits=(-24, 24))
    assert np.max(np.abs(suggested.eigenvalues)) * suggested.case.dt <= 2
    assert {n.key for n in suggested.notes} >= {"dt", "horizon", "targets.mse",
                                                "targets.settling", "targets.overshoot",
                                                "targets.effort"}


def test_channels_and_vectors_are_checked_with_clear_messages():
    plant = get_plant("two_tank")
    with pytest.raises(ValueError, match=r"output 'h3': plant 'two_tank' has no state .*h1, h2"):
        warm_up(plant, reference=15, input=0, output="h3", limits=(0, 22))
    with pytest.raises(ValueError, match=r"x0 needs 2 values \(h1, h2\), got 3"):
        warm_up(plant, reference=15, input=0, output=1, limits=(0, 22), x0=(1, 2, 3))


def test_missing_limits_are_assumed_and_said_so():
    warm = warm_up(get_plant("auv"), reference=1.0, input="delta_s", output="z")
    (note,) = [n for n in warm.notes if n.key == "limits"]
    assert "assumed" in note.reason
    assert warm.case.limits[0] < 0 < warm.case.limits[1]


@pytest.fixture
def inverted_plant():
    """A plant whose output falls when its input rises: positive gains push the wrong way."""
    class Inverted:
        @plugins.hookimpl
        def metatune_plants(self):
            return [Plant(name="inverted_lag", dynamics=lambda t, x, u, p: (-x[0] - u[0],),
                          states=("y",), inputs=("u",))]

    plugins.register(Inverted(), name="inverted_lag_plugin")
    yield get_plant("inverted_lag")
    plugins.reset()


def test_a_negative_loop_sign_is_warned_about(inverted_plant):
    warm = warm_up(inverted_plant, reference=1.0, input="u", output="y", limits=(-2, 2))
    assert any("wrong way" in w for w in warm.warnings)


def test_init_writes_a_case_file_that_tune_solves(tmp_path, capsys):
    x0, trim = tank_start()
    out = tmp_path / "tank.toml"
    assert cli.main(["init", *TANK, "--x0", *x0, "--trim", *trim, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "horizon =" in printed and "targets.settling =" in printed
    text = out.read_text()
    assert text.startswith("# Written by `metatune init`")
    assert "# horizon = " in text and "# targets.effort = " in text
    case = load_case(out)
    assert (case.plant, case.reference, case.limits) == ("two_tank", 15.0, (0.0, 22.0))
    result = tune(case, "rules", seed=0, budget=Budget(max_attempts=6))
    assert result.best.score == 100


def test_init_with_given_settings_keeps_them(tmp_path, capsys):
    x0, trim = tank_start()
    out = tmp_path / "given.toml"
    assert cli.main(["init", *TANK, "--x0", *x0, "--trim", *trim, "--dt", "0.1",
                     "--horizon", "150", "--targets", "1.5", "20", "2", "0.5",
                     "--name", "mine", "--out", str(out)]) == 0
    case = load_case(out)
    assert (case.name, case.dt, case.horizon) == ("mine", 0.1, 150.0)
    assert case.targets.as_tuple() == (1.5, 20.0, 2.0, 0.5)


def test_init_warns_on_an_unstable_dt_and_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "dc.toml"
    argv = ["init", "--plant", "dc_motor", "--reference", "1", "--input", "V",
            "--output", "omega", "--limits", "-24", "24", "--dt", "0.05", "--out", str(out)]
    assert cli.main(argv) == 0
    assert "warning: dt = 0.05 is unstable for forward Euler" in capsys.readouterr().out
    assert "# WARNING: dt = 0.05 is unstable" in out.read_text()
    assert cli.main(argv) == 2
    assert "exists" in capsys.readouterr().err


def test_init_model_needs_an_objective(capsys):
    assert cli.main(["init", *TANK, "--model", "openai/gpt-4.1-mini"]) == 2
    assert "--objective" in capsys.readouterr().err


class ScriptedClient(LLMClient):
    """An LLMClient whose `complete` answers with canned replies and records what it was
    sent (the re-query loop above it is the real one)."""

    def __init__(self, *replies: str, settings: Settings = SCRIPTED):
        super().__init__(settings, ledger=Ledger(settings.model), transcript=Transcript(None))
        self.replies = list(replies)
        self.sent: list[list[dict]] = []

    def complete(self, messages, keyed, *, attempt, call):  # type: ignore[no-untyped-def]
        self.sent.append(messages)
        return Reply(self.replies.pop(0), None)


def tank_warm_up(objective: str = "Fill gently, never overfill."):
    case = get_case("two_tank_level")
    return warm_up(get_plant("two_tank"), reference=15, input=0, output=1, limits=(0, 22),
                   x0=case.x0, trim=case.trim, objective=objective)


def test_targets_from_an_objective_are_validated_and_requeried():
    warm = tank_warm_up()
    client = ScriptedClient(
        '{"targets": {"mse": -1, "settling": 30, "overshoot": 1, "effort": 0.5}}',
        'Sure: {"targets": {"mse": 2, "settling": 40, "overshoot": 0.5, "effort": 0.6}, '
        '"reasoning": "never overfill: tiny overshoot"}',
    )
    done = targets_from_objective(warm, SCRIPTED, client=client)
    assert done.case.targets.as_tuple() == (2.0, 40.0, 0.5, 0.6)
    assert "never overfill" in done.notes[-1].reason
    assert "Fill gently" in client.sent[0][1]["content"]
    assert "targets.mse" in client.sent[1][-1]["content"]  # the error went back to the LLM


def test_targets_from_an_objective_give_up_after_the_requeries():
    warm = tank_warm_up()
    bad = '{"targets": {"mse": 1, "settling": 9999, "overshoot": 1, "effort": 0.5}}'
    settings = Settings(model="scripted", max_requeries=2)
    client = ScriptedClient(*[bad] * 3, settings=settings)
    with pytest.raises(LLMError, match="below the horizon"):
        targets_from_objective(warm, settings, client=client)
    assert len(client.sent) == 3


def test_init_model_sets_targets_through_the_llm_client(fake_llm, tmp_path, capsys):
    """The whole --model path on the offline fake server: a bad answer, then a good one."""
    good = {"targets": {"mse": 1.5, "settling": 25.0, "overshoot": 0.5, "effort": 0.6},
            "reasoning": "never overfill: overshoot 0.5 %"}
    fake = fake_llm([{"kind": "text", "content": "I think 20 seconds."},
                     {"kind": "prose", "answer": good}])
    x0, trim = tank_start()
    out = tmp_path / "llm.toml"
    assert cli.main(["init", *TANK, "--x0", *x0, "--trim", *trim, "--out", str(out),
                     "--objective", "Fill within 30 s; never overfill.",
                     "--model", "openai/fake", "--api-base", fake.url]) == 0
    case = load_case(out)
    assert case.targets.as_tuple() == (1.5, 25.0, 0.5, 0.6)
    assert case.objective == "Fill within 30 s; never overfill."
    comments = " ".join(line.lstrip("# ") for line in out.read_text().splitlines()
                        if line.startswith("#"))
    assert "never overfill: overshoot 0.5 %" in " ".join(comments.split())
    assert len(fake.requests) == 2
