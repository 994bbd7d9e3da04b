"""UBL (envlex.ubl): categories, terms, combinators, splits, the gradient, learning, the system."""

from __future__ import annotations

import json
import math
import random
from dataclasses import dataclass

import pytest
from conftest import needs_veil

from envlex.ubl.category import BWD, FWD, NP, S, cat_str, keep_args, parse_cat
from envlex.ubl.chart import expectations, parse, root_edges
from envlex.ubl.combinators import combine
from envlex.ubl.learn import (
    Learner,
    UBLConfig,
    UBLExample,
    UBLModel,
    gradient,
    recovery,
    train_ubl,
)
from envlex.ubl.lexicon import (
    Cooccurrence,
    Lexicon,
    LexItem,
    Seed,
    description_spans,
    np_seeds,
    tokenize,
)
from envlex.ubl.split import splits
from envlex.ubl.system import UBLSystem, status_counts
from envlex.ubl.terms import (
    ENTITY,
    IDENT,
    Ent,
    Gold,
    Lam,
    abstract,
    apply,
    compose,
    from_postcondition,
    term_from_json,
    term_str,
    term_to_json,
    to_postcondition,
)
from envlex.world.action import Action
from envlex.world.environment import Atom, Environment, Literal, ObjectInfo, atom
from envlex.world.instruction import Clause, Description, TextInput


def lit(pred: str, *args: str | int, positive: bool = True) -> tuple:
    return (positive, pred, tuple(args))


def closed(*lits: tuple) -> Lam:
    return Lam((), frozenset(lits))


ON_CUP_TABLE = closed(lit("On", "Cup_1", "Table_1"))

# --------------------------------------------------------------------------- categories


@pytest.mark.parametrize("text", ["S", "NP", "S/NP", "(S\\NP)/NP", "(S/NP)/(S/NP)", "NP\\NP"])
def test_category_text_round_trip(text: str) -> None:
    assert cat_str(parse_cat(text)) == text


def test_category_errors_and_args() -> None:
    with pytest.raises(ValueError):
        parse_cat("(S/NP")
    with pytest.raises(ValueError):
        parse_cat("N/NP")
    cat = parse_cat("(S\\NP)/NP")
    assert keep_args(cat, (1,)) == (S, BWD, NP)
    assert keep_args(cat, ()) == S


# --------------------------------------------------------------------------- terms


def test_term_round_trips_and_postcondition() -> None:
    post = frozenset(
        {
            Literal(Atom("On", ("Cup_1", "Table_1"))),
            Literal(Atom("Grasping", ("Robot", "Cup_1")), False),
        }
    )
    t = from_postcondition(post)
    assert to_postcondition(t) == post
    f = abstract(t, "Cup_1")
    assert term_str(f) == "λx0.!(Grasping Robot x0) & (On x0 Table_1)"
    for term in (t, f, IDENT, Ent("Cup_1")):
        assert term_from_json(term_to_json(term)) == term
    # a conjunction is a set: the order literals come in does not matter
    assert closed(lit("A", "x"), lit("B", "y")) == closed(lit("B", "y"), lit("A", "x"))


def test_gold_filter() -> None:
    gold = Gold(closed(lit("On", "Cup_1", "Table_1"), lit("Near", "Robot", "Table_1")))
    assert gold.compatible(Ent("Cup_1")) and not gold.compatible(Ent("Bowl_1"))
    assert gold.compatible(Lam((ENTITY,), frozenset({lit("On", 0, "Table_1")})))
    assert not gold.compatible(Lam((ENTITY,), frozenset({lit("On", 0, "Shelf_1")})))
    assert not gold.compatible(Lam((ENTITY,), frozenset({lit("On", 0, "Table_1", positive=False)})))


# --------------------------------------------------------------------------- combinators


PUT = ((((S, FWD, NP), FWD, NP)), Lam((ENTITY, ENTITY), frozenset({lit("On", 0, 1)})))


def test_forward_application_twice() -> None:
    ((cat1, term1, rule),) = combine(PUT[0], PUT[1], NP, Ent("Cup_1"))
    assert rule == ">" and cat1 == (S, FWD, NP)
    assert term1 == Lam((ENTITY,), frozenset({lit("On", "Cup_1", 0)}))
    ((cat2, term2, _),) = combine(cat1, term1, NP, Ent("Table_1"))
    assert cat2 == S and term2 == ON_CUP_TABLE


