"""``envlex run``: carry out one instruction in an environment and show what happened.

It prints the clauses parsed, for each the chosen postcondition and where it came from (a
lexicon entry learned from a training clause, or the test-time search), the plan, and the
net change to the environment; ``--json`` gives the same as one object with timings, and
``--emit-pddl DIR`` writes the domain and each clause's planning problem. The work is
:class:`envlex.pipeline.Pipeline`'s; this module parses the options and prints.
"""

from __future__ import annotations

import argparse
import gc
import json
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TextIO

from envlex.cli import ends_with_command
from envlex.config import load_config
from envlex.errors import InputError
from envlex.pipeline import (
    EXIT_NONE_GROUNDED,
    EXIT_PLANNER_FAILED,
    Pipeline,
    RunReport,
    format_report,
    report_json,
)
from envlex.pipeline.report import printable
from envlex.world.environment import Environment
from envlex.world.instruction import Clause

NAME = "run"


def resolve_input(args: argparse.Namespace) -> tuple[Environment, str, str, list[Clause] | None]:
    """``(environment, its source, text, corpus clauses or None)`` from the options."""
    from envlex.world.envfile import load_environment

    if args.example is not None and args.env:
        raise InputError("give either --env FILE or --example N, not both")
    corpus_clauses = None
    if args.example is not None:
        from envlex.world.veil import load_corpus

        corpus = load_corpus(args.corpus)
        ex = corpus[args.example]
        env, source = ex.demo.initial, f"VEIL-500 example {args.example} (start environment)"
        text = ex.text if args.text is None else args.text
        if args.text is None:
            corpus_clauses = [c.clause for c in ex.clauses]
    elif args.env:
        env, source = load_environment(args.env, args.corpus), args.env
        text = args.text
    else:
        raise InputError("no environment: give --env FILE (JSON or .instenv) or --example N")
    if text is None:
        raise InputError('no instruction: give --text "..." (or --example N for its own text)')
    if not text.strip():
        raise InputError('the instruction text is empty: give --text "put the mug on the table"')
    if args.parser == "corpus" and corpus_clauses is None:
        raise InputError(
            "--parser corpus needs --example N without --text "
            "(it uses the corpus parse of that text)"
        )
    return env, source, text, corpus_clauses


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        NAME,
        help="carry out an instruction in an environment and show what happened",
        description="Parse an instruction into clauses, choose a postcondition for each with "
        "the trained model (lexicon entry or test-time search), plan it, simulate the plan, and "
        "print the clauses, postconditions with their origin, plans and the net change. "
        "Exit status: 0 at least one clause carried out, 2 bad input, 3 no clause could be "
        "grounded, 4 no clause grounded because the planner failed (error or time-out), "
        "130 interrupted.",
        epilog="examples:\n"
        "  envlex run --env data/demo/env-flat.json --text 'switch on the tv'\n"
        "  envlex run --example 12 --json\n"
        "  envlex run --example 12 --parser corpus --emit-pddl problems/\n"
        "  envlex run --env data/demo/env-home.json --text 'fill the kettle' --picture run.svg",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--env",
        metavar="FILE",
        help="environment: a JSON environment file, a VEIL-500 .instenv (first step), or example:N",
    )
    p.add_argument(
        "--example",
        type=int,
        metavar="N",
        help="a VEIL-500 example: its start environment (and its text unless --text)",
    )
    p.add_argument("--text", metavar="TEXT", help="the instruction")
    p.add_argument(
        "--parser",
        choices=("envlex", "corpus"),
        default="envlex",
        help="envlex's parser (default) or the corpus parse of --example N",
    )
    p.add_argument(
        "--model",
        metavar="FILE",
        help="trained model file (envlex train -o FILE); default: train on VEIL-500 "
        "training texts if found, else on the demo set (cached after the first run)",
    )
    p.add_argument(
        "--planner",
        metavar="NAME",
        help="planner by name, e.g. fd-grounded-ff, fast-downward, symk (default from envlex.toml)",
    )
    p.add_argument("--corpus", metavar="DIR", help="VEIL-500 directory (default: looked up)")
    p.add_argument(
        "--emit-pddl",
        metavar="DIR",
        help="write domain.pddl and clause-NN.pddl (+ .plan) for each solved clause",
    )
    p.add_argument(
        "--time-limit",
        type=float,
        metavar="SECONDS",
        help="seconds this run may spend choosing and planning; then the remaining clauses get "
        "no actions and the report says so (default: [run] time_limit, 45; 0: no limit)",
    )
    p.add_argument(
        "--system",
        choices=("envlex", "paper"),
        help="envlex (the paper's full model with the [envlex] parts) or paper (the paper's "
        "full model); default: [run] system, envlex",
    )
    p.add_argument(
        "--picture",
        metavar="FILE",
        help="write an SVG picture of the environment before and after, changes highlighted",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object (with timings)")
    out = p.add_mutually_exclusive_group()
    out.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="print only the actions, one per line; no progress or notes",
    )
    out.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="also report each planner call (with cache hits) and the chosen entries",
    )
    p.set_defaults(func=run)


