"""The `metatune` command.

Adding a command is one block in this file: a function that adds the command's
arguments and a function that runs it, the latter decorated with `@command`::

    def _simulate_arguments(p: argparse.ArgumentParser) -> None:
        p.add_argument("case", ...)

    @command("simulate", "Simulate one gain vector on a case study.", _simulate_arguments)
    def _cmd_simulate(args: argparse.Namespace) -> int:
        ...
        return 0

Commands appear in `metatune --help` in the order they are defined. A command reports a
usage problem by raising `UsageError` (or letting metatune's own errors through:
`CaseFileError`, `PluginError`, `UnknownNameError`, pydantic's `ValidationError`, a
`ValueError` from validation); `main` turns every one of them into exit status 2 and one
line on stderr, never a traceback (`--debug` shows the traceback).

A command body parses its arguments, calls the library and prints what it returns; what
a table or a JSON document holds is built in a library module (`metatune.tables`,
`runview`, `inspection`, `report`, `export`). Import those, and anything heavy, inside
the command function: this module imports nothing but the standard library at import
time, so that `--help` starts fast.
"""

from __future__ import annotations

import argparse
import inspect
import json
import logging
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NoReturn

from metatune import __version__

if TYPE_CHECKING:
    from rich.console import Console

    from metatune.case import Case

__all__ = ["USAGE_ERROR", "UsageError", "command", "main"]

PROG = "metatune"
#: Exit status of every usage error (argparse's own convention).
USAGE_ERROR = 2


class UsageError(Exception):
    """A problem with what the user asked for; reported in one line, exit status 2."""


def user_errors() -> tuple[type[BaseException], ...]:
    """Errors that are the user's to fix: one line on stderr and exit status 2.

    A function, not a constant, so that importing the CLI does not import pydantic and
    the plugin machinery; it is called only once a command has failed.
    """
    from pydantic import ValidationError

    from metatune.casefile import CaseFileError
    from metatune.plugins import PluginError, UnknownNameError

    return (UsageError, CaseFileError, PluginError, UnknownNameError, ValidationError,
            ValueError)


@dataclass(frozen=True)
class Command:
    """One `metatune NAME`: its one-line help, its arguments and its run function."""

    name: str
    help: str
    arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]
    description: str | None = None


_COMMANDS: dict[str, Command] = {}


