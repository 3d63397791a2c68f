"""Training runs and their checkpoints: what a run is, where its checkpoints are, and how a run is picked.

A run is a directory under the runs root (``train.runs_root``, ``outputs/train``) holding ``run.json`` and
``model_<iteration>.pt`` files. Its id is that directory relative to the root (``2026-12-14/03-50-00-123456``;
a sweep job adds ``/<job number>``). ``run.json`` records the run's *lineage*:

- ``run``, ``created`` (UTC, ISO 8601), ``stage``, ``seed``, ``method``, ``ablation``, ``motion``,
  ``experiment`` (``train``: ``train.experiment``, ``row``: ``experiment.row``);
- ``parent``: the checkpoint it started from (``run``, ``checkpoint``, ``iteration``), or null from scratch;
- ``resumed_from``: the checkpoint it continues (``resume=true``), or null;
- ``chain``: the trained stages from the root, each ``{stage, method, ablation, seed, run}``. ``run`` is the
  run that started that stage's training; a resumed run continues the training of the run it resumed,
  so its chain is that run's.

Every checkpoint stores the same dict in ``infos["lineage"]``, so a checkpoint alone says what it is.
Everything that picks a run (stage chaining, ``resume=true``, ``eval experiment=<row>``, ``robonaldo runs``)
asks these records, ordered by their recorded time, never the file system's.
"""

from __future__ import annotations

import dataclasses
import datetime
import functools
import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from robonaldo.core import jsonio
from robonaldo.core.config import Config
from robonaldo.core.chain import chain_key, describe_chain

RUN_FILE = "run.json"


class CheckpointMismatch(RuntimeError):
    """A checkpoint was trained with a config whose network or observation layout differs."""


class LineageError(RuntimeError):
    """No run, or more than one, fits what was asked (``init_from_stage``, ``resume``, an experiment row)."""


class UnsafeCheckpoint(RuntimeError):
    """A checkpoint that cannot be read as tensors and plain data: torn, altered, or carrying pickled code."""


# --- checkpoints ---------------------------------------------------------------------------------------

def checkpoint_signature(cfg: Config, env) -> dict:
    """What must agree between a checkpoint and the config that loads it."""
    from robonaldo.motion.paths import resolve_motion_path

    obs = env.get_observations()
    return {"actor_obs": int(obs["actor"].shape[-1]), "critic_obs": int(obs["critic"].shape[-1]),
            "num_actions": env.num_actions, "robot": cfg.robot.name, "motion": cfg.motion.name,
            "motion_sha256": jsonio.sha256_of(resolve_motion_path(cfg.motion)),
            "hidden": list(cfg.method.ppo.actor_hidden_dims), "method": cfg.method.name,
            "rnn": None if cfg.method.ppo.rnn is None else dataclasses.asdict(cfg.method.ppo.rnn)}


def check_compatible(infos: dict | None, signature: dict, path: Path) -> None:
    saved = (infos or {}).get("signature")
    if saved is None:
        raise CheckpointMismatch(f"{path} carries no RoboNaldo config signature; it was not written by robonaldo train")
    # a key an older checkpoint does not record (motion_sha256) is not compared
    diff = {k: (saved.get(k), v) for k, v in signature.items() if k in saved and saved[k] != v}
    if diff:
        lines = ", ".join(f"{k}: checkpoint {a!r} vs config {b!r}" for k, (a, b) in diff.items())
        raise CheckpointMismatch(f"{path} was trained with another config ({lines}); "
                                 "use a checkpoint of this config or change the overrides")


def save_checkpoint(obj: dict, path: Path) -> Path:
    """Write a checkpoint atomically with its sha256 beside it (``<path>.sha256``; ``jsonio.atomic_hashed``). A kill
    leaves the previous checkpoints intact and at worst a checkpoint without its hash (which resolution skips); a
    failed write raises ``jsonio.WriteFailed``."""
    import torch

    with jsonio.atomic_hashed(path) as f:
        torch.save(obj, f)
    return Path(path)


@dataclasses.dataclass(frozen=True)
class CheckpointRead:
    data: dict      # tensors and plain data (a copy: callers may change it)
    sha256: str     # of the bytes read


_READS: dict = {}   # (path, inode, size, mtime_ns) -> CheckpointRead: one read and one hash per file per process


