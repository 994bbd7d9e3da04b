"""Plan a postcondition from an environment: the one entry point the layers above use.

``solve_goal`` compiles (environment, goal) to PDDL, asks a :class:`Planner`, decodes the
plan into VEIL actions and, given a simulator, checks that the plan runs and reaches the
goal, then applies the plan-shaping steps it is given (:mod:`envlex.planning.shaping`).
:class:`GoalSolver` binds planner, simulator and shaping once, so every system that plans
plans the same way. Planner calls cost a subprocess each (about a quarter of a second), so:

- a goal that already holds is answered without calling the planner;
- answers are memoised in the process on (planner, environment, goal), because search over
  logical forms asks for the same plans again and again (the disk cache in
  :class:`~envlex.planning.planners.CachedPlanner` carries them across processes).
"""

from __future__ import annotations

import contextlib
import time
from collections import OrderedDict
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextvars import ContextVar
from dataclasses import dataclass, replace
from typing import Any

from envlex.errors import InputError
from envlex.planning import pddl
from envlex.planning.planners import PlanResult, PlanStatus, planner_identity
from envlex.planning.relevance import prune as prune_env
from envlex.planning.shaping import (
    DEFAULT_STEPS,
    LEARNED_STYLE,
    check_steps,
    configured_steps,
    shape,
)
from envlex.planning.style import Style
from envlex.protocols import Planner, PlanStore, Simulator
from envlex.world.action import Action
from envlex.world.environment import Environment, Literal


@dataclass(frozen=True)
class Solution:
    """The answer to one planning request.

    ``status`` is the planner's (``ERROR`` also when its plan cannot be decoded);
    ``verified`` is ``None`` without a simulator, else whether every action was applicable
    and the goal holds in ``final``, the simulated end environment. ``problem`` is the PDDL
    problem text given to the planner (empty when the goal already held and none was asked).
    ``actions`` are the plan after shaping; ``planned`` the planner's own, before it.
    ``full_problem``: relevance pruning was asked, and the pruned problem gave no plan that
    checks out, so this answer is the full problem's.
    """

    status: PlanStatus
    actions: tuple[Action, ...]
    result: PlanResult
    problem: str
    verified: bool | None = None
    final: Environment | None = None
    message: str = ""
    planned: tuple[Action, ...] = ()
    full_problem: bool = False

    @property
    def solved(self) -> bool:
        return self.status is PlanStatus.SOLVED

    @property
    def ok(self) -> bool:
        """Solved, and not refuted by the simulator (when one was asked)."""
        return self.solved and self.verified is not False


_MEMO: OrderedDict[tuple, Solution] = OrderedDict()
_MEMO_MAX = 4096  # problem texts are a few kB each: keep the memo to tens of MB
_memo_counts = {"hits": 0, "misses": 0}


def clear_memo() -> None:
    """Forget every memoised solution (and reset the counters)."""
    _MEMO.clear()
    _memo_counts.update(hits=0, misses=0)


def memo_stats() -> dict[str, int]:
    """Hits, misses and size of the in-process memo."""
    return {**_memo_counts, "size": len(_MEMO)}


#: The monotonic time by which the current run must be done (``None``: no limit); one per
#: thread or task, so concurrent runs of a server each have their own.
_DEADLINE: ContextVar[float | None] = ContextVar("envlex_deadline", default=None)


@contextlib.contextmanager
def time_limit(seconds: float | None) -> Iterator[None]:
    """Within the block, planner calls share a budget of ``seconds`` (``None``: unlimited):
    each call's time-out is cut to what is left, and once it is spent no planner is called
    (the answer is ``TIMEOUT`` with a message saying so)."""
    token = _DEADLINE.set(None if seconds is None else time.monotonic() + seconds)
    try:
        yield
    finally:
        _DEADLINE.reset(token)


