"""The first half of envlex's shallow parser: word classes, sentences and segments.

:func:`sentences` cuts a token stream into sentences; :func:`sentence_items` cuts a sentence
into verb frames (:class:`FrameItem`, the words of one verb phrase) and condition phrases
(:class:`CondItem`) in text order, with the connective that opened each. The word classes are
small closed lists (:mod:`envlex.language.words`) plus WordNet's parts of speech.
:mod:`envlex.language.parse` turns the items into clauses and the control-flow graph.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache

from envlex.language.conditions import achieving_frame, implied_condition, parse_condition
from envlex.language.lexical import lemma, wordnet
from envlex.language.words import (
    ACTION_VERBS,
    BREAKS,
    CONJUNCTIONS,
    DETERMINERS,
    FILLERS,
    MODALS,
    NUMBERS,
    PARTICLES,
    PREPOSITIONS,
    RELATIVES,
    REQUEST_WORDS,
    SENTENCE_END,
    STEP_ORDINALS,
    SUBJECTS,
)
from envlex.world.instruction import BRANCHING, PRONOUNS, TEMPORAL, Condition

# --------------------------------------------------------------------------- word classes


@lru_cache(maxsize=65536)
def _pos(word: str) -> frozenset[str]:
    """The WordNet parts of speech ``word`` can have (``n``, ``v``, ``a``, ``r``)."""
    if not re.fullmatch(r"[a-z][a-z'-]*", word):
        return frozenset()
    wn = wordnet()
    return frozenset(p for p in "nvar" if wn.has_senses(word, p))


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


def strong_verb(word: str) -> bool:
    return word in ACTION_VERBS


def _weak_verb(word: str) -> bool:
    """A base-form WordNet verb (imperatives are never ``-s``/``-ed`` forms)."""
    return not _closed(word) and "v" in _pos(word) and lemma(word, "v") == word


def _unknown(word: str) -> bool:
    """A word WordNet does not know: often a misspelt verb at the start of a sentence."""
    return len(word) > 2 and word.isalpha() and not _closed(word) and not _pos(word)


def np_start(word: str | None) -> bool:
    return word is not None and (word in DETERMINERS or word in PRONOUNS or word in NUMBERS)


# --------------------------------------------------------------------------- segmentation


@dataclass
class _Segment:
    """A run of words between connectives; ``conn`` is the connective that opened it."""

    conn: str
    words: list[str] = field(default_factory=list)
    surface: list[str] = field(default_factory=list)


@dataclass
class FrameItem:
    verb: str
    surface_verb: str
    args: list[str]
    text: list[str]
    negated: bool = False  # "don't open the fridge": the text says not to


@dataclass
class CondItem:
    condition: Condition
    preposed: bool  # True: governs the following frames of the sentence


def _is_capitalised_verb(surface: str) -> bool:
    return (
        len(surface) > 1
        and surface[0].isupper()
        and surface[1:].islower()
        and surface.lower() in ACTION_VERBS
    )


def sentences(tokens: Sequence[str]) -> list[list[str]]:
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
        elif low == "then" or low == "to" and strong_verb(nxt) and segs[-1].words:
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
        strong_verb(word)
        and len(before) >= 2
        and not _closed(before[-1])
        and before[-1] not in NEGATIONS | {"not", "ever"}  # "please never open the fridge"
        and before[-1].isalpha()
        and (nxt in DETERMINERS or nxt in PRONOUNS or nxt in PREPOSITIONS)
        and not (word == "close" and nxt == "to")  # "move the mug close to the syrup"
    )


def _skip_fillers(words: Sequence[str]) -> int:
    """Index of the first word after fillers and a subject/modal prefix ("you should")."""
    i = 0
    while i < len(words) and (
        words[i] in FILLERS or words[i] in STEP_ORDINALS or not words[i][:1].isalnum()
    ):
        i += 1
    j = i
    if j + 1 < len(words) and words[j] in MODALS and words[j + 1] in SUBJECTS:
        j += 2  # a request: "could you (please) put ...", "can u open ..."
    elif j < len(words) and words[j] in SUBJECTS:
        j += 1
    k = j
    while k < len(words) and words[k] in MODALS | REQUEST_WORDS:
        k += 1
    if k > i and k < len(words) and (j > i or words[i] in MODALS):
        return k
    return i


#: Words that say not to do what follows: "don't", "never", "do not" (two words).
NEGATIONS = frozenset({"don't", "dont", "don’t", "never"})


def _negation(words: Sequence[str], i: int) -> tuple[bool, int]:
    """Whether a negation starts at ``words[i]`` ("don't open", "do not open", "never
    open"), and the index after it and any fillers or "you" (``i`` when there is none)."""
    if i < len(words) and words[i] in NEGATIONS:
        j = i + 1
    elif i + 1 < len(words) and words[i] == "do" and words[i + 1] in {"not", "n't"}:
        j = i + 2
    else:
        return False, i
    while j < len(words) and words[j] in FILLERS | {"ever", "you"}:
        j += 1
    return j < len(words), j


def _verb_at(words: Sequence[str], i: int, conn: str, frame_in_sentence: bool) -> bool:
    """Whether ``words[i]`` starts a frame, given the connective before its segment."""
    if i >= len(words):
        return False
    w = words[i]
    nxt = words[i + 1] if i + 1 < len(words) else None
    if strong_verb(w):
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
    return np_start(nxt) or nxt is not None and w in PARTICLES.get(nxt, ())


#: Verbs after which "on", "off", "in" are a state, not a preposition ("the tv is off").
_COPULAS = frozenset({"is", "are", "was", "were", "be", "stays", "remains"})


def _split_condition(words: Sequence[str]) -> int:
    """Where a condition without a comma ends and its main clause begins ("if X put Y"; "if
    the tv is off turn it on", where "off" is the state the copula names)."""
    for i in range(2, len(words)):
        w, prev = words[i], words[i - 1]
        before = [x for x in words[max(0, i - 3) : i - 1] if x not in {"not", "n't"}]
        if strong_verb(w) and prev in PREPOSITIONS and before and before[-1] in _COPULAS:
            return i
        if strong_verb(w) and prev not in MODALS | SUBJECTS | PRONOUNS | PREPOSITIONS | {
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


def sentence_items(sentence: Sequence[str]) -> list[FrameItem | CondItem]:
    """Frames and conditions of one sentence, in order."""
    items: list[FrameItem | CondItem] = []
    last: FrameItem | CondItem | None = None
    for seg in _segments(sentence):
        words, surface, conn = seg.words, seg.surface, seg.conn
        frame_in_sentence = any(isinstance(it, FrameItem) for it in items)
        if conn in TEMPORAL or conn in BRANCHING:
            cut = _split_condition(words)
            cond = parse_condition(conn if conn != "soon" else "when", words[:cut])
            main = cut < len(words)
            if cond.text or main:
                it = CondItem(cond, preposed=main or not frame_in_sentence)
                items.append(it)
                last = it
            if not main:
                continue
            words, surface, conn = words[cut:], surface[cut:], ""
        start = said = _skip_fillers(words)
        negated, start = _negation(words, start)
        if conn in {"while", "before"}:
            conn = ","
        if _verb_at(words, start, conn, frame_in_sentence):
            idx = start
        elif last is None or isinstance(last, CondItem) and not last.condition.text:
            # No frame to continue: take the first action verb further on, if any.
            idx = next((k for k in range(start, len(words)) if strong_verb(words[k])), -1)
            if idx < 0:
                continue
        else:
            if isinstance(last, FrameItem):
                last.args += [conn or ","] + words
                last.text += surface
            elif isinstance(last, CondItem) and conn in {"and", "or"}:
                pass  # "if anything is disposable and used": still the condition
            continue
        if words[idx] in {"go", "come"} and idx + 1 < len(words) and strong_verb(words[idx + 1]):
            idx += 1  # "go grab the coffee"
        if _unknown(words[idx]) and idx + 1 == len(words):
            continue  # a vocative or stray word ("Dave, take ..."), not a frame
        fr = FrameItem(
            lemma(words[idx], "v"),
            surface[idx],
            list(words[idx + 1 :]),
            list(surface[said if negated and idx == start else start :]),
            negated and idx == start,
        )
        if fr.verb == "make" and fr.args in (["sure"], ["sure", "that"]):
            continue  # "make sure to close the fridge": the frame is "close the fridge"
        items.append(fr)
        last = fr
        achieving = None if fr.negated else achieving_frame(fr.verb, fr.args)
        if achieving is not None:  # "make sure the tv is off": turn it off, unless it is
            fr.verb, fr.args, state = achieving
            fr.surface_verb = fr.verb
            if state is not None:
                items.append(CondItem(state, preposed=False))
    for k in range(len(items) - 1, -1, -1):  # "turn off the tv": unless it is off already
        item, after = items[k], items[k + 1 : k + 2]
        if not isinstance(item, FrameItem) or item.negated:
            continue
        if after and isinstance(after[0], CondItem) and not after[0].preposed:
            continue  # its own condition ("... if it is on", "make sure ...") says when
        implied = implied_condition(item.verb, item.args)
        if implied is not None:
            items.insert(k + 1, CondItem(implied, preposed=False))
    return items