def read_checkpoint(path: Path) -> CheckpointRead:
    """A checkpoint read once and hashed once (kept for this process while the file is unchanged), as tensors and
    plain data only (``weights_only=True``): loading never runs code. A file that needs pickled objects, that is
    torn, or that differs from its recorded sha256 (where one is recorded) is refused (``UnsafeCheckpoint``); a
    file that cannot be opened raises its ``OSError``."""
    import copy
    import hashlib
    import pickle

    import torch

    path = Path(path)
    st = path.stat()
    key = (str(path.resolve()), st.st_ino, st.st_size, st.st_mtime_ns)
    if key not in _READS:
        raw = path.read_bytes()
        digest = hashlib.sha256(raw).hexdigest()
        if problem := jsonio.digest_problem(path, digest):
            raise UnsafeCheckpoint(f"{path}: {problem}; refusing to load it (a torn or damaged file)")
        try:
            loaded = torch.load(io.BytesIO(raw), weights_only=True, map_location="cpu")
        except pickle.UnpicklingError as e:
            raise UnsafeCheckpoint(f"{path} holds more than tensors and plain data (it needs pickled objects: "
                                   f"{_first_line(e)}); refusing to load it, since that could run code. "
                                   "Checkpoints of robonaldo train hold only tensors and plain data") from None
        except Exception as e:   # torch raises RuntimeError, EOFError, IndexError, ... on a torn or foreign file
            raise UnsafeCheckpoint(f"{path} cannot be read ({type(e).__name__}: {_first_line(e)}): "
                                   "a torn or damaged file") from None
        if not isinstance(loaded, dict):
            raise UnsafeCheckpoint(f"{path} holds a {type(loaded).__name__}, not a checkpoint of robonaldo train")
        if len(_READS) >= 4:
            _READS.pop(next(iter(_READS)))
        _READS[key] = CheckpointRead(loaded, digest)
    read = _READS[key]
    return CheckpointRead(copy.deepcopy(read.data), read.sha256)


def load_checkpoint(path: Path) -> dict:
    """The data of ``read_checkpoint``: tensors on the CPU (``load_state_dict`` moves them to the model's device)."""
    return read_checkpoint(path).data


def _first_line(e: BaseException) -> str:
    return (str(e).splitlines() or [type(e).__name__])[0][:200]


def load_infos(path: Path) -> dict:
    """The ``infos`` a checkpoint was saved with (config, signature, lineage), read safely."""
    return load_checkpoint(path).get("infos") or {}


def checkpoint_lineage(path: Path) -> dict | None:
    """The lineage stored in a checkpoint, or None for a checkpoint of an older ``robonaldo train``."""
    return load_infos(path).get("lineage")


def checkpoint_iteration(path: Path) -> int:
    """The iteration of ``model_<iteration>.pt`` (``iteration + 1`` iterations are done); a checkpoint under
    another name gives the iteration it records."""
    import re

    if match := re.fullmatch(r"model_(\d+)", Path(path).stem):
        return int(match.group(1))
    iteration = load_checkpoint(path).get("iter")
    if not isinstance(iteration, int):
        raise UnsafeCheckpoint(f"{path} records no iteration: not a checkpoint of robonaldo train")
    return iteration


def remove_partial_writes(run_dir: Path) -> list[Path]:
    """Remove the torn writes (``.<name>.partial``, ``jsonio.atomic``) a kill left in a run dir; returns them."""
    torn = sorted(Path(run_dir).glob(".*.partial"))
    for p in torn:
        p.unlink(missing_ok=True)
    return torn


def checkpoints(run_dir: Path) -> list[Path]:
    """The run's checkpoints, oldest iteration first."""
    return sorted(Path(run_dir).glob("model_*.pt"), key=checkpoint_iteration)


def good_checkpoints(run_dir: Path) -> tuple[list[Path], list[tuple[Path, str]]]:
    """The run's checkpoints whose recorded hash matches, oldest first, and the skipped ones with the reason."""
    good, skipped = [], []
    for ckpt in checkpoints(run_dir):
        problem = jsonio.hash_problem(ckpt)
        (skipped.append((ckpt, problem)) if problem else good.append(ckpt))
    return good, skipped


