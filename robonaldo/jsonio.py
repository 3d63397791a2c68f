"""Strict JSON for every file the project writes (run.json, progress.jsonl, summary.json, report.json,
bench.json): a non-finite float (NaN, inf: "no episode ended yet", "no contact") is written as ``null``,
so any JSON parser reads the files."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any


def finite_or_none(obj: Any) -> Any:
    """``obj`` with every non-finite float replaced by None (dicts, lists and tuples recursively)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite_or_none(v) for v in obj]
    if hasattr(obj, "item") and getattr(obj, "ndim", None) == 0:  # numpy / torch scalars
        return finite_or_none(obj.item())
    return obj


def dumps(obj: Any, **kwargs) -> str:
    return json.dumps(finite_or_none(obj), allow_nan=False, **kwargs)


def write(path: Path, obj: Any, indent: int | None = 2) -> Path:
    path = Path(path)
    path.write_text(dumps(obj, indent=indent) + "\n")
    return path


def append_line(path: Path, obj: Any) -> None:
    with open(path, "a") as f:
        f.write(dumps(obj) + "\n")
