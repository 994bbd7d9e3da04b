"""Instantiating lexical entries in a new environment, on small hand-made environments."""

from __future__ import annotations

from fakes import NameGrounder

from envlex.semantics import domains as domains_mod
from envlex.semantics import instantiate as inst_mod
from envlex.semantics.instantiate import anchor_compatibility, instantiate, variable_domains
from envlex.semantics.logical_form import LexicalEntry, LogicalForm, parse_postcondition
from envlex.semantics.plausibility import physically_plausible
from envlex.world.environment import Environment, ObjectInfo, atom
from envlex.world.instruction import Clause, Description

G, ON, IN = frozenset({"IsGraspable"}), frozenset({"IsPlaceableOn"}), frozenset({"IsPlaceableIn"})


def _env(objects, *atoms):
    return Environment.make([ObjectInfo("Robot"), *objects], atoms)


KITCHEN = _env(
    [
        ObjectInfo("Mug_1", G),
        ObjectInfo("Bowl_1", G),
        ObjectInfo("Spoon_1", G),
        ObjectInfo("Table_1", ON),
        ObjectInfo("Counter_1", ON),
        ObjectInfo("Fridge_1", IN | {"Openable"}),
        ObjectInfo("Tv_1", frozenset({"Pressable"})),
    ],
    atom("On", "Mug_1", "Table_1"),
    atom("On", "Bowl_1", "Table_1"),
    atom("On", "Spoon_1", "Counter_1"),
)

# Learned elsewhere: "put the cup on the sink".
PUT = LexicalEntry(
    "put",
    parse_postcondition("(On ?v0 ?v1) & !(On ?v0 ?v2) & (Near Robot ?v1)"),
    (("?v0", "Cup_1"), ("?v1", "Sink_1"), ("?v2", "Table_2")),
)
CLAUSE = Clause("put", (Description.from_text("mug"), Description.from_text("counter")))


def rho_score(clause, env, grounder=None):
    """A stand-in for φ·θ: the mapped objects' best ρ with the clause, minus a little for
    every literal that already holds (it would not change anything)."""

    grounder = grounder or NameGrounder()

    def score(form: LogicalForm) -> float:
        rho = sum(max((grounder.rho(d, o, env) for d in clause.descriptions), default=0.0)
                  for o in form.objects)
        return rho - 0.1 * sum(lit.holds(env.atoms) for lit in form.postcondition)

    return score


def test_domains_follow_roles():
    doms = variable_domains(PUT, KITCHEN)
    assert doms["?v0"] == ["Bowl_1", "Mug_1", "Spoon_1"]  # what is put must be graspable
    assert doms["?v1"] == ["Counter_1", "Table_1"]  # where it goes must be IsPlaceableOn
    # ?v2 only occurs negated: only objects something stands on now make that literal change
    # anything.
    assert doms["?v2"] == ["Counter_1", "Table_1"]


def test_domains_without_informative_objects_keep_the_anchor_like_ones():
    bare = KITCHEN.with_atoms([])
    entry = LexicalEntry("take", parse_postcondition("!(On ?v0 ?v1) & (Grasping Robot ?v0)"),
                         (("?v0", "Mug_3"), ("?v1", "Counter_4")))
    doms = variable_domains(entry, bare, top_k=1)
    assert doms["?v0"] == ["Bowl_1", "Mug_1", "Spoon_1"]  # grasping changes something
    assert doms["?v1"] == ["Counter_1"]  # nothing is on anything: the anchor's category


def test_near_only_reaches_whole_objects():
    env = _env([ObjectInfo("Tv_1", frozenset({"Pressable"})), ObjectInfo("Tv_1PowerButton")])
    entry = LexicalEntry("go", parse_postcondition("(Near Robot ?v0)"), (("?v0", "Tv_2"),))
    assert variable_domains(entry, env)["?v0"] == ["Tv_1"]


