"""Environment-driven search for logical forms of unseen verbs (the paper's Section 7).

The lexicon cannot help with a verb never seen in training, nor with an environment unlike
every anchoring. The search builds candidate postconditions from the environment itself:

1. the *referred objects* are the best grounding (argmax of ρ) of every description of the
   clause ci and of the previous clause ci−1, plus the robot; with ``expand`` (the envlex
   system's search for a verb it does not know, not the paper's) also the other objects of
   a plural description's category, the parts and hosts of the referred objects (the stove's
   burners, the sink of its knob) and what they stand on or sit in
   (:func:`expand_objects`);
2. the *candidate literals* are the fluent atoms over those objects that are false in the
   environment — ``(Near Robot o)``, ``(Grasping Robot o)``, ``(On a b)``, ``(In a b)`` and
   ``(state o S)`` for the state names S an object of o's category can have — and the
   negations of those that are true, including what a referred object is on or in now
   (``!(On o s)`` for any s), each passing :func:`literal_plausible`;
3. every literal becomes a logical form with an empty anchoring (objects generalized to
   variables, state names kept) and is scored;
4. pairwise conjunctions of the ``beam`` best forms are scored in turn, and this repeats
   while the best score rises and new conjunctions remain, for at most ``max_rounds``
   rounds.

Every scored form counts as *explored*.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from envlex.language.lexical import lemma
from envlex.language.name_match import name_words
from envlex.language.verbs import place_words
from envlex.protocols import Grounder
from envlex.semantics.instantiate import Context, Score
from envlex.semantics.logical_form import (
    LexicalEntry,
    LogicalForm,
    Postcondition,
    objects_of,
    shared_literal,
    substitute,
)
from envlex.semantics.plausibility import StateTable, literal_plausible, physically_plausible
from envlex.world.environment import ROBOT, Atom, Environment, Literal, category_of, part_of
from envlex.world.instruction import Clause, Description

__all__ = [
    "SearchResult",
    "candidate_literals",
    "expand_objects",
    "physically_plausible",
    "referred_objects",
    "search",
    "state_names_for",
]


@dataclass(frozen=True)
class SearchResult:
    """The best forms found, best first, and how many forms were scored."""

    forms: list[LogicalForm]
    explored: int
    rounds: int = 0
    objects: tuple[str, ...] = ()

    @property
    def best(self) -> LogicalForm | None:
        return self.forms[0] if self.forms else None


#: Objects of a plural description's category that the expanded search refers to.
PLURAL_LIMIT = 4


def plural(d: Description) -> bool:
    """Whether a description's head noun is plural ("pillows", "cds"; not "glass")."""
    w = d.head.lower()
    if d.anaphor or len(w) < 3:
        return False
    return lemma(w) != w or (w.endswith("s") and not w.endswith(("ss", "us", "is")))


def referred_objects(
    clause: Clause,
    prev_clause: Clause | None,
    env: Environment,
    grounder: Grounder | None,
    ctx: Context = None,
    expand: bool = False,
    named: bool = False,
) -> tuple[str, ...]:
    """The argmax-ρ object of every description of ``clause`` and ``prev_clause``, sorted;
    ``expand``: with :func:`expand_objects`'s additions; ``named`` (implied by ``expand``):
    with the places the verb names (:func:`verb_named`)."""
    out: set[str] = set()
    plurals: list[str] = []
    for c in (clause, prev_clause):
        if c is None:
            continue
        for d in c.descriptions:
            obj = grounder.best(d, env, ctx) if grounder is not None else None
            if isinstance(obj, tuple | list):  # tolerate (object, score) answers
                obj = obj[0] if obj else None
            if obj and obj in env.by_name and obj != ROBOT:
                out.add(obj)
                if expand and plural(d):
                    plurals.append(obj)
    if expand or named:
        out |= verb_named(clause.verb, env)
    if expand:
        out = expand_objects(out, plurals, env)
    return tuple(sorted(out))


#: What makes an object a place a verb can name.
PLACES = ("IsPlaceableIn", "IsPlaceableOn")


