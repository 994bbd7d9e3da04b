"""Shallow parsing of instructions into a control-flow graph of clauses (Section 3.1).

No trained tagger is used: word classes come from WordNet (which parts of speech a word can
have, its base form via morphy), a closed-class word list (determiners, prepositions,
pronouns, conjunctions, particles) and rules for imperative text:

* Text is split into sentences at ``. ! ? ;`` and at a comma followed by a capitalised word
  (the corpus writes sentence ends as commas), and at a capitalised action verb in run-on
  text ("Boil water Add ramen"). Sentences are split into segments at commas, ``and``,
  ``or``, ``then`` and subordinating connectives.
* A segment opens a new frame when its first word (after fillers such as "then", "please",
  "you should") reads as a base-form verb; otherwise it continues the previous frame's
  arguments ("take the cup, the bowl and the spoon") or the previous condition.
* A frame's words after the verb become object descriptions, split at prepositions (the
  relation words) and conjunctions; determiners, numbers and adverbs are dropped; a relative
  clause ("that has water in it") is attached to the noun before it; verb particles
  ("turn *on* the stove", "turn the stove *on*") and "for N minutes" are kept aside.
* Conjunction splitting (the paper's appendix): coordinated direct objects give one frame
  each with the shared prepositional arguments ("take the cup and bowl from the table" →
  take(cup, table), take(bowl, table)).
* *if/when/once/after* open a branching node (a true and a false successor) whose scope is
  the rest of the sentence when the condition comes first, or the frame before it when it
  comes last ("turn off the stove when the water boils"); *until* opens a temporal node
  after the frame it bounds. Sentence ends join to the next sentence's first node.

:func:`parse_graph` never raises on text; at worst it yields fewer frames.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

from envlex.language.conditions import (
    branch_antecedent,
    decide,
    default_condition_holds,
    resolve_anaphors,
    subject_from_frame,
)
from envlex.language.flow import FlowGraph, FlowLike
from envlex.language.lexical import tokenize
from envlex.language.segment import (
    CondItem,
    FrameItem,
    np_start,
    sentence_items,
    sentences,
    strong_verb,
)
from envlex.language.words import (
    ADVERBS,
    CONJUNCTIONS,
    DETERMINERS,
    FILLERS,
    NUMBER_WORDS,
    NUMBERS,
    PARTICLES,
    PREPOSITIONS,
    RELATIVES,
    TIME_UNITS,
)
from envlex.world.instruction import Clause, Condition, Description, Relation

if TYPE_CHECKING:
    import networkx as nx

    from envlex.world.environment import Environment
    from envlex.world.veil import Example

# --------------------------------------------------------------------------- frames


def _duration(words: list[str]) -> tuple[list[str], float | None]:
    """Remove a "for N minutes" phrase; return the remaining words and the minutes."""
    for i, w in enumerate(words):
        if w != "for":
            continue
        for j in range(i + 1, min(i + 6, len(words))):
            unit = TIME_UNITS.get(words[j])
            if unit is None:
                continue
            amount = 1.0
            for k in range(i + 1, j):
                t = words[k]
                if re.fullmatch(r"\d+(?:\.\d+)?", t):
                    amount = float(t)
                elif t in NUMBER_WORDS:
                    amount = float(NUMBER_WORDS[t])
            return words[:i] + words[j + 1 :], amount * unit
    return words, None


def _particles(verb: str, words: list[str]) -> tuple[list[str], tuple[str, ...]]:
    """Remove verb particles: right after the verb, or after an object before a break."""
    parts: list[str] = []
    if (
        words
        and words[0] in PARTICLES
        and (
            verb in PARTICLES[words[0]]
            or len(words) == 1
            or words[1] in {",", "and"}
            or words[0] in {"on", "off"}
            and np_start(words[1] if len(words) > 1 else None)
            and verb not in {"put", "place", "set", "keep", "leave", "pour", "drizzle"}
        )
    ):
        parts.append(words[0])
        words = words[1:]
    out: list[str] = []
    for i, w in enumerate(words):
        nxt = words[i + 1] if i + 1 < len(words) else None
        if (
            w in PARTICLES
            and i > 0
            and words[i - 1] not in PREPOSITIONS
            and (nxt is None or nxt in PREPOSITIONS or nxt in {",", "and", "then"})
        ):
            parts.append(w)
            continue
        out.append(w)
    return out, tuple(parts)


@dataclass
class _NP:
    words: list[str]
    relation: str  # preposition before it, "" for a direct object
    conj: bool  # joined to the previous phrase by "and" / a comma
    relative: str = ""


def _head_word(word: str) -> str:
    return re.sub(r"['\u2019]s$", "", word)


#: Pronouns that name a person receiving the object when a noun phrase follows them.
RECIPIENTS = frozenset({"me", "us", "him", "her", "them"})


#: The speakers, after "for" or "to": the person asking, whom no object of a home stands for.
SPEAKERS = frozenset({"me", "us"})


def _object_follows(word: str) -> bool:
    # "them all", "them both": the pronoun is the object, the quantifier floats after it
    return np_start(word) and word not in {"all", "both", "each", "it", "them"}


def _phrases(words: Sequence[str]) -> list[_NP]:
    """Split argument words into noun phrases at prepositions and conjunctions."""
    nps: list[_NP] = [_NP([], "", False)]
    i = 0
    n = len(words)
    while i < n:
        w = words[i]
        cur = nps[-1]
        if w in RELATIVES and cur.words:
            nps[-1].relative = " ".join(x for x in words[i + 1 :] if x[:1].isalnum())
            break
        if w == "so" and i + 1 < n and words[i + 1] == "that":
            break
        if w == "to" and i + 1 < n and strong_verb(words[i + 1]) and cur.words:
            break  # purpose clause: "toggle the tap to fill the pot"
        if w in {"for", "to"} and i + 1 < n and words[i + 1] in SPEAKERS:
            i += 2  # "turn on the tv for me", "bring the cup to us": no object in the home
            continue
        if w in PREPOSITIONS or w == "to":
            rel = w
            if w == "next" and i + 1 < n and words[i + 1] == "to":
                i += 1
            elif (
                w in {"in", "on"} and i + 2 < n and words[i + 1] == "front" and words[i + 2] == "of"
            ):
                rel, i = "front", i + 2
            nps.append(_NP([], rel, False))
        elif w in CONJUNCTIONS or w in {",", "then"}:
            if cur.words:
                nps.append(_NP([], cur.relation, True))
        elif i == 0 and w in RECIPIENTS and i + 1 < n and _object_follows(words[i + 1]):
            pass  # the recipient of "bring me the remote", "give them a coke": no object here
        elif (
            w in DETERMINERS
            or w in NUMBERS
            or w in ADVERBS
            or w in FILLERS
            or not w[:1].isalpha()
            or w in {"not", "is", "are", "be"}
        ):
            if w == "one" and not (i + 1 < n and words[i + 1] == "of") and not cur.words:
                cur.words.append(w)
        else:
            cur.words.append(_head_word(w))
        i += 1
    return [p for p in nps if p.words]


def _relations(nps: Sequence[_NP]) -> tuple[Relation, ...]:
    """Corpus-style relations: each phrase's preposition links it to every earlier phrase."""
    rels = []
    for j, p in enumerate(nps):
        word = "and" if p.conj and not p.relation else p.relation
        if p.conj and p.relation and j > 0 and nps[j - 1].relation == p.relation:
            word = "and"
        if not word:
            continue
        for i in range(j):
            rels.append(Relation(i, j, word))
    return tuple(rels)


