"""The ``envlex`` command line: one module per subcommand, each with ``register`` and ``run``.

A subcommand module defines ``register(subparsers)`` that adds its parser and sets
``func=run`` on it; ``run(args) -> int`` returns the exit status.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from envlex.errors import EnvlexError

#: Subcommand modules under ``envlex.cli``, in the order ``--help`` lists them.
COMMANDS: tuple[str, ...] = (
    "check_domain",
    "pddl_cmd",
    "check_planning",
    "ground_eval",
    "parse_eval",
    "eval_cmd",
    "run_cmd",
    "train_cmd",
    "demo_cmd",
    "predict",
    "new_verbs_cmd",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="envlex",
        description="Environment-driven lexicon induction for household instructions "
        "(Misra et al., ACL 2015), around an off-the-shelf PDDL planner.",
    )
    parser.add_argument(
        "--config", metavar="FILE", help="configuration file (default: ./envlex.toml if present)"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"envlex.cli.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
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
    sys.exit(main())
