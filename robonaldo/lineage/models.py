"""Shipped models: trained checkpoints committed under ``models/<name>/`` so that a newcomer can watch, evaluate,
export or continue them with ``checkpoint=models:<name>`` and no training.

A shipped model's folder holds its checkpoint (``model_<iteration>.pt`` and its ``.sha256``; only the newest, so
the repository grows by one checkpoint per piece), ``model.json`` (lineage, the training's pieces with each one's
machine, iterations, env steps and hours, its share of the paper's scale, and the evaluations it was shipped with),
``progress.csv`` (the curve over all pieces), and ``policy.onnx`` when exported. ``models/README.md`` is the table
of them all, written from the ``model.json`` files.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from robonaldo.core import jsonio
from robonaldo.lineage import averaging, runs

MANIFEST = "model.json"
CURVE = "progress.csv"
FIGURE = "curve.png"
ONNX = "policy.onnx"
README = "README.md"
EVAL_KEYS = ("episodes", "alive", "contact", "shot_error", "peak_speed", "success_05", "success_10")
OPTIONAL_EVAL_KEYS = ("action_rate",)   # absent in evals from before robonaldo recorded it


class ShipError(RuntimeError):
    """A model that cannot be shipped as asked (no such checkpoint, a damaged eval summary)."""


def paper_env_steps(cfg) -> int:
    """Env steps of one stage at the paper's scale (appendix "PPO" and "Simulation"): its iterations x its
    parallel environments x steps per rollout."""
    return cfg.train.paper_iterations * cfg.env.paper_num_envs * cfg.train.paper_steps_per_env


def steps_per_iteration(config: dict) -> int:
    return config["env"]["num_envs"] * config["method"]["ppo"]["num_steps_per_env"]


def _progress_rows(run_dir: Path, last_iteration: int, prior: dict, spi: int) -> list[dict]:
    """The run's progress.jsonl rows up to ``last_iteration``, each with the training's totals over all pieces
    (the trainer writes them; rows of an older trainer get them here)."""
    path = run_dir / "progress.jsonl"
    rows = [r for r in jsonio.read_lines(path) if r["iteration"] <= last_iteration] if path.is_file() else []
    piece = len(prior["pieces"]) + 1
    for k, r in enumerate(rows):
        if "cumulative_env_steps" not in r:
            hours = None if prior["hours"] is None else prior["hours"] + r["elapsed_s"] / 3600
            r.update(piece=piece, cumulative_env_steps=prior["env_steps"] + (k + 1) * spi, cumulative_hours=hours)
    return rows


def _earlier_rows(checkpoint: Path, last_iteration: int, spi: int) -> list[dict]:
    """The curve of the pieces up to ``checkpoint`` (the one this piece resumed): a shipped model's progress.csv
    (whole already), else its run's progress.jsonl after the curve of the pieces that run resumed, and so on back."""
    if (Path(checkpoint).parent / CURVE).is_file():
        return [r for r in _read_curve(Path(checkpoint).parent / CURVE) if r["iteration"] <= last_iteration]
    infos = runs.load_infos(Path(checkpoint)) if Path(checkpoint).is_file() else {}
    folder = averaging.run_dir_of(checkpoint, infos)   # an average: its run's curve
    rows = _progress_rows(folder, last_iteration, runs.NO_PROGRESS, spi)
    resumed = (infos.get("lineage") or {}).get("resumed_from")
    before = _earlier_rows(Path(resumed["checkpoint"]), resumed["iteration"], spi) if resumed else []
    return [*before, *[r for r in rows if r["iteration"] <= last_iteration]]