@contextmanager
def _no_cycle_collection() -> Iterator[None]:
    # One instruction in its own process: what choosing allocates (hundreds of thousands of
    # small acyclic objects) is freed by reference counting; the cyclic collector would only
    # rescan it. A long-lived process (envlex serve) keeps it on.
    was_on = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_on:
            if ends_with_command():
                # Re-enabled, the collector's first run would scan everything the instruction
                # made (tens of milliseconds) only to find it alive: entry() moves it out of
                # reach at exit anyway, so it is moved now.
                gc.freeze()
            gc.enable()


def run(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    run_over: dict[str, object] = {}
    if args.time_limit is not None:
        run_over["time_limit"] = args.time_limit
    if args.system is not None:
        run_over["system"] = args.system
    overrides = {"run": run_over} if run_over else {}
    config = load_config(getattr(args, "config", None), overrides)
    quiet = args.quiet or args.json
    env, source, text, corpus_clauses = resolve_input(args)
    load_env_s = time.perf_counter() - t0
    pipe = Pipeline.from_config(
        config,
        model=args.model,
        planner=args.planner,
        corpus_dir=args.corpus,
        note=None if quiet else _note,
        progress=not quiet,
        log_planner=sys.stderr if args.verbose else None,
    )
    with _no_cycle_collection():
        rep = pipe.run(
            text,
            env,
            clauses=corpus_clauses if args.parser == "corpus" else None,
            env_source=source,
            parser=args.parser,
            emit_dir=Path(args.emit_pddl) if args.emit_pddl else None,
        )
    rep.timings["load_env_s"] = load_env_s
    if args.picture:
        from envlex.report.picture import write_picture

        write_picture(args.picture, rep.initial, rep.final, text)
    rep.timings["total_s"] = time.perf_counter() - t0
    emit(rep, args, sys.stdout)
    if not rep.clauses:
        print(
            f'envlex run: no clause found in the text "{printable(text)}": nothing to ground',
            file=sys.stderr,
        )
    elif rep.exit_status == EXIT_NONE_GROUNDED:
        print(
            "envlex run: no clause could be grounded (no satisfiable postcondition)",
            file=sys.stderr,
        )
    elif rep.exit_status == EXIT_PLANNER_FAILED:
        print(
            "envlex run: no clause could be grounded: the planner failed (see each clause's "
            "planner calls)",
            file=sys.stderr,
        )
    return rep.exit_status


def _note(msg: str) -> None:
    print(f"envlex: {msg}", file=sys.stderr)


def emit(rep: RunReport, args: argparse.Namespace, out: TextIO) -> None:
    """Print the report as ``--json``, ``--quiet`` or text asks."""
    if args.json:
        print(json.dumps(report_json(rep), indent=1), file=out)
    elif args.quiet:
        for a in rep.actions:
            print(a, file=out)
    else:
        print(format_report(rep, args.verbose), file=out)
