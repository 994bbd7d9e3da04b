"""``envlex train -o model.json [--corpus DIR | --demo]``: train once, save, reuse in ``run``.

Also the one place that turns "some training data" into a model for the other commands
(:func:`obtain_model`): a model file when given, else VEIL-500's training texts when the
corpus is found, else the bundled demo set; trained models are cached on disk by a hash of
the configuration, so ``envlex run`` trains only the first time.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from envlex.config import load_config
from envlex.errors import InputError

NAME = "train"

#: Where trained models are cached (relative to the working directory, like the plan cache).
CORPUS_CACHE = ".cache/model"
DEMO_CACHE = ".cache/model-demo"


def _note(msg: str, quiet: bool) -> None:
    if not quiet:
        print(f"envlex: {msg}", file=sys.stderr)


def training_data(
    corpus_dir: str | None, demo: bool, quiet: bool = False
) -> tuple[Any, dict[str, Any]]:
    """``(corpus, trained_on)``: the data to train on and a description for the model file."""
    from envlex.world.veil import find_corpus, load_corpus

    if not demo:
        root = find_corpus(corpus_dir)
        if root is None and corpus_dir:
            raise InputError(
                f"{corpus_dir}: not a VEIL-500 directory (needs examples/ and test_ids.txt)"
            )
        if root is not None:
            corpus = load_corpus(root)
            return corpus, {"corpus": "veil500", "texts": len(corpus.train_ids)}
        _note("VEIL-500 not found: training on the bundled demo set instead", quiet)
    from envlex.demo import demo_corpus

    corpus = demo_corpus()
    return corpus, {"corpus": "demo", "texts": len(corpus.train_ids)}


def components_factory(planner: Any = None, simulator: Any = None) -> Callable[[Any], Any]:
    """``grounder -> Components`` for training and inference."""

    def make(grounder: Any) -> Any:
        from envlex.model.inference import Components

        sim = simulator
        if sim is None:
            from envlex.world.simulator import default_simulator

            sim = default_simulator()
        return Components(grounder=grounder, planner=planner, simulator=sim)

    return make


def cache_path(corpus: Any, config: dict[str, Any], cache_dir: str) -> Path:
    """The file :func:`envlex.model.train.load_or_train` reads and writes for ``config``."""
    from envlex.model.train import model_path

    path = model_path(corpus, config, cache_dir)
    assert path is not None
    return path


def demo_cache_dir() -> str:
    """The demo's model cache: keyed also by the demo files, which change more than configs."""
    import hashlib

    from envlex.demo import DEMO_DIR

    h = hashlib.sha256()
    for p in sorted(DEMO_DIR.glob("*.json")):
        h.update(p.name.encode() + b"\0" + p.read_bytes())
    return f"{DEMO_CACHE}/{h.hexdigest()[:12]}"


def train_stored(
    corpus: Any,
    trained_on: dict[str, Any],
    config: dict[str, Any],
    *,
    cache: bool = True,
    quiet: bool = False,
    simulator: Any = None,
) -> tuple[Any, bool]:
    """Train (or read from the cache) a model on ``corpus``: ``(StoredModel, from_cache)``."""
    from envlex.model.store import StoredModel
    from envlex.model.train import load_or_train

    cache_dir = demo_cache_dir() if trained_on.get("corpus") == "demo" else CORPUS_CACHE
    cached = cache and cache_path(corpus, config, cache_dir).is_file()
    from envlex.planning.planners import make_planner

    # the planner is needed only by the training option gold = "outcome"; passing it keeps the
    # cached model the same whichever command trained it
    model, grounder = load_or_train(
        corpus,
        config,
        components_factory(make_planner(None, config), simulator),
        cache_dir=cache_dir if cache else None,
        progress=not quiet,
    )
    return StoredModel(model, grounder, dict(trained_on), ""), cached


def obtain_model(
    model_path: str | None,
    config: dict[str, Any],
    *,
    corpus_dir: str | None = None,
    quiet: bool = False,
    simulator: Any = None,
    log: Callable[[str], None] | None = None,
) -> tuple[Any, str, float]:
    """``(StoredModel, how, seconds)``: from ``model_path``, else trained on what is found."""
    from envlex.model.store import load_model

    start = time.perf_counter()
    if model_path:
        stored = load_model(model_path)
        return stored, f"model file {model_path}", time.perf_counter() - start
    corpus, trained_on = training_data(corpus_dir, demo=False, quiet=quiet)
    if log:
        log(
            f"training on {trained_on['corpus']} ({trained_on['texts']} texts) "
            "or reading the training cache"
        )
    stored, cached = train_stored(corpus, trained_on, config, quiet=quiet, simulator=simulator)
    how = "read from the training cache" if cached else "trained now and cached"
    return stored, how, time.perf_counter() - start


# --------------------------------------------------------------------------- command


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        NAME,
        help="train the model and save it as a JSON file",
        description="Train the lexicon, feature statistics, grounder and CRF weights, and save "
        "them as one versioned JSON file that `envlex run --model FILE` loads. Trains on the "
        "VEIL-500 training texts (378) when the corpus is found, else on the bundled demo set.",
    )
    p.add_argument("-o", "--output", required=True, metavar="FILE", help="model file to write")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--corpus", metavar="DIR", help="VEIL-500 directory (default: looked up)")
    src.add_argument("--demo", action="store_true", help="train on the bundled demo set")
    p.add_argument("--fresh", action="store_true", help="ignore the training cache and retrain")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar or notes")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from envlex.model.store import save_model

    config = load_config(getattr(args, "config", None))
    out = Path(args.output)
    if out.is_dir():
        raise InputError(f"{out}: is a directory; give a file name such as model.json")
    start = time.perf_counter()
    corpus, trained_on = training_data(args.corpus, args.demo, args.quiet)
    _note(f"training on {trained_on['corpus']}: {trained_on['texts']} texts", args.quiet)
    stored, cached = train_stored(
        corpus, trained_on, config, cache=not args.fresh, quiet=args.quiet
    )
    save_model(stored.model, stored.grounder, out, trained_on)
    meta = getattr(stored.model, "meta", {}) or {}
    secs = time.perf_counter() - start
    print(
        f"wrote {out} ({out.stat().st_size / 1024:.0f} kB): {stored.description}; "
        f"fit {meta.get('fit_texts', '?')} / tune {meta.get('tune_texts', '?')} texts; "
        f"{'from the training cache, ' if cached else ''}{secs:.1f} s"
    )
    return 0
