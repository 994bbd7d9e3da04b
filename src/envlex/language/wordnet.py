"""A reader of the WordNet 3.0 database files, read on demand.

envlex asks WordNet for a handful of things: a word's senses (with morphy's base forms),
their hypernyms, depths, lexicographer files and lemmas, and a few relations between verb
senses. nltk's reader answers them, but ``import nltk`` loads the whole toolkit first (about
a quarter of an ``envlex run``). This reader gives the same answers from the same files
(tests/test_wordnet.py compares the two over samples of every index), without nltk:

* the index and data files are memory-mapped; a lemma is found by binary search over its
  sorted index file (only the part of speech's file when one is given), a synset is read
  from the line at its offset, both only when asked, and a synset's name (a search of the
  index) and its pointers of each kind only when they are asked for;
* names (``couch.n.01``), morphy (WordNet's exception lists, then one suffix rule), the order
  of senses, depths and the simulated root of :mod:`envlex.language.lexical` are nltk's;
* a synset's related synsets come in the order of the data file (nltk's come from a set).

The files' format is WordNet's ``wndb(5WN)``; ``lexnames`` is laid out by
``tools/setup_wordnet.sh``.
"""

from __future__ import annotations

import mmap
import re
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

#: Parts of speech in the order nltk tries them when none is given (no satellites: their
#: senses come with the adjectives').
POS_LIST = ("n", "v", "a", "r")
_FILES = {"n": "noun", "v": "verb", "a": "adj", "r": "adv"}

#: morphy's detachment rules (``morphy(7WN)``), tried in this order, once.
_RULES: dict[str, tuple[tuple[str, str], ...]] = {
    "n": (
        ("s", ""),
        ("ses", "s"),
        ("ves", "f"),
        ("xes", "x"),
        ("zes", "z"),
        ("ches", "ch"),
        ("shes", "sh"),
        ("men", "man"),
        ("ies", "y"),
    ),
    "v": (
        ("s", ""),
        ("ies", "y"),
        ("es", "e"),
        ("es", ""),
        ("ed", "e"),
        ("ed", ""),
        ("ing", "e"),
        ("ing", ""),
    ),
    "a": (("er", ""), ("est", ""), ("er", "e"), ("est", "e")),
    "r": (),
}
_RULES["s"] = _RULES["a"]