def test_backward_application() -> None:
    grasp = Lam((ENTITY,), frozenset({lit("Grasping", "Robot", 0)}))
    out = combine(NP, Ent("Cup_1"), (S, BWD, NP), grasp)
    assert out == ((S, closed(lit("Grasping", "Robot", "Cup_1")), "<"),)


def test_forward_composition() -> None:
    near = Lam((0,), frozenset({lit("Near", "Robot", "Sink")}), frozenset({(0, ())}))
    grasp = Lam((ENTITY,), frozenset({lit("Grasping", "Robot", 0)}))
    out = combine((S, FWD, S), near, (S, FWD, NP), grasp)
    expected = Lam(
        (ENTITY,), frozenset({lit("Near", "Robot", "Sink"), lit("Grasping", "Robot", 0)})
    )
    assert ((S, FWD, NP), expected, ">B") in out
    # with λx.x: "put it on" = "put it" ∘ "on"
    put_it = Lam((ENTITY,), frozenset({lit("On", "Cup_1", 0)}))
    assert combine((S, FWD, NP), put_it, (NP, FWD, NP), IDENT) == (((S, FWD, NP), put_it, ">B"),)


def test_backward_composition() -> None:
    grasp = Lam((ENTITY,), frozenset({lit("Grasping", "Robot", 0)}))
    out = combine((NP, BWD, NP), IDENT, (S, BWD, NP), grasp)
    assert out == (((S, BWD, NP), grasp, "<B"),)


def test_higher_order_application_and_type_mismatch() -> None:
    # (S/NP)/(S/NP) : λp.λx. p(x) ∧ (Near Robot x)
    mod = Lam((1, ENTITY), frozenset({lit("Near", "Robot", 1)}), frozenset({(0, (1,))}))
    grasp = Lam((ENTITY,), frozenset({lit("Grasping", "Robot", 0)}))
    out = apply(mod, grasp)
    assert out == Lam((ENTITY,), frozenset({lit("Near", "Robot", 0), lit("Grasping", "Robot", 0)}))
    # categories fit, terms do not (an entity where a predicate is expected): nothing
    assert combine(((S, FWD, NP), FWD, (S, FWD, NP)), mod, (S, FWD, NP), Ent("Cup_1")) == ()
    assert apply(grasp, grasp) is None and compose(grasp, grasp) is None


# --------------------------------------------------------------------------- splitting


def _check_splits(item: LexItem, start: int, seeds: dict, depth: int) -> int:
    """Every split of ``item`` recombines to it; the new items' splits too (to ``depth``)."""
    n = 0
    for sp in splits(item, start, seeds):
        got = combine(sp.left.cat, sp.left.term, sp.right.cat, sp.right.term)
        assert (item.cat, item.term, sp.rule) in got, (str(item), sp)
        assert sp.left.words + sp.right.words == item.words
        n += 1
        if depth > 1:
            offset = start
            for side in (sp.left, sp.right):
                if side.item is not None:
                    n += _check_splits(side.item, offset, seeds, depth - 1)
                offset += len(side.words)
    return n


def test_splits_recombine_to_the_original() -> None:
    words = tuple("then put the cup on the table".split())
    seeds = {
        (2, 4): [Seed(2, 4, "Cup_1", 0.9), Seed(2, 4, "Table_1", 0.1)],
        (5, 7): [Seed(5, 7, "Table_1", 0.8)],
    }
    h = closed(
        lit("On", "Cup_1", "Table_1"),
        lit("Near", "Robot", "Table_1"),
        lit("Grasping", "Robot", "Cup_1", positive=False),
        lit("state", "Table_1", "Clean"),
        lit("In", "Cup_1", "Sink", positive=False),
    )
    n = _check_splits(LexItem(words, S, h), 0, seeds, depth=2)
    assert n > 500
    kinds = {sp.kind for sp in splits(LexItem(words, S, h), 0, seeds)}
    assert kinds == {"object", "conjunct", "identity"}


def test_object_splits_need_a_seed_noun_phrase() -> None:
    item = LexItem(("grab", "cup"), S, closed(lit("Grasping", "Robot", "Cup_1")))
    assert not [sp for sp in splits(item, 0, {}) if sp.kind == "object"]
    found = [
        sp for sp in splits(item, 0, {(1, 2): [Seed(1, 2, "Cup_1", 0.5)]}) if sp.kind == "object"
    ]
    assert [(cat_str(sp.left.cat), term_str(sp.left.term)) for sp in found] == [
        ("S/NP", "λx0.(Grasping Robot x0)")
    ]
    assert found[0].new_items == (LexItem(("grab",), (S, FWD, NP), found[0].left.term),)


