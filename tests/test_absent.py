"""A clause about a kind of thing the home lacks ("grab the remote" with no remote) is not
carried out by the envlex system: it says so instead of moving what the text never names."""

from __future__ import annotations

from pathlib import Path

from envlex.config import PROJECT_ROOT, load_config
from envlex.language.alignment import WordAlignment
from envlex.language.grounding import Grounder
from envlex.model.envlex_system import AbsentObject
from envlex.pipeline import Pipeline
from envlex.world.envfile import read_environment_file
from envlex.world.environment import Environment, ObjectInfo, atom
from envlex.world.instruction import Clause, Description

FLAT = PROJECT_ROOT / "data" / "demo" / "env-flat.json"

#: A grounder whose training homes held a remote, a CD and mugs.
GROUNDER = Grounder(
    dict(Grounder.untrained().weights),
    WordAlignment({"remote": {"Tv_1Remote": 1.0}, "movie": {"Cd": 0.9}, "mug": {"Mug": 1.0}}),
)


def desc(text: str) -> Description:
    *mods, head = text.split()
    return Description(text, head, tuple(mods))


def living(*extra: ObjectInfo) -> Environment:
    objs = [ObjectInfo("Loveseat_1"), ObjectInfo("Cd_1"), ObjectInfo("Mug_1"), *extra]
    return Environment.make(objs, [atom("state", "Mug_1", "Coffee")])


def test_a_kind_of_thing_the_home_lacks_is_absent() -> None:
    assert GROUNDER.absent(desc("remote"), living()) == "Tv_1Remote"
    assert GROUNDER.absent(desc("tv remote"), living()) == "Tv_1Remote"
    assert GROUNDER.absent(desc("remote"), living(ObjectInfo("Tv_1Remote_1"))) is None
    assert GROUNDER.absent(desc("mug"), living()) is None


def test_what_no_category_names_is_left_to_the_alignment() -> None:
    # "movie" names no category (the alignment knows it means a CD); neither do "it" or "food"
    assert GROUNDER.absent(desc("movie"), living()) is None
    assert GROUNDER.absent(Description("it", "it", ()), living()) is None
    assert GROUNDER.absent(desc("food"), living()) is None


def test_a_content_or_a_wordnet_kind_is_no_absence() -> None:
    # the mug holds coffee, and coffee is a drink (WordNet); a couch is a loveseat
    drinks = Grounder(dict(GROUNDER.weights), WordAlignment({"drink": {"EnergyDrink": 1.0}}))
    assert drinks.absent(desc("drink"), living()) is None
    assert drinks.absent(desc("drink"), Environment.make([ObjectInfo("Loveseat_1")], [])) == (
        "EnergyDrink"
    )
    seats = Grounder(dict(GROUNDER.weights), WordAlignment({"couch": {"Couch": 1.0}}))
    assert seats.absent(desc("couch"), living()) is None


def test_the_skip_names_the_description() -> None:
    skip = AbsentObject(GROUNDER)
    grab = Clause("grab", (desc("remote"),), (), "grab the remote")
    assert skip(grab, living()) == (
        'there is no "remote" here (no object\'s name, state or WordNet sense matches it)'
    )
    assert skip(grab, living(ObjectInfo("Tv_1Remote_1"))) == ""
    assert skip(Clause("wait", (), (), "wait"), living()) == ""


def test_an_anaphor_with_nothing_to_refer_to_is_skipped_and_one_with_a_referent_is_not() -> None:
    """"bring it to me" after a skipped "fill the mug" (no mug here): nothing was touched or
    named before and nothing is held, so "it" refers to nothing; after a clause that touched
    or named something, or while something is held, it refers to that."""
    skip = AbsentObject(GROUNDER)
    bring = Clause("bring", (desc("it"),), (), "bring it to me")
    assert bring.descriptions[0].anaphor
    assert skip(bring, living()) == (
        '"it" refers to nothing here (nothing touched, named or held before)'
    )
    assert skip(bring, living(), ("Cd_1",)) == ""
    holding = Environment.make([ObjectInfo("Robot"), ObjectInfo("Cd_1")],
                               [atom("Grasping", "Robot", "Cd_1")])  # fmt: skip
    assert skip(bring, holding) == ""


def test_the_envlex_system_skips_it_and_the_paper_model_does_not(demo_model_file: Path) -> None:
    from envlex.pipeline.report import format_report

    env = read_environment_file(FLAT)  # the demo set's homes have ice cream; the flat has none
    pipe = Pipeline.from_config(model=demo_model_file)
    rep = pipe.run("Take the ice cream, then take the mug", env)
    cream, mug = rep.clauses
    assert cream.skipped and not cream.trace.plan and mug.grounded
    assert 'skipped: there is no "ice cream" here' in format_report(rep)
    off = dict(load_config())
    off["envlex"] = {**off.get("envlex", {}), "skip_absent": False}
    kept = Pipeline.from_config(off, model=demo_model_file).run("Take the ice cream", env)
    assert not kept.clauses[0].skipped
    paper = dict(load_config())
    paper["run"] = {**paper.get("run", {}), "system": "paper"}
    rep = Pipeline.from_config(paper, model=demo_model_file).run("Take the ice cream", env)
    assert not rep.clauses[0].skipped