def test_instantiation_picks_the_described_objects():
    res = instantiate(PUT, CLAUSE, KITCHEN, NameGrounder(), rho_score(CLAUSE, KITCHEN))
    assert not res.approximated
    assert res.best is not None
    assert res.best.postcondition == parse_postcondition(
        "(On Mug_1 Counter_1) & !(On Mug_1 Table_1) & (Near Robot Counter_1)"
    )
    assert res.best.entry == PUT
    assert res.explored >= len(res.forms) > 0
    assert res.space == 3 * 2 * 2


def test_instantiation_skips_noops_and_repeated_objects():
    env = KITCHEN.apply([atom("On", "Mug_1", "Counter_1"), atom("Near", "Robot", "Counter_1")],
                        [atom("On", "Mug_1", "Table_1")])
    res = instantiate(PUT, CLAUSE, env, NameGrounder(), rho_score(CLAUSE, env), keep=1000)
    posts = [f.postcondition for f in res.forms]
    assert not any(env.holds(p) for p in posts)
    assert all(len(set(o for _, o in f.mapping)) == len(f.mapping) for f in res.forms)
    assert all(physically_plausible(p, env) for p in posts)


def test_approximation_when_space_is_large():
    inst_mod.reset_stats()
    res = instantiate(PUT, CLAUSE, KITCHEN, NameGrounder(), rho_score(CLAUSE, KITCHEN),
                      exact_limit=10, top_k=2)
    assert res.approximated and res.space > 10
    assert res.explored <= 10
    assert res.best is not None
    assert {"Mug_1", "Counter_1"} <= set(res.best.objects)
    exact = instantiate(PUT, CLAUSE, KITCHEN, NameGrounder(), rho_score(CLAUSE, KITCHEN))
    assert inst_mod.STATS["calls"] == 2 and inst_mod.STATS["approximated"] == 1
    assert inst_mod.approximation_rate() == 0.5
    assert exact.explored > res.explored


def test_anchor_compatibility_prefers_same_object_then_category():
    env = _env([ObjectInfo("Cup_1", G), ObjectInfo("Cup_2", G), ObjectInfo("Plate_1", G),
                ObjectInfo("Tv_1", frozenset({"Pressable"}))])
    names = ("Cup_1", "Cup_2", "Plate_1", "Tv_1")
    scores = {o: anchor_compatibility(o, "Cup_1", env) for o in names}
    assert scores["Cup_1"] > scores["Cup_2"] > scores["Plate_1"] > scores["Tv_1"]
    assert anchor_compatibility("Cup_1", None, env) == 0.0


def test_approximation_uses_the_anchor_without_descriptions():
    # No descriptions: ρ says nothing, the anchoring (a mug on a table) decides.
    clause = Clause("put")
    entry = LexicalEntry("put", parse_postcondition("(Grasping Robot ?v0)"), (("?v0", "Spoon_7"),))
    res = instantiate(entry, clause, KITCHEN, NameGrounder(),
                      lambda f: 1.0 if f.objects == ("Spoon_1",) else 0.0, exact_limit=1, top_k=1)
    assert res.approximated
    # Top-1 by ρ (all tie: the first name) and top-1 by anchor compatibility (the spoon).
    assert [f.objects for f in res.forms] == [("Spoon_1",), ("Bowl_1",)]
    assert res.explored == 2


def test_empty_entry_is_a_noop():
    entry = LexicalEntry("wait", frozenset())
    assert instantiate(entry, Clause("wait"), KITCHEN, NameGrounder(), lambda f: 0.0).forms == []


def test_instantiation_is_deterministic():
    flat = instantiate(PUT, CLAUSE, KITCHEN, NameGrounder(), lambda f: 0.0, keep=50)
    again = instantiate(PUT, CLAUSE, KITCHEN, NameGrounder(), lambda f: 0.0, keep=50)
    assert flat.forms == again.forms
    assert [str(f) for f in flat.forms] == sorted(str(f) for f in flat.forms)


