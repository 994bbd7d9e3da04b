"""Where a trained model comes from: a model file, the training cache, or training now.

:func:`obtain_model` is the one place that turns "some training data" into a model for every
front end: a model file when one is given, else VEIL-500's training texts when the corpus is
found, else the bundled demo set. Trained models are cached on disk (``[cache] models`` and
``[cache] demo_models``) under a hash of the configuration, the code and the split, so only
the first run trains.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from envlex.config import cache_dir
from envlex.errors import InputError
from envlex.language.grounding import Grounder
from envlex.model.components import Components
from envlex.model.loaded import loaded_path, read_loaded, write_loaded
from envlex.model.store import StoredModel, load_model, model_from_document
from envlex.model.train import load_or_train, model_path
from envlex.protocols import Simulator
from envlex.world.demo_set import DEMO_DIR, DemoCorpus, demo_corpus
from envlex.world.veil import Corpus, find_corpus, load_corpus

#: A line of progress for people (the CLI prints it on stderr; ``None``: say nothing).
Note = Callable[[str], None]

#: The training data of a model: VEIL-500 or the demo set.
TrainingCorpus = Corpus | DemoCorpus


@dataclass(frozen=True)
class Obtained:
    """A model ready for use, how it was obtained (for people), and the seconds it took."""

    stored: StoredModel
    how: str
    seconds: float


def training_data(
    corpus_dir: str | None, demo: bool, note: Note | None = None
) -> tuple[TrainingCorpus, dict[str, Any]]:
    """``(corpus, trained_on)``: the data to train on and a description for the model file.

    VEIL-500 when it is found (``corpus_dir`` or the usual lookup) unless ``demo``; else the
    bundled demo set. A ``corpus_dir`` that is not a corpus is an error, not a fallback.
    """
    if not demo:
        root = find_corpus(corpus_dir)
        if root is None and corpus_dir:
            raise InputError(
                f"{corpus_dir}: not a VEIL-500 directory (needs examples/ and test_ids.txt)"
            )
        if root is not None:
            corpus = load_corpus(root)
            return corpus, {"corpus": "veil500", "texts": len(corpus.train_ids)}
        if note:
            note("VEIL-500 not found: training on the bundled demo set instead")
    demo_set = demo_corpus()
    return demo_set, {"corpus": "demo", "texts": len(demo_set.train_ids)}


def model_cache_dir(config: Mapping[str, Any], trained_on: Mapping[str, Any]) -> Path | None:
    """The training cache for this data: the demo's is keyed also by the demo files, which
    change more often than configurations."""
    if trained_on.get("corpus") != "demo":
        return cache_dir(config, "models")
    base = cache_dir(config, "demo_models")
    if base is None:
        return None
    h = hashlib.sha256()
    for p in sorted(DEMO_DIR.glob("*.json")):
        h.update(p.name.encode() + b"\0" + p.read_bytes())
    return base / h.hexdigest()[:12]


def cached_model_path(corpus: TrainingCorpus, config: Mapping[str, Any], directory: Path) -> Path:
    """The file :func:`envlex.model.train.load_or_train` reads and writes for ``config``."""
    path = model_path(corpus, dict(config), directory)
    assert path is not None  # a directory was given
    return path


def train_stored(
    corpus: TrainingCorpus,
    trained_on: Mapping[str, Any],
    config: Mapping[str, Any],
    *,
    cache: bool = True,
    progress: bool = False,
    simulator: Simulator | None = None,
) -> tuple[StoredModel, bool]:
    """Train (or read from the cache) a model on ``corpus``: ``(StoredModel, from_cache)``."""
    directory = model_cache_dir(config, trained_on) if cache else None
    cached = directory is not None and cached_model_path(corpus, config, directory).is_file()

    def components(grounder: Grounder) -> Components:
        sim = simulator
        if sim is None:
            from envlex.world.simulator import default_simulator

            sim = default_simulator()
        # the planner is used only by the training option gold = "outcome"; passing it keeps
        # the cached model the same whichever command trained it
        from envlex.planning.planners import make_planner

        return Components(
            grounder=grounder, planner=make_planner(None, dict(config)), simulator=sim
        )

    model, grounder = load_or_train(
        corpus, dict(config), components, cache_dir=directory, progress=progress
    )
    return StoredModel(model, grounder, dict(trained_on), ""), cached


def has_loaded_form(model_path: str | Path, config: Mapping[str, Any]) -> bool:
    """Whether ``[cache] model_files`` keeps the loaded form of the model file (which was
    checked when it was kept there)."""
    kept = cache_dir(config, "model_files")
    where = loaded_path(model_path, kept) if kept else None
    return where is not None and where.is_file()


def obtain_model(
    model_path: str | Path | None,
    config: Mapping[str, Any],
    *,
    corpus_dir: str | None = None,
    progress: bool = False,
    simulator: Simulator | None = None,
    note: Note | None = None,
    document: Mapping[str, Any] | None = None,
) -> Obtained:
    """The model of ``model_path`` (built from ``document`` when that file was read and
    checked already; its loaded form from ``[cache] model_files`` when kept there), else one
    trained on what is found (cached)."""
    start = time.perf_counter()
    if model_path:
        kept = cache_dir(config, "model_files")
        stored = read_loaded(model_path, kept) if kept and document is None else None
        if stored is None:
            stored = (
                load_model(model_path)
                if document is None
                else model_from_document(document, model_path)
            )
            if kept:
                write_loaded(stored, model_path, kept)
        return Obtained(stored, f"model file {model_path}", time.perf_counter() - start)
    corpus, trained_on = training_data(corpus_dir, demo=False, note=note)
    if note:
        note(
            f"training on {trained_on['corpus']} ({trained_on['texts']} texts) "
            "or reading the training cache"
        )
    stored, cached = train_stored(
        corpus, trained_on, config, progress=progress, simulator=simulator
    )
    how = "read from the training cache" if cached else "trained now and cached"
    return Obtained(stored, how, time.perf_counter() - start)


def corpus_model(
    corpus: Corpus,
    config: Mapping[str, Any],
    *,
    cache: bool = True,
    progress: bool = False,
    simulator: Simulator | None = None,
) -> StoredModel:
    """The model of VEIL-500's training texts (from the training cache when there)."""
    stored, _ = train_stored(
        corpus,
        {"corpus": "veil500", "texts": len(corpus.train_ids)},
        config,
        cache=cache,
        progress=progress,
        simulator=simulator,
    )
    return stored


