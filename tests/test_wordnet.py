"""envlex's WordNet reader gives what nltk's reader gives, on samples of every index.

The reader (:mod:`envlex.language.wordnet`) replaces nltk's on every path of envlex, so each
answer envlex asks of WordNet is compared with nltk's for the same files: senses (with and
without a part of speech, after morphy), names, lexicographer files, lemmas, depths, and
the related synsets and lemmas (as sets: nltk keeps a synset's pointers in a set).
"""

from __future__ import annotations

import sys
import warnings
from typing import Any

import pytest

from envlex.language.lexical import import_nltk, wordnet
from envlex.language.wordnet import WordNet, find_line

RELATIONS = (
    "hypernyms",
    "instance_hypernyms",
    "hyponyms",
    "entailments",
    "causes",
    "also_sees",
    "verb_groups",
    "similar_tos",
)
#: Household words, inflected forms (morphy's rules and exception lists), multi-word names,
#: adjective satellites and unknowns.
WORDS = """couch sofa loveseat tv television remote pillows knives geese mice cups boxes
churches aardwolves abaci dishes went ran taking took grabbed microwaved boiling fills put
better hottest lighter light close fast hot_water ice_cream turn_on pick_up 'hood
xboxcontroller zzzz galore""".split()


@pytest.fixture(scope="module")
def nltk_wordnet() -> Any:
    import_nltk()
    from nltk.corpus.reader.wordnet import WordNetCorpusReader

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "multilingual functions are not available"
        return WordNetCorpusReader(str(wordnet().root), None)


def _sample(theirs: Any) -> list[str]:
    names = sorted(theirs._lemma_pos_offset_map)
    return names[::211] + [names[0], names[-1]] + WORDS


def _same_synset(ours: Any, theirs: Any) -> None:
    assert ours.name() == theirs.name()
    assert (ours.pos(), ours.offset(), ours.lexname()) == (
        theirs.pos(),
        theirs.offset(),
        theirs.lexname(),
    )
    assert ours.lemma_names() == theirs.lemma_names()
    for rel in RELATIONS:
        got = sorted(s.name() for s in getattr(ours, rel)())
        assert got == sorted(s.name() for s in getattr(theirs, rel)()), (ours, rel)
    assert (ours.min_depth(), ours.max_depth()) == (theirs.min_depth(), theirs.max_depth())
    for a, b in zip(ours.lemmas(), theirs.lemmas(), strict=True):
        assert a.name() == b.name() and a.synset().name() == b.synset().name()
        got = sorted((x.synset().name(), x.name()) for x in a.derivationally_related_forms())
        want = sorted((x.synset().name(), x.name()) for x in b.derivationally_related_forms())
        assert got == want, a


def test_senses_and_morphy_are_nltks(nltk_wordnet: Any) -> None:
    ours = wordnet()
    for word in _sample(nltk_wordnet):
        for pos in (None, "n", "v", "a", "r", "s"):
            assert ours.morphy(word, pos) == nltk_wordnet.morphy(word, pos), (word, pos)
            got, want = ours.synsets(word, pos), nltk_wordnet.synsets(word, pos)
            assert [s.name() for s in got] == [s.name() for s in want], (word, pos)
            if pos is not None:
                assert ours.has_senses(word, pos) == bool(want), (word, pos)
    assert ours.synsets("Dogs", "n")[0].name() == "dog.n.01"
    assert ours.morphy("xboxcontroller") is None


def test_every_sampled_synset_is_nltks(nltk_wordnet: Any) -> None:
    ours = wordnet()
    seen = 0
    for word in _sample(nltk_wordnet):
        for a, b in zip(ours.synsets(word), nltk_wordnet.synsets(word), strict=True):
            _same_synset(a, b)
            seen += 1
    assert seen > 500
    assert ours.get_version() == nltk_wordnet.get_version() == "3.0"


def test_synsets_are_equal_by_place_kept_and_ordered_by_name() -> None:
    wn = wordnet()
    a = wn.synsets("couch")[0]
    assert a is wn.synsets("sofa")[0] and a == wn.synset_from_pos_and_offset("n", a.offset())
    assert len({a, wn.synsets("sofa")[0]}) == 1 and sorted(wn.synsets("couch"))[0] < a
    other = WordNet(wn.root)  # another reader of the same files: the same synsets
    b = other.synset_from_pos_and_offset("n", a.offset())
    assert a == b and hash(a) == hash(b) and b.name() == a.name() == "sofa.n.01"
    assert a != other.synsets("couch", "v")[0]
    # a satellite is the adjectives' line, whichever part of speech asks for it
    sat = next(s for s in wn.synsets("big", "a") if s.pos() == "s")
    assert sat == other.synset_from_pos_and_offset("a", sat.offset())
    with pytest.raises(ValueError):
        wn.synset_from_pos_and_offset("n", a.offset() + 1)  # not a line start


def test_a_hypernym_walk_names_no_synset() -> None:
    # a name costs a search of the lemma index: only the synsets asked for one have it
    wn = WordNet(wordnet().root)
    walked, frontier = [], wn.synsets("loveseat", "n")
    while frontier:
        walked += frontier
        frontier = [h for s in frontier for h in s.hypernyms()]
    assert len(walked) > 5 and not any(s._name for s in walked)
    assert walked[-1].name() == "entity.n.01" and walked[0].name() == "love_seat.n.01"


def test_reading_wordnet_does_not_import_nltk() -> None:
    import subprocess

    script = (
        "import sys\nfrom envlex.language.lexical import lemma, synsets, tokenize\n"
        "print(lemma('took', 'v'), synsets('couch')[0].name(), tokenize('Go!'),"
        " 'nltk' in sys.modules)"
    )
    run = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "take sofa.n.01 ['Go', '!'] False"


def test_find_line_on_a_small_sorted_file() -> None:
    data = b"  1 licence line\n  2 more licence\na n 1\nab n 2\nb v 3\nzz r 4"
    assert find_line(data, b"a") == b"a n 1"
    assert find_line(data, b"ab") == b"ab n 2"
    assert find_line(data, b"zz") == b"zz r 4"  # the last line has no newline
    for missing in (b"", b"0", b"aa", b"c", b"zzz"):
        assert find_line(data, missing) is None
