"""The rows of the paper's Table "Simulation results and ablations" (``conf/experiment/<row>.yaml``) and what
what they need.

A row is data: its regime and its *chain*, the trained stages from the root, each a ``{stage, method,
ablation}``. A trained run records the same chain (``robonaldo.lineage.runs``), so a result belongs to a row exactly
when its checkpoint's chain and its regime equal the row's. Whether a row can be produced follows from the
registry of ``robonaldo.core.chain``, the one place that says which stages, methods and ablations the code implements.
"""

from __future__ import annotations

import functools
import re
from importlib import resources

from robonaldo.core.chain import chain_key, unbuilt_steps
from robonaldo.core.config import ExperimentCfg

def plain_label(label: str) -> str:
    """A row's LaTeX label as plain text, for messages and figures: ``\\method{} stage~3`` -> ``RoboNaldo stage 3``."""
    text = label.replace(r"\method{}", "RoboNaldo").replace(r"$\!\to\!$", " -> ").replace("~", " ")
    return re.sub(r"[\\${}]", "", text)


def table_rows() -> list[ExperimentCfg]:
    """The rows of Table 1 in the paper's order, validated against ``ExperimentCfg``; the row files are read once
    per process (``_read_rows``)."""
    return list(_read_rows())


@functools.lru_cache(maxsize=1)
def _read_rows() -> tuple[ExperimentCfg, ...]:
    import yaml
    from omegaconf import OmegaConf

    root = resources.files("robonaldo.conf").joinpath("experiment")
    rows = []
    for f in root.iterdir():
        if f.name.endswith(".yaml") and f.name != "none.yaml":
            data = yaml.safe_load(f.read_text())["experiment"]
            rows.append(OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(ExperimentCfg), data)))
    return tuple(sorted(rows, key=lambda r: r.order))


def row_of(chain: list, regime: str, rows: list[ExperimentCfg]) -> ExperimentCfg | None:
    """The row whose chain and regime equal these exactly, or None."""
    key = chain_key(chain)
    for r in rows:
        if chain_key(r.chain) == key and r.regime == regime:
            return r
    return None


def is_implemented(row: ExperimentCfg) -> bool:
    return not unbuilt_steps(row.chain)
