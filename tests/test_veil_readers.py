"""Malformed VEIL-500 files fail with a FormatError naming the file and line."""

from __future__ import annotations

from pathlib import Path

import pytest

from envlex.errors import FormatError
from envlex.world.veil import read_clauses, read_instenv, read_test_ids

HEADER = "Obj list:  (Robot:) (Kettle:IsGraspable,IsPourable) (Sink:IsPlaceableOn)\n"


def _step(k: int, env: str, instr: str) -> str:
    return f"\n<start step >{k}\n{env}\nInstruction: {instr}\n<end step >{k}\n"


GOOD = (
    HEADER
    + _step(0, "Env: (IsGraspable Kettle),(On Kettle Sink)", "moveto Kettle")
    + _step(1, "Env: (On Kettle Sink),(Near Robot Kettle)", "")
)


def _write(tmp_path: Path, text: str, name: str = "1.instenv") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _error(path: Path) -> FormatError:
    with pytest.raises(FormatError) as info:
        read_instenv(path)
    assert str(path) in str(info.value)
    return info.value


def test_good_file_reads(tmp_path: Path) -> None:
    demo = read_instenv(_write(tmp_path, GOOD))
    assert [str(a) for a in demo.actions] == ["moveto Kettle"]
    assert len(demo.environments) == 2


def test_missing_env_line(tmp_path: Path) -> None:
    text = HEADER + _step(0, "", "moveto Kettle") + _step(1, "Env: (On Kettle Sink)", "")
    err = _error(_write(tmp_path, text))
    assert err.line == 3 and "Env:" in err.message


def test_unbalanced_atom(tmp_path: Path) -> None:
    text = GOOD.replace("(On Kettle Sink),(Near", "(On Kettle Sink,(Near")
    err = _error(_write(tmp_path, text))
    assert err.line == 9 and "unbalanced" in err.message


def test_unbalanced_object_list(tmp_path: Path) -> None:
    err = _error(_write(tmp_path, GOOD.replace("(Sink:IsPlaceableOn)", "(Sink:IsPlaceableOn")))
    assert err.line == 1


def test_unknown_action_name(tmp_path: Path) -> None:
    err = _error(_write(tmp_path, GOOD.replace("moveto Kettle", "teleport Kettle")))
    assert err.line == 5 and "teleport" in err.message


def test_action_names_object_not_in_object_list(tmp_path: Path) -> None:
    err = _error(_write(tmp_path, GOOD.replace("moveto Kettle", "moveto Teapot")))
    assert err.line == 5 and "Teapot" in err.message


def test_keep_with_unknown_target(tmp_path: Path) -> None:
    err = _error(_write(tmp_path, GOOD.replace("moveto Kettle", "keep Kettle On Table_1")))
    assert "Table_1" in err.message


def test_unclosed_step_and_missing_file(tmp_path: Path) -> None:
    err = _error(_write(tmp_path, GOOD.rsplit("<end step", 1)[0]))
    assert "not closed" in err.message
    with pytest.raises(FormatError):
        read_instenv(tmp_path / "absent.instenv")


def test_bad_header(tmp_path: Path) -> None:
    err = _error(_write(tmp_path, "Objects: (Robot:)\n"))
    assert err.line == 1


def test_clauses_errors(tmp_path: Path) -> None:
    good = (
        "entire sentence: , Take pot\n\n<start clause>\nstart env: 0\nend env: 1\nsent: Take pot\n"
        "clause dscr: Take [   pot ]\nverb: Take\n<end clause>\n"
    )
    text, clauses = read_clauses(_write(tmp_path, good, "1.clauses"))
    assert text == "Take pot" and clauses[0].start == 0
    bad = _write(tmp_path, good.replace("start env: 0", "start env: zero"), "2.clauses")
    with pytest.raises(FormatError) as info:
        read_clauses(bad)
    assert str(bad) in str(info.value)
    unclosed = _write(tmp_path, good.replace("<end clause>\n", ""), "3.clauses")
    with pytest.raises(FormatError, match="not closed"):
        read_clauses(unclosed)


def test_test_ids_errors(tmp_path: Path) -> None:
    p = _write(tmp_path, "1\n2\nthree\n", "test_ids.txt")
    with pytest.raises(FormatError) as info:
        read_test_ids(p)
    assert info.value.line == 3


def test_text_and_clauses_without_the_environment(corpus) -> None:  # noqa: ANN001
    """Naming an entry's training clause reads only the example's clauses file."""
    from envlex.errors import InputError
    from envlex.pipeline.models import origin_lookup_for
    from envlex.world.veil import load_corpus

    fresh = load_corpus(corpus.root)
    for ex_id in corpus.train_ids[:5]:
        text, clauses = fresh.text_and_clauses(ex_id)
        assert ex_id not in fresh._cache  # the environment was not read
        assert (text, clauses) == (corpus[ex_id].text, corpus[ex_id].clauses)
        ex = fresh[ex_id]  # read whole: then from what was read
        assert fresh.text_and_clauses(ex_id) == (ex.text, ex.clauses)
    with pytest.raises(InputError):
        fresh.text_and_clauses(max(corpus.all_ids) + 1)
    lookup = origin_lookup_for({"corpus": "veil500"}, str(corpus.root))
    first = corpus.train_ids[0]
    sentence = corpus[first].clauses[0].clause.sentence or corpus[first].text
    named = " ".join(sentence.replace(" ,", ",").split()).strip(" .,")
    assert lookup("train", str(first), 0) == named
    assert lookup("train", str(first), 999) is None
