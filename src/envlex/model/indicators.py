"""Indicators of what a candidate does, for the sparse ranker (:mod:`envlex.model.ranker`).

Each candidate gets the names of the sparse indicators that fire on it, read from the clause's
words and the current environment (:class:`RankContext`); a family is a name's prefix:

* ``va`` verb × abstract literal of the entry's body (``fill|+State(x,Water)``);
* ``vc`` verb × literal over the objects' categories (``fill|+In(Water,Kettle)``);
* ``vp`` verb × predicate × how many literals of it (``fill|+State|1``);
* ``vn`` verb × number of literals; ``vs`` verb × source (lexicon, search, back-off);
* ``near`` verb × "only walks up to things" (every literal a ``Near``);
* ``env`` verb × abstract literal × whether it already holds in e_i (a no-op literal);
* ``hc`` description head × category of a mapped object (``cup|Mug``);
* ``dk`` category of a described object × category of a mapped object (``Kettle|StoveFire``):
  what ``hc`` learns of a word, learned of the kind of thing the word grounds to, so that
  "the kettle", "the pot" and "it" share what the texts taught about one of them (by
  default only the main ranker weighs it: ``[model] ranker_kinds`` and
  ``ranker_unseen_kinds``; docs/model.md);
* ``pv`` previous verb × verb × abstract literal;
* ``rg`` a literal of the postcondition over the objects' roles in the clause
  (``+In(d0,d1)``: the first description's object into the second's; ``-Grasping(R,o)``: let
  go of an object no description names; a state literal keeps no state name,
  ``+state(d0)``): what the verb does to what the text describes, whatever the verb (by
  default only the unseen-verb ranker weighs it: ``[model] ranker_roles`` and
  ``ranker_unseen_roles``);
* ``ws`` a word of the clause besides its verb (:func:`clause_words`) × a state literal's
  state name (``water|+Water``), and ``match|+`` when the state name holds one of those
  words (``TapIsOn`` and "on"): the words beside the verb say which state changes,
  whatever the verb (by default only the unseen-verb ranker weighs it: ``[model]
  ranker_words`` and ``ranker_unseen_words``);
* ``wp`` the same words × any other literal's signed predicate (``up|+Grasping``); off by
  default in both rankers (``[model] ranker_word_predicates``; docs/model.md);
* ``lx`` the verb's WordNet class (the lexicographer file of its most frequent sense,
  :func:`verb_classes`) × a role literal (``verb.contact|+Grasping(R,d0)``): what verbs of
  the verb's kind do to what the text describes, which a verb no training text uses shares
  with the known verbs of its kind (only the unseen-verb ranker can weigh it: ``[model]
  ranker_unseen_classes``).
* ``vr`` verb × a literal of the postcondition over roles, as ``rg`` names them
  (``throw|+On(d0,d1)``, ``throw|+On(o,o)``): which of the described objects a known verb
  changes, and how, so that an entry that also moves things the text does not name can lose
  to one that moves what it names (off by default: ``[model] ranker_verb_roles``;
  docs/model.md);
* ``pt`` a verb particle of the clause (:func:`~envlex.language.verbs.clause_particles`: the
  parse's, else the word after the verb in its sentence) × a literal's sign and predicate,
  or a state literal's sign and state name, and ``pt|on|+match`` when the state name holds
  the particle ("turn *on* the TV": ``+IsOn``; "turn *off* the tap": ``-TapIsOn``; "pick *up*":
  ``+Grasping``), and ``pt|off|-power`` for "on" or "off" and a state that says an appliance
  runs, whatever its name (:func:`powered`: "turn *off* the stove": ``-StoveFire1``),
  whatever the verb (by default only the main ranker weighs it: ``[model]
  ranker_particles`` and ``ranker_unseen_particles``; docs/model.md).
* ``rw`` per relation word of the clause, a literal with the two objects the word links as
  ``L`` and ``T`` (``in|+In(L,T)``: "the ramen *in* the microwave" puts the one into the other),
  whatever the verb (off by default: ``[model] ranker_relations`` and
  ``ranker_unseen_relations``; docs/model.md).
* ``nm`` a literal of the postcondition over one of several objects of a kind that no
  description names, with the objects' names (``+On(Kettle,StoveFire_3)`` for "put the
  kettle on the stove"): which of the four burners the demonstrators used, where the text
  leaves it open and the category-level families cannot tell them apart (both rankers:
  ``[model] ranker_names`` and ``ranker_unseen_names``; docs/model.md).
* ``rq`` whether the candidate does what the clause's words ask of the objects they name,
  whatever the verb: per on/in word, whether it puts the left object in or on the right one
  (or on a part of it: a burner of "the stove"), unless that holds already (``rq|In|1``);
  per description, whether a literal names its object, a part or the host of it
  (``rq|cover|0``: the candidate leaves it alone), and ``rq|none`` when it names none of
  them. A few weights, so what they learn holds for any pair of objects (only the main
  ranker, off by default: ``[model] ranker_asks``; docs/model.md).
"""

