"""envlex's own grounding of a household problem: PDDL text → a ground task, no translator.

Fast Downward spends nearly all of a call on these problems in its Python translator (parsing,
grounding, invariant synthesis: about 0.4 s of CPU against a search of under a millisecond).
The household domain is fixed and simple: STRIPS with typing, equality, negative conditions,
conditional effects and ``forall`` effects; no disjunction, no quantified condition. So it is
grounded here directly from the compiled domain (:mod:`envlex.world.domain_compile`, the same
data the simulator executes):

1. parameters are bound one at a time, each candidate checked against the static conjuncts
   (affordances, wiring) as soon as their variables are bound;
2. relaxed reachability from the initial state (negative conditions ignored, as in Fast
   Downward's translator) keeps the operators and conditional effects that can ever fire;
   the ``forall`` effects of an operator are expanded only once it is reachable;
3. atoms no reachable effect changes are constants and disappear from every condition.

The result, a :class:`GroundTask`, is what a search engine reads (:mod:`.sas` writes it in
Fast Downward's input format). Effects follow PDDL: conditions are evaluated in the state
before the action and deletes come before adds.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache

from envlex.planning.planners.ground_plan import (
    Step,
    Tmpl,
    binding_plan,
    flat_effects,
    flatten,
)
from envlex.planning.planners.problem_text import Fact, GroundingError, Problem, parse_problem
from envlex.world.domain_compile import CompiledDomain

#: A literal over atom indices: ``(atom, value)``.
Lit = tuple[int, bool]

#: Bump when the ground task changes for the same input (part of the planners' identity).
GROUNDER_VERSION = 1


@dataclass(frozen=True)
class GroundEffect:
    """Set ``atom`` to ``value`` when every literal of ``cond`` holds before the action."""

    cond: tuple[Lit, ...]
    atom: int
    value: bool


@dataclass(frozen=True)
class GroundOperator:
    """A ground action: ``name`` is ``"keep kettle onto sink"``."""

    name: str
    pre: tuple[Lit, ...]
    effects: tuple[GroundEffect, ...]


@dataclass(frozen=True)
class GroundTask:
    """Atoms that can change (sorted), initial values, goal and the reachable operators.

    ``impossible`` says the goal names an atom no operator can make take the wanted value:
    a proof that the problem is unsolvable, found without search.
    """

    atoms: tuple[Fact, ...]
    init: tuple[bool, ...]
    goal: tuple[Lit, ...]
    operators: tuple[GroundOperator, ...]
    impossible: bool = False


# ----------------------------------------------------------------------------- the domain


@lru_cache(maxsize=8)
def compiled_domain(domain_text: str) -> CompiledDomain:
    """The compiled form of domain text: the shared cache for the project's domain file."""
    from envlex.config import DOMAIN_FILE
    from envlex.world.simulator import default_simulator

    if domain_text == DOMAIN_FILE.read_text(encoding="utf-8"):
        return default_simulator().domain
    from pddl.parser.domain import DomainParser

    from envlex.world.domain_compile import compile_domain

    try:
        return compile_domain(DomainParser()(domain_text))
    except Exception as exc:  # noqa: BLE001 -- the parser raises many kinds
        raise GroundingError(f"cannot read the domain: {exc}") from None


def domain_digest(domain_text: str) -> str:
    return hashlib.sha256(domain_text.encode("utf-8")).hexdigest()[:16]


# ----------------------------------------------------------------------------- grounding


class _Index:
    """Facts by predicate, and for each pattern (pred, free position, other positions) the
    values at the free position keyed by the values at the others; kept up to date.
    Positions count the predicate's arguments from 0 (``fact[1 + k]``)."""

    def __init__(self, facts: Iterable[Fact]) -> None:
        self.facts: set[Fact] = set(facts)
        self.by_pred: dict[str, list[Fact]] = {}
        for f in sorted(self.facts):
            self.by_pred.setdefault(f[0], []).append(f)
        self.patterns: dict[tuple[str, int, tuple[int, ...]], dict[tuple, list[str]]] = {}

    def add(self, fact: Fact) -> None:
        if fact in self.facts:
            return
        self.facts.add(fact)
        self.by_pred.setdefault(fact[0], []).append(fact)
        for (pred, j, others), table in self.patterns.items():
            if pred == fact[0] and len(fact) > 1 + max((j, *others)):
                table.setdefault(tuple(fact[1 + k] for k in others), []).append(fact[1 + j])

    def values(self, pred: str, j: int, others: tuple[int, ...], key: tuple) -> list[str]:
        table = self.patterns.get((pred, j, others))
        if table is None:
            table = self.patterns[(pred, j, others)] = {}
            for f in self.by_pred.get(pred, ()):
                if len(f) > 1 + max((j, *others)):
                    table.setdefault(tuple(f[1 + k] for k in others), []).append(f[1 + j])
        return table.get(key, [])


