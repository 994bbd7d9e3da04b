"""The world model: atoms, literals, immutable environments."""

from __future__ import annotations

import pytest

from envlex.world.action import Action
from envlex.world.environment import Atom, Environment, Literal, ObjectInfo, atom, category_of


def _env() -> Environment:
    objs = [
        ObjectInfo("Cup_1", frozenset({"IsGraspable"})),
        ObjectInfo("Table_1"),
        ObjectInfo("Robot"),
    ]
    return Environment.make(objs, [atom("On", "Cup_1", "Table_1"), atom("IsGraspable", "Cup_1")])


def test_atom_parse_and_str_round_trip() -> None:
    a = Atom.parse("(state Tv_1 IsOn)")
    assert a == atom("state", "Tv_1", "IsOn")
    assert str(a) == "(state Tv_1 IsOn)"
    assert a.objects == ("Tv_1",)
    with pytest.raises(ValueError):
        Atom.parse("(On Cup")


def test_make_keeps_only_fluents_and_sorts_objects() -> None:
    env = _env()
    assert env.atoms == {atom("On", "Cup_1", "Table_1")}
    assert env.names == ("Cup_1", "Robot", "Table_1")
    assert env.has("Cup_1", "IsGraspable") and not env.has("Table_1", "IsGraspable")


def test_apply_is_pure_and_diff_inverts_it() -> None:
    env = _env()
    grasp = atom("Grasping", "Robot", "Cup_1")
    on = atom("On", "Cup_1", "Table_1")
    after = env.apply(added=[grasp], removed=[on])
    assert on in env and grasp not in env  # the original is untouched
    assert after.diff(env) == (frozenset({on}), frozenset({grasp}))
    assert env.diff(after) == (frozenset({grasp}), frozenset({on}))
    assert env.changed(after) == {grasp, on}
    assert hash(env.apply()) == hash(env) and env.apply() == env


def test_literals_hold() -> None:
    env = _env()
    on = Literal(atom("On", "Cup_1", "Table_1"))
    assert env.holds([on]) and not env.holds([on.negate()])
    assert str(on.negate()) == "!(On Cup_1 Table_1)"


def test_category_and_action_parsing() -> None:
    assert category_of("StoveFire_2") == "StoveFire"
    assert category_of("Tv_1PowerButton") == "TvPowerButton"
    act = Action.parse("keep Kettle On Sink")
    assert act.objects == ("Kettle", "Sink") and str(act) == "keep Kettle On Sink"
    with pytest.raises(ValueError, match="unknown action name"):
        Action.parse("teleport Kettle")


def test_atoms_and_literals_survive_pickling_into_another_process() -> None:
    """Hashes are cached per object: a pickled atom must rehash in a process whose string
    hashes differ (another PYTHONHASHSEED), or sets of atoms would silently miss."""
    import os
    import pickle
    import subprocess
    import sys

    lit = Literal(atom("On", "Cup_1", "Table_1"), False)
    blob = pickle.dumps(frozenset({lit, lit.atom}))
    script = (
        "import pickle, sys\n"
        "from envlex.world.environment import Atom, Literal\n"
        "s = pickle.loads(sys.stdin.buffer.read())\n"
        "a = Atom('On', ('Cup_1', 'Table_1'))\n"
        "print(a in s, Literal(a, False) in s, Literal(a) in s)\n"
    )
    for seed in ("1", "2"):
        run = subprocess.run(
            [sys.executable, "-c", script],
            input=blob,
            capture_output=True,
            env={**os.environ, "PYTHONHASHSEED": seed},
        )
        assert run.returncode == 0, run.stderr
        assert run.stdout.decode().split() == ["True", "True", "False"]


def test_equality_and_order_of_atoms_and_literals() -> None:
    a, b = atom("On", "Cup_1", "Table_1"), atom("On", "Cup_1", "Table_1")
    assert a == b and hash(a) == hash(b) and a is not b
    assert a != atom("On", "Cup_1", "Sink_1") and a != atom("In", "Cup_1", "Table_1")
    assert Literal(a) == Literal(b) and Literal(a) != Literal(a, False)
    assert a != ("On", ("Cup_1", "Table_1")) and Literal(a) != a
    assert sorted([atom("On", "B"), atom("In", "Z"), atom("On", "A")]) == [
        atom("In", "Z"), atom("On", "A"), atom("On", "B")]