def _description(p: _NP) -> Description:
    ws = p.words
    return Description(" ".join(ws), ws[-1].lower(), tuple(ws[:-1]), p.relative)


def _frame_clauses(fr: FrameItem, split: bool) -> list[Clause]:
    """The clauses of one frame: one per coordinated direct object when ``split``."""
    words, minutes = _duration(fr.args)
    words, parts = _particles(fr.verb, words)
    nps = _phrases(words)
    sentence = " ".join(fr.text)
    direct = [p for p in nps if not p.relation]
    rest = [p for p in nps if p.relation]
    groups: list[list[_NP]]
    if (
        split
        and len(direct) > 1
        and all(p.conj for p in direct[1:])
        and nps[: len(direct)] == direct
    ):
        groups = [[d, *rest] for d in direct]
        for g in groups:
            g[0] = _NP(g[0].words, "", False, g[0].relative)
    else:
        groups = [nps]
    return [
        Clause(
            fr.verb,
            tuple(_description(p) for p in g),
            _relations(g),
            sentence,
            None,
            parts,
            minutes,
            negated=fr.negated,
        )
        for g in groups
    ]


# --------------------------------------------------------------------------- graph


def _build(
    graph: FlowGraph, items_by_sentence: list[list[FrameItem | CondItem]], split: bool
) -> None:
    node = 0
    pending: list[tuple[int, str]] = []  # (node, label) waiting for the next node

    def add(kind: str, sentence: int, **attrs: object) -> int:
        nonlocal node, pending
        graph.add_node(node, kind=kind, sentence=sentence, **attrs)
        for src, label in pending:
            if not graph.has_edge(src, node):  # an empty branch: keep its "true" edge
                graph.add_edge(src, node, label=label)
        pending = []
        if "entry" not in graph.graph:
            graph.graph["entry"] = node
        node += 1
        return node - 1

    for s, items in enumerate(items_by_sentence):
        open_branches: list[int] = []  # preposed condition nodes governing the sentence
        prev_frame: int | None = None
        k = 0
        while k < len(items):
            it = items[k]
            if isinstance(it, CondItem):
                cond = it.condition
                if cond.temporal:
                    if prev_frame is not None:
                        u = add("until", s, condition=cond)
                        graph.add_edge(u, prev_frame, label="repeat")
                        pending = [(u, "next")]
                elif it.preposed:
                    c = add("if", s, condition=cond)
                    pending = [(c, "true")]
                    open_branches.append(c)
                elif prev_frame is not None:
                    # Postposed: the condition governs the frame just before it. Re-route the
                    # edges into that frame through a new condition node.
                    c = node
                    node += 1
                    graph.add_node(c, kind="if", sentence=s, condition=cond, postposed=True)
                    for src, _, data in list(graph.in_edges(prev_frame, data=True)):
                        if data.get("label") == "repeat":
                            continue
                        graph.remove_edge(src, prev_frame)
                        graph.add_edge(src, c, **data)
                    if graph.graph.get("entry") == prev_frame:
                        graph.graph["entry"] = c
                    graph.add_edge(c, prev_frame, label="true")
                    pending = [*pending, (c, "false")]
                k += 1
                continue
            for cl in _frame_clauses(it, split):
                prev_frame = add("frame", s, clause=cl)
                pending = [(prev_frame, "next")]
            k += 1
        pending = [*pending, *((c, "false") for c in open_branches)]
    graph.graph["exits"] = pending


