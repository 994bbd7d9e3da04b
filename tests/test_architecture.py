"""The layout: imports flow one way, no cycles, no oversized files, fakes fit the seams.

Layers, lowest first: base (config, errors, files, protocols, versions) → world → planning
→ language → semantics → model → evaluation → pipeline → presentation (report, server) → front ends
(cli, bench). A module may import
its own layer and the ones below; a front end only its own package and the layers below.
Imports made for the type checker only (``if TYPE_CHECKING:``) do not count: they are not
run. Lazy imports inside functions count.
"""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import networkx as nx
import pytest

import envlex.protocols as protocols

SRC = Path(__file__).resolve().parents[1] / "src" / "envlex"

LAYERS: dict[str, int] = {
    "": 0,  # envlex/__init__.py
    "config": 0,
    "errors": 0,
    "files": 0,
    "versions": 0,
    "workers": 0,
    "protocols": 0,
    "world": 1,
    "planning": 2,
    "language": 3,
    "semantics": 4,
    "model": 5,
    "ubl": 5,
    "evaluation": 6,
    "pipeline": 7,
    # presentation: what people see (pictures, report.html, the web app); above the pipeline,
    # below the front ends, so the CLI (envlex serve, run --picture, report) and the
    # benchmarks can both use it while front ends still never import each other
    "report": 8,
    "server": 8,
    "cli": 9,
    "bench": 9,
    "__main__": 9,
}
FRONT_ENDS = frozenset({"cli", "bench", "__main__"})
MAX_LINES = 500


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(SRC.rglob("*.py"))}


def _type_checking_block(node: ast.AST) -> bool:
    if not isinstance(node, ast.If):
        return False
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(path: Path, known: set[str]) -> set[str]:
    """The envlex modules ``path`` imports at run time (module level or inside functions)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out: set[str] = set()

    def visit(node: ast.AST) -> None:
        if _type_checking_block(node):
            for child in node.orelse:  # type: ignore[attr-defined]
                visit(child)
            return
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("envlex"))
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.startswith("envlex"):
                for alias in node.names:
                    sub = f"{node.module}.{alias.name}"
                    out.add(sub if sub in known else node.module)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return out


def _layer(module: str) -> tuple[str, int]:
    parts = module.split(".")
    top = parts[1] if len(parts) > 1 else ""
    assert top in LAYERS, f"{module}: no layer for envlex.{top} (add it to LAYERS)"
    return top, LAYERS[top]


def _graph() -> nx.DiGraph:
    mods = _modules()
    g = nx.DiGraph()
    for name, path in mods.items():
        g.add_node(name)
        for target in _imports(path, set(mods)):
            if target != name:
                g.add_edge(name, target)
    return g


GRAPH = _graph()


def test_every_module_has_a_layer() -> None:
    for module in GRAPH.nodes:
        _layer(module)


def test_imports_flow_one_way() -> None:
    wrong = []
    for a, b in GRAPH.edges:
        (ta, la), (tb, lb) = _layer(a), _layer(b)
        if lb > la:
            wrong.append(f"{a} (layer {ta}) imports {b} (layer {tb}), which is above it")
        elif tb in FRONT_ENDS and tb != ta and ta != "__main__":
            wrong.append(f"{a} imports the front end {b}")
    assert not wrong, "\n".join(wrong)


def test_no_import_cycles() -> None:
    cycles = list(nx.simple_cycles(GRAPH))
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles[:5])


def test_the_check_sees_a_violation() -> None:
    # The checker itself: an upward import and a type-only one, in a throwaway module text.
    src = (
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from envlex.model.train import Model\n"
        "def f():\n    from envlex.pipeline import Pipeline\n"
    )
    tmp = SRC.parent / "_architecture_probe.py"
    try:
        tmp.write_text(src, encoding="utf-8")
        assert _imports(tmp, set(_modules())) == {"envlex.pipeline"}
    finally:
        tmp.unlink()


def test_source_files_stay_small() -> None:
    big = {
        str(p.relative_to(SRC)): n
        for p in SRC.rglob("*.py")
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES
    }
    assert not big, f"files over {MAX_LINES} lines: {big}"


@pytest.mark.parametrize(
    ("fake", "protocol"),
    [
        ("RuleSimulator", "Simulator"),
        ("EffectSimulator", "Simulator"),
        ("ScriptedPlanner", "Planner"),
        ("HeadGrounder", "Grounder"),
        ("NameGrounder", "Grounder"),
    ],
)
def test_fakes_keep_the_protocols_methods(fake: str, protocol: str) -> None:
    import fakes

    proto = getattr(protocols, protocol)
    cls = getattr(fakes, fake)
    wanted = {
        n
        for n, v in vars(proto).items()
        if inspect.isfunction(v) and not n.startswith("_")
    }
    for name in wanted:
        assert callable(getattr(cls, name, None)), f"{fake} lacks {protocol}.{name}"
        want = list(inspect.signature(getattr(proto, name)).parameters)
        have = list(inspect.signature(getattr(cls, name)).parameters)
        assert have[: len(want)] == want, f"{fake}.{name}{have} does not match {want}"
