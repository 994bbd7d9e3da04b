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
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

import networkx as nx

from envlex.language.clause import PRONOUNS, Clause, Description, Relation
from envlex.language.conditions import (
    BRANCHING,
    TEMPORAL,
    Condition,
    default_condition_holds,
    parse_condition,
)
from envlex.language.lexical import lemma, tokenize, wordnet

if TYPE_CHECKING:
    from envlex.world.environment import Environment
    from envlex.world.veil import Example

# --------------------------------------------------------------------------- word classes

DETERMINERS = frozenset(
    """a an the this that these those some any all every each both another other others my
    your his her its our their no few several much many more most half whole entire rest
    remaining either neither such same""".split()
)
NUMBERS = frozenset(
    """one two three four five six seven eight nine ten eleven twelve twenty thirty hundred
    first second third fourth couple dozen""".split()
)
PREPOSITIONS = frozenset(
    """on in into onto inside from to with of at near by under over above below beside
    besides next behind between through across along around toward towards off within upon
    against beneath underneath outside atop alongside among amongst via like onto beneath
    without thru for""".split()
)
#: Particles after a verb: the verbs with which each one is a particle even before a noun.
PARTICLES: dict[str, frozenset[str]] = {
    "on": frozenset({"turn", "switch", "toggle", "flip", "power"}),
    "off": frozenset({"turn", "switch", "shut", "toggle", "flip", "power", "wipe", "take"}),
    "up": frozenset(
        {
            "pick",
            "fill",
            "turn",
            "heat",
            "warm",
            "set",
            "clean",
            "hook",
            "plug",
            "light",
            "boot",
            "pull",
            "gather",
            "stack",
            "tidy",
            "fire",
            "open",
            "power",
            "scoop",
            "line",
            "wrap",
            "fold",
            "hang",
            "straighten",
            "mix",
        }
    ),
    "down": frozenset({"put", "set", "turn", "shut", "sit", "lay", "place", "wipe"}),
    "out": frozenset(
        {
            "take",
            "throw",
            "pour",
            "get",
            "pick",
            "empty",
            "find",
            "clean",
            "wipe",
            "put",
            "lay",
            "squeeze",
            "scoop",
            "pull",
            "rinse",
        }
    ),
    "away": frozenset({"put", "throw", "clear", "take", "move", "pack"}),
    "back": frozenset({"put", "bring", "place", "set", "turn", "move", "give"}),
    "over": frozenset({"turn", "hand", "flip"}),
    "in": frozenset({"plug", "pour", "put", "add", "fill"}),
}
CONJUNCTIONS = frozenset({"and", "or", "but", "&", "plus", "nor"})
#: Words skipped before a frame's verb ("Then, please put ..."), and adverbs inside frames.
FILLERS = frozenset(
    """then also finally next now please first firstly secondly thirdly lastly last
    afterwards afterward just again so simply carefully quickly slowly gently kindly
    immediately subsequently later meanwhile additionally okay ok oh well step robot
    eventually thereafter""".split()
)
ADVERBS = frozenset(
    """neatly there here together again too also carefully gently slowly quickly properly
    directly only already just please completely fully nicely evenly securely tightly
    immediately really very then now back around some away thoroughly firmly as""".split()
)
SUBJECTS = frozenset({"you", "we", "i", "robot", "u"})
MODALS = frozenset(
    """should must will can could would need needs have has want wants try may might shall
    going gotta ought""".split()
)
RELATIVES = frozenset({"that", "which", "who", "where", "whose", "whom"})
SENTENCE_END = frozenset({".", "!", "?", ";"})
BREAKS = frozenset({",", ":", "(", ")", "[", "]", "|", '"', "-", "/", "…", "–", "—", "*"})
TIME_UNITS: dict[str, float] = {
    "second": 1 / 60,
    "seconds": 1 / 60,
    "sec": 1 / 60,
    "secs": 1 / 60,
    "minute": 1.0,
    "minutes": 1.0,
    "min": 1.0,
    "mins": 1.0,
    "minuets": 1.0,
    "hour": 60.0,
    "hours": 60.0,
    "hr": 60.0,
    "hrs": 60.0,
}
_NUMBER_WORDS = {
    "a": 1,
    "an": 1,
    "one": 1,
    "two": 2,
    "three": 3,
    "four": 4,
    "five": 5,
    "six": 6,
    "seven": 7,
    "eight": 8,
    "nine": 9,
    "ten": 10,
    "fifteen": 15,
    "twenty": 20,
    "thirty": 30,
    "few": 3,
    "couple": 2,
    "several": 5,
}

