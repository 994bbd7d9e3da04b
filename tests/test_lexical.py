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
        import sys
        from pathlib import Path
        import envlex.language.lexical as lx
        empty = {str(tmp_path)!r}
        lx.data_dirs = lambda: [Path(empty)]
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


def test_lazy_index_agrees_with_nltks_full_index() -> None:
    """The on-demand index gives, lemma by lemma, what nltk's start-up parse of the files gives.

    Checked on every 40th lemma of each file plus chosen ones (several parts of speech,
    adjective satellites, multi-word names, the files' first and last lemmas, unknowns).
    """
    import warnings

    from envlex.language.lexical import import_nltk

    import_nltk()
    from nltk.corpus.reader.wordnet import WordNetCorpusReader

    ours = wordnet()._lemma_pos_offset_map
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        full = WordNetCorpusReader(str(wordnet().root), None)
    theirs = full._lemma_pos_offset_map
    names = sorted(theirs)
    sample = names[::40] + [names[0], names[-1]]
    sample += ["light", "dark", "close", "fast", "hot_water", "ice_cream", "turn_on", "'hood"]
    for name in sample:
        assert ours[name] == dict(theirs[name]), name
        assert name in ours
    for unknown in ("xboxcontroller", "", "zzzz", "  ", "aaa_aaa_aaa"):
        assert ours[unknown] == {} and unknown not in ours
    ours_lighter = [s.name() for s in wordnet().synsets("lighter", "a")]
    assert ours_lighter == [s.name() for s in full.synsets("lighter", "a")]


def test_import_leaves_scipy_stats_out_and_nltk_works() -> None:
    """nltk is imported without scipy.stats and scipy.sparse (their start-up cost), and both
    still import and work after."""
    script = textwrap.dedent(
        """
        import sys
        from envlex.language.lexical import import_nltk, lemma, tokenize
        import_nltk()
        import nltk.translate
        print("scipy.stats" in sys.modules, "scipy.sparse" in sys.modules,
              lemma("grabbed", "v"), tokenize("Go!"))
        import scipy.sparse
        import scipy.stats
        print(round(float(scipy.stats.norm.cdf(0.0)), 2), scipy.sparse.eye(2).nnz)
        """
    )
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split("\n")[:2] == ["False False grab ['Go', '!']", "0.5 2"]
