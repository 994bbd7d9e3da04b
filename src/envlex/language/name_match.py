"""The evidence behind ρ: how an object's name, states and WordNet match a description.

An object's name is split into words (``BagOfChips_1`` -> bag of chips); a description gives
its head, modifiers and their lemmas. :func:`category_score` compares the two words by words,
:func:`state_score` reads metonymy ("coffee" for an object holding ``Coffee``) and
:func:`wordnet_score` WordNet 3.0's synonymy, hyponymy and Wu-Palmer similarity.
:mod:`envlex.language.grounding` combines them with the alignment and recency evidence.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from envlex.language.alignment import description_key
from envlex.language.lexical import hypernym_paths, lemma, synsets, words, wup_similarity
from envlex.world.environment import category_of
from envlex.world.instruction import Description

#: WordNet lexicographer files of things a household object can be (others are senses such
#: as ``pot`` = marijuana or ``chip`` = poker chip that only add spurious matches).
_WN_LEXNAMES = frozenset({"noun.artifact", "noun.food", "noun.substance", "noun.object"})

#: Words in state names that say nothing about what an object holds (``TapIsOn``, ``HasChips``).
_STATE_STOP = frozenset({"is", "has", "on", "off", "open", "left", "right", "door", "dispenser"})

#: Words in descriptions and names that carry no category.
_STOP = frozenset({"the", "a", "an", "of", "some", "all", "to", "and", "with", "from", "in", "on"})

_CAMEL = re.compile(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+|\d+")

# --------------------------------------------------------------------------- names


def split_camel(name: str) -> tuple[str, ...]:
    """Lower-cased words of a CamelCase name, digits dropped: ``TapIsOn`` -> tap, is, on."""
    return tuple(w.lower() for w in _CAMEL.findall(name) if not w.isdigit())


@dataclass(frozen=True)
class NameWords:
    """An object name read as words: ``BagOfChips_1`` -> bag of chip (lemmas)."""

    words: tuple[str, ...]
    heads: frozenset[str]  # the last word, and the words around "of" (bag of chips)
    content: frozenset[str]
    compound: str  # all words joined: "bagofchip"; compared with "icecream", "tv"
    wn_forms: tuple[str, ...]  # forms looked up in WordNet: heads and "coffee_table"


@lru_cache(maxsize=4096)
def name_words(name: str) -> NameWords:
    """The words of object ``name``'s category (cached per name)."""
    ws = tuple(lemma(w) for w in split_camel(category_of(name)))
    if not ws:
        return NameWords((), frozenset(), frozenset(), "", ())
    heads = {ws[-1]}
    if "of" in ws:  # "bag of chips": people say either "bag" or "chips"
        k = ws.index("of")
        heads.update(ws[max(k - 1, 0) : k] + ws[k + 1 : k + 2])
    content = frozenset(w for w in ws if w not in _STOP)
    forms = sorted(heads)
    if len(content) > 1:
        forms.append("_".join(w for w in ws))
    return NameWords(ws, frozenset(heads) - _STOP, content, "".join(ws), tuple(forms))


@dataclass(frozen=True)
class DescWords:
    """A description read as words: the head's lemma, modifier lemmas, all words joined."""

    head: str
    modifiers: tuple[str, ...]
    compound: str
    anaphor: bool


@lru_cache(maxsize=65536)
def _desc_words(text: str, head: str, modifiers: tuple[str, ...], anaphor: bool) -> DescWords:
    hk = description_key(Description(text, head, modifiers))
    mods = tuple(lemma(w) for m in modifiers for w in words(m) if w not in _STOP)
    return DescWords(hk, mods, "".join((*mods, hk)), anaphor)


def desc_words(desc: Description) -> DescWords:
    """The words of ``desc`` (cached per description text)."""
    return _desc_words(desc.text, desc.head, desc.modifiers, desc.anaphor)


# --------------------------------------------------------------------------- sources


