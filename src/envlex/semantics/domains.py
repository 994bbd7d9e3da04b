"""The domain of each variable of a lexical entry in an environment (instantiation's first step).

A variable's domain is the objects of the environment (not the robot) whose affordances suit
the roles it plays in the entry's body and, when any object does, for which one of its
literals could change the world (:func:`variable_domains`). Both depend on the body and the
environment only, so entries that share a body share them (kept per environment).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from typing import Any

from envlex.semantics.logical_form import LexicalEntry
from envlex.semantics.plausibility import StateTable, can_have_state, placeable_in, reachable
from envlex.world.environment import ROBOT, Environment, Literal, category_of

#: Per variable: the objects that fit it, and those of them that are informative.
Domains = dict[str, tuple[list[str], list[str]]]


def _fits_unary(
    var: str, obj: str, lits: Sequence[Literal], env: Environment, states: StateTable | None
) -> bool:
    # Check each literal with only this variable bound: other variables are unknown, so only
    # the argument positions this variable fills are judged.
    for lit in lits:
        a = lit.atom
        if a.pred == "state":
            if not can_have_state(obj, a.args[1], env, states):
                return False
            continue
        i = a.args.index(var)
        if a.pred in ("Near", "Grasping"):
            if i == 0 or not reachable(obj, env):
                return False
            if a.pred == "Grasping" and not env.has(obj, "IsGraspable"):
                return False
        elif a.pred in ("On", "In"):
            if i == 0 and not env.has(obj, "IsGraspable"):
                return False
            if i == 1 and not (
                env.has(obj, "IsPlaceableOn") if a.pred == "On" else placeable_in(obj, env)
            ):
                return False
    return True


class _AtomIndex:
    """Which values a variable can take in a true atom of ``env`` matching a literal.

    For a literal and one of its variables: the values of the atoms of the literal's
    predicate at the variable's positions, among those that agree with the literal's constants
    (its other variables are free). Built once per pattern, so asking for every object of a
    home costs one pass over the atoms instead of one per object (a home with 1,000 boxes on
    the counter made the scan quadratic)."""

    def __init__(self, env: Environment) -> None:
        self._by_pred: dict[str, list[tuple[str, ...]]] = {}
        for a in env.atoms:
            self._by_pred.setdefault(a.pred, []).append(a.args)
        self._found: dict[tuple[object, ...], set[tuple[str, ...]]] = {}
        self._per_literal: dict[tuple[Literal, str], tuple[int, set[tuple[str, ...]]]] = {}

    def matches(self, lit: Literal, var: str, obj: str) -> bool:
        """Whether ``lit`` with ``var`` := ``obj`` can be a true atom (other variables free)."""
        found = self._per_literal.get((lit, var))
        if found is None:
            found = self._per_literal[(lit, var)] = self._values(lit, var)
        n, values = found
        return (obj,) * n in values

    def _values(self, lit: Literal, var: str) -> tuple[int, set[tuple[str, ...]]]:
        args = lit.atom.args
        at = tuple(i for i, x in enumerate(args) if x == var)
        fixed = tuple((i, x) for i, x in enumerate(args) if x != var and not x.startswith("?"))
        key = (lit.atom.pred, len(args), at, fixed)
        values = self._found.get(key)
        if values is None:
            values = self._found[key] = {
                tuple(t[i] for i in at)
                for t in self._by_pred.get(lit.atom.pred, ())
                if len(t) == len(args) and all(t[i] == x for i, x in fixed)
            }
        return len(at), values


@lru_cache(maxsize=64)
def _atom_index(env: Environment) -> _AtomIndex:
    # one per environment: the entries of a clause (and the clauses of a text that leave the
    # world as it was) ask about the same atoms
    return _AtomIndex(env)


def _informative(var: str, obj: str, lits: Sequence[Literal], atoms: _AtomIndex) -> bool:
    """Whether some literal of ``var`` could change ``env`` with ``var`` := ``obj``.

    A negated literal changes something only if its atom can be true now; a positive literal
    over ``var`` and constants only, only if its atom is false now. (A positive literal with
    another variable is assumed informative: that depends on the other variable.)
    """
    for lit in lits:
        others = [x for x in lit.atom.args if x.startswith("?") and x != var]
        if lit.positive:
            if others:
                return True
            if not atoms.matches(lit, var, obj):
                return True
        elif atoms.matches(lit, var, obj):
            return True
    return False


def variable_domains(
    entry: LexicalEntry, env: Environment, states: StateTable | None = None, *, top_k: int = 4
) -> dict[str, list[str]]:
    """For every variable, the objects of ``env`` (not the robot) that fit it, by name.

    An object fits when its affordances suit the variable's roles (:func:`literal_plausible`
    judged on the variable's positions) and, if any object does, when some literal of the
    variable would then change the environment (a literal that already holds says nothing,
    so a variable seen only in such literals would be set arbitrarily). When no object is
    informative the ``top_k`` most compatible with the anchor are kept.
    """
    anchor = entry.anchor
    out = {}
    for v, (fit, useful) in _body_domains(entry.body, entry.variables, env, states).items():
        if not useful:
            anc = anchor.get(v)
            ranked = sorted(fit, key=lambda o: (-anchor_compatibility(o, anc, env), o))
            useful = sorted(ranked[: max(1, top_k)])
        out[v] = list(useful)  # the memo's lists stay as they are
    return out


def _body_domains(
    body: frozenset[Literal],
    variables: tuple[str, ...],
    env: Environment,
    states: StateTable | None,
) -> Domains:
    """Per variable of ``body``, the objects that fit it and those of them that are
    informative (:func:`variable_domains`); the same for every entry of the body, so kept per
    environment (the entries of a verb often share a body)."""
    memo = _domain_memo(env)
    key = (body, variables, id(states))
    found = memo.get(key)
    if found is None or found[0] is not states:
        by_var = _variable_literals(body, variables)
        objs = [n for n in env.names if n != ROBOT]
        atoms = _atom_index(env)
        fits = _fit_memo(env)
        table: Domains = {}
        for v, lits in by_var.items():
            # what fits depends only on the variable's roles: shared by the bodies of the home
            roles = frozenset(_role(v, lit) for lit in lits)
            fitted = fits.get(roles)
            if fitted is None or fitted[0] is not states:
                fit = [o for o in objs if _fits_unary(v, o, lits, env, states)]
                fitted = fits[roles] = (states, fit)
            fit = fitted[1]
            table[v] = (fit, [o for o in fit if _informative(v, o, lits, atoms)])
        found = memo[key] = (states, table)
    return found[1]


def _role(var: str, lit: Literal) -> tuple[str, str | int]:
    # what _fits_unary reads of a literal for a variable: a state's name, else the predicate
    # and the variable's position
    a = lit.atom
    return ("state", a.args[1]) if a.pred == "state" else (a.pred, a.args.index(var))


@lru_cache(maxsize=64)
def _domain_memo(env: Environment) -> dict[tuple[object, ...], tuple[Any, Domains]]:
    # one per environment, like the atom index: the states table is kept with each value,
    # so that an id reused by another table is not mistaken for it
    return {}


@lru_cache(maxsize=64)
def _fit_memo(env: Environment) -> dict[frozenset[tuple[str, str | int]], tuple[Any, list[str]]]:
    # the objects that fit a variable's roles (_role), per environment, with the states table
    # they were judged under (another table judges them again), as _domain_memo
    return {}


def _variable_literals(
    body: frozenset[Literal], variables: tuple[str, ...]
) -> dict[str, list[Literal]]:
    out: dict[str, list[Literal]] = {v: [] for v in variables}
    for lit in body:
        for x in lit.atom.objects:
            if x in out:
                out[x].append(lit)
    return out


def anchor_compatibility(obj: str, anchor: str | None, env: Environment) -> float:
    """How well ``obj`` matches the anchored object ξ(v): 3 same name, 2 same category,
    1 same affordances as the anchor's category in ``env`` (when present), else 0."""
    if anchor is None:
        return 0.0
    if obj == anchor:
        return 3.0
    cat = category_of(anchor)
    if category_of(obj) == cat:
        return 2.0
    same_cat = env.by_category.get(cat)
    info = env.by_name.get(obj)
    if same_cat and info is not None and info.affordances == same_cat[0].affordances:
        return 1.0
    return 0.0
