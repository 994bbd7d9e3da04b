"""Verbs the training texts never carried out with a change ("wait") are carried out as nothing."""

from __future__ import annotations

from dataclasses import replace

from test_lexicon import _demo_example

from envlex.model.envlex_system import ABLATIONS, AbsentObject, EnvlexParts, FirstSkip, IdleVerb
from envlex.semantics.idle import IDLE_MIN, idle_counts, idle_reason
from envlex.world.environment import Environment, ObjectInfo
from envlex.world.instruction import Clause, Description


def test_idle_counts_keep_only_verbs_none_of_whose_clauses_changed_anything() -> None:
    """"put" changed the world; "look" (unaligned) and "wait" (a wait, no change) did not."""
    ex = _demo_example()
    assert idle_counts([ex, _demo_example(8)]) == {"look": 2, "wait": 2}
    # one clause of "wait" that moved the cup is enough to make the verb a busy one
    waited = replace(ex, clauses=(replace(ex.clauses[0], clause=Clause("waited")), *ex.clauses[1:]))
    assert idle_counts([waited, _demo_example(8)]) == {"look": 2}


def test_a_verb_is_idle_from_idle_min_clauses_on() -> None:
    assert idle_reason("wait", {"wait": IDLE_MIN - 1}) == ""
    why = idle_reason("Waiting", {"wait": IDLE_MIN})
    assert f'the {IDLE_MIN} training clauses of "wait"' in why
    assert idle_reason("put", {"wait": 12}) == ""


class _Absent:
    def absent(self, desc: Description, env: Environment) -> str | None:
        return "Tv" if desc.head == "tv" else None


def test_the_skip_says_why_the_absence_first() -> None:
    env = Environment.make((ObjectInfo("Robot"),), ())
    skip = FirstSkip((AbsentObject(_Absent()), IdleVerb({"wait": 12})))
    assert "never demonstrated with a change" in skip(Clause("wait"), env)
    assert skip(Clause("put", (Description.from_text("cup"),)), env) == ""
    absent = skip(Clause("wait", (Description.from_text("tv"),)), env)
    assert absent.startswith('there is no "tv" here')
    assert IdleVerb({"wait": 12})(Clause("wait", (Description.from_text("tv"),)), env)


def test_idle_verbs_is_a_default_part_with_its_ablation_row() -> None:
    assert EnvlexParts().idle_verbs
    assert ABLATIONS["envlex-idle"] == "idle_verbs"


def test_inference_carries_out_an_idle_verb_as_nothing_and_the_rest_as_before() -> None:
    """With the skip in place the search is never asked for "wait"; without it the search's
    form (picking the cup up again) is carried out."""
    from test_inference import FakePlanner, comps, kitchen, lf, text, weights

    from envlex.model.components import InferenceConfig
    from envlex.model.features import FeatureStats
    from envlex.model.inference import infer
    from envlex.semantics.lexicon import Lexicon

    wait = Clause("wait")
    forms = {"wait": [lf("(Grasping Robot Cup_1)")]}
    cfg = InferenceConfig(grow=False)
    w = weights(obj_precision=1.0)
    plain = infer(text([wait], kitchen()), Lexicon(), FeatureStats(), w,
                  comps(FakePlanner(), forms), cfg)  # fmt: skip
    assert plain.trace[0].postcondition == "(Grasping Robot Cup_1)"
    skip = IdleVerb({"wait": IDLE_MIN})
    idle = infer(text([wait], kitchen()), Lexicon(), FeatureStats(), w,
                 comps(FakePlanner(), forms, skip=skip), cfg)  # fmt: skip
    assert "never demonstrated with a change" in idle.trace[0].extra["skipped"]
    assert not idle.actions