def _read_curve(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        return [{k: _number(v) for k, v in row.items()} for row in csv.DictReader(f)]


def _number(text: str):
    if text == "":
        return None
    try:
        value = float(text)
    except ValueError:
        return text
    return int(value) if value.is_integer() and "." not in text and "e" not in text.lower() else value


def _write_curve(path: Path, rows: list[dict]) -> None:
    import io

    columns = list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for r in rows:
        writer.writerow({k: "" if r.get(k) is None else r[k] for k in columns})
    jsonio.write_text(path, buf.getvalue())


def _eval_summary(eval_dir: Path) -> dict:
    path = Path(eval_dir) / "summary.json"
    try:
        summary = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ShipError(f"--eval {eval_dir}: no readable summary.json of robonaldo eval ({e})") from None
    missing = [k for k in ("regime", *EVAL_KEYS) if k not in summary]
    if missing:
        raise ShipError(f"--eval {eval_dir}: summary.json lacks {', '.join(missing)}; is it robonaldo eval's?")
    return {"regime": summary["regime"], **{k: summary[k] for k in EVAL_KEYS},
            **{k: summary.get(k) for k in OPTIONAL_EVAL_KEYS}, "checkpoint": summary.get("checkpoint"),
            "terminations": summary.get("terminations"), "dir": str(eval_dir)}


def history_entries(manifest: dict) -> list[dict]:
    """A shipped manifest's evaluations as rows of a later piece's ``eval_history``: where its training stood
    (iterations, env steps, hours, pieces) and what each eval measured."""
    p = manifest["progress"]
    at = {"checkpoint": manifest["checkpoint"], "iterations": p["iterations"], "env_steps": p["env_steps"],
          "hours": p["hours"], "pieces": len(p["pieces"])}
    return [{**at, "regime": e["regime"], **{k: e[k] for k in EVAL_KEYS}, **{k: e.get(k) for k in OPTIONAL_EVAL_KEYS},
             "terminations": e.get("terminations")}
            for e in manifest.get("evals") or []]


def eval_history(before: dict, checkpoint: str, progress: dict) -> list[dict]:
    """The evaluations of the earlier pieces of a model re-shipped as ``checkpoint`` with ``progress``: the old
    manifest's history and, when its checkpoint is replaced by a later piece of the same training, its evals. A
    model shipped under the name of another training starts a history of its own."""
    if not before:
        return []
    continues = before["lineage"]["run"] in {piece.get("run") for piece in progress["pieces"]} \
        and before["progress"]["iterations"] <= progress["iterations"]
    if not continues:
        return []
    return [*before.get("eval_history", []), *(history_entries(before) if before["checkpoint"] != checkpoint else [])]


def _runs_root(checkpoint: Path, run: str) -> Optional[Path]:
    """The runs root that ``checkpoint`` of run id ``run`` lies in (None: not in its run dir, e.g. shipped)."""
    parts = Path(run).parts
    folder = Path(checkpoint).resolve().parent
    if Path(run).is_absolute() or len(parts) > len(folder.parts) or folder.parts[-len(parts):] != parts:
        return None
    return Path(*folder.parts[:-len(parts)])


def _piece_config(root: Optional[Path], piece: dict, before: Optional[int]) -> Optional[dict]:
    """The config of a piece's newest checkpoint before iteration ``before`` (where the next piece began), from its
    run dir under ``root``; None where that run is not on this machine."""
    if root is None or not piece.get("run"):
        return None
    found = [c for c in runs.checkpoints(root / piece["run"]) if before is None or runs.checkpoint_iteration(c) < before]
    try:
        return runs.load_infos(found[-1]).get("config") if found else None
    except (OSError, runs.UnsafeCheckpoint):
        return None


def fill_deviations(progress: dict, checkpoint: Path, config: dict, run: str,
                    deviations_of: Callable[[dict], dict]) -> dict:
    """``progress`` with each piece that recorded no deviations from conf/ (an older trainer) given them where its
    config can be read: the last piece's from ``checkpoint``'s own ``config``, an earlier one's from its run's
    checkpoint on this machine beside ``checkpoint``'s run (run id ``run``). Others stay unrecorded."""
    pieces = [dict(p) for p in progress["pieces"]]
    root = _runs_root(checkpoint, run)
    for i, piece in enumerate(pieces):
        if piece.get("deviations") is not None:
            continue
        saved = config if i == len(pieces) - 1 else _piece_config(root, piece, pieces[i + 1].get("first_iteration"))
        if saved is not None:
            piece["deviations"], piece["deviations_recorded_by"] = deviations_of(saved), "robonaldo models ship"
    return {**progress, "pieces": pieces}


def parent_file(parent: dict, models_root: Path) -> Optional[Path]:
    """The checkpoint a training started from (lineage ``parent``): its recorded file, or where that is gone (a path
    of another machine), the shipped model of ``models_root`` of the same run and iteration; None if neither."""
    recorded = Path(parent["checkpoint"])
    if recorded.is_file():
        return recorded
    return next((Path(models_root) / m["name"] / m["checkpoint"] for m in manifests(models_root)
                 if (m.get("lineage") or {}).get("run") == parent.get("run")
                 and m.get("iteration") == parent.get("iteration")), None)


def ancestor_deviations(lineage: dict, models_root: Path) -> list[str]:
    """What the earlier stages of a training (its lineage ``parent``, and theirs) were trained with otherwise than
    conf/, each ``stage N: key=value (conf: default)``: a Table 1 row stands for its whole chain. An ancestor whose
    checkpoint is found nowhere is said so, not skipped."""
    out: list[str] = []
    parent, seen = lineage.get("parent"), set()
    while parent and parent.get("checkpoint") and parent["checkpoint"] not in seen:
        seen.add(parent["checkpoint"])
        found = parent_file(parent, models_root)
        try:
            infos = runs.load_infos(found) if found is not None else {}
        except Exception:  # noqa: BLE001 - unreadable: its values are unknown, said below
            infos = {}
        if "config" not in infos:
            why = "not found" if found is None else f"{found} unreadable or of an older trainer"
            out.append(f"the parent {parent.get('run')} at iteration {parent.get('iteration')}: {why}, "
                       "its values unknown")
            break
        mine = infos.get("lineage") or {}
        progress = runs.progress_of(infos, runs.checkpoint_iteration(found), steps_per_iteration(infos["config"]))
        found_devs, unrecorded = runs.training_deviations(progress)
        stage = f"stage {mine.get('stage', '?')}"
        out += [f"{stage}: {runs.deviation_text(k, d)}" for k, d in found_devs.items()]
        if unrecorded:
            out.append(f"{stage}: {runs.piece_numbers(unrecorded)} not recorded")
        parent = mine.get("parent")
    return out


def ship(checkpoint: Path, name: str, models_root: Path, paper: int, evals: tuple[Path, ...] = (),
         deviations_of: Optional[Callable[[dict], dict]] = None) -> Path:
    """Copy ``checkpoint`` to ``models_root/<name>/`` with its progress over every piece of its training (written
    into the checkpoint's ``infos["progress"]`` where an older trainer did not), its curve and manifest; drop the
    folder's older checkpoint; rewrite ``models_root/README.md``. ``paper``: the paper's env steps for a stage
    (``paper_env_steps``). ``evals``: robonaldo eval run dirs of this
    checkpoint, recorded in the manifest with their summaries beside it. Returns the shipped checkpoint."""
    if not name or "/" in name or name in (".", "..") or name.startswith("."):
        raise ShipError(f"--name {name!r}: a plain folder name such as stage1")
    checkpoint = Path(checkpoint)
    loaded = runs.load_checkpoint(checkpoint)
    infos = loaded.get("infos") or {}
    if "config" not in infos or "lineage" not in infos:
        raise ShipError(f"{checkpoint} carries no config or lineage: not a checkpoint of robonaldo train")
    config, lineage = infos["config"], infos["lineage"]
    spi = steps_per_iteration(config)
    iteration = runs.checkpoint_iteration(checkpoint)
    resumed = lineage.get("resumed_from")
    prior = runs.prior_progress(resumed["checkpoint"], spi) if resumed and Path(resumed["checkpoint"]).is_file() \
        else runs.NO_PROGRESS
    run_dir = averaging.run_dir_of(checkpoint, infos)   # an average lies in a folder of its run's
    rows = _progress_rows(run_dir, iteration, prior, spi)
    progress = infos.get("progress")
    if progress is None:   # an older trainer: this piece from its progress.jsonl
        hours = rows[-1]["elapsed_s"] / 3600 if rows else None
        progress = runs.with_piece(prior, {
            "run": lineage["run"], "machine": runs.machine(), "started": lineage.get("created"),
            "first_iteration": (resumed["iteration"] + 1) if resumed else 0, "iterations": len(rows),
            "env_steps": len(rows) * spi, "hours": hours, "machine_recorded_by": "robonaldo models ship"})
    if deviations_of is not None:
        progress = fill_deviations(progress, run_dir / checkpoint.name, config, lineage["run"], deviations_of)
    deviations, unrecorded = runs.training_deviations(progress)
    earlier = _earlier_rows(Path(resumed["checkpoint"]), resumed["iteration"], spi) if resumed else []
    evaluated = [_eval_summary(d) for d in evals]
    dest = Path(models_root) / name
    mine = {checkpoint.resolve(), (dest / checkpoint.name).resolve()}
    for e in evaluated:
        if e["checkpoint"] is None or Path(e.pop("checkpoint")).resolve() not in mine:
            raise ShipError(f"--eval {e['dir']} evaluated another checkpoint than {checkpoint}")
    jsonio.make_dir(dest)
    before = json.loads((dest / MANIFEST).read_text()) if (dest / MANIFEST).is_file() else {}
    onnx = before.get("onnx") if before.get("checkpoint") == checkpoint.name and (dest / ONNX).is_file() else None
    older = [p for p in runs.checkpoints(dest) if p.name != checkpoint.name]
    shipped = dest / checkpoint.name
    runs.save_checkpoint({**loaded, "infos": {**infos, "progress": progress}}, shipped)
    shipped_curve = checkpoint.parent / CURVE   # re-shipping a shipped model: its curve is whole already
    curve = [r for r in _read_curve(shipped_curve) if r["iteration"] <= iteration] if shipped_curve.is_file() \
        else [*earlier, *rows]
    _write_curve(dest / CURVE, curve)
    plot_curve(curve, dest / FIGURE, name)
    manifest = {"name": name, "checkpoint": shipped.name, "sha256": jsonio.sha256_of(shipped), "iteration": iteration,
                "stage": lineage["stage"], "method": lineage["method"], "ablation": lineage["ablation"],
                "motion": lineage["motion"], "seed": lineage["seed"], "num_envs": config["env"]["num_envs"],
                "lineage": lineage, "progress": progress,
                "deviations": {"from_conf": deviations, "unrecorded_pieces": unrecorded,
                               "earlier_stages": ancestor_deviations(lineage, Path(models_root))},
                "paper_scale": {"env_steps": paper, "fraction": progress["env_steps"] / paper},
                "averaged": infos.get("averaged"),   # the checkpoints its weights are the mean of, if any
                "evals": evaluated, "eval_history": eval_history(before, shipped.name, progress),
                "onnx": onnx}   # an export of this same checkpoint stays
    jsonio.write(dest / MANIFEST, manifest)
    for d, e in zip(evals, evaluated):   # each eval's summary beside the model
        jsonio.write_bytes(dest / f"eval_{e['regime']}.json", (Path(d) / "summary.json").read_bytes())
    for p in older:
        p.unlink()
        p.with_name(p.name + ".sha256").unlink(missing_ok=True)
    write_readme(Path(models_root))
    return shipped


def plot_curve(rows: list[dict], path: Path, name: str) -> Path:
    """The training curve over all pieces (mean episode length and tracking reward against cumulative env steps,
    with the cumulative hours on top), each piece's start marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    steps = [r.get("cumulative_env_steps") for r in rows]
    fig, ax = plt.subplots(1, 2, figsize=(12, 4))
    for a, key, label in ((ax[0], "mean_episode_length", "mean episode length (steps)"),
                          (ax[1], "tracking_reward", "tracking reward (sum of terms)")):
        a.plot(steps, [r.get(key) for r in rows], lw=0.8)
        a.set_xlabel("cumulative env steps")
        a.set_ylabel(label)
        starts = [r for prev, r in zip([None, *rows], rows) if prev is None or prev.get("piece") != r.get("piece")]
        for i, r in enumerate(starts):   # labels at two heights in turn: short pieces' labels do not overlap
            a.axvline(r.get("cumulative_env_steps"), color="k", ls=":", lw=0.8)
            a.text(r.get("cumulative_env_steps"), 0.99 - 0.05 * (i % 2), f" piece {r.get('piece')}", va="top",
                   fontsize=7, transform=a.get_xaxis_transform())
        hours = [r.get("cumulative_hours") for r in rows]
        if rows and all(h is not None for h in hours):
            top = a.secondary_xaxis("top", functions=(
                lambda x: np.interp(x, steps, hours), lambda h: np.interp(h, hours, steps)))
            top.set_xlabel("cumulative hours")
            lo, hi = min(hours), max(hours)   # beyond them np.interp clamps, and the ticks pile up at the ends
            top.set_xticks([t for t in MaxNLocator(6).tick_values(lo, hi) if lo <= t <= hi])
    n = len(starts) if rows else 0
    fig.suptitle(f"models:{name}: {len(rows)} iterations in {n} piece{'' if n == 1 else 's'}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def record_onnx(dest: Path, onnx: Path, result: dict) -> None:
    """Note the exported ONNX (and its parity check) in the model's manifest and the table."""
    manifest = json.loads((dest / MANIFEST).read_text())
    manifest["onnx"] = {"file": Path(onnx).name, "parity_max_abs": result["parity_max_abs"],
                        "joint_order": result["joint_order"]}
    jsonio.write(dest / MANIFEST, manifest)
    write_readme(dest.parent)


def manifests(models_root: Path) -> list[dict]:
    root = Path(models_root)
    found = []
    for path in sorted(root.glob(f"*/{MANIFEST}")) if root.is_dir() else []:
        try:
            found.append(json.loads(path.read_text()))
        except (OSError, json.JSONDecodeError) as e:
            raise ShipError(f"{path} cannot be read ({e})") from None
    return found


def _cell(x: Optional[float], spec: str, unit: str = "") -> str:
    """A number of models/README.md's tables, formatted with ``spec`` and ``unit``; "--" where not recorded."""
    return "--" if x is None else f"{x:{spec}}{unit}"


def _pct(x: Optional[float]) -> str:
    return _cell(x, ".1f", " %")


def _deviation_cell(deviations: Optional[dict]) -> str:
    """The table's cell of what a model was trained with otherwise than conf/ (the paper's values)."""
    if deviations is None:
        return "not recorded"
    found, unrecorded = deviations["from_conf"], deviations["unrecorded_pieces"]
    cell = runs.describe_deviations(found) if found else "none"
    pieces = "piece" if len(unrecorded) == 1 else "pieces"
    cell += f"; {pieces} {', '.join(map(str, unrecorded))} not recorded" if unrecorded else ""
    earlier = deviations.get("earlier_stages") or []   # absent in manifests from before they were recorded
    if earlier:
        more = f"; and {len(earlier) - 6} more" if len(earlier) > 6 else ""
        cell += f"; earlier stages: {'; '.join(earlier[:6])}{more}"
    return cell


def _eval_cells(e: dict, success: bool = False) -> dict:
    """An evaluation's cells of the tables of models/README.md (with its 1.0 m success rate if ``success``)."""
    other = (e.get("terminations") or {}).get("other_than_conf")
    judged = f", ended also by {', '.join(other)} (not conf's)" if other else ""
    return {"eval": f"{e['regime']}, {e['episodes']} ep.{judged}", "alive": _pct(e["alive"]),
            "contact": _pct(e["contact"]),
            **({"1.0 m success": _pct(e["success_10"])} if success else {}),
            "shot error": _cell(e["shot_error"], ".2f", " m"),
            "peak speed": _cell(e["peak_speed"], ".2f", " m/s"),
            "action rate": _cell(e.get("action_rate"), ".1f")}


def model_rows(models_root: Path) -> list[dict]:
    """One row per shipped model and evaluation (``robonaldo models list``, ``models/README.md``)."""
    rows = []
    for m in manifests(models_root):
        p = m["progress"]
        machines = sorted({piece.get("machine") or "unknown" for piece in p["pieces"]})
        base = {"name": f"models:{m['name']}", "stage": m["stage"], "method": m["method"], "motion": m["motion"],
                "worlds": m["num_envs"], "iterations": p["iterations"], "env steps": f"{p['env_steps']:.3g}",
                "of paper": f"{100 * m['paper_scale']['fraction']:.2g} %",
                "hours": _cell(p["hours"], ".2f"), "pieces": len(p["pieces"]),
                "machine": "; ".join(machines), "other than conf/": _deviation_cell(m.get("deviations"))}
        for e in m["evals"] or [None]:
            rows.append({**base, **({"eval": "--"} if e is None else _eval_cells(e))})
    return rows


def history_rows(models_root: Path) -> list[dict]:
    """Each shipped model's evaluations over its pieces, the earlier ones (``eval_history``) and its own."""
    rows = []
    for m in manifests(models_root):
        for e in [*m.get("eval_history", []), *history_entries(m)]:
            rows.append({"name": f"models:{m['name']}", "pieces": e["pieces"], "iterations": e["iterations"],
                         "env steps": f"{e['env_steps']:.3g}",
                         "hours": _cell(e["hours"], ".2f"),
                         **_eval_cells(e, success=True)})
    return rows


def markdown_table(rows: list[dict]) -> str:
    columns = list(dict.fromkeys(k for r in rows for k in r))
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(str(r.get(k, "--")) for k in columns) + " |" for r in rows]
    return "\n".join(lines)