#: Whether coordinated direct objects become one frame each (the paper's appendix). Off: the
#: corpus parse the lexicon learns from keeps them in one clause, and splitting lowers
#: agreement with it (docs/language.md); `parse-eval --conjunction-split` turns it on.
SPLIT_CONJUNCTIONS = False


def parse_graph(text: str, *, split_conjunctions: bool | None = None) -> nx.DiGraph:
    """The control-flow graph of ``text`` as a ``networkx.DiGraph``; never raises on any text.

    Nodes carry ``kind`` (``frame``, ``if``, ``until``), ``sentence`` (index) and either
    ``clause`` (a :class:`Clause`) or ``condition`` (a :class:`Condition`). Edges carry
    ``label``: ``next`` (frame order), ``true``/``false`` (the two successors of an ``if``
    node), ``repeat`` (an ``until`` node back to its frame). ``graph.graph["entry"]`` is the
    first node (absent for a text without frames or conditions).
    """
    return _flow(text, split_conjunctions).to_networkx()


def _flow(text: str, split_conjunctions: bool | None) -> FlowGraph:
    # what parse_graph returns, as plain data: parse() walks it without importing networkx
    graph = FlowGraph(text=text if isinstance(text, str) else "")
    try:
        tokens = tokenize(text) if isinstance(text, str) else []
        split = SPLIT_CONJUNCTIONS if split_conjunctions is None else split_conjunctions
        _build(graph, [sentence_items(s) for s in sentences(tokens)], split)
    except RecursionError:  # pragma: no cover - defensive: the parser is iterative
        pass
    for _, _, data in graph.edges():
        data.setdefault("label", "next")
    return graph


ConditionTest = Callable[[Condition, "Environment"], "bool | None"]


