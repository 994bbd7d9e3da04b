"""``envlex check-planning``: can the planner reach what the demonstrations reached?

The work is :mod:`envlex.evaluation.planning_check`'s; this module parses and prints.
"""

from __future__ import annotations

import argparse
import json
import sys

from envlex.config import load_config
from envlex.errors import InputError
from envlex.evaluation.planning_check import PlanningCase, check_planning, sample_cases
from envlex.planning.planners import make_planner, planner_config
from envlex.planning.solve import PlanningConfig, Solution
from envlex.world.simulator import default_simulator
from envlex.world.veil import load_corpus

DESCRIPTION = (
    "Sample training clauses (fixed seed; training ids only) whose aligned segment has at "
    "least one action; use as goal the atoms the demonstrated segment changed (added atoms and "
    "negated removed atoms); plan it with the configured planner from the recorded start "
    "environment; run the plan in the simulator and check the goal holds. Prints counts of "
    "problems, solved and goal_reached, and the median and 95th percentile seconds per planner "
    "call. The plan cache is bypassed unless --cache is given, so the times are real calls."
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``check-planning`` subcommand."""
    p = subparsers.add_parser(
        "check-planning",
        help="plan demonstrated postconditions of training clauses and check them in the simulator",
        description=DESCRIPTION,
    )
    p.add_argument("--corpus", metavar="DIR", help="VEIL-500 directory (default: looked up)")
    p.add_argument("--sample", type=int, default=300, metavar="N", help="clauses to check (300)")
    p.add_argument("--seed", type=int, help="sampling seed (default: seed in envlex.toml)")
    p.add_argument("--planner", metavar="NAME", help="planner name (default: [planner] name)")
    p.add_argument("--timeout", type=float, metavar="S", help="seconds per planner call")
    p.add_argument("--cache", action="store_true", help="use the configured plan cache")
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    p.add_argument(
        "--show", type=int, default=10, metavar="K", help="failures listed on stderr (10)"
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="plan on a Dask cluster: the scheduler's address (tcp://host:8786) or 'local' for "
        "a LocalCluster of --jobs workers; the figures are the same apart from the times",
    )
    p.add_argument(
        "--jobs", type=int, default=2, metavar="N", help="workers of --scheduler local (2)"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar or failure list")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``check-planning``; exit 0 (the figures are the result, not a pass/fail)."""
    if args.sample <= 0:
        raise InputError(f"--sample must be positive, not {args.sample}")
    if args.timeout is not None and args.timeout <= 0:
        raise InputError(f"--timeout must be positive, not {args.timeout}")
    if getattr(args, "jobs", 2) < 1:
        raise InputError(f"--jobs must be at least 1, not {args.jobs}")
    config = load_config(getattr(args, "config", None))
    seed = int(config.get("seed", 13)) if args.seed is None else args.seed
    planner = make_planner(args.planner, config, cache=args.cache)
    corpus = load_corpus(args.corpus)
    cases = sample_cases(corpus, args.sample, seed)
    failures: list[tuple[PlanningCase, Solution]] = []
    progress = not args.quiet and sys.stderr.isatty()
    prune = PlanningConfig.from_config(config).prune
    summary = check_planning(
        cases,
        planner,
        default_simulator(),
        timeout=args.timeout,
        prune=prune,
        progress=progress,
        failures=failures,
        scheduler=getattr(args, "scheduler", None),
        jobs=getattr(args, "jobs", 2),
    )
    summary = {
        **summary,
        "planner": planner.name,
        "prune": prune,
        "seed": seed,
        "sample": args.sample,
        "timeout_s": args.timeout or float(planner_config(config).get("timeout", 20.0)),
    }
    if not args.quiet:
        for case, sol in failures[: args.show]:
            goal = " & ".join(str(lit) for lit in sorted(case.goal))
            why = sol.message or sol.status.value
            print(
                f"check-planning: {case}: {sol.status.value}, goal {goal}: {why}", file=sys.stderr
            )
    if args.json:
        print(json.dumps(summary, sort_keys=False))
    else:
        print(
            f"planner {summary['planner']}: {summary['problems']} problems, "
            f"{summary['solved']} solved, {summary['goal_reached']} goal reached "
            f"({100 * summary['goal_reached_rate']:.1f}%), {summary['trivial']} already true, "
            f"{summary['full_problem_retries']} planned again in full; "
            f"per call median {summary['median_s']} s, p95 {summary['p95_s']} s "
            f"(planner CPU median {summary['median_cpu_s']} s, p95 {summary['p95_cpu_s']} s)"
        )
    return 0