README_HEAD = """# Shipped models

Trained checkpoints, each in its own folder with its hash, `model.json` (lineage, the pieces it was trained in and
on which machine, its evaluations) and `progress.csv` (the curve over all pieces). Use one by name:

```bash
robonaldo play checkpoint=models:stage1 --video kick.gif
robonaldo eval checkpoint=models:stage1 eval.episodes=1024
robonaldo train stage=1 resume=true checkpoint=models:stage1 ...   # the next piece of its training
```

"of paper" is the share of the paper's env steps for one stage (`paper_scale` in model.json: conf's
train.paper_iterations x env.paper_num_envs x train.paper_steps_per_env). "other than conf/" lists the values a
model was trained with that differ from the packaged config of its stage, method and ablation, which holds the
paper's values; compute settings (worlds, threads, iterations) are not counted; "earlier stages" are those of the
stages it was initialised from. `deviations` in model.json gives them per piece. "action rate" is the mean
|a_t - a_{t-1}|^2 per step of the evaluated episodes (how jerky the policy is; "--" for an eval from before
robonaldo recorded it). This file is written by `robonaldo models ship`.

"""


HISTORY_HEAD = """

## Evaluations over the pieces

Each model's evaluations as its training went on: those of the checkpoints that later pieces replaced
(`eval_history` in model.json), then its own.

"""


def write_readme(models_root: Path) -> Path:
    rows, history = model_rows(models_root), history_rows(models_root)
    return jsonio.write_text(Path(models_root) / README, README_HEAD + (markdown_table(rows) if rows else
                             "No model shipped yet.") + (HISTORY_HEAD + markdown_table(history) if history else "")
                             + "\n")


def onnx_of(name: str, models_root: Path) -> Path:
    """``models:NAME``'s exported policy, for ``robonaldo sim2sim``."""
    path = runs.models_dir(models_root) / name / ONNX
    if not path.is_file():
        raise ShipError(f"models:{name} has no {ONNX} (shipped: "
                        f"{', '.join(m['name'] for m in manifests(runs.models_dir(models_root))) or 'none'})")
    return path

