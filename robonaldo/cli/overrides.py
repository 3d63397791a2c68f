"""What a command line (or a file that feeds one) may override: the config's own keys, and of Hydra's only what a
user needs (run and sweep dirs, the launcher and sweeper and their fields, verbosity). Nothing that imports or
calls something: no ``_target_`` (or ``_partial_``, ``_args_``) anywhere in a key or value, no
``hydra.callbacks``, ``hydra.job.env_set`` or other Hydra keys, no extra config dirs. ``robonaldo reproduce``'s
plan files reach a job through ``hydra.searchpath`` and ``+plan=``; they are allowed only when every file in
the searched folders passes the same check."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

CALLABLE_KEYS = ("_target_", "_partial_", "_args_", "_recursive_", "_convert_")
HYDRA_KEYS = ("hydra.run.dir", "hydra.sweep.dir", "hydra.sweep.subdir", "hydra.verbose", "hydra.job.name")
HYDRA_FIELDS = ("hydra.launcher.", "hydra.sweeper.")          # the chosen launcher's and sweeper's own fields
HYDRA_GROUPS = ("hydra/launcher", "hydra/sweeper")
PLAN_GROUP = "plan"        # robonaldo reproduce's per-job configs (robonaldo.cli.reproduce.launch)
SEARCHPATH = "hydra.searchpath"
VALID = ("config keys (robonaldo train --cfg job), config groups (robonaldo --help), hydra.run.dir, hydra.sweep.dir, "
         "hydra.sweep.subdir, hydra.verbose, hydra/launcher=, hydra/sweeper= and their hydra.launcher.* / "
         "hydra.sweeper.* fields")


def _callable(text: str) -> Optional[str]:
    return next((k for k in CALLABLE_KEYS if k in text), None)


def plan_file_problem(path: Path) -> Optional[str]:
    """Why a config file that feeds a job's overrides is refused (a key that imports or calls, a Hydra key, or a
    default of Hydra's groups); None if it only sets config values and groups."""
    import yaml

    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as e:
        return f"{path} cannot be read as YAML ({type(e).__name__})"
    found: list[str] = []

    def walk(node, where: str) -> None:
        if isinstance(node, dict):
            for k, v in node.items():
                key = f"{where}.{k}" if where else str(k)
                if _callable(str(k)) or (not where and str(k) == "hydra"):
                    found.append(key)
                walk(v, key)
        elif isinstance(node, list):
            for i, v in enumerate(node):
                if isinstance(v, (str, dict)) and where == "defaults" and "hydra" in str(v):
                    found.append(f"defaults[{i}]")
                walk(v, f"{where}[{i}]")
        elif isinstance(node, str) and _callable(node):
            found.append(where)

    walk(data, "")
    return f"{path} sets {', '.join(found)}, which a job file may not (it could import or call code)" if found else None


def _searchpath_problem(value: str) -> Optional[str]:
    entries = [e.strip().strip("'\"") for e in value.strip().strip("[]").split(",") if e.strip()]
    for entry in entries:
        if not entry.startswith("file://"):
            return f"{SEARCHPATH} entry {entry!r}: only file:// folders of robonaldo reproduce's plans"
        folder = Path(entry[len("file://"):])
        files = sorted(folder.rglob("*.y*ml")) if folder.is_dir() else []
        if not files:
            return f"{SEARCHPATH} entry {entry!r}: no folder of config files"
        for f in files:
            if problem := plan_file_problem(f):
                return problem
    return None


def override_problem(override: str, overrides: list[str]) -> Optional[str]:
    """Why one override (of the whole list ``overrides``) is refused, naming what is valid; None if allowed. Config
    keys are checked against the schema elsewhere (``config.override_key_problem``)."""
    if override.startswith("-"):
        return (f"{override!r}: Hydra flags other than -m/--multirun, --cfg, --info and --resolve are not accepted "
                "(no extra config dirs or names)")
    key, sep, value = override.partition("=")
    bare = key.lstrip("+~")
    if what := _callable(override):
        return f"{override!r}: {what} would import and call code; overrides set values only"
    if bare == SEARCHPATH:
        return _searchpath_problem(value)
    if bare == PLAN_GROUP and key.startswith("+"):
        return None if any(o.lstrip("+").startswith(SEARCHPATH + "=") for o in overrides) else \
            f"{override!r}: +plan= is robonaldo reproduce's, with its plan folder"
    if bare.startswith("hydra"):
        allowed = (bare in HYDRA_KEYS or bare.startswith(HYDRA_FIELDS) or bare in HYDRA_GROUPS) and sep \
            and not key.startswith("~")
        return None if allowed else f"{override!r}: this Hydra setting is not accepted; valid: {VALID}"
    return None