# --------------------------------------------------------------------------- gradient


def _tiny() -> tuple[list[str], Lexicon, list[Seed], Lam]:
    tokens = "put cup on table".split()
    x = (ENTITY, ENTITY)
    lex = Lexicon(
        [
            LexItem(("put",), PUT[0], PUT[1]),
            LexItem(("put",), PUT[0], Lam(x, frozenset({lit("On", 1, 0)}))),
            LexItem(
                ("put",), PUT[0], Lam(x, frozenset({lit("On", 0, 1), lit("Near", "Robot", 1)}))
            ),
            LexItem(("on",), (NP, FWD, NP), IDENT),
            LexItem(
                ("put", "cup"), (S, FWD, NP), Lam((ENTITY,), frozenset({lit("On", "Cup_1", 0)}))
            ),
            LexItem(tuple(tokens), S, ON_CUP_TABLE),
        ]
    )
    seeds = [
        Seed(1, 2, "Cup_1", 0.9),
        Seed(1, 2, "Table_1", 0.2),
        Seed(3, 4, "Table_1", 0.8),
        Seed(3, 4, "Cup_1", 0.3),
    ]
    return tokens, lex, seeds, ON_CUP_TABLE


def _loglik(tokens, lex, seeds, gold, weights) -> float:
    chart = parse(tokens, lex, seeds, weights, beam=0, gold=Gold(gold))
    zg, _ = expectations(chart, root_edges(chart, weights, gold))
    za, _ = expectations(chart, root_edges(chart, weights))
    return zg - za


def test_gradient_matches_finite_differences() -> None:
    tokens, lex, seeds, gold = _tiny()
    rng = random.Random(3)
    chart0 = parse(tokens, lex, seeds, {}, beam=0, gold=Gold(gold))
    _, feats = expectations(chart0, root_edges(chart0, {}))
    weights = {f: rng.uniform(-1, 1) for f in sorted(feats)}
    chart = parse(tokens, lex, seeds, weights, beam=0, gold=Gold(gold))
    ll, grad = gradient(chart, weights, gold)
    assert ll < 0 and math.isclose(ll, _loglik(tokens, lex, seeds, gold, weights))
    assert len(grad) >= 10 and any(f.startswith("lf:") for f in grad)
    eps = 1e-5
    for f in sorted(weights):
        up, down = dict(weights), dict(weights)
        up[f] += eps
        down[f] -= eps
        numeric = (
            _loglik(tokens, lex, seeds, gold, up) - _loglik(tokens, lex, seeds, gold, down)
        ) / (2 * eps)
        assert math.isclose(grad.get(f, 0.0), numeric, abs_tol=1e-6), f


# --------------------------------------------------------------------------- learning


def _example(text: str, seeds: list[tuple[str, str, float]], gold: Lam) -> UBLExample:
    tokens = tokenize(text)
    out = []
    for phrase, obj, rho in seeds:
        words = tokenize(phrase)
        i = next(k for k in range(len(tokens)) if tokens[k : k + len(words)] == words)
        out.append(Seed(i, i + len(words), obj, rho))
    return UBLExample(text, tokens, tuple(out), gold)


def _grasp(o: str) -> Lam:
    return closed(lit("Grasping", "Robot", o))


def _put(o: str, on: str) -> Lam:
    return closed(lit("On", o, on), lit("Grasping", "Robot", o, positive=False))


TRAIN = [
    _example("pick up the cup", [("the cup", "Cup_1", 0.9)], _grasp("Cup_1")),
    _example("pick up the mug", [("the mug", "Mug_1", 0.9)], _grasp("Mug_1")),
    _example("pick up the plate", [("the plate", "Plate_1", 0.8)], _grasp("Plate_1")),
    _example(
        "put the cup on the table",
        [("the cup", "Cup_1", 0.9), ("the table", "Table_1", 0.9)],
        _put("Cup_1", "Table_1"),
    ),
    _example(
        "put the mug on the shelf",
        [("the mug", "Mug_1", 0.9), ("the shelf", "Shelf_1", 0.7)],
        _put("Mug_1", "Shelf_1"),
    ),
]


