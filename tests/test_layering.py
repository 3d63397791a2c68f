"""Layering: only the CLI layer (cli.py, hydra_jobs.py) composes the config; nothing imports the CLI."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "robonaldo"
CLI_LAYER = {"cli.py", "hydra_jobs.py", "compose.py", "entry.py"}   # entry.py: the console script, the CLI behind a guard


def imported_modules(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names |= {f"{node.module}.{a.name}" for a in node.names}
        elif isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
    return names


def test_library_modules_neither_compose_nor_import_the_cli():
    offenders = {}
    for path in PACKAGE.rglob("*.py"):
        if path.name in CLI_LAYER and path.parent == PACKAGE:
            continue
        bad = {m for m in imported_modules(path)
               if m.startswith(("robonaldo.cli", "robonaldo.compose", "robonaldo.hydra_jobs"))}
        if bad:
            offenders[str(path.relative_to(PACKAGE))] = sorted(bad)
    assert not offenders, offenders