def test_physically_plausible():
    def ok(text, states=None):
        return physically_plausible(parse_postcondition(text), KITCHEN, states)

    assert ok("(On Mug_1 Counter_1) & (Near Robot Counter_1)")
    assert not ok("(Grasping Robot Table_1)")  # not graspable
    assert not ok("(On Mug_1 Tv_1)")  # not IsPlaceableOn
    assert not ok("(On Table_1 Counter_1)")  # a table cannot be carried
    assert ok("(In Mug_1 Fridge_1)")
    assert ok("(In Spoon_1 Mug_1)")  # into a graspable container (insert/add)
    assert not ok("(In Mug_1 Table_1)")
    assert not ok("(On Mug_1 Counter_1) & (On Mug_1 Table_1)")  # two supports
    assert not ok("(On Mug_1 Counter_1) & (Grasping Robot Mug_1)")  # held and put down
    assert not ok("(Near Mug_1 Counter_1)")
    assert not ok("(On Cup_9 Counter_1)")  # unknown object
    assert not ok("(Near Robot Tv_1) & !(Near Robot Tv_1)")
    assert ok("!(On Mug_1 Table_1)")
    assert not ok("(state Tv_1 IsOn)", {"Tv": {"IsOn"}})  # no button of this home switches it
    wired = Environment.make([*KITCHEN.objects, ObjectInfo("Tv_1PowerButton")], KITCHEN.atoms)
    assert physically_plausible(parse_postcondition("(state Tv_1 IsOn)"), wired, {"Tv": {"IsOn"}})
    assert not ok("(state Tv_1 Water)", {"Tv": {"IsOn"}})
    assert ok("(state Tv_1 Water)")  # without a state table states are not judged


def test_approximation_widens_a_cut_that_leaves_only_clashes():
    # Both variables prefer the mug (by ρ and by anchor): the top-1 cut is {mug} x {mug}.
    entry = LexicalEntry("take", parse_postcondition("(Grasping Robot ?v0) & (Grasping Robot ?v1)"),
                         (("?v0", "Mug_5"), ("?v1", "Mug_6")))
    clause = Clause("take", (Description.from_text("mug"),))
    res = instantiate(entry, clause, KITCHEN, NameGrounder(), rho_score(clause, KITCHEN),
                      exact_limit=1, top_k=1)
    assert res.approximated
    assert res.best is not None and "Mug_1" in res.best.objects


def test_training_entries_recover_their_demonstration(corpus):
    """In its own environment, an entry scored by agreement with its anchoring gives back the
    demonstrated change: domains, plausibility filters and the cut never lose the anchor."""
    from envlex.semantics.lexicon import (
        induce_lexicon,
        instance_environments,
        state_catalog,
        training_instances,
    )
    from envlex.world.veil import tuning_split

    fit, _ = tuning_split(corpus.train_ids, 13)
    insts = training_instances(corpus.examples(fit[::6]))
    by_origin = {i.origin: i for i in insts}
    states = state_catalog(instance_environments(insts))
    lex = induce_lexicon(insts)
    approximated = 0
    for entry in lex:
        inst = by_origin[entry.origin]
        anchor = set(entry.anchoring)

        def agree(form: LogicalForm, anchor=anchor) -> float:
            return len(anchor & set(form.mapping))

        res = instantiate(entry, inst.clause, inst.before, NameGrounder(), agree, states=states)
        approximated += res.approximated
        assert res.best is not None, entry
        assert res.best.postcondition == inst.postcondition, entry
    assert len(lex) > 20
    assert 0 < approximated < len(lex)


def test_best_first_equals_a_full_sort_by_score_then_text():
    import random

    from envlex.semantics.instantiate import _best_first

    forms = [
        LogicalForm.from_postcondition("put", parse_postcondition(f"(On Cup_{i} Table_1)"))
        for i in range(30)
    ]
    rng = random.Random(3)
    for keep in (0, 1, 5, 29, 30, 40):
        scored = [(float(rng.choice([0.0, 0.5, 1.0])), f) for f in forms]
        full = [f for _, _, f in sorted((-s, str(f), f) for s, f in scored)][: max(keep, 0)]
        assert _best_first(scored, keep) == full


