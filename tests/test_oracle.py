"""The oracle row: each clause's demonstrated postcondition, planned and shaped like the model's."""

from __future__ import annotations

from dataclasses import dataclass

import pytest
from conftest import needs_veil

from envlex.evaluation.experiment import ROW_KEYS, CorpusSetup, select_rows
from envlex.evaluation.oracle import OracleSystem, demonstrated_postconditions
from envlex.evaluation.system import TextInput
from envlex.language.clause import Clause, Description
from envlex.model.inference import Components, InferenceConfig
from envlex.semantics.logical_form import format_postcondition, parse_postcondition
from envlex.world.action import Action
from envlex.world.environment import Environment, ObjectInfo, atom


@dataclass(frozen=True)
class Sol:
    status: str
    actions: tuple[Action, ...]


class Planner:
    """Records the goals and environments it is asked about; one action per goal."""

    def __init__(self, unsolvable: frozenset[str] = frozenset()) -> None:
        self.goals: list[tuple[str, Environment]] = []
        self.unsolvable = unsolvable
        self.effects: dict[Action, frozenset] = {}

    def solve(self, env, goal, planner):  # noqa: ANN001, ANN201
        text = format_postcondition(goal)
        self.goals.append((text, env))
        if text in self.unsolvable:
            return Sol("unsolvable", ())
        act = Action("press", (f"goal{len(self.effects)}",))
        self.effects[act] = frozenset(goal)
        return Sol("solved", (act,))


@dataclass(frozen=True)
class Run:
    env: Environment
    inapplicable: int = 0


class Simulator:
    def __init__(self, planner: Planner) -> None:
        self.planner = planner

    def run(self, env, actions):  # noqa: ANN001, ANN201
        for a in actions:
            goal = self.planner.effects[a]
            env = env.apply(
                [x.atom for x in goal if x.positive], [x.atom for x in goal if not x.positive]
            )
        return Run(env)


def home() -> Environment:
    objs = [
        ObjectInfo("Robot"),
        ObjectInfo("Cup_1", frozenset({"IsGraspable"})),
        ObjectInfo("Table_1", frozenset({"IsPlaceableOn"})),
        ObjectInfo("Sink_1", frozenset({"IsPlaceableOn"})),
    ]
    return Environment.make(objs, [atom("On", "Cup_1", "Sink_1")])


def oracle(posts: list[str], planner: Planner) -> OracleSystem:
    comp = Components(None, planner, Simulator(planner), solve=planner.solve, solved="solved")
    return OracleSystem({7: [parse_postcondition(p) for p in posts]}, comp, InferenceConfig())


def text(n: int) -> TextInput:
    clauses = tuple(Clause("take", (Description.from_text("cup"),)) for _ in range(n))
    return TextInput(7, "take the cup", clauses, home())


def test_plans_each_demonstrated_postcondition_from_the_environment_reached() -> None:
    planner = Planner()
    posts = ["(Grasping Robot Cup_1) & !(On Cup_1 Sink_1)", "", "(On Cup_1 Table_1)"]
    pred = oracle(posts, planner).predict(text(3))
    assert [g for g, _ in planner.goals] == [
        "(Grasping Robot Cup_1) & !(On Cup_1 Sink_1)",
        "(On Cup_1 Table_1)",
    ]
    # the second goal is planned after the first one's effect, not from the initial state
    second_env = planner.goals[1][1]
    assert atom("Grasping", "Robot", "Cup_1") in second_env.atoms
    assert atom("On", "Cup_1", "Sink_1") not in second_env.atoms
    assert len(pred.actions) == 2 and [t.source for t in pred.trace] == ["oracle"] * 3
    assert pred.trace[1].plan == () and pred.trace[2].postcondition == "(On Cup_1 Table_1)"


def test_unreachable_goal_adds_nothing_and_the_text_goes_on() -> None:
    planner = Planner(unsolvable=frozenset({"(On Cup_1 Table_1)"}))
    pred = oracle(["(On Cup_1 Table_1)", "(Grasping Robot Cup_1)"], planner).predict(text(2))
    assert len(pred.actions) == 1 and pred.trace[0].extra == {"solved": False}
    assert pred.trace[1].extra == {"solved": True}


def test_unknown_text_is_an_error() -> None:
    sys = oracle([], Planner())
    with pytest.raises(KeyError):
        sys.predict(TextInput(8, "", (), home()))


def test_oracle_is_a_table_row() -> None:
    assert "oracle" in ROW_KEYS
    assert select_rows("oracle")[0].label == "Oracle: demonstrated postconditions"


@needs_veil
def test_corpus_oracle_reaches_the_demonstration_on_a_training_text(corpus) -> None:  # noqa: ANN001
    """With the real planner and simulator, planning a training text's demonstrated
    postconditions reproduces most of its demonstrated change (END), and the setup builds the
    row from the test texts."""
    from envlex.config import load_config
    from envlex.evaluation.metrics import end
    from envlex.evaluation.oracle import make_oracle_system
    from envlex.planning.planners import make_planner
    from envlex.world.simulator import default_simulator

    config = load_config(None)
    planner, sim = make_planner(None, config), default_simulator()
    ex = corpus[corpus.train_ids[0]]
    posts = demonstrated_postconditions(ex)
    assert len(posts) == len(ex.clauses) and any(posts)
    system = make_oracle_system([ex], planner, sim, config.get("model"))
    pred = system.predict(TextInput(ex.id, ex.text, tuple(c.clause for c in ex.clauses),
                                    ex.demo.initial))
    final = sim.run(ex.demo.initial, pred.actions).env
    gold = sim.run(ex.demo.initial, ex.demo.actions).env
    assert end(ex.demo.initial, final, gold) > 0.5
    setup = CorpusSetup(corpus, config, limit=1)
    row = select_rows("oracle")[0]
    assert isinstance(setup.system(row), OracleSystem)