def _trained() -> UBLModel:
    cfg = UBLConfig(rates=(1.0,), passes=4, beam=20, gold_beam=20, seeds=2)
    cooc = Cooccurrence.fit([(ex.tokens, ex.gold) for ex in TRAIN], cfg.init_scale)
    return train_ubl(TRAIN, TRAIN, cooc, cfg, seed=1)


def test_learning_generalizes_to_new_objects() -> None:
    model = _trained()
    assert recovery(model, TRAIN)["exact"] == len(TRAIN)
    # a combination never seen in training: the lexicon was split into verb and noun phrase
    new = _example("pick up the bowl", [("the bowl", "Bowl_1", 0.9)], _grasp("Bowl_1"))
    assert model.best(new.tokens, new.seeds) == _grasp("Bowl_1")
    # a known object on a new support: "put the mug on" was split off a noun phrase
    new2 = _example(
        "put the mug on the table",
        [("the mug", "Mug_1", 0.9), ("the table", "Table_1", 0.8)],
        _put("Mug_1", "Table_1"),
    )
    assert model.best(new2.tokens, new2.seeds) == _put("Mug_1", "Table_1")
    # the model file keeps what it predicts
    again = UBLModel.from_json(model.to_json())
    assert again.best(new2.tokens, new2.seeds) == _put("Mug_1", "Table_1")
    assert again.lexicon.items == model.lexicon.items and again.weights == pytest.approx(
        {k: v for k, v in model.weights.items() if v}
    )


def test_learner_step_adds_a_split_and_raises_the_likelihood() -> None:
    cfg = UBLConfig(rates=(1.0,), beam=20, gold_beam=20)
    cooc = Cooccurrence.fit([(ex.tokens, ex.gold) for ex in TRAIN], cfg.init_scale)
    learner = Learner(TRAIN, cooc, cfg)
    n = len(learner.lexicon)
    first = learner.step(TRAIN[0], 1.0)
    assert len(learner.lexicon) > n and learner.splits_added == 1
    assert learner.step(TRAIN[0], 1.0) >= first - 1e-9


# --------------------------------------------------------------------------- seeds and system


class FakeGrounder:
    """ρ = 1 for an object whose name contains the description's head, else 0.1."""

    def rank(self, desc, env, ctx=None):  # type: ignore[no-untyped-def]
        scored = [
            (o.name, 1.0 if desc.head.lower() in o.name.lower() else 0.1) for o in env.objects
        ]
        return sorted(scored, key=lambda kv: (-kv[1], kv[0]))


def test_noun_phrase_spans_and_seeds() -> None:
    tokens = tokenize("Put the cup on a table, then it")
    descs = (
        Description.from_text("cup"),
        Description.from_text("table"),
        Description.from_text("it"),
    )
    assert description_spans(tokens, descs) == [(1, 3, 0), (4, 6, 1), (7, 8, 2)]
    env = Environment.make([ObjectInfo("Cup_1"), ObjectInfo("Table_1")], [])
    clause = Clause("put", descs[:2], sentence="Put the cup on a table")
    seeds = np_seeds(tokenize(clause.sentence), clause, env, FakeGrounder(), None, 1)
    assert [(s.start, s.end, s.obj) for s in seeds] == [(1, 3, "Cup_1"), (4, 6, "Table_1")]


@dataclass(frozen=True)
class _Run:
    env: Environment
    inapplicable: int = 0


class FakeSim:
    def run(self, env, actions):  # type: ignore[no-untyped-def]
        atoms = set(env.atoms)
        for a in actions:
            if a.name == "grasp":
                atoms.add(atom("Grasping", "Robot", a.args[0]))
        return _Run(env.with_atoms(atoms))


