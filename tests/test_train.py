"""Tiny end-to-end training for both stages, resume and checkpoint compatibility (CPU, a few iterations)."""

import json
from pathlib import Path

import pytest
import torch
from typer.testing import CliRunner

from robonaldo.cli import app
from tests.conftest import REFERENCE, require

runner = CliRunner()
TINY = ["env.num_envs=4", "method.ppo.num_steps_per_env=4", "train.max_iterations=2", "train.save_interval=1",
        "logger=tensorboard", "sim.nthread=2"]


@pytest.fixture(scope="module")
def motion_file(tmp_path_factory):
    from robonaldo.motion.importer import import_npz

    path = tmp_path_factory.mktemp("motion") / "right_kick.npz"
    import_npz(require(REFERENCE / "motions" / "right_kick.npz"), "isaaclab").motion.save(path)
    return path


def train(tmp_path, monkeypatch, *args):
    monkeypatch.chdir(tmp_path)
    return runner.invoke(app, ["train", *args])


def checkpoints(tmp_path, stage):
    out = []
    for run in sorted((tmp_path / "outputs" / "train").glob("*/*")):
        if (run / "run.json").exists() and json.loads((run / "run.json").read_text())["stage"] == stage:
            out += sorted(run.glob("model_*.pt"))
    return out


def test_stage1_then_stage2_then_resume(tmp_path, monkeypatch, motion_file):
    motion = f"motion.file={motion_file}"
    r = train(tmp_path, monkeypatch, "stage=1", motion, *TINY)
    assert r.exit_code == 0, r.output
    assert "env steps/s" in r.output and "tracking" in r.output
    s1 = checkpoints(tmp_path, 1)
    assert s1, "stage 1 wrote no checkpoint"
    saved = torch.load(s1[-1], weights_only=False)
    assert saved["infos"]["signature"]["actor_obs"] == 547
    assert saved["infos"]["config"]["stage"]["id"] == 1

    r = train(tmp_path, monkeypatch, "stage=2", motion, *TINY)
    assert r.exit_code == 0, r.output
    assert f"initialised from {s1[-1]}" in r.output
    assert checkpoints(tmp_path, 2)

    r = train(tmp_path, monkeypatch, "stage=1", motion, "resume=true", *TINY[:-4], "train.max_iterations=4",
              "train.save_interval=1", "logger=tensorboard")
    assert r.exit_code == 0, r.output
    assert "resumed from" in r.output and "it 4/4" in r.output

    r = train(tmp_path, monkeypatch, "stage=2", motion, f"init_from={s1[-1]}", "method.ppo.actor_hidden_dims=[32]",
              *TINY)
    assert r.exit_code == 1
    assert "another config" in r.output


def test_stage2_without_stage1_checkpoint_says_what_to_do(tmp_path, monkeypatch, motion_file):
    r = train(tmp_path, monkeypatch, "stage=2", f"motion.file={motion_file}", *TINY)
    assert r.exit_code == 1
    assert "train stage=1 first or pass init_from=PATH" in r.output
