"""Deployment (paper appendix "Deployment Details"): ONNX export in both joint orders with onnxruntime/torch parity,
the metadata and its refusals, the deploy loop's perception, warm-up and observations (against the training
environment's), and ``robonaldo sim2sim``'s trials CSV, hardware table and video."""

import json
from dataclasses import replace

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from conftest import MJ_FROM_IL
from robonaldo.cli.commands import app
from robonaldo.deploy.export import (DeployError, joint_names_in, joint_permutation, observation_permutation,
                              read_policy_file)

runner = CliRunner()
TINY = ["env.num_envs=8", "method.ppo.num_steps_per_env=8", "train.max_iterations=1", "logger=tensorboard",  # 64 samples: a sane normaliser
        "method.ppo.actor_hidden_dims=[32]", "method.ppo.critic_hidden_dims=[32]"]
FAST = ["deploy.parity_steps=8"]


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A tiny Stage-1 checkpoint exported in both orders: {order: path}, and the checkpoint."""
    work = tmp_path_factory.mktemp("deploy")
    mp = pytest.MonkeyPatch()
    mp.chdir(work)
    try:
        r = runner.invoke(app, ["train", "stage=1", *TINY])
        assert r.exit_code == 0, r.output
        ckpt = next((work / "outputs" / "train").rglob("model_*.pt"))
        out = {}
        for order in ("mujoco", "isaaclab"):
            r = runner.invoke(app, ["export", f"checkpoint={ckpt}", *FAST, "--out", str(work / f"{order}.onnx"),
                                    "--joint-order", order])
            assert r.exit_code == 0, r.output
            assert "parity: max |onnxruntime - torch|" in r.output
            out[order] = work / f"{order}.onnx"
    finally:
        mp.undo()
    return out, ckpt, work


def test_joint_permutations_are_the_official_tables():
    perm = joint_permutation("isaaclab")               # x_il[i] = x_mj[perm[i]]
    assert np.argsort(perm).tolist() == MJ_FROM_IL     # x_mj[i] = x_il[MJ_FROM_IL[i]]
    assert joint_names_in("isaaclab")[:3] == ["left_hip_pitch_joint", "right_hip_pitch_joint", "waist_yaw_joint"]
    terms = [{"name": "a", "start": 0, "stop": 3}, {"name": "q", "start": 3, "stop": 3 + 2 * 29}]
    idx = observation_permutation(terms, ["q"], perm)
    assert sorted(idx) == list(range(3 + 58)) and idx[:3].tolist() == [0, 1, 2]
    assert idx[3:32].tolist() == (3 + perm).tolist() and idx[32:].tolist() == (32 + perm).tolist()  # every slot
    with pytest.raises(DeployError, match="unknown joint order"):
        joint_names_in("dfs")


def recorded_observations(ckpt, steps=12):
    """Observations of evaluation episodes of the checkpoint, MuJoCo packing, and the torch actions."""
    from robonaldo.cli.compose import compose_config
    from robonaldo.deploy.export import observation_terms, record_observations
    from robonaldo.learn.policy import open_policy

    trained = open_policy(compose_config([]), ckpt, num_envs=2, device="cpu")
    cfg, env, rn = trained.cfg, trained.env, trained.runner
    try:
        obs = record_observations(env, rn.get_inference_policy("cpu"), steps)
        actor = rn.alg.get_policy()
        with torch.inference_mode():
            expected = actor.as_onnx(verbose=False)(obs).numpy()
            unnormalised = actor.mlp(obs).numpy()
        terms = observation_terms(env, cfg)
    finally:
        env.close()
    return obs.numpy(), expected, unnormalised, terms


def test_onnxruntime_matches_torch_in_both_orders_with_the_normaliser_baked_in(exported):
    import onnxruntime as ort

    files, ckpt, _ = exported
    obs, expected, unnormalised, terms = recorded_observations(ckpt)
    assert np.abs(expected - unnormalised).max() > 1e-3      # the normaliser matters: a file without it would differ
    for order, path in files.items():
        meta = read_policy_file(path)
        perm = meta.perm
        idx = observation_permutation(terms, meta.observation["per_joint_terms"], perm)
        sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
        got = sess.run(["actions"], {"obs": obs[:, idx].astype(np.float32)})[0]
        diff = np.abs(meta.to_mujoco(got) - expected).max()
        assert diff <= 1e-5, (order, diff)
        if order == "isaaclab":   # fed in MuJoCo packing, the drop-in gives other actions: the order is in the graph
            wrong = sess.run(["actions"], {"obs": obs.astype(np.float32)})[0]
            assert np.abs(meta.to_mujoco(wrong) - expected).max() > 1e-3


def test_the_metadata_says_what_a_deploy_loop_needs(exported):
    from robonaldo.cli.compose import compose_config
    from robonaldo.sim.scene import actuator_params, default_joint_pos

    files, ckpt, _ = exported
    cfg = compose_config([])
    act = actuator_params(cfg.robot)
    for order, path in files.items():
        m = read_policy_file(path)
        assert m.order == order and m.joint_names == joint_names_in(order)
        assert np.allclose(m.to_mujoco(m.default_joint_pos), default_joint_pos(cfg.robot))
        assert np.allclose(m.to_mujoco(m.stiffness), act.stiffness) and np.allclose(m.to_mujoco(m.damping), act.damping)
        assert np.allclose(m.to_mujoco(m.action_scale), act.action_scale)
        assert m.control_hz == 50.0 and m.observation["history"] == 5 and m.observation["dim"] == 547
        assert [t["name"] for t in m.observation["terms"]][:2] == ["ref_joint_pos", "ref_joint_vel"]
        assert m.motion["name"] == cfg.motion.name and m.motion["strike_frame"] > 0
        assert m.signature["actor_obs"] == 547 and m.meta["checkpoint"]["path"] == str(ckpt)
        assert m.meta["lineage"]["stage"] == 1
    import onnx

    props = {p.key: p.value for p in onnx.load(str(files["isaaclab"])).metadata_props}
    # the official stack's keys: comma-joined, breadth-first
    assert props["joint_names"].split(",")[:2] == ["left_hip_pitch_joint", "right_hip_pitch_joint"]
    assert props["anchor_body_name"] == "torso_link" and len(props["default_joint_pos"].split(",")) == 29


@pytest.mark.filterwarnings("ignore::DeprecationWarning")   # torch's legacy exporter, for a plain ONNX file
def test_bad_input_fails_in_one_line(exported, tmp_path, monkeypatch):
    files, _, work = exported
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["export", "checkpoint=missing.pt", "--out", "p.onnx"])
    assert r.exit_code == 1 and "does not exist" in r.output and "Traceback" not in r.output
    r = runner.invoke(app, ["export", "checkpoint=missing.pt", "--joint-order", "bfs"])
    assert r.exit_code == 1 and "valid orders are mujoco, isaaclab" in r.output
    r = runner.invoke(app, ["sim2sim", "nothere.onnx"])
    assert r.exit_code == 1 and "no such file" in r.output and len(r.output.strip().splitlines()) == 1
    # an ONNX file of someone else: no metadata
    plain = tmp_path / "plain.onnx"
    torch.onnx.export(torch.nn.Linear(3, 2), (torch.zeros(1, 3),), str(plain), dynamo=False)
    r = runner.invoke(app, ["sim2sim", str(plain)])
    assert r.exit_code == 1 and "carries no RoboNaldo metadata" in r.output and "Traceback" not in r.output
    (tmp_path / "junk.onnx").write_text("not a model")
    with pytest.raises(DeployError, match="is not an ONNX model"):
        read_policy_file(tmp_path / "junk.onnx")
    # the order the loop expects is not the file's
    r = runner.invoke(app, ["sim2sim", str(files["isaaclab"]), "deploy.joint_order=mujoco"])
    assert r.exit_code == 1 and "exported in the isaaclab joint order, not mujoco" in r.output


def tampered(src, dst, **changes):
    import onnx

    model = onnx.load(str(src))
    for p in model.metadata_props:
        if p.key in changes:
            p.value = json.dumps(changes[p.key])
    onnx.save(model, str(dst))
    return dst


def test_a_wrong_joint_order_fails_loudly(exported, tmp_path):
    """A file whose order label is wrong is refused: by its joint names, and, with the names relabelled too, by its
    default pose, which no longer maps onto the robot's (the breadth-first pose read as depth-first)."""
    import mujoco

    from robonaldo.cli.compose import compose_config
    from robonaldo.deploy.loop import DeployLoop, SimRobot
    from robonaldo.motion.paths import load_motion
    from robonaldo.sim.scene import build_scene

    files, _, _ = exported
    bad = tampered(files["isaaclab"], tmp_path / "a.onnx", **{"robonaldo.joint_order": "mujoco"})
    with pytest.raises(DeployError, match="joint_names are not the mujoco order"):
        read_policy_file(bad)
    relabelled = tampered(files["isaaclab"], tmp_path / "b.onnx", **{"robonaldo.joint_order": "mujoco",
                                                                       "robonaldo.joint_names": joint_names_in("mujoco")})
    policy = read_policy_file(relabelled)
    cfg = compose_config([])
    scene = build_scene(cfg.robot, cfg.scene, cfg.sim)
    robot = SimRobot(scene, 4)
    mujoco.mj_forward(robot.model, robot.data)
    with pytest.raises(DeployError, match="default pose mapped from the mujoco order differs.*wrong joint order"):
        DeployLoop(policy, cfg, robot, load_motion(cfg.motion), np.random.default_rng(0))


