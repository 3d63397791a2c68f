"""The Table-1 baselines (baselines.md section 5): AMP's discriminator loss, gradient penalty and style reward on
known inputs, method=ppo without the reference cue, PAiD's recurrent policy, the HDMI row's reward table, and
the refusals that keep a run from being recorded as what it is not."""

import json
import math

import pytest
import torch
from typer.testing import CliRunner

from robonaldo.learn import amp
from robonaldo.task import phi
from robonaldo.cli.commands import app
from robonaldo.cli.compose import compose_config
from robonaldo.task.implemented import InvalidCombination, combination_problems

runner = CliRunner()
TINY = ["env.num_envs=2", "method.ppo.num_steps_per_env=4", "train.max_iterations=1", "logger=tensorboard",
        "sim.nthread=2", "method.ppo.actor_hidden_dims=[16]", "method.ppo.critic_hidden_dims=[16]"]


# -- AMP (Peng et al. 2021) ---------------------------------------------------------------------------------------

def test_lsgan_loss_on_known_inputs():
    # E_M[(D - 1)^2] = mean(0, 1) = 0.5; E_pi[(D + 1)^2] = mean(0, 4) = 2
    assert float(amp.lsgan_loss(torch.tensor([1.0, 0.0]), torch.tensor([-1.0, 1.0]))) == pytest.approx(2.5)
    # a perfect discriminator has zero loss
    assert float(amp.lsgan_loss(torch.ones(3), -torch.ones(3))) == 0.0


def test_gradient_penalty_on_known_inputs():
    # D(phi) = phi . (3, 4): |grad|^2 = 25 for every sample
    phi = torch.tensor([[1.0, 2.0], [-5.0, 0.5]], requires_grad=True)
    assert float(amp.gradient_penalty(phi @ torch.tensor([3.0, 4.0]), phi).detach()) == pytest.approx(25.0)
    # D(phi) = |phi|^2: grad = 2 phi -> mean(4 |phi|^2) = mean(4 * 5, 4 * 25.25) = 60.5
    phi = torch.tensor([[1.0, 2.0], [-5.0, 0.5]], requires_grad=True)
    assert float(amp.gradient_penalty(phi.square().sum(-1), phi).detach()) == pytest.approx(60.5)


def test_style_reward_range():
    d = torch.linspace(-6.0, 6.0, 241)
    r = amp.style_reward(d)
    assert float(r.min()) == 0.0 and float(r.max()) == pytest.approx(1.0)
    # 1 at the reference target D = 1, 0 at the policy target D = -1 and beyond D = 3, 0.75 at D = 0
    assert amp.style_reward(torch.tensor([1.0, -1.0, 3.0, 5.0, 0.0])).tolist() == pytest.approx([1, 0, 0, 0, 0.75])


def test_discriminator_learns_to_separate_reference_from_policy_transitions():
    torch.manual_seed(0)
    d = amp.Discriminator(3, [32], normalize=True)
    opt = torch.optim.Adam(d.parameters(), lr=1e-2)
    ref, pol = torch.randn(256, 2, 3) + 2.0, torch.randn(256, 2, 3) - 2.0
    for _ in range(60):
        d.update_normalization(torch.cat([ref[:, 0], pol[:, 0]]))
        phi = d.phi(ref[:, 0], ref[:, 1]).detach().requires_grad_(True)
        d_ref = d.score(phi)
        loss = amp.lsgan_loss(d_ref, d(pol[:, 0], pol[:, 1])) + 5.0 * amp.gradient_penalty(d_ref, phi)
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        assert float(amp.style_reward(d(ref[:, 0], ref[:, 1])).mean()) > 0.8
        assert float(amp.style_reward(d(pol[:, 0], pol[:, 1])).mean()) < 0.2


def test_replay_buffer_keeps_the_newest_transitions():
    buf = amp.ReplayBuffer(5, "cpu")
    for i in range(3):
        buf.add(torch.full((2, 1), float(i)), torch.full((2, 1), float(i)))
    assert len(buf) == 5 and sorted(buf.data[:, 0, 0].tolist()) == [0.0, 1.0, 1.0, 2.0, 2.0]
    assert buf.sample(7).shape == (7, 2, 1)
    with pytest.raises(ValueError, match="replay_size must be > 0"):
        amp.ReplayBuffer(0, "cpu")


