"""Nothing lost, nothing executed: checkpoints are written atomically with a recorded hash, read as
tensors and plain data only, and resolution skips a torn newest checkpoint, saying so."""

import errno
import os

import pytest
import torch
from typer.testing import CliRunner

from robonaldo.core import jsonio
from robonaldo.lineage import runs
from robonaldo.cli.commands import app

runner = CliRunner()
TINY = ["env.num_envs=4", "method.ppo.num_steps_per_env=4", "train.save_interval=1", "logger=tensorboard",
        "sim.nthread=2", "method.ppo.actor_hidden_dims=[32]", "method.ppo.critic_hidden_dims=[32]"]


class Payload:
    """Runs a command when unpickled (what a crafted checkpoint would do)."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return os.system, (f"touch {self.marker}",)


def test_a_crafted_checkpoint_is_refused_and_runs_nothing(tmp_path, monkeypatch):
    marker = tmp_path / "pwned"
    evil = tmp_path / "evil.pt"
    torch.save({"actor_state_dict": {}, "infos": {"config": Payload(marker)}}, evil)
    with pytest.raises(runs.UnsafeCheckpoint, match="holds more than tensors and plain data"):
        runs.load_infos(evil)
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["eval", f"checkpoint={evil}", "eval.episodes=2", "env.num_envs=2"])
    assert r.exit_code == 1 and "holds more than tensors and plain data" in r.output
    assert not marker.exists(), "loading the checkpoint ran its payload"


def test_a_torn_checkpoint_is_refused_with_a_clear_message(tmp_path):
    path = runs.save_checkpoint({"w": torch.ones(1000)}, tmp_path / "model_0.pt")
    assert jsonio.hash_problem(path) is None
    path.write_bytes(path.read_bytes()[:200])
    assert "does not match" in jsonio.hash_problem(path)
    with pytest.raises(runs.UnsafeCheckpoint, match="torn or damaged"):
        runs.load_checkpoint(path)


def test_resume_skips_a_torn_newest_checkpoint_and_says_so(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["train", "stage=1", "train.max_iterations=3", *TINY])
    assert r.exit_code == 0, r.output
    run = runs.find_runs(tmp_path / "outputs" / "train")[0]
    newest = run.checkpoints[-1]
    newest.write_bytes(newest.read_bytes()[: newest.stat().st_size // 3])  # a kill mid-write, without the rename
    r = runner.invoke(app, ["train", "stage=1", "resume=true", "train.max_iterations=4", *TINY])
    assert r.exit_code == 0, r.output
    assert f"skipped {newest}: its sha256 does not match" in r.output
    assert "at iteration 2" in r.output  # from model_1.pt, the newest good one


def test_a_failed_write_leaves_the_previous_file(tmp_path, monkeypatch):
    path = jsonio.write(tmp_path / "summary.json", {"a": 1})

    def full_disk(*_):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "replace", full_disk)
    with pytest.raises(OSError, match="No space left"):
        jsonio.write(path, {"a": 2})
    assert path.read_text().strip() == '{\n  "a": 1\n}'
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]  # no partial file left