class _Grounder:
    def __init__(self, domain: CompiledDomain, problem: Problem) -> None:
        self.domain = domain
        parents = dict(domain.parents)
        typed = list(problem.objects) + [(n, t) for n, t in domain.constants]
        doms: dict[str, set[str]] = {}
        for name, tag in typed:
            cur: str | None = tag
            while cur is not None:
                doms.setdefault(cur, set()).add(name)
                cur = parents.get(cur)
            doms.setdefault("object", set()).add(name)
        self.types = {t: tuple(sorted(v)) for t, v in doms.items()}
        self.type_sets = {t: frozenset(v) for t, v in doms.items()}
        self.fluents = domain.fluents
        self.static = _Index(f for f in problem.init if f[0] not in self.fluents)
        self.init = frozenset(f for f in problem.init if f[0] in self.fluents)
        self.reach = _Index(self.init)

    def holds(self, t: Tmpl, b: Mapping[str, str]) -> bool:
        """A static template under ``b``."""
        args = tuple(b[x] if x[0] == "?" else x for x in t[1])
        if t[0] == "=":
            return (args[0] == args[1]) == t[3]
        return (((t[0], *args)) in self.static.facts) == t[3]

    def bind(
        self, first: Sequence[Tmpl], steps: Sequence[Step], b: dict[str, str]
    ) -> Iterator[dict[str, str]]:
        """Every extension of ``b`` along ``steps`` whose static templates hold."""
        if not all(self.holds(t, b) for t in first):
            return
        yield from self._bind(steps, 0, b)

    def _bind(self, steps: Sequence[Step], i: int, b: dict[str, str]) -> Iterator[dict]:
        if i == len(steps):
            yield dict(b)
            return
        st = steps[i]
        if st.gen is None:
            cands: Sequence[str] = self.types.get(st.typ, ())
        else:
            pred, terms = st.gen[0], st.gen[1]
            j = terms.index(st.var)
            others = tuple(k for k in range(len(terms)) if k != j)
            key = tuple(b[terms[k]] if terms[k][0] == "?" else terms[k] for k in others)
            index = self.static if st.gen[2] else self.reach
            types = self.type_sets.get(st.typ, frozenset())
            cands = sorted({v for v in index.values(pred, j, others, key) if v in types})
        for obj in cands:
            b[st.var] = obj
            if all(self.holds(t, b) for t in st.checks):
                yield from self._bind(steps, i + 1, b)
        b.pop(st.var, None)

    def fluent_lits(self, tmpls: Sequence[Tmpl], b: Mapping[str, str]) -> list[tuple[Fact, bool]]:
        return [
            ((t[0], *(b[x] if x[0] == "?" else x for x in t[1])), t[3]) for t in tmpls if not t[2]
        ]


#: One effect template of a schema: quantified variables, condition templates, the atom
#: template, its value, and the binding plan of the quantified variables.
_Eff = tuple[tuple, tuple[Tmpl, ...], Tmpl, bool, tuple[Tmpl, ...], tuple[Step, ...]]


@dataclass(frozen=True)
class _Schema:
    """A schema as templates: the plan binds parameters on static conjuncts only (the
    fluents reached grow while grounding); a delete effect's plan may also draw its atom and
    positive conditions from the final reachable atoms (a delete of an atom that never
    holds does nothing)."""

    name: str
    params: tuple[str, ...]
    pre: tuple[Tmpl, ...]
    first: tuple[Tmpl, ...]
    steps: tuple[Step, ...]
    adds: tuple[_Eff, ...]
    dels: tuple[_Eff, ...]


_SCHEMAS: dict[int, tuple[CompiledDomain, tuple[_Schema, ...]]] = {}


