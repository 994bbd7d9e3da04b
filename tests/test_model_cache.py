"""The trained-model cache: keyed by the corpus split, never reused for another split."""

from __future__ import annotations

import json

from envlex.model import train as train_mod
from envlex.model.train import corpus_split, model_key, train_cached
from envlex.world.veil import tuning_split


def test_key_covers_the_split() -> None:
    a = corpus_split([1, 2, 3], [4], [9])
    assert model_key({}, 13, split=a) == model_key({}, 13, split=corpus_split([3, 2, 1], [4], [9]))
    assert model_key({}, 13, split=a) != model_key({}, 13, split=corpus_split([1, 2], [3, 4], [9]))
    assert model_key({}, 13, split=a) != model_key({}, 13, split=corpus_split([1, 2, 3], [4], [8]))


def test_cached_model_with_another_split_is_retrained(tmp_path, monkeypatch) -> None:  # noqa: ANN001
    from envlex.model.components import Components
    from envlex.world.demo_set import demo_corpus

    corpus = demo_corpus()
    calls = []
    real = train_mod.train_model

    def counting(*args, **kwargs):  # type: ignore[no-untyped-def]
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(train_mod, "train_model", counting)
    fit, tune = tuning_split(corpus.train_ids, 13)
    path = tmp_path / "model.json"

    def factory(g):  # type: ignore[no-untyped-def]
        return Components(g, None, None)

    model, _ = train_cached(corpus, fit, tune, {}, factory, path)
    assert model.meta["split"] == corpus_split(fit, tune, corpus.test_ids)
    train_cached(corpus, fit, tune, {}, factory, path)
    assert len(calls) == 1  # read from the cache
    data = json.loads(path.read_text())
    data["model"]["meta"]["split"]["tune"] = data["model"]["meta"]["split"]["tune"][:-1]
    path.write_text(json.dumps(data))
    again, _ = train_cached(corpus, fit, tune, {}, factory, path)
    assert len(calls) == 2  # the stored split differs: retrained, not reused
    assert again.meta["split"] == corpus_split(fit, tune, corpus.test_ids)
