"""The rows of the paper's Table "Simulation results and ablations" (``conf/experiment/<row>.yaml``) and what
the code implements.

A row is data: its regime and its *chain*, the trained stages from the root, each a ``{stage, method,
ablation}``. A trained run records the same chain (``robonaldo.runs``), so a result belongs to a row exactly
when its checkpoint's chain and its regime equal the row's. Whether a row can be produced follows from the
registry below, the one place that says which stages, methods and ablations the code implements.
"""

from __future__ import annotations

import re
from importlib import resources

from robonaldo.config import ExperimentCfg
from robonaldo.features import IMPLEMENTED_ABLATIONS, IMPLEMENTED_METHODS, IMPLEMENTED_STAGES

ChainKey = tuple[tuple[int, str, str], ...]


def missing_features(chain: list) -> list[str]:
    """The features a chain needs that the code does not implement, e.g. ``["stage 3", "method amp"]``.
    ``chain``: ``ChainStepCfg`` objects or dicts with ``stage``, ``method``, ``ablation``."""
    missing: list[str] = []
    for stage, method, ablation in chain_key(chain):
        for what, value, known in (("stage", stage, IMPLEMENTED_STAGES), ("method", method, IMPLEMENTED_METHODS),
                                   ("ablation", ablation, IMPLEMENTED_ABLATIONS)):
            name = f"{what} {value}"
            if value not in known and name not in missing:
                missing.append(name)
    return missing


def chain_key(chain: list) -> ChainKey:
    """The comparable form of a chain: ``((stage, method, ablation), ...)`` from the root."""
    def get(step, k):
        return step[k] if isinstance(step, dict) else getattr(step, k)

    return tuple((int(get(s, "stage")), str(get(s, "method")), str(get(s, "ablation"))) for s in chain)


def describe_chain(chain: list) -> str:
    """``S1 -> S2`` for RoboNaldo without ablation, else ``S1 -> S2 (amp, hdmi_reward)`` per step."""
    parts = []
    for stage, method, ablation in chain_key(chain):
        extra = [x for x, default in ((method, "robonaldo"), (ablation, "none")) if x != default]
        parts.append(f"S{stage}" + (f" ({', '.join(extra)})" if extra else ""))
    return " -> ".join(parts) if parts else "(no chain)"


def plain_label(label: str) -> str:
    """A row's LaTeX label as plain text, for messages and figures: ``\\method{} stage~3`` -> ``RoboNaldo stage 3``."""
    text = label.replace(r"\method{}", "RoboNaldo").replace(r"$\!\to\!$", " -> ").replace("~", " ")
    return re.sub(r"[\\${}]", "", text)


def table_rows() -> list[ExperimentCfg]:
    """The rows of Table 1 in the paper's order, validated against ``ExperimentCfg``."""
    import yaml
    from omegaconf import OmegaConf

    root = resources.files("robonaldo.conf").joinpath("experiment")
    rows = []
    for f in root.iterdir():
        if f.name.endswith(".yaml") and f.name != "none.yaml":
            data = yaml.safe_load(f.read_text())["experiment"]
            rows.append(OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(ExperimentCfg), data)))
    return sorted(rows, key=lambda r: r.order)


def row_of(chain: list, regime: str, rows: list[ExperimentCfg]) -> ExperimentCfg | None:
    """The row whose chain and regime equal these exactly, or None."""
    key = chain_key(chain)
    for r in rows:
        if chain_key(r.chain) == key and r.regime == regime:
            return r
    return None


def is_implemented(row: ExperimentCfg) -> bool:
    return not missing_features(row.chain)



def experiment_status(root) -> list[dict]:
    """Each Table-1 row: whether the code can produce it (else what it needs), how many trained lineages have its
    chain under ``root``/train, and how many eval results under ``root`` are placed in it."""
    from pathlib import Path

    from robonaldo.runs import find_runs, load_infos, newest_per_training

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
        from robonaldo.report import find_results, place

        for row, results in place(find_results([str(root)])).rows.items():
            placed[row] = len(results)
    out = []
    for r in table_rows():
        missing = missing_features(r.chain)
        key = chain_key(r.chain)
        out.append({"order": r.order, "row": r.row, "regime": r.regime, "chain": describe_chain(r.chain),
                    "status": "trainable" if not missing else f"not implemented: needs {', '.join(missing)}",
                    "trained_lineages": len(trained.get(key, [])), "training": trained.get(key, []),
                    "budget": [step.budget for step in r.chain], "results": placed.get(r.row, 0)})
    return out
