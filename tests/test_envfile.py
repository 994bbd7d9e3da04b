"""The environment JSON format: round trip, every class of bad input, and the other sources."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import needs_veil

from envlex.errors import FormatError, InputError
from envlex.world.envfile import (
    environment_from_json,
    environment_to_json,
    load_environment,
    read_environment_file,
    write_environment_file,
)
from envlex.world.environment import ROBOT, atom

GOOD = {
    "objects": [
        {
            "name": "Mug_1",
            "category": "Mug",
            "affordances": ["IsGraspable", "IsPourable"],
            "states": ["Coffee"],
        },
        {"name": "Table_1", "affordances": ["IsPlaceableOn"]},
        "Light_1",
    ],
    "relations": [["On", "Mug_1", "Table_1"], "(Near Robot Table_1)"],
}


def _write(tmp_path: Path, doc: object, name: str = "env.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(doc) if not isinstance(doc, str) else doc, encoding="utf-8")
    return p


def _error(tmp_path: Path, doc: object) -> str:
    with pytest.raises(FormatError) as info:
        read_environment_file(_write(tmp_path, doc))
    return str(info.value)


def test_good_file_builds_the_environment(tmp_path: Path) -> None:
    env = read_environment_file(_write(tmp_path, GOOD))
    assert set(env.names) == {"Mug_1", "Table_1", "Light_1", ROBOT}
    assert env.has("Mug_1", "IsPourable") and not env.has("Table_1", "IsGraspable")
    assert atom("state", "Mug_1", "Coffee") in env
    assert atom("On", "Mug_1", "Table_1") in env
    assert atom("Near", "Robot", "Table_1") in env
    assert len(env.atoms) == 3


def test_round_trip(tmp_path: Path) -> None:
    env = environment_from_json(GOOD)
    out = tmp_path / "out.json"
    write_environment_file(env, out)
    back = read_environment_file(out)
    assert back == env
    affs = {o.name: o.affordances for o in env.objects}
    assert {o.name: o.affordances for o in back.objects} == affs
    assert environment_to_json(back) == environment_to_json(env)


@pytest.mark.parametrize(
    ("mutate", "needles"),
    [
        (
            lambda d: d["objects"][0]["affordances"].append("IsGrabbable"),
            [
                "objects[0] (Mug_1).affordances[2]",
                "unknown affordance 'IsGrabbable'",
                "IsGraspable",
            ],
        ),
        (
            lambda d: d["relations"].append(["On", "Cup_9", "Table_1"]),
            ["relations[2][1]", "'Cup_9'", "not in 'objects'"],
        ),
        (
            lambda d: d["objects"].append({"name": "Mug_1"}),
            ["objects[3].name", "duplicate name 'Mug_1'", "objects[0]"],
        ),
        (
            lambda d: d["relations"].append(["Above", "Mug_1", "Table_1"]),
            ["relations[2]", "unknown predicate 'Above'"],
        ),
        (
            lambda d: d["relations"].append(["on", "Mug_1", "Table_1"]),
            ["relations[2]", "unknown predicate 'on'", "did you mean 'On'"],
        ),
        (
            lambda d: d["relations"].append(["On", "Mug_1"]),
            ["relations[2]", "On takes 2 arguments, got 1"],
        ),
        (
            lambda d: d["objects"][0].update(category="Cup"),
            ["objects[0] (Mug_1).category", "'Cup'", "'Mug'"],
        ),
        (lambda d: d["objects"][0].update(colour="red"), ["objects[0]", "unknown field 'colour'"]),
        (
            lambda d: d["objects"][1].update(name="2nd table"),
            ["objects[1].name", "not a valid name"],
        ),
        (lambda d: d.update(version=7), ["version", "7"]),
        (lambda d: d.update(objects=[]), ["objects", "missing or empty"]),
        (lambda d: d["relations"].append(42), ["relations[2]", "must be a list"]),
        (lambda d: d["relations"].append("(On Mug_1 Table_1"), ["relations[2]", "not an atom"]),
    ],
)
def test_bad_input_names_the_field(tmp_path: Path, mutate, needles: list[str]) -> None:
    doc = json.loads(json.dumps(GOOD))
    mutate(doc)
    msg = _error(tmp_path, doc)
    assert msg.startswith(str(tmp_path / "env.json"))
    for needle in needles:
        assert needle in msg, (needle, msg)


def test_invalid_json_names_the_line(tmp_path: Path) -> None:
    msg = _error(tmp_path, '{\n  "objects": [\n    {"name": "Mug_1",}\n  ]\n}\n')
    assert "env.json:3: invalid JSON" in msg


def test_missing_file_is_an_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such environment file"):
        load_environment(tmp_path / "absent.json")


def test_demo_environments_are_valid() -> None:
    from envlex.config import PROJECT_ROOT

    files = sorted((PROJECT_ROOT / "data" / "demo").glob("*.json"))
    envs = [p for p in files if p.name.startswith("env")]
    assert envs, "data/demo holds no environment file"
    for p in envs:
        env = read_environment_file(p)
        assert len(env.objects) >= 10


@needs_veil
def test_instenv_and_example_give_the_first_step(corpus) -> None:
    ex = corpus[corpus.train_ids[0]]
    path = corpus.root / "examples" / f"{ex.id}.instenv"
    assert load_environment(path) == ex.demo.initial
    assert load_environment(f"example:{ex.id}", corpus.root) == ex.demo.initial
    # A corpus environment survives the JSON format unchanged.
    assert environment_from_json(environment_to_json(ex.demo.initial)) == ex.demo.initial
