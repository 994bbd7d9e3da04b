"""``envlex pddl``: write the domain and one problem (an example's step and a goal) to files."""

from __future__ import annotations

import argparse
from pathlib import Path

from envlex.errors import InputError
from envlex.planning.pddl import domain_text, problem_text
from envlex.semantics.logical_form import parse_postcondition
from envlex.world.veil import load_corpus


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "pddl",
        help="write domain.pddl and a problem for an example's environment and a goal",
        description="Compile the recorded environment before step K of example N and a goal "
        "(a conjunction such as '(On Kettle StoveFire_2) & !(Grasping Robot Kettle)') to PDDL. "
        "Writes DIR/domain.pddl and DIR/exN-stepK.pddl for inspection or an external planner.",
    )
    p.add_argument("--example", type=int, required=True, metavar="N", help="example id")
    p.add_argument(
        "--step", type=int, default=0, metavar="K", help="environment before step K (default 0)"
    )
    p.add_argument("--goal", required=True, help="goal literals joined by '&', negation '!'")
    p.add_argument(
        "-o",
        "--output",
        default="problems",
        metavar="DIR",
        help="output directory (default problems/)",
    )
    p.add_argument("--corpus", metavar="DIR", help="VEIL-500 directory (default: lookup)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    corpus = load_corpus(args.corpus)
    envs = corpus[args.example].demo.environments
    if not 0 <= args.step < len(envs):
        raise InputError(f"example {args.example} has steps 0..{len(envs) - 1}, not {args.step}")
    env = envs[args.step]
    try:
        goal = parse_postcondition(args.goal)
    except ValueError as exc:
        raise InputError(f"bad --goal: {exc}") from None
    for lit in goal:
        unknown = [o for o in lit.atom.objects if o not in env.by_name]
        if unknown:
            raise InputError(
                f"bad --goal: {', '.join(unknown)} not in example {args.example}'s objects"
            )
    try:
        text = problem_text(env, goal, name=f"ex{args.example}-step{args.step}")
    except ValueError as exc:
        raise InputError(f"bad --goal: {exc}") from None
    out = Path(args.output)
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / "domain.pddl").write_text(domain_text(), encoding="utf-8")
        prob = out / f"ex{args.example}-step{args.step}.pddl"
        prob.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{out}: cannot write: {exc.strerror}") from None
    print(f"wrote {out / 'domain.pddl'} and {prob}")
    return 0
