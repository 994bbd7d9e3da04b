"""The control-flow graph the parser builds, as plain data, and its networkx form.

The parser needs five operations of a directed graph (add a node, add, find and remove an
edge, the edges into and out of a node). :class:`FlowGraph` holds them in insertion-ordered
dicts, as :class:`networkx.DiGraph` does, so that ``envlex run`` parses without importing
networkx (a tenth of a second of its start-up). :meth:`FlowGraph.to_networkx` gives the
same graph as a ``networkx.DiGraph`` — what :func:`envlex.language.parse.parse_graph`
returns, to inspect, draw or walk with networkx's algorithms.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    import networkx as nx

EdgeData = dict[str, object]


class FlowLike(Protocol):
    """What walking a control-flow graph reads: a ``networkx.DiGraph`` or a :class:`FlowGraph`."""

    @property
    def graph(self) -> dict[str, Any]: ...

    @property
    def nodes(self) -> Any: ...

    def out_edges(self, node: int, data: bool = ...) -> Any: ...


class FlowGraph:
    """A directed graph with node and edge attributes, in insertion order.

    The subset of :class:`networkx.DiGraph`'s interface the parser uses, with the same
    meaning: ``nodes[n]`` is node ``n``'s attribute dict, ``graph`` the graph's own.
    """

    def __init__(self, **attrs: object) -> None:
        self.graph: dict[str, Any] = dict(attrs)
        self._nodes: dict[int, dict[str, object]] = {}
        self._succ: dict[int, dict[int, EdgeData]] = {}
        self._pred: dict[int, dict[int, EdgeData]] = {}

    @property
    def nodes(self) -> Mapping[int, dict[str, object]]:
        """Node → its attributes."""
        return self._nodes

    def add_node(self, node: int, **attrs: object) -> None:
        """Add ``node`` (or update its attributes)."""
        if node not in self._nodes:
            self._nodes[node] = {}
            self._succ[node] = {}
            self._pred[node] = {}
        self._nodes[node].update(attrs)

    def add_edge(self, u: int, v: int, **attrs: object) -> None:
        """Add the edge ``u → v`` (its endpoints too), or update its attributes."""
        self.add_node(u)
        self.add_node(v)
        data = self._succ[u].get(v)
        if data is None:
            data = self._succ[u][v] = self._pred[v][u] = {}
        data.update(attrs)

    def has_edge(self, u: int, v: int) -> bool:
        """Whether the edge ``u → v`` is in the graph."""
        return v in self._succ.get(u, {})

    def remove_edge(self, u: int, v: int) -> None:
        """Remove the edge ``u → v``; ``KeyError`` when it is absent."""
        del self._succ[u][v]
        del self._pred[v][u]

    def out_edges(self, node: int, data: bool = False) -> list[Any]:
        """The edges out of ``node``, as ``(node, v)`` or ``(node, v, data)``."""
        succ = self._succ.get(node, {})
        return [(node, v, d) if data else (node, v) for v, d in succ.items()]

    def in_edges(self, node: int, data: bool = False) -> list[Any]:
        """The edges into ``node``, as ``(u, node)`` or ``(u, node, data)``."""
        pred = self._pred.get(node, {})
        return [(u, node, d) if data else (u, node) for u, d in pred.items()]

    def edges(self) -> Iterator[tuple[int, int, EdgeData]]:
        """Every edge with its data, node by node."""
        for u, succ in self._succ.items():
            for v, d in succ.items():
                yield u, v, d

    def to_networkx(self) -> nx.DiGraph:
        """The same graph as a ``networkx.DiGraph``: nodes, edges and attributes in order."""
        import networkx as nx

        out = nx.DiGraph(**self.graph)
        for n, attrs in self._nodes.items():
            out.add_node(n, **attrs)
        for u, v, d in self.edges():
            out.add_edge(u, v, **d)
        return out
