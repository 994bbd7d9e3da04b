"""Lexical resources: tokenizing (nltk regular expressions), lemmas and WordNet 3.0.

WordNet comes from Debian's ``wordnet-base`` and ``wordnet-sense-index``, laid out by
``make setup`` as an nltk data directory under ``build/nltk_data`` (see
``tools/setup_wordnet.sh``). Nothing is downloaded at run time.
"""

from __future__ import annotations

import os
import re
import sys
from collections.abc import Callable, Iterator, Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

from envlex.config import PROJECT_ROOT
from envlex.errors import EnvlexError

#: Modules ``import nltk`` loads only for features envlex never uses, each behind an
#: ``except ImportError`` of nltk's: ``scipy.stats`` (a collocation test in
#: ``nltk.collocations``, 0.6 s) and ``scipy.sparse`` (the transition parser's SVM, which also
#: needs scikit-learn, 0.3 s).
_SKIPPED_BY_NLTK: tuple[str, ...] = ("scipy.stats", "scipy.sparse")


def _import_nltk() -> None:
    """Import nltk without the scipy modules its package import loads for unused features.

    While nltk is imported, each module of :data:`_SKIPPED_BY_NLTK` not loaded yet is made to
    fail its import, so nltk takes its own fallback; afterwards it imports normally again.
    Should a future nltk need one of them outright, nltk is imported normally.
    """
    if "nltk" in sys.modules:
        return
    blocked = [m for m in _SKIPPED_BY_NLTK if m not in sys.modules]
    for name in blocked:
        sys.modules[name] = None  # type: ignore[assignment]  # "import fails"
    try:
        import nltk  # noqa: F401
    except ImportError:
        for name in [m for m in sys.modules if m == "nltk" or m.startswith("nltk.")]:
            del sys.modules[name]
    finally:
        for name in blocked:
            if name in sys.modules and sys.modules[name] is None:
                del sys.modules[name]
    if "nltk" not in sys.modules:
        import nltk  # noqa: F401


_import_nltk()

from nltk.tokenize import RegexpTokenizer  # noqa: E402 -- after the import above

NLTK_DIR = PROJECT_ROOT / "build" / "nltk_data"

# Letters of any script (so "crème" stays one word), an apostrophe suffix, numbers, and
# single punctuation marks.
_TOKENIZER = RegexpTokenizer(r"[^\W\d_]+(?:['\u2019][^\W\d_]+)?|\d+(?:\.\d+)?|[^\w\s]")


# nltk's order of WordNet's four index files (its ``_FILEMAP``).
_INDEX_FILES = (("a", "adj"), ("r", "adv"), ("n", "noun"), ("v", "verb"))


class WordNetMissing(EnvlexError):
    """WordNet is not installed where nltk can read it."""


def tokenize(text: str) -> list[str]:
    """Words, numbers and punctuation marks of ``text``, in order."""
    return _TOKENIZER.tokenize(text)


def words(text: str) -> list[str]:
    """The lower-cased alphabetic tokens of ``text``."""
    return [t.lower() for t in tokenize(text) if t[0].isalpha()]


class LazyLemmaIndex(Mapping[str, dict[str, list[int]]]):
    """WordNet's lemma index (lemma -> part of speech -> synset offsets), read on demand.

    nltk parses all four ``index.*`` files line by line when its reader starts (about a
    second). The files are sorted, as WordNet's own C library relies on, so a lemma is found
    by binary search over the file bytes instead; only looked-up lemmas are parsed.
    """

    def __init__(self, files: Mapping[str, Path], is_satellite: Callable[[int], bool]) -> None:
        self._data = {pos: path.read_bytes() for pos, path in files.items()}
        self._is_satellite = is_satellite
        self._cache: dict[str, dict[str, list[int]]] = {}

    def __getitem__(self, lemma: str) -> dict[str, list[int]]:
        # Like nltk's defaultdict: an unknown lemma has no senses (not a KeyError).
        found = self._cache.get(lemma)
        if found is None:
            found = self._cache[lemma] = self._lookup(lemma)
        return found

    def __contains__(self, lemma: object) -> bool:
        return isinstance(lemma, str) and bool(self[lemma])

    def __iter__(self) -> Iterator[str]:
        seen: set[str] = set()
        for data in self._data.values():
            for line in data.splitlines():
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
        for pos, data in self._data.items():
            line = _find_line(data, key)
            if line is None:
                continue
            offsets = _index_offsets(line)
            senses[pos] = offsets
            if pos == "a":  # nltk lists the satellites of an adjective under "s" as well
                senses["s"] = [o for o in offsets if self._is_satellite(o)]
        return senses


def _find_line(data: bytes, key: bytes) -> bytes | None:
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


