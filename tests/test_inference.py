"""Inference on small hand-made environments with a fake planner, simulator and grounder."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pytest
from conftest import needs_veil
from fakes import EffectSimulator, HeadGrounder

from envlex.model.components import Components, InferenceConfig
from envlex.model.features import INDEX, N_FEATURES
from envlex.model.inference import infer
from envlex.model.stats import FeatureStats
from envlex.model.systems import make_model_system
from envlex.model.train import Model, build_instances, train_model
from envlex.planning.planners import PlanStatus
from envlex.semantics.lexicon import Lexicon
from envlex.semantics.logical_form import LogicalForm, format_postcondition, parse_postcondition
from envlex.world.action import Action
from envlex.world.environment import Environment, ObjectInfo, atom
from envlex.world.instruction import Clause, Description, TextInput


@dataclass(frozen=True)
class FakeContext:
    recent: tuple[str, ...] = ()


@dataclass(frozen=True)
class FakeSolution:
    status: PlanStatus
    actions: tuple[Action, ...]
    verified: bool | None = None
    message: str = ""


class FakePlanner:
    """Solves exactly the goals listed (by their text); one ``press`` action per literal.

    It stands in for the goal solver (``Components.solve``: environment and goal in, a
    solution out); :attr:`sim` applies the goal of each action it planned."""

    def __init__(self, solvable: set[str] | None = None) -> None:
        self.solvable = solvable  # None: everything
        self.calls: list[str] = []
        self.sim = EffectSimulator()
        self.effects = self.sim.effects

    def solve(self, env, goal):  # noqa: ANN001, ANN201  (the GoalSolver signature)
        text = format_postcondition(goal)
        self.calls.append(text)
        if self.solvable is not None and text not in self.solvable:
            return FakeSolution(PlanStatus.UNSOLVABLE, ())
        act = Action("press", (f"goal{len(self.effects)}",))
        self.effects[act] = frozenset(goal)
        return FakeSolution(PlanStatus.SOLVED, (act,))


def kitchen(cup: str = "Cup_1") -> Environment:
    objs = [
        ObjectInfo("Robot"),
        ObjectInfo(cup, frozenset({"IsGraspable"})),
        ObjectInfo("Mug_1", frozenset({"IsGraspable"})),
        ObjectInfo("Table_1", frozenset({"IsPlaceableOn"})),
        ObjectInfo("Sink_1", frozenset({"IsPlaceableOn"})),
    ]
    return Environment.make(objs, [atom("On", cup, "Sink_1")])


def lf(post: str, verb: str = "put") -> LogicalForm:
    return LogicalForm.from_postcondition(verb, parse_postcondition(post))


@dataclass(frozen=True)
class Res:
    forms: list
    explored: int
    approximated: bool = False


def comps(planner: FakePlanner, search_forms=None, **kw) -> Components:  # noqa: ANN001
    def fake_search(clause, prev, env, grounder, score, verb, **_):  # noqa: ANN001, ANN202
        forms = (search_forms or {}).get(clause.verb, [])
        forms = [f for f in forms if all(o in env.by_name for o in f.objects)]
        return Res(sorted(forms, key=lambda f: -score(f)), len(forms))

    return Components(
        HeadGrounder(),
        planner,
        planner.sim,
        search=fake_search,
        solve=planner.solve,
        grounding_context=FakeContext,
        **kw,
    )


def weights(**kw: float) -> np.ndarray:
    w = np.zeros(N_FEATURES)
    for k, v in kw.items():
        w[INDEX[k]] = v
    return w


def text(clauses: list[Clause], env: Environment, tid: str = "t1") -> TextInput:
    return TextInput(tid, " ".join(c.verb for c in clauses), tuple(clauses), env)


PUT = Clause("put", (Description.from_text("cup"), Description.from_text("table")))
NO_LEX = InferenceConfig(use_lexicon=False)


def test_trimmed_keeps_only_the_literals_about_described_objects() -> None:
    """``backoff_trim``: a borrowed form keeps the literals about an object the clause
    describes; one left with none, or with no-ops only, is dropped; an untouched one stays."""
    from envlex.semantics.plausibility import trimmed

    env = kitchen()  # the cup stands on the sink
    whole = lf("(Grasping Robot Cup_1) & (On Mug_1 Table_1)")
    own = lf("(Grasping Robot Cup_1)")
    noop = lf("(On Cup_1 Sink_1) & (Grasping Robot Mug_1)")
    other = lf("(On Mug_1 Table_1)")
    out = trimmed([whole, own, noop, other], ["Cup_1"], env)
    assert [sorted(map(str, f.postcondition)) for f in out] == [["(Grasping Robot Cup_1)"]] * 2
    assert out[1] is own and out[0].entry.source == whole.entry.source


def test_lexicon_trim_adds_each_form_cut_to_the_described_objects() -> None:
    """``lexicon_trim``: beside a lexicon form that also moves an undescribed object, the same
    form kept to its literals about the described ones, with the source ``trimmed``."""
    from envlex.model.inference import TRIMMED, candidates
    from envlex.semantics.logical_form import LexicalEntry

    lex = Lexicon()
    post = parse_postcondition("(On Cup_1 Table_1) & (Grasping Robot Mug_1)")
    lex.add(LexicalEntry.from_postcondition("put", post, origin="train 1#0"))
    comp = comps(FakePlanner())
    w = weights(obj_precision=1.0, anchor_similarity=1.0)

    def ranked(cfg: InferenceConfig) -> dict[str, set[str]]:
        out, *_ = candidates(PUT, None, kitchen(), None, lex, FeatureStats(), w, comp, cfg)
        by: dict[str, set[str]] = {}
        for c in out:
            by.setdefault(c.source, set()).add(format_postcondition(c.form.postcondition))
        return by

    plain = ranked(InferenceConfig(use_search=False))
    cut = ranked(InferenceConfig(use_search=False, lexicon_trim=True))
    assert TRIMMED not in plain and cut["lexicon"] == plain["lexicon"]
    assert "(Grasping Robot Mug_1) & (On Cup_1 Table_1)" in plain["lexicon"]
    assert "(On Cup_1 Table_1)" in cut[TRIMMED]
    assert all("Mug_1" not in p for p in cut[TRIMMED])


def test_backoff_trim_is_read_from_the_configuration() -> None:
    from envlex.errors import InputError

    assert InferenceConfig.from_config({"backoff_trim": "referred"}).backoff_trim == "referred"
    assert InferenceConfig.from_config(None).backoff_trim is False
    with pytest.raises(InputError, match="backoff_trim must be"):
        InferenceConfig.from_config({"backoff_trim": "all"})


def test_inference_picks_first_satisfiable_in_rank_order() -> None:
    forms = {
        "put": [lf("(On Cup_1 Table_1)"), lf("(On Mug_1 Table_1)"), lf("(Grasping Robot Mug_1)")]
    }
    # ranked by precision: Cup/Table first (1.0), Mug/Table (0.5), Mug alone (0)
    planner = FakePlanner({"(On Mug_1 Table_1)", "(Grasping Robot Mug_1)"})
    pred = infer(
        text([PUT], kitchen()),
        Lexicon(),
        FeatureStats(),
        weights(obj_precision=1.0),
        comps(planner, forms),
        NO_LEX,
    )
    tr = pred.trace[0]
    assert planner.calls == ["(On Cup_1 Table_1)", "(On Mug_1 Table_1)"]
    assert tr.postcondition == "(On Mug_1 Table_1)" and tr.planner_calls == 2
    assert tr.source == "search" and tr.explored == 3 and len(pred.actions) == 1
    assert tr.plan == tuple(str(a) for a in pred.actions)
    # the trace names the best other candidates, in rank order, the unsatisfiable first one too
    alts = tr.extra["alternatives"]
    assert [a["postcondition"] for a in alts] == ["(On Cup_1 Table_1)", "(Grasping Robot Mug_1)"]
    assert alts[0]["source"] == "search" and alts[0]["score"] > alts[1]["score"]


def test_planner_call_cap_and_unsatisfiable_clause_continues() -> None:
    forms = {
        "put": [lf("(On Cup_1 Table_1)"), lf("(On Mug_1 Table_1)")],
        "take": [lf("(Grasping Robot Mug_1)", "take")],
    }
    take = Clause("take", (Description.from_text("mug"),))
    planner = FakePlanner({"(Grasping Robot Mug_1)", "(On Mug_1 Table_1)"})
    cfg = replace(NO_LEX, max_planner_calls=1)
    pred = infer(
        text([PUT, take], kitchen()),
        Lexicon(),
        FeatureStats(),
        weights(obj_precision=1.0),
        comps(planner, forms),
        cfg,
    )
    first, second = pred.trace
    assert first.postcondition == "" and first.planner_calls == 1 and first.plan == ()
    # nothing chosen: the alternatives are the best candidates, none left out
    assert [a["postcondition"] for a in first.extra["alternatives"]] == [
        "(On Cup_1 Table_1)",
        "(On Mug_1 Table_1)",
    ]
    assert second.postcondition == "(Grasping Robot Mug_1)"
    assert len(pred.actions) == 1


def test_a_clause_whose_guard_is_false_or_that_is_negated_is_skipped() -> None:
    from envlex.language.conditions import parse_condition

    forms = {"put": [lf("(On Cup_1 Table_1)")], "take": [lf("(Grasping Robot Mug_1)", "take")]}
    full = parse_condition("if", "the cup is full".split())  # false: the cup holds nothing
    take = Clause("take", (Description.from_text("mug"),))
    planner = FakePlanner()
    clauses = [replace(PUT, guards=(full,)), replace(take, negated=True), take]
    pred = infer(
        text(clauses, kitchen()),
        Lexicon(),
        FeatureStats(),
        weights(obj_precision=1.0),
        comps(planner, forms),
        NO_LEX,
    )
    put, never, taken = pred.trace
    assert put.extra["skipped"] == (
        'the condition "the cup is full" does not hold when it is reached'
    )
    assert never.extra["skipped"].startswith("the text says not to")
    assert put.planner_calls == never.planner_calls == 0 and not put.plan
    assert taken.postcondition == "(Grasping Robot Mug_1)" and "skipped" not in taken.extra
    assert planner.calls == ["(Grasping Robot Mug_1)"]


def test_a_branch_keeps_the_decision_made_where_it_opens() -> None:
    from envlex.language.conditions import parse_condition

    empty = parse_condition("if", "the cup is empty".split())  # true until the cup is filled
    fill = Clause("fill", (Description.from_text("cup"),), guards=(empty,), opens=1)
    take = Clause("take", (Description.from_text("mug"),), guards=(empty,))  # same branch
    forms = {
        "fill": [lf("(state Cup_1 Water)", "fill")],
        "take": [lf("(Grasping Robot Mug_1)", "take")],
    }

    def run(clauses: list[Clause]) -> list[str]:
        pred = infer(
            text(clauses, kitchen()),
            Lexicon(),
            FeatureStats(),
            weights(obj_precision=1.0),
            comps(FakePlanner(), forms),
            NO_LEX,
        )
        return [t.postcondition or t.extra.get("skipped", "") for t in pred.trace]

    assert run([fill, take]) == ["(state Cup_1 Water)", "(Grasping Robot Mug_1)"]
    # a take that opens a branch of its own is decided on the filled cup: skipped
    assert run([fill, replace(take, opens=1)])[1].startswith('the condition "the cup is empty"')


def test_mentioned_objects_come_after_the_touched_ones() -> None:
    from envlex.model.recency import mentioned_last

    form = lf("(Grasping Robot Cup_1) & (Grasping Robot Mug_1)", "grab")
    touched = ("Cup_1", "Mug_1")  # the entry grasped the mug after the cup
    # the first description's object last; one the form does not involve is left out
    assert mentioned_last(touched, form, ("Cup_1", None, "Table_1"), 40) == (
        "Cup_1",
        "Mug_1",
        "Cup_1",
    )
    assert mentioned_last(touched, form, (), 40) == touched
    assert mentioned_last(touched, form, ("Cup_1",), 2) == ("Mug_1", "Cup_1")


def test_lexicon_growth_across_two_texts() -> None:
    frob = Clause("frobnicate", (Description.from_text("cup"),))
    forms = {"frobnicate": [lf("(Grasping Robot Cup_1)", "frobnicate")]}
    planner = FakePlanner()
    comp = comps(planner, forms)  # real instantiate for the lexicon
    lex = Lexicon()
    w = weights(obj_precision=1.0, anchor_similarity=1.0, env_false_share=1.0)
    p1 = infer(
        text([frob], kitchen("Cup_1"), "t1"), lex, FeatureStats(), w, comp, InferenceConfig()
    )
    assert p1.trace[0].source == "search"
    entries = lex.entries("frobnicate")
    assert len(entries) == 1 and entries[0].anchor == {"?v0": "Cup_1"}
    assert entries[0].origin == "test t1#0"
    # Second text: another cup; the fake search proposes nothing there (its form names Cup_1)
    p2 = infer(
        text([frob], kitchen("Cup_2"), "t2"), lex, FeatureStats(), w, comp, InferenceConfig()
    )
    tr = p2.trace[0]
    assert tr.source == "lexicon" and "test t1#0" in tr.origin
    assert tr.postcondition == "(Grasping Robot Cup_2)"
    assert len(lex) == 1  # a lexicon-sourced choice adds no entry


def test_no_growth_when_switched_off() -> None:
    frob = Clause("frobnicate", (Description.from_text("cup"),))
    forms = {"frobnicate": [lf("(Grasping Robot Cup_1)", "frobnicate")]}
    lex = Lexicon()
    infer(
        text([frob], kitchen()),
        lex,
        FeatureStats(),
        weights(obj_precision=1.0),
        comps(FakePlanner(), forms),
        InferenceConfig(grow=False),
    )
    assert len(lex) == 0


def test_real_semantics_with_fakes_and_beam() -> None:
    # Real instantiate and search: the only graspable described object is the cup.
    planner = FakePlanner()
    comp = Components(
        HeadGrounder(),
        planner,
        planner.sim,
        solve=planner.solve,
        grounding_context=FakeContext,
    )
    take = Clause("take", (Description.from_text("cup"),))
    w = weights(obj_precision=1.0, obj_recall=1.0, env_object_change=0.5)
    for beam in (1, 3):
        pred = infer(
            text([take, PUT], kitchen()),
            Lexicon(),
            FeatureStats(),
            w,
            comp,
            InferenceConfig(beam=beam, search_rounds=1),
        )
        assert len(pred.trace) == 2 and pred.trace[0].explored > 0
        assert "Cup_1" in pred.trace[0].postcondition


def test_a_candidate_memo_gives_what_computing_gives() -> None:
    """Systems sharing a memo read a clause's candidates computed once; another environment
    or another re-ranking is not confused with them (the memo keeps candidates before it)."""
    from envlex.model.candidate_memo import CandidateMemo
    from envlex.model.inference import candidates

    planner = FakePlanner()
    take = Clause("take", (Description.from_text("cup"),))
    w = weights(obj_precision=1.0, obj_recall=1.0, env_object_change=0.5)
    cfg = InferenceConfig(search_rounds=1)
    memo: CandidateMemo = CandidateMemo()
    grounder = HeadGrounder()  # a collaborator: the same object, or no hit

    def run(env: Environment, **kw):  # noqa: ANN202
        comp = Components(grounder, planner, planner.sim, solve=planner.solve,
                          grounding_context=FakeContext, **kw)  # fmt: skip
        ranked, explored, *_ = candidates(take, None, env, None, Lexicon(), STATS, w, comp, cfg)
        return [(format_postcondition(c.form.postcondition), c.score) for c in ranked], explored

    STATS = FeatureStats()
    alone = run(kitchen())
    assert alone[0] and alone[1] > 0
    assert run(kitchen(), candidate_memo=memo) == alone and (memo.hits, memo.misses) == (0, 1)
    assert run(kitchen(), candidate_memo=memo) == alone and memo.hits == 1
    other = run(kitchen("Cup_2"), candidate_memo=memo)  # another environment: computed
    assert memo.misses == 2 and other == run(kitchen("Cup_2"))

    def negate(clause, prev, env, ranked, described):  # noqa: ANN001, ANN202
        return [replace(c, score=-c.score) for c in ranked]

    flipped = run(kitchen(), candidate_memo=memo, rerank=negate)
    assert memo.hits == 2 and flipped[0] == [(p, -s) for p, s in alone[0]]
    assert run(kitchen(), candidate_memo=memo) == alone  # the kept candidates are untouched
    comp = Components(HeadGrounder(), planner, planner.sim, candidate_memo=memo)
    candidates(take, None, kitchen(), None, Lexicon(), STATS, w, comp, cfg)
    assert memo.misses == 3 and memo.hits == 3  # another grounder: computed, not read
    small: CandidateMemo = CandidateMemo(size=1)
    small.put("a", 1)
    small.put("b", 2)
    assert len(small) == 1 and small.get("a") is None and small.get("b") == 2


def _model(lexicon: Lexicon) -> Model:
    w = weights(obj_precision=1.0)
    return Model(lexicon, FeatureStats(), w, w * 0, {})


def test_variants() -> None:
    planner = FakePlanner()
    forms = {"frobnicate": [lf("(Grasping Robot Cup_1)", "frobnicate")]}
    kw = {
        "search": comps(planner, forms).search,
        "solve": planner.solve,
        "grounding_context": FakeContext,
    }
    base = Lexicon()
    base.add(lf("(On Cup_1 Table_1)").entry)
    systems = {
        v: make_model_system(v, _model(base), planner, planner.sim, HeadGrounder(), **kw)
        for v in ("full", "train-only", "test-only", "no-env")
    }
    assert not systems["train-only"].grows and systems["full"].grows and systems["test-only"].grows
    assert len(systems["test-only"].lexicon) == 0 and len(systems["full"].lexicon) == 1
    frob = Clause("frobnicate", (Description.from_text("cup"),))
    systems["full"].predict(text([frob], kitchen()))
    assert (
        len(systems["full"].lexicon) == 2 and len(base) == 1
    )  # the model's own lexicon is untouched
    pred = systems["train-only"].predict(text([frob], kitchen()))
    assert pred.actions == () and pred.trace[0].postcondition == ""
    with pytest.raises(Exception, match="unknown model variant"):
        make_model_system("nope", _model(base), planner, planner.sim, HeadGrounder())


@needs_veil
def test_training_on_a_few_corpus_texts(corpus) -> None:  # noqa: ANN001
    fit = corpus.examples(corpus.train_ids[:12])
    tune = corpus.examples(corpus.train_ids[12:14])
    planner = FakePlanner()
    comp = Components(
        HeadGrounder(),
        planner,
        planner.sim,
        solve=planner.solve,
        grounding_context=FakeContext,
    )
    cfg = {"iterations": 5, "search_rounds": 1, "search_max_candidates": 200}
    model = train_model(fit, tune, comp, cfg)
    assert model.meta["tuning"]["clauses"] > 0 and len(model.lexicon) > 0
    assert model.meta["log_pl_end"] >= model.meta["log_pl_start"]
    again = Model.from_json(model.to_json())
    np.testing.assert_array_equal(again.weights, model.weights)
    assert len(again.lexicon) == len(model.lexicon)
    # the sparse ranker: fit on cross-fitted lists, carried by the model file
    assert model.ranker is not None and model.ranker.meta["lists"] > 0
    assert again.ranker is not None and again.ranker.names == model.ranker.names
    np.testing.assert_array_equal(again.ranker.sparse, model.ranker.sparse)
    # its unseen-verb ranker, fit on lists with each verb hidden, carried by the file too
    assert model.ranker.unseen is not None and model.ranker.meta["unseen_lists"] > 0
    assert again.ranker.unseen is not None
    assert again.ranker.unseen.names == model.ranker.unseen.names
    assert all(n.split("|")[1] == "*" for n in model.ranker.unseen.names
               if n.startswith(("va|", "vc|", "near|", "vs|")))  # fmt: skip
    from envlex.model.ranker_train import rank_lists

    groups = [
        (tune, model.lexicon, model.stats, None),
        (fit[:3], model.lexicon, model.stats, None),
        (tune, model.lexicon, model.stats, fit),  # as if each clause's verb were new
    ]
    cfg_r = InferenceConfig(search_rounds=1, search_max_candidates=200)
    one = rank_lists(groups, model.weights, comp, cfg_r)
    two = rank_lists(groups, model.weights, comp, cfg_r, jobs=2)
    assert [len(g) for g in one] == [len(g) for g in two] and len(one[0]) > 0
    assert all(  # two processes give what one gives, group by group
        va == vb and [(it.names, it.quality) for it in a] == [(it.names, it.quality) for it in b]
        for ga, gb in zip(one, two, strict=True)
        for (va, a), (vb, b) in zip(ga, gb, strict=True)
    )
    # the hidden group: the same clauses, indicators over any verb, no lexicon candidate
    assert [v for v, _ in one[2]] == [v for v, _ in one[0]]
    hidden_names = {n for _, items in one[2] for it in items for n in it.names}
    assert "vs|*|search" in hidden_names and not any("|lexicon" in n for n in hidden_names)
    # (hc, pv: a head, the previous verb; ws, wp: a word of the clause, which may be another
    # clause's verb, such as "microwave", but never its own: tests/test_ranker.py)
    assert not any(n.split("|")[1] in {v for v, _ in one[0]} for n in hidden_names
                   if not n.startswith(("hc|", "pv|", "ws|", "wp|")))  # fmt: skip
    # with back-off (``ranker_unseen_backoff``): a hidden verb also borrows the entries of
    # its nearest known verbs, and only the hidden lists change
    borrowed = rank_lists(groups, model.weights, comp, cfg_r, backoff=True)
    assert [(it.names, it.quality) for _, a in borrowed[0] for it in a] == [
        (it.names, it.quality) for _, a in one[0] for it in a
    ]
    borrowed_names = {n for _, items in borrowed[2] for it in items for n in it.names}
    assert "vs|*|backoff" in borrowed_names and "vs|*|backoff" not in hidden_names
    assert not any("|lexicon" in n for n in borrowed_names)
    # deterministic: the same instances twice
    cfg_i = InferenceConfig(search_rounds=1, search_max_candidates=200)
    a, _ = build_instances(tune, model.lexicon, model.stats, comp, cfg_i)
    b, info_b = build_instances(tune, model.lexicon, model.stats, comp, cfg_i, jobs=2)
    assert len(a) == len(b) and all(
        np.array_equal(x.feats, y.feats) and np.array_equal(x.gold, y.gold)
        for x, y in zip(a, b, strict=True)
    )  # two processes give what one gives
    assert info_b["groups"] == sorted(info_b["groups"]) and len(info_b["groups"]) == len(b)
    # tuning as if each verb were new: a second instance per clause whose verb has entries,
    # its candidates all from the search (no entry of the verb)
    h, info_h = build_instances(
        tune, model.lexicon, model.stats, comp, cfg_i, hidden_stats=lambda verb: model.stats
    )
    assert info_h["unseen_verb_clauses"] > 0
    assert len(h) == len(a) + info_h["unseen_verb_clauses"]
    from envlex.model.features import INDEX as FI

    def search_only(x) -> bool:  # noqa: ANN001  (lexicon rows score 1 less on source_search)
        col = x.feats[x.real, FI["source_search"]]
        return bool(x.real.any()) and bool(np.all(col == col.max()))

    # (an unseen-verb clause whose search finds nothing has no real row at all)
    assert 0 < sum(map(search_only, h)) - sum(map(search_only, a)) <= info_h["unseen_verb_clauses"]
    # exact gold: the demonstrated form is gold (added as a non-real row when missing);
    # closest gold: when no candidate is exact, the real rows of highest Jaccard are gold
    e, _ = build_instances(tune, model.lexicon, model.stats, comp, cfg_i, gold="exact")
    c, _ = build_instances(tune, model.lexicon, model.stats, comp, cfg_i, gold="closest")
    for x, y in zip(e, c, strict=True):
        assert np.all(x.quality[x.gold] == 1.0)
        best = y.quality[y.real].max() if y.real.any() else 0.0
        if 0 < best < 1:
            assert y.real[y.gold].all() and np.all(y.quality[y.gold] == best)
