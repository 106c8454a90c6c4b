"""GA-Agent's prompts: golden files for 4 formats x 2 contexts x initial/subsequent, the
same information in every format, and the masking that keys replay.

Regenerate the golden files after an intended change with METATUNE_UPDATE_GOLDEN=1.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path
from xml.sax.saxutils import escape

import pytest
from llm_sample import situation

from metatune.meta.llm.answer import Answer, schema_example
from metatune.meta.llm.prompts import (
    CONTEXTS,
    FORMATS,
    Item,
    Rule,
    Section,
    Table,
    Text,
    Verbatim,
    build_prompt,
    system_sections,
    user_sections,
)
from metatune.meta.llm.transcript import request_key

GOLDEN = Path(__file__).parent / "golden" / "prompts"
UPDATE = os.environ.get("METATUNE_UPDATE_GOLDEN") == "1"
COMBOS = [(f, c, k) for f in FORMATS for c in CONTEXTS for k in ("initial", "subsequent")]


def _rendered(fmt: str, context: str, kind: str) -> str:
    p = build_prompt(situation(initial=kind == "initial"), fmt, context)  # type: ignore[arg-type]
    return f"=== system ===\n{p.system}\n=== user ===\n{p.user}"


@pytest.mark.parametrize(("fmt", "context", "kind"), COMBOS)
def test_prompt_matches_golden_file(fmt: str, context: str, kind: str) -> None:
    path = GOLDEN / f"{fmt}-{context}-{kind}.txt"
    text = _rendered(fmt, context, kind)
    if UPDATE:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    assert path.exists(), f"{path} missing: run with METATUNE_UPDATE_GOLDEN=1 to create it"
    assert text == path.read_text(encoding="utf-8"), (
        f"{path.name} changed; if intended, regenerate with METATUNE_UPDATE_GOLDEN=1")


def test_there_is_a_golden_file_for_every_combination() -> None:
    assert len(COMBOS) == 16
    assert {p.name for p in GOLDEN.glob("*.txt")} == {f"{f}-{c}-{k}.txt" for f, c, k in COMBOS}


def _leaves(nodes: list[Section]) -> list[str]:
    """Every value-bearing string of the tree (labels aside: formats may recase them)."""
    out: list[str] = []
    for node in nodes:
        if isinstance(node, Section):
            out += _leaves(list(node.children))
        elif isinstance(node, Item):
            out.append(node.value)
        elif isinstance(node, Text):
            out.append(node.text.rstrip("."))
        elif isinstance(node, Rule):
            out += [node.id, node.text.rstrip(".")]
        elif isinstance(node, Table):
            out += [cell for row in node.rows for cell in row]
            out += [flag.rstrip(".") for flag in node.flags if flag]
        elif isinstance(node, Verbatim):
            out += node.text.splitlines()
    return out


@pytest.mark.parametrize("kind", ["initial", "subsequent"])
@pytest.mark.parametrize("feedback", ["paper", "rich"])
def test_every_format_carries_the_same_information(kind: str, feedback: str) -> None:
    s = situation(initial=kind == "initial")
    leaves = _leaves(system_sections()) + _leaves(user_sections(s, "aware", feedback))
    assert any("198.4" in leaf for leaf in leaves) or kind == "initial"
    for fmt in FORMATS:
        p = build_prompt(s, fmt, "aware", feedback)  # type: ignore[arg-type]
        text = p.system + p.user
        missing = [leaf for leaf in leaves
                   if leaf.strip() and leaf.strip() not in text
                   and escape(leaf.strip()) not in text]
        assert not missing, f"{fmt} lacks {missing[:5]}"


def test_xml_prompts_are_well_formed() -> None:
    p = build_prompt(situation(), "xml", "aware", "rich")
    ET.fromstring(p.system)
    root = ET.fromstring(p.user)
    kp = root.find(".//attempt[@number='1']//param[@gain='Kp']")
    assert kp is not None and kp.get("boundary_issue") == "true"
    assert "upper bound" in (kp.text or "")


def test_blind_prompts_withhold_the_system_identity() -> None:
    s = situation()
    blind = build_prompt(s, "markdown", "blind").user
    aware = build_prompt(s, "markdown", "aware").user
    for secret in (s.case.description, s.case.objective):
        assert secret in aware and secret not in blind


def test_subsequent_prompt_carries_the_feedback_the_paper_lists() -> None:
    user = build_prompt(situation(), "markdown", "blind").user
    for needle in ("Baseline cost L", "GA fitness J", "Simulations (NFE)", "2400 input",
                   "Rise time", "Steady-state error", "w_raise.",  # the reasoning, verbatim
                   "| Kp ⚠ |", "**IMPROVING**", "Estimated LLM calls left", "This is attempt 3"):
        assert needle in user, needle
    assert "Convergence over generations" not in user  # rich feedback is opt-in


def test_rich_feedback_adds_convergence_and_top_ranges() -> None:
    user = build_prompt(situation(), "markdown", "blind", "rich").user
    assert "Convergence over generations" in user and "STILL IMPROVING" in user
    assert "Kp range:** [178.6, 198.4]" in user  # the top-10% range of attempt 1


def test_the_trend_label_follows_the_latest_change_of_l() -> None:
    s = situation()
    a1, a2 = s.history
    worse = dataclasses.replace(s, history=(a2, a1), memory=(a2, a1))
    assert "**DEGRADING**" in build_prompt(worse, "markdown").user
    same = dataclasses.replace(s, history=(a1, a1), memory=(a1, a1))
    assert "**STABLE**" in build_prompt(same, "markdown").user


def _key(p) -> str:  # type: ignore[no-untyped-def]
    return request_key(p.key_messages(), {"temperature": 0.0})


def test_wall_clock_values_are_masked_in_the_replay_key() -> None:
    s = situation()
    slower = dataclasses.replace(s, budget=dataclasses.replace(s.budget, seconds_used=900.0))
    fast, slow = build_prompt(s), build_prompt(slower)
    assert fast.user != slow.user  # the LLM sees the time left ...
    assert _key(fast) == _key(slow)  # ... but replay does not depend on it
    costlier = dataclasses.replace(s, budget=dataclasses.replace(s.budget, usd_used=0.04))
    assert _key(build_prompt(costlier)) != _key(fast)  # money is not masked


def test_the_schema_shown_is_the_answer_model() -> None:
    example = re.sub(r"<integer [^>]*>", "10", schema_example())
    example = re.sub(r'"<[^>]*>"', '"why"', example)
    example = example.replace("<float above low>", "2.0").replace("<float >= 0>", "1.0")
    example = example.replace("<float>", "0.0")
    answer = Answer.model_validate(json.loads(example))
    assert answer.config().population == 10 and answer.reasoning == "why"


def test_an_unknown_format_or_context_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown prompt format"):
        build_prompt(situation(), "html")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="blind or aware"):
        build_prompt(situation(), "markdown", "expert")  # type: ignore[arg-type]
