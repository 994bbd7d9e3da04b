"""``envlex demo``: train on the bundled household demo set and run a few instructions."""

from __future__ import annotations

import argparse
import sys

from envlex.config import load_config

NAME = "demo"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        NAME,
        help="train on the bundled demo household and run a few instructions",
        description="Train on data/demo/train.json (short demonstrated instructions in a "
        "household written for envlex, nothing from VEIL-500), then carry out the instructions "
        "of data/demo/instructions.json, among them verbs never seen in training, and print "
        "for each the clauses, postconditions with their origin, plans and the net change.",
    )
    p.add_argument("--planner", metavar="NAME", help="planner (default from envlex.toml)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from envlex.demo import run_demo

    config = load_config(getattr(args, "config", None))
    return run_demo(
        sys.stdout, planner=args.planner, config=config, quiet=args.quiet, as_json=args.json
    )