@lru_cache(maxsize=1)
def wordnet() -> Any:
    """The nltk WordNet reader, or :class:`WordNetMissing` saying how to install it."""
    import warnings

    import nltk
    from nltk.corpus.reader.wordnet import WordNetCorpusReader

    class _Reader(WordNetCorpusReader):
        # nltk maps the loaded WordNet onto itself for the multilingual (OMW) functions,
        # reading index.sense twice: two thirds of its start-up. envlex reads English only.
        def map_wn(self, version: str = "wordnet") -> None:
            return None

        # nltk rereads data.adj's licence for the version on every similarity it computes
        # (``Synset._needs_root``); the files do not change while we run.
        def get_version(self) -> str:
            version = self.__dict__.get("_envlex_version")
            if version is None:
                version = self.__dict__["_envlex_version"] = super().get_version()
            return version

        # nltk scans data.adj for satellite synsets at start-up; ask per offset instead.
        def _scan_satellites(self) -> None:
            self.satellite_offsets = None

        def _is_satellite(self, offset: int) -> bool:
            fh = self._data_file("a")
            fh.seek(offset)
            fields = fh.readline().split(None, 3)
            return len(fields) > 2 and fields[2] == "s"

        def _load_lemma_pos_offset_map(self) -> None:
            files = {pos: Path(self.abspath(f"index.{suffix}")) for pos, suffix in _INDEX_FILES}
            self._lemma_pos_offset_map = LazyLemmaIndex(files, self._is_satellite)

    if str(NLTK_DIR) not in nltk.data.path:
        nltk.data.path.insert(0, str(NLTK_DIR))
    if os.environ.get("NLTK_DATA") and os.environ["NLTK_DATA"] not in nltk.data.path:
        nltk.data.path.insert(0, os.environ["NLTK_DATA"])
    try:
        root = nltk.data.find("corpora/wordnet")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "multilingual functions are not available"
            return _Reader(root, None)
    except (LookupError, OSError, ValueError) as exc:
        # nltk's LookupError text is a banner of asterisks; keep its first line with words.
        lines = [ln.strip() for ln in str(exc).splitlines() if re.search(r"[A-Za-z]", ln)]
        reason = lines[0].rstrip(".") if lines else type(exc).__name__
        raise WordNetMissing(
            f"WordNet 3.0 is not available to nltk ({reason}; looked in {NLTK_DIR}). "
            "Run `make setup` (as root it installs Debian's wordnet-base and "
            "wordnet-sense-index and lays them out under build/nltk_data), or run "
            "`apt-get install wordnet-base wordnet-sense-index && "
            "bash tools/setup_wordnet.sh build/nltk_data`."
        ) from None


@lru_cache(maxsize=65536)
def lemma(word: str, pos: str = "n") -> str:
    """The WordNet base form of ``word`` for part of speech ``pos`` (``n``, ``v``, ``a``, ``r``)."""
    w = word.lower()
    if not re.fullmatch(r"[a-z][a-z'-]*", w):
        return w
    base = wordnet().morphy(w, pos)
    return base or w


def verb_key(verb: str) -> str:
    """A verb as the lexicon, the features and the evaluations key it: its WordNet verb lemma,
    lower case, whitespace normalized (``Takes`` → ``take``, ``Pick  up`` → ``pick up``)."""
    w = " ".join(verb.lower().split())
    return lemma(w, "v") if w else w


@lru_cache(maxsize=65536)
def synsets(word: str, pos: str | None = "n") -> tuple[Any, ...]:
    """WordNet synsets of ``word`` (multi-word names joined with ``_``)."""
    return tuple(wordnet().synsets(word.lower().replace(" ", "_"), pos=pos))


# --------------------------------------------------------------------------- Wu-Palmer

#: nltk's simulated root of the verb hierarchies (which have no common top): below every
#: verb's highest hypernyms, at depth 0, named ``*ROOT*``.
_ROOT = object()
_PATHS: dict[Any, Mapping[Any, int]] = {}


def hypernym_paths(s: Any) -> Mapping[Any, int]:
    """Each hypernym of ``s`` (instance hypernyms too, and ``s`` itself) with its least
    distance from ``s``: the table nltk builds anew for both synsets of every distance it
    computes (four per Wu-Palmer score); kept per synset here, as WordNet does not change."""
    found = _PATHS.get(s)
    if found is None:
        table: dict[Any, int] = {}
        frontier, depth = [s], 0
        while frontier:
            nxt = []
            for x in frontier:
                if x not in table:
                    table[x] = depth
                    nxt.extend(x.hypernyms())
                    nxt.extend(x.instance_hypernyms())
            frontier, depth = nxt, depth + 1
        found = _PATHS[s] = table
    return found


def _name(s: Any) -> str:
    return "*ROOT*" if s is _ROOT else str(s.name())


def _min_depth(s: Any) -> int:
    return 0 if s is _ROOT else int(s.min_depth())


def _distance(a: Any, b: Any, root: bool) -> int | None:
    # nltk's shortest_path_distance(a, b, simulate_root=root), b a common hypernym of a
    if b is not _ROOT and a == b:
        return 0
    pa = hypernym_paths(a)
    via_root = max(pa.values()) + 1 if root else None  # a's table with the root added
    if b is _ROOT:
        return via_root
    pb = hypernym_paths(b)
    best = min((d + pb[s] for s, d in pa.items() if s in pb), default=None)
    if via_root is not None:
        both = via_root + max(pb.values()) + 1
        best = both if best is None else min(best, both)
    return best


def wup_similarity(x: Any, y: Any) -> float:
    """nltk's ``x.wup_similarity(y) or 0.0`` (WordNet 3.0, simulated root for verbs), with
    the hypernym tables kept per synset: the same steps — the common hypernyms of greatest
    ``min_depth``, the first by name unless ``x`` is one, its ``max_depth``, the shortest
    distances to it — and the same arithmetic, so every score is nltk's to the last bit
    (tests/test_grounding.py compares them); each table is built once per synset, where nltk
    builds four per score."""
    root = x.pos() != "n" or y.pos() != "n"  # nltk's _needs_root for WordNet 3.0
    px, py = hypernym_paths(x), hypernym_paths(y)
    common: list[Any] = [s for s in px if s in py]
    if root:
        common.append(_ROOT)
    if not common:
        return 0.0
    deepest = max(_min_depth(s) for s in common)
    lowest = sorted((s for s in common if _min_depth(s) == deepest), key=_name)
    subsumer = x if x in lowest else lowest[0]
    depth = 1 if subsumer is _ROOT else subsumer.max_depth() + 1
    len1, len2 = _distance(x, subsumer, root), _distance(y, subsumer, root)
    if len1 is None or len2 is None:
        return 0.0
    return (2.0 * depth) / ((len1 + depth) + (len2 + depth))
