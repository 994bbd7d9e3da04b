"""Shared fixtures: the VEIL-500 corpus when present (tests that need it skip otherwise)."""

from __future__ import annotations

import pytest

from envlex.world.veil import Corpus, find_corpus, load_corpus, missing_corpus_message

CORPUS_DIR = find_corpus()

#: Mark for tests that need VEIL-500: they skip with the lookup message when it is absent.
needs_veil = pytest.mark.skipif(CORPUS_DIR is None, reason=missing_corpus_message())


@pytest.fixture(scope="session")
def corpus() -> Corpus:
    if CORPUS_DIR is None:
        pytest.skip(missing_corpus_message())
    return load_corpus(CORPUS_DIR)
