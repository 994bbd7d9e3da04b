"""A model file's loaded form (``[cache] model_files``): kept after the first read, served to
the next run of the same file only, and the same model as the JSON gives."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

import envlex.pipeline.core as core
from envlex.config import PROJECT_ROOT, load_config
from envlex.errors import FormatError
from envlex.model.loaded import loaded_path, read_loaded
from envlex.pipeline import Pipeline, report_json
from envlex.world.envfile import read_environment_file

ENV_FILE = PROJECT_ROOT / "data" / "demo" / "env-flat.json"
TEXT = "take the mug from the counter and put it on the snack table"


def _config(tmp_path: Path, kept: str | None) -> dict:
    cfg = tmp_path / "envlex.toml"
    text = f'[planner]\ncache_dir = "{tmp_path / "plans"}"\n'
    if kept is not None:
        text += f'[cache]\nmodel_files = "{kept}"\n'
    cfg.write_text(text, encoding="utf-8")
    return load_config(cfg)


def _report(config: dict, model: Path) -> dict:
    pipe = Pipeline.from_config(config, model=model)
    rep = report_json(pipe.run(TEXT, read_environment_file(ENV_FILE)))
    return {k: v for k, v in rep.items() if k not in ("timings", "planner_stats")}


def test_the_loaded_form_is_kept_and_gives_the_same_run(demo_model_file, tmp_path) -> None:
    model = tmp_path / "model.json"
    shutil.copy(demo_model_file, model)
    kept = tmp_path / "loaded"
    config = _config(tmp_path, str(kept))
    assert read_loaded(model, kept) is None
    first = _report(config, model)  # from the JSON: the loaded form is written
    stored = read_loaded(model, kept)
    assert stored is not None and stored.path == str(model)
    assert stored.model.stats._overlap is not None  # the overlap index came with it
    ranker = stored.model.ranker
    if ranker is not None:  # and the sparse ranker's name index
        assert "index" in vars(ranker) and "verbs" in vars(ranker)
    assert _report(config, model) == first  # from the loaded form
    assert _report(_config(tmp_path, ""), model) == first  # no cache at all


def test_a_run_with_a_loaded_form_does_not_read_the_json(demo_model_file, tmp_path, monkeypatch):
    model = tmp_path / "model.json"
    shutil.copy(demo_model_file, model)
    config = _config(tmp_path, str(tmp_path / "loaded"))
    _report(config, model)

    def no_json(path):  # noqa: ANN001, ANN202
        raise AssertionError(f"{path} was read again")

    monkeypatch.setattr(core, "read_document", no_json)
    monkeypatch.setattr("envlex.pipeline.models.load_model", no_json)
    _report(config, model)


def test_another_file_or_a_bad_loaded_form_goes_back_to_the_json(demo_model_file, tmp_path):
    model = tmp_path / "model.json"
    shutil.copy(demo_model_file, model)
    kept = tmp_path / "loaded"
    config = _config(tmp_path, str(kept))
    first = _report(config, model)
    before = loaded_path(model, kept)
    # the same model in another layout is another file: its own loaded form
    doc = json.loads(model.read_text(encoding="utf-8"))
    model.write_text(json.dumps(doc, indent=1), encoding="utf-8")
    assert loaded_path(model, kept) != before
    assert read_loaded(model, kept) is None
    assert _report(config, model) == first
    # a loaded form that does not unpickle is rebuilt from the JSON
    where = loaded_path(model, kept)
    assert where is not None and where.is_file()
    where.write_bytes(b"not a pickle")
    assert read_loaded(model, kept) is None
    assert _report(config, model) == first
    assert read_loaded(model, kept) is not None


def test_a_bad_model_file_is_never_kept(tmp_path) -> None:
    model = tmp_path / "model.json"
    model.write_text('{"format": "envlex-model", "version": 999}', encoding="utf-8")
    kept = tmp_path / "loaded"
    with pytest.raises(FormatError, match="version 999"):
        Pipeline.from_config(_config(tmp_path, str(kept)), model=model)
    assert not kept.exists()


def test_a_model_that_does_not_pickle_is_run_from_the_json(demo_model_file, tmp_path, monkeypatch):
    import envlex.model.loaded as loaded

    model = tmp_path / "model.json"
    shutil.copy(demo_model_file, model)
    kept = tmp_path / "loaded"

    def refuse(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        raise TypeError("cannot pickle '_thread.lock' object")

    monkeypatch.setattr(loaded.pickle, "dumps", refuse)
    first = _report(_config(tmp_path, str(kept)), model)
    assert read_loaded(model, kept) is None and first["exit_status"] == 0


def test_the_directory_keeps_only_the_loaded_forms_used_last(demo_model_file, tmp_path) -> None:
    """Writing a loaded form removes all but the KEEP used last (stale ones from older code
    pile up otherwise); reading one counts as using it."""
    import os

    from envlex.model.loaded import KEEP, prune

    model = tmp_path / "model.json"
    shutil.copy(demo_model_file, model)
    kept = tmp_path / "loaded"
    kept.mkdir()
    old = [kept / f"model-{i:032x}.pickle" for i in range(KEEP + 2)]
    for i, p in enumerate(old):
        p.write_bytes(b"stale")
        os.utime(p, (1_000_000 + i, 1_000_000 + i))  # old[0] used longest ago
    _report(_config(tmp_path, str(kept)), model)  # writes this file's loaded form
    left = set(kept.glob("model-*.pickle"))
    assert len(left) == KEEP and loaded_path(model, kept) in left
    assert left - {loaded_path(model, kept)} == set(old[-(KEEP - 1) :])
    # a read marks the form used: it outlives forms written after it
    os.utime(loaded_path(model, kept), (1_000_000, 1_000_000))
    assert read_loaded(model, kept) is not None
    assert loaded_path(model, kept) not in prune(kept, 1)
    assert list(kept.glob("model-*.pickle")) == [loaded_path(model, kept)]
