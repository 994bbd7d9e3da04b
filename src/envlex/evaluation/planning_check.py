"""Can the planner reach what the demonstrations reached? (``envlex check-planning``)

Training clauses with a non-empty aligned action segment are sampled with a fixed seed.
For each, the goal is the Section 6 postcondition of the segment (atoms it added, negations
of atoms it removed); the planner plans it from the recorded environment before the
segment, the simulator runs the plan, and we check that the goal holds at the end.
"""

from __future__ import annotations

import random
import sys
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from tqdm import tqdm

from envlex.planning.solve import Solution, solve_goal
from envlex.protocols import Planner, Simulator
from envlex.semantics.logical_form import changed_postcondition
from envlex.world.environment import Environment, Literal
from envlex.world.veil import Corpus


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


def sample_cases(corpus: Corpus, n: int, seed: int) -> list[PlanningCase]:
    """``n`` training clauses with a non-empty aligned segment, drawn with ``seed``.

    The order is that of (example id, clause index), so any prefix size gives the same
    sample for the same seed.
    """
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


def percentile(values: Sequence[float], q: float) -> float | None:
    """The ``q``-th percentile (linear interpolation, as numpy's default), ``None`` if empty."""
    if not values:
        return None
    xs = sorted(values)
    pos = (len(xs) - 1) * q / 100.0
    lo = int(pos)
    hi = min(lo + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (pos - lo)


@dataclass(frozen=True)
class CaseOutcome:
    """What ``check-planning`` keeps of one case."""

    status: str
    solved: bool
    reached: bool
    trivial: bool
    seconds: float | None
    cpu_seconds: float | None
    cached: bool
    plan_length: int | None
    solution: Solution


def check_case(
    case: PlanningCase,
    planner: Planner,
    simulator: Simulator,
    timeout: float | None = None,
    prune: bool = False,
) -> CaseOutcome:
    """Plan and simulate one case."""
    sol = solve_goal(
        case.before, case.goal, planner, simulator, timeout=timeout, memo=False, prune=prune
    )
    trivial = case.before.holds(case.goal)
    return CaseOutcome(
        sol.status.value,
        sol.solved,
        sol.verified is True,
        trivial,
        None if trivial else sol.result.seconds,
        None if trivial else sol.result.cpu_seconds,
        bool(sol.result.cached),
        len(sol.actions) if sol.solved else None,
        sol,
    )


def _check_chunk(
    state: tuple[Planner, Simulator], cases: Sequence[PlanningCase], timeout: float | None,
    prune: bool,
) -> list[CaseOutcome]:
    planner, simulator = state
    return [check_case(c, planner, simulator, timeout, prune) for c in cases]


def check_planning(
    cases: Sequence[PlanningCase],
    planner: Planner,
    simulator: Simulator,
    *,
    timeout: float | None = None,
    prune: bool = False,
    progress: bool = False,
    failures: list[tuple[PlanningCase, Solution]] | None = None,
    scheduler: str | None = None,
    jobs: int = 2,
) -> dict[str, Any]:
    """Plan and simulate every case; the summary figures (and failing cases, if asked).

    ``scheduler`` plans the cases on a Dask cluster (an address, or ``"local"`` for a
    LocalCluster of ``jobs`` workers); the figures are the same apart from the times."""
    if scheduler:
        outcomes = _on_cluster(cases, planner, simulator, timeout, prune, scheduler, jobs)
    else:
        outcomes = [
            check_case(case, planner, simulator, timeout, prune)
            for case in tqdm(
                cases, desc="check-planning", unit="problem", disable=not progress,
                file=sys.stderr,
            )
        ]
    statuses: Counter[str] = Counter(o.status for o in outcomes)
    seconds = [o.seconds for o in outcomes if o.seconds is not None]
    # the planner processes' CPU time: robust to a busy machine
    cpu = [o.cpu_seconds for o in outcomes if o.cpu_seconds is not None and not o.trivial]
    plan_lengths = [o.plan_length for o in outcomes if o.plan_length is not None]
    if failures is not None:
        failures += [(c, o.solution) for c, o in zip(cases, outcomes, strict=True) if not o.reached]
    reached = sum(o.reached for o in outcomes)
    return {
        "problems": len(cases),
        "solved": sum(o.solved for o in outcomes),
        "goal_reached": reached,
        "goal_reached_rate": round(reached / len(cases), 4) if cases else 0.0,
        "trivial": sum(o.trivial for o in outcomes),
        "by_status": dict(sorted(statuses.items())),
        "planner_calls": len(seconds),
        # pruned problems without a plan that checks out, planned again in full
        "full_problem_retries": sum(o.solution.full_problem for o in outcomes),
        "cache_hits": sum(o.cached for o in outcomes if not o.trivial),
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


def _on_cluster(
    cases: Sequence[PlanningCase],
    planner: Planner,
    simulator: Simulator,
    timeout: float | None,
    prune: bool,
    scheduler: str,
    jobs: int,
) -> list[CaseOutcome]:
    from envlex.evaluation.distributed import client_for, cluster_workers, run_tasks

    out: dict[int, list[CaseOutcome]] = {}
    with client_for(scheduler, jobs) as client:
        size = max(1, -(-len(cases) // (cluster_workers(client) * 4)))
        starts = list(range(0, len(cases), size))
        tasks = [(list(cases[s : s + size]), timeout, prune) for s in starts]
        where = {id(t): s for t, s in zip(tasks, starts, strict=True)}

        def done(task: tuple, result: list[CaseOutcome]) -> None:
            out[where[id(task)]] = result

        run_tasks(client, (planner, simulator), _check_chunk, tasks, done)
    return [o for s in sorted(out) for o in out[s]]


def _round(x: float | None) -> float | None:
    return None if x is None else round(x, 4)