class WordNet:
    """WordNet 3.0 from the directory ``root`` (``data.*``, ``index.*``, ``*.exc``,
    ``lexnames``); ``OSError`` when a file is missing."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self._data = {pos: _mapped(root / f"data.{name}") for pos, name in _FILES.items()}
        self._data["s"] = self._data["a"]
        index = {pos: root / f"index.{name}" for pos, name in _FILES.items()}
        self._lemma_pos_offset_map = LazyLemmaIndex(index, self._is_satellite)
        self._lexnames = [
            line.split()[1] for line in (root / "lexnames").read_text().splitlines() if line
        ]
        self._exceptions: dict[str, dict[str, list[str]]] = {}
        self._synsets: dict[tuple[bytes, int], Synset] = {}
        self._version: str | None = None

    # ---------------------------------------------------------------- lookups

    def synsets(self, lemma: str, pos: str | None = None) -> list[Synset]:
        """The senses of ``lemma`` (any inflected form morphy reduces), of part of speech
        ``pos`` or of every part of speech, in WordNet's order."""
        lemma = lemma.lower()
        index = self._lemma_pos_offset_map
        return [
            self.synset_from_pos_and_offset(p, offset)
            for p in (pos or POS_LIST)
            for form in self._morphy(lemma, p)
            for offset in index.offsets(form, p)
        ]

    def has_senses(self, lemma: str, pos: str) -> bool:
        """Whether :meth:`synsets` would find a sense of ``lemma`` for ``pos``, from the
        index alone (no synset is read)."""
        index = self._lemma_pos_offset_map
        return any(index.offsets(form, pos) for form in self._morphy(lemma.lower(), pos))

    def morphy(self, form: str, pos: str | None = None) -> str | None:
        """The first base form of ``form`` WordNet knows, for ``pos`` or the first part of
        speech that has one; None if there is none."""
        for p in [pos] if pos else POS_LIST:
            forms = self._morphy(form, p)
            if forms:
                return forms[0]
        return None

    def synset_from_pos_and_offset(self, pos: str, offset: int) -> Synset:
        """The synset on the line at byte ``offset`` of the data file of ``pos``."""
        data = self._data[pos]
        key = (_FILES["a" if pos == "s" else pos].encode(), offset)
        found = self._synsets.get(key)
        if found is None:
            end = data.find(b"\n", offset)
            line = data[offset : end if end >= 0 else len(data)].decode("utf-8")
            if line[:8] != f"{offset:08d}":
                raise ValueError(f"no WordNet synset at offset {offset} of data.{pos}")
            found = self._synsets[key] = Synset(self, line)
        return found

    def get_version(self) -> str | None:
        """The version the data files' licence names (``3.0``)."""
        if self._version is None:
            head = self._data["a"][:4096].decode("utf-8", "replace")
            match = re.search(r"Word[nN]et (\d+\+?|\d+\.\d+) Copyright", head)
            self._version = match.group(1) if match else None
        return self._version

    # ---------------------------------------------------------------- internals

    def _morphy(self, form: str, pos: str) -> list[str]:
        """The base forms of ``form`` in the index for ``pos``: the form itself, then its
        exception list's forms, or else the forms of one detachment rule; each once."""
        exceptions = self._exception_map(pos)
        if form in exceptions:
            forms = exceptions[form]
        else:
            forms = [form[: -len(old)] + new for old, new in _RULES[pos] if form.endswith(old)]
        index, seen, out = self._lemma_pos_offset_map, set(), []
        # a lemma is in the index of a pos when it has a line there, which lists a synset
        # (the adjectives' line also stands for the satellites)
        line_pos = "a" if pos == "s" else pos
        for f in [form, *forms]:
            if f not in seen and index.offsets(f, line_pos):
                seen.add(f)
                out.append(f)
        return out

    def _exception_map(self, pos: str) -> dict[str, list[str]]:
        name = _FILES["a" if pos == "s" else pos]
        found = self._exceptions.get(name)
        if found is None:
            found = self._exceptions[name] = {}
            for line in (self.root / f"{name}.exc").read_text(encoding="utf-8").splitlines():
                terms = line.split()
                if terms:
                    found[terms[0]] = terms[1:]
        return found

    def _is_satellite(self, offset: int) -> bool:
        data = self._data["a"]
        fields = data[offset : data.find(b"\n", offset)].split(None, 3)
        return len(fields) > 2 and fields[2] == b"s"


