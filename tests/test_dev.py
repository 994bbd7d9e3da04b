"""The development evaluation's folds and the text-by-text comparison of two dev runs."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from envlex.cli import main
from envlex.model.dev import dev_folds, dev_split, paired_difference, standard_error
from envlex.world.veil import tuning_split


def test_one_fold_is_the_single_dev_split() -> None:
    ids = list(range(100))
    assert dev_folds(ids, 13) == [dev_split(ids, 13)]
    with pytest.raises(ValueError, match="at least 1"):
        dev_folds(ids, 13, 0)


def test_folds_score_every_fit_text_once_and_never_a_tuning_text() -> None:
    ids = list(range(0, 300, 3))
    fit, tune = tuning_split(ids, 13)
    folds = dev_folds(ids, 13, 4)
    assert len(folds) == 4
    devs = [set(dev) for _, dev, _ in folds]
    assert sorted(i for d in devs for i in d) == sorted(fit)  # a partition of the fit part
    assert max(map(len, devs)) - min(map(len, devs)) <= 1
    for f, dev, t in folds:
        assert t == tune and set(f).isdisjoint(dev) and set(f) | set(dev) == set(fit)
        assert list(f) == sorted(f) and list(dev) == sorted(dev)
    assert dev_folds(ids, 13, 4) == folds and dev_folds(ids, 14, 4) != folds  # seeded


def test_standard_error_of_the_mean() -> None:
    assert standard_error([]) == 0.0 and standard_error([3.0]) == 0.0
    xs = [1.0, 2.0, 3.0, 4.0]
    sd = math.sqrt(sum((x - 2.5) ** 2 for x in xs) / 3)
    assert standard_error(xs) == pytest.approx(sd / 2)


def _rows(*scores: tuple[int, float, float]) -> list[dict[str, float]]:
    return [{"example": i, "ied": a, "end": b} for i, a, b in scores]


def test_paired_difference_compares_the_texts_both_runs_scored() -> None:
    base = _rows((1, 10.0, 20.0), (2, 30.0, 40.0), (3, 50.0, 50.0))
    other = _rows((2, 40.0, 40.0), (1, 10.0, 10.0), (4, 0.0, 0.0))
    d = paired_difference(base, other)
    assert d["texts"] == 2  # texts 1 and 2; 3 and 4 were scored by one run only
    assert d["ied"] == 5.0 and d["ied_se"] == 5.0 and (d["ied_up"], d["ied_down"]) == (1, 0)
    assert d["end"] == -5.0 and (d["end_up"], d["end_down"]) == (0, 1)
    with pytest.raises(ValueError, match="no text in common"):
        paired_difference(base, _rows((9, 1.0, 1.0)))


def test_predict_compare_reads_two_saved_dev_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text(json.dumps({"summary": {"ied": 20.0}, "texts": _rows((1, 20.0, 30.0))}))
    b.write_text(json.dumps({"summary": {"ied": 22.0}, "texts": _rows((1, 22.0, 27.0))}))
    assert main(["predict", "--compare", str(a), str(b), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["difference"]["ied"] == 2.0 and out["difference"]["end"] == -3.0
    assert out["base"] == {"ied": 20.0} and out["other"] == {"ied": 22.0}
    assert main(["predict", "--compare", str(a), str(b)]) == 0
    assert "ied: 2.0" in capsys.readouterr().out.splitlines()


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("{", "not JSON"),
        ("[1, 2]", "is not the output of envlex predict --dev --json"),
        ('{"texts": [{"example": 1}]}', "is not the output of envlex predict --dev --json"),
        ('{"texts": [{"example": 1, "ied": null, "end": 2}]}', "is not the output of envlex"),
        ('{"texts": [{"example": 5, "ied": 1, "end": 1}]}', "no text in common"),
    ],
)
def test_predict_compare_refuses_what_is_not_a_dev_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str, message: str
) -> None:
    good, bad = tmp_path / "good.json", tmp_path / "bad.json"
    good.write_text(json.dumps({"texts": _rows((1, 20.0, 30.0))}))
    bad.write_text(content)
    assert main(["predict", "--compare", str(good), str(bad)]) != 0
    assert message in capsys.readouterr().err
    assert main(["predict", "--compare", str(good), str(tmp_path / "missing.json")]) != 0
    assert "no such file" in capsys.readouterr().err


def test_folds_need_the_dev_evaluation(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["predict", "--all", "--folds", "3"]) != 0
    assert "--folds goes with --dev" in capsys.readouterr().err
    assert main(["predict", "--dev", "--folds", "0"]) != 0
    assert "--folds must be at least 1" in capsys.readouterr().err


def test_predict_dev_scores_each_fold_with_its_own_model() -> None:
    """On the bundled demo set (the real planner), without the sparse ranker for speed."""
    from envlex.config import load_config
    from envlex.pipeline.predict import predict_dev
    from envlex.world.demo_set import demo_corpus

    corpus = demo_corpus()
    config = load_config(None)
    config["model"] = {**config.get("model", {}), "ranker": False}
    doc = predict_dev(corpus, config, folds=2, cache=False, limit=1)
    folds = dev_folds(corpus.train_ids, int(config.get("seed", 13)), 2)
    assert [t["example"] for t in doc["texts"]] == [dev[0] for _, dev, _ in folds]
    assert doc["summary"]["folds"] == 2 and doc["summary"]["texts"] == 2
    assert [f["texts"] for f in doc["folds"]] == [1, 1]
    assert all(f["lexicon_entries"] > 0 and f["train_seconds"] >= 0 for f in doc["folds"])
    assert "ied_se" in doc["summary"] and "train_seconds" not in doc["summary"]