#: Household action verbs (base forms) read as verbs wherever a segment starts, even after
#: "and": most household nouns are also WordNet verbs ("bowl", "pot"), so WordNet alone
#: cannot tell "take the cup and bowl" from "take the cup and place it".
ACTION_VERBS = frozenset(
    """put take place turn pour fill get pick bring open grasp grab make add move throw
    arrange cook prepare remove find serve wait boil empty set scoop close go connect play
    drizzle use dump clean collect plug gather change replace give squeeze heat toggle look
    eject distribute clear stack wash insert drop let press switch keep hold carry leave
    start stir mix rinse dry sprinkle spread hand fetch shut push pull lift grasp release
    return walk rotate organize rearrange tidy discard dispose store transfer load unload
    unplug hook scrub wipe sweep vacuum check ensure select watch bake fry toast warm chill
    cool freeze melt slice cut peel chop crack squirt pump sit lay lower raise
    hang fold tap attach detach apply activate deactivate begin stop finish continue face
    position align slide shake spray bring lock unlock flip reach navigate approach head
    inspect locate retrieve obtain acquire deliver offer""".split()
)  # Not "microwave", "drink", "eat": "put it in the microwave", "grab food and drink".


@lru_cache(maxsize=65536)
def _pos(word: str) -> frozenset[str]:
    """The WordNet parts of speech ``word`` can have (``n``, ``v``, ``a``, ``r``)."""
    if not re.fullmatch(r"[a-z][a-z'-]*", word):
        return frozenset()
    wn = wordnet()
    return frozenset(p for p in "nvar" if wn.synsets(word, p))


def _closed(word: str) -> bool:
    return (
        word in DETERMINERS
        or word in PREPOSITIONS
        or word in CONJUNCTIONS
        or word in PRONOUNS
        or word in FILLERS
        or word in SUBJECTS
        or word in MODALS
        or word in RELATIVES
        or word in BRANCHING
        or word in TEMPORAL
        or word in {"to", "is", "are", "be", "not"}
    )


def _strong_verb(word: str) -> bool:
    return word in ACTION_VERBS


def _weak_verb(word: str) -> bool:
    """A base-form WordNet verb (imperatives are never ``-s``/``-ed`` forms)."""
    return not _closed(word) and "v" in _pos(word) and lemma(word, "v") == word


def _unknown(word: str) -> bool:
    """A word WordNet does not know: often a misspelt verb at the start of a sentence."""
    return len(word) > 2 and word.isalpha() and not _closed(word) and not _pos(word)


def _np_start(word: str | None) -> bool:
    return word is not None and (word in DETERMINERS or word in PRONOUNS or word in NUMBERS)


# --------------------------------------------------------------------------- segmentation


@dataclass
class _Segment:
    """A run of words between connectives; ``conn`` is the connective that opened it."""

    conn: str
    words: list[str] = field(default_factory=list)
    surface: list[str] = field(default_factory=list)


@dataclass
class _Frame:
    verb: str
    surface_verb: str
    args: list[str]
    text: list[str]


@dataclass
class _Cond:
    condition: Condition
    preposed: bool  # True: governs the following frames of the sentence


def _is_capitalised_verb(surface: str) -> bool:
    return (
        len(surface) > 1
        and surface[0].isupper()
        and surface[1:].islower()
        and surface.lower() in ACTION_VERBS
    )