from __future__ import annotations

import re
from collections import Counter, defaultdict
from collections.abc import Callable, Collection, Iterable, Mapping
from dataclasses import dataclass, field
from functools import lru_cache

from envlex.language.lexical import synsets, verb_key
from envlex.language.verbs import SWITCH_PARTICLES, clause_particles
from envlex.semantics.logical_form import LogicalForm, is_var, substitute
from envlex.world.environment import ROBOT, Atom, Literal, category_of, part_of
from envlex.world.instruction import Clause
from envlex.world.naming import is_switch_state

#: The indicator families (the prefixes of the indicator names).
FAMILIES: tuple[str, ...] = (
    "va", "vc", "vp", "vn", "vs", "near", "env", "hc", "pv", "rg", "ws", "wp", "lx", "rw", "vr",
    "pt", "nm", "rq", "dk",
)  # fmt: skip


#: The verb the unseen-verb ranker's indicators name: any verb (it ranks new verbs' forms).
ANY_VERB = "*"


@dataclass(frozen=True)
class RankContext:
    """What the indicators read besides the candidate: the clause's words and e_i."""

    verb: str
    prev_verb: str
    heads: tuple[str, ...]
    atoms: frozenset[Atom]
    #: object → its role ``d<k>``: the best object of the clause's k-th description
    described: Mapping[str, str] = field(default_factory=dict)
    #: the clause's words besides the verb, lower case, sorted (:func:`clause_words`)
    words: tuple[str, ...] = ()
    #: roles of undescribed objects by their tie to a described one (:func:`_derived_role`)
    derived: bool = False
    #: the clause verb's WordNet classes (:func:`verb_classes`)
    classes: tuple[str, ...] = ()
    #: the clause's relation words with the descriptions they link: (word, left, right)
    relations: tuple[tuple[str, int, int], ...] = ()
    #: the clause's verb particles (:func:`~envlex.language.verbs.clause_particles`)
    particles: tuple[str, ...] = ()


#: Words that say nothing about what changes (left out of :func:`clause_words`).
_FUNCTION_WORDS = frozenset({"the", "a", "an", "and", "then", "also", "please", "now"})


def clause_words(clause: Clause) -> tuple[str, ...]:
    """The words of a clause besides its verb, lower case, once each, sorted: its
    descriptions' words, its relation words, its particles and the other words of its text
    (where a particle such as "on" survives when a parse drops it), function words left out."""
    words = {w for d in clause.descriptions for w in d.words}
    words.update(r.word for r in clause.relations)
    words.update(clause.particles)
    words.update(re.findall(r"[a-z]+", clause.sentence.lower()))
    verb = verb_key(clause.verb)
    return tuple(
        sorted(
            w
            for w in {w.lower() for w in words if w}
            if w not in _FUNCTION_WORDS and w != clause.verb.lower() and verb_key(w) != verb
        )
    )


@lru_cache(maxsize=4096)
def verb_classes(verb: str) -> tuple[str, ...]:
    """The lexicographer file of the verb's most frequent WordNet sense (``grab`` →
    ``verb.contact``), or none when WordNet lacks the verb."""
    found = synsets(verb, "v")
    return (found[0].lexname(),) if found else ()


@lru_cache(maxsize=1024)
def state_words(state: str) -> frozenset[str]:
    """The words of a state name, lower case (``TapIsOn`` → tap, on; "is" left out)."""
    return frozenset(w.lower() for w in re.findall(r"[A-Z][a-z]*|[a-z]+|\d+", state)) - {"is"}


def rank_context(
    clause: Clause,
    prev_clause: Clause | None,
    atoms: frozenset[Atom],
    described: Mapping[str, str] | None = None,
    derived: bool = False,
) -> RankContext:
    """The :class:`RankContext` of a clause in an environment whose true atoms are ``atoms``
    (``described``: :func:`envlex.model.features.described_objects`; ``derived``: the role
    family names an undescribed object by its tie to a described one)."""
    return RankContext(
        verb_key(clause.verb),
        verb_key(prev_clause.verb) if prev_clause is not None else "",
        tuple(d.head.lower() for d in clause.descriptions),
        atoms,
        dict(described or {}),
        clause_words(clause),
        derived,
        verb_classes(verb_key(clause.verb)),
        tuple((r.word.lower(), r.left, r.right) for r in clause.relations),
        clause_particles(clause),
    )


def _shown(lit: Literal, show: Callable[[str], str]) -> str:
    """``+Pred(a,b)`` with ``show`` applied to the objects (a state's name stays)."""
    args = lit.atom.args
    n = 1 if lit.atom.pred == "state" else len(args)
    shown = [show(a) for a in args[:n]] + list(args[n:])
    return f"{'+' if lit.positive else '-'}{lit.atom.pred}({','.join(shown)})"