def test_kalman_filter_tracks_a_rolling_ball_and_flags_stale_estimates():
    from robonaldo.cli.compose import compose_config
    from robonaldo.deploy.loop import Perception

    d = compose_config([]).deploy
    dt = 1.0 / d.control_hz
    rng = np.random.default_rng(0)
    p = Perception(d.perception, d.kalman, dt, rng)
    v_true = np.array([-2.0, 0.5, 0.0])
    ident = lambda x: x  # noqa: E731 - the pelvis frame is the world frame here
    valid_steps = []
    for k in range(100):
        t = k * dt
        ball = np.array([3.0, 0.0, 0.115]) + v_true * t
        pos, vel, _, valid = p.step(t, ball, np.zeros(3), ident)
        valid_steps.append(valid)
    assert np.linalg.norm(vel - v_true) < 0.5 and np.linalg.norm(pos - ball) < 0.15
    assert valid_steps[0] and all(valid_steps)   # 10 % dropout never leaves 300 ms without a measurement here
    # staleness: no measurement after t0 -> invalid beyond 300 ms, and the estimate is held
    stale = Perception(d.perception, d.kalman, dt, np.random.default_rng(1))
    stale.cfg = replace(d.perception, dropout=0.0)
    stale.step(0.0, np.array([1.0, 0.0, 0.1]), np.zeros(3), ident)
    stale.cfg = replace(d.perception, dropout=1.0)
    flags = [stale.step(k * dt, np.array([1.0, 0.0, 0.1]), np.zeros(3), ident)[3] for k in range(1, 30)]
    first_invalid = 1 + flags.index(False)
    assert abs(first_invalid * dt - d.perception.stale_s) <= dt + 1e-9
    assert not any(flags[first_invalid:])
    # a jump beyond the gate re-initialises the filter at the measurement
    jump = Perception(d.perception, d.kalman, dt, np.random.default_rng(2))
    jump.cfg = replace(d.perception, dropout=0.0, noise_m=0.0)
    jump.step(0.0, np.array([1.0, 0.0, 0.1]), np.zeros(3), ident)
    pos, vel, _, _ = jump.step(0.1, np.array([3.0, 0.0, 0.1]), np.zeros(3), ident)
    assert np.allclose(pos, [3.0, 0.0, 0.1]) and np.allclose(vel, 0.0)