# --- run records ---------------------------------------------------------------------------------------

def now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="microseconds")


def run_id(run_dir: Path, root: Path) -> str:
    """The run dir relative to the runs root (its absolute path if it lies outside)."""
    run_dir, root = Path(run_dir).resolve(), Path(root).resolve()
    try:
        return run_dir.relative_to(root).as_posix()
    except ValueError:
        return run_dir.as_posix()


@dataclass(frozen=True)
class Run:
    """A run directory and its ``run.json`` record."""

    id: str
    dir: Path
    record: dict

    @property
    def created(self) -> str:
        return self.record["created"]

    @property
    def stage(self) -> int:
        return self.record["stage"]

    @property
    def seed(self) -> int:
        return self.record["seed"]

    @property
    def method(self) -> str:
        return self.record["method"]

    @property
    def ablation(self) -> str:
        return self.record["ablation"]

    @property
    def motion(self) -> str:
        return self.record["motion"]

    @property
    def experiment(self) -> dict:
        return self.record.get("experiment") or {}

    @property
    def parent(self) -> Optional[dict]:
        return self.record.get("parent")

    @property
    def resumed_from(self) -> Optional[dict]:
        return self.record.get("resumed_from")

    @property
    def chain(self) -> list[dict]:
        return self.record["chain"]

    @property
    def checkpoints(self) -> list[Path]:
        """The usable checkpoints (recorded hash matches), oldest first."""
        return good_checkpoints(self.dir)[0]

    @property
    def skipped_checkpoints(self) -> list[tuple[Path, str]]:
        return good_checkpoints(self.dir)[1]

    @property
    def newest_checkpoint(self) -> Optional[Path]:
        found = self.checkpoints
        return found[-1] if found else None

    @property
    def iterations(self) -> Optional[int]:
        """Iterations done at the newest checkpoint."""
        ckpt = self.newest_checkpoint
        return None if ckpt is None else checkpoint_iteration(ckpt) + 1

    @property
    def training(self) -> str:
        """The run that started this stage's training (itself, unless it resumed another)."""
        return self.record["chain"][-1]["run"]

    def reference(self, checkpoint: Optional[Path] = None) -> dict:
        """``{run, checkpoint, iteration}`` of one of its checkpoints (default: the newest)."""
        ckpt = Path(checkpoint or self.newest_checkpoint).resolve()
        return {"run": self.id, "checkpoint": str(ckpt), "iteration": checkpoint_iteration(ckpt)}


def lineage(cfg: Config, rid: str, parent: Optional[dict] = None, resumed: Optional[dict] = None) -> dict:
    """The record of a new run. ``parent`` / ``resumed``: ``{run, checkpoint, iteration, lineage}`` of the
    checkpoint it starts from (``lineage``: that checkpoint's record)."""
    step = {"stage": cfg.stage.id, "method": cfg.method.name, "ablation": cfg.ablation.name, "seed": cfg.seed,
            "run": rid}
    if resumed is not None:
        chain = list(resumed["lineage"]["chain"])
        parent_ref = resumed["lineage"]["parent"]
    elif parent is not None:
        chain = [*parent["lineage"]["chain"], step]
        parent_ref = {k: parent[k] for k in ("run", "checkpoint", "iteration")}
    else:
        chain, parent_ref = [step], None
    return {"run": rid, "created": now(), "stage": cfg.stage.id, "seed": cfg.seed, "method": cfg.method.name,
            "ablation": cfg.ablation.name, "motion": cfg.motion.name,
            "scale": {"name": cfg.scale.name, "num_envs": cfg.env.num_envs},
            "experiment": {"train": cfg.train.experiment, "row": cfg.experiment.row},
            "parent": parent_ref,
            "resumed_from": None if resumed is None else {k: resumed[k] for k in ("run", "checkpoint", "iteration")},
            "chain": chain}


def write_run(run_dir: Path, record: dict) -> Path:
    return jsonio.write(Path(run_dir) / RUN_FILE, record)


def read_run(run_dir: Path, root: Path) -> Optional[Run]:
    """The run in ``run_dir``, or None where there is no lineage record (not a run of this version)."""
    path = Path(run_dir) / RUN_FILE
    try:
        record = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    if not isinstance(record, dict) or "chain" not in record or "created" not in record:
        return None
    return Run(run_id(run_dir, root), Path(run_dir), record)