class Synset:
    """One sense: its lemmas, lexicographer file and pointers to other synsets, parsed from
    its line of a data file. Ordered by name, as nltk's; equal and hashed by its place in
    the data files, which is one-to-one with the name, so that the name (a search of the
    lemma index) is made only when asked for: most synsets read are hypernyms, kept in
    tables and never named."""

    def __init__(self, wn: WordNet, line: str) -> None:
        fields = line.partition("|")[0].split()
        self._wn = wn
        self._offset = int(fields[0])
        self._lexname = wn._lexnames[int(fields[1])]
        self._pos = fields[2]
        n_words = int(fields[3], 16)
        self._lemmas = [Lemma(self, _unmarked(fields[4 + 2 * i])) for i in range(n_words)]
        # The pointers are parsed when asked for, one symbol at a time: the synsets a
        # hypernym walk reads (artifact, object, ...) have long lists of hyponyms, and only
        # their hypernyms are asked for.
        at = 4 + 2 * n_words
        self._pointer_fields = fields[at + 1 : at + 1 + 4 * int(fields[at])]
        self._pointers: dict[str, list[tuple[str, int]]] = {}
        self._lemma_pointers: dict[tuple[str, str], list[tuple[str, int, int]]] | None = None
        # satellites ("s") are adjectives' lines: one key for the synset of either pos
        self._key = ("a" if self._pos == "s" else self._pos, self._offset)
        self._hash = hash(self._key)  # synsets are the keys of the hypernym tables
        self._name = ""
        self._min_depth: int | None = None
        self._max_depth: int | None = None

    def name(self) -> str:
        """``lemma.pos.NN``: the first lemma and its sense number."""
        if not self._name:
            first = self._lemmas[0].name().lower()
            offsets = self._wn._lemma_pos_offset_map.offsets(first, self._pos)
            self._name = f"{first}.{self._pos}.{offsets.index(self._offset) + 1:02d}"
        return self._name

    def pos(self) -> str:
        return self._pos

    def offset(self) -> int:
        return self._offset

    def lexname(self) -> str:
        """The lexicographer file (``noun.artifact``, ``verb.contact``)."""
        return self._lexname

    def lemmas(self) -> list[Lemma]:
        return list(self._lemmas)

    def lemma_names(self) -> list[str]:
        return [lem.name() for lem in self._lemmas]

    def related(self, symbol: str) -> list[Synset]:
        """The synsets this one points to with the pointer ``symbol`` (``@`` hypernym, ...)."""
        get = self._wn.synset_from_pos_and_offset
        return [get(pos, offset) for pos, offset in self._synset_pointers(symbol)]

    def _synset_pointers(self, symbol: str) -> list[tuple[str, int]]:
        found = self._pointers.get(symbol)
        if found is None:
            f = self._pointer_fields  # symbol, offset, pos, source/target per pointer
            targets: dict[tuple[str, int], None] = {}  # each once, in file order (nltk: a set)
            for k in range(0, len(f), 4):
                if f[k] == symbol and f[k + 3] == "0000":
                    targets[(f[k + 2], int(f[k + 1]))] = None
            found = self._pointers[symbol] = list(targets)
        return found

    def _lemma_pointer_table(self) -> dict[tuple[str, str], list[tuple[str, int, int]]]:
        # (source lemma, symbol) -> (pos, offset, target lemma index), for the pointers
        # between lemmas (derivations, ...)
        if self._lemma_pointers is None:
            table: dict[tuple[str, str], list[tuple[str, int, int]]] = {}
            f = self._pointer_fields
            for k in range(0, len(f), 4):
                symbol, offset, pos, ends = f[k : k + 4]
                if ends != "0000":
                    source = self._lemmas[int(ends[:2], 16) - 1].name()
                    table.setdefault((source, symbol), []).append(
                        (pos, int(offset), int(ends[2:], 16) - 1)
                    )
            self._lemma_pointers = table
        return self._lemma_pointers

    def hypernyms(self) -> list[Synset]:
        return self.related("@")

    def instance_hypernyms(self) -> list[Synset]:
        return self.related("@i")

    def hyponyms(self) -> list[Synset]:
        return self.related("~")

    def entailments(self) -> list[Synset]:
        return self.related("*")

    def causes(self) -> list[Synset]:
        return self.related(">")

    def also_sees(self) -> list[Synset]:
        return self.related("^")

    def verb_groups(self) -> list[Synset]:
        return self.related("$")

    def similar_tos(self) -> list[Synset]:
        return self.related("&")

    def min_depth(self) -> int:
        """Edges on the shortest path up to a root (instance hypernyms count)."""
        if self._min_depth is None:
            up = self.hypernyms() + self.instance_hypernyms()
            self._min_depth = 1 + min(h.min_depth() for h in up) if up else 0
        return self._min_depth

    def max_depth(self) -> int:
        """Edges on the longest path up to a root (instance hypernyms count)."""
        if self._max_depth is None:
            up = self.hypernyms() + self.instance_hypernyms()
            self._max_depth = 1 + max(h.max_depth() for h in up) if up else 0
        return self._max_depth

    def __hash__(self) -> int:
        return self._hash

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Synset) and self._key == other._key

    def __lt__(self, other: Synset) -> bool:
        return self.name() < other.name()

    def __repr__(self) -> str:
        return f"Synset('{self.name()}')"


class Lemma:
    """A word of a synset, with the pointers that start at it (derivations, ...)."""

    def __init__(self, synset: Synset, name: str) -> None:
        self._synset = synset
        self._name = name

    def name(self) -> str:
        return self._name

    def synset(self) -> Synset:
        return self._synset

    def related(self, symbol: str) -> list[Lemma]:
        """The lemmas this one points to with the pointer ``symbol`` (``+`` derivation)."""
        get = self._synset._wn.synset_from_pos_and_offset
        pointers = self._synset._lemma_pointer_table().get((self._name, symbol), ())
        return [get(pos, offset)._lemmas[i] for pos, offset, i in pointers]

    def derivationally_related_forms(self) -> list[Lemma]:
        return self.related("+")

    def __repr__(self) -> str:
        return f"Lemma('{self._synset.name()}.{self._name}')"


