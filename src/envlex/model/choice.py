"""Choosing among ranked candidates by their expected Jaccard (minimum Bayes risk).

The sparse ranker is fit as a softmax over a clause's candidates (:func:`envlex.model.ranker.fit`):
``p(c) ∝ exp(score(c))`` is its belief that ``c`` is the one closest to the demonstration.
Taking the candidate of highest score ignores that many candidates overlap: a clause's list
often holds one entry in several mappings and the search's forms that share most of their
literals. The candidate with the highest *expected* Jaccard with the others,

    u(c) = Σ_j p(c_j) · J(post(c), post(c_j)),

is the one that agrees most with what the distribution as a whole says the clause changes
(the minimum-Bayes-risk choice under the loss 1 − Jaccard), so a lone form with a slightly
higher score loses to one the rest of the mass supports.

With ``by_kind``, two objects of one category count as the same object in that Jaccard
(literals compared as multisets of their category patterns): four candidates that put the
kettle on each of the stove's four burners then support one another instead of splitting
the mass, which otherwise made the one literal they share, lifting the kettle, the choice.
Among candidates equal under it the ranker's order decides which object. Objects of the
``named`` categories (those the clause's descriptions name) can keep their names: which book
of "the book", the text says; which burner of "the stove", it leaves open.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from collections.abc import Set as AbstractSet
from dataclasses import replace

import numpy as np

from envlex.language.verbs import SWITCH_PARTICLES, clause_particles
from envlex.model.features import relation_pairs
from envlex.model.indicators import powered
from envlex.model.scored import Scored, rank_order
from envlex.semantics.search import plural, verb_named
from envlex.world.environment import ROBOT, Atom, Environment, Literal, category_of, part_of
from envlex.world.instruction import Clause
from envlex.world.outcome import changes

#: Candidates with less probability than this are left out of the expectation (they could
#: change it by at most this much each, and they make it quadratic in the list's length).
MIN_PROBABILITY = 1e-4


def softmax(scores: Sequence[float], temperature: float = 1.0) -> np.ndarray:
    """exp(score / temperature), normalized; ``temperature`` > 0."""
    s = np.asarray(scores, dtype=float) / temperature
    e = np.exp(s - s.max())
    return np.asarray(e / e.sum())


#: A literal's category pattern: its sign, predicate and its arguments' categories.
Pattern = tuple[bool, str, tuple[str, ...]]


def kind_keys(
    post: frozenset[Literal], named: frozenset[str] = frozenset()
) -> list[tuple[Pattern, int]]:
    """``post`` as a multiset of category patterns, one key per literal: ``(On Kettle
    StoveFire_2)`` → ``((True, "On", ("Kettle", "StoveFire")), 0)``, the second literal
    of the same pattern numbered 1, and so on (sets of keys then intersect as multisets).
    An object whose category is in ``named`` stays itself."""
    seen: dict[Pattern, int] = {}
    out = []
    for lit in post:  # which of two equal patterns is numbered 0 does not matter
        kinds = tuple(a if category_of(a) in named else category_of(a) for a in lit.atom.args)
        pattern: Pattern = (lit.positive, lit.atom.pred, kinds)
        k = seen[pattern] = seen.get(pattern, -1) + 1
        out.append((pattern, k))
    return out


def expected_jaccard(
    ranked: Sequence[Scored],
    temperature: float = 1.0,
    by_kind: bool = False,
    named: frozenset[str] = frozenset(),
    atoms: AbstractSet[Atom] | None = None,
) -> list[float]:
    """u(c) of each candidate (in the order given) under the softmax of the scores
    (``by_kind``: objects of one category interchangeable, but those of the categories
    ``named``, :func:`kind_keys`; ``atoms``: the postconditions compared by what they change
    there, :func:`~envlex.world.outcome.changes`)."""
    if not ranked:
        return []
    p = softmax([c.score for c in ranked], temperature)
    keep = np.flatnonzero(p >= MIN_PROBABILITY)
    # literal-incidence matrix: intersections of every pair at once, in integers
    column: dict[object, int] = {}
    posts = [
        c.form.postcondition if atoms is None else changes(c.form.postcondition, atoms)
        for c in ranked
    ]
    keys = [kind_keys(post, named) if by_kind else post for post in posts]
    rows = [[column.setdefault(k, len(column)) for k in ks] for ks in keys]
    m = np.zeros((len(ranked), max(1, len(column))), dtype=np.int64)
    for i, cols in enumerate(rows):
        m[i, cols] = 1
    size = m.sum(axis=1)
    inter = m @ m[keep].T
    union = size[:, None] + size[keep][None, :] - inter
    jac = np.where(union > 0, inter / np.maximum(union, 1), 1.0)
    return [float(x) for x in jac @ p[keep]]


def by_expected_jaccard(
    ranked: Sequence[Scored],
    temperature: float = 1.0,
    by_kind: bool = False,
    hypotheses: int = 0,
    named: frozenset[str] = frozenset(),
    atoms: AbstractSet[Atom] | None = None,
) -> list[Scored]:
    """The candidates ordered by :func:`expected_jaccard`, best first, each with that as its
    score (ties by the scores' order, then by postcondition text, so the order is the same
    in every run). With ``hypotheses`` K > 0 only the K of highest score are choices, ordered
    so, and the others follow them, ordered so too: every candidate is evidence, but a form
    the ranker itself gives little mass, which agrees a little with many (an amalgam of
    common literals), does not win a flat distribution."""
    if len(ranked) < 2:
        return list(ranked)
    util = expected_jaccard(ranked, temperature, by_kind, named, atoms)
    top = set(range(len(ranked)))
    if 0 < hypotheses < len(ranked):
        top = set(sorted(top, key=lambda i: rank_order(ranked[i]))[:hypotheses])
    order = sorted(
        range(len(ranked)), key=lambda i: (i not in top, -util[i], rank_order(ranked[i]))
    )
    return [replace(ranked[i], score=util[i]) for i in order]


#: The predicates whose relation words a candidate is asked to honour by :func:`relation_first`:
#: "on" and "in" words say where the object ends up; "to" and "near" ask only for a walk.
PLACING = frozenset({"On", "In"})


def relation_targets(
    clause: Clause, env: Environment, described: Mapping[str, str]
) -> list[Literal]:
    """Per on/in relation word of ``clause`` between two described objects (``described``:
    object → ``d<k>``, the best object of description k), the literal it asks for, unless it
    holds in ``env`` already: "put the syrup *in* the fridge" → ``(In Syrup_1 Fridge)``."""
    atoms = (Atom(pred, pair) for pred, pair in placing_pairs(clause, described))
    return [Literal(atom) for atom in atoms if atom not in env.atoms]


def placing_pairs(
    clause: Clause, described: Mapping[str, str]
) -> list[tuple[str, tuple[str, str]]]:
    """Per on/in word of ``clause`` between two described objects (``described``: object →
    ``d<k>``), its predicate and the two objects: "put the syrup *in* the fridge" →
    ``("In", ("Syrup_1", "Fridge"))``; a word linking an object to itself is left out."""
    return [
        t
        for t in relation_pairs(clause, by_description(described).get)
        if t is not None and t[0] in PLACING and t[1][0] != t[1][1]
    ]


def relation_first(
    ranked: Sequence[Scored], clause: Clause, env: Environment, described: Mapping[str, str]
) -> list[Scored]:
    """``ranked`` with the candidates that hold more of :func:`relation_targets` first (in
    their order otherwise); unchanged when no candidate holds any. The ranking scores a
    placing word as one indicator among many, and the expected-Jaccard choice favours the
    forms most candidates share (walk there, pick it up), so "put the syrup in the fridge"
    could end with the syrup held next to the fridge."""
    return _holding_first(ranked, relation_targets(clause, env, described))


def relation_objects(clause: Clause, described: Mapping[str, str]) -> frozenset[str]:
    """The objects the clause's on/in words put something on or in (the best object of the
    description after the word): "put the ramen on the table" → ``{Counter_1}``."""
    return frozenset(pair[1] for _, pair in placing_pairs(clause, described))


def target_first(
    ranked: Sequence[Scored], clause: Clause, described: Mapping[str, str]
) -> list[Scored]:
    """``ranked`` with the candidates that change something about every object the on/in
    words name (a literal over it or a part of it: ``StoveFire_2`` for "the stove") first,
    in their order otherwise; unchanged when every candidate or none does. Looser than
    :func:`relation_first`: "put the ramen on the table" need not end with the ramen on
    the counter, but a form that only picks the ramen up goes after those that go there."""
    targets = relation_objects(clause, described)
    if not targets:
        return list(ranked)

    def misses(c: Scored) -> bool:
        objs = {x for lit in c.form.postcondition for x in lit.atom.args}
        return not all(any(o == t or part_of(o, t) for o in objs) for t in targets)

    return _stable_by(ranked, [misses(c) for c in ranked])


def verb_named_first(
    ranked: Sequence[Scored], clause: Clause, env: Environment, described: Mapping[str, str]
) -> list[Scored]:
    """``ranked`` with the candidates that put the first description's object in or on an
    object the verb names first (in their order otherwise): "bin the chips" →
    ``(In BagOfChips_1 GarbageBin_1)``, "microwave the ramen" → ``(In InstantRamen_1
    Microwave)`` (:func:`envlex.semantics.search.verb_named`); unchanged when no candidate
    does. The search proposes those literals, and nothing the ranker learned tells a verb
    that names a place from one that does not; nor do a known verb's demonstrations always
    (the corpus's "microwave" turns the microwave on, and its keep Inside adds no In atom)."""
    first = by_description(described).get(0)
    if first is None:
        return list(ranked)
    # verb_named answers places only: one can put things in it, or else on it
    targets = [
        Literal(Atom("In" if env.has(obj, "IsPlaceableIn") else "On", (first, obj)))
        for obj in sorted(verb_named(clause.verb, env) - {first})
    ]
    return _holding_first(ranked, targets)


def number_agreement(
    ranked: Sequence[Scored], clause: Clause, described: Mapping[str, str]
) -> list[Scored]:
    """``ranked`` with the candidates that involve more objects of a described kind than the
    text names last (in their order otherwise); unchanged when every candidate or none does.
    "Take the book" names one book: an entry learned from "take out the books" maps its
    second book to the home's other one, and both would be taken. A plural description
    ("the books") or an anaphor allows any number of its kind."""
    allowed: dict[str, float] = {}
    for obj, many in described_numbers(clause, described):
        kind = category_of(obj)
        allowed[kind] = float("inf") if many else allowed.get(kind, 0.0) + 1
    if not allowed:
        return list(ranked)

    def over(c: Scored) -> bool:
        objs = {x for lit in c.form.postcondition for x in lit.atom.args if x != ROBOT}
        kinds = [category_of(x) for x in objs]
        return any(kinds.count(k) > n for k, n in allowed.items())

    return _stable_by(ranked, [over(c) for c in ranked])


def held_described(
    ranked: Sequence[Scored], env: Environment, described: Mapping[str, str]
) -> list[Scored]:
    """``ranked`` with the candidates that end holding a graspable object of a kind no
    description names last (in their order otherwise), when the text describes a graspable
    object; unchanged when every candidate or none does. "Get the cup" in a home whose cup is
    a glass got the entry of "Get the ramen" (whose demonstrator also moved a cup), mapped so
    that the robot ends with the ramen in hand: what is held after a clause is what the
    clause is about. Kinds, not objects: which of two CDs "the CD" is, is ρ's guess."""
    kinds = {category_of(o) for o in described if env.has(o, "IsGraspable")}
    if not kinds:
        return list(ranked)

    def other(c: Scored) -> bool:
        return any(
            lit.positive
            and lit.atom.pred == "Grasping"
            and category_of(lit.atom.args[-1]) not in kinds
            and env.has(lit.atom.args[-1], "IsGraspable")
            for lit in c.form.postcondition
        )

    return _stable_by(ranked, [other(c) for c in ranked])


def singular_roles(
    ranked: Sequence[Scored], clause: Clause, env: Environment, described: Mapping[str, str]
) -> list[Scored]:
    """``ranked`` with the candidates that do to another object what they do to the object
    of a singular description last (in their order otherwise); unchanged when every
    candidate or none does. "Wash the mug" got the entry of "wash the dishes", whose
    demonstrator filled every dish: mapped here, the glass, a cup and the kettle are filled
    too, each by the literal that fills the mug (``(state X Water)``). :func:`number_agreement`
    counts objects by kind and lets these pass. An object does what the described one does
    when a literal the form makes true or false differs from one over the described object
    only in that object, and no description names it; walking to things (``Near``) does
    nothing to them. A plural description or an anaphor allows any number."""
    singular = {obj for obj, many in described_numbers(clause, described) if not many}
    if not singular:
        return list(ranked)
    named = set(described)

    def many(c: Scored) -> bool:
        done = [
            lit
            for lit in c.form.postcondition
            if lit.atom.pred != "Near" and not env.holds([lit])
        ]
        patterns: dict[tuple[str, bool, tuple[str, ...], int], set[str]] = {}
        for lit in done:
            for i, x in enumerate(lit.atom.args):
                if x == ROBOT:
                    continue
                rest = lit.atom.args[:i] + ("?",) + lit.atom.args[i + 1 :]
                patterns.setdefault((lit.atom.pred, lit.positive, rest, i), set()).add(x)
        return any(
            objs & singular and objs - named for objs in patterns.values() if len(objs) > 1
        )

    return _stable_by(ranked, [many(c) for c in ranked])


def undone_last(
    ranked: Sequence[Scored], clause: Clause, described: Mapping[str, str]
) -> list[Scored]:
    """``ranked`` with the candidates that undo what an on/in word asks last (in their order
    otherwise): "put the ice cream *in* the fridge", where it is in the fridge already, must
    not take it out (``!(In IceCream_1 Fridge)``). A candidate undoes it when it takes the
    word's first object off or out of the second (or a part of it: a burner of "the stove")
    and does not put it on or in another of that kind (or a part of one): moving it from one
    table of "the table" to another, or to another burner, does not undo it. Unchanged when
    every candidate or none does."""
    asked = [pair for _, pair in placing_pairs(clause, described)]
    if not asked:
        return list(ranked)

    def at(x: str, place: str) -> bool:
        return x == place or part_of(x, place)

    def alike(x: str, place: str) -> bool:
        return at(x, place) or category_of(x) == category_of(place)

    def undoes(c: Scored) -> bool:
        placing = [lit for lit in c.form.postcondition if lit.atom.pred in PLACING]
        for obj, place in asked:
            mine = [lit for lit in placing if lit.atom.args[0] == obj]
            if any(not lit.positive and at(lit.atom.args[1], place) for lit in mine) and not any(
                lit.positive and alike(lit.atom.args[1], place) for lit in mine
            ):
                return True
        return False

    return _stable_by(ranked, [undoes(c) for c in ranked])


def against_particle_last(ranked: Sequence[Scored], clause: Clause) -> list[Scored]:
    """``ranked`` with the candidates that switch an appliance the other way than the verb's
    particle says last (in their order otherwise): for "turn *off* the stove" the forms that
    light a burner or switch anything on (a state only a knob or button sets, not a door's:
    :func:`~envlex.model.indicators.powered`), for "turn *on*" those that switch something
    off. Unchanged without "on" or "off" (or with both), or when every candidate or none
    does."""
    particles = set(clause_particles(clause)) & SWITCH_PARTICLES
    if len(particles) != 1:
        return list(ranked)
    on = "on" in particles

    def against(c: Scored) -> bool:  # a powered state switched the other way
        return any(
            lit.atom.pred == "state" and lit.positive != on and powered(lit.atom.args[-1])
            for lit in c.form.postcondition
        )

    return _stable_by(ranked, [against(c) for c in ranked])


def by_description(described: Mapping[str, str]) -> dict[int, str]:
    """:func:`~envlex.model.features.described_objects`' answer by description: k → the
    best object of description k."""
    return {int(role[1:]): o for o, role in described.items() if role[1:].isdigit()}


def described_numbers(clause: Clause, described: Mapping[str, str]) -> list[tuple[str, bool]]:
    """``(object, many)`` for each description of ``clause`` that :func:`by_description`
    grounds: ``many`` when the description allows any number of objects (a plural or an
    anaphor), else it names one."""
    out = []
    for k, obj in by_description(described).items():
        if k < len(clause.descriptions):
            d = clause.descriptions[k]
            out.append((obj, d.anaphor or plural(d)))
    return out


def _holding_first(ranked: Sequence[Scored], targets: Sequence[Literal]) -> list[Scored]:
    """``ranked`` with the candidates that hold more of ``targets`` first (stable); unchanged
    when there are no targets."""
    if not targets:
        return list(ranked)
    return _stable_by(ranked, [-sum(t in c.form.postcondition for t in targets) for c in ranked])


def _stable_by(ranked: Sequence[Scored], keys: Sequence[float]) -> list[Scored]:
    """``ranked`` sorted by ``keys``, ties (all of them, when every key is the same) in the
    order given."""
    order = sorted(range(len(ranked)), key=lambda i: keys[i])
    return [ranked[i] for i in order]