def find_runs(root: Path) -> list[Run]:
    """Every run under ``root``, oldest recorded time first."""
    root = Path(root)
    runs = [r for p in root.rglob(RUN_FILE) if (r := read_run(p.parent, root)) is not None] if root.is_dir() else []
    return sorted(runs, key=lambda r: (r.created, r.id))


def get_run(root: Path, rid: str) -> Optional[Run]:
    path = Path(rid) if Path(rid).is_absolute() else Path(root) / rid
    return read_run(path, root) if (path / RUN_FILE).is_file() else None


# --- picking a run -------------------------------------------------------------------------------------

def _describe(run: Run) -> str:
    ckpt = run.newest_checkpoint
    parent = run.parent["run"] if run.parent else "-"
    return (f"  {run.id}  (created {run.created}, {run.iterations} iterations, parent {parent}, "
            f"checkpoint {ckpt})")


def matching(runs: list[Run], *, stage: int, seed: int, method: str, ablation: str, motion: str,
             experiment: str) -> list[Run]:
    """The runs of this stage/seed/method/ablation/motion/experiment that have a checkpoint."""
    return [r for r in runs if r.stage == stage and r.seed == seed and r.method == method and r.ablation == ablation
            and r.motion == motion and r.experiment.get("train") == experiment and r.newest_checkpoint is not None]


def newest_per_training(runs: list[Run]) -> list[Run]:
    """One run per training: a resumed run supersedes the runs it continues (the newest recorded wins)."""
    best: dict[str, Run] = {}
    for r in sorted(runs, key=lambda r: r.created):
        best[r.training] = r
    return sorted(best.values(), key=lambda r: r.created)


def ablation_at(stage: int, cfg: Config) -> str:
    """The ablation a run of ``stage`` in this config's chain has: the config's where it applies (a Stage-3
    ablation continues a Stage-2 run of the full method), else none."""
    return cfg.ablation.name if stage in cfg.ablation.stages else "none"


def _what(stage: int, cfg: Config) -> str:
    return (f"stage-{stage} run of seed {cfg.seed}, method {cfg.method.name}, ablation {ablation_at(stage, cfg)}, "
            f"motion {cfg.motion.name}, train.experiment {cfg.train.experiment}")


def describe_skipped(ref: dict) -> str:
    """The checkpoints a resolution passed over, and why (empty when none)."""
    skipped = ref.get("skipped") or []
    return "".join(f"\n  skipped {Path(p).resolve()}: {why}" for p, why in skipped)


SHIPPED = "models:"   # checkpoint=models:stage1 names a shipped model (``robonaldo models list``)


def models_dir(models_root: str | Path) -> Path:
    """The shipped models' folder: relative to the working directory, else to the checkout the package runs from."""
    path = Path(models_root)
    if path.is_absolute() or path.is_dir():
        return path
    checkout = Path(__file__).resolve().parents[2] / path
    return checkout if checkout.is_dir() else path


def shipped(name: str, models_root: str | Path) -> Path:
    """The checkpoint of the shipped model ``name`` (``models/<name>/model_<iteration>.pt``)."""
    root = models_dir(models_root)
    names = sorted(p.name for p in root.iterdir() if p.is_dir() and checkpoints(p)) if root.is_dir() else []
    found = checkpoints(root / name) if name and "/" not in name and name not in (".", "..") else []
    if not found:
        raise LineageError(f"{SHIPPED}{name}: no shipped model of that name in {root}; shipped: "
                           f"{', '.join(names) or 'none'} (`robonaldo models list`)")
    return found[-1]