def _sentences(tokens: Sequence[str]) -> list[list[str]]:
    """Split tokens into sentences (surface forms kept)."""
    out: list[list[str]] = [[]]
    prev = ""
    for i, tok in enumerate(tokens):
        low = tok.lower()
        nxt = tokens[i + 1] if i + 1 < len(tokens) else ""
        if low in SENTENCE_END:
            out.append([])
        elif (
            tok == "," and nxt[:1].isupper() and nxt[1:2].islower() and nxt.lower() not in PRONOUNS
        ):
            out.append([])
        elif (
            _is_capitalised_verb(tok)
            and out[-1]
            and prev not in BREAKS
            and prev.lower() not in DETERMINERS | PREPOSITIONS | CONJUNCTIONS | {"to", "then"}
        ):
            out.append([tok])  # run-on text: "Boil water Add ramen"
        else:
            out[-1].append(tok)
        prev = tok
    return [s for s in out if any(t[:1].isalnum() for t in s)]


def _segments(sentence: Sequence[str]) -> list[_Segment]:
    """Split a sentence at commas, conjunctions, ``then`` and subordinating connectives."""
    segs = [_Segment("")]
    n = len(sentence)
    i = 0
    while i < n:
        tok = sentence[i]
        low = tok.lower()
        nxt = sentence[i + 1].lower() if i + 1 < n else ""
        if low in BREAKS:
            segs.append(_Segment(","))
        elif low in CONJUNCTIONS:
            conn = "and"
            if nxt == "then":
                i += 1
            segs.append(_Segment(conn))
        elif low == "then" or low == "to" and _strong_verb(nxt) and segs[-1].words:
            segs.append(_Segment("then"))  # "toggle the tap to fill the pot": a new frame
        elif low == "by" and nxt.endswith("ing") and lemma(nxt, "v") in ACTION_VERBS:
            segs.append(_Segment("by"))  # "prepare the drink by pouring it": a frame
        elif low == "using" and segs[-1].words:
            segs.append(_Segment("by", [low], [tok]))  # "prepare coffee using hot water"
        elif _run_on_verb(segs[-1].words, low, nxt):
            segs.append(_Segment("then", [low], [tok]))
        elif low in TEMPORAL:
            segs.append(_Segment("until"))
        elif low == "as" and nxt == "soon" and i + 2 < n and sentence[i + 2].lower() == "as":
            segs.append(_Segment("when"))
            i += 2
        elif (
            low in BRANCHING
            and low != "soon"
            and not (low == "after" and nxt in {"that", "this", "which", ""})
            and not (low == "once" and nxt in {"more", "again", "", ","})
        ):
            segs.append(_Segment(low))
        elif low in {"while", "before"}:
            segs.append(_Segment(low))
        else:
            segs[-1].words.append(low)
            segs[-1].surface.append(tok)
        i += 1
    return [s for s in segs if s.words or s.conn in TEMPORAL | BRANCHING]


def _run_on_verb(before: Sequence[str], word: str, nxt: str) -> bool:
    """An action verb inside a frame without punctuation: "take the spoon scoop the cream"."""
    return (
        _strong_verb(word)
        and len(before) >= 2
        and not _closed(before[-1])
        and before[-1].isalpha()
        and (nxt in DETERMINERS or nxt in PRONOUNS or nxt in PREPOSITIONS)
        and not (word == "close" and nxt == "to")  # "move the mug close to the syrup"
    )


def _skip_fillers(words: Sequence[str]) -> int:
    """Index of the first word after fillers and a subject/modal prefix ("you should")."""
    i = 0
    while i < len(words) and (words[i] in FILLERS or not words[i][:1].isalnum()):
        i += 1
    j = i
    if j < len(words) and words[j] in SUBJECTS:
        j += 1
    k = j
    while k < len(words) and words[k] in MODALS | {"to", "be", "able", "please", "also"}:
        k += 1
    if k > i and k < len(words) and (j > i or words[i] in MODALS):
        return k
    return i