def test_atom_index_answers_as_a_scan_of_every_atom() -> None:
    """The index of true atoms gives, for every literal, variable and object, the answer of
    checking each atom in turn: the variable's positions hold the object, the constants
    agree, other variables are free (a variable twice must be the object twice)."""
    import itertools
    import random

    from envlex.world.environment import Literal

    def scan(lit: Literal, var: str, obj: str, env: Environment) -> bool:
        args = lit.atom.args
        return any(
            len(a.args) == len(args)
            and all(
                (y == obj) if x == var else (x.startswith("?") or x == y)
                for x, y in zip(args, a.args, strict=True)
            )
            for a in env.atoms
            if a.pred == lit.atom.pred
        )

    rng = random.Random(5)
    names = ["Mug_1", "Bowl_1", "Table_1", "Counter_1", "Fridge_1", "Robot"]
    atoms = {atom("On", *rng.sample(names, 2)) for _ in range(12)}
    atoms |= {atom("Near", "Robot", n) for n in names[:3]} | {atom("On", "Mug_1", "Mug_1")}
    atoms |= {atom("state", "Fridge_1", "IsOpen"), atom("In", "Bowl_1", "Fridge_1")}
    env = _env([ObjectInfo(n, G | ON) for n in names if n != "Robot"], *atoms)
    index = domains_mod._AtomIndex(env)
    terms = ["?v0", "?v1", "Table_1", "Robot", "Mug_1"]
    lits = [
        Literal(atom(p, x, y), positive)
        for p in ("On", "Near", "In")
        for x, y in itertools.product(terms, repeat=2)
        for positive in (True, False)
    ] + [Literal(atom("state", "?v0", "IsOpen")), Literal(atom("state", "?v0", "IsOn"))]
    checked = 0
    for lit in lits:
        for var in ("?v0", "?v1"):
            if var not in lit.atom.args:
                continue
            for obj in names:
                assert index.matches(lit, var, obj) == scan(lit, var, obj, env), (lit, var, obj)
                checked += 1
    assert checked > 300


def test_valid_mappings_are_those_of_grounding_each_whole_mapping() -> None:
    """Judging each body literal once per assignment of its own variables gives the mappings,
    in the order and with the postconditions, of grounding every whole mapping and checking
    it: injective, no no-op, physically plausible, each postcondition once."""
    import itertools
    import random

    from envlex.semantics.plausibility import is_noop
    from envlex.world.environment import Literal

    def by_whole_mapping(entry, domains, env, states):
        out, seen = [], set()
        for objs in itertools.product(*(domains[v] for v in entry.variables)):
            if len(set(objs)) != len(objs):
                continue
            mapping = dict(zip(entry.variables, objs, strict=True))
            post = entry.ground(mapping)
            if post in seen or is_noop(post, env) or not physically_plausible(post, env, states):
                continue
            seen.add(post)
            out.append((tuple(sorted(mapping.items())), post))
        return out

    rng = random.Random(11)
    env = KITCHEN
    terms = ["?v0", "?v1", "?v2", "Robot", "Table_1", "Fridge_1"]
    pool = [
        Literal(atom(p, x, y), positive)
        for p in ("On", "In", "Near", "Grasping")
        for x, y in itertools.product(terms, repeat=2)
        if x != y
        for positive in (True, False)
    ] + [Literal(atom("state", v, s), pos) for v in terms[:3] for s in ("IsOpen", "IsOn")
         for pos in (True, False)]
    states = {"Fridge": frozenset({"IsOpen"}), "Tv": frozenset({"IsOn"})}
    names = [o for o in env.names if o != "Robot"]
    nonempty = 0
    for _ in range(300):
        body = frozenset(rng.sample(pool, rng.randint(1, 4)))
        entry = LexicalEntry("v", body, ())
        domains = {v: rng.sample(names, rng.randint(1, len(names))) for v in entry.variables}
        for st in (None, states):
            got = inst_mod._valid_mappings(entry, domains, env, st)
            assert got == by_whole_mapping(entry, domains, env, st), body
            nonempty += bool(got)
    assert nonempty > 30