def resolve_reference(value: str, root: Path, models_root: str | Path | None = None) -> dict:
    """``init_from=`` / ``checkpoint=``: a checkpoint path, a run id (its newest usable checkpoint) or
    ``models:NAME`` (a shipped model). Returns ``{run, checkpoint, iteration, lineage, skipped}`` (``lineage``
    None for a checkpoint without a record; ``skipped``: newer checkpoints whose recorded hash did not match,
    with the reason)."""
    if value.startswith(SHIPPED):
        if models_root is None:
            raise LineageError(f"{value}: a shipped model's name, but no models root (train.models_root) was given")
        value = str(shipped(value[len(SHIPPED):], models_root))
    path = Path(value)
    if path.is_file():
        record = checkpoint_lineage(path)
        rid = record["run"] if record else None
        return {"run": rid, "checkpoint": str(path.resolve()), "iteration": checkpoint_iteration(path),
                "lineage": record}
    run = read_run(path, root) if (path / RUN_FILE).is_file() else get_run(root, value)  # a run dir or an id
    if run is None:
        raise LineageError(f"{value} does not exist: it is neither a checkpoint file nor the id of a run under "
                           f"{root} (see `robonaldo runs`)")
    if not run.dir.resolve().is_relative_to(Path(root).resolve()):
        raise LineageError(f"{value} is a run outside the runs root {Path(root).resolve()}; pass its checkpoint "
                           "file (model_<iteration>.pt) or set train.runs_root")
    ckpt = run.newest_checkpoint
    if ckpt is None:
        raise LineageError(f"run {run.id} has no checkpoint yet")
    return {**run.reference(ckpt), "lineage": checkpoint_lineage(ckpt), "skipped": run.skipped_checkpoints}


def resolve_parent(cfg: Config, root: Path) -> Optional[dict]:
    """The checkpoint a new run starts from: ``init_from`` (path or run id), else the one run of stage
    ``stage.init_from_stage`` with this seed, method, ablation, motion and train.experiment; None from
    scratch. Refuses (``LineageError``) when no run or several runs fit."""
    if cfg.init_from:
        ref = resolve_reference(cfg.init_from, root, cfg.train.models_root)
        if ref["lineage"] is None:
            raise LineageError(f"init_from={cfg.init_from}: {ref['checkpoint']} carries no lineage record (written "
                               "by an older robonaldo train); its children could not be placed in the report")
        return ref
    parent_stage = cfg.stage.init_from_stage
    if parent_stage is None:
        return None
    found = newest_per_training(matching(find_runs(root), stage=parent_stage, seed=cfg.seed, method=cfg.method.name,
                                         ablation=ablation_at(parent_stage, cfg), motion=cfg.motion.name,
                                         experiment=cfg.train.experiment))
    if not found:
        raise LineageError(
            f"stage {cfg.stage.id} starts from a {_what(parent_stage, cfg)}, but {root} has none with a checkpoint: "
            f"train it first (robonaldo train stage={parent_stage} seed={cfg.seed} ...), pass init_from=RUN_ID|PATH, "
            "or start from a random policy with stage.init_from_stage=null"
            + ("; a Table-1 row trains by name, each step of its chain in turn: robonaldo train experiment=<row> "
               "(robonaldo experiments lists them)" if cfg.method.name != "robonaldo" else ""))
    if len(found) > 1:
        raise LineageError(
            f"stage {cfg.stage.id} starts from a {_what(parent_stage, cfg)}, and {len(found)} fit; pass "
            "init_from=RUN_ID (or a checkpoint PATH) to choose:\n" + "\n".join(_describe(r) for r in found))
    run = found[0]
    return {**run.reference(), "lineage": checkpoint_lineage(run.newest_checkpoint), "skipped": run.skipped_checkpoints}


def resolve_resume(cfg: Config, root: Path) -> tuple[dict, list[Run]]:
    """The checkpoint ``resume=true`` continues: ``checkpoint=`` (path or run id), else the newest checkpoint
    of the newest recorded run of this stage, seed, method, ablation, motion and train.experiment.
    Returns it and the other candidates (for the message)."""
    if cfg.checkpoint:
        ref = resolve_reference(cfg.checkpoint, root, cfg.train.models_root)
        if ref["lineage"] is None:
            raise LineageError(f"checkpoint={cfg.checkpoint}: {ref['checkpoint']} carries no lineage record "
                               "(written by an older robonaldo train)")
        check_resumable(ref["lineage"], cfg, cfg.checkpoint)
        return ref, []
    found = matching(find_runs(root), stage=cfg.stage.id, seed=cfg.seed, method=cfg.method.name,
                     ablation=cfg.ablation.name, motion=cfg.motion.name, experiment=cfg.train.experiment)
    if not found:
        raise LineageError(f"resume=true, but {root} has no {_what(cfg.stage.id, cfg)} with a checkpoint")
    run = found[-1]
    ref = {**run.reference(), "lineage": checkpoint_lineage(run.newest_checkpoint), "skipped": run.skipped_checkpoints}
    return ref, found[:-1]