@lru_cache(maxsize=1 << 16)  # the candidates of a clause share literals
def _abstract(lit: Literal) -> str:
    return _shown(lit, lambda a: "x" if is_var(a) else a)


@lru_cache(maxsize=1 << 16)
def _categorical(lit: Literal) -> str:
    return _shown(lit, category_of)


def _named(lit: Literal, name: Callable[[str], str]) -> str:
    """``+Pred(names)``: the robot as ``R``, any other object as ``name`` says; a state
    literal without its state name."""
    args = lit.atom.args
    n = 1 if lit.atom.pred == "state" else len(args)
    shown = ["R" if a == ROBOT else name(a) for a in args[:n]]
    return f"{'+' if lit.positive else '-'}{lit.atom.pred}({','.join(shown)})"


def _role(lit: Literal, ctx: RankContext) -> str:
    """A literal over roles (:func:`_named`): a described object as its ``d<k>``, any other
    as ``o`` (or, with ``ctx.derived``, as :func:`_derived_role` names it)."""
    return _named(lit, lambda a: ctx.described.get(a) or _derived_role(a, ctx))


def _derived_role(obj: str, ctx: RankContext) -> str:
    """An undescribed object by its tie to the first described object ``d<k>`` it has one
    with: ``p<k>`` a part of it (the stove's burner), ``h<k>`` its host (the sink of a knob),
    ``s<k>`` what it stands on or is in now, ``m<k>`` another of its category (the other
    pillows); else (or without ``ctx.derived``) ``o``."""
    if not ctx.derived:
        return "o"
    for o, role in sorted(ctx.described.items(), key=lambda kv: (kv[1], kv[0])):
        k = role[1:]
        if part_of(obj, o):
            return f"p{k}"
        if part_of(o, obj):
            return f"h{k}"
        if Atom("On", (o, obj)) in ctx.atoms or Atom("In", (o, obj)) in ctx.atoms:
            return f"s{k}"
        if category_of(obj) == category_of(o):
            return f"m{k}"
    return "o"


#: The families a ranker may be fit without (``[model]`` switches): only they are skipped
#: when scoring with a ranker that has none of their names.
OPTIONAL_FAMILIES: frozenset[str] = frozenset(
    {"rg", "ws", "wp", "lx", "rw", "vr", "pt", "nm", "rq", "dk"}
)


def indicators(
    ctx: RankContext, form: LogicalForm, source: str, skip: frozenset[str] = frozenset()
) -> list[str]:
    """The indicator names of one candidate (a name may repeat: it then counts twice), but
    those of the optional families ``skip`` (a ranker without them would weigh them 0)."""
    v = ctx.verb
    body, post = form.entry.body, form.postcondition
    out = [f"vn|{v}|{min(len(post), 5)}", f"vs|{v}|{source}"]
    mapping = dict(form.mapping)
    preds: Counter[str] = Counter()
    for lit in body:
        a = _abstract(lit)
        out.append(f"va|{v}|{a}")
        out.append(f"pv|{ctx.prev_verb}|{v}|{a}")
        preds[f"{'+' if lit.positive else '-'}{lit.atom.pred}"] += 1
        (ground,) = substitute((lit,), mapping)
        holds = (ground.atom in ctx.atoms) == ground.positive  # already true: a no-op literal
        out.append(f"env|{v}|{a}|{int(holds)}")
    out.extend(f"vp|{v}|{p}|{min(n, 3)}" for p, n in preds.items())
    out.extend(f"vc|{v}|{_categorical(lit)}" for lit in post)
    if post and all(lit.atom.pred == "Near" for lit in post):
        out.append(f"near|{v}")
    kinds = sorted({category_of(o) for o in ctx.described})
    for o in form.objects:
        cat = category_of(o)
        out.extend(f"hc|{h}|{cat}" for h in ctx.heads)
        if "dk" not in skip:
            out.extend(f"dk|{k}|{cat}" for k in kinds)
    lx = "lx" not in skip and bool(ctx.classes)
    wanted = lx or not {"rg", "vr"} <= skip
    roles = [_role(lit, ctx) for lit in post] if wanted else []
    if "rg" not in skip:
        out.extend(f"rg|{r}" for r in roles)
    if "vr" not in skip:
        out.extend(f"vr|{v}|{r}" for r in roles)
    if lx:
        out.extend(f"lx|{c}|{r}" for c in ctx.classes for r in roles)
    if not {"ws", "wp"} <= skip:
        out.extend(_word_indicators(ctx, post, skip))
    if "rw" not in skip:
        out.extend(_relation_indicators(ctx, post))
    if "pt" not in skip:
        out.extend(_particle_indicators(ctx.particles, post))
    if "nm" not in skip:
        out.extend(f"nm|{_shown(lit, str)}" for lit in post if _numbered(lit, kinds))
    if "rq" not in skip:
        out.extend(_asked_indicators(ctx, post))
    return out


