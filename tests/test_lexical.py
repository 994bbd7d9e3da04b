"""Lexical resources: tokenizing, lemmas, WordNet, and the message when WordNet is missing."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

from envlex.language.lexical import lemma, synsets, tokenize, wordnet, words


def test_tokenize_words_numbers_punctuation() -> None:
    assert tokenize("Turn on the oven for 10minutes, don't wait.") == [
        "Turn", "on", "the", "oven", "for", "10", "minutes", ",", "don't", "wait", "."]
    assert words("Put 2 cups, then GO!") == ["put", "cups", "then", "go"]


def test_tokenize_keeps_non_ascii_words_whole() -> None:
    assert tokenize("la crème brûlée — naïve") == ["la", "crème", "brûlée", "—", "naïve"]
    assert tokenize("") == [] and tokenize("   ") == []


def test_lemma_and_synsets() -> None:
    assert lemma("took", "v") == "take"
    assert lemma("boxes") == "box"
    assert lemma("xboxcontroller") == "xboxcontroller"  # unknown words stay as they are
    assert lemma("Café") == "café"
    names = {lem.name() for s in synsets("couch") for lem in s.lemmas()}
    assert "sofa" in names
    assert wordnet().get_version() == "3.0"


def test_missing_wordnet_says_how_to_install(tmp_path: Path) -> None:
    """Point the reader at an empty directory: the error names the fix, no traceback text."""
    script = textwrap.dedent(
        f"""
        import os, sys
        import nltk
        import envlex.language.lexical as lx
        empty = {str(tmp_path)!r}
        os.environ.pop("NLTK_DATA", None)
        from pathlib import Path
        lx.NLTK_DIR = Path(empty)
        nltk.data.path[:] = [empty]
        try:
            lx.wordnet()
        except lx.WordNetMissing as exc:
            print(exc)
            sys.exit(0)
        sys.exit("WordNet loaded from an empty directory")
        """
    )
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    message = run.stdout.strip()
    assert "make setup" in message
    assert "wordnet-base" in message and "wordnet-sense-index" in message
    assert "Traceback" not in message and "\n" not in message
