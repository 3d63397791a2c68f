"""Layering: the subpackages import only downward (``LAYERS``), there is no import circle, only the CLI layer
(robonaldo/cli/) composes the config, and nothing imports the CLI."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "robonaldo"
# bottom to top: a module may import its own package and the ones before it (motion sits on the simulator's scene)
LAYERS = ("core", "sim", "motion", "task", "lineage", "learn", "results", "deploy", "cli")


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
        if path.parent == PACKAGE / "cli":
            continue
        bad = {m for m in imported_modules(path) if m.startswith("robonaldo.cli")}
        if bad:
            offenders[str(path.relative_to(PACKAGE))] = sorted(bad)
    assert not offenders, offenders


def test_every_module_lives_in_a_layer_and_the_layers_import_only_downward():
    g = _graph()
    graph = g.import_graph()
    top = {m: m.split(".")[1] for m in graph if m.count(".") >= 1}
    assert {t for t in top.values() if t != "conf"} == set(LAYERS), sorted(set(top.values()))
    assert [m for m in graph if m.count(".") == 0] == ["robonaldo"]
    rank = {name: i for i, name in enumerate(LAYERS)}
    up = sorted((a, b) for a, targets in graph.items() if a in top for b in targets
                if b in top and rank[top[b]] > rank[top[a]])
    assert not up, up
    for name in LAYERS:   # each package says what it is and what it may import
        doc = ast.get_docstring(ast.parse((PACKAGE / name / "__init__.py").read_text()))
        assert doc and "Import" in doc, name


def _graph():
    import importlib.util
    import sys

    path = PACKAGE.parent / "benchmarks" / "import_graph.py"
    spec = importlib.util.spec_from_file_location("import_graph", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["import_graph"] = mod
    spec.loader.exec_module(mod)
    return mod


def test_no_import_circle_not_even_under_type_checking():
    g = _graph()
    summary = g.summary()
    assert summary["circles"] == [] and summary["upward_arrows"] == [], summary
    assert summary["modules"] > 40   # the counter sees the package


def test_the_report_reads_results_without_torch_or_the_evaluator():
    import subprocess
    import sys

    code = ("import sys, robonaldo.results.report; bad = [m for m in ('torch', 'robonaldo.results.evaluation', 'robonaldo.task.env') "
            "if m in sys.modules]; print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_the_term_modules_know_the_task_by_its_protocol_not_the_environment():
    for name in ("observations", "rewards", "terminations", "events", "managers", "modes", "planner"):
        mods = imported_modules(next(PACKAGE.rglob(f"{name}.py")))
        assert not {m for m in mods if m.endswith(".env") or m.endswith(".env.SoccerEnv")}, (name, mods)


def protocol_members(cls) -> set[str]:
    """The attributes a structural protocol declares (its own and its bases')."""
    return {k for c in cls.__mro__ if c.__module__ == cls.__module__ for k in vars(c).get("__annotations__", {})}


def attributes_read(path: Path) -> dict[str, set[str]]:
    """For each function of ``path`` with a parameter annotated with a context protocol: the protocol's name, and
    the attributes the function reads of that parameter (``env.x``, first level)."""
    reads: dict[str, set[str]] = {}
    for fn in ast.walk(ast.parse(path.read_text())):
        if not isinstance(fn, ast.FunctionDef):
            continue
        for arg in fn.args.args:
            ann = arg.annotation
            name = ann.value if isinstance(ann, ast.Constant) else getattr(ann, "id", None)
            if name not in ("TaskContext", "ObservationContext"):
                continue
            got = reads.setdefault(name, set())
            for node in ast.walk(fn):
                if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == arg.arg:
                    got.add(node.attr)
    return reads


def test_the_terms_read_only_what_their_protocol_declares():
    """Each term, manager, mode and planner function reads of the task only what ``TaskContext`` declares, and each
    observation term only what ``ObservationContext`` declares (which the deploy loop's view implements)."""
    from robonaldo.task.context import ObservationContext, TaskContext

    declared = {"TaskContext": protocol_members(TaskContext), "ObservationContext": protocol_members(ObservationContext)}
    assert declared["ObservationContext"] < declared["TaskContext"]
    seen = set()
    for name in ("observations", "rewards", "terminations", "events", "managers", "modes", "planner"):
        for protocol, attrs in attributes_read(next(PACKAGE.rglob(f"task/{name}.py"))).items():
            assert attrs <= declared[protocol], (name, protocol, sorted(attrs - declared[protocol]))
            if name == "observations":
                assert protocol == "ObservationContext", "observation terms read the observation context"
            seen |= attrs
    assert {"robot", "ball", "contacts", "ref"} <= seen


def test_the_deploy_view_is_an_observation_context():
    """The deploy loop's view has exactly the observation context's attributes: a term that reads the task in
    training reads the same names on the robot."""
    import dataclasses

    from robonaldo.deploy.loop import DeployView
    from robonaldo.task.context import ObservationContext

    assert {f.name for f in dataclasses.fields(DeployView)} == protocol_members(ObservationContext)
