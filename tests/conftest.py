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


@pytest.fixture(scope="session")
def demo_model_file(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    """A model file trained on the bundled demo set by ``envlex train --demo`` (once a session)."""
    import subprocess
    import sys

    work = tmp_path_factory.mktemp("demo-model")
    out = work / "demo-model.json"
    res = subprocess.run(
        [sys.executable, "-m", "envlex", "train", "--demo", "-q", "-o", str(out)],
        cwd=work, capture_output=True, text=True, timeout=600,
    )
    assert res.returncode == 0, res.stderr
    return out