def test_the_deploy_observation_is_the_training_one_and_the_warmup_blends_into_a1(exported):
    """At a noise-free reset onto the reference, the loop's observation (from its sensors, forward kinematics and
    the entry alignment, history filled as training does) equals the environment's clean actor observation; the
    paper's zero-fill leaves only the newest history slot; the first 10 targets blend q0 into a_1."""
    import mujoco

    from robonaldo.cli.compose import compose_config
    from robonaldo.deploy.loop import DeployLoop, SimRobot
    from robonaldo.task.env import SoccerEnv
    from robonaldo.motion.paths import load_motion

    files, _, _ = exported
    zero = ("pos_xy=0", "pos_z=0", "roll_pitch=0", "yaw=0", "lin_vel=[0,0,0]", "ang_vel=[0,0,0]", "joint_pos=0")
    cfg = compose_config(["dr=none", "deploy.perception.enabled=false", "deploy.zero_fill_history=false",
                          *[f"events.robot_state.params.{z}" for z in zero]])
    env = SoccerEnv(cfg, num_envs=1, device="cpu", evaluation=True)
    try:
        obs = env.reset_all(0)
        expected = obs["critic"][0, :547].numpy()    # the clean actor terms lead the critic
        robot = SimRobot(env.scene, 4)
        robot.data.qpos[:] = env.backend.qpos[0].numpy()
        robot.data.qvel[:] = env.backend.qvel[0].numpy()
        mujoco.mj_forward(robot.model, robot.data)
        ball, target = env.ball.pos[0].double().numpy(), env.target_pos[0].double().numpy()
    finally:
        env.close()
    policy = read_policy_file(files["mujoco"])
    loop = DeployLoop(policy, cfg, robot, load_motion(cfg.motion), np.random.default_rng(0))
    loop._enter("policy")
    targets = []
    robot.step = lambda q: (targets.append(q.copy()), (False, 0.0))[1]   # record rt/lowcmd, hold the world
    loop.step(ball, target)
    got = loop.last_obs[0]
    assert np.abs(got - expected).max() < 1e-4, np.argmax(np.abs(got - expected))
    for _ in range(11):
        loop.step(ball, target)
    q0, a1 = loop.q0, loop.default + loop.scale * loop.a1
    for k in range(1, 11):
        assert np.allclose(targets[k - 1], (1 - k / 10) * q0 + (k / 10) * a1)
    assert np.allclose(targets[11], loop.default + loop.scale * loop.actions)
    # the paper's entry: zero-filled history, only the newest sample of each history term
    cfg0 = compose_config(["deploy.perception.enabled=false"])
    loop0 = DeployLoop(policy, cfg0, robot, load_motion(cfg.motion), np.random.default_rng(0))
    loop0._enter("policy")
    loop0.step(ball, target)
    o = loop0.last_obs[0]
    for t in policy.observation["terms"]:
        if t["history"]:
            block = o[t["start"]:t["stop"]].reshape(5, t["dim"])
            assert not block[:4].any(), t["name"]
            assert block[4].any() or t["name"] == "last_action", t["name"]   # no action before the first


