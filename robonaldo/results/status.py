"""``robonaldo experiments``: each Table-1 row's state, from the run store and the report's placement of results
(above both ``runs`` and ``report``)."""

from __future__ import annotations

from pathlib import Path

from robonaldo.core.chain import chain_key, describe_chain, unbuilt_steps
from robonaldo.lineage.experiments import table_rows
from robonaldo.results.report import find_results, place
from robonaldo.lineage.runs import find_runs, load_infos, newest_per_training


def experiment_status(root) -> list[dict]:
    """Each Table-1 row: whether the code can produce it (else what it needs), how many trained lineages have its
    chain under ``root``/train, and how many eval results under ``root`` are placed in it."""
    root = Path(root)
    runs = newest_per_training(find_runs(root / "train")) if (root / "train").is_dir() else []   # one per lineage
    trained: dict[tuple, list[dict]] = {}
    for r in runs:
        if r.chain and r.newest_checkpoint is not None:
            progress = load_infos(r.newest_checkpoint).get("progress") or {}
            trained.setdefault(chain_key(r.chain), []).append(
                {"iterations": progress.get("iterations", r.iterations), "env_steps": progress.get("env_steps")})
    placed: dict[str, int] = {}
    if root.is_dir() and any(root.rglob("summary.json")):
        for row, results in place(find_results([str(root)])).rows.items():
            placed[row] = len(results)
    out = []
    for r in table_rows():
        missing = unbuilt_steps(r.chain)
        key = chain_key(r.chain)
        out.append({"order": r.order, "row": r.row, "regime": r.regime, "chain": describe_chain(r.chain),
                    "status": "trainable" if not missing else f"not implemented: needs {', '.join(missing)}",
                    "trained_lineages": len(trained.get(key, [])), "training": trained.get(key, []),
                    "budget": [step.budget for step in r.chain], "results": placed.get(r.row, 0)})
    return out
