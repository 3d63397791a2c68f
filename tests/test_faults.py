"""Nothing lost: a folder that cannot be written, a signal during a checkpoint write and a NaN in one
world each end as one clear line or a reset of that world, leaving what was written intact."""

import errno
import os
import signal
from pathlib import Path

import pytest
import torch
from typer.testing import CliRunner

from robonaldo.core import jsonio
from robonaldo.lineage import runs
from robonaldo.cli.commands import app

runner = CliRunner()
TINY = ["env.num_envs=4", "method.ppo.num_steps_per_env=4", "train.save_interval=1", "logger=tensorboard",
        "sim.nthread=2", "method.ppo.actor_hidden_dims=[32]", "method.ppo.critic_hidden_dims=[32]"]


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture
def trained(tmp_path, monkeypatch):
    """A 2-iteration training run under tmp_path (model_0, model_1), and its files' bytes."""
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["train", "stage=1", "train.max_iterations=2", *TINY])
    assert r.exit_code == 0, r.output
    root = tmp_path / "outputs" / "train"
    return root, snapshot(root)


def refuse(monkeypatch, fn_name: str, module, blocked: str, err: int = errno.EACCES):
    """``module.fn_name`` raises ``err`` where its (first) path contains ``blocked`` (root ignores chmod)."""
    real = getattr(module, fn_name)

    def fake(*args, **kwargs):
        if blocked in str(args[0] if fn_name != "replace" else args[1]):
            raise OSError(err, os.strerror(err), str(args[0]))
        return real(*args, **kwargs)

    monkeypatch.setattr(module, fn_name, fake)


def test_an_unwritable_output_folder_is_one_line_and_leaves_earlier_runs(trained, tmp_path, monkeypatch):
    root, before = trained
    refuse(monkeypatch, "mkdir", Path, "readonly")
    r = runner.invoke(app, ["train", "stage=1", "resume=true", "train.max_iterations=3",
                            f"hydra.run.dir={tmp_path}/readonly/run", *TINY])
    assert r.exit_code == 1
    assert f"robonaldo train: cannot write {tmp_path}/readonly/run: Permission denied" in r.output
    assert "make the folder writable or write elsewhere (hydra.run.dir=DIR)" in r.output
    assert "Traceback" not in r.output and len(r.output.strip().splitlines()) == 1
    assert snapshot(root) == before


def test_a_read_only_checkpoint_is_one_line_and_leaves_earlier_checkpoints(trained, monkeypatch):
    root, before = trained
    refuse(monkeypatch, "replace", os, "model_2.pt")  # the resumed run's first checkpoint cannot be renamed
    output = resume_fails_at_the_first_checkpoint(root, before)
    assert "model_2.pt: Permission denied" in output


def resume_fails_at_the_first_checkpoint(root, before) -> str:
    """Resume the trained run to 3 iterations, whose first checkpoint cannot be written: one line, exit 1, no torn or
    partial file, every earlier file as it was. Returns the output."""
    r = runner.invoke(app, ["train", "stage=1", "resume=true", "train.max_iterations=3", *TINY])
    assert r.exit_code == 1, r.output
    assert "robonaldo train: cannot write" in r.output and "Files written before are intact" in r.output
    assert "Traceback" not in r.output
    new = [r for r in runs.find_runs(root) if r.resumed_from][0]
    assert not list(new.dir.glob("model_2.pt*")) and not list(new.dir.glob(".*.partial"))
    assert {k: v for k, v in snapshot(root).items() if not k.startswith(new.id)} == before
    return r.output


def test_a_full_disk_in_report_is_one_line(tmp_path, monkeypatch):
    (tmp_path / "ev").mkdir()
    jsonio.write(tmp_path / "ev" / "summary.json", {"regime": "free_kick", "lineage": None, "episodes": 0})
    refuse(monkeypatch, "mkdir", Path, "full", errno.ENOSPC)
    r = runner.invoke(app, ["report", str(tmp_path / "ev"), "--out", str(tmp_path / "full")])
    assert r.exit_code == 1
    assert f"robonaldo report: cannot write {tmp_path}/full: No space left on device" in r.output
    assert "free disk space" in r.output and "Traceback" not in r.output


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_during_a_write_lands_after_the_rename(tmp_path, sig):
    path = tmp_path / "model_0.pt"
    path.write_bytes(b"old")
    seen = []
    old = signal.signal(sig, lambda *_: seen.append(path.read_bytes()))
    try:
        with jsonio.atomic_hashed(path) as f:
            f.write(b"new ")
            os.kill(os.getpid(), sig)
            f.write(b"content")
            assert seen == []
    finally:
        signal.signal(sig, old)
    assert seen == [b"new content"] and jsonio.hash_problem(path) is None


