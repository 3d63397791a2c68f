"""Tiny end-to-end training (CPU, the shipped synth_kick, a few iterations): stage chaining by lineage,
resume, refusals, checkpoint compatibility, the run records and ``robonaldo runs``."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from robonaldo.cli.commands import app

runner = CliRunner()
TINY = ["env.num_envs=4", "method.ppo.num_steps_per_env=4", "train.max_iterations=2", "train.save_interval=1",
        "logger=tensorboard", "sim.nthread=2", "method.ppo.actor_hidden_dims=[32]",
        "method.ppo.critic_hidden_dims=[32]"]


def strict_json(text: str):
    """json.loads that rejects NaN/Infinity (not JSON)."""
    def reject(name):
        raise ValueError(f"{name} is not JSON")

    return json.loads(text, parse_constant=reject)


def train(*args):
    r = runner.invoke(app, ["train", *TINY, *args])
    return r


def run_records(root: Path) -> dict[str, dict]:
    return {json.loads(p.read_text())["run"]: json.loads(p.read_text()) for p in root.rglob("run.json")}


def newest(records: dict[str, dict], **where) -> dict:
    found = [r for r in records.values() if all(r[k] == v for k, v in where.items())]
    return max(found, key=lambda r: r["created"])


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path / "outputs" / "train"


def test_stage1_then_stage2_then_resume(in_tmp):
    r = train("stage=1")
    assert r.exit_code == 0, r.output
    assert "initialised from a random policy" in r.output
    # the progress line, one per iteration; rsl-rl's block and the network dump go to train.log
    line = next(x for x in r.output.splitlines() if x.startswith("it 2/2 |"))
    for part in ("steps/s", "ep len ", "/500 |", "tracking", "value", "surrogate", "kl", "lr", "std", "ETA"):
        assert part in line, (part, line)
    assert "Actor Model" not in r.output and r.output.startswith("run ")
    assert "done: 2 iterations, 32 env steps" in r.output  # the one-line summary at the end
    s1 = newest(run_records(in_tmp), stage=1)
    assert s1["parent"] is None and s1["resumed_from"] is None and s1["seed"] == 0
    assert s1["method"] == "robonaldo" and s1["ablation"] == "none" and s1["motion"] == "synth_kick"
    assert s1["experiment"] == {"train": "robonaldo", "row": "none"}
    assert [(c["stage"], c["run"]) for c in s1["chain"]] == [(1, s1["run"])]
    log = (in_tmp / s1["run"] / "train.log").read_text()
    assert "Actor Model" in log and "Learning iteration" in log
    s1_ckpt = in_tmp / s1["run"] / "model_1.pt"
    saved = torch.load(s1_ckpt, weights_only=False)
    assert saved["infos"]["signature"]["actor_obs"] == 547
    assert saved["infos"]["config"]["stage"]["id"] == 1
    assert saved["infos"]["lineage"] == s1  # the checkpoint alone says what it is
    for line in (in_tmp / s1["run"] / "progress.jsonl").read_text().splitlines():
        row = strict_json(line)  # no NaN: an iteration before any episode ended writes null
        assert set(row) >= {"iteration", "mean_episode_length", "tracking_reward"}

    r = train("stage=2")
    assert r.exit_code == 0, r.output
    assert f"initialised from {s1_ckpt.resolve()} (run {s1['run']})" in r.output
    s2 = newest(run_records(in_tmp), stage=2)
    assert s2["parent"] == {"run": s1["run"], "checkpoint": str(s1_ckpt.resolve()), "iteration": 1}
    assert [(c["stage"], c["run"]) for c in s2["chain"]] == [(1, s1["run"]), (2, s2["run"])]
    assert torch.load(in_tmp / s2["run"] / "model_1.pt", weights_only=False)["infos"]["lineage"]["chain"] == s2["chain"]

    r = train("stage=1", "resume=true", "train.max_iterations=4")
    assert r.exit_code == 0, r.output
    assert f"resumed from {s1_ckpt.resolve()} (run {s1['run']})" in r.output and "it 4/4" in r.output
    resumed = newest(run_records(in_tmp), stage=1)
    assert resumed["resumed_from"]["run"] == s1["run"] and resumed["chain"] == s1["chain"]  # same training

    r = train("stage=2", f"init_from={s1_ckpt}", "method.ppo.actor_hidden_dims=[16]")
    assert r.exit_code == 1
    assert "another config" in r.output


def test_stage2_without_a_stage1_run_says_what_to_train(in_tmp):
    r = train("stage=2", "seed=3")
    assert r.exit_code == 1
    assert "train it first (robonaldo train stage=1 seed=3" in r.output and "init_from=RUN_ID|PATH" in r.output
    assert not list(in_tmp.rglob("model_*.pt"))


def test_sweep_pairs_each_seed_with_its_own_stage1_parent(in_tmp):
    r = runner.invoke(app, ["train", "-m", "stage=1", "seed=0,1", *TINY[:2], "train.max_iterations=1", *TINY[3:]])
    assert r.exit_code == 0, r.output
    r = runner.invoke(app, ["train", "-m", "stage=2", "seed=0,1", *TINY[:2], "train.max_iterations=1", *TINY[3:]])
    assert r.exit_code == 0, r.output
    records = run_records(in_tmp)
    stage1 = {rec["seed"]: rec["run"] for rec in records.values() if rec["stage"] == 1}
    stage2 = [rec for rec in records.values() if rec["stage"] == 2]
    assert len(stage1) == 2 and len(stage2) == 2
    for rec in stage2:  # the newest stage-1 run (seed 1) is no longer every seed's parent
        assert rec["parent"]["run"] == stage1[rec["seed"]], rec
        assert rec["chain"][0]["seed"] == rec["seed"]
    assert all(rec["run"].count("/") == 2 for rec in records.values())  # <date>/<time>/<job>: under outputs/train

    r = runner.invoke(app, ["runs", "--json"])
    assert r.exit_code == 0, r.output
    rows = strict_json(r.output)
    assert [(x["stage"], x["seed"]) for x in rows] == [(1, 0), (1, 1), (2, 0), (2, 1)]
    assert all(x["iterations"] == 1 and x["checkpoint"].endswith("model_0.pt") for x in rows)
    assert [x["parent"] for x in rows[2:]] == [stage1[0], stage1[1]]
    # TINY's rollout length is not the paper's: each run records it (its worlds and threads are compute)
    assert all(x["deviations"]["method.ppo.num_steps_per_env"] == {"value": 4, "default": 24} for x in rows)
    assert not any("env.num_envs" in x["deviations"] for x in rows)
    r = runner.invoke(app, ["runs", "--wide"])
    assert r.exit_code == 0, r.output
    for col in ("id", "stage", "seed", "method", "ablation", "motion", "iterations", "parent", "checkpoint",
                "other than conf/"):
        assert col in r.output
    assert stage1[0] in r.output and "model_0.pt" in r.output
    r = runner.invoke(app, ["runs"])   # narrow: fits a terminal
    assert r.exit_code == 0 and "--wide" in r.output and "synth_kick" not in r.output
    assert max(len(line) for line in r.output.splitlines()) <= 120


def test_several_candidates_refuse_and_init_from_a_run_id_chooses(in_tmp):
    for _ in range(2):
        r = train("stage=1", "train.max_iterations=1")
        assert r.exit_code == 0, r.output
    ids = sorted(rec["run"] for rec in run_records(in_tmp).values())
    r = train("stage=2")
    assert r.exit_code == 1
    assert "2 fit; pass init_from=RUN_ID" in r.output and all(i in r.output for i in ids), r.output
    r = train("stage=2", f"init_from={ids[0]}", "train.max_iterations=1")
    assert r.exit_code == 0, r.output
    assert newest(run_records(in_tmp), stage=2)["parent"]["run"] == ids[0]
    r = train("stage=2", "init_from=2099-01-01/nope")
    assert r.exit_code == 1 and "neither a checkpoint file nor the id of a run" in r.output


def test_stage2_from_scratch_and_an_ablation_of_another_stage(in_tmp):
    r = train("stage=2", "stage.init_from_stage=null", "train.max_iterations=1")
    assert r.exit_code == 0, r.output
    assert "initialised from a random policy" in r.output
    rec = newest(run_records(in_tmp), stage=2)
    assert rec["parent"] is None and [c["stage"] for c in rec["chain"]] == [2]
    r = train("stage=1", "ablation=no_planner")
    assert r.exit_code == 1 and "ablation=no_planner applies to stage 3, not stage=1. Nothing was run" in r.output
    assert "Traceback" not in r.output


def test_train_with_another_seed_does_not_resume_the_first(in_tmp):
    assert train("stage=1", "train.max_iterations=1").exit_code == 0
    r = train("stage=1", "seed=5", "resume=true")
    assert r.exit_code == 1 and "resume=true, but" in r.output and "seed 5" in r.output


def test_paper_scale_is_the_default_and_quick_is_bounded():
    from robonaldo.cli.compose import compose_config

    paper, quick = compose_config([]).train, compose_config(["train=quick"]).train
    assert (paper.max_iterations, paper.save_interval) == (100000, 1000)
    assert (quick.max_iterations, quick.save_interval) == (200, 50) and quick.runs_root == paper.runs_root
    long = compose_config(["train=cpu_long"])
    assert long.train == paper and long.motion.sampling == "uniform" != compose_config([]).motion.sampling
    drift = compose_config(["train=cpu_long_drift"])
    assert drift.train == paper and drift.motion == long.motion
    assert set(drift.termination) - set(long.termination) == {"anchor_drift"}
    assert drift.termination["anchor_drift"].params == {"threshold": 0.5}


def test_a_stage3_ablation_continues_the_full_methods_stage2_run(in_tmp):
    """stage=3 ablation=no_planner (the paper's usage) starts from the Stage-2 run of the full method and records
    the row's chain S1 -> S2 -> S3 (no_planner)."""
    assert train("stage=1").exit_code == 0
    assert train("stage=2").exit_code == 0
    r = train("stage=3", "ablation=no_planner")
    assert r.exit_code == 0, r.output
    recs = run_records(in_tmp)
    s2, s3 = newest(recs, stage=2), newest(recs, stage=3)
    assert s3["parent"]["run"] == s2["run"]
    assert [(c["stage"], c["ablation"]) for c in s3["chain"]] == [(1, "none"), (2, "none"), (3, "no_planner")]


def test_sigterm_saves_a_checkpoint_and_exits_143(tmp_path):
    import os
    import signal
    import subprocess
    import sys

    cmd = [sys.executable, "-c", "from robonaldo.cli.commands import main; main()", "train", *TINY, "train.max_iterations=500"]
    env = {**os.environ, "WANDB_MODE": "disabled"}
    p = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    lines = []
    for line in p.stdout:   # wait for the first iteration
        lines.append(line)
        if line.startswith("it 1/"):
            break
    p.send_signal(signal.SIGTERM)
    out = "".join(lines) + p.stdout.read()
    assert p.wait(timeout=60) == 143, out
    assert "SIGTERM: saved" in out and "continue with resume=true" in out and "Traceback" not in out
    assert list((tmp_path / "outputs" / "train").rglob("model_*.pt"))


@pytest.mark.slow
def test_two_process_gloo_training_has_one_writer(tmp_path):
    """torchrun with 2 CPU processes (gloo): per-rank seeds, averaged updates, and rank 0 alone writes the run."""
    import socket
    import subprocess
    import sys

    with socket.socket() as s:   # a free port: another test run on this machine may hold any fixed one
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    torchrun = Path(sys.executable).with_name("torchrun")
    cmd = [str(torchrun), "--nproc_per_node=2", f"--master_port={port}", "-m", "robonaldo.cli.commands", "train", "train=quick",
           "train.max_iterations=2", "env.num_envs=4", "logger=none", f"train.runs_root={tmp_path}",
           f"hydra.run.dir={tmp_path}/ddp"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert "run ddp in" in r.stdout and "rank 1/2: training stage 1, seed 1," in r.stdout   # rank 1: its own seed
    assert r.stdout.count("it 2/2 |") == 1 and r.stdout.count("done: 2 iterations, 384 env steps") == 1
    run = tmp_path / "ddp"
    assert sorted(p.name for p in run.glob("model_*.pt")) == ["model_0.pt", "model_1.pt"]
    assert json.loads((run / "run.json").read_text())["seed"] == 0
    assert [p for p in tmp_path.iterdir() if p.name != "ddp"] == []   # nothing of rank 1 in the runs root


def test_resuming_a_finished_run_does_nothing_and_writes_nothing(in_tmp):
    assert train("stage=1").exit_code == 0
    before = sorted(p.relative_to(in_tmp) for p in in_tmp.rglob("*.pt"))
    r = train("stage=1", "resume=true")
    assert r.exit_code == 0, r.output
    assert "the run has done its 2 iterations; nothing to do" in r.output
    assert sorted(p.relative_to(in_tmp) for p in in_tmp.rglob("*.pt")) == before   # no model_2.pt
    assert len(run_records(in_tmp)) == 1                                               # no new run record


def test_train_experiment_row_trains_the_next_step_of_its_chain(in_tmp):
    r = train("experiment=ppo_free_kick")
    assert r.exit_code == 0, r.output
    assert "experiment=ppo_free_kick: step 1 of 1 of its chain" in r.output and "from a random policy" in r.output
    assert "stage=2 method=ppo" in r.output and "train.max_iterations=4" in r.output   # the row's budget: 2 stages
    ppo = newest(run_records(in_tmp), stage=2, method="ppo")
    assert ppo["parent"] is None
    r = train("experiment=ppo_free_kick")
    assert r.exit_code == 0 and "every step of its chain is trained for seed 0" in r.output

    r = train("experiment=stage1_to_3")
    assert r.exit_code == 0, r.output
    assert "step 1 of 2" in r.output and "stage=1 method=robonaldo" in r.output
    s1 = newest(run_records(in_tmp), stage=1)
    r = train("experiment=stage1_to_3")
    assert r.exit_code == 0, r.output
    assert "step 2 of 2" in r.output and f"from {s1['run']}" in r.output
    s3 = newest(run_records(in_tmp), stage=3)
    assert [c["stage"] for c in s3["chain"]] == [1, 3] and s3["parent"]["run"] == s1["run"]


def test_failing_or_empty_commands_leave_no_run_dir(in_tmp):
    for args, code, said in ((["stage=2"], 1, "has none with a checkpoint"),      # no stage-1 parent
                             (["train.max_iterations=0"], 0, "nothing to train; no run is written"),
                             (["motion.file=/nonexistent.npz"], 1, "does not exist")):
        r = train(*args)
        assert r.exit_code == code and said in r.output and "Traceback" not in r.output, r.output
    assert not in_tmp.exists() or not [p for p in in_tmp.rglob("*") if p.is_file()], list(in_tmp.rglob("*"))


def test_resume_removes_torn_writes_and_checks_the_motions_content(in_tmp):
    assert train("stage=1").exit_code == 0
    s1 = newest(run_records(in_tmp), stage=1)
    run_dir = in_tmp / s1["run"]
    torn = run_dir / ".model_5.pt.partial"
    torn.write_bytes(b"cut short")
    r = train("stage=1", "resume=true", "train.max_iterations=3")
    assert r.exit_code == 0 and f"removed {torn}" in r.output and not torn.exists()
    infos = torch.load(run_dir / "model_1.pt", weights_only=True)["infos"]
    assert len(infos["signature"]["motion_sha256"]) == 64
    other = in_tmp.parent / "other_kick.npz"
    from robonaldo.motion.paths import packaged_motion_path

    data = dict(np.load(packaged_motion_path("synth_kick")))
    data["source"] = np.array("a copy with other bytes")      # the same name and arrays, other content
    np.savez(other, **data)
    r = train("stage=1", "resume=true", "train.max_iterations=5", f"motion.file={other}")
    assert r.exit_code == 1 and "motion_sha256" in r.output and "another config" in r.output


def test_a_runs_scale_is_in_its_lineage_and_reproduce_continues_only_its_own_scale(in_tmp):
    assert train("stage=1").exit_code == 0
    s1 = newest(run_records(in_tmp), stage=1)
    assert s1["scale"] == {"name": "cpu", "num_envs": 4}
    dry = ["reproduce", "--dry-run", "seeds=1", "rows=stage1_free_kick", *TINY]
    r = runner.invoke(app, dry)
    assert r.exit_code == 0 and "scale: cpu (4 worlds; the paper's: 4096 worlds" in r.output and "[done]" in r.output
    r = runner.invoke(app, [*dry, "scale=paper", "env.num_envs=4"])   # another scale: not this run's continuation
    assert r.exit_code == 0 and "scale: paper" in r.output and "[new]" in r.output and "[done]" not in r.output


def test_tensorboard_tags_are_group_slash_name_without_a_leading_slash(in_tmp):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    r = train("stage=1", "train.max_iterations=1")
    assert r.exit_code == 0, r.output
    events = next(in_tmp.rglob("events.out.tfevents.*"))
    tags = EventAccumulator(str(events)).Reload().Tags()["scalars"]
    assert tags and not [t for t in tags if t.startswith("/")], tags
    groups = {t.split("/")[0] for t in tags}
    assert {"Metrics", "Terminations", "Loss", "Perf"} <= groups, groups   # ours beside rsl-rl's


def test_a_signal_inside_a_librarys_except_exception_still_stops_the_run(in_tmp, monkeypatch):
    """SIGINT while rsl-rl stores the git state (inside its ``except Exception``): the run still saves and exits
    130 (``Interrupted`` is a BaseException), instead of the signal being swallowed and every later one ignored."""
    import os
    import signal

    import git

    def interrupted_repo(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGINT)
        raise AssertionError("not reached: the handler raises first")

    monkeypatch.setattr(git, "Repo", interrupted_repo)
    r = train("stage=1", "train.max_iterations=50")
    assert r.exit_code == 130, r.output
    assert "SIGINT: saved" in r.output and "it 50/50" not in r.output


def test_init_from_noise_std_sets_the_childs_noise_and_is_refused_without_a_parent(in_tmp):
    def std(path: Path) -> torch.Tensor:
        return torch.load(path, weights_only=False)["actor_state_dict"]["distribution.std_param"]

    r = train("stage=1", "method.ppo.init_from_noise_std=0.25")
    assert r.exit_code == 1 and "starts from a random policy" in r.output and "method.ppo.init_noise_std" in r.output
    assert not list(in_tmp.rglob("run.json"))
    assert train("stage=1").exit_code == 0
    s1 = newest(run_records(in_tmp), stage=1)
    assert float(std(in_tmp / s1["run"] / "model_1.pt").mean()) > 0.9   # init_noise_std 1.0, two tiny updates

    r = train("stage=2", "method.ppo.init_from_noise_std=0.25")
    assert r.exit_code == 0, r.output
    assert "-> 0.25 (method.ppo.init_from_noise_std)" in r.output
    assert "method.ppo.init_from_noise_std=0.25 (conf: null)" in r.output   # a value other than conf/'s: recorded
    s2 = newest(run_records(in_tmp), stage=2)
    assert s2["deviations"]["method.ppo.init_from_noise_std"]["value"] == 0.25
    assert torch.allclose(std(in_tmp / s2["run"] / "model_1.pt"), torch.full((29,), 0.25), atol=2e-3)

    r = train("stage=2", "resume=true", "train.max_iterations=3", "method.ppo.init_from_noise_std=0.5")
    assert r.exit_code == 0, r.output
    assert "method.ppo.init_from_noise_std=0.5 is not applied: a resumed run keeps its checkpoint's noise" in r.output
    resumed = newest(run_records(in_tmp), stage=2)
    assert resumed["resumed_from"]["run"] == s2["run"]
    assert torch.allclose(std(in_tmp / resumed["run"] / "model_2.pt"), torch.full((29,), 0.25), atol=3e-3)


def test_a_resume_that_changes_the_learning_rate_starts_from_it_and_one_that_does_not_continues(in_tmp):
    def lr(path: Path) -> float:
        return torch.load(path, weights_only=False)["optimizer_state_dict"]["param_groups"][0]["lr"]

    assert train("stage=1").exit_code == 0
    s1 = newest(run_records(in_tmp), stage=1)
    r = train("stage=1", "resume=true", "train.max_iterations=3")
    assert r.exit_code == 0, r.output
    assert "learning rate" not in r.output   # the same config: the adaptive schedule's state carries on
    r = train("stage=1", "resume=true", "train.max_iterations=5", "method.ppo.schedule=fixed",
              "method.ppo.learning_rate=3e-6")
    assert r.exit_code == 0, r.output
    assert "-> 3.0e-06, schedule fixed" in r.output and "(2e-05, adaptive)" in r.output
    fixed = newest(run_records(in_tmp), stage=1)
    assert fixed["resumed_from"] is not None and fixed["chain"] == s1["chain"]
    assert fixed["deviations"]["method.ppo.learning_rate"]["value"] == 3e-6
    assert lr(in_tmp / fixed["run"] / "model_4.pt") == pytest.approx(3e-6)
    rows = [json.loads(x) for x in (in_tmp / fixed["run"] / "progress.jsonl").read_text().splitlines()]
    assert [row["learning_rate"] for row in rows if row["iteration"] >= 3] == pytest.approx([3e-6, 3e-6])
