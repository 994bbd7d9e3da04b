"""Lexical resources: tokenizing (regular expressions), lemmas and WordNet 3.0.

WordNet comes from Debian's ``wordnet-base`` and ``wordnet-sense-index``, laid out by
``make setup`` as an nltk data directory under ``build/nltk_data`` (see
``tools/setup_wordnet.sh``) and read by :mod:`envlex.language.wordnet`, so that nothing here
imports nltk (only the word alignments of training do, :func:`import_nltk`). Nothing is
downloaded at run time.
"""

from __future__ import annotations

import os
import re
import sys
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

from envlex.config import PROJECT_ROOT
from envlex.errors import EnvlexError
from envlex.language.wordnet import Synset, WordNet

#: Modules ``import nltk`` loads only for features envlex never uses, each behind an
#: ``except ImportError`` of nltk's: ``scipy.stats`` (a collocation test in
#: ``nltk.collocations``, 0.6 s) and ``scipy.sparse`` (the transition parser's SVM, which also
#: needs scikit-learn, 0.3 s).
_SKIPPED_BY_NLTK: tuple[str, ...] = ("scipy.stats", "scipy.sparse")


def import_nltk() -> None:
    """Import nltk (for its word alignments) without the scipy modules its package import
    loads for unused features.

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


NLTK_DIR = PROJECT_ROOT / "build" / "nltk_data"

# Letters of any script (so "crème" stays one word), an apostrophe suffix, numbers, and
# single punctuation marks; the flags are those nltk's RegexpTokenizer compiled it with.
_TOKENS = re.compile(
    r"[^\W\d_]+(?:['\u2019][^\W\d_]+)?|\d+(?:\.\d+)?|[^\w\s]",
    re.UNICODE | re.MULTILINE | re.DOTALL,
)


class WordNetMissing(EnvlexError):
    """WordNet is not installed where envlex looks for it."""


def tokenize(text: str) -> list[str]:
    """Words, numbers and punctuation marks of ``text``, in order."""
    return _TOKENS.findall(text)


def words(text: str) -> list[str]:
    """The lower-cased alphabetic tokens of ``text``."""
    return [t.lower() for t in tokenize(text) if t[0].isalpha()]


def data_dirs() -> list[Path]:
    """Where WordNet is looked for, as nltk looks for its data: ``$NLTK_DATA``'s directories,
    envlex's ``build/nltk_data``, then nltk's default places."""
    env = [Path(p) for p in os.environ.get("NLTK_DATA", "").split(os.pathsep) if p]
    prefix = Path(sys.prefix)
    defaults = [
        Path.home() / "nltk_data",
        prefix / "nltk_data",
        prefix / "share" / "nltk_data",
        prefix / "lib" / "nltk_data",
        Path("/usr/share/nltk_data"),
        Path("/usr/local/share/nltk_data"),
        Path("/usr/lib/nltk_data"),
        Path("/usr/local/lib/nltk_data"),
    ]
    return [*env, NLTK_DIR, *defaults]


@lru_cache(maxsize=1)
def wordnet() -> WordNet:
    """The WordNet reader, or :class:`WordNetMissing` saying how to install it."""
    looked = data_dirs()
    for base in looked:
        root = base / "corpora" / "wordnet"
        if (root / "data.noun").is_file():
            try:
                return WordNet(root)
            except (OSError, ValueError) as exc:
                reason = f"{root}: {type(exc).__name__}: {exc}".splitlines()[0]
                break
    else:
        reason = "no corpora/wordnet in " + ", ".join(str(p) for p in looked[:3])
    raise WordNetMissing(
        f"WordNet 3.0 is not available ({reason}). "
        "Run `make setup` (as root it installs Debian's wordnet-base and "
        "wordnet-sense-index and lays them out under build/nltk_data), or run "
        "`apt-get install wordnet-base wordnet-sense-index && "
        "bash tools/setup_wordnet.sh build/nltk_data`."
    )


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
def synsets(word: str, pos: str | None = "n") -> tuple[Synset, ...]:
    """WordNet synsets of ``word`` (multi-word names joined with ``_``)."""
    return tuple(wordnet().synsets(word.lower().replace(" ", "_"), pos=pos))


# --------------------------------------------------------------------------- Wu-Palmer

#: nltk's simulated root of the verb hierarchies (which have no common top): below every
#: verb's highest hypernyms, at depth 0, named ``*ROOT*``.
_ROOT = object()
_PATHS: dict[Synset, Mapping[Synset, int]] = {}


def hypernym_paths(s: Synset) -> Mapping[Synset, int]:
    """Each hypernym of ``s`` (instance hypernyms too, and ``s`` itself) with its least
    distance from ``s``: the table nltk builds anew for both synsets of every distance it
    computes (four per Wu-Palmer score); kept per synset here, as WordNet does not change."""
    found = _PATHS.get(s)
    if found is None:
        table: dict[Synset, int] = {}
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


def wup_similarity(x: Synset, y: Synset) -> float:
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