def test_system_statuses() -> None:
    model = _trained()
    graspable, surface = frozenset({"IsGraspable"}), frozenset({"IsPlaceableOn"})
    objs = [ObjectInfo("Robot"), ObjectInfo("Bowl_1", graspable), ObjectInfo("Cup_1", graspable)]
    env = Environment.make([*objs, ObjectInfo("Table_1", surface)], [])
    asked: list[frozenset] = []

    def solver(env, goal):  # type: ignore[no-untyped-def]
        asked.append(goal)
        if any(lit.atom.pred == "On" for lit in goal):
            return None  # this fake planner cannot put things down
        return [Action("grasp", (next(iter(goal)).atom.args[1],))]

    def clause(text: str, *descs: str) -> Clause:
        return Clause(
            text.split()[0], tuple(Description.from_text(d) for d in descs), sentence=text
        )

    system = UBLSystem(model, FakeGrounder(), solver, FakeSim())
    inp = TextInput(
        1,
        "",
        (
            clause("pick up the bowl", "bowl"),
            clause("pick up the bowl", "bowl"),
            clause("juggle the bowl", "bowl"),
            clause("put the cup on the table", "cup", "table"),
        ),
        env,
    )
    pred = system.predict(inp)
    assert [t.extra["ubl"] for t in pred.trace] == ["ok", "ok", "unparsed", "unsatisfiable"]
    assert pred.trace[1].extra["reason"] == "holds already" and not pred.trace[1].plan
    assert pred.actions == (Action("grasp", ("Bowl_1",)),)
    assert pred.trace[0].postcondition == "(Grasping Robot Bowl_1)"
    assert status_counts(pred.trace) == {
        "ok": 2,
        "unparsed": 1,
        "unsatisfiable": 1,
        "absent_objects": 0,
        "impossible": 0,
    }
    assert pred.trace[3].extra["reason"] == "no plan" and len(asked) == 2
    # a table nothing can be put on: the same goal is impossible, and no planner is asked
    bare = Environment.make([*objs, ObjectInfo("Table_1")], [])
    put = system.predict(TextInput(2, "", inp.clauses[3:], bare))
    assert put.trace[0].extra["ubl"] == "unsatisfiable" and len(asked) == 2
    assert put.trace[0].extra["reason"] == "physically impossible"
    assert status_counts(put.trace)["impossible"] == 1 and put.trace[0].planner_calls == 0
    # an environment without shelves: the learned "shelf" items cannot be grounded there
    assert (
        system.model.best(
            tokenize("put the mug on the shelf"),
            [Seed(1, 3, "Mug_1", 0.9), Seed(4, 6, "Shelf_1", 0.9)],
            frozenset({"Robot", "Mug_1"}),
        )
        is None
    )


def test_cache_key_follows_config_and_split() -> None:
    from envlex.ubl.store import ubl_key

    base = ubl_key(UBLConfig(), 13, [1, 2, 3], [4])
    assert base == ubl_key(UBLConfig(), 13, [3, 2, 1], [4])  # order of ids does not matter
    assert base != ubl_key(UBLConfig(beam=5), 13, [1, 2, 3], [4])
    assert base != ubl_key(UBLConfig(), 14, [1, 2, 3], [4])
    assert base != ubl_key(UBLConfig(), 13, [1, 2], [3, 4])
    assert UBLConfig.from_config({"rates": [2, 4], "passes": 2, "unknown": 1}) == UBLConfig(
        rates=(2.0, 4.0), passes=2
    )


@needs_veil
def test_ubl_trained_in_a_forked_process_is_the_same_model(corpus) -> None:  # noqa: ANN001
    """With two jobs the evaluation trains UBL in a forked process while the models train;
    it gives the model one process trains (here a small configuration, no cache)."""
    from envlex.config import load_config
    from envlex.evaluation.corpus_setup import CorpusSetup
    from envlex.evaluation.rows import select_rows
    from envlex.planning.planners import make_planner
    from envlex.world.simulator import default_simulator

    config = load_config(None)
    config["ubl"] = {"rates": [1.0], "passes": 1, "beam": 4, "gold_beam": 4, "max_tokens": 6}
    planner, sim = make_planner(None, config), default_simulator()
    here = CorpusSetup(corpus, config, planner, sim, limit=1)
    forked = CorpusSetup(corpus, config, planner, sim, limit=1)
    forked.__dict__["grounder"] = here.grounder  # fit once: the same by construction
    here.prepare(select_rows("ubl"), jobs=1)
    forked.prepare(select_rows("ubl"), jobs=2)
    assert "train_ubl_background" not in here.timings
    assert forked.timings["train_ubl_background"] is True
    # as a cached copy reads: the JSON leaves out weights of 0; the meta has the seconds
    here_read = UBLModel.from_json(json.loads(json.dumps(here.ubl_model.to_json()))).to_json()
    got = forked.ubl_model.to_json()
    for key in ("config", "lexicon", "weights"):
        assert got[key] == here_read[key]