def test_a_progress_log_cut_mid_line_by_a_kill_reads_without_its_last_line(tmp_path):
    path = tmp_path / "progress.jsonl"
    for it in range(3):
        jsonio.append_line(path, {"iteration": it, "mean_episode_length": float("nan")})
    assert [r["iteration"] for r in jsonio.read_lines(path)] == [0, 1, 2]
    with open(path, "a") as f:
        f.write('{"iteration": 3, "mean_epis')          # SIGKILL in the middle of append_line
    rows = jsonio.read_lines(path)
    assert [r["iteration"] for r in rows] == [0, 1, 2] and rows[0]["mean_episode_length"] is None
    path.write_text('{"iteration": 0}\n{"iteration": 1, "mean\n{"iteration": 2}\n')   # damage inside the file
    with pytest.raises(ValueError, match=r"progress.jsonl:2: not a JSON line"):
        jsonio.read_lines(path)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_signals_during_checkpoint_writes_leave_good_checkpoints_and_resume(tmp_path, monkeypatch, sig):
    """A signal mid-write of model_1.pt stops the run after that write; a second one mid-write of the
    interrupt's own checkpoint is ignored. Every checkpoint left is whole and the run resumes from model_1."""
    real_save = torch.save
    writes = []

    def save(obj, f, *args, **kwargs):
        writes.append(Path(f.name).name)
        if len(writes) in (2, 3):  # model_1.pt, then the interrupt's checkpoint
            f.write(b"x" * 100)  # half a file on disk when the signal lands
            os.kill(os.getpid(), sig)
            f.seek(0)
        real_save(obj, f, *args, **kwargs)

    monkeypatch.setattr(torch, "save", save)
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["train", "stage=1", "train.max_iterations=5", *TINY])
    assert r.exit_code == 128 + sig, r.output   # SIGINT 130, SIGTERM 143
    assert f"{sig.name}: saved" in r.output and "continue with resume=true" in r.output
    assert writes == [".model_0.pt.partial", ".model_1.pt.partial", ".model_1.pt.partial"]
    run = runs.find_runs(tmp_path / "outputs" / "train")[0]
    assert [p.name for p in run.checkpoints] == ["model_0.pt", "model_1.pt"] and not run.skipped_checkpoints
    assert not list(run.dir.glob(".*.partial"))
    runs.load_checkpoint(run.newest_checkpoint)
    monkeypatch.setattr(torch, "save", real_save)
    r = runner.invoke(app, ["train", "stage=1", "resume=true", "train.max_iterations=3", *TINY])
    assert r.exit_code == 0, r.output
    assert "at iteration 2" in r.output


def step_injecting(env, inject):
    """One ``env.step`` of zero actions whose physics step is followed by ``inject(env.backend)``."""
    real_step = env.backend.step

    def step(ctrl):
        real_step(ctrl)
        inject(env.backend)

    env.backend.step = step
    try:
        return env.step(torch.zeros(env.num_envs, env.num_actions))
    finally:
        env.backend.step = real_step


