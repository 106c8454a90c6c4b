"""The prompt as a document: a small tree of nodes, and its four renderings.

GA-Agent's prompts (prompts.py) say what they say once, as sections of sentences, rules,
labelled values, tables and verbatim blocks; this module writes such a tree in one of the
paper's four formats (its prompt ablation):

- ``markdown`` (default): headers, bold labels, bullet lists, pipe tables with ⚠ flags;
- ``prose``: paragraphs of plain sentences, no markup;
- ``xml``: semantic elements with attributes (a well-formed document);
- ``enumerated``: a decimal outline (1. / 1.1. / 1.1.1.) whose items can be cited.

Every format renders every node, so every format carries the same information (a test
holds them to it). A node marked volatile (a wall-clock value) renders as MASK when
`masked`: that text keys replay, so a recorded run replays though its GA took other times.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, Union, get_args
from xml.sax.saxutils import escape, quoteattr

PromptFormat = Literal["markdown", "prose", "xml", "enumerated"]
FORMATS: tuple[str, ...] = get_args(PromptFormat)
#: What a volatile value renders as in the masked text.
MASK = "~"


# --------------------------------------------------------------------------- the tree


@dataclass(frozen=True)
class Text:
    """A sentence."""

    text: str
    volatile: bool = False


@dataclass(frozen=True)
class Rule:
    """A decision rule, citable by its id."""

    id: str
    text: str


@dataclass(frozen=True)
class Item:
    """A labelled value; `name` is its XML element."""

    name: str
    label: str
    value: str
    volatile: bool = False
    emphasis: bool = False


@dataclass(frozen=True)
class Table:
    """Rows of named values; `flags` holds a diagnostic note per row ("" for none).

    `flag_attr`, when set, names an XML attribute that says for every row whether it is
    flagged (so a reader of the XML need not infer it from an element's text).
    """

    name: str
    columns: tuple[tuple[str, str], ...]  # (XML attribute, header label); the first keys the row
    rows: tuple[tuple[str, ...], ...]
    flags: tuple[str, ...] = ()
    flag_attr: str | None = None

    def pairs(self) -> list[tuple[tuple[str, ...], str]]:
        """(row, flag) for each row."""
        return list(zip(self.rows, self.flags or ("",) * len(self.rows), strict=True))


@dataclass(frozen=True)
class Verbatim:
    """Text reproduced as is: the JSON schema, a previous reasoning."""

    name: str
    label: str
    text: str
    code: bool = False


@dataclass(frozen=True)
class Section:
    name: str
    title: str
    children: tuple[Node, ...] = ()
    attrs: tuple[tuple[str, str], ...] = ()


Node = Union[Text, Rule, Item, Table, Verbatim, Section]  # noqa: UP007 (runtime alias, py3.10)


# --------------------------------------------------------------------------- renderers


def _value(node: Text | Item, masked: bool) -> str:
    text = node.text if isinstance(node, Text) else node.value
    return MASK if masked and node.volatile else text


def _sentence(text: str) -> str:
    text = text.strip()
    return text if text.endswith((".", "!", "?", ":")) else text + "."


def _md(node: Node, depth: int, masked: bool) -> list[str]:
    if isinstance(node, Section):
        head = f"{'#' * (depth + 2)} {node.title}" if depth < 2 else f"**{node.title}**"
        out = [head, ""]
        for child in node.children:
            out += _md(child, depth + 1, masked)
        return [*out, ""] if out[-1] != "" else out
    if isinstance(node, Text):
        return ["", _value(node, masked), ""]
    if isinstance(node, Rule):
        return [f"- **{node.id}:** {node.text}"]
    if isinstance(node, Item):
        value = _value(node, masked)
        return [f"- **{node.label}:** " + (f"**{value}**" if node.emphasis else value)]
    if isinstance(node, Table):
        labels = [label for _, label in node.columns]
        out = ["", "| " + " | ".join(labels) + " |", "|" + "---|" * len(labels)]
        for row, flag in node.pairs():
            cells = list(row)
            if flag:
                cells[0] = f"{cells[0]} ⚠"
            out.append("| " + " | ".join(cells) + " |")
        out.append("")
        notes = [f"⚠ **{row[0]}:** {flag}" for row, flag in node.pairs() if flag]
        return out + notes + ([""] if notes else [])
    if node.code:
        return ["", f"{node.label}:", "```json", node.text, "```", ""]
    return ["", f"{node.label}:", *(f"> {line}" for line in node.text.splitlines()), ""]


def _prose_row(table: Table, row: tuple[str, ...], flag: str) -> str:
    key_label = table.columns[0][1]
    labels = [label for _, label in table.columns[1:]]
    parts = [f"the {label} is {v}" for label, v in zip(labels, row[1:], strict=True)]
    text = f"For {key_label} {row[0]}, " + ", ".join(parts) + "."
    return text + (f" Warning: {_sentence(flag)}" if flag else "")


def _prose(node: Node, masked: bool) -> list[str]:
    """Paragraphs: a section's title leads its paragraph; blocks stand apart."""
    if isinstance(node, Section):
        paragraphs: list[str] = []
        current = [_sentence(node.title)]
        for child in node.children:
            if isinstance(child, (Section, Verbatim)):
                paragraphs.append(" ".join(current))
                paragraphs += _prose(child, masked)
                current = []
            elif isinstance(child, Table):
                current += [_prose_row(child, r, f) for r, f in child.pairs()]
            elif isinstance(child, Item):
                value = _value(child, masked)
                current.append(f"{child.label[0].upper()}{child.label[1:]} is {_sentence(value)}")
            elif isinstance(child, Text):
                current.append(_sentence(_value(child, masked)))
            else:
                current.append(f"Rule {child.id}: {_sentence(child.text)}")
        if current:
            paragraphs.append(" ".join(current))
        return [p for p in paragraphs if p]
    if isinstance(node, Verbatim):
        return [f"{node.label}:\n{node.text}"]
    raise TypeError(f"prose renders sections, not {type(node).__name__}")


def _cdata(text: str) -> str:
    return "<![CDATA[" + text.replace("]]>", "]]]]><![CDATA[>") + "]]>"


def _xml(node: Node, indent: int, masked: bool) -> list[str]:
    pad = "  " * indent
    if isinstance(node, Section):
        attrs = "".join(f" {k}={quoteattr(v)}" for k, v in node.attrs)
        out = [f"{pad}<{node.name} title={quoteattr(node.title)}{attrs}>"]
        for child in node.children:
            out += _xml(child, indent + 1, masked)
        return [*out, f"{pad}</{node.name}>"]
    if isinstance(node, Text):
        return [f"{pad}<note>{escape(_value(node, masked))}</note>"]
    if isinstance(node, Rule):
        return [f"{pad}<rule id={quoteattr(node.id)}>{escape(node.text)}</rule>"]
    if isinstance(node, Item):
        emphasis = ' emphasis="true"' if node.emphasis else ""
        return [f"{pad}<{node.name} label={quoteattr(node.label)}{emphasis}>"
                f"{escape(_value(node, masked))}</{node.name}>"]
    if isinstance(node, Table):
        out = [f"{pad}<{node.name}s>"]
        keys = [k for k, _ in node.columns]
        for row, flag in node.pairs():
            attrs = "".join(f" {k}={quoteattr(v)}" for k, v in zip(keys, row, strict=True))
            issue = f' {node.flag_attr}="{"true" if flag else "false"}"' if node.flag_attr else ""
            body = f">{escape(flag)}</{node.name}>" if flag else "/>"
            out.append(f"{pad}  <{node.name}{attrs}{issue}{body}")
        return [*out, f"{pad}</{node.name}s>"]
    return [f"{pad}<{node.name} label={quoteattr(node.label)}>{_cdata(node.text)}</{node.name}>"]


def _enum(node: Node, number: str, masked: bool) -> list[str]:
    pad = " " * (3 * (number.count(".") - 1))
    if isinstance(node, Section):
        title = node.title.upper() if number.count(".") == 1 else node.title
        out = [f"{pad}{number} {title}"]
        for i, child in enumerate(node.children, 1):
            out += _enum(child, f"{number}{i}.", masked)
        return out + ([""] if number.count(".") == 1 else [])
    if isinstance(node, Text):
        return [f"{pad}{number} {_value(node, masked)}"]
    if isinstance(node, Rule):
        return [f"{pad}{number} [{node.id}] {node.text}"]
    if isinstance(node, Item):
        return [f"{pad}{number} {node.label}: {_value(node, masked)}"]
    if isinstance(node, Table):
        out = [f"{pad}{number} " + "; ".join(label for _, label in node.columns[1:])
               + f" (per {node.columns[0][1]}):"]
        for i, (row, flag) in enumerate(node.pairs(), 1):
            sub = f"{number}{i}."
            key = f"{row[0]} [B]" if flag else row[0]
            out.append(f"{pad}   {sub} {key}: " + "; ".join(row[1:]))
            if flag:
                out.append(f"{pad}      {sub}1. {flag}")
        return out
    block = "\n".join(f"{pad}   {line}" for line in node.text.splitlines())
    return [f"{pad}{number} {node.label}:", block]


def render(sections: Sequence[Section], fmt: PromptFormat, *, masked: bool = False,
           root: str = "prompt") -> str:
    """The sections as text in format `fmt`; `masked` hides the volatile values."""
    if fmt == "markdown":
        lines = [line for s in sections for line in _md(s, 0, masked)]
    elif fmt == "prose":
        lines = ["\n\n".join(p for s in sections for p in _prose(s, masked))]
    elif fmt == "xml":
        lines = [f"<{root}>", *(line for s in sections for line in _xml(s, 1, masked)),
                 f"</{root}>"]
    elif fmt == "enumerated":
        lines = [line for i, s in enumerate(sections, 1) for line in _enum(s, f"{i}.", masked)]
    else:
        raise ValueError(f"unknown prompt format {fmt!r}; choose one of {', '.join(FORMATS)}")
    return re.sub(r"\n{3,}", "\n\n", "\n".join(lines)).strip() + "\n"
