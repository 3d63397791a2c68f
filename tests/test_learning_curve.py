"""The scripts of benchmarks/: learning_curve.py finds its run without parsing the trainer's output (any checkout name);
cold_after_physics.py times its situations; learning_limits.py, strike_demand.py and kl_vs_lr.py measure what limits a
training; side_by_side.py compares trainings run side by side; gpu_piece.sh trains the next piece of a shipped model in a
wall-clock budget and leaves it ready to ship."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import venv_env

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "learning_curve.py"


@pytest.mark.slow
def test_learning_curve_script_end_to_end(tmp_path):
    out = tmp_path / "curve"
    r = subprocess.run([sys.executable, str(SCRIPT), "--minutes", "2", "--num-envs", "4", "--out", str(out),
                        "--runs-root", str(tmp_path / "outputs" / "train"), "method.ppo.num_steps_per_env=4",
                        "train.max_iterations=2", "sim.nthread=2", "method.ppo.actor_hidden_dims=[32]",
                        "method.ppo.critic_hidden_dims=[32]"], cwd=tmp_path, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    summary = json.loads((out / "summary.json").read_text(), parse_constant=lambda c: pytest.fail(c))
    assert summary["iterations"] == 2 and (out / "learning_curve.png").exists()
    assert list((tmp_path / "outputs" / "train").glob("learning_curve-*/run.json"))


@pytest.mark.slow
def test_gpu_piece_script_leaves_the_next_piece_of_a_shipped_model_ready_to_ship(tmp_path):
    """On the CPU here (DEVICE_ARGS): models:stage1 resumed for 30 s at 4 worlds; the newest checkpoint, its hash,
    progress.jsonl and run.json land flat in OUT/piece and continue the shipped model's iterations."""
    script = SCRIPT.parent / "gpu_piece.sh"
    shipped = json.loads((SCRIPT.parents[1] / "models" / "stage1" / "model.json").read_text())
    env = venv_env(DEVICE_ARGS="sim.nthread=1 logger=tensorboard", WORLDS="4", RUNS_ROOT=str(tmp_path / "runs"))
    r = subprocess.run(["bash", str(script), str(tmp_path / "out"), "0.5", "stage1", "method.ppo.num_steps_per_env=4"],
                       env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert [p.name for p in (tmp_path / "out").iterdir()] == ["piece"]   # the run itself stays in RUNS_ROOT
    assert list((tmp_path / "runs" / "gpu_piece").glob("model_*.pt"))
    piece = tmp_path / "out" / "piece"
    ckpt = next(piece.glob("model_*.pt"))
    assert {p.name for p in piece.iterdir()} == {ckpt.name, ckpt.name + ".sha256", "progress.jsonl", "run.json",
                                                 "train.log"}
    from robonaldo.lineage import runs

    assert runs.checkpoint_iteration(ckpt) > shipped["iteration"]
    progress = runs.load_infos(ckpt)["progress"]
    assert progress["pieces"][-1]["first_iteration"] == shipped["iteration"] + 1
    assert progress["pieces"][-1]["device"] == "CPU" and len(progress["pieces"]) == len(shipped["progress"]["pieces"]) + 1
    r = subprocess.run(["bash", str(script), str(tmp_path / "out2"), "1", "stage9"], env=env, capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 2 and "no shipped model stage9" in r.stderr and "stage1" in r.stderr


def test_cold_after_physics_script_times_each_situation(tmp_path):
    """benchmarks/cold_after_physics.py: the NaN guard and the state read, in each of its four situations, as
    positive medians in its JSON."""
    script = SCRIPT.parent / "cold_after_physics.py"
    out = tmp_path / "cold.json"
    r = subprocess.run([sys.executable, str(script), "--num-envs", "4", "--repeats", "2", "--json", str(out),
                        "sim.nthread=1"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    medians = json.loads(out.read_text())["median_us"]
    situations = ["after_physics", "after_same_ops_on_other_data", "after_numpy_read", "hot"]
    assert {k: list(v) for k, v in medians.items()} == {"nan_guard": situations, "read_state": situations}
    assert all(t > 0 for v in medians.values() for t in v.values())
    assert "after_physics" in r.stdout


def test_learning_limits_script_reads_runs_and_an_eval(tmp_path, cfg):
    """benchmarks/learning_limits.py on a tiny run of its own and a tiny eval of it: the KL and learning-rate
    windows, the tracking terms, and the fall frames of the eval, in its JSON and figure."""
    from typer.testing import CliRunner

    from robonaldo.cli.commands import app

    cli = CliRunner()
    tiny = ["env.num_envs=4", "method.ppo.num_steps_per_env=4", "method.ppo.actor_hidden_dims=[32]",
            "method.ppo.critic_hidden_dims=[32]", "logger=none", "sim.nthread=1"]
    r = cli.invoke(app, ["train", *tiny, "train.max_iterations=3", f"hydra.run.dir={tmp_path / 'run'}"])
    assert r.exit_code == 0, r.output
    r = cli.invoke(app, ["eval", f"checkpoint={tmp_path / 'run' / 'model_2.pt'}", "eval.episodes=4", "env.num_envs=4",
                         "sim.nthread=1", f"hydra.run.dir={tmp_path / 'ev'}"])
    assert r.exit_code == 0, r.output
    out = tmp_path / "ll"
    r = subprocess.run([sys.executable, str(SCRIPT.parent / "learning_limits.py"), "--runs", str(tmp_path / "run"),
                        "--eval", str(tmp_path / "ev"), "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    result = json.loads((out / "learning_limits.json").read_text())
    run = result["runs"]["run"]
    assert run["iterations"] == 3 and set(run["terms"]) >= {"motion_body_pos", "motion_anchor_ori"}
    assert run["end"]["learning_rate"] > 0 and 0 <= run["end"]["lr_at_floor"] <= 1
    ev = result["eval"]
    assert ev["episodes"] == 4 and ev["fell"] >= ev["fell_before_strike"]
    assert sum(c["falls"] for c in ev["by_termination"].values()) == ev["fell"]
    terms = {"anchor_height", "anchor_orientation", "end_effector_height", "nonfinite_state", "instability"}
    assert {c.split(":")[0] for c in ev["by_termination"]} <= terms, ev["by_termination"]
    ees = {b.removesuffix("_link") for b in cfg.robot.ee_bodies}
    for c in ev["by_termination"]:   # EEF Delta p_z ends name their end effector and its side
        if c.startswith("end_effector_height"):
            body, side = c.split(": ")[1].split(" ")
            assert body in ees and side in ("below", "above"), c
    assert (out / "learning_limits.png").stat().st_size > 10000
    # strike_demand.py on the same checkpoint: the swing's demand of the motion, the foot through the strike
    sd = tmp_path / "sd"
    r = subprocess.run([sys.executable, str(SCRIPT.parent / "strike_demand.py"), "--motions", "synth_kick",
                        "--checkpoint", str(tmp_path / "run" / "model_2.pt"), "--num-envs", "4", "--out", str(sd),
                        "--window", "265"],   # from frame 0: an untrained policy falls long before the strike
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    demand = json.loads((sd / "strike_demand.json").read_text())
    from robonaldo.cli.compose import compose_config
    from robonaldo.motion.paths import load_motion

    m = load_motion(compose_config([]).motion)
    knee = demand["motions"]["synth_kick"]["joints"]["right_knee_joint"]
    lo, hi = demand["motions"]["synth_kick"]["window"]
    j = m.joint_names.index("right_knee_joint")
    assert knee["peak_speed"] == pytest.approx(float(abs(m.joint_vel[lo:hi + 1, j]).max()))
    assert 0 < knee["lead_rad"] < knee["lead_action"] and lo <= knee["peak_frame"] <= hi
    plain, led, inv = demand["motions"]["synth_kick"]["replay"]   # the damping lead makes the replayed swing faster
    assert [r["lead"] for r in (plain, led, inv)] == ["none", "damping", "inverse"]
    assert 0 < plain["peak_foot_speed"] < led["peak_foot_speed"] <= 1.2 * plain["reference_foot_speed"]
    # without a lead the kick foot lags the reference's follow-through past stage 1's 0.25 m termination; the
    # torque lead keeps it within, with the kick leg's reference torques under their limits
    assert plain["kick_foot_dz_worst"] > plain["eef_threshold"] == 0.25 and plain["frames_over_eef_threshold"]
    assert abs(inv["kick_foot_dz_worst"]) < abs(plain["kick_foot_dz_worst"]) and 0 < inv["reference_torque_share"] < 1
    assert inv["lead_action_peak"] > 0 and "reference_torque_share" not in led
    p = demand["policy"]
    assert p["frame"][0] == 1 and p["frame"] == sorted(p["frame"]) and all(0 < a <= 4 for a in p["alive"])
    assert abs(p["anchor_x"][0] - p["anchor_x_ref"][0]) < 0.05 and len(p["ball_x"]) == len(p["frame"])
    assert len(p["z"]) == len(p["frame"]) == len(p["knee_lead"]) and abs(p["z_ref"][0] - p["z"][0]) < 0.05
    assert (sd / "strike_demand.png").stat().st_size > 10000
    # side_by_side.py: two arms (here the same run twice), the curve's terms on one scale, the eval, the approach
    sbs = tmp_path / "sbs"
    r = subprocess.run([sys.executable, str(SCRIPT.parent / "side_by_side.py"), "--arm", "a", str(tmp_path / "run"),
                        str(tmp_path / "ev"), "--arm", "b", str(tmp_path / "run"), str(tmp_path / "ev"), "--approach",
                        "--num-envs", "4", "--out", str(sbs)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    arms = json.loads((sbs / "side_by_side.json").read_text(), parse_constant=lambda c: None)["arms"]
    summary = json.loads((tmp_path / "ev" / "summary.json").read_text())
    rows = [json.loads(line) for line in (tmp_path / "run" / "progress.jsonl").read_text().splitlines()]
    # the adaptive sampler's state is on the curve: its normalised entropy, top-1 probability and top-1 bin / B
    ended = [r for r in rows if "reward/motion_body_pos" in r]   # iterations in which an episode ended
    assert ended and all(0 < r["motion/sampling_entropy"] <= 1 and 0 < r["motion/sampling_top1_prob"] <= 1
                         and 0 <= r["motion/sampling_top1_bin"] < 1 for r in ended)
    for a in arms:
        assert a["alive"] == summary["alive"] and a["curve"]["iteration"] == [0, 1, 2]
        assert a["curve"]["action_std"] == [r["action_std"] for r in rows]
        assert a["curve"]["weights"]["motion_anchor_pos"] == pytest.approx(cfg.reward.motion["motion_anchor_pos"].weight)
        assert a["curve"]["terms"]["motion_anchor_pos"][-1] == pytest.approx(
            rows[-1]["reward/motion_anchor_pos"] / cfg.reward.motion["motion_anchor_pos"].weight)
        assert a["approach"]["frame"][0] == 1 and len(a["approach"]["anchor_x"]) == len(a["approach"]["frame"])
    assert "| a | 3 |" in r.stdout and (sbs / "side_by_side.png").stat().st_size > 10000


def test_kl_vs_lr_script_separates_the_updates_from_the_inputs(tmp_path, monkeypatch):
    """benchmarks/kl_vs_lr.py on a tiny checkpoint: no KL before a step or at lr 0, a KL after steps at lr > 0."""
    import importlib.util

    from typer.testing import CliRunner

    from robonaldo.cli.commands import app

    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(app, ["train", "stage=1", "train.max_iterations=1", "env.num_envs=4", "logger=none",
                                 "method.ppo.num_steps_per_env=4", "method.ppo.actor_hidden_dims=[32]",
                                 "method.ppo.critic_hidden_dims=[32]", "sim.nthread=2"])
    assert r.exit_code == 0, r.output
    ckpt = next((tmp_path / "outputs" / "train").rglob("model_0.pt"))
    spec = importlib.util.spec_from_file_location("kl_vs_lr", Path(__file__).parents[1] / "benchmarks" / "kl_vs_lr.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    rows = {row["lr"]: row for row in mod.kl_vs_lr(str(ckpt), [1e-3, 0.0], worlds=4, overrides=[])}
    assert rows[0.0]["kl_before"] == 0.0 and set(rows[0.0]["kl_after_steps"].values()) == {0.0}
    assert rows[1e-3]["kl_before"] == 0.0 and max(rows[1e-3]["kl_after_steps"].values()) > 0.0


def contact_ceiling():
    import importlib.util

    spec = importlib.util.spec_from_file_location("contact_ceiling",
                                                  Path(__file__).parents[1] / "benchmarks" / "contact_ceiling.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_contact_ceiling_replay_touches_the_nominal_ball_at_the_strike_and_meets_the_evals_balls(tmp_path, monkeypatch):
    """benchmarks/contact_ceiling.py: with every ball on the motion's nominal ball (the one that touches the kick
    foot at the strike frame) the replayed reference touches each near the strike and never ends early; its
    episodes have the balls an eval's loop gives another policy on the same seed (episodes.parquet's ball_x/y)."""
    import torch

    from robonaldo.results.evaluation import first_episodes
    from robonaldo.results.metrics import episode_table
    from robonaldo.task.env import SoccerEnv

    mod = contact_ceiling()
    on_nominal, cfg = mod.replay_episodes(4, 4, ("regime.events.ball.params.half_width=0.0", "sim.nthread=1"))
    probe = SoccerEnv(cfg, num_envs=1, evaluation=True)
    strike = int(probe.motion.strike_frame)
    probe.close()
    assert on_nominal.contact.all() and on_nominal.alive.all()
    assert (on_nominal.contact_step - strike).abs().max() <= 3
    assert on_nominal.ball_dx.abs().max() < 1e-6 and on_nominal.ball_dy.abs().max() < 1e-6

    replay, cfg = mod.replay_episodes(6, 3, ("sim.nthread=1",))
    assert replay.ball_dx.abs().max() > 0.01 and replay.ball_dx.abs().max() <= 0.5
    env = SoccerEnv(cfg, num_envs=3, evaluation=True)
    zero = type("Zero", (), {"reset": lambda self, dones=None: None,
                             "__call__": lambda self, obs: torch.zeros(3, env.num_actions)})()
    try:
        other = [episode_table(first_episodes(env, zero, cfg.seed + b, 3), cfg) for b in range(2)]
    finally:
        env.close()
    balls = torch.tensor([[x, y] for t in other for x, y in zip(t.ball_x, t.ball_y)])
    assert torch.allclose(balls, torch.tensor(replay[["ball_x", "ball_y"]].values), atol=1e-6)
    cmp = mod.compare(replay, replay.assign(contact=False, alive=True))
    assert cmp["replay_only"] == int(replay.contact.sum()) and cmp["policy_contact"] == 0.0

    kept = tmp_path / "replay.parquet"
    first, _ = mod.cached_replay(str(kept), 2, 2, ("sim.nthread=1",))
    monkeypatch.setattr(mod, "replay_episodes", lambda *a: pytest.fail("the kept replay was not read"))
    again, again_cfg = mod.cached_replay(str(kept), 2, 2, ("sim.nthread=1",))
    assert again.equals(first) and again_cfg.seed == cfg.seed
    with pytest.raises(pytest.fail.Exception):   # other episodes: replayed again, not read
        mod.cached_replay(str(kept), 3, 3, ("sim.nthread=1",))
