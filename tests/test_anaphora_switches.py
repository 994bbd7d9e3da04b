"""An anaphor of a clause that switches something on or off reads only things with a knob or
button (``[envlex] anaphora_switches``, :func:`envlex.model.recency.switchable`)."""

from __future__ import annotations

from pathlib import Path

from envlex.config import PROJECT_ROOT, load_config
from envlex.language.grounding import Grounder, GroundingContext
from envlex.model.envlex_parts import ABLATIONS, EnvlexParts
from envlex.model.recency import switchable
from envlex.pipeline import Pipeline
from envlex.world.envfile import read_environment_file
from envlex.world.environment import Environment, atom
from envlex.world.instruction import Clause, Description

IT = Description("it", "it")
TEXT = "put the mug in the microwave and turn it on"


def home() -> Environment:
    return read_environment_file(PROJECT_ROOT / "data" / "demo" / "env-home.json")


def holding_the_mug() -> Environment:
    env = home()
    return env.with_atoms(env.atoms - {atom("On", "Mug_1", "Counter_1")}
                          | {atom("Grasping", "Robot", "Mug_1")})  # fmt: skip


def turn(particles: tuple[str, ...], *descs: Description) -> Clause:
    return Clause("turn", descs, (), "turn it " + " ".join(particles), particles=particles)


def test_an_on_clause_reads_what_has_a_knob_or_a_button() -> None:
    env = holding_the_mug()
    recent = ("Mug_1", "Mug_1", "Microwave")
    assert switchable(turn(("on",), IT), env, recent) == {"Microwave"}
    # the tap's knob counts, a door does not make a thing switchable
    assert switchable(turn(("off",), IT), env, ("SinkKnob", "BagOfChips_1")) == {"SinkKnob"}


def test_other_clauses_and_homes_without_one_leave_the_anaphor_alone() -> None:
    env = holding_the_mug()
    recent = ("Mug_1", "Microwave")
    assert switchable(turn((), IT), env, recent) == frozenset()  # no particle
    assert switchable(turn(("up",), IT), env, recent) == frozenset()
    mug = Description("mug", "mug")
    assert switchable(turn(("on",), mug), env, recent) == frozenset()  # no anaphor
    assert switchable(turn(("on",), IT), env, ("Mug_1", "Plate_1")) == frozenset()


def test_the_grounder_reads_only_the_objects_the_context_allows() -> None:
    env = holding_the_mug()
    g = Grounder.untrained()
    ctx = GroundingContext(("Mug_1", "Mug_1", "Microwave"))
    assert g.best(IT, env, ctx) == "Mug_1"  # held, and touched as late as the microwave
    only = GroundingContext(ctx.recent, frozenset({"Microwave"}))
    assert g.best(IT, env, only) == "Microwave"
    assert g.rho(IT, "Mug_1", env, only) == 0.0
    # a noun is not an anaphor: the restriction does not apply to it
    mug = Description("mug", "mug")
    assert g.best(mug, env, only) == "Mug_1"


def test_the_envlex_system_turns_on_the_microwave_the_mug_went_into(
    demo_model_file: Path,
) -> None:
    assert EnvlexParts().anaphora_switches and ABLATIONS["envlex-switches"] == "anaphora_switches"
    rep = Pipeline.from_config(model=demo_model_file).run(TEXT, home())
    put, turn_on = rep.clauses
    assert turn_on.trace.extra["grounding"] == ["Microwave"], turn_on.trace
    assert "press MicrowaveButton" in turn_on.trace.plan
    off = dict(load_config())
    off["envlex"] = {**off.get("envlex", {}), "anaphora_switches": False}
    pipe = Pipeline.from_config(off, model=demo_model_file)
    assert not pipe.system().config.anaphora_switches
    # without the part the held mug is what "it" reads
    assert pipe.run(TEXT, home()).clauses[1].trace.extra["grounding"] == ["Mug_1"]
