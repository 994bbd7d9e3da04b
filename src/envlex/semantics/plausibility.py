"""Physical plausibility of postconditions, judged from static affordances.

Instantiation (:mod:`envlex.semantics.instantiate`), the environment-driven search and the
UBL row reject with these checks, before any planner call, goals that no plan can reach: an
object on or in two things, grasping what cannot be grasped, a state its category never has.
:func:`trimmed` cuts forms down to their literals about given objects (verb back-off's
borrowed forms, and the trimmed lexicon forms of ``[model] lexicon_trim``).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from functools import lru_cache

from envlex.semantics.logical_form import LogicalForm, Postcondition
from envlex.world.environment import ROBOT, Atom, Environment, Literal, category_of
from envlex.world.naming import is_switch_state
from envlex.world.switches import switches_of

#: Category → the state names its objects may have.
StateTable = Mapping[str, Iterable[str]]


def can_have_state(obj: str, state: str, env: Environment, states: StateTable | None) -> bool:
    """Whether ``obj`` may have boolean state ``state``; unknown categories are allowed."""
    if states is None:
        return True
    known = states.get(category_of(obj))
    if known is None:
        return True
    return state in known or state in env.states(obj)


def placeable_in(obj: str, env: Environment) -> bool:
    # In VEIL-500 things also go *into* graspable containers (a CD into the Xbox, ramen into
    # the kettle) through insert/add, so IsPlaceableIn alone would reject real goals.
    return env.has(obj, "IsPlaceableIn") or env.has(obj, "IsGraspable")


def literal_plausible(lit: Literal, env: Environment, states: StateTable | None = None) -> bool:
    """Cheap per-literal checks from the static affordances (see :func:`physically_plausible`)."""
    a = lit.atom
    args = a.args
    known = env.by_name
    if a.pred == "state":
        if len(args) != 2 or args[0] not in known or args[0] == ROBOT:
            return False
        if lit.positive and is_switch_state(args[1]):  # only a knob, button or door sets it
            controls = switches_of(env).get(args[0], ())
            return any(sw.device == args[0] and sw.state == args[1] for sw in controls)
        return can_have_state(args[0], args[1], env, states)
    if len(args) != 2 or any(x not in known and x != ROBOT for x in args) or args[0] == args[1]:
        return False
    x, y = args
    if a.pred == "Near":
        # Walking up to what the robot already holds is never demonstrated (none of the 528
        # positive Near atoms of the training postconditions is about an object held before).
        held = lit.positive and Atom("Grasping", (ROBOT, y)) in env.atoms
        return x == ROBOT and reachable(y, env) and not held
    if a.pred == "Grasping":
        return x == ROBOT and env.has(y, "IsGraspable")
    if a.pred in ("On", "In"):
        if ROBOT in args or not env.has(x, "IsGraspable"):
            return False
        return env.has(y, "IsPlaceableOn") if a.pred == "On" else placeable_in(y, env)
    return False


def reachable(obj: str, env: Environment) -> bool:
    # The robot only moves to whole objects; parts (buttons, knobs, doors) have no
    # affordances in VEIL-500 and never appear in a demonstrated Near atom.
    info = env.by_name.get(obj)
    return info is not None and obj != ROBOT and bool(info.affordances)


def physically_plausible(
    post: Iterable[Literal],
    env: Environment,
    states: StateTable | None = None,
    memo: dict[Literal, bool] | None = None,
) -> bool:
    """Whether a ground postcondition could be achieved at all, judged from affordances.

    Rejects: unknown objects; a literal with its own negation; Near/Grasping not by the
    robot; the robot near an object part (no affordances) or becoming near an object it
    already holds; grasping a non-graspable object;
    a non-graspable object on/in something, or on something not ``IsPlaceableOn`` / in
    something neither ``IsPlaceableIn`` nor graspable (for negated literals too); one object
    on or in two things; an object both held and put somewhere; a state the object's
    category never has (when ``states`` is given). These cost nothing next to a planner
    call and none of them rejects a demonstrated training postcondition. ``memo`` keeps
    :func:`literal_plausible` per literal for one ``env`` and ``states`` (instantiation
    judges the same literals in many mappings).
    """
    post = frozenset(post)
    for lit in post:
        good = memo.get(lit) if memo is not None else None
        if good is None:
            good = literal_plausible(lit, env, states)
            if memo is not None:
                memo[lit] = good
        if not good:
            return False
    return consistent_literals(post)


@lru_cache(maxsize=1 << 14)
def consistent_literals(post: frozenset[Literal]) -> bool:
    """The part of :func:`physically_plausible` about pairs of literals: no object on or in
    two things, none both held and put somewhere, no atom with its negation (a function of
    which arguments are equal, so an entry body answers for each injective grounding)."""
    supports: dict[str, str] = {}
    held: set[str] = set()
    positive: set[Atom] = set()
    negative: set[Atom] = set()
    for lit in post:
        a = lit.atom
        if lit.positive:
            positive.add(a)
            if a.pred in ("On", "In"):
                if supports.setdefault(a.args[0], a.args[1]) != a.args[1]:
                    return False
            elif a.pred == "Grasping":
                held.add(a.args[1])
        else:
            negative.add(a)
    return not (positive & negative) and not (held & supports.keys())


def is_noop(post: Postcondition, env: Environment) -> bool:
    """Whether ``post`` already holds in ``env`` (the planner would do nothing)."""
    return env.holds(post)


#: The source of a lexicon form trimmed to its literals about the described objects
#: (``[model] lexicon_trim``).
TRIMMED = "trimmed"


def trimmed(
    forms: Sequence[LogicalForm], objects: Iterable[str], env: Environment
) -> list[LogicalForm]:
    """Each form with only its literals about one of ``objects`` (a state literal: about its
    object); forms left with none, or with only literals that already hold, are dropped."""
    keep = set(objects)
    out = []
    for lf in forms:
        post = lf.postcondition
        kept = frozenset(lit for lit in post if keep.intersection(lit.atom.objects))
        if kept == post:
            out.append(lf)
        elif kept and not is_noop(kept, env):
            e = lf.entry
            form = LogicalForm.from_postcondition(e.verb, kept, source=e.source, origin=e.origin)
            out.append(form)
    return out