def reduce_graph(
    graph: FlowLike,
    env: Environment | None = None,
    condition_holds: ConditionTest | None = None,
    *,
    defer: bool = False,
) -> list[Clause]:
    """The clause sequence c1..ck: walk the graph from its entry, deciding each branch.

    A branch condition is evaluated with ``condition_holds(condition, env)`` (by default
    :func:`default_condition_holds`) when an environment is given; when there is none, or
    the test answers ``None``, the branch is taken (the condition is assumed true). The first
    clause of a taken branch and each clause bounded by *until* carry the condition.

    ``defer``: no branch is decided here. Every branch is taken, and each clause in one
    carries the conditions of the branches it lies in (``Clause.guards``; the first clause of
    a branch opens it, ``Clause.opens``), to be decided on the environment the branch is
    reached in, after the clauses before it have acted (a condition the text's own first
    clauses make true, "turn on the TV; if it is on, ...", cannot be decided on the start
    environment).

    An anaphor that a branch's clauses use before naming anything else refers to the subject
    of a condition that opens the branch: "if the cup is dirty, wash it" washes the cup. (In
    "put it in the pot when the water boils" the anaphor points back, not to the water.)
    """
    test = condition_holds or default_condition_holds
    out: list[Clause] = []
    cur = graph.graph.get("entry")
    governing: Condition | None = None
    antecedent: Description | None = None  # the subject an anaphor of the branch refers to
    scopes: list[tuple[Condition, object]] = []  # deferred conditions and where each ends
    fresh = 0  # scopes entered since the last clause: the next clause opens them
    seen: set[int] = set()
    while cur is not None and cur not in seen:
        seen.add(cur)
        while scopes and scopes[-1][1] == cur:  # the branch rejoins here
            scopes.pop()
            fresh = min(fresh, len(scopes))
        data = graph.nodes[cur]
        succ = {d.get("label", "next"): v for _, v, d in graph.out_edges(cur, data=True)}
        kind = data.get("kind")
        if kind == "frame":
            clause = data["clause"]
            if antecedent is not None:
                clause, antecedent = resolve_anaphors(clause, antecedent)
            if governing is not None:
                clause = replace(clause, condition=governing)
                governing = None
            if scopes:
                clause = replace(clause, guards=tuple(c for c, _ in scopes), opens=fresh)
            fresh = 0
            out.append(clause)
            cur = succ.get("next")
        elif kind == "until":
            if out:
                out[-1] = replace(out[-1], condition=data["condition"])
            cur = succ.get("next")
        elif kind == "if":
            after = bool(data.get("postposed"))  # the condition follows the frame it governs
            cond = data["condition"]
            governed = graph.nodes[succ["true"]] if succ.get("true") is not None else {}
            if after and governed.get("kind") == "frame":
                cond = subject_from_frame(cond, governed["clause"])
            holds: bool | None = None
            if defer:
                scopes.append((cond, succ.get("false")))
                fresh += 1
            elif env is not None:
                holds = decide(cond, env, test)
            if holds is None or holds:
                governing = cond
                antecedent = None if after else branch_antecedent(cond)
                cur = succ.get("true", succ.get("false"))
            else:
                cur = succ.get("false")
        else:
            cur = succ.get("next")
    return out


def parse(
    text: str,
    env: Environment | None = None,
    *,
    split_conjunctions: bool | None = None,
    defer: bool = False,
) -> list[Clause]:
    """Parse ``text`` and reduce its graph on ``env``: the clauses c1..ck (``defer``: the
    branch conditions left to the clauses' :attr:`~Clause.guards`, see :func:`reduce_graph`)."""
    return reduce_graph(_flow(text, split_conjunctions), env, defer=defer)


def clauses_for(
    example: Example, parser: str = "corpus", *, split_conjunctions: bool | None = None
) -> tuple[Clause, ...]:
    """The clauses of a VEIL-500 example from the ``corpus`` parse or ``envlex``'s parser.

    The envlex parse leaves each branch condition to be decided where its branch is reached
    (``Clause.guards``, :func:`reduce_graph` with ``defer``), as ``envlex run`` does.
    """
    from envlex.errors import InputError

    if parser == "corpus":
        return tuple(c.clause for c in example.clauses)
    if parser == "envlex":
        return tuple(
            parse(
                example.text,
                example.demo.initial,
                split_conjunctions=split_conjunctions,
                defer=True,
            )
        )
    raise InputError(f"unknown parser {parser!r} (choose corpus or envlex)")


PARSERS: tuple[str, ...] = ("corpus", "envlex")


def read_unlabelled_texts(path: str | Path) -> list[str]:
    """The texts of ``reference/unlabelled_texts.xml`` (segment marks ``|`` kept).

    Each ``<point>`` holds a ``<sentence>`` whose text runs up to a ``<br/>``, followed by
    the pre-edit "Old text" in a ``<span>``, which is not returned. Raises
    :class:`~envlex.errors.FormatError` on an unreadable or malformed file.
    """
    import xml.etree.ElementTree as ET

    from envlex.errors import FormatError

    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except OSError as exc:
        raise FormatError(path, None, f"cannot read: {exc.strerror}") from None
    except ET.ParseError as exc:
        raise FormatError(path, exc.position[0], f"not well-formed XML: {exc}") from None
    out = []
    for point in root.iter("point"):
        sentence = point.find("sentence")
        if sentence is None:
            continue
        out.append(" ".join((sentence.text or "").split()))
    return out