def time_left() -> float | None:
    """Seconds left of the current :func:`time_limit` (``None`` without one)."""
    deadline = _DEADLINE.get()
    return None if deadline is None else deadline - time.monotonic()


def solve_goal(
    env: Environment,
    goal: Iterable[Literal],
    planner: Planner,
    simulator: Simulator | None = None,
    *,
    timeout: float | None = None,
    memo: bool = True,
    shaping: Sequence[str] = (),
    prune: bool = False,
    style: Style | None = None,
) -> Solution:
    """Plan from ``env`` to a state where every literal of ``goal`` holds.

    A goal that holds already is ``SOLVED`` with no actions and no planner call. With a
    ``simulator`` the plan is executed and ``verified`` says whether it reaches the goal; the
    ``shaping`` steps (which need the simulator) then rewrite a solved plan; the step
    ``learned_style`` uses ``style``. Timeouts and errors are not memoised (they may go away
    with another try). A plan that the simulator confirms is handed to a plan cache
    (:class:`~envlex.protocols.PlanStore`) to keep; a cached plan that fails the check is
    dropped from the cache and planned afresh. With ``prune`` the planner first gets the
    problem with only the objects the goal can involve (:mod:`envlex.planning.relevance`); when
    that yields no plan that checks out in the full environment, the full problem is planned
    (not after a timeout: the full problem is larger).
    """
    steps = check_steps(shaping)
    if steps and simulator is None:
        raise ValueError("plan shaping needs a simulator")
    goal = frozenset(goal)
    if env.holds(goal):
        result = PlanResult(PlanStatus.SOLVED, (), planner.name, 0.0, "goal already holds")
        return Solution(
            PlanStatus.SOLVED, (), result, "", True if simulator is not None else None, env
        )
    key = (
        planner_identity(planner),
        env,
        goal,
        simulator is not None,
        timeout,
        steps,
        prune,
        style,
    )
    if memo and key in _MEMO:
        _memo_counts["hits"] += 1
        _MEMO.move_to_end(key)
        return _MEMO[key]
    _memo_counts["misses"] += 1

    left = time_left()
    if left is not None and left <= 0:
        msg = "the run's time limit was reached: no planner call"
        result = PlanResult(PlanStatus.TIMEOUT, (), planner.name, 0.0, msg)
        return Solution(PlanStatus.TIMEOUT, (), result, "", message=msg)
    limit = timeout if timeout is not None else getattr(planner, "timeout", None)
    if left is not None:
        limit = left if limit is None else min(limit, left)
    small = prune_env(env, goal) if prune else env
    solution = _plan_and_check(small, env, goal, planner, simulator, limit)
    # The full problem holds the pruned one: where that ran out of time, so would it.
    retry = solution.status is not PlanStatus.TIMEOUT
    if small is not env and retry and not (solution.ok and solution.verified is not None):
        left = time_left()
        if left is None or left > 0:
            limit = limit if left is None else (left if limit is None else min(limit, left))
            solution = _plan_and_check(env, env, goal, planner, simulator, limit)
            solution = replace(solution, full_problem=True)
    if steps and solution.solved and solution.actions:
        assert simulator is not None
        shaped = shape(env, solution.actions, simulator, steps, style=style, goal=goal)
        solution = replace(solution, actions=shaped, planned=solution.actions)
    if memo and solution.status in (PlanStatus.SOLVED, PlanStatus.UNSOLVABLE):
        _MEMO[key] = solution
        if len(_MEMO) > _MEMO_MAX:
            _MEMO.popitem(last=False)
    return solution