def check_resumable(record: dict, cfg: Config, what: str) -> None:
    """A checkpoint resumes only a run of its own stage, method, ablation and motion; another stage starts from it
    with ``init_from`` (recorded as its parent)."""
    want = {"stage": cfg.stage.id, "method": cfg.method.name, "ablation": cfg.ablation.name,
            "motion": cfg.motion.name}
    diff = [f"{k} {record.get(k)!r} (this run: {v!r})" for k, v in want.items() if record.get(k) != v]
    if diff:
        raise LineageError(f"checkpoint={what} cannot be resumed by this run: it was trained with {', '.join(diff)}. "
                           f"Resume it with its own settings, or start this run from it with init_from={what} "
                           "(without resume=true)")


# --- training pieces: one training continued over several machines or sittings ------------------------------

def device_kind(device: str | None) -> str | None:
    """The kind of a torch device string: "CPU" or "GPU" (None: not recorded)."""
    return None if not device else "GPU" if str(device).startswith("cuda") else "CPU"


def pieces_device(progress: dict, last_device: str | None) -> str | None:
    """What a training's pieces ran on: "CPU", "GPU" or "CPU and GPU" (a piece that did not record its device counts
    as ``last_device``, the torch device of the checkpoint's config)."""
    kinds = {p.get("device") or device_kind(last_device) for p in progress.get("pieces", [])} or {device_kind(last_device)}
    kinds.discard(None)
    return " and ".join(sorted(kinds)) if kinds else None


def machine(device: str = "cpu", gpus: int = 1) -> str:
    """This machine's CPU model and core count, and with a CUDA ``device`` the GPUs a piece trained on (``gpus``
    ranks of that model): recorded with each training piece."""
    if not str(device).startswith("cuda"):
        return cpu_model()
    import torch

    return f"{cpu_model()}; {gpus} x {torch.cuda.get_device_name(torch.device(device))}"