def _numbered(lit: Literal, described: Collection[str]) -> bool:
    """Whether a literal names an object by its number within a kind that no description
    names (``StoveFire_3`` for "put the kettle on the stove"): which one, the text leaves open."""
    return any(
        a != ROBOT and category_of(a) != a and category_of(a) not in described
        for a in lit.atom.args[:2]
    )


def _particle_indicators(particles: Iterable[str], post: Iterable[Literal]) -> list[str]:
    """``pt``: each particle × each literal's sign and predicate (a state literal: its sign
    and state name, and ``match`` when the name holds the particle)."""
    out: list[str] = []
    for p in particles:
        for lit in post:
            sign = "+" if lit.positive else "-"
            if lit.atom.pred != "state":
                out.append(f"pt|{p}|{sign}{lit.atom.pred}")
                continue
            out.append(f"pt|{p}|{sign}{lit.atom.args[1]}")
            if p in state_words(lit.atom.args[1]):
                out.append(f"pt|{p}|{sign}match")
            if p in SWITCH_PARTICLES and powered(lit.atom.args[1]):
                out.append(f"pt|{p}|{sign}power")
    return out


@lru_cache(maxsize=1024)
def powered(state: str) -> bool:
    """Whether a state says an appliance runs: a state only a knob or button sets, not a
    door's (``IsOn``, ``TapIsOn``, ``StoveFire2``; not ``DoorIsOpen``), whatever its name."""
    return is_switch_state(state) and "open" not in state_words(state)


def _relation_indicators(ctx: RankContext, post: Iterable[Literal]) -> list[str]:
    """``rw``: per relation word of the clause, each literal of the postcondition with the
    two objects the word links named ``L`` (its left description's best object) and ``T``
    (its right one's), the robot ``R`` and any other object ``o``; a state literal without
    its state name ("the ramen *in* the microwave": ``rw|in|+In(L,T)``,
    ``rw|in|+Grasping(R,L)``)."""
    out: list[str] = []
    for word, left, right in ctx.relations:
        linked = {f"d{left}": "L", f"d{right}": "T"}
        names = defaultdict(lambda: "o", {o: linked.get(r, "o") for o, r in ctx.described.items()})
        out.extend(f"rw|{word}|{_named(lit, names.__getitem__)}" for lit in post)
    return out


#: The literal an on/in word asks for between the objects it links ("to", "near": none).
_ASKED = {"in": "In", "into": "In", "inside": "In", "on": "On", "onto": "On", "upon": "On"}


def _asked_indicators(ctx: RankContext, post: Iterable[Literal]) -> list[str]:
    """``rq``: per on/in word whose literal does not hold yet, whether the postcondition
    holds it (its right object or a part of it as the place); per described object, whether
    a literal names it, a part or its host; whether it names none of them."""
    by_role = {r: o for o, r in ctx.described.items()}
    post = tuple(post)
    out: list[str] = []
    for word, left, right in ctx.relations:
        pred, a, b = _ASKED.get(word), by_role.get(f"d{left}"), by_role.get(f"d{right}")
        if pred is None or a is None or b is None or Atom(pred, (a, b)) in ctx.atoms:
            continue
        done = any(
            lit.positive
            and lit.atom.pred == pred
            and lit.atom.args[0] == a
            and (lit.atom.args[1] == b or part_of(lit.atom.args[1], b))
            for lit in post
        )
        out.append(f"rq|{pred}|{int(done)}")
    named = {x for lit in post for x in lit.atom.args}
    hits = [
        any(x == o or part_of(x, o) or part_of(o, x) for x in named)
        for _, o in sorted(by_role.items())
    ]
    out.extend(f"rq|cover|{int(hit)}" for hit in hits)
    if hits and not any(hits):
        out.append("rq|none")  # it changes nothing the text describes
    return out


def _word_indicators(ctx: RankContext, post: Iterable[Literal], skip: frozenset[str]) -> list[str]:
    """The ``ws`` and ``wp`` indicators of a postcondition (those not in ``skip``)."""
    out: list[str] = []
    for lit in post:
        sign = "+" if lit.positive else "-"
        if lit.atom.pred != "state":
            if "wp" not in skip:
                out.extend(f"wp|{w}|{sign}{lit.atom.pred}" for w in ctx.words)
        elif "ws" not in skip:
            state = f"{sign}{lit.atom.args[1]}"
            out.extend(f"ws|{w}|{state}" for w in ctx.words)
            if state_words(lit.atom.args[1]).intersection(ctx.words):
                out.append(f"ws|match|{sign}")
    return out