def verb_named(verb: str, env: Environment) -> set[str]:
    """The places whose name ends in the verb itself ("microwave it": the microwave; "bin the
    wrapper": the garbage bin) or in a noun WordNet derives from one of its senses ("nuke it",
    "zap it": the microwave; "refrigerate it": the fridge; :func:`place_words`): a verb made
    from a noun names where the object goes. Places only: "dry the plates" does not name the
    ginger ale ``CanadaDry``."""
    v = lemma(verb.lower(), "v")
    if len(v) < 3:
        return set()
    named = place_words(v)
    return {
        o.name
        for o in env.objects
        if o.affordances.intersection(PLACES) and (w := name_words(o.name).words) and w[-1] in named
    }


def expand_objects(objects: Iterable[str], plurals: Iterable[str], env: Environment) -> set[str]:
    """``objects`` with what a clause refers to without naming it: for each object of
    ``plurals`` (a plural description's best grounding) the other objects of its category (at
    most :data:`PLURAL_LIMIT` in all, by name); then the parts and the host of every object
    (``StoveFire_2`` of ``Stove``, ``Sink`` of ``SinkKnob``); then what any of them stands
    on or sits in (the robot walks there to take it)."""
    out = set(objects)
    names = sorted(o for o in env.by_name if o != ROBOT)
    for best in sorted(set(plurals)):
        cat = category_of(best)
        mates = [o for o in names if o != best and category_of(o) == cat]
        out.update(mates[: PLURAL_LIMIT - 1])
    base = tuple(out)
    out.update(n for n in names if any(part_of(n, o) or part_of(o, n) for o in base))
    held = frozenset(out)
    out.update(a.args[1] for a in env.atoms if a.pred in ("On", "In") and a.args[0] in held)
    return out


def state_names_for(obj: str, env: Environment, states: StateTable | None) -> frozenset[str]:
    """State names ``obj`` can have: the table's for its category, those true of it or of
    another object of its category in ``env``."""
    cat = category_of(obj)
    names = set(states.get(cat, ())) if states is not None else set()
    for a in env.atoms:
        if a.pred == "state" and len(a.args) == 2 and category_of(a.args[0]) == cat:
            names.add(a.args[1])
    return frozenset(names)


def _literal(a: Atom, env: Environment) -> Literal:
    # A true atom can only change by becoming false: propose its negation.
    return shared_literal(a.pred, a.args, a not in env.atoms)


def candidate_literals(
    objects: Iterable[str], env: Environment, states: StateTable | None = None
) -> list[Literal]:
    """Step 2: the literals over ``objects`` (and the robot) that would change ``env``, sorted."""
    objs = sorted(set(objects) - {ROBOT})
    atoms: list[Atom] = []
    for o in objs:
        atoms.append(Atom("Near", (ROBOT, o)))
        atoms.append(Atom("Grasping", (ROBOT, o)))
        atoms.extend(Atom("state", (o, s)) for s in sorted(state_names_for(o, env, states)))
    for a, b in itertools.permutations(objs, 2):
        atoms.append(Atom("On", (a, b)))
        atoms.append(Atom("In", (a, b)))
    # A referred object leaves what it is on or in now, whether that is referred or not.
    held = set(objs)
    atoms.extend(a for a in env.atoms if a.pred in ("On", "In") and a.args[0] in held)
    lits = {_literal(a, env) for a in atoms}
    return sorted(lit for lit in lits if literal_plausible(lit, env, states))


def _rank(pool: Mapping[Postcondition, tuple[float, str, LogicalForm]]) -> list[Postcondition]:
    return sorted(pool, key=lambda p: (-pool[p][0], pool[p][1]))