@functools.lru_cache(maxsize=1)
def cpu_model() -> str:
    """This machine's CPU model and core count (read once)."""
    import os
    import platform

    model = platform.processor() or platform.machine()
    try:
        model = next(line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                     if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return f"{model}, {os.cpu_count()} cores"


NO_PROGRESS = {"iterations": 0, "env_steps": 0, "hours": 0.0, "pieces": []}


def prior_progress(checkpoint: str | Path, steps_per_iteration: int) -> dict:
    """What a resumed checkpoint has trained (``progress_of`` its infos)."""
    return progress_of(load_infos(Path(checkpoint)), checkpoint_iteration(checkpoint), steps_per_iteration)


def progress_of(infos: dict, iteration: int, steps_per_iteration: int) -> dict:
    """A checkpoint's ``infos["progress"]`` (iterations, env steps, hours and the pieces that did them), or for a
    checkpoint of ``iteration`` without one, one piece of unknown machine and hours."""
    if infos.get("progress"):
        return infos["progress"]
    done = iteration + 1
    piece = {"run": (infos.get("lineage") or {}).get("run"), "machine": None, "started": None,
             "first_iteration": 0, "iterations": done, "env_steps": done * steps_per_iteration, "hours": None}
    return {"iterations": done, "env_steps": piece["env_steps"], "hours": None, "pieces": [piece]}


def with_piece(prior: dict, piece: dict) -> dict:
    """``prior`` progress continued by ``piece`` (totals summed; hours unknown if any piece's are)."""
    hours = None if prior["hours"] is None or piece["hours"] is None else prior["hours"] + piece["hours"]
    return {"iterations": prior["iterations"] + piece["iterations"], "env_steps": prior["env_steps"] + piece["env_steps"],
            "hours": hours, "pieces": [*prior["pieces"], piece]}


def deviation_text(key: str, deviation: dict) -> str:
    """One value of ``paper_deviations``: ``key=value (conf: default)``, None written as YAML's null; where pieces
    set the key to different values (``training_deviations``' ``values``), each with its pieces."""
    def text(v: object) -> str:
        return "null" if v is None else str(v)

    values = deviation.get("values")
    if values:
        said = "; ".join(f"{text(v['value'])} ({piece_numbers(v['pieces'])})" for v in values)
        return f"{key}={said} (conf: {text(deviation['default'])})"
    return f"{key}={text(deviation['value'])} (conf: {text(deviation['default'])})"


def piece_numbers(pieces: list[int]) -> str:
    """``[2]`` -> "piece 2", ``[10, 11, 12, 14]`` -> "pieces 10-12, 14"."""
    spans: list[list[int]] = []
    for n in pieces:
        if spans and n == spans[-1][1] + 1:
            spans[-1][1] = n
        else:
            spans.append([n, n])
    said = ", ".join(str(a) if a == b else f"{a}-{b}" for a, b in spans)
    return f"piece{'s' if len(pieces) > 1 else ''} {said}"


def describe_deviations(deviations: dict, limit: int = 6) -> str:
    """``deviation_text`` of each of ``deviations``, the first ``limit`` of them."""
    items = [deviation_text(k, d) for k, d in deviations.items()]
    return "; ".join(items[:limit]) + (f"; and {len(items) - limit} more" if len(items) > limit else "")


def training_deviations(progress: dict) -> tuple[dict, list[int]]:
    """What the pieces of a training set otherwise than conf/ (each key with the pieces, numbered from 1, that set
    it, its first value and, where pieces set different values or some recorded pieces did not set it, ``values``:
    each with its pieces) and the pieces that recorded nothing (trained by an older robonaldo, or not through the
    CLI)."""
    merged: dict[str, dict] = {}
    unrecorded = []
    for n, piece in enumerate(progress.get("pieces", []), 1):
        if piece.get("deviations") is None:
            unrecorded.append(n)
            continue
        for k, d in piece["deviations"].items():
            m = merged.setdefault(k, {**d, "pieces": [], "values": []})
            m["pieces"].append(n)
            same = next((v for v in m["values"] if v["value"] == d["value"]), None)
            if same is None:
                m["values"].append(same := {"value": d["value"], "pieces": []})
            same["pieces"].append(n)
    recorded = [n for n in range(1, len(progress.get("pieces", [])) + 1) if n not in unrecorded]
    for m in merged.values():   # "values" only where pieces differ: in the value, or in whether they set it
        if len(m["values"]) < 2 and m["pieces"] == recorded:
            del m["values"]
    return merged, unrecorded


def resolve_chain(chain: list, seed: int, motion: str, experiment: str, root: Path, what: str) -> Path:
    """The newest checkpoint of the one training whose lineage chain (stages, methods, ablations) is ``chain``
    and whose run has this seed, motion and train.experiment. Refuses when none or several trainings fit."""
    key = chain_key(chain)
    runs = [r for r in find_runs(root) if chain_key(r.chain) == key and r.seed == seed
            and r.motion == motion and r.experiment.get("train") == experiment and r.newest_checkpoint is not None]
    found = newest_per_training(runs)
    if not found:
        raise LineageError(f"{what} needs a run of seed {seed}, motion {motion}, train.experiment {experiment} "
                           f"trained as {describe_chain(chain)}; none under {root}: train it or pass checkpoint=PATH|RUN_ID")
    if len(found) > 1:
        raise LineageError(f"{what}: {len(found)} runs of seed {seed} fit; pass checkpoint=RUN_ID (or a PATH):\n"
                           + "\n".join(_describe(r) for r in found))
    return found[0].newest_checkpoint


def run_rows(root: Path) -> list[dict]:
    """``robonaldo runs``: one dict per run, oldest first."""
    rows = []
    for r in find_runs(root):
        ckpt = r.newest_checkpoint
        rows.append({"id": r.id, "created": r.created, "stage": r.stage, "seed": r.seed, "method": r.method,
                     "ablation": r.ablation, "motion": r.motion, "iterations": r.iterations,
                     "parent": r.parent["run"] if r.parent else None,
                     "resumed_from": r.resumed_from["run"] if r.resumed_from else None,
                     "checkpoint": None if ckpt is None else str(ckpt),
                     "deviations": r.record.get("deviations")})   # None: not recorded (an older trainer)
    return rows
