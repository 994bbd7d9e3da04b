"""The ``envlex`` command line: one module per subcommand, each with ``register`` and ``run``.

A subcommand module defines ``register(subparsers)`` that adds its parser and sets
``func=run`` on it; ``run(args) -> int`` returns the exit status.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import threading
from collections.abc import Sequence

from envlex.errors import EnvlexError

#: Subcommand name -> its module under ``envlex.cli``, in the order ``--help`` lists them.
#: Only the chosen subcommand's module is imported (some pull in nltk or the corpus readers,
#: which ``envlex run`` on a JSON environment does not need).
COMMANDS: dict[str, str] = {
    "corpus": "corpus_cmd",
    "check-domain": "check_domain",
    "pddl": "pddl_cmd",
    "check-planning": "check_planning",
    "realize-eval": "realize_eval_cmd",
    "realign-eval": "realign_eval_cmd",
    "ground-eval": "ground_eval",
    "parse-eval": "parse_eval",
    "eval": "eval_cmd",
    "report": "report_cmd",
    "ubl-eval": "ubl_eval",
    "run": "run_cmd",
    "train": "train_cmd",
    "demo": "demo_cmd",
    "serve": "serve_cmd",
    "predict": "predict",
    "new-verbs": "new_verbs_cmd",
}


def _chosen_command(argv: Sequence[str]) -> str | None:
    """The subcommand ``argv`` names (skipping ``--config FILE``), or ``None``."""
    args = list(argv)
    i = 0
    while i < len(args):
        a = args[i]
        if a == "--config":
            i += 2
            continue
        if a.startswith("-"):
            i += 1
            continue
        return a if a in COMMANDS else None
    return None


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The parser; given ``argv`` naming a subcommand, with only that subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="envlex",
        description="Environment-driven lexicon induction for household instructions "
        "(Misra et al., ACL 2015), around an off-the-shelf PDDL planner.",
    )
    parser.add_argument(
        "--config", metavar="FILE", help="configuration file (default: ./envlex.toml if present)"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    chosen = _chosen_command(argv) if argv is not None else None
    for name, module in COMMANDS.items():
        if chosen is None or name == chosen:
            importlib.import_module(f"envlex.cli.{module}").register(sub)
    return parser


def _terminate(signum: int, frame: object) -> None:
    # SIGTERM unwinds like Ctrl-C: planner processes are ended, temporary files removed.
    raise SystemExit(128 + signum)


#: First-generation threshold of the cyclic garbage collector in a command's process: choosing
#: postconditions allocates hundreds of thousands of small objects per instruction, few of
#: them cyclic, and Python's 700 collected them over and over.
GC_THRESHOLD = 20_000


#: Whether this process ends when the command does (set by :func:`entry`).
_ENDS_WITH_COMMAND = False


def ends_with_command() -> bool:
    """Whether the process ends when the command does (it runs :func:`entry`): what the
    command made may then be left out of the cyclic collector's reach."""
    return _ENDS_WITH_COMMAND


def entry() -> int:
    """The ``envlex`` process (console script, ``python -m envlex``): :func:`main` with the
    collector tuned for a process that ends when the command does."""
    import gc

    global _ENDS_WITH_COMMAND
    _ENDS_WITH_COMMAND = True
    gc.set_threshold(GC_THRESHOLD, *gc.get_threshold()[1:])
    try:
        return main()
    finally:
        # What the command made lives until the process ends: moved out of the collector's
        # reach, the interpreter's collections at exit skip it.
        gc.freeze()


def main(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` (the process's arguments by default), run the subcommand, return its
    exit status."""
    import signal

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminate)
    return _main(argv)


def _main(argv: Sequence[str] | None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except EnvlexError as exc:
        print(f"envlex {args.command}: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"envlex {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(entry())