def _plan_and_check(
    problem_env: Environment,
    env: Environment,
    goal: frozenset[Literal],
    planner: Planner,
    simulator: Simulator | None,
    limit: float | None,
) -> Solution:
    """Plan ``goal`` in ``problem_env`` (``env`` or a pruned copy), decode and check the plan
    in ``env``; cached answers that do not check out are dropped and planned afresh."""
    problem = pddl.problem_text(problem_env, sorted(goal))
    domain = pddl.domain_text()
    result = planner.solve(domain, problem, limit)
    solution = _decode_and_check(env, goal, problem, result, simulator)
    # A stored plan that does not check out is dropped; a stored proof of unsolvability is
    # an answer (dropping it planned every unsolvable problem again on every run).
    stale = result.cached and result.status is PlanStatus.SOLVED and not solution.ok
    if stale and isinstance(planner, PlanStore):
        planner.forget(domain, problem)
        result = planner.solve(domain, problem, limit)
        solution = _decode_and_check(env, goal, problem, result, simulator)
    if solution.verified and isinstance(planner, PlanStore):
        planner.confirm(domain, problem, result)
    return solution


def _decode_and_check(
    env: Environment,
    goal: frozenset[Literal],
    problem: str,
    result: PlanResult,
    simulator: Simulator | None,
) -> Solution:
    if result.status is not PlanStatus.SOLVED:
        return Solution(result.status, (), result, problem, message=result.message)
    actions = []
    for step in result.steps:
        try:
            actions.append(pddl.decode_action(step[0], step[1:], env))
        except (ValueError, KeyError, IndexError) as exc:
            msg = f"cannot decode planner step ({' '.join(step)}): {exc}"
            return Solution(PlanStatus.ERROR, (), result, problem, message=msg)
    if simulator is None:
        return Solution(PlanStatus.SOLVED, tuple(actions), result, problem)
    run = simulator.run(env, actions)
    bad = run.inapplicable
    missing = [str(lit) for lit in sorted(goal) if not lit.holds(run.env.atoms)]
    verified = bad == 0 and not missing
    msg = ""
    if not verified:
        parts = [f"{bad} inapplicable action(s)"] if bad else []
        if missing:
            parts.append("goal literals not reached: " + " ".join(missing[:5]))
        msg = "simulated plan fails: " + "; ".join(parts)
    return Solution(PlanStatus.SOLVED, tuple(actions), result, problem, verified, run.env, msg)


@dataclass(frozen=True)
class PlanningConfig:
    """How every system plans (the ``[planning]`` table): the shaping steps, in order, and
    whether the planner first sees the problem with only the goal's objects (``prune``)."""

    shaping: tuple[str, ...] = DEFAULT_STEPS
    prune: bool = True

    @classmethod
    def from_config(cls, config: Mapping[str, Any] | None) -> PlanningConfig:
        """Read and check ``[planning]`` of a configuration (defaults when absent)."""
        section = (config or {}).get("planning")
        prune = section.get("prune", True) if isinstance(section, Mapping) else True
        if not isinstance(prune, bool):
            raise InputError(f"[planning] prune must be true or false, not {prune!r}")
        return cls(configured_steps(config), prune)


@dataclass(frozen=True)
class GoalSolver:
    """Planner, simulator and planning configuration bound once:
    ``solver(env, goal) -> Solution``.

    Every system that plans takes one of these, so they all plan, check and shape alike.
    """

    planner: Planner
    simulator: Simulator | None = None
    planning: PlanningConfig = PlanningConfig(shaping=(), prune=False)
    timeout: float | None = None
    style: Style | None = None

    def __post_init__(self) -> None:
        check_steps(self.planning.shaping)
        if self.planning.shaping and self.simulator is None:
            raise ValueError("plan shaping needs a simulator")
        if LEARNED_STYLE in self.planning.shaping and self.style is None:
            raise ValueError(f"shaping step {LEARNED_STYLE!r} needs a style")

    def __call__(self, env: Environment, goal: Iterable[Literal]) -> Solution:
        """Plan ``goal`` from ``env`` (see :func:`solve_goal`)."""
        return solve_goal(
            env,
            goal,
            self.planner,
            self.simulator,
            timeout=self.timeout,
            shaping=self.planning.shaping,
            prune=self.planning.prune,
            style=self.style,
        )