def command(
    name: str,
    help: str,
    arguments: Callable[[argparse.ArgumentParser], None] | None = None,
    *,
    description: str | None = None,
) -> Callable[[Callable[[argparse.Namespace], int]], Callable[[argparse.Namespace], int]]:
    """Register the decorated `run(args) -> exit status` as `metatune NAME`.

    `arguments(parser)` adds the command's own arguments; `description` (default: the
    run function's docstring) is shown by `metatune NAME --help`.
    """

    def register(run: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
        if name in _COMMANDS:
            raise RuntimeError(f"metatune command {name!r} is defined twice")
        _COMMANDS[name] = Command(
            name, help, arguments or (lambda _p: None), run,
            description or (inspect.cleandoc(run.__doc__) if run.__doc__ else None),
        )
        return run

    return register


# --------------------------------------------------------------------------- parsing


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line naming the command and pointing at --help."""

    def error(self, message: str) -> NoReturn:
        self.exit(USAGE_ERROR, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog=PROG,
        description="Tune PID controllers by optimising the optimiser.",
        epilog="Run 'metatune COMMAND --help' for a command's options. CASE is a "
        "registered case study (see 'metatune cases') or a TOML case file.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    _add_common(parser, argparse.SUPPRESS)
    parser.set_defaults(verbose=0, debug=False)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    common = _Parser(add_help=False)
    _add_common(common, argparse.SUPPRESS)  # also after the command: `metatune tune -v`
    for cmd in _COMMANDS.values():
        p = sub.add_parser(
            cmd.name, help=cmd.help, description=cmd.description or cmd.help,
            formatter_class=argparse.RawDescriptionHelpFormatter, parents=[common],
        )
        cmd.arguments(p)
        p.set_defaults(_run=cmd.run)
    return parser


def _add_common(parser: argparse.ArgumentParser, default: Any) -> None:
    parser.add_argument("-v", "--verbose", action="count", default=default,
                        help="log more (-v info, -vv debug)")
    parser.add_argument("--debug", action="store_true", default=default,
                        help="show the full traceback of an error instead of one line")


def main(argv: Sequence[str] | None = None) -> int:
    """Run `metatune` with `argv` (default: sys.argv[1:]) and return the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    logging.basicConfig(
        level=(logging.WARNING, logging.INFO, logging.DEBUG)[min(args.verbose, 2)],
        format=f"{PROG}: %(message)s",
    )
    if args.command is None:
        parser.print_help(sys.stderr)
        return USAGE_ERROR
    try:
        return int(args._run(args) or 0)
    except user_errors() as exc:  # evaluated only when something was raised
        if args.debug:
            raise
        _error(args.command, exc)
        return USAGE_ERROR
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `metatune cases | head`
        sys.stderr.close()
        return 0


def _error(command_name: str, exc: BaseException) -> None:
    from pydantic import ValidationError

    from metatune.case import format_validation_error

    if isinstance(exc, ValidationError):
        message = format_validation_error(exc)
    else:
        message = str(exc) or type(exc).__name__
    message = " ".join(line.strip() for line in message.splitlines() if line.strip())
    print(f"{PROG} {command_name}: error: {message}", file=sys.stderr)


# --------------------------------------------------------------------------- helpers


def _console(stderr: bool = False) -> Console:
    from metatune.tables import console

    return console(stderr)


def _print_json(data: Any) -> None:
    sys.stdout.write(json.dumps(data, indent=2, allow_nan=False) + "\n")


def _load_case(spec: str) -> Case:
    from metatune.casefile import load_case

    return load_case(spec)


# --------------------------------------------------------------------------- cases


def _cases_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print the case studies as JSON")


@command("cases", "List the registered case studies.", _cases_arguments)
def _cmd_cases(args: argparse.Namespace) -> int:
    """List the registered case studies: plant, task, time grid and the four targets."""
    from metatune import plugins, tables

    if args.json:
        _print_json(tables.cases_json(plugins.registry()))
    else:
        _console().print(tables.cases_table(plugins.registry()))
    return 0


# --------------------------------------------------------------------------- plugins


def _plugins_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print the registry as JSON")


@command("plugins", "List what the installed plugins register, and from where.",
         _plugins_arguments)
def _cmd_plugins(args: argparse.Namespace) -> int:
    """List the plugins found through the `metatune` entry points and what each
    registers: plants, case studies, inner and meta-optimisers, executors.

    A plugin that fails to load is reported by name and distribution; set
    METATUNE_DISABLE_PLUGINS=NAME[,NAME...] to skip it."""
    from metatune import plugins, tables

    if args.json:
        _print_json(tables.plugins_json(plugins.registry()))
    else:
        _console().print(tables.plugins_view(plugins.registry()))
    return 0


# --------------------------------------------------------------------------- simulate


def _simulate_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("case", metavar="CASE", help="a registered case study or a TOML case file")
    p.add_argument("--gains", nargs=3, type=float, required=True, metavar=("KP", "KI", "KD"),
                   help="the PID gains")
    p.add_argument("--backend", choices=("auto", "numba", "numpy"), default="auto",
                   help="simulator backend (default: auto, numba where the plant compiles)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--plot", metavar="FILE", default=None,
                   help="also write the closed-loop response as a PNG figure")


@command("simulate", "Simulate one gain vector on a case study and score it.",
         _simulate_arguments)
def _cmd_simulate(args: argparse.Namespace) -> int:
    """Simulate the closed loop of CASE with the PID gains KP KI KD and show its metrics,
    each against its target, the success score (25 per met target) and the baseline
    cost L = sum (achieved - target) / target."""
    from metatune import plugins, sim
    from metatune.case import Gains
    from metatune.tables import Scorecard

    case = _load_case(args.case)
    gains = Gains(kp=args.gains[0], ki=args.gains[1], kd=args.gains[2])
    plant = plugins.get_plant(case.plant)
    try:
        result = sim.evaluate(case, gains.as_tuple(), backend=args.backend, plant=plant)
    except RuntimeError as exc:  # --backend numba on a plant numba cannot compile
        raise UsageError(str(exc)) from exc
    backend = sim.backend_for(plant) if args.backend == "auto" else args.backend
    card = Scorecard.of(case, gains, result.row(0), backend)
    if args.plot:
        from metatune.report import response_figure, save

        path = save(response_figure(case, gains), args.plot)
        print(f"{PROG} simulate: wrote {path}", file=sys.stderr)
    if args.json:
        _print_json(card.to_json())
    else:
        _console().print(card.view())
    return 0


# --------------------------------------------------------------------------- tune, resume, show

#: Meta-optimiser options with a flag of their own: (flag, option key, add_argument
#: keywords). A given flag reaches the meta-optimiser as the option `key`, exactly like
#: `--option key=VALUE`; add a meta-optimiser's flags (e.g. --model) here.
TUNE_META_FLAGS: list[tuple[str, str, dict[str, Any]]] = [
    ("--preset", "preset", {
        "metavar": "NAME",
        "help": "a preset of --meta fixed: 'regular' (the paper's Regular GA: pop 10, "
                "gen 500) or 'manual' (pop 10, gen 10); implies --meta fixed",
    }),
    # --meta llm (GA-Agent): see README, "GA-Agent with a real LLM".
    ("--model", "model", {"metavar": "MODEL", "help": "--meta llm: a litellm model string, "
                          "e.g. deepseek/deepseek-chat, openai/gpt-4.1-mini, ollama/llama3.1"}),
    ("--api-base", "api_base", {"metavar": "URL", "help": "--meta llm: an OpenAI-compatible "
                                "server, e.g. http://localhost:11434 (Ollama)"}),
    ("--api-key-env", "api_key_env", {"metavar": "VAR", "help": "--meta llm: the environment "
                                      "variable holding the API key (default: the provider's)"}),
    ("--prompt-format", "prompt_format", {"choices": ("markdown", "prose", "xml", "enumerated"),
                                          "help": "--meta llm: prompt format (default: "
                                                  "markdown)"}),
    ("--context", "context", {"choices": ("blind", "aware"), "help": "--meta llm: blind "
                              "(GA-Agent, default) or aware (GA-Agent+: the case's name, "
                              "description and objective in the prompt)"}),
    ("--init", "init", {"choices": ("manual", "llm", "best-of-2"), "help": "--meta llm: "
                        "attempt 1 is the manual preset (default), the LLM's, or both "
                        "(best-of-2)"}),
    ("--temperature", "temperature", {"type": float, "metavar": "T",
                                      "help": "--meta llm: sampling temperature (default: 0)"}),
    ("--feedback", "feedback", {"choices": ("paper", "rich"), "help": "--meta llm: the paper's "
                                "feedback (default) or rich (adds convergence and the top-10%% "
                                "gain ranges)"}),
    ("--fallback", "fallback", {"choices": ("rules",), "help": "--meta llm: with no LLM "
                                "configured, run on the rules agent instead of failing"}),
    ("--replay", "replay", {"metavar": "DIR", "help": "--meta llm: answer every LLM call from "
                            "the transcript of run DIR (no API, no network)"}),
]


def _meta_flag_dest(key: str) -> str:
    return f"meta_option_{key}"


def _key_value(text: str) -> tuple[str, Any]:
    """KEY=VALUE, VALUE read as JSON when it parses (4, 0.5, true, [1, 2]), else a string."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip().isidentifier():
        raise argparse.ArgumentTypeError(f"{text!r} is not KEY=VALUE (e.g. attempts=4)")
    try:
        return key.strip(), json.loads(value)
    except json.JSONDecodeError:
        return key.strip(), value


def _cap(
    kind: type, minimum: float, strict: bool, *, unlimited: bool = True
) -> Callable[[str], Any]:
    """An argparse type for a budget cap: a number above (or at) `minimum`, or 'none'."""

    def parse(text: str) -> Any:
        if unlimited and text.lower() in ("none", "unlimited"):
            return None
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if value < minimum or (strict and value == minimum):
            op = ">" if strict else ">="
            alternative = " (or 'none')" if unlimited else ""
            raise argparse.ArgumentTypeError(f"{text} must be {op} {minimum:g}{alternative}")
        return value

    return parse


def _tune_arguments(p: argparse.ArgumentParser) -> None:
    from metatune import config as defaults

    p.add_argument("case", metavar="CASE", help="a registered case study or a TOML case file")
    p.add_argument("--meta", metavar="NAME", default=None,
                   help="meta-optimiser: rules (default, offline), fixed, llm, cascade, random, "
                        "or a plugin's (see 'metatune plugins')")
    for flag, key, keywords in TUNE_META_FLAGS:
        p.add_argument(flag, dest=_meta_flag_dest(key), default=None, **keywords)
    p.add_argument("--option", metavar="KEY=VALUE", type=_key_value, action="append",
                   default=[], help="an option of the meta-optimiser (repeatable), e.g. "
                                    "--option attempts=4; VALUE is read as JSON if it parses")
    p.add_argument("--seed", type=int, default=0, help="the run seed (default: 0)")
    p.add_argument("--max-attempts", type=_cap(int, 1, False), default=defaults.MAX_ATTEMPTS,
                   metavar="K", help=f"attempt budget (default: {defaults.MAX_ATTEMPTS})")
    p.add_argument("--time-budget", type=_cap(float, 0, True), default=defaults.MAX_SECONDS,
                   metavar="S", help=f"wall-clock budget in seconds (default: "
                                     f"{defaults.MAX_SECONDS:g})")
    p.add_argument("--cost-budget", type=_cap(float, 0, False), default=defaults.MAX_COST_USD,
                   metavar="USD", help=f"LLM budget in dollars (default: "
                                       f"{defaults.MAX_COST_USD:g})")
    p.add_argument("--buffer", type=_cap(int, 0, False, unlimited=False),
                   default=defaults.MEMORY_SIZE,
                   metavar="B", help=f"attempts the meta-optimiser's memory holds (default: "
                                     f"{defaults.MEMORY_SIZE})")
    p.add_argument("--inner", metavar="NAME", default="ga",
                   help="inner optimiser (default: ga)")
    p.add_argument("--backend", choices=("auto", "numba", "numpy"), default="auto",
                   help="simulator backend (default: auto, numba where the plant compiles)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="run directory (default: runs/CASE-META-sSEED-TIMESTAMP)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def _default_out(case: str, meta: str, seed: int) -> Any:
    import time
    from pathlib import Path

    stem = f"{case}-{meta}-s{seed}-{time.strftime('%Y%m%d-%H%M%S')}"
    out, n = Path("runs") / stem, 1
    while out.exists():
        n += 1
        out = Path("runs") / f"{stem}-{n}"
    return out


def _run_with_progress(args: argparse.Namespace, max_attempts: int | None,
                       run: Callable[[Any], Any], header: str = "") -> int:
    """Run `run(observer)` under the progress display, then print its result."""
    from metatune.runview import ProgressDisplay, print_result

    err = _console(stderr=True)
    enabled = not args.json and sys.stderr.isatty()
    with ProgressDisplay(err, max_attempts, enabled=enabled, header=header) as progress:
        result = run(progress)
    if args.json:
        sys.stdout.write(result.model_dump_json(indent=2) + "\n")
    else:
        print_result(_console(), result)
    return 0


@command("tune", "Tune a case study's PID gains (offline by default).", _tune_arguments)
def _cmd_tune(args: argparse.Namespace) -> int:
    """Tune the PID gains of CASE: the meta-optimiser proposes GA configs (weights,
    population, generations, gain bounds), the inner GA runs each one, until the budget is
    spent, all four targets are met, or the meta-optimiser has nothing more to propose.

    Every attempt is journaled to the run directory; 'metatune resume DIR' continues a
    run that was interrupted, 'metatune show DIR' prints its table again."""
    from metatune.engine import Budget, tune

    case = _load_case(args.case)
    options = dict(args.option)
    for _flag, key, _keywords in TUNE_META_FLAGS:
        value = getattr(args, _meta_flag_dest(key))
        if value is not None:
            options[key] = value
    meta = args.meta or ("fixed" if "preset" in options else "rules")
    budget = Budget(max_attempts=args.max_attempts, max_seconds=args.time_budget,
                    max_cost_usd=args.cost_budget)
    out = args.out or _default_out(case.name, meta, args.seed)
    return _run_with_progress(args, budget.max_attempts, lambda observer: tune(
        case, meta, meta_options=options, seed=args.seed, budget=budget, memory=args.buffer,
        inner=args.inner, backend=args.backend, out=out, observer=observer,
    ), header=f"{PROG} tune: run directory {out}")


def _run_dir_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("run_dir", metavar="DIR", help="a run directory (see 'metatune tune --out')")
    p.add_argument("--json", action="store_true", help="print the result as JSON")


@command("resume", "Continue an interrupted run from its journal.", _run_dir_arguments)
def _cmd_resume(args: argparse.Namespace) -> int:
    """Continue the run in DIR from its last finished attempt, with its memory and budget
    consumption restored; it ends with the result the uninterrupted run would have had. A
    finished run just prints its result."""
    from metatune.engine import ResumeError, resume
    from metatune.engine.run import load_config
    from metatune.store import RunStore

    max_attempts = load_config(RunStore.open(args.run_dir)).budget.max_attempts
    try:
        return _run_with_progress(args, max_attempts,
                                  lambda observer: resume(args.run_dir, observer=observer))
    except ResumeError as exc:
        raise UsageError(str(exc)) from exc


def _show_arguments(p: argparse.ArgumentParser) -> None:
    _run_dir_arguments(p)
    p.add_argument("--attempt", metavar="K", type=int, default=None,
                   help="show attempt K in full: theta, reasoning, statistics, boundary "
                        "flags, metrics against targets")


@command("show", "Print the table of a run directory.", _show_arguments)
def _cmd_show(args: argparse.Namespace) -> int:
    """Print the per-attempt table of the run in DIR (theta, NFE, metrics against the
    targets, L, score, reasoning) and its tuned gains. With --json: result.json, or for a
    run with no result yet {"finished": false, "run": run.json, "attempts": [...]}.
    With --attempt K: everything about attempt K (--json: its journal record)."""
    if args.attempt is not None:
        from metatune.inspection import attempt_detail, load_run

        run = load_run(args.run_dir)
        attempt = run.attempt(args.attempt)
        if args.json:
            sys.stdout.write(attempt.model_dump_json(indent=2) + "\n")
        else:
            _console().print(attempt_detail(run, args.attempt))
        return 0
    from metatune.engine.run import load_config, load_result
    from metatune.runview import print_result, print_unfinished
    from metatune.store import RunStore

    store = RunStore.open(args.run_dir)
    result = load_result(store)
    if result is not None:
        if args.json:
            sys.stdout.write(result.model_dump_json(indent=2) + "\n")
        else:
            print_result(_console(), result)
        return 0
    attempts = store.attempts()
    if args.json:
        _print_json({"finished": False, "run": store.config,
                     # via JSON text: NaN statistics are written "NaN", as in the journal
                     "attempts": [json.loads(a.model_dump_json()) for a in attempts]})
    else:
        print_unfinished(_console(), load_config(store).case, attempts, str(store.path))
    return 0


# --------------------------------------------------------------------------- plot, compare, export


def _plot_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("run_dir", metavar="DIR", help="a run directory (see 'metatune tune --out')")
    p.add_argument("--out", metavar="OUTDIR", default=None,
                   help="where to write the PNGs (default: DIR/figures)")


@command("plot", "Write the figures of a run directory as PNGs.", _plot_arguments)
def _cmd_plot(args: argparse.Namespace) -> int:
    """Write the figures of the run in DIR: the best gains' closed-loop response with the
    targets drawn, each attempt's best response, the per-attempt overview (GA size,
    weights, budget left, score, search ranges), the baseline cost over cumulative NFE and
    the gains with their search bounds. Works on an unfinished run too."""
    from metatune.report import plot_run

    for path in plot_run(args.run_dir, args.out):
        print(path)
    return 0


def _compare_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("run_dirs", metavar="DIR", nargs="+", help="two or more run directories")
    p.add_argument("--json", action="store_true", help="print the comparison as JSON")


@command("compare", "Compare runs side by side.", _compare_arguments)
def _cmd_compare(args: argparse.Namespace) -> int:
    """Show runs side by side: method, seed, attempts, NFE, best L, success score, the
    tuned gains and their metrics against the targets."""
    from metatune.inspection import compare_table, load_run

    if len(args.run_dirs) < 2:
        raise UsageError("compare needs at least two run directories")
    runs = [load_run(d) for d in args.run_dirs]
    if args.json:
        _print_json([{
            "run_dir": str(r.path), "case": r.case.name, "method": r.method, "seed": r.seed,
            "status": r.stop_reason, "attempts": len(r.attempts),
            "best_attempt": r.best_attempt, "total_nfe": r.total_nfe,
            "best": json.loads(r.best.model_dump_json()),
        } for r in runs])
        return 0
    _console().print(compare_table(runs))
    return 0


def _export_format(text: str) -> str:
    """An argparse type for --format, checked against `export.FORMATS` only when given, so
    that building the parser does not import pydantic."""
    from metatune.export import FORMATS

    if text not in FORMATS:
        raise argparse.ArgumentTypeError(f"invalid choice: {text!r} (choose from "
                                         f"{', '.join(FORMATS)})")
    return text


def _export_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("run_dir", metavar="DIR", help="a run directory (see 'metatune tune --out')")
    p.add_argument("--format", type=_export_format, default="json", metavar="{json,python}",
                   help="json (gains, case, metrics, provenance) or python (a standalone "
                        "discrete PID); default: json")
    p.add_argument("--out", metavar="FILE", default=None, help="write to FILE, not stdout")


@command("export", "Export a run's tuned controller (JSON or Python).", _export_arguments)
def _cmd_export(args: argparse.Namespace) -> int:
    """Export the tuned controller of the run in DIR: as JSON (gains, case, metrics and
    provenance: metatune version, seed, method, run directory), or as a standalone Python
    PID with exactly the simulator's discretisation, to use the gains elsewhere."""
    from pathlib import Path

    from metatune.export import export
    from metatune.inspection import load_run

    text = export(load_run(args.run_dir), args.format)
    if args.out is None:
        sys.stdout.write(text)
    else:
        Path(args.out).write_text(text, encoding="utf-8")
        print(f"{PROG} export: wrote {args.out}", file=sys.stderr)
    return 0


