"""Instantiating lexical entries in a new environment (the paper's "test time", Section 7).

For an entry ``[verb ⇒ (λv.S, ξ)]`` and the current environment, the mapping ξi of its
variables to objects maximizing the model's score φ·θ is wanted (an integer quadratic
program in the paper). Here the score is a callback and the mapping is found by
enumeration:

* every variable gets a *domain*: the objects whose static affordances fit the roles the
  variable plays in S (what is grasped must be ``IsGraspable``, what something is put on
  must be ``IsPlaceableOn``, …);
* when the product of the domain sizes is at most ``exact_limit`` every injective mapping
  is enumerated: the result is exact;
* otherwise (the *approximation*) each domain is cut to the union of its ``top_k`` objects
  by ρ (best match with any description of the clause) and its ``top_k`` objects by
  compatibility with the anchored object ξ(v) (same object, then same category, then same
  affordances), ``top_k`` shrinking until the product fits ``exact_limit``; then enumerate.
  When the cut leaves no valid mapping (say two variables whose only candidates clash) it is
  widened (``top_k`` doubled, the limit quadrupled) up to three times.

The default ``exact_limit`` is 500, not larger: with the model's features each scored form
costs about a millisecond, and on the 88 tuning clauses with a known verb 5000 took 4.5 times
longer than 500 and chose the same best form for every clause (see ``docs/semantics.md``).

Mappings must be injective, give a :func:`physically_plausible` postcondition, and must not
be a no-op (a postcondition already true in the environment). How often the approximation
was used is counted in :data:`STATS`.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from operator import itemgetter
from typing import Any, cast

from envlex.language.grounding import GroundingContext
from envlex.protocols import Grounder
from envlex.semantics.domains import anchor_compatibility, variable_domains
from envlex.semantics.logical_form import (
    LexicalEntry,
    LogicalForm,
    Postcondition,
    object_positions,
    shared_literal,
)
from envlex.semantics.plausibility import (
    StateTable,
    consistent_literals,
    literal_plausible,
)
from envlex.world.environment import Environment, Literal
from envlex.world.instruction import Clause
from envlex.world.last import LastByIdentity

#: Module-level counters: ``calls``, ``approximated``, ``explored``, ``empty`` (no valid mapping).
STATS: Counter[str] = Counter()

Score = Callable[[LogicalForm], float]
#: What grounding may use besides the clause (see :class:`~envlex.protocols.Grounder`).
Context = GroundingContext | None


def reset_stats() -> None:
    """Zero :data:`STATS` (for measurements)."""
    STATS.clear()


def approximation_rate() -> float:
    """The share of :func:`instantiate` calls since the last reset that used the approximation."""
    return STATS["approximated"] / STATS["calls"] if STATS["calls"] else 0.0


class _RhoTable:
    """ρ of every object with the best-matching description of a clause, computed lazily."""

    def __init__(
        self, clause: Clause, env: Environment, grounder: Grounder | None, ctx: Context
    ) -> None:
        self.key = (grounder, clause, env, ctx)
        self._values: dict[str, float] = {}

    def matches(
        self, clause: Clause, env: Environment, grounder: Grounder | None, ctx: Context
    ) -> bool:
        g, c, e, x = self.key
        return g is grounder and e is env and x is ctx and c == clause

    def __call__(self, obj: str) -> float:
        if obj not in self._values:
            g, clause, env, ctx = self.key
            descs = clause.descriptions
            vals = [float(g.rho(d, obj, env, ctx)) for d in descs] if g is not None else []
            self._values[obj] = max(vals, default=0.0)
        return self._values[obj]


_LAST_TABLE: list[_RhoTable] = []


def _rho_table(
    clause: Clause, env: Environment, grounder: Grounder | None, ctx: Context
) -> _RhoTable:
    # The same clause and environment are used for every entry of the verb: share ρ values.
    if _LAST_TABLE and _LAST_TABLE[0].matches(clause, env, grounder, ctx):
        return _LAST_TABLE[0]
    table = _RhoTable(clause, env, grounder, ctx)
    _LAST_TABLE[:] = [table]
    return table


def _product(domains: Mapping[str, Sequence[str]]) -> int:
    n = 1
    for d in domains.values():
        n *= len(d)
    return n


def _restrict(
    domains: dict[str, list[str]],
    entry: LexicalEntry,
    env: Environment,
    rho: _RhoTable,
    top_k: int,
    exact_limit: int,
) -> dict[str, list[str]]:
    anchor = entry.anchor
    by_rho = {v: sorted(d, key=lambda o: (-rho(o), o)) for v, d in domains.items()}

    def anchored(v: str, d: list[str]) -> list[str]:
        a = anchor.get(v)
        return sorted(d, key=lambda o: (-anchor_compatibility(o, a, env), -rho(o), o))

    by_anchor = {v: anchored(v, d) for v, d in domains.items()}
    k = max(1, top_k)
    while True:
        cut = {}
        for v, d in domains.items():
            keep = set(by_rho[v][:k]) | (set(by_anchor[v][:k]) if v in anchor else set())
            cut[v] = [o for o in d if o in keep]
        if k == 1 or _product(cut) <= exact_limit:
            return cut
        k -= 1


_WIDENINGS = 3


#: Valid mappings (sorted items) with their postconditions, per body and domains: entries of
#: one verb often share a body (learned from several clauses, anchored differently).
Mapped = tuple[tuple[tuple[str, str], ...], Postcondition]
ValidMemo = dict[tuple[Postcondition, tuple[tuple[str, ...], ...]], list[Mapped]]


def _valid_forms(
    entry: LexicalEntry,
    domains: Mapping[str, Sequence[str]],
    env: Environment,
    states: StateTable | None,
    shared: ValidMemo | None = None,
) -> list[LogicalForm]:
    """The forms of every injective mapping within ``domains`` that is plausible, no no-op.

    ``shared`` (one per environment and ``states``) keeps the valid mappings of each body
    and domains for the next entry with the same body."""
    variables = entry.variables
    key = (entry.body, tuple(tuple(domains[v]) for v in variables))
    valid = shared.get(key) if shared is not None else None
    if valid is None:
        valid = _valid_mappings(entry, domains, env, states)
        if shared is not None:
            shared[key] = valid
    out = []
    for items, post in valid:
        form = LogicalForm(entry, items)
        form.__dict__["postcondition"] = post  # already grounded: fill the cached property
        out.append(form)
    return out


#: A grounded body literal: the literal, whether it is plausible, whether it holds already.
_Judged = tuple[Literal, bool, bool]


@dataclass(frozen=True)
class _LiteralPlan:
    """How a body literal is grounded from a mapping's objects, and its judgements so far.

    ``slots`` is the object position of each argument or -1 (kept as it is), ``used`` the
    positions it reads; ``key`` picks them out of a mapping's objects (the object itself for
    one position, a tuple for several), the key of ``judged``."""

    pred: str
    args: tuple[str, ...]
    positive: bool
    slots: tuple[int, ...]
    used: tuple[int, ...]
    key: Callable[[Sequence[str]], Hashable]
    judged: dict[Hashable, _Judged]

    def judge(self, objs: Sequence[str], env: Environment, states: StateTable | None) -> _Judged:
        """The literal grounded by ``objs``: grounded, judged plausible and tested against
        ``env`` once per assignment of the variables it uses (and once per ground literal for
        every entry in ``env``, see :func:`_judgements`)."""
        key = self.key(objs)
        found = self.judged.get(key)
        if found is None:
            args = self.args
            ground = tuple(
                [objs[i] if i >= 0 else x for i, x in zip(self.slots, args, strict=True)]
            )
            memo = _judgements(env, states)
            lit_key = (self.pred, ground, self.positive)
            found = memo.get(lit_key)
            if found is None:
                glit = shared_literal(self.pred, ground, self.positive)
                ok = literal_plausible(glit, env, states)
                found = memo[lit_key] = (glit, ok, glit.holds(env.atoms))
            self.judged[key] = found
        return found


_LiteralKey = tuple[str, tuple[str, ...], bool]
_LAST_JUDGED: LastByIdentity[dict[_LiteralKey, _Judged]] = LastByIdentity()


def _judgements(env: Environment, states: StateTable | None) -> dict[_LiteralKey, _Judged]:
    # The entries of a verb (and the widened cuts of one) ground many of the same literals
    # in the same environment: judged once for all of them, for the last env and states.
    return _LAST_JUDGED.get((env, states), dict)


def _no_key(objs: Sequence[str]) -> Hashable:
    return ()


def _literal_plans(entry: LexicalEntry) -> list[_LiteralPlan]:
    position = {v: i for i, v in enumerate(entry.variables)}
    plans = []
    for lit in entry.body:
        a = lit.atom
        # as logical_form.substitute grounds it: variables at object positions, the rest kept
        objects = object_positions(a)
        slots = tuple(position.get(x, -1) if i in objects else -1 for i, x in enumerate(a.args))
        used = tuple(i for i in slots if i >= 0)
        key = itemgetter(*used) if used else _no_key
        plans.append(_LiteralPlan(a.pred, a.args, lit.positive, slots, used, key, {}))
    return plans


def _valid_mappings(
    entry: LexicalEntry,
    domains: Mapping[str, Sequence[str]],
    env: Environment,
    states: StateTable | None,
) -> list[Mapped]:
    """The injective mappings within ``domains`` whose postcondition is plausible and no
    no-op, once per postcondition, in the order of ``itertools.product``.

    A body literal depends only on its own variables: it is judged once per assignment of
    those, not once per whole mapping (the whole postcondition is what
    :meth:`LexicalEntry.ground` gives). The mappings are enumerated depth first, variable
    by variable in product order, and a literal is judged as soon as its last variable has
    an object: an implausible one cuts every mapping extending the assignment at once."""
    variables = entry.variables
    n = len(variables)
    out: list[Mapped] = []
    # Every literal judged plausible, physically_plausible asks only whether two literals
    # clash (one object on two things, held and put, an atom and its negation): with an
    # injective mapping to objects other than the robot, two arguments are equal exactly
    # when they are in the body, so the answer is the body's, for every mapping.
    if not consistent_literals(entry.body):
        return out
    doms = [domains[v] for v in variables]
    if any(not d for d in doms):
        return out  # no mapping at all
    plans = _literal_plans(entry)
    # per variable d, the literals judged once it has its object (body index, plan); those
    # without variables are judged here, once
    checks: list[list[tuple[int, _LiteralPlan]]] = [[] for _ in range(n)]
    chosen: list[Literal | None] = [None] * len(plans)
    objs: list[str] = [""] * n
    noop = True
    for i, plan in enumerate(plans):
        if plan.used:
            checks[max(plan.used)].append((i, plan))
            continue
        glit, ok, holds = plan.judge(objs, env, states)
        if not ok:
            return out
        chosen[i] = glit
        noop = noop and holds
    seen: set[Postcondition] = set()

    def leaf(noop: bool) -> None:
        if noop:
            return
        # the literals in body order, as the product's mapping-by-mapping grounding had them
        post = cast(Postcondition, frozenset(chosen))  # every literal is chosen at a leaf
        if post in seen:
            return
        seen.add(post)
        # the variables are sorted (objects_of): the items are sorted already
        out.append((tuple(zip(variables, objs, strict=True)), post))

    def visit(d: int, noop: bool) -> None:
        last = d == n - 1
        mine = checks[d]
        before = objs[:d]
        for o in doms[d]:
            if o in before:  # not injective
                continue
            objs[d] = o
            here = noop
            for i, plan in mine:
                # the memo is read here, not in judge: most literals are judged already
                found = plan.judged.get(plan.key(objs)) or plan.judge(objs, env, states)
                if not found[1]:  # implausible: so is every mapping extending this assignment
                    break
                chosen[i] = found[0]
                here = here and found[2]
            else:
                if last:
                    leaf(here)
                else:
                    visit(d + 1, here)

    if n:
        visit(0, noop)
    else:
        leaf(noop)
    return out


@dataclass(frozen=True)
class InstantiationResult:
    """The valid forms of one entry, best first; ``explored`` forms were scored.

    ``space`` is the number of mappings before any cut (product of domain sizes) and
    ``approximated`` says whether domains were cut to fit ``exact_limit``.
    """

    forms: list[LogicalForm]
    approximated: bool
    explored: int
    space: int = 0

    @property
    def best(self) -> LogicalForm | None:
        return self.forms[0] if self.forms else None


def instantiate(
    entry: LexicalEntry,
    clause: Clause,
    env: Environment,
    grounder: Grounder | None,
    score: Score,
    *,
    top_k: int = 4,
    exact_limit: int = 500,
    ctx: Context = None,
    keep: int = 5,
    states: StateTable | None = None,
    shared: ValidMemo | None = None,
) -> InstantiationResult:
    """The mappings ξi of ``entry`` in ``env`` with the highest ``score``, best first.

    At most ``keep`` forms are returned (ties broken by the form's text, so the order is
    deterministic). ``grounder.rho(desc, obj, env, ctx)`` is only called when the
    approximation is needed. ``states`` (category → state names) lets impossible state
    atoms be rejected before scoring. ``shared``, a dict the caller keeps for one clause
    (one ``env`` and ``states``), lets entries with the same body share their valid mappings.
    """
    STATS["calls"] += 1
    domains = variable_domains(entry, env, states, top_k=top_k)
    space = _product(domains)
    approximated = space > exact_limit
    if approximated:
        STATS["approximated"] += 1
        rho = _rho_table(clause, env, grounder, ctx)
        k, limit = top_k, exact_limit
        valid = _valid_forms(
            entry, _restrict(domains, entry, env, rho, k, limit), env, states, shared
        )
        # The cut may leave only clashing objects (two variables wanting the same one):
        # widen it a few times before giving up on the entry.
        for _ in range(_WIDENINGS):
            if valid:
                break
            k, limit = k * 2, limit * 4
            valid = _valid_forms(
                entry, _restrict(domains, entry, env, rho, k, limit), env, states, shared
            )
    else:
        valid = _valid_forms(entry, domains, env, states, shared)
    scored = [(float(score(form)), form) for form in valid]
    STATS["explored"] += len(scored)
    if not scored:
        STATS["empty"] += 1
    return InstantiationResult(_best_first(scored, keep), approximated, len(scored), space)


def _best_first(scored: list[tuple[float, LogicalForm]], keep: int) -> list[LogicalForm]:
    """The ``keep`` best forms by score, ties broken by the form's text.

    Only forms scoring at least the ``keep``-th best can be kept, so only they are turned
    into text (formatting every explored form cost more than scoring it).
    """
    if keep <= 0 or not scored:
        return []
    scored = sorted(scored, key=lambda t: -t[0])
    cutoff = scored[min(keep, len(scored)) - 1][0]
    top = [t for t in scored if t[0] >= cutoff]
    top.sort(key=lambda t: (-t[0], str(t[1])))
    return [f for _, f in top[:keep]]


def instantiate_all(
    entries: Iterable[LexicalEntry],
    clause: Clause,
    env: Environment,
    grounder: Grounder | None,
    score: Score,
    **kwargs: Any,
) -> list[InstantiationResult]:
    """:func:`instantiate` for several entries (sharing the ρ table), in the given order."""
    return [instantiate(e, clause, env, grounder, score, **kwargs) for e in entries]