def test_amp_features_of_the_reference_and_of_the_robot_agree_in_layout():
    from robonaldo.task.env import SoccerEnv

    env = SoccerEnv(compose_config(["method=amp", "stage=2", "env.num_envs=2"]))
    try:
        ref, robot = env.amp_reference(), env.get_observations()["amp"]
        assert ref.shape == (env.motion.num_frames, 80) and robot.shape == (2, 80)   # 29+29+3+3+3+1+12
        _, _, _, extras = env.step(torch.zeros(2, env.num_actions))
        assert extras["amp_next"].shape == (2, 80)
    finally:
        env.close()
    with pytest.raises(phi.AmpFeatureError, match="valid"):
        phi.check_features(["joint_pos", "joint_angles"])


def test_amp_observation_after_resets_is_phi_of_the_new_state():
    """After a step, the "amp" observation reuses the step's Phi(s') and recomputes only the reset worlds: it equals
    Phi computed from scratch for every world, and differs from Phi(s') exactly where a world was reset."""
    from robonaldo.task.env import SoccerEnv

    env = SoccerEnv(compose_config(["method=amp", "stage=2", "env.num_envs=6"]))
    try:
        for _ in range(80):
            obs, _, done, extras = env.step(torch.zeros(6, env.num_actions))
            if done.any() and not done.all():
                break
        assert done.any() and not done.all()
        torch.testing.assert_close(obs["amp"], env.amp_features())
        torch.testing.assert_close(obs["amp"][~done], extras["amp_next"][~done])
        assert not torch.allclose(obs["amp"][done], extras["amp_next"][done])
    finally:
        env.close()


# -- PPO: no reference input ----------------------------------------------------------------------------------------

def test_ppo_observes_no_reference_and_has_no_tracking_reward():
    from robonaldo.task.env import SoccerEnv
    from robonaldo.task.observations import REFERENCE_TERMS
    from robonaldo.lineage.runs import checkpoint_signature

    cfg = compose_config(["method=ppo", "stage=2", "env.num_envs=2"])
    env = SoccerEnv(cfg)
    try:
        assert not set(env.actor_layout) & set(REFERENCE_TERMS)
        assert env.get_observations()["actor"].shape[-1] == 480 and env.get_observations()["critic"].shape[-1] == 693
        assert checkpoint_signature(cfg, env)["actor_obs"] == 480
        assert not [t for t in env.rewards.terms if t.group == "motion"]
        assert {"robot_ball_contact", "action_rate"} <= {t.name for t in env.rewards.terms}
        # the default pose, not the reference's state: joints at the default within the noise, at rest
        assert (env.robot.joint_pos - env.default_joint_pos).abs().max() <= 0.1 + 1e-5
        assert env.events.sampler["robot_state"].__name__ == "default_pose_init"
    finally:
        env.close()


def test_a_table_the_method_or_ablation_does_not_select_is_refused():
    problems = combination_problems(compose_config(["method=ppo", "observation=default"]))
    assert any("observation=default does not go with method=ppo" in p for p in problems)
    assert any("observes no reference" in p and "ref_joint_pos" in p for p in problems)
    # HDMI's table alone would be recorded as RoboNaldo's stage 2
    assert any("reward=hdmi does not go with method=robonaldo and ablation=none" in p
               for p in combination_problems(compose_config(["stage=2", "reward=hdmi"])))
    assert combination_problems(compose_config(["stage=2", "ablation=hdmi_reward"])) == []
    from robonaldo.task.env import SoccerEnv

    with pytest.raises(InvalidCombination, match="events=default_pose does not go with method=robonaldo"):
        SoccerEnv(compose_config(["events=default_pose"]), num_envs=1)


def test_hdmi_row_replaces_only_the_interaction_term():
    from robonaldo.task.managers import effective_reward_terms

    base = {t.name: t.weight for t in effective_reward_terms(compose_config(["stage=2"]), 0.02)}
    hdmi = {t.name: t.weight for t in effective_reward_terms(compose_config(["stage=2", "ablation=hdmi_reward"]), 0.02)}
    assert set(base) - set(hdmi) == {"robot_ball_contact"} and set(hdmi) - set(base) == {"eef_contact_exp"}
    assert hdmi["eef_contact_exp"] == pytest.approx(base["robot_ball_contact"])   # the same weight slot
    assert {k: v for k, v in hdmi.items() if k != "eef_contact_exp"} == {k: v for k, v in base.items()
                                                                          if k != "robot_ball_contact"}