def test_a_term_of_what_the_robot_does_not_measure_is_refused_by_name(exported):
    """The loop measures no linear velocity: a file whose actor reads it (``base_lin_vel``) fails in one line naming
    the term, at the first step, not with a traceback or zeros."""
    from robonaldo.cli.compose import compose_config
    from robonaldo.deploy.loop import DeployLoop, ObservationBuilder, SimRobot
    from robonaldo.motion.paths import load_motion
    from robonaldo.sim.scene import build_scene

    files, _, _ = exported
    policy = read_policy_file(files["mujoco"])
    obs = dict(policy.observation)
    obs["terms"] = [*obs["terms"], {"name": "base_lin_vel", "fn": None, "params": {}, "dim": 3, "history": False,
                                    "start": obs["dim"], "stop": obs["dim"] + 3}]
    obs["dim"] += 3
    cfg = compose_config(["deploy.perception.enabled=false"])
    robot = SimRobot(build_scene(cfg.robot, cfg.scene, cfg.sim), 4)
    loop = DeployLoop(policy, cfg, robot, load_motion(cfg.motion), np.random.default_rng(0))
    loop.builder = ObservationBuilder(replace(policy, observation=obs))
    loop._enter("policy")
    robot.step = lambda q: (False, 0.0)
    with pytest.raises(DeployError, match="'base_lin_vel' reads a reading left None, which the deploy loop does not "
                                          "measure"):
        loop.step(np.array([1.0, 0.0, 0.11]), np.array([5.0, 0.0, 0.5]))


