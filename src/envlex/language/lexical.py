"""Lexical resources: tokenizing (nltk regular expressions), lemmas and WordNet 3.0.

WordNet comes from Debian's ``wordnet-base`` and ``wordnet-sense-index``, laid out by
``make setup`` as an nltk data directory under ``build/nltk_data`` (see
``tools/setup_wordnet.sh``). Nothing is downloaded at run time.
"""

from __future__ import annotations

import os
import re
from functools import lru_cache
from typing import Any

from nltk.tokenize import RegexpTokenizer

from envlex.config import PROJECT_ROOT
from envlex.errors import EnvlexError

NLTK_DIR = PROJECT_ROOT / "build" / "nltk_data"

# Letters of any script (so "crème" stays one word), an apostrophe suffix, numbers, and
# single punctuation marks.
_TOKENIZER = RegexpTokenizer(r"[^\W\d_]+(?:['\u2019][^\W\d_]+)?|\d+(?:\.\d+)?|[^\w\s]")


class WordNetMissing(EnvlexError):
    """WordNet is not installed where nltk can read it."""


def tokenize(text: str) -> list[str]:
    """Words, numbers and punctuation marks of ``text``, in order."""
    return _TOKENIZER.tokenize(text)


def words(text: str) -> list[str]:
    """The lower-cased alphabetic tokens of ``text``."""
    return [t.lower() for t in tokenize(text) if t[0].isalpha()]


@lru_cache(maxsize=1)
def wordnet() -> Any:
    """The nltk WordNet reader, or :class:`WordNetMissing` saying how to install it."""
    import warnings

    import nltk
    from nltk.corpus.reader.wordnet import WordNetCorpusReader

    class _Reader(WordNetCorpusReader):  # type: ignore[misc]
        # nltk maps the loaded WordNet onto itself for the multilingual (OMW) functions,
        # reading index.sense twice: two thirds of its start-up. envlex reads English only.
        def map_wn(self, version: str = "wordnet") -> None:
            return None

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


@lru_cache(maxsize=65536)
def synsets(word: str, pos: str | None = "n") -> tuple[Any, ...]:
    """WordNet synsets of ``word`` (multi-word names joined with ``_``)."""
    return tuple(wordnet().synsets(word.lower().replace(" ", "_"), pos=pos))
