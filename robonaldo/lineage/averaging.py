"""Checkpoint averaging (``robonaldo models average``): one checkpoint whose weights are the mean of a run's last
checkpoints, stochastic weight averaging in the sense of Izmailov et al. (2018). Not in the paper.

Why: on the CPU, one checkpoint's alive rate moves by up to 16 points from one save to the next (docs/training_log.md,
piece 14); the mean of that piece's eight is above each of them (pieces 14 and 15 there). The mean is taken over the
saved state dicts (actor, critic, and any other network a method saves): every floating tensor, the observation
normalisers' running mean and variance included; integer buffers (the normalisers' counts), the optimizer state and
the iteration are the newest member's, so a later piece resumes from the average like from any checkpoint.

Recorded where every table reads what a training set otherwise than conf/: the last piece's ``deviations`` gain
``weights`` (the members' count and iterations; conf: one checkpoint), and ``infos["averaged"]`` lists each member
with its sha256. The file is ``<run>/averaged-<first>-<last>/model_<last>.pt``, beside (not among) the run's own
checkpoints, so ``resume=true`` of the run still takes its newest trained one.
"""

from __future__ import annotations

import copy
from pathlib import Path

from robonaldo.core import jsonio
from robonaldo.lineage import runs

OPTIMIZER = "optimizer_state_dict"
WEIGHTS_KEY = "weights"
ONE_CHECKPOINT = "one checkpoint"


class AverageError(RuntimeError):
    """Checkpoints that cannot be averaged as asked (too few, from different configs, not of robonaldo train)."""


def members(run_dir: Path, count: int, last: int | None = None) -> list[Path]:
    """The ``count`` newest checkpoints of ``run_dir`` up to iteration ``last`` (default: its newest) saved on the
    run's ``train.save_interval`` (a run's final save at its stop is a few iterations after the last of them and
    would weigh that point twice). Only checkpoints whose recorded hash matches."""
    if count < 2:
        raise AverageError(f"--last {count}: averaging needs at least 2 checkpoints")
    good, _ = runs.good_checkpoints(run_dir)
    if not good:
        raise AverageError(f"{run_dir} holds no checkpoint (model_<iteration>.pt with a matching .sha256)")
    newest = runs.load_infos(good[-1]).get("config") or {}
    interval = (newest.get("train") or {}).get("save_interval")
    if not isinstance(interval, int) or interval < 1:
        raise AverageError(f"{good[-1]} records no train.save_interval: not a checkpoint of robonaldo train")
    saved = {runs.checkpoint_iteration(p): p for p in good}
    on_interval = [it for it in saved if it % interval == 0]
    if last is not None and last not in on_interval:
        raise AverageError(f"iteration {last} is not a checkpoint of {run_dir} on its save interval ({interval}); "
                           f"those there: {', '.join(map(str, on_interval[-12:]))}")
    upto = [saved[it] for it in on_interval if last is None or it <= last]
    if len(upto) < count:
        raise AverageError(f"--last {count}: {run_dir} has {len(upto)} checkpoints on its save interval "
                           f"({interval}) up to there")
    return upto[-count:]


def _mean_state(dicts: list[dict]) -> dict:
    """The element-wise mean of each floating tensor of ``dicts`` (equal keys and shapes); others the newest's."""
    import torch

    out = dict(dicts[-1])
    for k, v in dicts[-1].items():
        if torch.is_tensor(v) and torch.is_floating_point(v):
            out[k] = torch.stack([d[k].to(v.dtype) for d in dicts]).mean(0)
    return out


def average(paths: list[Path]) -> Path:
    """Write the average of ``paths`` (one run's checkpoints, oldest first; ``members``) and return its path."""
    loaded = [runs.load_checkpoint(p) for p in paths]
    infos = [d.get("infos") or {} for d in loaded]
    newest = infos[-1]
    if "config" not in newest or "progress" not in newest or "lineage" not in newest:
        raise AverageError(f"{paths[-1]} carries no config, progress or lineage: not a checkpoint of robonaldo train")
    for p, i in zip(paths, infos):
        if i.get("config") != newest["config"] or i.get("signature") != newest.get("signature"):
            raise AverageError(f"{p} was trained with another config than {paths[-1]}: only checkpoints of one "
                               "training piece can be averaged")
    networks = [k for k, v in loaded[-1].items()
                if k.endswith("_state_dict") and k != OPTIMIZER and isinstance(v, dict)]
    for p, d in zip(paths, loaded):
        for k in networks:
            if set(d.get(k) or {}) != set(loaded[-1][k]):
                raise AverageError(f"{p}: its {k} has other tensors than {paths[-1]}'s")
    progress = copy.deepcopy(newest["progress"])
    piece = progress["pieces"][-1]
    if piece.get("deviations") is None:
        raise AverageError(f"{paths[-1]}: its piece recorded no deviations from conf/ (an older trainer); "
                           "`robonaldo models ship` it once first, which fills them in")
    iterations = [runs.checkpoint_iteration(p) for p in paths]
    said = f"the mean of {len(paths)} checkpoints, iterations {iterations[0]}-{iterations[-1]}"
    piece["deviations"] = {**piece["deviations"], WEIGHTS_KEY: {"value": said, "default": ONE_CHECKPOINT}}
    record = {"how": "element-wise mean of the floating tensors of " + ", ".join(networks) + "; the rest the newest's",
              "checkpoints": [{"file": p.name, "iteration": it, "sha256": jsonio.sha256_of(p)}
                              for p, it in zip(paths, iterations)]}
    out = {**loaded[-1], **{k: _mean_state([d[k] for d in loaded]) for k in networks},
           "infos": {**newest, "progress": progress, "averaged": record}}
    dest = Path(paths[-1]).parent / f"averaged-{iterations[0]}-{iterations[-1]}" / Path(paths[-1]).name
    jsonio.make_dir(dest.parent)
    return runs.save_checkpoint(out, dest)


def run_dir_of(checkpoint: Path, infos: dict) -> Path:
    """The run dir of a checkpoint: its folder, or for an average (``infos["averaged"]``) the folder above."""
    return Path(checkpoint).parent.parent if infos.get("averaged") else Path(checkpoint).parent