def _unmarked(word: str) -> str:
    """A data file's word without its adjective marker (``galore(ip)`` → ``galore``)."""
    if word.endswith(")"):
        start = word.rfind("(")
        if start >= 0 and ")" not in word[start + 1 : -1]:
            return word[:start]
    return word


def _mapped(path: Path) -> mmap.mmap:
    with path.open("rb") as fh:
        return mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ)


class LazyLemmaIndex(Mapping[str, dict[str, list[int]]]):
    """WordNet's lemma index (lemma -> part of speech -> synset offsets), read on demand.

    nltk parses all four ``index.*`` files line by line when its reader starts (about a
    second). The files are sorted, as WordNet's own C library relies on, so a lemma is found
    by binary search over the file bytes instead; only looked-up lemmas are parsed.
    """

    def __init__(self, files: Mapping[str, Path], is_satellite: Callable[[int], bool]) -> None:
        self._data = {pos: _mapped(path) for pos, path in files.items()}
        self._is_satellite = is_satellite
        self._cache: dict[str, dict[str, list[int]]] = {}
        self._by_pos: dict[tuple[str, str], list[int]] = {}

    def __getitem__(self, lemma: str) -> dict[str, list[int]]:
        # Like nltk's defaultdict: an unknown lemma has no senses (not a KeyError).
        found = self._cache.get(lemma)
        if found is None:
            found = self._cache[lemma] = self._lookup(lemma)
        return found

    def __contains__(self, lemma: object) -> bool:
        return isinstance(lemma, str) and bool(self[lemma])

    def offsets(self, lemma: str, pos: str) -> list[int]:
        """``self[lemma].get(pos, [])``, searching only the index file of ``pos`` when the
        lemma has not been looked up whole (a synset's name asks this of its first lemma)."""
        found = self._cache.get(lemma)
        if found is not None:
            return found.get(pos, [])
        key = (lemma, pos)
        offsets = self._by_pos.get(key)
        if offsets is None:
            offsets = self._search(lemma.encode("utf-8"), "a" if pos == "s" else pos) or []
            if pos == "s":
                offsets = self._satellites(offsets)
            self._by_pos[key] = offsets
        return offsets

    def __iter__(self) -> Iterator[str]:
        seen: set[str] = set()
        for data in self._data.values():
            for line in data[:].splitlines():
                if line[:1] != b" ":
                    word = line.split(b" ", 1)[0].decode()
                    if word not in seen:
                        seen.add(word)
                        yield word

    def __len__(self) -> int:
        return sum(1 for _ in self)

    def _lookup(self, lemma: str) -> dict[str, list[int]]:
        key = lemma.encode("utf-8")
        senses: dict[str, list[int]] = {}
        for pos in self._data:
            offsets = self._search(key, pos)
            if offsets is not None:
                senses[pos] = offsets
                if pos == "a":  # nltk lists the satellites of an adjective under "s" as well
                    senses["s"] = self._satellites(offsets)
        return senses

    def _search(self, key: bytes, pos: str) -> list[int] | None:
        """The offsets on lemma ``key``'s line of the index file of ``pos`` (None: no line)."""
        line = find_line(self._data[pos], key)
        return None if line is None else _index_offsets(line)

    def _satellites(self, offsets: list[int]) -> list[int]:
        return [o for o in offsets if self._is_satellite(o)]


def find_line(data: bytes | mmap.mmap, key: bytes) -> bytes | None:
    """The line of the sorted index ``data`` whose first field is ``key``, if any.

    The licence header's lines start with a space, so they sort before every lemma.
    """
    if not key or b" " in key:  # the header lines' "first field" is empty
        return None
    lo, hi = 0, len(data)
    while lo < hi:  # lo and hi are always at line starts
        start = data.rfind(b"\n", 0, (lo + hi) // 2) + 1
        end = data.find(b"\n", start)
        end = len(data) if end < 0 else end
        space = data.find(b" ", start, end)
        word = data[start : end if space < 0 else space]
        if word == key:
            return data[start:end]
        if word < key:
            lo = end + 1
        else:
            hi = start
    return None


def _index_offsets(line: bytes) -> list[int]:
    """The synset offsets of one ``index.*`` line (format of WordNet's ``wndb(5)``)."""
    fields = line.split()
    n_synsets, n_pointers = int(fields[2]), int(fields[3])
    first = 4 + n_pointers + 2  # past the pointer symbols, sense count and tagsense count
    return [int(f) for f in fields[first : first + n_synsets]]