def origin_lookup_for(
    trained_on: Mapping[str, Any], corpus_dir: str | None = None
) -> Callable[[str, str, int], str | None]:
    """A function naming the training clause an entry came from (its sentence).

    The corpus is read on the first lookup only; naming an origin is a courtesy, so a corpus
    that cannot be read gives ``None`` rather than an error.
    """
    loaded: dict[str, TrainingCorpus | None] = {}

    def data() -> TrainingCorpus | None:
        if "corpus" not in loaded:
            try:
                if trained_on.get("corpus") == "demo":
                    loaded["corpus"] = demo_corpus()
                else:
                    root = find_corpus(corpus_dir)
                    loaded["corpus"] = load_corpus(root) if root else None
            except (InputError, OSError):
                loaded["corpus"] = None
        return loaded["corpus"]

    def lookup(kind: str, ex_id: str, clause_no: int) -> str | None:
        corpus = data() if kind == "train" and ex_id.isdigit() else None
        if corpus is None:
            return None
        try:
            text, clauses = corpus.text_and_clauses(int(ex_id))
            sent = clauses[clause_no].clause.sentence or text
        except (InputError, IndexError, KeyError, OSError):
            return None
        return " ".join(sent.replace(" ,", ",").split()).strip(" .,") or None

    return lookup