def test_a_nan_in_one_world_resets_it_alone_and_is_counted():
    """NaNs the physics leaves in world 1's qvel and sensors (as a backend without MuJoCo's own reset would): that
    world alone is terminated by nonfinite_state and reset to a finite state, the others go on, every output is
    finite, and the episode it ends is recorded without NaN (evaluation)."""
    from robonaldo.cli.compose import compose_config
    from robonaldo.task.env import SoccerEnv

    env = SoccerEnv(compose_config(["dr=none"]), num_envs=3, evaluation=True)
    try:
        for _ in range(3):
            env.step(torch.zeros(3, 29))
        length = env.episode_length_buf.clone()

        def nan(b):
            b.qvel[1, 0] = float("nan")
            b.sensordata[1] = float("nan")

        obs, rew, done, extras = step_injecting(env, nan)
        assert done.tolist() == [False, True, False]
        assert env.terminations.fired["nonfinite_state"].tolist() == [False, True, False]
        assert extras["log"]["Terminations/nonfinite_state"] == 1
        assert extras["log"]["Episode_Termination/nonfinite_state"] == 1.0
        assert env.episode_length_buf.tolist() == [length[0] + 1, 0, length[2] + 1]
        assert torch.isfinite(env.backend.qpos).all() and torch.isfinite(env.backend.qvel).all()
        assert torch.isfinite(env.backend.sensordata).all()
        assert torch.isfinite(obs["actor"]).all() and torch.isfinite(obs["critic"]).all()
        assert torch.isfinite(rew).all() and rew[1] == 0.0
        episode = extras["episodes"]
        assert episode["world"].tolist() == [1] and episode["fell"].tolist() == [True]
        assert not [k for k, v in episode.items() if k != "direction_cos" and v.float().isnan().any()]  # NaN: no cos
        obs, rew, done, _ = env.step(torch.zeros(3, 29))
        assert not done.any() and torch.isfinite(obs["critic"]).all() and torch.isfinite(rew).all()
    finally:
        env.close()


def test_a_reading_finite_in_float64_but_not_in_float32_counts_as_non_finite():
    """A sensor value of 1e39 is finite in the backend's float64 but inf in the environment's float32: the world
    is terminated by nonfinite_state and reset, and no inf reaches the observations or rewards."""
    from robonaldo.cli.compose import compose_config
    from robonaldo.task.env import SoccerEnv

    env = SoccerEnv(compose_config(["dr=none"]), num_envs=3)
    try:
        env.step(torch.zeros(3, 29))

        def huge(b):
            b.sensordata[1] = 1e39

        obs, rew, done, _ = step_injecting(env, huge)
        assert env.terminations.fired["nonfinite_state"].tolist() == [False, True, False]
        assert done[1] and env.episode_length_buf[1] == 0
        assert torch.isfinite(obs["actor"]).all() and torch.isfinite(obs["critic"]).all() and torch.isfinite(rew).all()
    finally:
        env.close()


def test_training_with_a_nan_world_goes_on_and_counts_it(tmp_path, monkeypatch):
    """Through rsl-rl, which stops on any NaN it is given: the run finishes and progress.jsonl counts it."""
    import json

    from robonaldo.sim.physics.cpu import CpuRolloutBackend

    real_step, calls = CpuRolloutBackend.step, []

    def step_nan(self, ctrl):
        real_step(self, ctrl)
        calls.append(1)
        if len(calls) == 6:
            self.qvel[2, 3] = float("nan")

    monkeypatch.setattr(CpuRolloutBackend, "step", step_nan)
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["train", "stage=1", "train.max_iterations=2", *TINY])
    assert r.exit_code == 0, r.output
    run = runs.find_runs(tmp_path / "outputs" / "train")[0]
    rows = [json.loads(line) for line in (run.dir / "progress.jsonl").read_text().splitlines()]
    assert [row["terminations/nonfinite_state"] for row in rows] == [0, 1]  # step 6: iteration 2 of 4-step ones
    assert rows[1]["terminations/instability"] >= 1


def flip(path: Path, at: float = 0.5) -> None:
    data = bytearray(path.read_bytes())
    data[int(len(data) * at)] ^= 0x10
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("damage", ["truncated", "bit-flipped"])
def test_a_damaged_motion_file_is_one_line(tmp_path, monkeypatch, damage):
    from robonaldo.motion.paths import packaged_motion_path

    path = tmp_path / "kick.npz"
    path.write_bytes(packaged_motion_path("synth_kick").read_bytes())
    if damage == "truncated":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    else:
        flip(path)
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["train", "stage=1", f"motion.file={path}", "train.max_iterations=1", *TINY])
    assert r.exit_code == 1
    assert f"robonaldo train: {path}: not a readable npz file" in r.output and "Traceback" not in r.output


