"""The parser's plain-data graph: the same graph as its networkx form, and no networkx import."""

from __future__ import annotations

import subprocess
import sys

import pytest

from envlex.language.flow import FlowGraph
from envlex.language.parse import _flow, parse, parse_graph, reduce_graph

TEXTS = [
    "Take the cup. Put it in the sink! Wash the plate",
    "Put the pot on the stove and turn off the stove when the water is boiling",
    "When the water is boiling, add the ramen and stir it. Serve it",
    "Pour the coffee into the mug until it is full, then add syrup",
    "If the tv is on, turn it off. Otherwise turn it on",
    "",
]


def test_edges_in_insertion_order_with_their_data() -> None:
    g = FlowGraph(text="t")
    g.add_edge(0, 1, label="next")
    g.add_edge(0, 2, label="true")
    g.add_node(1, kind="frame")
    assert g.nodes[1] == {"kind": "frame"} and g.nodes[2] == {}
    assert g.out_edges(0, data=True) == [(0, 1, {"label": "next"}), (0, 2, {"label": "true"})]
    assert g.in_edges(2) == [(0, 2)] and g.has_edge(0, 2) and not g.has_edge(2, 0)
    g.remove_edge(0, 1)
    g.add_edge(0, 1, label="false")
    assert [v for _, v in g.out_edges(0)] == [2, 1]
    assert list(g.edges()) == [(0, 2, {"label": "true"}), (0, 1, {"label": "false"})]
    with pytest.raises(KeyError):
        g.remove_edge(1, 0)


@pytest.mark.parametrize("text", TEXTS)
def test_networkx_form_is_the_same_graph(text: str) -> None:
    flow = _flow(text, None)
    nx_graph = parse_graph(text)
    assert list(nx_graph.nodes(data=True)) == list(flow.nodes.items())
    assert list(nx_graph.edges(data=True)) == list(flow.edges())
    assert nx_graph.graph == flow.graph
    # walking either gives the clauses parse() gives
    assert reduce_graph(nx_graph) == reduce_graph(flow) == parse(text)
    assert reduce_graph(nx_graph, defer=True) == parse(text, defer=True)


def test_parsing_does_not_import_networkx() -> None:
    code = (
        "import sys; from envlex.language.parse import parse; "
        "parse('if the tv is on, turn it off'); print('networkx' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
