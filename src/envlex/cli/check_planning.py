"""``envlex check-planning``: can the planner reach what the demonstrations reached?

Training clauses with a non-empty aligned action segment are sampled with a fixed seed.
For each, the goal is the Section 6 postcondition of the segment (atoms it added, negations
of atoms it removed); the planner plans it from the recorded environment before the
segment, the simulator runs the plan, and we check that the goal holds at the end.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from envlex.world.environment import Environment, Literal

DESCRIPTION = (
    "Sample training clauses (fixed seed; training ids only) whose aligned segment has at "
    "least one action; use as goal the atoms the demonstrated segment changed (added atoms and "
    "negated removed atoms); plan it with the configured planner from the recorded start "
    "environment; run the plan in the simulator and check the goal holds. Prints counts of "
    "problems, solved and goal_reached, and the median and 95th percentile seconds per planner "
    "call. The plan cache is bypassed unless --cache is given, so the times are real calls."
)


@dataclass(frozen=True)
class PlanningCase:
    """One check-planning problem: a clause's segment start and the postcondition it reached."""

    example_id: int
    clause: int
    before: Environment
    goal: frozenset[Literal]
    demo_length: int

    def __str__(self) -> str:
        return f"example {self.example_id} clause {self.clause}"


def sample_cases(corpus: Any, n: int, seed: int) -> list[PlanningCase]:
    """``n`` training clauses with a non-empty aligned segment, drawn with ``seed``.

    The order is that of (example id, clause index), so any prefix size gives the same
    sample for the same seed.
    """
    from envlex.semantics.logical_form import changed_postcondition

    pool: list[tuple[int, int]] = []
    for ex in corpus.examples(corpus.train_ids):
        for i, c in enumerate(ex.clauses):
            if c.aligned and ex.segment(i)[1]:
                pool.append((ex.id, i))
    rng = random.Random(seed)
    chosen = sorted(rng.sample(pool, min(n, len(pool))))
    out = []
    for ex_id, i in chosen:
        before, actions, after = corpus[ex_id].segment(i)
        goal = changed_postcondition(before.atoms, after.atoms)
        out.append(PlanningCase(ex_id, i, before, frozenset(goal), len(actions)))
    return out


def register(subparsers: Any) -> None:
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
    p.add_argument("--quiet", action="store_true", help="no progress bar or failure list")
    p.set_defaults(func=run)


def percentile(values: Sequence[float], q: float) -> float | None:
    """The ``q``-th percentile (linear interpolation, as numpy's default), ``None`` if empty."""
    if not values:
        return None
    xs = sorted(values)
    pos = (len(xs) - 1) * q / 100.0
    lo = int(pos)
    hi = min(lo + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (pos - lo)


def check_planning(
    cases: Sequence[PlanningCase],
    planner: Any,
    simulator: Any,
    *,
    timeout: float | None = None,
    progress: bool = False,
    failures: list[tuple[PlanningCase, Any]] | None = None,
) -> dict[str, Any]:
    """Plan and simulate every case; the summary figures (and failing cases, if asked)."""
    from tqdm import tqdm

    from envlex.planning.solve import solve_goal

    statuses: Counter[str] = Counter()
    seconds: list[float] = []
    cpu: list[float] = []  # the planner processes' CPU time: robust to a busy machine
    solved = reached = trivial = hits = 0
    plan_lengths: list[int] = []
    for case in tqdm(
        cases, desc="check-planning", unit="problem", disable=not progress, file=sys.stderr
    ):
        sol = solve_goal(case.before, case.goal, planner, simulator, timeout=timeout, memo=False)
        if not case.before.holds(case.goal):
            seconds.append(sol.result.seconds)
            hits += sol.result.cached
            if sol.result.cpu_seconds is not None:
                cpu.append(sol.result.cpu_seconds)
        else:
            trivial += 1
        statuses[sol.status.value] += 1
        solved += sol.solved
        reached += sol.verified is True
        if sol.solved:
            plan_lengths.append(len(sol.actions))
        if sol.verified is not True and failures is not None:
            failures.append((case, sol))
    return {
        "problems": len(cases),
        "solved": solved,
        "goal_reached": reached,
        "goal_reached_rate": round(reached / len(cases), 4) if cases else 0.0,
        "trivial": trivial,
        "by_status": dict(sorted(statuses.items())),
        "planner_calls": len(seconds),
        "cache_hits": hits,
        "median_s": _round(percentile(seconds, 50)),
        "p95_s": _round(percentile(seconds, 95)),
        "median_cpu_s": _round(percentile(cpu, 50)),
        "p95_cpu_s": _round(percentile(cpu, 95)),
        "mean_plan_length": round(sum(plan_lengths) / len(plan_lengths), 2)
        if plan_lengths
        else None,
        "mean_demo_length": round(sum(c.demo_length for c in cases) / len(cases), 2)
        if cases
        else None,
    }


def _round(x: float | None) -> float | None:
    return None if x is None else round(x, 4)


def run(args: argparse.Namespace) -> int:
    """Run ``check-planning``; exit 0 (the figures are the result, not a pass/fail)."""
    from envlex.config import load_config
    from envlex.errors import InputError
    from envlex.planning.planners import make_planner, planner_config
    from envlex.world.simulator import default_simulator
    from envlex.world.veil import load_corpus

    if args.sample <= 0:
        raise InputError(f"--sample must be positive, not {args.sample}")
    if args.timeout is not None and args.timeout <= 0:
        raise InputError(f"--timeout must be positive, not {args.timeout}")
    config = load_config(getattr(args, "config", None))
    seed = int(config.get("seed", 13)) if args.seed is None else args.seed
    planner = make_planner(args.planner, config, cache=args.cache)
    corpus = load_corpus(args.corpus)
    cases = sample_cases(corpus, args.sample, seed)
    failures: list[tuple[PlanningCase, Any]] = []
    progress = not args.quiet and sys.stderr.isatty()
    summary = check_planning(
        cases,
        planner,
        default_simulator(),
        timeout=args.timeout,
        progress=progress,
        failures=failures,
    )
    summary = {
        **summary,
        "planner": planner.name,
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
            f"({100 * summary['goal_reached_rate']:.1f}%), {summary['trivial']} already true; "
            f"per call median {summary['median_s']} s, p95 {summary['p95_s']} s "
            f"(planner CPU median {summary['median_cpu_s']} s, p95 {summary['p95_cpu_s']} s)"
        )
    return 0