def _schemas(domain: CompiledDomain) -> tuple[_Schema, ...]:
    """The domain's schemas as templates with binding plans (once per domain object)."""
    known = _SCHEMAS.get(id(domain))
    if known is not None and known[0] is domain:
        return known[1]
    out = []
    for name in sorted(domain.schemas):
        s = domain.schemas[name]
        pre: list[Tmpl] = []
        for _, c in s.pre:
            flatten(c, True, pre)
        first, steps = binding_plan(s.params, [t for t in pre if t[2]], frozenset())
        flat: list = []
        flat_effects(s.eff, (), [], flat)
        params = frozenset(v for v, _ in s.params)
        adds: list[_Eff] = []
        dels: list[_Eff] = []
        for qvars, conds, atom, value in flat:
            pred, args = atom
            eff: Tmpl = (pred, args, False, True)
            if value:
                qfirst, qsteps = binding_plan(qvars, [t for t in conds if t[2]], params)
                adds.append((qvars, conds, eff, True, qfirst, qsteps))
            else:
                gens = [t for t in conds if t[2] or t[3]] + [eff]
                qfirst, qsteps = binding_plan(qvars, gens, params)
                dels.append((qvars, conds, eff, False, qfirst, qsteps))
        out.append(
            _Schema(
                name,
                tuple(v for v, _ in s.params),
                tuple(pre),
                first,
                steps,
                tuple(adds),
                tuple(dels),
            )
        )
    _SCHEMAS[id(domain)] = (domain, tuple(out))
    return tuple(out)


def _only(sc: _Schema, relevant: frozenset[str]) -> _Schema:
    """``sc`` with only its effects on ``relevant`` predicates."""
    adds = tuple(e for e in sc.adds if e[2][0] in relevant)
    dels = tuple(e for e in sc.dels if e[2][0] in relevant)
    if len(adds) == len(sc.adds) and len(dels) == len(sc.dels):
        return sc
    return _Schema(sc.name, sc.params, sc.pre, sc.first, sc.steps, adds, dels)


def _expand(g: _Grounder, effs: Sequence[_Eff], b: dict[str, str]) -> list:
    """``(condition literals, fact, value)`` of every ground effect under ``b``."""
    out = []
    for _, conds, atom, value, qfirst, qsteps in effs:
        for qb in g.bind(qfirst, qsteps, dict(b)):
            fact = (atom[0], *(qb[x] if x[0] == "?" else x for x in atom[1]))
            out.append((tuple(g.fluent_lits(conds, qb)), fact, value))
    return out


def ground(domain: CompiledDomain, problem: Problem) -> GroundTask:
    """The reachable ground task of ``problem`` (see the module docstring)."""
    g = _Grounder(domain, problem)
    relevant = _relevant_predicates(_schemas(domain), [f for f, _ in problem.goal])
    schemas = [_only(sc, relevant) for sc in _schemas(domain)]
    schemas = [sc for sc in schemas if sc.adds or sc.dels]
    reach: set[Fact] = set(g.init)
    queue: list[Fact] = list(reach)
    watchers: dict[Fact, list[list]] = {}
    fired: list[tuple[_Schema, dict[str, str], list, list]] = []

    def wait_for(lits: Sequence[tuple[Fact, bool]], trigger: list) -> bool:
        # counts the positive atoms not reached yet; True when there are none
        missing = [f for f, v in lits if v and f not in reach]
        trigger[0] = len(missing)
        for f in missing:
            watchers.setdefault(f, []).append(trigger)
        return not missing

    def reached(fact: Fact) -> None:
        if fact not in reach:
            reach.add(fact)
            queue.append(fact)

    def fire(sc: _Schema, b: dict[str, str], pre: list) -> None:
        adds = _expand(g, sc.adds, b)
        fired.append((sc, b, pre, adds))
        for cond, fact, _ in adds:
            if fact not in reach and wait_for(cond, [0, fact]):
                reached(fact)

    for sc in schemas:
        for b in g.bind(sc.first, sc.steps, {}):
            pre = g.fluent_lits(sc.pre, b)
            if wait_for(pre, [0, (sc, b, pre)]):
                fire(sc, b, pre)
    while queue:
        for trig in watchers.pop(queue.pop(), ()):
            trig[0] -= 1
            if trig[0] == 0:
                if isinstance(trig[1], tuple) and isinstance(trig[1][0], _Schema):
                    fire(*trig[1])
                else:
                    reached(trig[1])
    g.reach = _Index(reach)  # final: delete effects draw their atoms from it
    ops = [
        (" ".join((sc.name, *(b[v] for v in sc.params))), pre, adds + _expand(g, sc.dels, b))
        for sc, b, pre, adds in fired
    ]
    return _finish(g, problem, reach, ops)


