"""Conditions of conditional nodes: *if/when/once/after* (branching) and *until* (temporal).

A condition is read as a postcondition with at most one existential variable ``?x``: the
subject description restricts ``?x`` ("the water in the pot is boiling" → ∃?x:water.
boiling(?x)); a second argument, if any, is a description named by its words ("the pot is in
the sink" → ∃?x:pot. in(?x, sink)). Mapping the predicate words to the simulator's state names
is left to whoever evaluates the condition; :func:`default_condition_holds` is a small
word-matching evaluator that answers ``None`` (unknown) when it cannot tell.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import replace

from envlex.language.lexical import lemma
from envlex.world.environment import Environment, category_of
from envlex.world.instruction import PRONOUNS, Clause, Condition, Description
from envlex.world.switches import POWER_KINDS, switches_of

_AUX = frozenset(
    {
        "is",
        "are",
        "was",
        "were",
        "be",
        "been",
        "being",
        "am",
        "becomes",
        "become",
        "gets",
        "get",
        "has",
        "have",
        "had",
        "starts",
        "start",
        "begins",
        "looks",
        "seems",
        "feels",
    }
)
_DETS = frozenset(
    {
        "the",
        "a",
        "an",
        "some",
        "any",
        "all",
        "every",
        "each",
        "this",
        "that",
        "these",
        "those",
        "its",
        "their",
        "your",
        "my",
        "our",
        "his",
        "her",
        "no",
        "enough",
    }
)
_PEOPLE = frozenset({"you", "i", "we", "they", "he", "she", "someone", "people", "guests"})
_PREPS = frozenset(
    {
        "in",
        "into",
        "on",
        "onto",
        "inside",
        "near",
        "at",
        "under",
        "over",
        "above",
        "below",
        "beside",
        "behind",
        "with",
        "of",
        "to",
        "from",
        "by",
        "next",
        "within",
        "around",
    }
)


def _description(words: Sequence[str]) -> Description | None:
    # "the water in the pot": the description is the phrase before the preposition.
    cut = next((i for i, w in enumerate(words) if w in _PREPS and i > 0), len(words))
    ws = [w for w in words[:cut] if w not in _DETS and re.match(r"[^\W\d_]", w)]
    if not ws:
        return None
    return Description(" ".join(ws), ws[-1], tuple(ws[:-1]))


def parse_condition(kind: str, words: Sequence[str]) -> Condition:
    """Read the words after a connective (lower-cased tokens) into a :class:`Condition`.

    Patterns, tried in order: ``there is/are X [prep Y]``; ``SUBJ aux [not] PRED [prep Y]``;
    ``SUBJ VERB [Y]`` ("it reaches the top"); a bare predicate ("boiling", "full").
    Never raises: an unrecognised condition keeps its text and an empty predicate.
    """
    from envlex.language.lexical import lemma

    ws = [w for w in words if re.match(r"[^\W_]", w)]
    text = " ".join(ws)
    negated = any(w in {"not", "no", "n't", "never", "isn't", "aren't"} for w in ws)
    ws = [
        w
        for w in ws
        if w
        not in {
            "not",
            "never",
            "isn't",
            "aren't",
            "really",
            "fully",
            "completely",
            "almost",
            "already",
            "still",
        }
    ]
    if not ws:
        return Condition(kind, text)
    if ws[0] == "there" and len(ws) > 1 and ws[1] in _AUX:
        rest = ws[2:]
        cut = next((i for i, w in enumerate(rest) if w in _PREPS), len(rest))
        subj = _description(rest[:cut])
        obj = _description(rest[cut + 1 :]) if cut < len(rest) else None
        rel = rest[cut] if cut < len(rest) else ""
        return Condition(kind, text, subj, "exist", obj, rel, negated)
    aux = next((i for i, w in enumerate(ws) if w in _AUX), None)
    if aux is not None and aux > 0:
        subj = _description(ws[:aux])
        rest = ws[aux + 1 :]
        while rest and rest[0] in _AUX:
            rest = rest[1:]
        if rest and rest[0] in _PREPS:
            return Condition(kind, text, subj, rest[0], _description(rest[1:]), rest[0], negated)
        cut = next((i for i, w in enumerate(rest) if w in _PREPS), len(rest))
        pred_words = [w for w in rest[:cut] if w not in _DETS]
        pred = lemma(pred_words[-1], "v") if pred_words else ""
        obj = _description(rest[cut + 1 :]) if cut < len(rest) else None
        rel = rest[cut] if cut < len(rest) and obj is not None else ""
        if pred in {"turn", "switch"} and obj is None and rest[cut : cut + 1] == ["on"]:
            pred = "on"  # "the tv is turned on" (off is no preposition: "turned off" is "off")
        return Condition(kind, text, subj, pred, obj, rel, negated)
    # SUBJ VERB [OBJ]: the verb is the first word after a noun phrase that morphy reads as
    # an inflected verb ("boils", "reaches") or that follows a pronoun subject.
    for i in range(1, len(ws)):
        w = ws[i]
        base = lemma(w, "v")
        if base != w or ws[i - 1] in PRONOUNS or ws[i - 1] in {"you", "i", "we", "they"}:
            subj = _description(ws[:i])
            if subj is not None and subj.head in _PEOPLE:
                subj = None  # "if you find any": no object variable for the addressee
            obj = _description([x for x in ws[i + 1 :] if x not in _PREPS])
            return Condition(kind, text, subj, base, obj, "", negated)
    # A bare predicate or gerund clause: "boiling", "cleaning the plates".
    pred = lemma(ws[0], "v")
    return Condition(kind, text, None, pred, _description(ws[1:]), "", negated)


#: Predicate words → substrings of state names they can mean, for the default evaluator.
_STATE_WORDS: dict[str, tuple[str, ...]] = {
    "on": ("ison",),
    "off": ("ison",),
    "open": ("isopen",),
    "close": ("isopen",),
    "closed": ("isopen",),
    "full": ("water", "coffee"),
    "fill": ("water", "coffee"),
    "empty": ("water", "coffee"),
}
_NEGATIVE = frozenset({"off", "close", "closed", "shut", "empty"})


def default_condition_holds(condition: Condition, env: Environment) -> bool | None:
    """A word-matching evaluator: ``True``/``False`` when the environment decides, else ``None``.

    Objects are candidates for ``?x`` when their category contains the subject's head word
    (any object for an anaphor); a predicate word is matched against their state names.
    """
    subj = condition.subject
    if subj is None or not condition.predicate:
        return None
    head = subj.head.lower()
    cands = [
        o.name
        for o in env.objects
        if subj.anaphor or head.rstrip("s") and head.rstrip("s") in category_of(o.name).lower()
    ]
    if not cands:
        return None
    if subj.modifiers:  # "the fridge door": the doors of the fridge, if any
        named = [c for c in cands if any(m.lower() in c.lower() for m in subj.modifiers)]
        cands = named or cands
    if condition.predicate == "exist" and not condition.relation:
        return not condition.negated
    switched = _switched(condition.predicate, cands, env) if condition.obj is None else None
    if switched is not None:
        return switched != condition.negated
    keys = _STATE_WORDS.get(condition.predicate)
    if keys is None:
        word = condition.predicate.lower()
        keys = (word,) if len(word) > 2 else ()
        # A predicate no state name of this environment can mean is unknown, not false.
        every = {s.lower() for a in env.atoms if a.pred == "state" for s in a.args[1:]}
        if not keys or not any(k in s for k in keys for s in every):
            return None
    found = any(any(k in s.lower() for k in keys for s in env.states(name)) for name in cands)
    if condition.predicate in _NEGATIVE:
        found = not found
    return found != condition.negated


#: Predicate words a switch or door decides, and the kinds of control that do; a word of
#: :data:`_NEGATIVE` means the state is unset ("the stove is off": no burner of it is lit).
_POWER, _DOORS = POWER_KINDS, frozenset({"door"})
_SWITCH_WORDS: dict[str, frozenset[str]] = {
    "on": _POWER,
    "off": _POWER,
    "open": _DOORS,
    "close": _DOORS,
    "closed": _DOORS,
    "shut": _DOORS,
}


def _switched(predicate: str, cands: Sequence[str], env: Environment) -> bool | None:
    """Whether ``predicate`` holds of ``cands`` by the states their controls set (any of them
    on or open), ``None`` when the word is no switch word or no candidate has such a control
    (the wiring, not a state name, says what "on" means: a stove is on when a burner is lit)."""
    kinds = _SWITCH_WORDS.get(predicate)
    if kinds is None:
        return None
    wiring = switches_of(env)
    controls = [sw for c in cands for sw in wiring.get(c, ()) if sw.kind in kinds]
    if not controls:
        return None
    return any(sw.state in env.states(sw.device) for sw in controls) != (predicate in _NEGATIVE)


def decide(
    condition: Condition,
    env: Environment,
    test: Callable[[Condition, Environment], bool | None] = default_condition_holds,
) -> bool | None:
    """Whether the branch of ``condition`` is taken in ``env``: ``test(condition, env)``, or
    its opposite for an *unless* ("unless the tv is on, turn it on"), with a failure of the
    evaluator read as ``None`` (unknown)."""
    try:
        holds = test(condition, env)
    except Exception:  # noqa: BLE001 - an evaluator failure means "unknown"
        return None
    if holds is None or condition.kind != "unless":
        return holds
    return not holds


def skip_reason(
    clause: Clause, env: Environment, decided: tuple[bool, ...] = ()
) -> tuple[str, tuple[bool, ...]]:
    """Why ``clause`` is not carried out in ``env`` (``""`` when it is), and the decisions of
    the branches it lies in, outermost first.

    A guard (:attr:`Clause.guards`) is decided where its branch opens
    (:attr:`Clause.opens`): on ``env``, once; the branch's later clauses keep ``decided``, the
    decisions so far (the previous clause's). An undecidable guard counts as holding, as when
    parsing. A clause the text says not to do (:attr:`Clause.negated`) is skipped too."""
    keep = len(clause.guards) - clause.opens
    now = list(decided[:keep])
    now += [decide(cond, env) is not False for cond in clause.guards[len(now) :]]
    out = tuple(now)
    for cond, holds in zip(clause.guards, out, strict=True):
        if not holds and cond.kind == "unless":
            return f'"{cond.text}" holds already when it is reached', out
        if not holds:
            return f'the condition "{cond.text}" does not hold when it is reached', out
    if clause.negated:
        return f'the text says not to ("{clause.sentence.strip()}")', out
    return "", out


def branch_antecedent(cond: Condition) -> Description | None:
    """What an anaphor of the branch ``cond`` opens refers to: the condition's subject, unless
    it is an anaphor itself or an action ("after cleaning the plates", a gerund)."""
    subject = cond.subject
    if subject is None or subject.anaphor:
        return None
    head = subject.head.lower()
    if head.endswith("ing") and lemma(head, "v") != head:
        return None
    return subject


def subject_from_frame(cond: Condition, clause: Clause) -> Condition:
    """``cond``, a condition after the frame ``clause`` it governs, with an anaphor subject
    read as the first object that frame names: "turn off the TV if it is on" asks whether
    the TV is on."""
    subject = cond.subject
    if subject is None or not subject.anaphor:
        return cond
    named = [d for d in clause.descriptions if not d.anaphor]
    return replace(cond, subject=named[0]) if named else cond


def resolve_anaphors(clause: Clause, antecedent: Description) -> tuple[Clause, Description | None]:
    """``clause`` with its anaphors before any other description replaced by
    ``antecedent``, and the antecedent if it is still open (``None`` once the clause names
    another object, which a later anaphor more likely means)."""
    descs = list(clause.descriptions)
    for k, d in enumerate(descs):
        if not d.anaphor:
            return replace(clause, descriptions=tuple(descs)), None
        descs[k] = antecedent
    return replace(clause, descriptions=tuple(descs)), antecedent


#: What a "make sure X is P" asks the robot to do, by the predicate P: a verb and a particle.
#: A spatial predicate with an object ("make sure the cup is in the sink") is a "put".
ACHIEVING_VERBS: dict[str, tuple[str, str]] = {
    "on": ("turn", "on"),
    "off": ("turn", "off"),
    "open": ("open", ""),
    "close": ("close", ""),
    "closed": ("close", ""),
    "shut": ("close", ""),
    "full": ("fill", ""),
    "fill": ("fill", ""),
    "empty": ("empty", ""),
    "clean": ("wash", ""),
    "wash": ("wash", ""),
    "hot": ("heat", ""),
    "warm": ("heat", ""),
    "heat": ("heat", ""),
    "boil": ("boil", ""),
}
_PLACING = frozenset({"in", "into", "inside", "on", "onto"})
#: The predicate a negated one means: "make sure the stove is not on" turns it off.
_OPPOSITES = {"on": "off", "off": "on", "open": "close", "closed": "open", "empty": "fill"}


def achieving_frame(
    verb: str, args: Sequence[str]
) -> tuple[str, list[str], Condition | None] | None:
    """A frame that asks for a state rather than an action, read as the action that brings
    the state about and the state it brings: "make sure the tv is off" → ``turn`` with the
    words "the tv off", and the condition "the tv is off" (of kind ``unless``: the frame is
    carried out unless it already holds). Also "ensure (that) ...". ``None`` for any other
    frame, or a state no verb of :data:`ACHIEVING_VERBS` brings about. "Make sure you take
    the mug" (or "to take") is the frame "take the mug", with no condition."""
    words = list(args)
    if verb == "make" and words[:1] == ["sure"]:
        words = words[1:]
    elif verb != "ensure":
        return None
    if words[:1] == ["that"]:
        words = words[1:]
    if words[:1] in (["you"], ["to"]) and len(words) > 1:
        return lemma(words[1], "v"), words[2:], None
    cond = parse_condition("unless", words)
    subj = cond.subject
    predicate = _OPPOSITES.get(cond.predicate, "") if cond.negated else cond.predicate
    if subj is None or not predicate:
        return None
    subject = [subj.head] if subj.anaphor else ["the", *subj.modifiers, subj.head]
    if cond.relation in _PLACING and cond.obj is not None:
        place = [cond.relation, "the", *cond.obj.modifiers, cond.obj.head]
        return "put", [*subject, *place], cond
    found = ACHIEVING_VERBS.get(predicate)
    if found is None or cond.obj is not None:
        return None
    act, particle = found
    return act, [*subject, *([particle] if particle else [])], cond


#: Frames that set a switch or a door, by verb: the state each asks for ("" for turn and
#: switch: their particle says it).
_SETTING_VERBS = {
    "turn": "",
    "switch": "",
    "power": "",
    "open": "open",
    "close": "closed",
    "shut": "closed",
}
#: Words that make a frame's object more than one plain description.
_NOT_PLAIN = _PREPS | {"and", "or", "but", "then", "all", "everything", "both", "each"}


def implied_condition(verb: str, args: Sequence[str]) -> Condition | None:
    """What a frame that sets a switch or door leaves alone, as an *unless* condition: "turn
    off the tv" is carried out unless the tv is off when it is reached, "open the fridge"
    unless the fridge is open (an order to bring about what holds already asks for nothing).
    ``None`` unless the frame's words are one plain description of an object, and for
    *turn*/*switch*/*power* one particle on or off."""
    state = _SETTING_VERBS.get(verb)
    if state is None:
        return None
    words = list(args)
    if not state:
        parts = [w for w in words if w in {"on", "off"}]
        if len(parts) != 1 or words.index(parts[0]) not in (0, len(words) - 1):
            return None
        state = parts[0]
        words.remove(state)
    if not words or len(words) > 4 or any(not w.isalpha() or w in _NOT_PLAIN for w in words):
        return None
    subj = _description(words)
    if subj is None or subj.head in PRONOUNS or subj.head in _PEOPLE:
        return None
    return parse_condition("unless", [*words, "is", state])