def test_sim2sim_writes_the_hardware_table_trials_csv_and_a_video(exported, tmp_path, monkeypatch):
    from robonaldo.sim.render import RenderUnavailable, gl_context
    from robonaldo.results.report import read_trials_csv

    files, _, _ = exported
    try:
        gl_context(64, 64).free()
        video = ["--video", str(tmp_path / "trial.gif"), "play.size=[60,80]"]
    except RenderUnavailable:
        video = ["--video", "none"]
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["sim2sim", str(files["isaaclab"]), "deploy.trials.per_target=1", "deploy.trials.moving=1",
                            "deploy.trials.duration_s=0.6", "deploy.fsm.stand_s=0.3", "deploy.trials.video_trial=1",
                            "--out", str(tmp_path / "s2s"), *video])
    assert r.exit_code == 0, r.output
    assert r"\textit{Free-kick}" in r.output and r"\quad\quad Center" in r.output and r"\textit{Moving-ball}" in r.output
    df = read_trials_csv(tmp_path / "s2s" / "trials.csv")
    assert df.regime.tolist() == ["free_kick"] * 3 + ["moving"]
    assert df.side.tolist()[:3] == ["left", "center", "right"] and df.target_y.tolist()[:3] == [1.5, 0.0, -1.5]
    summary = json.loads((tmp_path / "s2s" / "summary.json").read_text())
    assert summary["joint_order"] == "isaaclab" and summary["trials"] == 4
    assert summary["table"]["Overall"]["n_total"] == 3 and summary["table"]["Moving-ball"]["n_total"] == 1
    if video[1] != "none":
        from PIL import Image

        with Image.open(tmp_path / "trial.gif") as im:
            assert im.n_frames == int(round((0.6 + 0.3) * 50)) and im.size == (80, 60)
        assert (tmp_path / "s2s" / "trial_frame.png").is_file()   # in --out, wherever the video goes
    assert set(df.source) == {"sim2sim"} and "Simulated shooting trials" in r.output and "Real-world" not in r.output


def test_both_orders_drive_the_robot_identically_through_the_loop(exported):
    """The same trial with the mujoco and the isaaclab file (perception on, same seed): the loop's packing and
    remapping undo the file's permutation exactly, so the trials agree."""
    from robonaldo.cli.compose import compose_config
    from robonaldo.sim.scene import build_scene
    from robonaldo.deploy.sim2sim import check_motion, run_trial, trial_plan

    files, _, _ = exported
    cfg = compose_config(["deploy.trials.per_target=1", "deploy.trials.moving=0", "deploy.trials.duration_s=0.5",
                          "deploy.fsm.stand_s=0.2"])
    scene = build_scene(cfg.robot, cfg.scene, cfg.sim)
    rows = []
    for order in ("mujoco", "isaaclab"):
        policy = read_policy_file(files[order])
        row, steps = run_trial(policy, cfg, scene, check_motion(policy, cfg), trial_plan(cfg)[1], record=True)
        rows.append((row, np.stack([s["qpos"] for s in steps])))
    (a, qa), (b, qb) = rows
    assert np.abs(qa - qb).max() < 1e-6 and np.abs(qa[-1] - qa[0]).max() > 1e-3   # the same motion; it moved
    assert {k: a[k] for k in ("contact", "alive", "shot_error")} == {k: b[k] for k in ("contact", "alive", "shot_error")}