@pytest.mark.parametrize("damage", ["truncated", "bit-flipped", "missing"])
def test_resume_re_evaluates_only_a_damaged_part(tmp_path, capsys, damage):
    import pandas as pd

    from robonaldo.results.evaluation import EVAL_STATE, part_name, resume_batches

    spec = {"checkpoint": "c.pt", "checkpoint_sha256": "0", "regime": "free_kick", "seed": 1, "episodes": 12,
            "num_envs": 4}
    prev, new = tmp_path / "eval" / "day" / "a", tmp_path / "eval" / "day" / "b"
    for b in range(3):
        jsonio.write_hashed(jsonio.make_dir(prev / "episodes") / part_name(b),
                            pd.DataFrame({"shot_error": [float(b)] * 4}).to_parquet(index=False))
    jsonio.write(prev / EVAL_STATE, {**spec, "batches_done": 3, "batches": 5, "updated": "t"})
    part = prev / "episodes" / part_name(1)
    {"truncated": lambda: part.write_bytes(part.read_bytes()[:50]), "bit-flipped": lambda: flip(part),
     "missing": part.unlink}[damage]()
    assert resume_batches(spec, new, jsonio.make_dir(new / "episodes")) == [0, 2]
    out = capsys.readouterr().out
    assert f"skipped {part}: " in out and "evaluating batch 1 again" in out and "after 2 finished batches" in out
    assert sorted(p.name for p in (new / "episodes").iterdir()) == [
        part_name(0), part_name(0) + ".sha256", part_name(2), part_name(2) + ".sha256"]


def test_report_refuses_an_altered_episodes_file(tmp_path):
    import pandas as pd

    from robonaldo.results.report import ReportError, Result, load_episodes

    path = jsonio.write_hashed(tmp_path / "episodes.parquet", pd.DataFrame({"shot_error": [1.0] * 64}).to_parquet())
    flip(path, 0.3)
    with pytest.raises(ReportError, match="sha256 does not match the recorded one .* re-run that eval"):
        load_episodes(Result(tmp_path, {}, {}))


def test_a_checkpoint_write_that_torch_reports_as_runtimeerror_is_one_line_with_the_free_space(trained, monkeypatch):
    import torch

    root, before = trained
    real = torch.save

    def full_disk(obj, f, *args, **kwargs):
        if getattr(f, "name", "").endswith("model_2.pt.partial"):
            f.write(b"half a checkpoint")
            raise RuntimeError("[enforce fail at inline_container.cc:603] . PytorchStreamWriter failed writing file "
                               "data/0: file write failed")
        return real(obj, f, *args, **kwargs)

    monkeypatch.setattr(torch, "save", full_disk)
    output = resume_fails_at_the_first_checkpoint(root, before)
    assert "model_2.pt: the write failed (" in output and "MiB free there). Files written before are intact" in output


def test_one_worlds_reset_never_changes_another_worlds_draws():
    """Per-world random streams: an extra reset of world 0 (as after its NaN) leaves every other world's
    observations (their noise) and rewards exactly those of a run without it, step after step, while world 0's
    own draws change."""
    from robonaldo.cli.compose import compose_config
    from robonaldo.task.env import SoccerEnv

    cfg = compose_config(["stage=2", "env.num_envs=4", "sim.nthread=1"])
    obs, rewards = {}, {}
    for injected in (False, True):
        env = SoccerEnv(cfg, device="cpu")
        try:
            env.reset_all(7)
            actions = torch.zeros(env.num_envs, env.num_actions)
            seen, got = [], []
            for step in range(12):
                if injected and step == 3:
                    env._reset(torch.tensor([0]))
                o, r, _, _ = env.step(actions)
                seen.append(o["actor"].clone())
                got.append(r.clone())
            obs[injected], rewards[injected] = torch.stack(seen), torch.stack(got)
        finally:
            env.close()
    assert torch.equal(obs[True][:, 1:], obs[False][:, 1:])
    assert torch.equal(rewards[True][:, 1:], rewards[False][:, 1:])
    assert not torch.equal(obs[True][:, 0], obs[False][:, 0])
