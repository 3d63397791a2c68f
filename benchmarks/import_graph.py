"""The package's import graph, counted: modules, levels, import arrows, arrows that run back up, and circles.

- An arrow is one module importing another of the package (anywhere in the file: top level, inside a function, or
  under ``TYPE_CHECKING``; ``--runtime`` leaves the ``TYPE_CHECKING`` ones out). ``from robonaldo.x import y``
  points at ``robonaldo.x.y`` where that is a module, else at ``robonaldo.x``.
- A circle is a strongly connected component of more than one module.
- Levels: modules in a circle are collapsed into one node; a node that imports nothing is level 0, any other is one
  above the highest it imports. Arrows that run back up: the back edges of a depth-first search in sorted module
  order (each closes a circle; removing them all leaves no circle).

    python benchmarks/import_graph.py [--runtime] [--json]

Used by tests/test_layering.py.
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "robonaldo"


def module_name(path: Path, root: Path = PACKAGE) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            out |= {id(n) for child in node.body for n in ast.walk(child)}
    return out


def import_graph(root: Path = PACKAGE, runtime: bool = False) -> dict[str, set[str]]:
    """Module -> the package modules it imports."""
    files = {module_name(p, root): p for p in sorted(root.rglob("*.py"))}
    graph: dict[str, set[str]] = {m: set() for m in files}
    for mod, path in files.items():
        tree = ast.parse(path.read_text())
        skip = _type_checking_nodes(tree) if runtime else set()
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
            targets = []
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                targets = [f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in files else node.module
                           for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            graph[mod] |= {t for t in targets if t in files and t != mod}
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan), largest first."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(10_000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out, key=len, reverse=True)


def levels(graph: dict[str, set[str]]) -> dict[str, int]:
    comp_of = {m: i for i, comp in enumerate(circles(graph)) for m in comp}
    node = {m: comp_of.get(m, m) for m in graph}
    members: dict = {}
    for m, n in node.items():
        members.setdefault(n, []).append(m)
    memo: dict = {}

    def level(n):
        if n not in memo:
            memo[n] = -1   # no circle remains between collapsed nodes
            below = {node[t] for m in members[n] for t in graph[m]} - {n}
            memo[n] = 1 + max((level(b) for b in below), default=-1)
        return memo[n]

    return {m: level(node[m]) for m in graph}


def back_edges(graph: dict[str, set[str]]) -> list[tuple[str, str]]:
    state, out = {}, []

    def visit(v):
        state[v] = 1
        for w in sorted(graph[v]):
            if state.get(w) == 1:
                out.append((v, w))
            elif w not in state:
                visit(w)
        state[v] = 2

    for v in sorted(graph):
        if v not in state:
            visit(v)
    return out


def summary(root: Path = PACKAGE, runtime: bool = False) -> dict:
    graph = import_graph(root, runtime)
    lv = levels(graph)
    found = circles(graph)
    return {"modules": len(graph), "levels": max(lv.values()) + 1 if lv else 0,
            "arrows": sum(len(v) for v in graph.values()), "upward_arrows": back_edges(graph),
            "circles": found, "largest_circle": max((len(c) for c in found), default=0)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runtime", action="store_true", help="leave the TYPE_CHECKING imports out")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    s = summary(runtime=args.runtime)
    if args.json:
        print(json.dumps(s, indent=1))
        return
    print(f"{s['modules']} modules on {s['levels']} levels, {s['arrows']} import arrows, "
          f"{len(s['upward_arrows'])} running back up, {len(s['circles'])} circles (largest {s['largest_circle']})")
    for a, b in s["upward_arrows"]:
        print(f"  up: {a} -> {b}")
    for c in s["circles"]:
        print(f"  circle of {len(c)}: {', '.join(c)}")


if __name__ == "__main__":
    main()