def _verb_at(words: Sequence[str], i: int, conn: str, frame_in_sentence: bool) -> bool:
    """Whether ``words[i]`` starts a frame, given the connective before its segment."""
    if i >= len(words):
        return False
    w = words[i]
    nxt = words[i + 1] if i + 1 < len(words) else None
    if _strong_verb(w):
        return True
    if (
        (conn == "" and not frame_in_sentence or conn == "by")
        and w.endswith("ing")
        and not _closed(w)
        and lemma(w, "v") in ACTION_VERBS
    ):
        return True  # a gerund opening a sentence or after "by": "by pouring the water"
    if not _weak_verb(w) and not (_unknown(w) and not frame_in_sentence):
        return False
    if not frame_in_sentence and conn != "and" or conn == "then":
        return True
    # After "and" or a comma inside a sentence, a verb that is also a noun needs an object
    # or its particle right after it ("and heat it"; in "and bowl on the table" it is a noun).
    return _np_start(nxt) or nxt is not None and w in PARTICLES.get(nxt, ())


def _split_condition(words: Sequence[str]) -> int:
    """Where a condition without a comma ends and its main clause begins ("if X put Y")."""
    for i in range(2, len(words)):
        w, prev = words[i], words[i - 1]
        if _strong_verb(w) and prev not in MODALS | SUBJECTS | PRONOUNS | PREPOSITIONS | {
            "to",
            "is",
            "are",
            "be",
            "not",
            "a",
            "an",
            "the",
        }:
            return i  # not after "to", "a", "you", "can" ...: "until it comes to a boil"
    return len(words)


def _items(sentence: Sequence[str]) -> list[_Frame | _Cond]:
    """Frames and conditions of one sentence, in order."""
    items: list[_Frame | _Cond] = []
    last: _Frame | _Cond | None = None
    for seg in _segments(sentence):
        words, surface, conn = seg.words, seg.surface, seg.conn
        frame_in_sentence = any(isinstance(it, _Frame) for it in items)
        if conn in TEMPORAL or conn in BRANCHING:
            cut = _split_condition(words)
            cond = parse_condition(conn if conn != "soon" else "when", words[:cut])
            main = cut < len(words)
            if cond.text or main:
                it = _Cond(cond, preposed=main or not frame_in_sentence)
                items.append(it)
                last = it
            if not main:
                continue
            words, surface, conn = words[cut:], surface[cut:], ""
        start = _skip_fillers(words)
        if conn in {"while", "before"}:
            conn = ","
        if _verb_at(words, start, conn, frame_in_sentence):
            idx = start
        elif last is None or isinstance(last, _Cond) and not last.condition.text:
            # No frame to continue: take the first action verb further on, if any.
            idx = next((k for k in range(start, len(words)) if _strong_verb(words[k])), -1)
            if idx < 0:
                continue
        else:
            if isinstance(last, _Frame):
                last.args += [conn or ","] + words
                last.text += surface
            elif isinstance(last, _Cond) and conn in {"and", "or"}:
                pass  # "if anything is disposable and used": still the condition
            continue
        if words[idx] in {"go", "come"} and idx + 1 < len(words) and _strong_verb(words[idx + 1]):
            idx += 1  # "go grab the coffee"
        if _unknown(words[idx]) and idx + 1 == len(words):
            continue  # a vocative or stray word ("Dave, take ..."), not a frame
        fr = _Frame(
            lemma(words[idx], "v"), surface[idx], list(words[idx + 1 :]), list(surface[start:])
        )
        items.append(fr)
        last = fr
    return items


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
                elif t in _NUMBER_WORDS:
                    amount = float(_NUMBER_WORDS[t])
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
            and _np_start(words[1] if len(words) > 1 else None)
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
        if w == "to" and i + 1 < n and _strong_verb(words[i + 1]) and cur.words:
            break  # purpose clause: "toggle the tap to fill the pot"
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


def _frame_clauses(fr: _Frame, split: bool) -> list[Clause]:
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
        )
        for g in groups
    ]


# --------------------------------------------------------------------------- graph


def _build(graph: nx.DiGraph, items_by_sentence: list[list[_Frame | _Cond]], split: bool) -> None:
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
            if isinstance(it, _Cond):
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
                    graph.add_node(c, kind="if", sentence=s, condition=cond)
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