def test_paid_weights_are_its_table_and_its_stage_ii_terms_start_in_stage_2():
    from robonaldo.task.managers import effective_reward_terms

    s1 = {t.name: t.weight for t in effective_reward_terms(compose_config(["method=paid", "stage=1"]), 1.0)}
    s2 = {t.name: t.weight for t in effective_reward_terms(compose_config(["method=paid", "stage=2"]), 1.0)}
    assert s1["motion_anchor_pos"] == 1.0 and "motion_anchor_pos" not in s2 and "target_point_contact" not in s1
    assert s2["target_point_contact"] == 50.0 and s2["ball_velocity_direction_alignment"] == 30.0
    assert s1["action_rate"] == -0.1   # no stage group weight (RoboNaldo's Stage 1 has w_reg = 0)
    sigma = {t.name: t.params["sigma"] for t in effective_reward_terms(compose_config(["method=paid", "stage=2"]), 1.0)
             if "sigma" in t.params}
    assert sigma["motion_body_ori"] == 0.4   # not divided by RoboNaldo's sigma_alpha = 2


# -- tiny trainings: AMP resumes with its discriminator, PAiD's LSTM trains and evaluates -----------------------------

def _train(tmp_path, monkeypatch, *args):
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["train", *TINY, *args])   # later overrides win
    assert r.exit_code == 0, r.output
    recs = [json.loads(p.read_text()) for p in (tmp_path / "outputs" / "train").rglob("run.json")]
    rec = max(recs, key=lambda x: x["created"])
    return rec, sorted((tmp_path / "outputs" / "train" / rec["run"]).glob("model_*.pt"))[-1]


def test_amp_checkpoint_carries_the_discriminator_and_resumes(tmp_path, monkeypatch):
    from robonaldo.lineage.runs import load_checkpoint

    args = ("method=amp", "stage=2", "stage.init_from_stage=null", "method.amp.hidden_dims=[16]",
            "method.amp.replay_size=64")
    rec, ckpt = _train(tmp_path, monkeypatch, *args)
    saved = load_checkpoint(ckpt)   # weights_only=True
    assert {"discriminator_state_dict", "discriminator_optimizer_state_dict"} <= set(saved)
    assert saved["infos"]["signature"]["actor_obs"] == 480
    progress = [json.loads(x) for x in (ckpt.parent / "progress.jsonl").read_text().splitlines()]
    assert 0.0 <= progress[-1]["loss_amp_style_reward"] <= 1.0 and math.isfinite(progress[-1]["loss_amp_grad_penalty"])
    rec2, ckpt2 = _train(tmp_path, monkeypatch, *args, "resume=true", "train.max_iterations=2")
    assert rec2["resumed_from"]["run"] == rec["run"] and ckpt2.name == "model_1.pt"
    w1 = saved["discriminator_state_dict"]["net.0.weight"]
    w2 = load_checkpoint(ckpt2)["discriminator_state_dict"]["net.0.weight"]
    assert w1.shape == w2.shape and not torch.equal(w1, w2)   # loaded, then trained on


def test_paid_trains_its_recurrent_policy_and_evaluates(tmp_path, monkeypatch):
    rec, ckpt = _train(tmp_path, monkeypatch, "method=paid", "stage=1", "method.ppo.rnn.hidden_dim=8")
    from robonaldo.lineage.runs import load_checkpoint

    actor = load_checkpoint(ckpt)["actor_state_dict"]
    assert any(k.startswith("rnn.rnn.weight_hh_l1") for k in actor)   # two LSTM layers
    r = runner.invoke(app, ["eval", f"checkpoint={rec['run']}", "eval.episodes=2", "env.num_envs=2", "sim.nthread=2",
                            "hydra.run.dir=outputs/eval/paid"])
    assert r.exit_code == 0, r.output
    summary = json.loads((tmp_path / "outputs" / "eval" / "paid" / "summary.json").read_text())
    assert summary["episodes"] == 2 and summary["lineage"]["chain"][0]["method"] == "paid"
