"""The oracle row of Table 3: each test clause's demonstrated postcondition, planned as the
model rows plan (same solver: checks, pruning, shaping)."""

from __future__ import annotations

from conftest import needs_veil

from envlex.evaluation.oracle_realized import OracleSystem
from envlex.evaluation.rows import MODEL_VARIANTS, ROW_KEYS, select_rows
from envlex.semantics.logical_form import changed_postcondition, format_postcondition
from envlex.world.instruction import TextInput


def test_oracle_is_a_table_row_but_not_a_model() -> None:
    assert "oracle" in ROW_KEYS and "oracle" not in MODEL_VARIANTS
    assert select_rows("oracle")[0].label == "Oracle: demonstrated postconditions"
    assert select_rows("oracle")[0].paper_ied == ""  # the paper has no such row


@needs_veil
def test_the_setup_builds_the_oracle_over_the_test_texts(corpus) -> None:  # noqa: ANN001
    """The row's system plans each clause's demonstrated postcondition of a test text with
    the setup's solver, and reaches part of the demonstrated change (END)."""
    from envlex.config import load_config
    from envlex.evaluation.corpus_setup import CorpusSetup
    from envlex.evaluation.metrics import end
    from envlex.planning.planners import make_planner
    from envlex.world.simulator import default_simulator

    config = load_config(None)
    setup = CorpusSetup(
        corpus, config, make_planner(None, config), default_simulator(), limit=2
    )
    system = setup.system(select_rows("oracle")[0])
    assert isinstance(system, OracleSystem) and system.solver is setup.goal_solver
    ex = setup.test_examples[0]
    pred = system.predict(TextInput(ex.id, ex.text, (), ex.demo.initial))
    sim = setup.simulator
    final = sim.run(ex.demo.initial, pred.actions).env
    gold = sim.run(ex.demo.initial, ex.demo.actions).env
    assert end(ex.demo.initial, final, gold) > 0.0
    # each clause with a demonstrated change gets exactly that change as its goal
    for i, tr in enumerate(pred.trace):
        before, acts, after = ex.segment(i)
        demo = changed_postcondition(before.atoms, after.atoms) if acts else frozenset()
        assert tr.postcondition == (format_postcondition(demo) if demo else "")
    assert {t.source for t in pred.trace if t.postcondition} == {"oracle"}