def search(
    clause: Clause,
    prev_clause: Clause | None,
    env: Environment,
    grounder: Grounder | None,
    score: Score,
    verb: str,
    *,
    beam: int = 200,
    max_rounds: int = 3,
    ctx: Context = None,
    states: StateTable | None = None,
    max_candidates: int = 2000,
    max_atoms: int | None = 4,
    expand: bool = False,
    named: bool = False,
    canonical: bool = True,
) -> SearchResult:
    """Section 7's search: the ``beam`` best forms found for ``clause`` in ``env``, best first.

    ``verb`` names the entries born here (normally the clause's verb key); ``states`` maps
    a category to its state names (see :func:`envlex.semantics.lexicon.state_catalog`);
    ``max_rounds`` caps the conjunction rounds, ``max_candidates`` the conjunctions scored in
    one round (pairs with the best frontier forms first) and ``max_atoms`` their size
    (``None``: no cap); ``expand`` widens the referred objects (:func:`expand_objects`),
    ``named`` adds the places the verb names (:func:`verb_named`);
    ``canonical=False`` returns the scored forms, whose variables are not numbered canonically
    (:func:`canonical_form` numbers them; the postconditions and φ are the same).
    The caps keep a clause's search well under a second with the model's
    features; without them a clause naming five objects can score ten thousand forms.
    """
    objects = referred_objects(clause, prev_clause, env, grounder, ctx, expand, named)
    pool: dict[Postcondition, tuple[float, str, LogicalForm]] = {}

    def add(post: Postcondition) -> float:
        form = _quick_form(verb, post)
        s = float(score(form))
        pool[post] = (s, str(form), form)
        return s

    for lit in candidate_literals(objects, env, states):
        add(frozenset([lit]))
    if named:
        # What goes in or on a place the verb names ("microwave it") is what the verb does,
        # but such literals are rare in the demonstrations, so they score too low for the
        # rounds to pair them: each is paired with every other literal here.
        places = verb_named(clause.verb, env)
        singles = sorted(pool, key=_post_key)
        for t in [p for p in singles if _puts_into(p, places)]:
            for other in singles:
                post = t | other
                if post not in pool and physically_plausible(post, env, states):
                    add(post)
    explored = len(pool)
    best = max((v[0] for v in pool.values()), default=float("-inf"))
    frontier = set(pool)
    rounds = 0
    while frontier and rounds < max_rounds:
        rounds += 1
        top = _rank(pool)[:beam]
        # rank of each frontier form in ``top``: a pair of two frontier forms is taken once,
        # from the better-ranked one (``_rank`` orders by score, then text: a strict order)
        place = {p: i for i, p in enumerate(top) if p in frontier}
        new_front = list(place)
        fresh: set[Postcondition] = set()
        for f, b in itertools.product(new_front, top):
            if len(fresh) >= max_candidates:
                break
            if f == b or place.get(b, len(top)) < place[f]:
                continue  # each unordered pair of frontier forms once
            post = f | b
            if post in pool or post in fresh:
                continue
            if max_atoms is not None and len(post) > max_atoms:
                continue
            if physically_plausible(post, env, states):
                fresh.add(post)
        if not fresh:
            break
        round_best = max(add(p) for p in sorted(fresh, key=_post_key))
        explored += len(fresh)
        frontier = fresh
        if round_best <= best:
            break
        best = round_best
    ranked = _rank(pool)[:beam]
    if canonical:
        forms = [canonical_form(verb, p) for p in ranked]
    else:  # the scored forms: the caller numbers the variables of those it keeps
        forms = [pool[p][2] for p in ranked]
    return SearchResult(forms, explored, rounds, objects)


def _puts_into(post: Postcondition, places: set[str]) -> bool:
    return any(
        lit.positive and lit.atom.pred in ("In", "On") and lit.atom.args[1] in places
        for lit in post
    )


def canonical_form(verb: str, post: Postcondition) -> LogicalForm:
    """The search's form of ``post`` with its variables numbered canonically (the numbering of
    a scored form, :func:`_quick_form`, is another: same postcondition, anchoring and φ)."""
    return LogicalForm.from_postcondition(verb, post, anchored=False, source="search")


def _quick_form(verb: str, post: Postcondition) -> LogicalForm:
    # Scoring needs the postcondition and the (empty) anchoring, not the canonical variable
    # numbering, which costs most of the search's own time: the returned forms get it.
    objs = objects_of(post)
    mapping = {o: f"?v{k}" for k, o in enumerate(objs)}
    entry = LexicalEntry(verb, substitute(post, mapping), (), "search")
    form = LogicalForm(entry, tuple(sorted((v, o) for o, v in mapping.items())))
    form.__dict__["postcondition"] = post  # known: fill the cached property
    return form


def _post_key(post: Postcondition) -> tuple[str, ...]:
    return tuple(sorted(str(lit) for lit in post))