# --------------------------------------------------------------------------- init


def _init_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--plant", required=True, metavar="NAME",
                   help="a registered plant (see 'metatune plugins')")
    p.add_argument("--reference", required=True, type=float, metavar="R",
                   help="the reference the output should reach")
    p.add_argument("--input", required=True, metavar="I",
                   help="the controlled input: its name or index")
    p.add_argument("--output", required=True, metavar="O",
                   help="the controlled state: its name or index")
    p.add_argument("--limits", nargs=2, type=float, metavar=("LO", "HI"),
                   help="actuator limits of the input (default: assumed, and said so)")
    p.add_argument("--x0", nargs="+", type=float, metavar="X",
                   help="initial state, one value per state (default: zeros)")
    p.add_argument("--trim", nargs="+", type=float, metavar="U",
                   help="trim inputs, one value per input (default: zeros)")
    p.add_argument("--dt", type=float, metavar="DT",
                   help="time step (default: suggested from the linearisation)")
    p.add_argument("--horizon", type=float, metavar="T",
                   help="simulated time (default: suggested from the open-loop response)")
    p.add_argument("--targets", nargs=4, type=float, metavar=("MSE", "TS", "MP", "U"),
                   help="targets: MSE, settling time (s), overshoot (%%), effort "
                        "(default: suggested from the open-loop response)")
    p.add_argument("--objective", metavar="TEXT", default="",
                   help="the control objective in words (kept in the case file; with "
                        "--model, turned into targets by an LLM)")
    p.add_argument("--model", metavar="MODEL", default=None,
                   help="a litellm model string; asks it to turn --objective into targets")
    p.add_argument("--api-base", metavar="URL", default=None,
                   help="with --model: an OpenAI-compatible server (Ollama, vLLM, ...)")
    p.add_argument("--name", metavar="N", help="the case study's name (default: PLANT_OUTPUT)")
    p.add_argument("--out", metavar="FILE", help="the case file to write (default: N.toml)")
    p.add_argument("--force", action="store_true", help="overwrite an existing case file")