#: Whether coordinated direct objects become one frame each (the paper's appendix). Off by
#: default: the corpus parse, from which the lexicon is learned, keeps them in one clause,
#: and splitting lowers agreement with it (docs/language.md); `split_conjunctions=True` or
#: `parse-eval --conjunction-split` turns it on.
SPLIT_CONJUNCTIONS = False


def parse_graph(text: str, *, split_conjunctions: bool | None = None) -> nx.DiGraph:
    """The control-flow graph of ``text``; never raises on any text.

    Nodes carry ``kind`` (``frame``, ``if``, ``until``), ``sentence`` (index) and either
    ``clause`` (a :class:`Clause`) or ``condition`` (a :class:`Condition`). Edges carry
    ``label``: ``next`` (frame order), ``true``/``false`` (the two successors of an ``if``
    node), ``repeat`` (an ``until`` node back to its frame). ``graph.graph["entry"]`` is the
    first node (absent for a text without frames or conditions).
    """
    graph = nx.DiGraph(text=text if isinstance(text, str) else "")
    try:
        tokens = tokenize(text) if isinstance(text, str) else []
        split = SPLIT_CONJUNCTIONS if split_conjunctions is None else split_conjunctions
        _build(graph, [_items(s) for s in _sentences(tokens)], split)
    except RecursionError:  # pragma: no cover - defensive: the parser is iterative
        pass
    _label_next(graph)
    return graph


def _label_next(graph: nx.DiGraph) -> None:
    for _, _, data in graph.edges(data=True):
        data.setdefault("label", "next")


ConditionTest = Callable[[Condition, "Environment"], "bool | None"]


def reduce_graph(
    graph: nx.DiGraph,
    env: Environment | None = None,
    condition_holds: ConditionTest | None = None,
) -> list[Clause]:
    """The clause sequence c1..ck: walk the graph from its entry, deciding each branch.

    A branch condition is evaluated with ``condition_holds(condition, env)`` (by default
    :func:`default_condition_holds`) when an environment is given; when there is none, or
    the test answers ``None``, the branch is taken (the condition is assumed true). The first
    clause of a taken branch and each clause bounded by *until* carry the condition.
    """
    test = condition_holds or default_condition_holds
    out: list[Clause] = []
    cur = graph.graph.get("entry")
    governing: Condition | None = None
    seen: set[int] = set()
    while cur is not None and cur not in seen:
        seen.add(cur)
        data = graph.nodes[cur]
        succ = {d.get("label", "next"): v for _, v, d in graph.out_edges(cur, data=True)}
        kind = data.get("kind")
        if kind == "frame":
            clause = data["clause"]
            if governing is not None:
                clause = replace(clause, condition=governing)
                governing = None
            out.append(clause)
            cur = succ.get("next")
        elif kind == "until":
            if out:
                out[-1] = replace(out[-1], condition=data["condition"])
            cur = succ.get("next")
        elif kind == "if":
            holds: bool | None = None
            if env is not None:
                try:
                    holds = test(data["condition"], env)
                except Exception:  # noqa: BLE001 - an evaluator failure means "unknown"
                    holds = None
            if holds is None or holds:
                governing = data["condition"]
                cur = succ.get("true", succ.get("false"))
            else:
                cur = succ.get("false")
        else:
            cur = succ.get("next")
    return out


def parse(
    text: str, env: Environment | None = None, *, split_conjunctions: bool | None = None
) -> list[Clause]:
    """Parse ``text`` and reduce its graph on ``env``: the clauses c1..ck."""
    return reduce_graph(parse_graph(text, split_conjunctions=split_conjunctions), env)


def clauses_for(
    example: Example, parser: str = "corpus", *, split_conjunctions: bool | None = None
) -> tuple[Clause, ...]:
    """The clauses of a VEIL-500 example from the ``corpus`` parse or ``envlex``'s parser.

    The envlex parse is reduced on the example's initial environment (branch conditions the
    default evaluator cannot decide are taken).
    """
    from envlex.errors import InputError

    if parser == "corpus":
        return tuple(c.clause for c in example.clauses)
    if parser == "envlex":
        return tuple(
            parse(example.text, example.demo.initial, split_conjunctions=split_conjunctions)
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