def _relevant_predicates(schemas: Sequence[_Schema], goal: Sequence[Fact]) -> frozenset[str]:
    """Predicates the goal can depend on: its own, and those read (in a precondition or an
    effect condition) by effects on a relevant predicate. Effects on the others are never
    grounded: no condition and no goal reads what they set."""
    relevant = {f[0] for f in goal}
    changed = True
    while changed:
        changed = False
        for sc in schemas:
            effs = [e for e in sc.adds + sc.dels if e[2][0] in relevant]
            if not effs:
                continue
            reads = {t[0] for t in sc.pre if not t[2]}
            reads |= {t[0] for e in effs for t in e[1] if not t[2]}
            if not reads <= relevant:
                relevant |= reads
                changed = True
    return frozenset(relevant)


def _finish(
    g: _Grounder, problem: Problem, reach: set[Fact], fired: list[tuple[str, list, list]]
) -> GroundTask:
    """Drop what never fires, fold constant atoms into the conditions, keep the atoms the
    goal depends on (Fast Downward's translator does the same), index them."""
    # An atom changes when some effect whose positive conditions can hold makes it differ
    # from its initial value: added while false initially, or deleted while reachable.
    ops = []
    changing: set[Fact] = set()
    for name, pre, effs in fired:
        live = [
            e
            for e in effs
            if all(f in reach for f, v in e[0] if v) and (e[2] or e[1] in reach)
        ]
        ops.append((name, pre, live))
        for _, fact, value in live:
            if value != (fact in g.init):
                changing.add(fact)

    def fold(lits: Sequence[tuple[Fact, bool]]) -> dict[Fact, bool] | None:
        # A constant atom keeps its initial value (an unreachable one is false).
        out: dict[Fact, bool] = {}
        for fact, value in lits:
            if fact not in changing:
                if (fact in g.init) != value:
                    return None
            elif out.setdefault(fact, value) != value:
                return None  # contradictory
        return out

    folded = []
    for name, pre, effs in ops:
        fpre = fold(pre)
        if fpre is None:
            continue
        effects = []
        for cond, fact, value in effs:
            if fact not in changing:
                continue  # sets a constant atom to the value it always has
            fcond = fold(cond)
            if fcond is None or fpre.get(fact) == value or fcond.get(fact) == value:
                continue  # never fires, or changes nothing when it does
            if any(fpre.get(a, v) != v for a, v in fcond.items()):
                continue  # its condition contradicts the precondition
            effects.append(({a: v for a, v in fcond.items() if a not in fpre}, fact, value))
        folded.append((name, fpre, effects))
    goal = fold([(f, v) for f, v in problem.goal])
    if goal is None:
        return GroundTask((), (), (), (), impossible=True)
    # The atoms the goal depends on: goal atoms and, backwards, every atom in a precondition
    # or condition of an effect on one of them.
    sources: dict[Fact, set[Fact]] = {}
    for _, fpre, effects in folded:
        for fcond, fact, _ in effects:
            sources.setdefault(fact, set()).update(fpre, fcond)
    important = set(goal)
    stack = list(goal)
    while stack:
        for f in sources.get(stack.pop(), ()):
            if f not in important:
                important.add(f)
                stack.append(f)
    atoms = tuple(sorted(important))
    index = {f: i for i, f in enumerate(atoms)}
    operators = []
    for name, fpre, effects in folded:
        kept = [
            GroundEffect(tuple(sorted((index[a], v) for a, v in c.items())), index[f], v)
            for c, f, v in effects
            if f in index
        ]
        if kept:
            # deletes first, then adds: the add wins when both fire (PDDL semantics)
            kept.sort(key=lambda e: (e.value, e.atom, e.cond))
            ipre = tuple(sorted((index[a], v) for a, v in fpre.items()))
            operators.append(GroundOperator(name, ipre, tuple(dict.fromkeys(kept))))
    return GroundTask(
        atoms,
        tuple(a in g.init for a in atoms),
        tuple(sorted((index[f], v) for f, v in goal.items())),
        tuple(sorted(operators, key=lambda o: o.name)),
    )


def ground_text(domain_text: str, problem_text: str) -> GroundTask:
    """:func:`ground` from PDDL text."""
    return ground(compiled_domain(domain_text), parse_problem(problem_text))