def category_score(d: DescWords, n: NameWords) -> float:
    """Category match of description words against object-name words, in [0, 1].

    1 when the words are the name ("ice cream" ~ IceCream, "tv" ~ Tv); 0.8 for the name's
    head ("table" ~ CoffeeTable), up to 1 with matching modifiers; 0.4 for another word
    of the name ("tv" ~ TvPowerButton); 0.5 for a near spelling ("xbxo" ~ Xbox).
    """
    h = d.head
    if not h or d.anaphor or not n.words:
        return 0.0
    if h == n.compound or (d.compound == n.compound and d.modifiers):
        return 1.0
    others = n.content - {h}
    bonus = (len(others & set(d.modifiers)) / len(others)) if others else 0.0
    if h in n.heads or (len(h) >= 4 and n.compound.endswith(h)):  # "Studytable"
        return 0.8 + 0.2 * bonus
    if h in n.content:
        return 0.4 + 0.2 * bonus
    if (
        len(h) >= 4
        and max(difflib.SequenceMatcher(None, h, f).ratio() for f in (*n.heads, n.compound)) >= 0.75
    ):
        return 0.5
    return 0.0


@lru_cache(maxsize=4096)
def _state_words(state: str) -> frozenset[str]:
    ws = [w for w in split_camel(state) if w not in _STATE_STOP]
    out = {lemma(w) for w in ws}
    if len(ws) > 1:
        out.add("".join(ws))
    return frozenset(out)


@lru_cache(maxsize=65536)
def state_score(d: DescWords, states: frozenset[str]) -> float:
    """State metonymy in [0, 1]: 1 when the head names a state of the object ("coffee" ~ Coffee),
    0.5 when only a modifier does ("coffee mug")."""
    if not d.head or d.anaphor or not states:
        return 0.0
    sw: set[str] = set()
    for s in states:
        sw |= _state_words(s)
    if d.head in sw or d.compound in sw:
        return 1.0
    if any(m in sw for m in d.modifiers):
        return 0.5
    return 0.0


@lru_cache(maxsize=8192)
def _wn_synsets(word: str) -> tuple[Any, ...]:
    return tuple(s for s in synsets(word) if s.lexname() in _WN_LEXNAMES)


@lru_cache(maxsize=8192)
def _ancestors(word: str) -> Mapping[Any, int]:
    """Hypernym ancestors of the word's senses with their least distance (the senses at 0)."""
    out: dict[Any, int] = {}
    for s in _wn_synsets(word):
        for a, dist in hypernym_paths(s).items():
            if dist < out.get(a, 99):
                out[a] = dist
    return out


@lru_cache(maxsize=65536)
def wordnet_similarity(a: str, b: str) -> float:
    """WordNet relatedness of two nouns in [0, 1], over household senses only.

    1 for synonyms (a shared synset: couch ~ sofa); ``1 - 0.1 d`` when a sense of ``b`` is a
    hyponym of one of ``a`` at distance ``d ≤ 4`` (couch -> loveseat 0.9); ``0.8 - 0.1 d``
    for the reverse (``d ≤ 3``, the word more specific than the name); otherwise
    Wu-Palmer similarity above 0.7, rescaled to at most 0.5. 0 for identical or unknown words.
    """
    if a == b or not a or not b:
        return 0.0
    sa, sb = _wn_synsets(a), _wn_synsets(b)
    if not sa or not sb:
        return 0.0
    if set(sa) & set(sb):
        return 1.0
    best = 0.0
    anc_b, anc_a = _ancestors(b), _ancestors(a)
    d_down = min((anc_b[s] for s in sa if s in anc_b), default=99)
    if d_down <= 4:
        best = 1.0 - 0.1 * d_down
    d_up = min((anc_a[s] for s in sb if s in anc_a), default=99)
    if d_up <= 3:
        best = max(best, 0.8 - 0.1 * d_up)
    if best == 0.0:
        wup = max(wup_similarity(x, y) for x in sa for y in sb)
        if wup > 0.7:
            best = 0.5 * (wup - 0.7) / 0.3
    return best


def wordnet_score(d: DescWords, n: NameWords) -> float:
    """Best :func:`wordnet_similarity` of the head against the name's WordNet forms."""
    if not d.head or d.anaphor:
        return 0.0
    return max((wordnet_similarity(d.head, f) for f in n.wn_forms), default=0.0)