@command("init", "Write a case file for a plant after an open-loop warm-up.", _init_arguments)
def _cmd_init(args: argparse.Namespace) -> int:
    """Write a case study for PLANT as a TOML file, ready for 'metatune tune FILE'.

    The warm-up linearises the plant at x0 and trim (numerical Jacobian), checks dt
    against forward-Euler stability (|lambda| dt <= 2) and runs an open-loop step of the
    input. What is not given is suggested from that: dt, the horizon, the targets. Each
    suggestion is explained here and as a comment in the file."""
    from pathlib import Path

    from metatune import plugins
    from metatune.case import Targets
    from metatune.warmup import warm_up

    if args.model and not args.objective:
        raise UsageError("--model turns --objective into targets: give --objective TEXT")
    if args.model and args.targets:
        raise UsageError("give --targets or --model with --objective, not both")
    targets = None
    if args.targets:
        targets = Targets(**dict(zip(("mse", "settling", "overshoot", "effort"), args.targets,
                                     strict=True)))
    plant = plugins.get_plant(args.plant)
    warm = warm_up(
        plant, reference=args.reference, input=args.input, output=args.output,
        limits=tuple(args.limits) if args.limits else None, x0=args.x0, trim=args.trim,
        dt=args.dt, horizon=args.horizon, targets=targets, name=args.name,
        objective=args.objective,
    )
    if args.model:
        from metatune.meta.llm.client import LLMError, Settings
        from metatune.warmup import targets_from_objective

        try:
            warm = targets_from_objective(warm, Settings(model=args.model,
                                                         api_base=args.api_base))
        except LLMError as exc:
            raise UsageError(f"the LLM did not give targets: {exc}") from exc
    out = Path(args.out or f"{warm.case.name}.toml")
    if out.exists() and not args.force:
        raise UsageError(f"{out} exists; choose another --out or pass --force")
    out.write_text(warm.to_toml(), encoding="utf-8")
    from rich.markup import escape

    console = _console()
    for note in warm.notes:
        console.print(f"[bold]{note.key}[/bold] = {escape(note.value)}: {escape(note.reason)}")
    for warning in warm.warnings:
        console.print(f"[yellow]warning:[/yellow] {escape(warning)}")
    console.print(f"wrote {out}; tune it with 'metatune tune {out}'")
    return 0


# --------------------------------------------------------------------------- bench


def _bench_arguments(p: argparse.ArgumentParser) -> None:
    from metatune.bench.command import add_arguments

    add_arguments(p)


@command("bench", "Benchmark methods over case studies and seeds, beside the paper's numbers.",
         _bench_arguments)
def _cmd_bench(args: argparse.Namespace) -> int:
    """Run a (case, method, seed) grid; see 'metatune bench --help'."""
    from metatune.bench.command import run

    return run(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
